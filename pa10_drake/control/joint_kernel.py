"""The joint-space controllers' ticks compiled (numba): the independent joint PID
(`joint_pid`) and the computed torque (`computed_torque`), each one call per tick in place on
the controller's state [∫e (7); τ (7)], with the anti-windup of
`sampled.SaturationAntiWindup`. The same arithmetic as the NumPy laws of those modules (the
tests compare them, `tests/test_compiled_ticks.py`), which run without numba.

Parameters `P` (rows K_p, K_i, K_d, ∫ limit, τ_max, F̂c, σ̂2, 7 each) and scalars `S`
[T, friction at q̇_d (1) or ṽ (0), sign width w].
"""

from __future__ import annotations

import math

import numpy as np

N = 7
OK, STATE_NOT_FINITE, DESIRED_NOT_FINITE = 0, 1, 2


def _Finite(x):
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i]
    return math.isfinite(s)


def _Integral(state, e, T, P):
    """∫⁺ = clamp(∫ + e T, ±limit), not integrated into a saturated torque (state[N:])."""
    for i in range(N):
        tau, tmax = state[N + i], P[4, i]
        winding = (tau >= tmax and e[i] > 0.0) or (tau <= -tmax and e[i] < 0.0)
        step = state[i] if winding else state[i] + e[i] * T
        state[i] = min(max(step, -P[3, i]), P[3, i])


def PidTick(x, xd, P, S, state):
    """τ = clamp(K_p e + K_i ∫⁺ + K_d ė, ±τ_max) (`joint_pid`)."""
    if not _Finite(x):
        return STATE_NOT_FINITE
    if not _Finite(xd):
        return DESIRED_NOT_FINITE
    e = np.empty(N)
    for i in range(N):
        e[i] = xd[i] - x[i]
    _Integral(state, e, S[0], P)
    for i in range(N):
        edot = xd[N + i] - x[N + i]
        tau = P[0, i] * e[i] + P[1, i] * state[i] + P[2, i] * edot
        state[N + i] = min(max(tau, -P[4, i]), P[4, i])
    return OK


def ComputedTorqueTick(A, C, tau_g, x, xd, a_d, P, S, state):
    """u = q̈_d + K_d ė + K_p e + K_i ∫⁺;  τ = clamp(Â u + Ĉ + ĝ + τ̂_f, ±τ_max)
    (`computed_torque`; ĝ = −tau_g, Drake's gravity force)."""
    if not _Finite(x):
        return STATE_NOT_FINITE
    e = np.empty(N)
    u = np.empty(N)
    for i in range(N):
        e[i] = xd[i] - x[i]
    _Integral(state, e, S[0], P)
    for i in range(N):
        u[i] = a_d[i] + P[2, i] * (xd[N + i] - x[N + i]) + P[0, i] * e[i] + P[1, i] * state[i]
    for i in range(N):
        Au = 0.0
        for j in range(N):
            Au += A[i, j] * u[j]
        v_f = xd[N + i] if S[1] > 0.5 else x[N + i]
        tau_f = P[5, i] * math.tanh(v_f / S[2]) + P[6, i] * v_f
        tau = Au + C[i] + (-tau_g[i]) + tau_f
        state[N + i] = min(max(tau, -P[4, i]), P[4, i])
    return OK


try:  # the compiled kernels; the controllers run their NumPy laws without numba
    import numba

    _Finite = numba.njit(cache=True)(_Finite)
    _Integral = numba.njit(cache=True)(_Integral)
    CompiledPidTick = numba.njit(cache=True)(PidTick)
    CompiledComputedTorqueTick = numba.njit(cache=True)(ComputedTorqueTick)
except ImportError:  # pragma: no cover
    CompiledPidTick = CompiledComputedTorqueTick = None
