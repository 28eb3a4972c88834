#!/usr/bin/env python3
"""The tuning objective's noise floor (pa10_drake/tuning/objective_noise.py, docs/tuning.md):
each controller's chosen trial of a finished tuning run re-run on the same truths with its
parameters nudged by 1, 2, … units in the last place, and the spread of its values.

    python scripts/tune_noise.py results/tuning --replicates 6 --workers 2

Reads DIR/tuning.json (the spec, each study's mode and chosen trial) and writes DIR/noise.json
(the record per controller) and DIR/noise.md (the table). Bad input (DIR, --replicates,
--controllers, --workers): one line naming it, exit 2, before a cluster starts."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.common.config_check import ConfigError  # noqa: E402


def Table(records: dict) -> str:
    L = ["| controller | replicates × truths | P p90 [mm] min–max (spread) | "
         "F p90 [N] min–max (spread) | J p90 min–max (spread) | worst truth P / F spread | "
         "all feasible |", "|---|---|---|---|---|---|---|"]
    for name, r in records.items():
        def S(s, f="{:.4g}"):
            return f"{f.format(s['min'])}–{f.format(s['max'])} ({100 * s['spread']:.1f} %)"
        wp = max(t["P"]["spread"] for t in r["per_truth"])
        wf = max(t["F"]["spread"] for t in r["per_truth"])
        L.append(f"| {name} (trial {r['trial']}) | {r['replicates']} × {r['truths']} | "
                 f"{S(r['p90_P'])} | {S(r['p90_F'])} | {S(r['p90_J'])} | "
                 f"{100 * wp:.1f} % / {100 * wf:.1f} % | {all(r['feasible'])} |")
    return "\n".join(L) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", help="the --out folder of a finished scripts/tune.py run")
    parser.add_argument("--replicates", type=int, default=6,
                        help="runs of each chosen trial (default 6; at least 2)")
    parser.add_argument("--controllers", default=None,
                        help="comma-separated controller names (default: all in tuning.json)")
    parser.add_argument("--workers", type=int, default=None,
                        help="local Dask worker processes (default: the core count)")
    args = parser.parse_args(argv)
    from pa10_drake.tuning.tuning_spec import LoadTuneSpec

    try:
        path = Path(args.dir) / "tuning.json"
        if not path.is_file():
            raise ConfigError(f"dir: {path}: no such file (the --out folder of a finished "
                              f"scripts/tune.py run)")
        if args.replicates < 2:
            raise ConfigError(f"--replicates: {args.replicates}; at least 2 give a spread")
        if args.workers is not None and args.workers < 1:
            raise ConfigError(f"--workers: {args.workers}; must be >= 1")
        data = json.loads(path.read_text())
        records = {r["name"]: r for r in data["controllers"]}
        chosen = args.controllers.split(",") if args.controllers else list(records)
        unknown = set(chosen) - set(records)
        if unknown:
            raise ConfigError(f"--controllers: {', '.join(sorted(unknown))} not in {path} "
                              f"({', '.join(records)})")
        spec_path = Path(data["spec"])
        spec_path = spec_path if spec_path.is_absolute() else REPO / spec_path
        jobs = []
        for name in chosen:
            rec = records[name]
            if rec["winner"] is None:
                raise ConfigError(f"{name}: no chosen trial in {path} (none was usable)")
            win = rec["trials"][rec["winner"]]
            spec = LoadTuneSpec(spec_path, truths=len(win["truths"]),
                                pareto=rec["mode"] == "pareto" or None)
            ctrl = next(c for c in spec.controllers if c.name == name)
            jobs.append((name, rec["winner"], spec, ctrl, win["params"]))
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    from pa10_drake.sweeps.sweep_runner import _Client, _Close, _WarmUp
    from pa10_drake.tuning.objective_noise import Replicate

    client, cluster = _Client(args.workers, None)
    out = {}
    try:
        client.run(_WarmUp)
        for name, trial, spec, ctrl, params in jobs:
            print(f"{name}: trial {trial}, {args.replicates} replicates on "
                  f"{spec.truths.samples} truths", flush=True)
            out[name] = dict(Replicate(spec, ctrl, params, args.replicates, client),
                             trial=trial)
    finally:
        _Close(client, cluster)
    (Path(args.dir) / "noise.json").write_text(json.dumps(out, indent=1))
    table = Table(out)
    (Path(args.dir) / "noise.md").write_text(table)
    print(table + f"wrote {args.dir}/noise.json, noise.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
