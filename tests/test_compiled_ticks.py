"""The controllers' compiled ticks (`multirate_law.OuterTick`, `InnerTick`,
`osc.ConventionalTick`, `joint_pid.PidTick`, `computed_torque.ComputedTorqueTick`).

Each tick is checked against independent references: Drake's own quantities of the
identified plant (`IdentifiedModel.Evaluate`, not the compiled model the tick runs on), the
task-space closed loop the law must produce on its own model (J q̈ + J̇ q̇ = Ω u_motion +
Ω̄ u_force, eqs 8–13 with 20), the link-side fixed point, and hand arithmetic. The parity tests
(`@pytest.mark.parity`) compare each compiled tick with its own source uncompiled
(`py_func`) on fresh copies of the same inputs: numba's compilation of the one source, not a
second implementation."""

import numpy as np
import pytest

from pa10_drake.common.records import Pack, Size, Unpack
from pa10_drake.common.rotations import QuaternionToRotation, RotationToQuaternion
from pa10_drake.common.spring_curve import MakeSpringCurve, SpringDeflection
from pa10_drake.common.task_reference import TASK_REFERENCE
from pa10_drake.control import multirate_law, osc
from pa10_drake.control.computed_torque import ComputedTorque, ComputedTorqueController
from pa10_drake.control.joint_pid import JointPid, JointPidController
from pa10_drake.control.multirate_law import INNER_STATE, SAMPLE
from pa10_drake.control.multirate_osc import (
    EmptyOuterSample,
    InnerVelocityLoop,
    MultirateOsc,
    MultirateParams,
    OuterOsc,
)
from pa10_drake.control.osc import ConventionalParams, OperationalSpaceController, Osc
from pa10_drake.control.osc_gains import OscGains
from pa10_drake.control.osc_law import NewSelection
from pa10_drake.control.sampled import SensorFault
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig
from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig

N = 7
Q0 = np.array([0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0])
MODEL = IdentifiedModel(IdentifiedModelConfig())
FRICTION = FrictionEstimateConfig()


# ----------------------------------------------------------------------------------------
# Random inputs


def _RandomCase(rng, k, force: bool):
    """A state near the Fig 4 pose, references near its tool pose (a force set-point along
    one task axis when `force`), a wrench, the previous integral and filtered F_s."""
    q = Q0 + 0.3 * rng.standard_normal(N)
    v = 0.5 * rng.standard_normal(N)
    mq = MODEL.Evaluate(q, v)
    axis = k % 6
    flags, F_d = np.zeros(6), np.zeros(6)
    if force:
        flags[axis] = 1.0
        F_d[axis] = 5.0 * rng.standard_normal()
    frame = np.eye(3) if axis % 2 else np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0],
                                                 [0.0, 0.0, 1.0]])
    quat = RotationToQuaternion(mq.R_WE) + 2e-3 * rng.standard_normal(4)
    ref = Pack(TASK_REFERENCE,
               pose_desired=np.concatenate([mq.p_WE + 5e-3 * rng.standard_normal(3), quat]),
               velocity_desired=0.05 * rng.standard_normal(6),
               acceleration_desired=0.5 * rng.standard_normal(6), force_desired=F_d,
               force_selection=flags, force_active=float(force), task_frame=frame,
               null_posture=np.concatenate([Q0 + 0.1 * rng.standard_normal(N),
                                            0.1 * rng.standard_normal(N)]))
    F = 3.0 * rng.standard_normal(6) * (k % 4 != 1)  # some ticks out of contact
    return np.concatenate([q, v]), F, ref, 0.5 * rng.standard_normal(6), rng.standard_normal(6)


def _Omega(ref):
    """(Ω, Ω̄) by hand: R₆ diag(s) R₆ᵀ with R₆ = blockdiag(R_WT, R_WT)."""
    r = Unpack(TASK_REFERENCE, ref)
    R6 = np.kron(np.eye(2), r["task_frame"].reshape(3, 3))
    Omega_bar = R6 @ np.diag(r["force_selection"]) @ R6.T
    return np.eye(6) - Omega_bar, Omega_bar


def _PoseError(ref, p, R):
    """X_d − X by rotation matrices: [p_d − p; θ k̂ of R_d Rᵀ] (small angles)."""
    pose = Unpack(TASK_REFERENCE, ref)["pose_desired"]
    R_e = QuaternionToRotation(pose[3:]) @ R.T
    angle = np.arccos(np.clip((np.trace(R_e) - 1.0) / 2.0, -1.0, 1.0))
    axis = np.array([R_e[2, 1] - R_e[1, 2], R_e[0, 2] - R_e[2, 0], R_e[1, 0] - R_e[0, 1]])
    return np.concatenate([pose[:3] - p, angle * axis / (2.0 * np.sin(angle))])


def _TaskCommand(gains: OscGains, ref, mq, v, F_s, integral_next, s=1.0):
    """Ω u_motion + Ω̄ u_force of (11)–(12), by hand, from Drake's model quantities."""
    r = Unpack(TASK_REFERENCE, ref)
    Omega, Omega_bar = _Omega(ref)
    xdot = mq.J @ v
    u_motion = (r["acceleration_desired"] + np.sqrt(s) * np.asarray(gains.kd_motion)
                * (r["velocity_desired"] - xdot)
                + s * np.asarray(gains.kp_motion) * _PoseError(ref, mq.p_WE, mq.R_WE))
    u_force = (np.asarray(gains.kp_force) * (r["force_desired"] - F_s)
               + np.asarray(gains.ki_force) * integral_next - np.asarray(gains.kv_force) * xdot)
    return Omega @ u_motion + (Omega_bar @ u_force if r["force_selection"].any() else 0.0)


def _WellConditioned(mq) -> bool:
    """κ(J Â⁻¹ Jᵀ) well below κ_max = 1e5: Λ is the exact inverse (J J̄ = I), not damped."""
    return np.linalg.cond(mq.J @ np.linalg.solve(mq.A, mq.J.T)) < 5e4


def _LinkSide(theta, F, estimate=DriveStiffnessEstimateConfig(), iterations=2):
    """q̂ = θ − τ̂_s⁻¹(ĝ(q̂) + Ĵ(q̂)ᵀ F) from q̂ = θ, on Drake's model and the NumPy curve."""
    curve = MakeSpringCurve(estimate)
    q = theta.copy()
    for _ in range(iterations):
        q = theta - SpringDeflection(MODEL.Gravity(q) + MODEL.TipJacobian(q).T @ F, curve)
    return q


# ----------------------------------------------------------------------------------------
# The outer tick: eqs (8)–(13) and (20) against Drake's model of the same arm


def _OuterTick(config, x, F, ref, integral, F_prev, t=0.004, s=1.0, compiled=True):
    params = MultirateParams(config, MODEL, FRICTION)
    sample = EmptyOuterSample()
    sample[SAMPLE.integral], sample[SAMPLE.F_s] = integral, F_prev
    tick = multirate_law.OuterTick if compiled else multirate_law.OuterTick.py_func
    assert tick(params, MODEL.chain, x, F, ref, np.array([s]), t, NewSelection(), sample) == 0
    return Unpack(SAMPLE, sample), params


@pytest.mark.parametrize("policy", ["integrate", "reset", "freeze", "leak"])
@pytest.mark.parametrize("improved", [True, False])
def test_outer_tick_makes_its_model_a_double_integrator(policy, improved):
    """The held sample is Drake's Â, Ĉ + Ĝ, J, Jᵀ F_s at the state; its q̈ of (20) gives the
    closed loop of the paper on the law's own model: J q̈ + J̇ q̇ = Ω u_motion + Ω̄ u_force
    (the sensor feed-forward cancels Jᵀ F_s, the null-space torque and the N ĝ share vanish
    under J Â⁻¹), with u from (11)–(12) by hand; the force integral by its policy."""
    rng = np.random.default_rng(len(policy) + 10 * improved)
    gains = OscGains(contact_loss_policy=policy, contact_loss_threshold=2.0)
    config = MultirateOsc(gains=gains, improved_force_path=improved)
    for k in range(12):
        x, F, ref, integral, F_prev = _RandomCase(rng, k, force=k % 3 != 0)
        sample, params = _OuterTick(config, x, F, ref, integral, F_prev)
        q, v = x[:N], x[N:]
        mq = MODEL.Evaluate(q, v)
        alpha = params[0].sensor_alpha
        F_s = alpha * F_prev + (1.0 - alpha) * F
        np.testing.assert_allclose(sample["F_s"], F_s, rtol=1e-15)
        np.testing.assert_allclose(sample["A"].reshape(N, N), mq.A, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(sample["bias"], mq.C + mq.g, atol=1e-10)
        np.testing.assert_allclose(sample["J"].reshape(6, N), mq.J, atol=1e-12)
        np.testing.assert_allclose(sample["sensor_torque"], mq.J.T @ F_s, atol=1e-10)
        assert sample["sampled"] == 1.0 and sample["t_k"] == 0.004
        # the force integral: in contact I + Δt Ω̄ (F_d − F_s), clamped; else by the policy
        Omega, Omega_bar = _Omega(ref)
        r = Unpack(TASK_REFERENCE, ref)
        force = r["force_selection"].any()
        assert sample["force_active"] == float(force)
        if force:
            in_contact = policy == "integrate" or np.linalg.norm(Omega_bar @ F_s) > 2.0
            expected = (integral + 0.002 * Omega_bar @ (r["force_desired"] - F_s)
                        if in_contact else {"reset": 0 * integral, "freeze": integral,
                                            "leak": integral * np.exp(-0.002 / 0.1)}[policy])
            np.testing.assert_allclose(sample["integral"], np.clip(expected, -20.0, 20.0),
                                       atol=1e-14)
        else:
            np.testing.assert_array_equal(sample["integral"], 0.0)
        # eq (20) on the law's model: J q̈ + J̇ q̇ = Ω u_motion + Ω̄ u_force (exact Λ)
        xddot = mq.J @ sample["qdd"] + mq.Jdot_v
        expected = _TaskCommand(gains, ref, mq, v, F_s, sample["integral"])
        if _WellConditioned(mq):
            np.testing.assert_allclose(xddot, expected, rtol=1e-7,
                                       atol=1e-7 * max(1.0, np.abs(expected).max()))
        assert np.all(np.isfinite(sample["qdd"]))
        # P_f = J̄ Ω̄ J with J̄ = Â⁻¹ Jᵀ Λ, and q̇_traj = J̄ (I − Ω̄) ẋ_d
        A_inv_JT = np.linalg.solve(mq.A, mq.J.T)
        J_bar = A_inv_JT @ np.linalg.inv(mq.J @ A_inv_JT)
        if _WellConditioned(mq):
            np.testing.assert_allclose(sample["P_f"].reshape(N, N),
                                       J_bar @ Omega_bar @ mq.J if force else 0.0, atol=1e-9)
            np.testing.assert_allclose(sample["v_traj"], J_bar @ Omega @ r["velocity_desired"],
                                       atol=1e-10)


def test_outer_tick_runs_on_the_link_side_estimate():
    """With deflection compensation the law's model quantities are Drake's at q̂ = θ −
    τ̂_s⁻¹(ĝ(q̂) + Ĵ(q̂)ᵀ F_s) (two iterations, raw F_s), the velocity the encoders'."""
    rng = np.random.default_rng(8)
    config = MultirateOsc(deflection_compensation=True)
    for k in range(4):
        x, F, ref, integral, F_prev = _RandomCase(rng, k, force=False)
        F = 20.0 * rng.standard_normal(6)
        sample, _ = _OuterTick(config, x, F, ref, integral, F_prev)
        q_hat = _LinkSide(x[:N], F)
        assert np.abs(q_hat - x[:N]).max() > 1e-4  # the deflection is there
        mq = MODEL.Evaluate(q_hat, x[N:])
        np.testing.assert_allclose(sample["A"].reshape(N, N), mq.A, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(sample["J"].reshape(6, N), mq.J, atol=1e-10)
        np.testing.assert_array_equal(sample["v"], x[N:])


def test_outer_tick_stays_bounded_at_a_singular_pose():
    """The arm stretched straight up (J loses rank, κ(J Â⁻¹ Jᵀ) ≫ κ_max): the tick uses the
    damped Λ and its q̈ stays finite and of the size of the commands, not of 1/σ_min."""
    rng = np.random.default_rng(21)
    for k in range(4):
        x, F, ref, integral, F_prev = _RandomCase(rng, k, force=False)
        x[:N] = 1e-4 * rng.standard_normal(N)
        mq = MODEL.Evaluate(x[:N], x[N:])
        assert np.linalg.cond(mq.J @ np.linalg.solve(mq.A, mq.J.T)) > 1e7
        sample, _ = _OuterTick(MultirateOsc(), x, F, ref, integral, F_prev)
        assert np.all(np.isfinite(sample["qdd"]))
        assert np.abs(sample["qdd"]).max() < 1e4, sample["qdd"]


def test_outer_tick_scales_the_motion_gains_by_the_operator():
    """s: K_mp ← s K_mp, K_md ← √s K_md in the same closed loop (s = 2.25)."""
    rng = np.random.default_rng(12)
    config = MultirateOsc(improved_force_path=False)
    x, F, ref, integral, F_prev = _RandomCase(rng, 0, force=False)
    sample, _ = _OuterTick(config, x, F, ref, integral, F_prev, s=2.25)
    mq = MODEL.Evaluate(x[:N], x[N:])
    expected = _TaskCommand(config.gains, ref, mq, x[N:], F, integral, s=2.25)
    np.testing.assert_allclose(mq.J @ sample["qdd"] + mq.Jdot_v, expected, rtol=1e-7,
                               atol=1e-7 * np.abs(expected).max())


# ----------------------------------------------------------------------------------------
# The conventional tick: the same law plus (16) and the clamp


@pytest.mark.parametrize("friction_velocity", ["measured", "trajectory", "off"])
def test_conventional_tick_is_the_law_plus_friction_at_its_velocity(friction_velocity):
    """τ − τ̂_f(v_f) gives the closed loop J Â⁻¹(τ − τ̂_f − Ĉ − Ĝ − Jᵀ F_s) + J̇ q̇ =
    Ω u_motion + Ω̄ u_force on Drake's model; τ̂_f = s_f (F̂c tanh(v_f/w) + σ̂2 v_f) at ṽ or
    at q̇_traj = J̄ (I − Ω̄) ẋ_d; the state holds ∫, F_s, τ and the law's velocity."""
    rng = np.random.default_rng(len(friction_velocity))
    gains = OscGains(kp_motion=[400.0] * 6, kd_motion=[40.0] * 6)
    config = Osc(period=1e-3, friction_compensation_scale=0.6, sensor_cutoff_hz=30.0,
                 friction_velocity="measured" if friction_velocity == "off" else friction_velocity,
                 friction_compensation=friction_velocity != "off", gains=gains)
    params = ConventionalParams(config, MODEL, FRICTION)
    p = params[0]
    checked = 0
    for k in range(8):
        x, F, ref, integral, F_prev = _RandomCase(rng, k, force=k % 2 == 1)
        x[N:] *= 0.2  # slow: no joint at its effort limit
        state = np.zeros(Size(osc.STATE))
        state[osc.STATE.integral], state[osc.STATE.F_s] = integral, F_prev
        assert osc.ConventionalTick(params, MODEL.chain, x, F, ref, np.ones(1), NewSelection(),
                                    state) == 0
        q, v = x[:N], x[N:]
        mq = MODEL.Evaluate(q, v)
        F_s = p.sensor_alpha * F_prev + (1.0 - p.sensor_alpha) * F
        Omega, Omega_bar = _Omega(ref)
        A_inv_JT = np.linalg.solve(mq.A, mq.J.T)
        J_bar = A_inv_JT @ np.linalg.inv(mq.J @ A_inv_JT)
        r = Unpack(TASK_REFERENCE, ref)
        v_f = v if friction_velocity == "measured" else J_bar @ Omega @ r["velocity_desired"]
        tau_f = 0.6 * (np.asarray(FRICTION.coulomb) * np.tanh(v_f / FRICTION.sign_width)
                       + np.asarray(FRICTION.viscous) * v_f) * (friction_velocity != "off")
        tau = state[osc.STATE.tau]
        assert np.all(np.abs(tau) <= MODEL.effort_limit), tau
        np.testing.assert_array_equal(state[osc.STATE.F_s], F_s)
        np.testing.assert_array_equal(state[osc.STATE.v_law], v)
        if np.any(np.abs(tau) == MODEL.effort_limit) or not _WellConditioned(mq):
            continue  # clamped, or the damped Λ: the closed loop below does not hold
        qdd = np.linalg.solve(mq.A, tau - tau_f - mq.C - mq.g - mq.J.T @ F_s)
        expected = _TaskCommand(gains, ref, mq, v, F_s, state[osc.STATE.integral])
        np.testing.assert_allclose(mq.J @ qdd + mq.Jdot_v, expected, rtol=1e-7,
                                   atol=1e-7 * max(1.0, np.abs(expected).max()))
        checked += 1
    assert checked >= 5, checked


def test_conventional_tick_clamps_to_the_effort_limits():
    x, F, ref, integral, _ = _RandomCase(np.random.default_rng(1), 2, force=True)
    x[N:] = 20.0  # a huge velocity error: every joint saturates
    params = ConventionalParams(Osc(), MODEL, FRICTION)
    state = np.zeros(Size(osc.STATE))
    osc.ConventionalTick(params, MODEL.chain, x, F, ref, np.ones(1), NewSelection(), state)
    np.testing.assert_array_equal(np.abs(state[osc.STATE.tau]), MODEL.effort_limit)


# ----------------------------------------------------------------------------------------
# The inner tick, by hand


def _DiagonalSample(a, bias, v, qdd, t_k=0.004, **fields):
    return Pack(SAMPLE, sampled=1.0, t_k=t_k, v=v, qdd=qdd, A=np.diag(a), bias=bias, **fields)


@pytest.mark.parametrize("collocated, mode", [(False, "hold"), (True, "hold"),
                                             (False, "interpolate")])
def test_inner_tick_by_hand(collocated, mode):
    """Â = diag(a), held end value q̇_d = q̇ + q̈ Δt (21) (interpolate: q̇ + q̈ (t − t_k)),
    e = q̇_d − ṽ, ∫⁺ = e δt from 0; (19) u = q̈ + K_P e + K_I ∫⁺, (18) τ = Â u + bias +
    τ̂_f(q̇_d) + Jᵀ F_s held; or (18') τ = Â q̈ + D e + D_I ∫⁺ + …, clamped."""
    kw = {"collocated_kd": [5.0] * N, "collocated_ki": [300.0] * N} if collocated else {}
    config = MultirateOsc(reference_mode=mode, **kw)
    params = MultirateParams(config, MODEL, FRICTION)
    a, bias = np.linspace(0.5, 2.0, N), np.linspace(-3.0, 3.0, N)
    v, qdd = np.full(N, 0.1), np.linspace(-1.0, 1.0, N)
    sensor = np.full(N, 0.25)
    sample = _DiagonalSample(a, bias, v, qdd, sensor_torque=sensor)
    x = np.concatenate([Q0, np.full(N, 0.05)])
    tau, state = np.zeros(N), np.zeros(Size(INNER_STATE))
    t = 0.004 + 1e-3  # half-way through the outer period
    assert multirate_law.InnerTick(params, MODEL.chain, x, sample, np.zeros(6), t, tau,
                                   state) == 0
    v_d = v + qdd * (2e-3 if mode == "hold" else 1e-3)
    e = v_d - 0.05
    integral = e * 5e-4
    tau_f = np.asarray(FRICTION.coulomb) * np.tanh(v_d / 0.01) + np.asarray(
        FRICTION.viscous) * v_d
    if collocated:
        expected = a * qdd + 5.0 * e + 300.0 * integral + bias + tau_f + sensor
    else:
        u = qdd + np.asarray(config.inner_kp) * e + np.asarray(config.inner_ki) * integral
        expected = a * u + bias + tau_f + sensor
    np.testing.assert_allclose(tau, np.clip(expected, -MODEL.effort_limit, MODEL.effort_limit),
                               rtol=1e-13)
    np.testing.assert_allclose(state[INNER_STATE.integral], integral, rtol=1e-15)
    assert state[INNER_STATE.t_k_seen] == 0.004


def test_inner_tick_splits_the_force_axes_and_resets_at_engagement():
    """Force axes: P on e − (1 − s) P_f e, I on e − (1 − s_I) P_f e (s = 0.5, s_I = 0); at
    contact engagement (force active, not seen before) the integral restarts from 0."""
    config = MultirateOsc(force_axis_inner_scale=0.5, force_axis_integral_scale=0.0,
                          friction_velocity="measured")
    params = MultirateParams(config, MODEL, FrictionEstimateConfig(enabled=False))
    P_f = np.diag([1.0, 0, 0, 0, 0, 0, 0])
    a, v = np.ones(N), np.full(N, 0.2)
    sample = _DiagonalSample(a, np.zeros(N), v, np.zeros(N), P_f=P_f, force_active=1.0)
    x = np.concatenate([Q0, np.zeros(N)])
    tau, state = np.zeros(N), np.zeros(Size(INNER_STATE))
    state[INNER_STATE.integral] = 0.004  # dropped at engagement
    multirate_law.InnerTick(params, MODEL.chain, x, sample, np.zeros(6), 0.0, tau, state)
    e = v - 0.0
    e_P, e_I = e - 0.5 * P_f @ e, e - P_f @ e
    integral = e_I * 5e-4
    u = np.asarray(config.inner_kp) * e_P + np.asarray(config.inner_ki) * integral
    np.testing.assert_allclose(tau, np.clip(u, -MODEL.effort_limit, MODEL.effort_limit),
                               rtol=1e-13)
    np.testing.assert_allclose(state[INNER_STATE.integral], integral, rtol=1e-15)
    assert state[INNER_STATE.force_active_seen] == 1.0


def test_inner_tick_before_the_first_outer_sample_holds_the_arm():
    dut = InnerVelocityLoop(MultirateOsc(), MODEL, FRICTION)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("outer_sample").FixValue(context, EmptyOuterSample())
    dut.GetInputPort("measured_state").FixValue(context, np.concatenate([Q0, np.zeros(N)]))
    dut.GetInputPort("measured_wrench").FixValue(context, np.zeros(6))
    tau = dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    np.testing.assert_allclose(tau, MODEL.Gravity(Q0), atol=1e-9)  # τ = Ĉ + Ĝ at rest


# ----------------------------------------------------------------------------------------
# Bad input


def _FixOscInputs(dut, context, x, F, ref):
    dut.GetInputPort("measured_state").FixValue(context, x)
    dut.GetInputPort("measured_wrench").FixValue(context, F)
    dut.GetInputPort("task_reference").FixValue(context, ref)


def test_compiled_ticks_name_a_non_finite_input():
    x, F, ref, _, _ = _RandomCase(np.random.default_rng(0), 1, force=True)
    for dut in (OuterOsc(MultirateOsc(), MODEL),
                OperationalSpaceController(Osc(), MODEL, FRICTION)):
        context = dut.CreateDefaultContext()
        bad = F.copy()
        bad[4] = np.nan
        _FixOscInputs(dut, context, x, bad, ref)
        with pytest.raises(SensorFault, match=r"'measured_wrench'\[4\]"):
            dut.EvalUniquePeriodicDiscreteUpdate(context)
        bad = x.copy()
        bad[9] = np.inf
        _FixOscInputs(dut, context, bad, F, ref)
        with pytest.raises(SensorFault, match=r"'measured_state'\[9\]"):
            dut.EvalUniquePeriodicDiscreteUpdate(context)
    inner = InnerVelocityLoop(MultirateOsc(), MODEL, FRICTION)
    ctx = inner.CreateDefaultContext()
    inner.GetInputPort("outer_sample").FixValue(ctx, EmptyOuterSample())
    inner.GetInputPort("measured_state").FixValue(ctx, bad)
    inner.GetInputPort("measured_wrench").FixValue(ctx, np.zeros(6))
    with pytest.raises(SensorFault, match=r"'measured_state'\[9\]"):
        inner.EvalUniquePeriodicDiscreteUpdate(ctx)
    for joint in (JointPidController(JointPid(), MODEL.effort_limit),
                  ComputedTorqueController(ComputedTorque(), MODEL, FRICTION)):
        ctx = joint.CreateDefaultContext()
        joint.GetInputPort("measured_state").FixValue(ctx, bad)
        joint.GetInputPort("desired_state").FixValue(ctx, x)
        joint.GetInputPort("desired_acceleration").FixValue(ctx, np.zeros(N))
        with pytest.raises(SensorFault, match=r"'measured_state'\[9\]"):
            joint.EvalUniquePeriodicDiscreteUpdate(ctx)


def test_a_bad_desired_quaternion_is_refused_naming_it():
    x, F, ref, _, _ = _RandomCase(np.random.default_rng(0), 0, force=False)
    ref[TASK_REFERENCE.pose_desired][3:] = 0.0
    dut = OperationalSpaceController(Osc(), MODEL, FRICTION)
    context = dut.CreateDefaultContext()
    _FixOscInputs(dut, context, x, F, ref)
    with pytest.raises(ValueError, match="quat_desired"):
        dut.EvalUniquePeriodicDiscreteUpdate(context)


@pytest.mark.parametrize("controller", ["outer", "conventional"])
def test_unconnected_stiffness_scale_is_one(controller):
    """s = 1 unconnected (the same update as a connected 1), another s changes the update,
    a non-positive or non-finite one is refused naming the port."""
    x, F, ref, _, _ = _RandomCase(np.random.default_rng(3), 0, force=False)
    if controller == "outer":
        dut, field = OuterOsc(MultirateOsc(), MODEL), SAMPLE.qdd
    else:
        dut, field = OperationalSpaceController(Osc(), MODEL, FRICTION), osc.STATE.tau
    context = dut.CreateDefaultContext()
    _FixOscInputs(dut, context, x, F, ref)

    def Update():
        context.SetTime(context.get_time() + 1e-9)  # a fresh evaluation each time
        return dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()

    unscaled = Update()
    dut.GetInputPort("motion_stiffness_scale").FixValue(context, [1.0])
    np.testing.assert_array_equal(Update()[field], unscaled[field])
    dut.GetInputPort("motion_stiffness_scale").FixValue(context, [0.36])
    assert np.abs(Update()[field] - unscaled[field]).max() > 1e-3
    dut.GetInputPort("motion_stiffness_scale").FixValue(context, [-1.0])
    with pytest.raises(ValueError, match="motion_stiffness_scale: -1.0 must be > 0"):
        Update()
    dut.GetInputPort("motion_stiffness_scale").FixValue(context, [np.nan])
    with pytest.raises(SensorFault, match=r"'motion_stiffness_scale'\[0\]"):
        Update()


# ----------------------------------------------------------------------------------------
# Parity: each compiled tick against its own source uncompiled (py_func), fresh inputs


def _Both(tick, args, outputs):
    """(compiled, py_func) results of `tick` on separate copies of `args`: the arrays at the
    positions `outputs` after each call, and each call's return value."""
    results = []
    for function in (tick, tick.py_func):
        copies = [a.copy() if isinstance(a, np.ndarray) and i in outputs else a
                  for i, a in enumerate(args)]
        code = function(*copies)
        results.append(([copies[i] for i in outputs], code))
    return results


def _Close(compiled, reference):
    (a, code_a), (b, code_b) = compiled, reference
    assert code_a == code_b
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-10, atol=1e-10 * max(1.0, np.abs(y).max()))


@pytest.mark.parity
@pytest.mark.parametrize("options", [
    {}, {"deflection_compensation": True, "sensor_cutoff_hz": 10.0}, {"singular": True},
    {"improved_force_path": False, "gains": OscGains(contact_loss_policy="leak",
                                                     contact_loss_threshold=2.0)},
])
def test_outer_tick_compiled_equals_its_source(options):
    rng = np.random.default_rng(len(str(options)))
    options = dict(options)
    singular = options.pop("singular", False)
    params = MultirateParams(MultirateOsc(**options), MODEL, FRICTION)
    for k in range(8):
        x, F, ref, integral, F_prev = _RandomCase(rng, k, force=k % 2 == 0)
        if singular:  # the arm stretched straight up: the damped Λ
            x[:N] = 1e-4 * rng.standard_normal(N)
        sample = EmptyOuterSample()
        sample[SAMPLE.integral], sample[SAMPLE.F_s] = integral, F_prev
        _Close(*_Both(multirate_law.OuterTick, (params, MODEL.chain, x, F, ref, np.array([0.8]),
                                                0.002 * k, NewSelection(), sample), outputs=(8,)))


@pytest.mark.parity
@pytest.mark.parametrize("friction_velocity", ["measured", "trajectory"])
def test_conventional_tick_compiled_equals_its_source(friction_velocity):
    rng = np.random.default_rng(len(friction_velocity))
    config = Osc(sensor_cutoff_hz=30.0, velocity_cutoff_hz=100.0,
                 friction_velocity=friction_velocity, deflection_compensation=True)
    params = ConventionalParams(config, MODEL, FRICTION)
    for k in range(8):
        x, F, ref, integral, F_prev = _RandomCase(rng, k, force=k % 2 == 1)
        state = rng.standard_normal(Size(osc.STATE))
        _Close(*_Both(osc.ConventionalTick, (params, MODEL.chain, x, F, ref, np.ones(1),
                                             NewSelection(), state), outputs=(7,)))


@pytest.mark.parity
@pytest.mark.parametrize("options", [
    {}, {"reference_mode": "interpolate", "friction_velocity": "measured",
         "integral_policy": "reset", "improved_force_path": False},
    {"collocated_kd": [675.0] * N, "collocated_ki": [30400.0] * N,
     "feedforward_cutoff_hz": 20.0, "friction_velocity": "trajectory",
     "force_axis_inner_scale": 0.5, "force_axis_integral_scale": 0.2},
])
def test_inner_tick_compiled_equals_its_source(options):
    rng = np.random.default_rng(len(str(options)))
    params = MultirateParams(MultirateOsc(**options), MODEL, FRICTION)
    for k in range(12):
        A = MODEL.MassMatrix(Q0 + 0.2 * rng.standard_normal(N))
        force = k % 2 == 1
        sample = Pack(SAMPLE, sampled=1.0, t_k=0.002 * (k // 4), v=0.3 * rng.standard_normal(N),
                      qdd=5.0 * rng.standard_normal(N), A=A, bias=20 * rng.standard_normal(N),
                      sensor_torque=rng.standard_normal(N), J=rng.standard_normal((6, N)),
                      P_f=0.3 * rng.standard_normal((N, N)) * force, force_active=float(force),
                      v_traj=0.2 * rng.standard_normal(N))
        x = np.concatenate([Q0, 0.3 * rng.standard_normal(N)])
        tau = np.clip(200.0 * rng.standard_normal(N), -MODEL.effort_limit, MODEL.effort_limit)
        state = np.concatenate([0.005 * rng.standard_normal(N), rng.standard_normal(N),
                                [0.002 * ((k - 1) // 4), k % 3 == 0]])
        _Close(*_Both(multirate_law.InnerTick,
                      (params, MODEL.chain, x, sample, rng.standard_normal(6),
                       0.002 * (k // 4) + 5e-4 * (k % 4), tau, state), outputs=(6, 7)))


@pytest.mark.parity
@pytest.mark.parametrize("controller", ["joint_pid", "computed_torque"])
def test_joint_ticks_compiled_equal_their_source(controller):
    from pa10_drake.control import computed_torque, joint_pid

    rng = np.random.default_rng(len(controller))
    if controller == "joint_pid":
        dut = JointPidController(JointPid(), MODEL.effort_limit)
        tick = joint_pid.PidTick
    else:
        dut = ComputedTorqueController(ComputedTorque(), MODEL, FRICTION)
        tick = computed_torque.ComputedTorqueTick
    for _ in range(10):
        x = np.concatenate([Q0 + 0.3 * rng.standard_normal(N), 0.5 * rng.standard_normal(N)])
        xd = x + np.concatenate([0.02 * rng.standard_normal(N), 0.1 * rng.standard_normal(N)])
        state = np.concatenate([0.01 * rng.standard_normal(N),
                                np.clip(150.0 * rng.standard_normal(N), -MODEL.effort_limit,
                                        MODEL.effort_limit)])
        if controller == "joint_pid":
            args, out = (dut._params, x, xd, state), (3,)
        else:
            args, out = (dut._params, MODEL.chain, x, xd, rng.standard_normal(N), state), (5,)
        _Close(*_Both(tick, args, outputs=out))


def test_the_same_source_runs_uncompiled(tmp_path):
    """`NUMBA_DISABLE_JIT=1` runs every law as the NumPy it is written in: a short Fig 4
    multi-rate run (link-side estimate, collocated inner law, trajectory friction) gives the
    compiled run's tool path to round-off."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[1]
    script = ("import json, sys; from pa10_drake.simulation.runner import Run; "
              "from pa10_drake.scenario.scenario import LoadScenario; "
              "s = LoadScenario(filename='diagrams/fig4_line.yaml', scenario_name='multirate'); "
              "r = Run(scenario=s, duration=0.3); "
              "json.dump(r.logs['tip_position'][-1].tolist(), open(sys.argv[1], 'w'))")
    ends = []
    for disable in ("0", "1"):
        out = tmp_path / f"tip{disable}.json"
        env = dict(os.environ, NUMBA_DISABLE_JIT=disable)
        subprocess.run([sys.executable, "-c", script, str(out)], cwd=repo, env=env,
                       check=True, timeout=300)
        ends.append(np.array(json.loads(out.read_text())))
    np.testing.assert_allclose(ends[1], ends[0], rtol=0, atol=1e-9)
    assert np.linalg.norm(ends[0]) > 0.1
