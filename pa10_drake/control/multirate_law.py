"""The multi-rate OSC's own laws (paper Section II.B, eqs 18–21), as pure functions.

Outer loop, once per outer period Δt, after the OSC torque τ_OSC of eqs (8–13):

    q̈ = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_sensor)                               (20)
    {q̇(t_k + τ), q(t_k + τ)} = {q̇ + q̈ τ, q + q̇ τ},  0 < τ ≤ Δt          (21, explicit Euler)

Only the velocity half of (21) is used: it is the inner loop's reference q̇_desired (held at
its end value τ = Δt, the paper's form, or followed along the period).

Inner loop, every δt (the first term of (19) is the desired *acceleration*, the q̈ of (20)):

    e     = q̇_desired − q̇
    u     = q̈_desired + K_P e + K_I ∫ e dt                                (19)
    τ_JSC = Â u + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_sensor                           (18)

Flexible drives (docs/multirate.md, "Flexible drives"): the inner feedback can be the
motor-collocated PI in torque units instead of Â (K_P e + K_I ∫e), and the feed-forward
acceleration low-passed (`FeedforwardLowPass`):

    τ_JSC = Â q̈_ff + D e + D_I ∫e dt + Ĉ + Ĝ + s_f τ̂_Fric + Jᵀ F_sensor        (18')

Force axes (docs/multirate.md): P_f = J̄ Ω̄ J maps a joint velocity to the part of it that
moves the tip along the force-controlled directions; the inner error there is scaled,
e_P = e − (1 − s) P_f e and e_I = e − (1 − s_I) P_f e, so the outer force PI owns those
axes (s_I = 0 by default).
"""

from __future__ import annotations

import numpy as np


def ModelAcceleration(A: np.ndarray, tau_osc: np.ndarray, bias: np.ndarray, J: np.ndarray,
                      F_sensor: np.ndarray) -> np.ndarray:
    """q̈ = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_sensor)   (20).

    Args:
        A: identified mass matrix Â (7×7).
        tau_osc: the OSC torque τ_OSC of eq (13) (7).
        bias: Ĉ + Ĝ, Coriolis/centrifugal plus gravity torque (7).
        J: tool-tip Jacobian (6×7).
        F_sensor: the wrench used for the sensor terms (6).
    """
    return np.linalg.solve(A, tau_osc - bias - J.T @ F_sensor)


def ModelVelocity(v: np.ndarray, qdd: np.ndarray, elapsed: float) -> np.ndarray:
    """q̇(t_k + τ) = q̇ + q̈ τ: the velocity half of the Euler step (21), the inner loop's
    reference q̇_desired (τ = Δt: held end value; τ = t − t_k: followed)."""
    return v + qdd * elapsed


def ForceAxisProjector(J_bar: np.ndarray, Omega_bar: np.ndarray, J: np.ndarray) -> np.ndarray:
    """P_f = J̄ Ω̄ J (7×7): the joint-velocity component that moves the tip along the
    force-controlled task directions."""
    return J_bar @ Omega_bar @ J


def SplitForceAxes(e: np.ndarray, P_f: np.ndarray, p_scale: float,
                   i_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(e_P, e_I): the inner velocity error for the proportional and the integral terms with
    its force-axis part e_f = P_f e scaled by s and s_I: e − (1 − s) e_f, e − (1 − s_I) e_f."""
    e_f = P_f @ e
    return e - (1.0 - p_scale) * e_f, e - (1.0 - i_scale) * e_f


def InnerAcceleration(qdd_desired: np.ndarray, e: np.ndarray, integral: np.ndarray,
                      K_P: np.ndarray, K_I: np.ndarray) -> np.ndarray:
    """u = q̈_desired + K_P (q̇_desired − q̇) + K_I ∫(q̇_desired − q̇) dt   (19)."""
    return qdd_desired + K_P * e + K_I * integral


def InnerTorque(A: np.ndarray, u: np.ndarray, bias: np.ndarray, tau_friction: np.ndarray,
                sensor_torque: np.ndarray) -> np.ndarray:
    """τ_JSC = Â u + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_sensor   (18); `sensor_torque` is Jᵀ F_sensor."""
    return A @ u + bias + tau_friction + sensor_torque


def CollocatedInnerTorque(A: np.ndarray, qdd_ff: np.ndarray, e: np.ndarray,
                          integral: np.ndarray, D: np.ndarray, D_I: np.ndarray,
                          bias: np.ndarray, tau_friction: np.ndarray,
                          sensor_torque: np.ndarray) -> np.ndarray:
    """τ_JSC = Â q̈_ff + D e + D_I ∫e + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_sensor   (18'): the feedback
    per joint on its own motor, gains in torque units (not scaled by Â, whose link inertia
    the motor does not feel above the drive's resonance)."""
    return A @ qdd_ff + D * e + D_I * integral + bias + tau_friction + sensor_torque


def FeedforwardLowPass(previous: np.ndarray, qdd: np.ndarray, alpha: float) -> np.ndarray:
    """q̈_ff⁺ = α q̈_ff + (1 − α) q̈ (α = 0: no filter): the outer loop's held acceleration,
    a staircase at 1/Δt, smoothed before it excites the drives' modes."""
    return alpha * previous + (1.0 - alpha) * qdd
