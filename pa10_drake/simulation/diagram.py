"""`MakeDiagram(scenario, meshcat=None)`: reference → controller → robot, plus loggers.

Every logged signal goes into one sink at `logging.period` (`logs.AddLogs`; `Station.loggers`
reads each back by name), and the safety monitor takes the tool tip from the plant's compiled
kinematics (`sensors.ToolTipPosition`): both cost less per step than a sink per signal and a
plant-context evaluation per check (docs/benchmarks.md).

Ports are wired by name: every controller input is fed by the robot output, the reference
output or the live controls' output of the same name (`measured_state`, `measured_wrench`,
`desired_state`, `pose_desired`, `motion_stiffness_scale`, …), so a scenario swaps
controllers and references by name alone.

A task-space run has a `live_controls` source (`live_controls.py`) feeding the reference's
`force_target` and `null_amplitude` and the controller's `motion_stiffness_scale`: with a
Meshcat it reads sliders, without one it holds the scenario's values — the same diagram. With
a Meshcat the diagram also draws the scene (`meshcat_scene.py`: the robot and wall, the target
frame, the traced tool paths, the force arrows) and the camera is set to the framed view
(`visualization.py`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.pa10 import ArmJoints
from pa10_drake.control.computed_torque import ComputedTorque, ComputedTorqueController
from pa10_drake.control.joint_pid import JointPid, JointPidController
from pa10_drake.control.multirate_osc import MakeMultirateOsc, MultirateOsc
from pa10_drake.control.osc import MakeOsc, Osc
from pa10_drake.model.identified_model import IdentifiedModel
from pa10_drake.references.joint import JointTrajectorySource, MakeJointTrajectory
from pa10_drake.references.task import TaskFrameWrench, TaskReferenceSource
from pa10_drake.scenario.scenario import (
    JOINT_CONTROLLERS,
    CommandDelaySteps,
    ControllerPeriod,
    Scenario,
)
from pa10_drake.simulation.logs import AddLogs
from pa10_drake.simulation.safety import SafetyMonitor
from pa10_drake.truth.robot import MakeRobot
from pa10_drake.truth.sensors import ToolTipPosition
from pa10_drake.viewing.live_controls import PORTS as LIVE_PORTS
from pa10_drake.viewing.live_controls import LiveControls, LiveSliders, SampleOffset
from pa10_drake.viewing.meshcat_scene import (
    ForceArrowVisualizer,
    FramedView,
    ScenePoints,
    SetView,
    TargetFrameVisualizer,
    ToolPathVisualizer,
)

ROBOT_PORTS = ("measured_state", "measured_wrench")


@dataclass
class Station:
    """The built diagram and handles a runner needs."""

    diagram: object
    robot: object
    plant: object
    instance: object
    controller: object
    reference: object
    safety: SafetyMonitor
    model: IdentifiedModel
    loggers: dict = field(default_factory=dict)  # name → logs.LogSlice
    task_space: bool = False
    live: LiveControls | None = None  # the operator's inputs (task space only)
    view: tuple | None = None  # (camera position, target) set in Meshcat [m]


def MakeController(scenario: Scenario, model: IdentifiedModel):
    """The controller system of `scenario.controller`, chosen by the config's type."""
    c = scenario.controller
    if isinstance(c, JointPid):
        return JointPidController(c, model.effort_limit)
    if isinstance(c, ComputedTorque):
        return ComputedTorqueController(c, model, scenario.friction_estimate)
    if isinstance(c, Osc):
        return MakeOsc(c, model, scenario.friction_estimate, scenario.drive_estimate)
    if isinstance(c, MultirateOsc):
        return MakeMultirateOsc(c, model, scenario.friction_estimate, scenario.drive_estimate)
    raise ConfigError(f"controller: !{type(c).__name__} is not a PA10 controller")


def MakeReference(scenario: Scenario, model: IdentifiedModel):
    q0 = np.asarray(scenario.robot.initial_q)
    if isinstance(scenario.controller, JOINT_CONTROLLERS):
        return JointTrajectorySource(MakeJointTrajectory(scenario.joint_reference, q0))
    X_WE = model.ToolTipPose(q0)
    return TaskReferenceSource(
        scenario.task_reference,
        X_WE.translation(),
        X_WE.rotation().ToQuaternion().wxyz(),
        q0,
        ControllerPeriod(scenario.controller),
    )


# What the safety monitor watches besides the actuation and the reference
# (`SafetyMonitor`'s inputs).
SAFETY_SIGNALS = ("true_state", "measured_state", "measured_wrench", "contact_wrench")
# The robot outputs every run logs (`logs.AddLogs`: one sink at `logging.period`).
ROBOT_LOGS = ("true_state", "measured_state", "measured_wrench", "contact_wrench",
              "applied_torque")
# The reference outputs every run logs.
JOINT_REFERENCE_LOGS = ("desired_state",)
TASK_REFERENCE_LOGS = ("pose_desired", "velocity_desired", "force_desired", "force_selection",
                       "null_posture", "contact_time")


def AddSafetyMonitor(builder, scenario: Scenario, model: IdentifiedModel, arm: tuple,
                     task_space: bool, signals: dict, controller, reference) -> SafetyMonitor:
    """Adds the `safety` system and wires it: the joint limits and tool tip (compiled
    kinematics, `sensors.ToolTipPosition`) of `arm` = (plant, model instance), the effort
    limits of the identified `model`; each of
    `SAFETY_SIGNALS` from the output port `signals[name]`, the controller's actuation, and
    the reference's `desired_state`, `pose_desired`, `approach_failed` where it watches them.
    """
    joints = ArmJoints(*arm)
    q_lo = np.array([j.position_lower_limits()[0] for j in joints])
    q_hi = np.array([j.position_upper_limits()[0] for j in joints])
    safety = builder.AddNamedSystem(
        "safety",
        SafetyMonitor(
            scenario.safety, q_lo, q_hi, task_space=task_space,
            tip_position=ToolTipPosition(arm[0]),
            effort_limit=model.effort_limit,
        ),
    )
    for name in SAFETY_SIGNALS:
        builder.Connect(signals[name], safety.GetInputPort(name))
    builder.Connect(controller.GetOutputPort("actuation"), safety.GetInputPort("actuation"))
    for name in ("desired_state", "pose_desired", "approach_failed"):
        if safety.HasInputPort(name):
            builder.Connect(reference.GetOutputPort(name), safety.GetInputPort(name))
    return safety


def MakeDiagram(scenario: Scenario, meshcat=None) -> Station:
    """Builds the full diagram of a scenario (module docstring)."""
    builder = DiagramBuilder()
    robot_diagram, plant, instance = MakeRobot(scenario.robot, CommandDelaySteps(scenario))
    robot = builder.AddNamedSystem("robot", robot_diagram)
    model = IdentifiedModel(scenario.identified_model)
    controller = builder.AddNamedSystem("controller", MakeController(scenario, model))
    reference = builder.AddNamedSystem("reference", MakeReference(scenario, model))
    task_space = not isinstance(scenario.controller, JOINT_CONTROLLERS)
    live = None
    if task_space:
        values, sliders = LiveSliders(scenario)
        period = ControllerPeriod(scenario.controller)
        live = builder.AddNamedSystem("live_controls", LiveControls(
            values, sliders, period, SampleOffset(period, scenario.robot.plant.time_step),
            meshcat))
        for name in ("force_target", "null_amplitude"):
            builder.Connect(live.GetOutputPort(name), reference.GetInputPort(name))

    def Source(name: str):
        if name in ROBOT_PORTS:
            return robot.GetOutputPort(name)
        if live is not None and name in LIVE_PORTS:
            return live.GetOutputPort(name)
        return reference.GetOutputPort(name)

    for i in range(controller.num_input_ports()):
        port = controller.get_input_port(i)
        builder.Connect(Source(port.get_name()), port)
    builder.Connect(controller.GetOutputPort("actuation"), robot.GetInputPort("actuation"))
    if reference.HasInputPort("measured_wrench"):
        builder.Connect(robot.GetOutputPort("measured_wrench"),
                        reference.GetInputPort("measured_wrench"))

    safety = AddSafetyMonitor(
        builder, scenario, model, (plant, instance), task_space,
        {name: robot.GetOutputPort(name) for name in SAFETY_SIGNALS}, controller, reference)

    period = scenario.logging.period
    logged = {name: robot.GetOutputPort(name) for name in ROBOT_LOGS}
    logged["actuation"] = controller.GetOutputPort("actuation")
    for name in TASK_REFERENCE_LOGS if task_space else JOINT_REFERENCE_LOGS:
        logged[name] = reference.GetOutputPort(name)
    if live is not None:  # the operator's inputs (the slider values as the controller saw them)
        for name in LIVE_PORTS:
            logged[name] = live.GetOutputPort(name)
    loggers = AddLogs(builder, logged, period)

    view = None
    if meshcat is not None:
        view = _AddMeshcat(builder, scenario, meshcat, robot, reference, plant, instance, model,
                           task_space)

    diagram = builder.Build()
    diagram.set_name("pa10_" + scenario.controller.kind)
    return Station(diagram, robot, plant, instance, controller, reference, safety, model,
                   loggers, task_space, live, view)


def PlannedToolPath(scenario: Scenario, model: IdentifiedModel, reference) -> np.ndarray:
    """The tool tip's planned positions (k × 3) [m]: the start, and for a task-space run the
    main trajectory from there (the approach, millimetres, is left out)."""
    p0 = model.ToolTipPose(np.asarray(scenario.robot.initial_q)).translation()
    if not isinstance(reference, TaskReferenceSource):
        return p0[None, :]
    main = reference.main_trajectory()
    taus = np.linspace(0.0, scenario.duration, 200)
    return p0 + np.array([main.position(tau) for tau in taus])


def _ForceDirection(scenario: Scenario) -> np.ndarray:
    """The world direction the force arrows are drawn about: the task's force axis, or
    into the wall (x of the wall frame) without a translational force axis."""
    ref = scenario.task_reference
    if ref.force_enabled and ref.force_axis < 3 and \
            not isinstance(scenario.controller, JOINT_CONTROLLERS):
        R_WT = RollPitchYaw(ref.task_frame_rpy).ToRotationMatrix().matrix()
        return TaskFrameWrench(1.0, ref.force_axis, R_WT)[:3]
    return RollPitchYaw(scenario.robot.wall.rpy).ToRotationMatrix().matrix()[:, 0]


def _AddMeshcat(builder, scenario: Scenario, meshcat, robot, reference, plant, instance,
                model, task_space: bool) -> tuple:
    """The robot and wall, the target frame, the tool paths, the force arrows, and the
    framed camera (module docstring); returns (camera position, target)."""
    viz = scenario.visualization
    period = 1.0 / scenario.logging.meshcat_fps
    MeshcatVisualizer.AddToBuilder(builder, robot.GetOutputPort("query_object"), meshcat,
                                   MeshcatVisualizerParams(role=Role.kIllustration,
                                                           publish_period=period))
    if task_space:
        target = builder.AddNamedSystem("target_visualizer",
                                        TargetFrameVisualizer(meshcat, period))
        builder.Connect(reference.GetOutputPort("pose_desired"), target.get_input_port())
        if viz.paths:
            paths = builder.AddNamedSystem("tool_path_visualizer", ToolPathVisualizer(
                meshcat, plant, instance, period, viz.path_spacing))
            builder.Connect(reference.GetOutputPort("pose_desired"),
                            paths.GetInputPort("pose_desired"))
            builder.Connect(robot.GetOutputPort("true_state"), paths.GetInputPort("true_state"))
    scene = ScenePoints(plant, instance, np.asarray(scenario.robot.initial_q),
                        PlannedToolPath(scenario, model, reference), scenario.robot.wall)
    position, target = FramedView(viz, scene)
    SetView(meshcat, viz.camera, position, target)
    arrows = builder.AddNamedSystem("force_arrow_visualizer", ForceArrowVisualizer(
        meshcat, plant, instance, period, viz.newtons_per_meter, viz.arrow_offset,
        _ForceDirection(scenario), position - target))
    for name in ("contact_wrench", "true_state"):
        builder.Connect(robot.GetOutputPort(name), arrows.GetInputPort(name))
    if task_space:  # a joint-space run has no desired force: its arrow stays hidden
        builder.Connect(reference.GetOutputPort("force_desired"),
                        arrows.GetInputPort("force_desired"))
    return position, target
