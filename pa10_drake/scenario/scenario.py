"""Typed scenarios: one YAML file per experiment, top-level keys are scenario names.

As in Drake's `hardware_sim`: `LoadScenario(filename=..., scenario_name=..., scenario_text=...)`
reads `filename`, composes the mapping under `scenario_name` from the blocks it `inherit`s
(`scenario_files.py`: later blocks override earlier ones key by key; no YAML merge keys),
then applies `scenario_text` (YAML) on top.
Every error names the dotted field path and what would be valid.
"""


import typing
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.systems.analysis import SimulatorConfig

from pa10_drake.baselines.compliance_device.device_config import ComplianceDevice
from pa10_drake.common.config_check import (
    MAX_RATIO,
    CheckMultiple,
    CheckNonNegative,
    CheckPositive,
    CheckYamlTypes,
    ConfigError,
    RevalidateTree,
)
from pa10_drake.common.filters import LowPassCoefficient
from pa10_drake.control.computed_torque import ComputedTorque
from pa10_drake.control.joint_pid import JointPid
from pa10_drake.control.multirate_osc import MultirateOsc
from pa10_drake.control.osc import Osc
from pa10_drake.control.stability import CheckForceLoop, CheckSampledPd, CheckSampledPi
from pa10_drake.hardware.lcm_config import HardwareConfig
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig
from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModelConfig
from pa10_drake.references.joint import JointReferenceConfig
from pa10_drake.references.task import TaskReferenceConfig
from pa10_drake.scenario.scenario_files import (
    DeepMerge,
    DumpYaml,
    ParseYaml,
    ReadScenarioFile,
    ResolveOverrides,
    ResolveScenario,
    ScenarioNamesIn,
)
from pa10_drake.truth.robot import RobotConfig
from pa10_drake.viewing.visualization import VisualizationConfig

# `controller:` holds exactly one config, chosen by its YAML tag (Drake's tagged unions, as
# hardware_sim chooses drivers): `controller: !MultirateOsc {outer_period: 0.002}`. An
# untagged mapping is the first member (!ComputedTorque), as in Drake.
ControllerConfig = typing.Union[ComputedTorque, JointPid, Osc, MultirateOsc, ComplianceDevice]
JOINT_CONTROLLERS = (JointPid, ComputedTorque)
TASK_CONTROLLERS = (Osc, MultirateOsc)
# Not a PA10 controller: the Fig 9 baseline runs its own plant (baselines/compliance_device).
BASELINES = (ComplianceDevice,)


def DefaultSimulatorConfig() -> SimulatorConfig:
    """Drake's SimulatorConfig as the runs use it: as fast as possible (issue 17's
    `--realtime` sets `target_realtime_rate: 1`), no publish at every step."""
    config = SimulatorConfig(target_realtime_rate=0.0)
    if hasattr(config, "publish_every_time_step"):  # drake < 1.58 (later: removed, never on)
        config.publish_every_time_step = False
    return config


@dataclass
class SafetyConfig:
    """The safety monitor stops the run (status + message) when any bound is crossed."""

    check_period: float = 5e-3  # [s]
    joint_limit_margin: float = 0.02  # [rad] allowed overshoot past a URDF position limit
    max_joint_error: float = 0.5  # [rad] joint-space tracking error bound
    max_position_error: float = 0.05  # [m] tool-tip position error bound (task space)
    max_contact_force: float = 400.0  # [N]
    # [m] a run that ends with the tool tip farther than this from its reference (on the
    # motion axes) did not do its task: status "task_not_achieved".
    max_final_position_error: float = 0.005
    # [s] a joint torque held at its limit (either sign) for longer than this stops the run
    # (status "torque_saturated"): a saturated limit cycle, not control.
    max_saturated_time: float = 0.25

    def __post_init__(self):
        CheckPositive("", "check_period", self.check_period)
        for name in ("joint_limit_margin", "max_joint_error", "max_position_error",
                     "max_contact_force", "max_final_position_error", "max_saturated_time"):
            CheckPositive("", name, getattr(self, name))


@dataclass
class LoggingConfig:
    # [s] sample period of every logger (500 Hz resolves the ≤ 50 Hz force dynamics)
    period: float = 2e-3
    meshcat_fps: float = 32.0  # [1/s] visualisation / recording rate

    def __post_init__(self):
        CheckPositive("", "period", self.period)
        CheckPositive("", "meshcat_fps", self.meshcat_fps)


@dataclass
class MetricsConfig:
    """Windows over which the summary metrics are computed."""

    # Force regulation window starts this long after contact is latched (after the ramp) [s].
    force_settle_time: float = 0.5
    # Motion metrics ignore the first `motion_start` seconds [s] (0: whole run).
    motion_start: float = 0.0

    def __post_init__(self):
        CheckNonNegative("", "force_settle_time", self.force_settle_time)
        CheckNonNegative("", "motion_start", self.motion_start)


@dataclass
class Scenario:
    """One simulated experiment."""

    description: str = ""
    duration: float = 6.0  # [s] simulated time
    robot: RobotConfig = field(default_factory=RobotConfig)
    identified_model: IdentifiedModelConfig = field(default_factory=IdentifiedModelConfig)
    friction_estimate: FrictionEstimateConfig = field(default_factory=FrictionEstimateConfig)
    # the identified drive stiffness (the controllers' link-side estimate)
    drive_estimate: DriveStiffnessEstimateConfig = field(
        default_factory=DriveStiffnessEstimateConfig)
    controller: ControllerConfig = field(default_factory=ComputedTorque)
    joint_reference: JointReferenceConfig = field(default_factory=JointReferenceConfig)
    task_reference: TaskReferenceConfig = field(default_factory=TaskReferenceConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    logging: LoggingConfig = field(default_factory=LoggingConfig)
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    simulator: SimulatorConfig = field(default_factory=DefaultSimulatorConfig)
    # The LCM boundary of scripts/run_robot.py and run_controller.py (docs/hardware.md).
    hardware: HardwareConfig = field(default_factory=HardwareConfig)
    # What Meshcat shows, live and in replay.html: the camera, paths, arrows, sliders
    # (docs/meshcat.md).
    visualization: VisualizationConfig = field(default_factory=VisualizationConfig)

    def __post_init__(self):
        CheckPositive("", "duration", self.duration)


def ControllerPeriod(controller) -> float:
    """The period at which the controller samples its task references (the outer one)."""
    if isinstance(controller, MultirateOsc):
        return controller.outer_period
    return controller.period


def InherentLatency(scenario: Scenario) -> float:
    """The latency the truth's sensors add by themselves [s]: one plant step of
    sample-and-hold (the motor encoders in the drive units, or the joint encoders), 0 with
    ideal encoders on a rigid truth."""
    r = scenario.robot
    return r.plant.time_step if (r.drive.elastic or not r.encoders.ideal) else 0.0


def CommandDelaySteps(scenario: Scenario) -> int:
    """Plant steps of command delay that make the controller's `latency` (None: the inherent
    one). Raises ConfigError for a latency below the inherent one or not on the step grid."""
    latency = getattr(scenario.controller, "latency", None)
    if latency is None:
        return 0
    h = scenario.robot.plant.time_step
    base = InherentLatency(scenario)
    extra = (latency - base) / h
    k = int(round(extra)) if abs(extra) <= MAX_RATIO else 0  # inf: a vanishing step
    if not abs(extra) <= MAX_RATIO or extra < -1e-9 or abs(extra - k) > 1e-6 * max(1.0, extra):
        raise ConfigError(
            f"controller.latency: {latency:g} s; must be the sensors' sample-and-hold "
            f"({base:g} s) plus a whole number of plant steps ({h:g} s), e.g. "
            f"{base + max(k, 0) * h:g} s")
    return k


def ValidateScenario(scenario: Scenario) -> None:
    """Cross-field checks: every period an integer multiple of the plant step, etc."""
    h = scenario.robot.plant.time_step
    base = "robot.plant.time_step"
    r = scenario.robot
    if not r.encoders.ideal:
        CheckMultiple("robot.encoders", "period", r.encoders.period, h, base)
    if not r.ft_sensor.ideal:
        CheckMultiple("robot.ft_sensor", "period", r.ft_sensor.period, h, base)
    c = scenario.controller
    if isinstance(c, ComplianceDevice):
        CheckMultiple("controller", "controller_period", c.controller_period, c.time_step,
                      "controller.time_step")
    elif isinstance(c, MultirateOsc):
        CheckMultiple("controller", "inner_period", c.inner_period, h, base)
        CheckMultiple("controller", "outer_period", c.outer_period, h, base)
        CheckMultiple("controller", "outer_period", c.outer_period, c.inner_period,
                      "controller.inner_period")
    else:
        CheckMultiple("controller", "period", c.period, h, base)
    CheckSampledLoops(scenario)
    CheckMultiple("safety", "check_period", scenario.safety.check_period, h, base)
    CheckMultiple("logging", "period", scenario.logging.period, h, base)
    CheckNonNegative("simulator", "target_realtime_rate", scenario.simulator.target_realtime_rate)
    if not isinstance(c, ComplianceDevice):
        CommandDelaySteps(scenario)
        _CheckHardwareTiming(scenario)


def CheckSampledLoops(scenario: Scenario) -> None:
    """The Jury tests of the controller's sampled loops (`control/stability.py`): gains that
    make a sampled loop unstable are refused, naming the field (part of `ValidateScenario`;
    the sweeps' stability maps evaluate it alone on a fine grid, without simulating). The
    force loop is checked against the wall's stiffness (`CheckForceLoop`)."""
    c = scenario.controller
    if isinstance(c, Osc):
        CheckSampledPd("controller.gains.kp_motion/kd_motion", c.gains.kp_motion,
                       c.gains.kd_motion, c.period)
    elif isinstance(c, MultirateOsc):
        CheckSampledPd("controller.gains.kp_motion/kd_motion", c.gains.kp_motion,
                       c.gains.kd_motion, c.outer_period)
        CheckSampledPi("controller.inner_kp/inner_ki", c.inner_kp, c.inner_ki, c.inner_period)
    elif isinstance(c, ComputedTorque):
        CheckSampledPd("controller.kp/kd", c.kp, c.kd, c.period)
    if isinstance(c, TASK_CONTROLLERS) and scenario.task_reference.force_enabled and \
            scenario.robot.wall.enabled:
        period = ControllerPeriod(c)
        cutoff = c.sensor_cutoff_hz if (isinstance(c, Osc) or c.improved_force_path) else 0.0
        alpha = LowPassCoefficient(cutoff, period) if cutoff > 0 else 0.0
        g = c.gains
        CheckForceLoop("controller.gains.kp_force/ki_force/kv_force", g.kp_force, g.ki_force,
                       g.kv_force, scenario.robot.wall.stiffness, period, alpha)


def _CheckHardwareTiming(scenario: Scenario) -> None:
    """The LCM boundary's offset and watchdog against the rates it serves."""
    hw = scenario.hardware
    c = scenario.controller
    fastest = min(scenario.robot.encoders.period,
                  c.inner_period if isinstance(c, MultirateOsc) else c.period)
    if not hw.publish_offset < fastest:
        raise ConfigError(f"hardware.publish_offset: {hw.publish_offset:g} s must be shorter "
                          f"than the fastest period it follows ({fastest:g} s)")
    slowest = max(scenario.robot.encoders.period, ControllerPeriod(c))
    if not hw.watchdog_timeout >= 2 * slowest:
        raise ConfigError(f"hardware.watchdog_timeout: {hw.watchdog_timeout:g} s must cover "
                          f"at least two periods of the slowest loop ({slowest:g} s)")


def _ScenarioSchemaCheck(data: dict, where: str) -> None:
    try:
        CheckYamlTypes(data, Scenario)
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None


def ScenarioNames(filename: str | Path) -> list[str]:
    """Names of the scenarios in a file (top-level keys that are not `_blocks`)."""
    return ScenarioNamesIn(ReadScenarioFile(filename))


def ResolvedScenarioData(
    *, filename: str | Path, scenario_name: str | None = None, scenario_text: str = "{}"
) -> tuple[str, dict]:
    """(scenario name, the composed mapping) of one scenario with the overrides on top,
    before typing (`scenario_files.ResolveScenario`; first scenario when no name)."""
    path = Path(filename)
    data = ReadScenarioFile(path)
    names = ScenarioNamesIn(data)
    if scenario_name is None:
        if not names:
            raise ConfigError(f"{path}: has no scenarios (only _blocks)")
        scenario_name = names[0]
    resolved = ResolveScenario(path, scenario_name, data)
    overrides = ResolveOverrides(scenario_text)
    return scenario_name, DeepMerge(resolved, overrides)


def LoadScenario(
    *, filename: str | Path, scenario_name: str | None = None, scenario_text: str = "{}"
) -> Scenario:
    """Loads, composes, type-checks, overrides and validates one scenario.

    Args:
        filename: a YAML file under `diagrams/` (or a `scenario.yaml` a run wrote).
        scenario_name: a top-level key of that file (default: its first scenario).
        scenario_text: YAML applied on top (like `hardware_sim`'s `--scenario_text`); it may
            `inherit` fragment files too (paths relative to the working directory).

    Composition follows `pa10_drake/scenario/scenario_files.py` (`inherit:` lists, later entries
    override earlier ones key by key; YAML merge keys are refused).

    Raises:
        ConfigError: naming the file, scenario and dotted field on any invalid input.
    """
    path = Path(filename)
    scenario_name, data = ResolvedScenarioData(
        filename=path, scenario_name=scenario_name, scenario_text=scenario_text)
    where = f"{path} [{scenario_name}]"
    _ScenarioSchemaCheck(data, where)
    try:
        scenario = yaml_load_typed(schema=Scenario, data=DumpYaml(data), defaults=Scenario())
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
    except (RuntimeError, ValueError, TypeError, AssertionError) as e:
        raise ConfigError(f"{where}: {' '.join(str(e).split()) or type(e).__name__}") from None
    try:
        # yaml_load_typed fills dataclasses field by field: re-run every __post_init__ check.
        RevalidateTree(scenario)
        ValidateScenario(scenario)
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
    return scenario


def ScenarioData(scenario: Scenario) -> dict:
    """The scenario as plain YAML data (mappings, lists, numbers; tags kept), every field
    written out: for comparisons and reports."""
    return ParseYaml(yaml_dump_typed(scenario))


def DumpScenario(scenario: Scenario, scenario_name: str) -> str:
    """The fully resolved, typed scenario as YAML, loadable again with `LoadScenario`
    (one scenario named `scenario_name`)."""
    return yaml_dump_typed(scenario, child_name=scenario_name)


def ScenarioLabel(scenario_file: str | Path, scenario_name: str) -> str:
    """`fig4_line/multirate` style label."""
    return f"{Path(scenario_file).stem}/{scenario_name}"
