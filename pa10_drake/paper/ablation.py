"""Which effect of the truth limits which controller: both OSCs at their scenario gains on
Fig 4 (line) and Fig 7 (1 N), from the rigid truth (`diagrams/fragments/truth_rigid.yaml`)
adding one effect at a time up to the default truth, then the controllers' latency.

Each row is the previous one plus one change (`ROWS`), written as a scenario override on top
of the rigid fragment; the last truth row is the default truth exactly. Rows after it change
the controllers' compute latency (`controller.latency`: the sensors' sample-and-hold plus
one controller period — the inner loop's for the multi-rate OSC).

Fig 3c's ablation (`RunFig3cAblation`, issue 26) goes the other way: from the default truth,
each row switches one effect off (or changes one controller setting), so the table says what
limits each joint of IJC and computed torque (docs/reproduction.md, "Fig 3c joint by joint").
"""

from __future__ import annotations

import copy
import dataclasses
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from pa10_drake.common.jsonable import Jsonable
from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.scenario.scenario_files import DumpYaml, ReadScenarioFile
from pa10_drake.truth.drive import DriveConfig
from pa10_drake.truth.friction import FrictionConfig
from pa10_drake.truth.sensors import ForceSensorConfig

REPO = Path(__file__).resolve().parents[2]
RIGID = REPO / "diagrams" / "fragments" / "truth_rigid.yaml"
CASES = (  # (label, scenario file, scenario name)
    ("fig4_conventional", "fig4_line", "conventional"),
    ("fig4_multirate", "fig4_line", "multirate"),
    ("fig7_conventional", "fig7_force", "conventional_1N"),
    ("fig7_multirate", "fig7_force", "multirate_1N"),
)


def _Default(config, *names) -> dict:
    return {n: Jsonable(getattr(config, n)) for n in names}


def _Levels(o):
    o["robot"]["friction"].update(_Default(
        FrictionConfig(), "coulomb", "static", "stribeck_velocity", "viscous", "ripple"))


def _Load(o):
    o["robot"]["friction"]["load_coefficient"] = FrictionConfig().load_coefficient


def _Warmup(o):
    o["robot"]["friction"]["warmup"] = Jsonable(dataclasses.asdict(FrictionConfig().warmup))


def _Amplifier(o):
    o["robot"]["drive"]["amplifier_bandwidth_hz"] = DriveConfig().amplifier_bandwidth_hz


def _Sensor(o):
    o["robot"]["ft_sensor"] = Jsonable(dataclasses.asdict(ForceSensorConfig()))


def _Flexible(o):
    o["robot"]["drive"]["elastic"] = True
    o["robot"]["friction"]["bristle_damping"] = FrictionConfig().bristle_damping


def _Estimate(o):
    # the friction estimate and the drives' stiffness estimate (the rigid fragment's
    # controllers know the drives are rigid: drive_estimate.enabled false) of this truth
    o["friction_estimate"] = Jsonable(dataclasses.asdict(FrictionEstimateConfig()))
    o["drive_estimate"]["enabled"] = True


# (row label, change) — cumulative
ROWS = (
    ("rigid truth (fragments/truth_rigid.yaml)", None),
    ("+ sourced friction levels (CHA analogue, cold), 10 % ripple", _Levels),
    ("+ load dependence c_L = 0.15", _Load),
    ("+ warm-up (30 min after power-on)", _Warmup),
    ("+ amplifier lag (1 kHz)", _Amplifier),
    ("+ JR3 F/T sensor (125 Hz, FS/16384, drift)", _Sensor),
    ("+ flexible harmonic drives (friction and encoders at the motors)", _Flexible),
    ("+ estimate identified on this truth = **the default truth**", _Estimate),
)
LATENCY_ROW = "default truth + one controller period of compute latency"


def RowOverrides() -> list[tuple[str, dict]]:
    """(label, override mapping) per truth row; the override is applied to the scenario."""
    rigid = ReadScenarioFile(RIGID)
    o = {"robot": copy.deepcopy(dict(rigid["robot"])),
         "friction_estimate": copy.deepcopy(dict(rigid["friction_estimate"])),
         "drive_estimate": copy.deepcopy(dict(rigid["drive_estimate"]))}
    for key in ("drive", "friction"):
        o["robot"][key] = dict(o["robot"][key])
    rows = []
    for label, change in ROWS:
        if change is not None:
            change(o)
        rows.append((label, copy.deepcopy(o)))
    return rows


def WithOnePeriodLatency(scenario):
    """The scenario with `controller.latency` = the sensors' sample-and-hold + one
    controller period (the inner loop's for the multi-rate OSC)."""
    from pa10_drake.scenario.scenario import InherentLatency, ValidateScenario

    c = scenario.controller
    period = c.inner_period if hasattr(c, "inner_period") else c.period
    scenario = dataclasses.replace(
        scenario, controller=dataclasses.replace(c, latency=InherentLatency(scenario) + period))
    ValidateScenario(scenario)
    return scenario


def _RunOne(args) -> dict:
    row, label, override, case, file, name, duration, latency = args
    from pa10_drake.scenario.scenario import LoadScenario
    from pa10_drake.simulation.runner import Run

    scenario = LoadScenario(filename=REPO / "diagrams" / f"{file}.yaml", scenario_name=name,
                            scenario_text=DumpYaml(override))
    if latency:
        scenario = WithOnePeriodLatency(scenario)
    t0 = time.perf_counter()
    result = Run(scenario=scenario, duration=duration)
    s = result.summary
    out = {"row": row, "label": label, "case": case, "status": s["status"],
           "message": s.get("message", ""), "wall_s": time.perf_counter() - t0,
           "simulated_s": s.get("simulated_s")}
    if "position_error_mm" in s:
        out["rms_mm"] = s["position_error_mm"]["rms"]
        out["max_mm"] = s["position_error_mm"]["max"]
        enc = s.get("position_error_encoder_mm")
        out["encoder_rms_mm"] = enc["rms"] if enc else None
    if "force_error_N" in s:
        f = s["force_error_N"]
        out.update(std_N=f["std"], p2p_N=f["peak_to_peak"], loss=f["contact_loss_fraction"])
    worst = s.get("torque", {}).get("worst") or {}
    out["saturated"] = worst.get("saturated_fraction")
    return out


def RunJobs(run_one, jobs: list, *, workers: int, out: Path | None, stem: str,
            markdown) -> list[dict]:
    """`run_one` (a module-level function) over `jobs` on `workers` processes; with `out`,
    writes `<stem>.json` (the records) and `<stem>.md` (`markdown(records)`) there. The
    runner of every table here and of `fig9_breakdown`."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        records = list(pool.map(run_one, jobs))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{stem}.json").write_text(json.dumps(Jsonable(records), indent=1))
        (out / f"{stem}.md").write_text(markdown(records))
    return records


def RunAblation(*, workers: int = 2, duration: float | None = None,
                out: Path | None = None) -> list[dict]:
    """Every row × case (module docstring); returns the records (and writes ablation.json
    and ablation.md to `out`)."""
    jobs = []
    rows = RowOverrides()
    for i, (label, override) in enumerate(rows):
        for case, file, name in CASES:
            jobs.append((i, label, override, case, file, name, duration, False))
    for case, file, name in CASES:
        jobs.append((len(rows), LATENCY_ROW, rows[-1][1], case, file, name, duration, True))
    return RunJobs(_RunOne, jobs, workers=workers, out=out, stem="ablation",
                   markdown=AblationMarkdown)


def _F(x, fmt="{:.3g}"):
    return "—" if x is None or x != x else fmt.format(x)


def AblationMarkdown(records: list[dict]) -> str:
    """The table of docs/truth.md: one line per row; Fig 4 RMS / max [mm] and Fig 7 1 N
    std / peak-to-peak [N] / contact loss, conventional | multi-rate."""
    by = {(r["row"], r["case"]): r for r in records}
    rows = sorted({(r["row"], r["label"]) for r in records})
    head = ("| truth | Fig 4 conv. RMS / max [mm] | Fig 4 multi-rate RMS / max [mm] | "
            "Fig 7 conv. std / p2p [N], loss | Fig 7 multi-rate std / p2p [N], loss |")
    lines = [head, "|---|---|---|---|---|"]

    def Cell(r, force):
        if r is None:
            return "—"
        flag = "" if r["status"] == "ok" else f" **{r['status']}**"
        if force:
            return (f"{_F(r.get('std_N'))} / {_F(r.get('p2p_N'))}, "
                    f"{_F(r.get('loss'), '{:.0%}')}{flag}")
        return f"{_F(r.get('rms_mm'))} / {_F(r.get('max_mm'))}{flag}"

    for i, label in rows:
        cells = [Cell(by.get((i, c)), c.startswith("fig7")) for c, _, _ in CASES]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# Fig 3c: (label, override on the default truth), each row on its own (not cumulative). The
# last row puts computed torque back on its former gains, ω = 40 rad/s on every joint.
FIG3C_CASES = (("ijc", "ijc"), ("computed_torque", "computed_torque"))
_W40 = {"kp": [4800.0] * 7, "kd": [120.0] * 7, "ki": [64000.0] * 7}
FIG3C_ROWS = (
    ("default truth", {}),
    ("rigid drives (truth)", {"robot": {"drive": {"elastic": False}}}),
    ("no friction (truth), estimate still on", {"robot": {"friction": {"enabled": False}}}),
    ("no friction, no estimate", {"robot": {"friction": {"enabled": False}},
                                  "friction_estimate": {"enabled": False}}),
    ("no friction estimate (truth friction on)", {"friction_estimate": {"enabled": False}}),
    ("cold arm (no warm-up: the estimate's identification state)",
     {"robot": {"friction": {"warmup": {"enabled": False}}}}),
    ("no position ripple", {"robot": {"friction": {"ripple": []}}}),
    ("no load dependence", {"robot": {"friction": {"load_coefficient": [0.0] * 7}}}),
    ("ideal encoders", {"robot": {"encoders": {"ideal": True}}}),
    ("exact identified model", {"identified_model": {"exact": True}}),
    ("CT at ω = 40 rad/s on every joint (its former gains)", {"controller": _W40}),
    ("CT at ω = 40, cold arm", {"controller": _W40,
                                "robot": {"friction": {"warmup": {"enabled": False}}}}),
)


def _RunFig3c(args) -> dict:
    row, label, override, case, duration = args
    from pa10_drake.scenario.scenario import LoadScenario
    from pa10_drake.simulation.runner import Run

    scenario = LoadScenario(filename=REPO / "diagrams" / "fig3c_joint_tracking.yaml",
                            scenario_name=case, scenario_text=DumpYaml(override))
    t0 = time.perf_counter()
    s = Run(scenario=scenario, duration=duration).summary
    j = s.get("joint_error_mrad") or {}
    e = s.get("joint_error_encoder_mrad") or {}
    return {"row": row, "label": label, "case": case, "status": s["status"],
            "message": s.get("message", ""), "wall_s": time.perf_counter() - t0,
            "rms": j.get("rms"), "per_joint_rms": j.get("per_joint_rms"),
            "per_joint_max": j.get("per_joint_max"), "encoder_rms": e.get("rms"),
            "encoder_per_joint_rms": e.get("per_joint_rms")}


def RunFig3cAblation(*, workers: int = 2, duration: float | None = None,
                     out: Path | None = None) -> list[dict]:
    """Every `FIG3C_ROWS` row × IJC and CT (a controller row only for the controller it
    sets); returns the records (and writes fig3c_ablation.json and .md to `out`)."""
    jobs = []
    for i, (label, override) in enumerate(FIG3C_ROWS):
        for case, _ in FIG3C_CASES:
            if "controller" in override and case != "computed_torque":
                continue
            jobs.append((i, label, override, case, duration))
    return RunJobs(_RunFig3c, jobs, workers=workers, out=out, stem="fig3c_ablation",
                   markdown=Fig3cAblationMarkdown)


def Fig3cAblationMarkdown(records: list[dict]) -> str:
    """One line per row: IJC and CT per-joint RMS [mrad] (joints 1–7, then all), on the true
    link angles and as the motor encoders see them."""
    by = {(r["row"], r["case"]): r for r in records}
    rows = sorted({(r["row"], r["label"]) for r in records})
    lines = ["| row | IJC, link side, per joint 1–7 (all) | IJC, encoders | CT, link side | "
             "CT, encoders |", "|---|---|---|---|---|"]

    def Cell(r, prefix=""):
        if r is None:
            return "—"
        flag = "" if r["status"] == "ok" else f" **{r['status']}**"
        per = " / ".join(_F(x, "{:.2f}") for x in (r.get(f"{prefix}per_joint_rms") or []))
        return f"{per} ({_F(r.get(f'{prefix}rms'), '{:.2f}')}){flag}"

    for i, label in rows:
        cells = [Cell(by.get((i, c)), p) for c, _ in FIG3C_CASES for p in ("", "encoder_")]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
