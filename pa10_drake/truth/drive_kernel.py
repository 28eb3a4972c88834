"""One plant step of the 7 drive units as a single compiled function (numba), the hot path of
`plant_rate.PlantRateTruth`. The same equations as `drive_unit.DriveUnitsModel.StepNumPy`
(the reference, used when numba is not installed), written as a loop over the joints; the
tests check that the two agree to round-off.

State, in three discrete-state groups updated in place (Drake hands the update the
current values): the private state (`LAYOUT`, 7 entries each unless noted): θ, θ̇, w, ẇ,
τ_a, τ_t, S (the spring torque at simultaneous angles), θ̃_prev, encoder count (1), then the
command delay line (7 × max(delay, 1)); the encoders' reading [θ̃; ṽ] (14; [θ; θ̇] with
ideal encoders); and τ_out (7), the plant's applied generalized force.
"""

from __future__ import annotations

import math

import numpy as np

N = 7
LAYOUT = ("theta", "theta_dot", "w", "w_dot", "tau_a", "tau_t", "spring", "enc_prev")
# Rows of the per-joint parameter matrix P (shape (len(PARAMS), 7))
PARAMS = ("J", "D", "d", "kt", "tau_max", "sigma0", "sigma1", "vd", "limit", "coulomb",
          "static_minus_coulomb", "vs", "delta", "viscous", "alpha", "c_load", "K1", "K2", "K3",
          "T1", "T2", "phi1", "phi2")
# Entries of the scalar vector S
SCALARS = ("h", "beta", "warm_c", "warm_v", "tau_th", "t0", "friction_on", "delay",
           "enc_ideal", "enc_every", "enc_T", "res", "enc_alpha")


def _Index(names):
    return {n: i for i, n in enumerate(names)}


P_INDEX, S_INDEX = _Index(PARAMS), _Index(SCALARS)


def _Spring(phi, K1, K2, K3, T1, T2, phi1, phi2):
    a = abs(phi)
    if a <= phi1:
        tau = K1 * a
    elif a <= phi2:
        tau = T1 + K2 * (a - phi1)
    else:
        tau = T2 + K3 * (a - phi2)
    return tau if phi >= 0.0 else -tau


def _Warmup(t, w, tau_th, t0):
    if w == 1.0:
        return 1.0
    return w + (1.0 - w) * math.exp(-(t0 + t) / tau_th)


def _Sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


def DriveStep(x, meas, tau_out, cmd, link, t_next, P, S, ripple_a, ripple_f, ripple_p):
    """One step of the drive units, in place on the private state `x`, the encoders' reading
    `meas` and τ_out (module docstring; the equations are `drive_unit`'s docstring).
    `link` = [q; q̇] after the plant's step, `t_next` = t + h."""
    h, beta = S[0], S[1]
    warm_c, warm_v, tau_th, t0 = S[2], S[3], S[4], S[5]
    friction_on = S[6] > 0.5
    delay = int(S[7])
    enc_ideal = S[8] > 0.5
    enc_every, enc_T, res, enc_alpha = S[9], S[10], S[11], S[12]
    base_delay = 8 * N + 1
    W_c = _Warmup(t_next, warm_c, tau_th, t0)
    W_v = _Warmup(t_next, warm_v, tau_th, t0)
    H = ripple_a.shape[0]
    count = x[8 * N] + 1.0
    sample = (not enc_ideal) and count >= enc_every
    for i in range(N):
        J, D, d, kt, tmax = P[0, i], P[1, i], P[2, i], P[3, i], P[4, i]
        sigma0, sigma1, vd, limit = P[5, i], P[6, i], P[7, i], P[8, i]
        q, v = link[i], link[N + i]
        # Command delay line (read before it is shifted in place)
        u = cmd[i]
        if delay > 0:
            u = x[base_delay + i]
            for k in range(delay - 1):
                x[base_delay + k * N + i] = x[base_delay + (k + 1) * N + i]
            x[base_delay + (delay - 1) * N + i] = cmd[i]
        # 1. Amplifier: τ_a⁺ = β τ_a + (1 − β) k_t sat(τ_c)
        u = min(max(u, -tmax), tmax)
        tau_a = beta * x[4 * N + i] + (1.0 - beta) * kt * u
        # 2. Motor step
        theta, theta_dot, w, w_dot = x[i], x[N + i], x[2 * N + i], x[3 * N + i]
        viscous = P[13, i] * W_v if friction_on else 0.0
        s1 = sigma1 * math.exp(-((theta_dot / vd) ** 2)) if friction_on else sigma1
        rhs = J * theta_dot + h * (tau_a - x[6 * N + i] + D * v)
        A = J + h * D + h * viscous
        F0 = sigma0 * (theta - w) - s1 * w_dot
        c = h * sigma0 + s1
        td = (rhs - h * F0) / (A + h * c)
        b = F0 + c * td
        if abs(b) > limit:
            b = limit if b > 0.0 else -limit
            td = (rhs - h * b) / A
        th = theta + h * td
        # 3. Spring at (θ⁺, q⁺), τ_out, τ_t
        spring = _Spring(th - q, P[16, i], P[17, i], P[18, i], P[19, i], P[20, i], P[21, i],
                         P[22, i])
        tau_t = spring + d * (td - v)
        x[i], x[N + i] = th, td
        x[4 * N + i] = tau_a
        tau_out[i] = spring + D * td
        x[5 * N + i] = tau_t
        x[6 * N + i] = spring
        # Bristle anchor for the next step (exact exponential plastic flow)
        if friction_on:
            g = P[9, i] + P[10, i] * math.exp(-(abs(td / P[11, i]) ** P[12, i]))
            g = g * W_c + P[15, i] * abs(tau_t)
            g = g * (1.0 + P[14, i] * _Sign(td))
            if H > 0:
                r = 1.0
                for k in range(H):
                    r += ripple_a[k, i] * math.sin(2.0 * math.pi * ripple_f[k] * th
                                                   + ripple_p[k, i])
                g = g * r
            a = sigma0 * abs(td) / max(g, 1e-12)
            z = th - w
            ah = a * h + 1e-300
            phi = -math.expm1(-ah)
            z_next = z * (1.0 - phi) + td * (h * phi / ah)
            x[3 * N + i] = td - (z_next - z) / h
            x[2 * N + i] = th + h * td - z_next
        else:
            x[2 * N + i], x[3 * N + i] = th, td
        # Encoders on the motors (ideal: the motor's own angle and speed)
        if enc_ideal:
            meas[i], meas[N + i] = th, td
        elif sample:
            enc = np.rint(th / res) * res if res > 0.0 else th
            prev = meas[i]
            meas[N + i] = enc_alpha * meas[N + i] + (1.0 - enc_alpha) * (enc - prev) / enc_T
            x[7 * N + i] = prev
            meas[i] = enc
    if not enc_ideal:
        x[8 * N] = 0.0 if sample else count


try:  # the compiled kernel; the drive units fall back to their NumPy step without numba
    import numba

    _Spring = numba.njit(cache=True)(_Spring)
    _Warmup = numba.njit(cache=True)(_Warmup)
    _Sign = numba.njit(cache=True)(_Sign)
    CompiledDriveStep = numba.njit(cache=True)(DriveStep)
except ImportError:  # pragma: no cover - numba is a dependency; this is the safety net
    CompiledDriveStep = None
