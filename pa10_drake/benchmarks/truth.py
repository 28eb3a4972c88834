"""The truth robot's own cost: the default truth under constant gravity-holding torques (no
controller), against the bare MultibodyPlant it is built on, in the same run; and both again
pressed against the wall (`TruthRobotContactCost`): what a run costs before any controller,
reference, safety check or log is added — the floor under every real-time factor.

    truth: {"rtf", "us_per_step", "plant_only_us_per_step", ..., "contact": {...}}
"""

from __future__ import annotations

import time

import numpy as np

from pa10_drake.benchmarks.mujoco_job import TIP_RADIUS
from pa10_drake.truth.robot import MakeRobot, RobotConfig, SetRobotInitialState

FIG4_START = [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]  # [rad] diagrams/fig4_line.yaml


def _Time(simulator, duration: float, settle: float = 0.0) -> float:
    """Wall seconds of `duration` simulated after `Initialize` and `settle` s untimed."""
    simulator.Initialize()
    if settle > 0.0:
        simulator.AdvanceTo(settle)
    t0 = time.perf_counter()
    simulator.AdvanceTo(simulator.get_context().get_time() + duration)
    return time.perf_counter() - t0


def _GravityTorque(plant, instance, q) -> np.ndarray:
    return -plant.CalcGravityGeneralizedForces(_Posed(plant, instance, q))


def _Bare(config: RobotConfig):
    """The truth's MultibodyPlant alone in a diagram: (builder, plant, instance), finalized."""
    from pydrake.multibody.plant import AddMultibodyPlant
    from pydrake.systems.framework import DiagramBuilder

    from pa10_drake.common.pa10 import ParsePa10
    from pa10_drake.truth.wall import AddWall

    builder = DiagramBuilder()
    bare, _ = AddMultibodyPlant(config.plant, builder)
    instance = ParsePa10(bare)
    if config.wall.enabled:
        AddWall(bare, config.wall)
    bare.Finalize()
    return builder, bare, instance


def TruthRobotCost(config: RobotConfig | None = None, duration: float = 2.0,
                   repeats: int = 3) -> dict:
    """Real-time factor and µs per plant step of `MakeRobot(config)` (default: the default
    truth at the Fig 4 start pose) commanded its gravity torque, and of its MultibodyPlant
    alone (same plant config, PA10 and wall, no drive units, friction or sensors; the rotors'
    inertia on the joints; actuation = gravity). Best of `repeats` runs of `duration` s."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    config = config or RobotConfig(initial_q=list(FIG4_START))
    h = config.plant.time_step
    steps = duration / h

    # The truth robot, held by constant torques
    builder = DiagramBuilder()
    robot, plant, instance = MakeRobot(config)
    builder.AddSystem(robot)
    tau = _GravityTorque(plant, instance, config.initial_q)
    source = builder.AddSystem(ConstantVectorSource(tau))
    builder.Connect(source.get_output_port(), robot.GetInputPort("actuation"))
    diagram = builder.Build()
    truth_s = []
    for _ in range(repeats):
        simulator = Simulator(diagram)
        SetRobotInitialState(plant, instance, simulator.get_mutable_context(), config)
        truth_s.append(_Time(simulator, duration))
    q_end = plant.GetPositions(plant.GetMyContextFromRoot(simulator.get_context()), instance)

    # The plant alone
    builder, bare, bare_instance = _Bare(config)
    tau_bare = _GravityTorque(bare, bare_instance, config.initial_q)
    source = builder.AddSystem(ConstantVectorSource(tau_bare))
    builder.Connect(source.get_output_port(), bare.get_actuation_input_port(bare_instance))
    diagram = builder.Build()
    plant_s = []
    for _ in range(repeats):
        simulator = Simulator(diagram)
        context = bare.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        bare.SetPositions(context, bare_instance, np.asarray(config.initial_q))
        plant_s.append(_Time(simulator, duration))
    best, best_plant = min(truth_s), min(plant_s)
    return {
        "rtf": duration / best,
        "us_per_step": best / steps * 1e6,
        "plant_only_us_per_step": best_plant / steps * 1e6,
        "plant_only_rtf": duration / best_plant,
        "time_step": h,
        "simulated_s": duration,
        "repeats": repeats,
        "elastic": config.drive.elastic,
        "held_drift_rad": float(np.abs(q_end - np.asarray(config.initial_q)).max()),
        "what": "default truth (MakeRobot) at the Fig 4 start pose, commanded its gravity "
                "torque, no controller; plant_only: its MultibodyPlant alone (PA10 + wall)",
    }


def _Posed(plant, instance, q):
    """A context of `plant` at positions q."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, instance, np.asarray(q, float))
    return context


def _Pressing(plant, instance, q, push: float) -> np.ndarray:
    """τ = −g(q) + J_tipᵀ [push, 0, 0]: gravity held and the tip (the URDF's `tool_tip`
    frame) pushed along world +x (into the wall) by `push` [N]."""
    from pydrake.multibody.tree import JacobianWrtVariable

    context = _Posed(plant, instance, q)
    J = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, plant.GetFrameByName("tool_tip", instance),
        np.zeros(3), plant.world_frame(), plant.world_frame())
    return -plant.CalcGravityGeneralizedForces(context) + J.T @ np.array([push, 0.0, 0.0])


def _TipX(plant, instance, q) -> float:
    """World x of the tip (the probe sphere's centre) at q [m]."""
    tip = plant.GetFrameByName("tool_tip", instance)
    return float(tip.CalcPoseInWorld(_Posed(plant, instance, q)).translation()[0])


def _ContactForce(plant, plant_context) -> float:
    """|Σ f| of the plant's point contacts now [N] (0 without contact)."""
    results = plant.get_contact_results_output_port().Eval(plant_context)
    f = np.zeros(3)
    for i in range(results.num_point_pair_contacts()):
        f += results.point_pair_contact_info(i).contact_force()
    return float(np.linalg.norm(f))


def TruthRobotContactCost(config: RobotConfig | None = None, duration: float = 1.0,
                          repeats: int = 3, push: float = 10.0) -> dict:
    """`TruthRobotCost` in contact: the wall's face moved to touch the tip at the Fig 4 / Fig
    7 start pose (the wall of `config` otherwise: its stiffness, dissipation, friction), the
    truth robot commanded its gravity torque plus Jᵀ of `push` [N] into the wall, no
    controller; and its bare MultibodyPlant under the same torque. Best of `repeats` runs of
    `duration` s after 0.1 s of settling onto the wall; the contact force at the end says the
    tip stayed on it."""
    from dataclasses import replace

    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    config = config or RobotConfig(initial_q=list(FIG4_START))
    h = config.plant.time_step
    settle = 0.1
    steps = duration / h
    _, probe, probe_instance = _Bare(config)
    face_x = _TipX(probe, probe_instance, config.initial_q) + TIP_RADIUS
    wall = replace(config.wall, position=[face_x, *config.wall.position[1:]])
    config = replace(config, wall=wall)

    def Time(diagram, plant, set_state):
        seconds, force = [], 0.0
        for _ in range(repeats):
            simulator = Simulator(diagram)
            set_state(simulator.get_mutable_context())
            seconds.append(_Time(simulator, duration, settle))
            force = _ContactForce(plant, plant.GetMyContextFromRoot(simulator.get_context()))
        return min(seconds), force

    builder = DiagramBuilder()
    robot, plant, instance = MakeRobot(config)
    builder.AddSystem(robot)
    source = builder.AddSystem(ConstantVectorSource(
        _Pressing(plant, instance, config.initial_q, push)))
    builder.Connect(source.get_output_port(), robot.GetInputPort("actuation"))
    best, force = Time(builder.Build(), plant,
                       lambda root: SetRobotInitialState(plant, instance, root, config))

    builder, bare, bare_instance = _Bare(config)
    source = builder.AddSystem(ConstantVectorSource(
        _Pressing(bare, bare_instance, config.initial_q, push)))
    builder.Connect(source.get_output_port(), bare.get_actuation_input_port(bare_instance))

    def SetBare(root):
        bare.SetPositions(bare.GetMyMutableContextFromRoot(root), bare_instance,
                          np.asarray(config.initial_q))

    best_plant, force_plant = Time(builder.Build(), bare, SetBare)
    return {
        "rtf": duration / best,
        "us_per_step": best / steps * 1e6,
        "plant_only_rtf": duration / best_plant,
        "plant_only_us_per_step": best_plant / steps * 1e6,
        "contact_force_N": force,
        "plant_only_contact_force_N": force_plant,
        "push_N": push,
        "time_step": h,
        "simulated_s": duration,
        "repeats": repeats,
        "what": f"as the free case, the wall's face moved to the tip (x = {face_x:.4f} m) and "
                f"{push:g} N pushed into it by Jᵀ; timed after {settle:g} s of settling",
    }
