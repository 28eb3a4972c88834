"""The controllers' joint-friction estimate: viscous + Coulomb only (paper eqs 16, 18).

    τ̂_f(v) = F̂c tanh(v / w) + σ̂2 v          (smooth sign of width w [rad/s])

The torque friction takes at joint velocity v, i.e. what the motor must add. Its defaults are
the virtual identification's result (`scripts/identify_friction.py`, docs/friction.md), never
the truth's parameters: the controllers do not see `pa10_drake.truth`.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types as given.
from dataclasses import dataclass, field

import numpy as np

from pa10_drake.common.compiled import Compiled
from pa10_drake.common.config_check import CheckLength, CheckNonNegative, CheckPositive
from pa10_drake.common.pa10 import N_JOINTS

# The estimate as identified by scripts/identify_friction.py on the default truth, cold, at
# the Fig 4 start pose (docs/friction.md, docs/truth.md;
# diagrams/fragments/friction_estimate_identified.yaml).
IDENTIFIED_COULOMB = [7.661, 13.32, 5.264, 7.399, 1.686, 1.722, 1.684]  # [N·m]
IDENTIFIED_VISCOUS = [2.659, 5.741, 0.7056, 2.379, 0.0, 0.09604, 0.0]  # [N·m·s/rad]


@dataclass
class FrictionEstimateConfig:
    """Viscous + Coulomb friction model used by the controllers (paper eq. 16, 18)."""

    enabled: bool = True  # [-] False: the estimate is zero
    # Defaults: the virtual identification (scripts/identify_friction.py, full run, cold, at
    # the Fig 4 start pose; diagrams/fragments/friction_estimate_identified.yaml), not the truth.
    coulomb: list[float] = field(default_factory=lambda: list(IDENTIFIED_COULOMB))  # [N·m] F̂c
    viscous: list[float] = field(  # [N·m·s/rad] σ̂2
        default_factory=lambda: list(IDENTIFIED_VISCOUS))
    sign_width: float = 0.01  # [rad/s] w of the smooth sign tanh(v/w)

    def __post_init__(self) -> None:
        c = ""
        CheckLength(c, "coulomb", self.coulomb, N_JOINTS)
        CheckNonNegative(c, "coulomb", self.coulomb)
        CheckLength(c, "viscous", self.viscous, N_JOINTS)
        CheckNonNegative(c, "viscous", self.viscous)
        CheckPositive(c, "sign_width", self.sign_width)


@Compiled
def ViscousCoulomb(v, Fc, sigma2, width):
    """τ̂_f = F̂c tanh(v/w) + σ̂2 v on arrays [N·m] (the form every controller tick calls)."""
    # τ̂_f = F̂c tanh(v/w) + σ̂2 v   (16, 18)
    return Fc * np.tanh(v / width) + sigma2 * v


def FrictionEstimateArrays(config: FrictionEstimateConfig):
    """(F̂c, σ̂2, w) as arrays for `ViscousCoulomb`; zero gains when the estimate is off."""
    if not config.enabled:
        return np.zeros(N_JOINTS), np.zeros(N_JOINTS), 1.0
    return (np.asarray(config.coulomb, float), np.asarray(config.viscous, float),
            float(config.sign_width))
