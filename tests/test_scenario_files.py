"""Scenario composition (pa10_drake/scenario/scenario_files.py) and each experiment's intent.

The loader's rule is the project's own: `inherit: [_a, _b]` deep-merges blocks in order,
later ones overriding earlier ones key by key. These tests pin that rule on inline YAML
where YAML's first-wins merge keys and PyYAML 6.0.4's last-wins regression would disagree,
and pin what each named scenario of `diagrams/` is meant to be, so that no loader change
can alter an experiment silently.
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario import LoadScenario, ScenarioData, ScenarioNames
from pa10_drake.scenario.scenario_files import DeepMerge, ResolveScenario, TaggedMapping

REPO = Path(__file__).resolve().parents[1]
DIAGRAMS = REPO / "diagrams"
SIMULATE = REPO / "scripts" / "simulate.py"


def _Write(tmp_path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# ---------------------------------------------------------------------------------------
# The composition rule


BLOCKS = """
_a:
  duration: 1.0
  robot: {plant: {time_step: 0.001}, initial_q: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]}
_b:
  duration: 2.0
  robot: {plant: {time_step: 0.0001}}
ab:
  inherit: [_a, _b]
ba:
  inherit: [_b, _a]
own:
  inherit: [_a, _b]
  duration: 3.0
"""


def test_later_block_overrides_earlier_key_by_key(tmp_path):
    # Under YAML's merge spec (`<<: [*a, *b]`, first wins) `ab` would get duration 1.0 and
    # time_step 0.001; under PyYAML 6.0.4 (last wins for keys of ≥ 2 characters) 2.0 and the
    # whole `robot` of _b (initial_q lost). The project's rule: later overrides, deep.
    path = _Write(tmp_path, BLOCKS)
    ab = ResolveScenario(path, "ab")
    assert ab["duration"] == 2.0
    assert ab["robot"]["plant"]["time_step"] == 0.0001
    # Deep merge keeps the sibling key from the earlier block.
    assert ab["robot"]["initial_q"] == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    ba = ResolveScenario(path, "ba")
    assert ba["duration"] == 1.0 and ba["robot"]["plant"]["time_step"] == 0.001
    assert ResolveScenario(path, "own")["duration"] == 3.0  # own keys last


def test_typed_load_keeps_sibling_keys(tmp_path):
    path = _Write(tmp_path, BLOCKS)
    s = LoadScenario(filename=path, scenario_name="ab")
    assert s.robot.plant.time_step == 0.0001
    assert s.robot.initial_q == [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    assert ScenarioNames(path) == ["ab", "ba", "own"]


def test_merge_keys_are_refused_with_the_line(tmp_path):
    path = _Write(tmp_path, "_a: &a\n  duration: 1.0\nx:\n  <<: *a\n")
    with pytest.raises(ConfigError, match=r"line 4: YAML merge keys .* 'inherit"):
        LoadScenario(filename=path, scenario_name="x")


def test_duplicate_keys_are_refused(tmp_path):
    path = _Write(tmp_path, "x:\n  duration: 1.0\n  duration: 2.0\n")
    with pytest.raises(ConfigError, match="duplicate key 'duration'"):
        LoadScenario(filename=path, scenario_name="x")


def test_blocks_inherit_and_cycles_are_refused(tmp_path):
    path = _Write(tmp_path, "_a: {inherit: [_b], duration: 1.0}\n_b: {duration: 2.0, "
                            "description: b}\nx: {inherit: [_a]}\n"
                            "_c: {inherit: [_d]}\n_d: {inherit: [_c]}\ny: {inherit: [_c]}\n")
    x = ResolveScenario(path, "x")
    assert x == {"duration": 1.0, "description": "b"}
    with pytest.raises(ConfigError, match="inheritance cycle"):
        ResolveScenario(path, "y")


def test_unknown_block_names_the_available_ones(tmp_path):
    path = _Write(tmp_path, "_a: {duration: 1.0}\nx: {inherit: [_nope]}\n")
    with pytest.raises(ConfigError, match=r"x.inherit: no block '_nope' .*blocks: _a"):
        ResolveScenario(path, "x")


def test_fragment_files_and_blocks_of_other_files(tmp_path):
    (tmp_path / "fragments").mkdir()
    _Write(tmp_path, "robot: {friction: {enabled: false}}\n", "fragments/nofric.yaml")
    _Write(tmp_path, "_fast: {robot: {plant: {time_step: 0.0001}}}\n", "fragments/blocks.yaml")
    path = _Write(tmp_path, "x:\n  inherit: [fragments/nofric.yaml, "
                            "fragments/blocks.yaml#_fast]\n  duration: 0.5\n")
    s = LoadScenario(filename=path, scenario_name="x")
    assert not s.robot.friction.enabled and s.robot.plant.time_step == 0.0001
    # --scenario-text may inherit a fragment too (path relative to the working directory).
    s = LoadScenario(filename=path, scenario_name="x",
                     scenario_text=f"{{inherit: [{tmp_path}/fragments/blocks.yaml#_fast]}}")
    assert s.robot.plant.time_step == 0.0001


def test_yaml12_floats_without_a_dot_are_floats(tmp_path):
    path = _Write(tmp_path, "x: {robot: {plant: {time_step: 1e-4}, wall: {stiffness: 5e4}}}\n")
    s = LoadScenario(filename=path, scenario_name="x")
    assert s.robot.plant.time_step == 1e-4 and s.robot.wall.stiffness == 5e4


def test_deep_merge_replaces_lists_and_differently_tagged_mappings():
    a = {"x": [1, 2], "c": TaggedMapping("!A", {"p": 1, "q": 2})}
    assert DeepMerge(a, {"x": [3]}) == {"x": [3], "c": {"p": 1, "q": 2}}
    same = DeepMerge(a, {"c": TaggedMapping("!A", {"p": 5})})["c"]
    assert same == {"p": 5, "q": 2} and same.tag == "!A"
    other = DeepMerge(a, {"c": TaggedMapping("!B", {"p": 5})})["c"]
    assert other == {"p": 5} and other.tag == "!B"
    assert a["c"] == {"p": 1, "q": 2}  # inputs untouched


@pytest.mark.parametrize("path", sorted(DIAGRAMS.glob("*.yaml")), ids=lambda p: p.stem)
def test_no_scenario_file_uses_merge_keys(path):
    import re

    assert not re.search(r"^\s*<<\s*:", path.read_text(), re.M), path.name


# ---------------------------------------------------------------------------------------
# Each experiment's intent


def _All():
    for path in sorted(DIAGRAMS.glob("*.yaml")):
        for name in ScenarioNames(path):
            yield path, name


IDEAL = [pytest.param(p, n, id=f"{p.stem}-{n}") for p, n in _All() if n.endswith("_ideal")]
TEN_N = [pytest.param(p, n, id=f"{p.stem}-{n}") for p, n in _All() if n.endswith("_10N")]


PAPER = [pytest.param(p, n, id=f"{p.stem}-{n}") for p, n in _All() if "_paper" in n]


def test_the_intent_tests_see_the_scenarios():
    assert len(IDEAL) == 4 and len(TEN_N) == 5 and len(PAPER) == 13


@pytest.mark.parametrize("path, name", IDEAL)
def test_every_ideal_scenario_is_ideal(path, name):
    s = LoadScenario(filename=path, scenario_name=name)
    r = s.robot
    assert not r.friction.enabled
    assert r.encoders.ideal and r.ft_sensor.ideal
    assert s.identified_model.exact and not s.friction_estimate.enabled
    assert r.drive.torque_constant_gain == [1.0] * 7
    assert r.plant.time_step == 1e-4
    # Everything else as the non-ideal sibling (same task, same start pose, same wall).
    real = LoadScenario(filename=path, scenario_name=name.removesuffix("_ideal"))
    assert s.task_reference == real.task_reference
    assert r.initial_q == real.robot.initial_q
    assert r.wall == real.robot.wall
    assert ScenarioData(s)["controller"] == ScenarioData(real)["controller"]


@pytest.mark.parametrize("path, name", TEN_N)
def test_every_10N_scenario_targets_10N(path, name):
    s = LoadScenario(filename=path, scenario_name=name)
    assert s.task_reference.force_enabled and s.task_reference.force_target == 10.0
    one = LoadScenario(filename=path, scenario_name=name.replace("_10N", "_1N"))
    assert one.task_reference.force_target == 1.0
    # Apart from the target, the 1 N and 10 N runs are the same experiment.
    assert _Differences(one, s) == ["task_reference.force_target"]


def _Differences(a, b) -> list[str]:
    """Dotted paths where two resolved scenarios differ (on their YAML data)."""
    out = []

    def Walk(x, y, path):
        if isinstance(x, dict) and isinstance(y, dict):
            for k in sorted(set(x) | set(y)):
                Walk(x.get(k), y.get(k), f"{path}.{k}" if path else k)
        elif x != y:
            out.append(path)

    Walk(ScenarioData(a), ScenarioData(b), "")
    return out


@pytest.mark.parametrize("controller", ["conventional", "multirate", "multirate_paper"])
def test_low_and_high_speed_differ_only_in_speed(controller):
    path = DIAGRAMS / "fig5_star.yaml"
    low = LoadScenario(filename=path, scenario_name=f"{controller}_low_speed")
    high = LoadScenario(filename=path, scenario_name=f"{controller}_high_speed")
    assert low.task_reference.star_segment_time == 2.0
    assert high.task_reference.star_segment_time == 1.0
    # duration follows the speed: 5 segments + start delay + 1 s of hold
    assert sorted(_Differences(low, high)) == ["duration", "task_reference.star_segment_time"]


def test_null_space_scenarios_differ_only_in_the_null_trajectory():
    path = DIAGRAMS / "fig6_null_space.yaml"
    for c in ("conventional", "multirate", "multirate_paper"):
        a = LoadScenario(filename=path, scenario_name=f"{c}_null_a")
        b = LoadScenario(filename=path, scenario_name=f"{c}_null_b")
        assert sorted(_Differences(a, b)) == ["task_reference.null_amplitude",
                                              "task_reference.null_frequency"]


def _Tuned(name: str) -> str:
    """The tuned sibling of a paper design: `conventional_paper_8kHz_1N` → `conventional_1N`,
    `multirate_paper_low_speed` → `multirate_low_speed`, `multirate_paper` → `multirate`."""
    return name.replace("_paper", "").replace("_8kHz", "")


# What may differ between a paper design and its tuned sibling (fragments/paper_designs.yaml).
CONVENTIONAL_AS_WRITTEN = ["controller.deflection_compensation",
                           "controller.friction_compensation_scale",
                           "controller.friction_velocity"]
RATES = ["controller.period", "robot.encoders.period", "robot.ft_sensor.period",
         "robot.plant.time_step"]


@pytest.mark.parametrize("path, name", PAPER)
def test_every_paper_scenario_is_the_paper_design_on_the_same_experiment(path, name):
    """A paper design is its tuned sibling with the paper's controller as written: the same
    experiment and truth; the conventional OSC differs only in eq 16's friction term
    (measured velocity, the whole estimate) and the link-side estimate (off), and at 8 kHz
    in its rates; the multi-rate OSC is the paper's eqs 18–21 with K_mp 4000, K_md 120."""
    s = LoadScenario(filename=path, scenario_name=name)
    tuned = LoadScenario(filename=path, scenario_name=_Tuned(name))
    assert s.task_reference == tuned.task_reference
    assert s.identified_model == tuned.identified_model
    assert s.friction_estimate == tuned.friction_estimate
    c = s.controller
    assert not c.deflection_compensation and c.friction_compensation_scale == 1.0
    differences = _Differences(tuned, s)
    if c.kind == "osc":
        assert c.friction_compensation and c.friction_velocity == "measured"
        expected = CONVENTIONAL_AS_WRITTEN + (RATES if "8kHz" in name else [])
        assert sorted(differences) == sorted(expected)
        if "8kHz" in name:
            assert c.period == s.robot.plant.time_step == s.robot.encoders.period \
                == s.robot.ft_sensor.period == 1.25e-4
        else:
            assert not [d for d in differences if d.startswith("robot.")]
    else:
        assert c.gains.kp_motion == [4000.0] * 6 and c.gains.kd_motion == [120.0] * 6
        assert c.collocated_kd is None and c.collocated_ki is None  # eqs 18–19 with Â
        assert c.reference_mode == "hold" and c.integral_policy == "carry"  # eq 21, Euler
        assert c.friction_velocity == "reference" and not c.improved_force_path
        assert c.feedforward_cutoff_hz == 0.0
        assert c.outer_period == 2e-3 and c.inner_period == 5e-4
        assert all(d.startswith("controller.") for d in differences)


# ---------------------------------------------------------------------------------------
# Every run records what it ran


def test_a_run_records_its_scenario_and_versions_and_reruns_from_them(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    cmd = [sys.executable, str(SIMULATE), str(DIAGRAMS / "fig4_line.yaml"),
           "--scenario-name", "multirate", "--duration", "0.05",
           "--scenario-text", "{robot: {wall: {stiffness: 12345.0}}}", "--out", str(first)]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((first / "summary.json").read_text())
    versions = summary["versions"]
    for key in ("python", "drake", "numpy", "pyyaml", "pa10_drake", "git_commit"):
        assert key in versions
    assert versions["drake"] and versions["numpy"] and versions["pyyaml"]
    recorded = LoadScenario(filename=first / "scenario.yaml")
    assert recorded.duration == 0.05  # the run's duration, not the file's
    assert recorded.robot.wall.stiffness == 12345.0  # the override is part of what ran
    proc = subprocess.run([sys.executable, str(SIMULATE), str(first / "scenario.yaml"),
                           "--out", str(second)], cwd=REPO, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    again = json.loads((second / "summary.json").read_text())
    assert again["position_error_mm"] == summary["position_error_mm"]
    assert again["simulated_s"] == summary["simulated_s"]
