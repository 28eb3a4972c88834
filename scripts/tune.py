#!/usr/bin/env python3
"""Robust tuning of the controllers over sampled truths (docs/tuning.md): for each controller of
the spec an Optuna study of its gains — the same sampler, budget, truths, objective (90th
percentile over the truths of Fig 4 RMS / P₀ + Fig 7 force std / F₀, or with --pareto both
percentiles as two objectives) and constraints (pa10_drake/tuning/tuning_search.py). A trial
runs its truths one at a time on the sweeps' Dask runner (local workers, or --scheduler of an
existing cluster) and the pruner stops the hopeless ones.

    python scripts/tune.py diagrams/tuning/tune.yaml --out results/tuning --write-fragment
    python scripts/tune.py diagrams/tuning/tune.yaml --out results/tuning --resume
    python scripts/tune.py diagrams/tuning/tune.yaml --pareto --out results/pareto --write-docs
    python scripts/tune.py diagrams/tuning/tune.yaml --pareto --out results/pareto --resume \
        --import-trials results/tuning   # the single-score study's trials join the front

Writes DIR/study.journal (the studies; --resume continues them, here or on another machine),
DIR/tuning.json (summary: trials run / pruned, wall time, what stopped each study; every
trial), DIR/tuned_gains.yaml, DIR/report.md, DIR/tuning_convergence.png (with --pareto
DIR/tuning_convergence_pareto.png and DIR/pareto.png); --write-fragment also copies
tuned_gains.yaml to diagrams/fragments/tuned_gains.yaml (the scenario files' controller
blocks inherit it), --write-docs the pictures to docs/images/. Bad input (the spec,
--candidates, --truths, --sampler, --controllers, --workers, --resume, --import-trials): one
line naming it, exit 2, before a cluster starts. SIGINT / SIGTERM: the workers are stopped,
the journal keeps every trial told (--resume continues), exit 130 / 143. One tuning owns
--out at a time.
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
DOC_IMAGES = REPO / "docs" / "images"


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
                        help="override search.candidates, the trial budget per controller")
    parser.add_argument("--truths", type=int, default=None, help="override truths.samples")
    parser.add_argument("--pareto", action="store_true",
                        help="two objectives (search.pareto): each controller's front")
    parser.add_argument("--sampler", default=None, help="override search.sampler (tpe, cmaes)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the studies of --out's study.journal")
    parser.add_argument("--import-trials", default=None, metavar="DIR[,DIR...]",
                        help="add the finished trials of earlier runs' studies of the same "
                             "problem (other samplers, the other mode) to these studies: "
                             "data for the front, the choice and the sampler, not counted "
                             "against the budget")
    parser.add_argument("--write-fragment", action="store_true",
                        help=f"copy the result to {FRAGMENT.relative_to(REPO)}")
    parser.add_argument("--write-docs", action="store_true",
                        help=f"copy the pictures to {DOC_IMAGES.relative_to(REPO)}/")
    args = parser.parse_args(argv)
    try:
        if args.workers is not None and args.workers < 1:
            raise ConfigError(f"--workers: {args.workers}; must be >= 1")
        if args.workers is not None and args.scheduler:
            raise ConfigError("--workers and --scheduler: give one (the cluster has its own)")
        spec = LoadTuneSpec(args.spec, candidates=args.candidates, truths=args.truths,
                            pareto=True if args.pareto else None, sampler=args.sampler)
        controllers = args.controllers.split(",") if args.controllers else None
        records = RunTuning(spec=spec, spec_path=args.spec, out_dir=Path(args.out),
                            workers=args.workers, scheduler=args.scheduler,
                            controllers=controllers, resume=args.resume,
                            import_from=args.import_trials.split(",") if args.import_trials
                            else None)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except BaseException as e:
        cause = interrupts.Cause(e)
        if cause is None:
            raise
        print(f"\ninterrupted by {cause.name}: {args.out}/study.journal holds every trial "
              f"told; --resume continues", file=sys.stderr, flush=True)
        return cause.exit_code
    for rec in records:
        values = ", ".join(f"{v:.4g}" for v in rec["winner_values"] or [])
        print(f"{rec['name']}: {rec['trials_run']} trials ({rec['pruned']} pruned, "
              f"{rec['infeasible']} infeasible; {rec['imported']} imported) in "
              f"{rec['wall_s'] / 60:.1f} min, stopped by "
              f"{rec['stopped_by']}; chosen trial {rec['winner']} ({values or 'none feasible'})")
    if args.write_fragment:
        shutil.copyfile(Path(args.out) / "tuned_gains.yaml", FRAGMENT)
        print(f"wrote {FRAGMENT}")
    if args.write_docs:
        for name in ("tuning_convergence.png", "tuning_convergence_pareto.png", "pareto.png"):
            if (Path(args.out) / name).exists():
                shutil.copyfile(Path(args.out) / name, DOC_IMAGES / name)
                print(f"wrote {DOC_IMAGES / name}")
    print(f"wrote {args.out}/study.journal, tuning.json, tuned_gains.yaml, report.md")
    return 0


if __name__ == "__main__":
    interrupts.Exit(main())
