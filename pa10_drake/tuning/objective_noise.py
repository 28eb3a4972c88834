"""The tuning objective's noise floor: one trial re-run with its parameters nudged by round-off
(`scripts/tune_noise.py`, docs/tuning.md "The objective's noise").

A run is deterministic, but not smooth in its parameters: friction's stick–slip and the
encoders' quantisation make a round-off-sized change of a gain grow into a different run
(docs/benchmarks.md "Behaviour": a 1e-11 N·m difference flips an encoder count). Replicate r
of a trial runs it on the study's truths with every float parameter moved r units in the last
place (`Nudged`; the choices unchanged), so the replicates differ by nothing a design could
mean. The spread of their values

    spread = (max − min) / median      over the replicates

is the smallest difference between two trials' values that is not noise: a stopping rule's
`improvement` below it stops on noise, and two trials closer than it are a tie.

`Replicate` returns, for the trial's study mode and both others, the spread of the 90th
percentiles over the truths (P: Fig 4 RMS, F: Fig 7 std, J = P/P₀ + F/F₀), each truth's P and F
spread, and whether every replicate was feasible.

**The choice on replicates** (`ReplicatedChoice`, `tune_noise.py --rechoose`). A front read off
single runs keeps the trials whose force draw was lucky: the shipped points of session 4 were
the lowest of their six replicates. So the candidates — the usable, admissible trials of a
Pareto study's first `layers` non-dominated layers whose force p90 is within `window` × the
rule's bound — are each run R times (replicate 0 is the study's own run, read from its record;
1 … R−1 nudged as above), and judged on

    P̃_k = median_r P_k,r      F̃_k = median_r F_k,r      (each truth k)
    values = (p90_k P̃_k, p90_k F̃_k)

feasible only if every replicate is (the constraints: the worst replicate's). The front of
these values and the spec's rule (the lowest position p90 with force p90 ≤ the bound) give the
replicated choice: the same rule as the study's, on values whose noise is a median's, not a
draw's.
"""

from __future__ import annotations

import math
from collections import defaultdict
from types import SimpleNamespace

import numpy as np

from pa10_drake.tuning.tuning_search import (
    CELL,
    CandidateValues,
    ConstraintValues,
    Feasible,
    Front,
    Problem,
    TruthResult,
    Values,
    Winner,
    _Broadcast,
    _Metrics,
    _Quiet,
)


def Nudged(params: dict, k: int) -> dict:
    """`params` with every float moved k units in the last place toward +inf (k = 0: the
    same); strings (choices) unchanged."""
    out = {}
    for name, v in params.items():
        if isinstance(v, float):
            for _ in range(k):
                v = float(np.nextafter(v, math.inf))
        out[name] = v
    return out


def Spread(values) -> dict:
    """min, median, max and (max − min) / median of finite values (nan if none)."""
    xs = np.array([v for v in values if v is not None and math.isfinite(v)], float)
    if xs.size == 0:
        return {"min": math.nan, "median": math.nan, "max": math.nan, "spread": math.nan}
    med = float(np.median(xs))
    return {"min": float(xs.min()), "median": med, "max": float(xs.max()),
            "spread": float((xs.max() - xs.min()) / med) if med else math.nan}


def _Runs(problem: Problem, spec, ctrl, jobs: list[dict], client, run=None) -> list[list]:
    """Each job (`params`, nudge `k`) run on the spec's truths on the sweeps' Dask runner; per
    job, the truths' `TruthResult`s."""
    from pa10_drake.sweeps.sweep_runner import Execute

    truths = list(range(spec.truths.samples))
    tasks = []
    for j, job in enumerate(jobs):
        tasks += problem.Tasks(j, CandidateValues(ctrl, Nudged(job["params"], job["k"])),
                               truths, _Metrics(spec))
    rows = defaultdict(list)
    Execute(tasks, client, lambda row: rows[(row["cell"] // CELL,
                                             row["columns"]["truth"])].append(row), _Quiet(),
            run=run)
    return [[TruthResult(rows[(j, k)], spec, ctrl) for k in truths] for j in range(len(jobs))]


def Replicate(spec, ctrl, params: dict, replicates: int, client, run=None) -> dict:
    """Runs `params` `replicates` times on the spec's truths (replicate r: `Nudged(params,
    r)`) on the sweeps' Dask runner; returns the record of the module docstring."""
    if replicates < 2:
        raise ValueError(f"replicates: {replicates}; at least 2 give a spread")
    truths = list(range(spec.truths.samples))
    per = _Runs(Problem(spec, ctrl), spec, ctrl,
                [{"params": params, "k": r} for r in range(replicates)], client, run)
    q, o = spec.objective.percentile, spec.objective

    def P90(key, res):
        xs = [x[key] for x in res if x[key] is not None]
        return float(np.percentile(xs, q)) if xs else math.nan

    return {
        "replicates": replicates, "truths": len(truths), "parameters": params,
        "p90_P": Spread([P90("P", res) for res in per]),
        "p90_F": Spread([P90("F", res) for res in per]),
        "p90_J": Spread([P90("J", res) for res in per]),
        "scales": [o.position_scale, o.force_scale],
        "per_truth": [{"P": Spread([per[r][k]["P"] for r in range(replicates)]),
                       "F": Spread([per[r][k]["F"] for r in range(replicates)])}
                      for k in truths],
        "feasible": [Feasible(ConstraintValues(res, spec)) for res in per],
    }


def Layers(rows: list[dict], count: int) -> list[list[dict]]:
    """The first `count` non-dominated layers of trial rows (`values`: two, both minimised):
    layer 0 is their front, layer 1 the front of the rest, …"""
    rest, out = list(rows), []
    for _ in range(count):
        if not rest:
            break
        layer = [t for t in rest if not any(
            u["values"][0] <= t["values"][0] and u["values"][1] <= t["values"][1]
            and u["values"] != t["values"] for u in rest)]
        out.append(sorted(layer, key=lambda t: t["values"][0]))
        rest = [t for t in rest if t not in layer]
    return out


def Candidates(record: dict, spec, layers: int, window: float) -> list[dict]:
    """The trials `ReplicatedChoice` re-runs (module docstring): usable, not refused on the
    wall range, every truth run, in the first `layers` layers, force p90 ≤ window × bound."""
    n = spec.truths.samples
    rows = [t for t in record["trials"] if t["usable"] and not t.get("refused")
            and len(t["truths"] or []) == n]
    bound = window * spec.objective.pareto_force_bound
    return [t for layer in Layers(rows, layers) for t in layer if t["values"][1] <= bound]


def ReplicatedChoice(record: dict, spec, ctrl, replicates: int, client, layers: int = 2,
                     window: float = 2.0, run=None) -> dict:
    """The choice on replicates (module docstring) for one controller's record of a Pareto
    study (`tuning.json`); returns the candidates with their replicated values, the front and
    the chosen trial (as tuning.json names them: `winner`, `winner_values`, …)."""
    if record["mode"] != "pareto":
        raise ValueError(f"{record['name']}: a {record['mode']} study; the choice on "
                         f"replicates reads a front (scripts/tune.py --pareto)")
    if replicates < 2:
        raise ValueError(f"replicates: {replicates}; at least 2 give a median of runs")
    if layers < 1:
        raise ValueError(f"layers: {layers}; at least 1 (the front)")
    if not window > 0:
        raise ValueError(f"window: {window}; a positive multiple of the force bound")
    problem = Problem(spec, ctrl)
    cands = Candidates(record, spec, layers, window)
    jobs = [{"params": t["params"], "k": r} for t in cands for r in range(1, replicates)]
    ran = iter(_Runs(problem, spec, ctrl, jobs, client, run))
    out, objs = [], []
    for t in cands:
        per = [t["truths"]] + [next(ran) for _ in range(1, replicates)]
        cons = [max(c) for c in zip(*(ConstraintValues(res, spec) for res in per))]
        med = {key: [float(np.median([res[k][key] for res in per])) if all(
            res[k][key] is not None for res in per) else None for k in range(len(per[0]))]
            for key in ("P", "F")}
        values = Values([{"P": p, "F": f} for p, f in zip(med["P"], med["F"])], spec)
        ok = Feasible(cons) and all(x is not None for key in med for x in med[key])
        out.append({"number": t["number"], "source": t.get("source"), "params": t["params"],
                    "recorded_values": t["values"], "values": values, "constraints": cons,
                    "feasible": ok, "usable": ok, "median_truths": med,
                    "F_spread": [Spread([res[k]["F"] for res in per])["spread"]
                                 for k in range(len(per[0]))]})
        objs.append(SimpleNamespace(number=t["number"], values=values, params=t["params"],
                                    state=SimpleNamespace(name="COMPLETE"),
                                    user_attrs={"complete_truths": ok, "constraints": cons}))
    winner = Winner(objs, spec)
    by_number = {c["number"]: c for c in out}
    return {
        "name": record["name"], "replicates": replicates, "layers": layers, "window": window,
        "truths": spec.truths.samples, "recorded_winner": record["winner"],
        "recorded_winner_values": record["winner_values"],
        "candidates": out, "front": [by_number[t.number] for t in Front(objs)],
        "winner": None if winner is None else winner.number,
        "winner_values": None if winner is None else winner.values,
        "winner_parameters": None if winner is None else winner.params,
        "winner_fields": None if winner is None else _Broadcast(
            CandidateValues(ctrl, winner.params), problem.param_bases),
        "fixed": record["fixed"], "controller_tag": record["controller_tag"],
        "runs": 2 * len(jobs) * spec.truths.samples,
    }
