"""The controllers' estimate of the harmonic drives' stiffness (what a lab can know): the
three-segment catalogue curve with slopes identified by `scripts/identify_stiffness.py`
(motors braked, links loaded, an external angle sensor; `identification/stiffness_identification`)
and the catalogue's breakpoints. It gives the link-side estimate of the controllers'
`deflection_compensation` (`control/link_estimate.py`).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types as given.
from dataclasses import dataclass, field

from pa10_drake.common.spring_curve import CheckSpringFields

# diagrams/fragments/drive_estimate_identified.yaml (scripts/identify_stiffness.py)
IDENTIFIED_K1 = [53650.0, 53630.0, 25010.0, 25010.0, 3401.0, 3402.0, 3401.0]  # [N·m/rad]
IDENTIFIED_K2 = [78120.0, 78160.0, 34010.0, 34010.0, 4702.0, 4701.0, 4703.0]
IDENTIFIED_K3 = [97940.0, 97660.0, 44250.0, 43990.0, 5696.0, 5696.0, 5695.0]
# The catalogue breakpoints of the gear sizes 32 / 25 / 14 (CHA manual §3.3.5) [N·m]
CATALOGUE_T1 = [29.0, 29.0, 14.0, 14.0, 2.0, 2.0, 2.0]
CATALOGUE_T2 = [108.0, 108.0, 48.0, 48.0, 6.9, 6.9, 6.9]


@dataclass
class DriveStiffnessEstimateConfig:
    """`drive_estimate:` — the identified drive stiffness (module docstring)."""

    enabled: bool = True  # [-] False: the controllers assume rigid drives (no estimate)
    stiffness_k1: list[float] = field(default_factory=lambda: list(IDENTIFIED_K1))
    stiffness_k2: list[float] = field(default_factory=lambda: list(IDENTIFIED_K2))
    stiffness_k3: list[float] = field(default_factory=lambda: list(IDENTIFIED_K3))
    stiffness_t1: list[float] = field(default_factory=lambda: list(CATALOGUE_T1))
    stiffness_t2: list[float] = field(default_factory=lambda: list(CATALOGUE_T2))

    def __post_init__(self):
        CheckSpringFields(self)
