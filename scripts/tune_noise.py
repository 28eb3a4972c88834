#!/usr/bin/env python3
"""The tuning objective's noise floor (pa10_drake/tuning/objective_noise.py, docs/tuning.md):
each controller's chosen trial of a finished tuning run re-run on the same truths with its
parameters nudged by 1, 2, … units in the last place, and the spread of its values.

    python scripts/tune_noise.py results/tuning --replicates 6 --workers 2

Reads DIR/tuning.json (the spec, each study's mode and chosen trial) and writes DIR/noise.json
(the record per controller) and DIR/noise.md (the table).

With --rechoose (a --pareto run): the choice on replicates instead. Each front's candidates
(its first --layers non-dominated layers, force p90 within --window × the rule's bound) run
--replicates times, each truth's metrics the median of the runs, and the spec's rule chooses on
those values; writes DIR/rechoice.json, rechoice.md, pareto_replicated.png and
tuned_gains_replicated.yaml (--write-fragment: also diagrams/fragments/tuned_gains.yaml).

    python scripts/tune_noise.py results/pareto --rechoose --replicates 3 --workers 2

Bad input (DIR, --replicates, --layers, --window, --controllers, --workers): one line naming
it, exit 2, before a cluster starts."""

from __future__ import annotations

import argparse
import json
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
FRAGMENT = REPO / "diagrams" / "fragments" / "tuned_gains.yaml"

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


def RechoiceTable(records: dict) -> str:
    """Per controller: each candidate's recorded and replicated values, the chosen ones."""
    L = []
    for name, r in records.items():
        win = r["winner"]
        now = "none usable" if win is None else f"trial {win} ({_V(r['winner_values'])})"
        L += [f"## {name}: {len(r['candidates'])} candidates × {r['replicates']} replicates "
              f"on {r['truths']} truths ({r['runs']} runs)", "",
              f"The study's choice: trial {r['recorded_winner']} "
              f"({_V(r['recorded_winner_values'])}); on replicates: "
              f"{now}.",
              "", "| trial | recorded P, F p90 | replicated P, F p90 | worst truth F spread | "
              "feasible every replicate | on the replicated front |", "|---|---|---|---|---|---|"]
        front = {t["number"] for t in r["front"]}
        for c in sorted(r["candidates"], key=lambda c: c["values"][0]):
            mark = " **(chosen)**" if c["number"] == win else ""
            spread = max((x for x in c["F_spread"] if x == x), default=float("nan"))
            L.append(f"| {c['number']}{mark} | {_V(c['recorded_values'])} | {_V(c['values'])} "
                     f"| {100 * spread:.0f} % | {c['feasible']} | {c['number'] in front} |")
        L.append("")
    from pa10_drake.tuning.tuning_report import _FrontsCompared

    return "\n".join(L + [line.replace("## The fronts compared", "## The replicated fronts "
                                        "compared") for line in _FrontsCompared(
                                            list(records.values()))])


def _V(values) -> str:
    return ", ".join(f"{v:.4g}" for v in values) if values else "none"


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
    parser.add_argument("--rechoose", action="store_true",
                        help="the choice on replicates of each front's candidates (module doc)")
    parser.add_argument("--layers", type=int, default=2,
                        help="--rechoose: non-dominated layers re-run (default 2)")
    parser.add_argument("--window", type=float, default=2.0,
                        help="--rechoose: candidates' force p90 up to this × the bound "
                             "(default 2)")
    parser.add_argument("--write-fragment", action="store_true",
                        help=f"--rechoose: copy the replicated choice to {FRAGMENT}")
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
        if args.rechoose and args.layers < 1:
            raise ConfigError(f"--layers: {args.layers}; at least 1 (the front)")
        if args.rechoose and not args.window > 0:
            raise ConfigError(f"--window: {args.window}; a positive multiple of the force "
                              f"bound")
        if args.write_fragment and not args.rechoose:
            raise ConfigError("--write-fragment: only with --rechoose (scripts/tune.py "
                              "--write-fragment writes the study's own choice)")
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
            if args.rechoose and rec["mode"] != "pareto":
                raise ConfigError(f"--rechoose: {name}'s study in {path} is "
                                  f"{rec['mode']}; it reads a front (tune.py --pareto)")
            if rec["winner"] is None:
                raise ConfigError(f"{name}: no chosen trial in {path} (none was usable)")
            win = rec["trials"][rec["winner"]]
            spec = LoadTuneSpec(spec_path, truths=len(win["truths"]),
                                pareto=rec["mode"] == "pareto" or None)
            ctrl = next(c for c in spec.controllers if c.name == name)
            jobs.append((name, rec, spec, ctrl, win["params"]))
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    from pa10_drake.sweeps.cluster import _Client, _Close, _WarmUp
    from pa10_drake.tuning.objective_noise import Replicate, ReplicatedChoice

    client, cluster = _Client(args.workers, None)
    out = {}
    try:
        client.run(_WarmUp)
        if args.rechoose:
            for name, rec, spec, ctrl, _ in jobs:
                print(f"{name}: the choice on {args.replicates} replicates", flush=True)
                out[name] = ReplicatedChoice(rec, spec, ctrl, args.replicates, client,
                                             args.layers, args.window)
                print(f"{name}: {len(out[name]['candidates'])} candidates; chosen trial "
                      f"{out[name]['winner']} ({_V(out[name]['winner_values'])}); the "
                      f"study's {rec['winner']}", flush=True)
            return _WriteRechoice(out, data, jobs[0][2], Path(args.dir), args.write_fragment)
        for name, rec, spec, ctrl, params in jobs:
            trial = rec["winner"]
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


def _WriteRechoice(out: dict, data: dict, spec, folder: Path, write_fragment: bool) -> int:
    """The choice on replicates' files (module docstring); `spec`: the study's (its objective
    labels the plot)."""
    from pa10_drake.tuning.tuning_report import ParetoPlot
    from pa10_drake.tuning.tuning_search import TunedFragment

    (folder / "rechoice.json").write_text(json.dumps(out, indent=1))
    table = RechoiceTable(out)
    (folder / "rechoice.md").write_text("# The choice on replicates (scripts/tune_noise.py "
                                        "--rechoose)\n\n" + table)
    ParetoPlot([{"name": n, "front": r["front"], "trials": r["candidates"],
                 "winner_values": r["winner_values"]} for n, r in out.items()], spec,
               folder / "pareto_replicated.png")
    chosen = ", ".join(f"{n} trial {r['winner']} ({_V(r['winner_values'])})"
                       for n, r in out.items())
    reps = next(iter(out.values()))["replicates"]
    head = "".join(f"# {line}\n" for line in textwrap.wrap(
        f"The choice on replicates (scripts/tune_noise.py DIR --rechoose, DIR = "
        f"{folder.name}; docs/tuning.md): each front's candidates run {reps} times, each "
        f"truth's metrics their median, the spec's rule on those values: {chosen}.", 92))
    text = head + TunedFragment(list(out.values()), data["spec"])
    (folder / "tuned_gains_replicated.yaml").write_text(text)
    print(table + f"wrote {folder}/rechoice.json, rechoice.md, pareto_replicated.png, "
          f"tuned_gains_replicated.yaml")
    if write_fragment:
        FRAGMENT.write_text(text)
        print(f"wrote {FRAGMENT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
