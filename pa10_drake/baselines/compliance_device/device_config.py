"""`controller: !ComplianceDevice {...}`: the settings of the Fig 9 baseline, its fixed geometry
and the quantities derived from it (module docstring of `__init__` has the model and sources).
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types as given.
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from pa10_drake.common.config_check import (
    CheckChoice,
    CheckMultiple,
    CheckNonNegative,
    CheckPositive,
    ConfigError,
)
from pa10_drake.truth.sensors import ForceSensorConfig
from pa10_drake.truth.wall import WallConfig, X_WWall

_OWNER = ""

# Fixed geometry of the module (body frames; all offsets along the stage axis +y).
CARRIER_POSITION = np.array([0.0, 0.0, 0.5])  # [m] carrier origin in world at x = 0
LOAD_CELL_OFFSET = 0.04  # [m] stage origin → load cell / probe origin
TIP_OFFSET = 0.10  # [m] probe origin → tip sphere centre (frame `tool_tip`)
TIP_RADIUS = 0.01  # [m] as the PA10 probe
TIP_STIFFNESS = 1e6  # [N/m] as models/pa10.urdf tool_tip_collision
TIP_FRICTION = 0.1  # [-] as models/pa10.urdf tool_tip_collision
DEVICE_AXIS_W = np.array([0.0, 1.0, 0.0])  # n̂: the stage axis, +y_W (towards the wall)

# Defaults that also place the default wall.
_STAGE_INITIAL_EXTENSION = 0.008  # [m]
_INITIAL_GAP = 0.003  # [m] tip surface → wall face at start
_MOTION_DISTANCE = 0.2  # [m]


def _DefaultWall() -> WallConfig:
    # Face at the tip surface + gap; the frame's x (into the wall) along +y_W; 0.3 m margin
    # beyond the move either side; otherwise the PA10's compliant wall (WallConfig defaults).
    y_face = (
        CARRIER_POSITION[1]
        + _STAGE_INITIAL_EXTENSION
        + LOAD_CELL_OFFSET
        + TIP_OFFSET
        + TIP_RADIUS
        + _INITIAL_GAP
    )
    return WallConfig(
        position=[_MOTION_DISTANCE / 2.0, float(y_face), float(CARRIER_POSITION[2])],
        rpy=[0.0, 0.0, math.pi / 2.0],
        size=[0.05, _MOTION_DISTANCE + 0.6, 0.3],
    )


@dataclass
class ComplianceDevice:
    """`controller: !ComplianceDevice {...}` — the AFD1100-on-IRB4400 benchmark (module
    docstring has the sources). Not a PA10 controller: the device runs its own plant; the
    scenario's wall compliance and F/T sensor model are applied to it."""

    # --- plant ---
    time_step: float = 5e-4  # [s] discrete plant step
    discrete_contact_approximation: str = "lagged"  # SAP family: sap, similar or lagged
    # --- carrier (IRB4400 flange + module housing) ---
    carrier_mass: float = 30.0  # [kg]
    carrier_kp: float = 1.0e6  # [N/m] implicit PD stiffness
    carrier_kd: float = 1.0e4  # [N·s/m] implicit PD damping
    carrier_effort_limit: float = 5000.0  # [N]
    carrier_period: float = 1e-3  # [s] set-point interpolation period
    # --- stage (AFD carriage) ---
    stage_mass: float = 1.5  # [kg]
    probe_mass: float = 0.2  # [kg] load-cell flange + probe, beyond the load cell
    stroke: float = 0.025  # [m] joint limits 0 … stroke
    stage_initial_extension: float = _STAGE_INITIAL_EXTENSION  # [m] stage position at t = 0
    coulomb_friction: float = 3.0  # [N] F_c, seal friction
    coulomb_damping: float = 1.0e7  # [N·s/m] d_f of the implicit Coulomb actuator
    viscous_friction: float = 50.0  # [N·s/m] b, joint damping
    # --- pneumatic actuator ---
    pressure_time_constant: float = 0.03  # [s] τ_p
    force_min: float = -110.0  # [N] F_min (double-acting; 0 for a single-acting cylinder)
    force_max: float = 110.0  # [N] F_max
    # --- device controller ---
    controller_period: float = 1e-3  # [s] T of the force PI and the valve
    # Force PI: the best of TuneComplianceDevice(ComplianceDevice()) with its defaults
    # (grid kp ∈ {0, 1, 2, 4, 8} × ki ∈ {20, 40, 80, 160, 320} 1/s, c_ff = 1; each on a flat
    # wall and one tilted by 5 mrad, 4.6 s runs to mid-move; score = worst force RMS error
    # in the regulation window, contact loss disqualifies): 0.053 N. Margin: ki = 320
    # limit-cycles at every kp, and kp ≤ 1 with ki = 160 does too.
    force_kp: float = 4.0  # [-] k_p
    force_ki: float = 160.0  # [1/s] k_i
    force_feedforward: float = 1.0  # [-] c_ff, feed-forward of the set-point (0 … 1)
    # --- set-point ---
    force_target: float = 20.0  # [N] F*, pushed into the wall along +y_W
    force_ramp_time: float = 0.5  # [s] T_ramp from the contact force to F*
    regulation_settle_time: float = 0.5  # [s] after the ramp, before the metric window
    # --- approach ---
    approach_speed: float = 0.005  # [m/s] v_app of the stage towards the wall
    approach_kv: float = 150.0  # [N·s/m] k_v of the approach velocity PI
    approach_ki: float = 1500.0  # [N/m] k_iv of the approach velocity PI
    contact_threshold: float = 1.0  # [N] F_thr on the load cell
    # --- carrier motion (after contact) ---
    motion_distance: float = _MOTION_DISTANCE  # [m] D along +x_W
    motion_duration: float = 4.0  # [s] T_move of the quintic
    motion_start_delay: float = 1.5  # [s] t_delay after contact (≥ ramp + settle)
    # --- environment and sensing ---
    wall: WallConfig = field(default_factory=_DefaultWall)
    load_cell: ForceSensorConfig = field(default_factory=ForceSensorConfig)
    log_period: float = 1e-3  # [s] logger sample period

    kind: ClassVar[str] = "compliance_device"  # the name in summaries and diagram names

    def __post_init__(self):
        self._CheckFields()
        self._CheckForces()
        self._CheckWall()

    def _CheckFields(self):
        """Each field on its own: signs, choices, periods on the plant step."""
        CheckPositive(_OWNER, "time_step", self.time_step)
        CheckChoice(
            _OWNER,
            "discrete_contact_approximation",
            self.discrete_contact_approximation,
            ["sap", "similar", "lagged"],
        )
        for name in (
            "carrier_mass",
            "carrier_kp",
            "carrier_kd",
            "carrier_effort_limit",
            "stage_mass",
            "probe_mass",
            "stroke",
            "coulomb_damping",
            "pressure_time_constant",
            "force_max",
            "force_target",
            "force_ramp_time",
            "approach_speed",
            "contact_threshold",
            "motion_duration",
        ):
            CheckPositive(_OWNER, name, getattr(self, name))
        for name in (
            "coulomb_friction",
            "viscous_friction",
            "force_kp",
            "force_ki",
            "force_feedforward",
            "regulation_settle_time",
            "approach_kv",
            "approach_ki",
            "motion_distance",
            "motion_start_delay",
        ):
            CheckNonNegative(_OWNER, name, getattr(self, name))
        for name in ("carrier_period", "controller_period", "log_period"):
            CheckPositive(_OWNER, name, getattr(self, name))
            CheckMultiple(_OWNER, name, getattr(self, name), self.time_step, "time_step")
        if not self.load_cell.ideal:
            CheckMultiple(
                _OWNER, "load_cell.period", self.load_cell.period, self.time_step, "time_step"
            )

    def _CheckForces(self):
        """The forces and the stroke against each other."""
        if not (math.isfinite(self.force_min) and self.force_min < self.force_max):
            raise ConfigError(
                f"force_min: {self.force_min} must be finite and < "
                f"force_max ({self.force_max})"
            )
        if self.force_target > self.force_max:
            raise ConfigError(
                f"force_target: {self.force_target} N exceeds "
                f"force_max ({self.force_max} N)"
            )
        if self.force_feedforward > 1.0:
            raise ConfigError(
                f"force_feedforward: {self.force_feedforward} must be in [0, 1]"
            )
        if self.contact_threshold >= self.force_target:
            raise ConfigError(
                f"contact_threshold: {self.contact_threshold} N must be "
                f"< force_target ({self.force_target} N)"
            )
        if not 0.0 <= self.stage_initial_extension <= self.stroke:
            raise ConfigError(
                f"stage_initial_extension: "
                f"{self.stage_initial_extension} m must be in [0, stroke]"
            )

    def _CheckWall(self):
        """The wall faces the probe along +y, within the stroke."""
        if not self.wall.enabled:
            raise ConfigError("wall.enabled: the benchmark needs the wall; set true")
        a_W = X_WWall(self.wall).rotation().matrix()[:, 0]
        if a_W @ DEVICE_AXIS_W < 0.9:
            raise ConfigError(
                f"wall.rpy: the wall's x axis (into the wall) is "
                f"{np.round(a_W, 3).tolist()}; it must point along +y (e.g. "
                "rpy = [0, 0, π/2], tilts up to ~25°)"
            )
        gap = InitialGap(self)
        reach = (self.stroke - self.stage_initial_extension) * (a_W @ DEVICE_AXIS_W)
        if not 0.0 < gap < reach:
            raise ConfigError(
                f"wall.position: the initial tip-to-wall gap is "
                f"{gap * 1e3:.2f} mm; it must be in (0, {reach * 1e3:.2f}) mm, the "
                "remaining stroke along the wall normal"
            )




def InitialGap(config: ComplianceDevice) -> float:
    """Distance [m] from the tip surface to the wall plane along its normal, at t = 0."""
    X_WWa = X_WWall(config.wall)
    a_W = X_WWa.rotation().matrix()[:, 0]
    p_WP = TipCentre(0.0, config.stage_initial_extension)
    return float(a_W @ (X_WWa.translation() - p_WP) - TIP_RADIUS)


def TipCentre(carrier_x: float, stage_y: float) -> np.ndarray:
    """World position of the tip sphere's centre for joint positions (x, y)."""
    return CARRIER_POSITION + np.array([carrier_x, stage_y + LOAD_CELL_OFFSET + TIP_OFFSET, 0.0])


def NominalDuration(config: ComplianceDevice, hold: float = 0.5) -> float:
    """A run length that covers approach, ramp, delay, the whole move and `hold` [s]."""
    # approach at v_app plus a crude allowance for breakaway and the velocity loop's rise
    t_contact = InitialGap(config) / config.approach_speed + 0.5
    return t_contact + config.motion_start_delay + config.motion_duration + hold
