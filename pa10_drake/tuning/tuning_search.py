"""One robust tuning procedure for every controller (`scripts/tune.py`, docs/tuning.md).

For each controller of the spec (`tuning_spec.py`):

1. **Candidates**: `search.candidates` points of its parameter box by a seeded Latin
   hypercube (log scale for `loguniform`, uniform picks for `choice`), plus — with
   `include_scenario_values` — candidate 0, the scenario's own gains.
2. **Stage 1**: every candidate runs its two scenarios (the motion one, the force one) on
   the first `search.stage1_truths` sampled truths. Per truth the objective is

       J = P/P₀ + F/F₀        (P: the motion metric, F: the force metric, P₀, F₀ declared)

   and a run is infeasible if it stopped (status ≠ ok), lost contact, held a joint torque at
   its limit in more than `max_saturated_fraction` of samples, or its worst joint's torque-
   rate RMS exceeds `max_torque_rate_rms`. A candidate's score is the `percentile` (90th) of
   J over its truths, +∞ if any of its runs is infeasible.
3. **Stage 2**: the `finalists` best of stage 1 run on all `truths.samples` truths; the
   winner is the finalist with the lowest score there (ties: the lower median J).

Every controller gets the same procedure, the same truths (the same seeded draws), the
same objective and constraints, and the same number of runs. The runs go to the sweeps'
Dask runner (`sweep_runner.RunTask`, `sweep_runner.Execute`).
"""

from __future__ import annotations

import copy
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from pa10_drake.common import interrupts
from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.jsonable import Jsonable
from pa10_drake.scenario.scenario_files import DeepMerge, DumpYaml, ParseYaml
from pa10_drake.sweeps.sweep_plan import (
    DrawSamples,
    FieldBase,
    Overrides,
    ResolvePath,
    _Apply,
)
from pa10_drake.sweeps.sweep_spec import SplitPath
from pa10_drake.tuning.tuning_spec import ControllerSearch, TuneSpec

SAT_METRIC = "torque.saturated_fraction"
RATE_METRIC = "torque.rate_rms"
LOSS_METRIC = "force_error_N.contact_loss_fraction"


# -- Candidates ------------------------------------------------------------------------------

def LatinHypercube(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """n points in [0, 1)^d, one per stratum of every axis (seeded)."""
    u = (np.arange(n)[:, None] + rng.random((n, d))) / n
    for j in range(d):
        u[:, j] = u[rng.permutation(n), j]
    return u


def Candidates(ctrl: ControllerSearch, n: int, seed: int) -> list[dict]:
    """{parameter name: value} per candidate (module docstring, step 1)."""
    rng = np.random.default_rng(seed)
    u = LatinHypercube(n, len(ctrl.parameters), rng)
    out = []
    for row in u:
        c = {}
        for p, x in zip(ctrl.parameters, row):
            if p.distribution == "choice":
                c[p.name] = _Scalar(p.choices[min(int(x * len(p.choices)),
                                                  len(p.choices) - 1)])
            elif p.distribution == "loguniform":
                c[p.name] = float(math.exp(math.log(p.low) + x * (math.log(p.high)
                                                                  - math.log(p.low))))
            else:
                c[p.name] = float(p.low + x * (p.high - p.low))
        out.append(c)
    return out


def _Scalar(text: str):
    """A choice's value: a number when it reads as one ("0.0005"), else the string."""
    try:
        return float(text)
    except ValueError:
        return text


def CandidateValues(ctrl: ControllerSearch, params: dict) -> dict:
    """{field path: value} of a candidate (`APPLY_RULES`)."""
    values: dict = {}
    for a in ctrl.apply:
        if a.rule == "set":
            values[a.field] = params[a.source]
        elif a.rule == "scale":
            scaled = [b * params[a.source] for b in a.base]
            if a.entries:
                kept = list(values.get(a.field, a.base))
                for i in a.entries:
                    kept[i] = scaled[i]
                scaled = kept
            values[a.field] = scaled
        elif a.rule == "damping":
            kp = params[a.source]
            zeta = params[a.ratio]
            values[a.field] = ([2.0 * zeta * math.sqrt(k) for k in kp] if isinstance(kp, list)
                               else 2.0 * zeta * math.sqrt(kp))
        else:  # pi_ratio: K_I = ratio × the field `source` just set
            src = values[a.source]
            r = params[a.ratio]
            values[a.field] = [r * x for x in src] if isinstance(src, list) else r * src
    return values


def _FieldValue(scenario, path: str):
    """The scenario's value at a dotted path (None allowed: an optional field unset); a
    ConfigError names a path the schema does not have."""
    names, index = SplitPath(path)
    node = scenario
    for i, name in enumerate(names):
        if not hasattr(node, name):
            raise ConfigError(f"{'.'.join(names[:i + 1])}: unknown field")
        node = getattr(node, name)
    if index is not None:
        node = node[index]
    return list(node) if isinstance(node, (list, tuple)) else node


def _Broadcast(values: dict, bases: dict) -> dict:
    """A scalar for a list field becomes the list (every entry)."""
    out = {}
    for path, v in values.items():
        base = bases.get(path)
        out[path] = [v] * len(base) if isinstance(base, list) and not isinstance(v, list) else v
    return out


# -- The runs --------------------------------------------------------------------------------

class Problem:
    """The loaded scenarios, the drawn truths and the task factory of one controller."""

    def __init__(self, spec: TuneSpec, ctrl: ControllerSearch):
        from pa10_drake.scenario.scenario import LoadScenario

        self.spec, self.ctrl = spec, ctrl
        self.refs = []
        for sc in ctrl.scenarios:
            other, name = sc.scenario.split("#", 1)
            filename = ResolvePath(other)
            try:
                scenario = LoadScenario(filename=filename, scenario_name=name,
                                        scenario_text=ctrl.fixed)
            except ConfigError as e:
                raise ConfigError(f"controllers[{ctrl.name}].scenarios: {e}") from None
            self.refs.append((sc, filename, name, scenario))
        scenario = self.refs[0][3]
        self.truth_bases = {}
        for f in spec.truths.fields:
            for path in [f.field] + f.also:
                self.truth_bases[path] = FieldBase(scenario, path)
        self.truths = DrawSamples(spec.truths, self.truth_bases)
        self.param_bases = {}
        for sc, _, _, loaded in self.refs:
            for a in ctrl.apply:
                try:
                    base = _FieldValue(loaded, a.field)
                except ConfigError as e:
                    raise ConfigError(f"controllers[{ctrl.name}].apply: {e} (in scenario "
                                      f"{sc.scenario})") from None
                self.param_bases.setdefault(a.field, base)

    def ScenarioValues(self) -> dict:
        """The scenario's own parameter fields (candidate 0)."""
        return dict(self.param_bases)

    def TruthValues(self, k: int) -> dict:
        values = {}
        for f, draw in zip(self.spec.truths.fields, self.truths[k]):
            for path in [f.field] + f.also:
                values[path] = _Apply(self.truth_bases[path], draw,
                                      f.distribution.startswith("scale_"))
        return values

    def Tasks(self, candidate: int, field_values: dict, truths: list[int],
              metrics: list[str]) -> list[dict]:
        """The worker tasks (plain data, `sweep_runner.RunTask`) of a candidate on the truths."""
        fixed = ParseYaml(self.ctrl.fixed, "fixed") or {}
        field_values = _Broadcast(field_values, self.param_bases)
        tasks = []
        for k in truths:
            truth = self.TruthValues(k)
            for sc, filename, name, scenario in self.refs:
                lists = {}
                for path in list(truth) + list(field_values):
                    names, index = SplitPath(path)
                    if index is not None:
                        lists[".".join(names)] = FieldBase(scenario, ".".join(names))
                over = DeepMerge(copy.deepcopy(fixed), Overrides(truth, lists))
                over = DeepMerge(over, Overrides(field_values, lists))
                tasks.append(Jsonable({
                    "cell": candidate * 10_000 + k, "scenario": sc.scenario,
                    "filename": str(filename), "name": name, "columns": {"truth": k},
                    "values": {}, "overrides": DumpYaml(Jsonable(over)), "refused": "",
                    "duration": sc.duration, "metrics": metrics, "run_dir": None}))
        return tasks


def RunJ(row: dict, objective, constraints, kind: str) -> tuple[float, str]:
    """(this run's term of J, '' or why it is infeasible)."""
    if row["status"] != "ok":
        return math.inf, f"status {row['status']}: {row['message'][:120]}"
    m = row["metrics"]
    sat = max(m.get(SAT_METRIC) or [0.0])
    rate = max(m.get(RATE_METRIC) or [0.0])
    if sat > constraints.max_saturated_fraction:
        return math.inf, f"torque saturated in {100 * sat:.1f} % of samples"
    if rate > constraints.max_torque_rate_rms:
        return math.inf, f"torque rate RMS {rate:.0f} N·m/s"
    if kind == "force":
        loss = m.get(LOSS_METRIC)
        if loss is None or loss > 0:
            return math.inf, f"contact lost ({loss})"
        value = m.get(objective.force_metric)
        return (math.inf, "no force metric") if value is None else (
            value / objective.force_scale, "")
    value = m.get(objective.position_metric)
    return (math.inf, "no position metric") if value is None else (
        value / objective.position_scale, "")


def Score(rows: list[dict], spec: TuneSpec, ctrl: ControllerSearch) -> dict:
    """A candidate's score over the truths its rows cover (module docstring)."""
    motion, force = ctrl.scenarios[0].scenario, ctrl.scenarios[1].scenario
    per_truth: dict = {}
    why = []
    for r in rows:
        kind = "motion" if r["scenario"] == motion else "force"
        assert r["scenario"] in (motion, force)
        j, reason = RunJ(r, spec.objective, spec.constraints, kind)
        per_truth.setdefault(r["columns"]["truth"], 0.0)
        per_truth[r["columns"]["truth"]] += j
        if reason:
            why.append(f"truth {r['columns']['truth']} {kind}: {reason}")
    J = np.array([per_truth[k] for k in sorted(per_truth)])
    finite = J[np.isfinite(J)]
    return {
        "truths": len(J),
        "score": float(np.percentile(J, spec.objective.percentile)) if np.all(np.isfinite(J))
        else math.inf,
        "median": float(np.median(finite)) if finite.size else math.inf,
        "feasible": bool(np.all(np.isfinite(J))),
        "infeasible_runs": why,
        "J": [float(x) for x in J],
    }


def _Metrics(spec: TuneSpec) -> list[str]:
    o = spec.objective
    return [o.position_metric, o.force_metric, LOSS_METRIC, SAT_METRIC, RATE_METRIC,
            "position_error_encoder_mm.rms", "position_error_mm.max", "force_error_N.peak_to_peak"]


def TuneController(spec: TuneSpec, ctrl: ControllerSearch, client, log=sys.stderr,
                   problem: Problem | None = None) -> dict:
    """Stages 1 and 2 for one controller (module docstring; `problem`: its `Problem`, if
    made already); returns its record."""
    from pa10_drake.sweeps.sweep_runner import Execute, Progress

    problem = problem if problem is not None else Problem(spec, ctrl)
    s = spec.search
    params = Candidates(ctrl, s.candidates, s.seed)
    field_values = [_Broadcast(CandidateValues(ctrl, p), problem.param_bases) for p in params]
    if s.include_scenario_values:
        params.insert(0, {"scenario": "the scenario's own values"})
        field_values.insert(0, problem.ScenarioValues())
    metrics = _Metrics(spec)
    rows: dict[int, list[dict]] = {i: [] for i in range(len(params))}

    def Run(candidates: list[int], truths: list[int], stage: str) -> None:
        tasks = []
        for i in candidates:
            tasks += problem.Tasks(i, field_values[i], truths, metrics)
        progress = Progress(log, tasks)
        print(f"{ctrl.name}: {stage}, {len(candidates)} candidates × {len(truths)} truths × "
              f"2 scenarios = {len(tasks)} runs", file=log, flush=True)

        def OnRow(row):
            rows[row["cell"] // 10_000].append(row)

        Execute(tasks, client, OnRow, progress)
        progress.Finish()

    t0 = time.perf_counter()
    stage1 = list(range(s.stage1_truths))
    Run(list(range(len(params))), stage1, "stage 1")
    scores1 = {i: Score(rows[i], spec, ctrl) for i in rows}
    order = sorted(rows, key=lambda i: (scores1[i]["score"], scores1[i]["median"]))
    finalists = order[:s.finalists]
    rest = list(range(s.stage1_truths, spec.truths.samples))
    if rest:
        Run(finalists, rest, "stage 2")
    scores2 = {i: Score(rows[i], spec, ctrl) for i in finalists}
    winner = min(finalists, key=lambda i: (scores2[i]["score"], scores2[i]["median"]))
    record = Jsonable({
        "name": ctrl.name, "scenarios": [sc.scenario for sc in ctrl.scenarios],
        "controller_tag": "!" + type(problem.refs[0][3].controller).__name__,
        "fixed": ctrl.fixed,
        "candidates": [{"index": i, "parameters": params[i], "fields": field_values[i],
                        "stage1": scores1[i], "stage2": scores2.get(i)}
                       for i in range(len(params))],
        "finalists": finalists, "winner": winner,
        "winner_parameters": params[winner], "winner_fields": field_values[winner],
        "winner_score": scores2[winner], "runs": sum(len(r) for r in rows.values()),
        "wall_s": time.perf_counter() - t0,
        "rows": [r for i in sorted(rows) for r in rows[i]],
    })
    return record


def TunedFragment(records: list[dict], spec_path: str) -> str:
    """`diagrams/fragments/tuned_gains.yaml`: one block per controller (`_<name>`) with the
    winner's fixed overrides and fields, merged into the scenario files' controller blocks."""
    lines = [f"# Gains tuned by scripts/tune.py {spec_path} (docs/tuning.md): the winner of",
             "# each controller's robust search over sampled truths. Scenario files inherit",
             "# `fragments/tuned_gains.yaml#_<controller>`.", ""]
    from pa10_drake.scenario.scenario_files import TaggedMapping

    data = {}
    for rec in records:
        block = ParseYaml(rec["fixed"], "fixed") or {}
        block = DeepMerge(block, Overrides(rec["winner_fields"], {}))
        block["controller"] = TaggedMapping(rec["controller_tag"], block.get("controller", {}))
        data[f"_{rec['name']}"] = block
    return "\n".join(lines) + DumpYaml(data)


def RunTuning(*, spec: TuneSpec, spec_path: str, out_dir: Path, workers: int | None = None,
              scheduler: str | None = None, controllers: list[str] | None = None,
              log=sys.stderr) -> list[dict]:
    """Tunes the spec's controllers (all, or `controllers`) and writes out_dir/tuning.json,
    out_dir/tuned_gains.yaml and out_dir/report.md (+ the objective maps). Every input is
    checked (each controller's scenarios loaded, its fields found) and `out_dir` taken
    (`results_folder.ResultsFolder`: one tuning per folder) before the cluster starts. A
    signal (`common/interrupts.py`) stops the workers; tuning.json keeps the controllers
    done."""
    import dask.distributed  # noqa: F401  (imported before a signal may raise: Arm)

    from pa10_drake.simulation.results_folder import ResultsFolder

    chosen = [c for c in spec.controllers if controllers is None or c.name in controllers]
    if controllers is not None:
        unknown = set(controllers) - {c.name for c in spec.controllers}
        if unknown:
            raise ConfigError(f"--controllers: {', '.join(sorted(unknown))} not in the spec "
                              f"({', '.join(c.name for c in spec.controllers)})")
    problems = [Problem(spec, ctrl) for ctrl in chosen]
    interrupts.Arm()  # from here a signal raises Interrupted (the folder is released)
    folder = ResultsFolder(out_dir)
    try:
        folder.Acquire(f"tuning {spec_path}", clear=False)  # one tuning per folder
        records = _Tune(spec, spec_path, out_dir, workers, scheduler, chosen, problems, log)
        (out_dir / "tuned_gains.yaml").write_text(TunedFragment(records, spec_path))
        from pa10_drake.tuning.tuning_report import WriteTuningReport

        WriteTuningReport(records, spec, out_dir)
    finally:
        folder.Release()
    return records


def _Tune(spec, spec_path, out_dir, workers, scheduler, chosen, problems, log) -> list[dict]:
    """The searches of `RunTuning` on a cluster; tuning.json after each controller."""
    from pa10_drake.sweeps.sweep_runner import _Client, _Close, _WarmUp

    client = cluster = None
    try:
        client, cluster = _Client(workers, scheduler)
        client.run(_WarmUp)
        records = []
        for ctrl, problem in zip(chosen, problems):
            records.append(TuneController(spec, ctrl, client, log, problem))
            with interrupts.Deferred():  # never a half-written tuning.json
                (out_dir / "tuning.json").write_text(json.dumps(Jsonable(
                    {"spec": spec_path, "controllers": records}), indent=1))
            interrupts.Check()
    finally:
        with interrupts.Deferred():
            _Close(client, cluster, kill=interrupts.Received() is not None)
    return records
