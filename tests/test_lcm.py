"""The LCM boundary (pa10_drake/hardware, scripts/run_robot.py, scripts/run_controller.py).

- The messages: the committed Python is what lcm-gen makes of the .lcm files; they encode,
  decode and clone (Drake's deepcopy) to equal values.
- The driver's law: a fresh command is applied, a stale one gives way to the gravity hold
  with the status bit, a malformed one is refused and the previous one stays.
- Both sides in one diagram over memq:// on the Fig 4 multi-rate move: the tracking error is
  within 2× of the in-diagram run's over the same window.
- Two processes over UDP multicast, inside a network namespace this test creates (only its
  loopback interface exists, so no packet can leave the machine): the controller runs 2 s,
  then stops; the robot's watchdog holds the gravity torque and says so.
- Bad command lines: one line naming the option or field, exit 2.
"""

import copy
import filecmp
import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.pa10 import ParsePa10
from pa10_drake.control.sampled import SensorFault
from pa10_drake.hardware.client import StatusReceiver
from pa10_drake.hardware.controller_station import MakeControllerStation
from pa10_drake.hardware.driver import CommandReceiver, DriverStep, InitialDriverState
from pa10_drake.hardware.messages import LatestMessage, lcmt_pa10_command, lcmt_pa10_status
from pa10_drake.hardware.processes import (
    DriveByStatus,
    NoRobotError,
    RunController,
    RunLoopback,
    StatusClock,
)
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.simulation.runner import Run

REPO = Path(__file__).resolve().parents[1]
FIG4 = REPO / "diagrams" / "fig4_line.yaml"
LCMTYPES = REPO / "pa10_drake" / "hardware" / "pa10_lcmtypes"
S = lcmt_pa10_status
N = 7
T_WD = 0.05  # [s] the default watchdog


def _Gravity():
    """q → g(q) of a plant parsed here from the URDF (independent of the driver's model)."""
    plant = MultibodyPlant(time_step=0.0)
    instance = ParsePa10(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()

    def g(q):
        plant.SetPositions(context, instance, q)
        return -plant.CalcGravityGeneralizedForces(context)

    return g


GRAVITY = _Gravity()
Q = np.array([0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0])
LIMIT = np.full(N, 100.0)


def _Command(utime, tau, status_utime=0, velocities=()):
    c = lcmt_pa10_command()
    c.utime, c.status_utime = utime, status_utime
    c.num_joints, c.joint_torque = len(tau), list(tau)
    c.num_velocities, c.joint_velocity = len(velocities), list(velocities)
    return c


# --- messages ---------------------------------------------------------------------------

def test_committed_python_is_what_lcm_gen_makes(tmp_path):
    lcm_gen = shutil.which("lcm-gen") or str(Path(sys.executable).parent / "lcm-gen")
    if not Path(lcm_gen).exists():
        pytest.skip("lcm-gen not installed (pip install lcm)")
    sources = sorted(str(p) for p in LCMTYPES.glob("*.lcm"))
    subprocess.run([lcm_gen, "-p", "--ppath", str(tmp_path), *sources], check=True)
    for name in ("__init__.py", "lcmt_pa10_status.py", "lcmt_pa10_command.py"):
        assert filecmp.cmp(tmp_path / "pa10_lcmtypes" / name, LCMTYPES / name, shallow=False), (
            f"{name} differs from lcm-gen's output: regenerate with "
            f"lcm-gen -p --ppath pa10_drake/hardware {' '.join(Path(s).name for s in sources)}")


def test_messages_encode_decode_and_clone_to_equal_values():
    status = lcmt_pa10_status()
    status.utime, status.num_joints = 123456, N
    status.joint_position_measured = list(Q)
    status.joint_velocity_estimated = [0.1 * i for i in range(N)]
    status.joint_torque_commanded = [1.0 * i for i in range(N)]
    status.joint_torque_applied = [0.9 * i for i in range(N)]
    status.wrench = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3]
    status.command_utime, status.status = 99, S.STATUS_WATCHDOG_HOLD | S.STATUS_SIMULATED
    for msg in (status, _Command(7, [0.5] * N, status_utime=5)):
        decoded = type(msg).decode(msg.encode())
        cloned = copy.deepcopy(decoded)
        for name in msg.__slots__:
            assert list(np.atleast_1d(getattr(decoded, name))) == \
                list(np.atleast_1d(getattr(msg, name))), name
            assert list(np.atleast_1d(getattr(cloned, name))) == \
                list(np.atleast_1d(getattr(msg, name))), name
    # A clone of a message built with lists does not share them.
    cloned = copy.deepcopy(status)
    status.wrench[0] = -1.0
    assert cloned.wrench[0] == 1.0


# --- the driver's law -------------------------------------------------------------------

def _Step(t, command, prev):
    return DriverStep(t, command, prev, Q, GRAVITY, LIMIT, T_WD)


def test_a_fresh_command_is_applied_and_its_round_trip_measured():
    tau = np.arange(1.0, 8.0)
    s = _Step(1.0, _Command(900_000, tau, status_utime=999_000), InitialDriverState())
    np.testing.assert_array_equal(s.torque, tau)
    assert s.status == S.STATUS_SIMULATED  # no hold, no fault
    assert s.command_utime == 900_000
    assert s.round_trip == pytest.approx(1.0 - 0.999)  # t − status_utime


def test_no_command_yet_holds_gravity():
    s = _Step(0.0, lcmt_pa10_command(), InitialDriverState())
    np.testing.assert_allclose(s.torque, GRAVITY(Q), atol=1e-9)
    assert s.status & S.STATUS_WATCHDOG_HOLD and s.status & S.STATUS_NO_COMMAND_YET


def test_a_stale_command_gives_way_to_the_gravity_hold():
    tau = np.full(N, 2.0)
    cmd = _Command(1, tau)
    s = _Step(1.0, cmd, InitialDriverState())
    # The same message (same utime) is not fresh again: in force until t_last + T_wd ...
    s = _Step(1.0 + T_WD, cmd, s)
    np.testing.assert_array_equal(s.torque, tau)
    assert not s.status & S.STATUS_WATCHDOG_HOLD
    # ... and held at ĝ(q̃) after it.
    s = _Step(1.0 + T_WD + 5e-4, cmd, s)
    np.testing.assert_allclose(s.torque, GRAVITY(Q), atol=1e-9)
    assert s.status & S.STATUS_WATCHDOG_HOLD
    assert not s.status & S.STATUS_NO_COMMAND_YET
    # A new command ends the hold.
    s = _Step(2.0, _Command(2, -tau), s)
    np.testing.assert_array_equal(s.torque, -tau)
    assert not s.status & S.STATUS_WATCHDOG_HOLD


@pytest.mark.parametrize("bad", [
    _Command(2, [np.nan] + [0.0] * 6),
    _Command(2, [0.0] * 6),
    _Command(2, [0.0] * N, velocities=[0.1] * N),
], ids=["nan_torque", "six_joints", "velocity_references"])
def test_a_malformed_command_is_refused_and_the_previous_one_stays(bad):
    tau = np.full(N, 3.0)
    s = _Step(1.0, _Command(1, tau), InitialDriverState())
    s = _Step(1.001, bad, s)
    np.testing.assert_array_equal(s.torque, tau)
    assert s.status & S.STATUS_COMMAND_REJECTED
    s = _Step(1.002, _Command(3, tau), s)
    assert not s.status & S.STATUS_COMMAND_REJECTED


def test_a_torque_beyond_the_limit_is_flagged():
    tau = np.zeros(N)
    tau[3] = 150.0
    s = _Step(1.0, _Command(1, tau), InitialDriverState())
    assert s.status & S.STATUS_TORQUE_SATURATED


def test_command_receiver_holds_gravity_when_commands_stop():
    dut = CommandReceiver(period=5e-4, gravity=GRAVITY, effort_limit=LIMIT,
                          watchdog_timeout=T_WD)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    tau = np.full(N, 4.0)
    dut.GetInputPort("lcmt_pa10_command").FixValue(
        context, AbstractValue.Make(_Command(10, tau, status_utime=1)))
    dut.GetInputPort("measured_state").FixValue(context, np.concatenate([Q, np.zeros(N)]))
    simulator.AdvanceTo(0.01)  # the command (new at t = 0) is in force until 0.05 s
    np.testing.assert_array_equal(dut.GetOutputPort("actuation").Eval(context), tau)
    assert int(dut.GetOutputPort("status_word").Eval(context)[0]) == S.STATUS_SIMULATED
    simulator.AdvanceTo(0.06)  # nothing new since: hold ĝ(q̃)
    np.testing.assert_allclose(dut.GetOutputPort("actuation").Eval(context), GRAVITY(Q),
                               atol=1e-9)
    assert int(dut.GetOutputPort("status_word").Eval(context)[0]) & S.STATUS_WATCHDOG_HOLD


def test_status_receiver_unpacks_and_stops_on_a_stale_status():
    dut = StatusReceiver(channel="PA10_STATUS", period=5e-4, stale_timeout=T_WD)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    msg = lcmt_pa10_status()
    msg.utime, msg.num_joints = 5, N
    msg.joint_position_measured, msg.joint_velocity_estimated = list(Q), [0.0] * N
    msg.joint_torque_commanded = msg.joint_torque_applied = [1.0] * N
    msg.wrench = [0.0, 0.0, 20.0, 0.0, 0.0, 0.0]
    dut.get_input_port().FixValue(context, AbstractValue.Make(msg))
    simulator.AdvanceTo(0.01)
    np.testing.assert_array_equal(dut.GetOutputPort("measured_state").Eval(context)[:N], Q)
    assert dut.GetOutputPort("measured_wrench").Eval(context)[2] == 20.0
    with pytest.raises(SensorFault, match="no new status"):
        simulator.AdvanceTo(0.1)


def test_run_controller_without_a_robot_says_so():
    scenario = LoadScenario(filename=FIG4, scenario_name="multirate",
                            scenario_text="{hardware: {startup_timeout: 0.2}}")
    with pytest.raises(NoRobotError, match="no lcmt_pa10_status on PA10_STATUS"):
        RunController(scenario=scenario, lcm=DrakeLcm("memq://"))


def _Status(utime):
    msg = lcmt_pa10_status()
    msg.utime, msg.num_joints = utime, N
    msg.joint_position_measured, msg.joint_velocity_estimated = list(Q), [0.0] * N
    msg.joint_torque_commanded = msg.joint_torque_applied = [0.0] * N
    msg.wrench = [0.0] * 6
    return msg


def test_the_controller_runs_on_the_robots_clock_and_stops_when_it_stops():
    scenario = LoadScenario(filename=FIG4, scenario_name="multirate",
                            scenario_text="{hardware: {status_timeout: 0.2}}")
    lcm = DrakeLcm("memq://")
    clock = StatusClock(lcm, "PA10_STATUS")
    # No Python handler on an LCM the diagram pumps inside AdvanceTo (pydrake ≥ 1.58 runs it
    # without the GIL): the commands are counted by a C++ subscriber of their own.
    commands = LatestMessage(lcm, "PA10_COMMAND", lcmt_pa10_command)
    station = MakeControllerStation(scenario, lcm, Q)
    lcm.Publish("PA10_STATUS", _Status(7_000_000).encode())
    lcm.HandleSubscriptions(0)  # the status the controller starts from (u₀)
    for k in (1, 2):  # two more samples, 0.5 ms apart on the robot's clock, then nothing
        lcm.Publish("PA10_STATUS", _Status(7_000_000 + 500 * k).encode())
    simulator = Simulator(station.diagram)
    status, message, _, response = DriveByStatus(
        simulator, clock, u0=7_000_000, duration=1.0, offset=1e-5, status_timeout=0.2,
        stop=lambda: station.safety.stop)
    assert status == "robot_lost", message
    # It advanced to the last stamp + ε, no further, and answered each status it used.
    assert simulator.get_context().get_time() == pytest.approx(1e-3 + 1e-5)
    assert len(response) >= 1
    lcm.HandleSubscriptions(0)
    assert commands.Take() and commands.count >= 1
    last = commands.message
    assert last.status_utime == 7_001_000
    assert last.num_joints == N and np.isfinite(last.joint_torque).all()


# --- both sides in one diagram over memq:// ---------------------------------------------

# The accuracy comparisons run on the rigid truth: on the default flexible truth these
# scenario gains are in a torque limit cycle (docs/truth.md), which says nothing about LCM.
RIGID = "{inherit: [diagrams/fragments/truth_rigid.yaml]}"


def test_loopback_over_memq_tracks_within_twice_the_in_diagram_error(tmp_path):
    scenario = LoadScenario(filename=FIG4, scenario_name="multirate", scenario_text=RIGID)
    duration = 1.5  # the first second of the move (it starts at 0.5 s)
    lcm_run = RunLoopback(scenario=scenario, duration=duration, out_dir=tmp_path / "lcm",
                          label="fig4_line/multirate")
    direct = Run(scenario=scenario, duration=duration)
    s = lcm_run.summary
    assert s["status"] == "ok", s["message"]
    e_lcm = s["position_error_mm"]["rms"]  # encoder angles from the status stream
    e_truth = s["truth_metrics"]["position_error_mm"]["rms"]  # the robot's true angles
    e_direct = direct.summary["position_error_mm"]["rms"]
    assert 0 < e_lcm < 2.0 * e_direct, (e_lcm, e_direct)
    assert 0 < e_truth < 2.0 * e_direct, (e_truth, e_direct)
    # Every command after the first status reached the driver: one per tick, fresh.
    robot = s["robot"]
    assert robot["round_trip"]["samples"] > 0.9 * duration / scenario.logging.period
    assert "STATUS_SIMULATED" in s["boundary"]["status_bits_seen"]
    # The same results folder as simulate.py writes (no replay).
    out = tmp_path / "lcm"
    for name in ("scenario.yaml", "summary.json", "log.npz", "task_errors.png"):
        assert (out / name).exists(), name
    written = json.loads((out / "summary.json").read_text())
    assert written["metrics_source"].startswith("the status stream")
    assert LoadScenario(filename=out / "scenario.yaml").hardware == scenario.hardware


@pytest.mark.parametrize("path, name", [
    ("fig3c_joint_tracking.yaml", "ijc"),
    ("fig3c_joint_tracking.yaml", "computed_torque"),
    ("fig4_line.yaml", "conventional"),
    ("fig4_line.yaml", "multirate"),
])
def test_every_pa10_controller_runs_behind_the_boundary(path, name):
    scenario = LoadScenario(filename=REPO / "diagrams" / path, scenario_name=name,
                            scenario_text="{metrics: {motion_start: 0.0}}")
    s = RunLoopback(scenario=scenario, duration=0.05).summary
    assert s["status"] == "ok", s["message"]
    assert s["robot"]["round_trip"]["samples"] > 0  # its commands reached the driver
    key = "position_error_mm" if "fig4" in path else "joint_error_mrad"
    assert np.isfinite(s[key]["rms"]) and np.isfinite(s["truth_metrics"][key]["rms"])


# --- two processes over UDP inside a private network namespace --------------------------

# As root: a new network namespace; otherwise inside a new user namespace that maps us to
# root (where unprivileged user namespaces are enabled).
UNSHARE = ["unshare", "-n"] if os.geteuid() == 0 else ["unshare", "-r", "-n"]


def _NamespaceUnavailable() -> str:
    """Why a private network namespace cannot be made here ('' if it can)."""
    for tool in ("unshare", "ip"):
        if shutil.which(tool) is None:
            return f"'{tool}' is not installed"
    probe = subprocess.run(
        [*UNSHARE, "sh", "-c", "ip link set lo up && ip route add 224.0.0.0/4 dev lo"],
        capture_output=True, text=True, timeout=20)
    if probe.returncode != 0:
        return f"{' '.join(UNSHARE)} failed: {probe.stderr.strip() or probe.returncode}"
    return ""


NAMESPACE = _NamespaceUnavailable()

# Runs inside `unshare -n`: a network namespace whose only interface is its own loopback,
# with the multicast route on it. The robot starts first; the controller runs 2 s and exits;
# the robot keeps running for 3 s of wall time (its watchdog holds), then gets SIGTERM.
TWO_PROCESSES = r"""
set -e
ip link set lo up
ip route add 224.0.0.0/4 dev lo
test "$(ip -o link show | wc -l)" = 1   # nothing but lo
"$PY" scripts/run_robot.py "$FIG4" --scenario-name multirate --lcm-url "$URL" \
    --scenario-text "$RIGID" --duration 60 --out "$OUT/robot" > "$OUT/robot.txt" 2>&1 &
ROBOT=$!
set +e
"$PY" scripts/run_controller.py "$FIG4" --scenario-name multirate --lcm-url "$URL" \
    --scenario-text "$RIGID" --duration 2.0 --out "$OUT/controller" > "$OUT/controller.txt" 2>&1
echo "controller $?"
sleep 3
kill -TERM $ROBOT
wait $ROBOT
echo "robot $?"
"""


# The robot at a tenth of real time: the test is of the boundary, not of the machine's speed.
# The controller's lateness counts in robot time as wall lateness × realtime_rate. At 0.5, a
# loaded 2-core machine (CI, two busy processes beside the test) made the controller late by
# more than the tuned gains' delay margin (docs/hardware.md: 1.5 ms gives a limit cycle,
# 2 mm RMS): 1.13 mm RMS measured with the robot only reaching 0.25× (CPU-bound, not pacing),
# and one CI run ended not ok. At 0.1 the robot paces with CPU to spare and a 50 ms wall stall
# is 5 ms of robot time, inside the 50 ms watchdogs.
UDP_TEXT = "{inherit: [diagrams/fragments/truth_rigid.yaml], hardware: {realtime_rate: 0.1}}"


@pytest.mark.skipif(bool(NAMESPACE), reason=f"no private network namespace: {NAMESPACE}")
def test_two_processes_over_udp_in_a_namespace_and_the_watchdog(tmp_path):
    env = dict(os.environ, PY=sys.executable, FIG4=str(FIG4), OUT=str(tmp_path),
               URL="udpm://239.255.76.67:7667?ttl=0", RIGID=UDP_TEXT)
    proc = subprocess.run([*UNSHARE, "bash", "-c", TWO_PROCESSES], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=150)
    # The logs' last lines (pytest cuts a long message from the end, where the verdict is).
    logs = "\n".join(f"--- {name}.txt (end) ---\n" + (tmp_path / f"{name}.txt").read_text()[-1500:]
                     for name in ("robot", "controller") if (tmp_path / f"{name}.txt").exists())
    # The controller ended by itself (0); the robot by the SIGTERM (143, its results written).
    assert proc.returncode == 0 and proc.stdout.split() == ["controller", "0", "robot", "143"], \
        f"{proc.stdout!r} {proc.stderr!r}\n{logs}"

    controller = json.loads((tmp_path / "controller" / "summary.json").read_text())
    assert controller["status"] == "ok", (controller["message"], logs)
    assert controller["simulated_s"] == pytest.approx(2.0)
    assert controller["boundary"]["lcm_url"] == env["URL"]
    assert "STATUS_SIMULATED" in controller["boundary"]["status_bits_seen"]
    # The loop closed (0.16 mm RMS measured at the shipped gains, quiet or beside two busy
    # processes; the same controller on its own clock
    # against a robot at 0.7× real time gave 5 mm): an order of magnitude of slack for load.
    assert controller["position_error_mm"]["rms"] < 1.0
    for name in ("scenario.yaml", "log.npz", "task_errors.png"):
        assert (tmp_path / "controller" / name).exists(), name

    robot = json.loads((tmp_path / "robot" / "robot_summary.json").read_text())
    assert robot["status"] == "interrupted" and "SIGTERM" in robot["message"], robot
    assert robot["round_trip"]["samples"] > 100  # commands arrived, each echoing a status
    log = np.load(tmp_path / "robot" / "robot_log.npz")
    t, word = log["t"], log["status_word"][:, 0].astype(int)
    hold = (word & S.STATUS_WATCHDOG_HOLD) != 0
    # Held before the controller connected, commanded while it ran, held after it stopped.
    t_on, t_off = robot["commanded_from_s"], robot["commanded_until_s"]
    assert not hold[(t >= t_on) & (t <= t_off)].all()
    after = t > t_off + T_WD + 0.01
    assert after.sum() > 100, "the robot did not outlive the controller"
    assert hold[after].all() and not (word[after] & S.STATUS_NO_COMMAND_YET).any()
    # The torque held is the gravity torque at the encoder angles (the arm is at rest: the
    # one-tick offset between the logged angles and those the driver used is below a count).
    q = log["measured_state"][after, :N]
    tau_hold = np.array([GRAVITY(qk) for qk in q])
    np.testing.assert_allclose(log["actuation"][after], tau_hold, atol=2e-2)
    assert np.max(np.abs(tau_hold)) > 1.0  # and it is not a zero torque


# --- the command lines ------------------------------------------------------------------

def _Script(name):
    spec = importlib.util.spec_from_file_location(name, REPO / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("script", ["run_robot", "run_controller"])
@pytest.mark.parametrize("args, words", [
    (["--lcm-url", "tcp://x"], ["--lcm-url", "udpm://"]),
    (["--lcm-url", "udpm://10.0.0.1:7667?ttl=0"], ["--lcm-url"]),  # not a multicast group
    (["--lcm-url", "memq://"], ["--lcm-url", "memq://"]),
    (["--watchdog", "0"], ["--watchdog"]),
    (["--watchdog", "0.001"], ["--watchdog", "hardware.watchdog_timeout"]),
    (["--duration", "-1"], ["--duration"]),
    (["--scenario-text", "{hardware: {publish_offset: 0.01}}"], ["hardware.publish_offset"]),
    (["--scenario-text", "{hardware: {status_chanel: X}}"], ["status_chanel"]),
], ids=["scheme", "unicast", "memq", "watchdog_zero", "watchdog_short", "duration",
        "offset_too_long", "misspelt"])
def test_bad_command_lines_give_one_line_naming_the_option(script, args, words, capsys):
    code = _Script(script).main([str(FIG4), "--scenario-name", "multirate", *args])
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for word in words:
        assert word in lines[0], lines[0]


def test_the_fig9_device_is_not_a_robot(capsys):
    code = _Script("run_robot").main([str(REPO / "diagrams" / "fig9_contour.yaml"),
                                      "--scenario-name", "compliance_device"])
    assert code == 2 and "ComplianceDevice" in capsys.readouterr().err


def test_hardware_config_names_its_fields():
    with pytest.raises(ConfigError, match="hardware.command_channel"):
        LoadScenario(filename=FIG4, scenario_name="multirate",
                     scenario_text="{hardware: {command_channel: PA10_STATUS}}")
