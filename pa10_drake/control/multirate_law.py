"""The multi-rate OSC's own laws (paper Section II.B, eqs 18–21) and its two ticks, compiled
(`common/compiled.py`).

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

The ticks (`OuterTick`, `InnerTick`) are what `multirate_osc`'s systems call, one compiled
call each; they read the controller's parameter record (`MultirateOsc`'s fields by name, see
`multirate_osc.OuterParams`, `InnerParams`) and work in place on the systems' discrete states,
whose layouts are declared here (`SAMPLE`, `INNER_STATE`).
"""

from __future__ import annotations

import enum
import math

import numpy as np

from pa10_drake.common.compiled import Compiled
from pa10_drake.common.records import Layout, Size
from pa10_drake.control import osc_law
from pa10_drake.control.sampled import FrictionVelocity, SaturationAntiWindup
from pa10_drake.model import rigid_body
from pa10_drake.model.friction_estimate import ViscousCoulomb

N = 7


class ReferenceMode(enum.IntEnum):
    """The inner loop's reference over an outer period (`reference_mode`): HOLD the end value
    q̇_d = q̇ + q̈ Δt (the paper), or INTERPOLATE q̇_d(t) = q̇ + q̈ (t − t_k)."""

    HOLD = 0
    INTERPOLATE = 1


class IntegralPolicy(enum.IntEnum):
    """∫(q̇_d − q̇) across outer periods (`integral_policy`): CARRY (the paper) or RESET at
    each new outer sample."""

    CARRY = 0
    RESET = 1


# The outer loop's state: the sample it holds for the inner loop (the inner loop's one input
# from it, the whole vector) and its own integrator states
SAMPLE = Layout("OuterSample", (
    ("sampled", 1),  # 1 from the first outer sample on
    ("t_k", 1),  # [s] time of the sample
    ("v", N),  # q̇ at t_k [rad/s]
    ("qdd", N),  # q̈ of eq 20 [rad/s²]: slope of q̇_desired and feed-forward
    ("A", N * N),  # Â(q) (row-major)
    ("bias", N),  # Ĉ + Ĝ [N·m]
    ("sensor_torque", N),  # Jᵀ F_s with the held (filtered) F_s [N·m]
    ("J", 6 * N),  # tool-tip Jacobian (row-major), for the plain paper law's raw Jᵀ F_s
    ("P_f", N * N),  # J̄ Ω̄ J (row-major), zero without force control
    ("force_active", 1),  # 1 when a task direction is force controlled
    ("v_traj", N),  # q̇_traj = J̄ Ω ẋ_d, the trajectory's joint velocity [rad/s]
    ("integral", 6),  # the outer loop's own: ∫(F_d − F_s) of eq (12)
    ("F_s", 6),  # and the filtered F_s
))
SAMPLE_SIZE = Size(SAMPLE)
# The inner loop's state besides its held torque: ∫e, q̈_ff, what it last saw of the outer loop
INNER_STATE = Layout("InnerState", (("integral", N), ("qdd_ff", N), ("t_k_seen", 1),
                                    ("force_active_seen", 1)))


@Compiled
def ModelAcceleration(A, tau_osc, bias, J, F_sensor):
    """q̈ = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_sensor)   (20).

    Args:
        A: identified mass matrix Â (7×7).
        tau_osc: the OSC torque τ_OSC of eq (13) (7).
        bias: Ĉ + Ĝ, Coriolis/centrifugal plus gravity torque (7).
        J: tool-tip Jacobian (6×7).
        F_sensor: the wrench used for the sensor terms (6).
    """
    # q̈ = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_sensor)   (20)
    return np.linalg.solve(A, tau_osc - bias - J.T @ F_sensor)


@Compiled
def ModelVelocity(v, qdd, elapsed):
    """q̇(t_k + τ) = q̇ + q̈ τ: the velocity half of the Euler step (21), the inner loop's
    reference q̇_desired (τ = Δt: held end value; τ = t − t_k: followed)."""
    # q̇(t_k + τ) = q̇ + q̈ τ   (21)
    return v + qdd * elapsed


@Compiled
def ForceAxisProjector(J_bar, Omega_bar, J):
    """P_f = J̄ Ω̄ J (7×7): the joint-velocity component that moves the tip along the
    force-controlled task directions."""
    return J_bar @ Omega_bar @ J


@Compiled
def SplitForceAxes(e, P_f, p_scale, i_scale):
    """(e_P, e_I): the inner velocity error for the proportional and the integral terms with
    its force-axis part e_f = P_f e scaled by s and s_I: e − (1 − s) e_f, e − (1 − s_I) e_f."""
    e_f = P_f @ e
    return e - (1.0 - p_scale) * e_f, e - (1.0 - i_scale) * e_f


@Compiled
def InnerAcceleration(qdd_desired, e, integral, K_P, K_I):
    """u = q̈_desired + K_P (q̇_desired − q̇) + K_I ∫(q̇_desired − q̇) dt   (19)."""
    # u = q̈_desired + K_P e + K_I ∫e   (19)
    return qdd_desired + K_P * e + K_I * integral


@Compiled
def InnerTorque(A, u, bias, tau_friction, sensor_torque):
    """τ_JSC = Â u + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_sensor   (18); `sensor_torque` is Jᵀ F_sensor."""
    # τ_JSC = Â u + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_sensor   (18)
    return A @ u + bias + tau_friction + sensor_torque


@Compiled
def CollocatedInnerTorque(A, qdd_ff, e, integral, D, D_I, bias, tau_friction, sensor_torque):
    """τ_JSC = Â q̈_ff + D e + D_I ∫e + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_sensor   (18'): the feedback
    per joint on its own motor, gains in torque units (not scaled by Â, whose link inertia
    the motor does not feel above the drive's resonance)."""
    # τ_JSC = Â q̈_ff + D e + D_I ∫e + Ĉ + Ĝ + τ̂_Fric + Jᵀ F_sensor   (18')
    return A @ qdd_ff + D * e + D_I * integral + bias + tau_friction + sensor_torque


@Compiled
def FeedforwardLowPass(previous, qdd, alpha):
    """q̈_ff⁺ = α q̈_ff + (1 − α) q̈ (α = 0: no filter): the outer loop's held acceleration,
    a staircase at 1/Δt, smoothed before it excites the drives' modes."""
    return alpha * previous + (1.0 - alpha) * qdd


# ----------------------------------------------------------------------------------------
# The outer tick


@Compiled
def OuterTick(params, chain, x, F_raw, task_reference, stiffness_scale, t, selection, sample):
    """The outer loop's tick (`multirate_osc.OuterOsc`, module docstring), in place on its
    state `sample` (`SAMPLE`):

        F_s = α F_s,prev + (1 − α) F_raw   (the improved force path's low-pass)
        τ_OSC of eqs 8–15 on q̂ (or q̃), then q̈ = Â⁻¹(τ_OSC − Ĉ − Ĝ − Jᵀ F_s) of eq 20

    Returns 0, or `osc_law.CheckInputs`' code (nothing done)."""
    code = osc_law.CheckInputs(x, F_raw, stiffness_scale)
    if code:
        return code
    p, chain = params[0], chain[0]
    # F_s⁺ = α F_s + (1 − α) F_raw (α = 0: the raw sensor)
    F_s = p.sensor_alpha * sample[SAMPLE.F_s] + (1.0 - p.sensor_alpha) * F_raw
    # The law's state: the link side q̂ (deflection compensation) or the encoders' q̃
    x_law = osc_law.LawState(chain, x, F_raw, p.link_estimate, p.curve)
    q, v = x_law[:N], x_law[N:]
    ref = osc_law.References(task_reference)
    Omega, Omega_bar = osc_law.Selection(selection, ref.force_selection, ref.task_frame)
    # τ_OSC of eqs 8–15 (`osc_law.Tick`)
    tick = osc_law.Tick(p.gains, p.outer_period, chain, q, v, F_s, ref,
                        sample[SAMPLE.integral], Omega, Omega_bar, stiffness_scale[0])
    mq = tick.model
    bias = mq.C + mq.g
    # q̈ = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_s) of eq 20 (`ModelAcceleration`)
    qdd = ModelAcceleration(mq.A, tick.tau, bias, mq.J, F_s)
    sample[SAMPLE.integral], sample[SAMPLE.F_s] = tick.integral, F_s
    _HoldSample(sample, t, v, qdd, mq, bias, F_s, tick, ref.velocity_desired)
    return 0


@Compiled
def _HoldSample(sample, t, v, qdd, mq, bias, F_s, tick, velocity_desired):
    """The outer sample the inner loop follows until the next one (`SAMPLE`)."""
    sample[SAMPLE.sampled], sample[SAMPLE.t_k] = 1.0, t
    sample[SAMPLE.v], sample[SAMPLE.qdd] = v, qdd
    sample[SAMPLE.A], sample[SAMPLE.bias] = mq.A.ravel(), bias
    sample[SAMPLE.sensor_torque], sample[SAMPLE.J] = mq.J.T @ F_s, mq.J.ravel()
    # Joint-velocity component along the force axes P_f = J̄ Ω̄ J
    sample[SAMPLE.P_f] = (ForceAxisProjector(tick.terms.J_bar, tick.Omega_bar, mq.J).ravel()
                          if tick.force_active else np.zeros(N * N))
    sample[SAMPLE.force_active] = 1.0 if tick.force_active else 0.0
    # q̇_traj = J̄ (I − Ω̄) ẋ_d: the trajectory's joint velocity along the motion axes
    sample[SAMPLE.v_traj] = osc_law.TrajectoryVelocity(tick.terms.J_bar, tick.Omega_bar,
                                                       velocity_desired)


# ----------------------------------------------------------------------------------------
# The inner tick


@Compiled
def InnerTick(params, chain, x, sample, F_raw, t, tau, state):
    """One inner tick (`multirate_osc.InnerVelocityLoop`, module docstring), in place on the
    held torque `tau` and `state` (`INNER_STATE`); `F_raw` is read only by the plain paper
    law's Jᵀ F_s. Before the first outer sample (the instant t = 0) it holds the arm,
    τ = Ĉ + Ĝ at the measured state. Returns 0, or `osc_law.STATE_NOT_FINITE`."""
    if not math.isfinite(x.sum()):
        return osc_law.STATE_NOT_FINITE
    p, chain = params[0], chain[0]
    q, v = x[:N], x[N:]
    if sample[SAMPLE.sampled] < 0.5:
        # Hold the arm: τ = Ĉ + Ĝ at the measured state
        _, C, g = rigid_body.JointDynamics(chain, q, v)
        tau[:] = np.minimum(np.maximum(C + g, -p.tau_max), p.tau_max)
        return 0
    t_k, force_active = sample[SAMPLE.t_k], sample[SAMPLE.force_active] > 0.5
    # Reference velocity of eq 21 (`ModelVelocity`): the model trajectory (interpolate) or
    # its end value (hold)
    elapsed = (min(t - t_k, p.outer_period) if p.reference_mode == ReferenceMode.INTERPOLATE
               else p.outer_period)
    v_d = ModelVelocity(sample[SAMPLE.v], sample[SAMPLE.qdd], elapsed)
    e = v_d - v
    integral = state[INNER_STATE.integral]
    if p.integral_policy == IntegralPolicy.RESET and t_k != state[INNER_STATE.t_k_seen]:
        integral = np.zeros(N)
    e_int = e
    if p.improved_force_path and force_active:
        if state[INNER_STATE.force_active_seen] < 0.5:
            integral = np.zeros(N)  # contact engagement: start the integral afresh
        # P on e_m + s·e_f, I on e_m + s_I·e_f (the outer force PI owns the force axes)
        e, e_int = SplitForceAxes(e, sample[SAMPLE.P_f].reshape((N, N)),
                                  p.force_axis_inner_scale, p.force_axis_integral_scale)
    # ∫⁺ = clamp(∫ + e δt, ±limit), not integrated into a saturated torque
    integral = SaturationAntiWindup(integral, e_int, p.inner_period, tau, p.tau_max,
                                    p.inner_integral_limit)
    # q̈_ff⁺ = β q̈_ff + (1 − β) q̈ (β = 0: the held q̈ itself)
    qdd = sample[SAMPLE.qdd]
    qdd_ff = (FeedforwardLowPass(state[INNER_STATE.qdd_ff], qdd, p.feedforward_beta)
              if p.feedforward_beta != 0.0 else qdd)
    tau[:] = _InnerTorque(p, sample, F_raw, v, v_d, e, integral, qdd_ff)
    state[INNER_STATE.integral], state[INNER_STATE.qdd_ff] = integral, qdd_ff
    state[INNER_STATE.t_k_seen] = t_k
    state[INNER_STATE.force_active_seen] = 1.0 if force_active else 0.0
    return 0


@Compiled
def _InnerTorque(p, sample, F_raw, v, v_d, e, integral, qdd_ff):
    """τ_JSC of (18) or (18'), clamped to ±τ_max, with its friction and sensor terms."""
    A, bias = sample[SAMPLE.A].reshape((N, N)), sample[SAMPLE.bias]
    # Jᵀ F_s: held, filtered outer value (improved) or the raw sensor at δt (paper)
    sensor_torque = (sample[SAMPLE.sensor_torque] if p.improved_force_path
                     else sample[SAMPLE.J].reshape((6, N)).T @ F_raw)
    # τ̂_f at q̇_desired (reference), ṽ (measured) or the trajectory's q̇_traj (held)
    if p.friction_velocity == FrictionVelocity.REFERENCE:
        v_f = v_d
    elif p.friction_velocity == FrictionVelocity.MEASURED:
        v_f = v
    else:
        v_f = sample[SAMPLE.v_traj]
    tau_f = ViscousCoulomb(v_f, p.coulomb, p.viscous, p.sign_width)
    if p.collocated:
        # τ of eq 18' (`CollocatedInnerTorque`)
        tau = CollocatedInnerTorque(A, qdd_ff, e, integral, p.collocated_kd, p.collocated_ki,
                                    bias, tau_f, sensor_torque)
    else:
        # u of eq 19 (`InnerAcceleration`)
        u = InnerAcceleration(qdd_ff, e, integral, p.inner_kp, p.inner_ki)
        # τ of eq 18 (`InnerTorque`)
        tau = InnerTorque(A, u, bias, tau_f, sensor_torque)
    return np.minimum(np.maximum(tau, -p.tau_max), p.tau_max)
