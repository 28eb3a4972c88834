"""Bad files, impossible options, interrupted runs: every failure named before work is lost.

Each case goes through `scripts/simulate.py` as a subprocess (exit code, a one-line message
naming the cause, no traceback, what is on disk afterwards), as a user meets it. The table
in docs/reliability.md lists the same cases with the test that proves each.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.simulation.results_folder import LOCK_NAME, ResultsFolder

REPO = Path(__file__).resolve().parents[1]
DIAGRAMS = REPO / "diagrams"
SIMULATE = REPO / "scripts" / "simulate.py"
FIG4 = DIAGRAMS / "fig4_line.yaml"
FIG7 = DIAGRAMS / "fig7_force.yaml"


def _Simulate(*args, timeout=300):
    return subprocess.run([sys.executable, str(SIMULATE), *map(str, args)], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def _OneLineError(proc, *words, code=2):
    assert proc.returncode == code, (proc.returncode, proc.stdout[-1500:], proc.stderr[-1500:])
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    lines = [x for x in proc.stderr.strip().splitlines() if not x.startswith("INFO:")]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: "), lines[0]
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


# ---------------------------------------------------------------------------------------
# 1. Malformed scenario files


MALFORMED = {
    "empty": (b"", "is empty"),
    "not_utf8": (b'x:\n  description: "\xff\xfe"\n', "is not UTF-8"),
    "top_level_list": (b"[1, 2]\n", "got a list"),
    "top_level_scalar": (b"42\n", "got a number"),
    "non_string_key": (b"1: {duration: 1.0}\n", "top-level key 1 is not a string"),
    "unparsable": (b"x: [1, 2\n  y: {\n", "not valid YAML"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_file_gives_one_line_and_exit_2(tmp_path, case):
    content, words = MALFORMED[case]
    path = tmp_path / f"{case}.yaml"
    path.write_bytes(content)
    out = tmp_path / "out"
    proc = _Simulate(path, "--out", out)  # no --scenario-name: the first scenario is looked up
    _OneLineError(proc, path.name, words)
    assert not out.exists()


def test_a_directory_given_as_the_file(tmp_path):
    proc = _Simulate(tmp_path, "--out", tmp_path / "out")
    _OneLineError(proc, "is a directory")


# ---------------------------------------------------------------------------------------
# 2. One error type, one voice: the dotted path from the scenario root


@pytest.mark.parametrize("text, words", [
    ("{robot: {friction: {warmup: {warm_coulomb_fraction: 2.0}}}}",
     ["robot.friction.warmup.warm_coulomb_fraction: 2.0; must be in (0, 1]"]),
    ("{robot: null}", ["robot: null is not allowed"]),
    ("{robot: {friction: {ripple: [{amplitude: [-1, 0, 0, 0, 0, 0, 0]}]}}}",
     ["robot.friction.ripple[0].amplitude[0]: -1"]),
    ("{friction_estimate: {sign_width: 0.0}}", ["friction_estimate.sign_width: 0"]),
    ("{task_reference: {line_duration: -1.0}}", ["task_reference.line_duration"]),
    ("{controller: {inner_period: 0.0}}", ["controller.inner_period: 0"]),
    ("{duration: -1.0}", ["duration: -1.0 must be > 0"]),
], ids=["friction", "null_robot", "ripple", "estimate", "task_reference", "controller",
        "scalar"])
def test_config_errors_name_the_dotted_field(tmp_path, text, words):
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--scenario-text", text,
                     "--out", tmp_path / "out")
    line = _OneLineError(proc, *words)
    # never a class name, never an index on a scalar
    assert "Config." not in line and "Config " not in line and "duration[0]" not in line


def _FloatFields(data, prefix=""):
    """(dotted path, value with NaN put in, the key path) for every float in a scenario's
    YAML data — each float scalar, and the first entry of each list of floats."""
    out = []
    if isinstance(data, dict):
        for k, v in data.items():
            out += _FloatFields(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(data, list) and data:
        out += _FloatFields(data[0], f"{prefix}[0]")
    elif isinstance(data, float):
        out.append(prefix)
    return out


def _Set(data, path, value):
    """A copy of `data` with the entry at dotted `path` (with [i]) replaced."""
    import copy
    import re

    data = copy.deepcopy(data)
    parts = re.findall(r"[^.\[\]]+|\[\d+\]", path)
    node = data
    for p in parts[:-1]:
        node = node[int(p[1:-1])] if p.startswith("[") else node[p]
    last = parts[-1]
    if last.startswith("["):
        node[int(last[1:-1])] = value
    else:
        node[last] = value
    return data


# One scenario per controller type, so that every tagged member's float fields are walked.
SCHEMA_SCENARIOS = [(FIG4, "multirate"), (FIG4, "conventional"),
                    (DIAGRAMS / "fig3c_joint_tracking.yaml", "ijc"),
                    (DIAGRAMS / "fig3c_joint_tracking.yaml", "computed_torque"),
                    (DIAGRAMS / "fig9_contour.yaml", "compliance_device")]


@pytest.mark.parametrize("path, name", SCHEMA_SCENARIOS, ids=lambda x: getattr(x, "stem", x))
def test_every_float_field_refuses_nan_and_inf_naming_it(tmp_path, path, name):
    """Property: NaN, +inf and −inf in any float field of the schema (walked from the fully
    resolved scenario, so every field is present) give a ConfigError naming that field."""
    from pa10_drake.scenario.scenario import ScenarioData
    from pa10_drake.scenario.scenario_files import DumpYaml

    base = ScenarioData(LoadScenario(filename=path, scenario_name=name))
    fields = _FloatFields(base)
    assert len(fields) > 40
    if (path, name) != SCHEMA_SCENARIOS[0]:  # the rest of the schema is walked once
        fields = [f for f in fields if f.startswith("controller.")]
        assert fields
    target = tmp_path / "s.yaml"
    for field in fields:
        for bad in (math.nan, math.inf, -math.inf):
            target.write_text(DumpYaml({"x": _Set(base, field, bad)}))
            with pytest.raises(ConfigError) as info:
                LoadScenario(filename=target, scenario_name="x")
            assert field in str(info.value), (field, str(info.value))


@pytest.mark.parametrize("text, field", [
    ("{robot: {initial_q: [.nan, 0.35, 0, 1.75, 0, -0.53, 0]}}", "robot.initial_q[0]"),
    ("{robot: {wall: {position: [.inf, 0, 0.5]}}}", "robot.wall.position[0]"),
    ("{robot: {friction: {effort_limit_margin: .inf}}}", "robot.friction.effort_limit_margin"),
])
def test_non_finite_numbers_through_the_script(tmp_path, text, field):
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--scenario-text", text,
                     "--out", tmp_path / "out")
    _OneLineError(proc, field, "not finite")
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------------------
# 4. Options checked before any work


def test_out_that_is_a_file_is_refused_before_the_run(tmp_path):
    target = tmp_path / "a_file"
    target.write_text("not a folder")
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--out", target)
    _OneLineError(proc, str(target), "existing file")
    assert target.read_text() == "not a folder"


@pytest.mark.parametrize("where", ["/dev/null/out", "/proc/pa10_drake_out"])
def test_out_that_cannot_be_created_is_refused(where):
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--out", where)
    _OneLineError(proc, where)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder anyway")
def test_out_that_is_not_writable_is_refused(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--out", folder)
    _OneLineError(proc, str(folder), "not writable")


@pytest.mark.parametrize("value", ["inf", "nan", "-1", "0"])
def test_duration_must_be_finite_and_positive(tmp_path, value):
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--duration", value,
                     "--out", tmp_path / "out")
    _OneLineError(proc, "--duration")


# ---------------------------------------------------------------------------------------
# 4–6. Progress by wall clock, interrupted runs kept, atomic results, one run per folder


def _Start(*args):
    return subprocess.Popen([sys.executable, str(SIMULATE), *map(str, args)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _WaitFor(predicate, timeout=120.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if predicate():
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_ends_the_run_cleanly_and_keeps_its_results(tmp_path, sig, code):
    out = tmp_path / "out"
    out.mkdir()
    # A stale run's files: a clean finish, 5 s — they must not survive the new run.
    (out / "summary.json").write_text(json.dumps({"status": "ok", "simulated_s": 5.0}))
    (out / "task_errors.png").write_bytes(b"stale")
    proc = _Start(FIG4, "--scenario-name", "multirate", "--duration", "1e9", "--out", out)
    try:
        assert _WaitFor(lambda: (out / LOCK_NAME).exists()), "the run never took its folder"
        # cleared once the run took the folder (the lock comes first, the clearing right after)
        assert _WaitFor(lambda: not (out / "summary.json").exists(), timeout=30.0), \
            "the stale summary.json survived the new run"
        # Progress is printed by wall clock (the duration is 1e9 s): the first line within
        # a few seconds, with simulated time, real-time factor and time left.
        line = proc.stderr.readline()
        while line.startswith("INFO:") or line.rstrip().endswith(("building the diagram",
                                                                  "simulating 1e+09 s")):
            line = proc.stderr.readline()  # the phase lines come first
        assert "t = " in line and "real-time factor" in line and "left" in line, line
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == code, err[-2000:]
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted", summary
    assert f"interrupted by {signal.Signals(sig).name}" in summary["message"]
    assert 0.0 < summary["simulated_s"] < 1e9
    for name in ("log.npz", "scenario.yaml", "replay.html", "task_errors.png"):
        assert (out / name).stat().st_size > 100, name
    logs = np.load(out / "log.npz")
    assert logs["t"][-1] <= summary["simulated_s"] + 1e-9
    assert not (out / LOCK_NAME).exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".")], list(out.iterdir())


def test_a_second_live_run_into_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "out"
    first = _Start(FIG4, "--scenario-name", "multirate", "--duration", "1e9", "--out", out)
    try:
        assert _WaitFor(lambda: (out / LOCK_NAME).exists())
        second = _Simulate(FIG4, "--scenario-name", "multirate", "--duration", "0.01",
                           "--out", out)
        _OneLineError(second, "another run is writing there", f"pid {first.pid}")
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=120)
    assert json.loads((out / "summary.json").read_text())["status"] == "interrupted"


def test_a_stale_lock_is_taken_over(tmp_path):
    folder = ResultsFolder(tmp_path)
    (tmp_path / LOCK_NAME).write_text(json.dumps({"pid": 2**22 + 12345, "label": "gone"}))
    folder.Acquire("new")
    assert json.loads((tmp_path / LOCK_NAME).read_text())["pid"] == os.getpid()
    folder.Release()
    assert not (tmp_path / LOCK_NAME).exists()


def test_atomic_write_keeps_the_old_file_when_the_writer_fails(tmp_path):
    folder = ResultsFolder(tmp_path)
    folder.WriteText("summary.json", '{"old": true}')
    with pytest.raises(RuntimeError):
        with folder.Atomic("summary.json") as tmp:
            tmp.write_text('{"new": tru')  # half written when the writer dies
            raise RuntimeError("killed while writing")
    assert json.loads((tmp_path / "summary.json").read_text()) == {"old": True}
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


# ---------------------------------------------------------------------------------------
# 7. Status says whether the task was done


def test_a_run_that_ends_off_target_is_not_ok(tmp_path):
    # The Fig 4 move ends within ~0.1 mm of its target; a 1 µm bound makes it "not done".
    # (0.8 s: past the metrics' 0.5 s motion start, inside the move.)
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--duration", "0.8",
                     "--scenario-text", "{safety: {max_final_position_error: 1.0e-6}}",
                     "--out", tmp_path / "out")
    assert proc.returncode == 1, proc.stderr[-2000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "task_not_achieved", s
    assert "safety.max_final_position_error" in s["message"]


def test_a_target_out_of_reach_is_warned_about(tmp_path):
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--duration", "0.02",
                     "--scenario-text", "{task_reference: {line_displacement: [0.5, 0.0, 0.0]}}",
                     "--out", tmp_path / "out")
    warnings = [x for x in proc.stderr.splitlines() if x.startswith("warning:")]
    assert warnings and "beyond the arm's reach" in warnings[0], proc.stderr[-2000:]
    assert "line point 1" in warnings[0]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["warnings"] == [w.removeprefix("warning: ") for w in warnings]


# ---------------------------------------------------------------------------------------
# 8. Force gains get a stability check


def test_unstable_force_gains_are_refused_naming_the_fields(tmp_path):
    proc = _Simulate(FIG7, "--scenario-name", "multirate_1N", "--scenario-text",
                     "{controller: {gains: {kp_force: [1.0e30, 1.0e30, 1.0e30, 0, 0, 0]}}}",
                     "--out", tmp_path / "out")
    _OneLineError(proc, "controller.gains.kp_force/ki_force/kv_force[0]", "unstable")


def test_the_default_force_gains_pass_and_a_stiff_wall_does_not():
    LoadScenario(filename=FIG7, scenario_name="multirate_1N")  # the shipped gains are stable
    with pytest.raises(ConfigError, match="sampled force loop unstable"):
        LoadScenario(filename=FIG7, scenario_name="multirate_1N",
                     scenario_text="{robot: {wall: {stiffness: 1.0e7}}}")


# ---------------------------------------------------------------------------------------
# 9. Torque saturation and chatter are reported and bounded


def test_summary_reports_the_torque(tmp_path):
    # On the rigid truth (on the default flexible truth this controller's scenario gains
    # saturate the elbow: docs/truth.md)
    proc = _Simulate(FIG4, "--scenario-name", "multirate", "--duration", "0.2",
                     "--scenario-text", "{inherit: [diagrams/fragments/truth_rigid.yaml]}",
                     "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr[-2000:]
    torque = json.loads((tmp_path / "out" / "summary.json").read_text())["torque"]
    for key in ("saturated_fraction", "rate_rms", "sign_flip_fraction", "max_abs"):
        assert len(torque[key]) == 7, key
    assert torque["worst"]["joint"] in range(1, 8)
    # at rest-to-move the shoulder holds ~tens of N·m, never its 158 N·m limit
    assert torque["saturated_fraction"] == [0.0] * 7
    assert 1.0 < max(torque["max_abs"]) < 158.0


def test_a_torque_held_at_its_limit_stops_the_run(tmp_path):
    # An independent joint PID with absurd gains slams the torques to their limits.
    proc = _Simulate(DIAGRAMS / "fig3c_joint_tracking.yaml", "--scenario-name", "ijc",
                     "--duration", "1.0", "--scenario-text",
                     "{controller: {kp: [1.0e7, 1.0e7, 1.0e7, 1.0e7, 1.0e7, 1.0e7, 1.0e7]}}",
                     "--out", tmp_path / "out")
    assert proc.returncode == 1, proc.stderr[-2000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "torque_saturated", s
    assert "safety.max_saturated_time" in s["message"] and "joint" in s["message"]
    assert s["simulated_s"] < 1.0
    assert (tmp_path / "out" / "log.npz").exists()


# ---------------------------------------------------------------------------------------
# 10. The wrist sensor is tared before the approach


@pytest.mark.parametrize("tare", [True, False])
def test_a_biased_sensor_latches_no_false_contact_once_tared(tare):
    from pa10_drake.simulation.runner import Run

    scenario = LoadScenario(filename=FIG7, scenario_name="multirate_1N", scenario_text=(
        "{robot: {ft_sensor: {bias: [5.0, 0.0, 0.0, 0.0, 0.0, 0.0], tare_at_start: %s}}}"
        % str(tare).lower()))
    s = Run(scenario=scenario, duration=0.3).summary
    if tare:  # the approach is still under way (the wall is 6 mm away at 4 mm/s)
        assert s["contact_time_s"] < 0.0, s["contact_time_s"]
    else:  # the untared 5 N bias reads as contact within a few samples
        assert 0.0 <= s["contact_time_s"] < 0.02, s["contact_time_s"]
