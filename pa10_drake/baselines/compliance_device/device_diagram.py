"""The device's plant (carrier, stage, load-cell weld, probe, wall) and its Diagram; its logs
for `simulation.runner.Run`, which runs it like any PA10 scenario."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, Cylinder, ProximityProperties, Sphere
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    PdControllerGains,
    PrismaticJoint,
    SpatialInertia,
    WeldJoint,
)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, MatrixGain

from pa10_drake.baselines.compliance_device.device_config import (
    CARRIER_POSITION,
    LOAD_CELL_OFFSET,
    TIP_FRICTION,
    TIP_OFFSET,
    TIP_RADIUS,
    TIP_STIFFNESS,
    ComplianceDevice,
)
from pa10_drake.baselines.compliance_device.systems import (
    CarrierServo,
    DeviceForceController,
    LoadCell,
    PneumaticActuator,
)
from pa10_drake.truth.sensors import ContactWrench
from pa10_drake.truth.wall import AddWall


class ComplianceDeviceHandles(NamedTuple):
    plant: MultibodyPlant
    scene_graph: object
    carrier_instance: object
    device_instance: object
    controller: DeviceForceController
    carrier_servo: CarrierServo
    loggers: dict  # name → VectorLogSink


def _AddDeviceActuators(plant: MultibodyPlant, config: ComplianceDevice, carrier_x,
                        stage_y) -> None:
    """The carrier's servo, the stage's pneumatic force and its seal friction (in that
    order: `stage_pneumatic` is the stage's first actuator)."""
    # Carrier servo: implicit PD + feed-forward (u = −K_p(x − x_d) − K_d(ẋ − ẋ_d) + u_ff)
    servo = plant.AddJointActuator("carrier_servo", carrier_x, config.carrier_effort_limit)
    servo.set_controller_gains(PdControllerGains(p=config.carrier_kp, d=config.carrier_kd))
    # Pneumatic force (feed-forward only), then the implicit Coulomb seal friction
    plant.AddJointActuator(
        "stage_pneumatic", stage_y, max(abs(config.force_min), abs(config.force_max))
    )
    if config.coulomb_friction > 0.0:
        friction = plant.AddJointActuator("stage_friction", stage_y, config.coulomb_friction)
        friction.set_controller_gains(PdControllerGains(p=0.0, d=config.coulomb_damping))


def _RegisterDeviceGeometry(plant: MultibodyPlant, carrier, stage, tool, tip) -> None:
    """The probe tip's contact geometry and the device's visuals."""
    # Probe tip: the PA10 probe's contact properties
    props = ProximityProperties()
    AddContactMaterial(
        dissipation=0.0,
        point_stiffness=TIP_STIFFNESS,
        friction=CoulombFriction(TIP_FRICTION, TIP_FRICTION),
        properties=props,
    )
    props.AddProperty("material", "relaxation_time", 0.0)
    X_TP = tip.GetFixedPoseInBodyFrame()
    plant.RegisterCollisionGeometry(tool, X_TP, Sphere(TIP_RADIUS), "tool_tip_collision", props)
    # Visuals
    plant.RegisterVisualGeometry(
        carrier,
        RigidTransform(),
        Box(0.2, 0.15, 0.15),
        "carrier_visual",
        np.array([0.9, 0.55, 0.1, 1.0]),
    )
    plant.RegisterVisualGeometry(
        stage,
        RigidTransform([0.0, 0.0, 0.0]),
        Box(0.08, 0.06, 0.08),
        "stage_visual",
        np.array([0.3, 0.3, 0.3, 1.0]),
    )
    rod = RigidTransform(RollPitchYaw(-math.pi / 2.0, 0.0, 0.0), [0.0, TIP_OFFSET / 2.0, 0.0])
    plant.RegisterVisualGeometry(
        tool, rod, Cylinder(0.008, TIP_OFFSET), "probe_visual", np.array([0.95, 0.5, 0.1, 1.0])
    )
    plant.RegisterVisualGeometry(
        tool, X_TP, Sphere(TIP_RADIUS), "tip_visual", np.array([0.8, 0.1, 0.1, 1.0])
    )


def AddComplianceDevicePlant(plant: MultibodyPlant, config: ComplianceDevice):
    """Adds the carrier, the stage, the load-cell weld and the probe to `plant` (before
    Finalize; the wall is `robot.AddWall`).

    Model instances: `carrier` (joint `carrier_x`, PD actuator `carrier_servo`) and
    `compliance_device` (joint `stage_y`, actuators `stage_pneumatic` then `stage_friction`,
    weld `load_cell_weld`, bodies `stage`, `tool`, frame `tool_tip`). Default positions:
    x = 0, y = `stage_initial_extension`.

    Returns:
        (carrier_instance, device_instance).
    """
    carrier_instance = plant.AddModelInstance("carrier")
    device_instance = plant.AddModelInstance("compliance_device")
    carrier = plant.AddRigidBody(
        "carrier",
        carrier_instance,
        SpatialInertia.SolidBoxWithMass(config.carrier_mass, 0.2, 0.15, 0.15),
    )
    stage = plant.AddRigidBody(
        "stage",
        device_instance,
        SpatialInertia.SolidBoxWithMass(config.stage_mass, 0.08, 0.06, 0.08),
    )
    # Probe: a solid rod along +y from the load cell to the tip, about its origin To
    M_TTcm = SpatialInertia.SolidCylinderWithMass(
        config.probe_mass, 0.02, TIP_OFFSET, [0.0, 1.0, 0.0]
    )
    tool = plant.AddRigidBody("tool", device_instance, M_TTcm.Shift([0.0, -TIP_OFFSET / 2.0, 0.0]))
    tip = plant.AddFrame(
        FixedOffsetFrame("tool_tip", tool.body_frame(), RigidTransform([0.0, TIP_OFFSET, 0.0]))
    )
    X_WCarrier0 = RigidTransform(CARRIER_POSITION)
    carrier_x = plant.AddJoint(
        PrismaticJoint(
            "carrier_x",
            plant.AddFrame(FixedOffsetFrame("carrier_rail", plant.world_frame(), X_WCarrier0)),
            carrier.body_frame(),
            [1.0, 0.0, 0.0],
        )
    )
    stage_y = plant.AddJoint(
        PrismaticJoint(
            "stage_y",
            carrier.body_frame(),
            stage.body_frame(),
            [0.0, 1.0, 0.0],
            pos_lower_limit=0.0,
            pos_upper_limit=config.stroke,
            damping=config.viscous_friction,
        )
    )
    plant.AddJoint(
        WeldJoint(
            "load_cell_weld",
            plant.AddFrame(
                FixedOffsetFrame(
                    "load_cell", stage.body_frame(), RigidTransform([0.0, LOAD_CELL_OFFSET, 0.0])
                )
            ),
            tool.body_frame(),
            RigidTransform(),
        )
    )
    _AddDeviceActuators(plant, config, carrier_x, stage_y)
    _RegisterDeviceGeometry(plant, carrier, stage, tool, tip)
    carrier_x.set_default_translation(0.0)
    stage_y.set_default_translation(config.stage_initial_extension)
    return carrier_instance, device_instance


def _AddCarrierServo(builder: DiagramBuilder, plant: MultibodyPlant, config: ComplianceDevice,
                     carrier_instance) -> CarrierServo:
    """The arm's interpolator: the carrier's implicit-PD desired state and feed-forward."""
    moving_mass = config.carrier_mass + config.stage_mass + config.probe_mass
    servo = builder.AddNamedSystem(
        "carrier_servo",
        CarrierServo(
            x0=0.0,
            distance=config.motion_distance,
            duration=config.motion_duration,
            start_delay=config.motion_start_delay,
            moving_mass=moving_mass,
            period=config.carrier_period,
        ),
    )
    builder.Connect(
        servo.GetOutputPort("desired_state"), plant.get_desired_state_input_port(carrier_instance)
    )
    builder.Connect(
        servo.GetOutputPort("feedforward_force"), plant.get_actuation_input_port(carrier_instance)
    )
    return servo


def _AddForceModule(builder: DiagramBuilder, plant: MultibodyPlant, config: ComplianceDevice,
                    device_instance, servo: CarrierServo) -> tuple:
    """The module's loop: load cell → force controller → pneumatic actuator → the stage's
    actuation; returns (load_cell, controller, pneumatic)."""
    n_stage_actuators = plant.num_actuated_dofs(device_instance)
    T = config.controller_period
    # load cell → controller → pneumatic → [F_act; 0 (friction actuator)]
    load_cell = builder.AddNamedSystem("load_cell", LoadCell(plant, config.load_cell))
    builder.Connect(
        plant.get_reaction_forces_output_port(), load_cell.GetInputPort("reaction_forces")
    )
    builder.Connect(plant.get_body_poses_output_port(), load_cell.GetInputPort("body_poses"))
    controller = builder.AddNamedSystem("device_controller", DeviceForceController(config))
    builder.Connect(
        load_cell.GetOutputPort("measured_force"), controller.GetInputPort("measured_force")
    )
    builder.Connect(
        plant.get_state_output_port(device_instance), controller.GetInputPort("stage_state")
    )
    builder.Connect(controller.GetOutputPort("contact_time"), servo.GetInputPort("contact_time"))
    pneumatic = builder.AddNamedSystem(
        "pneumatic",
        PneumaticActuator(
            time_constant=config.pressure_time_constant,
            period=T,
            force_min=config.force_min,
            force_max=config.force_max,
        ),
    )
    builder.Connect(
        controller.GetOutputPort("force_command"), pneumatic.GetInputPort("force_command")
    )
    to_actuation = builder.AddNamedSystem(
        "stage_actuation", MatrixGain(np.eye(n_stage_actuators, 1))
    )
    builder.Connect(pneumatic.GetOutputPort("force"), to_actuation.get_input_port())
    builder.Connect(to_actuation.get_output_port(), plant.get_actuation_input_port(device_instance))
    # The friction actuator's PD needs a desired state: ẏ_d = 0 (p = 0, so y_d is unused)
    zeros = builder.AddNamedSystem(
        "stage_desired_state", ConstantVectorSource(np.zeros(2 * n_stage_actuators))
    )
    builder.Connect(zeros.get_output_port(), plant.get_desired_state_input_port(device_instance))
    return load_cell, controller, pneumatic


def MakeComplianceDeviceDiagram(config: ComplianceDevice, meshcat=None):
    """Builds the benchmark Diagram (module docstring).

    Args:
        config: the benchmark.
        meshcat: a Meshcat to visualise on (created by the caller), or None.

    Returns:
        (diagram, ComplianceDeviceHandles). Exported outputs: contact_force,
        measured_force, force_desired, force_command, actuator_force, carrier_state,
        stage_state, contact_time.
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=config.time_step,
            discrete_contact_approximation=config.discrete_contact_approximation,
            contact_model="point",
        ),
        builder,
    )
    plant.set_name("plant")
    carrier_instance, device_instance = AddComplianceDevicePlant(plant, config)
    AddWall(plant, config.wall)
    plant.Finalize()

    servo = _AddCarrierServo(builder, plant, config, carrier_instance)
    load_cell, controller, pneumatic = _AddForceModule(builder, plant, config,
                                                       device_instance, servo)

    # Truth: the force the probe exerts on the wall ("JR3 under the workpiece")
    truth = builder.AddNamedSystem("contact_wrench", ContactWrench(plant))
    builder.Connect(plant.get_contact_results_output_port(), truth.GetInputPort("contact_results"))
    builder.Connect(plant.get_body_poses_output_port(), truth.GetInputPort("body_poses"))

    outputs = {
        "contact_force": truth.get_output_port(),
        "measured_force": load_cell.GetOutputPort("measured_force"),
        "force_desired": controller.GetOutputPort("force_desired"),
        "force_command": controller.GetOutputPort("force_command"),
        "actuator_force": pneumatic.GetOutputPort("force"),
        "carrier_state": plant.get_state_output_port(carrier_instance),
        "carrier_desired_state": servo.GetOutputPort("desired_state"),
        "stage_state": plant.get_state_output_port(device_instance),
        "contact_time": controller.GetOutputPort("contact_time"),
    }
    loggers = {}
    for name, port in outputs.items():
        builder.ExportOutput(port, name)
        loggers[name] = LogVectorOutput(port, builder, publish_period=config.log_period)
        loggers[name].set_name(f"log_{name}")

    if meshcat is not None:
        from pydrake.visualization import AddDefaultVisualization

        AddDefaultVisualization(builder=builder, meshcat=meshcat)
    diagram = builder.Build()
    diagram.set_name("compliance_device_benchmark")
    handles = ComplianceDeviceHandles(
        plant, scene_graph, carrier_instance, device_instance, controller, servo, loggers
    )
    return diagram, handles


def DeviceLogs(handles: ComplianceDeviceHandles, root) -> dict:
    """The device run's logs: t, forces (N×3, world), carrier and stage motion."""
    def Data(name: str) -> tuple[np.ndarray, np.ndarray]:
        log = handles.loggers[name].FindLog(root)
        return log.sample_times().copy(), log.data().T.copy()

    t, contact = Data("contact_force")
    n = len(t)
    logs = {"t": t, "contact_force": contact[:, :3]}
    for name in ("measured_force", "force_desired"):
        logs[name] = Data(name)[1][:n, :3]
    carrier, stage = Data("carrier_state")[1][:n], Data("stage_state")[1][:n]
    logs.update(
        {
            "carrier_x": carrier[:, 0],
            "carrier_v": carrier[:, 1],
            "carrier_x_desired": Data("carrier_desired_state")[1][:n, 0],
            "stage_y": stage[:, 0],
            "stage_v": stage[:, 1],
            "force_command": Data("force_command")[1][:n, 0],
            "actuator_force": Data("actuator_force")[1][:n, 0],
        }
    )
    return logs

