"""One robust tuning procedure for every controller: an Optuna study per controller
(`scripts/tune.py`, docs/tuning.md).

For each controller of the spec (`tuning_spec.py`):

1. **Trials.** A study (Optuna) with the spec's sampler — TPE with the constraints
   (`Trial.set_constraint`), or CMA-ES with the constraints as a penalty — asks `search.batch`
   trials per round; each trial's parameters become scenario fields (`CandidateValues`).
   Enqueued first: the scenario's own values (`include_scenario_values`) and the hand design
   of `control/flexible_joint.py` (`include_hand_design`, `HandDesignParameters`).
2. **Truths as steps.** A round runs truth 0 of every live trial of the batch on the sweeps'
   Dask runner (`sweep_runner.Execute`: the motion and the force scenario, 2 tasks per trial),
   then truth 1, …. After truth k a trial reports its running score (the value below over
   truths 0…k) at step k + 1, and the pruner (successive halving / Hyperband) may stop it.
   Per truth

       J = P/P₀ + F/F₀        (P: the motion metric, F: the force metric, P₀, F₀ declared)

   and the value is the `percentile` (90th) of J over the truths run. With `search.pareto`
   the study has two values, the percentile of P and of F, and no pruner (Optuna prunes
   single-objective studies only).
3. **Constraints**, c ≤ 0 feasible (`ConstraintValues`): runs stopped (status ≠ ok), the
   worst contact-loss fraction of the force runs, the worst saturated fraction minus
   `max_saturated_fraction`, the worst torque-rate RMS over `max_torque_rate_rms` minus 1.
   A trial that breaks one stops at that truth (it can never be chosen).
4. **Stopping** (`Converged`): the study stops when its budget `search.candidates` (complete
   + pruned trials) is spent, or — from `min_trials` on — when the best feasible value (the
   hypervolume of the front with `pareto`) improved by less than `improvement` (2 %) over the
   last third of its trials. Which one held is recorded (`stopped_by`).
5. **The choice** (`Winner`): the feasible trial of lowest value that ran every truth; with
   `pareto`, on the feasible front, the lowest position p90 whose force p90 ≤
   `pareto_force_bound` (else the lowest force p90) — the same rule for every controller.
   Only **admissible** trials are chosen and make the front (`Problem.Admissible`): gains
   whose sampled force loop is stable on every wall the truth distribution declares (the
   ends of the truths' `robot.wall.stiffness` range, `control/stability.CheckForceLoop`),
   not only on the walls the study happened to draw. A trial refused there is a point of
   the study but never its choice.

The study lives in `out_dir/study.journal` (Optuna's journal file storage, one study per
controller, `<name>` or `<name>-pareto`): `resume` continues it — on this machine or another —
with the trials already told kept; a trial left running by an interrupt is marked failed and
its parameters enqueued again.

6. **Imported trials** (`ImportTrials`, `tune.py --import-trials DIR`): the finished trials of
   the same controller's studies in other journals — either mode, any sampler — become this
   study's data when they were made on the same problem (truths, objective, constraints,
   search space and rules: `_Problem`), their values recomputed for this study's mode from
   the per-truth records (`Values`). They enter the front, the choice and the sampler's model;
   they cost this study nothing, so they are not counted against its budget, and the
   convergence curve takes them as one step at the import (the stopping rule then needs a
   third of the curve after it). Each source study is imported once; a trial whose
   parameters the study holds already is skipped.
"""

from __future__ import annotations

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
from pa10_drake.sweeps.sweep_plan import DrawSamples, FieldBase, Overrides, ResolvePath, _Apply
from pa10_drake.sweeps.sweep_spec import SplitPath
from pa10_drake.tuning.tuning_spec import ControllerSearch, TuneSpec

SAT_METRIC = "torque.saturated_fraction"
RATE_METRIC = "torque.rate_rms"
LOSS_METRIC = "force_error_N.contact_loss_fraction"
JOURNAL = "study.journal"
# the value told for a trial none of whose runs gave the metrics (it is infeasible anyway)
NO_METRICS_VALUE = 1.0e6
CELL = 10_000  # a task's cell = trial number × CELL + truth


# -- Parameters and fields -------------------------------------------------------------------

def _Scalar(text: str):
    """A choice's value: a number when it reads as one ("0.0005"), else the string."""
    try:
        return float(text)
    except ValueError:
        return text


def CandidateValues(ctrl: ControllerSearch, params: dict) -> dict:
    """{field path: value} of a parameter set (`APPLY_RULES`)."""
    params = {k: _Scalar(v) if isinstance(v, str) else v for k, v in params.items()}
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


def _First(v):
    return v[0] if isinstance(v, (list, tuple)) else v


def ParametersOf(ctrl: ControllerSearch, fields: dict) -> dict:
    """The parameters whose `CandidateValues` are `fields` (a scenario's own values): the
    inverse of the rules, read on each rule's first entry (list fields of equal entries);
    a choice as its text. Parameters no rule determines are left out."""
    params: dict = {}
    for a in ctrl.apply:
        v = fields.get(a.field)
        if v is None:
            continue
        if a.rule == "set":
            params.setdefault(a.source, _First(v))
        elif a.rule == "scale":
            i = a.entries[0] if a.entries else 0
            params.setdefault(a.source, v[i] / a.base[i])
        elif a.rule == "damping":  # K_d = 2 ζ √K_p, K_p the source read by its set rule
            kp = params.get(a.source)
            if isinstance(kp, (int, float)) and kp > 0:
                params.setdefault(a.ratio, _First(v) / (2.0 * math.sqrt(kp)))
        else:  # pi_ratio
            src = fields.get(a.source)
            if src is not None and _First(src):
                params.setdefault(a.ratio, _First(v) / _First(src))
    out = {}
    for p in ctrl.parameters:
        if p.name not in params:
            continue
        v = params[p.name]
        if p.distribution == "choice":
            text = next((c for c in p.choices if _Scalar(c) == v or c == str(v)), None)
            if text is not None:
                out[p.name] = text
        else:
            out[p.name] = float(v)
    return out


def Clip(ctrl: ControllerSearch, params: dict) -> tuple[dict, list[str]]:
    """The parameters moved into the search box, and the names that had to move."""
    out, moved = {}, []
    for p in ctrl.parameters:
        if p.name not in params:
            continue
        v = params[p.name]
        if p.distribution != "choice":
            c = min(max(v, p.low), p.high)
            if c != v:
                moved.append(p.name)
            v = c
        out[p.name] = v
    return out, moved


def HandDesignParameters(ctrl: ControllerSearch, kind: str, scenario_params: dict) -> dict:
    """The hand design as this controller's parameters: the loop gains of
    `control/flexible_joint.py` (`MultirateHandDesign` for the multi-rate OSC,
    `ConventionalHandDesign` for the conventional one), the rest (force path, sensor, null
    space) the scenario's own. Only the spec's parameters are set."""
    from pa10_drake.control.flexible_joint import ConventionalHandDesign, MultirateHandDesign

    params = dict(scenario_params)
    if kind == "MultirateOsc":
        d = MultirateHandDesign()
        design = {"kp": d["kp_motion"], "zeta": d["kd_motion"] / (2 * math.sqrt(d["kp_motion"])),
                  "inner_d": d["inner_d"], "inner_d_wrist": d["inner_d_wrist"],
                  "inner_i": d["inner_i"], "feedforward_hz": d["feedforward_hz"],
                  "friction_scale": d["friction_scale"],
                  "friction_velocity": d["friction_velocity"]}
    else:
        d = ConventionalHandDesign()
        design = {"kp": d["kp_motion"], "zeta": d["kd_motion"] / (2 * math.sqrt(d["kp_motion"])),
                  "velocity_hz": d["velocity_hz"], "period": str(d["period"])}
    names = {p.name: p for p in ctrl.parameters}
    for k, v in design.items():
        if k in names:
            p = names[k]
            params[k] = (next((c for c in p.choices if _Scalar(c) == _Scalar(str(v))), v)
                         if p.distribution == "choice" else float(v))
    return params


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
        self.kind = type(scenario.controller).__name__
        self.truth_bases = {}
        for f in spec.truths.fields:
            for path in [f.field] + f.also:
                self.truth_bases[path] = FieldBase(scenario, path)
        self.truths = DrawSamples(spec.truths, self.truth_bases)
        self._admissible: dict[str, str] = {}  # Admissible's answers by candidate
        self.param_bases = {}
        for sc, _, _, loaded in self.refs:
            for a in ctrl.apply:
                try:
                    base = _FieldValue(loaded, a.field)
                except ConfigError as e:
                    raise ConfigError(f"controllers[{ctrl.name}].apply: {e} (in scenario "
                                      f"{sc.scenario})") from None
                self.param_bases.setdefault(a.field, base)

    def WallRange(self) -> list[float]:
        """The wall stiffnesses the truths can draw: the ends of the truth field
        `robot.wall.stiffness` ([] when the truths do not vary it)."""
        for f in self.spec.truths.fields:
            if "robot.wall.stiffness" in [f.field] + f.also and f.low is not None and \
                    f.high is not None and not f.distribution.startswith("scale_"):
                return [float(f.low), float(f.high)]
        return []

    def Admissible(self, field_values: dict) -> str:
        """'' if the candidate's force scenarios pass the scenario's checks on every wall of
        `WallRange` (module docstring, 5), else the first refusal."""
        key = json.dumps(Jsonable(field_values), sort_keys=True)
        if key in self._admissible:
            return self._admissible[key]
        from pa10_drake.scenario.scenario import LoadScenario

        values = _Broadcast(field_values, self.param_bases)
        why = ""
        for sc, filename, name, scenario in self.refs:
            if why or not scenario.task_reference.force_enabled:
                continue
            for k in self.WallRange():
                over = self.Override(scenario, values, {"robot.wall.stiffness": k})
                try:
                    LoadScenario(filename=filename, scenario_name=name,
                                 scenario_text=DumpYaml(Jsonable(over)))
                except ConfigError as e:
                    why = f"{sc.scenario} on a wall of {k:g} N/m: {e}"
                    break
        self._admissible[key] = why
        return why

    def ScenarioValues(self) -> dict:
        """The scenario's own parameter fields."""
        return dict(self.param_bases)

    def Enqueued(self) -> list[tuple[str, dict, list[str]]]:
        """(source, parameters, names clipped into the box) of the trials enqueued first."""
        s = self.spec.search
        own = ParametersOf(self.ctrl, self.ScenarioValues())
        out = []
        if s.include_scenario_values:
            out.append(("scenario values", *Clip(self.ctrl, own)))
        if s.include_hand_design:
            out.append(("hand design", *Clip(self.ctrl, HandDesignParameters(
                self.ctrl, self.kind, own))))
        return out

    def TruthValues(self, k: int) -> dict:
        values = {}
        for f, draw in zip(self.spec.truths.fields, self.truths[k]):
            for path in [f.field] + f.also:
                values[path] = _Apply(self.truth_bases[path], draw,
                                      f.distribution.startswith("scale_"))
        return values

    def Override(self, scenario, *layers: dict) -> dict:
        """The controller's `fixed` overrides, then each layer of dotted field values (truth,
        candidate, …) on top, as one scenario override (an indexed path keeps the scenario's
        other entries of its list)."""
        lists = {}
        for layer in layers:
            for path in layer:
                names, index = SplitPath(path)
                if index is not None:
                    lists[".".join(names)] = FieldBase(scenario, ".".join(names))
        over = ParseYaml(self.ctrl.fixed, "fixed") or {}
        for layer in layers:
            over = DeepMerge(over, Overrides(layer, lists))
        return over

    def Tasks(self, trial: int, field_values: dict, truths: list[int],
              metrics: list[str]) -> list[dict]:
        """The worker tasks (plain data, `sweep_runner.RunTask`) of a trial on the truths."""
        field_values = _Broadcast(field_values, self.param_bases)
        tasks = []
        for k in truths:
            truth = self.TruthValues(k)
            for sc, filename, name, scenario in self.refs:
                over = self.Override(scenario, truth, field_values)
                tasks.append(Jsonable({
                    "cell": trial * CELL + k, "scenario": sc.scenario,
                    "filename": str(filename), "name": name, "columns": {"truth": k},
                    "values": {}, "overrides": DumpYaml(Jsonable(over)), "refused": "",
                    "duration": sc.duration, "metrics": metrics, "run_dir": None}))
        return tasks


def _Metrics(spec: TuneSpec) -> list[str]:
    o = spec.objective
    return [o.position_metric, o.force_metric, LOSS_METRIC, SAT_METRIC, RATE_METRIC,
            "position_error_encoder_mm.rms", "position_error_mm.max", "force_error_N.peak_to_peak"]


# -- Scores and constraints ------------------------------------------------------------------

def TruthResult(rows: list[dict], spec: TuneSpec, ctrl: ControllerSearch) -> dict:
    """One truth's two runs: P, F (None if a run gave no metric), J, and the raw constraint
    quantities (stops, contact loss, saturated fraction, torque-rate RMS; worst of both)."""
    motion = ctrl.scenarios[0].scenario
    o = spec.objective
    out = {"P": None, "F": None, "stops": 0, "loss": 0.0, "sat": 0.0, "rate": 0.0, "why": []}
    for r in rows:
        m = r["metrics"]
        kind = "motion" if r["scenario"] == motion else "force"
        if r["status"] != "ok":
            out["stops"] += 1
            out["why"].append(f"{kind}: status {r['status']}: {r['message'][:120]}")
        out["sat"] = max([out["sat"]] + [x for x in (m.get(SAT_METRIC) or []) if x is not None])
        out["rate"] = max([out["rate"]] + [x for x in (m.get(RATE_METRIC) or [])
                                           if x is not None])
        if kind == "force":
            loss = m.get(LOSS_METRIC)
            out["loss"] = 1.0 if loss is None else max(out["loss"], loss)
            out["F"] = m.get(o.force_metric)
        else:
            out["P"] = m.get(o.position_metric)
    out["J"] = (out["P"] / o.position_scale + out["F"] / o.force_scale
                if out["P"] is not None and out["F"] is not None else None)
    return out


def ConstraintValues(results: list[dict], spec: TuneSpec) -> list[float]:
    """c ≤ 0 feasible (module docstring, 3): stops, contact loss, saturation over its bound,
    torque-rate RMS over its bound (relative)."""
    c = spec.constraints
    return [float(sum(r["stops"] for r in results)),
            max(r["loss"] for r in results),
            max(r["sat"] for r in results) - c.max_saturated_fraction,
            max(r["rate"] for r in results) / c.max_torque_rate_rms - 1.0]


def Values(results: list[dict], spec: TuneSpec) -> list[float]:
    """The trial's value(s) over the truths run (module docstring, 2)."""
    q = spec.objective.percentile

    def Pct(xs):
        xs = [x for x in xs if x is not None and math.isfinite(x)]
        return float(np.percentile(xs, q)) if xs else NO_METRICS_VALUE

    if spec.search.pareto:
        return [Pct([r["P"] for r in results]), Pct([r["F"] for r in results])]
    return [Pct([r["J"] for r in results])]


def Feasible(constraints) -> bool:
    return constraints is not None and all(c <= 0.0 for c in constraints)


CONSTRAINT_NAMES = ("stops", "contact_loss", "saturation", "torque_rate")


def _Tell(study, trial, cons, values=None, state=None) -> None:
    """Tells a trial with its constraints (`Trial.set_constraint`: TPE reads them)."""
    for name, c in zip(CONSTRAINT_NAMES, cons):
        trial.set_constraint(name, c)
    if state is None:
        study.tell(trial, values)
    else:
        study.tell(trial, state=state)


# -- Convergence and the choice --------------------------------------------------------------

def Hypervolume(points, reference) -> float:
    """The area dominated by 2-D points (both minimised) up to `reference`."""
    pts = sorted((p for p in points if p[0] < reference[0] and p[1] < reference[1]))
    area, best_f = 0.0, reference[1]
    for x, f in pts:
        if f < best_f:
            area += (reference[0] - x) * (best_f - f)
            best_f = f
    return area


def Attainment(points, force_bound: float) -> float:
    """The lowest first value (position) among points whose second value (force) is ≤
    `force_bound` (inf if none): a front read as position against an allowed force."""
    within = [p[0] for p in points if p[1] <= force_bound]
    return min(within) if within else math.inf


def CompareFronts(a, b) -> dict:
    """Two controllers' fronts (lists of (position, force), both minimised) read against each
    other: how many of b's points some point of a dominates (≤ in both, < in one) and the
    reverse; at each force level of either front, the ratio of the fronts' attainments
    P_b(F) / P_a(F) (> 1: a reaches a lower position p90 at that force bound); and each
    front's hypervolume up to the union's nadir ×1.1 (both fronts' areas on one reference)."""
    a, b = [tuple(p) for p in a], [tuple(p) for p in b]

    def Dominates(p, q):
        return p[0] <= q[0] and p[1] <= q[1] and p != q

    levels = sorted({p[1] for p in a + b})
    ratios = []
    for f in levels:
        pa, pb = Attainment(a, f), Attainment(b, f)
        ratios.append({"force": f, "a": pa, "b": pb,
                       "ratio": pb / pa if math.isfinite(pa) and math.isfinite(pb) and pa > 0
                       else math.nan})
    both = a + b
    ref = ((1.1 * max(p[0] for p in both), 1.1 * max(p[1] for p in both)) if both
           else (1.0, 1.0))
    return {"b_dominated_by_a": sum(any(Dominates(p, q) for p in a) for q in b),
            "a_dominated_by_b": sum(any(Dominates(q, p) for q in b) for p in a),
            "n_a": len(a), "n_b": len(b), "attainment": ratios,
            "hypervolume_a": Hypervolume(a, ref), "hypervolume_b": Hypervolume(b, ref),
            "reference": list(ref)}


def _Usable(t) -> bool:
    """A trial that may be chosen: complete, ran every truth, feasible."""
    return (t.state.name == "COMPLETE" and t.user_attrs.get("complete_truths", False)
            and Feasible(t.user_attrs.get("constraints")))


def BestCurve(trials, spec: TuneSpec) -> list[float]:
    """After each finished trial (by number): the best usable value (min), or with
    `pareto` the front's hypervolume over the reference (both scaled by the objective's
    scales); inf / 0 while none is usable. A run of imported trials is one step."""
    curve, best, pts = [], math.inf, []
    o = spec.objective
    ref = (o.pareto_reference[0] / o.position_scale, o.pareto_reference[1] / o.force_scale)

    def Now():
        return Hypervolume(pts, ref) if spec.search.pareto else best

    pending = False  # a run of imported trials: one step of the curve, at its end
    for t in sorted(trials, key=lambda t: t.number):
        if t.state.name not in ("COMPLETE", "PRUNED"):
            continue
        imported = _Imported(t)
        if pending and not imported:
            curve.append(Now())
        pending = imported
        if _Usable(t):
            if spec.search.pareto:
                pts.append((t.values[0] / o.position_scale, t.values[1] / o.force_scale))
            else:
                best = min(best, t.values[0])
        if not imported:
            curve.append(Now())
    if pending:
        curve.append(Now())
    return curve


def Converged(curve: list[float], spec: TuneSpec) -> bool:
    """The stopping rule (module docstring, 4) on a best-so-far curve."""
    s = spec.search
    n = len(curve)
    if n < s.min_trials or n < 3:
        return False
    before, now = curve[n - n // 3 - 1], curve[-1]
    if spec.search.pareto:
        return before > 0 and (now - before) < s.improvement * before
    return math.isfinite(before) and (before - now) < s.improvement * abs(before)


def Front(trials, admissible=None) -> list:
    """The usable (and, given `admissible(trial) -> bool`, admissible) trials no other such
    trial dominates (two values, both minimised)."""
    usable = [t for t in trials if _Usable(t) and (admissible is None or admissible(t))]
    return sorted((t for t in usable if not any(
        u.values[0] <= t.values[0] and u.values[1] <= t.values[1] and u.values != t.values
        for u in usable)), key=lambda t: t.values[0])


def Winner(trials, spec: TuneSpec, admissible=None):
    """The chosen trial (module docstring, 5), or None if no trial is usable (and
    admissible, given `admissible(trial) -> bool`)."""
    if spec.search.pareto:
        front = Front(trials, admissible)
        if not front:
            return None
        within = [t for t in front if t.values[1] <= spec.objective.pareto_force_bound]
        return (min(within, key=lambda t: t.values[0]) if within
                else min(front, key=lambda t: t.values[1]))
    usable = [t for t in trials if _Usable(t) and (admissible is None or admissible(t))]
    return min(usable, key=lambda t: (t.values[0], t.number)) if usable else None


# -- The study -------------------------------------------------------------------------------

def StudyName(ctrl: ControllerSearch, spec: TuneSpec) -> str:
    return ctrl.name + ("-pareto" if spec.search.pareto else "")


def _Fingerprint(spec: TuneSpec, ctrl: ControllerSearch, problem: Problem) -> str:
    """What a resumed study must share with the spec (not the budget nor the stopping
    rule): the truths, objective, constraints, search space, rules and scenarios."""
    s = spec.search
    return json.dumps(Jsonable({
        "truths": problem.truths, "objective": spec.objective, "constraints": spec.constraints,
        "controller": ctrl, "sampler": s.sampler, "pruner": s.pruner, "seed": s.seed,
        "pareto": s.pareto}), sort_keys=True)


def _Problem(fingerprint: str) -> dict:
    """The part of a study's fingerprint that makes its trials another study's data: the
    truths, objective, constraints and the controller's search space and rules (not the
    sampler, pruner, seed or mode)."""
    d = json.loads(fingerprint or "{}")
    return {k: d.get(k) for k in ("truths", "objective", "constraints", "controller")}


def _ImportedTrial(t, spec: TuneSpec, label: str):
    """A finished trial of another study as one of this study's (module docstring, 6), or
    None when it holds no truth record to recompute its values from."""
    from optuna.trial import TrialState, create_trial

    truths = t.user_attrs.get("truths")
    if t.state not in (TrialState.COMPLETE, TrialState.PRUNED) or not truths:
        return None
    cons = t.user_attrs.get("constraints")
    complete = bool(t.user_attrs.get("complete_truths", False))
    feasible = Feasible(cons)
    attrs = {k: t.user_attrs[k] for k in ("truths", "constraints", "complete_truths", "why",
                                          "clipped") if k in t.user_attrs}
    attrs.update(source=f"imported: {label} trial {t.number}", imported=True)
    # the running values a single-score study's pruner compares at each truth
    steps = ({k + 1: Values(truths[:k + 1], spec)[0] for k in range(len(truths))}
             if not spec.search.pareto else None)
    if feasible and not complete:  # stopped by its own pruner
        return create_trial(state=TrialState.PRUNED, params=t.params,
                            distributions=t.distributions, user_attrs=attrs,
                            intermediate_values=steps,
                            constraints=dict(zip(CONSTRAINT_NAMES, cons)))
    values = Values(truths, spec)
    return create_trial(state=TrialState.COMPLETE, params=t.params,
                        distributions=t.distributions, user_attrs=attrs,
                        intermediate_values=steps,
                        values=values if feasible else _Penalised(values, cons, spec),
                        constraints=dict(zip(CONSTRAINT_NAMES, cons)))


def ImportTrials(study, spec: TuneSpec, ctrl: ControllerSearch, problem: Problem,
                 sources: list, log=sys.stderr) -> int:
    """Adds to `study` the finished trials of `ctrl`'s studies (`<name>`, `<name>-pareto`) in
    the journals of the folders `sources` (module docstring, 6); returns how many were added.
    A source study made on another problem is refused (ConfigError), not skipped."""
    import optuna

    own = _Problem(_Fingerprint(spec, ctrl, problem))
    done = set(study.user_attrs.get("imported_from", []))
    # the parameters held already, the enqueued (waiting) trials' among them
    seen = {json.dumps(t.params or t.system_attrs.get("fixed_params", {}), sort_keys=True)
            for t in study.get_trials(deepcopy=False)}
    added = 0
    for src in sources:
        path = Path(src) / JOURNAL
        if not path.is_file():
            raise ConfigError(f"--import-trials: {path}: no such file (a folder of an earlier "
                              f"scripts/tune.py run)")
        storage = Storage(Path(src))
        names = [s.study_name for s in optuna.get_all_study_summaries(storage)]
        for name in (ctrl.name, ctrl.name + "-pareto"):
            key = f"{Path(src).resolve()}#{name}"
            if name not in names or key in done:
                continue
            other = optuna.load_study(study_name=name, storage=storage)
            if other._study_id == study._study_id and other._storage is study._storage:
                continue
            if _Problem(other.user_attrs.get("fingerprint")) != own:
                raise ConfigError(
                    f"--import-trials: the study '{name}' in {path} was made on another "
                    f"problem (truths, objective, constraints or the search space differ from "
                    f"this spec's): its trials are not this study's data")
            n = 0
            for t in other.get_trials(deepcopy=False):
                pkey = json.dumps(t.params, sort_keys=True)
                frozen = None if pkey in seen else _ImportedTrial(t, spec, f"{src}#{name}")
                if frozen is not None:
                    study.add_trial(frozen)
                    seen.add(pkey)
                    n += 1
            done.add(key)
            study.set_user_attr("imported_from", sorted(done))
            print(f"{ctrl.name}: imported {n} trials of the study '{name}' in {path}",
                  file=log, flush=True)
            added += n
    return added


def MakeSampler(spec: TuneSpec):
    import optuna

    s = spec.search
    if s.sampler == "cmaes":
        return optuna.samplers.CmaEsSampler(
            seed=s.seed, n_startup_trials=s.startup_trials, warn_independent_sampling=False,
            independent_sampler=optuna.samplers.TPESampler(seed=s.seed))
    # the constraints: each trial's `set_constraint` values (`_Tell`)
    return optuna.samplers.TPESampler(seed=s.seed, n_startup_trials=s.startup_trials,
                                      constant_liar=True, multivariate=True)


def MakePruner(spec: TuneSpec):
    import optuna

    s = spec.search
    if s.pareto or s.pruner == "none":
        return optuna.pruners.NopPruner()
    if s.pruner == "hyperband":
        return optuna.pruners.HyperbandPruner(min_resource=1,
                                              max_resource=spec.truths.samples,
                                              reduction_factor=3)
    return optuna.pruners.SuccessiveHalvingPruner(min_resource=1, reduction_factor=3)


def Storage(out_dir: Path):
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend, JournalFileOpenLock

    path = str(out_dir / JOURNAL)
    return JournalStorage(JournalFileBackend(path, lock_obj=JournalFileOpenLock(path)))


def OpenStudy(spec: TuneSpec, ctrl: ControllerSearch, problem: Problem, storage, resume: bool,
              log=sys.stderr):
    """The controller's study: created (the enqueued trials added), or with `resume` loaded
    and checked against the spec; a trial an interrupt left running is failed and enqueued
    again."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    name = StudyName(ctrl, spec)
    exists = name in [s.study_name for s in optuna.get_all_study_summaries(storage)]
    directions = ["minimize"] * (2 if spec.search.pareto else 1)
    fingerprint = _Fingerprint(spec, ctrl, problem)
    if exists and not resume:
        raise ConfigError(f"--out: its {JOURNAL} already holds the study '{name}'; pass "
                          f"--resume to continue it, or choose another --out")
    if exists:
        study = optuna.load_study(study_name=name, storage=storage,
                                  sampler=MakeSampler(spec), pruner=MakePruner(spec))
        if study.user_attrs.get("fingerprint") != fingerprint:
            raise ConfigError(f"--resume: the study '{name}' in {JOURNAL} was made from "
                              f"another spec (truths, objective, constraints, search space "
                              f"or sampler differ); resume with the spec it was made from")
        for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
            study.tell(t.number, state=TrialState.FAIL)
            study.enqueue_trial(t.params, user_attrs={"source": f"rerun of trial {t.number}"})
            print(f"{ctrl.name}: trial {t.number} was left running; failed, its parameters "
                  f"enqueued again", file=log, flush=True)
        return study
    study = optuna.create_study(study_name=name, storage=storage, directions=directions,
                                sampler=MakeSampler(spec), pruner=MakePruner(spec))
    study.set_user_attr("fingerprint", fingerprint)
    study.set_user_attr("wall_s", 0.0)
    for source, params, moved in problem.Enqueued():
        if moved:
            print(f"{ctrl.name}: the {source} clipped into the search box: "
                  f"{', '.join(moved)}", file=log, flush=True)
        study.enqueue_trial(params, user_attrs={"source": source, "clipped": moved})
    return study


def Suggest(trial, ctrl: ControllerSearch) -> dict:
    """The trial's parameters (the enqueued ones come back as given)."""
    out = {}
    for p in ctrl.parameters:
        if p.distribution == "choice":
            out[p.name] = trial.suggest_categorical(p.name, list(p.choices))
        else:
            out[p.name] = trial.suggest_float(p.name, p.low, p.high,
                                              log=p.distribution == "loguniform")
    return out


class _Quiet:
    """The runner's progress, kept silent (the study prints one line per trial)."""

    def Add(self, row):
        pass

    def Show(self, force=False):
        pass

    def Finish(self):
        pass


def RunBatch(study, trials: list, spec: TuneSpec, problem: Problem, client, log=sys.stderr,
             run=None) -> None:
    """Evaluates the asked trials truth by truth (module docstring, 2–3) and tells them. A
    signal is acted on between Optuna's calls only (`TuneController`): after each truth, or
    at a poll of the runs."""
    with interrupts.Deferred():
        _RunBatch(study, trials, spec, problem, client, log, run)


def _RunBatch(study, trials, spec, problem, client, log, run) -> None:
    from optuna.trial import TrialState

    from pa10_drake.sweeps.sweep_runner import Execute

    ctrl = problem.ctrl
    metrics = _Metrics(spec)
    live = {t.number: (t, CandidateValues(ctrl, Suggest(t, ctrl))) for t in trials}
    results: dict[int, list[dict]] = {n: [] for n in live}
    n_truths = spec.truths.samples
    for k in range(n_truths):
        if not live:
            break
        tasks = []
        for n, (_, fields) in live.items():
            tasks += problem.Tasks(n, fields, [k], metrics)
        rows: dict[int, list[dict]] = {n: [] for n in live}
        Execute(tasks, client, lambda row: rows[row["cell"] // CELL].append(row), _Quiet(),
                run=run)
        for n in list(live):
            trial, _ = live[n]
            res = TruthResult(rows[n], spec, ctrl)
            results[n].append(res)
            cons = ConstraintValues(results[n], spec)
            values = Values(results[n], spec)
            trial.set_user_attr("truths", Jsonable([
                {key: r[key] for key in ("P", "F", "J", "stops", "loss", "sat", "rate")}
                for r in results[n]]))
            trial.set_user_attr("constraints", cons)
            if not Feasible(cons):
                trial.set_user_attr("complete_truths", False)
                trial.set_user_attr("why", res["why"] + [f"truth {k}: constraints {cons}"])
                _Tell(study, trial, cons, _Penalised(values, cons, spec))
                del live[n]
                _Line(log, ctrl, trial.number, "infeasible", k + 1, values, cons)
                continue
            if k + 1 == n_truths:
                trial.set_user_attr("complete_truths", True)
                _Tell(study, trial, cons, values)
                del live[n]
                _Line(log, ctrl, trial.number, "complete", k + 1, values, cons)
                continue
            if not spec.search.pareto:
                trial.report(values[0], k + 1)
                if trial.should_prune():
                    trial.set_user_attr("complete_truths", False)
                    _Tell(study, trial, cons, state=TrialState.PRUNED)
                    del live[n]
                    _Line(log, ctrl, trial.number, "pruned", k + 1, values, cons)
        interrupts.Check()  # here, with every trial of this truth told whole


def _Penalised(values, cons, spec: TuneSpec):
    """What an infeasible trial tells: its values (TPE reads the constraints), for CMA-ES
    (no constraints) plus the violation, so the sampler moves away."""
    if spec.search.sampler != "cmaes":
        return values
    violation = sum(max(c, 0.0) for c in cons)
    return [v + NO_METRICS_VALUE * min(violation, 1.0) for v in values]


def _Line(log, ctrl, number, state, truths, values, cons) -> None:
    v = ", ".join(f"{x:.4g}" for x in values)
    print(f"{ctrl.name}: trial {number} {state} after {truths} truth(s): value {v}"
          + ("" if Feasible(cons) else f"; constraints {[round(c, 4) for c in cons]}"),
          file=log, flush=True)


def _Imported(t) -> bool:
    """A trial another study ran (`ImportTrials`)."""
    return bool(t.user_attrs.get("imported"))


def Finished(study) -> int:
    """The trials that count against the budget: complete and pruned, not imported."""
    return sum(t.state.name in ("COMPLETE", "PRUNED") and not _Imported(t)
               for t in study.get_trials(deepcopy=False))


def TuneController(spec: TuneSpec, ctrl: ControllerSearch, client, out_dir: Path,
                   resume: bool = False, log=sys.stderr, problem: Problem | None = None,
                   run=None, import_from: list | None = None) -> dict:
    """The study of one controller (module docstring), run until the stopping rule holds or
    the budget is spent; returns its record. `import_from`: folders whose studies' trials
    are added first (`ImportTrials`).

    A signal is acted on only between Optuna's calls (`interrupts.Check`: before each batch,
    after each truth, at each poll of the runs): one raised inside a call can leave the
    journal's lock file behind (made, never removed), and the next write — the wall time in
    the `finally` — then waits out Optuna's 30 s grace period."""
    with interrupts.Deferred():
        return _TuneController(spec, ctrl, client, out_dir, resume, log, problem, run,
                               import_from)


def _TuneController(spec, ctrl, client, out_dir, resume, log, problem, run,
                    import_from) -> dict:
    problem = problem if problem is not None else Problem(spec, ctrl)
    study = OpenStudy(spec, ctrl, problem, Storage(out_dir), resume, log)
    if import_from:
        ImportTrials(study, spec, ctrl, problem, import_from, log)
    interrupts.Check()
    s = spec.search
    t0 = time.perf_counter()
    wall0 = float(study.user_attrs.get("wall_s", 0.0))
    print(f"{ctrl.name}: study '{study.study_name}', {Finished(study)} of {s.candidates} "
          f"trials done", file=log, flush=True)
    stopped_by = "budget"
    try:
        while True:
            interrupts.Check()
            done = Finished(study)
            if done >= s.candidates:
                stopped_by = "budget"
                break
            if Converged(BestCurve(study.get_trials(deepcopy=False), spec), spec):
                stopped_by = "converged"
                break
            trials = [study.ask() for _ in range(min(s.batch, s.candidates - done))]
            RunBatch(study, trials, spec, problem, client, log, run)
    finally:
        study.set_user_attr("wall_s", wall0 + time.perf_counter() - t0)
    return StudyRecord(study, spec, ctrl, problem, stopped_by)


def StudyRecord(study, spec: TuneSpec, ctrl: ControllerSearch, problem: Problem,
                stopped_by: str) -> dict:
    """The controller's record in tuning.json (and for the report and the plots)."""
    trials = study.get_trials(deepcopy=False)

    # why the wall range refuses a usable trial ('' if it does not; module docstring, 5)
    why = {t.number: problem.Admissible(CandidateValues(ctrl, t.params))
           for t in trials if _Usable(t)}
    refused = {n: w for n, w in why.items() if w}

    def Admissible(t):
        return t.number not in refused

    winner = Winner(trials, spec, Admissible)
    states = [t.state.name for t in trials]
    hand = next((t for t in trials if t.user_attrs.get("source") == "hand design"), None)

    def Row(t):
        return {"number": t.number, "state": t.state.name, "source": t.user_attrs.get("source"),
                "params": t.params, "values": t.values, "constraints":
                t.user_attrs.get("constraints"), "feasible": Feasible(t.user_attrs.get(
                    "constraints")), "usable": _Usable(t), "truths": t.user_attrs.get("truths"),
                "why": t.user_attrs.get("why"), "refused": refused.get(t.number)}

    record = {
        "name": ctrl.name, "study": study.study_name, "mode": "pareto" if spec.search.pareto
        else "single", "sampler": spec.search.sampler, "pruner": spec.search.pruner
        if not spec.search.pareto else "none",
        "scenarios": [sc.scenario for sc in ctrl.scenarios],
        "controller_tag": "!" + problem.kind, "fixed": ctrl.fixed,
        "trials_run": Finished(study),
        "complete": sum(s == "COMPLETE" and not _Imported(t) for s, t in zip(states, trials)),
        "pruned": sum(s == "PRUNED" and not _Imported(t) for s, t in zip(states, trials)),
        "failed": states.count("FAIL"),
        "infeasible": sum(t.state.name == "COMPLETE" and not _Usable(t) and not _Imported(t)
                          for t in trials),
        "runs": sum(2 * len(t.user_attrs.get("truths") or []) for t in trials
                    if not _Imported(t)),
        "imported": sum(_Imported(t) for t in trials),
        "imported_from": list(study.user_attrs.get("imported_from", [])),
        "wall_s": float(study.user_attrs.get("wall_s", 0.0)), "stopped_by": stopped_by,
        "best_curve": BestCurve(trials, spec),
        "winner": None if winner is None else winner.number,
        "winner_parameters": None if winner is None else winner.params,
        "winner_values": None if winner is None else winner.values,
        "winner_fields": None if winner is None else _Broadcast(
            CandidateValues(ctrl, winner.params), problem.param_bases),
        "hand_design": None if hand is None else Row(hand),
        "front": [Row(t) for t in Front(trials, Admissible)] if spec.search.pareto else None,
        "wall_range": problem.WallRange(),
        "refused_on_the_wall_range": sorted(refused),
        "trials": [Row(t) for t in trials],
    }
    return Jsonable(record)


def TunedFragment(records: list[dict], spec_path: str) -> str:
    """`diagrams/fragments/tuned_gains.yaml`: one block per controller (`_<name>`) with the
    winner's fixed overrides and fields, merged into the scenario files' controller blocks."""
    lines = [f"# Gains tuned by scripts/tune.py {spec_path} (docs/tuning.md): the chosen trial",
             "# of each controller's Optuna study over sampled truths. Scenario files inherit",
             "# `fragments/tuned_gains.yaml#_<controller>`.", ""]
    from pa10_drake.scenario.scenario_files import TaggedMapping

    data = {}
    for rec in records:
        if rec["winner_fields"] is None:
            continue
        block = ParseYaml(rec["fixed"], "fixed") or {}
        block = DeepMerge(block, Overrides(rec["winner_fields"], {}))
        block["controller"] = TaggedMapping(rec["controller_tag"], block.get("controller", {}))
        data[f"_{rec['name']}"] = block
    return "\n".join(lines) + DumpYaml(data)


def RunTuning(*, spec: TuneSpec, spec_path: str, out_dir: Path, workers: int | None = None,
              scheduler: str | None = None, controllers: list[str] | None = None,
              resume: bool = False, log=sys.stderr, client=None, run=None,
              import_from: list | None = None) -> list[dict]:
    """Tunes the spec's controllers (all, or `controllers`) and writes out_dir/study.journal,
    out_dir/tuning.json, out_dir/tuned_gains.yaml, out_dir/report.md and the plots. Every
    input is checked (each controller's scenarios loaded, its fields found) and `out_dir`
    taken (`results_folder.ResultsFolder`: one tuning per folder) before the cluster starts.
    `client`: an existing dask client (tests); `run`: the worker task (default `RunTask`).
    A signal (`common/interrupts.py`) stops the workers; the journal keeps every trial told
    and tuning.json the controllers done."""
    import dask.distributed  # noqa: F401  (imported before a signal may raise: Arm)
    import optuna  # noqa: F401

    from pa10_drake.simulation.results_folder import ResultsFolder

    chosen = [c for c in spec.controllers if controllers is None or c.name in controllers]
    if controllers is not None:
        unknown = set(controllers) - {c.name for c in spec.controllers}
        if unknown:
            raise ConfigError(f"--controllers: {', '.join(sorted(unknown))} not in the spec "
                              f"({', '.join(c.name for c in spec.controllers)})")
    problems = [Problem(spec, ctrl) for ctrl in chosen]
    if (out_dir / JOURNAL).exists() and not resume:
        raise ConfigError(f"--out: {out_dir} already holds {JOURNAL}; pass --resume to "
                          f"continue its studies, or choose another --out")
    if resume and not (out_dir / JOURNAL).exists():
        raise ConfigError(f"--resume: {out_dir / JOURNAL}: no such file (nothing to resume)")
    for src in import_from or []:
        if not (Path(src) / JOURNAL).is_file():
            raise ConfigError(f"--import-trials: {Path(src) / JOURNAL}: no such file (a "
                              f"folder of an earlier scripts/tune.py run)")
        if Path(src).resolve() == out_dir.resolve():
            raise ConfigError(f"--import-trials: {src} is --out itself (--resume continues "
                              f"its studies)")
    interrupts.Arm()  # from here a signal raises Interrupted (the folder is released)
    folder = ResultsFolder(out_dir)
    try:
        folder.Acquire(f"tuning {spec_path}", clear=False)  # one tuning per folder
        records = _Tune(spec, spec_path, out_dir, workers, scheduler, chosen, problems,
                        resume, log, client, run, import_from)
        (out_dir / "tuned_gains.yaml").write_text(TunedFragment(records, spec_path))
        from pa10_drake.tuning.tuning_report import WriteTuningReport

        WriteTuningReport(records, spec, out_dir)
    finally:
        folder.Release()
    return records


def _Summary(records: list[dict]) -> dict:
    return {r["name"]: {k: r[k] for k in ("mode", "sampler", "pruner", "trials_run",
                                          "complete", "pruned", "failed", "infeasible", "runs",
                                          "wall_s", "stopped_by", "winner", "winner_values",
                                          "imported")}
            for r in records}


def _Tune(spec, spec_path, out_dir, workers, scheduler, chosen, problems, resume, log,
          client, run, import_from=None) -> list[dict]:
    """The studies of `RunTuning` on a cluster; tuning.json after each controller."""
    from pa10_drake.sweeps.cluster import _Client, _Close, _WarmUp

    own = client is None
    cluster = None
    try:
        if own:
            client, cluster = _Client(workers, scheduler)
            client.run(_WarmUp)
        records = []
        for ctrl, problem in zip(chosen, problems):
            records.append(TuneController(spec, ctrl, client, out_dir, resume, log, problem,
                                          run, import_from))
            with interrupts.Deferred():  # never a half-written tuning.json
                (out_dir / "tuning.json").write_text(json.dumps(Jsonable(
                    {"spec": spec_path, "summary": _Summary(records),
                     "controllers": records}), indent=1))
            interrupts.Check()
    finally:
        if own:
            with interrupts.Deferred():
                _Close(client, cluster, kill=interrupts.Received() is not None)
    return records
