"""Tests of the joint-space controllers: independent joint PID and computed torque.

Unit tests build the controller alone, FixValue every input, let a Simulator take the one
periodic update at t = 0 (AdvanceTo(T/2)), and compare the held output with hand arithmetic.
"""

from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, Sine

from pa10_drake.control.computed_torque import ComputedTorque, ComputedTorqueController
from pa10_drake.control.joint_pid import JointPid, JointPidController, PidTorque
from pa10_drake.control.sampled import SaturationAntiWindup
from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig, ParsePa10
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.simulation.runner import Run

N = 7
REPO = Path(__file__).resolve().parents[1]
FIG3C = REPO / "diagrams" / "fig3c_joint_tracking.yaml"
TAU_MAX = np.array([158.0, 158.0, 68.0, 68.0, 17.0, 17.0, 17.0])  # [N·m] URDF effort limits
T = 1e-3  # [s] controller period of the unit tests

# A hand case (one column per joint).
KP = np.array([100.0, 200.0, 50.0, 10.0, 5.0, 2.0, 10.0])
KI = np.array([10.0, 20.0, 5.0, 1.0, 0.5, 0.2, 0.1])
KD = np.array([2.0, 4.0, 1.0, 0.5, 0.2, 0.1, 0.05])
Q = np.array([0.0, 0.1, -0.1, 0.2, 0.0, 0.5, 0.0])  # q̃ [rad]
V = np.array([0.0, 0.2, 0.0, 0.0, 0.1, 0.0, 0.0])  # ṽ [rad/s]
Q_D = np.array([0.1, 0.05, 0.1, 0.5, -0.4, 1.5, 2.0])  # q_d
V_D = np.array([0.5, 0.0, -1.0, 0.0, 1.0, 0.0, 0.0])  # q̇_d
I_0 = np.array([0.01, 0.0, -0.02, 0.0499, 0.03, 0.0, 0.0])  # ∫e before the update [rad·s]
# e  = q_d − q̃ = (0.1, −0.05, 0.2, 0.3, −0.4, 1.0, 2.0)
# ė  = q̇_d − ṽ = (0.5, −0.2, −1, 0, 0.9, 0, 0)
# ∫⁺ = clamp(∫ + e·1e-3, ±0.05)
#    = (0.0101, −0.00005, −0.0198, 0.0502 → 0.05, 0.0296, 0.001, 0.002)
I_1 = np.array([0.0101, -0.00005, -0.0198, 0.05, 0.0296, 0.001, 0.002])
# τ = K_p e + K_i ∫⁺ + K_d ė:
#   j1: 100·0.1   + 10·0.0101     + 2·0.5    = 10 + 0.101 + 1        = 11.101
#   j2: 200·(−0.05) + 20·(−0.00005) + 4·(−0.2) = −10 − 0.001 − 0.8   = −10.801
#   j3: 50·0.2    + 5·(−0.0198)   + 1·(−1)   = 10 − 0.099 − 1        = 8.901
#   j4: 10·0.3    + 1·0.05        + 0        = 3.05
#   j5: 5·(−0.4)  + 0.5·0.0296    + 0.2·0.9  = −2 + 0.0148 + 0.18    = −1.8052
#   j6: 2·1.0     + 0.2·0.001     + 0        = 2.0002
#   j7: 10·2.0    + 0.1·0.002     + 0        = 20.0002 → clamp ±17  = 17
TAU_1 = np.array([11.101, -10.801, 8.901, 3.05, -1.8052, 2.0002, 17.0])


def _PidConfig(period: float = T) -> JointPid:
    return JointPid(
        period=period, kp=list(KP), ki=list(KI), kd=list(KD), integral_limit=[0.05] * N
    )


def _FixInputs(dut, context, q, v, q_d, v_d, a_d=np.zeros(N)):
    dut.GetInputPort("measured_state").FixValue(context, np.concatenate([q, v]))
    dut.GetInputPort("desired_state").FixValue(context, np.concatenate([q_d, v_d]))
    dut.GetInputPort("desired_acceleration").FixValue(context, a_d)


def _Simulator(dut, integral0=np.zeros(N), tau0=np.zeros(N)):
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    context.SetDiscreteState(np.concatenate([integral0, tau0]))
    return simulator, context


def test_pid_torque_closed_form():
    e, edot = Q_D - Q, V_D - V
    np.testing.assert_allclose(PidTorque(e, edot, I_1, KP, KI, KD, TAU_MAX), TAU_1, rtol=1e-12)
    # Zero error and zero velocity: zero torque.
    np.testing.assert_array_equal(
        PidTorque(np.zeros(N), np.zeros(N), np.zeros(N), KP, KI, KD, TAU_MAX), np.zeros(N)
    )


def test_joint_pid_one_update():
    dut = JointPidController(_PidConfig(), TAU_MAX)
    simulator, context = _Simulator(dut, integral0=I_0)
    _FixInputs(dut, context, Q, V, Q_D, V_D, a_d=np.full(N, 100.0))  # q̈_d is unused
    # Before any update the output is the initial state (τ = 0).
    np.testing.assert_array_equal(dut.GetOutputPort("actuation").Eval(context), np.zeros(N))
    simulator.AdvanceTo(T / 2)  # exactly one update, at t = 0
    np.testing.assert_allclose(dut.GetOutputPort("actuation").Eval(context), TAU_1, rtol=1e-12)
    np.testing.assert_allclose(
        dut.GetOutputPort("controller_state").Eval(context),
        np.concatenate([I_1, TAU_1]),
        rtol=1e-12,
        atol=1e-15,
    )


def test_joint_pid_anti_windup():
    """Ten updates with the same inputs. Only the first integrates joint 7 (the previous τ was
    0, not saturated); from then on τ₇ = 17 = τ_max with e₇ > 0, so ∫₇ stays 0.002.
    Joint 1 integrates every time: ∫₁ = 0.01 + 10·0.1·1e-3 = 0.011. Joint 4 stays clamped at
    the integral limit 0.05."""
    dut = JointPidController(_PidConfig(), TAU_MAX)
    simulator, context = _Simulator(dut, integral0=I_0)
    _FixInputs(dut, context, Q, V, Q_D, V_D)
    simulator.AdvanceTo(9.5 * T)  # updates at 0, T, …, 9T
    s = dut.GetOutputPort("controller_state").Eval(context)
    integral, tau = s[:N], s[N:]
    assert integral[6] == pytest.approx(0.002, abs=1e-15)
    assert tau[6] == 17.0
    assert integral[0] == pytest.approx(0.011, rel=1e-12)
    assert integral[3] == pytest.approx(0.05, rel=1e-12)
    # The pure rule: saturated in the error's direction → no integration; opposite → integrates.
    tau_sat = np.array([17.0, -17.0, 17.0, 0, 0, 0, 0])
    e = np.array([1.0, -1.0, -1.0, 1.0, 0, 0, 0])
    lim = np.ones(N)
    np.testing.assert_allclose(
        SaturationAntiWindup(np.zeros(N), e, 0.1, tau_sat, np.full(N, 17.0), lim),
        [0.0, 0.0, -0.1, 0.1, 0, 0, 0],
    )


def test_computed_torque_one_update_matches_independent_dynamics():
    """τ = A(q)(q̈_d + K_d ė + K_p e + K_i ∫⁺) + C(q, v) + g(q), exact model, no friction
    estimate, against a plant of our own (ParsePa10) evaluated independently."""
    config = ComputedTorque(
        period=T, kp=list(KP), kd=list(KD), ki=list(KI), integral_limit=[0.05] * N
    )
    model = IdentifiedModel(IdentifiedModelConfig(exact=True))
    dut = ComputedTorqueController(config, model, FrictionEstimateConfig(enabled=False))
    q = np.array([0.1, 0.5, -0.2, 1.4, 0.3, 0.9, -0.4])
    v = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.1, 0.2])
    q_d, v_d = q + 0.01 * np.arange(N), v + 0.05
    a_d = np.array([1.0, -2.0, 0.5, 0.0, 3.0, -1.0, 2.0])
    simulator, context = _Simulator(dut, integral0=I_0)
    _FixInputs(dut, context, q, v, q_d, v_d, a_d)
    simulator.AdvanceTo(T / 2)

    plant = MultibodyPlant(time_step=0.0)
    ParsePa10(plant)
    plant.Finalize()
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, q)
    plant.SetVelocities(pc, v)
    integral = np.clip(I_0 + (q_d - q) * T, -0.05, 0.05)
    u = a_d + KD * (v_d - v) + KP * (q_d - q) + KI * integral
    tau = (
        plant.CalcMassMatrix(pc) @ u
        + plant.CalcBiasTerm(pc)
        - plant.CalcGravityGeneralizedForces(pc)
    )
    assert np.all(np.abs(tau) < TAU_MAX)  # the case is inside the limits
    np.testing.assert_allclose(
        dut.GetOutputPort("actuation").Eval(context), tau, rtol=1e-10, atol=1e-10
    )

    # Zero error, zero velocity, zero q̈_d: pure gravity compensation τ = g(q).
    dut2 = ComputedTorqueController(config, model, FrictionEstimateConfig(enabled=False))
    simulator, context = _Simulator(dut2)
    _FixInputs(dut2, context, q, np.zeros(N), q, np.zeros(N))
    simulator.AdvanceTo(T / 2)
    plant.SetVelocities(pc, np.zeros(N))
    np.testing.assert_allclose(
        dut2.GetOutputPort("actuation").Eval(context),
        -plant.CalcGravityGeneralizedForces(pc),
        rtol=1e-12,
        atol=1e-12,
    )


def _ChangeTimes(controller, period: float, h: float, duration: float):
    """Runs `controller` fed by a Sine desired state; returns log times and change indices."""
    builder = DiagramBuilder()
    dut = builder.AddNamedSystem("controller", controller)
    # desired_state = 0.1 sin(2π·3 t + φ_i), 14 entries (q̇_d need not match q_d here: only
    # the timing of the output matters).
    phase = 0.3 * np.arange(2 * N)
    sine = builder.AddNamedSystem(
        "sine",
        Sine(
            amplitudes=np.full(2 * N, 0.1),
            frequencies=np.full(2 * N, 2 * np.pi * 3.0),
            phases=phase,
        ),
    )
    builder.Connect(sine.get_output_port(0), dut.GetInputPort("desired_state"))
    q0 = np.array([0.0, 0.5236, 0.0, 1.5708, 0.0, 1.0472, 0.0])
    measured = builder.AddNamedSystem(
        "measured", ConstantVectorSource(np.concatenate([q0, np.zeros(N)]))
    )
    builder.Connect(measured.get_output_port(), dut.GetInputPort("measured_state"))
    zeros = builder.AddNamedSystem("zeros", ConstantVectorSource(np.zeros(N)))
    builder.Connect(zeros.get_output_port(), dut.GetInputPort("desired_acceleration"))
    log = LogVectorOutput(dut.GetOutputPort("actuation"), builder, h)  # at the plant step
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    data = log.FindLog(simulator.get_context())
    t, y = data.sample_times(), data.data().T
    changed = np.flatnonzero(np.any(y[1:] != y[:-1], axis=1)) + 1
    return t, changed


@pytest.mark.parametrize("name", ["joint_pid", "computed_torque"])
def test_sampled_output_changes_only_at_multiples_of_the_period(name):
    h, period, duration = 5e-4, 5e-3, 0.2  # plant step, controller period [s]
    if name == "joint_pid":
        controller = JointPidController(JointPid(period=period), TAU_MAX)
    else:
        controller = ComputedTorqueController(
            ComputedTorque(period=period),
            IdentifiedModel(IdentifiedModelConfig()),
            FrictionEstimateConfig(),
        )
    t, changed = _ChangeTimes(controller, period, h, duration)
    # The update at kT is handled at the start of the step from kT, after the logger's sample
    # at kT: a change shows between the samples at kT and kT + h, i.e. (t_j − h)/T ∈ ℤ.
    k = (t[changed] - h) / period
    np.testing.assert_allclose(k, np.round(k), atol=1e-6)
    # ... and the output changes at every update (the reference keeps moving), so the held
    # value spans exactly T/h = 10 log samples.
    np.testing.assert_array_equal(np.round(k), np.arange(len(k)))
    assert len(k) == int(round(duration / period))


def test_computed_torque_exact_model_tracks_fig3c_within_1_mrad():
    scenario = LoadScenario(
        filename=FIG3C,
        scenario_name="computed_torque",
        scenario_text="""{
            identified_model: {exact: true},
            friction_estimate: {enabled: false},
            robot: {friction: {enabled: false},
                    encoders: {ideal: true}, ft_sensor: {ideal: true},
                    drive: {elastic: false, amplifier_bandwidth_hz: 0.0,
                            torque_constant_gain: [1, 1, 1, 1, 1, 1, 1]}}}""",
    )
    # (the exact model is the rigid truth's: flexible drives are not in it)
    result = Run(scenario=scenario, duration=2.0)
    s = result.summary
    assert s["status"] == "ok", s["message"]
    assert s["simulated_s"] == pytest.approx(2.0)
    # Independent check from the logs: max over time and joints of |q_d − q|.
    logs = result.logs
    err = np.abs(logs["desired_state"][:, :N] - logs["true_state"][:, :N])
    assert err.max() <= 1e-3, err.max()
    assert s["joint_error_mrad"]["max"] <= 1.0
    # The reference really moves (not a trivially held pose): > 0.1 rad in 2 s.
    assert np.abs(logs["desired_state"][-1, :N] - logs["desired_state"][0, :N]).max() > 0.1
