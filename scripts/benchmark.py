#!/usr/bin/env python3
"""Speed benchmark: real-time factors, per-tick costs, their floor, the rate sweep (the
measuring code is `pa10_drake/benchmarks/`).

    python scripts/benchmark.py --quick --out /tmp/bench    # every key, tiny runs (~1 min)
    python scripts/benchmark.py --out results/benchmark      # the full run (~20–30 min)

Writes DIR/benchmark.json and DIR/benchmarks.md (a markdown report; docs/benchmarks.md is
the committed copy of a full run). Sections (`--sections`, default all):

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

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
try:  # the installed (or PYTHONPATH-shadowed, for A/B runs of a patch) package first
    import pa10_drake  # noqa: F401
except ImportError:
    sys.path.insert(0, str(REPO))

from pa10_drake.benchmarks.run import SECTIONS, run  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="one short run per item: checks the structure, not the speed",
    )
    parser.add_argument(
        "--out",
        default=str(REPO / "results" / "benchmark"),
        help="folder for benchmark.json and benchmarks.md",
    )
    parser.add_argument(
        "--sections",
        default=",".join(SECTIONS),
        help=f"comma-separated subset of {','.join(SECTIONS)}",
    )
    args = parser.parse_args(argv)
    sections = tuple(s.strip() for s in args.sections.split(",") if s.strip())
    unknown = [s for s in sections if s not in SECTIONS]
    if unknown:
        print(
            f"error: --sections: unknown {unknown}; choose from {list(SECTIONS)}", file=sys.stderr
        )
        return 2
    run(quick=args.quick, out_dir=args.out, sections=sections)
    return 0


if __name__ == "__main__":
    sys.exit(main())
