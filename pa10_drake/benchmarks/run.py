"""Speed benchmark (issue 7): real-time factors, per-tick costs, their floor, the rate sweep.

    python scripts/benchmark.py --quick --out /tmp/bench    # every key, tiny runs (~1 min)
    python scripts/benchmark.py --out results/benchmark      # the full run (~20–30 min)

Writes DIR/benchmark.json and DIR/benchmarks.md (a markdown report; docs/benchmarks.md is
the committed copy of a full run). Sections (`--sections`, default all):

- `truth` — the default truth robot alone (`MakeRobot`, flexible drives, friction, sensors)
  under constant gravity-holding torques, no controller: `{"rtf", "us_per_step",
  "plant_only_us_per_step"}` with its bare MultibodyPlant measured in the same run
  (`pa10_drake/benchmarks/truth.py`).
- `real_time_factor` — every PA10 scenario of the six paper-experiment files, default
  fidelity, simulated s / wall s of `simulation.runner.Run` (build excluded, Initialize included):
  median, min, max over `runs` runs, each of min(scenario duration, cap) simulated seconds.
- `tick_us` — µs per update of every sampled system, in the running diagram (class methods
  wrapped by `pa10_drake.benchmarks.instrument.InstrumentMethods` before the build; inclusive of the
  Python outputs its port evaluations trigger, with the exclusive `self_median` beside it)
  and isolated (the same system outside any diagram, inputs fixed to the values they had at
  the end of the in-diagram run, its unique periodic update evaluated many times with the
  context time toggled by 1 ns so nothing is cached). `tick_us_contact`: the same in Fig 7
  contact (full run only).
- `floor_us` — the bare pydrake / NumPy calls a tick cannot avoid, each timed alone
  ("cold": right after a fresh SetPositions/SetVelocities, so kinematics are recomputed).
- `rate_sweep` — the conventional OSC at 0.5–8 kHz and the multi-rate OSC at outer
  250/500/1000 Hz × inner 2/4 kHz on the Fig 4 move and the Fig 7 1 N regulation, default
  truth. Plant step = min(5e-4 s, fastest controller period); encoder and F/T periods =
  min(5e-4 s, fastest controller period); one control cell runs the default multi-rate OSC
  at the 8 kHz cell's plant step and sensors at 2 kHz.
- `profile` — where the time of one multi-rate Fig 4 run goes: exclusive time of every
  instrumented Python method per simulated ms (the accounting), and a sampling profile
  (pyinstrument if installed, else cProfile).

Timings are wall-clock (`time.perf_counter_ns`) on a shared machine: medians are robust,
p99 and RTF are not (`machine.load_average_*` records how busy it was).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
from dataclasses import asdict
from pathlib import Path

from pa10_drake.benchmarks.common import CodeState, FreezeScenarios, MachineInfo, MakeOptions, _Err
from pa10_drake.benchmarks.profile import Profile
from pa10_drake.benchmarks.rate_sweep import RateSweep
from pa10_drake.benchmarks.realtime import Ablation, RealTimeFactors
from pa10_drake.benchmarks.report import Conclusions, Markdown
from pa10_drake.benchmarks.ticks import FloorCosts, TickCosts
from pa10_drake.benchmarks.truth import TruthRobotCost
from pa10_drake.common.jsonable import Jsonable

SECTIONS = ("truth", "floor", "ticks", "ablation", "rtf", "sweep", "profile")


def run(
    *,
    quick: bool = False,
    out_dir: str | Path | None = None,
    sections: tuple[str, ...] = SECTIONS,
    verbose: bool = True,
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
    timings = {}
    if "truth" in sections:
        t0 = time.perf_counter()
        try:
            data["truth"] = TruthRobotCost(duration=0.5 if quick else 2.0,
                                           repeats=1 if quick else 3)
        except Exception as e:
            data["truth"] = {"error": _Err(e)}
        timings["truth"] = time.perf_counter() - t0
        log(f"truth done ({timings['truth']:.0f} s)")
    if "floor" in sections:
        t0 = time.perf_counter()
        data["floor_us"] = FloorCosts(opts)
        timings["floor"] = time.perf_counter() - t0
        log(f"floor done ({timings['floor']:.0f} s)")
    if "ticks" in sections:
        t0 = time.perf_counter()
        ticks = TickCosts(opts, log)
        data["tick_us"] = ticks["tick_us"]
        data["tick_us_contact"] = ticks["tick_us_contact"]
        data["profile"]["accounting"] = ticks["accounting"]
        timings["ticks"] = time.perf_counter() - t0
    if "ablation" in sections:
        t0 = time.perf_counter()
        data["ablation"] = Ablation(opts, log)
        timings["ablation"] = time.perf_counter() - t0
    if "rtf" in sections:
        t0 = time.perf_counter()
        data["real_time_factor"] = RealTimeFactors(opts, log)
        timings["rtf"] = time.perf_counter() - t0
    if "sweep" in sections:
        t0 = time.perf_counter()
        data["rate_sweep"] = RateSweep(opts, log)
        timings["sweep"] = time.perf_counter() - t0
    if "profile" in sections:
        t0 = time.perf_counter()
        try:
            data["profile"].update(Profile(opts, log))
        except Exception as e:
            data["profile"]["error"] = _Err(e)
        timings["profile"] = time.perf_counter() - t0
    data["machine"]["load_average_end"] = list(os.getloadavg())
    data["settings"]["section_wall_s"] = timings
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
