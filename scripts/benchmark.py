#!/usr/bin/env python3
"""Speed benchmark: the project side by side with the MuJoCo job, tick costs, real-time
factors, the study's and Monte-Carlo's times, the tuning's throughput (the sections and the
keys of benchmark.json: `pa10_drake/benchmarks/run.py`).

    python scripts/benchmark.py --quick --out /tmp/bench    # every key, tiny runs
    python scripts/benchmark.py --out results/benchmark      # the full run
    python scripts/benchmark.py --sections mujoco,ticks      # a subset

Writes DIR/benchmark.json and DIR/benchmarks.md. The `mujoco` section needs mujoco
(`pip install -e ".[bench]"`); without it the section says so.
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

from pa10_drake.benchmarks.batch_jobs import BEFORE_COMMIT  # noqa: E402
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
    parser.add_argument(
        "--before",
        default=BEFORE_COMMIT,
        help="the commit the throughput block measures as 'before' (git archive of this "
        f"repository; default {BEFORE_COMMIT})",
    )
    args = parser.parse_args(argv)
    sections = tuple(s.strip() for s in args.sections.split(",") if s.strip())
    unknown = [s for s in sections if s not in SECTIONS]
    if unknown:
        print(
            f"error: --sections: unknown {unknown}; choose from {list(SECTIONS)}", file=sys.stderr
        )
        return 2
    run(quick=args.quick, out_dir=args.out, sections=sections, before=args.before)
    return 0


if __name__ == "__main__":
    sys.exit(main())
