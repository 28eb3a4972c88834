"""Fig 9 measured, not just missed (issue 27): where the 20 N regulation error of the arm's
OSCs lives while the tool moves 0.2 m along the wall, against the paper's 1-DOF compliance
device on the same wall and load cell.

Three measurements of one run each, all on the contact force along the commanded direction
d (the wall normal), e(t) = (F_d(t) − F(t))·d from the 2 ms log:

- **by phase** (`Fig9Phases`): ramp t_c … t_c + T_r (0.5 → 20 N), settle … t_c + T_r + 0.5,
  move (the 4 s min-jerk line, split into its accelerating and decelerating halves), hold
  (to the end); `PhaseRms` is the RMS of e in each, `PhaseShare` the fraction of the
  from-contact error energy ∑e² in each.
- **by frequency** (`BandRms`): the move phase's e (mean removed) split by the FFT into
  bands (< 2 Hz: the slow push of wall and joint friction through the arm, 2–20 Hz: the
  force loop's own band, > 20 Hz: chatter and the drives' modes); the bands' RMS add in
  quadrature to the phase's RMS about its mean.
- **by joint** (`ReversalRms`): for each joint, the RMS of e within ±`half_width` of the
  instants its link velocity changes sign during the move (a velocity reversal is where
  Coulomb friction jumps by 2F_c and a viscous + Coulomb estimate is least right), with the
  count of such reversals; and the one-at-a-time rows below switch that joint's friction off
  (truth and estimate both, so the controller's model stays consistent).

The rows (`FIG9_ROWS`) change one thing each from the default truth (not cumulative), as
Fig 3c's ablation does (`ablation.FIG3C_ROWS`): the drives rigid, the joint friction off
(all, then one joint at a time), the wall's friction off, an ideal F/T sensor, the friction
ripple off, an exact identified model, ideal encoders, and the controller's own force
filter (`sensor_cutoff_hz`) doubled and halved. The device runs on the default row only:
it has no joints.

`scripts/truth_ablation.py --fig9` runs it (fig9_breakdown.json and .md).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.paper.ablation import _F, RunJobs
from pa10_drake.truth.friction import FrictionConfig

REPO = Path(__file__).resolve().parents[2]
FIG9 = REPO / "diagrams" / "fig9_contour.yaml"
FIG9_CASES = ("multirate", "conventional", "compliance_device")
SETTLE_S = 0.5  # [s] the wait between the end of the ramp and the motion (fig9_contour.yaml)
BANDS = ((0.0, 2.0), (2.0, 20.0), (20.0, 250.0))  # [Hz]
N = 7


def _JointFrictionOff(j: int) -> dict:
    """Joint j's friction off in the truth (Coulomb, static, viscous, ripple) and in the
    controller's estimate (Coulomb, viscous), every other joint as the default."""
    f = FrictionConfig()
    e = FrictionEstimateConfig()
    coulomb, static, viscous = list(f.coulomb), list(f.static), list(f.viscous)
    coulomb[j] = static[j] = viscous[j] = 0.0
    ripple = []
    for r in f.ripple:
        amp = list(r.amplitude)
        amp[j] = 0.0
        ripple.append({"amplitude": amp, "frequency": r.frequency, "phase": list(r.phase)})
    ec, ev = list(e.coulomb), list(e.viscous)
    ec[j] = ev[j] = 0.0
    return {"robot": {"friction": {"coulomb": coulomb, "static": static, "viscous": viscous,
                                   "ripple": ripple}},
            "friction_estimate": {"coulomb": ec, "viscous": ev}}


def _ControllerScale(**factors: float) -> dict:
    """A controller row: each named controller field (`gains.kp_force`, `sensor_cutoff_hz`)
    × its factor, read from the case's own scenario at run time (`_Override`)."""
    return {"__controller_scale": factors}


FIG9_ROWS = (
    ("default truth", {}),
    ("rigid drives (truth)", {"robot": {"drive": {"elastic": False}}}),
    ("no joint friction (truth and estimate)",
     {"robot": {"friction": {"enabled": False}}, "friction_estimate": {"enabled": False}}),
    *((f"joint {j + 1}'s friction off (truth and estimate)", _JointFrictionOff(j))
      for j in range(N)),
    ("no wall friction (μ = 0)", {"robot": {"wall": {"friction": 0.0}}}),
    ("ideal F/T sensor", {"robot": {"ft_sensor": {"ideal": True}}}),
    ("no friction ripple", {"robot": {"friction": {"ripple": []}}}),
    ("exact identified model", {"identified_model": {"exact": True}}),
    ("ideal encoders", {"robot": {"encoders": {"ideal": True}}}),
    ("controller's force filter ×2", _ControllerScale(sensor_cutoff_hz=2.0)),
    ("controller's force filter ×0.5", _ControllerScale(sensor_cutoff_hz=0.5)),
    ("force loop's gains ×2 (K_pf, K_if)",
     _ControllerScale(**{"gains.kp_force": 2.0, "gains.ki_force": 2.0})),
    ("force loop's integral ×2 (K_if)", _ControllerScale(**{"gains.ki_force": 2.0})),
)


def Fig9Phases(t_contact: float, ramp: float, motion_delay: float, motion: float,
               t_end: float) -> dict[str, tuple[float, float]]:
    """{phase: (start, end)} [s] of a Fig 9 run from its contact time (module docstring);
    the motion starts `motion_delay` after contact and lasts `motion`."""
    m0 = t_contact + motion_delay
    return {"ramp": (t_contact, t_contact + ramp),
            "settle": (t_contact + ramp, m0),
            "move, accelerating half": (m0, m0 + motion / 2),
            "move, decelerating half": (m0 + motion / 2, m0 + motion),
            "hold": (m0 + motion, t_end)}


def _In(t, span):
    return (t >= span[0]) & (t < span[1])


def PhaseRms(t: np.ndarray, e: np.ndarray, phases: dict) -> dict[str, float]:
    """RMS of e over each phase [N] (NaN for an empty phase)."""
    out = {}
    for name, span in phases.items():
        sel = _In(t, span)
        out[name] = float(np.sqrt(np.mean(e[sel] ** 2))) if sel.any() else float("nan")
    return out


def PhaseShare(t: np.ndarray, e: np.ndarray, phases: dict) -> dict[str, float]:
    """Each phase's fraction of ∑e² over all the phases (they tile contact … end)."""
    energy = {n: float(np.sum(e[_In(t, s)] ** 2)) for n, s in phases.items()}
    total = sum(energy.values())
    return {n: (v / total if total > 0 else float("nan")) for n, v in energy.items()}


def BandRms(t: np.ndarray, e: np.ndarray, span: tuple[float, float],
            bands=BANDS) -> dict[str, float]:
    """RMS of e about its mean over `span`, per frequency band [Hz) (uniform samples; the
    last band runs to Nyquist); by Parseval the bands' squares add up to the variance when
    the first starts at 0."""
    sel = _In(t, span)
    x = e[sel] - np.mean(e[sel])
    n = len(x)
    if n < 4:
        return {f"{lo:g}–{hi:g} Hz": float("nan") for lo, hi in bands}
    dt = float(np.median(np.diff(t[sel])))
    X = np.fft.rfft(x)
    f = np.fft.rfftfreq(n, dt)
    # one-sided power: interior bins count twice (the mirrored half); DC and Nyquist once
    w = np.full(len(f), 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    power = w * np.abs(X) ** 2 / n**2
    out = {}
    for k, (lo, hi) in enumerate(bands):
        # the last band runs to Nyquist, whatever its nominal upper edge
        b = (f >= lo) & (f < hi) if k < len(bands) - 1 else (f >= lo)
        out[f"{lo:g}–{hi:g} Hz"] = float(np.sqrt(np.sum(power[b])))
    return out


def Reversals(v: np.ndarray) -> np.ndarray:
    """Indices i where v changes sign between samples i and i + 1 (zeros skipped)."""
    s = np.sign(v)
    nz = np.flatnonzero(s != 0)
    flips = nz[:-1][s[nz[:-1]] != s[nz[1:]]]
    return flips


def ReversalRms(t: np.ndarray, e: np.ndarray, v: np.ndarray, span: tuple[float, float],
                half_width: float = 0.025) -> list[dict]:
    """Per joint: the reversals of its link velocity v[:, j] inside `span` and the RMS of e
    within ±half_width of them [N] (NaN without a reversal)."""
    sel = _In(t, span)
    out = []
    for j in range(v.shape[1]):
        idx = [i for i in Reversals(v[:, j]) if sel[i]]
        near = np.zeros(len(t), dtype=bool)
        for i in idx:
            near |= np.abs(t - t[i]) <= half_width
        out.append({"joint": j + 1, "reversals": len(idx),
                    "rms_near_N": float(np.sqrt(np.mean(e[near] ** 2))) if near.any()
                    else float("nan")})
    return out


def ContactLog(logs: dict) -> str:
    """The log of the true contact force: the arm's `contact_wrench`, the device's
    `contact_force`."""
    return "contact_wrench" if "contact_wrench" in logs else "contact_force"


def ForceAlongNormal(logs: dict) -> tuple[np.ndarray, np.ndarray]:
    """(e, d): e = (F_d − F_contact)·d per sample [N], d the unit direction of the largest
    commanded force (as metrics.ForceErrorMetrics)."""
    fd = logs["force_desired"][:, :3]
    mag = np.linalg.norm(fd, axis=1)
    d = fd[np.argmax(mag)] / max(float(np.max(mag)), 1e-12)
    return (fd - logs[ContactLog(logs)][:, :3]) @ d, d


def Breakdown(logs: dict, t_contact: float, ramp: float, motion_delay: float,
              motion: float) -> dict:
    """The three measurements of one run's logs (module docstring)."""
    t = logs["t"]
    e, _ = ForceAlongNormal(logs)
    phases = Fig9Phases(t_contact, ramp, motion_delay, motion, float(t[-1]) + 1e-9)
    move = (phases["move, accelerating half"][0], phases["move, decelerating half"][1])
    sel = _In(t, (t_contact, float(t[-1]) + 1e-9))
    out = {"rms_from_contact_N": float(np.sqrt(np.mean(e[sel] ** 2))) if sel.any()
           else float("nan"),
           "move_rms_N": PhaseRms(t, e, {"move": move})["move"],
           "phase_rms_N": PhaseRms(t, e, phases), "phase_share": PhaseShare(t, e, phases),
           "move_band_rms_N": BandRms(t, e, move)}
    if "true_state" in logs:
        out["reversals"] = ReversalRms(t, e, logs["true_state"][:, N:2 * N], move)
    return out


def _Override(scenario_file: Path, name: str, override: dict,
              force_gain_scale: float = 1.0) -> dict:
    """The row's override; a controller row scales the case's own values, and
    `force_gain_scale` ≠ 1 scales the case's K_pf and K_if under every row (a row's own
    factor on the same gain multiplies it)."""
    override = dict(override)
    factors = dict(override.pop("__controller_scale", None) or {})
    if force_gain_scale != 1.0:
        for key in ("gains.kp_force", "gains.ki_force"):
            factors[key] = factors.get(key, 1.0) * force_gain_scale
    if factors:
        from pa10_drake.scenario.scenario import LoadScenario

        c = LoadScenario(filename=scenario_file, scenario_name=name).controller
        if not hasattr(c, "gains"):
            return override  # the device: no OSC gains
        block: dict = {}
        for path, factor in factors.items():
            *parents, leaf = path.split(".")
            value, target = c, block
            for key in parents:
                value = getattr(value, key)
                target = target.setdefault(key, {})
            v = getattr(value, leaf)
            target[leaf] = ([float(x) * factor for x in v] if isinstance(v, (list, tuple))
                            else float(v) * factor)
        override["controller"] = block
    return override


def _RunFig9(args) -> dict:
    row, label, override, case, duration, force_gain_scale = args
    from pa10_drake.common.config_check import ConfigError
    from pa10_drake.scenario.scenario import LoadScenario
    from pa10_drake.scenario.scenario_files import DumpYaml
    from pa10_drake.simulation.runner import Run

    text = DumpYaml(_Override(FIG9, case, override, force_gain_scale))
    try:
        scenario = LoadScenario(filename=FIG9, scenario_name=case, scenario_text=text)
    except ConfigError as e:  # e.g. a force loop the stability check refuses
        return {"row": row, "label": label, "case": case, "status": "refused",
                "message": str(e), "wall_s": 0.0}
    t0 = time.perf_counter()
    result = Run(scenario=scenario, duration=duration)
    s = result.summary
    cfg = scenario.task_reference
    f = s.get("force_error_N") or {}
    rec = {"row": row, "label": label, "case": case, "status": s["status"],
           "message": s.get("message", ""), "wall_s": time.perf_counter() - t0,
           "rms_N": f.get("rms"), "std_N": f.get("std"),
           "rms_from_contact_N": f.get("rms_from_contact")}
    t_c = s.get("contact_time_s")
    logs = result.logs
    if t_c is None and "contact_time" in logs and len(logs["t"]):
        t_c = float(logs["contact_time"][-1, 0])
    if t_c is not None and t_c >= 0 and "force_desired" in logs:
        rec.update(Breakdown(logs, t_c, cfg.force_ramp_time, cfg.trajectory_delay,
                             cfg.line_duration))
    return rec


def RunFig9Breakdown(*, workers: int = 2, duration: float | None = None,
                     out: Path | None = None, force_gain_scale: float = 1.0) -> list[dict]:
    """Every `FIG9_ROWS` row × the arm's OSCs, the device on the default row; returns the
    records (and writes fig9_breakdown.json and .md to `out`). `force_gain_scale`: the OSCs'
    K_pf and K_if × this under every row (where the force loop is not the limit)."""
    jobs = []
    for i, (label, override) in enumerate(FIG9_ROWS):
        for case in FIG9_CASES:
            if case == "compliance_device" and i > 0:
                continue
            jobs.append((i, label, override, case, duration, force_gain_scale))
    return RunJobs(_RunFig9, jobs, workers=workers, out=out, stem="fig9_breakdown",
                   markdown=Fig9BreakdownMarkdown)


def Fig9BreakdownMarkdown(records: list[dict]) -> str:
    """Three tables: the rows (move RMS and from-contact RMS per case), the default row's
    phases and bands per case, and the default row's reversals per joint."""
    by = {(r["row"], r["case"]): r for r in records}
    rows = sorted({(r["row"], r["label"]) for r in records})
    lines = ["| row | multi-rate: move RMS / from contact [N] | conventional: move RMS / "
             "from contact [N] | device: move RMS / from contact [N] |", "|---|---|---|---|"]
    for i, label in rows:
        cells = []
        for case in FIG9_CASES:
            r = by.get((i, case))
            if r is None:
                cells.append("—")
                continue
            flag = "" if r["status"] == "ok" else f" **{r['status']}**"
            cells.append(f"{_F(r.get('move_rms_N'))} / {_F(r.get('rms_from_contact_N'))}{flag}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    default = [by.get((0, c)) for c in FIG9_CASES]
    default = [r for r in default if r is not None and "phase_rms_N" in r]
    if default:
        phases = list(default[0]["phase_rms_N"])
        bands = list(default[0]["move_band_rms_N"])
        lines += ["", "| default truth | " + " | ".join(f"{p} RMS [N] (share)" for p in phases)
                  + " | " + " | ".join(f"move {b} [N]" for b in bands) + " |",
                  "|---|" + "---|" * (len(phases) + len(bands))]
        for r in default:
            cells = [f"{_F(r['phase_rms_N'][p])} ({_F(r['phase_share'][p], '{:.0%}')})"
                     for p in phases]
            cells += [_F(r["move_band_rms_N"][b]) for b in bands]
            lines.append(f"| {r['case']} | " + " | ".join(cells) + " |")
        arms = [r for r in default if "reversals" in r]
        if arms:
            lines += ["", "| default truth, move | " + " | ".join(
                f"joint {j + 1}: reversals, RMS ±25 ms [N]" for j in range(N)) + " |",
                "|---|" + "---|" * N]
            for r in arms:
                cells = [f"{x['reversals']}, {_F(x['rms_near_N'])}" for x in r["reversals"]]
                lines.append(f"| {r['case']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
