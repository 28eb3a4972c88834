"""Conventional force-based operational space controller (paper Section II.A, eqs 3–16).

One rate T. At each sample, on the identified model (`osc_law.OscLaw`):

    τ = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ) + τ̂_friction(ṽ)                         (16)

with F from (8–12) and τ̂_friction the viscous + Coulomb estimate at the *measured*
velocity (the conventional scheme has no reference joint velocity). F_s may be low-passed
(`sensor_cutoff_hz`, 0 = raw). Force integral: clamped per axis, contact-loss policy from
the gains (`opspace.ForceIntegralStep`). Torque clamped to the effort limits, held between
samples. An optional `motion_stiffness_scale` s (an operator's live slider) scales K_mp by
s and K_md by √s (`osc_law`).

.. pydrake_system::
    name: osc
    input_ports:
    - measured_state ([q̃; ṽ], 14)
    - measured_wrench (F_s, 6)
    - pose_desired (7)
    - velocity_desired (6)
    - acceleration_desired (6)
    - force_desired (6)
    - force_selection (6)
    - task_frame (9)
    - null_posture (14)
    - motion_stiffness_scale (s, 1, optional: 1 when unconnected)
    output_ports:
    - actuation (τ, 7)
    - controller_state ([∫(F_d − F_s) (6); F_s filtered (6); τ (7)])
"""

from dataclasses import dataclass, field
from typing import ClassVar, Optional

import numpy as np
from pydrake.systems.framework import LeafSystem

from pa10_drake.common.config_check import (
    CheckChoice,
    CheckNonNegative,
    CheckPositive,
    CheckRange,
)
from pa10_drake.common.filters import LowPassCoefficient
from pa10_drake.control import osc_kernel
from pa10_drake.control.osc_gains import OscGains
from pa10_drake.control.osc_kernel import CompiledConventionalTick
from pa10_drake.control.osc_law import OscLaw, TaskReferences
from pa10_drake.control.sampled import CheckFinite, DeclareSampledTorque, EvalFinite
from pa10_drake.model.friction_estimate import (
    FrictionEstimateArrays,
    FrictionEstimateConfig,
    ViscousCoulomb,
)
from pa10_drake.model.identified_model import IdentifiedModel

N = 7
REFERENCE_PORTS = (
    ("pose_desired", 7), ("velocity_desired", 6), ("acceleration_desired", 6),
    ("force_desired", 6), ("force_selection", 6), ("task_frame", 9), ("null_posture", 14),
)


@dataclass
class Osc:
    """`controller: !Osc {...}` — the conventional OSC (one rate, eqs 8–16)."""

    period: float = 1e-3  # [s]
    gains: OscGains = field(default_factory=OscGains)
    friction_compensation: bool = True  # eq (16) τ̂_friction at the measured velocity
    sensor_cutoff_hz: float = 0.0  # [Hz] low-pass on F_sensor before use (0: none)
    # Flexible drives (docs/multirate.md, "Flexible drives"; the same care as the multi-rate
    # OSC): the share of τ̂_friction applied, a low-pass on the measured velocity the law's
    # damping uses (0: none), and the law on the link-side estimate q̂ (drive_estimate:).
    friction_compensation_scale: float = 1.0  # [-]
    # where τ̂_friction is evaluated: "measured" ṽ (eq 16) or "trajectory" q̇ = J̄ Ω ẋ_d
    friction_velocity: str = "measured"
    velocity_cutoff_hz: float = 0.0  # [Hz]
    deflection_compensation: bool = False

    # [s] from the controller's sample to its torque acting on the motors (compute time and
    # bus). None: one plant step, the sensors' sample-and-hold (0 with ideal encoders on a
    # rigid truth). Otherwise at least that, a multiple of the plant step.
    latency: Optional[float] = None

    kind: ClassVar[str] = "osc"  # the name in summaries and diagram names

    def __post_init__(self):
        if self.latency is not None:
            CheckNonNegative("", "latency", self.latency)
        CheckPositive("", "period", self.period)
        CheckNonNegative("", "sensor_cutoff_hz", self.sensor_cutoff_hz)
        CheckRange("", "friction_compensation_scale", self.friction_compensation_scale,
                   0.0, 1.0)
        CheckNonNegative("", "velocity_cutoff_hz", self.velocity_cutoff_hz)
        CheckChoice("", "friction_velocity", self.friction_velocity, ["measured", "trajectory"])



def DeclareTaskReferencePorts(system: LeafSystem) -> dict:
    """Declares the task-reference input ports (same names as the reference source)."""
    return {name: system.DeclareVectorInputPort(name=name, size=size)
            for name, size in REFERENCE_PORTS}


def ReadTaskReferences(ports: dict, context) -> TaskReferences:
    return TaskReferences(**{name: ports[name].Eval(context) for name, _ in REFERENCE_PORTS})


# The operator's input an OSC may read (`viewing/live_controls.py`); optional.
STIFFNESS_SCALE_PORT = "motion_stiffness_scale"


def DeclareStiffnessScalePort(system: LeafSystem):
    """The optional `motion_stiffness_scale` input s (1, [-])."""
    return system.DeclareVectorInputPort(name=STIFFNESS_SCALE_PORT, size=1)


def ReadStiffnessScale(port, context) -> float:
    """s on the port, 1 when it is unconnected; refused unless finite and > 0."""
    if not port.HasValue(context):
        return 1.0
    s = float(EvalFinite(port, context, STIFFNESS_SCALE_PORT)[0])
    if not s > 0.0:
        raise ValueError(f"{STIFFNESS_SCALE_PORT}: {s} must be > 0")
    return s


class StiffnessScaledGains:
    """The compiled ticks' gain array G (`osc_kernel.GAINS` rows) under the stiffness scale
    s: called with s, returns G itself at s = 1 (no copy: the default path), else a copy with
    K_mp ← s K_mp and K_md ← √s K_md (`osc_law`), cached while s stays the same."""

    _KP = osc_kernel.GAINS.index("kp_motion")
    _KD = osc_kernel.GAINS.index("kd_motion")

    def __init__(self, G: np.ndarray):
        self._G = G
        self._s = None
        self._G_s = G

    def __call__(self, s: float) -> np.ndarray:
        if s == 1.0:
            return self._G
        if s != self._s:
            G_s = self._G.copy()
            G_s[self._KP] *= s
            G_s[self._KD] *= np.sqrt(s)
            self._s, self._G_s = s, G_s
        return self._G_s


class OperationalSpaceController(LeafSystem):
    """The conventional OSC (module docstring)."""

    def __init__(self, config: Osc, model: IdentifiedModel,
                 friction_estimate: FrictionEstimateConfig):
        super().__init__()
        self._T = config.period
        self._law = OscLaw(config.gains, model, config.period)
        Fc, sigma2, width = FrictionEstimateArrays(friction_estimate)
        s_f = config.friction_compensation_scale
        self._fric_arrays = (s_f * Fc, s_f * sigma2, width)
        self._use_friction = config.friction_compensation and friction_estimate.enabled
        self._fric_trajectory = config.friction_velocity == "trajectory"
        self._tau_max = model.effort_limit
        self._alpha = (LowPassCoefficient(config.sensor_cutoff_hz, config.period)
                       if config.sensor_cutoff_hz > 0 else 0.0)
        self._alpha_v = (LowPassCoefficient(config.velocity_cutoff_hz, config.period)
                         if config.velocity_cutoff_hz > 0 else 0.0)
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._F_port = self.DeclareVectorInputPort(name="measured_wrench", size=6)
        self._ref_ports = DeclareTaskReferencePorts(self)
        self._scale_port = DeclareStiffnessScalePort(self)
        # Discrete state [∫ (6); F_s filtered (6); τ (7); ṽ filtered (7)]
        self._state = DeclareSampledTorque(self, size=12 + 2 * N, tau=slice(12, 12 + N),
                                           period=self._T, update=self._Update)
        self._refs = tuple(self._ref_ports[name] for name, _ in REFERENCE_PORTS)
        self._G, self._S = self._law.KernelArrays(sensor_alpha=self._alpha)
        self._scaled = StiffnessScaledGains(self._G)
        self._friction = (np.array([self._fric_arrays[0], self._fric_arrays[1],
                                    np.full(N, self._fric_arrays[2])])
                          if self._use_friction else np.zeros((0, N)))
        self._model = model
        self.use_compiled_tick(True)
        if self._kernel is not None:  # load the compiled tick now (build time), not mid-run
            zero6, eye6, x0 = np.zeros(6), np.eye(6), np.zeros(2 * N)
            self._kernel(*model.EvaluateRaw(x0), x0, x0[N:], zero6, np.zeros(7), zero6, zero6,
                         zero6, zero6, x0, eye6, eye6, self._G, self._S, self._friction,
                         self._fric_trajectory, self._tau_max, np.zeros(12 + 2 * N))

    def use_compiled_tick(self, enabled: bool) -> None:
        """The compiled tick (`osc_kernel.ConventionalTick`, the default with numba) or the
        NumPy laws (the tests' reference)."""
        self._kernel = CompiledConventionalTick if enabled else None

    # τ_k = clamp(Jᵀ F + N (τ_null + ĝ) + τ̂_f(ṽ))   (16), F from (8–12)
    def _Update(self, context, discrete_state):
        if self._kernel is None:
            return self._UpdateNumPy(context, discrete_state)
        x = self._x_port.Eval(context)
        CheckFinite("measured_state", x, context.get_time())  # before the model sees it
        F_raw = self._F_port.Eval(context)
        s = discrete_state.get_mutable_value(self._state)  # the current values, in place
        if self._alpha_v:
            # the law's velocity, low-passed: v_f⁺ = α_v v_f + (1 − α_v) ṽ
            v_law = self._alpha_v * s[12 + N:] + (1.0 - self._alpha_v) * x[N:]
            x_law = np.concatenate([x[:N], v_law])
        else:
            v_law, x_law = x[N:], x
        pose, velocity, acceleration, force, flags, frame, null = (
            port.Eval(context) for port in self._refs)
        Omega, Omega_bar = self._law.Selection(flags, frame)
        # the operator's stiffness scale s: K_mp ← s K_mp, K_md ← √s K_md (G itself at s = 1)
        G = self._scaled(ReadStiffnessScale(self._scale_port, context))
        code = self._kernel(*self._model.EvaluateRaw(x_law), x, v_law, F_raw, pose, velocity,
                            acceleration, force, flags, null, Omega, Omega_bar, G,
                            self._S, self._friction, self._fric_trajectory, self._tau_max, s)
        if code:
            RaiseTickError(code, context, x, F_raw)

    def _UpdateNumPy(self, context, discrete_state):
        x = EvalFinite(self._x_port, context, "measured_state")
        F_raw = EvalFinite(self._F_port, context, "measured_wrench")
        s = context.get_discrete_state(self._state).get_value()
        F_s = self._alpha * s[6:12] + (1.0 - self._alpha) * F_raw
        q, v = x[:N], x[N:]
        # the law's velocity, optionally low-passed: v_f⁺ = α_v v_f + (1 − α_v) ṽ
        v_law = self._alpha_v * s[12 + N:] + (1.0 - self._alpha_v) * v if self._alpha_v else v
        refs = ReadTaskReferences(self._ref_ports, context)
        tick = self._law.Tick(q, v_law, F_s, refs, s[:6],
                              ReadStiffnessScale(self._scale_port, context))
        tau = tick.tau
        if self._use_friction:
            # τ̂_f at ṽ (eq 16), or at q̇_traj = J̄ (I − Ω̄) ẋ_d
            v_f = v if not self._fric_trajectory else tick.terms.J_bar @ (
                refs.velocity_desired - tick.Omega_bar @ refs.velocity_desired)
            tau = tau + ViscousCoulomb(v_f, *self._fric_arrays)
        tau = np.minimum(np.maximum(tau, -self._tau_max), self._tau_max)
        out = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        out[:6] = tick.integral
        out[6:12] = F_s
        out[12:12 + N] = tau
        out[12 + N:] = v_law


def RaiseTickError(code: int, context, x: np.ndarray, F_raw: np.ndarray) -> None:
    """The NumPy path's exception for a compiled OSC tick's error code (`osc_kernel`)."""
    t = context.get_time()
    if code == osc_kernel.STATE_NOT_FINITE:
        CheckFinite("measured_state", x, t)
    if code == osc_kernel.WRENCH_NOT_FINITE:
        CheckFinite("measured_wrench", F_raw, t)
    raise ValueError(osc_kernel.ERRORS.get(code, f"OSC tick error {code}"))


def MakeOsc(config: Osc, model: IdentifiedModel, friction_estimate: FrictionEstimateConfig,
            drive_estimate=None):
    """The conventional OSC system; with `deflection_compensation` a Diagram of it behind a
    `LinkStateEstimator` (q̂ instead of θ̃), with the same port names."""
    from pa10_drake.control.link_estimate import MakeLinkEstimator

    controller = OperationalSpaceController(config, model, friction_estimate)
    link_estimator = MakeLinkEstimator(config.deflection_compensation, model, drive_estimate)
    if link_estimator is None:
        return controller
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    osc = builder.AddNamedSystem("osc", controller)
    estimator = builder.AddNamedSystem("link_estimate", link_estimator)
    builder.ExportInput(estimator.GetInputPort("measured_state"), "measured_state")
    builder.ExportInput(osc.GetInputPort("measured_wrench"), "measured_wrench")
    builder.ConnectInput("measured_wrench", estimator.GetInputPort("measured_wrench"))
    builder.Connect(estimator.GetOutputPort("link_state"), osc.GetInputPort("measured_state"))
    for i in range(osc.num_input_ports()):
        port = osc.get_input_port(i)
        if port.get_name() not in ("measured_state", "measured_wrench"):
            builder.ExportInput(port, port.get_name())
    for i in range(osc.num_output_ports()):
        builder.ExportOutput(osc.get_output_port(i), osc.get_output_port(i).get_name())
    diagram = builder.Build()
    diagram.set_name("osc")
    return diagram
