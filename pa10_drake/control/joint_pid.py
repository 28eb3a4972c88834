"""Independent joint control (IJC): a PID per joint, no model (paper Fig 3c baseline).

    e_k = q_d − q̃,  ė_k = q̇_d − ṽ
    ∫⁺  = clamp(∫ + e_k T, ±I_max)   (not integrated on a joint saturated in e's direction)
    τ_k = clamp(K_p e_k + K_i ∫⁺ + K_d ė_k, ±τ_max)

Sampled at period T; the torque is held between samples (state output). The tick is one
compiled call (`PidTick`).

.. pydrake_system::
    name: joint_pid
    input_ports:
    - measured_state ([q̃; ṽ], 14)
    - desired_state ([q_d; q̇_d], 14)
    - desired_acceleration (q̈_d, 7; unused)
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
from pa10_drake.common.config_check import CheckLength, CheckNonNegative, CheckPositive
from pa10_drake.common.records import Layout, MakeRecord, RecordType, Size
from pa10_drake.control.sampled import (
    CheckFinite,
    ControllerFields,
    DeclareSampledTorque,
    SaturationAntiWindup,
)

N = 7


@dataclass
class JointPid(ControllerFields):
    """`controller: !JointPid {...}` — gains of the independent joint PID, tuned by hand on
    the Fig 3c trajectory under the default truth: raised until the wrist joints started to
    ring (RMS 11.8 mrad with half these gains, 4.6 mrad with these)."""

    period: float = 5e-4  # [s]
    kp: list[float] = field(  # [N·m/rad]
        default_factory=lambda: [8000.0, 8000.0, 3000.0, 3000.0, 400.0, 400.0, 150.0]
    )
    ki: list[float] = field(  # [N·m/(rad·s)]
        default_factory=lambda: [16000.0, 16000.0, 6000.0, 6000.0, 800.0, 800.0, 300.0]
    )
    kd: list[float] = field(  # [N·m·s/rad]
        default_factory=lambda: [250.0, 250.0, 90.0, 90.0, 8.0, 8.0, 3.0]
    )
    integral_limit: list[float] = field(  # [rad·s]
        default_factory=lambda: [0.05] * N
    )

    kind: ClassVar[str] = "joint_pid"  # the name in summaries and diagram names

    def __post_init__(self):
        super().__post_init__()
        CheckPositive("", "period", self.period)
        for name in ("kp", "ki", "kd", "integral_limit"):
            CheckLength("", name, getattr(self, name), N)
            CheckNonNegative("", name, getattr(self, name))


# The tick's parameters: every `JointPid` field under its own name, and the effort limits
PARAMS = RecordType(JointPid, extra=(("tau_max", (N,)),))
# The discrete state (and `controller_state`) of both joint-space controllers
STATE = Layout("JointState", (("integral", N), ("tau", N)))


@Compiled
def PidTorque(e, edot, integral, kp, ki, kd, tau_max):
    """τ = clamp(K_p e + K_i ∫ + K_d ė, ±τ_max) (pure)."""
    # τ = clamp(K_p e + K_i ∫ + K_d ė, ±τ_max)
    return np.minimum(np.maximum(kp * e + ki * integral + kd * edot, -tau_max), tau_max)


# Why a joint tick refused its inputs (0: it did not): the port whose value is not finite
STATE_NOT_FINITE, DESIRED_NOT_FINITE = 1, 2


@Compiled
def PidTick(params, x, xd, state):
    """∫⁺ = clamp(∫ + e T) (not into a saturated torque);  τ = clamp(K_p e + K_i ∫⁺ + K_d ė),
    in place on `state` (`STATE`). Returns 0, or the code of a non-finite input."""
    if not math.isfinite(x.sum()):
        return STATE_NOT_FINITE
    if not math.isfinite(xd.sum()):
        return DESIRED_NOT_FINITE
    p = params[0]
    # e = q_d − q̃,  ė = q̇_d − ṽ
    e, edot = xd[:N] - x[:N], xd[N:] - x[N:]
    integral = SaturationAntiWindup(state[STATE.integral], e, p.period, state[STATE.tau],
                                    p.tau_max, p.integral_limit)
    state[STATE.tau] = PidTorque(e, edot, integral, p.kp, p.ki, p.kd, p.tau_max)
    state[STATE.integral] = integral
    return 0


class JointPidController(LeafSystem):
    """Independent joint PID (module docstring)."""

    def __init__(self, config: JointPid, effort_limit: np.ndarray):
        super().__init__()
        self._params = MakeRecord(PARAMS, config, tau_max=effort_limit)
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._xd_port = self.DeclareVectorInputPort(name="desired_state", size=2 * N)
        self.DeclareVectorInputPort(name="desired_acceleration", size=N)
        # Discrete state [∫e (7); τ (7)], torque held between samples
        self._state = DeclareSampledTorque(self, size=Size(STATE), tau=STATE.tau,
                                           period=config.period, update=self._Update)
        # The compiled tick, loaded now (build time), not in the run's first step
        self._compiled = Bound(PidTick, self._params, np.zeros(2 * N), np.zeros(2 * N),
                               np.zeros(Size(STATE)))
        self.use_compiled_tick(True)

    def use_compiled_tick(self, enabled: bool) -> None:
        """`PidTick` compiled (the default) or its `py_func`, the same source uncompiled."""
        self._tick = self._compiled if enabled else PidTick.py_func

    # ∫⁺ = clamp(∫ + e T);  τ = clamp(K_p e + K_i ∫⁺ + K_d ė)
    def _Update(self, context, discrete_state):
        x, xd = self._x_port.Eval(context), self._xd_port.Eval(context)
        if self._tick(self._params, x, xd, discrete_state.get_mutable_value(self._state)):
            CheckFinite("measured_state", x, context.get_time())
            CheckFinite("desired_state", xd, context.get_time())
