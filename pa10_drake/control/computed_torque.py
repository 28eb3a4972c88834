"""Joint-space computed torque (CT) on the identified model (paper Fig 3c).

    e = q_d − q̃,  ė = q̇_d − ṽ
    u = q̈_d + K_d ė + K_p e + K_i ∫e
    τ = clamp(Â(q̃) u + Ĉ(q̃, ṽ) + ĝ(q̃) + τ̂_f(q̇_f), ±τ_max)

Â, Ĉ, ĝ come from `IdentifiedModel` (perturbed), τ̂_f from the viscous + Coulomb estimate,
evaluated at q̇_f = q̇_d (reference velocity, default: no noise amplification) or at ṽ.
Sampled at period T, torque held between samples. The tick is one compiled call
(`ComputedTorqueTick`), the model the identified arm's compiled rigid-body model.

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


import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from pydrake.systems.framework import LeafSystem

from pa10_drake.common.compiled import Bound, Compiled
from pa10_drake.common.config_check import CheckChoice, CheckLength, CheckNonNegative, CheckPositive
from pa10_drake.common.records import MakeRecord, RecordType, Size
from pa10_drake.control.joint_pid import STATE, STATE_NOT_FINITE
from pa10_drake.control.sampled import (
    FRICTION_VELOCITIES,
    CheckFinite,
    ControllerFields,
    DeclareSampledTorque,
    FrictionVelocity,
    SaturationAntiWindup,
)
from pa10_drake.model import rigid_body
from pa10_drake.model.friction_estimate import (
    FrictionEstimateArrays,
    FrictionEstimateConfig,
    ViscousCoulomb,
)
from pa10_drake.model.identified_model import IdentifiedModel

N = 7


@dataclass
class ComputedTorque(ControllerFields):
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

    kind: ClassVar[str] = "computed_torque"  # the name in summaries and diagram names
    # The string field's choices (`common/records.py`)
    CHOICES: ClassVar[dict] = {"friction_velocity": FrictionVelocity}

    def __post_init__(self):
        super().__post_init__()
        CheckPositive("", "period", self.period)
        for name in ("kp", "kd", "ki", "integral_limit"):
            CheckLength("", name, getattr(self, name), N)
            CheckNonNegative("", name, getattr(self, name))
        CheckChoice("", "friction_velocity", self.friction_velocity,
                    FRICTION_VELOCITIES)


# The tick's parameters: every `ComputedTorque` field under its own name, the friction
# estimate and the effort limits
PARAMS = RecordType(ComputedTorque, extra=(
    ("coulomb", (N,)), ("viscous", (N,)), ("sign_width", ()),  # τ̂_f's F̂c, σ̂2, w
    ("tau_max", (N,)),  # [N·m] effort limits
))


@Compiled
def ComputedTorqueTick(params, chain, x, xd, a_d, state):
    """u = q̈_d + K_d ė + K_p e + K_i ∫e;  τ = clamp(Â u + Ĉ + ĝ + τ̂_f, ±τ_max), in place on
    `state` (`joint_pid.STATE`). Returns 0, or `joint_pid.STATE_NOT_FINITE`."""
    if not math.isfinite(x.sum()):
        return STATE_NOT_FINITE  # before the model sees it
    p, chain = params[0], chain[0]
    q, v = x[:N], x[N:]
    # e = q_d − q̃,  ė = q̇_d − ṽ
    e, edot = xd[:N] - q, xd[N:] - v
    integral = SaturationAntiWindup(state[STATE.integral], e, p.period, state[STATE.tau],
                                    p.tau_max, p.integral_limit)
    # u = q̈_d + K_d ė + K_p e + K_i ∫e
    u = a_d + p.kd * edot + p.kp * e + p.ki * integral
    A, C, g = rigid_body.JointDynamics(chain, q, v)
    # τ̂_f at q̇_d (reference) or ṽ (measured)
    v_f = xd[N:] if p.friction_velocity == FrictionVelocity.REFERENCE else v
    tau_f = ViscousCoulomb(v_f, p.coulomb, p.viscous, p.sign_width)
    # τ = clamp(Â u + Ĉ + ĝ + τ̂_f, ±τ_max)
    state[STATE.tau] = np.minimum(np.maximum(A @ u + C + g + tau_f, -p.tau_max), p.tau_max)
    state[STATE.integral] = integral
    return 0


class ComputedTorqueController(LeafSystem):
    """Joint-space computed torque (module docstring)."""

    def __init__(
        self,
        config: ComputedTorque,
        model: IdentifiedModel,
        friction_estimate: FrictionEstimateConfig,
    ):
        super().__init__()
        Fc, sigma2, width = FrictionEstimateArrays(friction_estimate)
        self._params = MakeRecord(PARAMS, config, coulomb=Fc, viscous=sigma2,
                                  sign_width=width, tau_max=model.effort_limit)
        self._chain = model.chain
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._xd_port = self.DeclareVectorInputPort(name="desired_state", size=2 * N)
        self._a_port = self.DeclareVectorInputPort(name="desired_acceleration", size=N)
        # Discrete state [∫e (7); τ (7)], torque held between samples
        self._state = DeclareSampledTorque(self, size=Size(STATE), tau=STATE.tau,
                                           period=config.period, update=self._Update)
        # The compiled tick, loaded now (build time), not in the run's first step
        self._compiled = Bound(ComputedTorqueTick, self._params, self._chain, np.zeros(2 * N),
                               np.zeros(2 * N), np.zeros(N), np.zeros(Size(STATE)))
        self.use_compiled_tick(True)

    def use_compiled_tick(self, enabled: bool) -> None:
        """`ComputedTorqueTick` compiled (the default) or its `py_func`."""
        self._tick = self._compiled if enabled else ComputedTorqueTick.py_func

    # u = q̈_d + K_d ė + K_p e + K_i ∫e;   τ = Â u + Ĉ + ĝ + τ̂_f
    def _Update(self, context, discrete_state):
        x = self._x_port.Eval(context)
        if self._tick(self._params, self._chain, x, self._xd_port.Eval(context),
                      self._a_port.Eval(context), discrete_state.get_mutable_value(self._state)):
            CheckFinite("measured_state", x, context.get_time())
