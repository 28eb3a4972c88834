"""Tests of pa10_drake.truth.friction: closed forms, 7 independent 1-DOF discs in a SAP plant.

The test plant is 7 frictional discs (no gravity), each on its own revolute joint with the
documented PA10 effective inertia (0.8 … 4.0 kg·m² for the big joints, 0.006–0.016 for the
wrist), so every test covers the big joints and the wrist joints at once.
"""

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import (
    PdControllerGains,
    RevoluteJoint,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LogVectorOutput,
    MatrixGain,
    Sine,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario_files import DumpYaml, ReadScenarioFile
from pa10_drake.truth.friction import (
    N_JOINTS,
    PA10_COULOMB,
    PA10_EFFECTIVE_INERTIA,
    PA10_MOTOR_INERTIA,
    PA10_STATIC_RATIO,
    WAVE_GENERATOR_FREQUENCY,
    BristleRelaxationRate,
    CoulombWarmup,
    CriticalBristleDamping,
    FrictionConfig,
    FrictionLevel,
    FrictionWarmup,
    LuGreAnchorStep,
    LuGreBristleStep,
    LuGreSteadyState,
    MakeFrictionParams,
    RippleFactor,
    RippleHarmonic,
    StribeckCurve,
    ViscousWarmup,
    WarmupFactor,
)
from pa10_drake.truth.joint_friction import (
    AddJointFrictionActuators,
    ConnectJointFriction,
    FrictionDesiredStateMatrix,
    JointFriction,
    MotorActuationMatrix,
)

REPO = Path(__file__).resolve().parent.parent
STEPS = [1e-4, 5e-4]  # plant time steps under test [s]
INERTIA = np.array(PA10_EFFECTIVE_INERTIA)  # [kg·m²]
SIGNS = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])  # test both directions (± levels)


def RigidFriction(**kwargs) -> FrictionConfig:
    """The rigid truth's joint friction (diagrams/fragments/truth_rigid.yaml: Fc 8/4/1 N·m,
    Fs = 1.4 Fc, vs 0.02, σ2 10/5/2, σ1 critical against the joint-side inertia, no load
    dependence, no warm-up): the discs below carry that joint-side inertia."""
    fragment = ReadScenarioFile(REPO / "diagrams" / "fragments" / "truth_rigid.yaml")
    config = yaml_load_typed(schema=FrictionConfig, data=DumpYaml(fragment["robot"]["friction"]),
                             defaults=FrictionConfig())
    return dataclasses.replace(config, **kwargs)


def _NoRipple(**kwargs) -> FrictionConfig:
    return RigidFriction(ripple=[], **kwargs)


@dataclasses.dataclass
class _Rig:
    diagram: object
    plant: object
    model_instance: object
    friction: object
    state_log: object
    friction_log: object
    bristle_log: object


def _BuildDiscs(
    h,
    config,
    torque_source=None,
    drive_damping=None,
    drive_velocity=None,
    log=True,
    python=True,
    sampled=True,
):
    """7 discs; motors `jointN_motor` (then friction actuators); motor torque from a source.

    With `drive_damping`, the motors are PD velocity servos (p = 0, d = drive_damping)
    towards `drive_velocity`, and the desired state is wired by hand. `python=False` (for the
    benchmark only) replaces JointFriction by a constant zero desired state.
    """
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=h, discrete_contact_approximation="sap", use_sampled_output_ports=sampled
        ),
        builder,
    )
    pa10 = plant.AddModelInstance("pa10")
    plant.mutable_gravity_field().set_gravity_vector(np.zeros(3))
    joints = []
    for i, inertia in enumerate(INERTIA):
        body = plant.AddRigidBody(
            f"link{i + 1}", pa10, SpatialInertia(1.0, np.zeros(3), UnitInertia(*[inertia] * 3))
        )
        joints.append(
            plant.AddJoint(
                RevoluteJoint(f"joint{i + 1}", plant.world_frame(), body.body_frame(), [0, 0, 1])
            )
        )
    for joint in joints:
        motor = plant.AddJointActuator(joint.name() + "_motor", joint, 1e4)
        if drive_damping is not None:
            motor.set_controller_gains(PdControllerGains(p=0.0, d=drive_damping))
    AddJointFrictionActuators(plant, pa10, joints, config)
    plant.Finalize()
    friction = None
    if config.enabled and not python:
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(4 * N_JOINTS)))
        builder.Connect(zero.get_output_port(), plant.get_desired_state_input_port(pa10))
    elif config.enabled:
        friction = builder.AddNamedSystem("joint_friction", JointFriction(config, h))
        if drive_damping is None:
            ConnectJointFriction(builder, plant, pa10, friction)
        else:
            nu = plant.num_actuators(pa10)
            selector = builder.AddSystem(MatrixGain(FrictionDesiredStateMatrix(plant, pa10)))
            motor_xd = np.zeros(2 * nu)
            motor_xd[nu : nu + N_JOINTS] = drive_velocity  # vd of motors 0…6
            constant = builder.AddSystem(ConstantVectorSource(motor_xd))
            adder = builder.AddSystem(Adder(2, 2 * nu))
            builder.Connect(plant.get_state_output_port(pa10), friction.GetInputPort("state"))
            builder.Connect(friction.GetOutputPort("desired_state"), selector.get_input_port())
            builder.Connect(selector.get_output_port(), adder.get_input_port(0))
            builder.Connect(constant.get_output_port(), adder.get_input_port(1))
            builder.Connect(adder.get_output_port(), plant.get_desired_state_input_port(pa10))
    actuation = builder.AddSystem(MatrixGain(MotorActuationMatrix(plant, pa10)))
    source = builder.AddSystem(torque_source or ConstantVectorSource(np.zeros(N_JOINTS)))
    builder.Connect(source.get_output_port(0), actuation.get_input_port())
    builder.Connect(actuation.get_output_port(), plant.get_actuation_input_port(pa10))
    state_log = friction_log = bristle_log = None
    if log:
        state_log = LogVectorOutput(plant.get_state_output_port(pa10), builder, publish_period=h)
    if log and friction is not None:
        friction_log = LogVectorOutput(
            friction.GetOutputPort("desired_state"), builder, publish_period=h
        )
        bristle_log = LogVectorOutput(
            friction.GetOutputPort("bristle_deflection"), builder, publish_period=h
        )
    return _Rig(builder.Build(), plant, pa10, friction, state_log, friction_log, bristle_log)


def _Run(rig, duration, q0=None):
    context = rig.diagram.CreateDefaultContext()
    plant_context = rig.plant.GetMyMutableContextFromRoot(context)
    if q0 is not None:
        rig.plant.SetPositions(plant_context, rig.model_instance, q0)
    simulator = Simulator(rig.diagram, context)
    simulator.AdvanceTo(duration)
    x_log = rig.state_log.FindLog(context)
    w_log = rig.friction_log.FindLog(context) if rig.friction_log else None
    return (
        x_log.sample_times().copy(),
        x_log.data().copy(),
        None if w_log is None else w_log.data().copy(),
    )


def _RampThenHold(tau, ramp):
    times = [0.0, ramp, 100.0]
    return TrajectorySource(
        PiecewisePolynomial.FirstOrderHold(times, np.column_stack([0 * tau, tau, tau]))
    )


# ----------------------------------------------------------------------------------------
# Config


@pytest.mark.parametrize(
    "field, value",
    [
        ("coulomb", [-1.0] + [1.0] * 6),
        ("static", [1.0] * 7),  # Fs = 1 < Fc = 8 on joint 1
        ("stribeck_velocity", [0.0] + [0.02] * 6),
        ("stribeck_velocity", [-0.02] * 7),
        ("bristle_stiffness", [0.0] + [1e4] * 6),
        ("bristle_stiffness", [-1e4] * 7),
        ("viscous", [1.0] * 6),  # wrong length
    ],
)
def test_config_rejects_bad_values(field, value):
    # The config names its own field; the loader puts it in place (robot.friction.…).
    with pytest.raises(ConfigError, match=rf"^{field}(\[\d\])?:"):
        FrictionConfig(**{field: value})


def test_config_wrong_length_says_seven():
    with pytest.raises(ConfigError, match="^coulomb: expected 7 values, got 6"):
        FrictionConfig(coulomb=[1.0] * 6)


def test_config_defaults_and_yaml():
    config = FrictionConfig()
    # Sourced defaults (docs/truth.md): Fc cold 7.8 / 4.9 / 1.6 N·m, Fs = 1.3 Fc, vs = 0.01
    assert config.coulomb == PA10_COULOMB == [7.8, 7.8, 4.9, 4.9, 1.6, 1.6, 1.6]
    assert config.static == pytest.approx([PA10_STATIC_RATIO * f for f in PA10_COULOMB])
    assert config.stribeck_velocity == [0.01] * 7
    assert config.load_coefficient == [0.15] * 7
    assert config.warmup.enabled and config.warmup.time_since_power_on == 1800.0
    # σ1 = 2√(σ0 J_m) against the motor's reflected inertia: joint 7: 2√(1e4 · 0.00575)
    assert config.bristle_damping[6] == pytest.approx(2.0 * math.sqrt(1e4 * PA10_MOTOR_INERTIA[6]))
    assert CriticalBristleDamping([1e4], [0.01]) == pytest.approx([20.0])
    loaded = yaml_load_typed(
        schema=FrictionConfig,
        data="""
        coulomb: [2.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0]
        ripple:
          - amplitude: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
            frequency: 1.0
            phase: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        warmup: {time_constant: 600.0}
        """,
    )
    assert loaded.coulomb == [2.0] * 7 and loaded.ripple[0].frequency == 1.0
    assert loaded.warmup.time_constant == 600.0 and loaded.warmup.enabled
    # yaml_load_typed assigns fields after __post_init__: the builders validate again.
    bad = yaml_load_typed(schema=FrictionConfig, data="coulomb: [-2.0, 2, 2, 2, 2, 2, 2]")
    with pytest.raises(ConfigError, match=r"^coulomb\[0\]:"):
        MakeFrictionParams(bad)


# ----------------------------------------------------------------------------------------
# Pure functions


def test_stribeck_curve_closed_form():
    Fc, Fs, vs, delta, sigma2 = 8.0, 11.2, 0.02, 2.0, 10.0
    v = np.array([0.0, 0.02, -0.04, 1.0])
    # v = vs:   8 + 3.2 e^(−1) + 10·0.02 = 9.37722
    # v = −2vs: −(8 + 3.2 e^(−4)) − 0.4 = −8.45861
    # v = 1:    8 + 3.2 e^(−2500) + 10 = 18
    expected = [0.0, 8 + 3.2 * math.exp(-1) + 0.2, -(8 + 3.2 * math.exp(-4)) - 0.4, 18.0]
    np.testing.assert_allclose(StribeckCurve(v, Fc, Fs, vs, delta, sigma2), expected)


def test_lugre_steady_state_follows_stribeck():
    config = _NoRipple(asymmetry=[0.0] * 7)
    params = MakeFrictionParams(config)
    v = np.array([0.005, -0.01, 0.02, -0.03, 0.05, -0.2, 1.0])  # [rad/s]
    q = np.zeros(7)
    stribeck = StribeckCurve(
        v,
        params.coulomb,
        params.coulomb + params.static_minus_coulomb,
        params.stribeck_velocity,
        params.stribeck_exponent,
        params.viscous,
    )
    z_ss, tau_ss = LuGreSteadyState(v, q, 0.0, params)
    np.testing.assert_allclose(tau_ss, stribeck, rtol=1e-12)
    # Iterate the exact bristle update from z = 0 at constant v: z → z_ss, τ → Stribeck.
    for h in STEPS:
        z = np.zeros(7)
        a = BristleRelaxationRate(v, FrictionLevel(v, q, 0.0, params), params.bristle_stiffness)
        for _ in range(20000):
            z = LuGreBristleStep(z, v, a, h)
        np.testing.assert_allclose(z, z_ss, rtol=1e-6)
        tau = params.bristle_stiffness * z + params.viscous * v
        np.testing.assert_allclose(tau, stribeck, rtol=1e-2)
    # Asymmetry: the + level is (1 + α), the − level (1 − α): α = 0.05 at v = ±1 ⇒ 8·1.05, 8·0.95
    params = MakeFrictionParams(_NoRipple())
    g = FrictionLevel(np.array([1.0, -1.0, 0, 0, 0, 0, 0]), q, 0.0, params)
    np.testing.assert_allclose(g[:2], [8.4, 7.6])
    np.testing.assert_allclose(g[2:], [5.6, 5.6, 1.4, 1.4, 1.4])  # v = 0: mean level Fs


def test_bristle_step_exact_and_limits():
    z, v, h = np.array([1e-4]), np.array([0.3]), 5e-4
    # a → 0: z⁺ = z + v h = 1e-4 + 1.5e-4
    np.testing.assert_allclose(LuGreBristleStep(z, v, np.array([0.0]), h), [2.5e-4], rtol=1e-14)
    np.testing.assert_allclose(LuGreBristleStep(z, v, np.array([1e-12]), h), [2.5e-4])
    # a h = 1: z⁺ = z e^(−1) + (v/a)(1 − e^(−1)), a = 2000
    a = np.array([2000.0])
    expected = 1e-4 * math.exp(-1) + (0.3 / 2000) * (1 - math.exp(-1))
    np.testing.assert_allclose(LuGreBristleStep(z, v, a, h), [expected], rtol=1e-14)
    # a h = 1e6 (explicit Euler would blow up): z⁺ = v/a
    a = np.array([2e9])
    np.testing.assert_allclose(LuGreBristleStep(z, v, a, h), v / a, rtol=1e-12)


def test_ripple_closed_form():
    A, f = 0.08, WAVE_GENERATOR_FREQUENCY
    amplitude = np.full((1, 7), A)
    frequency = np.array([[f]])
    phase = np.zeros((1, 7))
    # 2π f q = π/2 ⇒ q = 1/(4 f): r = 1 + A; 2π f q = 3π/2: r = 1 − A; 2π f q = π: r = 1
    q = np.array([1, 3, 2, 0, 1, 3, 2]) / (4 * f)
    expected = 1.0 + A * np.array([1, -1, 0, 0, 1, -1, 0])
    np.testing.assert_allclose(RippleFactor(q, amplitude, frequency, phase), expected, atol=1e-12)
    # 100 cycles per joint revolution: r(q + 2π/100) = r(q)
    np.testing.assert_allclose(
        RippleFactor(q + 2 * np.pi / 100, amplitude, frequency, phase), expected, atol=1e-12
    )
    # Breakaway level at v → 0⁺ without warm-up or load: Fs (1 + α) r(q) on joint 1
    config = RigidFriction(
        ripple=[RippleHarmonic(amplitude=[A] * 7, frequency=f, phase=[0.0] * 7)])
    g = FrictionLevel(np.full(7, 1e-9), q, 150.0, MakeFrictionParams(config))
    Fs = np.array(config.static)
    np.testing.assert_allclose(g, Fs * 1.05 * expected, rtol=1e-9)


def test_warmup_closed_form():
    """W(t) = w_∞ + (1 − w_∞) exp(−(t₀ + t)/τ): 1 at power-on, w_∞ once warm, e⁻¹ between."""
    assert WarmupFactor(0.0, 0.6, 1800.0, 0.0) == 1.0
    assert WarmupFactor(600.0, 0.6, 1800.0, 1200.0) == pytest.approx(0.6 + 0.4 * math.exp(-1))
    assert WarmupFactor(1e6, 0.6, 1800.0, 0.0) == pytest.approx(0.6)
    warm = FrictionWarmup(time_since_power_on=1800.0)  # the default: half an hour in
    config = _NoRipple(warmup=warm, asymmetry=[0.0] * 7)
    p = MakeFrictionParams(config)
    W_c = 0.6 + 0.4 * math.exp(-(1800.0 + 900.0) / 1800.0)
    W_v = 0.3 + 0.7 * math.exp(-(1800.0 + 900.0) / 1800.0)
    assert CoulombWarmup(900.0, p) == pytest.approx(W_c)
    assert ViscousWarmup(900.0, p) == pytest.approx(W_v)
    # The levels scale by W_c, the viscous term by W_v, at every speed (v ≫ vs: Fc)
    v = np.full(7, 1.0)
    _, tau = LuGreSteadyState(v, np.zeros(7), 900.0, p)
    np.testing.assert_allclose(tau, W_c * np.array(config.coulomb)
                               + W_v * np.array(config.viscous) * v, rtol=1e-12)
    # Disabled: W = 1 whatever the time
    p = MakeFrictionParams(_NoRipple(warmup=FrictionWarmup(enabled=False)))
    assert CoulombWarmup(1e5, p) == ViscousWarmup(1e5, p) == 1.0


def test_load_dependence_closed_form():
    """g = (1 + α sign v) r(q) [W_c (Fc + (Fs − Fc) e^(−|v/vs|^δ)) + c_L |τ_L|]."""
    config = _NoRipple(load_coefficient=[0.15] * 7)
    p = MakeFrictionParams(config)
    load = np.array([40.0, -40.0, 10.0, 0.0, 2.0, -2.0, 5.0])  # [N·m] transmitted
    v = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])  # ≫ vs: the Coulomb level
    expected = (np.array(config.coulomb) + 0.15 * np.abs(load)) * (1.0 + 0.05 * v)
    np.testing.assert_allclose(FrictionLevel(v, np.zeros(7), 0.0, p, load), expected)
    # 40 N·m through the shoulder adds 6 N·m: 8 → 14 N·m (×1.05 for v > 0)
    assert FrictionLevel(v, np.zeros(7), 0.0, p, load)[0] == pytest.approx(14.0 * 1.05)
    # the bristle clamp covers the largest level at the load limit
    p = MakeFrictionParams(config, load_limit=np.full(7, 100.0))
    np.testing.assert_allclose(p.effort_limit, 2.0 * (np.array(config.static) + 15.0) * 1.05)


def test_anchor_step_with_sap_pd_law_reproduces_lugre():
    """Pure replica of SAP's PD actuator, τ = σ0 (w − q_{k+1}) + σ1 (ẇ − v_{k+1}).

    SAP uses q_{k+1} = q_k + h v_{k+1} inside the PD term (measured).
    """
    p = MakeFrictionParams(_NoRipple())
    s0, s1, s2 = p.bristle_stiffness, p.bristle_damping, p.viscous
    for h in STEPS:
        # torque giving steady sliding at v* on the stable branch (σ2 + g'(v*) > 0; inside
        # the hump a torque-driven equilibrium is unstable, see the velocity-servo test)
        v_star = SIGNS * np.array([0.2, 0.1, 0.3, 0.2, 1.0, 1.5, 2.0])
        q = np.zeros(7)
        tau = np.sign(v_star) * FrictionLevel(v_star, q, 0.0, p) + p.viscous * v_star
        # start on LuGre's steady state z_ss = sign(v) g/σ0
        v, z = v_star.copy(), LuGreSteadyState(v_star, q, 0.0, p)[0]
        for _ in range(int(0.2 / h)):
            w, w_dot = LuGreAnchorStep(q, v, z, FrictionLevel(v, q, 0.0, p), s0, h)
            # I (v⁺ − v) = h [τ + σ0 (w − q − h v⁺) + σ1 (ẇ − v⁺) − σ2 v⁺]
            v_next = (INERTIA * v + h * (tau + s0 * (w - q) + s1 * w_dot)) / (
                INERTIA + h * h * s0 + h * s1 + h * s2
            )
            q, v = q + h * v_next, v_next
            z = q - w  # z_{k+1} = q_{k+1} − w_k
        # steady sliding is a fixed point of the discrete scheme: v stays v*, the spring
        # alone holds g(v) (σ1 ż = 0): friction = sign(v) g(v) + σ2 v at any h
        np.testing.assert_allclose(v, v_star, rtol=1e-9)
        np.testing.assert_allclose(s0 * z, np.sign(v) * FrictionLevel(v, q, 0.0, p), rtol=1e-9)
        # sticking: v = 0 ⇒ a = 0 ⇒ the anchor does not move (w = q − z, ẇ = 0)
        w, w_dot = LuGreAnchorStep(q, 0 * v, z, FrictionLevel(0 * v, q, 0.0, p), s0, h)
        np.testing.assert_allclose(w, q - z, rtol=1e-14)
        np.testing.assert_array_equal(w_dot, 0.0)


# ----------------------------------------------------------------------------------------
# The system and the wiring


def test_joint_friction_update_closed_form():
    h = 5e-4
    config = _NoRipple()
    dut = JointFriction(config, h)
    context = dut.CreateDefaultContext()
    q = np.linspace(0.1, 0.7, 7)
    # Initialization at rest: z_0 = 0, a = 0 ⇒ w_0 = q_0, ẇ_0 = 0
    dut.GetInputPort("state").FixValue(context, np.concatenate((q, np.zeros(7))))
    dut.ExecuteInitializationEvents(context)
    np.testing.assert_allclose(dut.GetOutputPort("desired_state").Eval(context), np.r_[q, 0 * q])
    np.testing.assert_array_equal(dut.GetOutputPort("bristle_deflection").Eval(context), 0.0)
    # Sticking: the plant moved to q + c at rest ⇒ z = c, w and ẇ unchanged
    c = np.full(7, 3e-5)
    dut.GetInputPort("state").FixValue(context, np.concatenate((q + c, np.zeros(7))))
    update = dut.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(update.get_vector(0).value(), np.r_[q, 0 * q], atol=1e-15)
    np.testing.assert_allclose(update.get_vector(1).value(), c, rtol=1e-9)
    # Sliding at v = 1 ≫ vs (g = Fc (1 + α)) with z = c:
    # z⁺ = z e^(−ah) + (v/a)(1 − e^(−ah)), a = σ0 v/g; w = q + h v − z⁺; ẇ = v − (z⁺ − z)/h
    v = np.ones(7)
    dut.GetInputPort("state").FixValue(context, np.concatenate((q + c, v)))
    g = np.array(config.coulomb) * 1.05
    a = np.array(config.bristle_stiffness) * v / g
    z_next = c * np.exp(-a * h) + (v / a) * (1 - np.exp(-a * h))
    update = dut.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(update.get_vector(0).value()[:7], q + c + h * v - z_next)
    np.testing.assert_allclose(update.get_vector(0).value()[7:], v - (z_next - c) / h)
    # no direct feedthrough: the plant's state → JointFriction → plant is no loop
    assert not dut.HasDirectFeedthrough(0, 0)


def test_actuators_damping_and_ordering():
    h = 5e-4
    config = RigidFriction()
    rig = _BuildDiscs(h, config)
    plant, pa10 = rig.plant, rig.model_instance
    names = [plant.get_joint_actuator(i).name() for i in plant.GetJointActuatorIndices(pa10)]
    # Per instance: motors first (added first), then the friction actuators
    assert names == [f"joint{i}_motor" for i in range(1, 8)] + [
        f"joint{i}_friction" for i in range(1, 8)
    ]
    assert plant.get_actuation_input_port(pa10).size() == 14
    assert plant.get_desired_state_input_port(pa10).size() == 28  # [qd (14); vd (14)]
    S = FrictionDesiredStateMatrix(plant, pa10)
    expected_S = np.zeros((28, 14))
    expected_S[7:14, :7] = np.eye(7)  # qd of friction actuators ← w
    expected_S[21:28, 7:] = np.eye(7)  # vd of friction actuators ← ẇ
    np.testing.assert_array_equal(S, expected_S)
    np.testing.assert_array_equal(
        MotorActuationMatrix(plant, pa10), np.vstack((np.eye(7), np.zeros((7, 7))))
    )
    p = MakeFrictionParams(config)
    for i in range(7):
        actuator = plant.GetJointActuatorByName(f"joint{i + 1}_friction", pa10)
        gains = actuator.get_controller_gains()
        assert (gains.p, gains.d) == (config.bristle_stiffness[i], config.bristle_damping[i])
        # effort limit = 2 Fs (1 + α)(1 + 0.06 + 0.03): joint 1: 2 · 11.2 · 1.05 · 1.09 = 25.637
        assert actuator.effort_limit() == pytest.approx(2 * config.static[i] * 1.05 * 1.09)
        assert p.effort_limit[i] == pytest.approx(actuator.effort_limit())
        joint = plant.GetJointByName(f"joint{i + 1}", pa10)
        assert joint.default_damping_vector()[0] == config.viscous[i]
    # Disabled: no actuators, zero damping, no system
    rig = _BuildDiscs(h, RigidFriction(enabled=False))
    assert rig.plant.num_actuators(rig.model_instance) == 7
    assert rig.friction is None
    assert rig.plant.GetJointByName("joint1").default_damping_vector()[0] == 0.0
    with pytest.raises(ValueError, match="enabled"):
        JointFriction(RigidFriction(enabled=False), h)


def test_connect_refuses_plant_without_sampled_outputs():
    with pytest.raises(ValueError, match="use_sampled_output_ports"):
        _BuildDiscs(5e-4, RigidFriction(), sampled=False)


def test_motor_torque_reaches_its_own_joint():
    """u_instance = B τ: 100 N·m on motor 3 slides joint 3 only, the others stick."""
    h = 5e-4
    tau = np.zeros(7)
    tau[2] = 100.0
    _, x, _ = _Run(_BuildDiscs(h, _NoRipple(), ConstantVectorSource(tau)), 0.05)
    assert x[9, -1] > 1.0  # v3 [rad/s]
    np.testing.assert_allclose(np.delete(x[7:, -1], 2), 0.0, atol=1e-12)


# ----------------------------------------------------------------------------------------
# Physics in simulation


@pytest.mark.parametrize("h", STEPS)
def test_steady_sliding_follows_stribeck_curve(h):
    """Velocity-servoed discs (stiff PD motor) across the Stribeck hump: friction = g(v) + σ2 v."""
    config = _NoRipple()
    p = MakeFrictionParams(config)
    damping = 1e4  # motor servo gain [N·m·s/rad] ≫ the hump's slope (~140 on joint 1)
    v_drive = SIGNS * np.array([0.01, 0.01, 0.02, 0.04, 0.1, 0.5, 2.0])
    rig = _BuildDiscs(h, config, drive_damping=damping, drive_velocity=v_drive)
    _, x, _ = _Run(rig, 0.5)
    q, v = x[:7, -1], x[7:, -1]
    tau_motor = damping * (v_drive - v)  # steady: motor torque = friction torque
    expected = np.sign(v) * FrictionLevel(v, q, 0.0, p) + p.viscous * v
    np.testing.assert_allclose(tau_motor, expected, rtol=1e-2)
    # and the sampled velocities are inside the hump (exp(−(v/vs)²) > 0.5 on joint 2 etc.)
    assert abs(v[1]) < 0.02


@pytest.mark.parametrize("h", STEPS)
def test_constant_torque_steady_sliding(h):
    """Apply τ = sign(v*) g(v*) + σ2 v*; started at v* on LuGre's steady state, they keep v*."""
    config = _NoRipple()
    p = MakeFrictionParams(config)
    v_star = SIGNS * np.array([0.2, 0.1, 0.3, 0.2, 1.0, 1.5, 2.0])
    tau = np.sign(v_star) * FrictionLevel(v_star, np.zeros(7), 0.0, p) + p.viscous * v_star
    rig = _BuildDiscs(h, config, ConstantVectorSource(tau))
    context = rig.diagram.CreateDefaultContext()
    plant_context = rig.plant.GetMyMutableContextFromRoot(context)
    rig.plant.SetVelocities(plant_context, rig.model_instance, v_star)
    simulator = Simulator(rig.diagram, context)
    simulator.Initialize()
    # bristles on their steady state z_ss = sign(v) g/σ0 instead of relaxed
    z_ss, _ = LuGreSteadyState(v_star, np.zeros(7), 0.0, p)
    g = FrictionLevel(v_star, np.zeros(7), 0.0, p)
    w, w_dot = LuGreAnchorStep(np.zeros(7), v_star, z_ss, g, p.bristle_stiffness, h)
    rig.friction.GetMyMutableContextFromRoot(context).SetDiscreteState(0, np.r_[w, w_dot])
    simulator.AdvanceTo(0.3)
    v = rig.state_log.FindLog(context).data()[7:, -1]
    friction = np.sign(v) * FrictionLevel(v, np.zeros(7), 0.0, p) + p.viscous * v
    np.testing.assert_allclose(friction, tau, rtol=1e-2)
    np.testing.assert_allclose(v, v_star, rtol=1e-2)


@pytest.mark.parametrize("h", STEPS)
def test_sticks_below_breakaway_slides_above(h):
    """Torque ramped (0.2 s) to 0.9 / 1.1 × Fs(1 ± α), then held 0.3 s.

    (A *step* to 0.9 Fs breaks the light joints loose: the presliding velocity exceeds vs,
    the level drops towards Fc < 0.9 Fs — LuGre physics, hence the ramp.)
    """
    config = _NoRipple()
    Fs = np.array(config.static)
    sigma0 = np.array(config.bristle_stiffness)
    level = Fs * (1 + np.array(config.asymmetry) * SIGNS)  # breakaway level per direction
    # below
    _, x, _ = _Run(_BuildDiscs(h, config, _RampThenHold(0.9 * SIGNS * level, 0.2)), 0.5)
    q, v = x[:7], x[7:]
    assert np.abs(v[:, -1]).max() < 1e-4
    assert np.abs(v[:, -int(0.1 / h) :]).max() < 1e-4  # still over the last 0.1 s
    # presliding, quasi-static LuGre: dz/dq = 1 − σ0 z/Fs ⇒ q = −(Fs/σ0) ln(1 − τ/Fs) = 2.30 Fs/σ0
    np.testing.assert_allclose(q[:, -1] * SIGNS, -np.log(0.1) * level / sigma0, rtol=0.2)
    # above
    _, x, _ = _Run(_BuildDiscs(h, config, _RampThenHold(1.1 * SIGNS * level, 0.2)), 0.5)
    assert np.all(SIGNS * x[7:, -1] > 0.05)  # sliding [rad/s]
    assert np.all(SIGNS * x[:7, -1] > 100 * level / sigma0)  # far beyond presliding


@pytest.mark.parametrize("h", STEPS)
def test_ripple_modulates_breakaway(h):
    """Ripple A = 0.1 at the wave-generator frequency: breakaway = Fs (1 + α) r(q0).

    A torque 0.9 × level(q0) holds, 1.1 × level(q0) slides, for q0 at the ripple's peak
    (r = 1.1), trough (0.9) and in between: at the same nominal torque 0.99 Fs(1 + α) the
    peak joint (0.9 × 1.1) sticks and the trough joint (1.1 × 0.9) slides.
    """
    A, f = 0.1, WAVE_GENERATOR_FREQUENCY
    config = RigidFriction(
        ripple=[RippleHarmonic(amplitude=[A] * 7, frequency=f, phase=[0.0] * 7)]
    )
    # 2π f q0 = π/2, 3π/2, π/2, 3π/2, 0, π/4, 5π/4
    phase = np.pi * np.array([0.5, 1.5, 0.5, 1.5, 0.0, 0.25, 1.25])
    q0 = phase / (2 * np.pi * f)
    r = 1 + A * np.sin(phase)
    level = np.array(config.static) * 1.05 * r  # v > 0 level at q0
    sigma0 = np.array(config.bristle_stiffness)
    _, x, _ = _Run(_BuildDiscs(h, config, _RampThenHold(0.9 * level, 0.2)), 0.5, q0=q0)
    assert np.abs(x[7:, -1]).max() < 1e-4
    assert np.all(x[:7, -1] - q0 < 5 * level / sigma0)
    _, x, _ = _Run(_BuildDiscs(h, config, _RampThenHold(1.1 * level, 0.2)), 0.5, q0=q0)
    assert np.all(x[7:, -1] > 0.05)


def _FrictionTorquePerStep(config, x, w):
    """Friction torque over step k → k+1 (opposing v).

    F_k = −[σ0 (w_k − q_{k+1}) + σ1 (ẇ_k − v_{k+1})] + σ2 v_{k+1}.
    """
    s0 = np.array(config.bristle_stiffness)[:, None]
    s1 = np.array(config.bristle_damping)[:, None]
    s2 = np.array(config.viscous)[:, None]
    q, v = x[:7], x[7:]
    return -(s0 * (w[:7, :-1] - q[:, 1:]) + s1 * (w[7:, :-1] - v[:, 1:])) + s2 * v[:, 1:]


def test_presliding_hysteresis_loop():
    """τ = 0.5 Fs sin(2π·5 t): the (displacement, torque) loop encloses a non-zero area."""
    h, f = 5e-4, 5.0
    config = _NoRipple()
    Fs = np.array(config.static)
    sigma0 = np.array(config.bristle_stiffness)
    source = Sine(0.5 * Fs, 2 * np.pi * f * np.ones(7), np.zeros(7))
    t, x, _ = _Run(_BuildDiscs(h, config, source), 3.0 / f)
    k0 = int(round(2.0 / f / h))  # last cycle
    q = x[:7, k0:]
    tau = 0.5 * Fs[:, None] * np.sin(2 * np.pi * f * t[None, k0:])
    area = np.sum(tau[:, :-1] * np.diff(q, axis=1), axis=1)  # ∮ τ dq [J]
    span = q.max(axis=1) - q.min(axis=1)
    assert np.all(span < 2 * Fs / sigma0)  # stays in presliding
    assert np.all(area > 0.1 * 0.5 * Fs * span)  # a fat loop, traversed dissipatively


@pytest.mark.parametrize("h", STEPS)
def test_friction_dissipates_energy(h):
    """Sliding back and forth (τ = 2 Fs sin 2πt): ∮ F v dt ≥ 0; momentum balance exact."""
    config = _NoRipple()
    Fs = np.array(config.static)
    source = Sine(2.0 * Fs, 2 * np.pi * np.ones(7), np.zeros(7))
    rig = _BuildDiscs(h, config, source)
    rig_context = rig.diagram.CreateDefaultContext()
    Simulator(rig.diagram, rig_context).AdvanceTo(2.0)
    x_log = rig.state_log.FindLog(rig_context)
    t, x = x_log.sample_times(), x_log.data()
    w = rig.friction_log.FindLog(rig_context).data()
    F = _FrictionTorquePerStep(config, x, w)
    v_next = x[7:, 1:]
    tau = 2.0 * Fs[:, None] * np.sin(2 * np.pi * t[None, :-1])
    # I (v_{k+1} − v_k) = h (τ_k − F_k): the reconstruction of SAP's friction torque is exact
    momentum = INERTIA[:, None] * np.diff(x[7:], axis=1)
    np.testing.assert_allclose(momentum, h * (tau - F), atol=1e-9 * np.abs(momentum).max())
    # the stored bristle deflection is the one SAP's spring saw: z_{k+1} = q_{k+1} − w_k
    # (holds only because the sampled-output plant steps before JointFriction's update)
    z = rig.bristle_log.FindLog(rig_context).data()
    np.testing.assert_allclose(z[:, 1:], x[:7, 1:] - w[:7, :-1], rtol=0, atol=1e-15)
    k0 = int(round(1.0 / h))  # second cycle
    dissipated = np.sum(F[:, k0:] * v_next[:, k0:], axis=1) * h  # ∮ F v dt [J]
    assert np.all(dissipated > 0.0)
    assert np.all(np.abs(x[7:, k0:]).max(axis=1) > 0.1)  # it really slid both ways


# ----------------------------------------------------------------------------------------
# Benchmarks (printed, not asserted)


def test_benchmark_rtf_and_update_cost(capsys):
    lines = []
    amplitude = 2.0 * np.array(RigidFriction().static)  # slides both ways
    cases = [
        ("LuGre (JointFriction + SAP PD)", RigidFriction(), True),
        ("SAP PD actuators only, xd = 0 ", RigidFriction(), False),
        ("friction disabled            ", RigidFriction(enabled=False), True),
    ]
    for h in STEPS:
        for name, config, python in cases:
            torque = Sine(amplitude, 2 * np.pi * np.ones(7), np.zeros(7))
            rig = _BuildDiscs(h, config, torque, log=False, python=python)
            simulator = Simulator(rig.diagram)
            simulator.Initialize()
            start = time.perf_counter()
            simulator.AdvanceTo(0.5)
            wall = time.perf_counter() - start
            lines.append(
                f"7-DOF friction plant, h={h:g}, {name}: RTF {0.5 / wall:5.2f}, "
                f"{wall / (0.5 / h) * 1e6:4.0f} µs per step"
            )
    dut = JointFriction(RigidFriction(), 1e-4)
    context = dut.CreateDefaultContext()
    state_port = dut.GetInputPort("state")
    x = np.concatenate((np.linspace(0, 1, 7), np.linspace(-0.5, 0.5, 7)))
    n = 5000
    start = time.perf_counter()
    for i in range(n):
        x[0] = i * 1e-9
        state_port.FixValue(context, x)
    fix = (time.perf_counter() - start) / n
    start = time.perf_counter()
    for i in range(n):
        x[0] = i * 1e-9
        state_port.FixValue(context, x)
        dut.EvalUniquePeriodicDiscreteUpdate(context)
    update = (time.perf_counter() - start) / n - fix
    lines.append(
        f"JointFriction discrete update: {update * 1e6:.1f} µs (once per plant step; the "
        f"output is a state port, no Python)"
    )
    with capsys.disabled():
        print("\n" + "\n".join(lines))


def test_bristle_damping_keeps_the_motor_friction_passive():
    """σ1(v) = σ1 exp(−(v/v_d)²) with the default σ1 = 2√(σ0 J_m), v_d = vs: the LuGre
    model is passive where σ1(v)|v| < 4 g(v) (Barabanov & Ortega 2000) — everywhere here,
    while a constant σ1 is not above |v| = 4 g/σ1 (0.45 rad/s on the wrist)."""
    from pa10_drake.truth.friction import BristleDamping

    p = MakeFrictionParams(FrictionConfig(ripple=[]))
    v = np.geomspace(1e-5, 10.0, 2000)[:, None] * np.ones(7)
    g = np.array([FrictionLevel(vk, np.zeros(7), 0.0, p) for vk in v])
    sigma1 = np.array([BristleDamping(vk, p) for vk in v])
    assert np.all(sigma1 * v < 4 * g)
    assert np.all(sigma1[0] == pytest.approx(p.bristle_damping, rel=1e-6))  # presliding
    assert np.any(p.bristle_damping * v > 4 * g)  # constant σ1 would not be passive
    np.testing.assert_allclose(BristleDamping(p.bristle_damping_velocity, p),
                               p.bristle_damping * math.exp(-1.0))
