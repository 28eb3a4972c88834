"""The compiled controller ticks (`control/osc_kernel.py`, `control/multirate_kernel.py`)
against the NumPy laws they compile (`opspace`, `osc_law`, `multirate_law`): the same
discrete-state update from the same inputs, to round-off, over random states, references,
selections, contact-loss policies and options, near-singular poses included. Each path is
a fresh evaluation (`_Update`); the parity tests are marked so that
`tests/test_parity_can_fail.py` proves each fails when the NumPy path is perturbed."""

import numpy as np
import pytest

from pa10_drake.control import opspace, osc_kernel
from pa10_drake.control.multirate_osc import (
    SAMPLE_SIZE,
    InnerVelocityLoop,
    MultirateOsc,
    OuterOsc,
    OuterSample,
)
from pa10_drake.control.osc import OperationalSpaceController, Osc
from pa10_drake.control.osc_gains import OscGains
from pa10_drake.control.sampled import SensorFault
from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig

if osc_kernel.CompiledOuterTick is None:  # pragma: no cover
    pytest.skip("numba not installed: the controllers run their NumPy laws",
                allow_module_level=True)

N = 7
Q0 = np.array([0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0])
MODEL = IdentifiedModel(IdentifiedModelConfig())


def _Update(system, context, compiled: bool) -> list[np.ndarray]:
    """The system's periodic update on `context` by the compiled tick or the NumPy laws, a
    fresh evaluation each time: the switch is no context change, so without the SetTime
    Drake's cache would hand the second call the first path's result."""
    system.use_compiled_tick(compiled)
    context.SetTime(context.get_time())
    values = system.EvalUniquePeriodicDiscreteUpdate(context)
    return [values.get_vector(i).CopyToVector() for i in range(values.num_groups())]


def _Close(a: list[np.ndarray], b: list[np.ndarray], rtol=1e-9, atol=1e-9):
    for x, y in zip(a, b):
        scale = max(1.0, float(np.abs(y).max()))
        np.testing.assert_allclose(x, y, rtol=rtol, atol=atol * scale)


def _References(rng, p_WE, quat, force: bool, axis: int):
    """Random task references near the pose; a force set-point along one task axis."""
    pose = np.concatenate([p_WE + 5e-3 * rng.standard_normal(3),
                           quat + 2e-3 * rng.standard_normal(4)])
    flags = np.zeros(6)
    F_d = np.zeros(6)
    if force:
        flags[axis] = 1.0
        F_d[axis] = 5.0 * rng.standard_normal()
    frame = np.eye(3) if axis % 2 else np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0],
                                                 [0.0, 0.0, 1.0]])
    null = np.concatenate([Q0 + 0.1 * rng.standard_normal(N), 0.1 * rng.standard_normal(N)])
    return {"pose_desired": pose, "velocity_desired": 0.05 * rng.standard_normal(6),
            "acceleration_desired": 0.5 * rng.standard_normal(6), "force_desired": F_d,
            "force_selection": flags, "task_frame": frame.ravel(), "null_posture": null}


def _FixInputs(system, context, x, F, refs):
    system.GetInputPort("measured_state").FixValue(context, x)
    system.GetInputPort("measured_wrench").FixValue(context, F)
    for name, value in refs.items():
        system.GetInputPort(name).FixValue(context, value)


def _RandomCase(rng, k, near_singular=False):
    q = Q0 + 0.3 * rng.standard_normal(N)
    if near_singular:  # the arm stretched straight up: J loses rank (damped Λ)
        q = 1e-4 * rng.standard_normal(N)
    v = 0.5 * rng.standard_normal(N)
    mq = MODEL.Evaluate(q, v)
    from pa10_drake.common.rotations import RotationToQuaternion

    refs = _References(rng, mq.p_WE, RotationToQuaternion(mq.R_WE), force=k % 3 != 0,
                       axis=k % 6)
    F = 3.0 * rng.standard_normal(6) * (k % 4 != 1)  # some ticks out of contact
    return np.concatenate([q, v]), F, refs


@pytest.mark.parity
@pytest.mark.parametrize("policy", ["integrate", "reset", "freeze", "leak"])
@pytest.mark.parametrize("improved", [True, False])
def test_compiled_outer_tick_equals_the_numpy_laws(policy, improved):
    rng = np.random.default_rng(hash((policy, improved)) % 2**32)
    config = MultirateOsc(gains=OscGains(contact_loss_policy=policy, contact_loss_threshold=2.0),
                          improved_force_path=improved)
    dut = OuterOsc(config, MODEL)
    context = dut.CreateDefaultContext()
    for k in range(24):
        x, F, refs = _RandomCase(rng, k, near_singular=k in (5, 11))
        _FixInputs(dut, context, x, F, refs)
        context.SetDiscreteState(1, np.concatenate([rng.standard_normal(6),
                                                    rng.standard_normal(6)]))
        context.SetTime(0.002 * k)
        compiled, numpy = _Update(dut, context, True), _Update(dut, context, False)
        _Close(compiled, numpy)
        sample = OuterSample.FromVector(compiled[0])
        assert sample.sampled and sample.force_active == bool(refs["force_selection"].any())


@pytest.mark.parity
@pytest.mark.parametrize("friction_velocity", ["measured", "trajectory"])
@pytest.mark.parametrize("velocity_cutoff_hz", [0.0, 100.0])
@pytest.mark.parametrize("friction", [True, False])
def test_compiled_conventional_tick_equals_the_numpy_laws(velocity_cutoff_hz, friction,
                                                          friction_velocity):
    rng = np.random.default_rng(int(velocity_cutoff_hz) + 7 * friction
                                + 13 * len(friction_velocity))
    config = Osc(period=5e-4, sensor_cutoff_hz=30.0, velocity_cutoff_hz=velocity_cutoff_hz,
                 friction_compensation=friction, friction_compensation_scale=0.6,
                 friction_velocity=friction_velocity,
                 gains=OscGains(kp_motion=[128000.0] * 6, kd_motion=[715.5] * 6))
    dut = OperationalSpaceController(config, MODEL, FrictionEstimateConfig())
    context = dut.CreateDefaultContext()
    for k in range(24):
        x, F, refs = _RandomCase(rng, k, near_singular=k == 7)
        _FixInputs(dut, context, x, F, refs)
        context.SetDiscreteState(0, rng.standard_normal(12 + 2 * N))
        compiled, numpy = _Update(dut, context, True), _Update(dut, context, False)
        _Close(compiled, numpy)
        # a saturated torque is exactly at its limit on both paths
        tau = compiled[0][12:12 + N]
        assert np.all(np.abs(tau) <= MODEL.effort_limit)


def _Sample(rng, force_active: bool) -> np.ndarray:
    A = MODEL.MassMatrix(Q0 + 0.2 * rng.standard_normal(N))
    P_f = 0.3 * rng.standard_normal((N, N)) if force_active else np.zeros((N, N))
    return OuterSample(True, 0.004, 0.3 * rng.standard_normal(N), 5.0 * rng.standard_normal(N),
                       A, 20.0 * rng.standard_normal(N), rng.standard_normal(N),
                       rng.standard_normal((6, N)), P_f, force_active,
                       0.2 * rng.standard_normal(N)).ToVector()


@pytest.mark.parity
@pytest.mark.parametrize("options", [
    {}, {"reference_mode": "interpolate", "friction_velocity": "measured"},
    {"friction_velocity": "trajectory", "friction_compensation_scale": 0.5},
    {"integral_policy": "reset", "improved_force_path": False},
    {"collocated_kd": [675.0, 675.0, 191.0, 191.0, 10.0, 10.0, 10.0],
     "collocated_ki": [30400.0, 30400.0, 8600.0, 8600.0, 1000.0, 1000.0, 1000.0],
     "feedforward_cutoff_hz": 20.0, "friction_compensation_scale": 0.6},
    {"collocated_kd": [675.0, 675.0, 191.0, 191.0, 10.0, 10.0, 10.0],
     "collocated_ki": [30400.0, 30400.0, 8600.0, 8600.0, 1000.0, 1000.0, 1000.0],
     "feedforward_cutoff_hz": 15.0, "friction_velocity": "trajectory"},
    {"force_axis_inner_scale": 0.5, "force_axis_integral_scale": 0.2},
])
def test_compiled_inner_tick_equals_the_numpy_laws(options):
    rng = np.random.default_rng(len(str(options)))
    dut = InnerVelocityLoop(MultirateOsc(**options), MODEL, FrictionEstimateConfig())
    context = dut.CreateDefaultContext()
    for k in range(40):
        sample = _Sample(rng, force_active=k % 2 == 1)
        sample[1] = 0.002 * (k // 4)  # a new outer sample every 4 ticks
        dut.GetInputPort("outer_sample").FixValue(context, sample)
        dut.GetInputPort("measured_state").FixValue(
            context, np.concatenate([Q0, 0.3 * rng.standard_normal(N)]))
        dut.GetInputPort("measured_wrench").FixValue(context, rng.standard_normal(6))
        # a held torque at its limit on some joints (anti-windup), seen flags both ways
        tau = 200.0 * rng.standard_normal(N)
        tau = np.clip(tau, -MODEL.effort_limit, MODEL.effort_limit)
        context.SetDiscreteState(0, 0.005 * rng.standard_normal(N))
        context.SetDiscreteState(1, tau)
        context.SetDiscreteState(2, np.concatenate([rng.standard_normal(N),
                                                    [0.002 * ((k - 1) // 4), k % 3 == 0]]))
        context.SetTime(sample[1] + 5e-4 * (k % 4))
        _Close(_Update(dut, context, True), _Update(dut, context, False))


def test_inner_tick_before_the_first_outer_sample_holds_the_arm():
    dut = InnerVelocityLoop(MultirateOsc(), MODEL, FrictionEstimateConfig())
    context = dut.CreateDefaultContext()
    dut.GetInputPort("outer_sample").FixValue(context, np.zeros(SAMPLE_SIZE))
    x = np.concatenate([Q0, np.zeros(N)])
    dut.GetInputPort("measured_state").FixValue(context, x)
    dut.GetInputPort("measured_wrench").FixValue(context, np.zeros(6))
    tau = _Update(dut, context, True)[1]
    np.testing.assert_allclose(tau, MODEL.Gravity(Q0), atol=1e-9)  # τ = Ĉ + Ĝ at rest


def test_compiled_ticks_name_a_non_finite_input():
    rng = np.random.default_rng(0)
    x, F, refs = _RandomCase(rng, 1)
    dut = OuterOsc(MultirateOsc(), MODEL)
    context = dut.CreateDefaultContext()
    _FixInputs(dut, context, x, F, refs)
    bad = F.copy()
    bad[4] = np.nan
    dut.GetInputPort("measured_wrench").FixValue(context, bad)
    with pytest.raises(SensorFault, match=r"'measured_wrench'\[4\]"):
        _Update(dut, context, True)
    bad = x.copy()
    bad[9] = np.inf
    dut.GetInputPort("measured_state").FixValue(context, bad)
    with pytest.raises(SensorFault, match=r"'measured_state'\[9\]"):
        _Update(dut, context, True)
    inner = InnerVelocityLoop(MultirateOsc(), MODEL, FrictionEstimateConfig())
    ctx = inner.CreateDefaultContext()
    inner.GetInputPort("outer_sample").FixValue(ctx, _Sample(rng, False))
    inner.GetInputPort("measured_state").FixValue(ctx, bad)
    inner.GetInputPort("measured_wrench").FixValue(ctx, np.zeros(6))
    with pytest.raises(SensorFault, match=r"'measured_state'\[9\]"):
        _Update(inner, ctx, True)


@pytest.mark.parity
@pytest.mark.parametrize("sigma_min", [1.0, 1e-4, 1e-6, 1e-9, 0.0])
def test_compiled_task_inertia_equals_the_damped_inverse(sigma_min):
    """Λ from Λ⁻¹ = V diag(σ) Vᵀ with a chosen σ_min: the compiled route (Cholesky, or
    Jacobi rotations and the damped inverse) equals `opspace._DampedSymmetricInverse`,
    across the damping threshold κ_max = 1e5 (σ_max = 10)."""
    rng = np.random.default_rng(int(-np.log10(sigma_min)) if sigma_min else 99)
    V, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    sigma = np.array([sigma_min, 0.01, 0.1, 1.0, 3.0, 10.0])
    Lambda_inv = (V * sigma) @ V.T
    Lambda_inv = 0.5 * (Lambda_inv + Lambda_inv.T)
    expected, _, _ = opspace._DampedSymmetricInverse(Lambda_inv, 1e5, 1e-5)
    got = np.zeros((6, 6))
    assert osc_kernel._TaskInertia(Lambda_inv, 1e5, 1e-5, got) == osc_kernel.OK
    np.testing.assert_allclose(got, expected, rtol=1e-7,
                               atol=1e-9 * np.abs(expected).max())


def test_compiled_task_inertia_refuses_an_indefinite_matrix():
    Lambda_inv = np.diag([1.0, 2.0, -1.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="positive definite"):
        opspace._DampedSymmetricInverse(Lambda_inv, 1e5, 1e-5)
    assert osc_kernel._TaskInertia(Lambda_inv, 1e5, 1e-5, np.zeros((6, 6))) == \
        osc_kernel.NOT_POSITIVE_DEFINITE


@pytest.mark.parity
@pytest.mark.parametrize("controller", ["joint_pid", "computed_torque"])
def test_compiled_joint_ticks_equal_the_numpy_laws(controller):
    from pa10_drake.control.computed_torque import ComputedTorque, ComputedTorqueController
    from pa10_drake.control.joint_pid import JointPid, JointPidController

    rng = np.random.default_rng(len(controller))
    if controller == "joint_pid":
        dut = JointPidController(JointPid(), MODEL.effort_limit)
    else:
        dut = ComputedTorqueController(ComputedTorque(), MODEL, FrictionEstimateConfig())
    context = dut.CreateDefaultContext()
    for k in range(30):
        q = Q0 + 0.3 * rng.standard_normal(N)
        x = np.concatenate([q, 0.5 * rng.standard_normal(N)])
        xd = x + np.concatenate([0.02 * rng.standard_normal(N), 0.1 * rng.standard_normal(N)])
        dut.GetInputPort("measured_state").FixValue(context, x)
        dut.GetInputPort("desired_state").FixValue(context, xd)
        dut.GetInputPort("desired_acceleration").FixValue(context, rng.standard_normal(N))
        tau = np.clip(150.0 * rng.standard_normal(N), -MODEL.effort_limit, MODEL.effort_limit)
        context.SetDiscreteState(0, np.concatenate([0.01 * rng.standard_normal(N), tau]))
        _Close(_Update(dut, context, True), _Update(dut, context, False))
    bad = x.copy()
    bad[3] = np.nan
    dut.GetInputPort("measured_state").FixValue(context, bad)
    with pytest.raises(SensorFault, match=r"'measured_state'\[3\]"):
        _Update(dut, context, True)


@pytest.mark.parity
def test_compiled_link_estimate_equals_the_numpy_step():
    from pa10_drake.control.link_estimate import IdentifiedModelLike, LinkStateEstimator
    from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig

    rng = np.random.default_rng(2)
    dut = LinkStateEstimator(IdentifiedModelLike(MODEL), DriveStiffnessEstimateConfig())
    context = dut.CreateDefaultContext()
    port = dut.GetOutputPort("link_state")
    for k in range(20):
        x = np.concatenate([Q0 + 0.3 * rng.standard_normal(N), rng.standard_normal(N)])
        dut.GetInputPort("measured_state").FixValue(context, x)
        dut.GetInputPort("measured_wrench").FixValue(context, 20.0 * rng.standard_normal(6))
        dut.use_compiled_step(True)
        compiled = port.Eval(context).copy()
        dut.use_compiled_step(False)
        context.SetTime(1e-9 * (k + 1))  # a fresh evaluation
        numpy = port.Eval(context).copy()
        np.testing.assert_allclose(compiled, numpy, rtol=1e-12, atol=1e-14)
        assert np.abs(compiled[:N] - x[:N]).max() > 1e-5  # the deflection is there


@pytest.mark.parity
@pytest.mark.parametrize("s", [0.36, 2.25])
@pytest.mark.parametrize("controller", ["outer", "conventional"])
def test_compiled_ticks_honour_the_stiffness_scale(controller, s):
    """The operator's `motion_stiffness_scale` s reaches the compiled tick (K_mp ← s K_mp,
    K_md ← √s K_md in its gains) as it does the NumPy law; unconnected it is 1."""
    rng = np.random.default_rng(int(100 * s) + len(controller))
    if controller == "outer":
        dut = OuterOsc(MultirateOsc(), MODEL)
    else:
        dut = OperationalSpaceController(Osc(sensor_cutoff_hz=30.0), MODEL,
                                         FrictionEstimateConfig())
    context = dut.CreateDefaultContext()
    for k in range(6):
        x, F, refs = _RandomCase(rng, k)
        _FixInputs(dut, context, x, F, refs)
        unscaled = _Update(dut, context, True)
        dut.GetInputPort("motion_stiffness_scale").FixValue(context, [1.0])
        _Close(_Update(dut, context, True), unscaled, rtol=0.0, atol=0.0)
        dut.GetInputPort("motion_stiffness_scale").FixValue(context, [s])
        compiled, numpy = _Update(dut, context, True), _Update(dut, context, False)
        _Close(compiled, numpy)
        assert not np.allclose(compiled[0], unscaled[0])
        context = dut.CreateDefaultContext()  # the scale unconnected again
