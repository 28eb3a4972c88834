"""`MakeControllerStation(scenario, lcm, q0)`: a scenario's references and controller behind
the LCM boundary.

The same references and controller as `simulation/diagram.MakeDiagram` (built by its
`MakeReference` and `MakeController`, wired by port name), but their `measured_state` and
`measured_wrench` come from the robot's status messages and their torque leaves as commands:

    PA10_STATUS ─▶ LcmSubscriberSystem ─▶ StatusReceiver ─measured_state, measured_wrench─┐
                                                                                          ▼
                                  reference ──desired_*, pose_desired, …──▶ controller (both
                                                                            loops of the OSC)
    PA10_COMMAND ◀── LcmPublisherSystem ◀── CommandSender ◀──────actuation─────────────────┘
                    (every controller tick, offset ε)

The references start from the measured pose q0 (the first status's q̃), as they must on a
robot whose initial state nobody sets. A safety monitor watches what the controller side can
see (the encoder state, the wrist wrench, the torque); loggers keep the status stream.
Nothing here builds or reads the truth.
"""

import dataclasses
from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import LogVectorOutput

from pa10_drake.control.multirate_osc import MultirateOsc
from pa10_drake.hardware.client import CommandSender, StatusReceiver
from pa10_drake.hardware.messages import lcmt_pa10_command, lcmt_pa10_status
from pa10_drake.model.identified_model import IdentifiedModel
from pa10_drake.scenario.scenario import JOINT_CONTROLLERS, Scenario
from pa10_drake.simulation.diagram import (
    JOINT_REFERENCE_LOGS,
    SAFETY_SIGNALS,
    TASK_REFERENCE_LOGS,
    AddSafetyMonitor,
    MakeController,
    MakeReference,
)
from pa10_drake.simulation.safety import SafetyMonitor
from pa10_drake.viewing.live_controls import PORTS as LIVE_PORTS

STATUS_LOGS = ("measured_state", "measured_wrench", "commanded_torque", "applied_torque",
               "status_word", "status_utime")


def CommandPeriod(controller) -> float:
    """How often the controller changes its torque [s]: the inner loop's period for the
    multi-rate OSC, the controller's period otherwise."""
    if isinstance(controller, MultirateOsc):
        return controller.inner_period
    return controller.period


@dataclass
class ControllerStation:
    """The built controller-side diagram and the handles its runner needs."""

    diagram: object
    controller: object
    reference: object
    safety: SafetyMonitor
    model: IdentifiedModel
    status_subscriber: LcmSubscriberSystem
    loggers: dict = field(default_factory=dict)
    task_space: bool = False


def MakeControllerStation(scenario: Scenario, lcm, q0, *,
                          wait_for_status: float = 0.0) -> ControllerStation:
    """Builds the controller side (module docstring).

    Args:
        scenario: its controller, references, identified model, friction estimate, safety,
            logging and hardware sections are used; its robot section is not (q0 replaces
            robot.initial_q).
        lcm: a DrakeLcmInterface.
        q0: the measured joint angles the references start from [rad] (7).
        wait_for_status: how long the status subscriber waits for a message when the
            simulator initialises [s, wall clock] (0: copy what has arrived).
    """
    hw = scenario.hardware
    T = CommandPeriod(scenario.controller)
    robot_cfg = dataclasses.replace(scenario.robot, initial_q=[float(x) for x in q0])
    scenario = dataclasses.replace(scenario, robot=robot_cfg)
    builder = DiagramBuilder()
    bus = builder.AddNamedSystem("lcm", LcmInterfaceSystem(lcm))
    status_sub = builder.AddNamedSystem(
        "status_subscriber",
        LcmSubscriberSystem.Make(channel=hw.status_channel, lcm_type=lcmt_pa10_status, lcm=bus,
                                 wait_for_message_on_initialization_timeout=wait_for_status))
    status = builder.AddNamedSystem(
        "status_receiver",
        StatusReceiver(channel=hw.status_channel, period=T,
                       stale_timeout=hw.watchdog_timeout))
    builder.Connect(status_sub.get_output_port(), status.GetInputPort("lcmt_pa10_status"))

    model = IdentifiedModel(scenario.identified_model)
    controller = builder.AddNamedSystem("controller", MakeController(scenario, model))
    reference = builder.AddNamedSystem("reference", MakeReference(scenario, model))
    task_space = not isinstance(scenario.controller, JOINT_CONTROLLERS)

    def Source(name: str):
        return status.GetOutputPort(name) if status.HasOutputPort(name) \
            else reference.GetOutputPort(name)

    for i in range(controller.num_input_ports()):
        port = controller.get_input_port(i)
        if port.get_name() in LIVE_PORTS:
            continue  # an operator's optional input: unconnected, the scenario's value
        builder.Connect(Source(port.get_name()), port)
    if reference.HasInputPort("measured_wrench"):
        builder.Connect(status.GetOutputPort("measured_wrench"),
                        reference.GetInputPort("measured_wrench"))

    sender = builder.AddNamedSystem("command_sender", CommandSender())
    builder.Connect(controller.GetOutputPort("actuation"), sender.GetInputPort("actuation"))
    builder.Connect(status.GetOutputPort("status_utime"), sender.GetInputPort("status_utime"))
    command_pub = builder.AddNamedSystem(
        "command_publisher",
        LcmPublisherSystem.Make(channel=hw.command_channel, lcm_type=lcmt_pa10_command, lcm=bus,
                                publish_period=T, publish_offset=hw.publish_offset))
    builder.Connect(sender.get_output_port(), command_pub.get_input_port())

    # Safety on what this side sees: the encoder state stands for the state, the wrist
    # wrench for the contact wrench.
    sees = {"true_state": "measured_state", "measured_state": "measured_state",
            "measured_wrench": "measured_wrench", "contact_wrench": "measured_wrench"}
    safety = AddSafetyMonitor(
        builder, scenario, model, (model.plant, model.instance), task_space,
        {name: status.GetOutputPort(sees[name]) for name in SAFETY_SIGNALS}, controller,
        reference)

    period = scenario.logging.period
    loggers = {name: LogVectorOutput(status.GetOutputPort(name), builder, period)
               for name in STATUS_LOGS}
    loggers["actuation"] = LogVectorOutput(controller.GetOutputPort("actuation"), builder,
                                           period)
    for name in TASK_REFERENCE_LOGS if task_space else JOINT_REFERENCE_LOGS:
        loggers[name] = LogVectorOutput(reference.GetOutputPort(name), builder, period)
    for name, logger in loggers.items():
        logger.set_name(f"log_{name}")
    diagram = builder.Build()
    diagram.set_name("pa10_controller_" + scenario.controller.kind)
    return ControllerStation(diagram, controller, reference, safety, model, status_sub,
                             loggers, task_space)
