"""Small pieces shared by the sampled controllers."""

from __future__ import annotations

import numpy as np


class SensorFault(RuntimeError):
    """A controller input (sensor reading or reference) is NaN/Inf."""


def CheckFinite(name: str, x: np.ndarray, t: float) -> None:
    """Raises SensorFault naming the port, the entry and the time if x has NaN/Inf."""
    if not np.isfinite(x).all():
        i = int(np.flatnonzero(~np.isfinite(x))[0])
        raise SensorFault(f"non-finite value {x[i]} in '{name}'[{i}] at t = {t:.4f} s")


def SaturationAntiWindup(
    integral: np.ndarray, error: np.ndarray, dt: float, tau: np.ndarray, tau_max: np.ndarray,
    limit: np.ndarray,
) -> np.ndarray:
    """Conditional integration + clamp: ∫⁺ = clamp(∫ + e·dt, ±limit), except on joints whose
    torque is saturated and whose error would drive it further into saturation."""
    saturated = (np.abs(tau) >= tau_max) & (np.sign(error) == np.sign(tau))
    step = np.where(saturated, 0.0, error * dt)
    return np.clip(integral + step, -limit, limit)
