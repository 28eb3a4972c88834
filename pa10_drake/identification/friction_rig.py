"""The virtual identification rig (docs/friction.md): the truth robot on a joint-velocity servo
with the identified model's feed-forward, velocity sweeps and breakaway ramps, one joint at a
time. The experiment and the fit are `friction_identification.py`."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    Context,
    DiagramBuilder,
    DiscreteValues,
    EventStatus,
    LeafSystem,
)
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    LogVectorOutput,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig
from pa10_drake.truth.robot import MakeRobot, RobotConfig, WallConfig
from pa10_drake.truth.sensors import ForceSensorConfig

N = 7


FIG4_START_POSE = [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]  # [rad] diagrams/fig4_line.yaml


def _LogSpeeds(count: int, v_min: float = 1e-3, v_max: float = 0.5) -> list[float]:
    return [float(v) for v in np.geomspace(v_min, v_max, count)]


@dataclass
class IdentificationConfig:
    """The virtual experiment (module docstring); the truth robot stays at its defaults."""

    time_step: float = 5e-4  # [s] plant step = servo period
    q_test: list[float] = field(default_factory=lambda: list(FIG4_START_POSE))  # [rad]
    joints: list[int] = field(default_factory=lambda: list(range(1, N + 1)))  # [-] 1…7
    speeds: list[float] = field(default_factory=lambda: _LogSpeeds(10))  # [rad/s] |v|, ± each
    # Servo gains per joint, on the motor encoders. The servo acts on the motor's inertia
    # J_m (≈ 0.75 / 0.21 / 0.0058 kg·m²) at high frequency — the drive's spring hides the
    # link — so K_d h/J_m = 0.2 (a sampled derivative with one period of delay is stable
    # well below 1) and K_p = (K_d/1.4)²/J_m (ζ ≈ 0.7 on the motor). The wrist's K_d is then
    # far below its Stribeck slope 0.86 (Fs − Fc)/vs ≈ 41 N·m·s/rad, so its slowest sweeps
    # stick-slip, as on a real arm whose velocity loop runs at this rate; the fit uses
    # |v| ≥ fit_min_speed only.
    kp: list[float] = field(
        default_factory=lambda: [6e4, 6e4, 1.7e4, 1.7e4, 470.0, 470.0, 470.0]
    )  # [N·m/rad]
    kd: list[float] = field(
        default_factory=lambda: [300.0, 300.0, 85.0, 85.0, 2.3, 2.3, 2.3]
    )  # [N·m·s/rad]
    acceleration: float = 10.0  # [rad/s²] mean run-up acceleration (smooth-step velocity)
    min_run_up_time: float = 0.05  # [s]
    # The links ring on the drives' springs at 6–25 Hz with little damping (ζ ≈ 0.05, an
    # envelope time constant 1/(ζω) ≈ 0.15 s at the shoulder): the runs settle 0.3 s and
    # average over ≥ 0.25 s (≥ 5 periods of the slowest mode) — at 0.5 rad/s the window then
    # spans 0.125 rad, two periods of the wave-generator ripple, whose mean it measures.
    settle_time: float = 0.3  # [s] at constant speed before the window, plus …
    settle_angle: float = 1e-3  # [rad] … the time to travel this angle (bristle transient)
    window_angle: float = 0.01  # [rad] window length at high speed (centred on q_test) …
    window_min: float = 0.25  # [s] … but at least this long …
    window_max: float = 1.0  # [s] … and at most this long
    fit_min_speed: float = 0.05  # [rad/s] sweep points used by the Coulomb + viscous fit
    # [rad] how far the (motor) encoder must move for the joint to count as broken away
    breakaway_angle: float = 1e-3
    ramp_start_fraction: float = 0.85  # [-] of the low-speed friction, reached smoothly …
    ramp_start_time: float = 0.2  # [s] … in this time
    ramp_rate_fraction: float = 0.25  # [1/s] then the slow ramp, fraction of it per second
    ramp_end_fraction: float = 2.0  # [-] the ramp stops here (no breakaway: reported NaN)
    sign_width: float = 0.01  # [rad/s] smooth-sign width written to the estimate
    # The truth to identify (None: the default truth), made cold and without a wall
    truth: RobotConfig | None = None

    def __post_init__(self) -> None:
        c = "IdentificationConfig"
        if not self.time_step > 0.0:
            raise ValueError(f"{c}.time_step: {self.time_step}; must be > 0 s")
        if len(self.q_test) != N:
            raise ValueError(f"{c}.q_test: {len(self.q_test)} entries; must have {N}")
        if not self.joints or any(j not in range(1, N + 1) for j in self.joints):
            raise ValueError(f"{c}.joints: {self.joints}; must be a non-empty list of 1…{N}")
        if not self.speeds or any(not (v > 0.0) for v in self.speeds):
            raise ValueError(f"{c}.speeds: {self.speeds}; must be a non-empty list of > 0")
        if sum(v >= self.fit_min_speed for v in self.speeds) < 2:
            raise ValueError(
                f"{c}.speeds: fewer than 2 speeds >= fit_min_speed {self.fit_min_speed}; "
                "the fit needs two per sign"
            )
        for name in ("kp", "kd"):
            gains = getattr(self, name)
            if len(gains) != N or any(not (k > 0.0) for k in gains):
                raise ValueError(f"{c}.{name}: {gains}; must be {N} entries > 0")
        for name in (
            "acceleration",
            "min_run_up_time",
            "window_angle",
            "window_min",
            "breakaway_angle",
            "ramp_start_time",
            "ramp_rate_fraction",
            "sign_width",
        ):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{c}.{name}: {getattr(self, name)}; must be > 0")
        if not (self.settle_time >= 0.0 and self.settle_angle >= 0.0):
            raise ValueError(f"{c}.settle_time/settle_angle: must be >= 0")
        if not self.window_max >= self.window_min:
            raise ValueError(f"{c}.window_max: {self.window_max}; must be >= window_min")
        if not 0.0 < self.ramp_start_fraction < 1.0 < self.ramp_end_fraction:
            raise ValueError(
                f"{c}.ramp_start_fraction/ramp_end_fraction: {self.ramp_start_fraction}, "
                f"{self.ramp_end_fraction}; need 0 < start < 1 < end"
            )


def QuickConfig() -> IdentificationConfig:
    """Fewer points for the tests: 4 speeds per sign, short windows, all 7 joints."""
    return IdentificationConfig(speeds=[1e-3, 1e-2, 0.1, 0.5], window_max=0.3, settle_angle=6e-4)


def IdentificationRobotConfig(time_step: float, q_test: list[float],
                              truth: RobotConfig | None = None) -> RobotConfig:
    """The truth robot of the experiment, as a lab meets it: the default truth (drives,
    friction, torque-constant errors, motor encoders) at plant step `time_step`, starting
    at q_test, **cold** (just powered on: `warmup.time_since_power_on` 0), wall off and the
    F/T sensor ideal (unused)."""
    truth = truth or RobotConfig()
    friction = dataclasses.replace(
        truth.friction, warmup=dataclasses.replace(truth.friction.warmup,
                                                   time_since_power_on=0.0))
    return dataclasses.replace(
        truth,
        plant=MultibodyPlantConfig(time_step=time_step, discrete_contact_approximation="lagged"),
        initial_q=list(q_test),
        wall=WallConfig(enabled=False),
        friction=friction,
        ft_sensor=ForceSensorConfig(ideal=True),
    )


def ServoTorque(
    tau_model: np.ndarray,
    e: np.ndarray,
    e_dot: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    mask: np.ndarray,
    tau_r: np.ndarray,
) -> np.ndarray:
    """τ = τ_model + m ⊙ (K_p e + K_d ė) + τ_r  [N·m]."""
    return tau_model + mask * (kp * e + kd * e_dot) + tau_r


class IdentificationServo(LeafSystem):
    """Per-joint velocity PI / position lock with the identified model's feed-forward.

        e = q_d − q̃,  ė = q̇_d − ṽ
        τ_model = Â(q̃) q̈_d + Ĉ(q̃, ṽ) + ĝ(q̃)
        τ = τ_model + m ⊙ (K_p e + K_d ė) + τ_r

    Sampled at the plant step (seeing the plant state after its step, so no delay); τ and
    τ_model are held in the discrete state.

    .. pydrake_system::

        name: identification_servo
        input_ports:
        - measured_state
        - desired_state
        - desired_acceleration
        - torque_offset
        - servo_mask
        output_ports:
        - actuation
        - model_torque

    * ``measured_state`` [q̃; ṽ] (14), ``desired_state`` [q_d; q̇_d] (14),
      ``desired_acceleration`` q̈_d (7), ``torque_offset`` τ_r (7) [N·m],
      ``servo_mask`` m (7, 0 or 1).
    * ``actuation`` τ (7) [N·m]; ``model_torque`` τ_model (7) [N·m].
    """

    def __init__(self, model: IdentifiedModel, kp, kd, period: float) -> None:
        super().__init__()
        self._model = model
        self._kp = np.asarray(kp, dtype=float)
        self._kd = np.asarray(kd, dtype=float)
        self._state_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._desired_port = self.DeclareVectorInputPort(name="desired_state", size=2 * N)
        self._accel_port = self.DeclareVectorInputPort(name="desired_acceleration", size=N)
        self._offset_port = self.DeclareVectorInputPort(name="torque_offset", size=N)
        self._mask_port = self.DeclareVectorInputPort(name="servo_mask", size=N)
        self._tau_index = self.DeclareDiscreteState(N)
        self._model_index = self.DeclareDiscreteState(N)
        self.DeclareStateOutputPort(name="actuation", state_index=self._tau_index)
        self.DeclareStateOutputPort(name="model_torque", state_index=self._model_index)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._Update)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._Update
        )

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        x = self._state_port.Eval(context)
        x_d = self._desired_port.Eval(context)
        q, v = x[:N], x[N:]
        A, C, g = self._model.JointDynamics(q, v)
        # τ_model = Â q̈_d + Ĉ + ĝ
        tau_model = A @ self._accel_port.Eval(context) + C + g
        # τ = τ_model + m ⊙ (K_p e + K_d ė) + τ_r
        tau = ServoTorque(
            tau_model,
            x_d[:N] - q,
            x_d[N:] - v,
            self._kp,
            self._kd,
            self._mask_port.Eval(context),
            self._offset_port.Eval(context),
        )
        discrete_state.set_value(self._tau_index, tau)
        discrete_state.set_value(self._model_index, tau_model)


@dataclass
class _Bench:
    diagram: object
    plant: object
    instance: object
    reference: TrajectorySource
    offset: TrajectorySource
    mask: ConstantVectorSource
    state_log: object
    motor_log: object
    measured_log: object
    transmission_log: object
    tau_log: object
    model_log: object
    simulator: Simulator
    model: IdentifiedModel


def _Constant(q: np.ndarray) -> PiecewisePolynomial:
    return PiecewisePolynomial.FirstOrderHold([0.0, 1.0], np.column_stack([q, q]))


def MakeBench(config: IdentificationConfig) -> _Bench:
    """Truth robot + identification servo + reference sources + loggers, built once."""
    builder = DiagramBuilder()
    robot, plant, instance = MakeRobot(IdentificationRobotConfig(config.time_step, config.q_test,
                                                                 config.truth))
    builder.AddNamedSystem("robot", robot)
    model = IdentifiedModel(IdentifiedModelConfig())
    servo = builder.AddNamedSystem(
        "identification_servo",
        IdentificationServo(model, config.kp, config.kd, config.time_step),
    )
    q_test = np.asarray(config.q_test, dtype=float)
    reference = builder.AddNamedSystem(
        "reference", TrajectorySource(_Constant(q_test), output_derivative_order=2)
    )
    split = builder.AddNamedSystem("reference_split", Demultiplexer([2 * N, N]))
    offset = builder.AddNamedSystem("torque_offset", TrajectorySource(_Constant(np.zeros(N))))
    mask = builder.AddNamedSystem("servo_mask", ConstantVectorSource(np.ones(N)))
    builder.Connect(reference.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), servo.GetInputPort("desired_state"))
    builder.Connect(split.get_output_port(1), servo.GetInputPort("desired_acceleration"))
    builder.Connect(offset.get_output_port(), servo.GetInputPort("torque_offset"))
    builder.Connect(mask.get_output_port(), servo.GetInputPort("servo_mask"))
    builder.Connect(robot.GetOutputPort("measured_state"), servo.GetInputPort("measured_state"))
    builder.Connect(servo.GetOutputPort("actuation"), robot.GetInputPort("actuation"))
    h = config.time_step
    state_log = LogVectorOutput(robot.GetOutputPort("true_state"), builder, publish_period=h)
    motor_log = LogVectorOutput(robot.GetOutputPort("motor_state"), builder, publish_period=h)
    measured_log = LogVectorOutput(robot.GetOutputPort("measured_state"), builder,
                                   publish_period=h)
    transmission_log = LogVectorOutput(robot.GetOutputPort("transmission_torque"), builder,
                                       publish_period=h)
    tau_log = LogVectorOutput(servo.GetOutputPort("actuation"), builder, publish_period=h)
    model_log = LogVectorOutput(servo.GetOutputPort("model_torque"), builder, publish_period=h)
    diagram = builder.Build()
    diagram.set_name("friction_identification")
    simulator = Simulator(diagram)
    return _Bench(
        diagram=diagram,
        plant=plant,
        instance=instance,
        reference=reference,
        offset=offset,
        mask=mask,
        state_log=state_log,
        motor_log=motor_log,
        measured_log=measured_log,
        transmission_log=transmission_log,
        tau_log=tau_log,
        model_log=model_log,
        simulator=simulator,
        model=model,
    )


def RunSegment(
    bench: _Bench,
    *,
    q0: np.ndarray,
    reference: PiecewisePolynomial,
    torque_offset: PiecewisePolynomial,
    mask: np.ndarray,
    duration: float,
    stop_joint: int | None = None,
    stop_angle: float = math.inf,
) -> dict:
    """One run from rest at q0 (relaxed bristles); returns the logs (t, q, v, τ, τ_model).

    With `stop_joint` (0-based), the run ends once the link has moved |q_j − q0_j| >
    `stop_angle` (only to save time: nothing is measured from the truth's state).
    """
    bench.reference.UpdateTrajectory(reference)
    bench.offset.UpdateTrajectory(torque_offset)
    simulator = bench.simulator
    context = simulator.get_mutable_context()
    context.SetTime(0.0)
    bench.mask.get_mutable_source_value(
        bench.mask.GetMyMutableContextFromRoot(context)
    ).SetFromVector(mask)
    plant_context = bench.plant.GetMyMutableContextFromRoot(context)
    bench.plant.SetPositions(plant_context, bench.instance, q0)
    bench.plant.SetVelocities(plant_context, bench.instance, np.zeros(N))
    loggers = (bench.state_log, bench.motor_log, bench.measured_log, bench.transmission_log,
               bench.tau_log, bench.model_log)
    for logger in loggers:
        logger.FindMutableLog(context).Clear()
    if stop_joint is None:
        simulator.clear_monitor()
    else:
        plant, instance = bench.plant, bench.instance

        def Monitor(root_context):
            q = plant.GetPositions(plant.GetMyContextFromRoot(root_context), instance)
            if abs(q[stop_joint] - q0[stop_joint]) > stop_angle:
                return EventStatus.ReachedTermination(bench.diagram, "broke away")
            return EventStatus.DidNothing()

        simulator.set_monitor(Monitor)
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    def Data(logger):
        return logger.FindLog(context).data().T.copy()

    x = bench.state_log.FindLog(context)
    motor, measured = Data(bench.motor_log), Data(bench.measured_log)
    return {
        "t": x.sample_times().copy(),
        "q": x.data()[:N].T.copy(),  # the links (truth)
        "v": x.data()[N:].T.copy(),
        "theta": motor[:, :N], "theta_dot": motor[:, N:],  # the motors (truth)
        "q_measured": measured[:, :N], "v_measured": measured[:, N:],  # the encoders
        "tau_transmission": Data(bench.transmission_log),  # truth
        "tau": Data(bench.tau_log),
        "tau_model": Data(bench.model_log),
        "simulated_s": context.get_time(),
    }


def SmoothStep(x: np.ndarray) -> np.ndarray:
    """s(x) = 3x² − 2x³ on [0, 1], 0 before, 1 after."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class SweepPlan:
    """Timing of one constant-velocity run (signed speed v)."""

    v: float  # [rad/s]
    run_up: float  # [s] smooth-step velocity 0 → v
    window_start: float  # [s]
    window_end: float  # [s] = end of the run
    q_start: float  # [rad] so that q_d(window centre) = q_test


def PlanSweep(config: IdentificationConfig, v: float, q_test: float) -> SweepPlan:
    """Run-up, settling and window of the run at signed speed v through the angle q_test.

    Args:
        config: the experiment (run-up, settling and window settings).
        v: commanded joint speed, signed [rad/s].
        q_test: the tested joint's angle at the window centre [rad].
    """
    speed = abs(v)
    # run-up T_a = max(T_min, |v|/a); ∫ v s(t/T_a) dt over the run-up = v T_a/2
    run_up = max(config.min_run_up_time, speed / config.acceleration)
    settle = config.settle_time + config.settle_angle / speed
    window = min(max(config.window_angle / speed, config.window_min), config.window_max)
    window_start = run_up + settle
    window_end = window_start + window
    # q_d(t_centre) = q_start + v (T_a/2 + settle + window/2) = q_test
    q_start = q_test - v * (0.5 * run_up + settle + 0.5 * window)
    return SweepPlan(v, run_up, window_start, window_end, q_start)


def SweepReference(plan: SweepPlan, q_hold: np.ndarray, joint: int) -> PiecewisePolynomial:
    """q_d(t): joint `joint` (0-based) with velocity v s(t/T_a), the others at q_hold."""
    Ta, v = plan.run_up, plan.v
    t = np.concatenate((np.linspace(0.0, Ta, 41), [plan.window_end + 0.01]))
    x = np.clip(t / Ta, 0.0, 1.0)
    # q = q_start + v T_a (x³ − x⁴/2) during the run-up, then + v (t − T_a)
    q_j = plan.q_start + v * Ta * (x**3 - 0.5 * x**4) + v * np.maximum(t - Ta, 0.0)
    v_j = v * SmoothStep(x)
    q = np.tile(q_hold[:, None], (1, t.size))
    qdot = np.zeros_like(q)
    q[joint], qdot[joint] = q_j, v_j
    return PiecewisePolynomial.CubicHermite(t, q, qdot)


def RampProfile(config: IdentificationConfig, prior: float) -> tuple[np.ndarray, np.ndarray]:
    """τ_r(t): smooth rise to f₀·P in T₀, then slope ρ·P up to f₁·P (P signed) → (t, τ)."""
    f0, T0 = config.ramp_start_fraction, config.ramp_start_time
    rate = config.ramp_rate_fraction
    T1 = T0 + (config.ramp_end_fraction - f0) / rate
    t = np.concatenate((np.linspace(0.0, T0, 21), [T1]))
    tau = prior * np.where(t <= T0, f0 * SmoothStep(t / T0), f0 + rate * (t - T0))
    return t, tau


def RampTrajectory(t: np.ndarray, tau_j: np.ndarray, joint: int) -> PiecewisePolynomial:
    tau = np.zeros((N, t.size))
    tau[joint] = tau_j
    return PiecewisePolynomial.FirstOrderHold(t, tau)
