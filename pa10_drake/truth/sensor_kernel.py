"""The wrist F/T sensor's per-sample arithmetic compiled (numba): the weight-compensated
weld wrench (`sensors.CompensatedToolWrench`), the 6-entry electronics
(`sensors.SensorElectronics.Next`) with the tare, one call each per sample
(`ToolWrench`, `SensorSample`). The tests check them against the NumPy path of
`sensors.WristForceSensor`.

Sensor state `x` (`STATE`, written in place): the filtered raw reading y (6), the tare's
running sum Σy (6), its sample count n (1), done (1), and the offset ȳ (6).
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


def SensorSample(w, x, out, electronics, drift, xi, alpha, t, tare_until):
    """One sample of the wrist sensor from the true wrench w, in place on its state `x`
    (`STATE`) and its output `out` (= `WristForceSensor._Update`'s NumPy path):

        y⁺ = α y + (1 − α) Q(F_true + b + b_d + w)
        taring (t < tare_until): Σy += y⁺, n += 1, out unchanged (zero) unless y⁺ is not finite
        at the window's end: ȳ = Σy / n, done;  afterwards out = y⁺ − ȳ  (no tare: out = y⁺)

    Args:
        w: the true compensated wrench (`ToolWrench`). electronics: rows bias, σ, σ_d √T,
            resolution (4×6). drift: b_d (in place). xi: the sample's normal draws (6 or 12).
        tare_until: the tare window's end [s], < 0 without a tare.
    """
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

    CompiledToolWrench = numba.njit(cache=True)(ToolWrench)
    CompiledElectronics = numba.njit(cache=True)(Electronics)
    ToolWrench = CompiledToolWrench  # the calls inside SensorSample are compiled too
    Electronics = CompiledElectronics
    CompiledSensorSample = numba.njit(cache=True)(SensorSample)
except ImportError:  # pragma: no cover
    CompiledToolWrench = CompiledElectronics = CompiledSensorSample = None
