"""scripts/tune.py's procedure (pa10_drake/tuning/tuning_search.py): the rules, the constraints,
the spec's checks and the shipped spec's plans; and small Optuna studies on 2 truths whose runs
are rigged (`_FakeRun`: metrics from the trial's gains, no simulation) — resumed from the
journal, a constraint respected, the hand design enqueued, the pruner pruning, the front — and
one of real short runs (2 truths) that resumes, respects a constraint and starts from the
hand design."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.tuning.tuning_search import (
    CandidateValues,
    ConstraintValues,
    Problem,
    TruthResult,
    TunedFragment,
    Values,
)
from pa10_drake.tuning.tuning_spec import LoadTuneSpec

REPO = Path(__file__).resolve().parent.parent
SPEC = REPO / "diagrams" / "tuning" / "tune.yaml"


def test_shipped_spec_plans_for_both_controllers_with_the_same_truths():
    spec = LoadTuneSpec(SPEC)
    assert [c.name for c in spec.controllers] == ["multirate", "conventional"]
    problems = [Problem(spec, c) for c in spec.controllers]
    assert problems[0].truths == problems[1].truths  # same seeded draws for both
    assert len(problems[0].truths) == spec.truths.samples >= 8
    # every candidate of each controller loads as a scenario (the field paths exist)
    from pa10_drake.scenario.scenario import LoadScenario

    for p in problems:
        enqueued = p.Enqueued()
        assert [e[0] for e in enqueued] == ["scenario values", "hand design"]
        assert not any(moved for _, _, moved in enqueued)  # both inside the search box
        for _, params, _ in enqueued:
            task = p.Tasks(1, CandidateValues(p.ctrl, params), [0], ["status"])[0]
            LoadScenario(filename=task["filename"], scenario_name=task["name"],
                         scenario_text=task["overrides"])
    # the scenario values read back through the rules are the scenario's own fields
    own = problems[0].ScenarioValues()
    back = CandidateValues(problems[0].ctrl, enqueued_params(problems[0], 0))
    for field, value in back.items():
        assert np.allclose(value, own[field]) if not isinstance(value, str) else value == own[
            field], field


def test_rules_set_scale_damping_and_pi_ratio():
    spec = LoadTuneSpec(SPEC)
    mr = spec.controllers[0]
    params = {"kp": 4000.0, "zeta": 0.5, "inner_d": 2.0, "inner_d_wrist": 1.0, "inner_i": 10.0,
              "feedforward_hz": 20.0, "friction_scale": 0.5, "friction_velocity": "trajectory",
              "force_gain": 1.0, "force_damping": 100.0, "sensor_hz": 10.0}
    v = CandidateValues(mr, params)
    assert v["controller.gains.kp_motion"] == 4000.0
    assert v["controller.gains.kd_motion"] == pytest.approx(2 * 0.5 * math.sqrt(4000.0))
    assert v["controller.collocated_kd"][0] == pytest.approx(1350.0)  # 2 × 675
    assert v["controller.collocated_ki"][0] == pytest.approx(13500.0)  # 10 × D
    assert v["controller.friction_velocity"] == "trajectory"


def _Row(truth, scenario, status="ok", rms=0.1, std=0.05, loss=0.0, sat=0.0, rate=100.0):
    return {"columns": {"truth": truth}, "scenario": scenario, "status": status, "message": "",
            "metrics": {"position_error_mm.rms": rms, "force_error_N.std": std,
                        "force_error_N.contact_loss_fraction": loss,
                        "torque.saturated_fraction": [sat] * 7,
                        "torque.rate_rms": [rate] * 7}}


def enqueued_params(problem, i):
    return problem.Enqueued()[i][1]


def test_value_is_the_percentile_of_the_summed_objective_and_constraints_bite():
    spec = LoadTuneSpec(SPEC)
    ctrl = spec.controllers[0]
    motion, force = ctrl.scenarios[0].scenario, ctrl.scenarios[1].scenario
    results = [TruthResult([_Row(k, motion, rms=0.1 * (k + 1)), _Row(k, force, std=0.05)],
                           spec, ctrl) for k in range(10)]
    J = np.array([(k + 1) + 1.0 for k in range(10)])  # rms/0.1 + std/0.05
    assert Values(results, spec) == [pytest.approx(np.percentile(J, 90))]
    cons = ConstraintValues(results, spec)
    assert all(c <= 0 for c in cons)
    for index, bad in ((0, dict(status="tracking_error")), (1, dict(loss=0.01)),
                       (2, dict(sat=0.02)), (3, dict(rate=2e4))):
        spoiled = results[:-1] + [TruthResult([_Row(9, motion), _Row(9, force, **bad)], spec,
                                              ctrl)]
        cons = ConstraintValues(spoiled, spec)
        assert cons[index] > 0 and sum(c > 0 for c in cons) == 1, (bad, cons)
    spec.search.pareto = True
    assert Values(results, spec) == [pytest.approx(np.percentile(0.1 * (1 + np.arange(10)), 90)),
                                     pytest.approx(0.05)]


def test_fragment_is_tagged_and_loads_into_the_scenarios(tmp_path):
    spec = LoadTuneSpec(SPEC)
    records = []
    for ctrl, tag in zip(spec.controllers, ("!MultirateOsc", "!Osc")):
        p = Problem(spec, ctrl)
        params = enqueued_params(p, 1)
        from pa10_drake.tuning.tuning_search import _Broadcast
        records.append({"name": ctrl.name, "fixed": ctrl.fixed, "controller_tag": tag,
                        "winner_fields": _Broadcast(CandidateValues(ctrl, params),
                                                    p.param_bases)})
    text = TunedFragment(records, "diagrams/tuning/tune.yaml")
    fragment = tmp_path / "tuned.yaml"
    fragment.write_text(text)
    from pa10_drake.scenario.scenario import LoadScenario

    s = LoadScenario(filename=REPO / "diagrams" / "fig4_line.yaml", scenario_name="multirate",
                     scenario_text=f"{{inherit: ['{fragment}#_multirate']}}")
    assert s.controller.deflection_compensation
    assert s.controller.collocated_kd is not None


@pytest.mark.parametrize("text, words", [
    ("{truths: {samples: 0}, controllers: []}", "truths.samples"),
    ("{truths: {samples: 4}, search: {stage1_truths: 9}, controllers: []}", "search"),
    ("{truths: {samples: 4}, search: {sampler: random}, controllers: []}", "search.sampler"),
    ("{truths: {samples: 4}, search: {pruner: median}, controllers: []}", "search.pruner"),
    ("{truths: {samples: 4}, search: {candidates: 4, min_trials: 5}, controllers: []}",
     "min_trials"),
    ("{truths: {samples: 4}, objective: {pareto_reference: [1.0]}, controllers: []}",
     "pareto_reference"),
    ("{truths: {samples: 4}, controllers: [{name: a, scenarios: "
     "[{scenario: diagrams/fig4_line.yaml#multirate}]}]}", "controllers[0].scenarios"),
    ("{truths: {samples: 4}, controllers: [{name: a, scenarios: "
     "[{scenario: x.yaml#a}, {scenario: y.yaml#b}], parameters: [{name: kp, distribution: "
     "gaussian}]}]}", "controllers[0].parameters[0].distribution"),
    ("{truths: {samples: 4}, controllers: [{name: a, scenarios: "
     "[{scenario: x.yaml#a}, {scenario: y.yaml#b}], parameters: [{name: kp, distribution: "
     "uniform, low: 1, high: 2}], apply: [{field: controller.period, rule: set, source: kq}]}]}",
     "controllers[0].apply[0].source"),
    ("{truths: {samples: 4}, controlers: []}", "controlers"),
])
def test_bad_specs_are_named(tmp_path, text, words):
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace("]", r"\]")):
        LoadTuneSpec(path)


def test_scale_entries_compose_two_groups_of_one_list():
    spec = LoadTuneSpec(SPEC)
    mr = spec.controllers[0]
    params = {p.name: (p.low if p.distribution != "choice" else p.choices[0])
              for p in mr.parameters}
    params.update(inner_d=2.0, inner_d_wrist=0.5)
    d = CandidateValues(mr, params)["controller.collocated_kd"]
    assert d == pytest.approx([1350.0, 1350.0, 382.0, 382.0, 5.0, 5.0, 3.0])


def test_tuning_and_monte_carlo_sample_the_project_distribution_with_other_seeds():
    """Both inherit diagrams/fragments/truth_distribution.yaml (the same fields), with their
    own seeds, so no tuning truth is among the Monte-Carlo's; the drive stiffness stays at or
    below the catalogue's (an upper bound) and the identified stiffness follows it."""
    from pa10_drake.sweeps.sweep_plan import DrawSamples, PlanSweep
    from pa10_drake.sweeps.sweep_spec import LoadSweepSpec

    tune = LoadTuneSpec(SPEC)
    mc = LoadSweepSpec(REPO / "diagrams" / "sweeps" / "montecarlo.yaml")
    assert tune.truths.inherit == mc.random.inherit == ["../fragments/truth_distribution.yaml"]
    assert [f.field for f in tune.truths.fields] == [f.field for f in mc.random.fields]
    assert tune.truths.seed != mc.random.seed
    drive = next(f for f in mc.random.fields if f.field == "robot.drive.stiffness_k1")
    assert drive.high <= 1.0 and "drive_estimate.stiffness_k1" in drive.also
    plan = PlanSweep(mc)
    bases = plan.refs[0].bases
    a = DrawSamples(mc.random, bases)
    b = DrawSamples(tune.truths, bases)
    assert not any(x == y for x in a for y in b)


# ---------------------------------------------------------------------------------------
# Small studies: 2 truths, the runs rigged (no simulation), an in-process Dask client

FIG4 = REPO / "diagrams" / "fig4_line.yaml"
FIG7 = REPO / "diagrams" / "fig7_force.yaml"
CALLS: list = []  # every rigged run (the client's workers are threads of this process)


def _StudySpec(tmp_path, search=", batch: 2", truths=2, pruner="none", candidates=4,
               objective="{}", constraints="{}", durations=(0.1, 0.1), fixed=""):
    path = tmp_path / "tune.yaml"
    path.write_text(f"""
objective: {objective}
constraints: {constraints}
truths: {{samples: {truths}, seed: 1,
          fields: [{{field: robot.wall.stiffness, distribution: uniform, low: 4.0e4,
                    high: 6.0e4}}]}}
search: {{candidates: {candidates}, min_trials: {candidates}, startup_trials: 2, seed: 0,
          pruner: {pruner}{search}}}
controllers:
  - name: conventional
    fixed: "{fixed}"
    scenarios: [{{scenario: {FIG4}#conventional, duration: {durations[0]}}},
                {{scenario: {FIG7}#conventional_1N, duration: {durations[1]}}}]
    parameters:
      - {{name: kp, distribution: loguniform, low: 1000.0, high: 64000.0}}
      - {{name: zeta, distribution: uniform, low: 0.5, high: 1.2}}
    apply:
      - {{field: controller.gains.kp_motion, rule: set, source: kp}}
      - {{field: controller.gains.kd_motion, rule: damping, source: kp, ratio: zeta}}
""")
    return path


def _FakeRun(task: dict) -> dict:
    """A rigged run: Fig 4 RMS falls with K_mp (0.1 mm at 4000), the torque saturates above
    K_mp 6000 (infeasible: the conventional hand design's 8000 is there), force std 0.05 N
    × (1 + ζ); truth k adds 1 % per k."""
    from pa10_drake.scenario.scenario_files import ParseYaml

    CALLS.append((task["cell"], task["scenario"]))
    gains = ParseYaml(task["overrides"], "overrides")["controller"]["gains"]
    kp, kd = gains["kp_motion"][0], gains["kd_motion"][0]
    zeta = kd / (2 * math.sqrt(kp))
    k = task["columns"]["truth"]
    bad = task.get("rig_bad", 0.0)
    metrics = {m: None for m in task["metrics"]}
    metrics.update({"position_error_mm.rms": 0.1 * 4000.0 / kp * (1 + 0.01 * k) + bad,
                    "force_error_N.std": 0.05 * (1 + zeta) * (1 + 0.01 * k),
                    "force_error_N.contact_loss_fraction": 0.0,
                    "torque.saturated_fraction": [0.05 if kp > 6000.0 and not task.get(
                        "rig_no_sat") else 0.0] * 7,
                    "torque.rate_rms": [100.0] * 7})
    return {"cell": task["cell"], "scenario": task["scenario"], "columns": task["columns"],
            "values": {}, "status": "ok", "message": "", "metrics": metrics}


@pytest.fixture(scope="module")
def client():
    from dask.distributed import Client

    c = Client(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None)
    yield c
    c.close()


def _Tune(tmp_path, client, spec_path, out, run=_FakeRun, **kw):
    import io

    from pa10_drake.tuning.tuning_search import RunTuning

    spec = LoadTuneSpec(spec_path, candidates=kw.pop("candidates", None),
                        pareto=kw.pop("pareto", None), sampler=kw.pop("sampler", None))
    return RunTuning(spec=spec, spec_path=str(spec_path), out_dir=out, client=client, run=run,
                     log=io.StringIO(), **kw)[0]


def test_a_study_enqueues_the_scenario_values_and_the_hand_design(tmp_path, client):
    from pa10_drake.control.flexible_joint import ConventionalHandDesign

    rec = _Tune(tmp_path, client, _StudySpec(tmp_path), tmp_path / "out")
    t0, t1 = rec["trials"][0], rec["trials"][1]
    assert (t0["source"], t1["source"]) == ("scenario values", "hand design")
    own = LoadScenarioGains("conventional")
    assert t0["params"]["kp"] == pytest.approx(own[0])
    assert t0["params"]["zeta"] == pytest.approx(own[1] / (2 * math.sqrt(own[0])))
    hand = ConventionalHandDesign()
    assert t1["params"]["kp"] == pytest.approx(hand["kp_motion"])
    assert t1["params"]["zeta"] == pytest.approx(hand["kd_motion"] /
                                                 (2 * math.sqrt(hand["kp_motion"])))
    assert rec["hand_design"]["number"] == 1


def LoadScenarioGains(name):
    from pa10_drake.scenario.scenario import LoadScenario

    s = LoadScenario(filename=FIG4, scenario_name=name)
    return s.controller.gains.kp_motion[0], s.controller.gains.kd_motion[0]


def test_an_infeasible_trial_is_never_the_chosen_one(tmp_path, client):
    """The hand design (K_mp 8000) has the lowest value of the rigged runs but saturates:
    it is told with its constraints and the feasible best is chosen."""
    rec = _Tune(tmp_path, client, _StudySpec(tmp_path, candidates=6), tmp_path / "out")
    hand = rec["hand_design"]
    assert not hand["feasible"] and hand["constraints"][2] > 0
    assert hand["values"][0] < rec["winner_values"][0]  # better value, yet not chosen
    chosen = rec["trials"][rec["winner"]]
    assert chosen["feasible"] and chosen["usable"] and chosen["params"]["kp"] <= 6000.0
    assert all(t["values"][0] >= chosen["values"][0] for t in rec["trials"] if t["usable"])
    summary = json.loads((tmp_path / "out" / "tuning.json").read_text())["summary"]
    assert summary["conventional"]["trials_run"] == 6
    assert summary["conventional"]["stopped_by"] in ("budget", "converged")


def test_a_study_resumes_from_its_journal_without_repeating_a_trial(tmp_path, client):
    spec, out = _StudySpec(tmp_path), tmp_path / "out"
    CALLS.clear()
    first = _Tune(tmp_path, client, spec, out)
    assert first["trials_run"] == 4
    made = list(CALLS)
    with pytest.raises(ConfigError, match="already holds study.journal; pass --resume"):
        _Tune(tmp_path, client, spec, out)
    CALLS.clear()
    more = tmp_path / "more.yaml"  # a larger budget: the same study
    more.write_text(spec.read_text().replace("candidates: 4, min_trials: 4",
                                             "candidates: 7, min_trials: 7"))
    second = _Tune(tmp_path, client, more, out, resume=True)
    assert second["trials_run"] == 7
    assert [t["number"] for t in second["trials"]] == list(range(7))
    # only the new trials ran (the hand design of trial 1 stops at its first truth)
    assert {c // 10_000 for c, _ in CALLS} == {4, 5, 6}
    assert not set(CALLS) & set(made)
    assert [t["params"] for t in second["trials"][:4]] == [t["params"] for t in first["trials"]]
    edited = tmp_path / "edited.yaml"
    edited.write_text(spec.read_text().replace("high: 64000.0", "high: 32000.0"))
    with pytest.raises(ConfigError, match="made from another spec"):
        _Tune(tmp_path, client, edited, out, resume=True)
    with pytest.raises(ConfigError, match="--resume: .*no such file"):
        _Tune(tmp_path, client, spec, tmp_path / "empty", resume=True)


def test_cmaes_tells_an_infeasible_trial_penalised(tmp_path, client):
    """CMA-ES has no constraints: the violation is added to the value (module docstring)."""
    from pa10_drake.tuning.tuning_search import NO_METRICS_VALUE

    rec = _Tune(tmp_path, client, _StudySpec(tmp_path, candidates=5), tmp_path / "out",
                sampler="cmaes")
    assert rec["sampler"] == "cmaes" and rec["trials_run"] == 5
    hand = rec["hand_design"]
    violation = sum(max(c, 0.0) for c in hand["constraints"])
    assert not hand["feasible"] and violation > 0
    assert hand["values"][0] >= NO_METRICS_VALUE * min(violation, 1.0)
    assert rec["trials"][rec["winner"]]["feasible"]


def _RiggedBad(task):
    """No saturation; trials 4 on (the sampler's own) are 5 mm worse from truth 1 on."""
    task = dict(task, rig_no_sat=True)
    if task["cell"] // 10_000 >= 4 and task["columns"]["truth"] >= 1:
        task["rig_bad"] = 5.0
    return _FakeRun(task)


def test_the_pruner_stops_trials_that_cannot_win(tmp_path, client):
    spec = _StudySpec(tmp_path, ", batch: 4", candidates=8, truths=4,
                      pruner="successive_halving")
    rec = _Tune(tmp_path, client, spec, tmp_path / "out", run=_RiggedBad)
    pruned = [t for t in rec["trials"] if t["state"] == "PRUNED"]
    assert rec["pruned"] == len(pruned) >= 1
    assert any(t["number"] >= 4 for t in pruned), [(t["number"], t["state"]) for t in
                                                    rec["trials"]]
    assert all(len(t["truths"]) < 4 for t in pruned)  # stopped before the last truth
    assert rec["runs"] < 2 * 4 * 8  # fewer runs than every trial on every truth
    assert rec["trials"][rec["winner"]]["state"] == "COMPLETE"


def test_pareto_mode_writes_each_front_and_chooses_by_the_force_bound(tmp_path, client):
    # the rigged force std is 0.05 N × (1 + ζ) ∈ [0.075, 0.11]: a bound inside the range
    spec = _StudySpec(tmp_path, candidates=10, objective="{pareto_force_bound: 0.095}")
    rec = _Tune(tmp_path, client, spec, tmp_path / "out", pareto=True)
    assert rec["mode"] == "pareto" and rec["study"] == "conventional-pareto"
    front = rec["front"]
    assert front and all(t["usable"] for t in front)
    for t in front:  # no usable trial dominates a front point
        assert not any(u["values"][0] <= t["values"][0] and u["values"][1] <= t["values"][1]
                       and u["values"] != t["values"] for u in rec["trials"] if u["usable"])
    within = [t for t in front if t["values"][1] <= 0.095]
    assert within
    assert rec["winner"] == min(within, key=lambda t: t["values"][0])["number"]
    assert (tmp_path / "out" / "pareto.png").stat().st_size > 1000
    assert (tmp_path / "out" / "tuning_convergence_pareto.png").exists()


def test_the_stopping_rule_and_the_hypervolume():
    from pa10_drake.tuning.tuning_search import Converged, Hypervolume

    spec = LoadTuneSpec(SPEC)
    spec.search.min_trials = 6
    assert not Converged([5.0, 4.0, 3.0, 2.0, 1.0], spec)  # fewer than min_trials
    assert not Converged([9.0, 8.0, 7.0, 6.0, 5.0, 4.0], spec)  # 20 % in the last third
    assert Converged([9.0, 5.0, 4.0, 4.0, 3.95, 3.95], spec)  # 1.25 % in the last third
    assert not Converged([math.inf] * 9, spec)  # nothing feasible yet
    assert Hypervolume([(1.0, 1.0)], (2.0, 2.0)) == pytest.approx(1.0)
    assert Hypervolume([(0.0, 1.0), (1.0, 0.0), (1.5, 1.5)], (2.0, 2.0)) == pytest.approx(3.0)
    spec.search.pareto = True
    assert Converged([1.0, 2.0, 3.0, 3.0, 3.01, 3.02], spec)
    assert not Converged([1.0, 2.0, 3.0, 3.0, 3.5, 3.6], spec)


def test_the_selection_rule_on_a_front():
    """Pareto mode: the front's lowest position p90 with the force p90 within the bound
    (else the lowest force p90); an infeasible or partial trial is never on the front."""
    import optuna

    from pa10_drake.tuning.tuning_search import Front, Winner

    def T(number, values, feasible=True, complete=True):
        t = optuna.trial.create_trial(values=list(values), user_attrs={
            "complete_truths": complete, "constraints": [0.0, 0.0, -0.01, -0.5 if feasible
                                                         else 0.5]})
        t.number = number
        return t

    trials = [T(0, (1.0, 0.2)), T(1, (2.0, 0.1)), T(2, (3.0, 0.04)), T(3, (4.0, 0.03)),
              T(4, (3.5, 0.05)), T(5, (0.5, 0.01), feasible=False),
              T(6, (0.4, 0.02), complete=False)]
    spec = LoadTuneSpec(SPEC, pareto=True)
    assert [t.number for t in Front(trials)] == [0, 1, 2, 3]
    spec.objective.pareto_force_bound = 0.05
    assert Winner(trials, spec).number == 2
    spec.objective.pareto_force_bound = 0.02  # none within: the lowest force p90
    assert Winner(trials, spec).number == 3
    # an inadmissible trial (refused on the truths' wall range) is neither front nor choice:
    # without trial 2, trial 4 (3.5, 0.05) is on the front and the choice within 0.05
    spec.objective.pareto_force_bound = 0.05
    admissible = lambda t: t.number != 2  # noqa: E731
    assert [t.number for t in Front(trials, admissible)] == [0, 1, 4, 3]
    assert Winner(trials, spec, admissible).number == 4


def test_compare_fronts_dominance_and_attainment():
    from pa10_drake.tuning.tuning_search import Attainment, CompareFronts, Hypervolume

    a = [(0.1, 0.05), (0.2, 0.02)]
    b = [(0.3, 0.05), (0.15, 0.08), (0.05, 0.2)]
    assert Attainment(a, 0.05) == 0.1 and Attainment(a, 0.01) == math.inf
    c = CompareFronts(a, b)
    # (0.1, 0.05) dominates (0.3, 0.05) and (0.15, 0.08); nothing of b dominates a
    assert c["b_dominated_by_a"] == 2 and c["a_dominated_by_b"] == 0
    # weak dominance: equal in one value and better in the other dominates; equal points do not
    assert CompareFronts([(0.1, 0.05)], [(0.1, 0.06)])["b_dominated_by_a"] == 1
    assert CompareFronts([(0.1, 0.05)], [(0.1, 0.05)])["b_dominated_by_a"] == 0
    by = {x["force"]: x for x in c["attainment"]}
    assert by[0.05]["ratio"] == pytest.approx(0.3 / 0.1)
    assert by[0.2]["ratio"] == pytest.approx(0.05 / 0.1)
    assert math.isnan(by[0.02]["ratio"])  # b has nothing within 0.02
    ref = (1.1 * 0.3, 1.1 * 0.2)
    assert c["hypervolume_a"] == pytest.approx(Hypervolume(a, ref))
    # the area by hand: (0.33 − 0.1)(0.22 − 0.05) + (0.33 − 0.2)(0.05 − 0.02)
    assert c["hypervolume_a"] == pytest.approx(0.23 * 0.17 + 0.13 * 0.03)


def test_imported_trials_join_the_front_but_not_the_budget(tmp_path, client):
    """A Pareto study imports a single-score study's trials (same problem): their values are
    recomputed for its mode from the per-truth records, they can be chosen, they cost no
    budget, they are one step of the convergence curve, and a resume does not import twice."""
    spec = _StudySpec(tmp_path, candidates=6)
    single = _Tune(tmp_path, client, spec, tmp_path / "single")
    assert single["mode"] == "single" and single["trials_run"] == 6
    rec = _Tune(tmp_path, client, _StudySpec(tmp_path, candidates=4), tmp_path / "front",
                pareto=True, import_from=[tmp_path / "single"])
    imported = [t for t in rec["trials"] if str(t["source"]).startswith("imported")]
    # trials 0 and 1 (scenario values, hand design) are this study's own enqueued ones
    assert len(imported) == rec["imported"] == 4
    assert rec["trials_run"] == 4 and rec["runs"] < single["runs"] + 2 * 2 * 4
    assert len(rec["best_curve"]) == rec["trials_run"] + 1  # the import: one step
    by_params = {json.dumps(t["params"], sort_keys=True): t for t in single["trials"]}
    for t in imported:
        src = by_params[json.dumps(t["params"], sort_keys=True)]
        assert t["truths"] == src["truths"] and t["constraints"] == src["constraints"]
        if t["usable"]:
            assert t["values"] == pytest.approx(
                [np.percentile([r["P"] for r in src["truths"]], 90),
                 np.percentile([r["F"] for r in src["truths"]], 90)])
    usable = [t for t in rec["trials"] if t["usable"]]
    assert any(t in imported for t in usable)
    for t in rec["front"]:  # imported or not, no usable trial dominates a front point
        assert not any(u["values"][0] <= t["values"][0] and u["values"][1] <= t["values"][1]
                       and u["values"] != t["values"] for u in usable)
    again = _Tune(tmp_path, client, _StudySpec(tmp_path, candidates=8), tmp_path / "front",
                  pareto=True, resume=True, import_from=[tmp_path / "single"])
    assert again["imported"] == 4 and again["trials_run"] == 8
    assert len(again["trials"]) == 8 + 4  # nothing imported twice

    other = tmp_path / "other"
    other.mkdir()
    _Tune(other, client, _StudySpec(other, truths=3), other / "out")
    with pytest.raises(ConfigError, match="made on another problem"):
        _Tune(tmp_path, client, _StudySpec(tmp_path), tmp_path / "third",
              import_from=[other / "out"])
    with pytest.raises(ConfigError, match="--import-trials: .*no such file"):
        _Tune(tmp_path, client, _StudySpec(tmp_path), tmp_path / "fourth",
              import_from=[tmp_path / "nowhere"])


def test_nudged_parameters_move_by_units_in_the_last_place():
    from pa10_drake.tuning.objective_noise import Nudged, Spread

    p = {"kp": 6000.0, "zeta": 0.7, "friction_velocity": "trajectory"}
    assert Nudged(p, 0) == p
    three = Nudged(p, 3)
    assert three["kp"] == 6000.0 + 3 * np.spacing(6000.0)
    assert three["zeta"] == 0.7 + 3 * np.spacing(0.7) and three["zeta"] != p["zeta"]
    assert three["friction_velocity"] == "trajectory"
    s = Spread([1.0, 1.2, 1.1, None, math.nan])
    assert (s["min"], s["median"], s["max"]) == (1.0, 1.1, 1.2)
    assert s["spread"] == pytest.approx(0.2 / 1.1)


KP0 = 3000.0


def _UlpRun(task):
    """The rigged run, P moved by 0.01 mm per unit in the last place of K_mp above KP0."""
    from pa10_drake.scenario.scenario_files import ParseYaml

    kp = ParseYaml(task["overrides"], "overrides")["controller"]["gains"]["kp_motion"][0]
    return _FakeRun(dict(task, rig_bad=0.01 * round((kp - KP0) / np.spacing(KP0))))


def test_replicates_measure_the_spread_of_the_values(tmp_path, client):
    from pa10_drake.tuning.objective_noise import Replicate

    spec = LoadTuneSpec(_StudySpec(tmp_path))
    ctrl = spec.controllers[0]
    rec = Replicate(spec, ctrl, {"kp": KP0, "zeta": 0.7}, 3, client, run=_UlpRun)
    # replicate r, truth k: P = 0.1 · 4000 / K_mp · (1 + 0.01 k) + 0.01 r
    p90 = [np.percentile([0.1 * 4000 / KP0 * (1 + 0.01 * k) + 0.01 * r for k in (0, 1)], 90)
           for r in range(3)]
    assert rec["p90_P"]["min"] == pytest.approx(p90[0])
    assert rec["p90_P"]["max"] == pytest.approx(p90[2])
    assert rec["p90_P"]["spread"] == pytest.approx((p90[2] - p90[0]) / p90[1])
    assert rec["p90_F"]["spread"] == pytest.approx(0.0, abs=1e-12)  # F does not see the ulps
    assert rec["per_truth"][0]["P"]["spread"] == pytest.approx(0.02 / (0.4 / 3 + 0.01))
    assert rec["feasible"] == [True, True, True] and rec["truths"] == 2
    with pytest.raises(ValueError, match="replicates: 1"):
        Replicate(spec, ctrl, {"kp": KP0, "zeta": 0.7}, 1, client, run=_UlpRun)


def test_tune_noise_names_bad_input(tmp_path, capsys):
    sys_path = REPO / "scripts"
    import importlib.util

    mod_spec = importlib.util.spec_from_file_location("tune_noise", sys_path / "tune_noise.py")
    mod = importlib.util.module_from_spec(mod_spec)
    mod_spec.loader.exec_module(mod)
    assert mod.main([str(tmp_path / "nowhere")]) == 2
    assert "tuning.json: no such file" in capsys.readouterr().err
    (tmp_path / "tuning.json").write_text('{"spec": "x", "controllers": []}')
    assert mod.main([str(tmp_path), "--replicates", "1"]) == 2
    assert "--replicates: 1" in capsys.readouterr().err
    assert mod.main([str(tmp_path), "--rechoose", "--layers", "0"]) == 2
    assert "--layers: 0" in capsys.readouterr().err
    assert mod.main([str(tmp_path), "--rechoose", "--window", "-1"]) == 2
    assert "--window: -1" in capsys.readouterr().err
    assert mod.main([str(tmp_path), "--write-fragment"]) == 2
    assert "--write-fragment: only with --rechoose" in capsys.readouterr().err
    (tmp_path / "tuning.json").write_text(json.dumps({"spec": "x", "controllers": [
        {"name": "multirate", "mode": "single", "winner": 0, "trials": []}]}))
    assert mod.main([str(tmp_path), "--rechoose"]) == 2
    assert "--rechoose: multirate's study" in capsys.readouterr().err


def test_admissible_gains_are_stable_on_every_wall_the_truths_declare():
    """`Problem.Admissible` loads the force scenario at both ends of the truths' wall range:
    force gains stable on the softest wall but not on the stiffest are refused, naming it."""
    from pa10_drake.common.filters import LowPassCoefficient
    from pa10_drake.control.stability import ContactStiffness, ForceLoopMatrix
    from pa10_drake.scenario.scenario import LoadScenario

    spec = LoadTuneSpec(SPEC, truths=2)
    ctrl = next(c for c in spec.controllers if c.name == "multirate")
    problem = Problem(spec, ctrl)
    assert problem.WallRange() == [2.0e4, 2.0e5]
    base = problem.ScenarioValues()

    def Fields(scale):
        fields = dict(base)
        for key in ("controller.gains.kp_force", "controller.gains.ki_force"):
            fields[key] = [scale * v for v in base[key]]
        return fields

    s = LoadScenario(filename=FIG7, scenario_name="multirate_1N")
    T = s.controller.outer_period
    alpha = LowPassCoefficient(base["controller.sensor_cutoff_hz"], T)

    def Radius(scale, wall):
        A = ForceLoopMatrix(scale * base["controller.gains.kp_force"][0],
                            scale * base["controller.gains.ki_force"][0],
                            base["controller.gains.kv_force"][0], ContactStiffness(wall), T,
                            alpha)
        return max(abs(np.linalg.eigvals(A)))

    # scales of the shipped force gains from the closed form: one stable on every wall, one
    # stable on 2e4 N/m but not on 2e5 N/m
    grid = np.geomspace(0.05, 40.0, 120)
    stable = [x for x in grid if Radius(x, 2e5) < 1.0 and Radius(x, 2e4) < 1.0]
    scales = [x for x in grid if Radius(x, 2e4) < 1.0 and Radius(x, 2e5) > 1.001]
    assert stable and scales
    assert problem.Admissible(Fields(stable[-1])) == ""
    why = problem.Admissible(Fields(scales[0]))
    assert "on a wall of 200000 N/m" in why and "force loop unstable" in why


def test_the_choice_on_replicates_sees_through_a_lucky_draw(tmp_path, client):
    """The study's chosen point had a lucky force draw: its nudged replicates run 0.03 N
    higher. On the median of 3 runs per truth it leaves the bound, and the rule chooses the
    next front point; the other candidates' values are their recorded ones (the rigged run
    does not see the ulps), and only the candidates are re-run, replicates 1 and 2 only."""
    from pa10_drake.tuning.objective_noise import Candidates, Layers, ReplicatedChoice

    bound = 0.095
    path = _StudySpec(tmp_path, candidates=10, objective=f"{{pareto_force_bound: {bound}}}")
    rec = _Tune(tmp_path, client, path, tmp_path / "out", pareto=True)
    spec = LoadTuneSpec(path, pareto=True)
    won = rec["trials"][rec["winner"]]
    W = won["params"]["kp"]
    assert won["values"][1] <= bound

    def Lucky(task):
        from pa10_drake.scenario.scenario_files import ParseYaml

        kp = ParseYaml(task["overrides"], "overrides")["controller"]["gains"]["kp_motion"][0]
        row = _FakeRun(task)
        if 0 < (kp - W) / np.spacing(W) < 5 and "force_error_N.std" in row["metrics"]:
            row["metrics"]["force_error_N.std"] += 0.03  # the lucky point's other draws
        return row

    CALLS.clear()
    out = ReplicatedChoice(rec, spec, spec.controllers[0], 3, client, layers=2, window=2.0,
                           run=Lucky)
    cands = Candidates(rec, spec, 2, 2.0)
    assert {c["number"] for c in out["candidates"]} == {t["number"] for t in cands}
    assert len(CALLS) == out["runs"] == 2 * 2 * 2 * len(cands)  # 2 replicates × 2 truths
    layered = [t["number"] for layer in Layers([t for t in rec["trials"] if t["usable"]], 2)
               for t in layer]
    assert all(t["number"] in layered and t["values"][1] <= 2 * bound for t in cands)
    by = {c["number"]: c for c in out["candidates"]}
    assert by[won["number"]]["values"] == pytest.approx(
        [won["values"][0], won["values"][1] + 0.03])
    for c in out["candidates"]:
        if c["number"] != won["number"]:
            assert c["values"] == pytest.approx(c["recorded_values"], rel=1e-9)
    usable = [c for c in out["candidates"] if c["usable"]]
    within = [c for c in usable if c["values"][1] <= bound and not any(
        u["values"][0] <= c["values"][0] and u["values"][1] <= c["values"][1]
        and u["values"] != c["values"] for u in usable)]
    assert won["values"][1] + 0.03 > bound and out["winner"] != won["number"]
    assert out["winner"] == min(within, key=lambda c: c["values"][0])["number"]
    assert out["recorded_winner"] == won["number"] and out["winner_fields"]
    front = Candidates(rec, spec, 1, 2.0)
    assert all(t in rec["front"] for t in front)  # one layer: the study's front
    with pytest.raises(ValueError, match="layers: 0"):
        ReplicatedChoice(rec, spec, spec.controllers[0], 3, client, layers=0, run=Lucky)
    single = dict(rec, mode="single")
    with pytest.raises(ValueError, match="a single study"):
        ReplicatedChoice(single, spec, spec.controllers[0], 3, client, run=Lucky)


def test_a_study_of_real_short_runs_resumes_respects_a_constraint_and_starts_from_the_hand_design(
        tmp_path, client):
    """The whole procedure on simulated runs (2 truths; Fig 4 0.5 s, Fig 7 1 N 4 s, long
    enough to touch the wall): the hand design is trial 1; the scenario values (trial 0) have
    the better value on this objective (position only: the force scale 10 N) but break the
    torque-rate limit, so the hand design is chosen; the resume runs only the new trial. The
    scenario values are pinned by `fixed` (K_mp 20 000, ζ 0.7), not the shipped fragment's."""
    kd = 2 * 0.7 * math.sqrt(20000.0)
    path = _StudySpec(tmp_path, search=", batch: 1", candidates=2,
                      objective="{force_scale: 10.0}",
                      constraints="{max_torque_rate_rms: 3000.0}", durations=(0.5, 4.0),
                      fixed=f"{{controller: {{gains: {{kp_motion: [{', '.join(['20000.0'] * 6)}], "
                            f"kd_motion: [{', '.join([repr(kd)] * 6)}]}}}}}}")
    rec = _Tune(tmp_path, client, path, tmp_path / "out", run=None)
    t0, t1 = rec["trials"]
    assert (t0["source"], t1["source"]) == ("scenario values", "hand design")
    assert t0["params"]["kp"] == pytest.approx(20000.0)
    # real runs: the force run touched the wall, the metrics are finite; the infeasible
    # trial stopped after its first truth, the hand design ran both
    assert [len(t["truths"]) for t in (t0, t1)] == [1, 2]
    for t in (t0, t1):
        assert all(r["F"] is not None and r["loss"] == 0.0 for r in t["truths"])
    rate = [max(r["rate"] for r in t["truths"]) for t in (t0, t1)]
    assert rate[0] > 3000.0 > rate[1]  # the scenario values break the limit
    assert t0["constraints"][3] == pytest.approx(rate[0] / 3000.0 - 1.0)
    assert t0["constraints"][3] > 0
    assert not t0["feasible"] and t1["feasible"]
    J = [t["truths"][0]["P"] / 0.1 + t["truths"][0]["F"] / 10.0 for t in (t0, t1)]
    assert J[0] < J[1]  # on truth 0 the infeasible one is better on the value alone ...
    assert rec["winner"] == 1  # ... and is not chosen
    assert rec["runs"] == 2 * 1 + 2 * 2
    again = _Tune(tmp_path, client, path, tmp_path / "out", run=None, candidates=3,
                  resume=True)
    assert again["trials_run"] == 3 and [t["number"] for t in again["trials"]] == [0, 1, 2]
    assert again["trials"][0]["values"] == t0["values"]  # told, not run again
    assert again["runs"] == rec["runs"] + 2 * 2  # only trial 2's runs
    usable = [t for t in again["trials"] if t["usable"]]
    assert again["winner"] == min(usable, key=lambda t: t["values"][0])["number"]
