"""Gains of the task-space law (paper eqs 11, 12, 14, 15) and the config fields both OSCs
share."""

from dataclasses import dataclass, field
from typing import ClassVar

from pa10_drake.common.config_check import (
    CheckChoice,
    CheckLength,
    CheckNonNegative,
    CheckPositive,
    CheckRange,
)
from pa10_drake.common.records import ChoiceNames
from pa10_drake.control.opspace import ContactLossPolicy
from pa10_drake.control.sampled import ControllerFields

# What the force integral does when contact is lost (opspace.ContactLossPolicy's names).
CONTACT_LOSS_POLICIES = tuple(ChoiceNames(ContactLossPolicy))

N = 7


def _six(x: float) -> list[float]:
    return [x] * 6


@dataclass
class OscGains:
    """Gains of the task-space law (paper eqs 11, 12, 14, 15), per task axis [lin; ang]."""

    kp_motion: list[float] = field(default_factory=lambda: _six(4000.0))  # K_mp [1/s²]
    kd_motion: list[float] = field(default_factory=lambda: _six(120.0))  # K_md [1/s]
    # Force gains: along a force axis with contact stiffness k the ideal loop is
    # s³ + K_FV s² + K_FP k s + K_FI k = 0; defaults place a triple pole at −ω = −60 rad/s
    # for the default wall (k ≈ 4.8e4 N/m in series with the tip): K_FV = 3ω = 180,
    # K_FP = 3ω²/k = 0.225, K_FI = ω³/k = 4.5 (chosen from ω ∈ {30, 40, 50, 60} on Fig 7/9,
    # docs/multirate.md).
    kp_force: list[float] = field(default_factory=lambda: _six(0.225))  # K_FP [m/(s²·N)]
    ki_force: list[float] = field(default_factory=lambda: _six(4.5))  # K_FI [m/(s³·N)]
    kv_force: list[float] = field(default_factory=lambda: _six(180.0))  # K_FV [1/s]
    force_integral_limit: list[float] = field(default_factory=lambda: _six(20.0))  # [N·s]
    # What the force integral does when contact is lost: "integrate" (keep integrating the
    # clamped error F_d − 0, so a PI pushes back to the surface through friction), or
    # "freeze", "reset", "leak" (opspace.ContactLossPolicy).
    contact_loss_policy: str = "integrate"
    contact_loss_threshold: float = 0.2  # [N] |F_sensor| below which contact is lost
    null_kp: list[float] = field(default_factory=lambda: [50.0] * N)  # K_nP [N·m/rad]
    null_kd: list[float] = field(default_factory=lambda: [10.0] * N)  # K_nD [N·m·s/rad]
    singular_threshold: float = 1e5  # [-] condition number of Λ⁻¹ that switches on damping
    singular_damping: float = 1e-5  # [-] damping as a fraction of σ_max(Λ⁻¹)
    sensor_feedforward: bool = True  # eq (10): add F_sensor to the force-axis command

    # The string fields' choices, as the compiled law reads them (`common/records.py`)
    CHOICES: ClassVar[dict] = {"contact_loss_policy": ContactLossPolicy}

    def __post_init__(self):
        for name in ("kp_motion", "kd_motion", "kp_force", "ki_force", "kv_force",
                     "force_integral_limit"):
            CheckLength("", name, getattr(self, name), 6)
            CheckNonNegative("", name, getattr(self, name))
        for name in ("null_kp", "null_kd"):
            CheckLength("", name, getattr(self, name), N)
            CheckNonNegative("", name, getattr(self, name))
        CheckChoice("", "contact_loss_policy", self.contact_loss_policy,
                    CONTACT_LOSS_POLICIES)
        CheckPositive("", "singular_threshold", self.singular_threshold)
        CheckNonNegative("", "singular_damping", self.singular_damping)
        CheckNonNegative("", "contact_loss_threshold", self.contact_loss_threshold)


@dataclass
class OscFields(ControllerFields):
    """The fields both OSCs have (`Osc`, `MultirateOsc`): the task-space law's gains and the
    care flexible drives need (docs/multirate.md, "Flexible drives")."""

    gains: OscGains = field(default_factory=OscGains)
    # [Hz] low-pass on F_sensor before use (0: none; the multi-rate OSC's default is 30)
    sensor_cutoff_hz: float = 0.0
    # [-] share of the friction estimate τ̂_fric applied (< 1 keeps an over-estimate, e.g.
    # identified cold, from becoming a relay that drives a limit cycle)
    friction_compensation_scale: float = 1.0
    # the law on the link-side estimate q̂ = θ − τ̂_s⁻¹(ĝ + Jᵀ F_s) (drive_estimate:)
    deflection_compensation: bool = False

    def __post_init__(self):
        super().__post_init__()
        CheckNonNegative("", "sensor_cutoff_hz", self.sensor_cutoff_hz)
        CheckRange("", "friction_compensation_scale", self.friction_compensation_scale,
                   0.0, 1.0)
