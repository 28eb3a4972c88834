#!/usr/bin/env python3
"""Robust tuning of the controllers over sampled truths (docs/tuning.md): for each controller of
the spec a two-stage search of its gains — Latin-hypercube candidates on a few truths, the best
on all — by the same objective (90th percentile over the truths of Fig 4 RMS / P₀ + Fig 7
force std / F₀), constraints and budget (pa10_drake/tuning/tuning_search.py). Runs on the sweeps'
Dask runner (local workers, or --scheduler of an existing cluster).

    python scripts/tune.py diagrams/tuning/tune.yaml --out results/tuning --write-fragment
    python scripts/tune.py diagrams/tuning/tune.yaml --controllers conventional --out DIR

Writes DIR/tuning.json (every candidate, run and score), DIR/tuned_gains.yaml, DIR/report.md
and DIR/objective_<controller>.png; --write-fragment also copies tuned_gains.yaml to
diagrams/fragments/tuned_gains.yaml (the scenario files' controller blocks inherit it).
Bad input (the spec, --candidates, --truths, --controllers, --workers): one line naming it,
exit 2, before a cluster starts. SIGINT / SIGTERM: the workers are stopped, tuning.json keeps
the controllers already done, exit 130 / 143. One tuning owns --out at a time.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.common import interrupts  # noqa: E402
from pa10_drake.common.config_check import ConfigError  # noqa: E402

FRAGMENT = REPO / "diagrams" / "fragments" / "tuned_gains.yaml"


def main(argv=None) -> int:
    interrupts.Install()  # before the imports of pydrake and dask: a signal ends it at once
    from pa10_drake.tuning.tuning_search import RunTuning
    from pa10_drake.tuning.tuning_spec import LoadTuneSpec

    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("spec", help="a tuning spec (YAML), e.g. diagrams/tuning/tune.yaml")
    parser.add_argument("--out", default=str(REPO / "results" / "tuning"), help="results folder")
    parser.add_argument("--workers", type=int, default=None,
                        help="local Dask worker processes (default: the core count)")
    parser.add_argument("--scheduler", default=None, help="tcp://HOST:PORT of a Dask cluster")
    parser.add_argument("--controllers", default=None,
                        help="comma-separated controller names of the spec (default: all)")
    parser.add_argument("--candidates", type=int, default=None,
                        help="override search.candidates (a quick look)")
    parser.add_argument("--truths", type=int, default=None,
                        help="override truths.samples (and cap stage1_truths)")
    parser.add_argument("--write-fragment", action="store_true",
                        help=f"copy the result to {FRAGMENT.relative_to(REPO)}")
    args = parser.parse_args(argv)
    try:
        if args.workers is not None and args.workers < 1:
            raise ConfigError(f"--workers: {args.workers}; must be >= 1")
        if args.workers is not None and args.scheduler:
            raise ConfigError("--workers and --scheduler: give one (the cluster has its own)")
        spec = LoadTuneSpec(args.spec, candidates=args.candidates, truths=args.truths)
        controllers = args.controllers.split(",") if args.controllers else None
        records = RunTuning(spec=spec, spec_path=args.spec, out_dir=Path(args.out),
                            workers=args.workers, scheduler=args.scheduler,
                            controllers=controllers)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except BaseException as e:
        cause = interrupts.Cause(e)
        if cause is None:
            raise
        print(f"\ninterrupted by {cause.name}: {args.out}/tuning.json holds the controllers "
              f"already tuned", file=sys.stderr, flush=True)
        return cause.exit_code
    for rec in records:
        w = rec["winner_score"]
        print(f"{rec['name']}: winner candidate {rec['winner']}, score {w['score']:.3g} "
              f"(median J {w['median']:.3g}) over {w['truths']} truths; {rec['runs']} runs in "
              f"{rec['wall_s'] / 60:.1f} min")
    if args.write_fragment:
        shutil.copyfile(Path(args.out) / "tuned_gains.yaml", FRAGMENT)
        print(f"wrote {FRAGMENT}")
    print(f"wrote {args.out}/tuning.json, tuned_gains.yaml, report.md")
    return 0


if __name__ == "__main__":
    interrupts.Exit(main())
