"""Safety monitor: stops a run that has gone wrong, saying what, where and when.

Checked every `check_period` (a periodic publish event returning
`EventStatus.ReachedTermination`, so the simulator stops cleanly and everything logged so
far is kept):

- NaN/Inf in any watched signal → status "nan";
- a joint past its URDF position limit by more than `joint_limit_margin` → "joint_limit";
- joint tracking error ‖q_d − q‖_∞ > `max_joint_error` (joint references) or tool-tip
  position error ‖p_d − p‖ > `max_position_error` (task references) → "tracking_error";
- contact force above `max_contact_force` → "contact_force";
- the approach phase found no contact → "approach_failed";
- a commanded joint torque at its limit (either sign) at every check for longer than
  `max_saturated_time` → "torque_saturated" (a saturated limit cycle: the torque flips
  between its limits and the controller no longer controls).

Before a run, `ReachWarnings` says when a task reference leaves the arm's reach (distance
from the shoulder beyond the summed link lengths); after it, `runner.TaskOutcome` marks a run
whose final error exceeds `max_final_position_error` as "task_not_achieved".

.. pydrake_system::
    name: safety
    input_ports:
    - true_state, measured_state, measured_wrench, actuation, contact_wrench
    - desired_state (joint references) | pose_desired, approach_failed (task references)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

N = 7


@dataclass
class Stop:
    status: str
    message: str
    time: float


class SafetyMonitor(LeafSystem):
    """Watches the run (module docstring); `stop` holds the reason after termination."""

    def __init__(self, config, q_lower, q_upper, *, task_space: bool, tip_position=None,
                 effort_limit=None):
        super().__init__()
        self._cfg = config
        self._tau_max = (np.asarray(effort_limit, float) if effort_limit is not None
                         else np.full(N, np.inf))
        self._saturated_since = np.full(N, np.nan)  # reset at initialization
        self._lo = np.asarray(q_lower) - config.joint_limit_margin
        self._hi = np.asarray(q_upper) + config.joint_limit_margin
        self._task = task_space
        self._tip_position = tip_position  # callable q → p_WE (kinematics only)
        self.stop: Stop | None = None
        self._ports = {}
        for name, size in (("true_state", 2 * N), ("measured_state", 2 * N),
                           ("measured_wrench", 6), ("actuation", N), ("contact_wrench", 6)):
            self._ports[name] = self.DeclareVectorInputPort(name=name, size=size)
        if task_space:
            self._ports["pose_desired"] = self.DeclareVectorInputPort(name="pose_desired", size=7)
            self._ports["approach_failed"] = self.DeclareVectorInputPort(
                name="approach_failed", size=1
            )
        else:
            self._ports["desired_state"] = self.DeclareVectorInputPort(
                name="desired_state", size=2 * N
            )
        self._port_list = list(self._ports.values())
        self._no_flag = np.zeros(1)
        self.DeclarePeriodicPublishEvent(
            period_sec=config.check_period, offset_sec=0.0, publish=self._Check
        )
        self.DeclareInitializationPublishEvent(publish=self._Reset)

    def _Reset(self, context):
        self.stop = None
        self._saturated_since[:] = np.nan

    def _Terminate(self, status: str, message: str, t: float):
        if self.stop is None:  # keep the first reason
            self.stop = Stop(status, f"{message} at t = {t:.4f} s", t)
        return EventStatus.ReachedTermination(self, self.stop.message)

    def _Check(self, context):
        if CompiledChecks is None:
            return self._CheckNumPy(context)
        ports = self._port_list
        values = [port.Eval(context) for port in ports]
        if len(values) == 6:  # joint space: no approach flag
            values.append(self._no_flag)
        t = context.get_time()
        # Every bound but the task-space tracking error, compiled; any crossing is then
        # reported by the NumPy check (its message; the saturation clock is idempotent)
        if CompiledChecks(*values, self._lo, self._hi, self._tau_max, self._saturated_since,
                          t, self._cfg.max_saturated_time, self._cfg.max_contact_force,
                          self._task, self._cfg.max_joint_error):
            return self._CheckNumPy(context)
        if self._task:
            q = values[0][:N]
            err = np.linalg.norm(values[5][:3] - self._tip_position(q))
            if err > self._cfg.max_position_error:
                return self._CheckNumPy(context)
        return EventStatus.Succeeded()

    def _CheckNumPy(self, context):
        t = context.get_time()
        values = {name: port.Eval(context) for name, port in self._ports.items()}
        for name, x in values.items():
            if not np.isfinite(x).all():
                i = int(np.flatnonzero(~np.isfinite(x))[0])
                return self._Terminate("nan", f"non-finite value in '{name}'[{i}]", t)
        q = values["true_state"][:N]
        bad = np.flatnonzero((q < self._lo) | (q > self._hi))
        if bad.size:
            j = int(bad[0])
            return self._Terminate(
                "joint_limit",
                f"joint{j + 1} at {q[j]:.3f} rad is past its limit "
                f"[{self._lo[j] + self._cfg.joint_limit_margin:.3f}, "
                f"{self._hi[j] - self._cfg.joint_limit_margin:.3f}] by more than "
                f"{self._cfg.joint_limit_margin} rad",
                t,
            )
        # Torque held at its limit: time since each joint's saturation began (NaN: not now)
        tau = values["actuation"]
        saturated = np.abs(tau) >= self._tau_max - 1e-9
        self._saturated_since[~saturated] = np.nan
        self._saturated_since[saturated & np.isnan(self._saturated_since)] = t
        held = t - self._saturated_since
        if np.any(held > self._cfg.max_saturated_time):
            j = int(np.nanargmax(held))
            return self._Terminate(
                "torque_saturated",
                f"joint{j + 1} torque held at its limit ±{self._tau_max[j]:g} N·m for "
                f"{held[j]:.3f} s (since t = {self._saturated_since[j]:.4f} s), beyond "
                f"safety.max_saturated_time = {self._cfg.max_saturated_time:g} s", t)
        f = np.linalg.norm(values["contact_wrench"][:3])
        if f > self._cfg.max_contact_force:
            return self._Terminate(
                "contact_force", f"contact force {f:.1f} N exceeds "
                f"safety.max_contact_force = {self._cfg.max_contact_force} N", t
            )
        if self._task:
            if values["approach_failed"][0] > 0.5:
                return self._Terminate(
                    "approach_failed", "the approach found no contact before its timeout", t
                )
            err = np.linalg.norm(values["pose_desired"][:3] - self._tip_position(q))
            if err > self._cfg.max_position_error:
                return self._Terminate(
                    "tracking_error", f"tool-tip position error {err * 1e3:.1f} mm exceeds "
                    f"safety.max_position_error = {self._cfg.max_position_error * 1e3:.0f} mm",
                    t,
                )
        else:
            e = values["desired_state"][:N] - q
            j = int(np.argmax(np.abs(e)))
            if abs(e[j]) > self._cfg.max_joint_error:
                return self._Terminate(
                    "tracking_error", f"joint{j + 1} error {e[j]:.3f} rad exceeds "
                    f"safety.max_joint_error = {self._cfg.max_joint_error} rad", t
                )
        return EventStatus.Succeeded()


def Checks(true_state, measured_state, wrench, actuation, contact_wrench, reference, flag,
           lo, hi, tau_max, saturated_since, t, max_saturated_time, max_contact_force,
           task_space, max_joint_error):
    """The monitor's bounds but the task-space tracking error (`SafetyMonitor._CheckNumPy`,
    in its order); updates the saturation clock `saturated_since` in place. Returns the
    number of the first bound crossed (0: none)."""
    for x in (true_state, measured_state, wrench, actuation, contact_wrench, reference, flag):
        for i in range(x.shape[0]):
            if not np.isfinite(x[i]):
                return 1
    for j in range(N):
        if true_state[j] < lo[j] or true_state[j] > hi[j]:
            return 2
    held = False
    for j in range(N):
        if abs(actuation[j]) >= tau_max[j] - 1e-9:
            if np.isnan(saturated_since[j]):
                saturated_since[j] = t
            held = held or t - saturated_since[j] > max_saturated_time
        else:
            saturated_since[j] = np.nan
    if held:
        return 3
    f = contact_wrench[0] ** 2 + contact_wrench[1] ** 2 + contact_wrench[2] ** 2
    if f > max_contact_force ** 2 * (1.0 - 1e-12):  # (the NumPy check decides at the bound)
        return 4
    if task_space:
        if flag[0] > 0.5:
            return 5
    else:
        for j in range(N):
            if abs(reference[j] - true_state[j]) > max_joint_error:
                return 6
    return 0


try:  # compiled; without numba the monitor runs its NumPy check
    import numba

    CompiledChecks = numba.njit(cache=True)(Checks)
except ImportError:  # pragma: no cover
    CompiledChecks = None


# The PA10's reach from the shoulder (the S1/S2 axes' intersection, 0.317 m above the base
# plate): upper arm 0.45 + forearm 0.48 + wrist to flange 0.07 + sensor and probe 0.14 m
# (models/README.md).
SHOULDER_W = np.array([0.0, 0.0, 0.317])  # [m]
REACH = 0.45 + 0.48 + 0.07 + 0.14  # [m]


def ReachWarnings(scenario, model) -> list[str]:
    """Texts for the task reference's points beyond the arm's reach: the main trajectory's
    extreme points (line end, star points) and, with an approach, where it would be at its
    timeout."""
    from pa10_drake.references.task import MakeMainTrajectory

    cfg = scenario.task_reference
    p0 = model.ToolTipPose(np.asarray(scenario.robot.initial_q)).translation()
    points = {"start pose": p0}
    try:
        main = MakeMainTrajectory(cfg)
    except Exception:  # the reference's own checks report bad shapes
        main = None
    if main is not None and hasattr(main, "waypoints"):
        for i, w in enumerate(main.waypoints):
            points[f"{cfg.kind} point {i}"] = p0 + w
    if cfg.approach_enabled:
        d = np.asarray(cfg.approach_direction, float)
        points["approach at its timeout"] = p0 + d * cfg.approach_speed * cfg.approach_timeout
    out = []
    for name, p in points.items():
        r = float(np.linalg.norm(p - SHOULDER_W))
        if r > REACH:
            out.append(f"task_reference: the {name} ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m is "
                       f"{r:.3f} m from the shoulder, beyond the arm's reach {REACH:.2f} m")
    return out
