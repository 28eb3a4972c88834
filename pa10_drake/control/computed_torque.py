"""Joint-space computed torque (CT) on the identified model (paper Fig 3c).

    e = q_d − q̃,  ė = q̇_d − ṽ
    u = q̈_d + K_d ė + K_p e + K_i ∫e
    τ = clamp(Â(q̃) u + Ĉ(q̃, ṽ) + ĝ(q̃) + τ̂_f(q̇_f), ±τ_max)

Â, Ĉ, ĝ come from `IdentifiedModel` (perturbed), τ̂_f from the viscous + Coulomb estimate,
evaluated at q̇_f = q̇_d (reference velocity, default: no noise amplification) or at ṽ.
Sampled at period T, torque held between samples.

.. pydrake_system::
    name: computed_torque
    input_ports:
    - measured_state ([q̃; ṽ], 14)
    - desired_state ([q_d; q̇_d], 14)
    - desired_acceleration (q̈_d, 7)
    output_ports:
    - actuation (τ, 7)
    - controller_state ([∫e (7); τ (7)])
"""


from dataclasses import dataclass, field
from typing import ClassVar, Optional

import numpy as np
from pydrake.systems.framework import LeafSystem

from pa10_drake.common.config_check import CheckChoice, CheckLength, CheckNonNegative, CheckPositive
from pa10_drake.control.joint_kernel import CompiledComputedTorqueTick
from pa10_drake.control.sampled import (
    FRICTION_VELOCITIES,
    DeclareSampledTorque,
    EvalFinite,
    SaturationAntiWindup,
)
from pa10_drake.model.friction_estimate import (
    FrictionEstimateArrays,
    FrictionEstimateConfig,
    ViscousCoulomb,
)
from pa10_drake.model.identified_model import IdentifiedModel

N = 7


@dataclass
class ComputedTorque:
    """`controller: !ComputedTorque {...}` — computed-torque gains: per joint the ideal loop
    is s³ + K_d s² + K_p s + K_i = 0, a triple pole at −40 rad/s (K_d = 3ω, K_p = 3ω²,
    K_i = ω³)."""

    period: float = 5e-4  # [s]
    kp: list[float] = field(default_factory=lambda: [4800.0] * N)  # [1/s²]
    kd: list[float] = field(default_factory=lambda: [120.0] * N)  # [1/s]
    ki: list[float] = field(default_factory=lambda: [64000.0] * N)  # [1/s³]
    integral_limit: list[float] = field(default_factory=lambda: [0.02] * N)  # [rad·s]
    # τ̂_f evaluated at the "reference" velocity q̇_d or the "measured" one ṽ (the same
    # meaning as in the multi-rate OSC's inner loop).
    friction_velocity: str = "reference"

    # [s] from the controller's sample to its torque acting on the motors (compute time and
    # bus). None: one plant step, the sensors' sample-and-hold (0 with ideal encoders on a
    # rigid truth). Otherwise at least that, a multiple of the plant step.
    latency: Optional[float] = None

    kind: ClassVar[str] = "computed_torque"  # the name in summaries and diagram names

    def __post_init__(self):
        if self.latency is not None:
            CheckNonNegative("", "latency", self.latency)
        CheckPositive("", "period", self.period)
        for name in ("kp", "kd", "ki", "integral_limit"):
            CheckLength("", name, getattr(self, name), N)
            CheckNonNegative("", name, getattr(self, name))
        CheckChoice("", "friction_velocity", self.friction_velocity,
                    FRICTION_VELOCITIES)


class ComputedTorqueController(LeafSystem):
    """Joint-space computed torque (module docstring)."""

    def __init__(
        self,
        config: ComputedTorque,
        model: IdentifiedModel,
        friction_estimate: FrictionEstimateConfig,
    ):
        super().__init__()
        self._T = config.period
        self._kp = np.asarray(config.kp, float)
        self._kd = np.asarray(config.kd, float)
        self._ki = np.asarray(config.ki, float)
        self._ilim = np.asarray(config.integral_limit, float)
        self._use_desired = config.friction_velocity == "reference"
        self._model = model
        self._fric_arrays = FrictionEstimateArrays(friction_estimate)
        self._tau_max = model.effort_limit
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._xd_port = self.DeclareVectorInputPort(name="desired_state", size=2 * N)
        self._a_port = self.DeclareVectorInputPort(name="desired_acceleration", size=N)
        # Discrete state [∫e (7); τ (7)], torque held between samples
        self._state = DeclareSampledTorque(self, size=2 * N, tau=slice(N, 2 * N),
                                           period=self._T, update=self._Update)
        Fc, sigma2, width = self._fric_arrays
        self._P = np.array([self._kp, self._ki, self._kd, self._ilim, self._tau_max, Fc,
                            sigma2])
        self._S = np.array([self._T, float(self._use_desired), width])
        self.use_compiled_tick(True)
        if self._kernel is not None:  # load the compiled tick now (build time), not mid-run
            x0 = np.zeros(2 * N)
            self._kernel(*model.JointDynamicsRaw(x0), x0, x0, np.zeros(N), self._P, self._S,
                         np.zeros(2 * N))

    def use_compiled_tick(self, enabled: bool) -> None:
        """The compiled tick (`joint_kernel.ComputedTorqueTick`, the default with numba) or
        the NumPy law (the tests' reference)."""
        self._kernel = CompiledComputedTorqueTick if enabled else None

    # u = q̈_d + K_d ė + K_p e + K_i ∫e;   τ = Â u + Ĉ + ĝ + τ̂_f
    def _Update(self, context, discrete_state):
        if self._kernel is not None:
            x = EvalFinite(self._x_port, context, "measured_state")  # before the model sees it
            self._kernel(*self._model.JointDynamicsRaw(x), x, self._xd_port.Eval(context),
                         self._a_port.Eval(context), self._P, self._S,
                         discrete_state.get_mutable_value(self._state))
            return
        x = EvalFinite(self._x_port, context, "measured_state")
        xd = self._xd_port.Eval(context)
        a_d = self._a_port.Eval(context)
        s = context.get_discrete_state(self._state).get_value()
        q, v = x[:N], x[N:]
        e = xd[:N] - q
        edot = xd[N:] - v
        integral = SaturationAntiWindup(s[:N], e, self._T, s[N:], self._tau_max, self._ilim)
        u = a_d + self._kd * edot + self._kp * e + self._ki * integral
        A, C, g = self._model.JointDynamics(q, v)
        tau_f = ViscousCoulomb(xd[N:] if self._use_desired else v, *self._fric_arrays)
        tau = np.clip(A @ u + C + g + tau_f, -self._tau_max, self._tau_max)
        discrete_state.set_value(self._state, np.concatenate([integral, tau]))
