"""The wrist F/T sensor's per-sample arithmetic compiled (numba), one call per sample
(`SensorSample`): the sensor's orientation R_WS(q) from the joint angles (`SensorRotation`,
the kinematic chain's fixed rotations and joint axes taken from the plant), the
weight-compensated weld wrench (`sensors.CompensatedToolWrench`), the 6-entry electronics
(`sensors.SensorElectronics.Next`) and the tare. The tests check R_WS against the plant's
body pose and the compiled sample against the NumPy path of `sensors.WristSensorModel`.

Sensor state `x` (`STATE`, then the drift; written in place): the filtered raw reading y (6),
the tare's running sum Σy (6), its sample count n (1), done (1), the offset ȳ (6), and the
bias drift b_d (6).

`SensorPose` adds the translations to `SensorRotation` (X_WS(q), for the tool tip's position
the contact-wrench truth takes its moment about).
"""

from __future__ import annotations

import numpy as np

# The sensor's private discrete state, in order (name, size)
STATE = (("y", 6), ("tare_sum", 6), ("tare_count", 1), ("tare_done", 1), ("offset", 6))


def ToolWrench(R, F_C, p_PS, p_PCm, weight):
    """The weight-compensated wrench the tool exerts, [f; n about the tip] in world
    (`sensors.CompensatedToolWrench` with the sensor-frame offsets precomputed).

    Args:
        R: R_WS (3×3); F_C: the weld reaction [n; f] in the sensor frame.
        p_PS, p_PCm: sensor origin and assembly COM from the tip, sensor frame; weight: m g.
    """
    # f = R f_pc + m g;  n = R n_pc + (R p_PS) × R f_pc + (R p_PCm) × m g
    x = np.zeros(6)
    f = np.zeros(3)
    n = np.zeros(3)
    a = np.zeros(3)
    b = np.zeros(3)
    for i in range(3):
        for k in range(3):
            f[i] += R[i, k] * F_C[3 + k]
            n[i] += R[i, k] * F_C[k]
            a[i] += R[i, k] * p_PS[k]
            b[i] += R[i, k] * p_PCm[k]
    x[0], x[1], x[2] = f[0] + weight[0], f[1] + weight[1], f[2] + weight[2]
    x[3] = n[0] + a[1] * f[2] - a[2] * f[1] + b[1] * weight[2] - b[2] * weight[1]
    x[4] = n[1] + a[2] * f[0] - a[0] * f[2] + b[2] * weight[0] - b[0] * weight[2]
    x[5] = n[2] + a[0] * f[1] - a[1] * f[0] + b[0] * weight[1] - b[1] * weight[0]
    return x


def SensorRotation(q, chain, chain_q, R):
    """R_WS(q) into R: the product from the world to the sensor body of each joint's
    R_PB = R_PF R_FM(q) R_MB (Drake's composition X_PB = X_PF X_FM X_MB), where
    `chain[j]` holds R_PF (rows 0–2), R_MB (rows 3–5) and the revolute axis â (row 6), and
    `chain_q[j]` the joint's angle index (−1: a weld, R_PB = R_PF fixed);
    R_FM = cos q I + (1 − cos q) â âᵀ + sin q [â]× (an angle-axis rotation)."""
    SensorPose(q, chain, chain_q, R, np.empty(3))  # the translations composed and dropped


def SensorPose(q, chain, chain_q, R, p):
    """X_WS(q) into (R, p): the rotations `SensorRotation` describes with the translations,
    X_PB = X_PF X_FM X_MB composed from the world (p_PB = p_PF + R_PF R_FM p_MB for a
    revolute joint, X_FM a pure rotation; a weld's fixed p_PB in row 7), where `chain[j]`
    also holds p_PF (row 7) and p_MB (row 8)."""
    for i in range(3):
        p[i] = 0.0
        for k in range(3):
            R[i, k] = 1.0 if i == k else 0.0
    R_FM = np.empty((3, 3))
    R_PB = np.empty((3, 3))
    p_PB = np.empty(3)
    tmp = np.empty((3, 3))
    out = np.empty((3, 3))
    for j in range(chain.shape[0]):
        if chain_q[j] >= 0:
            angle = q[chain_q[j]]
            c, s = np.cos(angle), np.sin(angle)
            a0, a1, a2 = chain[j, 6, 0], chain[j, 6, 1], chain[j, 6, 2]
            R_FM[0, 0] = (1.0 - c) * a0 * a0 + c
            R_FM[1, 1] = (1.0 - c) * a1 * a1 + c
            R_FM[2, 2] = (1.0 - c) * a2 * a2 + c
            R_FM[0, 1] = (1.0 - c) * a0 * a1 - s * a2
            R_FM[1, 0] = (1.0 - c) * a0 * a1 + s * a2
            R_FM[0, 2] = (1.0 - c) * a0 * a2 + s * a1
            R_FM[2, 0] = (1.0 - c) * a0 * a2 - s * a1
            R_FM[1, 2] = (1.0 - c) * a1 * a2 - s * a0
            R_FM[2, 1] = (1.0 - c) * a1 * a2 + s * a0
            for i in range(3):
                for k in range(3):
                    tmp[i, k] = (chain[j, i, 0] * R_FM[0, k] + chain[j, i, 1] * R_FM[1, k]
                                 + chain[j, i, 2] * R_FM[2, k])
            for i in range(3):
                for k in range(3):
                    R_PB[i, k] = (tmp[i, 0] * chain[j, 3, k] + tmp[i, 1] * chain[j, 4, k]
                                  + tmp[i, 2] * chain[j, 5, k])
            # p_PB = p_PF + (R_PF R_FM) p_MB
            for i in range(3):
                p_PB[i] = chain[j, 7, i] + (tmp[i, 0] * chain[j, 8, 0] + tmp[i, 1] * chain[j, 8, 1]
                                            + tmp[i, 2] * chain[j, 8, 2])
        else:
            for i in range(3):
                p_PB[i] = chain[j, 7, i]
                for k in range(3):
                    R_PB[i, k] = chain[j, i, k]
        # p_WB = p_WP + R_WP p_PB;  R_WB = R_WP R_PB
        for i in range(3):
            p[i] += R[i, 0] * p_PB[0] + R[i, 1] * p_PB[1] + R[i, 2] * p_PB[2]
        for i in range(3):
            for k in range(3):
                out[i, k] = R[i, 0] * R_PB[0, k] + R[i, 1] * R_PB[1, k] + R[i, 2] * R_PB[2, k]
        for i in range(3):
            for k in range(3):
                R[i, k] = out[i, k]


def TipPosition(q, chain, chain_q, p_SP, out):
    """p_WP(q) into `out`: the tool tip P (p_SP in the frame S at the chain's end) in world,
    p_WS + R_WS p_SP."""
    R = np.empty((3, 3))
    p = np.empty(3)
    SensorPose(q, chain, chain_q, R, p)
    for i in range(3):
        out[i] = p[i] + R[i, 0] * p_SP[0] + R[i, 1] * p_SP[1] + R[i, 2] * p_SP[2]


def TrueWrench(F_C, q, chain, chain_q, geometry):
    """The exact compensated wrench from the weld reaction F_C [n; f] (sensor frame) and the
    joint angles q (zero before the plant's first step, when F_C is all zero)."""
    if F_C[0] == 0.0 and F_C[1] == 0.0 and F_C[2] == 0.0 and F_C[3] == 0.0 \
            and F_C[4] == 0.0 and F_C[5] == 0.0:
        return np.zeros(6)  # (a weld carrying the tool is never exactly zero afterwards)
    R = np.empty((3, 3))
    SensorRotation(q, chain, chain_q, R)
    return ToolWrench(R, F_C, geometry[0], geometry[1], geometry[2])


def Electronics(x, y, bias, sigma, drift, walk, xi, res, alpha):
    """One reading y⁺ = α y + (1 − α) Q(x + b + b_d + σ ξ) from the previous y
    (`sensors.SensorElectronics.Next`); b_d += σ_d √T ξ' (in place) when ξ has 12 entries
    (6 noise, then 6 drift)."""
    out = np.empty(6)
    drifting = xi.shape[0] > 6
    for i in range(6):
        raw = x[i] + bias[i] + sigma[i] * xi[i]
        if drifting:
            drift[i] += walk[i] * xi[6 + i]
            raw += drift[i]
        if res[i] > 0.0:
            raw = np.rint(raw / res[i]) * res[i]
        out[i] = alpha * y[i] + (1.0 - alpha) * raw
    return out


def SensorSample(F_C, q, chain, chain_q, geometry, x, out, electronics, xi, alpha, t,
                 tare_until):
    """One sample of the wrist sensor, in place on its state `x` (`STATE`) and its output
    `out` (= `WristSensorModel.Sample`'s NumPy path):

        y⁺ = α y + (1 − α) Q(F_true + b + b_d + w)
        taring (t < tare_until): Σy += y⁺, n += 1, out unchanged (zero) unless y⁺ is not finite
        at the window's end: ȳ = Σy / n, done;  afterwards out = y⁺ − ȳ  (no tare: out = y⁺)

    Args:
        F_C, q: the weld reaction [n; f] (sensor frame) and the joint angles (`TrueWrench`).
        chain, chain_q: the kinematic chain (`SensorRotation`). geometry: rows p_PS, p_PCm,
            m g (`ToolWrench`). electronics: rows bias, σ, σ_d √T, resolution (4×6).
        xi: the sample's normal draws (6 or 12).
        tare_until: the tare window's end [s], < 0 without a tare.
    """
    w = TrueWrench(F_C, q, chain, chain_q, geometry)
    drift = x[20:26]  # b_d, in place
    y = Electronics(w, x, electronics[0], electronics[1], drift, electronics[2], xi,
                    electronics[3], alpha)
    for i in range(6):
        x[i] = y[i]
    if tare_until < 0.0:  # no tare
        for i in range(6):
            out[i] = y[i]
        return
    if x[13] > 0.5:  # tared: subtract the offset
        for i in range(6):
            out[i] = y[i] - x[14 + i]
    elif t < tare_until - 1e-12:  # taring: accumulate, read zero
        finite = True
        for i in range(6):
            x[6 + i] += y[i]
            finite = finite and np.isfinite(y[i])
        x[12] += 1.0
        if not finite:  # a faulty reading is never hidden by the tare
            for i in range(6):
                out[i] = y[i]
    else:  # the tare window is over: offset = mean reading over it
        n = max(x[12], 1.0)
        for i in range(6):
            x[14 + i] = x[6 + i] / n
            out[i] = y[i] - x[14 + i]
        x[13] = 1.0


try:
    import numba

    # the calls inside SensorSample are compiled too
    ToolWrench = CompiledToolWrench = numba.njit(cache=True)(ToolWrench)
    Electronics = CompiledElectronics = numba.njit(cache=True)(Electronics)
    SensorRotation = CompiledSensorRotation = numba.njit(cache=True)(SensorRotation)
    SensorPose = CompiledSensorPose = numba.njit(cache=True)(SensorPose)
    TipPosition = CompiledTipPosition = numba.njit(cache=True)(TipPosition)
    TrueWrench = CompiledTrueWrench = numba.njit(cache=True)(TrueWrench)
    CompiledSensorSample = numba.njit(cache=True)(SensorSample)
except ImportError:  # pragma: no cover
    CompiledToolWrench = CompiledElectronics = CompiledSensorRotation = None
    CompiledSensorPose = CompiledTipPosition = None
    CompiledTrueWrench = CompiledSensorSample = None
