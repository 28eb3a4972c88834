"""The truth robot: PA10-7C + wrist sensor + probe, a compliant wall, drives, friction, sensors.

`MakeRobot(config)` returns a Diagram that a controller can only reach through what a real
arm offers — torque commands in, encoder and F/T readings out — plus truth outputs for
logging:

.. pydrake_system::
    name: robot
    input_ports:
    - actuation (7 joint torque commands [N·m])
    output_ports:
    - measured_state ([q̃; ṽ] from the encoders, 14 [rad, rad/s]; on the motors with
      flexible drives)
    - measured_wrench (wrist F/T reading: tool on environment, [f; n about tip], world, 6)
    - true_state ([q; v] of the links, 14; logging only)
    - motor_state ([θ; θ̇] of the motors, link units, 14; = true_state when rigid)
    - contact_wrench (true wrench on the wall, same convention; logging only)
    - applied_torque (the motors' torque after saturation, torque-constant error and the
      amplifier's lag [N·m], 7)
    - transmission_torque (the torque the drives put on the links [N·m], 7)
    - query_object, contact_results, body_poses (visualisation and logging)

Default (flexible drives, docs/truth.md): one `PlantRateTruth` system (`plant_rate.py`), one
update per plant step, holds the amplifiers, motors, motor-side LuGre friction,
harmonic-drive springs and motor encoders (`drive_unit.py`), samples the wrist F/T sensor
(`sensors.py`) and gives the contact-wrench truth; the plant has no actuators' rotor inertia
(it is in the drive units), no friction and, in free space, no SAP constraint; the drives'
torque enters as applied generalized force, with the joint damping
`PlantRateTruth.joint_damping()`.

Rigid (`drive: {elastic: false}`, diagrams/fragments/truth_rigid.yaml): saturation and
torque-constant error (C++), optional amplifier lag (a discrete `LinearSystem`), the joint
friction at the joints with its stiff part implicit through SAP (`joint_friction.py`), and
the `JointEncoders` on the joints, the wrist F/T sensor and the contact wrench as their own
systems (`sensors.py`).

Both: a discrete MultibodyPlant (SAP family solver) with the PA10 welded to the world and a
box wall welded at the scenario's pose. A command delay
line of `command_delay_steps` plant steps (the controller's latency beyond the encoders'
sample-and-hold) sits before the amplifier.
"""


from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    DiscreteTimeDelay,
    LinearSystem,
    Multiplexer,
    PassThrough,
)

from pa10_drake.common.config_check import CheckChoice, CheckFinite, CheckLength, CheckPositive
from pa10_drake.common.pa10 import ArmJoints, ParsePa10
from pa10_drake.truth.drive import AddDrive, DriveConfig
from pa10_drake.truth.drive_unit import (
    AmplifierDecay,
    DriveUnitsModel,
    ImplicitLinkStiffness,
    JointDamping,
    MakeSpringCurve,
)
from pa10_drake.truth.friction import FrictionConfig
from pa10_drake.truth.joint_friction import (
    AddJointFrictionActuators,
    ConnectJointFriction,
    JointFriction,
)
from pa10_drake.truth.plant_rate import PlantRateTruth
from pa10_drake.truth.sensors import (
    ContactWrench,
    EncoderConfig,
    ForceSensorConfig,
    JointEncoders,
    WristForceSensor,
    WristSensorModel,
)
from pa10_drake.truth.wall import AddWall, WallConfig

N_JOINTS = 7


def DefaultPlantConfig() -> MultibodyPlantConfig:
    """Drake's MultibodyPlantConfig for the truth: discrete at 5e-4 s, SAP-family solver
    ("lagged": Hunt–Crossley dissipation for point contact; needed for the implicit PD
    friction actuators; "sap" and "similar" also work, TAMSI does not)."""
    return MultibodyPlantConfig(time_step=5e-4, discrete_contact_approximation="lagged")


SAP_APPROXIMATIONS = ("sap", "similar", "lagged")


@dataclass
class RobotConfig:
    """Everything about the truth robot (the controllers never see any of it)."""

    plant: MultibodyPlantConfig = field(default_factory=DefaultPlantConfig)
    # Initial joint angles [rad] (a documented pose away from singularities; see diagrams/).
    initial_q: list[float] = field(
        default_factory=lambda: [0.0, 0.5236, 0.0, 1.5708, 0.0, 1.0472, 0.0]
    )
    initial_v: list[float] = field(default_factory=lambda: [0.0] * N_JOINTS)  # [rad/s]
    wall: WallConfig = field(default_factory=WallConfig)
    drive: DriveConfig = field(default_factory=DriveConfig)
    friction: FrictionConfig = field(default_factory=FrictionConfig)
    encoders: EncoderConfig = field(default_factory=EncoderConfig)
    ft_sensor: ForceSensorConfig = field(default_factory=ForceSensorConfig)

    def __post_init__(self):
        CheckPositive("plant", "time_step", self.plant.time_step)
        CheckChoice("plant", "discrete_contact_approximation",
                    self.plant.discrete_contact_approximation, SAP_APPROXIMATIONS)
        CheckLength("", "initial_q", self.initial_q, N_JOINTS)
        CheckFinite("", "initial_q", self.initial_q)
        CheckLength("", "initial_v", self.initial_v, N_JOINTS)
        CheckFinite("", "initial_v", self.initial_v)


def _GravityTorque(plant, instance):
    """q → gravity torque of the truth plant (the drive's physical initial state only)."""
    context = plant.CreateDefaultContext()

    def torque(q):
        plant.SetPositions(context, instance, q)
        return -plant.CalcGravityGeneralizedForces(context)

    return torque


def LinkInertia(q_list) -> np.ndarray:
    """The links' own inertia about each joint (mass-matrix diagonal without the rotors),
    the smallest over the poses `q_list` [kg·m²]."""
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(0.0)
    instance = ParsePa10(plant)
    for i in range(1, 8):
        plant.GetJointActuatorByName(f"joint{i}_motor", instance).set_default_rotor_inertia(0.0)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    out = np.full(N_JOINTS, np.inf)
    for q in q_list:
        plant.SetPositions(context, instance, np.asarray(q, float))
        out = np.minimum(out, np.diag(plant.CalcMassMatrix(context)))
    return out


def MakeRobot(config: RobotConfig, command_delay_steps: int = 0,
              external_torque: bool = False):
    """Builds the robot Diagram (module docstring). Returns (diagram, plant, instance).

    Args:
        config: the truth.
        command_delay_steps: plant steps the torque command waits before the amplifier.
        external_torque: also export an input `external_torque` (7, [N·m]): torques an
            experiment applies to the links from outside (weights on a lever), added to the
            plant's applied generalized force.
    """
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(config.plant, builder)
    plant.set_name("plant")
    instance = ParsePa10(plant)
    if config.wall.enabled:
        AddWall(plant, config.wall)
    joints = ArmJoints(plant, instance)
    motors = [plant.GetJointActuatorByName(f"joint{i}_motor", instance) for i in range(1, 8)]
    effort_limit = np.array([a.effort_limit() for a in motors])
    h = config.plant.time_step
    elastic = config.drive.elastic
    if elastic:
        # The rotors live in the drive units: take ρ² I_r out of the plant; the joints carry
        # the drive units' joint damping; no friction in the plant.
        J_m = np.array([a.default_gear_ratio() ** 2 * a.default_rotor_inertia() for a in motors])
        for a in motors:
            a.set_default_rotor_inertia(0.0)
        link_inertia = LinkInertia([config.initial_q, np.zeros(N_JOINTS)])
        k_ref = ImplicitLinkStiffness(MakeSpringCurve(config.drive), link_inertia, h)
        for joint, damping in zip(joints, JointDamping(config.drive, k_ref, h)):
            joint.set_default_damping_vector(np.array([damping]))
    elif config.friction.enabled:
        # Friction element (before Finalize): PD-only friction actuators + joint damping.
        AddJointFrictionActuators(plant, instance, joints, config.friction, effort_limit)
    plant.Finalize()
    state_port = plant.get_state_output_port(instance)
    n_act = plant.num_actuated_dofs(instance)

    if elastic:
        drives = DriveUnitsModel(
            config.drive, config.friction, config.encoders, time_step=h, motor_inertia=J_m,
            effort_limit=effort_limit, implicit_stiffness=k_ref,
            static_torque=_GravityTorque(plant, instance),  # start at static equilibrium
            command_delay_steps=command_delay_steps)
        units = builder.AddNamedSystem("plant_rate_truth", PlantRateTruth(
            drives, WristSensorModel(plant, config.ft_sensor), plant))
        builder.ExportInput(units.GetInputPort("actuation"), "actuation")
        builder.Connect(state_port, units.GetInputPort("link_state"))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        units.GetInputPort("reaction_forces"))
        builder.Connect(plant.get_contact_results_output_port(),
                        units.GetInputPort("contact_results"))
        builder.Connect(plant.get_generalized_contact_forces_output_port(instance),
                        units.GetInputPort("generalized_contact_forces"))
        if external_torque:
            adder = builder.AddNamedSystem("external_torque_sum", Adder(2, N_JOINTS))
            builder.Connect(units.GetOutputPort("generalized_force"), adder.get_input_port(0))
            builder.ExportInput(adder.get_input_port(1), "external_torque")
            builder.Connect(adder.get_output_port(),
                            plant.get_applied_generalized_force_input_port())
        else:
            builder.Connect(units.GetOutputPort("generalized_force"),
                            plant.get_applied_generalized_force_input_port())
        zeros = builder.AddNamedSystem("motor_actuation_zero",
                                       ConstantVectorSource(np.zeros(n_act)))
        builder.Connect(zeros.get_output_port(), plant.get_actuation_input_port(instance))
        measured = units.GetOutputPort("measured_state")
        applied = units.GetOutputPort("applied_torque")
        transmission = units.GetOutputPort("transmission_torque")
        motor_state = units.GetOutputPort("motor_state")
        wrench = units.GetOutputPort("measured_wrench")
        contact_wrench = units.GetOutputPort("contact_wrench")
    else:
        # Command delay → saturation → torque-constant error → amplifier lag
        drive_in, drive_out = AddDrive(builder, config.drive, effort_limit)
        if command_delay_steps:
            delay = builder.AddNamedSystem("command_delay", DiscreteTimeDelay(
                update_sec=h, delay_time_steps=int(command_delay_steps), vector_size=N_JOINTS))
            builder.Connect(delay.get_output_port(), drive_in)
            drive_in = delay.get_input_port()
        if config.drive.amplifier_bandwidth_hz > 0:
            beta = AmplifierDecay(config.drive.amplifier_bandwidth_hz, h)
            lag = builder.AddNamedSystem("amplifier", LinearSystem(
                A=beta * np.eye(N_JOINTS), B=(1 - beta) * np.eye(N_JOINTS),
                C=np.eye(N_JOINTS), D=np.zeros((N_JOINTS, N_JOINTS)), time_period=h))
            builder.Connect(drive_out, lag.get_input_port())
            drive_out = lag.get_output_port()
        builder.ExportInput(drive_in, "actuation")
        if external_torque:
            builder.ExportInput(plant.get_applied_generalized_force_input_port(),
                                "external_torque")
        passthrough = builder.AddNamedSystem("applied_torque", PassThrough(N_JOINTS))
        builder.Connect(drive_out, passthrough.get_input_port())
        applied = transmission = passthrough.get_output_port()
        motor_state = state_port
        if n_act > N_JOINTS:
            # Friction actuators carry zero feed-forward; their force is the implicit PD term.
            mux = builder.AddNamedSystem("actuation_mux",
                                         Multiplexer([N_JOINTS, n_act - N_JOINTS]))
            zeros = builder.AddNamedSystem(
                "friction_feedforward", ConstantVectorSource(np.zeros(n_act - N_JOINTS)))
            builder.Connect(applied, mux.get_input_port(0))
            builder.Connect(zeros.get_output_port(), mux.get_input_port(1))
            builder.Connect(mux.get_output_port(), plant.get_actuation_input_port(instance))
        else:
            builder.Connect(applied, plant.get_actuation_input_port(instance))
        if config.friction.enabled:
            friction = builder.AddNamedSystem(
                "friction", JointFriction(config.friction, h, effort_limit))
            ConnectJointFriction(builder, plant, instance, friction)
            builder.Connect(applied, friction.GetInputPort("load_torque"))
        if config.encoders.ideal:
            measured = state_port
        else:
            encoders = builder.AddNamedSystem("encoders", JointEncoders(config.encoders))
            builder.Connect(state_port, encoders.get_input_port())
            measured = encoders.GetOutputPort("measured_state")
        ft = builder.AddNamedSystem("ft_sensor", WristForceSensor(plant, config.ft_sensor))
        builder.Connect(plant.get_reaction_forces_output_port(),
                        ft.GetInputPort("reaction_forces"))
        builder.Connect(state_port, ft.GetInputPort("link_state"))
        wrench = ft.GetOutputPort("measured_wrench")
        cw = builder.AddNamedSystem("contact_wrench", ContactWrench(plant))
        builder.Connect(plant.get_contact_results_output_port(),
                        cw.GetInputPort("contact_results"))
        builder.Connect(plant.get_body_poses_output_port(), cw.GetInputPort("body_poses"))
        contact_wrench = cw.get_output_port()

    builder.ExportOutput(state_port, "true_state")
    builder.ExportOutput(measured, "measured_state")
    builder.ExportOutput(motor_state, "motor_state")
    builder.ExportOutput(wrench, "measured_wrench")
    builder.ExportOutput(contact_wrench, "contact_wrench")

    builder.ExportOutput(applied, "applied_torque")
    builder.ExportOutput(transmission, "transmission_torque")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    diagram = builder.Build()
    diagram.set_name("robot")
    return diagram, plant, instance


def SetRobotInitialState(plant, instance, root_context, config: RobotConfig) -> None:
    """Sets the truth plant's initial joint state from the config (root diagram context)."""
    plant_context = plant.GetMyMutableContextFromRoot(root_context)
    plant.SetPositions(plant_context, instance, np.asarray(config.initial_q))
    plant.SetVelocities(plant_context, instance, np.asarray(config.initial_v))
