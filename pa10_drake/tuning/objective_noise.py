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
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from pa10_drake.tuning.tuning_search import (
    CELL,
    CandidateValues,
    ConstraintValues,
    Feasible,
    Problem,
    TruthResult,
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


def Replicate(spec, ctrl, params: dict, replicates: int, client, run=None) -> dict:
    """Runs `params` `replicates` times on the spec's truths (replicate r: `Nudged(params,
    r)`) on the sweeps' Dask runner; returns the record of the module docstring."""
    from pa10_drake.sweeps.sweep_runner import Execute

    if replicates < 2:
        raise ValueError(f"replicates: {replicates}; at least 2 give a spread")
    problem = Problem(spec, ctrl)
    truths = list(range(spec.truths.samples))
    tasks = []
    for r in range(replicates):
        tasks += problem.Tasks(r, CandidateValues(ctrl, Nudged(params, r)), truths,
                               _Metrics(spec))
    rows = defaultdict(list)
    Execute(tasks, client, lambda row: rows[(row["cell"] // CELL,
                                             row["columns"]["truth"])].append(row), _Quiet(),
            run=run)
    q, o = spec.objective.percentile, spec.objective
    per = []  # per replicate: the truths' results
    for r in range(replicates):
        per.append([TruthResult(rows[(r, k)], spec, ctrl) for k in truths])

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
