"""Runners for the two sides of the LCM boundary, and for both in one diagram.

- `RunRobot`: the simulated PA10 (`sim_robot.py`) paced to real time, until `duration` or
  an interrupt; returns (and writes) the driver's record: round trips, watchdog holds.
- `RunController`: waits for the robot's first status, builds the controller side
  (`controller_station.py`) from the measured pose, runs it on the robot's clock (advancing
  to each status's stamp, as Drake's LcmDrivenLoop does, so the loop closes on the robot's
  time even when the simulated robot runs slower than real time) and writes the same results
  folder as `simulation/runner.Run` (scenario.yaml, summary.json, log.npz, plots), its metrics
  computed from the status stream.
- `RunLoopback`: both sides in one diagram over `memq://`, as fast as the machine goes
  (deterministic): the boundary's own effect, measured against the in-diagram run, with the
  truth's metrics beside the status stream's.
"""

import copy
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.lcm import DrakeLcm
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder

from pa10_drake.common.jsonable import DumpJson
from pa10_drake.common.provenance import Versions
from pa10_drake.control.sampled import SensorFault
from pa10_drake.hardware.controller_station import ControllerStation, MakeControllerStation
from pa10_drake.hardware.messages import LatestMessage, lcmt_pa10_status
from pa10_drake.hardware.sim_robot import MakeSimRobot, SimRobot
from pa10_drake.scenario.scenario import Scenario
from pa10_drake.simulation.results_folder import ResultsFolder
from pa10_drake.simulation.runner import (
    Logs,
    MetricsFromLogs,
    PlotsFromLogs,
    Result,
    RunControl,
    SimulatorFailure,
    SummaryHead,
    TaskOutcome,
    TipTrajectory,
    _Simulate,
    _WriteResults,
)

N = 7
STATUS_BITS = {name: getattr(lcmt_pa10_status, name) for name in dir(lcmt_pa10_status)
               if name.startswith("STATUS_")}
METRICS_SOURCE = ("the status stream: joint and tool-tip errors from the encoder angles q~ "
                  "(tool tip through the identified model's kinematics, the truth's own: "
                  "only its inertias differ), force errors from the wrist sensor's wrench; "
                  "the true contact wrench is not on the boundary. Each status is placed at "
                  "its own sample time (log.npz: status_time, *_aligned), not at the "
                  "controller tick that logged it")
ALIGNED = ("measured_state", "measured_wrench")


class NoRobotError(RuntimeError):
    """No status arrived within hardware.startup_timeout."""


def StatusBitNames(words: np.ndarray) -> list[str]:
    """Names of the STATUS_* bits set in any of `words`."""
    seen = int(np.bitwise_or.reduce(words.astype(np.int64).ravel())) if words.size else 0
    return sorted(name for name, bit in STATUS_BITS.items() if seen & bit)


def BitFraction(words: np.ndarray, bit: int) -> float:
    """Fraction of samples with `bit` set (nan: no samples)."""
    w = words.astype(np.int64).ravel()
    return float(np.mean((w & bit) != 0)) if w.size else float("nan")


def RoundTripStats(command_utime: np.ndarray, round_trip: np.ndarray) -> dict:
    """Round trip status sample → command in force at the driver [ms], one value per
    logged change of the command in force."""
    u = command_utime.ravel()
    rt = round_trip.ravel()
    changed = np.flatnonzero((np.diff(u, prepend=0.0) != 0) & np.isfinite(rt) & (u > 0))
    x = rt[changed] * 1e3
    if x.size == 0:
        return {"samples": 0}
    return {"samples": int(x.size), "mean_ms": float(np.mean(x)),
            "median_ms": float(np.median(x)), "p99_ms": float(np.percentile(x, 99)),
            "min_ms": float(np.min(x)), "max_ms": float(np.max(x))}


def AlignStatusLogs(logs: dict, utime_origin: float) -> None:
    """Adds logs["status_time"] = (status_utime − utime_origin)·1e-6, the time on the
    controller's clock that each logged status's sample stands for, and `<name>_aligned` for
    the signals in ALIGNED: their values at the log times t, interpolated along those times.

    A logged status need not be the one of its log time: a controller catching up on the
    robot's clock runs several ticks that all hold the newest status, and in one diagram a
    status reaches the controller a tick after it was sent. Errors are measured between a
    reference and the arm at the same instant; on Fig 4 a tick of misplacement (0.5 ms at
    ~0.17 m/s) moves the RMS position error by ~0.03 mm."""
    t = logs["t"]
    s = (logs["status_utime"].ravel() - utime_origin) * 1e-6
    logs["status_time"] = s
    s_unique, first = np.unique(s, return_index=True)
    for name in ALIGNED:
        x = logs[name]
        logs[f"{name}_aligned"] = (
            np.column_stack([np.interp(t, s_unique, x[first, j]) for j in range(x.shape[1])])
            if len(s_unique) > 1 else x.copy())


def _RealTime(scenario: Scenario):
    """The scenario's simulator config, paced to hardware.realtime_rate (1: real time)."""
    config = copy.copy(scenario.simulator)
    config.target_realtime_rate = scenario.hardware.realtime_rate
    return config


def RobotSummary(logs: dict, status: str, message: str, simulated: float, wall: float,
                 lcm_url: str) -> dict:
    """The driver's record of a run: how commands arrived and when it held."""
    w = logs["status_word"]
    commanded = logs["t"][(w.ravel().astype(np.int64) & STATUS_BITS["STATUS_WATCHDOG_HOLD"]) == 0]
    return {
        "versions": Versions(),
        "status": status,
        "message": message,
        "lcm_url": lcm_url,
        "simulated_s": simulated,
        "wall_s": wall,
        "real_time_factor": simulated / wall if wall > 0 else float("nan"),
        "round_trip": RoundTripStats(logs["command_utime"], logs["round_trip"]),
        "watchdog_hold_fraction": BitFraction(w, STATUS_BITS["STATUS_WATCHDOG_HOLD"]),
        "commanded_from_s": float(commanded[0]) if commanded.size else None,
        "commanded_until_s": float(commanded[-1]) if commanded.size else None,
        "status_bits_seen": StatusBitNames(w),
    }


def RunRobot(*, scenario: Scenario, duration: float | None = None,
             out_dir: str | Path | None = None, lcm=None,
             control: RunControl | None = None) -> dict:
    """Runs the simulated PA10 paced to real time until `duration` [s] (None: until a
    `control` request, e.g. a signal); writes robot_summary.json and robot_log.npz into
    `out_dir` (atomically) if given.

    Raises:
        ConfigError: `out_dir` is not a usable folder (before anything is built).
    """
    folder = ResultsFolder(out_dir) if out_dir is not None else None
    if folder is not None:
        folder.Check()
    lcm = lcm or DrakeLcm(scenario.hardware.lcm_url)
    sim = MakeSimRobot(scenario, lcm)
    simulator = Simulator(sim.diagram)
    ApplySimulatorConfig(_RealTime(scenario), simulator)
    root = simulator.get_mutable_context()
    sim.SetInitialState(root, scenario)
    status, message = "ok", ""
    wall0 = time.perf_counter()
    try:
        simulator.Initialize()
        t = 0.0
        while (duration is None or t < duration - 1e-12) and \
                (control is None or control.status is None):
            t = t + ROBOT_CHUNK if duration is None else min(duration, t + ROBOT_CHUNK)
            simulator.AdvanceTo(t)
    except RuntimeError as e:
        status = "diverged"
        text = str(e).strip().splitlines()
        message = f"{text[0] if text else 'simulation error'} (stopped at t = " \
                  f"{root.get_time():.4f} s)"
    if status == "ok" and control is not None and control.status is not None:
        status, message = control.status, f"{control.reason} at t = {root.get_time():.4f} s"
    wall = time.perf_counter() - wall0
    logs = Logs(sim.loggers, root)
    summary = RobotSummary(logs, status, message, float(root.get_time()), wall,
                           lcm.get_lcm_url())
    if folder is not None:
        folder.WriteNpz("robot_log.npz", logs)
        folder.WriteText("robot_summary.json", DumpJson(summary))
    return summary


ROBOT_CHUNK = 0.05  # [s] the robot looks at its RunControl this often (of its own clock)


class StatusClock:
    """The robot's clock as the controller side hears it: the utime of the newest status.

    A `LatestMessage` on the status channel (a C++ subscriber of its own, no Python handler
    on `lcm`: the diagram's `LcmInterfaceSystem` pumps the same `lcm` inside `AdvanceTo`).
    Between `AdvanceTo` calls `WaitForNewer` pumps `lcm` from Python until a newer status has
    arrived, as Drake's `LcmDrivenLoop` waits on its driving subscriber's message count."""

    def __init__(self, lcm, channel: str):
        self.lcm = lcm
        self.channel = channel
        self._status = LatestMessage(lcm, channel, lcmt_pa10_status)

    @property
    def latest(self) -> lcmt_pa10_status | None:
        """The newest status taken (None: none yet)."""
        return self._status.message

    def Flush(self) -> int:
        """Hands what `lcm` has queued to its subscribers and returns the newest utime taken
        (−1: none). After the caller was busy this is stale: LCM keeps the first message that
        arrived on a channel since the last pump (a queue of one) and drops the later ones."""
        self.lcm.HandleSubscriptions(timeout_millis=0)
        self._status.Take()
        return -1 if self.latest is None else self.latest.utime

    def WaitForNewer(self, utime: int, timeout: float,
                     control: RunControl | None = None) -> int | None:
        """The newest status utime once it is > `utime`, waiting up to `timeout` [s, wall];
        None on timeout or a `control` request."""
        deadline = time.monotonic() + timeout
        self._status.Take()  # what arrived while the diagram advanced
        while self.latest is None or self.latest.utime <= utime:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or (control is not None and control.status is not None):
                return None
            self.lcm.HandleSubscriptions(timeout_millis=max(1, min(50, int(remaining * 1e3))))
            self._status.Take()
        self.lcm.HandleSubscriptions(timeout_millis=0)  # and any that queued behind it
        self._status.Take()
        return self.latest.utime


def WaitForFirstStatus(clock: StatusClock, timeout: float,
                       control: RunControl | None = None) -> lcmt_pa10_status:
    """The first status within `timeout` [s, wall clock]; NoRobotError if none (or if
    `control` asks to stop first)."""
    if clock.WaitForNewer(-1, timeout, control) is None:
        if control is not None and control.status is not None:
            raise NoRobotError(f"{control.reason} while waiting for the robot's first status")
        raise NoRobotError(
            f"no lcmt_pa10_status on {clock.channel} at {clock.lcm.get_lcm_url()} within "
            f"hardware.startup_timeout = {timeout} s: start scripts/run_robot.py with the "
            "same --lcm-url first")
    msg = clock.latest
    if msg.num_joints != N:
        raise NoRobotError(f"{clock.channel}: a status with {msg.num_joints} joints, "
                           f"expected {N}")
    return msg


def DriveByStatus(simulator, clock: StatusClock, *, u0: int, duration: float, offset: float,
                  status_timeout: float, stop, control: RunControl | None = None,
                  progress: bool = False, label: str = ""):
    """Advances the controller diagram on the robot's clock: after each status stamped u, to
    t = (u − u0)·1e-6 + offset, so the controller ticks due at the sample run on it and their
    command leaves at the offset; until `duration`, a safety stop, a fault, or no status for
    `status_timeout` [s, wall], or a `control` request. Returns (status, message, wall [s],
    response times [s])."""
    root = simulator.get_mutable_context()
    status, message = "ok", ""
    wall0 = time.perf_counter()
    u, shown = u0, 0.0
    response = []  # [s, wall] status handled → its AdvanceTo done (command published)
    try:
        simulator.Initialize()
        while stop() is None and root.get_time() < duration - 1e-12:
            newer = clock.WaitForNewer(u, status_timeout, control)
            if control is not None and control.status is not None:
                status = control.status
                message = f"{control.reason} at t = {root.get_time():.4f} s"
                break
            if newer is None:
                status = "robot_lost"
                message = (f"no status for hardware.status_timeout = {status_timeout} s "
                           f"(wall clock) at t = {root.get_time():.4f} s")
                break
            u = newer
            handled = time.perf_counter()
            simulator.AdvanceTo(min(duration, (u - u0) * 1e-6 + offset))
            response.append(time.perf_counter() - handled)
            if progress and root.get_time() >= shown + 0.25:
                shown = root.get_time()
                rate = shown / max(time.perf_counter() - wall0, 1e-9)
                print(f"\r  {label}: t = {shown:5.2f} / {duration:.2f} s (robot clock, "
                      f"{rate:.2f}× wall)", end="", file=sys.stderr, flush=True)
        if progress:
            print(file=sys.stderr)
    except (SensorFault, RuntimeError) as e:
        status, message = SimulatorFailure(e, root.get_time())
    if stop() is not None:
        status, message = stop().status, stop().message
    return status, message, time.perf_counter() - wall0, np.array(response)


def ResponseStats(response: np.ndarray) -> dict:
    """The controller side's response time [ms, wall]: a status handled → the AdvanceTo
    that runs the ticks due at it and publishes their command returned."""
    if response.size == 0:
        return {"samples": 0}
    x = response * 1e3
    return {"samples": int(x.size), "median_ms": float(np.median(x)),
            "p99_ms": float(np.percentile(x, 99)), "max_ms": float(np.max(x))}


def _ControllerSummary(scenario: Scenario, station: ControllerStation, logs: dict, label: str,
                       status: str, message: str, simulated: float, wall: float, lcm_url: str,
                       q0, utime_origin: float) -> dict:
    """summary.json of the controller side; aligns the status logs first (AlignStatusLogs)."""
    AlignStatusLogs(logs, utime_origin)
    summary = SummaryHead(scenario, label, status, message, simulated, wall)
    summary.update({
        "boundary": {
            "lcm_url": lcm_url,
            "status_channel": scenario.hardware.status_channel,
            "command_channel": scenario.hardware.command_channel,
            "initial_q_measured": [float(x) for x in q0],
            "status_bits_seen": StatusBitNames(logs["status_word"]),
            "watchdog_hold_fraction": BitFraction(logs["status_word"],
                                                  STATUS_BITS["STATUS_WATCHDOG_HOLD"]),
            "saturated_fraction": BitFraction(logs["status_word"],
                                              STATUS_BITS["STATUS_TORQUE_SATURATED"]),
        },
        "metrics_source": METRICS_SOURCE,
    })
    try:
        metrics_ = MetricsFromLogs(
            scenario, logs, task_space=station.task_space,
            tip_trajectory=lambda q: ModelTipTrajectory(station.model, q),
            effort_limit=station.model.effort_limit,
            state="measured_state_aligned", contact="measured_wrench_aligned")
        summary.update(metrics_)
        summary["status"], summary["message"] = TaskOutcome(
            scenario, station.task_space, metrics_, status, message)
    except Exception as e:  # metrics of a truncated run must not hide its status
        summary["metrics_error"] = str(e)
    return summary


def ModelTipTrajectory(model, q: np.ndarray):
    """Tool-tip positions (samples × 3) and rotations (samples × 3 × 3) along q through the
    identified model's kinematics."""
    p = np.zeros((len(q), 3))
    R = np.zeros((len(q), 3, 3))
    for k, qk in enumerate(q):
        X = model.ToolTipPose(qk)
        p[k] = X.translation()
        R[k] = X.rotation().matrix()
    return p, R


def _WriteControllerResults(result: Result, folder: ResultsFolder, scenario: Scenario,
                            label: str, station: ControllerStation, logs: dict) -> None:
    _WriteResults(result, folder, None,
                  lambda f: PlotsFromLogs(f, label, logs, task_space=station.task_space,
                                          state="measured_state_aligned", contact=None),
                  scenario, label)


def _InFolder(out_dir, label: str, work):
    """`work(folder)` with `out_dir` checked, locked and cleared first (`ResultsFolder`), as
    `simulation/runner.Run` does; folder None without `out_dir`."""
    folder = ResultsFolder(out_dir) if out_dir is not None else None
    if folder is not None:
        folder.Acquire(label)
    try:
        return work(folder)
    finally:
        if folder is not None:
            folder.Release()


def RunController(*, scenario: Scenario, out_dir: str | Path | None = None,
                  label: str = "scenario", duration: float | None = None, lcm=None,
                  progress: bool = False, control: RunControl | None = None) -> Result:
    """Runs the controller side against a robot on `scenario.hardware.lcm_url` (module
    docstring), on the robot's clock (`DriveByStatus`), until `duration`, a stop, or a
    `control` request.

    Raises:
        NoRobotError: no status within the start-up timeout.
        ConfigError: `out_dir` is not usable or another live run holds it (before any wait).
    """
    if duration is not None and duration != scenario.duration:
        scenario = dataclasses.replace(scenario, duration=duration)
    return _InFolder(out_dir, label, lambda folder: _RunController(
        scenario, folder, label, lcm, progress, control))


def _RunController(scenario, folder, label, lcm, progress, control) -> Result:
    hw = scenario.hardware
    lcm = lcm or DrakeLcm(hw.lcm_url)
    clock = StatusClock(lcm, hw.status_channel)
    first = WaitForFirstStatus(clock, hw.startup_timeout, control)
    q0 = np.array(first.joint_position_measured)
    station = MakeControllerStation(scenario, lcm, q0)
    simulator = Simulator(station.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    simulator.set_target_realtime_rate(0.0)  # the robot's status paces this side
    # The controller's t = 0 is the first status that arrives once it is built (its
    # subscriber has it); the one LCM queued while it was being built is stale (`Flush`).
    u0 = clock.WaitForNewer(clock.Flush(), hw.status_timeout, control)
    if u0 is None:
        raise NoRobotError(f"the robot stopped publishing on {hw.status_channel} while the "
                           "controller was being built")
    root = simulator.get_mutable_context()
    status, message, wall, response = DriveByStatus(
        simulator, clock, u0=u0, duration=scenario.duration, offset=hw.publish_offset,
        status_timeout=hw.status_timeout, stop=lambda: station.safety.stop, control=control,
        progress=progress, label=label)
    logs = Logs(station.loggers, root)
    summary = _ControllerSummary(scenario, station, logs, label, status, message,
                                 float(root.get_time()), wall, lcm.get_lcm_url(), q0, u0)
    summary["boundary"]["response"] = ResponseStats(response)
    result = Result(summary=summary, logs=logs)
    if folder is not None:
        _WriteControllerResults(result, folder, scenario, label, station, logs)
    return result


def RunLoopback(*, scenario: Scenario, out_dir: str | Path | None = None,
                label: str = "scenario", duration: float | None = None,
                control: RunControl | None = None) -> Result:
    """Both sides in one diagram over memq:// (module docstring); the summary holds the
    controller side's metrics (status stream), `truth_metrics` (the robot's true state and
    contact wrench, as `Run` measures them) and the driver's `robot` record."""
    if duration is not None and duration != scenario.duration:
        scenario = dataclasses.replace(scenario, duration=duration)
    return _InFolder(out_dir, label, lambda folder: _RunLoopback(
        scenario, folder, label, control))


def _RunLoopback(scenario, folder, label, control) -> Result:
    lcm = DrakeLcm("memq://")
    sim: SimRobot = MakeSimRobot(scenario, lcm)
    station = MakeControllerStation(scenario, lcm, scenario.robot.initial_q,
                                    wait_for_status=scenario.hardware.startup_timeout)
    # The robot's first status is on the bus before the controller starts (RunController
    # waits for it the same way); the controller's subscriber takes it on initialisation.
    sim.PublishFirstStatus(scenario)
    builder = DiagramBuilder()
    builder.AddNamedSystem("sim_robot", sim.diagram)
    builder.AddNamedSystem("controller_station", station.diagram)
    diagram = builder.Build()
    diagram.set_name("pa10_loopback")
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    root = simulator.get_mutable_context()
    sim.SetInitialState(root, scenario)
    status, message, wall, _ = _Simulate(simulator, diagram, scenario.duration,
                                         lambda: station.safety.stop, control, False, label)
    logs = Logs(station.loggers, root)
    robot_logs = Logs(sim.loggers, root)
    # One clock. A status stamped u = t_k + ε carries the encoder sample of t_k, which is of
    # the plant's state at t_k + h (the plant steps first at each instant; loggers show that
    # state at t_k + h): it stands for u·1e-6 − ε + h.
    h = scenario.robot.plant.time_step
    summary = _ControllerSummary(scenario, station, logs, label, status, message,
                                 float(root.get_time()), wall, "memq://",
                                 scenario.robot.initial_q,
                                 (scenario.hardware.publish_offset - h) * 1e6)
    summary["robot"] = RobotSummary(robot_logs, status, message, float(root.get_time()),
                                    wall, "memq://")
    truth = {k: robot_logs[k] for k in ("t", "true_state", "contact_wrench", "actuation")}
    for name in ("desired_state", "pose_desired", "force_desired", "force_selection",
                 "contact_time"):
        if name in logs:
            truth[name] = logs[name][: len(truth["t"])]
    try:
        summary["truth_metrics"] = MetricsFromLogs(
            scenario, truth, task_space=station.task_space,
            tip_trajectory=lambda q: TipTrajectory(sim.plant, sim.instance, q),
            effort_limit=station.model.effort_limit)
    except Exception as e:
        summary["truth_metrics_error"] = str(e)
    result = Result(summary=summary, logs=logs)
    if folder is not None:
        _WriteControllerResults(result, folder, scenario, label, station, logs)
    return result
