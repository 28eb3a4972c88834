"""scripts/tune.py's procedure (pa10_drake/tuning/tuning_search.py) without running a search:
the candidates, the rules, the scores, the spec's checks, and the shipped spec's plans."""

import math
from pathlib import Path

import numpy as np
import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.tuning.tuning_search import (
    Candidates,
    CandidateValues,
    LatinHypercube,
    Problem,
    Score,
    TunedFragment,
)
from pa10_drake.tuning.tuning_spec import LoadTuneSpec

REPO = Path(__file__).resolve().parent.parent
SPEC = REPO / "diagrams" / "tuning" / "tune.yaml"


def test_latin_hypercube_has_one_point_per_stratum():
    u = LatinHypercube(20, 3, np.random.default_rng(1))
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 20).astype(int)) == list(range(20))


def test_shipped_spec_plans_for_both_controllers_with_the_same_truths():
    spec = LoadTuneSpec(SPEC)
    assert [c.name for c in spec.controllers] == ["multirate", "conventional"]
    problems = [Problem(spec, c) for c in spec.controllers]
    assert problems[0].truths == problems[1].truths  # same seeded draws for both
    assert len(problems[0].truths) == spec.truths.samples >= 16
    # every candidate of each controller loads as a scenario (the field paths exist)
    from pa10_drake.scenario.scenario import LoadScenario

    for p in problems:
        params = Candidates(p.ctrl, 3, spec.search.seed)
        task = p.Tasks(1, CandidateValues(p.ctrl, params[0]), [0], ["status"])[0]
        LoadScenario(filename=task["filename"], scenario_name=task["name"],
                     scenario_text=task["overrides"])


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


def test_score_is_the_percentile_of_the_summed_objective_and_constraints_bite():
    spec = LoadTuneSpec(SPEC)
    ctrl = spec.controllers[0]
    motion, force = ctrl.scenarios[0].scenario, ctrl.scenarios[1].scenario
    rows = []
    for k in range(10):
        rows += [_Row(k, motion, rms=0.1 * (k + 1)), _Row(k, force, std=0.05)]
    s = Score(rows, spec, ctrl)
    J = np.array([(k + 1) + 1.0 for k in range(10)])  # rms/0.1 + std/0.05
    assert s["feasible"] and s["score"] == pytest.approx(np.percentile(J, 90))
    assert s["median"] == pytest.approx(np.median(J))
    for bad in (dict(status="tracking_error"), dict(loss=0.01), dict(sat=0.02),
                dict(rate=2e4)):
        spoiled = rows[:-1] + [_Row(9, force, **bad)]
        s = Score(spoiled, spec, ctrl)
        assert not s["feasible"] and s["score"] == math.inf and s["infeasible_runs"]


def test_fragment_is_tagged_and_loads_into_the_scenarios(tmp_path):
    spec = LoadTuneSpec(SPEC)
    records = []
    for ctrl, tag in zip(spec.controllers, ("!MultirateOsc", "!Osc")):
        p = Problem(spec, ctrl)
        params = Candidates(ctrl, 2, 0)[0]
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
    ("{truths: {samples: 4}, search: {stage1_truths: 2}, controllers: [{name: a, scenarios: "
     "[{scenario: diagrams/fig4_line.yaml#multirate}]}]}", "controllers[0].scenarios"),
    ("{truths: {samples: 4}, search: {stage1_truths: 2}, controllers: [{name: a, scenarios: "
     "[{scenario: x.yaml#a}, {scenario: y.yaml#b}], parameters: [{name: kp, distribution: "
     "gaussian}]}]}", "controllers[0].parameters[0].distribution"),
    ("{truths: {samples: 4}, search: {stage1_truths: 2}, controllers: [{name: a, scenarios: "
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
