"""The multi-rate OSC (paper Section II.B, Fig 2): outer OSC + model integration at Δt,
inner joint-velocity computed-torque PI at δt = Δt / k. The laws are in `osc_law` (8–15)
and `multirate_law` (18–21); these systems read ports, call them and hold the results.

Outer loop (`OuterOsc`), at t_k = k Δt, from the measured state (q, q̇) and F_s:

    τ_OSC = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ)                      (8–13, `osc_law`)
    q̈     = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_s)                          (20)

It holds, as named signals for the inner loop: q̇ at the sample and q̈ (the reference
q̇_desired(t_k + τ) = q̇ + q̈ τ of the Euler step (21), and the feed-forward q̈_desired = q̈),
t_k, and the model terms Â, Ĉ + Ĝ, Jᵀ F_s and P_f = J̄ Ω̄ J (they change little over Δt; this
keeps the inner tick free of model calls). Over the period the inner loop follows either the
held end value (`reference_mode: hold`: q̇_desired = q̇ + q̈ Δt, the paper's form) or the model
trajectory (`interpolate`: q̇_desired(t) = q̇ + q̈ (t − t_k)).

Inner loop (`InnerVelocityLoop`), at every δt:

    e        = q̇_desired − ṽ
    u        = q̈_desired + K_P e + K_I ∫e dt                         (19)
    τ_JSC    = Â u + Ĉ + Ĝ + τ̂_fric + Jᵀ F_s                         (18)

- τ̂_fric: the viscous + Coulomb estimate at the reference velocity q̇_desired (default:
  free of encoder noise, the paper's motivation) or at ṽ (`friction_velocity: measured`).
- Anti-windup: the integral is clamped per joint and not integrated on a joint whose torque
  is saturated in the error's direction. `integral_policy: carry` keeps ∫e across outer
  periods (the paper); `reset` zeroes it at each new outer sample.
- Before the first outer sample (the instant t = 0) the inner loop holds the arm,
  τ = Ĉ + Ĝ at the measured state.

Force path (`improved_force_path`, docs/multirate.md; `false` runs the plain paper law):
- the outer loop low-passes F_s (`sensor_cutoff_hz`) and the inner loop uses *that* held
  value in Jᵀ F_s, so eq (18) cancels exactly the Jᵀ F_s that eq (20) removed, instead of
  feeding the raw sensor (and the tool's inertial force) back at the inner rate;
- along force-controlled task directions the inner loop is split with P_f = J̄ Ω̄ J:
  e_f = P_f e, e_m = e − e_f, u = q̈_desired + K_P (e_m + s e_f) + K_I ∫ (e_m + s_I e_f),
  s = `force_axis_inner_scale`, s_I = `force_axis_integral_scale` (default 0).
  Against a stiff wall an inner integral of e_f is a second integrator of the force error
  (through the wall's stiffness) in series with the outer force PI, and gives a slow,
  poorly damped force oscillation; the outer force PI alone owns the force axes;
- at contact engagement (force selection switching on) the inner integral is reset.

.. pydrake_system::
    name: multirate_osc
    input_ports:
    - measured_state ([q̃; ṽ], 14)
    - measured_wrench (F_s, 6)
    - pose_desired, velocity_desired, acceleration_desired, force_desired,
      force_selection, task_frame, null_posture (the task references, as `osc`)
    - motion_stiffness_scale (s, 1, optional: 1 when unconnected; as `osc`)
    output_ports:
    - actuation (τ, 7 [N·m])
    - outer_sample (the held outer signals as one `OuterSample`, abstract)
    - sample_velocity (q̇ at t_k, 7 [rad/s]) · model_acceleration (q̈ of (20), 7 [rad/s²])
    - inner_integral (∫e, 7 [rad])
"""

from dataclasses import dataclass, field
from typing import ClassVar, NamedTuple, Optional

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer

from pa10_drake.common.config_check import (
    CheckChoice,
    CheckLength,
    CheckNonNegative,
    CheckPositive,
    CheckRange,
    ConfigError,
)
from pa10_drake.common.filters import LowPassCoefficient
from pa10_drake.control.link_estimate import MakeLinkEstimator
from pa10_drake.control.multirate_kernel import CompiledInnerTick
from pa10_drake.control.multirate_law import (
    CollocatedInnerTorque,
    FeedforwardLowPass,
    ForceAxisProjector,
    InnerAcceleration,
    InnerTorque,
    ModelAcceleration,
    ModelVelocity,
    SplitForceAxes,
)
from pa10_drake.control.osc import (
    REFERENCE_PORTS,
    DeclareStiffnessScalePort,
    DeclareTaskReferencePorts,
    RaiseTickError,
    ReadStiffnessScale,
    ReadTaskReferences,
    StiffnessScaledGains,
)
from pa10_drake.control.osc_gains import OscGains
from pa10_drake.control.osc_kernel import CompiledOuterTick
from pa10_drake.control.osc_law import OscLaw
from pa10_drake.control.sampled import (
    FRICTION_VELOCITIES,
    CheckFinite,
    EvalFinite,
    SaturationAntiWindup,
)
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig
from pa10_drake.model.friction_estimate import (
    FrictionEstimateArrays,
    FrictionEstimateConfig,
    ViscousCoulomb,
)
from pa10_drake.model.identified_model import IdentifiedModel

N = 7


@dataclass
class MultirateOsc:
    """`controller: !MultirateOsc {...}` — the multi-rate OSC (outer eqs 8–13, 20–21 at Δt;
    inner eqs 18–19 at δt)."""

    outer_period: float = 2e-3  # [s] Δt (500 Hz)
    inner_period: float = 5e-4  # [s] δt (2 kHz), Δt / δt must be an integer
    gains: OscGains = field(default_factory=OscGains)  # paper: K_mp = 4000, K_md = 120
    # Inner PI per joint (acceleration units: the torque scales with Â, so the light wrist
    # joints need larger K_P, K_I to break stiction as fast as the heavy ones). Tuned on
    # Fig 4/5: uniform 150 / 4000 gave Fig 4 RMS 0.122 mm, these 0.084 mm.
    inner_kp: list[float] = field(  # K_P [1/s]
        default_factory=lambda: [200.0, 200.0, 300.0, 300.0, 400.0, 400.0, 400.0]
    )
    inner_ki: list[float] = field(  # K_I [1/s²]
        default_factory=lambda: [1e4, 1e4, 2e4, 2e4, 4e4, 4e4, 4e4]
    )
    inner_integral_limit: list[float] = field(default_factory=lambda: [0.01] * N)  # [rad]
    # Reference over the outer period: "hold" (paper: q̇_d = q̇ + q̈ Δt held) or
    # "interpolate" (q̇_d(t) = q̇ + q̈ (t − t_k)). Measured (default truth): hold gives Fig 4
    # RMS 0.071 mm vs 0.093, Fig 6 ratio 1.23 vs 1.9, Fig 7 1 N std 0.030 N vs 0.040.
    reference_mode: str = "hold"
    # τ̂_f of eq (18) evaluated at the "reference" joint velocity q̇_desired, the "measured"
    # one, or the "trajectory"'s q̇_traj = J̄ Ω ẋ_d (motion axes; control/sampled.py)
    friction_velocity: str = "reference"
    # ∫(q̇_d − q̇) across outer periods: "carry" (paper) or "reset" at each outer sample.
    integral_policy: str = "carry"
    # Force path (docs/multirate.md); `improved_force_path: false` runs the plain paper law.
    improved_force_path: bool = True
    sensor_cutoff_hz: float = 30.0  # [Hz] low-pass on F_sensor in the Jᵀ F_sensor terms
    force_axis_inner_scale: float = 1.0  # [-] inner K_P scale along force directions
    force_axis_integral_scale: float = 0.0  # [-] inner K_I scale along force directions

    # Flexible drives (docs/multirate.md, "Flexible drives"). Collocated inner PI in torque
    # units, (18'): null keeps the paper's Â (K_P e + K_I ∫e); lists replace it by
    # D e + D_I ∫e on each joint's own motor (K_P, K_I then unused).
    collocated_kd: Optional[list[float]] = None  # D [N·m·s/rad]
    collocated_ki: Optional[list[float]] = None  # D_I [N·m/rad]
    feedforward_cutoff_hz: float = 0.0  # [Hz] low-pass on q̈_desired in (18)/(19) (0: none)
    # [-] share of the friction estimate τ̂_fric applied in (18) (< 1 keeps an over-estimate,
    # e.g. identified cold, from becoming a relay that drives a limit cycle)
    friction_compensation_scale: float = 1.0
    # the outer loop on the link-side estimate q̂ = θ − τ̂_s⁻¹(ĝ + Jᵀ F_s) (drive_estimate:)
    deflection_compensation: bool = False

    # [s] from the controller's sample to its torque acting on the motors (compute time and
    # bus). None: one plant step, the sensors' sample-and-hold (0 with ideal encoders on a
    # rigid truth). Otherwise at least that, a multiple of the plant step.
    latency: Optional[float] = None

    kind: ClassVar[str] = "multirate_osc"  # the name in summaries and diagram names

    def __post_init__(self):
        if self.latency is not None:
            CheckNonNegative("", "latency", self.latency)
        CheckPositive("", "outer_period", self.outer_period)
        CheckPositive("", "inner_period", self.inner_period)
        for name in ("inner_kp", "inner_ki", "inner_integral_limit"):
            CheckLength("", name, getattr(self, name), N)
            CheckNonNegative("", name, getattr(self, name))
        CheckChoice("", "reference_mode", self.reference_mode,
                    ["hold", "interpolate"])
        CheckChoice("", "friction_velocity", self.friction_velocity,
                    FRICTION_VELOCITIES)
        CheckChoice("", "integral_policy", self.integral_policy,
                    ["carry", "reset"])
        CheckNonNegative("", "sensor_cutoff_hz", self.sensor_cutoff_hz)
        CheckNonNegative("", "force_axis_inner_scale",
                         self.force_axis_inner_scale)
        CheckNonNegative("", "force_axis_integral_scale",
                         self.force_axis_integral_scale)
        if (self.collocated_kd is None) != (self.collocated_ki is None):
            raise ConfigError("collocated_kd/collocated_ki: give both (the collocated inner "
                              "PI) or neither (the paper's Â-scaled K_P, K_I)")
        for name in ("collocated_kd", "collocated_ki"):
            if getattr(self, name) is not None:
                CheckLength("", name, getattr(self, name), N)
                CheckNonNegative("", name, getattr(self, name))
        CheckNonNegative("", "feedforward_cutoff_hz", self.feedforward_cutoff_hz)
        CheckRange("", "friction_compensation_scale", self.friction_compensation_scale,
                   0.0, 1.0)


# The outer loop's held sample as one vector, the inner loop's one input from it (name, size)
SAMPLE = (("sampled", 1), ("t_k", 1), ("v", N), ("qdd", N), ("A", N * N), ("bias", N),
          ("sensor_torque", N), ("J", 6 * N), ("P_f", N * N), ("force_active", 1),
          ("v_traj", N))
SAMPLE_SIZE = sum(size for _, size in SAMPLE)


class OuterSample(NamedTuple):
    """The outer loop's held output at t_k, as the inner loop reads it (`SAMPLE` order)."""

    sampled: bool  # False before the first outer sample
    t_k: float  # [s] time of the sample
    v: np.ndarray  # q̇ at t_k [rad/s] (7)
    qdd: np.ndarray  # q̈ of eq (20) [rad/s²] (7): slope of q̇_desired and feed-forward
    A: np.ndarray  # Â(q) (7×7)
    bias: np.ndarray  # Ĉ + Ĝ [N·m] (7)
    sensor_torque: np.ndarray  # Jᵀ F_s with the held (filtered) F_s [N·m] (7)
    J: np.ndarray  # tool-tip Jacobian (6×7), for the plain paper law's raw Jᵀ F_s
    P_f: np.ndarray  # J̄ Ω̄ J (7×7), zero without force control
    force_active: bool  # a task direction is force controlled
    v_traj: np.ndarray  # q̇_traj = J̄ Ω ẋ_d, the trajectory's joint velocity [rad/s] (7)

    def ToVector(self) -> np.ndarray:
        """The `SAMPLE` vector (the `outer_sample` port's value)."""
        return np.concatenate([
            [1.0 if self.sampled else 0.0, self.t_k], self.v, self.qdd, np.ravel(self.A),
            self.bias, self.sensor_torque, np.ravel(self.J), np.ravel(self.P_f),
            [1.0 if self.force_active else 0.0], self.v_traj])

    @classmethod
    def FromVector(cls, x: np.ndarray) -> "OuterSample":
        """The fields of a `SAMPLE` vector (views, matrices row-major)."""
        parts, i = [], 0
        for _, size in SAMPLE:
            parts.append(x[i:i + size])
            i += size
        sampled, t_k, v, qdd, A, bias, sensor_torque, J, P_f, active, v_traj = parts
        return cls(bool(sampled[0] > 0.5), float(t_k[0]), v, qdd, A.reshape(N, N), bias,
                   sensor_torque, J.reshape(6, N), P_f.reshape(N, N), bool(active[0] > 0.5),
                   v_traj)


def EmptyOuterSample() -> OuterSample:
    """What the outer loop holds before its first sample."""
    zero = np.zeros(N)
    return OuterSample(False, 0.0, zero, zero, np.eye(N), zero, zero, np.zeros((6, N)),
                       np.zeros((N, N)), False, zero)


class OuterOsc(LeafSystem):
    """Outer loop at Δt: OSC torque (8–13) and model acceleration (20) (module docstring).

    Discrete state: the held sample `outer_sample` (`SAMPLE`: sampled, t_k, q̇, q̈, Â,
    Ĉ + Ĝ, Jᵀ F_s, J, P_f, force active, q̇_traj; also the output port of that name) and,
    private,
    [∫(F_d − F_s) of eq (12) (6); the filtered F_s (6)]. With numba the tick is one call of
    `osc_kernel.OuterTick`; without it, the NumPy laws.
    """

    def __init__(self, config: MultirateOsc, model: IdentifiedModel):
        super().__init__()
        self._dt = config.outer_period
        self._law = OscLaw(config.gains, model, config.outer_period)
        self._model = model
        self._improved = config.improved_force_path
        self._alpha = (LowPassCoefficient(config.sensor_cutoff_hz, config.outer_period)
                       if (self._improved and config.sensor_cutoff_hz > 0) else 0.0)
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._F_port = self.DeclareVectorInputPort(name="measured_wrench", size=6)
        self._ref_ports = DeclareTaskReferencePorts(self)
        self._scale_port = DeclareStiffnessScalePort(self)
        self._refs = tuple(self._ref_ports[name] for name, _ in REFERENCE_PORTS)
        self._sample = self.DeclareDiscreteState(EmptyOuterSample().ToVector())
        self.DeclareStateOutputPort("outer_sample", self._sample)
        self._private = self.DeclareDiscreteState(12)  # [∫(F_d − F_s) (6); F_s filtered (6)]
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._dt, offset_sec=0.0, update=self._Update
        )
        self._G, self._S = self._law.KernelArrays(sensor_alpha=self._alpha)
        self._scaled = StiffnessScaledGains(self._G)
        self.use_compiled_tick(True)
        if self._kernel is not None:  # load the compiled tick now (build time), not mid-run
            zero6, eye6 = np.zeros(6), np.eye(6)
            self._kernel(*model.EvaluateRaw(np.zeros(2 * N)), np.zeros(2 * N), zero6,
                         np.zeros(7), zero6, zero6, zero6, zero6, np.zeros(2 * N), eye6,
                         eye6, self._G, self._S, 0.0, np.zeros(12), np.zeros(SAMPLE_SIZE))

    def use_compiled_tick(self, enabled: bool) -> None:
        """The compiled tick (default with numba) or the NumPy laws (the tests' reference)."""
        self._kernel = CompiledOuterTick if enabled else None

    # τ_OSC from (8–13);  q̈ = Â⁻¹(τ_OSC − Ĉ − Ĝ − Jᵀ F_s)   (20)
    def _Update(self, context, discrete_state):
        if self._kernel is None:
            return self._UpdateNumPy(context, discrete_state)
        x = self._x_port.Eval(context)
        CheckFinite("measured_state", x, context.get_time())  # before the model sees it
        F_raw = self._F_port.Eval(context)
        pose, velocity, acceleration, force, flags, frame, null = (
            port.Eval(context) for port in self._refs)
        Omega, Omega_bar = self._law.Selection(flags, frame)
        # the operator's stiffness scale s: K_mp ← s K_mp, K_md ← √s K_md (G itself at s = 1)
        G = self._scaled(ReadStiffnessScale(self._scale_port, context))
        code = self._kernel(*self._model.EvaluateRaw(x), x, F_raw, pose, velocity,
                            acceleration, force, flags, null, Omega, Omega_bar, G,
                            self._S, context.get_time(),
                            discrete_state.get_mutable_value(self._private),
                            discrete_state.get_mutable_value(self._sample))
        if code:
            RaiseTickError(code, context, x, F_raw)

    def _UpdateNumPy(self, context, discrete_state):
        t = context.get_time()
        x = EvalFinite(self._x_port, context, "measured_state")
        F_raw = EvalFinite(self._F_port, context, "measured_wrench")
        private = context.get_discrete_state(self._private).get_value()
        # Sensor low-pass (improved force path) y⁺ = α y + (1 − α) F_s
        F_s = self._alpha * private[6:] + (1.0 - self._alpha) * F_raw
        q, v = x[:N], x[N:]
        refs = ReadTaskReferences(self._ref_ports, context)
        tick = self._law.Tick(q, v, F_s, refs, private[:6],
                              ReadStiffnessScale(self._scale_port, context))
        mq = tick.model
        bias = mq.C + mq.g
        # q̈ = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_s)   (20)
        qdd = ModelAcceleration(mq.A, tick.tau, bias, mq.J, F_s)
        discrete_state.set_value(self._private, np.concatenate([tick.integral, F_s]))
        # Joint-velocity component along the force axes P_f = J̄ Ω̄ J
        P_f = (ForceAxisProjector(tick.terms.J_bar, tick.Omega_bar, mq.J)
               if tick.force_active else np.zeros((N, N)))
        # q̇_traj = J̄ (I − Ω̄) ẋ_d: the trajectory's joint velocity along the motion axes
        v_traj = tick.terms.J_bar @ (refs.velocity_desired
                                     - tick.Omega_bar @ refs.velocity_desired)
        discrete_state.set_value(self._sample, OuterSample(
            True, t, v, qdd, mq.A, bias, mq.J.T @ F_s, mq.J, P_f, tick.force_active, v_traj,
        ).ToVector())


class InnerVelocityLoop(LeafSystem):
    """Inner loop at δt: joint-velocity computed-torque PI (18–19) (module docstring).

    Discrete state: `inner_integral` ∫e (7, a state output), the held torque (7, output
    `actuation`), and, private, [q̈_ff (7); what it last saw of the outer loop: t_k, force
    active (2)]. With numba the tick is one call of `multirate_kernel.InnerTick`.
    """

    def __init__(self, config: MultirateOsc, model: IdentifiedModel,
                 friction_estimate: FrictionEstimateConfig):
        super().__init__()
        self._dt = config.inner_period
        self._Dt = config.outer_period
        self._KP = np.asarray(config.inner_kp, float)
        self._KI = np.asarray(config.inner_ki, float)
        self._ilim = np.asarray(config.inner_integral_limit, float)
        self._interpolate = config.reference_mode == "interpolate"
        self._fric_velocity = config.friction_velocity
        self._reset_each_outer = config.integral_policy == "reset"
        self._improved = config.improved_force_path
        self._scale = config.force_axis_inner_scale
        self._scale_i = config.force_axis_integral_scale
        Fc, sigma2, width = FrictionEstimateArrays(friction_estimate)
        s_f = config.friction_compensation_scale
        self._fric_arrays = (s_f * Fc, s_f * sigma2, width)
        self._collocated = config.collocated_kd is not None
        if self._collocated:
            self._D = np.asarray(config.collocated_kd, float)
            self._D_I = np.asarray(config.collocated_ki, float)
        self._beta = (LowPassCoefficient(config.feedforward_cutoff_hz, config.inner_period)
                      if config.feedforward_cutoff_hz > 0 else 0.0)
        self._model = model
        self._tau_max = model.effort_limit
        self._tau_min = -model.effort_limit
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._F_port = self.DeclareVectorInputPort(name="measured_wrench", size=6)
        self._sample_port = self.DeclareVectorInputPort(name="outer_sample", size=SAMPLE_SIZE)
        self._integral = self.DeclareDiscreteState(N)
        self._tau = self.DeclareDiscreteState(N)
        # [q̈_ff, the low-passed feed-forward (7); t_k and force active of the last tick]
        self._private = self.DeclareDiscreteState(N + 2)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._dt, offset_sec=0.0, update=self._Update
        )
        self.DeclareStateOutputPort("actuation", self._tau)
        self.DeclareStateOutputPort("inner_integral", self._integral)
        zero = np.zeros(N)
        self._P = np.array([
            self._KP, self._KI, self._ilim, self._D if self._collocated else zero,
            self._D_I if self._collocated else zero, self._fric_arrays[0],
            self._fric_arrays[1], self._tau_max])
        self._S = np.array([
            self._dt, self._Dt, float(self._interpolate),
            float(FRICTION_VELOCITIES.index(self._fric_velocity)),
            float(self._reset_each_outer), float(self._improved), self._scale, self._scale_i,
            float(self._collocated), self._beta, self._fric_arrays[2]])
        self._F_zero = np.zeros(6)
        self.use_compiled_tick(True)
        if self._kernel is not None:  # load the compiled tick now (build time), not mid-run
            self._kernel(np.zeros(2 * N), EmptyOuterSample().ToVector(), self._F_zero, 0.0,
                         self._P, self._S, np.zeros(N), np.zeros(N), np.zeros(N + 2))

    def use_compiled_tick(self, enabled: bool) -> None:
        """The compiled tick (default with numba) or the NumPy laws (the tests' reference)."""
        self._kernel = CompiledInnerTick if enabled else None

    def _Hold(self, context, discrete_state, x):
        """Before the first outer sample (the instant t = 0): hold the arm, τ = Ĉ + Ĝ."""
        _, C, g = self._model.JointDynamics(x[:N], x[N:])
        discrete_state.set_value(self._tau, np.clip(C + g, -self._tau_max, self._tau_max))

    # u = q̈_d + K_P e + K_I ∫e (19);  τ = Â u + Ĉ + Ĝ + τ̂_f + Jᵀ F_s (18)
    def _Update(self, context, discrete_state):
        if self._kernel is None:
            return self._UpdateNumPy(context, discrete_state)
        x = self._x_port.Eval(context)
        sample = self._sample_port.Eval(context)
        if sample[0] < 0.5:
            CheckFinite("measured_state", x, context.get_time())
            return self._Hold(context, discrete_state, x)
        code = self._kernel(x, sample,
                            self._F_zero if self._improved else self._F_port.Eval(context),
                            context.get_time(), self._P, self._S,
                            discrete_state.get_mutable_value(self._tau),
                            discrete_state.get_mutable_value(self._integral),
                            discrete_state.get_mutable_value(self._private))
        if code:
            CheckFinite("measured_state", x, context.get_time())

    def _UpdateNumPy(self, context, discrete_state):
        t = context.get_time()
        x = EvalFinite(self._x_port, context, "measured_state")
        r = OuterSample.FromVector(self._sample_port.Eval(context))
        v = x[N:]
        if not r.sampled:
            return self._Hold(context, discrete_state, x)
        private = context.get_discrete_state(self._private).get_value()
        seen_t_k, seen_active = private[N:]
        # Reference velocity: the model trajectory (interpolate) or its end value (hold) (21)
        elapsed = min(t - r.t_k, self._Dt) if self._interpolate else self._Dt
        v_d = ModelVelocity(r.v, r.qdd, elapsed)
        e = v_d - v
        integral = context.get_discrete_state(self._integral).get_value()
        if self._reset_each_outer and r.t_k != seen_t_k:
            integral = np.zeros(N)
        e_int = e
        if self._improved and r.force_active:
            if seen_active < 0.5:
                integral = np.zeros(N)  # contact engagement: start the integral afresh
            # P on e_m + s·e_f, I on e_m + s_I·e_f (the outer force PI owns the force axes)
            e, e_int = SplitForceAxes(e, r.P_f, self._scale, self._scale_i)
        tau_prev = context.get_discrete_state(self._tau).get_value()
        integral = SaturationAntiWindup(integral, e_int, self._dt, tau_prev, self._tau_max,
                                        self._ilim)
        # q̈_ff⁺ = β q̈_ff + (1 − β) q̈ (β = 0: the held q̈ itself)
        qdd_ff = FeedforwardLowPass(private[:N], r.qdd, self._beta) if self._beta else r.qdd
        # Jᵀ F_s: held, filtered outer value (improved) or the raw sensor at δt (paper)
        sensor_torque = r.sensor_torque if self._improved else \
            r.J.T @ self._F_port.Eval(context)
        v_f = {"reference": v_d, "measured": v, "trajectory": r.v_traj}[self._fric_velocity]
        tau_f = ViscousCoulomb(v_f, *self._fric_arrays)
        if self._collocated:
            # τ = Â q̈_ff + D e + D_I ∫e + Ĉ + Ĝ + s_f τ̂_fric + Jᵀ F_s   (18')
            tau = CollocatedInnerTorque(r.A, qdd_ff, e, integral, self._D, self._D_I, r.bias,
                                        tau_f, sensor_torque)
        else:
            # u = q̈_ff + K_P (q̇_d − q̇) + K_I ∫(q̇_d − q̇) dt   (19)
            u = InnerAcceleration(qdd_ff, e, integral, self._KP, self._KI)
            # τ = Â u + Ĉ + Ĝ + τ̂_fric + Jᵀ F_s   (18)
            tau = InnerTorque(r.A, u, r.bias, tau_f, sensor_torque)
        discrete_state.set_value(self._private, np.concatenate(
            [qdd_ff, [r.t_k, 1.0 if r.force_active else 0.0]]))
        discrete_state.set_value(self._tau, np.minimum(np.maximum(tau, self._tau_min),
                                                       self._tau_max))
        discrete_state.set_value(self._integral, integral)


def MakeMultirateOsc(config: MultirateOsc, model: IdentifiedModel,
                     friction_estimate: FrictionEstimateConfig,
                     drive_estimate: DriveStiffnessEstimateConfig | None = None) -> Diagram:
    """The outer and inner loops as one controller Diagram with the conventional ports;
    with `deflection_compensation` the outer loop reads the `LinkStateEstimator`'s q̂ (the
    inner loop keeps the motors' own velocity). The sample's fields are split (a
    Demultiplexer, evaluated only when read) for the exported `sample_velocity` and
    `model_acceleration`."""
    builder = DiagramBuilder()
    outer = builder.AddNamedSystem("outer_osc", OuterOsc(config, model))
    inner = builder.AddNamedSystem("inner_loop",
                                   InnerVelocityLoop(config, model, friction_estimate))
    builder.Connect(outer.GetOutputPort("outer_sample"), inner.GetInputPort("outer_sample"))
    for name in ("measured_state", "measured_wrench"):
        builder.ExportInput(inner.GetInputPort(name), name)
    builder.ConnectInput("measured_wrench", outer.GetInputPort("measured_wrench"))
    link_estimator = MakeLinkEstimator(config.deflection_compensation, model, drive_estimate)
    if link_estimator is not None:
        estimator = builder.AddNamedSystem("link_estimate", link_estimator)
        builder.ConnectInput("measured_state", estimator.GetInputPort("measured_state"))
        builder.ConnectInput("measured_wrench", estimator.GetInputPort("measured_wrench"))
        builder.Connect(estimator.GetOutputPort("link_state"),
                        outer.GetInputPort("measured_state"))
    else:
        builder.ConnectInput("measured_state", outer.GetInputPort("measured_state"))
    for i in range(outer.num_input_ports()):
        port = outer.get_input_port(i)
        if port.get_name() not in ("measured_state", "measured_wrench"):
            builder.ExportInput(port, port.get_name())
    fields = builder.AddNamedSystem("outer_sample_fields",
                                    Demultiplexer([size for _, size in SAMPLE]))
    builder.Connect(outer.GetOutputPort("outer_sample"), fields.get_input_port())
    builder.ExportOutput(inner.GetOutputPort("actuation"), "actuation")
    builder.ExportOutput(outer.GetOutputPort("outer_sample"), "outer_sample")
    names = [name for name, _ in SAMPLE]
    for name, field_name in (("sample_velocity", "v"), ("model_acceleration", "qdd")):
        builder.ExportOutput(fields.get_output_port(names.index(field_name)), name)
    builder.ExportOutput(inner.GetOutputPort("inner_integral"), "inner_integral")
    diagram = builder.Build()
    diagram.set_name("multirate_osc")
    return diagram
