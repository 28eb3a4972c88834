"""Drive stage: amplifier current limit and torque-constant error, and the drive's settings.

Joint torque actually produced from a commanded torque τ_c (paper Fig 1: torque is realised
through motor current and a nominal torque constant):

    τ = k ⊙ clamp(τ_c, −τ_max, τ_max)

τ_max are the URDF effort limits (current limit of the amplifier expressed as joint torque),
k = K_t,true / K_t,nominal per joint (1 = exact torque constant). The controllers never see k.

Built from Drake's C++ `Saturation` and `MatrixGain` (no Python per tick).
"""


from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain, Saturation

from pa10_drake.common.config_check import (
    CheckLength,
    CheckNonNegative,
    CheckPositive,
)
from pa10_drake.common.spring_curve import CheckSpringFields

N_JOINTS = 7


# Harmonic Drive sizes inferred from the PA10's torque limits against the ratio-50 peak
# ratings (CHA manual 1018854 §3.3: 216 / 98 / 18 N·m for sizes 32 / 25 / 14): S1 S2 size 32,
# S3 E1 size 25, E2 W1 W2 size 14. Catalogue three-segment torsional stiffness at ratio 50
# (CHA manual §3.3.5; FHA-14C / RSF-14B manuals agree for size 14), output side:
HD_T1 = [29.0, 29.0, 14.0, 14.0, 2.0, 2.0, 2.0]  # [N·m]
HD_T2 = [108.0, 108.0, 48.0, 48.0, 6.9, 6.9, 6.9]  # [N·m]
HD_K1 = [5.4e4, 5.4e4, 2.5e4, 2.5e4, 3.4e3, 3.4e3, 3.4e3]  # [N·m/rad]
HD_K2 = [7.8e4, 7.8e4, 3.4e4, 3.4e4, 4.7e3, 4.7e3, 4.7e3]  # [N·m/rad]
HD_K3 = [9.8e4, 9.8e4, 4.4e4, 4.4e4, 5.7e3, 5.7e3, 5.7e3]  # [N·m/rad]
# Structural damping d = 2 ζ √(K1 J_eff), ζ = 0.05 (estimated; Tuttle 1992, Taghirad & Bélanger
# 1996 describe the HD's dissipation qualitatively; ζ 0.02–0.1), with J_eff = J_m J_l/(J_m + J_l)
# at the experiments' pose (J_l ≈ 3 / 0.5 / 0.01 kg·m² for shoulder / elbow / wrist).
HD_DAMPING = [18.0, 18.0, 6.1, 6.1, 0.35, 0.35, 0.35]  # [N·m·s/rad]
# Amplifier current-loop bandwidth [Hz]: ≈ 1 kHz for industrial servo amplifiers (range
# 0.5–3 kHz; motor electrical time constants 0.8–2.1 ms, CHA manual) — estimated.
AMPLIFIER_BANDWIDTH_HZ = 1000.0


@dataclass
class DriveConfig:
    """Drive-train effects between the controller's torque command and the joint (the drive
    unit of `drive_unit.py`; docs/truth.md has every source)."""

    saturate: bool = True  # clamp at the URDF effort limits (the amplifier's current limit)
    # K_t,true / K_t,nominal per joint [-]; estimated ±3 % errors (datasheet tolerance order).
    torque_constant_gain: list[float] = field(
        default_factory=lambda: [1.03, 0.97, 1.02, 0.98, 1.03, 0.97, 1.02]
    )
    # [Hz] first-order lag of the amplifier's current loop (0: none, the torque is immediate)
    amplifier_bandwidth_hz: float = AMPLIFIER_BANDWIDTH_HZ

    # Flexible harmonic drives (default; false: the rigid truth of fragments/truth_rigid):
    # motor inertia, motor-side friction and the HD spring per joint, encoders on the motor.
    elastic: bool = True
    # Three-segment torsional stiffness: K1 up to T1, K2 up to T2, K3 beyond [N·m/rad, N·m].
    stiffness_k1: list[float] = field(default_factory=lambda: list(HD_K1))
    stiffness_k2: list[float] = field(default_factory=lambda: list(HD_K2))
    stiffness_k3: list[float] = field(default_factory=lambda: list(HD_K3))
    stiffness_t1: list[float] = field(default_factory=lambda: list(HD_T1))
    stiffness_t2: list[float] = field(default_factory=lambda: list(HD_T2))
    transmission_damping: list[float] = field(default_factory=lambda: list(HD_DAMPING))
    # [-] scale on the motors' reflected inertia ρ² I_r from the URDF (1: as measured)
    motor_inertia_scale: float = 1.0

    def __post_init__(self):
        CheckLength("", "torque_constant_gain", self.torque_constant_gain, N_JOINTS)
        CheckPositive("", "torque_constant_gain", self.torque_constant_gain)
        CheckNonNegative("", "amplifier_bandwidth_hz", self.amplifier_bandwidth_hz)
        CheckSpringFields(self)
        CheckLength("", "transmission_damping", self.transmission_damping, N_JOINTS)
        CheckNonNegative("", "transmission_damping", self.transmission_damping)
        CheckPositive("", "motor_inertia_scale", self.motor_inertia_scale)


def DriveTorque(tau_command: np.ndarray, effort_limit: np.ndarray, gain: np.ndarray) -> np.ndarray:
    """Closed form of the drive stage τ = k ⊙ clamp(τ_c, −τ_max, τ_max) (for tests)."""
    return gain * np.clip(tau_command, -effort_limit, effort_limit)


def AddDrive(builder: DiagramBuilder, config: DriveConfig, effort_limit: np.ndarray):
    """Adds saturation → gain; returns (input_port, output_port) of the stage.

    .. pydrake_system::
        name: drive
        input_ports: - actuation
        output_ports: - generalized_force (joint torque applied)
    """
    gain = builder.AddNamedSystem(
        "drive_torque_constant", MatrixGain(np.diag(np.asarray(config.torque_constant_gain)))
    )
    if config.saturate:
        sat = builder.AddNamedSystem(
            "drive_saturation", Saturation(-np.asarray(effort_limit), np.asarray(effort_limit))
        )
        builder.Connect(sat.get_output_port(), gain.get_input_port())
        return sat.get_input_port(), gain.get_output_port()
    return gain.get_input_port(), gain.get_output_port()
