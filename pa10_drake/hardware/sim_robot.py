"""`MakeSimRobot(scenario, lcm)`: the simulated PA10 behind the LCM boundary.

The truth robot of the scenario (arm, drive, friction, encoders, wrist sensor, wall;
`truth/robot.py`) with a driver in front of it, as a real PA10's servo amplifiers and
controller cabinet would be:

    PA10_COMMAND ─▶ LcmSubscriberSystem ─▶ CommandReceiver ─actuation─▶ robot
                                              ▲ measured_state           │
    PA10_STATUS ◀── LcmPublisherSystem ◀── StatusSender ◀── measured_state, measured_wrench,
                   (every T_enc, offset ε)                  applied_torque, status_word, …

The driver ticks at the encoder period T_enc; the status of the sample at t_k is published at
t_k + ε (`hardware.publish_offset`). The driver's gravity model for the watchdog hold is the
nominal PA10 (the URDF's inertias, `IdentifiedModel` with `exact: true`): what a real
driver's cabinet would hold, which on the simulated arm is the truth's own.

.. pydrake_system::
    name: sim_robot
    output_ports:
    - true_state, contact_wrench (truth, for the robot's own log only)
"""

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import LogVectorOutput

from pa10_drake.hardware.driver import CommandReceiver, StatusSender
from pa10_drake.hardware.messages import lcmt_pa10_command, lcmt_pa10_status
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig
from pa10_drake.scenario.scenario import Scenario
from pa10_drake.truth.robot import MakeRobot, SetRobotInitialState

# What the robot side logs (its own record; the controller side logs what it receives).
ROBOT_LOGS = ("true_state", "measured_state", "contact_wrench", "applied_torque")
DRIVER_LOGS = ("actuation", "status_word", "command_utime", "round_trip")


@dataclass
class SimRobot:
    """The built robot-side diagram and the handles its runner needs."""

    diagram: object
    plant: object
    instance: object
    receiver: CommandReceiver
    loggers: dict = field(default_factory=dict)

    status_publisher: object = None

    def SetInitialState(self, root_context, scenario: Scenario) -> None:
        SetRobotInitialState(self.plant, self.instance, root_context, scenario.robot)

    def PublishFirstStatus(self, scenario: Scenario) -> None:
        """Publishes the status of the initial state (t = 0) once, from a context of its own,
        as a robot that is already running has before a controller connects."""
        context = self.diagram.CreateDefaultContext()
        self.SetInitialState(context, scenario)
        self.diagram.ExecuteInitializationEvents(context)
        self.status_publisher.ForcedPublish(
            self.status_publisher.GetMyContextFromRoot(context))


def MakeSimRobot(scenario: Scenario, lcm) -> SimRobot:
    """Builds the robot side (module docstring) on the DrakeLcmInterface `lcm`."""
    hw = scenario.hardware
    T = scenario.robot.encoders.period
    builder = DiagramBuilder()
    robot_diagram, plant, instance = MakeRobot(scenario.robot)
    robot = builder.AddNamedSystem("robot", robot_diagram)
    bus = builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))

    # Command in: the latest message, the watchdog, the hold torque.
    command_sub = builder.AddNamedSystem(
        "command_subscriber",
        LcmSubscriberSystem.Make(channel=hw.command_channel, lcm_type=lcmt_pa10_command,
                                 lcm=bus))
    driver_model = IdentifiedModel(IdentifiedModelConfig(exact=True))
    receiver = builder.AddNamedSystem(
        "command_receiver",
        CommandReceiver(period=T, gravity=driver_model.Gravity,
                        effort_limit=driver_model.effort_limit,
                        watchdog_timeout=hw.watchdog_timeout))
    builder.Connect(command_sub.get_output_port(), receiver.GetInputPort("lcmt_pa10_command"))
    builder.Connect(robot.GetOutputPort("measured_state"), receiver.GetInputPort("measured_state"))
    builder.Connect(receiver.GetOutputPort("actuation"), robot.GetInputPort("actuation"))

    # Status out, every encoder sample.
    sender = builder.AddNamedSystem("status_sender", StatusSender())
    for name in ("measured_state", "measured_wrench", "applied_torque"):
        builder.Connect(robot.GetOutputPort(name), sender.GetInputPort(name))
    builder.Connect(receiver.GetOutputPort("actuation"), sender.GetInputPort("commanded_torque"))
    for name in ("status_word", "command_utime"):
        builder.Connect(receiver.GetOutputPort(name), sender.GetInputPort(name))
    status_pub = builder.AddNamedSystem(
        "status_publisher",
        LcmPublisherSystem.Make(channel=hw.status_channel, lcm_type=lcmt_pa10_status, lcm=bus,
                                publish_period=T, publish_offset=hw.publish_offset))
    builder.Connect(sender.get_output_port(), status_pub.get_input_port())

    period = scenario.logging.period
    loggers = {name: LogVectorOutput(robot.GetOutputPort(name), builder, period)
               for name in ROBOT_LOGS}
    for name in DRIVER_LOGS:
        loggers[name] = LogVectorOutput(receiver.GetOutputPort(name), builder, period)
    for name, logger in loggers.items():
        logger.set_name(f"log_{name}")
    diagram = builder.Build()
    diagram.set_name("sim_robot")
    return SimRobot(diagram, plant, instance, receiver, loggers, status_pub)
