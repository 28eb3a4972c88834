"""Runs a scenario and writes its results: `Run(scenario=..., meshcat=None, out_dir=...)`.

One runner for every scenario, the PA10's and the Fig 9 baseline device's: it builds the
diagram (`_BuildPa10` or `_BuildDevice`, each a `_Built`), simulates it in chunks (stopping
when the safety monitor or a sensor fault says so), and returns one `Result`. Every run
writes into `out_dir`: `scenario.yaml` (what ran), `summary.json` (metrics), `log.npz`
(time, q, v, torques, measured and true wrench, references), PNG plots, and `replay.html`
(a self-contained Meshcat recording) when a Meshcat is given. A run that the safety monitor
stops, or whose simulation throws, still writes everything up to that time, with `status`
and `message`.

With a Meshcat the run is also operated from the browser (docs/meshcat.md): the sliders of
`live_controls.LiveControls` are in the diagram, and the Pause and Stop buttons
(`live_controls.RunButtons`) are polled by the simulator monitor with the `RunControl`
requests; Stop ends the run as a signal does, with status "stopped". Pacing to real time is
the scenario's `simulator.target_realtime_rate` (scripts/simulate.py `--realtime`); after a
pause the pacing restarts from the time reached, and the real-time factor leaves the pause
out (`paused_s` in summary.json).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import EventStatus

from pa10_drake.baselines.compliance_device.device_config import ComplianceDevice, InitialGap
from pa10_drake.common import interrupts
from pa10_drake.common.jsonable import DumpJson
from pa10_drake.common.provenance import Versions
from pa10_drake.common.rotations import QuaternionToRotation
from pa10_drake.control.sampled import SensorFault
from pa10_drake.scenario.scenario import DumpScenario, Scenario
from pa10_drake.simulation import metrics, plots
from pa10_drake.simulation.diagram import MakeDiagram, Station
from pa10_drake.simulation.results_folder import ResultsFolder
from pa10_drake.simulation.safety import ReachWarnings
from pa10_drake.truth.robot import SetRobotInitialState
from pa10_drake.viewing.live_controls import PORTS as LIVE_PORTS
from pa10_drake.viewing.live_controls import RunButtons

N = 7


@dataclass
class Result:
    summary: dict
    logs: dict = field(default_factory=dict)
    out_dir: Path | None = None


def _Logs(station: Station, context) -> dict:
    return Logs(station.loggers, context)


def Logs(loggers: dict, context) -> dict:
    """{name: samples × size} of each `VectorLogSink` in `loggers`, cut to a common length,
    and "t"."""
    logs = {}
    t = None
    for name, logger in loggers.items():
        log = logger.FindLog(context)
        if t is None:
            t = log.sample_times().copy()
        data = log.data().T.copy()
        logs[name] = data[: len(t)]
    n = min(len(v) for v in logs.values()) if logs else 0
    logs = {k: v[:n] for k, v in logs.items()}
    logs["t"] = t[:n] if t is not None else np.zeros(0)
    return logs


def _TipTrajectory(station: Station, q: np.ndarray):
    return TipTrajectory(station.plant, station.instance, q)


def TipTrajectory(plant, instance, q: np.ndarray):
    """Tool-tip position and rotation of `plant`'s kinematics along the logged q."""
    ctx = plant.CreateDefaultContext()
    tip = plant.GetFrameByName("tool_tip")
    p = np.zeros((len(q), 3))
    R = np.zeros((len(q), 3, 3))
    for k, qk in enumerate(q):
        plant.SetPositions(ctx, instance, qk)
        X = tip.CalcPoseInWorld(ctx)
        p[k] = X.translation()
        R[k] = X.rotation().matrix()
    return p, R


def ComputeMetrics(scenario: Scenario, station: Station, logs: dict) -> dict:
    return MetricsFromLogs(scenario, logs, task_space=station.task_space,
                           tip_trajectory=lambda q: _TipTrajectory(station, q),
                           effort_limit=station.model.effort_limit)


def MetricsFromLogs(scenario: Scenario, logs: dict, *, task_space: bool,
                    tip_trajectory: Callable, effort_limit: np.ndarray,
                    state: str = "true_state", contact: str = "contact_wrench") -> dict:
    """The summary's metric blocks from a run's logs; sets logs["tip_position"].

    Args:
        task_space: the controller follows task references (else joint references).
        tip_trajectory: q (samples × 7) → (p (samples × 3), R (samples × 3 × 3)).
        effort_limit: τ_max per joint [N·m] (the torque block beside the errors).
        state: the log of [q; v] the errors are measured on.
        contact: the log of the wrench the force error is measured on.
    """
    t = logs["t"]
    q = logs[state][:, :N]
    out = {"torque": metrics.TorqueMetrics(t, logs["actuation"], effort_limit)}
    if not task_space:
        out["joint_error_mrad"] = metrics.JointErrorMetrics(t, logs["desired_state"][:, :N], q)
        # The error as the paper could measure it: the (motor) encoder readings, blind to the
        # drives' deflection
        if "measured_state" in logs:
            out["joint_error_encoder_mrad"] = metrics.JointErrorMetrics(
                t, logs["desired_state"][:, :N], logs["measured_state"][:, :N])
        return out
    p, R = tip_trajectory(q)
    logs["tip_position"] = p
    pose_d = logs["pose_desired"]
    R_d = (np.array([QuaternionToRotation(x) for x in pose_d[:, 3:7]]) if len(t)
           else np.zeros((0, 3, 3)))
    fsel = logs["force_selection"][:, :3] > 0.5
    motion_mask = np.where(fsel, 0.0, 1.0)
    t_end = float(t[-1]) if len(t) else 0.0
    window = (scenario.metrics.motion_start, t_end)
    out.update(metrics.TaskErrorMetrics(t, pose_d[:, :3], p, R_d, R, motion_mask, window))
    # The error as the paper could measure it: forward kinematics of the encoder readings
    # (on the motors with flexible drives, so the drives' deflection is invisible to it)
    if "measured_state" in logs:
        p_enc, R_enc = tip_trajectory(logs["measured_state"][:, :N])
        logs["tip_position_encoder"] = p_enc
        out["position_error_encoder_mm"] = metrics.TaskErrorMetrics(
            t, pose_d[:, :3], p_enc, R_d, R_enc, motion_mask, window)["position_error_mm"]
    cfg = scenario.task_reference
    if cfg.force_enabled:
        t_c = float(logs["contact_time"][-1, 0]) if len(t) else -1.0
        start = (max(t_c, 0.0) if cfg.approach_enabled else cfg.start_delay) \
            + cfg.force_ramp_time + scenario.metrics.force_settle_time
        if cfg.approach_enabled and t_c < 0:
            start = float("inf")
        out["force_error_N"] = metrics.ForceErrorMetrics(
            t, logs["force_desired"], logs[contact], (start, t_end), contact_time=t_c)
        out["contact_time_s"] = t_c
    return out


def WritePlots(folder, scenario_label: str, station: Station, logs: dict) -> list[str]:
    """The run's PNG plots, each written atomically into `folder` (a ResultsFolder)."""
    return PlotsFromLogs(folder, scenario_label, logs, task_space=station.task_space)


def PlotsFromLogs(folder, scenario_label: str, logs: dict, *, task_space: bool,
                  state: str = "true_state", contact: str | None = "contact_wrench"
                  ) -> list[str]:
    """The run's PNG plots (file names), each written atomically into `folder` (a
    ResultsFolder); `state`, `contact` as in `MetricsFromLogs` (contact None: only the wrist
    sensor's force is drawn)."""
    t = logs["t"]
    written = []
    if len(t) < 2:
        return written
    if not task_space:
        with folder.Atomic("joint_errors.png") as path:
            plots.PlotJointErrors(path, t, logs["desired_state"][:, :N],
                                  logs[state][:, :N], f"{scenario_label}: joint errors")
        return ["joint_errors.png"]
    with folder.Atomic("task_errors.png") as path:
        plots.PlotTaskErrors(path, t, logs["pose_desired"][:, :3], logs["tip_position"],
                             f"{scenario_label}: tool-tip position errors",
                             p_encoder=logs.get("tip_position_encoder"))
    written.append("task_errors.png")
    f_contact = logs[contact] if contact is not None else None
    if np.any(logs["force_desired"][:, :3] != 0) or (
            f_contact is not None and np.any(f_contact[:, :3] != 0)):
        with folder.Atomic("force.png") as path:
            plots.PlotForce(path, t, logs["force_desired"], f_contact,
                            logs["measured_wrench"], f"{scenario_label}: contact force")
        written.append("force.png")
    return written


class ScenarioWarning(UserWarning):
    """Something in a scenario that runs but looks wrong (e.g. a target out of reach)."""


class _Built(NamedTuple):
    """What `Run` needs of a built scenario."""

    diagram: object
    set_initial_state: Callable  # (root context) → None
    stop: Callable  # () → safety.Stop | None
    logs: Callable  # (root context) → dict of arrays
    outcome: Callable  # (logs, root, status, message) → (metrics, status, message)
    write_plots: Callable  # (results folder, logs) → [file names]
    warnings: tuple = ()  # texts to warn about before simulating


def _BuildPa10(scenario: Scenario, meshcat, label: str) -> _Built:
    station = MakeDiagram(scenario, meshcat=meshcat)
    warns = tuple(ReachWarnings(scenario, station.model)) if station.task_space else ()

    def SetInitialState(root):
        SetRobotInitialState(station.plant, station.instance, root, scenario.robot)

    def Outcome(logs, root, status, message):
        out = ComputeMetrics(scenario, station, logs)
        return (out,) + TaskOutcome(scenario, station.task_space, out, status, message)

    return _Built(station.diagram, SetInitialState,
                  lambda: station.safety.stop, lambda root: _Logs(station, root), Outcome,
                  lambda out, logs: WritePlots(out, label, station, logs), warns)


def TaskOutcome(scenario: Scenario, task_space: bool, out: dict, status: str,
                message: str) -> tuple[str, str]:
    """A run that ended `ok` but whose tool tip is still far from its reference at the end is
    not ok: `task_not_achieved` beyond `safety.max_final_position_error`."""
    bound = scenario.safety.max_final_position_error
    final = (out.get("position_error_mm") or {}).get("final")
    if status == "ok" and task_space and final is not None and np.isfinite(final) and \
            final > bound * 1e3:
        return "task_not_achieved", (
            f"final tool-tip position error {final:.1f} mm exceeds "
            f"safety.max_final_position_error = {bound * 1e3:g} mm (the reference is out of "
            f"reach or the controller did not get there)")
    return status, message


def DeviceOutcome(config: ComplianceDevice, handles, logs: dict, root, status: str,
                  message: str) -> tuple[dict, str, str]:
    """The device run's metrics and status (`handles`: its `ComplianceDeviceHandles`):
    `force_error_N` (`ForceErrorMetrics` from contact + ramp + settle to the end),
    `carrier_error_mm` (servo tracking, max |x_d − x|), `contact_time_s`; status `no_contact`
    (ok if the run ended during the approach), `contact_lost` or `stroke_limit` when the run
    itself was ok."""
    simulated = float(root.get_time())
    t_c = float(handles.controller.GetOutputPort("contact_time").Eval(
        handles.controller.GetMyContextFromRoot(root))[0])
    window = [t_c + config.force_ramp_time + config.regulation_settle_time, simulated]
    if t_c < 0.0:
        force = metrics.ForceErrorMetrics(logs["t"], logs["force_desired"], logs["contact_force"],
                                          [math.inf, math.inf], contact_time=t_c)
        if status == "ok":
            if simulated < 2.0 * InitialGap(config) / config.approach_speed:
                # A run shorter than the approach has simply not reached the wall yet.
                message = "run ended during the approach (no contact yet)"
            else:
                status, message = "no_contact", "the probe never touched the wall"
    else:
        force = metrics.ForceErrorMetrics(logs["t"], logs["force_desired"], logs["contact_force"],
                                          window, contact_time=t_c)
        if status == "ok" and force["contact_loss_fraction"] > 0.0:
            status = "contact_lost"
            message = (f"contact lost for {force['contact_loss_fraction'] * 100:.1f} % of "
                       "the regulation window")
        sel = logs["t"] >= t_c
        if status == "ok" and np.any(logs["stage_y"][sel] >= config.stroke - 1e-4):
            status, message = "stroke_limit", "the stage reached the end of its stroke"
    e_x = logs["carrier_x_desired"] - logs["carrier_x"]
    out = {
        "force_error_N": force,
        "carrier_error_mm": {"max": float(np.max(np.abs(e_x)) * 1e3) if e_x.size else math.nan},
        "contact_time_s": t_c,
    }
    return out, status, message


def ComplianceDeviceFor(scenario: Scenario):
    """The Fig 9 baseline's config with the scenario's wall compliance and force-sensor model
    (the same as the PA10's)."""
    from dataclasses import replace

    cfg = scenario.controller
    w = scenario.robot.wall
    return replace(cfg, wall=replace(cfg.wall, stiffness=w.stiffness, dissipation=w.dissipation,
                                     friction=w.friction),
                   load_cell=scenario.robot.ft_sensor)


def _BuildDevice(scenario: Scenario, meshcat, label: str) -> _Built:
    """The Fig 9 baseline: same wall compliance and the same force-sensor model as the PA10."""
    from pa10_drake.baselines.compliance_device.device_diagram import (
        DeviceLogs,
        MakeComplianceDeviceDiagram,
    )

    cfg = ComplianceDeviceFor(scenario)
    diagram, handles = MakeComplianceDeviceDiagram(cfg, meshcat=meshcat)

    def Outcome(logs, root, status, message):
        return DeviceOutcome(cfg, handles, logs, root, status, message)

    def WriteForcePlot(folder, logs) -> list[str]:
        if len(logs["t"]) < 2:
            return []
        pad = np.zeros((len(logs["t"]), 3))  # the device logs forces only: [f; 0]
        with folder.Atomic("force.png") as path:
            plots.PlotForce(path, logs["t"], np.hstack([logs["force_desired"], pad]),
                            np.hstack([logs["contact_force"], pad]),
                            np.hstack([logs["measured_force"], pad]), f"{label}: contact force")
        return ["force.png"]

    return _Built(diagram, lambda root: None, lambda: None,
                  lambda root: DeviceLogs(handles, root), Outcome, WriteForcePlot)


class RunControl:
    """Requests to end a run early, polled at every plant step (a simulator monitor): a signal
    handler or a button calls `Request("interrupted", "SIGINT")`; the run then stops cleanly
    with that status and writes its results up to that time. The first request wins."""

    def __init__(self):
        self.status: str | None = None
        self.reason = ""

    def Request(self, status: str, reason: str) -> None:
        if self.status is None:
            self.status, self.reason = status, reason


def LiveControlChanges(logs: dict) -> list[dict]:
    """The operator's inputs as the controller saw them: the first sample and every sample
    where one changed, {"t": …, "force_target": …, "motion_stiffness_scale": …,
    "null_amplitude": …} (from the logs, as in log.npz)."""
    names = [n for n in LIVE_PORTS if n in logs]
    t = logs["t"]
    if not names or not len(t):
        return []
    values = np.hstack([logs[n][:, :1] for n in names])
    changed = np.flatnonzero(np.any(values[1:] != values[:-1], axis=1)) + 1
    return [{"t": float(t[k]), **{n: float(values[k, i]) for i, n in enumerate(names)}}
            for k in np.concatenate([[0], changed])]


def _ProgressLine(label: str, t: float, duration: float, elapsed: float) -> str:
    rtf = t / max(elapsed, 1e-9)
    left = (duration - t) / rtf if rtf > 0 else float("inf")
    return (f"  {label}: t = {t:.2f} / {duration:.2f} s (real-time factor {rtf:.2f}, "
            f"{left:.1f} s left)")


def SimulatorFailure(error: SensorFault | RuntimeError, t: float) -> tuple[str, str]:
    """The status and message of a run its simulator ended by raising at time `t` [s]:
    `sensor_fault` for a controller's `SensorFault` or Drake's non-finite-value check, else
    `diverged`; the message is the error's first line and when."""
    if isinstance(error, SensorFault):
        return "sensor_fault", str(error)
    text = str(error).strip().splitlines()
    first = text[0] if text else "simulation error"
    status = "sensor_fault" if "non-finite value" in first else "diverged"
    return status, f"{first} (simulation stopped at t = {t:.4f} s)"


def _Simulate(simulator, diagram, duration: float, stop: Callable, control: RunControl | None,
              progress: bool, label: str, buttons: RunButtons | None = None):
    """Advances to `duration` unless stopped (safety monitor, sensor fault, a `RunControl`
    request, Meshcat's Stop); holds while Meshcat's Pause is on; prints progress every
    `PROGRESS_PERIOD` s of wall clock. Returns (status, message, wall [s], paused [s])."""
    root = simulator.get_mutable_context()
    status, message = "ok", ""
    wall0 = time.perf_counter()
    next_print = [wall0 + PROGRESS_PERIOD]
    next_poll = [wall0]
    paused = [0.0]
    tty = sys.stderr.isatty()

    def Hold():
        """Waits while paused (the browser stays live: Meshcat serves from its own thread);
        then restarts the real-time pacing from here."""
        start = time.perf_counter()
        while buttons.paused and control.status is None:
            time.sleep(BUTTON_POLL_PERIOD)
            buttons.Poll()
        paused[0] += time.perf_counter() - start
        simulator.ResetStatistics()

    def Monitor(context):
        if buttons is not None:
            now = time.perf_counter()
            if now >= next_poll[0]:
                next_poll[0] = now + BUTTON_POLL_PERIOD
                buttons.Poll()
                if buttons.paused:
                    Hold()
        if control is not None and control.status is not None:
            return EventStatus.ReachedTermination(diagram, control.reason)
        if progress:
            now = time.perf_counter()
            if now >= next_print[0]:
                next_print[0] = now + PROGRESS_PERIOD
                line = _ProgressLine(label, context.get_time(), duration,
                                     now - wall0 - paused[0])
                print(("\r" + line) if tty else line, end="" if tty else "\n",
                      file=sys.stderr, flush=True)
        return EventStatus.DidNothing()

    simulator.set_monitor(Monitor)
    try:
        simulator.Initialize()
        simulator.AdvanceTo(duration)
    except (SensorFault, RuntimeError) as e:
        status, message = SimulatorFailure(e, root.get_time())
    finally:
        simulator.clear_monitor()
        if progress and tty:
            print(file=sys.stderr)
    wall = time.perf_counter() - wall0
    if stop() is not None:
        status, message = stop().status, stop().message
    elif control is not None and control.status is not None and status == "ok":
        status = control.status
        message = f"{control.reason} at t = {root.get_time():.4f} s"
    return status, message, wall, paused[0]


PROGRESS_PERIOD = 2.0  # [s] of wall clock between progress lines
BUTTON_POLL_PERIOD = 0.05  # [s] of wall clock between reads of Meshcat's buttons


def Run(
    *,
    scenario: Scenario,
    meshcat=None,
    out_dir: str | Path | None = None,
    label: str = "scenario",
    duration: float | None = None,
    progress: bool = False,
    control: RunControl | None = None,
) -> Result:
    """Builds, simulates and (if out_dir) writes a scenario's results (module docstring).

    Raises:
        ConfigError: `out_dir` is a file, cannot be created, is not writable, or another live
            run holds it — before anything is built or simulated.
    """
    if duration is not None and duration != scenario.duration:
        scenario = dataclasses.replace(scenario, duration=duration)  # recorded as run
    duration = scenario.duration
    folder = ResultsFolder(out_dir) if out_dir is not None else None
    try:
        if folder is not None:
            folder.Acquire(label)
        return _Run(scenario, meshcat, folder, label, duration, progress, control)
    finally:
        if folder is not None:
            folder.Release()



def SummaryHead(scenario, label: str, status: str, message: str, simulated: float,
                wall: float, paused: float = 0.0) -> dict:
    """The first keys of every summary.json (in-diagram and controller-side runs): what ran,
    with which versions, how it ended, and its real-time factor over the unpaused wall time."""
    return {
        "scenario": label,
        "controller": scenario.controller.kind,
        "versions": Versions(),
        "status": status,
        "message": message,
        "simulated_s": simulated,
        "wall_s": wall,
        "real_time_factor": simulated / (wall - paused) if wall > paused else float("nan"),
    }


def _Phase(progress: bool, label: str, text: str) -> None:
    """One line on stderr when a run moves on (the script's progress; tests wait for it)."""
    if progress:
        print(f"  {label}: {text}", file=sys.stderr, flush=True)


def _Run(scenario, meshcat, folder, label, duration, progress, control) -> Result:
    """Builds, simulates and writes one run. A signal (`common/interrupts.py`) while building
    ends the run with nothing written (`Interrupted` propagates); while simulating it stops
    the run at its next plant step (a `RunControl` request); after that it skips what is
    left to compute or draw: summary.json says so, scenario.yaml and log.npz are kept."""
    device = isinstance(scenario.controller, ComplianceDevice)
    _Phase(progress, label, "building the diagram")
    if meshcat is not None:
        meshcat.Delete()
        meshcat.DeleteRecording()
        meshcat.DeleteAddedControls()
    built = (_BuildDevice if device else _BuildPa10)(scenario, meshcat, label)
    for text in built.warnings:
        warnings.warn(ScenarioWarning(text), stacklevel=3)
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    root = simulator.get_mutable_context()
    built.set_initial_state(root)
    control = control if control is not None else RunControl()
    buttons = None
    if meshcat is not None:
        buttons = RunButtons(meshcat, control)
        meshcat.StartRecording(frames_per_second=scenario.logging.meshcat_fps)

    def OnSignal(name: str) -> None:
        control.Request("interrupted", f"interrupted by {name}")

    status, message, wall, paused = "interrupted", "interrupted before the first step", 0.0, 0.0
    logs, summary, interrupted = {}, None, None
    try:
        with interrupts.Deferred(OnSignal):
            _Phase(progress, label, f"simulating {duration:g} s")
            status, message, wall, paused = _Simulate(simulator, built.diagram, duration,
                                                      built.stop, control, progress, label,
                                                      buttons)
        _Phase(progress, label, "writing the results" if folder is not None else "done")
        if meshcat is not None:
            meshcat.DeleteAddedControls()  # the run is over: sliders and buttons would do nothing
            meshcat.StopRecording()
            meshcat.PublishRecording()
        logs = built.logs(root)
        summary = _Summary(scenario, label, status, message, root, wall, paused, logs, built)
    except interrupts.Interrupted as e:  # after the simulation: keep what there is
        interrupted = e
        if summary is None:
            summary = SummaryHead(scenario, label, status, message, float(root.get_time()),
                                  wall, paused)
            summary["metrics_error"] = f"not computed: interrupted by {e.name}"
    result = Result(summary=summary, logs=logs)
    if folder is not None:
        _WriteResults(result, folder, meshcat, lambda out: built.write_plots(out, logs),
                      scenario, label, interrupted)
    return result


def _Summary(scenario, label, status, message, root, wall, paused, logs, built) -> dict:
    """summary.json of a run that has ended: its head, the live controls, the warnings and
    the metrics (which may change the status: `_Built.outcome`)."""
    summary = SummaryHead(scenario, label, status, message, float(root.get_time()), wall, paused)
    if paused > 0:
        summary["paused_s"] = paused
    if any(name in logs for name in LIVE_PORTS):
        summary["live_controls"] = LiveControlChanges(logs)
    if built.warnings:
        summary["warnings"] = list(built.warnings)
    try:
        metrics_, summary["status"], summary["message"] = built.outcome(
            logs, root, summary["status"], summary["message"])
        summary.update(metrics_)
    except Exception as e:  # metrics of a truncated run must not hide its status
        summary["metrics_error"] = str(e)
    return summary


def _WriteResults(result: Result, folder, meshcat, write_plots, scenario: Scenario,
                  label: str, interrupted: interrupts.Interrupted | None = None) -> None:
    """scenario.yaml, log.npz, the plots (`write_plots(folder)` → file names), replay.html
    and, last, summary.json — each written atomically (`results_folder.ResultsFolder`).
    After a signal (`interrupted`, or one that comes while writing) the plots and the replay
    are skipped, and summary.json says so and lists what was written."""
    s = result.summary
    try:
        # What ran, fully resolved: `simulate.py out/scenario.yaml` runs it again.
        folder.WriteText("scenario.yaml", DumpScenario(scenario, label.split("/")[-1]))
        s["scenario_file"] = "scenario.yaml"
        if result.logs:
            folder.WriteNpz("log.npz", result.logs)
        if interrupted is None:
            s["plots"] = write_plots(folder)
            if meshcat is not None:
                folder.WriteText("replay.html", meshcat.StaticHtml())
                s["replay"] = "replay.html"
    except interrupts.Interrupted as e:
        interrupted = interrupted or e
    if interrupted is not None:
        s["plots"] = sorted(p.name for p in folder.path.glob("*.png"))
        s["interrupted"] = (f"by {interrupted.name} after the simulation: the files not "
                            f"written yet were skipped (written: " + ", ".join(
                                name for name in ("scenario.yaml", "log.npz", *s["plots"])
                                if (folder.path / name).exists()) + ", summary.json)")
    folder.WriteText("summary.json", DumpJson(s))
    result.out_dir = folder.path
