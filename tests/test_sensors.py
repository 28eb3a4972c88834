"""Tests of pa10_drake.truth.sensors against closed forms.

- `JointEncoders` alone (input fixed, a Simulator stepping one period at a time): quantised
  angle and the differenced, low-passed velocity, computed by hand.
- `Quantise` and `CompensatedToolWrench` on hand-computed cases.
- The wrist F/T sensor inside the robot diagram, the arm held still by gravity compensation
  from the exact model: it reads zero at rest, equals the plant's contact force when the tool
  pushes on the wall, and its bias, noise, resolution and low-pass behave as configured.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from pa10_drake.common.filters import LowPassCoefficient, Quantise
from pa10_drake.common.rotations import QuaternionToRotation
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig
from pa10_drake.truth.drive import DriveConfig
from pa10_drake.truth.friction import FrictionConfig
from pa10_drake.truth.robot import (
    MakeRobot,
    RobotConfig,
    SetRobotInitialState,
)
from pa10_drake.truth.sensors import (
    CompensatedToolWrench,
    EncoderConfig,
    ForceSensorConfig,
    JointEncoders,
)
from pa10_drake.truth.wall import WallConfig

N = 7
Q0 = np.array(RobotConfig().initial_q)  # default pose: tool pointing straight down
TIP_RADIUS = 0.010  # [m] probe sphere (models/pa10.urdf, tool_tip_collision)


# --- Encoders ------------------------------------------------------------------------------


def _EncoderSimulator(config: EncoderConfig, q_init: np.ndarray):
    dut = JointEncoders(config)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.get_input_port().FixValue(context, np.concatenate([q_init, np.zeros(N)]))
    simulator.Initialize()  # initialisation event: q̃ = Q(q_init), ṽ = 0, q̃_prev = q̃
    return dut, simulator, context


def _Sample(dut, simulator, context, q: np.ndarray, k: int, period: float) -> np.ndarray:
    """Feeds q to sample k (at t_k = kT) and returns [q̃_k; ṽ_k].

    The Simulator handles the periodic update at t_k at the start of the step from t_k, so
    after AdvanceTo((k + 1) T) the output holds the sample taken with input q. (Times are
    k·T products, as Drake computes its event times, never running sums.)
    """
    dut.get_input_port().FixValue(context, np.concatenate([q, np.zeros(N)]))
    simulator.AdvanceTo((k + 1) * period)
    return dut.GetOutputPort("measured_state").Eval(context)


def test_encoder_quantisation_and_filtered_velocity():
    T = 1e-3  # [s]
    config = EncoderConfig(resolution=0.01, period=T, velocity_cutoff_hz=50.0)
    # α = exp(−2π·50·1e-3) = exp(−0.3141593) = 0.7304027
    alpha = 0.7304027
    assert LowPassCoefficient(50.0, T) == pytest.approx(alpha, abs=1e-7)
    # Joint j sees s_j q + 0.1 j (s_j = ±1; 0.1 j is a multiple of res, so
    # Q(s_j q + 0.1 j) = s_j Q(q) + 0.1 j and ṽ_j = s_j ṽ).
    s = np.array([1, -1, 1, -1, 1, -1, 1.0])
    c = 0.1 * np.arange(N)
    samples = [0.004, 0.006, 0.026, 0.049]  # q at t = 0, T, 2T, 3T [rad]
    # q̃ = res·round(q/res):  0.004 → 0.00, 0.006 → 0.01, 0.026 → 0.03, 0.049 → 0.05
    # v_k = (q̃_k − q̃_{k−1})/T (q̃_{−1} = Q(q_init) = 0.00):  0, 10, 20, 20 rad/s
    # ṽ_k = α ṽ_{k−1} + (1 − α) v_k:
    #   ṽ_0 = 0
    #   ṽ_1 = 0.2695973·10                         = 2.695973
    #   ṽ_2 = 0.7304027·2.695973 + 0.2695973·20    = 1.969146 + 5.391946 = 7.361092
    #   ṽ_3 = 0.7304027·7.361092 + 0.2695973·20    = 5.376562 + 5.391946 = 10.768508
    q_tilde = [0.00, 0.01, 0.03, 0.05]
    v_tilde = [0.0, 2.695973, 7.361092, 10.768508]
    dut, simulator, context = _EncoderSimulator(config, s * samples[0] + c)
    for k, q in enumerate(samples):
        y = _Sample(dut, simulator, context, s * q + c, k, T)
        np.testing.assert_allclose(y[:N], s * q_tilde[k] + c, atol=1e-12)
        np.testing.assert_allclose(y[N:], s * v_tilde[k], rtol=1e-5, atol=1e-9)
    # Sample 4 at t = 4T with the input unchanged (v_4 = 0): ṽ_4 = α ṽ_3 = 0.7304027·10.768508
    # = 7.865347, then held until the next sample at 5T.
    port = dut.GetOutputPort("measured_state")
    for t in (4.5 * T, 4.99 * T):
        simulator.AdvanceTo(t)
        np.testing.assert_allclose(port.Eval(context)[N:], s * 7.865347, rtol=1e-6)
        np.testing.assert_allclose(port.Eval(context)[:N], s * q_tilde[-1] + c, atol=1e-12)


def test_encoder_ramp_error_bounds():
    """q(t) = q₀ + ω t: |q̃ − q| ≤ res/2 and |ṽ_k − ω| ≤ res/T + α^k ω.

    |q̃ − q| ≤ res/2 at every sample ⇒ the differenced velocity is within res/T of ω, and ṽ_k
    is a convex combination of those (weights (1−α)α^i) plus α^k·ṽ_init (ṽ_init = 0).
    """
    config = EncoderConfig()  # PA10 defaults: res 1.53e-5 rad, T 5e-4 s, f_c 150 Hz
    res, T = config.resolution, config.period
    alpha = LowPassCoefficient(config.velocity_cutoff_hz, T)  # exp(−2π·150·5e-4) = 0.6238
    omega = np.array([0.37, -0.21, 1.1, 0.05, -2.0, 3.0, 0.0])  # [rad/s]
    q_init = np.array([0.1, -0.2, 0.3, 1.0, -1.0, 0.5, 2.0])
    dut, simulator, context = _EncoderSimulator(config, q_init)
    for k in range(200):
        q = q_init + omega * k * T
        y = _Sample(dut, simulator, context, q, k, T)
        assert np.all(np.abs(y[:N] - q) <= res / 2 + 1e-12)
        if k >= 1:
            bound = res / T + alpha**k * np.abs(omega) + 1e-9
            assert np.all(np.abs(y[N:] - omega) <= bound), k
    # Quantised angles are multiples of the resolution.
    ratio = y[:N] / res
    np.testing.assert_allclose(ratio, np.round(ratio), atol=1e-6)


# --- Pure functions ------------------------------------------------------------------------


def test_quantise():
    # res 0.01: 0.014 → 0.01, −0.026 → −0.03, 0.0349 → 0.03; res 0 leaves 0.5 unchanged.
    x = np.array([0.014, -0.026, 0.0349, 0.5])
    np.testing.assert_allclose(
        Quantise(x, [0.01, 0.01, 0.01, 0.0]), [0.01, -0.03, 0.03, 0.5], atol=1e-15
    )
    # res 0.25 everywhere: 0.3 → 0.25, 0.4 → 0.5, −0.9 → −1.0
    np.testing.assert_allclose(Quantise(np.array([0.3, 0.4, -0.9]), 0.25), [0.25, 0.5, -1.0])
    # All-zero resolution: identity.
    np.testing.assert_array_equal(Quantise(x, np.zeros(4)), x)
    # Every output is a multiple of its resolution, within res/2 of the input.
    rng = np.random.default_rng(3)
    x = rng.uniform(-5, 5, 1000)
    r = rng.uniform(1e-3, 0.5, 1000)
    y = Quantise(x, r)
    np.testing.assert_allclose(y / r, np.round(y / r), atol=1e-9)
    assert np.all(np.abs(y - x) <= r / 2 + 1e-12)


def test_compensated_tool_wrench_hand_case():
    # Sensor frame C rotated +90° about z: R_WC maps x_C → y_W, y_C → −x_W.
    R_WC = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    # Weld reaction in C as Drake gives it, [n; f]: n_pc = (0.1, 0, 0), f_pc = (1, 0, 5).
    F_pc_C = np.array([0.1, 0.0, 0.0, 1.0, 0.0, 5.0])
    p_WCo = np.array([0.0, 0.0, 1.0])  # sensor origin
    p_WP = np.array([0.0, 0.0, 0.9])  # tip 0.1 m below
    p_WCm = np.array([0.02, 0.0, 0.95])  # sensor+tool COM
    m_t, g_W = 0.5, np.array([0.0, 0.0, -9.81])
    # f_pc_W = R f_pc = (0, 1, 5);  n_pc_W = R n_pc = (0, 0.1, 0);  m_t g = (0, 0, −4.905)
    # f = (0, 1, 5) + (0, 0, −4.905) = (0, 1, 0.095)
    # (p_Co − p_P) × f_pc_W = (0, 0, 0.1) × (0, 1, 5) = (−0.1, 0, 0)
    # (p_Cm − p_P) × m_t g  = (0.02, 0, 0.05) × (0, 0, −4.905) = (0, 0.0981, 0)
    # n = (0, 0.1, 0) + (−0.1, 0, 0) + (0, 0.0981, 0) = (−0.1, 0.1981, 0)
    expected = np.array([0.0, 1.0, 0.095, -0.1, 0.1981, 0.0])
    got = CompensatedToolWrench(F_pc_C, R_WC, p_WCo, p_WP, p_WCm, m_t, g_W)
    np.testing.assert_allclose(got, expected, atol=1e-12)


def test_compensated_tool_wrench_is_minus_environment_wrench_at_rest():
    """Newton–Euler of the assembly at rest: F_pc + W + F_env = 0 ⇒ result = −F_env (about P)."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        R_WC = QuaternionToRotation(rng.standard_normal(4))
        p_WCo, p_WP, p_WCm = rng.standard_normal((3, 3))
        m_t, g_W = 0.45, np.array([0.0, 0.0, -9.81])
        f_env, p_WQ = rng.standard_normal(3), rng.standard_normal(3)  # env force at point Q
        weight = m_t * g_W
        # Balance about Co: f_pc = −(W + f_env), n_pc = −[(p_Cm − p_Co)×W + (p_Q − p_Co)×f_env]
        f_pc_W = -(weight + f_env)
        n_pc_W = -(np.cross(p_WCm - p_WCo, weight) + np.cross(p_WQ - p_WCo, f_env))
        F_pc_C = np.concatenate([R_WC.T @ n_pc_W, R_WC.T @ f_pc_W])
        got = CompensatedToolWrench(F_pc_C, R_WC, p_WCo, p_WP, p_WCm, m_t, g_W)
        expected = np.concatenate([-f_env, np.cross(p_WQ - p_WP, -f_env)])
        np.testing.assert_allclose(got, expected, atol=1e-12)


# --- The F/T sensor in the robot diagram ---------------------------------------------------


class _Hold(LeafSystem):
    """Test controller on the exact model: τ = ĝ(q) + Ĵ_vᵀ F_push + K_p (q₀ − q) − K_d v."""

    def __init__(self, model: IdentifiedModel, F_push: np.ndarray):
        super().__init__()
        self._model = model
        self._F = np.asarray(F_push, float)
        self._kp = np.array([200.0, 200.0, 100.0, 100.0, 10.0, 10.0, 5.0])  # [N·m/rad]
        self._kd = np.array([40.0, 40.0, 10.0, 10.0, 0.5, 0.5, 0.2])  # [N·m·s/rad]
        self._x = self.DeclareVectorInputPort(name="true_state", size=2 * N)
        self.DeclareVectorOutputPort(name="actuation", size=N, calc=self._Calc)

    def _Calc(self, context, output):
        x = self._x.Eval(context)
        q, v = x[:N], x[N:]
        m = self._model.Evaluate(q, v)
        output.SetFromVector(m.g + m.J[:3].T @ self._F + self._kp * (Q0 - q) - self._kd * v)


def _SimulateHeld(
    ft: ForceSensorConfig, wall: WallConfig, F_push, duration: float, log_period: float,
    compiled: bool = True, elastic: bool = False, extra_logs: tuple = (),
):
    """Robot (no friction, exact drive without lag, ideal encoders; rigid joints, or the
    default flexible drives with `elastic`) held at Q0 by `_Hold`, which uses the exact rigid
    model: the sensor is all that is tested. The rigid truth has its own `WristForceSensor`,
    the flexible one samples it in `PlantRateTruth` with the drive units."""
    config = RobotConfig(
        wall=wall,
        drive=DriveConfig(torque_constant_gain=[1.0] * N, elastic=elastic,
                          amplifier_bandwidth_hz=0.0),
        friction=FrictionConfig(enabled=False),
        encoders=EncoderConfig(ideal=True),
        ft_sensor=ft,
    )
    builder = DiagramBuilder()
    robot_diagram, plant, instance = MakeRobot(config)
    robot = builder.AddNamedSystem("robot", robot_diagram)
    hold = builder.AddNamedSystem(
        "hold", _Hold(IdentifiedModel(IdentifiedModelConfig(exact=True)), F_push)
    )
    builder.Connect(robot.GetOutputPort("true_state"), hold.get_input_port())
    builder.Connect(hold.get_output_port(), robot.GetInputPort("actuation"))
    logs = {
        name: LogVectorOutput(robot.GetOutputPort(name), builder, log_period)
        for name in ("measured_wrench", "contact_wrench", "true_state", "measured_state")
    }
    for name, port in extra_logs:  # (name, callable robot → output port)
        logs[name] = LogVectorOutput(port(builder, robot), builder, log_period)
    diagram = builder.Build()
    if not compiled:  # the NumPy reference path of the wrist sensor
        if elastic:
            robot_diagram.GetSubsystemByName("plant_rate_truth").use_compiled_step(False)
        else:
            robot_diagram.GetSubsystemByName("ft_sensor").model().compiled = False
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    SetRobotInitialState(plant, instance, context, config)
    simulator.AdvanceTo(duration)
    return {name: log.FindLog(context).data().T for name, log in logs.items()}


@pytest.mark.parametrize("elastic", [False, True])
def test_ft_sensor_reads_zero_at_rest(elastic):
    far_wall = WallConfig(enabled=True, position=[2.5, 0.0, 0.75])  # 1.9 m beyond the tip
    logs = _SimulateHeld(
        ForceSensorConfig(ideal=True),
        far_wall,
        np.zeros(3),
        duration=0.2,
        log_period=0.01,
        elastic=elastic,
    )
    # Still: the arm does not move under exact gravity compensation.
    assert np.abs(logs["true_state"][:, N:]).max() < 1e-6
    np.testing.assert_allclose(logs["true_state"][-1, :N], Q0, atol=1e-6)
    if not elastic:  # ideal encoders give the true state (on the motors when flexible)
        np.testing.assert_array_equal(logs["measured_state"], logs["true_state"])
    # Tool weight compensated: the sensor reads zero force and moment (from the first plant
    # step on; t = 0 is `test_ft_sensor_reads_zero_before_the_first_plant_step`).
    w = logs["measured_wrench"][1:]
    assert np.abs(w[:, :3]).max() <= 1e-3, w[-1]
    assert np.abs(w[:, 3:]).max() <= 1e-3, w[-1]
    np.testing.assert_array_equal(logs["contact_wrench"], 0.0)


def test_ft_sensor_reads_zero_before_the_first_plant_step():
    config = RobotConfig(
        wall=WallConfig(enabled=False),
        friction=FrictionConfig(enabled=False),
        ft_sensor=ForceSensorConfig(ideal=True),
    )
    robot, plant, instance = MakeRobot(config)
    simulator = Simulator(robot)
    context = simulator.get_mutable_context()
    SetRobotInitialState(plant, instance, context, config)
    robot.GetInputPort("actuation").FixValue(context, np.zeros(N))
    simulator.Initialize()
    w = robot.GetOutputPort("measured_wrench").Eval(context)
    assert np.abs(w).max() <= 1e-3, w


@pytest.mark.parametrize("elastic", [False, True])
def test_ft_sensor_equals_contact_force_when_pushing(elastic):
    """The tool points straight down at Q0: a wall whose face touches the bottom of the probe
    sphere (x_Wa = −z_W, i.e. rpy = (0, π/2, 0)), a 10 N downward push, settle 1 s."""
    model = IdentifiedModel(IdentifiedModelConfig(exact=True))
    X_WP = model.ToolTipPose(Q0)
    np.testing.assert_allclose(X_WP.rotation().col(2), [0, 0, -1], atol=1e-4)
    p_WP = X_WP.translation()
    wall = WallConfig(
        enabled=True,
        position=list(p_WP - [0.0, 0.0, TIP_RADIUS]),
        rpy=[0.0, np.pi / 2, 0.0],
        size=[0.05, 0.3, 0.3],
    )
    logs = _SimulateHeld(
        ForceSensorConfig(ideal=True),
        wall,
        np.array([0.0, 0.0, -10.0]),
        duration=1.0,
        log_period=0.01,
        elastic=elastic,
    )
    f_contact = logs["contact_wrench"][-1]
    f_sensor = logs["measured_wrench"][-1]
    # In contact, pushing down with ≈ 10 N (the joint PD takes a little of the push).
    assert -11.0 < f_contact[2] < -9.0, f_contact
    assert np.abs(logs["true_state"][-1, N:]).max() < 1e-4  # settled
    np.testing.assert_allclose(f_sensor, f_contact, atol=1e-3)


@pytest.mark.parametrize("elastic", [False, True])
def test_ft_sensor_bias_noise_resolution(elastic):
    """α = exp(−2π·10⁶·5e-4) = 0: y_k = Q(F + b + w_k) exactly, F ≈ 0 at rest.

    Mean ≈ b (±4σ/√n), std ≈ √(σ² + r²/12) (±10 %), every value a multiple of r.
    """
    bias = [0.5, -0.3, 0.2, 0.01, -0.02, 0.03]  # [N, N·m]
    sigma = np.array([0.1, 0.1, 0.1, 0.005, 0.005, 0.005])
    res = np.array([0.02, 0.02, 0.02, 0.001, 0.001, 0.001])
    ft = ForceSensorConfig(
        ideal=False,
        period=5e-4,
        bias=bias,
        noise_std=list(sigma),
        resolution=list(res),
        cutoff_hz=1e6,
        seed=7,
        tare_at_start=False,  # the raw electronics (the tare has its own test)
        bias_drift=[0.0] * 6,  # (the drift has its own test)
    )
    logs = _SimulateHeld(ft, WallConfig(enabled=False), np.zeros(3), duration=1.0, log_period=5e-4,
                         elastic=elastic)
    # Skip the start: the initial state (F + b, unquantised) and the t = 0 sample, taken
    # before the plant's first step (`test_ft_sensor_reads_zero_before_the_first_plant_step`).
    y = logs["measured_wrench"][10:]
    n = len(y)
    assert n > 1900
    np.testing.assert_allclose(y / res, np.round(y / res), atol=1e-6)
    std = np.sqrt(sigma**2 + res**2 / 12)  # white noise + uniform quantisation error
    assert np.all(np.abs(y.mean(axis=0) - bias) <= 4 * std / np.sqrt(n)), y.mean(axis=0)
    np.testing.assert_allclose(y.std(axis=0), std, rtol=0.1)


@pytest.mark.parametrize("elastic", [False, True])
def test_ft_sensor_low_pass_and_seed(elastic):
    """y⁺ = α y + (1 − α) u with white u (var σ²): var y = σ² (1 − α)/(1 + α).

    f_c = 100 Hz, T = 5e-4 s: α = exp(−0.3141593) = 0.7304027, √((1−α)/(1+α)) = 0.39472.
    Resolution 0 (no quantisation); the same seed gives the same readings.
    """
    sigma = np.array([0.2, 0.2, 0.2, 0.01, 0.01, 0.01])
    ft = ForceSensorConfig(
        ideal=False,
        period=5e-4,
        bias=[0.0] * 6,
        noise_std=list(sigma),
        resolution=[0.0] * 6,
        cutoff_hz=100.0,
        seed=11,
        tare_at_start=False,
        bias_drift=[0.0] * 6,
    )
    logs = _SimulateHeld(ft, WallConfig(enabled=False), np.zeros(3), duration=1.0, log_period=5e-4,
                         elastic=elastic)
    y = logs["measured_wrench"][20:]
    # Unit DC gain: the mean of n filtered samples still has variance ≈ σ²/n.
    assert np.all(np.abs(y.mean(axis=0)) <= 4 * sigma / np.sqrt(len(y))), y.mean(axis=0)
    # The std estimate of an AR(1) series has fewer effective samples (≈ n(1−α²)/(1+α²)).
    np.testing.assert_allclose(y.std(axis=0), 0.39472 * sigma, rtol=0.12)
    again = _SimulateHeld(
        ft, WallConfig(enabled=False), np.zeros(3), duration=0.05, log_period=5e-4,
        elastic=elastic)["measured_wrench"]
    np.testing.assert_array_equal(again, logs["measured_wrench"][: len(again)])


@pytest.mark.parametrize("elastic", [False, True])
def test_ft_sensor_tares_at_start(elastic):
    """With a 5 N offset the tared sensor reads 0 during the 50 ms window, then the reading
    minus the window's mean: ≈ 0 at rest (within 4σ/√n_tare), every axis."""
    bias = [5.0, -3.0, 2.0, 0.1, -0.2, 0.3]
    sigma = np.array([0.05, 0.05, 0.05, 0.002, 0.002, 0.002])
    ft = ForceSensorConfig(ideal=False, period=5e-4, bias=bias, noise_std=list(sigma),
                           resolution=[0.0] * 6, cutoff_hz=1e6, seed=3, tare_duration=0.05)
    logs = _SimulateHeld(ft, WallConfig(enabled=False), np.zeros(3), duration=0.5,
                         log_period=5e-4, elastic=elastic)
    y = logs["measured_wrench"]
    t = np.arange(len(y)) * 5e-4  # the loggers sample at t = 0, 5e-4, …
    np.testing.assert_array_equal(y[t < 0.049], 0.0)  # taring
    after = y[t > 0.06]
    n_tare = 0.05 / 5e-4
    assert np.all(np.abs(after.mean(axis=0)) <= 4 * sigma / np.sqrt(n_tare) + 4 * sigma
                  / np.sqrt(len(after))), after.mean(axis=0)
    untared = _SimulateHeld(dataclasses.replace(ft, tare_at_start=False),
                            WallConfig(enabled=False), np.zeros(3), duration=0.2,
                            log_period=5e-4, elastic=elastic)["measured_wrench"][20:]
    np.testing.assert_allclose(untared.mean(axis=0), bias, atol=0.02)


def test_ft_bias_drift_is_a_random_walk_of_the_documented_rate():
    """b_d⁺ = b_d + σ_d √T ξ: with no noise, quantisation or filter the reading is
    x + b + b_d; its increments have std σ_d √T and zero mean; the default σ_d = 0.0122 N/√s
    is 0.3 N after 10 minutes (1σ)."""
    from pa10_drake.truth.sensors import SensorElectronics

    default = ForceSensorConfig()
    assert default.bias_drift[0] * math.sqrt(600.0) == pytest.approx(0.3, rel=0.01)
    T = 5e-4
    rate = np.array([0.0122, 0.0122, 0.0122, 6.1e-4, 6.1e-4, 6.1e-4])
    config = ForceSensorConfig(period=T, bias=[0.0] * 6, noise_std=[0.0] * 6,
                               resolution=[0.0] * 6, cutoff_hz=1e7, bias_drift=list(rate),
                               seed=3)
    electronics = SensorElectronics(config, 6)
    x = np.zeros(6)
    y = electronics.Initial(x)
    readings = []
    for _ in range(20000):
        y = electronics.Next(y, x)
        readings.append(y)
    steps = np.diff(np.array(readings), axis=0)
    np.testing.assert_allclose(steps.std(axis=0), rate * math.sqrt(T), rtol=0.03)
    assert np.all(np.abs(steps.mean(axis=0)) < 4 * rate * math.sqrt(T) / math.sqrt(len(steps)))
    # Reset restarts the same walk
    electronics.Reset()
    y = electronics.Initial(x)
    np.testing.assert_array_equal(electronics.Next(y, x), readings[0])


@pytest.mark.parity
@pytest.mark.parametrize("elastic", [False, True])
def test_compiled_ft_sample_equals_the_numpy_path(elastic):
    """Pushing on a wall (rotated sensor, contact wrench non-zero), with noise, drift,
    quantisation and filter: the compiled `sensor_kernel` wrench and electronics read
    exactly what the NumPy TrueWrench + SensorElectronics read (flexible truth: the whole
    `PlantRateStep` against the NumPy laws, drive units included)."""
    from pa10_drake.truth.sensor_kernel import CompiledElectronics

    if CompiledElectronics is None:
        pytest.skip("numba not installed")
    model = IdentifiedModel(IdentifiedModelConfig(exact=True))
    p_WP = model.ToolTipPose(Q0).translation()
    wall = WallConfig(enabled=True, position=list(p_WP - [0.0, 0.0, TIP_RADIUS]),
                      rpy=[0.0, np.pi / 2, 0.0], size=[0.05, 0.3, 0.3])
    ft = ForceSensorConfig(seed=4, tare_at_start=False)  # default electronics, drift on
    runs = [_SimulateHeld(ft, wall, np.array([3.0, -2.0, -10.0]), duration=0.3,
                          log_period=5e-4, compiled=c, elastic=elastic) for c in (True, False)]
    a, b = runs[0]["measured_wrench"], runs[1]["measured_wrench"]
    assert np.abs(a[-1, :3]).max() > 5.0  # in contact
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    for name in ("true_state", "measured_state"):
        np.testing.assert_allclose(runs[0][name], runs[1][name], rtol=1e-12, atol=1e-12)


@pytest.mark.parity
def test_sensor_rotation_from_the_joint_angles_equals_the_plant_body_pose():
    """R_WS(q) of the wrist sensor's kinematic chain (NumPy and compiled) is the plant's
    own pose of the sensor body, to round-off, at random joint angles."""
    from pa10_drake.truth.sensor_kernel import CompiledSensorRotation
    from pa10_drake.truth.sensors import KinematicChain, SensorRotation

    robot, plant, instance = MakeRobot(RobotConfig())
    context = plant.CreateDefaultContext()
    sensor = plant.GetBodyByName("ft_sensor")
    chain, chain_q = KinematicChain(plant, sensor)
    rng = np.random.default_rng(8)
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, N)
        plant.SetPositions(context, instance, q)
        expected = plant.EvalBodyPoseInWorld(context, sensor).rotation().matrix()
        x = np.concatenate([q, np.zeros(N)])
        np.testing.assert_allclose(SensorRotation(x, chain, chain_q), expected, atol=1e-14)
        if CompiledSensorRotation is not None:
            R = np.empty((3, 3))
            CompiledSensorRotation(x, chain, chain_q, R)
            np.testing.assert_allclose(R, expected, atol=1e-14)


def test_tool_tip_position_from_the_joint_angles_equals_the_plant_pose():
    """p_WP(q) of the sensor's kinematic chain (`sensor_kernel.TipPosition`, the moment
    point of the default truth's contact wrench) is the plant's tool-tip position."""
    from pa10_drake.truth.sensor_kernel import TipPosition
    from pa10_drake.truth.sensors import KinematicChain, WristSensorModel

    robot, plant, instance = MakeRobot(RobotConfig())
    context = plant.CreateDefaultContext()
    chain, chain_q = KinematicChain(plant, plant.GetBodyByName("ft_sensor"))
    p_SP = WristSensorModel(plant, ForceSensorConfig()).p_SP
    tip = plant.GetFrameByName("tool_tip")
    rng = np.random.default_rng(9)
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, N)
        plant.SetPositions(context, instance, q)
        expected = tip.CalcPoseInWorld(context).translation()
        p_WP = np.empty(3)
        TipPosition(np.r_[q, np.zeros(N)], chain, chain_q, p_SP, p_WP)
        np.testing.assert_allclose(p_WP, expected, atol=1e-14)


def test_default_truth_contact_wrench_equals_the_contact_results_summed_at_the_tip():
    """The flexible truth's contact wrench (`PlantRateTruth`: tip from the joint angles)
    equals `ContactWrench` on the same plant (tip from the plant's body poses), pushing on a
    tilted wall: force exactly, moment about the tip to round-off."""
    from pa10_drake.truth.sensors import ContactWrench

    model = IdentifiedModel(IdentifiedModelConfig(exact=True))
    p_WP = model.ToolTipPose(Q0).translation()
    wall = WallConfig(enabled=True, position=list(p_WP - [0.0, 0.0, TIP_RADIUS]),
                      rpy=[0.0, np.pi / 2 - 0.2, 0.1], size=[0.05, 0.3, 0.3])

    def Reference(builder, robot):
        plant = robot.GetSubsystemByName("plant")
        cw = builder.AddSystem(ContactWrench(plant))
        builder.Connect(robot.GetOutputPort("contact_results"), cw.GetInputPort("contact_results"))
        builder.Connect(robot.GetOutputPort("body_poses"), cw.GetInputPort("body_poses"))
        return cw.get_output_port()

    logs = _SimulateHeld(ForceSensorConfig(ideal=True), wall, np.array([2.0, -1.0, -10.0]),
                         duration=0.3, log_period=5e-3, elastic=True,
                         extra_logs=(("reference", Reference),))
    got, expected = logs["contact_wrench"], logs["reference"]
    assert np.abs(got[-1, :3]).max() > 5.0 and np.abs(got[-1, 3:]).max() > 1e-4  # in contact
    np.testing.assert_array_equal(got[:, :3], expected[:, :3])
    np.testing.assert_allclose(got[:, 3:], expected[:, 3:], rtol=0, atol=1e-14)


def test_default_truth_ft_sensor_samples_at_its_period():
    """`ft_sensor.period` = 2 h in the plant-rate system: the reading changes only at
    multiples of 2 h (noise on every sample), and every such sample is a new reading."""
    h = RobotConfig().plant.time_step
    ft = ForceSensorConfig(period=2 * h, tare_at_start=False, seed=2)
    logs = _SimulateHeld(ft, WallConfig(enabled=False), np.zeros(3), duration=0.05,
                         log_period=h, elastic=True)
    y = logs["measured_wrench"][:, 0]
    changes = np.flatnonzero(np.diff(y) != 0.0) + 1  # the log index where a new value shows
    # A sample taken by the update at t = 2kh shows from the next step on: index 2k + 1.
    np.testing.assert_array_equal(changes % 2, 1)
    assert len(changes) >= len(y) // 2 - 2


def test_plant_rate_noise_blocks_are_one_draw_per_sample():
    """The plant-rate system's sensor draws its normals in blocks of `DRAW_BLOCK` samples:
    the same sequence as one `standard_normal(draws)` per sample, across a refill and after a
    re-initialization."""
    from pa10_drake.truth.plant_rate import DRAW_BLOCK

    config = RobotConfig(ft_sensor=ForceSensorConfig(seed=5))
    robot, plant, instance = MakeRobot(config)
    truth = robot.GetSubsystemByName("plant_rate_truth")
    context = robot.CreateDefaultContext()
    robot.GetInputPort("actuation").FixValue(context, np.zeros(N))
    for _ in range(2):
        robot.ExecuteInitializationEvents(context)
        rng = np.random.default_rng(5)
        n = truth.sensor().draws
        assert n == 12  # noise and drift
        for k in range(DRAW_BLOCK + 3):
            np.testing.assert_array_equal(truth._NextDraws(), rng.standard_normal(n))
