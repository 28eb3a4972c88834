"""The flexible drive units (pa10_drake.truth.drive_unit) against closed forms.

Two rigs: 7 independent discs (no gravity, link inertias like the PA10's at the experiments'
pose) driven by the drive units (`plant_rate.PlantRateTruth` without a wrist sensor) through the
plant's applied generalized force, and the PA10 truth robot itself (`MakeRobot`, the default
flexible path).
"""

import math

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import RevoluteJoint, SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LogVectorOutput,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario import CommandDelaySteps, InherentLatency, LoadScenario
from pa10_drake.truth.drive import DriveConfig
from pa10_drake.truth.drive_unit import (
    AmplifierDecay,
    DriveUnitsModel,
    ImplicitLinkStiffness,
    MakeSpringCurve,
    SpringDeflection,
    SpringEnergy,
    SpringTangent,
    SpringTorque,
)
from pa10_drake.truth.friction import PA10_MOTOR_INERTIA, FrictionConfig, FrictionWarmup
from pa10_drake.truth.plant_rate import PlantRateTruth
from pa10_drake.truth.robot import MakeRobot, RobotConfig, SetRobotInitialState
from pa10_drake.truth.sensors import EncoderConfig
from pa10_drake.truth.wall import WallConfig

N = 7
J_M = np.array(PA10_MOTOR_INERTIA)  # reflected rotor inertia ρ² I_r [kg·m²]
# Link inertias of the disc rig [kg·m²]: shoulder, elbow, wrist at the experiments' pose
LINK = np.array([3.0, 3.0, 0.5, 0.5, 0.01, 0.01, 0.01])
SIGNS = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
IDEAL_DRIVE = dict(torque_constant_gain=[1.0] * N, amplifier_bandwidth_hz=0.0)
REPO_DIAGRAMS = __import__("pathlib").Path(__file__).resolve().parent.parent / "diagrams"


def DriveUnits(*args, **kwargs) -> PlantRateTruth:
    """The drive units alone: the plant-rate system without a wrist sensor."""
    return PlantRateTruth(DriveUnitsModel(*args, **kwargs))


def _Rig(h, drive, friction, command, *, link=LINK, external=None, servo_kd=None,
         servo_velocity=None, delay=0):
    """7 discs + drive units. `command`: a source system for τ_c, or None with `servo_kd`
    (a motor velocity loop τ_c = K_d (v_d − θ̇)). `external`: constant link torques."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=h, discrete_contact_approximation="sap"), builder)
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    joints = []
    for i, inertia in enumerate(link):
        body = plant.AddRigidBody(
            f"link{i + 1}", SpatialInertia(1.0, np.zeros(3), UnitInertia(*[inertia] * 3)))
        joints.append(plant.AddJoint(
            RevoluteJoint(f"joint{i + 1}", plant.world_frame(), body.body_frame(), [0, 0, 1])))
    curve = MakeSpringCurve(drive)
    k_ref = ImplicitLinkStiffness(curve, link, h)
    units = DriveUnits(drive, friction, EncoderConfig(ideal=True), time_step=h,
                       motor_inertia=J_M, effort_limit=np.full(N, 1e3),
                       implicit_stiffness=k_ref, command_delay_steps=delay)
    for joint, damping in zip(joints, units.joint_damping()):
        joint.set_default_damping_vector(np.array([damping]))
    plant.Finalize()
    builder.AddSystem(units)
    builder.Connect(plant.get_state_output_port(), units.GetInputPort("link_state"))
    force = units.GetOutputPort("generalized_force")
    if external is not None:
        adder = builder.AddSystem(Adder(2, N))
        load = builder.AddSystem(ConstantVectorSource(np.asarray(external, float)))
        builder.Connect(force, adder.get_input_port(0))
        builder.Connect(load.get_output_port(), adder.get_input_port(1))
        force = adder.get_output_port()
    builder.Connect(force, plant.get_applied_generalized_force_input_port())
    if servo_kd is not None:
        pid = builder.AddSystem(PidController(np.zeros(N), np.zeros(N), np.asarray(servo_kd)))
        desired = builder.AddSystem(ConstantVectorSource(np.r_[np.zeros(N), servo_velocity]))
        builder.Connect(units.GetOutputPort("motor_state"), pid.get_input_port_estimated_state())
        builder.Connect(desired.get_output_port(), pid.get_input_port_desired_state())
        builder.Connect(pid.get_output_port_control(), units.GetInputPort("actuation"))
        command_port = pid.get_output_port_control()
    else:
        source = builder.AddSystem(command)
        builder.Connect(source.get_output_port(0), units.GetInputPort("actuation"))
        command_port = source.get_output_port(0)
    logs = {
        "link": LogVectorOutput(plant.get_state_output_port(), builder, h),
        "motor": LogVectorOutput(units.GetOutputPort("motor_state"), builder, h),
        "applied": LogVectorOutput(units.GetOutputPort("applied_torque"), builder, h),
        "transmission": LogVectorOutput(units.GetOutputPort("transmission_torque"), builder, h),
        "command": LogVectorOutput(command_port, builder, h),
    }
    diagram = builder.Build()
    return diagram, plant, units, joints, logs


def _Simulate(rig, duration, before=None):
    diagram, plant, units, joints, logs = rig
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    if before is not None:
        before(context)
    simulator.AdvanceTo(duration)
    data = {k: log.FindLog(context).data().copy() for k, log in logs.items()}
    data["t"] = logs["link"].FindLog(context).sample_times().copy()
    return data


def _Ramp(tau, ramp=0.2):
    times = [0.0, ramp, 100.0]
    return TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        times, np.column_stack([0 * tau, tau, tau])))


# ----------------------------------------------------------------------------------------
# The spring (pure)


def test_spring_curve_closed_form():
    curve = MakeSpringCurve(DriveConfig())
    # shoulder (size 32): K1 5.4e4 to T1 29, K2 7.8e4 to T2 108, K3 9.8e4 beyond
    phi1 = 29.0 / 5.4e4
    phi2 = phi1 + (108.0 - 29.0) / 7.8e4
    cases = [(0.5 * phi1, 5.4e4 * 0.5 * phi1, 5.4e4),
             (-(phi1 + 1e-4), -(29.0 + 7.8e4 * 1e-4), 7.8e4),
             (phi2 + 2e-4, 108.0 + 9.8e4 * 2e-4, 9.8e4)]
    for phi, tau, k in cases:
        assert SpringTorque(np.full(N, phi), curve)[0] == pytest.approx(tau, rel=1e-12)
        assert SpringTangent(np.full(N, phi), curve)[0] == k
    # continuity at the breakpoints; odd
    for b in (curve.phi1, curve.phi2):
        np.testing.assert_allclose(SpringTorque(b * (1 - 1e-12), curve),
                                   SpringTorque(b * (1 + 1e-12), curve), rtol=1e-9)
    x = np.linspace(-3e-3, 3e-3, 7)
    np.testing.assert_array_equal(SpringTorque(-x, curve), -SpringTorque(x, curve))
    # the deflection is the inverse of the torque, in every segment
    for tau in (1.0, 20.0, 60.0, 150.0, -90.0):
        t = np.full(N, tau)
        np.testing.assert_allclose(SpringTorque(SpringDeflection(t, curve), curve), t,
                                   rtol=1e-12)
    # the energy is ∫ τ_s dφ (trapezoid on a fine grid across all three segments)
    grid = np.linspace(0.0, 3e-3, 30001)
    tau = np.array([SpringTorque(np.full(N, g), curve) for g in grid])
    integral = np.trapezoid(tau, grid, axis=0)
    np.testing.assert_allclose(SpringEnergy(np.full(N, 3e-3), curve), integral, rtol=1e-6)


def test_config_refuses_unordered_breakpoints():
    with pytest.raises(ConfigError, match=r"^stiffness_t2\[0\]"):
        DriveConfig(stiffness_t2=[20.0] + [108.0] * 6)
    with pytest.raises(ConfigError, match="^amplifier_bandwidth_hz"):
        DriveConfig(amplifier_bandwidth_hz=-1.0)


# ----------------------------------------------------------------------------------------
# Statics and the locked-motor mode


def test_static_deflection_under_constant_load_on_the_nonlinear_curve():
    """Links locked, a constant command in each of the three segments: the motors settle
    at φ = τ_s⁻¹(τ_c) and the drives transmit τ_c."""
    h = 5e-4
    drive = DriveConfig(**IDEAL_DRIVE)
    tau = np.array([20.0, 80.0, 60.0, -10.0, 5.0, 10.0, -5.0])  # segments 1 2 3 1 2 3 2
    curve = MakeSpringCurve(drive)
    segment = np.where(np.abs(tau) <= curve.T1, 1, np.where(np.abs(tau) <= curve.T2, 2, 3))
    assert list(segment) == [1, 2, 3, 1, 2, 3, 2]
    rig = _Rig(h, drive, FrictionConfig(enabled=False), _Ramp(tau, 0.05))
    plant, joints = rig[1], rig[3]

    def Lock(context):
        for joint in joints:
            joint.Lock(plant.GetMyMutableContextFromRoot(context))

    data = _Simulate(rig, 1.5, Lock)
    phi = data["motor"][:N, -1] - data["link"][:N, -1]
    np.testing.assert_allclose(phi, SpringDeflection(tau, curve), rtol=1e-5)
    np.testing.assert_allclose(data["transmission"][:, -1], tau, rtol=1e-5)
    np.testing.assert_allclose(data["link"][:N, -1], 0.0, atol=1e-12)  # locked


def test_pa10_holds_its_pose_at_static_equilibrium():
    """The default truth robot commanded its gravity torque: the drives start deflected by
    τ_s⁻¹(g(q₀)) and nothing moves (friction off: no stiction to hide a drift)."""
    config = RobotConfig(
        initial_q=[0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0], wall=WallConfig(enabled=False),
        drive=DriveConfig(**IDEAL_DRIVE), friction=FrictionConfig(enabled=False),
        encoders=EncoderConfig(ideal=True))
    robot, plant, instance = MakeRobot(config)
    builder = DiagramBuilder()
    builder.AddSystem(robot)
    scratch = plant.CreateDefaultContext()
    plant.SetPositions(scratch, instance, np.asarray(config.initial_q))
    g = -plant.CalcGravityGeneralizedForces(scratch)
    source = builder.AddSystem(ConstantVectorSource(g))
    builder.Connect(source.get_output_port(), robot.GetInputPort("actuation"))
    link = LogVectorOutput(robot.GetOutputPort("true_state"), builder, 5e-4)
    motor = LogVectorOutput(robot.GetOutputPort("motor_state"), builder, 5e-4)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    SetRobotInitialState(plant, instance, simulator.get_mutable_context(), config)
    simulator.AdvanceTo(0.5)
    q = link.FindLog(simulator.get_context()).data()[:N]
    theta = motor.FindLog(simulator.get_context()).data()[:N]
    np.testing.assert_allclose(q - np.asarray(config.initial_q)[:, None], 0.0, atol=1e-9)
    curve = MakeSpringCurve(config.drive)
    np.testing.assert_allclose(theta[:, -1] - q[:, -1], SpringDeflection(g, curve), rtol=1e-6,
                               atol=1e-12)
    assert abs(g[1]) > 40.0  # the shoulder carries the arm: segment 2 of its curve


@pytest.mark.parametrize("joint", [0, 2, 4, 6])
def test_locked_motor_link_rings_at_sqrt_k_over_i(joint):
    """The PA10 upright (q = 0: joints 1, 3, 5, 7 vertical, no gravity stiffness), all other
    joints locked, motors "locked" (inertia ×1e6), undamped spring: the link released with a
    small velocity rings at √(K1/I_link), I_link = M_jj of the plant (no rotor) at the pose,
    within 2 %. h = 1e-4 (ωh ≤ 0.6: the scheme's own frequency error (ωh)²/24 < 2 %)."""
    h = 1e-4
    drive = DriveConfig(**IDEAL_DRIVE, transmission_damping=[0.0] * N,
                        motor_inertia_scale=1e6)
    config = RobotConfig(
        plant=MultibodyPlantConfig(time_step=h, discrete_contact_approximation="lagged"),
        initial_q=[0.0] * N, wall=WallConfig(enabled=False), drive=drive,
        friction=FrictionConfig(enabled=False), encoders=EncoderConfig(ideal=True))
    robot, plant, instance = MakeRobot(config)
    builder = DiagramBuilder()
    builder.AddSystem(robot)
    builder.Connect(builder.AddSystem(ConstantVectorSource(np.zeros(N))).get_output_port(),
                    robot.GetInputPort("actuation"))
    log = LogVectorOutput(robot.GetOutputPort("true_state"), builder, h)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    simulator.Initialize()
    inertia = plant.CalcMassMatrix(plant_context)[joint, joint]
    omega = math.sqrt(drive.stiffness_k1[joint] / inertia)
    v0 = 0.3 * (drive.stiffness_t1[joint] / drive.stiffness_k1[joint]) * omega  # in K1
    for i, j in enumerate(plant.GetJointIndices(instance)):
        if i != joint and plant.get_joint(j).num_velocities() == 1:
            plant.get_joint(j).Lock(plant_context)
    v = np.zeros(N)
    v[joint] = v0
    plant.SetVelocities(plant_context, instance, v)
    units = diagram.GetSubsystemByName("robot").GetSubsystemByName("plant_rate_truth")
    units.SetMotorState(units.GetMyMutableContextFromRoot(context), np.zeros(N), np.zeros(N))
    periods = 12
    simulator.AdvanceTo(periods * 2 * math.pi / omega)
    data = log.FindLog(context)
    t, q = data.sample_times(), data.data()[joint]
    # upward zero crossings of q (the link swings about the motor's angle 0)
    up = np.flatnonzero((q[:-1] < 0) & (q[1:] >= 0))
    t_up = t[up] - q[up] * (t[up + 1] - t[up]) / (q[up + 1] - q[up])
    measured = 2 * math.pi / np.mean(np.diff(t_up))
    assert len(up) >= periods - 2
    assert measured == pytest.approx(omega, rel=0.02), (inertia, omega, measured)
    assert np.abs(q).max() < drive.stiffness_t1[joint] / drive.stiffness_k1[joint]  # in K1


# ----------------------------------------------------------------------------------------
# Friction at the motor


def _MotorFriction(**kwargs) -> FrictionConfig:
    """The default friction without ripple, load dependence or warm-up (levels exact)."""
    return FrictionConfig(ripple=[], load_coefficient=[0.0] * N,
                          warmup=FrictionWarmup(enabled=False), **kwargs)


@pytest.mark.parametrize("h", [5e-4, 1e-3])
def test_motor_sticks_below_breakaway_and_slides_above(h):
    """τ_c ramped (1 s) to 0.9 / 1.1 × Fs(1 ± α) and held 0.3 s: below, the motors stay in
    presliding (|θ| < 3 Fs/σ0) and at rest; above, every motor slides, both directions.
    (A fast ramp to 0.9 Fs breaks the light wrist motors loose: their presliding velocity
    reaches vs and the level drops towards Fc < 0.9 Fs — LuGre physics, hence the slow ramp.)"""
    friction = _MotorFriction()
    drive = DriveConfig(**IDEAL_DRIVE)
    level = np.array(friction.static) * (1 + np.array(friction.asymmetry) * SIGNS)
    sigma0 = np.array(friction.bristle_stiffness)
    data = _Simulate(_Rig(h, drive, friction, _Ramp(0.9 * SIGNS * level, 1.0)), 1.3)
    theta, theta_dot = data["motor"][:N], data["motor"][N:]
    assert np.abs(theta_dot[:, -int(0.1 / h):]).max() < 1e-3
    assert np.all(np.abs(theta[:, -1]) < 3 * level / sigma0)
    data = _Simulate(_Rig(h, drive, friction, _Ramp(1.1 * SIGNS * level, 1.0)), 1.3)
    theta, theta_dot = data["motor"][:N], data["motor"][N:]
    assert np.all(SIGNS * theta_dot[:, -1] > 0.05)
    assert np.all(SIGNS * theta[:, -1] > 30 * level / sigma0)


def test_friction_level_rises_with_the_transmitted_load():
    """Motors velocity-servoed towards 1 rad/s (≫ vs) against a constant link load τ_e: in
    steady sliding the drive transmits −τ_e and the command is
    −τ_e + (Fc + c_L|τ_e|)(1 + α) + σ2 θ̇ (c_L = 0.15), within 1 %."""
    h = 5e-4
    friction = FrictionConfig(ripple=[], warmup=FrictionWarmup(enabled=False))
    drive = DriveConfig(**IDEAL_DRIVE)
    external = np.array([-40.0, 0.0, -20.0, 0.0, -1.0, 0.0, 0.5])  # [N·m] on the links
    kd = J_M / h  # K_d h/J_m = 1: a stable explicit velocity loop
    data = _Simulate(_Rig(h, drive, friction, None, external=external, servo_kd=kd,
                          servo_velocity=np.full(N, 1.0)), 1.5)
    window = data["t"] > 1.0
    theta_dot = data["motor"][N:, window].mean(axis=1)
    assert np.all(theta_dot > 0.1)  # sliding forwards, ≫ vs
    load = data["transmission"][:, window].mean(axis=1)
    np.testing.assert_allclose(load, -external, atol=1e-3 * 40)
    c_L = np.array(friction.load_coefficient)
    expected = (-external + (np.array(friction.coulomb) + c_L * np.abs(external))
                * (1 + np.array(friction.asymmetry)) + np.array(friction.viscous) * theta_dot)
    command = data["command"][:, window].mean(axis=1)
    np.testing.assert_allclose(command, expected, rtol=1e-2)
    # the loaded shoulder needs 6 N·m (×1.05) more friction torque than its unloaded twin
    assert command[0] - (-external[0]) - (command[1] - 0.0) == pytest.approx(
        0.15 * 40.0 * 1.05, rel=0.05)


# ----------------------------------------------------------------------------------------
# Energy


def _Energy(data, drive, link):
    curve = MakeSpringCurve(drive)
    J = J_M[:, None] * drive.motor_inertia_scale
    theta, theta_dot = data["motor"][:N], data["motor"][N:]
    q, v = data["link"][:N], data["link"][N:]
    phi = theta - q
    spring = np.stack([SpringEnergy(phi[:, k], curve) for k in range(phi.shape[1])], axis=1)
    return 0.5 * J * theta_dot**2 + 0.5 * link[:, None] * v**2 + spring


def _WindowPeaks(E, h, window=0.05):
    chunk = int(round(window / h))
    return np.stack([E[:, k:k + chunk].max(axis=1)
                     for k in range(1, E.shape[1] - chunk + 1, chunk)], axis=1)


@pytest.mark.parametrize("h", [5e-4, 1e-3])
def test_drive_never_creates_energy(h):
    """Free vibration from a deflection beyond T2 (all three segments swept every cycle),
    no command, E = ½J_m θ̇² + ½J_l q̇² + ∫τ_s dφ. Undamped and frictionless the scheme
    (symplectic Euler) neither gains nor loses energy over the cycles: the peak energy of
    every 0.05 s window (≥ 3 periods) stays within the scheme's O(ωh) swing about the start,
    the last window's as high as the first's (within 8 %: the two masses trade energy on
    the nonlinear spring). With the default damping and friction the window
    peaks only fall. The wrist roll's link inertia 3e-4 kg·m² puts its mode above Nyquist
    (implicit coupling k_ref = K3): damped, never grown."""
    link = np.array([3.0, 3.0, 0.5, 0.5, 0.01, 0.01, 3e-4])
    drive0 = DriveConfig(**IDEAL_DRIVE, transmission_damping=[0.0] * N)
    curve = MakeSpringCurve(drive0)
    phi0 = 1.3 * curve.phi2  # beyond T2

    def Deflect(rig):
        units = rig[2]

        def Set(context):
            units.SetMotorState(units.GetMyMutableContextFromRoot(context), phi0,
                                np.zeros(N))
        return Set

    zero = ConstantVectorSource(np.zeros(N))
    rig = _Rig(h, drive0, FrictionConfig(enabled=False), zero, link=link)
    data = _Simulate(rig, 0.5, Deflect(rig))
    E0 = SpringEnergy(phi0, curve)
    peaks = _WindowPeaks(_Energy(data, drive0, link), h)
    explicit = ImplicitLinkStiffness(curve, link, h) == 0
    assert not explicit[6] and explicit[:6].all()
    omega_h = np.sqrt(np.array(drive0.stiffness_k3) * (1 / J_M + 1 / link)) * h
    # symplectic Euler on an oscillator keeps ½v² + ½ω²x² − (h/2)ω² x v: the true energy
    # swings within (1 ± ωh/2) of it
    bound = ((1 + omega_h / 2) / (1 - omega_h / 2))[:, None] * E0[:, None]
    assert np.all(peaks[explicit] <= bound[explicit])
    assert np.all(peaks[explicit, -1] >= 0.92 * peaks[explicit, 0])  # no loss …
    assert np.all(peaks[explicit, -1] <= 1.08 * peaks[explicit, 0])  # … and no gain
    assert np.all(np.diff(peaks[6]) <= 1e-12) and peaks[6, -1] < 0.5 * E0[6]
    # Damped, with friction: the window peaks never rise
    drive = DriveConfig(**IDEAL_DRIVE)
    rig = _Rig(h, drive, FrictionConfig(), ConstantVectorSource(np.zeros(N)), link=link)
    data = _Simulate(rig, 0.5, Deflect(rig))
    peaks = _WindowPeaks(_Energy(data, drive, link), h)
    assert np.all(np.diff(peaks, axis=1) <= 1e-12)
    assert np.all(peaks[:, -1] < 0.5 * E0)


# ----------------------------------------------------------------------------------------
# The torque path


def _Units(h, bandwidth, delay):
    drive = DriveConfig(torque_constant_gain=[1.03] * N, amplifier_bandwidth_hz=bandwidth)
    units = DriveUnits(drive, FrictionConfig(enabled=False), EncoderConfig(ideal=True),
                       time_step=h, motor_inertia=J_M, effort_limit=np.full(N, 1e3),
                       implicit_stiffness=np.zeros(N), command_delay_steps=delay)
    context = units.CreateDefaultContext()
    units.GetInputPort("link_state").FixValue(context, np.zeros(2 * N))
    units.GetInputPort("actuation").FixValue(context, np.zeros(N))
    units.ExecuteInitializationEvents(context)
    return units, context


def _StepResponse(h, bandwidth, delay, steps, tau=10.0):
    units, context = _Units(h, bandwidth, delay)
    units.GetInputPort("actuation").FixValue(context, np.full(N, tau))
    out = []
    for k in range(steps):
        update = units.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update)
        context.SetTime((k + 1) * h)
        out.append(units.GetOutputPort("applied_torque").Eval(context)[0])
    return np.array(out)


def test_amplifier_lag_step_response():
    """τ_a,k = k_t τ_c (1 − β^k), β = e^(−2π f h): 63.2 % after 1/(2π f); and the rigid
    truth's `LinearSystem` amplifier gives the same sequence."""
    h, f = 5e-4, 1000.0
    beta = AmplifierDecay(f, h)
    assert beta == pytest.approx(math.exp(-2 * math.pi * f * h))
    k = np.arange(1, 21)
    expected = 1.03 * 10.0 * (1.0 - beta**k)
    np.testing.assert_allclose(_StepResponse(h, f, 0, 20), expected, rtol=1e-12)
    # without lag the torque is immediate
    np.testing.assert_allclose(_StepResponse(h, 0.0, 0, 3), 10.3, rtol=1e-14)
    # 1/(2π f) = 0.159 ms: at f = 100 Hz, 1.59 ms ≈ 3.18 steps; interpolate → 63.2 %
    response = _StepResponse(h, 100.0, 0, 10) / 10.3
    t = k[:10] * h
    assert np.interp(1 / (2 * math.pi * 100.0), t, response) == pytest.approx(
        1 - math.exp(-1), abs=0.02)
    # The rigid path: saturation → k_t → LinearSystem(β)
    config = RobotConfig(drive=DriveConfig(elastic=False, torque_constant_gain=[1.03] * N,
                                           amplifier_bandwidth_hz=f),
                         wall=WallConfig(enabled=False), friction=FrictionConfig(enabled=False))
    robot, plant, instance = MakeRobot(config)
    context = robot.CreateDefaultContext()
    robot.GetInputPort("actuation").FixValue(context, np.full(N, 10.0))
    amplifier = robot.GetSubsystemByName("amplifier")
    sub = amplifier.GetMyMutableContextFromRoot(context)
    out = []
    for _ in range(20):
        sub.SetDiscreteState(amplifier.EvalUniquePeriodicDiscreteUpdate(sub))
        out.append(robot.GetOutputPort("applied_torque").Eval(context)[0])
    np.testing.assert_allclose(out, expected, rtol=1e-12)


def test_one_period_command_delay():
    """With `command_delay_steps` = 1 the amplifier sees each command one plant step later:
    the response is the undelayed one shifted by exactly one step."""
    h = 5e-4
    undelayed = _StepResponse(h, 1000.0, 0, 12)
    delayed = _StepResponse(h, 1000.0, 1, 12)
    assert delayed[0] == 0.0
    np.testing.assert_allclose(delayed[1:], undelayed[:-1], rtol=1e-12)
    delayed2 = _StepResponse(h, 1000.0, 2, 12)
    np.testing.assert_allclose(delayed2[2:], undelayed[:-2], rtol=1e-12)


def test_controller_latency_maps_to_command_delay():
    """`controller.latency` = the sensors' sample-and-hold (one plant step with motor
    encoders) + whole plant steps; the default (null) adds nothing; off-grid is refused."""
    path = REPO_DIAGRAMS / "fig4_line.yaml"
    scenario = LoadScenario(filename=path, scenario_name="multirate")
    h = scenario.robot.plant.time_step
    assert InherentLatency(scenario) == h and CommandDelaySteps(scenario) == 0
    scenario = LoadScenario(filename=path, scenario_name="multirate",
                            scenario_text=f"{{controller: {{latency: {3 * h}}}}}")
    assert CommandDelaySteps(scenario) == 2
    with pytest.raises(ConfigError, match="controller.latency"):
        LoadScenario(filename=path, scenario_name="multirate",
                     scenario_text=f"{{controller: {{latency: {1.5 * h}}}}}")
    with pytest.raises(ConfigError, match="controller.latency"):
        LoadScenario(filename=path, scenario_name="multirate",
                     scenario_text="{controller: {latency: 0.0}}")


@pytest.mark.parity
@pytest.mark.parametrize("case", ["default", "delay2", "ideal_encoders", "friction_off"])
def test_compiled_kernel_equals_the_numpy_step(case):
    """`drive_kernel.DriveStep` (numba) and `DriveUnitsModel.StepNumPy` give the same state from
    random states, commands and link states, over many steps (to round-off)."""
    from pa10_drake.truth.drive_kernel import CompiledDriveStep

    if CompiledDriveStep is None:
        pytest.skip("numba not installed: the drive units run their NumPy step")
    h = 5e-4
    friction = FrictionConfig(enabled=case != "friction_off",
                              warmup=FrictionWarmup(time_since_power_on=100.0))
    encoders = EncoderConfig(ideal=case == "ideal_encoders", period=1e-3)
    units = DriveUnits(DriveConfig(), friction, encoders, time_step=h, motor_inertia=J_M,
                       effort_limit=np.array([158.0, 158, 68, 68, 17, 17, 17]),
                       implicit_stiffness=np.array([0, 0, 0, 0, 0, 0, 5.7e3]),
                       command_delay_steps=2 if case == "delay2" else 0)
    rng = np.random.default_rng(5)
    context = units.CreateDefaultContext()
    private, measured, _ = units.state_groups()
    size = context.get_discrete_state(private).size()
    s_numpy = s_kernel = rng.normal(scale=1e-3, size=size)
    s_numpy[8 * N] = s_kernel[8 * N] = 0.0  # the encoder count
    m_numpy = m_kernel = rng.normal(scale=1e-3, size=2 * N)
    for k in range(400):
        cmd = rng.normal(scale=30.0, size=N) * (k % 50 < 25)  # slides and sticks
        link = np.r_[rng.normal(scale=1e-3, size=N), rng.normal(scale=0.3, size=N)]
        t = k * h
        s_numpy, m_numpy, f_numpy = units.drives().StepOnce(s_numpy, m_numpy, cmd, link, t + h,
                                                   compiled=False)
        s_kernel, m_kernel, f_kernel = units.drives().StepOnce(s_kernel, m_kernel, cmd, link, t + h,
                                                      compiled=True)
        np.testing.assert_allclose(s_kernel, s_numpy, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(m_kernel, m_numpy, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(f_kernel, f_numpy, rtol=1e-9, atol=1e-12)
