#!/usr/bin/env python3
"""Reproduces every experiment of the paper's Section III and writes a claims report.

    python scripts/reproduce_paper.py                    # the reference study (~3 min)
    python scripts/reproduce_paper.py --truth rigid      # the same on the rigid truth
    python scripts/reproduce_paper.py --quick --out tmp  # shortened runs (a few minutes)
    python scripts/reproduce_paper.py --docs             # + docs/reproduction.md, docs/images/
    python scripts/reproduce_paper.py --workers 2        # the runs on 2 processes
    python scripts/reproduce_paper.py --report-only --out DIR [--docs]   # no simulation

Runs, under one default truth (stated at the top of the report):
Fig 3c (IJC vs computed torque), Fig 4 (line: conventional vs multi-rate), Fig 5 (star, low
and high speed, both controllers), Fig 6 (two null-space sinusoids, both controllers),
Fig 7 (1 N and 10 N, both controllers), Fig 9 (20 N while moving: multi-rate, conventional,
and the 1-DOF compliance device), and two sanity rows (Fig 4 with an exact model, no
friction and ideal sensors, both OSCs).

`--truth default` (the default) runs the scenario files as they are: the flexible-drive
truth and the gains tuned for it by scripts/tune.py (diagrams/fragments/tuned_gains.yaml).
`--truth rigid` runs the same experiments on the rigid truth
(diagrams/fragments/truth_rigid.yaml) with the gains tuned on it
(diagrams/fragments/gains_rigid.yaml); its default --out is results/reproduction_rigid.

Motion metrics are taken over the motion (from `task_reference.start_delay` to the end, via
`metrics.motion_start`); the whole-run max, with the start-up transient, is kept as evidence.

Writes into --out (default results/reproduction): `runs/<file>_<scenario>/` (each run's
summary.json, log.npz, plots, replay.html), `fig3c.png`, `fig4.png`, `fig5.png`,
`fig6.png`, `fig7.png`, `fig9.png`, `claims.json`, `report.md` and `study.json` (everything
the report is built from). Bad input (an --out that is a file, --report-only without a
study.json there): one line naming it, exit 2. One study owns --out at a time. SIGINT /
SIGTERM: the run in progress stops and keeps its results, the study ends there (exit 130 /
143; the finished runs are in runs/); with --workers the runs in progress are abandoned (the
workers killed) and the finished ones kept. --workers N: the runs on N local Dask worker
processes (the sweeps' runner), the longest first, each worker its own Meshcat for the
replays; the results are the serial study's.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.common import interrupts  # noqa: E402
from pa10_drake.common.config_check import ConfigError  # noqa: E402
from pa10_drake.common.jsonable import Jsonable  # noqa: E402


def main(argv=None) -> int:
    interrupts.Install()  # before the imports of pydrake and matplotlib: ends it at once
    from pa10_drake.paper.reproduction import TRUTHS, DefaultOut
    from pa10_drake.simulation.results_folder import ResultsFolder

    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="shortened runs (for the test)")
    parser.add_argument("--truth", default="default", choices=TRUTHS,
                        help="the study's truth and its gains (default: the scenario files')")
    parser.add_argument("--out", default=None,
                        help="results folder (default results/reproduction, or "
                             "results/reproduction_<truth>)")
    parser.add_argument("--only", nargs="*", default=(),
                        help="run only experiments whose key contains one of these strings")
    parser.add_argument("--docs", action="store_true",
                        help="also write docs/reproduction.md and docs/images/repro_*.png")
    parser.add_argument("--report-only", action="store_true",
                        help="rebuild claims.json / report.md from OUT/study.json, no runs")
    parser.add_argument("--no-meshcat", action="store_true", help="skip the replays")
    parser.add_argument("--workers", type=int, default=1,
                        help="run the experiments on N local worker processes, the longest "
                             "first (default 1: one after the other, one Meshcat)")
    args = parser.parse_args(argv)
    out = Path(args.out).resolve() if args.out else DefaultOut(args.truth)
    try:
        if args.workers < 1:
            raise ConfigError(f"--workers: {args.workers}; must be >= 1")
        if args.report_only:
            study = ReadStudy(out)
        ResultsFolder(out).Check()
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    import pa10_drake.paper.paper_figures  # noqa: F401  (every import before Arm)

    interrupts.Arm()  # from here a signal raises Interrupted, or stops the run in progress
    folder = ResultsFolder(out)
    try:
        folder.Acquire("reproduce_paper", clear=False)  # one study per folder
        return _Study(args, out, study if args.report_only else None)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except BaseException as e:
        cause = interrupts.Cause(e)
        if cause is None:
            raise
        print(f"\ninterrupted by {cause.name}: the finished runs are in {out / 'runs'}",
              file=sys.stderr, flush=True)
        return cause.exit_code
    finally:
        folder.Release()


def ReadStudy(out: Path) -> dict:
    """OUT/study.json for --report-only; ConfigError naming it when missing or unreadable."""
    path = out / "study.json"
    if not path.is_file():
        raise ConfigError(f"--report-only: {path}: no such file; run the study into "
                          f"{out} first (without --report-only)")
    try:
        study = json.loads(path.read_text())
        study["runs"], study["wall_s"]
    except (OSError, ValueError, TypeError, KeyError) as e:
        raise ConfigError(f"--report-only: {path}: not a study record ({e})") from None
    return study


def _Study(args, out: Path, study: dict | None) -> int:
    """The study (or, with --report-only, its record `study`) into `out`, then the report."""
    from pa10_drake.paper import reproduction_report
    from pa10_drake.paper.paper_figures import LoadLogs, MakeFigures
    from pa10_drake.paper.reproduction import LogEvidence, RunStudy, WriteDocs, WriteOutputs

    if args.report_only:
        logs = LoadLogs(out)
        for s in study["runs"]:
            s.update(LogEvidence(s, logs.get(s["run"], {})))
        study["figures"] = MakeFigures(out, logs, {s["run"]: s for s in study["runs"]})
        (out / "study.json").write_text(json.dumps(Jsonable(study), indent=2))
    else:
        meshcat = None
        if not args.no_meshcat and args.workers == 1:
            from pydrake.geometry import Meshcat, MeshcatParams

            meshcat = Meshcat(MeshcatParams(port=0))  # one, reused by every run (replays)
        study = RunStudy(quick=args.quick, out=out, meshcat=meshcat, truth=args.truth,
                         only=tuple(args.only), workers=args.workers,
                         replay=not args.no_meshcat)
    claims = WriteOutputs(out, study)
    if args.docs:
        print(f"wrote {WriteDocs(out, study)}")
    print(f"\n{'id':44s} {'measured':>12s}  holds")
    for c in claims:
        m = "—" if c["measured"] is None else f"{c['measured']:.4g} {c['unit']}".rstrip(" -")
        print(f"{c['id']:44s} {m:>12s}  {reproduction_report.HoldsText(c['holds']).strip('*')}")
    print(f"\nwrote {out / 'claims.json'}, {out / 'report.md'} ({study['wall_s'] / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    interrupts.Exit(main())
