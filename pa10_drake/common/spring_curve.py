"""The harmonic drive's three-segment torsional spring (catalogue form), as pure functions
shared by the truth's drive units and the controllers' stiffness estimate:

    τ_s(φ) = K1 φ                      |φ| ≤ φ1 = T1/K1
           = T1 + K2 (|φ| − φ1)        φ1 < |φ| ≤ φ2 = φ1 + (T2 − T1)/K2
           = T2 + K3 (|φ| − φ2)        beyond                     (odd in φ)

(Harmonic Drive AG CHA manual 1018854 §4.2: the same formula in the catalogue's example.)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pa10_drake.common.config_check import CheckLength, CheckPositive, ConfigError
from pa10_drake.common.pa10 import N_JOINTS

# The config fields every spring curve is made from (`MakeSpringCurve`).
SPRING_FIELDS = ("stiffness_k1", "stiffness_k2", "stiffness_k3", "stiffness_t1", "stiffness_t2")


class SpringCurve(NamedTuple):
    """The catalogue three-segment torsional stiffness, as arrays (7,)."""

    K1: np.ndarray  # [N·m/rad]
    K2: np.ndarray
    K3: np.ndarray
    T1: np.ndarray  # [N·m]
    T2: np.ndarray
    phi1: np.ndarray  # T1/K1 [rad]
    phi2: np.ndarray  # T1/K1 + (T2 − T1)/K2 [rad]


def CheckSpringFields(config) -> None:
    """Refuses a config whose `SPRING_FIELDS` are not 7 positive numbers each with T1 < T2,
    naming the field (relative to the config)."""
    for name in SPRING_FIELDS:
        CheckLength("", name, getattr(config, name), N_JOINTS)
        CheckPositive("", name, getattr(config, name))
    for i, (t1, t2) in enumerate(zip(config.stiffness_t1, config.stiffness_t2)):
        if not t1 < t2:
            raise ConfigError(f"stiffness_t2[{i}]: {t2} must be > stiffness_t1[{i}] = {t1}")


def MakeSpringCurve(config) -> SpringCurve:
    """From any config with `stiffness_k1…k3`, `stiffness_t1`, `stiffness_t2` (7 each)."""
    K1, K2, K3, T1, T2 = (np.asarray(getattr(config, f"stiffness_{n}"), float)
                          for n in ("k1", "k2", "k3", "t1", "t2"))
    phi1 = T1 / K1
    return SpringCurve(K1, K2, K3, T1, T2, phi1, phi1 + (T2 - T1) / K2)


def SpringTorque(phi: np.ndarray, c: SpringCurve) -> np.ndarray:
    """τ_s(φ): K1 φ to T1, then T1 + K2 (|φ| − φ1) to T2, then T2 + K3 (|φ| − φ2); odd."""
    a = np.abs(phi)
    tau = np.where(a <= c.phi1, c.K1 * a,
                   np.where(a <= c.phi2, c.T1 + c.K2 * (a - c.phi1), c.T2 + c.K3 * (a - c.phi2)))
    return np.copysign(tau, phi)


def SpringTangent(phi: np.ndarray, c: SpringCurve) -> np.ndarray:
    """dτ_s/dφ: K1, K2 or K3 by segment."""
    a = np.abs(phi)
    return np.where(a <= c.phi1, c.K1, np.where(a <= c.phi2, c.K2, c.K3))


def SpringDeflection(tau: np.ndarray, c: SpringCurve) -> np.ndarray:
    """φ(τ), the inverse of `SpringTorque` (the static deflection under a load τ)."""
    a = np.abs(tau)
    phi = np.where(a <= c.T1, a / c.K1,
                   np.where(a <= c.T2, c.phi1 + (a - c.T1) / c.K2, c.phi2 + (a - c.T2) / c.K3))
    return np.copysign(phi, tau)


def SpringEnergy(phi: np.ndarray, c: SpringCurve) -> np.ndarray:
    """∫₀^φ τ_s dφ [J]: the energy the spring stores at a deflection φ."""
    a = np.abs(phi)
    e1 = 0.5 * c.K1 * np.minimum(a, c.phi1) ** 2
    s2 = np.clip(a - c.phi1, 0.0, c.phi2 - c.phi1)
    e2 = c.T1 * s2 + 0.5 * c.K2 * s2**2
    s3 = np.maximum(a - c.phi2, 0.0)
    e3 = c.T2 * s3 + 0.5 * c.K3 * s3**2
    return e1 + e2 + e3


