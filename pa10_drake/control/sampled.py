"""Small pieces shared by the sampled controllers: the config fields every controller has,
the sensor checks, the anti-windup (compiled, `common/compiled.py`), the held torque."""

# No `from __future__ import annotations`: yaml_load_typed reads `ControllerFields`' types.
import enum
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pa10_drake.common.compiled import Compiled
from pa10_drake.common.config_check import CheckNonNegative
from pa10_drake.common.records import ChoiceNames


class FrictionVelocity(enum.IntEnum):
    """The joint velocity the friction feed-forward τ̂_f is evaluated at (a config's
    `friction_velocity`, by lower-case name): the velocity the controller commands (REFERENCE:
    q̇_d, free of encoder noise), the measured ṽ (MEASURED), or the trajectory's own
    q̇_traj = J̄ Ω ẋ_d (TRAJECTORY: motion directions only, zero while the arm holds or
    regulates a force, so encoder noise never toggles the estimate's sign there)."""

    REFERENCE = 0
    MEASURED = 1
    TRAJECTORY = 2


FRICTION_VELOCITIES = tuple(ChoiceNames(FrictionVelocity))


@dataclass
class ControllerFields:
    """The fields every controller config has (`controller: !Tag {...}`)."""

    # [s] from the controller's sample to its torque acting on the motors (compute time and
    # bus). None: one plant step, the sensors' sample-and-hold (0 with ideal encoders on a
    # rigid truth). Otherwise at least that, a multiple of the plant step.
    latency: Optional[float] = None

    def __post_init__(self):
        if self.latency is not None:
            CheckNonNegative("", "latency", self.latency)


class SensorFault(RuntimeError):
    """A controller input (sensor reading or reference) is NaN/Inf."""


def CheckFinite(name: str, x: np.ndarray, t: float) -> None:
    """Raises SensorFault naming the port, the entry and the time if x has NaN/Inf."""
    # Fast path: a sum is finite only if every entry is (NaN and ±Inf propagate).
    if math.isfinite(x.sum()):
        return
    if not np.isfinite(x).all():
        i = int(np.flatnonzero(~np.isfinite(x))[0])
        raise SensorFault(f"non-finite value {x[i]} in '{name}'[{i}] at t = {t:.4f} s")


@Compiled
def ConditionalIntegration(integral, increment, output, lower, upper, error):
    """Anti-windup by conditional integration: ∫⁺ = ∫ + increment, except where the output is
    at a limit and the error would drive it further into it (∫⁺ = ∫ there).

    Works on scalars (a 0-d array back) and arrays; `lower`/`upper` are the output's
    limits."""
    winding = ((output >= upper) & (error > 0.0)) | ((output <= lower) & (error < 0.0))
    return np.where(winding, integral, integral + increment)


@Compiled
def SaturationAntiWindup(integral, error, dt, tau, tau_max, limit):
    """The joint controllers' integral ∫e: conditional integration against the torque limits
    ±τ_max (judged on the last torque τ), then a clamp ∫⁺ = clamp(∫ + e·dt, ±limit)."""
    step = ConditionalIntegration(integral, error * dt, tau, -tau_max, tau_max, error)
    return np.minimum(np.maximum(step, -limit), limit)


def PiStep(e: float, u_ff: float, integral: float, kp: float, ki: float, T: float,
           u_min: float, u_max: float) -> tuple[float, float]:
    """A PI with feed-forward on the output: u = clamp(u_ff + k_p e + I, u_min, u_max) and
    I⁺ = I + k_i T e by conditional integration on the unclamped output (scalars).

    Returns:
        (u, I⁺).
    """
    u_raw = u_ff + kp * e + integral
    u = min(max(u_raw, u_min), u_max)
    return u, float(ConditionalIntegration(integral, ki * T * e, u_raw, u_min, u_max, e))


def DeclareSampledTorque(system, *, size: int, tau: slice, period: float, update,
                         state_port_name: str = "controller_state"):
    """One rate, one event, one state: declares the discrete state (``size`` entries), its
    periodic update at ``period``, the state output port, and the held torque output
    `actuation` = state[tau]. Returns the discrete-state index."""
    state = system.DeclareDiscreteState(size)
    system.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0, update=update)
    system.DeclareStateOutputPort(state_port_name, state)

    def CalcActuation(context, output):
        output.SetFromVector(context.get_discrete_state(state).get_value()[tau])

    system.DeclareVectorOutputPort(
        name="actuation", size=tau.stop - tau.start, calc=CalcActuation,
        prerequisites_of_calc={system.xd_ticket()},
    )
    return state
