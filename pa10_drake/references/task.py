"""Task-space references for the experiments of Vuong & Ang, Section III.

The single source of every task-space reference of a run: end-effector pose, twist and
acceleration, force set-point with its selection, task frame, null-space rest posture, and
the approach-to-contact latch. The time laws are `time_laws.py`, the trajectories
`task_trajectories.py`.

Conventions: task 6-vectors are [linear; angular]; poses as 7-vectors are [p; w x y z];
wrenches are [f; m] in the world frame and are the wrench the tool exerts on the
environment (the same sense as the wrist sensor's `measured_wrench`).
"""

# No `from __future__ import annotations` here: `yaml_load_typed` reads the dataclass field
# types as given, and string annotations make it fail (AssertionError on nested data).
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import (
    Context,
    Diagram,
    DiagramBuilder,
    DiscreteValues,
    EventStatus,
    LeafSystem,
)
from pydrake.systems.primitives import Demultiplexer

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.records import Size
from pa10_drake.common.task_reference import TASK_REFERENCE, TASK_REFERENCE_FIELDS
from pa10_drake.references.task_trajectories import (
    HoldTrajectory,
    LineTrajectory,
    OrientationHold,
    PlaneBasis,
    StarTrajectory,
)
from pa10_drake.references.time_laws import (
    ApproachDistance,
    ForceRamp,
    SinusoidalRestPosture,
)

_KINDS = ("line", "star", "hold")


def TaskFrameWrench(magnitude: float, axis: int, R_WT: np.ndarray) -> np.ndarray:
    """World-frame wrench [f; m] of `magnitude` along task-frame axis `axis` (0..5).

    F_W = diag(R_WT, R_WT) (magnitude eₐ)
    """
    F_T = np.zeros(6)
    F_T[axis] = magnitude
    return np.concatenate((R_WT @ F_T[:3], R_WT @ F_T[3:]))


# ----------------------------------------------------------------------------------------
# Configuration
# ----------------------------------------------------------------------------------------


@dataclass
class TaskReferenceConfig:
    """What the task reference of a run does (loadable with `yaml_load_typed`).

    Timeline: the start pose is held for `start_delay`; then either the main phase begins
    (no approach) or the approach runs until contact at t_c, and the main phase begins at
    t_c. In the main phase the force set-point (if enabled) ramps from the main-phase start,
    and the main trajectory (relative to the pose at the main-phase start) starts moving
    `trajectory_delay` later.

    Note: `yaml_load_typed` assigns the loaded fields after construction, so
    `__post_init__` only saw the defaults; `TaskReferenceSource` re-validates its config
    (`dataclasses.replace(config)`), and so should any loader.
    """

    kind: str = "hold"  # [-] main trajectory: "line" | "star" | "hold"
    start_delay: float = 0.0  # [s] hold the start pose before the approach / main phase
    trajectory_delay: float = 0.0  # [s] main-phase start → main-trajectory motion start

    # Line (Fig 4: 0.2 m in +y in 2 s), relative to the main-phase start position.
    line_displacement: list[float] = field(default_factory=lambda: [0.0, 0.2, 0.0])  # [m] world
    line_duration: float = 2.0  # [s]

    # Star (Fig 5: 1 s or 2 s per segment).
    star_radius: float = 0.05  # [m]
    star_points: int = 5  # [-] N points on the circle
    star_step: int = 2  # [-] visit every k-th point; gcd(N, k) = 1
    star_segment_time: float = 1.0  # [s] per segment (lead-in/out included)
    star_plane: list[int] = field(default_factory=lambda: [0, 1])  # [-] world axes e₁, e₂
    star_start_angle: float = math.pi / 2  # [rad] angle of P₀ from e₁ toward e₂
    star_start_at_center: bool = True  # [-] True: centre at start, lead-in/out; False: P₀ at start

    # Null-space rest posture (Fig 6): q_rest(t) = q_rest₀ + a sin(2πft + φ) on one joint.
    null_joint: int = 0  # [-] joint index 0..6 (0 = joint1)
    null_amplitude: float = 0.0  # [rad] a; 0 = constant posture
    null_frequency: float = 0.0  # [Hz] f
    null_phase: float = 0.0  # [rad] φ

    # Force set-point (Fig 7, Fig 9).
    force_enabled: bool = False  # [-]
    force_axis: int = 0  # [-] task-frame axis 0..5 of [f; m]
    force_target: float = 10.0  # [N] (N·m for axes 3..5) exerted by the tool on the environment
    force_ramp_time: float = 1.0  # [s] minimum-jerk ramp; 0 = step
    force_ramp_from_contact: bool = True  # [-] ramp starts at the force measured at contact
    task_frame_rpy: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # [rad] R_WT

    # Approach until contact.
    approach_enabled: bool = False  # [-]
    approach_direction: list[float] = field(default_factory=lambda: [1.0, 0.0, 0.0])  # unit, W
    approach_speed: float = 0.01  # [m/s]
    approach_ramp_time: float = 0.5  # [s] minimum-jerk speed ramp at the approach start
    contact_threshold: float = 0.5  # [N] along approach_direction
    # Consecutive samples above the threshold before contact latches (rejects a sensor
    # spike or the tool's inertial force from latching a false contact) [-].
    contact_debounce: int = 3
    approach_timeout: float = 10.0  # [s] from the approach start

    def __post_init__(self):
        def fail(name: str, what: str, valid: str):
            raise ConfigError(f"{name}: {what}; {valid}")

        def finite(name: str, low: float | None = None, strict: bool = False):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                fail(name, f"{value!r} is not a finite number", "give a finite float")
            if low is not None and (value <= low if strict else value < low):
                fail(name, f"{value} is out of range", f"must be {'>' if strict else '≥'} {low}")

        def vector(name: str, size: int):
            value = getattr(self, name)
            if len(value) != size:
                fail(name, f"{value!r} is not {size} finite numbers", f"give {size} floats")
            for i, x in enumerate(value):
                if not math.isfinite(float(x)):
                    fail(f"{name}[{i}]", f"{x} is not finite", "give a finite number")

        def index(name: str, high: int):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= high:
                fail(name, f"{value!r} is not an index", f"an integer in 0..{high}")

        if self.kind not in _KINDS:
            fail("kind", f"{self.kind!r} is unknown", f"one of {', '.join(_KINDS)}")
        finite("start_delay", 0.0)
        finite("trajectory_delay", 0.0)
        vector("line_displacement", 3)
        finite("line_duration", 0.0, strict=True)
        finite("star_radius", 0.0, strict=True)
        if isinstance(self.star_points, bool) or not isinstance(self.star_points, int):
            fail("star_points", f"{self.star_points!r} is not an integer", "an integer ≥ 3")
        if self.star_points < 3:
            fail("star_points", f"{self.star_points} is too few", "an integer ≥ 3")
        if (
            isinstance(self.star_step, bool)
            or not isinstance(self.star_step, int)
            or not 1 <= self.star_step < self.star_points
            or math.gcd(self.star_points, self.star_step) != 1
        ):
            fail(
                "star_step",
                f"{self.star_step!r} does not visit all {self.star_points} points",
                "an integer 1 ≤ k < star_points with gcd(star_points, k) = 1",
            )
        finite("star_segment_time", 0.0, strict=True)
        plane = list(self.star_plane)
        if len(plane) != 2 or len(set(plane)) != 2 or not all(p in (0, 1, 2) for p in plane):
            fail("star_plane", f"{self.star_plane!r} is not two world axes", "two of 0, 1, 2")
        finite("star_start_angle")
        index("null_joint", 6)
        finite("null_amplitude")
        finite("null_frequency", 0.0)
        finite("null_phase")
        index("force_axis", 5)
        finite("force_target")
        finite("force_ramp_time", 0.0)
        vector("task_frame_rpy", 3)
        vector("approach_direction", 3)
        norm = float(np.linalg.norm(self.approach_direction))
        if abs(norm - 1.0) > 1e-3:
            fail("approach_direction", f"norm {norm:.6g} is not 1", "a unit 3-vector (world)")
        finite("approach_speed", 0.0, strict=True)
        finite("approach_ramp_time", 0.0)
        finite("contact_threshold", 0.0, strict=True)
        if isinstance(self.contact_debounce, bool) or not isinstance(self.contact_debounce, int) \
                or self.contact_debounce < 1:
            fail("contact_debounce", f"{self.contact_debounce!r}", "an integer >= 1")
        finite("approach_timeout", 0.0, strict=True)


def MakeMainTrajectory(config: TaskReferenceConfig):
    """The main trajectory as an offset from the main-phase start position, from t = 0.

    Returns a `LineTrajectory`, `StarTrajectory` (its start/end point is the origin: the
    centre when `star_start_at_center`, else P₀) or `HoldTrajectory`; all start at 0.
    """
    zero = np.zeros(3)
    if config.kind == "line":
        return LineTrajectory(zero, config.line_displacement, config.line_duration)
    if config.kind == "star":
        basis = PlaneBasis(config.star_plane)
        theta0 = config.star_start_angle
        P0_from_center = config.star_radius * (
            math.cos(theta0) * basis[:, 0] + math.sin(theta0) * basis[:, 1]
        )
        center = zero if config.star_start_at_center else -P0_from_center
        return StarTrajectory(
            center,
            config.star_radius,
            config.star_points,
            config.star_segment_time,
            plane_axes=basis,
            step=config.star_step,
            start_angle=theta0,
            p_start=zero,
        )
    return HoldTrajectory(zero)


# ----------------------------------------------------------------------------------------
# The system
# ----------------------------------------------------------------------------------------

# Discrete-state layout: [t_c, t_fail, f_engage].
_T_CONTACT = 0  # [s] time the contact latched, −1 before
_T_FAIL = 1  # [s] time the approach timed out, −1 before
_F_ENGAGE = 2  # [N] measured force along the task force axis at the latch
_N_ABOVE = 3  # [-] consecutive samples above the contact threshold so far
_SAMPLE_SLOP = 1e-9  # [s] tolerance when comparing sample times with configured times


def _LatchState(context: Context) -> np.ndarray:
    """Read-only view of [t_c, t_fail, f_engage, n_above]."""
    return context.get_discrete_state_vector().get_value()


# The outputs, in the order of the law's one vector (name, size): the task reference vector
# an OSC reads (`common/task_reference.py`)
OUTPUTS = TASK_REFERENCE_FIELDS


class TaskReferenceLaw(LeafSystem):
    """The law of `TaskReferenceSource` (its docstring): every output in one vector
    `task_reference` (`OUTPUTS` order), computed once per time, latch state and operator
    inputs (`force_target`, `null_amplitude`, optional); the source splits it into the
    named ports."""

    def __init__(
        self,
        config: TaskReferenceConfig,
        p_WE_start: Sequence[float],
        quat_WE_start: Sequence[float],
        q_rest: Sequence[float],
        period: float,
    ):
        """
        Args:
            config: the task reference; re-validated here.
            p_WE_start: end-effector (tool tip) position at t = 0 [m], 3, world.
            quat_WE_start: its orientation at t = 0, quaternion [w, x, y, z] (normalised here).
            q_rest: q_rest₀ [rad], 7.
            period: latch update period [s] (the controller's period), > 0.
        """
        super().__init__()
        config = dataclasses.replace(config)  # runs __post_init__ on the actual values
        self._config = config
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"TaskReferenceSource.period: {period!r}; must be a finite float > 0")
        p0 = np.asarray(p_WE_start, dtype=float).reshape(-1)
        if p0.shape != (3,) or not np.all(np.isfinite(p0)):
            raise ValueError("TaskReferenceSource.p_WE_start: 3 finite values [m] expected")
        quat0 = np.asarray(quat_WE_start, dtype=float).reshape(-1)
        if quat0.shape != (4,) or not np.linalg.norm(quat0) > 0.0:
            raise ValueError("TaskReferenceSource.quat_WE_start: nonzero [w, x, y, z] expected")
        q_rest = np.asarray(q_rest, dtype=float).reshape(-1)
        if q_rest.shape != (7,):
            raise ValueError("TaskReferenceSource.q_rest: 7 joint angles [rad] expected")

        # Precomputed data.
        self._p0 = np.array(p0, dtype=float)
        self._orientation = OrientationHold(quat0)
        self._main = MakeMainTrajectory(config)
        self._u = np.asarray(config.approach_direction, dtype=float)
        self._u /= np.linalg.norm(self._u)
        self._R_WT = RollPitchYaw(config.task_frame_rpy).ToRotationMatrix().matrix()
        self._w_W = TaskFrameWrench(1.0, config.force_axis, self._R_WT)  # diag(R,R) eₐ
        self._selection = np.zeros(6)
        self._selection[config.force_axis] = 1.0
        self._q_rest0 = q_rest
        self._q_rest_hold, _ = SinusoidalRestPosture(
            0.0, q_rest, config.null_joint, config.null_amplitude, 0.0, config.null_phase
        )
        self._zero3 = np.zeros(3)
        self._zero6 = np.zeros(6)
        self._p_m = None  # (t_m, p_m) of the latest main-phase start (`_MainStartPosition`)
        # The output's parts that do not change in a run, written by one copy per evaluation
        # (`_CalcReference`): the held orientation (ω = α = 0) and the task frame; zero force
        # parts and a still rest posture until they are written
        self._fixed = np.zeros(Size(TASK_REFERENCE))
        self._fixed[TASK_REFERENCE.pose_desired.start + 3:TASK_REFERENCE.pose_desired.stop] = \
            self._orientation.orientation(0.0)
        self._fixed[TASK_REFERENCE.task_frame] = self._R_WT.reshape(9)  # row-major
        self._null_hold = np.concatenate([self._q_rest_hold, np.zeros(7)])
        L = TASK_REFERENCE  # the translational parts of the pose, twist and acceleration
        self._p_d, self._v_d, self._a_d = (slice(f.start, f.start + 3) for f in (
            L.pose_desired, L.velocity_desired, L.acceleration_desired))
        self._q_rest_part = slice(L.null_posture.start, L.null_posture.start + 7)
        self._null_still = np.concatenate([q_rest, np.zeros(7)])

        # Latch state [t_c, t_fail, f_engage] and its periodic update.
        self.DeclareDiscreteState(np.array([-1.0, -1.0, 0.0, 0.0]))
        if config.approach_enabled:
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=period, offset_sec=0.0, update=self._UpdateLatch
            )

        self._wrench_port = self.DeclareVectorInputPort(name="measured_wrench", size=6)
        # Optional operator inputs (unconnected: the config's values).
        self._force_target_port = self.DeclareVectorInputPort(name="force_target", size=1)
        self._null_amplitude_port = self.DeclareVectorInputPort(name="null_amplitude", size=1)
        self.DeclareVectorOutputPort(
            name="task_reference", size=Size(TASK_REFERENCE), calc=self._CalcReference,
            prerequisites_of_calc={
                self.time_ticket(), self.xd_ticket(),
                self.input_port_ticket(self._force_target_port.get_index()),
                self.input_port_ticket(self._null_amplitude_port.get_index())},
        )

    # Read-only views for builders, plots and tests.
    def config(self) -> TaskReferenceConfig:
        return self._config

    def main_trajectory(self):
        """Main trajectory Δp(τ) (offset from the main-phase start position)."""
        return self._main

    # --- latch -----------------------------------------------------------------------

    def _UpdateLatch(self, context: Context, discrete_state: DiscreteValues):
        """t_c ← t at the first sample t ≥ t_s with uᵀf ≥ threshold; t_fail ← t on timeout."""
        x = context.get_discrete_state_vector().get_value()
        if x[_T_CONTACT] >= 0.0 or x[_T_FAIL] >= 0.0:
            return EventStatus.DidNothing()
        t = context.get_time()
        cfg = self._config
        if t < cfg.start_delay - _SAMPLE_SLOP:
            return EventStatus.DidNothing()
        F = self._wrench_port.Eval(context)
        # Contact when the pushing force along the approach direction uᵀf crosses the threshold.
        if float(self._u @ F[:3]) >= cfg.contact_threshold:
            n_above = x[_N_ABOVE] + 1.0
            if n_above >= cfg.contact_debounce:
                # f_engage = (diag(R_WT, R_WT)ᵀ F)ₐ = w_Wᵀ F
                discrete_state.set_value(np.array([t, -1.0, float(self._w_W @ F), n_above]))
            else:
                discrete_state.set_value(np.array([-1.0, -1.0, 0.0, n_above]))
            return EventStatus.Succeeded()
        if t - cfg.start_delay >= cfg.approach_timeout - _SAMPLE_SLOP:
            discrete_state.set_value(np.array([-1.0, t, 0.0, 0.0]))
            return EventStatus.Succeeded()
        if x[_N_ABOVE] > 0.0:
            discrete_state.set_value(np.array([-1.0, -1.0, 0.0, 0.0]))
            return EventStatus.Succeeded()
        return EventStatus.DidNothing()

    # --- phase helpers (cheap, no Drake objects) --------------------------------------

    def _MainStart(self, x: np.ndarray) -> float | None:
        """t_m, or None while the approach runs or after it failed."""
        if not self._config.approach_enabled:
            return self._config.start_delay
        t_c = x[_T_CONTACT]
        return t_c if t_c >= 0.0 else None

    def _Translation(self, t: float, x: np.ndarray) -> tuple:
        """(p_d, ṗ_d, p̈_d) [m, m/s, m/s²]."""
        cfg = self._config
        t_m = self._MainStart(x)
        if t_m is None:
            t_fail = x[_T_FAIL]
            if t_fail >= 0.0:  # timed out: hold where the approach stopped
                d, _, _ = ApproachDistance(
                    t_fail - cfg.start_delay, cfg.approach_speed, cfg.approach_ramp_time
                )
                return self._p0 + d * self._u, self._zero3.copy(), self._zero3.copy()
            # Approach: p₀ + u d(t − t_s), u ḋ, u d̈
            d = ApproachDistance(t - cfg.start_delay, cfg.approach_speed, cfg.approach_ramp_time)
            return (self._p0 * True + d[0] * self._u, self._p0 * False + d[1] * self._u,
                    self._p0 * False + d[2] * self._u)
        tau = t - t_m - cfg.trajectory_delay
        return (self._MainStartPosition(t_m) + self._main.position(tau),
                self._main.velocity(tau), self._main.acceleration(tau))

    def _MainStartPosition(self, t_m: float) -> np.ndarray:
        """p_m: p₀, or where the approach was at the latch t_c = t_m (cached per t_m)."""
        if not self._config.approach_enabled:
            return self._p0
        if self._p_m is None or self._p_m[0] != t_m:
            cfg = self._config
            d, _, _ = ApproachDistance(
                t_m - cfg.start_delay, cfg.approach_speed, cfg.approach_ramp_time
            )
            self._p_m = (t_m, self._p0 + d * self._u)
        return self._p_m[1]

    def _Operator(self, port, context, value: float) -> float:
        """An optional operator input's value, or the config's `value` when unconnected."""
        return float(port.Eval(context)[0]) if port.HasValue(context) else value

    def _ForceMagnitude(self, t: float, x: np.ndarray, target: float) -> float | None:
        """f_d along task axis a (towards `target`), or None when force control is not
        active."""
        cfg = self._config
        if not cfg.force_enabled:
            return None
        t_m = self._MainStart(x)
        if t_m is None or t < t_m:
            return None
        f_start = x[_F_ENGAGE] if (cfg.approach_enabled and cfg.force_ramp_from_contact) else 0.0
        return ForceRamp(t - t_m, f_start, target, cfg.force_ramp_time)

    # --- the output --------------------------------------------------------------

    def _CalcReference(self, context, output):
        """Every reference at t (the class docstring), into the `OUTPUTS` vector: the fixed
        parts by one copy, then the translation, the force and the rest posture."""
        cfg = self._config
        t = context.get_time()
        x = _LatchState(context)
        value = output.get_mutable_value()
        value[:] = self._fixed  # orientation held (ω = α = 0), task frame; zeros elsewhere
        L = TASK_REFERENCE
        value[self._p_d], value[self._v_d], value[self._a_d] = self._Translation(t, x)
        target = self._Operator(self._force_target_port, context, cfg.force_target)
        f_d = self._ForceMagnitude(t, x, target)
        if f_d is not None:
            # F_desired = diag(R_WT, R_WT) f_d eₐ
            value[L.force_desired] = f_d * self._w_W
            value[L.force_selection] = self._selection
            value[L.force_active] = 1.0
        a = self._Operator(self._null_amplitude_port, context, cfg.null_amplitude)
        t_m = self._MainStart(x)
        if t_m is None or t < t_m:
            # q_rest₀ + a sin(φ) e_j, still
            if a == cfg.null_amplitude:
                value[L.null_posture] = self._null_hold
            else:
                value[self._q_rest_part] = SinusoidalRestPosture(
                    0.0, self._q_rest0, cfg.null_joint, a, 0.0, cfg.null_phase)[0]
        elif a == 0.0:  # q_rest₀, still (SinusoidalRestPosture with a = 0)
            value[L.null_posture] = self._null_still
        else:
            q_rest, q_rest_dot = SinusoidalRestPosture(
                t - t_m, self._q_rest0, cfg.null_joint, a, cfg.null_frequency,
                cfg.null_phase)
            value[L.null_posture] = np.concatenate([q_rest, q_rest_dot])
        value[L.contact_time] = x[_T_CONTACT]
        value[L.approach_failed] = 1.0 if x[_T_FAIL] >= 0.0 else 0.0


class TaskReferenceSource(Diagram):
    """The single source of all task-space references of a run (Section III).

    Phases (t_s = `start_delay`, u = `approach_direction`, start pose (p₀, Q₀)):

    - t < t_s: hold the start pose.
    - without approach, the main phase starts at t_m = t_s.
    - with approach, for t ≥ t_s and until the latch: p_d = p₀ + u d(t − t_s),
      ṗ_d = u ḋ, p̈_d = u d̈ (`ApproachDistance`, smooth start). Every `period`
      (offset 0) the latch reads `measured_wrench` F (world, [f; m], force the tool exerts
      on the environment); at the first sample t ≥ t_s with uᵀf ≥ `contact_threshold`
      it stores t_c = t and f_engage = (diag(R_WT, R_WT)ᵀ F)ₐ (a = `force_axis`); the
      main phase starts at t_m = t_c from p_c = p₀ + u d(t_c − t_s) (the approach motion
      stops there: the velocity steps from v to the main trajectory's, zero at its start).
      If no contact by t − t_s ≥ `approach_timeout`, it stores t_fail = t, outputs
      `approach_failed` = 1 and holds p₀ + u d(t_fail − t_s) for ever (main phase never
      starts, force stays inactive); the safety monitor is expected to stop the run.
    - main phase (t ≥ t_m): p_d = p_m + Δp(t − t_m − `trajectory_delay`) with Δp the main
      trajectory (`MakeMainTrajectory`, starting at zero), p_m = p₀ or p_c.
      Force (if `force_enabled`): f_d = `ForceRamp`(t − t_m, f₀, `force_target`,
      `force_ramp_time`) along task axis a, f₀ = f_engage if the approach latched and
      `force_ramp_from_contact`, else 0; F_desired = diag(R_WT, R_WT) f_d eₐ (world);
      `force_selection` = eₐ (task frame), `force_active` = 1.
      Before the main phase, and always without `force_enabled`: `force_desired` = 0,
      `force_selection` = 0, `force_active` = 0.
    - orientation: held at Q₀ throughout (ω_d = α_d = 0).
    - null posture: q_rest(t) = `SinusoidalRestPosture`(t − t_m, …) in the main phase; before
      it, q_rest₀ + a sin(φ) e_j with q̇_rest = 0.

    All outputs are functions of (t, discrete state) only (no direct feedthrough from
    `measured_wrench`), so the source closes no algebraic loop. Without approach no update
    event is declared and `measured_wrench` is never read (it may be fixed to zeros).

    Two optional inputs let an operator change the run while it goes (the live sliders of
    `viewing/live_controls.py`); unconnected, the config's values hold:
    `force_target` replaces `force_target` in f_d (the ramp, if still running, ends at the new
    value; after it, f_d steps to it), `null_amplitude` replaces a in q_rest(t). Both feed
    the outputs directly (formally every output, the law computing them as one vector; the
    source driving them has no inputs: no loop).

    .. pydrake_system::

        name: TaskReferenceSource
        input_ports:
        - measured_wrench
        - force_target (optional)
        - null_amplitude (optional)
        output_ports:
        - pose_desired
        - velocity_desired
        - acceleration_desired
        - force_desired
        - force_selection
        - force_active
        - task_frame
        - null_posture
        - contact_time
        - approach_failed
        - task_reference

    Ports: `measured_wrench` (6, [N, N·m], world); `force_target` (1, [N] or [N·m]);
    `null_amplitude` (1, [rad]); `pose_desired` (7, [p; w x y z]);
    `velocity_desired` (6, [v; ω]); `acceleration_desired` (6, [a; α]); `force_desired`
    (6, world [f; m]); `force_selection` (6, 0/1 in the task frame); `force_active` (1);
    `task_frame` (9, R_WT row-major); `null_posture` (14, [q_rest; q̇_rest]);
    `contact_time` (1, t_c or −1); `approach_failed` (1, 0/1); `task_reference` (all of them
    as one vector, `common/task_reference.py`: the port an OSC reads).
    """

    def __init__(
        self,
        config: TaskReferenceConfig,
        p_WE_start: Sequence[float],
        quat_WE_start: Sequence[float],
        q_rest: Sequence[float],
        period: float,
    ):
        """
        Args:
            config: the task reference; re-validated here.
            p_WE_start: end-effector (tool tip) position at t = 0 [m], 3, world.
            quat_WE_start: its orientation at t = 0, quaternion [w, x, y, z] (normalised here).
            q_rest: q_rest₀ [rad], 7.
            period: latch update period [s] (the controller's period), > 0.

        A Diagram of the law (`TaskReferenceLaw`, one Python calc per time) and a
        Demultiplexer giving each reference its named port (C++; a reader costs no Python).
        """
        super().__init__()
        builder = DiagramBuilder()
        self._law = builder.AddNamedSystem(
            "task_reference_law",
            TaskReferenceLaw(config, p_WE_start, quat_WE_start, q_rest, period))
        split = builder.AddNamedSystem("task_reference_split",
                                       Demultiplexer([size for _, size in OUTPUTS]))
        builder.Connect(self._law.get_output_port(), split.get_input_port())
        for name in ("measured_wrench", "force_target", "null_amplitude"):
            builder.ExportInput(self._law.GetInputPort(name), name)
        for i, (name, _) in enumerate(OUTPUTS):
            builder.ExportOutput(split.get_output_port(i), name)
        # The whole vector too: what an OSC reads, once per tick
        builder.ExportOutput(self._law.get_output_port(), "task_reference")
        builder.BuildInto(self)
        self.set_name("task_reference")

    # Read-only views for builders, plots and tests.
    def config(self) -> TaskReferenceConfig:
        return self._law.config()

    def main_trajectory(self):
        """Main trajectory Δp(τ) (offset from the main-phase start position)."""
        return self._law.main_trajectory()

    def law(self) -> TaskReferenceLaw:
        """The leaf system holding the latch state and the law."""
        return self._law
