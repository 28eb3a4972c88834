"""Tests of pa10_drake.control.opspace against independent NumPy computations (no Drake)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from oracles import DynamicallyConsistentInverse, TaskSpaceInertia

from pa10_drake.common.rotations import QuaternionToRotation
from pa10_drake.control.opspace import (
    ContactLossPolicy,
    ForceCommand,
    ForceIntegralStep,
    HybridForce,
    JointTorque,
    MotionCommand,
    NullSpaceTorque,
    OpspaceTerms,
    OrientationError,
    PoseError,
    SelectionMatrices,
    TaskCoriolis,
    TaskGravity,
    TaskSpaceInertiaConfig,
)

CONFIG = TaskSpaceInertiaConfig()
# OpspaceTerms' singularity arguments (singular_threshold, damping)
INERTIA = (CONFIG.singular_threshold, CONFIG.damping)
SEEDS = range(5)


# --- Independent helpers -----------------------------------------------------------------


def RandomRotation(rng: np.random.Generator) -> np.ndarray:
    """Uniform random rotation from a normalised Gaussian quaternion."""
    return QuaternionToRotation(rng.standard_normal(4))


def RandomMassMatrix(rng: np.random.Generator, n: int = 7) -> np.ndarray:
    """Link-like mass matrix A = Σ_k J_kᵀ M_k J_k + diag(armature).

    Link k moves with joints 0..k (its 6×n Jacobian J_k is zero right of column k) and has
    spatial inertia M_k = blockdiag(m_k I₃, R I_k Rᵀ), m_k ∈ [0.5, 10] kg,
    principal moments ∈ [0.01, 0.5] kg·m².
    """
    A = np.diag(rng.uniform(0.01, 0.1, n))
    for k in range(n):
        J_k = np.zeros((6, n))
        J_k[:, : k + 1] = rng.standard_normal((6, k + 1))
        R = RandomRotation(rng)
        M_k = np.zeros((6, 6))
        M_k[:3, :3] = rng.uniform(0.5, 10.0) * np.eye(3)
        M_k[3:, 3:] = R @ np.diag(rng.uniform(0.01, 0.5, 3)) @ R.T
        A += J_k.T @ M_k @ J_k
    return A


def JacobianFromSvd(rng: np.random.Generator, singular_values, n: int = 7) -> np.ndarray:
    """J = U diag(σ) V₁ᵀ with random orthonormal U (m×m) and V₁ (n×m)."""
    m = len(singular_values)
    U = np.linalg.qr(rng.standard_normal((m, m)))[0]
    V = np.linalg.qr(rng.standard_normal((n, n)))[0][:, :m]
    return U @ np.diag(singular_values) @ V.T


def WellConditionedJacobian(rng: np.random.Generator, m: int = 6, n: int = 7) -> np.ndarray:
    return JacobianFromSvd(rng, rng.uniform(0.5, 2.0, m), n)


def DirectTerms(A, J, C, g, Jdot_qdot):
    """Textbook formulae with explicit inverses, for comparison only."""
    A_inv = np.linalg.inv(A)
    Lambda = np.linalg.inv(J @ A_inv @ J.T)
    J_bar = A_inv @ J.T @ Lambda
    mu = J_bar.T @ C - Lambda @ Jdot_qdot
    p = J_bar.T @ g
    N = np.eye(A.shape[0]) - J.T @ J_bar.T
    return Lambda, J_bar, mu, p, N


def PackageLambda(A, J, config=CONFIG):
    """Λ as the package computes it (`OpspaceTerms`, the law's route), at rest."""
    n, m = A.shape[0], J.shape[0]
    return OpspaceTerms(A, J, np.zeros(n), np.zeros(n), np.zeros(m),
                        config.singular_threshold, config.damping).Lambda


def RandomProblem(seed: int, m: int = 6, n: int = 7):
    rng = np.random.default_rng(seed)
    A = RandomMassMatrix(rng, n)
    J = WellConditionedJacobian(rng, m, n)
    C = rng.standard_normal(n)
    g = 10.0 * rng.standard_normal(n)
    Jdot_qdot = rng.standard_normal(m)
    return rng, A, J, C, g, Jdot_qdot


# --- Task-space inertia and the dynamically consistent inverse -----------------------------


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("m", [6, 3])
def test_task_space_inertia_matches_direct_inverse(seed, m):
    _, A, J, *_ = RandomProblem(seed, m)
    # Λ = inv(J inv(A) Jᵀ), textbook route
    expected = np.linalg.inv(J @ np.linalg.inv(A) @ J.T)
    assert np.linalg.cond(np.linalg.inv(expected)) < CONFIG.singular_threshold
    np.testing.assert_allclose(TaskSpaceInertia(A, J), expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_inverse_task_inertia_by_second_route(seed):
    _, A, J, C, g, Jdot_qdot = RandomProblem(seed)
    terms = OpspaceTerms(A, J, C, g, Jdot_qdot, *INERTIA)
    # A (A⁻¹Jᵀ) = Jᵀ: the solve is right
    np.testing.assert_allclose(A @ terms.A_inv_JT, J.T, atol=1e-10)
    # Λ⁻¹ = J A⁻¹ Jᵀ with A⁻¹Jᵀ from an LU solve instead of Cholesky
    Lambda_inv_lu = J @ np.linalg.solve(A, J.T)
    np.testing.assert_allclose(terms.Lambda @ Lambda_inv_lu, np.eye(6), atol=1e-9)
    assert not terms.damped
    # κ(Λ⁻¹) or the bound ‖Λ⁻¹‖_F ‖Λ‖_F ≥ κ that made the exact inverse certain
    kappa = np.linalg.cond(Lambda_inv_lu)
    assert kappa * (1 - 1e-9) <= terms.condition_number <= CONFIG.singular_threshold
    assert terms.condition_number <= 6.0 * kappa  # ‖X‖_F ≤ √m ‖X‖₂ for each factor


@pytest.mark.parametrize("seed", SEEDS)
def test_opspace_terms_match_textbook_formulae(seed):
    _, A, J, C, g, Jdot_qdot = RandomProblem(seed)
    terms = OpspaceTerms(A, J, C, g, Jdot_qdot, *INERTIA)
    Lambda, J_bar, mu, p, N = DirectTerms(A, J, C, g, Jdot_qdot)
    np.testing.assert_allclose(terms.Lambda, Lambda, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(terms.J_bar, J_bar, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(terms.mu, mu, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(terms.p, p, rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(terms.N, N, rtol=1e-9, atol=1e-11)
    # The single-quantity functions agree with the bundle
    np.testing.assert_allclose(TaskSpaceInertia(A, J), terms.Lambda, rtol=1e-12)
    np.testing.assert_allclose(
        DynamicallyConsistentInverse(A, J, terms.Lambda), terms.J_bar, rtol=1e-10, atol=1e-14
    )
    np.testing.assert_allclose(TaskCoriolis(J_bar, C, Lambda, Jdot_qdot), mu, rtol=1e-12)
    np.testing.assert_allclose(TaskGravity(J_bar, g), p, rtol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_dynamically_consistent_inverse_is_right_inverse_and_decouples(seed):
    rng, A, J, C, g, Jdot_qdot = RandomProblem(seed)
    terms = OpspaceTerms(A, J, C, g, Jdot_qdot, *INERTIA)
    # J J̄ = J A⁻¹ Jᵀ Λ = Λ⁻¹ Λ = I
    np.testing.assert_allclose(J @ terms.J_bar, np.eye(6), atol=1e-10)
    # A null-space torque leaves the task acceleration unchanged: J A⁻¹ N τ₀ = 0
    tau_0 = 10.0 * rng.standard_normal(7)
    task_acceleration = J @ np.linalg.solve(A, terms.N @ tau_0)
    np.testing.assert_allclose(task_acceleration, 0.0, atol=1e-9)
    # ... and produces no task wrench: J̄ᵀ N = J̄ᵀ − (J J̄)ᵀ J̄ᵀ = 0
    np.testing.assert_allclose(terms.J_bar.T @ terms.N, 0.0, atol=1e-10)
    # N is a projector: N² = N
    np.testing.assert_allclose(terms.N @ terms.N, terms.N, atol=1e-10)


def test_non_redundant_jacobian_has_zero_null_space():
    _, A, J, C, g, Jdot_qdot = RandomProblem(seed=7, m=6, n=6)
    terms = OpspaceTerms(A, J, C, g, Jdot_qdot, *INERTIA)
    # Square invertible J: J̄ = J⁻¹, so N = I − Jᵀ J⁻ᵀ = 0
    np.testing.assert_allclose(terms.N, 0.0, atol=1e-10)


def test_non_positive_definite_mass_matrix_raises():
    A = np.diag([1.0, 2.0, -1.0, 1.0, 1.0, 1.0, 1.0])
    J = np.eye(6, 7)
    with pytest.raises(ValueError, match="A: joint mass matrix"):
        OpspaceTerms(A, J, np.zeros(7), np.zeros(7), np.zeros(6), *INERTIA)
    with pytest.raises(ValueError, match="A: joint mass matrix"):
        TaskSpaceInertia(A, J)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"singular_threshold": 1.0}, "singular_threshold"),
        ({"singular_threshold": float("nan")}, "singular_threshold"),
        ({"damping": 0.0}, "damping"),
        ({"damping": -1e-3}, "damping"),
    ],
)
def test_task_space_inertia_config_rejects_bad_values(kwargs, field):
    with pytest.raises(ValueError, match=f"TaskSpaceInertiaConfig.{field}"):
        TaskSpaceInertiaConfig(**kwargs)


# --- Singularity handling ------------------------------------------------------------------


def DampedBound(sigma_max: float, config: TaskSpaceInertiaConfig) -> float:
    """‖Λ‖₂ ≤ √((2 λ_max)⁻² + ε⁻²), λ_max = damping·σ_max, ε = σ_max/κ_max (module doc)."""
    lambda_max = config.damping * sigma_max
    epsilon = sigma_max / config.singular_threshold
    return math.sqrt((2.0 * lambda_max) ** -2 + epsilon**-2)


@pytest.mark.parametrize("seed", SEEDS)
def test_near_singular_jacobian_gives_bounded_inertia_and_torque(seed):
    rng = np.random.default_rng(100 + seed)
    A = RandomMassMatrix(rng)
    # σ(J) = [2, 1.5, 1, 0.8, 0.5, 1e-6]: Λ⁻¹ has κ ~ 1e12 ≫ κ_max = 1e5
    J = JacobianFromSvd(rng, [2.0, 1.5, 1.0, 0.8, 0.5, 1e-6])
    C, g, Jdot_qdot = rng.standard_normal(7), 10.0 * rng.standard_normal(7), np.zeros(6)
    terms = OpspaceTerms(A, J, C, g, Jdot_qdot, *INERTIA)
    assert terms.damped
    assert terms.condition_number > 1e9
    for value in terms[:6]:
        assert np.all(np.isfinite(value))
    # ‖Λ‖₂ ≤ √((2·1e-5)⁻² + 1e10) / σ_max ≈ 1.12e5 / σ_max
    sigma_max = np.linalg.eigvalsh(J @ np.linalg.solve(A, J.T))[-1]
    norm_lambda = np.linalg.norm(terms.Lambda, 2)
    assert norm_lambda <= DampedBound(sigma_max, CONFIG) * (1 + 1e-9)
    # The exact inverse, ‖Λ‖ = 1/σ_min(Λ⁻¹) with σ_min ~ 1e-12 σ_max, is far beyond it
    norm_exact = np.linalg.norm(np.linalg.inv(J @ np.linalg.solve(A, J.T)), 2)
    assert norm_exact > 1e4 * norm_lambda
    # Unit pose error along every task axis with K_mp = 100 1/s²: u = 100 per axis
    Omega, Omega_bar = SelectionMatrices(np.eye(3), np.zeros(6))
    u_motion = MotionCommand(np.ones(6), np.zeros(6), np.zeros(6), 100.0, 20.0)
    F = HybridForce(terms, Omega, Omega_bar, u_motion, np.zeros(6), np.zeros(6))
    tau = JointTorque(J, F, terms.N, np.zeros(7), np.zeros(7), g=g)
    # ‖τ − ĝ‖ = ‖Jᵀ (Λ u + μ)‖ ≤ ‖J‖ (‖Λ‖ ‖u‖ + ‖μ‖), finite and bounded
    bound = np.linalg.norm(J, 2) * (
        DampedBound(sigma_max, CONFIG) * np.linalg.norm(u_motion) + np.linalg.norm(terms.mu)
    )
    assert np.all(np.isfinite(tau))
    assert np.linalg.norm(tau - g) <= bound


def test_damped_inverse_is_exact_when_well_conditioned():
    rng = np.random.default_rng(3)
    A = RandomMassMatrix(rng)
    # σ(J) spread 10: κ(Λ⁻¹) ≤ 100 κ(A)-ish, below κ_max
    J = JacobianFromSvd(rng, [5.0, 3.0, 2.0, 1.0, 0.8, 0.5])
    Lambda_inv = J @ np.linalg.solve(A, J.T)
    assert np.linalg.cond(Lambda_inv) < CONFIG.singular_threshold
    np.testing.assert_allclose(PackageLambda(A, J), np.linalg.inv(Lambda_inv), rtol=1e-9)


def test_task_space_inertia_is_continuous_at_the_threshold():
    # A = I, J = [diag(√σ) 0] ⇒ Λ⁻¹ = diag(σ) with σ_max = 1, σ_min = 1/κ
    def LambdaFor(condition_number):
        sigma = np.array([1.0 / condition_number, 0.1, 0.3, 0.5, 0.8, 1.0])
        J = np.hstack((np.diag(np.sqrt(sigma)), np.zeros((6, 1))))
        return PackageLambda(np.eye(7), J, TaskSpaceInertiaConfig(singular_threshold=1e3,
                                                                  damping=1e-2))

    below, above = LambdaFor(1e3 * (1 - 1e-9)), LambdaFor(1e3 * (1 + 1e-9))
    # Exact side: Λ₁₁ = κ = 1e3. Damped side: λ² = 1e-4 (1 − (1 − 1e-9)⁻²) → 0, Λ₁₁ → 1e3
    assert below[0, 0] == pytest.approx(1e3, rel=1e-8)
    np.testing.assert_allclose(above, below, rtol=1e-6)
    # Everywhere ‖Λ‖₂ ≤ √((2·1e-2)⁻² + 1e3²) = √1002500 ≈ 1001.25 (σ_max = 1)
    config = TaskSpaceInertiaConfig(singular_threshold=1e3, damping=1e-2)
    assert DampedBound(1.0, config) == pytest.approx(1001.249, abs=1e-3)
    for condition_number in np.logspace(0.5, 12, 60):
        assert np.linalg.norm(LambdaFor(condition_number), 2) <= DampedBound(1.0, config)


def test_task_space_inertia_scales_with_mass_even_when_damped():
    rng = np.random.default_rng(11)
    A = RandomMassMatrix(rng)
    J = JacobianFromSvd(rng, [2.0, 1.0, 1.0, 1.0, 1.0, 1e-6])
    # Λ(s A, J) = s Λ(A, J): λ_max and ε are relative to σ_max. (rtol: σ_min ≈ 1e-12 σ_max
    # is known only to ~1e-16 σ_max, and enters Λ as σ_min/λ_max²)
    np.testing.assert_allclose(
        PackageLambda(7.0 * A, J), 7.0 * PackageLambda(A, J), rtol=1e-5, atol=0
    )


@pytest.mark.parametrize("sigma_min", [1e-3, 1e-5, 1e-6, 1e-8])
def test_damped_task_inertia_equals_the_second_route(sigma_min):
    """Near a singularity (κ(Λ⁻¹) from ~1e6 to ~1e16 ≫ κ_max = 1e5) the package's damped Λ
    (eigen-decomposition) equals the oracle's (SVD and the damping law written out again)."""
    rng = np.random.default_rng(int(-np.log10(sigma_min)))
    A = RandomMassMatrix(rng)
    J = JacobianFromSvd(rng, [2.0, 1.5, 1.0, 0.8, 0.5, sigma_min])
    terms = OpspaceTerms(A, J, np.zeros(7), np.zeros(7), np.zeros(6), *INERTIA)
    assert terms.damped
    expected = TaskSpaceInertia(A, J)
    # (rtol: σ_min of Λ⁻¹ is known to ~1e-16 σ_max by either route and enters Λ as
    # σ_min/λ², λ² ≈ 1e-10 σ_max²: ~1e-6 of Λ; seen 5e-10 – 4e-8)
    np.testing.assert_allclose(terms.Lambda, expected, rtol=1e-6,
                               atol=1e-8 * np.abs(expected).max())


@pytest.mark.parametrize("where", ["A", "J"])
def test_non_finite_mass_matrix_or_jacobian_raises(where):
    A, J = np.eye(7), np.eye(6, 7)
    (A if where == "A" else J)[3, 3] = np.nan
    with pytest.raises(ValueError, match="^A, J: .*not finite"):
        OpspaceTerms(A, J, np.ones(7), np.ones(7), np.ones(6), *INERTIA)


def test_zero_jacobian_gives_zero_inertia():
    terms = OpspaceTerms(
        np.eye(7), np.zeros((6, 7)), np.ones(7), np.ones(7), np.ones(6), *INERTIA
    )
    # No task authority: Λ = 0, J̄ = 0, N = I
    np.testing.assert_array_equal(terms.Lambda, 0.0)
    np.testing.assert_array_equal(terms.N, np.eye(7))


# --- Full law: gravity compensation and the double integrator -----------------------------


def ZeroErrorTorque(A, J, g, *, g_null):
    """Run the whole law at rest with zero pose, velocity and force errors."""
    n, m = A.shape[0], J.shape[0]
    # At rest: C(q, 0) = 0 and J̇ q̇ = 0
    terms = OpspaceTerms(A, J, np.zeros(n), g, np.zeros(m), *INERTIA)
    R = QuaternionToRotation([0.9, 0.1, 0.3, -0.2])
    Omega, Omega_bar = SelectionMatrices(R, np.array([0, 0, 1, 0, 0, 0], float))
    quat = np.array([0.3, -0.5, 0.1, 0.8])
    x_err = PoseError(np.ones(3), quat, np.ones(3), -2.0 * quat)
    u_motion = MotionCommand(x_err, np.zeros(6), np.zeros(6), 400.0, 40.0)
    u_force = ForceCommand(np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6), 0.01, 0.1, 10.0)
    F = HybridForce(terms, Omega, Omega_bar, u_motion, u_force, np.zeros(6))
    q = np.linspace(-1.0, 1.0, n)
    tau_null = NullSpaceTorque(q, np.zeros(n), q, np.zeros(n), 50.0, 5.0)
    return JointTorque(J, F, terms.N, tau_null, np.zeros(n), g=g_null), terms


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("near_singular", [False, True])
def test_zero_error_at_rest_is_pure_gravity_compensation(seed, near_singular):
    rng = np.random.default_rng(seed)
    A = RandomMassMatrix(rng)
    sigma = [2.0, 1.5, 1.0, 0.8, 0.5, 1e-6 if near_singular else 0.4]
    J = JacobianFromSvd(rng, sigma)
    g = 10.0 * rng.standard_normal(7)
    # τ = Jᵀ p + N ĝ = Jᵀ J̄ᵀ ĝ + (I − Jᵀ J̄ᵀ) ĝ = ĝ, for any J̄ (exact or damped)
    tau, terms = ZeroErrorTorque(A, J, g, g_null=g)
    assert terms.damped == near_singular
    np.testing.assert_allclose(tau, g, rtol=1e-9, atol=1e-9)


def test_paper_literal_law_misses_null_space_gravity():
    rng = np.random.default_rng(0)
    A, J, g = RandomMassMatrix(rng), WellConditionedJacobian(rng), 10.0 * rng.standard_normal(7)
    # (16) as printed: τ = Jᵀ J̄ᵀ ĝ, which differs from ĝ by its null-space share N ĝ
    tau, terms = ZeroErrorTorque(A, J, g, g_null=np.zeros(7))
    np.testing.assert_allclose(g - tau, terms.N @ g, atol=1e-9)
    assert np.linalg.norm(terms.N @ g) > 1e-3 * np.linalg.norm(g)


@pytest.mark.parametrize("seed", SEEDS)
def test_perfect_model_closed_loop_is_the_double_integrator(seed):
    rng, A, J, C, g, Jdot_qdot = RandomProblem(seed)
    terms = OpspaceTerms(A, J, C, g, Jdot_qdot, *INERTIA)
    Omega, Omega_bar = SelectionMatrices(RandomRotation(rng), np.array([1, 0, 0, 0, 1, 0], float))
    u_motion, u_force = rng.standard_normal(6), rng.standard_normal(6)
    F_sensor = 5.0 * rng.standard_normal(6)
    tau_null = rng.standard_normal(7)

    # Plant (1) with F_contact = F_sensor: q̈ = A⁻¹(τ − C − g − Jᵀ F_contact), ẍ = J q̈ + J̇ q̇
    def TaskAcceleration(F):
        tau = JointTorque(J, F, terms.N, tau_null, np.zeros(7), g=g)
        return J @ np.linalg.solve(A, tau - C - g - J.T @ F_sensor) + Jdot_qdot

    # Paper (10): ẍ = Λ⁻¹(F − μ − p − F_s) = Ω u_motion + Ω̄ u_force
    F = HybridForce(terms, Omega, Omega_bar, u_motion, u_force, F_sensor)
    np.testing.assert_allclose(
        TaskAcceleration(F), Omega @ u_motion + Omega_bar @ u_force, atol=1e-8
    )
    # Projected feedforward leaves the motion-axis contact wrench: extra −Λ⁻¹ Ω F_s
    F_projected = HybridForce(
        terms, Omega, Omega_bar, u_motion, u_force, F_sensor, sensor_feedforward_projected=True
    )
    Lambda_inv = J @ np.linalg.solve(A, J.T)
    np.testing.assert_allclose(
        TaskAcceleration(F_projected),
        Omega @ u_motion + Omega_bar @ u_force - Lambda_inv @ Omega @ F_sensor,
        atol=1e-8,
    )
    # The two agree when the sensor sees force only on force axes (Ω F_s = 0)
    F_s_force_axes = Omega_bar @ F_sensor
    np.testing.assert_allclose(
        HybridForce(terms, Omega, Omega_bar, u_motion, u_force, F_s_force_axes),
        HybridForce(
            terms,
            Omega,
            Omega_bar,
            u_motion,
            u_force,
            F_s_force_axes,
            sensor_feedforward_projected=True,
        ),
        atol=1e-12,
    )


def test_hybrid_force_closed_form():
    # A = 2 I, J = I: Λ = (J A⁻¹ Jᵀ)⁻¹ = 2 I; J̄ = A⁻¹ Jᵀ Λ = I;
    # μ = J̄ᵀ C − Λ J̇q̇ = 2 − 2·(−0.5) = 3; p = J̄ᵀ g = 6 (per axis)
    terms = OpspaceTerms(
        2.0 * np.eye(6),
        np.eye(6),
        2.0 * np.ones(6),
        6.0 * np.ones(6),
        -0.5 * np.ones(6),
        *INERTIA,
    )
    np.testing.assert_allclose(terms.Lambda, 2.0 * np.eye(6))
    Omega, Omega_bar = SelectionMatrices(np.eye(3), np.array([0, 0, 1, 0, 0, 0], float))
    F = HybridForce(terms, Omega, Omega_bar, np.arange(6.0), 10.0 * np.ones(6), np.full(6, 4.0))
    # F = 2 (Ω u_m + Ω̄ u_f) + 3 + 6 + 4: motion axes 2 u_m,i + 13, z axis 2·10 + 13 = 33
    np.testing.assert_allclose(F, [13.0, 15.0, 33.0, 19.0, 21.0, 23.0])


# --- Selection matrices ------------------------------------------------------------------


def test_selection_matrices_closed_form():
    # R_WT = Rz(90°): task x = world y, so forcing task x gives Ω̄ = e_y e_yᵀ (linear block),
    # and task rz (= world z) gives Ω̄[5, 5] = 1
    R_WT = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    Omega, Omega_bar = SelectionMatrices(R_WT, np.array([1, 0, 0, 0, 0, 1], float))
    np.testing.assert_allclose(Omega_bar, np.diag([0, 1, 0, 0, 0, 1.0]), atol=1e-15)
    np.testing.assert_allclose(Omega, np.diag([1, 0, 1, 1, 1, 0.0]), atol=1e-15)


@settings(max_examples=50, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    flags=st.lists(st.integers(0, 1), min_size=6, max_size=6),
)
def test_selection_matrices_are_complementary_projectors(seed, flags):
    R_WT = RandomRotation(np.random.default_rng(seed))
    Omega, Omega_bar = SelectionMatrices(R_WT, np.array(flags, float))
    np.testing.assert_allclose(Omega + Omega_bar, np.eye(6), atol=1e-14)
    np.testing.assert_allclose(Omega_bar @ Omega_bar, Omega_bar, atol=1e-14)
    np.testing.assert_allclose(Omega @ Omega, Omega, atol=1e-14)
    np.testing.assert_allclose(Omega @ Omega_bar, 0.0, atol=1e-14)
    np.testing.assert_allclose(Omega_bar, Omega_bar.T, atol=1e-15)
    # trace Ω̄ = number of force-controlled axes
    assert np.trace(Omega_bar) == pytest.approx(sum(flags))


@pytest.mark.parametrize(
    "R_WT",
    [
        np.diag([1.0, 1.0, -1.0]),  # reflection, det −1
        np.zeros((3, 3)),  # singular
        np.diag([1.0, 1.0, 1.1]),  # not orthonormal
        np.eye(2),  # wrong shape
        np.full((3, 3), np.nan),
    ],
)
def test_selection_matrices_reject_bad_rotation(R_WT):
    with pytest.raises(ValueError, match="R_WT: task frame rotation"):
        SelectionMatrices(R_WT, np.zeros(6))


@pytest.mark.parametrize(
    "axes_force",
    [[0, 0, 0.5, 0, 0, 0], [0, 0, 2, 0, 0, 0], [0, 0, 1, 0, 0], [0, 0, np.nan, 0, 0, 0]],
)
def test_selection_matrices_reject_bad_flags(axes_force):
    with pytest.raises(ValueError, match="axes_force.*0/1 diagonal"):
        SelectionMatrices(np.eye(3), np.array(axes_force, float))


# --- Orientation and pose errors -----------------------------------------------------------


def test_orientation_error_is_zero_at_identical_inputs():
    quat = np.array([0.2, -0.4, 0.5, 0.7])
    for current in (quat, -quat, 3.0 * quat):
        error = OrientationError(quat, current)
        assert np.all(np.isfinite(error))
        np.testing.assert_allclose(error, 0.0, atol=1e-15)


def test_orientation_error_of_90_degrees_about_z():
    # q_d = [cos 45°, 0, 0, sin 45°], q = identity ⇒ Δθ = (π/2) ẑ
    quat_desired = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])
    expected = [0.0, 0.0, math.pi / 2]
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(OrientationError(quat_desired, identity), expected)
    # Unnormalised inputs (×5 and ×0.01) and the other hemisphere give the same error
    np.testing.assert_allclose(OrientationError(5 * quat_desired, 0.01 * identity), expected)
    np.testing.assert_allclose(OrientationError(-quat_desired, -2.0 * identity), expected)
    # Reversed roles: −(π/2) ẑ
    np.testing.assert_allclose(OrientationError(identity, quat_desired), [0, 0, -math.pi / 2])


def test_orientation_error_small_angle_is_accurate():
    # 1e-10 rad about x: q_d = [cos 5e-11, sin 5e-11, 0, 0] ⇒ Δθ = [1e-10, 0, 0]
    quat_desired = np.array([math.cos(5e-11), math.sin(5e-11), 0.0, 0.0], float)
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(OrientationError(quat_desired, identity), [1e-10, 0, 0])


@settings(max_examples=100, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    scale_desired=st.floats(1e-3, 1e3),
    scale_current=st.floats(1e-3, 1e3),
    sign_desired=st.sampled_from([-1.0, 1.0]),
    sign_current=st.sampled_from([-1.0, 1.0]),
)
def test_orientation_error_matches_rotation_matrices(
    seed, scale_desired, scale_current, sign_desired, sign_current
):
    rng = np.random.default_rng(seed)
    quat_desired, quat_current = rng.standard_normal(4), rng.standard_normal(4)
    error = OrientationError(
        sign_desired * scale_desired * quat_desired, sign_current * scale_current * quat_current
    )
    # Independent route: R_e = R_d Rᵀ, θ = arccos((tr R_e − 1)/2), k̂ from the skew part
    R_e = QuaternionToRotation(quat_desired) @ QuaternionToRotation(quat_current).T
    angle = math.acos(np.clip((np.trace(R_e) - 1.0) / 2.0, -1.0, 1.0))
    assert np.linalg.norm(error) == pytest.approx(angle, abs=1e-7)
    assert np.linalg.norm(error) <= math.pi + 1e-12
    if 1e-3 < angle < math.pi - 1e-3:
        axis = np.array([R_e[2, 1] - R_e[1, 2], R_e[0, 2] - R_e[2, 0], R_e[1, 0] - R_e[0, 1]])
        np.testing.assert_allclose(error, angle * axis / (2.0 * math.sin(angle)), atol=1e-8)


def test_orientation_error_rejects_zero_quaternion():
    with pytest.raises(ValueError, match="quat_current"):
        OrientationError(np.array([1, 0, 0, 0], float), np.array([0, 0, 0, 0], float))
    with pytest.raises(ValueError, match="quat_desired"):
        OrientationError(np.array([np.nan, 0, 0, 0], float), np.array([1, 0, 0, 0], float))


def test_pose_error_closed_form():
    # Δp = [1, 2, 3] − [0, 0.5, 1] = [1, 1.5, 2]; 90° about z
    quat_desired = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)], float)
    error = PoseError(np.array([1.0, 2.0, 3.0]), quat_desired, np.array([0.0, 0.5, 1.0]),
                      np.array([1.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(error, [1.0, 1.5, 2.0, 0.0, 0.0, math.pi / 2])


# --- Commands and null space ---------------------------------------------------------------


def test_motion_command_closed_form():
    # u = ẍ_d + K_d ė + K_p e = 1 + 20·0.5 + 100·0.1 = 21 on every axis
    u = MotionCommand(np.full(6, 0.1), np.full(6, 0.5), np.ones(6), 100.0, 20.0)
    np.testing.assert_allclose(u, 21.0)
    # Diagonal 6-vector gains act per axis: axis 0 gets 1 + 0 + 2·0.1 = 1.2
    Kp = np.array([2.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(
        MotionCommand(np.full(6, 0.1), np.zeros(6), np.ones(6), Kp, np.zeros(6))[0], 1.2
    )


def test_force_command_closed_form():
    # u = K_FP (F_d − F_s) + K_FI ∫ − K_FV ẋ = 0.01·(10 − 4) + 0.5·2 − 5·0.1 = 0.56
    u = ForceCommand(
        np.full(6, 10.0), np.full(6, 4.0), np.full(6, 2.0), np.full(6, 0.1), 0.01, 0.5, 5.0
    )
    np.testing.assert_allclose(u, 0.56)


def test_null_space_torque_closed_form():
    q, q_rest = np.array([0.5, -0.2]), np.array([0.0, 0.3])
    qdot, qdot_rest = np.array([1.0, 2.0]), np.array([0.5, 0.0])
    # τ = −K_nD (q̇ − q̇_rest) − K_nP (q − q_rest) = [−2·0.5 − 10·0.5, −2·2 − 10·(−0.5)]
    tau = NullSpaceTorque(q, qdot, q_rest, qdot_rest, 10.0, 2.0)
    np.testing.assert_allclose(tau, [-6.0, 1.0])
    # q̇_rest = 0 is (14): −K_nD q̇ − K_nP (q − q_rest)
    np.testing.assert_allclose(
        NullSpaceTorque(q, qdot, q_rest, np.zeros(2), 10.0, 2.0), -2.0 * qdot - 10.0 * (q - q_rest)
    )


def test_joint_torque_closed_form():
    J = np.array([[1.0, 2.0, 0.0]])
    N = np.eye(3) - np.outer([1.0, 2.0, 0.0], [0.2, 0.4, 0.0])
    # τ = Jᵀ F + N (τ_null + g) + τ_f with F = 2, τ_null + g = [1, 1, 1], τ_f = [0, 0, 3]
    # N [1, 1, 1] = [1 − 0.6, 1 − 1.2, 1] = [0.4, −0.2, 1]
    tau = JointTorque(J, np.array([2.0]), N, np.ones(3), np.array([0.0, 0.0, 3.0]), g=np.zeros(3))
    np.testing.assert_allclose(tau, [2.4, 3.8, 4.0])


# --- Force integral ------------------------------------------------------------------------


def test_force_integral_accumulates_and_clamps():
    limit = np.array([1.0, 1.0, 0.5, 10.0, 10.0, 10.0])
    integral = np.zeros(6)
    # e = [2, −2, 1, 0, 0, 0] N for 100 steps of 10 ms: raw ∫ = [2, −2, 1, 0, 0, 0] N·s
    error = np.array([2.0, -2.0, 1.0, 0.0, 0.0, 0.0])
    for _ in range(100):
        integral = ForceIntegralStep(
            integral, error, 0.01, limit=limit, in_contact=True, policy=ContactLossPolicy.RESET
        )
    np.testing.assert_allclose(integral, [1.0, -1.0, 0.5, 0.0, 0.0, 0.0])
    # One step below the clamp is plain forward Euler: 0.1 + 0.01·3 = 0.13
    step = ForceIntegralStep(
        np.full(6, 0.1),
        np.full(6, 3.0),
        0.01,
        limit=1.0,
        in_contact=True,
        policy=ContactLossPolicy.FREEZE,
    )
    np.testing.assert_allclose(step, 0.13)


def test_force_integral_contact_loss_policies():
    integral, error = np.array([0.4, -2.0, 0, 0, 0, 0]), np.ones(6)

    def Lost(policy):
        return ForceIntegralStep(
            integral,
            error,
            0.01,
            limit=1.0,
            in_contact=False,
            policy=policy,
            leak_time_constant=0.05,
        )

    np.testing.assert_array_equal(Lost(ContactLossPolicy.RESET), 0.0)
    # FREEZE holds (and clamps): [0.4, −1, 0, …]; the error is ignored
    np.testing.assert_allclose(Lost(ContactLossPolicy.FREEZE), [0.4, -1.0, 0, 0, 0, 0])
    # LEAK: clamp then × e^(−0.01/0.05) = e^(−0.2) ≈ 0.8187
    np.testing.assert_allclose(
        Lost(ContactLossPolicy.LEAK), np.array([0.4, -1.0, 0, 0, 0, 0]) * math.exp(-0.2)
    )


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"dt": 0.0}, "dt"),
        ({"limit": -1.0}, "limit"),
        ({"limit": np.nan}, "limit"),
        ({"policy": 7}, "policy"),
        (
            {"in_contact": False, "policy": ContactLossPolicy.LEAK, "leak_time_constant": 0.0},
            "leak_time_constant",
        ),
    ],
)
def test_force_integral_rejects_bad_arguments(kwargs, field):
    arguments = {
        "F_integral": np.zeros(6),
        "F_err": np.ones(6),
        "dt": 0.001,
        "limit": 1.0,
        "in_contact": True,
        "policy": ContactLossPolicy.RESET,
    }
    arguments.update(kwargs)
    with pytest.raises(ValueError, match=f"^{field}:"):
        ForceIntegralStep(
            arguments.pop("F_integral"), arguments.pop("F_err"), arguments.pop("dt"), **arguments
        )


# --- Gains ---------------------------------------------------------------------------------


# --- Properties over random sizes ---------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 9), data=st.data())
def test_dynamically_consistent_inverse_property(seed, n, data):
    m = data.draw(st.integers(1, min(n, 6)), label="m")
    rng = np.random.default_rng(seed)
    A = RandomMassMatrix(rng, n)
    J = WellConditionedJacobian(rng, m, n)
    terms = OpspaceTerms(
        A, J, rng.standard_normal(n), rng.standard_normal(n), rng.standard_normal(m), *INERTIA
    )
    assert not terms.damped
    # J J̄ = I and J A⁻¹ N = 0
    np.testing.assert_allclose(J @ terms.J_bar, np.eye(m), atol=1e-9)
    np.testing.assert_allclose(J @ np.linalg.solve(A, terms.N), 0.0, atol=1e-9)
