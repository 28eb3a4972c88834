"""Speed benchmark (issues 7, 16, 25): the project side by side with the MuJoCo job, per-tick
costs, real-time factors, the batch jobs' times, the tuning's throughput, the rate sweep.

    python scripts/benchmark.py --quick --out /tmp/bench    # every key, tiny runs (~2 min)
    python scripts/benchmark.py --out results/benchmark      # the full run (docs/benchmarks.md)

Writes DIR/benchmark.json and DIR/benchmarks.md (a markdown report; docs/benchmarks.md keeps
the reading of a full run). Sections (`--sections`, default all, in this order):

- `truth` — the default truth robot alone (`MakeRobot`: flexible drives, friction, sensors)
  under constant gravity-holding torques, no controller, and its bare MultibodyPlant
  (`truth.py`): `{"rtf", "us_per_step", "plant_only_us_per_step"}`; under `contact` the
  same pressed 10 N against the wall (`TruthRobotContactCost`), the floor under every
  contact run, and `conclusions.floor` the MuJoCo ratios it allows.
- `mujoco` — rounds of the MuJoCo job (`mujoco_job.py`, free and contact) alternated with the
  project's Fig 4 multi-rate and Fig 7 1 N multi-rate runs; their RTFs (wall, CPU) and ratios
  (`side_by_side.py`); without mujoco (`pip install -e ".[bench]"`) a note says so.
- `ticks` (`tick_us`, `tick_us_contact`, `profile.accounting`) — µs per update of every
  sampled system in the running diagram (`instrument.InstrumentMethods`: inclusive, with the
  exclusive `self_median`) and isolated (the system alone, inputs fixed from the run), and
  the instrumented accounting of one multi-rate Fig 4 run per simulated ms (`ticks.py`).
- `rtf` (`real_time_factor`) — every PA10 scenario of the six paper-experiment files:
  simulated s / wall s and / CPU s, build excluded, Initialize included (`realtime.py`).
- `study`, `montecarlo`, `throughput` — `scripts/reproduce_paper.py` and the Monte-Carlo
  sweep (192 runs, 2 workers) timed as a user runs them, and the tuning's pairs per hour on 2
  workers for this code and for `--before COMMIT` (`batch_jobs.py`).
- `floor` (`floor_us`) — the bare pydrake / NumPy calls a tick cannot avoid.
- `ablation` — the multi-rate Fig 4 run with one part of the truth removed.
- `levers` — the contact model (point vs hydroelastic-with-fallback), its approximation
  (similar vs lagged) and the logging period on Fig 7 1 N / Fig 4 multi-rate: CPU time and
  the force / position metrics of each (`levers.py`).
- `sweep` (`rate_sweep`) — the conventional OSC at 0.5–8 kHz and the multi-rate OSC at outer
  250/500/1000 Hz × inner 2/4 kHz on Fig 4 and Fig 7 (`rate_sweep.py`).
- `profile` — a sampling profile of one multi-rate Fig 4 run (pyinstrument if installed,
  else cProfile; `profile.py`).

`conclusions.targets` judges issue 25's targets (CPU figures; wall beside them), and
`machine` / `settings.section_load_average` record the machine and how busy it was.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from dataclasses import asdict
from pathlib import Path

from pa10_drake.benchmarks.batch_jobs import BEFORE_COMMIT, MonteCarlo, Study, Throughput
from pa10_drake.benchmarks.common import CodeState, FreezeScenarios, MachineInfo, MakeOptions, _Err
from pa10_drake.benchmarks.levers import Levers
from pa10_drake.benchmarks.profile import Profile
from pa10_drake.benchmarks.rate_sweep import RateSweep
from pa10_drake.benchmarks.realtime import Ablation, RealTimeFactors
from pa10_drake.benchmarks.report import Conclusions, Markdown
from pa10_drake.benchmarks.side_by_side import SideBySide
from pa10_drake.benchmarks.ticks import FloorCosts, TickCosts
from pa10_drake.benchmarks.truth import TruthRobotContactCost, TruthRobotCost
from pa10_drake.common.jsonable import Jsonable

SECTIONS = ("truth", "mujoco", "ticks", "rtf", "study", "montecarlo", "throughput", "floor",
            "ablation", "levers", "sweep", "profile")


def run(
    *,
    quick: bool = False,
    out_dir: str | Path | None = None,
    sections: tuple[str, ...] = SECTIONS,
    verbose: bool = True,
    before: str = BEFORE_COMMIT,
) -> dict:
    """Runs the benchmark sections and returns the data (and writes it when out_dir)."""

    def log(msg: str) -> None:
        if verbose:
            print(msg, file=sys.stderr, flush=True)

    opts = MakeOptions(quick)
    t_start = time.perf_counter()
    frozen = FreezeScenarios()
    data = {
        "machine": MachineInfo(),
        "code": CodeState(),
        "settings": asdict(opts),
        "real_time_factor": {},
        "tick_us": {},
        "tick_us_contact": {},
        "floor_us": {},
        "rate_sweep": [],
        "profile": {},
    }
    data["settings"]["sections"] = list(sections)
    data["instrument"] = {
        "clock": "time.perf_counter_ns (wall)",
        "isolated": "EvalUniquePeriodicDiscreteUpdate on a standalone "
        "context, time toggled by 1 ns per call",
    }
    timings, loads = {}, {}

    def Section(name: str, work) -> None:
        if name not in sections:
            return
        loads[name] = list(os.getloadavg())
        t0 = time.perf_counter()
        work()
        timings[name] = time.perf_counter() - t0
        log(f"{name} done ({timings[name]:.0f} s)")

    def Truth():
        try:
            data["truth"] = TruthRobotCost(duration=0.5 if quick else 2.0,
                                           repeats=1 if quick else 3)
            data["truth"]["contact"] = TruthRobotContactCost(duration=0.2 if quick else 1.0,
                                                             repeats=1 if quick else 3)
        except Exception as e:
            data["truth"] = {"error": _Err(e)}

    def Ticks():
        ticks = TickCosts(opts, log)
        data["tick_us"] = ticks["tick_us"]
        data["tick_us_contact"] = ticks["tick_us_contact"]
        data["profile"]["accounting"] = ticks["accounting"]

    def Profiled():
        try:
            data["profile"].update(Profile(opts, log))
        except Exception as e:
            data["profile"]["error"] = _Err(e)

    def Set(key, fn):
        return lambda: data.__setitem__(key, fn())

    Section("truth", Truth)
    Section("mujoco", Set("mujoco", lambda: SideBySide(opts, log)))
    Section("ticks", Ticks)
    Section("rtf", Set("real_time_factor", lambda: RealTimeFactors(opts, log)))
    Section("study", Set("study", lambda: Study(opts, log)))
    Section("montecarlo", Set("montecarlo", lambda: MonteCarlo(opts, log)))
    Section("throughput", Set("throughput", lambda: Throughput(opts, log, before)))
    Section("floor", Set("floor_us", lambda: FloorCosts(opts)))
    Section("ablation", Set("ablation", lambda: Ablation(opts, log)))
    Section("levers", Set("levers", lambda: Levers(opts, log)))
    Section("sweep", Set("rate_sweep", lambda: RateSweep(opts, log)))
    Section("profile", Profiled)
    data["machine"]["load_average_end"] = list(os.getloadavg())
    data["settings"]["section_wall_s"] = timings
    data["settings"]["section_load_average"] = loads
    data["settings"]["total_wall_s"] = time.perf_counter() - t_start
    data["conclusions"] = Conclusions(data)
    shutil.rmtree(frozen, ignore_errors=True)
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        text = data.get("profile", {}).pop("text", None)
        if text:
            (out / "profile.txt").write_text(text)
        (out / "benchmark.json").write_text(json.dumps(Jsonable(data), indent=2))
        (out / "benchmarks.md").write_text(Markdown(data))
        log(
            f"wrote {out / 'benchmark.json'} and {out / 'benchmarks.md'} "
            f"({data['settings']['total_wall_s']:.0f} s)"
        )
    return data
