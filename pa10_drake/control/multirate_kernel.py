"""The multi-rate OSC's inner tick compiled (numba): eqs (18)/(18'), (19), (21) of
`multirate_law` with the anti-windup of `sampled.SaturationAntiWindup`, as
`multirate_osc.InnerVelocityLoop._Update` runs them on the outer loop's held sample
(`multirate_osc.SAMPLE`). One call per inner tick, in place on the loop's state; the tests
compare it with the NumPy path to round-off (`tests/test_compiled_ticks.py`).

Parameters `P` (`PARAMS` rows, 7 each) and scalars `S` (`SCALARS`); the inner loop's state:
τ (7, held), ∫e (7) and `private` [q̈_ff (7); t_k seen; force active seen].
"""

from __future__ import annotations

import math

import numpy as np

N = 7
PARAMS = ("kp", "ki", "integral_limit", "collocated_kd", "collocated_ki", "coulomb",
          "viscous", "tau_max")
SCALARS = ("dt", "Dt", "interpolate", "friction_velocity", "reset_each_outer",
           "improved", "force_axis_inner_scale", "force_axis_integral_scale", "collocated",
           "feedforward_beta", "sign_width")
OK, STATE_NOT_FINITE = 0, 1
# S[3], where τ̂_f is evaluated: index in sampled.FRICTION_VELOCITIES
FRICTION_AT_REFERENCE, FRICTION_AT_MEASURED, FRICTION_AT_TRAJECTORY = 0.0, 1.0, 2.0
# Offsets in the held sample (multirate_osc.SAMPLE)
_T_K, _V, _QDD, _A, _BIAS, _SENSOR, _J, _P_F, _ACTIVE, _V_TRAJ = (
    1, 2, 9, 16, 65, 72, 79, 121, 170, 171)


def InnerTick(x, sample, F_raw, t, P, S, tau, integral, private):
    """One inner tick (module docstring); returns an error code."""
    total = 0.0
    for i in range(2 * N):
        total += x[i]
    if not math.isfinite(total):
        return STATE_NOT_FINITE
    dt, Dt = S[0], S[1]
    t_k = sample[_T_K]
    force_active = sample[_ACTIVE] > 0.5
    # Reference velocity: the model trajectory (interpolate) or its end value (hold) (21)
    elapsed = min(t - t_k, Dt) if S[2] > 0.5 else Dt
    v_d = np.empty(N)
    e = np.empty(N)
    for i in range(N):
        v_d[i] = sample[_V + i] + sample[_QDD + i] * elapsed
        e[i] = v_d[i] - x[N + i]
    reset = S[4] > 0.5 and t_k != private[N]
    e_int = e
    if S[5] > 0.5 and force_active:
        if private[N + 1] < 0.5:
            reset = True  # contact engagement: start the integral afresh
        # P on e_m + s·e_f, I on e_m + s_I·e_f with e_f = P_f e
        e_f = np.empty(N)
        for i in range(N):
            acc = 0.0
            for j in range(N):
                acc += sample[_P_F + N * i + j] * e[j]
            e_f[i] = acc
        e_P = np.empty(N)
        e_int = np.empty(N)
        for i in range(N):
            e_P[i] = e[i] - (1.0 - S[6]) * e_f[i]
            e_int[i] = e[i] - (1.0 - S[7]) * e_f[i]
        e = e_P
    beta = S[9]
    for i in range(N):
        # ∫⁺ = clamp(∫ + e δt, ±limit), not integrated into a saturated torque
        prev = 0.0 if reset else integral[i]
        tmax = P[7, i]
        winding = (tau[i] >= tmax and e_int[i] > 0.0) or (tau[i] <= -tmax and e_int[i] < 0.0)
        step = prev if winding else prev + e_int[i] * dt
        lim = P[2, i]
        integral[i] = min(max(step, -lim), lim)
        # q̈_ff⁺ = β q̈_ff + (1 − β) q̈ (β = 0: the held q̈ itself)
        if beta != 0.0:
            private[i] = beta * private[i] + (1.0 - beta) * sample[_QDD + i]
        else:
            private[i] = sample[_QDD + i]
    for i in range(N):
        # Jᵀ F_s: held, filtered outer value (improved) or the raw sensor at δt (paper)
        if S[5] > 0.5:
            sensor = sample[_SENSOR + i]
        else:
            sensor = 0.0
            for r in range(6):
                sensor += sample[_J + N * r + i] * F_raw[r]
        # τ̂_f = s_f (F̂c tanh(v/w) + σ̂2 v) at q̇_desired (reference), ṽ (measured) or
        # the trajectory's q̇_traj = J̄ (I − Ω̄) ẋ_d (held from the outer tick)
        if S[3] == FRICTION_AT_REFERENCE:
            v_f = v_d[i]
        elif S[3] == FRICTION_AT_MEASURED:
            v_f = x[N + i]
        else:
            v_f = sample[_V_TRAJ + i]
        tau_f = P[5, i] * math.tanh(v_f / S[10]) + P[6, i] * v_f
        Au = 0.0
        if S[8] > 0.5:
            # τ = Â q̈_ff + D e + D_I ∫e + Ĉ + Ĝ + s_f τ̂_fric + Jᵀ F_s   (18')
            for j in range(N):
                Au += sample[_A + N * i + j] * private[j]
            value = (Au + P[3, i] * e[i] + P[4, i] * integral[i] + sample[_BIAS + i] + tau_f
                     + sensor)
        else:
            # u = q̈_ff + K_P e + K_I ∫e (19);  τ = Â u + Ĉ + Ĝ + τ̂_fric + Jᵀ F_s   (18)
            for j in range(N):
                u_j = private[j] + P[0, j] * e[j] + P[1, j] * integral[j]
                Au += sample[_A + N * i + j] * u_j
            value = Au + sample[_BIAS + i] + tau_f + sensor
        tau[i] = min(max(value, -P[7, i]), P[7, i])
    private[N] = t_k
    private[N + 1] = 1.0 if force_active else 0.0
    return OK


try:  # the compiled kernel; the inner loop runs its NumPy path without numba
    import numba

    CompiledInnerTick = numba.njit(cache=True)(InnerTick)
except ImportError:  # pragma: no cover
    CompiledInnerTick = None
