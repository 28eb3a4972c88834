"""Scenario smoke tests and the bad-input behaviour of scripts/simulate.py.

- Every scenario of every YAML file under diagrams/ (whatever is there when the tests are
  collected) loads, builds and runs for a tiny duration with status "ok".
- The default scenario of scripts/simulate.py exists, is valid, and the script runs it.
- Bad input on the command line gives exit code ≠ 0 and a one-line error naming the field,
  never a traceback.
"""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pa10_drake.scenario.scenario import LoadScenario, ScenarioNames
from pa10_drake.simulation.runner import Run

REPO = Path(__file__).resolve().parents[1]
DIAGRAMS = REPO / "diagrams"
SIMULATE = REPO / "scripts" / "simulate.py"
FIG3C = DIAGRAMS / "fig3c_joint_tracking.yaml"


def _Cases():
    cases = []
    for path in sorted(DIAGRAMS.glob("*.yaml")):
        try:
            names = ScenarioNames(path)
        except Exception as e:  # an unreadable file still shows up as a failing case
            cases.append(pytest.param(path, None, str(e), id=f"{path.stem}-unreadable"))
            continue
        cases += [pytest.param(path, name, "", id=f"{path.stem}-{name}") for name in names]
    return cases


CASES = _Cases()
# Keep the whole smoke set well under a minute however many scenarios appear.
SMOKE_DURATION = 0.02 if len(CASES) <= 40 else 0.01  # [s]


def test_diagrams_has_scenarios():
    assert FIG3C.exists()
    assert ScenarioNames(FIG3C) == ["ijc", "computed_torque"]


@pytest.mark.parametrize("path, name, error", CASES)
def test_every_scenario_loads_and_runs(path, name, error):
    assert name is not None, f"{path.name}: cannot list its scenarios: {error}"
    scenario = LoadScenario(filename=path, scenario_name=name)
    result = Run(scenario=scenario, duration=SMOKE_DURATION, label=f"{path.stem}/{name}")
    s = result.summary
    assert s["status"] == "ok", f"{path.name} [{name}]: {s['status']}: {s['message']}"
    assert s["simulated_s"] == pytest.approx(SMOKE_DURATION)
    assert "metrics_error" not in s, s.get("metrics_error")
    assert len(result.logs["t"]) >= 2
    for name_, x in result.logs.items():
        assert np.isfinite(x).all(), name_


def _LoadSimulateModule():
    spec = importlib.util.spec_from_file_location("simulate_script", SIMULATE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_default_scenario_is_valid():
    path, name = _LoadSimulateModule().DefaultScenario()
    if not Path(path).exists():
        pytest.skip(f"the default scenario file {Path(path).relative_to(REPO)} is not there yet")
    assert name in ScenarioNames(path), f"{path}: no scenario '{name}'"
    scenario = LoadScenario(filename=path, scenario_name=name)
    # The most complete scenario: the multi-rate controller along the wall (issue: Fig 9).
    assert scenario.controller.kind == "multirate_osc"
    assert scenario.robot.wall.enabled


def _Simulate(*args, tmp_path: Path):
    return subprocess.run(
        [sys.executable, str(SIMULATE), *args, "--out", str(tmp_path / "out")],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_simulate_runs_the_default_scenario(tmp_path):
    path, _ = _LoadSimulateModule().DefaultScenario()
    if not Path(path).exists():
        pytest.skip(f"the default scenario file {Path(path).relative_to(REPO)} is not there yet")
    proc = _Simulate("--duration", "0.02", tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert summary["simulated_s"] == pytest.approx(0.02)
    for name in ("log.npz", "replay.html"):
        assert (tmp_path / "out" / name).exists(), name


def _AssertOneLineError(proc, *words):
    assert proc.returncode != 0, proc.stdout
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    for word in words:
        assert word in lines[0], lines[0]


@pytest.mark.parametrize(
    "text, field",
    [
        ("{controller: {nmae: x}}", "nmae"),  # unknown key
        ("{duration: [1]}", "duration"),  # wrong type
        ("{robot: {plant: {time_step: abc}}}", "time_step"),  # string for a float
        ("{controller: {period: -0.001}}", "period"),  # negative period
        ("{controller: {period: 0.0007}}", "period"),  # not a multiple of h
        # K_d·T = 3 ≥ 2: the sampled PD loop is unstable (Jury), named and explained
        ("{controller: {kd: [6000, 120, 120, 120, 120, 120, 120]}}",
         "controller.kp/kd[0]"),
    ],
    ids=["unknown_key", "wrong_type", "string_for_float", "negative_period", "not_a_multiple",
         "unstable_gain"],
)
def test_bad_scenario_text_gives_one_line_error(text, field, tmp_path):
    proc = _Simulate(
        str(FIG3C),
        "--scenario-name",
        "computed_torque",
        "--scenario-text",
        text,
        "--duration",
        "0.01",
        tmp_path=tmp_path,
    )
    _AssertOneLineError(proc, field)
    assert not (tmp_path / "out").exists()  # nothing ran


def test_period_not_a_multiple_names_the_plant_step(tmp_path):
    proc = _Simulate(
        str(FIG3C),
        "--scenario-name",
        "computed_torque",
        "--scenario-text",
        "{controller: {period: 0.0007}}",
        tmp_path=tmp_path,
    )
    _AssertOneLineError(proc, "controller.period", "time_step")


def test_misspelt_scenario_name_lists_the_available_ones(tmp_path):
    proc = _Simulate(str(FIG3C), "--scenario-name", "computed_torqe", tmp_path=tmp_path)
    _AssertOneLineError(proc, "computed_torqe", *ScenarioNames(FIG3C))


NAN_BIAS = "{robot: {ft_sensor: {bias: [.nan, 0, 0, 0, 0, 0]}}}"


def test_nan_sensor_bias_is_rejected_at_load_naming_the_field(tmp_path):
    proc = _Simulate(
        str(FIG3C), "--scenario-name", "computed_torque", "--scenario-text", NAN_BIAS,
        "--duration", "0.1", tmp_path=tmp_path,
    )
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert proc.returncode != 0
    assert not (tmp_path / "out").exists()
    _AssertOneLineError(proc, "bias")


@pytest.mark.parametrize("t_fault", [0.0, 0.05])
def test_nan_from_the_wrist_sensor_stops_the_run_and_keeps_the_results(
    tmp_path, monkeypatch, t_fault
):
    """A sensor that starts returning NaN (at t = 0, or mid-run) stops the run, the status
    and message say what and when, and summary.json, log.npz and the plots are written."""
    from pa10_drake.truth.plant_rate import PlantRateTruth

    weld_reaction = PlantRateTruth._WeldReaction

    def FaultyReaction(self, context):
        F_C = weld_reaction(self, context)
        if context.get_time() >= t_fault - 1e-12:
            F_C = F_C.copy()
            F_C[5] = np.nan  # the weld's force along the sensor's z: the whole force is NaN
        return F_C

    monkeypatch.setattr(PlantRateTruth, "_WeldReaction", FaultyReaction)
    scenario = LoadScenario(filename=DIAGRAMS / "fig4_line.yaml", scenario_name="multirate")
    out = tmp_path / "out"
    s = Run(scenario=scenario, duration=0.3, out_dir=out).summary
    assert s["status"] in ("nan", "sensor_fault"), s
    assert "measured_wrench" in s["message"], s["message"]
    assert t_fault - 1e-9 <= s["simulated_s"] <= t_fault + 0.01, s
    # The message says when: within one controller / safety period of the fault.
    import re

    t_msg = float(re.search(r"t = ([0-9.]+) s", s["message"]).group(1))
    assert t_fault - 1e-9 <= t_msg <= t_fault + 0.01, s["message"]
    on_disk = json.loads((out / "summary.json").read_text())
    assert on_disk["status"] == s["status"]
    with np.load(out / "log.npz") as log:
        assert log["t"][-1] <= s["simulated_s"] + 1e-9


def test_exponent_floats_and_misspelt_keys_in_scenario_text():
    # PyYAML reads 1.0e4 as a string (YAML 1.1); it is a valid float for Drake's loader.
    scenario = LoadScenario(
        filename=DIAGRAMS / "fig4_line.yaml", scenario_name="multirate",
        scenario_text="{robot: {wall: {stiffness: 2.5e4}}}",
    )
    assert scenario.robot.wall.stiffness == 2.5e4
    # A misspelt key names the field and suggests the right one.
    with pytest.raises(ValueError, match=r"robot\.wall\.stifness.*did you mean 'stiffness'"):
        LoadScenario(filename=DIAGRAMS / "fig4_line.yaml", scenario_name="multirate",
                     scenario_text="{robot: {wall: {stifness: 2.5e4}}}")
    # A real non-number is still refused, naming the field.
    with pytest.raises(ValueError, match=r"robot\.wall\.stiffness: expected a number"):
        LoadScenario(filename=DIAGRAMS / "fig4_line.yaml", scenario_name="multirate",
                     scenario_text="{robot: {wall: {stiffness: soft}}}")
