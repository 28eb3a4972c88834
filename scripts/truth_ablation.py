#!/usr/bin/env python3
"""Which effect of the truth limits which controller (docs/truth.md, the ablation table).

Both OSCs at their scenario gains on Fig 4 (line) and Fig 7 (1 N), from the rigid truth
(diagrams/fragments/truth_rigid.yaml) adding one effect at a time up to the default truth,
then one controller period of compute latency (pa10_drake/paper/ablation.py).

    python scripts/truth_ablation.py                      # results/truth_ablation/, ~10 min
    python scripts/truth_ablation.py --duration 2 --out /tmp/a   # shorter runs
    python scripts/truth_ablation.py --fig3c              # Fig 3c: one effect off at a time
                                                          # from the default truth, IJC and CT
    python scripts/truth_ablation.py --fig9               # Fig 9 (20 N while moving): the
                                                          # error by phase, band and joint,
                                                          # one effect off at a time
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.paper.ablation import RunAblation, RunFig3cAblation  # noqa: E402
from pa10_drake.paper.fig9_breakdown import RunFig9Breakdown  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(REPO / "results" / "truth_ablation"))
    parser.add_argument("--workers", type=int, default=2, help="parallel runs (default 2)")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated s per run (default: each scenario's own)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--fig3c", action="store_true",
                       help="Fig 3c's ablation instead (fig3c_ablation.json and .md)")
    which.add_argument("--fig9", action="store_true",
                       help="Fig 9's breakdown instead (fig9_breakdown.json and .md: "
                            "pa10_drake/paper/fig9_breakdown.py)")
    parser.add_argument("--force-gain-scale", type=float, default=1.0,
                        help="with --fig9: the OSCs' K_pf and K_if × this under every row "
                             "(default 1: the scenarios' own)")
    args = parser.parse_args(argv)
    if not (args.force_gain_scale > 0 and args.force_gain_scale < 1e3):
        parser.error(f"--force-gain-scale: {args.force_gain_scale}; must be in (0, 1000)")
    if args.force_gain_scale != 1.0 and not args.fig9:
        parser.error("--force-gain-scale: only with --fig9")
    if args.workers < 1:
        parser.error(f"--workers: {args.workers}; must be >= 1")
    if args.duration is not None and not args.duration > 0:
        parser.error(f"--duration: {args.duration}; must be > 0 s")
    run, name = ((RunFig3cAblation, "fig3c_ablation") if args.fig3c
                 else (RunFig9Breakdown, "fig9_breakdown") if args.fig9
                 else (RunAblation, "ablation"))
    extra = {"force_gain_scale": args.force_gain_scale} if args.fig9 else {}
    run(workers=args.workers, duration=args.duration, out=Path(args.out), **extra)
    print((Path(args.out) / f"{name}.md").read_text())
    print(f"wrote {args.out}/{name}.json and {name}.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
