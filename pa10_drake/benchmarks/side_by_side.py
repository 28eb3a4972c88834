"""The project side by side with the MuJoCo job (`mujoco_job.py`) in one session: rounds of
MuJoCo free → Fig 4 multi-rate → MuJoCo contact → Fig 7 1 N multi-rate, each a whole run, and
the ratios of their real-time factors (wall and process CPU) per round.

    mujoco: {"available", "version", "rounds", "free": {...}, "contact": {...},
             "project": {"fig4_line/multirate": {...}, "fig7_force/multirate_1N": {...}},
             "ratios": {"fig4_multirate": {"wall", "cpu", "per_round"}, "fig7_1N_multirate": ...}}

Without mujoco (`pip install -e ".[bench]"`) the section says so and nothing else runs.
"""

from __future__ import annotations

import os
import statistics

from pa10_drake.benchmarks.common import Load, Options, TimedRun, _Err

# Which project run stands beside which MuJoCo experiment
PAIRS = (("free", "fig4_multirate", "fig4_line", "multirate"),
         ("contact", "fig7_1N_multirate", "fig7_force", "multirate_1N"))
# Issue 25's targets: project RTF / MuJoCo RTF of the same run
RATIO_TARGETS = {"fig4_multirate": 0.5, "fig7_1N_multirate": 0.4}
# … and every paper experiment (not `*_ideal`) at least this × the MuJoCo free-motion RTF
EXPERIMENT_FRACTION = 0.4
NO_MUJOCO = ('mujoco is not installed: pip install -e ".[bench]" (or pip install mujoco) '
             "for the side-by-side section")


def _Median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else float("nan")


def SideBySide(opts: Options, log) -> dict:
    try:
        import mujoco
    except ImportError:
        log(NO_MUJOCO)
        return {"available": False, "note": NO_MUJOCO}
    from pa10_drake.benchmarks.mujoco_job import RunMujocoJob

    out = {"available": True, "version": mujoco.__version__, "rounds": opts.mujoco_rounds,
           "free": {"runs": []}, "contact": {"runs": []}, "project": {}, "ratios": {}}
    scenarios = {}
    for _, _, stem, name in PAIRS:
        scenario = Load(stem, name)
        duration = min(scenario.duration, opts.mujoco_project_cap)
        scenarios[name] = (scenario, duration)
        out["project"][f"{stem}/{name}"] = {"duration_s": duration, "runs": []}
        TimedRun(scenario, 0.01)  # untimed: numba's cache loaded (or compiled) before round 0
    cap = opts.mujoco_cap
    for r in range(opts.mujoco_rounds):
        for experiment, key, stem, name in PAIRS:
            try:
                mj = RunMujocoJob(experiment, duration=cap)
                mj.pop("config")
            except Exception as e:  # a broken job must not hide the project's figures
                mj = {"error": _Err(e)}
            mj["load_average"] = list(os.getloadavg())
            out[experiment]["runs"].append(mj)
            scenario, duration = scenarios[name]
            ours = TimedRun(scenario, duration)
            ours["load_average"] = list(os.getloadavg())
            out["project"][f"{stem}/{name}"]["runs"].append(ours)
            log(f"side by side round {r}: MuJoCo {experiment} RTF {mj.get('rtf', float('nan')):.2f}"
                f" (CPU {mj.get('cpu_rtf', float('nan')):.2f}), {stem}/{name} RTF "
                f"{ours['real_time_factor']:.2f} (CPU {ours['cpu_real_time_factor']:.2f})")
    for experiment, key, stem, name in PAIRS:
        mj_runs = out[experiment]["runs"]
        ours = out["project"][f"{stem}/{name}"]["runs"]
        for label, runs, wall, cpu in (("mujoco", mj_runs, "rtf", "cpu_rtf"),
                                       ("project", ours, "real_time_factor",
                                        "cpu_real_time_factor")):
            target = out[experiment] if label == "mujoco" else out["project"][f"{stem}/{name}"]
            target["rtf_median"] = _Median([x.get(wall) for x in runs])
            target["cpu_rtf_median"] = _Median([x.get(cpu) for x in runs])
        for tick in ("outer_tick_us", "inner_tick_us", "physics_us_per_step"):
            out[experiment][f"{tick}_median"] = _Median([x.get(tick) for x in mj_runs])
        per_round = [
            {"wall": o["real_time_factor"] / m["rtf"],
             "cpu": o["cpu_real_time_factor"] / m["cpu_rtf"]}
            for o, m in zip(ours, mj_runs) if "rtf" in m]
        out["ratios"][key] = {
            "wall": _Median([p["wall"] for p in per_round]),
            "cpu": _Median([p["cpu"] for p in per_round]),
            "per_round": per_round,
            "target": RATIO_TARGETS[key],
            "project": f"{stem}/{name}",
            "mujoco": experiment,
        }
    return out
