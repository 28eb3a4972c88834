"""Independent joint control (IJC): a PID per joint, no model (paper Fig 3c baseline).

    e_k = q_d − q̃,  ė_k = q̇_d − ṽ
    ∫⁺  = clamp(∫ + e_k T, ±I_max)   (not integrated on a joint saturated in e's direction)
    τ_k = clamp(K_p e_k + K_i ∫⁺ + K_d ė_k, ±τ_max)

Sampled at period T; the torque is held between samples (state output).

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


from dataclasses import dataclass, field
from typing import ClassVar, Optional

import numpy as np
from pydrake.systems.framework import LeafSystem

from pa10_drake.common.config_check import CheckLength, CheckNonNegative, CheckPositive
from pa10_drake.control.joint_kernel import CompiledPidTick
from pa10_drake.control.sampled import (
    CheckFinite,
    DeclareSampledTorque,
    EvalFinite,
    SaturationAntiWindup,
)

N = 7


@dataclass
class JointPid:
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

    # [s] from the controller's sample to its torque acting on the motors (compute time and
    # bus). None: one plant step, the sensors' sample-and-hold (0 with ideal encoders on a
    # rigid truth). Otherwise at least that, a multiple of the plant step.
    latency: Optional[float] = None

    kind: ClassVar[str] = "joint_pid"  # the name in summaries and diagram names

    def __post_init__(self):
        if self.latency is not None:
            CheckNonNegative("", "latency", self.latency)
        CheckPositive("", "period", self.period)
        for name in ("kp", "ki", "kd", "integral_limit"):
            CheckLength("", name, getattr(self, name), N)
            CheckNonNegative("", name, getattr(self, name))


def PidTorque(e, edot, integral, kp, ki, kd, tau_max):
    """τ = clamp(K_p e + K_i ∫ + K_d ė, ±τ_max) (pure)."""
    return np.clip(kp * e + ki * integral + kd * edot, -tau_max, tau_max)


class JointPidController(LeafSystem):
    """Independent joint PID (module docstring)."""

    def __init__(self, config: JointPid, effort_limit: np.ndarray):
        super().__init__()
        self._T = config.period
        self._kp = np.asarray(config.kp, float)
        self._ki = np.asarray(config.ki, float)
        self._kd = np.asarray(config.kd, float)
        self._ilim = np.asarray(config.integral_limit, float)
        self._tau_max = np.asarray(effort_limit, float)
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._xd_port = self.DeclareVectorInputPort(name="desired_state", size=2 * N)
        self.DeclareVectorInputPort(name="desired_acceleration", size=N)
        # Discrete state [∫e (7); τ (7)], torque held between samples
        self._state = DeclareSampledTorque(self, size=2 * N, tau=slice(N, 2 * N),
                                           period=self._T, update=self._Update)
        self._P = np.array([self._kp, self._ki, self._kd, self._ilim, self._tau_max])
        self._S = np.array([self._T])
        self.use_compiled_tick(True)
        if self._kernel is not None:  # load the compiled tick now (build time), not mid-run
            self._kernel(np.zeros(2 * N), np.zeros(2 * N), self._P, self._S, np.zeros(2 * N))

    def use_compiled_tick(self, enabled: bool) -> None:
        """The compiled tick (`joint_kernel.PidTick`, the default with numba) or the NumPy
        law (the tests' reference)."""
        self._kernel = CompiledPidTick if enabled else None

    # ∫⁺ = clamp(∫ + e T);  τ = clamp(K_p e + K_i ∫⁺ + K_d ė)
    def _Update(self, context, discrete_state):
        if self._kernel is not None:
            x = self._x_port.Eval(context)
            xd = self._xd_port.Eval(context)
            if self._kernel(x, xd, self._P, self._S,
                            discrete_state.get_mutable_value(self._state)):
                CheckFinite("measured_state", x, context.get_time())
                CheckFinite("desired_state", xd, context.get_time())
            return
        x = EvalFinite(self._x_port, context, "measured_state")
        xd = EvalFinite(self._xd_port, context, "desired_state")
        s = context.get_discrete_state(self._state).get_value()
        e = xd[:N] - x[:N]
        edot = xd[N:] - x[N:]
        integral = SaturationAntiWindup(s[:N], e, self._T, s[N:], self._tau_max, self._ilim)
        tau = PidTorque(e, edot, integral, self._kp, self._ki, self._kd, self._tau_max)
        discrete_state.set_value(self._state, np.concatenate([integral, tau]))
