"""`MakeDiagram(scenario, meshcat=None)`: reference → controller → robot, plus loggers.

Ports are wired by name: every controller input is fed by the robot output or the reference
output of the same name (`measured_state`, `measured_wrench`, `desired_state`,
`pose_desired`, …), so a scenario swaps controllers and references by name alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import (
    Cylinder,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.pa10 import ArmJoints
from pa10_drake.control.computed_torque import ComputedTorque, ComputedTorqueController
from pa10_drake.control.joint_pid import JointPid, JointPidController
from pa10_drake.control.multirate_osc import MakeMultirateOsc, MultirateOsc
from pa10_drake.control.osc import MakeOsc, Osc
from pa10_drake.experiments.safety import SafetyMonitor
from pa10_drake.experiments.scenario import (
    JOINT_CONTROLLERS,
    CommandDelaySteps,
    ControllerPeriod,
    Scenario,
)
from pa10_drake.model.identified_model import IdentifiedModel
from pa10_drake.references.joint import JointTrajectorySource, MakeJointTrajectory
from pa10_drake.references.task import TaskReferenceSource
from pa10_drake.truth.robot import MakeRobot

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
    loggers: dict = field(default_factory=dict)
    task_space: bool = False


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


class TargetFrameVisualizer(LeafSystem):
    """Draws the desired tool-tip pose as a triad in Meshcat (recorded with the replay).

    .. pydrake_system::
        name: target_visualizer
        input_ports:
        - pose_desired ([p [m]; quaternion wxyz], 7)
    """

    def __init__(self, meshcat, period: float):
        super().__init__()
        self._meshcat = meshcat
        self._port = self.DeclareVectorInputPort(name="pose_desired", size=7)
        for axis, color in ((0, Rgba(1, 0, 0, 1)), (1, Rgba(0, 1, 0, 1)), (2, Rgba(0, 0, 1, 1))):
            path = f"target/axis{axis}"
            meshcat.SetObject(path, Cylinder(0.003, 0.06), color)
            R = [RotationMatrix.MakeYRotation(np.pi / 2), RotationMatrix.MakeXRotation(-np.pi / 2),
                 RotationMatrix()][axis]
            offset = np.zeros(3)
            offset[axis] = 0.03
            meshcat.SetTransform(path, RigidTransform(R, offset))
        meshcat.SetObject("target/origin", Sphere(0.006), Rgba(1, 0.8, 0, 1))
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._Publish)

    def _Publish(self, context):
        x = self._port.Eval(context)
        q = x[3:7] / np.linalg.norm(x[3:7])
        X = RigidTransform(Quaternion(q), x[:3])
        self._meshcat.SetTransform("target", X, context.get_time())


def MakeDiagram(scenario: Scenario, meshcat=None) -> Station:
    """Builds the full diagram of a scenario (module docstring)."""
    builder = DiagramBuilder()
    robot_diagram, plant, instance = MakeRobot(scenario.robot, CommandDelaySteps(scenario))
    robot = builder.AddNamedSystem("robot", robot_diagram)
    model = IdentifiedModel(scenario.identified_model)
    controller = builder.AddNamedSystem("controller", MakeController(scenario, model))
    reference = builder.AddNamedSystem("reference", MakeReference(scenario, model))
    task_space = not isinstance(scenario.controller, JOINT_CONTROLLERS)

    def Source(name: str):
        if name in ROBOT_PORTS:
            return robot.GetOutputPort(name)
        return reference.GetOutputPort(name)

    for i in range(controller.num_input_ports()):
        port = controller.get_input_port(i)
        builder.Connect(Source(port.get_name()), port)
    builder.Connect(controller.GetOutputPort("actuation"), robot.GetInputPort("actuation"))
    if reference.HasInputPort("measured_wrench"):
        builder.Connect(robot.GetOutputPort("measured_wrench"),
                        reference.GetInputPort("measured_wrench"))

    joints = ArmJoints(plant, instance)
    q_lo = np.array([j.position_lower_limits()[0] for j in joints])
    q_hi = np.array([j.position_upper_limits()[0] for j in joints])
    safety = builder.AddNamedSystem(
        "safety",
        SafetyMonitor(
            scenario.safety, q_lo, q_hi, task_space=task_space,
            tip_position=lambda q: model.ToolTipPose(q).translation(),
            effort_limit=model.effort_limit,
        ),
    )
    for name in ("true_state", "measured_state", "measured_wrench", "contact_wrench"):
        builder.Connect(robot.GetOutputPort(name), safety.GetInputPort(name))
    builder.Connect(controller.GetOutputPort("actuation"), safety.GetInputPort("actuation"))
    for name in ("desired_state", "pose_desired", "approach_failed"):
        if safety.HasInputPort(name):
            builder.Connect(reference.GetOutputPort(name), safety.GetInputPort(name))

    period = scenario.logging.period
    loggers = {}
    for name in ("true_state", "measured_state", "measured_wrench", "contact_wrench",
                 "applied_torque"):
        loggers[name] = LogVectorOutput(robot.GetOutputPort(name), builder, period)
    loggers["actuation"] = LogVectorOutput(controller.GetOutputPort("actuation"), builder, period)
    ref_ports = (
        ("desired_state",)
        if not task_space
        else ("pose_desired", "velocity_desired", "force_desired", "force_selection",
              "null_posture", "contact_time")
    )
    for name in ref_ports:
        loggers[name] = LogVectorOutput(reference.GetOutputPort(name), builder, period)
    for name in loggers:
        loggers[name].set_name(f"log_{name}")

    if meshcat is not None:
        params = MeshcatVisualizerParams(role=Role.kIllustration,
                                         publish_period=1.0 / scenario.logging.meshcat_fps)
        MeshcatVisualizer.AddToBuilder(builder, robot.GetOutputPort("query_object"), meshcat,
                                       params)
        ContactVisualizer.AddToBuilder(
            builder,
            robot.GetOutputPort("contact_results"),
            robot.GetOutputPort("query_object"),
            meshcat,
            ContactVisualizerParams(publish_period=1.0 / scenario.logging.meshcat_fps,
                                    newtons_per_meter=100.0, radius=0.004),
        )
        if task_space:
            target = builder.AddNamedSystem(
                "target_visualizer",
                TargetFrameVisualizer(meshcat, 1.0 / scenario.logging.meshcat_fps),
            )
            builder.Connect(reference.GetOutputPort("pose_desired"), target.get_input_port())

    diagram = builder.Build()
    diagram.set_name("pa10_" + scenario.controller.kind)
    return Station(diagram, robot, plant, instance, controller, reference, safety, model,
                   loggers, task_space)
