"""Closed-loop and timing tests of the conventional OSC (issue 4) and the multi-rate OSC
(issue 5), each against an independent computation."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from pa10_drake.common.records import MakeRecord, Pack
from pa10_drake.common.rotations import RotationToQuaternion
from pa10_drake.common.task_reference import TASK_REFERENCE
from pa10_drake.control import opspace, osc_law
from pa10_drake.control.multirate_law import (
    SAMPLE,
    ForceAxisProjector,
    InnerAcceleration,
    InnerTorque,
    ModelAcceleration,
    ModelVelocity,
    SplitForceAxes,
)
from pa10_drake.control.multirate_osc import (
    InnerVelocityLoop,
    MakeMultirateOsc,
    MultirateOsc,
)
from pa10_drake.control.osc_gains import OscGains
from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig, ParsePa10
from pa10_drake.references.task import TaskReferenceConfig, TaskReferenceSource
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.simulation.runner import Run
from pa10_drake.truth.robot import (
    MakeRobot,
    RobotConfig,
    SetRobotInitialState,
)
from pa10_drake.truth.sensors import EncoderConfig, ForceSensorConfig
from pa10_drake.truth.wall import WallConfig

REPO = Path(__file__).resolve().parent.parent
FIG4 = REPO / "diagrams" / "fig4_line.yaml"
FIG7 = REPO / "diagrams" / "fig7_force.yaml"
Q0 = np.array([0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0])
N = 7


def _References(p, quat, v_d, a_d, q_rest):
    return osc_law.References(Pack(
        TASK_REFERENCE, pose_desired=np.concatenate([p, quat]), velocity_desired=v_d,
        acceleration_desired=a_d, task_frame=np.eye(3),
        null_posture=np.concatenate([q_rest, np.zeros(N)])))


def _Tau(model, q, v, ref, s=1.0):
    """τ_OSC of one tick of the law (`osc_law.Tick`, free motion, default gains)."""
    gains = MakeRecord(osc_law.OSC_GAINS, OscGains())[0]
    return osc_law.Tick(gains, 1e-3, model.chain[0], q, v, np.zeros(6), ref, np.zeros(6),
                        np.eye(6), np.zeros((6, 6)), s).tau


def test_exact_osc_makes_the_truth_plant_a_double_integrator():
    """ẍ = J q̈ + J̇ q̇ of a continuous truth plant under τ_OSC equals u_motion (11)."""
    truth = MultibodyPlant(time_step=0.0)
    instance = ParsePa10(truth)
    truth.Finalize()
    ctx = truth.CreateDefaultContext()
    model = IdentifiedModel(IdentifiedModelConfig(exact=True))
    rng = np.random.default_rng(3)
    tip = truth.GetFrameByName("tool_tip")
    for _ in range(5):
        q = Q0 + 0.2 * rng.standard_normal(N)
        v = 0.3 * rng.standard_normal(N)
        mq = model.Evaluate(q, v)
        # A reference 0.2 mm / 0.5 mrad off with some velocity and acceleration (small
        # enough that no joint reaches its effort limit, which the plant would clamp).
        p_d = mq.p_WE + 2e-4 * rng.standard_normal(3)
        quat = RotationToQuaternion(mq.R_WE)
        dq = np.concatenate([[1.0], 2.5e-4 * rng.standard_normal(3)])
        w, x, y, z = quat
        a, b, c, d = dq  # q_d = dq ⊗ q
        quat_d = np.array([a * w - b * x - c * y - d * z, a * x + b * w + c * z - d * y,
                           a * y - b * z + c * w + d * x, a * z + b * y - c * x + d * w])
        v_d = mq.J @ v + 0.005 * rng.standard_normal(6)
        a_d = 0.2 * rng.standard_normal(6)
        ref = _References(p_d, quat_d / np.linalg.norm(quat_d), v_d, a_d, Q0)
        tau = _Tau(model, q, v, ref)
        assert np.all(np.abs(tau) < model.effort_limit), tau
        # Independent u (11) from the pose error and the twist J q̇.
        x_err = opspace.PoseError(p_d, ref.pose_desired[3:], mq.p_WE, quat)
        u = a_d + 120.0 * (v_d - mq.J @ v) + 4000.0 * x_err
        truth.SetPositions(ctx, instance, q)
        truth.SetVelocities(ctx, instance, v)
        truth.get_actuation_input_port().FixValue(ctx, tau)
        qdd = truth.EvalTimeDerivatives(ctx).get_vector().CopyToVector()[N:]
        J = model.TipJacobian(q)
        xdd = J @ qdd + mq.Jdot_v
        # (the truth's own tool-tip frame agrees with the model's: kinematics only)
        assert np.allclose(tip.CalcPoseInWorld(ctx).translation(), mq.p_WE, atol=1e-12)
        np.testing.assert_allclose(xdd, u, rtol=1e-6, atol=1e-6 * np.linalg.norm(u))


def test_stiffness_scale_scales_k_mp_by_s_and_k_md_by_its_root():
    """The operator's slider s: J Â⁻¹ (τ(s) − τ(1)) = Δu = (s − 1) K_mp x̃ + (√s − 1) K_md (ẋ_d − ẋ),
    since F = Λ u + μ + p changes by Λ Δu only and J Â⁻¹ Jᵀ Λ = I (far from singular)."""
    model = IdentifiedModel(IdentifiedModelConfig())
    rng = np.random.default_rng(5)
    q, v = Q0 + 0.1 * rng.standard_normal(N), 0.2 * rng.standard_normal(N)
    mq = model.Evaluate(q, v)
    ref = _References(mq.p_WE + 1e-3 * rng.standard_normal(3), RotationToQuaternion(mq.R_WE),
                      mq.J @ v + 0.01 * rng.standard_normal(6), np.zeros(6), Q0)
    s = 2.25  # √s = 1.5
    dtau = _Tau(model, q, v, ref, s) - _Tau(model, q, v, ref)
    x_err = opspace.PoseError(ref.pose_desired[:3], ref.pose_desired[3:], mq.p_WE,
                              RotationToQuaternion(mq.R_WE))
    du = 1.25 * 4000.0 * x_err + 0.5 * 120.0 * (ref.velocity_desired - mq.J @ v)
    np.testing.assert_allclose(mq.J @ np.linalg.solve(mq.A, dtau), du, rtol=1e-6,
                               atol=1e-6 * np.linalg.norm(du))


def _IdealRun(filename, name, text="{}", duration=None):
    scenario = LoadScenario(filename=filename, scenario_name=name, scenario_text=text)
    return Run(scenario=scenario, duration=duration).summary


@pytest.mark.parametrize("name", ["conventional_ideal", "multirate_ideal"])
def test_ideal_fig4_line_tracked_to_0p05_mm(name):
    s = _IdealRun(FIG4, name)
    assert s["status"] == "ok", s["message"]
    assert s["position_error_mm"]["max"] <= 0.05, s["position_error_mm"]


@pytest.mark.parametrize("name", ["conventional_1N_ideal", "multirate_1N_ideal"])
@pytest.mark.parametrize("target", [1.0, 10.0])
def test_ideal_force_regulation_mean_error_within_0p02_N(name, target):
    s = _IdealRun(FIG7, name, f"{{task_reference: {{force_target: {target}}}}}", duration=5.0)
    assert s["status"] == "ok", s["message"]
    f = s["force_error_N"]
    assert f["contact_loss_fraction"] == 0.0
    assert abs(f["mean"]) <= 0.02, f


@pytest.mark.parametrize(
    "field, value",
    [("kp_motion", [-1.0] * 6), ("kv_force", [0.0, 0.0, -3.0, 0.0, 0.0, 0.0]),
     ("null_kd", [1.0] * 6)],
)
def test_bad_osc_gains_name_the_field(field, value):
    with pytest.raises(ValueError, match=f"^{field}"):
        OscGains(**{field: value})


def test_bad_multirate_rates_name_the_field():
    # δt must divide Δt; both must be multiples of the plant step.
    with pytest.raises(ValueError, match="outer_period"):
        LoadScenario(filename=FIG4, scenario_name="multirate",
                     scenario_text="{controller: {outer_period: 0.00175}}")
    with pytest.raises(ValueError, match="inner_period"):
        LoadScenario(filename=FIG4, scenario_name="multirate",
                     scenario_text="{controller: {inner_period: 0.0007}}")
    with pytest.raises(ValueError, match="inner_period"):
        MultirateOsc(inner_period=-1e-3)


def test_euler_step_and_model_acceleration_by_hand():
    # (21): q̇⁺ = q̇ + q̈ Δt; e.g. q̇ = 0.2, q̈ = −3, Δt = 2 ms: q̇⁺ = 0.194; half-way 0.197.
    v, qdd = np.full(N, 0.2), np.full(N, -3.0)
    np.testing.assert_allclose(ModelVelocity(v, qdd, 2e-3), 0.194, rtol=1e-15)
    np.testing.assert_allclose(ModelVelocity(v, qdd, 1e-3), 0.197, rtol=1e-15)
    # (20) with A = diag(2), C + G = 1, J = [I 0], F = 1: q̈ = (τ − 1 − Jᵀ F)/2.
    A = 2.0 * np.eye(N)
    J = np.hstack([np.eye(6), np.zeros((6, 1))])
    tau = np.arange(N, dtype=float)
    qdd = ModelAcceleration(A, tau, np.ones(N), J, np.ones(6))
    np.testing.assert_allclose(qdd, (tau - 1.0 - np.r_[np.ones(6), 0.0]) / 2.0)


def test_inner_law_by_hand():
    # (19): u = q̈_d + K_P e + K_I ∫e; q̈_d = 1, K_P = 200, e = 0.01, K_I = 1e4, ∫e = 1e-4:
    # u = 1 + 2 + 1 = 4.  (18): τ = Â u + (Ĉ + Ĝ) + τ̂_f + Jᵀ F = 2·4 + 3 + 0.5 + 0.25 = 11.75.
    one = np.ones(N)
    u = InnerAcceleration(one, 0.01 * one, 1e-4 * one, 200.0 * one, 1e4 * one)
    np.testing.assert_allclose(u, 4.0, rtol=1e-14)
    tau = InnerTorque(2.0 * np.eye(N), u, 3.0 * one, 0.5 * one, 0.25 * one)
    np.testing.assert_allclose(tau, 11.75, rtol=1e-14)


def test_force_axis_split_removes_only_the_force_direction():
    # A 2-joint toy: J = I, Ω̄ = diag(1, 0) (axis 0 force controlled), J̄ = I ⇒ P_f = diag(1, 0).
    P_f = ForceAxisProjector(np.eye(2), np.diag([1.0, 0.0]), np.eye(2))
    np.testing.assert_array_equal(P_f, np.diag([1.0, 0.0]))
    e = np.array([0.3, -0.2])
    # s = 1 keeps the P term whole; s_I = 0 drops the force axis from the integral.
    e_P, e_I = SplitForceAxes(e, P_f, 1.0, 0.0)
    np.testing.assert_array_equal(e_P, e)
    np.testing.assert_array_equal(e_I, [0.0, -0.2])
    e_P, _ = SplitForceAxes(e, P_f, 0.5, 0.0)
    np.testing.assert_allclose(e_P, [0.15, -0.2])


def _MultirateTimingLogs(duration=0.1, h=5e-4):
    """The multi-rate controller on fixed measurements and a moving reference."""
    cfg = MultirateOsc()
    model = IdentifiedModel(IdentifiedModelConfig())
    builder = DiagramBuilder()
    ctrl = builder.AddSystem(MakeMultirateOsc(cfg, model, FrictionEstimateConfig()))
    X = model.ToolTipPose(Q0)
    ref = builder.AddSystem(TaskReferenceSource(
        TaskReferenceConfig(kind="line", line_displacement=[0.0, 0.2, 0.0], line_duration=0.5),
        X.translation(), X.rotation().ToQuaternion().wxyz(), Q0, cfg.outer_period))
    meas = builder.AddSystem(ConstantVectorSource(np.concatenate([Q0, np.zeros(N)])))
    wrench = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    builder.Connect(meas.get_output_port(), ctrl.GetInputPort("measured_state"))
    builder.Connect(wrench.get_output_port(), ctrl.GetInputPort("measured_wrench"))
    builder.Connect(wrench.get_output_port(), ref.GetInputPort("measured_wrench"))
    for i in range(ctrl.num_input_ports()):
        name = ctrl.get_input_port(i).get_name()
        if ref.HasOutputPort(name):
            builder.Connect(ref.GetOutputPort(name), ctrl.GetInputPort(name))
    outer_log = LogVectorOutput(ctrl.GetOutputPort("model_acceleration"), builder, h)
    inner_log = LogVectorOutput(ctrl.GetOutputPort("actuation"), builder, h)
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.AdvanceTo(duration)
    ctx = sim.get_context()
    return cfg, h, outer_log.FindLog(ctx), inner_log.FindLog(ctx)


def test_outer_changes_at_multiples_of_outer_period_and_inner_at_inner_period():
    cfg, h, outer, inner = _MultirateTimingLogs()
    for log, period in ((outer, cfg.outer_period), (inner, cfg.inner_period)):
        t, y = log.sample_times(), log.data().T
        changed = np.flatnonzero(np.any(y[1:] != y[:-1], axis=1)) + 1
        # A change at sample j means an update at t_j − h (see the joint-controller test).
        k = (t[changed] - h) / period
        assert len(k) > 5
        np.testing.assert_allclose(k, np.round(k), atol=1e-6)
    # The inner loop does update more often than the outer one.
    t_o = outer.sample_times()[np.flatnonzero(np.any(np.diff(outer.data().T, axis=0), 1)) + 1]
    t_i = inner.sample_times()[np.flatnonzero(np.any(np.diff(inner.data().T, axis=0), 1)) + 1]
    assert len(t_i) >= 3 * len(t_o)


def _OuterSample(model, q, v):
    """A held outer sample for (q, v) with q̈ = 0 (the inner loop then tracks q̇_d = v)."""
    A, C, g = model.JointDynamics(q, v)
    # held gravity; Coriolis small at these speeds; no sensor torque, no force axes
    return Pack(SAMPLE, sampled=1.0, t_k=0.0, v=v, A=A, bias=g)


def test_inner_loop_alone_tracks_a_constant_velocity_through_friction():
    """Truth robot with friction; the inner loop fed a constant q̇_d: zero steady error."""
    v_ref = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.2])  # wrist roll at 0.2 rad/s
    model = IdentifiedModel(IdentifiedModelConfig())
    cfg = MultirateOsc()
    robot_cfg = RobotConfig(initial_q=list(Q0), wall=WallConfig(enabled=False),
                            encoders=EncoderConfig(), ft_sensor=ForceSensorConfig(ideal=True))
    robot, plant, instance = MakeRobot(robot_cfg)
    builder = DiagramBuilder()
    r = builder.AddSystem(robot)
    inner = builder.AddSystem(InnerVelocityLoop(cfg, model, FrictionEstimateConfig()))
    outer = builder.AddSystem(ConstantVectorSource(_OuterSample(model, Q0, v_ref)))
    builder.Connect(outer.get_output_port(), inner.GetInputPort("outer_sample"))
    builder.Connect(r.GetOutputPort("measured_state"), inner.GetInputPort("measured_state"))
    builder.Connect(r.GetOutputPort("measured_wrench"), inner.GetInputPort("measured_wrench"))
    builder.Connect(inner.GetOutputPort("actuation"), r.GetInputPort("actuation"))
    log = LogVectorOutput(r.GetOutputPort("true_state"), builder, 1e-3)
    sim = Simulator(builder.Build())
    root = sim.get_mutable_context()
    SetRobotInitialState(plant, instance, root, robot_cfg)
    sim.AdvanceTo(1.0)
    data = log.FindLog(root)
    t, v = data.sample_times(), data.data().T[:, N:]
    late = t > 0.7
    # Mean velocity error over the last 0.3 s: integral action removes the friction offset.
    err = v[late].mean(axis=0) - v_ref
    assert abs(err[6]) < 2e-3, err
    assert np.all(np.abs(err[:6]) < 2e-3), err


def test_inner_integral_does_not_wind_up_under_saturation():
    model = IdentifiedModel(IdentifiedModelConfig())
    cfg = MultirateOsc()
    dut = InnerVelocityLoop(cfg, model, FrictionEstimateConfig())
    ctx = dut.CreateDefaultContext()
    # Ask joint 1 for 20 rad/s from rest: the torque saturates at its 158 N·m limit.
    v_ref = np.zeros(N)
    v_ref[0] = 20.0
    dut.GetInputPort("outer_sample").FixValue(ctx, _OuterSample(model, Q0, v_ref))
    dut.GetInputPort("measured_state").FixValue(ctx, np.concatenate([Q0, np.zeros(N)]))
    dut.GetInputPort("measured_wrench").FixValue(ctx, np.zeros(6))
    integrals = []
    for _ in range(20):
        ds = dut.EvalUniquePeriodicDiscreteUpdate(ctx)
        ctx.SetDiscreteState(ds)
        integrals.append(dut.GetOutputPort("inner_integral").Eval(ctx)[0])
        tau = dut.GetOutputPort("actuation").Eval(ctx)
    assert abs(tau[0]) == pytest.approx(model.effort_limit[0])
    # Integrated once (the first tick, before the torque saturated), then frozen: ∫ = e δt.
    assert integrals[0] == pytest.approx(20.0 * cfg.inner_period)
    assert max(integrals) == pytest.approx(integrals[0])


def test_unstable_sampled_gains_are_refused_naming_the_field():
    from pa10_drake.control.stability import CheckSampledPd, CheckSampledPi

    # Stable: the paper's outer gains at 500 Hz (K_p T² + 2 K_d T = 0.016 + 0.48 < 4).
    CheckSampledPd("f", [4000.0], [120.0], 2e-3)
    # Unstable: K_p T² + 2 K_d T = 1e6·4e-6 + 0.48 = 4.48 ≥ 4.
    with pytest.raises(ValueError, match=r"f\[0\].*unstable"):
        CheckSampledPd("f", [1e6], [120.0], 2e-3)
    # Inner PI: the defaults pass; K_P δt = 2.5 fails (|1 − 2.5 + K_I δt²| ≥ 1 for small K_I).
    cfg = MultirateOsc()
    CheckSampledPi("g", cfg.inner_kp, cfg.inner_ki, cfg.inner_period)
    with pytest.raises(ValueError, match=r"g\[0\].*unstable"):
        CheckSampledPi("g", [5000.0], [1e4], 5e-4)
    with pytest.raises(ValueError, match=r"controller.inner_kp/inner_ki\[0\]"):
        LoadScenario(filename=FIG4, scenario_name="multirate",
                     scenario_text="{controller: {inner_kp: "
                                   "[5000, 200, 300, 300, 400, 400, 400]}}")
