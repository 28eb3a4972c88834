"""The typed spec of `scripts/tune.py` (`diagrams/tuning/*.yaml`): one robust tuning procedure
for every controller (docs/tuning.md).

    truths:        # the sampled truths every candidate is judged on (the sweeps' random block)
      samples: 16
      seed: 7
      inherit: [../fragments/truth_distribution.yaml]   # its fields first (sweep_spec)
      fields: [{field: robot.drive.stiffness_k1, distribution: scale_uniform, ...}, ...]
    objective: {position_metric: position_error_mm.rms, position_scale: 0.1,
                force_metric: force_error_N.std, force_scale: 0.05, percentile: 90,
                pareto_force_bound: 0.05, pareto_reference: [1.0, 0.2]}
    constraints: {max_saturated_fraction: 0.01, max_torque_rate_rms: 1.0e4}
    search: {candidates: 64, batch: 4, sampler: tpe, pruner: successive_halving,
             min_trials: 24, improvement: 0.02, startup_trials: 10, seed: 0, pareto: false}
    controllers:
      - name: multirate
        scenarios: [{scenario: diagrams/fig4_line.yaml#multirate},
                    {scenario: diagrams/fig7_force.yaml#multirate_1N, duration: 5.0}]
        fixed: "{controller: {deflection_compensation: true}}"   # YAML overrides, every run
        parameters:
          - {name: kp, distribution: loguniform, low: 1000.0, high: 16000.0}
          - {name: zeta, distribution: uniform, low: 0.5, high: 1.2}
          - {name: friction_velocity, distribution: choice, choices: [reference, trajectory]}
        apply:
          - {field: controller.gains.kp_motion, rule: set, source: kp}
          - {field: controller.gains.kd_motion, rule: damping, source: kp, ratio: zeta}
          - {field: controller.collocated_kd, rule: scale, source: d, base: [675.0, ...]}

Rules (`APPLY_RULES`): `set` (the parameter's value, every entry of a list field), `scale`
(base × value, entry by entry; with `entries`, only those, so two parameters can scale two
groups of one list), `damping` (K_d = 2 ζ √K_p, entry by entry, ζ the `ratio`
parameter), `pi_ratio` (K_I = value × K_P: the `ratio` parameter times the `source` field
just set). A controller's search space and budget are its own; the procedure, the truths,
the objective and the constraints are the same for all.

`search.candidates` is the trial budget of each controller's Optuna study (the same for
all); `search.pareto` (or `scripts/tune.py --pareto`) makes the study two-objective
(`tuning_search.py`).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types as given.
import dataclasses
import math
import typing
from pathlib import Path

from pa10_drake.common.config_check import CheckSeed, CheckYamlTypes, ConfigError
from pa10_drake.scenario.scenario_files import DumpYaml
from pa10_drake.sweeps.sweep_spec import (
    MAX_RUNS,
    ExpandRandomInherit,
    RandomSpec,
    ReadSpecMapping,
    SplitPath,
    _CheckRandomField,
)

PARAMETER_DISTRIBUTIONS = ("uniform", "loguniform", "choice")
SAMPLERS = ("tpe", "cmaes")
PRUNERS = ("successive_halving", "hyperband", "none")
APPLY_RULES = ("set", "scale", "damping", "pi_ratio")


@dataclasses.dataclass
class TuneParameter:
    """One searched quantity of a controller."""

    name: str = ""
    distribution: str = ""  # uniform | loguniform | choice
    low: typing.Optional[float] = None
    high: typing.Optional[float] = None
    choices: typing.List[str] = dataclasses.field(default_factory=list)  # choice only


@dataclasses.dataclass
class ApplyRule:
    """How parameters become scenario fields (module docstring)."""

    field: str = ""
    rule: str = "set"
    source: str = ""  # a parameter name (set, scale, damping: K_p) or a field (pi_ratio)
    ratio: str = ""  # damping: the ζ parameter; pi_ratio: the ratio parameter
    base: typing.List[float] = dataclasses.field(default_factory=list)  # scale only
    # scale: only these entries (0-based) take base × value; the others keep what an
    # earlier rule gave the field (else the base)
    entries: typing.List[int] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class TuneScenario:
    scenario: str = ""  # path.yaml#name
    duration: typing.Optional[float] = None  # [s] (None: the scenario's own)


@dataclasses.dataclass
class ControllerSearch:
    name: str = ""
    scenarios: typing.List[TuneScenario] = dataclasses.field(default_factory=list)
    fixed: str = "{}"  # YAML overrides applied to every run of this controller
    parameters: typing.List[TuneParameter] = dataclasses.field(default_factory=list)
    apply: typing.List[ApplyRule] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class Objective:
    """J = P/P₀ + F/F₀ per truth (the motion and the force scenario's metric over their
    reference scales); the candidate's score is J's `percentile` over the truths."""

    position_metric: str = "position_error_mm.rms"
    position_scale: float = 0.1  # [mm] P₀
    force_metric: str = "force_error_N.std"
    force_scale: float = 0.05  # [N] F₀
    percentile: float = 90.0
    # two-objective mode (search.pareto): the shipped point is the front's lowest position
    # p90 whose force p90 is within this bound [N] (else the lowest force p90)
    pareto_force_bound: float = 0.05
    # the hypervolume's reference point [position unit, force unit] (the stopping rule)
    pareto_reference: typing.List[float] = dataclasses.field(
        default_factory=lambda: [1.0, 0.2])


@dataclasses.dataclass
class Constraints:
    """A candidate is feasible only if every run on every truth keeps these."""

    max_saturated_fraction: float = 0.01  # [-] of samples, the worst joint
    max_torque_rate_rms: float = 1.0e4  # [N·m/s], the worst joint (declared for the drives)
    # (also, always: status ok — no safety stop — and no contact loss in the force scenario)


@dataclasses.dataclass
class Search:
    """One Optuna study per controller (`tuning_search.py`), the same budget for each."""

    candidates: int = 64  # the trial budget per controller (complete + pruned trials)
    batch: int = 4  # trials asked per round; their truths run together on the cluster
    sampler: str = "tpe"  # tpe (with the constraints) | cmaes (constraints as a penalty)
    pruner: str = "successive_halving"  # successive_halving | hyperband | none
    # the stopping rule: from min_trials on, stop once the best improved by less than
    # `improvement` (relative) over the last third of the trials
    min_trials: int = 24
    improvement: float = 0.02
    startup_trials: int = 10  # the sampler's random start (after the enqueued trials)
    seed: int = 0
    include_scenario_values: bool = True  # enqueued: the scenario's own gains
    include_hand_design: bool = True  # enqueued: the hand design (control/flexible_joint.py)
    pareto: bool = False  # two objectives: p90 of the position and of the force metric


@dataclasses.dataclass
class TuneSpec:
    truths: RandomSpec = dataclasses.field(default_factory=RandomSpec)
    objective: Objective = dataclasses.field(default_factory=Objective)
    constraints: Constraints = dataclasses.field(default_factory=Constraints)
    search: Search = dataclasses.field(default_factory=Search)
    controllers: typing.List[ControllerSearch] = dataclasses.field(default_factory=list)


def LoadTuneSpec(path: typing.Union[str, Path], *, candidates: typing.Optional[int] = None,
                 truths: typing.Optional[int] = None, pareto: typing.Optional[bool] = None,
                 sampler: typing.Optional[str] = None) -> TuneSpec:
    """Reads and checks a spec, with the command line's overrides: `candidates` replaces
    search.candidates (min_trials capped at it), `truths` truths.samples, `pareto`
    search.pareto, `sampler` search.sampler. Raises ConfigError naming the file and the field,
    or the option (`--candidates`, `--truths`, `--sampler`) — before any cluster starts."""
    from pydrake.common.yaml import yaml_load_typed

    for option, value in (("--candidates", candidates), ("--truths", truths)):
        if value is not None and not 1 <= value <= MAX_RUNS:
            raise ConfigError(f"{option}: {value}; must be an integer in [1, {MAX_RUNS:,}]")
    if sampler is not None and sampler not in SAMPLERS:
        raise ConfigError(f"--sampler: '{sampler}'; valid: {', '.join(SAMPLERS)}")
    path = Path(path)
    data = ReadSpecMapping(path, "a tuning spec is a mapping (truths, objective, constraints, "
                                 "search, controllers)")
    try:
        if isinstance(data.get("truths"), dict):
            data["truths"] = ExpandRandomInherit(data["truths"], path.parent, "truths")
        CheckYamlTypes(data, TuneSpec)
        try:
            spec = yaml_load_typed(schema=TuneSpec, data=DumpYaml(data))
        except (RuntimeError, ValueError) as e:
            raise ConfigError(str(e)) from None
        if candidates is not None:
            spec.search.candidates = candidates
            spec.search.min_trials = min(spec.search.min_trials, candidates)
        if truths is not None:
            spec.truths.samples = truths
        if pareto is not None:
            spec.search.pareto = pareto
        if sampler is not None:
            spec.search.sampler = sampler
        ValidateTuneSpec(spec)
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
    return spec


def TuningRuns(spec: TuneSpec) -> int:
    """The most runs one controller's study makes: every trial of the budget on every truth,
    two scenarios each (pruned and infeasible trials stop early and make fewer)."""
    return 2 * spec.search.candidates * spec.truths.samples


def ValidateTuneSpec(spec: TuneSpec) -> None:
    """Checks that need no scenario; raises ConfigError naming the field."""
    if spec.truths.samples < 1:
        raise ConfigError("truths.samples: give at least one sampled truth")
    CheckSeed("truths", "seed", spec.truths.seed)
    for i, f in enumerate(spec.truths.fields):
        _CheckRandomField(f"truths.fields[{i}]", f)
    s = spec.search
    CheckSeed("search", "seed", s.seed)
    enqueued = int(s.include_scenario_values) + int(s.include_hand_design)
    if not (s.candidates >= max(1, enqueued) and s.batch >= 1 and 1 <= s.min_trials
            <= s.candidates and 0 < s.improvement < 1 and s.startup_trials >= 0):
        raise ConfigError(
            f"search: candidates {s.candidates}, batch {s.batch}, min_trials {s.min_trials}, "
            f"improvement {s.improvement}, startup_trials {s.startup_trials}; need "
            f"candidates ≥ the {enqueued} enqueued trials (and ≥ 1), batch ≥ 1, 1 ≤ "
            f"min_trials ≤ candidates, improvement in (0, 1), startup_trials ≥ 0")
    if s.sampler not in SAMPLERS:
        raise ConfigError(f"search.sampler: '{s.sampler}'; valid: {', '.join(SAMPLERS)}")
    if s.pruner not in PRUNERS:
        raise ConfigError(f"search.pruner: '{s.pruner}'; valid: {', '.join(PRUNERS)}")
    if TuningRuns(spec) > MAX_RUNS:
        raise ConfigError(f"search: candidates {s.candidates} × truths.samples "
                          f"{spec.truths.samples} × 2 scenarios make {TuningRuns(spec):,} "
                          f"runs per controller; at most {MAX_RUNS:,}")
    o = spec.objective
    if not (o.position_scale > 0 and o.force_scale > 0 and 0 < o.percentile <= 100):
        raise ConfigError("objective: position_scale and force_scale must be > 0, percentile "
                          "in (0, 100]")
    if not (o.pareto_force_bound > 0 and len(o.pareto_reference) == 2
            and all(math.isfinite(x) and x > 0 for x in o.pareto_reference)):
        raise ConfigError(f"objective: pareto_force_bound {o.pareto_force_bound} must be > 0 "
                          f"and pareto_reference {o.pareto_reference} two finite values > 0 "
                          f"[position, force]")
    c = spec.constraints
    if not (0 <= c.max_saturated_fraction <= 1 and c.max_torque_rate_rms > 0):
        raise ConfigError("constraints: max_saturated_fraction in [0, 1], "
                          "max_torque_rate_rms > 0")
    if not spec.controllers:
        raise ConfigError("controllers: give at least one controller to tune")
    names = [c.name for c in spec.controllers]
    for i, ctrl in enumerate(spec.controllers):
        where = f"controllers[{i}]"
        if not ctrl.name or names.index(ctrl.name) != i:
            raise ConfigError(f"{where}.name: '{ctrl.name}' must be set and unique")
        if len(ctrl.scenarios) != 2:
            raise ConfigError(f"{where}.scenarios: give the motion scenario and the force "
                              f"scenario (2 entries), got {len(ctrl.scenarios)}")
        for j, sc in enumerate(ctrl.scenarios):
            if "#" not in sc.scenario:
                raise ConfigError(f"{where}.scenarios[{j}].scenario: '{sc.scenario}' must be "
                                  f"path.yaml#name")
            if sc.duration is not None and not sc.duration > 0:
                raise ConfigError(f"{where}.scenarios[{j}].duration: must be > 0 s")
        if not ctrl.parameters:
            raise ConfigError(f"{where}.parameters: empty; give at least one parameter to "
                              f"search (e.g. {{name: kp, distribution: loguniform, low: "
                              f"1000.0, high: 16000.0}})")
        params = [p.name for p in ctrl.parameters]
        for j, p in enumerate(ctrl.parameters):
            pw = f"{where}.parameters[{j}]"
            if not p.name or params.index(p.name) != j:
                raise ConfigError(f"{pw}.name: '{p.name}' must be set and unique")
            if p.distribution not in PARAMETER_DISTRIBUTIONS:
                raise ConfigError(f"{pw}.distribution: '{p.distribution}'; valid: "
                                  f"{', '.join(PARAMETER_DISTRIBUTIONS)}")
            if p.distribution == "choice":
                if len(p.choices) < 2:
                    raise ConfigError(f"{pw}.choices: a choice needs at least two values")
            elif not (p.low is not None and p.high is not None and math.isfinite(p.low)
                      and math.isfinite(p.high) and p.low < p.high
                      and (p.distribution == "uniform" or p.low > 0)):
                raise ConfigError(f"{pw}: low < high finite (and > 0 for loguniform), got "
                                  f"{p.low}, {p.high}")
        if not ctrl.apply:
            raise ConfigError(f"{where}.apply: empty; give the rules that set scenario fields "
                              f"from the parameters (e.g. {{field: controller.gains.kp_motion,"
                              f" rule: set, source: kp}})")
        for j, a in enumerate(ctrl.apply):
            aw = f"{where}.apply[{j}]"
            SplitPath(a.field)
            if a.rule not in APPLY_RULES:
                raise ConfigError(f"{aw}.rule: '{a.rule}'; valid: {', '.join(APPLY_RULES)}")
            if a.rule != "pi_ratio" and a.source not in params:
                raise ConfigError(f"{aw}.source: '{a.source}' is not a parameter of "
                                  f"{ctrl.name} ({', '.join(params)})")
            if a.rule in ("damping", "pi_ratio") and a.ratio not in params:
                raise ConfigError(f"{aw}.ratio: '{a.ratio}' is not a parameter of {ctrl.name}")
            if a.rule == "scale" and not a.base:
                raise ConfigError(f"{aw}.base: a scale rule needs the base values")
            if a.entries and (a.rule != "scale"
                              or any(not 0 <= i < len(a.base) for i in a.entries)):
                raise ConfigError(f"{aw}.entries: {a.entries}; a scale rule's indices into "
                                  f"its base (0…{len(a.base) - 1})")
