"""Every bad input of the second reliability round refused with one line naming the field or
the option, before any work: numbers checked as numbers (a 400-digit integer, 5e-324, an
integer beyond 64 bits), nesting limited, seeds checked where declared, only regular files
of a bounded size read (/dev/zero, a FIFO), the sweep's and the tuning's options, the
reproduction's folder. The headline cases run the scripts as a user does; their variants
call the loaders in-process. docs/reliability.md lists each with its command.
"""

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.input_files import MAX_INPUT_BYTES
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.sweeps.sweep_plan import PlanSweep
from pa10_drake.sweeps.sweep_results import SweepState
from pa10_drake.sweeps.sweep_spec import LoadSweepSpec
from pa10_drake.tuning.tuning_spec import LoadTuneSpec

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = REPO / "scripts"
FIG4 = REPO / "diagrams" / "fig4_line.yaml"
FIG7 = REPO / "diagrams" / "fig7_force.yaml"
TUNE = REPO / "diagrams" / "tuning" / "tune.yaml"
BIG = "1" * 400  # a 400-digit integer
SPEC = f"""scenario_file: {FIG7}
scenarios: [conventional_1N]
duration: 0.3
grid:
  - {{field: robot.wall.stiffness, values: [2.0e4, 1.0e5]}}
metrics: [position_error_mm.rms]
"""
SPEC_RANDOM = SPEC + """random:
  samples: 4
  fields: [{field: robot.wall.dissipation, distribution: scale_uniform, low: 0.5, high: 2.0}]
"""


def _Run(script, *args, timeout=120):
    return subprocess.run([sys.executable, str(SCRIPTS / script), *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def _OneLine(proc, *words, code=2) -> str:
    assert proc.returncode == code, (proc.returncode, proc.stdout[-1500:], proc.stderr[-1500:])
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    lines = [x for x in proc.stderr.strip().splitlines() if not x.startswith("INFO:")]
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


def _Refused(*words, **load) -> str:
    with pytest.raises(ConfigError) as info:
        LoadScenario(filename=load.pop("filename", FIG4),
                     scenario_name=load.pop("scenario_name", "multirate"), **load)
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message
    return message


# ---------------------------------------------------------------------------------------
# Numbers as numbers, nesting, seeds


def test_a_400_digit_integer_is_refused_through_the_script(tmp_path):
    proc = _Run("simulate.py", FIG4, "--scenario-name", "multirate", "--scenario-text",
                f"{{robot: {{wall: {{stiffness: {BIG}}}}}}}", "--out", tmp_path / "out")
    line = _OneLine(proc, "robot.wall.stiffness", "an integer of about 400 digits",
                    "too large")
    assert len(line) < 300  # the digits are not echoed
    assert not (tmp_path / "out").exists()


def test_a_denormal_time_step_is_refused_through_the_script(tmp_path):
    proc = _Run("simulate.py", FIG4, "--scenario-name", "multirate", "--scenario-text",
                "{robot: {plant: {time_step: 5.0e-324}}}", "--out", tmp_path / "out")
    _OneLine(proc, "robot.plant.time_step", "more than 1e+09 steps")


@pytest.mark.parametrize("text, words", [
    (f"{{robot: {{initial_q: [{BIG}, 0, 0, 0, 0, 0, 0]}}}}", ["robot.initial_q[0]"]),
    (f"{{controller: {{gains: {{kp_motion: -{BIG}}}}}}}", ["controller.gains.kp_motion"]),
    ("{robot: {plant: {time_step: 1.0e-300}}}", ["robot.plant.time_step"]),
    ("{controller: {inner_period: 5.0e-324}}", ["controller.inner_period", "4.94066e-324"]),
    ("{controller: {outer_period: 1.0, inner_period: 1.0e-300}, robot: {plant: {time_step: "
     "1.0e-300}}}", ["more than 1e+09 steps"]),
    ("{identified_model: {seed: -1}}", ["identified_model.seed: -1", "a seed is an integer"]),
    ("{robot: {ft_sensor: {seed: -3}}}", ["robot.ft_sensor.seed: -3"]),
    ("{identified_model: {seed: 18446744073709551616}}", ["identified_model.seed",
                                                           "out of range"]),
    ("{robot: {ft_sensor: {seed: 1.5}}}", ["robot.ft_sensor.seed", "expected an integer"]),
    ("{a: " * 999 + "1" + "}" * 999, ["--scenario-text", "nested more than 32 levels"]),
    ("{a: " * 40 + "1" + "}" * 40, ["--scenario-text", "nested more than 32 levels"]),
    ("&a [*a]", ["--scenario-text"]),  # an alias inside its own anchor
    ("{duration: " + "9" * 5000 + "}", ["--scenario-text", "cannot read a value"]),
], ids=["big_list_entry", "big_negative", "tiny_time_step", "denormal_inner_period",
        "tiny_base", "negative_seed", "negative_sensor_seed", "seed_beyond_64_bits",
        "fractional_seed", "nested_999", "nested_40", "recursive_alias", "5000_digits"])
def test_numbers_nesting_and_seeds_are_refused_naming_the_field(text, words):
    _Refused(*words, scenario_text=text)


def test_a_billion_laughs_is_refused_without_being_built():
    levels = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    levels += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)]
    text = "{" + ", ".join(levels) + "}"  # 10^9 values when expanded
    _Refused("--scenario-text", "expands to more than", scenario_text=text)


def test_seeds_are_checked_where_they_are_declared():
    from pa10_drake.model.identified_model import IdentifiedModelConfig
    from pa10_drake.truth.sensors import ForceSensorConfig

    for config in (IdentifiedModelConfig, ForceSensorConfig):
        with pytest.raises(ConfigError, match=r"^seed: -1; a seed is an integer >= 0"):
            config(seed=-1)
        assert config(seed=2**63 - 1).seed == 2**63 - 1


# ---------------------------------------------------------------------------------------
# Only regular files, of a bounded size


def test_dev_zero_as_the_scenario_file_is_refused_at_once():
    proc = _Run("simulate.py", "/dev/zero", "--scenario-name", "x", timeout=60)
    _OneLine(proc, "/dev/zero", "a character device, not a regular file")


def test_a_fifo_as_the_scenario_file_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "scenario.yaml"
    os.mkfifo(fifo)
    proc = _Run("simulate.py", fifo, "--scenario-name", "x", "--out", tmp_path / "out",
                timeout=60)  # the old reader blocked on the open forever
    _OneLine(proc, str(fifo), "a FIFO (named pipe), not a regular file")


def test_dev_zero_in_inherit_and_a_huge_file_are_refused(tmp_path):
    _Refused("/dev/zero", "a character device", scenario_text="{inherit: [/dev/zero]}")
    huge = tmp_path / "huge.yaml"
    with open(huge, "wb") as f:
        f.truncate(MAX_INPUT_BYTES + 1)  # sparse: no disk used
    _Refused("huge.yaml", "larger than 4 MiB", filename=huge)
    fifo = tmp_path / "fragment.yaml"
    os.mkfifo(fifo)
    _Refused("fragment.yaml", "FIFO", scenario_text=f"{{inherit: [{fifo}]}}")


def test_a_sweep_spec_that_is_a_fifo_or_dev_zero_is_refused(tmp_path):
    fifo = tmp_path / "spec.yaml"
    os.mkfifo(fifo)
    proc = _Run("sweep.py", fifo, "--out", tmp_path / "out", timeout=60)
    _OneLine(proc, "FIFO")
    for path in ("/dev/zero", fifo):
        with pytest.raises(ConfigError, match="not a regular file"):
            LoadSweepSpec(path)
    with pytest.raises(ConfigError, match="not a regular file"):
        LoadTuneSpec("/dev/zero")


def test_a_sweep_spec_with_a_400_digit_integer_is_refused(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC.replace("1.0e5", BIG))
    with pytest.raises(ConfigError, match=r"grid\[0\]\.values\[1\]: an integer of about 400"):
        LoadSweepSpec(spec)
    spec.write_text(SPEC + f"random: {{samples: 2, seed: -{BIG}, fields: []}}\n")
    with pytest.raises(ConfigError, match=r"random\.seed: an integer of about 400 digits is "
                                          r"out of range"):
        LoadSweepSpec(spec)


def test_run_robot_refuses_a_400_digit_integer(tmp_path):
    proc = _Run("run_robot.py", FIG4, "--scenario-name", "multirate", "--scenario-text",
                f"{{robot: {{wall: {{stiffness: {BIG}}}}}}}", "--duration", "0.1")
    _OneLine(proc, "robot.wall.stiffness", "too large")


# ---------------------------------------------------------------------------------------
# sweep.py, tune.py, reproduce_paper.py options


@pytest.mark.parametrize("args, words", [
    (["--meshcat", "--wait", "-1"], "--wait: -1.0 must be a finite number of seconds >= 0"),
    (["--wait", "5"], "--wait: serves Meshcat after the run; give it with --meshcat"),
])
def test_wait_is_checked_before_the_run(tmp_path, args, words):
    proc = _Run("simulate.py", FIG4, "--scenario-name", "multirate", *args,
                "--out", tmp_path / "out")
    _OneLine(proc, words)
    assert not (tmp_path / "out").exists()


def test_sweep_duration_inf_is_refused_not_replaced(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC)
    proc = _Run("sweep.py", spec, "--duration", "inf", "--out", tmp_path / "out")
    _OneLine(proc, "--duration: inf must be a finite number of seconds > 0")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["100000000", "1e8"])
def test_sweep_samples_1e8_is_refused_at_once(tmp_path, value):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC_RANDOM)
    proc = _Run("sweep.py", spec, "--samples", value, "--out", tmp_path / "out", timeout=60)
    _OneLine(proc, "--samples: random.samples: 100000000", "200,000,000 runs",
             "at most 10,000")
    assert not (tmp_path / "out").exists()


def test_sweep_json_records_the_duration_each_scenario_ran(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC.replace("duration: 0.3\n", ""))
    own = LoadScenario(filename=FIG7, scenario_name="conventional_1N").duration
    assert SweepState(PlanSweep(LoadSweepSpec(spec)))["durations"] == {"conventional_1N": own}
    state = SweepState(PlanSweep(LoadSweepSpec(spec, duration=0.3)))
    assert state["durations"] == {"conventional_1N": 0.3}
    assert state["spec"]["duration"] == 0.3


def test_tune_truths_0_is_refused_before_a_cluster_starts(tmp_path):
    proc = _Run("tune.py", TUNE, "--truths", "0", "--out", tmp_path / "out")
    _OneLine(proc, "--truths: 0; must be an integer in [1, 10,000]")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("option, value", [("truths", -1), ("candidates", -3),
                                           ("candidates", 0), ("truths", 10**9)])
def test_tune_counts_are_checked_in_the_spec_layer(option, value):
    with pytest.raises(ConfigError, match=rf"^--{option}: {value}; must be an integer"):
        LoadTuneSpec(TUNE, **{option: value})
    spec = LoadTuneSpec(TUNE, candidates=2, truths=3)  # the overrides applied, re-checked
    assert (spec.search.candidates, spec.truths.samples, spec.search.min_trials) == (2, 3, 2)
    with pytest.raises(ConfigError, match=r"^--sampler: 'random'; valid: tpe, cmaes$"):
        LoadTuneSpec(TUNE, sampler="random")
    with pytest.raises(ConfigError, match=r"search: candidates 1, .* ≥ the 2 enqueued"):
        LoadTuneSpec(TUNE, candidates=1)  # the budget must hold the enqueued trials


def test_tune_resume_without_a_journal_is_refused_before_a_cluster_starts(tmp_path):
    proc = _Run("tune.py", TUNE, "--resume", "--controllers", "conventional",
                "--out", tmp_path / "out")
    _OneLine(proc, "--resume:", "study.journal: no such file")
    assert not (tmp_path / "out").exists()


TINY_TUNE = f"""
truths: {{samples: 2, seed: 1}}
search: {{candidates: 2, min_trials: 2, seed: 0}}
controllers:
  - name: conventional
    scenarios: [{{scenario: {FIG4}#conventional}}, {{scenario: {FIG7}#conventional_1N}}]
    parameters: [{{name: kp, distribution: loguniform, low: 1000.0, high: 4000.0}}]
    apply: [{{field: controller.gains.kp_motion, rule: set, source: kp}}]
"""


@pytest.mark.parametrize("edit, words", [
    (("parameters: [{name", "parameters: []\n    unused: [{name"), "controllers[0].parameters: "
                                                                   "empty"),
    (("apply: [{field", "apply: []\n    unused: [{field"), "controllers[0].apply: empty"),
    (("seed: 0", "seed: -1"), "search.seed: -1"),
    (("seed: 1", "seed: -1"), "truths.seed: -1"),
    (("candidates: 2,", "candidates: 9000,"), "runs per controller; at most 10,000"),
    (("seed: 0}", "seed: 0, pruner: median}"), "search.pruner: 'median'; valid: "
                                               "successive_halving, hyperband, none"),
    (("seed: 0}", "seed: 0, improvement: 2}"), "improvement 2.0, startup_trials 10; need"),
], ids=["no_parameters", "no_apply", "search_seed", "truths_seed", "too_many_runs",
        "pruner", "improvement"])
def test_tune_spec_edits_are_refused(tmp_path, edit, words):
    spec = tmp_path / "tune.yaml"
    spec.write_text(TINY_TUNE)
    LoadTuneSpec(spec)  # as written, it loads
    assert edit[0] in TINY_TUNE
    text = TINY_TUNE.replace(edit[0], edit[1], 1)
    if "unused:" in text:  # keep the YAML valid: the old list is dropped
        text = "\n".join(x for x in text.splitlines() if not x.strip().startswith("unused:"))
    spec.write_text(text)
    with pytest.raises(ConfigError, match=words.replace("[", r"\[").replace("]", r"\]")):
        LoadTuneSpec(spec)


def test_reproduce_out_that_is_a_file_and_report_only_without_a_study(tmp_path):
    target = tmp_path / "a_file"
    target.write_text("keep")
    _OneLine(_Run("reproduce_paper.py", "--out", target), str(target), "existing file")
    assert target.read_text() == "keep"
    missing = tmp_path / "missing"
    _OneLine(_Run("reproduce_paper.py", "--report-only", "--out", missing),
             "--report-only", "study.json: no such file")
    assert not missing.exists()


def test_a_float_field_takes_a_big_but_finite_integer():
    s = LoadScenario(filename=FIG7, scenario_name="multirate_1N",
                     scenario_text="{safety: {max_contact_force: 100000000000000000000}}")
    assert s.safety.max_contact_force == 1e20 and math.isfinite(s.safety.max_contact_force)


def test_reproduce_workers_must_be_positive(tmp_path):
    out = tmp_path / "never"
    _OneLine(_Run("reproduce_paper.py", "--workers", "0", "--out", out), "--workers: 0",
             "must be >= 1")
    assert not out.exists()
