#!/usr/bin/env python3
"""Sweep a scenario on Dask: stability maps and Monte-Carlo robustness (docs/sweeps.md).

    python scripts/sweep.py diagrams/sweeps/montecarlo.yaml --out results/sweeps/montecarlo
    python scripts/sweep.py SPEC.yaml --scheduler tcp://HOST:8786      # an existing cluster
    python scripts/sweep.py SPEC.yaml --out DIR --resume                # the missing cells

Writes DIR/results.csv, DIR/results.jsonl, DIR/sweep.json, the PNG figures and DIR/report.md
(default DIR: results/sweeps/<spec name>/). Bad input: one line naming it, exit 2, before any
work. SIGINT / SIGTERM: the workers are stopped, results.jsonl keeps every finished run
(--resume runs the rest), exit 130 / 143. One sweep owns DIR at a time.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.common import interrupts  # noqa: E402
from pa10_drake.common.config_check import ConfigError  # noqa: E402


def run(*, spec, out, workers=None, scheduler=None, resume=False, keep_runs=False,
        samples=None, duration=None, limit=None):
    from pa10_drake.sweeps.sweep_runner import RunSweep

    return RunSweep(spec_path=spec, out_dir=out, workers=workers, scheduler=scheduler,
                    resume=resume, keep_runs=keep_runs, samples=samples, duration=duration,
                    limit=limit)


def main(argv=None) -> int:
    interrupts.Install()  # a signal before the sweep takes its folder ends it at once
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("spec", help="a sweep spec (YAML), e.g. diagrams/sweeps/montecarlo.yaml")
    parser.add_argument("--out", default=None, help="results folder")
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes, one thread each (default: the cores)")
    parser.add_argument("--scheduler", default=None,
                        help="tcp://HOST:PORT of a cluster started with `dask scheduler`")
    parser.add_argument("--resume", action="store_true",
                        help="run only the cells missing from DIR/results.jsonl")
    parser.add_argument("--keep-runs", action="store_true",
                        help="keep every run's folder (summary, log, plots) in DIR/runs/")
    parser.add_argument("--samples", default=None,
                        help="override random.samples (e.g. a small first look); a whole "
                             "number (100, 1e3)")
    parser.add_argument("--duration", type=float, default=None,
                        help="override the spec's duration [s]")
    parser.add_argument("--limit", type=int, default=None,
                        help="run only the first N cells (finish later with --resume)")
    args = parser.parse_args(argv)

    spec = Path(args.spec)
    out = Path(args.out) if args.out else REPO / "results" / "sweeps" / spec.stem
    try:
        samples = None if args.samples is None else WholeNumber("--samples", args.samples)
        outcome = run(spec=spec, out=out, workers=args.workers, scheduler=args.scheduler,
                      resume=args.resume, keep_runs=args.keep_runs, samples=samples,
                      duration=args.duration, limit=args.limit)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except BaseException as e:
        cause = interrupts.Cause(e)
        if cause is None:
            raise
        print(f"\ninterrupted by {cause.name}: {out}/results.jsonl holds the finished runs; "
              f"--resume runs the rest", file=sys.stderr, flush=True)
        return cause.exit_code
    counts = Counter(r["status"] for r in outcome.rows)
    print(f"{spec}: {len(outcome.rows)} runs recorded ({outcome.ran} now) over "
          f"{outcome.total_cells} cells: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    if outcome.ran:
        print(f"ran {outcome.ran} runs in {outcome.run_s:.1f} s ({outcome.ran / outcome.run_s:.2f}"
              f" runs/s) after {outcome.start_s:.1f} s to start and warm the workers")
    print(f"results: {out}/results.csv, report: {out}/report.md")
    received = interrupts.Received()  # a signal that came as the last runs finished
    return received.exit_code if received else 0


def WholeNumber(option: str, text: str) -> int:
    """`text` as an integer ("100", "1e3"); ConfigError naming the option otherwise."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{option}: {text!r} is not a number") from None
    if not (value == value and abs(value) < 2**63 and value == int(value)):
        raise ConfigError(f"{option}: {text} is not a whole number")
    return int(value)


if __name__ == "__main__":
    interrupts.Exit(main())
