"""The paper's study (Section III): the experiment table, one run per experiment through
`simulation.runner.Run`, the claims and report (`reproduction_report.py`), the figures
(`paper_figures.py`) and docs/reproduction.md. `scripts/reproduce_paper.py` is its command line.
What it runs (under one default truth, stated at the top of the report) is the table
`paper_experiments.EXPERIMENTS`; the runs and the files it writes are listed in
`scripts/reproduce_paper.py`'s docstring (its `--help`).

Two studies (`truth`): "default" runs the scenario files as they are — the default
(flexible-drive) truth and the gains `scripts/tune.py` found for it
(`diagrams/fragments/tuned_gains.yaml`, inherited by the scenario files' controller blocks);
"rigid" runs the same experiments on the rigid truth (`fragments/truth_rigid.yaml`) with
the gains the first round tuned on it (`fragments/gains_rigid.yaml`). The sanity rows keep
their ideal truth in both, with the study's gains. Every claim records its `truth`.

Motion metrics are taken over the motion (`metrics.motion_start`); the whole-run max, with the
start-up transient, is kept as evidence.
"""

from __future__ import annotations

import dataclasses
import datetime
import json
import time
import traceback
from pathlib import Path

import numpy as np

from pa10_drake.common import interrupts
from pa10_drake.common.jsonable import Jsonable
from pa10_drake.common.pa10 import REPO_DIR as REPO
from pa10_drake.paper import claims as claims_module
from pa10_drake.paper import reproduction_report
from pa10_drake.paper.paper_experiments import DEVICE_KEY, EXPERIMENTS, Experiment
from pa10_drake.paper.paper_figures import MakeFigures
from pa10_drake.scenario.scenario_files import DeepMerge

DIAGRAMS = REPO / "diagrams"


TRUTHS = ("default", "rigid")
RIGID_TRUTH = DIAGRAMS / "fragments" / "truth_rigid.yaml"
RIGID_GAINS = DIAGRAMS / "fragments" / "gains_rigid.yaml"
TUNED_GAINS = DIAGRAMS / "fragments" / "tuned_gains.yaml"


DEFAULT_OUT = REPO / "results" / "reproduction"


def DefaultOut(truth: str) -> Path:
    return DEFAULT_OUT if truth == "default" else REPO / "results" / f"reproduction_{truth}"


DOCS = REPO / "docs"


DOC_IMAGE_MAX_BYTES = 150_000


TRUTH_REFERENCE = ("fig4_line", "conventional")  # the scenario whose truth is described


def _GainsSentence(kp_motion, kd_motion, period) -> str:
    def Six(v, unit: str) -> str:
        if isinstance(v, list) and v and all(x == v[0] for x in v):
            return f"{v[0]:.4g} {unit} (all {len(v)} axes)"
        return f"{v} {unit}" if v is not None else "the scenario default"

    period_text = "the scenario default" if period is None else f"{period * 1e3:g} ms"
    return (f"K_mp = {Six(kp_motion, '1/s²')}, K_md = {Six(kd_motion, '1/s')}, period "
            f"{period_text}")


def GainsText(truth: str) -> str:
    """Which gains the study's controllers run, in words."""
    from pa10_drake.scenario.scenario import LoadScenario

    parts = []
    for name in ("multirate", "conventional"):
        s = LoadScenario(filename=DIAGRAMS / "fig4_line.yaml", scenario_name=name,
                         scenario_text=_Text(TruthOverrides(truth, name)))
        c = s.controller
        period = c.outer_period if hasattr(c, "outer_period") else c.period
        parts.append(f"{name}: {_GainsSentence(c.gains.kp_motion, c.gains.kd_motion, period)}"
                     + (", deflection compensation" if c.deflection_compensation else ""))
    source = (f"`{_Rel(TUNED_GAINS)}` (scripts/tune.py, docs/tuning.md)" if truth == "default"
              else f"`{_Rel(RIGID_GAINS)}` (the first round's, tuned on the rigid truth)")
    return f"Controller gains from {source} — " + "; ".join(parts) + "."


def StudyKind(controller_kind: str) -> str | None:
    """How a run joins a study's truth: "conventional" / "multirate" (the truth and that OSC's
    gains block), "joint" (IJC and CT: the truth only), None (the compliance device: no PA10)."""
    if controller_kind == "compliance_device":
        return None
    return {"osc": "conventional", "multirate_osc": "multirate"}.get(controller_kind, "joint")


def TruthOverrides(truth: str, kind: str, sanity: bool = False) -> dict:
    """The scenario_text mapping that puts a run of controller `kind` ("multirate",
    "conventional" or another) on the study's truth (module docstring)."""
    from pa10_drake.scenario.scenario_files import ReadScenarioFile

    if truth == "default":
        return {}
    if truth != "rigid":
        raise ValueError(f"truth: '{truth}'; valid: {', '.join(TRUTHS)}")
    out: dict = {}
    if not sanity:
        rigid = ReadScenarioFile(RIGID_TRUTH)
        out = {k: v for k, v in rigid.items() if not k.startswith("_")}
    gains = ReadScenarioFile(RIGID_GAINS)
    block = gains.get(f"_{kind}")
    if block is not None:
        out = DeepMerge(out, block)
    return out


def _Text(overrides: dict) -> str:
    from pa10_drake.scenario.scenario_files import DumpYaml

    return DumpYaml(overrides) if overrides else "{}"


# What makes a scenario the paper's design rather than the tuned one
# (fragments/paper_designs.yaml): kept over another study's gains block (the rigid truth's,
# which sets these too; its gains, K_mp 4000 for the multi-rate OSC, are the study's).
PAPER_DESIGN_FIELDS = {
    "osc": ("friction_compensation", "friction_velocity", "friction_compensation_scale",
            "deflection_compensation"),
    "multirate_osc": ("reference_mode", "integral_policy", "collocated_kd",
                      "collocated_ki", "feedforward_cutoff_hz", "friction_velocity",
                      "friction_compensation_scale", "improved_force_path",
                      "deflection_compensation"),
}


def IsPaperDesign(name: str) -> bool:
    """A scenario of the paper's own design (`<...>_paper<...>` names)."""
    return "_paper" in name or name.endswith("paper")


def PaperDesignOverrides(scenario, name: str) -> dict:
    """The paper design's own controller fields, and for the 8 kHz scenarios its rates
    (controller period, plant step, encoders, wrist sensor), as scenario_text."""
    from pa10_drake.common.jsonable import Jsonable

    c = scenario.controller
    fields = PAPER_DESIGN_FIELDS.get(c.kind, ())
    out: dict = {"controller": {f: Jsonable(dataclasses.asdict(getattr(c, f)))
                                if dataclasses.is_dataclass(getattr(c, f))
                                else Jsonable(getattr(c, f)) for f in fields}}
    if "8kHz" in name:
        r = scenario.robot
        out["controller"]["period"] = c.period
        out["robot"] = {"plant": {"time_step": r.plant.time_step},
                        "encoders": {"period": r.encoders.period},
                        "ft_sensor": {"period": r.ft_sensor.period}}
    return out


def OverridesFor(scenario, truth: str = "default", sanity: bool = False,
                 name: str = "") -> dict:
    """scenario_text for one run: the study's truth (and its gains), the motion window. A
    paper design (`IsPaperDesign(name)`) keeps what makes it the paper's over the study's
    gains (`PaperDesignOverrides`)."""
    kind = StudyKind(scenario.controller.kind)
    overrides: dict = TruthOverrides(truth, kind, sanity) if kind else {}
    if overrides and IsPaperDesign(name):
        overrides = DeepMerge(overrides, PaperDesignOverrides(scenario, name))
    tr = scenario.task_reference
    if scenario.controller.kind in ("osc", "multirate_osc") and not tr.force_enabled:
        overrides = DeepMerge(overrides, {"metrics": {"motion_start": float(tr.start_delay)}})
    return overrides


def _NotRun(key: str, message: str) -> dict:
    return {"run": key, "scenario": key, "status": "not_run", "message": message}


def LogEvidence(summary: dict, logs: dict) -> dict:
    """Numbers from the logs that say *where* an error comes from (added to the summary).

    - position_error_mm.whole_run_max: max over the whole run, start-up transient included;
    - position_peak: time of the max error in the metrics window, the reference speed there
      and the reference's peak speed (is the max at a start / stop / reversal?);
    - joint_speed_max_rad_s: peak |q̇| per joint (friction regime of each joint);
    - force_phases: force error RMS / std over the regulation window split into holding
      and moving (reference speed > 1 mm/s along the motion), the last 2 s, and the peak
      error's time;
    - first_contact_s, peak_contact_N, free_space_sensor_max_N: when the tool first really
      touched the wall, the largest contact force, and the largest sensor reading along
      the force direction before that touch (a false contact latch shows here).
    """
    out = {}
    t = logs.get("t")
    if t is None or len(t) < 2:
        return out
    if "true_state" in logs:
        out["joint_speed_max_rad_s"] = [float(x) for x in
                                        np.max(np.abs(logs["true_state"][:, 7:14]), axis=0)]
    pos = summary.get("position_error_mm")
    if isinstance(pos, dict) and "tip_position" in logs and "pose_desired" in logs:
        mask = np.where(logs["force_selection"][:, :3] > 0.5, 0.0, 1.0) \
            if "force_selection" in logs else 1.0
        e = np.linalg.norm((logs["pose_desired"][:, :3] - logs["tip_position"]) * mask, axis=1)
        pos = dict(pos, whole_run_max=float(np.max(e) * 1e3))
        start = float(summary.get("metrics_window_start_s") or 0.0)
        sel = t >= start
        if sel.any() and "velocity_desired" in logs:
            speed = np.linalg.norm(logs["velocity_desired"][:, :3], axis=1)
            k = np.flatnonzero(sel)[np.argmax(e[sel])]
            out["position_peak"] = {"t": float(t[k]), "speed_mm_s": float(speed[k] * 1e3),
                                    "reference_peak_speed_mm_s": float(np.max(speed) * 1e3)}
        out["position_error_mm"] = pos
    force = summary.get("force_error_N")
    window = force.get("window_s") if isinstance(force, dict) else None
    field = "contact_wrench" if "contact_wrench" in logs else "contact_force"
    if window and None not in window and field in logs and "force_desired" in logs:
        a, b = float(window[0]), float(window[1])
        sel = (t >= a) & (t <= b)
        if sel.any():
            fd = logs["force_desired"][:, :3]
            mag = np.linalg.norm(fd, axis=1)
            u = fd[np.argmax(mag)] / max(mag.max(), 1e-12)
            err = fd @ u - logs[field][:, :3] @ u
            if "velocity_desired" in logs:  # the PA10's tool-tip reference
                speed = np.linalg.norm(logs["velocity_desired"][:, :3], axis=1)
            elif "carrier_x_desired" in logs:  # the device's carrier set-point
                speed = np.abs(np.gradient(logs["carrier_x_desired"], t))
            else:
                speed = np.zeros(len(t))
            moving = speed > 1e-3
            phases = {}
            for name, m in (("holding", sel & ~moving), ("moving", sel & moving),
                            ("last_2s", sel & (t >= b - 2.0))):
                if m.sum() > 10:
                    phases[name] = {"rms": float(np.sqrt(np.mean(err[m] ** 2))),
                                    "std": float(np.std(err[m])),
                                    "s": float(m.sum() * (t[1] - t[0]))}
            k = np.flatnonzero(sel)[np.argmax(np.abs(err[sel]))]
            phases["peak"] = {"error": float(err[k]), "t": float(t[k])}
            out["force_phases"] = phases
        # Did the approach latch on a real touch? First true contact vs the latch time.
        touching = np.linalg.norm(logs[field][:, :3], axis=1) > 1e-3
        if touching.any():
            k0 = int(np.argmax(touching))
            out["first_contact_s"] = float(t[k0])
            out["peak_contact_N"] = float(np.max(np.linalg.norm(logs[field][:, :3], axis=1)))
            meas = "measured_wrench" if "measured_wrench" in logs else "measured_force"
            if meas in logs and k0 > 0:
                out["free_space_sensor_max_N"] = float(np.max(np.abs(logs[meas][:k0, :3] @ u)))
    return out


def RunExperiment(exp: Experiment, *, quick: bool, meshcat, out_dir: Path,
                  truth: str = "default") -> tuple[dict, dict]:
    """One scenario through `simulation.runner.Run` (the compliance device too); returns
    (summary, logs)."""
    from pa10_drake.scenario.scenario import LoadScenario, ScenarioNames
    from pa10_drake.simulation.runner import Run

    path = DIAGRAMS / f"{exp.file}.yaml"
    if not path.exists():
        return _NotRun(exp.key, f"{path.relative_to(REPO)} does not exist"), {}
    names = ScenarioNames(path)
    if exp.name not in names:
        what = (" (the Fig 9 baseline, pa10_drake/baselines/compliance_device/, is not wired to a "
                "scenario yet)" if exp.key == DEVICE_KEY else "")
        return _NotRun(exp.key, f"{path.relative_to(REPO)} has no scenario `{exp.name}`{what} "
                                f"(it has: {', '.join(names)})"), {}
    base = LoadScenario(filename=path, scenario_name=exp.name)
    overrides = OverridesFor(base, truth, sanity=exp.figure == "sanity", name=exp.name)
    text = _Text(overrides)
    scenario = LoadScenario(filename=path, scenario_name=exp.name, scenario_text=text)
    duration = min(exp.quick_duration, scenario.duration) if quick else scenario.duration
    result = Run(scenario=scenario, meshcat=meshcat, out_dir=out_dir, label=exp.key,
                 duration=duration)
    summary = dict(result.summary)
    summary.update(run=exp.key, figure=exp.figure, scenario_text=text, duration_s=duration)
    if isinstance(summary.get("position_error_mm"), dict):
        summary["metrics_window_start_s"] = scenario.metrics.motion_start
    summary.update(LogEvidence(summary, result.logs))
    return summary, result.logs


def TruthText(gains_text: str, truth: str = "default") -> tuple[str, list[str]]:
    """The study's truth in words, and any per-experiment deviation from it."""
    from pa10_drake.scenario.scenario import LoadScenario, ScenarioData, ScenarioNames

    file, name = TRUTH_REFERENCE
    ref = LoadScenario(filename=DIAGRAMS / f"{file}.yaml", scenario_name=name,
                       scenario_text=_Text(TruthOverrides(truth, "conventional")))
    description = reproduction_report.DescribeTruth(ref)
    ideal = []
    rates = []
    deviations = []
    for exp in EXPERIMENTS:
        path = DIAGRAMS / f"{exp.file}.yaml"
        if not path.exists() or exp.name not in ScenarioNames(path):
            continue
        s0 = LoadScenario(filename=path, scenario_name=exp.name)
        s = LoadScenario(filename=path, scenario_name=exp.name, scenario_text=_Text(
            OverridesFor(s0, truth, exp.figure == "sanity", exp.name)))
        diff = reproduction_report.TruthDifferences(ScenarioData(ref), ScenarioData(s))
        if not diff:
            continue
        if exp.figure == "sanity":
            ideal.append(f"`{exp.key}`: " + ", ".join(diff))
        elif "8kHz" in exp.name and all(_RateField(d) for d in diff):
            rates.append(f"`{exp.key}`: " + ", ".join(diff))
        else:
            deviations.append(f"`{exp.key}`: " + ", ".join(diff))
    notes = [
        f"Every experiment runs this truth (described from `{file}.yaml [{name}]`; the "
        "experiments differ only in start pose, wall placement, reference and controller). "
        + ("**Deviations found:** " + "; ".join(deviations) + "." if deviations else
           "Checked: no non-sanity scenario changes the truth, sensors, drive or identified "
           "model."),
    ]
    if ideal:
        notes.append("The two sanity rows (only) use the paper's *ideal* case: " +
                     "; ".join(ideal) + ".")
    if rates:
        notes.append("The 8 kHz rows (the paper's ref [15]) run the same truth sampled at "
                     "1.25e-4 s: " + "; ".join(rates) + ".")
    notes.append(gains_text)
    return description, notes


def _RateField(difference: str) -> bool:
    """A truth difference that is only a sampling rate (the 8 kHz rows)."""
    return difference.split(" = ")[0] in ("robot.plant.time_step", "robot.encoders.period",
                                          "robot.ft_sensor.period")


def Build(study: dict) -> tuple[list[dict], str]:
    """Claims and report.md text from a study record."""
    results = {s["run"]: s for s in study["runs"]}
    claims = claims_module.MakeClaims(results)
    for c in claims:
        c["truth"] = study.get("truth_name", "default")
    notes = list(study["notes"]) + [
        f"Command: `{study['command']}` ({'quick' if study['quick'] else 'full'} study), "
        f"started {study['started']}, {study['wall_s'] / 60:.1f} min wall time on "
        f"{study['cpu_count']} cores.",
        "Motion metrics are taken from the motion start (`task_reference.start_delay`) to the "
        "end of the run; the whole-run max with the start-up transient is kept as evidence. "
        "Force metrics are over the regulation window: contact + ramp + "
        "`metrics.force_settle_time` to the end; `rms_from_contact` is the tracking RMS from "
        "contact to the end (the approach's impact and the set-point ramp included).",
    ]
    text = reproduction_report.MakeReport(claims, study["figures"], study["truth"], notes=notes,
                             runs=study["runs"])
    return claims, text


def WriteOutputs(out: Path, study: dict) -> list[dict]:
    claims, text = Build(study)
    (out / "claims.json").write_text(json.dumps(Jsonable(claims), indent=2))
    (out / "report.md").write_text(text)
    return claims


def _SmallPng(src: Path, dst: Path) -> None:
    """A palette PNG under DOC_IMAGE_MAX_BYTES."""
    from PIL import Image

    im = Image.open(src).convert("RGB")
    width = min(im.width, 900)
    while True:
        small = im.resize((width, round(im.height * width / im.width)), Image.LANCZOS)
        small.quantize(colors=64).save(dst, optimize=True)
        if dst.stat().st_size < DOC_IMAGE_MAX_BYTES or width < 300:
            return
        width = int(width * 0.8)


DISCUSSION_BEGIN = "<!-- discussion: hand-written, kept when the page is regenerated -->"


DISCUSSION_END = "<!-- /discussion -->"


def ChangedSince(started: str) -> list[str]:
    """Scenario and library files modified after the study started (by mtime)."""
    t0 = datetime.datetime.fromisoformat(started).timestamp()
    files = sorted(DIAGRAMS.glob("*.yaml")) + sorted((REPO / "pa10_drake").rglob("*.py"))
    return [_Rel(f) for f in files if f.stat().st_mtime > t0 and f.name != "reproduction_report.py"]


def WriteDocs(out: Path, study: dict) -> Path:
    """docs/reproduction.md and docs/images/repro_*.png from a study.

    A block between DISCUSSION_BEGIN and DISCUSSION_END in the existing page is kept (placed
    after the claims table): the engineers' reading of the numbers.
    """
    truth = study.get("truth_name", "default")
    prefix = "repro_" if truth == "default" else f"repro_{truth}_"
    images = DOCS / "images"
    images.mkdir(parents=True, exist_ok=True)
    figures = {}
    for caption, name in study["figures"].items():
        dst = images / f"{prefix}{name}"
        if (out / name).exists():
            _SmallPng(out / name, dst)
        figures[caption] = f"images/{dst.name}"
    doc_study = dict(study, figures=figures)
    claims, text = Build(doc_study)
    path = DocsPage(truth)
    old = path.read_text() if path.exists() else ""
    discussion = ""
    if DISCUSSION_BEGIN in old and DISCUSSION_END in old:
        discussion = old[old.index(DISCUSSION_BEGIN):old.index(DISCUSSION_END)] + DISCUSSION_END
    head, _, rest = text.partition("\n")
    command = study["command"].replace(f" --out {study['out']}", "")
    regen = (
        "\n\nThis is the committed report of the full reproduction study "
        f"(run started {study['started']}, {study['wall_s'] / 60:.0f} min on "
        f"{study['cpu_count']} shared cores). Regenerate it with\n\n"
        f"```\n{command} --docs\n```\n\n"
        "(`--quick --out DIR` runs the shortened study the test uses; `--report-only --out DIR "
        "--docs` rebuilds this page and the figures from an existing study without "
        "simulating.) The run folders (summary, log, plots, Meshcat replay of every run) are "
        f"in `{_Rel(Path(study['out']))}` on the machine that ran it.")
    changed = ChangedSince(study["started"])
    if changed:
        regen += ("\n\n**Files changed after this run started** (the numbers below predate "
                  "them): " + ", ".join(f"`{c}`" for c in changed) + ".")
    regen += "\n"
    if truth == "default":
        other = DefaultOut("rigid") / "study.json"
        if other.exists():
            rigid_claims, _ = Build(json.loads(other.read_text()))
            side = ("\n## Both truths side by side\n\nThe same claims on the rigid truth "
                    f"(`{DefaultOut('rigid').relative_to(REPO)}`, its page "
                    "[reproduction_rigid.md](reproduction_rigid.md)) and on the default "
                    "flexible-drive truth (this page), each with the gains tuned on it.\n\n"
                    + reproduction_report.SideBySideTable({"default (flexible drives)": claims,
                                              "rigid": rigid_claims}) + "\n")
            marker = "\n## Figures"
            rest = rest.replace(marker, side + marker, 1) if marker in rest else rest + side
    if discussion:
        marker = "\n## Figures"
        rest = rest.replace(marker, "\n" + discussion + "\n" + marker, 1) \
            if marker in rest else rest + "\n" + discussion + "\n"
    path.write_text(head + regen + rest)
    return path


def DocsPage(truth: str) -> Path:
    """docs/reproduction.md for the default truth, docs/reproduction_<truth>.md otherwise."""
    return DOCS / ("reproduction.md" if truth == "default" else f"reproduction_{truth}.md")


def _Rel(path: Path | None) -> str:
    if path is None:
        return "none"
    path = Path(path).resolve()
    return str(path.relative_to(REPO)) if path.is_relative_to(REPO) else str(path)


_WORKER_MESHCAT = []  # a worker process's one Meshcat (replays), made at its first run


def _RunOne(key: str, quick: bool, out: str, truth: str, replay: bool) -> tuple[dict, dict]:
    """One experiment (by key) in a worker of the parallel study; a broken scenario gives
    its `_NotRun` record, as in the serial study."""
    exp = next(e for e in EXPERIMENTS if e.key == key)
    meshcat = None
    if replay:
        if not _WORKER_MESHCAT:
            from pydrake.geometry import Meshcat, MeshcatParams

            _WORKER_MESHCAT.append(Meshcat(MeshcatParams(port=0)))
        meshcat = _WORKER_MESHCAT[0]
    try:
        return RunExperiment(exp, quick=quick, meshcat=meshcat,
                             out_dir=Path(out) / "runs" / f"{exp.file}_{exp.name}", truth=truth)
    except Exception as e:
        s = _NotRun(exp.key, f"{type(e).__name__}: {e}")
        s["traceback"] = traceback.format_exc()
        return s, {}


def Cost(exp: Experiment, quick: bool) -> float:
    """A run's expected cost (its plant steps: duration / time step), to start the longest
    first when the study runs in parallel; 0 when its scenario does not load."""
    from pa10_drake.scenario.scenario import LoadScenario

    try:
        sc = LoadScenario(filename=DIAGRAMS / f"{exp.file}.yaml", scenario_name=exp.name)
        duration = min(exp.quick_duration, sc.duration) if quick else sc.duration
        return duration / sc.robot.plant.time_step
    except Exception:  # RunExperiment reports it
        return 0.0


def _Parallel(selected: list, workers: int, quick: bool, out: Path, truth: str,
              replay: bool, done) -> None:
    """The selected experiments on `workers` local Dask worker processes (the sweeps'
    runner, docs/sweeps.md), the longest first; `done(exp, summary, logs, seconds)` as each
    finishes. A signal ends the study: the workers are killed, the finished runs kept."""
    from dask.distributed import as_completed

    from pa10_drake.sweeps.cluster import _Client, _Close, _WarmUp

    order = sorted(selected, key=lambda e: -Cost(e, quick))
    client, cluster = _Client(workers, None)
    killed = False
    try:
        client.run(_WarmUp)
        t0 = time.perf_counter()
        futures = {client.submit(_RunOne, e.key, quick, str(out), truth, replay,
                                 key=f"study-{e.key}", pure=False): e for e in order}
        for fut in as_completed(futures):
            s, lg = fut.result()
            done(futures[fut], s, lg, s.get("wall_s") or time.perf_counter() - t0)
            interrupts.Check()
    except BaseException:
        killed = True
        raise
    finally:
        _Close(client, cluster, kill=killed)


def RunStudy(*, quick: bool, out: Path, meshcat=None, truth: str = "default",
             only: tuple[str, ...] = (), workers: int = 1, replay: bool | None = None) -> dict:
    """Runs the study on `truth` ("default" or "rigid"), writes every output; returns the
    study record. `workers` > 1: the runs in that many worker processes (each its own
    Meshcat for the replays when `replay`, default: `meshcat` given), the longest first;
    the results are the serial study's, in the table's order."""
    import os

    if truth not in TRUTHS:
        raise ValueError(f"truth: '{truth}'; valid: {', '.join(TRUTHS)}")
    if workers < 1:
        raise ValueError(f"workers: {workers}; must be >= 1")
    out.mkdir(parents=True, exist_ok=True)
    started = datetime.datetime.now().isoformat(timespec="seconds")
    gains_text = GainsText(truth)
    truth_text, notes = TruthText(gains_text, truth)
    summaries, logs = {}, {}
    wall0 = time.perf_counter()
    selected = [e for e in EXPERIMENTS if not only or any(o in e.key for o in only)]

    def Done(exp, s, lg, seconds):
        s.setdefault("run", exp.key)
        s.setdefault("figure", exp.figure)
        summaries[exp.key], logs[exp.key] = s, lg
        print(f"[{len(summaries):2d}/{len(selected)}] {exp.key:42s} {s['status']:12s} "
              f"{seconds:6.1f} s  {reproduction_report.Headline(s)}", flush=True)

    if workers > 1:
        _Parallel(selected, workers, quick, out, truth,
                  meshcat is not None if replay is None else replay, Done)
        summaries = {e.key: summaries[e.key] for e in selected if e.key in summaries}
    else:
        for exp in selected:
            run_dir = out / "runs" / f"{exp.file}_{exp.name}"
            t0 = time.perf_counter()
            try:
                s, lg = RunExperiment(exp, quick=quick, meshcat=meshcat, out_dir=run_dir,
                                      truth=truth)
            except Exception as e:  # one broken scenario must not hide the others' results
                s, lg = _NotRun(exp.key, f"{type(e).__name__}: {e}"), {}
                s["traceback"] = traceback.format_exc()
            Done(exp, s, lg, time.perf_counter() - t0)
            interrupts.Check()  # a signal stopped that run (results kept): the study ends here
    figures = MakeFigures(out, logs, summaries)
    study = {
        "command": "python scripts/reproduce_paper.py" + (" --quick" if quick else "")
                   + (f" --truth {truth}" if truth != "default" else "")
                   + (f" --out {out}" if out != DefaultOut(truth) else "")
                   + (f" --workers {workers}" if workers > 1 else ""),
        "workers": workers, "quick": quick, "started": started,
        "wall_s": time.perf_counter() - wall0,
        "cpu_count": os.cpu_count(), "out": str(out), "truth": truth_text,
        "truth_name": truth, "notes": notes, "gains": gains_text, "figures": figures,
        "runs": list(summaries.values()),
    }
    (out / "study.json").write_text(json.dumps(Jsonable(study), indent=2))
    WriteOutputs(out, study)
    return study
