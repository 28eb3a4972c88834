"""Operational-space quantities and control laws: NumPy that numba compiles (no Drake).

Force-based operational space control (Khatib 1987) as used by the outer loop of
Vuong, Ang, Lim & Lim, "Multi-rate operational space control of compliant motion in
robotic manipulators", Section II. Equation numbers are the paper's.

Joint-space dynamics and their task-space image::

    A(q) q̈ + C(q, q̇) + g(q) + τ_fric + D_τ = τ − Jᵀ F_contact          (1)
    Λ(x) ẍ + μ(x, ẋ) + p(x) + D_F = F − F_contact                      (2)
    Λ = (J A⁻¹ Jᵀ)⁻¹                                                    (3)
    μ = J̄ᵀ C − Λ J̇ q̇                                                   (4)
    p = J̄ᵀ g                                                            (5)
    J̄ = A⁻¹ Jᵀ Λ                                                        (7)

Unified motion and force control::

    F = Λ Ω u_motion + μ + p + Λ Ω̄ u_active-force + F_sensor           (8–10)
    u_motion = Ẍ_d + K_md (Ẋ_d − Ẋ) + K_mp (X_d − X)                   (11)
    u_active-force = K_FP (F_d − F_s) + K_FI ∫(F_d − F_s) − K_FV Ẋ     (12)
    τ = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ) + τ̂_friction        (13, 16) + ĝ share, below
    τ_null = −K_nD (q̇ − q̇_rest) − K_nP (q − q_rest)                    (14–15)

Gravity compensation. The paper compensates gravity only through p = J̄ᵀ g in F. For
a redundant arm (n = 7 > m = 6) the joint torque it produces is Jᵀ p = Jᵀ J̄ᵀ g, which is
not g: the null-space share (I − Jᵀ J̄ᵀ) g is left uncompensated and the elbow sags
until the posture spring K_nP balances it. Since

    Jᵀ J̄ᵀ g + (I − Jᵀ J̄ᵀ) g = g        (holds for any J̄, so also with a damped Λ),

``JointTorque`` adds ĝ to the null-space torque: τ = Jᵀ F + N (τ_null + ĝ) + τ̂_friction.
This is exactly ``τ = Jᵀ (F − p) + N τ_null + ĝ + τ̂_friction`` (p dropped from F, ĝ
compensated in joint space), keeps every paper equation as printed, leaves the task
dynamics unchanged (J A⁻¹ N = 0), and makes "zero error and zero velocity ⇒ τ = ĝ" hold
for every Jacobian. Pass ``g=np.zeros(n)`` to get the paper's literal (16).

Singularity policy (Λ must stay bounded). Λ⁻¹ = J A⁻¹ Jᵀ is formed from one solve A⁻¹ Jᵀ
(no inverse of A) and symmetrised (positive semidefinite), then eigen-decomposed,
Λ⁻¹ = V diag(σ) Vᵀ, σ₁ ≤ … ≤ σ_m. With κ_max = ``singular_threshold`` and
ε = σ_max / κ_max:

- σ_min ≥ ε (condition number κ(Λ⁻¹) ≤ κ_max): exact inverse Λ = V diag(1/σ) Vᵀ (computed
  as (Λ⁻¹)⁻¹ without the decomposition when a Cholesky factor and κ ≤ ‖Λ⁻¹‖_F ‖Λ‖_F ≤ κ_max
  make it certain);
- σ_min < ε: variable damped least squares (Nakamura & Hanafusa 1986),
  Λ = V diag(σ / (σ² + λ²)) Vᵀ with λ² = λ_max² (1 − (σ_min/ε)²), λ_max = ``damping``·σ_max.

λ → 0 as σ_min → ε, so Λ is continuous across the threshold. λ_max is relative to σ_max,
so the policy is invariant to the mass scale (Λ(s A, J) = s Λ(A, J)). Every eigenvalue of
the result obeys σ/(σ² + λ²) ≤ min(1/σ_min, 1/(2λ)); maximising over σ_min ∈ [0, ε) gives

    ‖Λ‖₂ ≤ √((2 λ_max)⁻² + ε⁻²) = √((2·damping)⁻² + κ_max²) / σ_max.

In the damped regime J J̄ = Λ⁻¹ Λ ≠ I along the weak directions and N is no longer an
exact projector: decoupling is traded for bounded torques there, as in any damped
inverse.

Conventions (docs/CONVENTIONS.md): task 6-vectors are [linear (3); angular (3)] in world
coordinates, J = [J_v; J_ω]; quaternions are [w, x, y, z]; arrays are float64. Gains are
diagonal (6-vectors in task space, n-vectors in joint space, or scalars),
checked once at configuration time (the configs' ``__post_init__``); the per-tick laws
do not re-check them. A non-finite A or J raises ValueError; non-finite C, g, J̇q̇ or commands
propagate as NaN (never masked).

Every law is one `Compiled` function (`common/compiled.py`): the controllers' ticks call them
from their own compiled code, Python callers and the tests call the same functions, and each
one's `py_func` is the same source uncompiled. Error messages are constant strings (numba
formats no values into them).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from pa10_drake.common.compiled import Compiled

Array = npt.NDArray[np.float64]

# Tolerance on ‖Rᵀ R − I‖ and |det R − 1| for a task frame rotation [-].
_ROTATION_TOLERANCE = 1e-6
# Below this ‖vec(q)‖ the rotation vector uses its first-order series [-].
_SMALL_ANGLE = 1e-8


@dataclass(frozen=True)
class TaskSpaceInertiaConfig:
    """Singularity handling of Λ = (J A⁻¹ Jᵀ)⁻¹ (3); see the module docstring.

    Λ⁻¹ mixes 1/kg (linear) and 1/(kg·m²) (angular) rows, so even a regular PA10 pose has
    κ(Λ⁻¹) of order 1e2–1e3 (an estimate; check it on the plant). κ_max = 1e5 leaves a
    factor ~100 in κ (~10 in the Jacobian's weakest singular value) before damping starts;
    with the defaults ‖Λ‖₂ ≤ √((2·1e-5)⁻² + 1e10) / σ_max ≈ 1.12e5 / σ_max(Λ⁻¹).

    Attributes:
        singular_threshold: κ_max, condition number of Λ⁻¹ above which Λ is damped.
        damping: λ_max / σ_max(Λ⁻¹), the damping reached when Λ⁻¹ is exactly singular.
    """

    singular_threshold: float = 1e5  # [-] κ_max of Λ⁻¹ = J A⁻¹ Jᵀ
    damping: float = 1e-5  # [-] λ_max as a fraction of σ_max(Λ⁻¹)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.singular_threshold) and self.singular_threshold > 1.0):
            raise ValueError(
                f"TaskSpaceInertiaConfig.singular_threshold: got {self.singular_threshold!r};"
                " must be a finite condition number > 1"
            )
        if not (np.isfinite(self.damping) and self.damping > 0.0):
            raise ValueError(
                f"TaskSpaceInertiaConfig.damping: got {self.damping!r}; must be finite and > 0"
            )


class TaskSpaceTerms(NamedTuple):
    """Everything the outer loop needs from one (A, J, C, g, J̇q̇), computed once.

    Attributes:
        A_inv_JT: A⁻¹ Jᵀ, n×m.
        Lambda: Λ, task-space inertia (3), m×m, damped near singularities.
        J_bar: J̄ = A⁻¹ Jᵀ Λ, dynamically consistent inverse (7), n×m.
        mu: μ = J̄ᵀ C − Λ J̇ q̇, task Coriolis/centrifugal force (4), m.
        p: p = J̄ᵀ g, task gravity force (5), m.
        N: N = I − Jᵀ J̄ᵀ, null-space projector of (13), n×n.
        condition_number: κ(Λ⁻¹) = σ_max / σ_min (inf when singular); below the threshold
            it may be the bound ‖Λ⁻¹‖_F ‖Λ‖_F ≥ κ that certified the exact inverse.
        damped: True when κ(Λ⁻¹) exceeded the threshold and Λ is the damped inverse.
    """

    A_inv_JT: Array
    Lambda: Array
    J_bar: Array
    mu: Array
    p: Array
    N: Array
    condition_number: float
    damped: bool


class ContactLossPolicy(enum.IntEnum):
    """What the force integral ∫(F_d − F_s) does while the tool is out of contact (the
    config's `contact_loss_policy`, by lower-case name).

    INTEGRATE: keep integrating F_d − F_s (a PI then pushes back to the surface through
    friction; the projects' default).
    FREEZE: hold the last value (clamped), so re-contact resumes the learned offset.
    RESET: set to zero, so the next contact starts from the P and V terms alone.
    LEAK: decay as exp(−Δt/T_leak) per step, a compromise between the two.
    """

    INTEGRATE = 0
    FREEZE = 1
    RESET = 2
    LEAK = 3


@Compiled
def _CertainInverse(Lambda_inv):
    """(Λ⁻¹)⁻¹ and the bound ‖Λ⁻¹‖_F ‖Λ‖_F ≥ κ₂(Λ⁻¹) for a positive definite Λ⁻¹ (one
    Cholesky factor certifies it), or (·, inf) when it is not (then `_DampedSymmetricInverse`
    decomposes it): the common case without an eigen-decomposition (2–4 µs less a tick)."""
    try:
        np.linalg.cholesky(Lambda_inv)
    except Exception:  # not positive definite (numba raises LinAlgError)
        return Lambda_inv, np.inf
    Lambda = np.ascontiguousarray(np.linalg.inv(Lambda_inv))  # (numba's inv is column-major)
    return Lambda, math.sqrt((Lambda_inv * Lambda_inv).sum() * (Lambda * Lambda).sum())


@Compiled
def _DampedSymmetricInverse(Lambda_inv, singular_threshold, damping):
    """Λ from the symmetric PSD Λ⁻¹ by the policy of the module docstring (3).

    Returns:
        (Λ, κ(Λ⁻¹) — or, when the exact inverse was certain without a decomposition, the
        bound ‖Λ⁻¹‖_F ‖Λ‖_F ≥ κ ≤ κ_max — , damped).
    """
    # Non-finite A or J would make eigh fail or return NaN: refuse them
    if not math.isfinite(Lambda_inv.sum()):
        raise ValueError("A, J: J A⁻¹ Jᵀ is not finite; A and J must be finite")
    # Certainly well conditioned (positive definite, κ ≤ ‖Λ⁻¹‖_F ‖Λ‖_F ≤ κ_max): Λ = (Λ⁻¹)⁻¹
    Lambda, bound = _CertainInverse(Lambda_inv)
    if bound <= singular_threshold:
        return Lambda, bound, False
    # Eigen-decomposition Λ⁻¹ = V diag(σ) Vᵀ, σ ascending
    sigma, V = np.linalg.eigh(Lambda_inv)
    # Extreme eigenvalues σ_min, σ_max
    sigma_min, sigma_max = sigma[0], sigma[-1]
    # An indefinite A shows as a clearly negative eigenvalue of J A⁻¹ Jᵀ
    if sigma_min < -1e-9 * max(abs(sigma_max), 1e-300):
        raise ValueError("A: joint mass matrix must be symmetric positive definite "
                         "(J A⁻¹ Jᵀ has a negative eigenvalue)")
    # No task authority at all (J = 0): Λ = 0
    if sigma_max <= 0.0:
        return np.zeros_like(Lambda_inv), np.inf, True
    # Condition number κ(Λ⁻¹) = σ_max / σ_min
    condition_number = sigma_max / sigma_min if sigma_min > 0.0 else np.inf
    # Well conditioned: exact inverse Λ = V diag(1/σ) Vᵀ
    if condition_number <= singular_threshold:
        return (V / sigma) @ V.T, condition_number, False
    # Damping onset ε = σ_max / κ_max
    epsilon = sigma_max / singular_threshold
    # Variable damping λ² = λ_max² (1 − (σ_min/ε)²), λ_max = damping·σ_max
    lambda_sq = (damping * sigma_max) ** 2 * (1.0 - (max(sigma_min, 0.0) / epsilon) ** 2)
    # Round-off can make σ slightly negative for a PSD matrix
    sigma = np.maximum(sigma, 0.0)
    # Damped inverse Λ = V diag(σ / (σ² + λ²)) Vᵀ
    return (V * (sigma / (sigma * sigma + lambda_sq))) @ V.T, condition_number, True


@Compiled
def TaskCoriolis(J_bar, C, Lambda, Jdot_qdot):
    """Task-space Coriolis/centrifugal force μ = J̄ᵀ C − Λ J̇ q̇   (4).

    Args:
        J_bar: Dynamically consistent inverse J̄, n×m.
        C: Joint Coriolis/centrifugal torque vector C(q, q̇), n [N·m].
        Lambda: Task-space inertia Λ, m×m.
        Jdot_qdot: Task bias acceleration J̇ q̇, m, [linear; angular] [m/s², rad/s²].

    Returns:
        μ, m [N, N·m].
    """
    # Task Coriolis/centrifugal force μ = J̄ᵀ C − Λ J̇ q̇   (4)
    return J_bar.T @ C - Lambda @ Jdot_qdot


@Compiled
def TaskGravity(J_bar, g):
    """Task-space gravity force p = J̄ᵀ g   (5).

    Args:
        J_bar: Dynamically consistent inverse J̄, n×m.
        g: Joint gravity torque vector g(q), n [N·m].

    Returns:
        p, m [N, N·m].
    """
    # Task gravity force p = J̄ᵀ g   (5)
    return J_bar.T @ g


@Compiled
def OpspaceTerms(A, J, C, g, Jdot_qdot, singular_threshold, damping) -> TaskSpaceTerms:
    """All operational-space terms (3)–(5), (7), (13) from one solve with A.

    The hot path of the outer loop: one LU solve A⁻¹Jᵀ (m right-hand sides), one symmetric
    eigen-decomposition of Λ⁻¹, and matrix products; no inverse of A. The tests compare it
    with a Cholesky route (`tests/oracles.py`) and the textbook inverses.

    Args:
        A: Joint mass matrix, n×n, symmetric positive definite [kg·m², kg].
        J: Task Jacobian, m×n, rows [linear; angular].
        C: Joint Coriolis/centrifugal torque vector C(q, q̇), n [N·m].
        g: Joint gravity torque vector g(q), n [N·m].
        Jdot_qdot: Task bias acceleration J̇ q̇, m [m/s², rad/s²].
        singular_threshold, damping: the singularity handling of Λ
            (`TaskSpaceInertiaConfig`).

    Returns:
        TaskSpaceTerms (A⁻¹Jᵀ, Λ, J̄, μ, p, N, κ(Λ⁻¹), damped).

    Raises:
        ValueError: A is not positive definite, or A or J is not finite.
    """
    # Non-finite A or J: refused (the solve below would fail on them)
    if not (math.isfinite(A.sum()) and math.isfinite(J.sum())):
        raise ValueError("A, J: J A⁻¹ Jᵀ is not finite; A and J must be finite")
    # A⁻¹ Jᵀ by one solve (one LU of A, m right-hand sides)
    A_inv_JT = np.linalg.solve(A, np.ascontiguousarray(J.T))
    # Inverse task-space inertia Λ⁻¹ = J A⁻¹ Jᵀ, symmetrised against round-off   (3)
    Lambda_inv = J @ A_inv_JT
    Lambda_inv = 0.5 * (Lambda_inv + Lambda_inv.T)
    # Task-space inertia Λ = (Λ⁻¹)⁻¹, damped near singularities   (3)
    Lambda, condition_number, damped = _DampedSymmetricInverse(
        Lambda_inv, singular_threshold, damping)
    # Dynamically consistent inverse J̄ = A⁻¹ Jᵀ Λ   (7)
    J_bar = A_inv_JT @ Lambda
    # Task Coriolis/centrifugal force μ of eq 4 (`TaskCoriolis`)
    mu = TaskCoriolis(J_bar, C, Lambda, Jdot_qdot)
    # Task gravity force p of eq 5 (`TaskGravity`)
    p = TaskGravity(J_bar, g)
    # Null-space projector N = I − Jᵀ J̄ᵀ   (13)
    N = np.eye(J.shape[1]) - J.T @ J_bar.T
    return TaskSpaceTerms(A_inv_JT, Lambda, J_bar, mu, p, N, condition_number, damped)


@Compiled
def SelectionMatrices(R_WT, axes_force):
    """Generalised task specification matrices (Ω, Ω̄) of (9)–(10), in world coordinates.

    Ω̄ = R₆ diag(s) R₆ᵀ,  Ω = I − Ω̄,  R₆ = blockdiag(R_WT, R_WT),
    where s holds the force-controlled flags along the task frame's axes. R_WT is
    projected onto the nearest rotation (polar decomposition) after validation, so Ω and
    Ω̄ are complementary orthogonal projectors to round-off.

    Args:
        R_WT: Rotation of task frame T in world W, 3×3, orthonormal with det +1.
        axes_force: s, 6 flags in T, [x, y, z, rx, ry, rz]: 1 = force-controlled,
            0 = motion-controlled.

    Returns:
        (Ω, Ω̄), each 6×6 and symmetric, Ω + Ω̄ = I.

    Raises:
        ValueError: R_WT is not a rotation, or axes_force is not a 0/1 6-vector.
    """
    if R_WT.shape != (3, 3) or not np.all(np.isfinite(R_WT)):
        raise ValueError("R_WT: task frame rotation must be a finite 3×3 matrix")
    orthonormality_error = np.max(np.abs(R_WT.T @ R_WT - np.eye(3)))
    if (orthonormality_error > _ROTATION_TOLERANCE
            or abs(np.linalg.det(R_WT) - 1.0) > _ROTATION_TOLERANCE):
        raise ValueError("R_WT: task frame rotation must be orthonormal with det +1 "
                         "(to 1e-6)")
    s = axes_force
    if s.shape != (6,) or not np.all((s == 0.0) | (s == 1.0)):
        raise ValueError("axes_force: must be 6 flags of a 0/1 diagonal selection "
                         "(1 = force)")
    # Nearest rotation to R_WT (polar decomposition R = U Vᵀ)
    U, _, Vt = np.linalg.svd(R_WT)
    R_WT = U @ Vt
    # R₆ = blockdiag(R_WT, R_WT)
    R6 = np.zeros((6, 6))
    R6[:3, :3] = R_WT
    R6[3:, 3:] = R_WT
    # Force selection Ω̄ = R₆ diag(s) R₆ᵀ
    Omega_bar = (R6 * s) @ R6.T
    # Motion selection Ω = I − Ω̄
    Omega = np.eye(6) - Omega_bar
    return Omega, Omega_bar


@Compiled
def _UnitQuaternion(quat):
    """(quat / ‖quat‖ as four floats, True), or (…, False) if it is not a finite nonzero
    4-vector."""
    if quat.shape != (4,):
        return (np.nan, np.nan, np.nan, np.nan), False
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not (math.isfinite(norm) and norm > 0.0):
        return (np.nan, np.nan, np.nan, np.nan), False
    return (w / norm, x / norm, y / norm, z / norm), True


@Compiled
def OrientationError(quat_desired, quat_current):
    """Orientation part of X_d − X in (11): rotation vector of q_e = q_d ⊗ q⁻¹, in world.

    Δθ = θ·k̂ with R(q_e) = R_WD R_WCᵀ = exp([θ k̂]×), θ ∈ [0, π]. Both inputs are
    normalised; q_e is taken in the w ≥ 0 hemisphere, so q and −q give the same error;
    at zero angle the first-order series Δθ = 2 vec(q_e) / w is used (no NaN).

    Args:
        quat_desired: Desired orientation q_d = [w, x, y, z] of the task frame in world.
        quat_current: Current orientation q = [w, x, y, z] of the task frame in world.

    Returns:
        Δθ, 3 [rad], expressed in world.

    Raises:
        ValueError: an input is not a finite nonzero 4-vector.
    """
    # Unit quaternions q_d = (w_d, v_d), q = (w, v)
    (w_d, x_d, y_d, z_d), ok_desired = _UnitQuaternion(quat_desired)
    if not ok_desired:
        raise ValueError("quat_desired: must be a finite nonzero quaternion [w, x, y, z]")
    (w, x, y, z), ok_current = _UnitQuaternion(quat_current)
    if not ok_current:
        raise ValueError("quat_current: must be a finite nonzero quaternion [w, x, y, z]")
    # Error quaternion q_e = q_d ⊗ q⁻¹: w_e = w_d w + v_d·v
    w_e = w_d * w + x_d * x + y_d * y + z_d * z
    # vec(q_e) = w v_d − w_d v − v_d × v
    v_e = np.array((w * x_d - w_d * x - (y_d * z - z_d * y),
                    w * y_d - w_d * y - (z_d * x - x_d * z),
                    w * z_d - w_d * z - (x_d * y - y_d * x)))
    # Shortest-way hemisphere w_e ≥ 0 (q and −q are the same rotation)
    if w_e < 0.0:
        w_e, v_e = -w_e, -v_e
    # sin(θ/2) = ‖vec(q_e)‖
    sin_half = math.sqrt(v_e[0] * v_e[0] + v_e[1] * v_e[1] + v_e[2] * v_e[2])
    # Zero angle: Δθ = 2 vec(q_e) / w_e (first order, θ = 2 atan2(s, w) ≈ 2 s / w)
    if sin_half < _SMALL_ANGLE:
        return (2.0 / w_e) * v_e
    # Rotation vector Δθ = θ k̂ = 2 atan2(‖vec(q_e)‖, w_e) vec(q_e) / ‖vec(q_e)‖
    return (2.0 * math.atan2(sin_half, w_e) / sin_half) * v_e


@Compiled
def PoseError(p_desired, quat_desired, p, quat):
    """Pose error X_d − X of (11) as a 6-vector [Δp; Δθ] in world.

    Args:
        p_desired: Desired task-point position in world, 3 [m].
        quat_desired: Desired orientation [w, x, y, z].
        p: Current task-point position in world, 3 [m].
        quat: Current orientation [w, x, y, z].

    Returns:
        [p_d − p; Δθ], 6 [m, rad] (Δθ from ``OrientationError``).
    """
    # Pose error [Δp; Δθ]
    return np.concatenate((p_desired - p, OrientationError(quat_desired, quat)))


@Compiled
def MotionCommand(x_err, xdot_err, xddot_desired, Kp, Kd):
    """Motion command u_motion = Ẍ_d + K_md (Ẋ_d − Ẋ) + K_mp (X_d − X)   (11).

    Args:
        x_err: X_d − X, 6 [m, rad] (from ``PoseError``).
        xdot_err: Ẋ_d − Ẋ, 6 [m/s, rad/s].
        xddot_desired: Ẍ_d, 6 [m/s², rad/s²].
        Kp: K_mp, diagonal, 6 (or scalar) [1/s²].
        Kd: K_md, diagonal, 6 (or scalar) [1/s].

    Returns:
        u_motion, 6 [m/s², rad/s²].
    """
    # Motion command u_motion = Ẍ_d + K_md (Ẋ_d − Ẋ) + K_mp (X_d − X)   (11)
    return xddot_desired + Kd * xdot_err + Kp * x_err


@Compiled
def ForceCommand(F_desired, F_sensor, F_integral, xdot, K_FP, K_FI, K_FV):
    """Active-force command u = K_FP (F_d − F_s) + K_FI ∫(F_d − F_s) − K_FV Ẋ   (12).

    Only the Ω̄ components of the result take effect, through Λ Ω̄ u in (10).

    Args:
        F_desired: F_d, wrench the tool should exert on the environment, 6 [N, N·m].
        F_sensor: F_s, measured wrench exerted on the environment, 6 [N, N·m].
        F_integral: ∫(F_d − F_s) dt, 6 [N·s, N·m·s] (from ``ForceIntegralStep``).
        xdot: Ẋ, task twist [v; ω], 6 [m/s, rad/s].
        K_FP: Proportional force gain, 6 (or scalar) [1/kg, 1/(kg·m²)].
        K_FI: Integral force gain, 6 (or scalar) [1/(kg·s), 1/(kg·m²·s)].
        K_FV: Velocity damping gain, 6 (or scalar) [1/s].

    Returns:
        u_active-force, 6 [m/s², rad/s²].
    """
    # Active-force command u = K_FP (F_d − F_s) + K_FI ∫(F_d − F_s) − K_FV Ẋ   (12)
    return K_FP * (F_desired - F_sensor) + K_FI * F_integral - K_FV * xdot


@Compiled
def Clamp(x, limit):
    """clip(x, −limit, limit) per axis (`limit` scalar or per-axis, ≥ 0)."""
    return np.minimum(np.maximum(x, -limit), limit)


@Compiled
def ForceIntegralStep(F_integral, F_err, dt, limit, in_contact, policy,
                      leak_time_constant=0.1):
    """One step of ∫(F_d − F_s) dt in (12), with anti-windup and a contact-loss policy.

    In contact (forward Euler, clamped per axis):   I[k+1] = clip(I[k] + Δt e[k], −I_max, I_max)
    Out of contact, by ``policy``: INTEGRATE: as in contact;
    RESET: I[k+1] = 0;  FREEZE: I[k+1] = clip(I[k]);  LEAK: I[k+1] = clip(I[k]) e^(−Δt/T_leak).

    Args:
        F_integral: I[k], 6 [N·s, N·m·s].
        F_err: e[k] = F_d − F_s, 6 [N, N·m].
        dt: Δt, sample period of the force loop [s], > 0.
        limit: I_max, per-axis clamp |I| ≤ I_max, 6 or scalar, ≥ 0 [N·s, N·m·s].
        in_contact: Whether the tool is in contact at this sample.
        policy: Behaviour out of contact (a `ContactLossPolicy`).
        leak_time_constant: T_leak for ``ContactLossPolicy.LEAK`` [s], > 0.

    Returns:
        I[k+1], 6.

    Raises:
        ValueError: dt, limit, policy or leak_time_constant is invalid.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError("dt: must be a finite period > 0 [s]")
    if not np.all(np.asarray(limit) >= 0.0):
        raise ValueError("limit: must be ≥ 0 (or +inf) per axis [N·s]")
    if not (ContactLossPolicy.INTEGRATE <= policy <= ContactLossPolicy.LEAK):
        raise ValueError("policy: must be a ContactLossPolicy (integrate, freeze, reset, leak)")
    if in_contact or policy == ContactLossPolicy.INTEGRATE:
        # Forward-Euler integral with anti-windup clamp |I| ≤ I_max
        return Clamp(F_integral + dt * F_err, limit)
    if policy == ContactLossPolicy.RESET:
        # Contact lost, RESET: I = 0
        return np.zeros_like(F_integral)
    if policy == ContactLossPolicy.FREEZE:
        # Contact lost, FREEZE: I held (clamped)
        return Clamp(F_integral, limit)
    if not (math.isfinite(leak_time_constant) and leak_time_constant > 0.0):
        raise ValueError("leak_time_constant: must be a finite time > 0 [s]")
    # Contact lost, LEAK: I decays as e^(−Δt/T_leak)
    return Clamp(F_integral, limit) * math.exp(-dt / leak_time_constant)


@Compiled
def HybridForce(terms, Omega, Omega_bar, u_motion, u_force, F_sensor,
                sensor_feedforward_projected=False):
    """Unified motion/force command F = F_motion + F_active-force   (8), with
    F_motion = Λ Ω u_motion + μ + p   (9) and F_active-force = Λ Ω̄ u_force + F_s   (10).

    The paper feeds the full F_sensor forward (10): with F_contact = F_sensor this cancels
    the contact wrench in (2) on every axis, and the closed loop is the double integrator
    ẍ = Ω u_motion + Ω̄ u_force. Friction or sensor noise on the motion axes is then fed
    forward too. With ``sensor_feedforward_projected=True`` only Ω̄ F_s is fed forward,
    so the motion axes see the contact wrench Ω F_contact as a disturbance rejected by
    (11) instead of sensor noise; the two agree when Ω F_sensor = 0.

    Args:
        terms: Output of ``OpspaceTerms`` (Λ, μ, p).
        Omega: Ω, motion selection, 6×6 (from ``SelectionMatrices``).
        Omega_bar: Ω̄, force selection, 6×6.
        u_motion: From ``MotionCommand``, 6 [m/s², rad/s²].
        u_force: From ``ForceCommand``, 6 [m/s², rad/s²].
        F_sensor: Measured wrench exerted on the environment, world, 6 [N, N·m].
        sensor_feedforward_projected: Feed Ω̄ F_s forward instead of F_s (paper: False).

    Returns:
        F, task wrench command [f; m], 6 [N, N·m].
    """
    # Sensor feedforward: F_s (paper) or Ω̄ F_s
    F_feedforward = Omega_bar @ F_sensor if sensor_feedforward_projected else F_sensor
    # F_motion = Λ̂ Ω u_motion + μ̂ + p̂   (9)
    F_motion = terms.Lambda @ (Omega @ u_motion) + terms.mu + terms.p
    # F_active-force = Λ̂ Ω̄ u_active-force + F_sensor   (10)
    F_active_force = terms.Lambda @ (Omega_bar @ u_force) + F_feedforward
    # F = F_motion + F_active-force   (8)
    return F_motion + F_active_force


@Compiled
def NullSpaceTorque(q, qdot, q_rest, qdot_rest, K_nP, K_nD):
    """Posture torque τ_null = −K_nD (q̇ − q̇_rest) − K_nP (q − q_rest)   (14–15).

    −∇V₀ with V₀ = ½ (q − q_rest)ᵀ K_nP (q − q_rest) (15); a moving posture adds q̇_rest,
    and q̇_rest = 0 gives exactly (14). The PA10 joints turn less than ±π, so q − q_rest is
    not wrapped.

    Args:
        q: Joint positions, n [rad].
        qdot: Joint velocities, n [rad/s].
        q_rest: Preferred posture, n [rad].
        qdot_rest: Posture velocity, n [rad/s].
        K_nP: Posture stiffness, diagonal, n (or scalar) [N·m/rad].
        K_nD: Posture damping, diagonal, n (or scalar) [N·m·s/rad].

    Returns:
        τ_null, n [N·m] (projected by N in ``JointTorque``).
    """
    # ∇V₀ = K_nP (q − q_rest) of V₀ = ½ (q − q_rest)ᵀ K_nP (q − q_rest)   (15)
    grad_V0 = K_nP * (q - q_rest)
    # τ_null = −K_nD (q̇ − q̇_rest) − ∇V₀   (14)
    return -K_nD * (qdot - qdot_rest) - grad_V0


@Compiled
def JointTorque(J, F, N, tau_null, tau_friction, g):
    """Joint torque τ = Jᵀ F + N (τ_null + ĝ) + τ̂_friction   (13, 16).

    N ĝ is the null-space share of gravity that p = J̄ᵀ g in F cannot supply (module
    docstring): Jᵀ p + N ĝ = ĝ, so zero error at rest gives τ = ĝ (+ τ̂_friction), and the
    task acceleration is unchanged since J A⁻¹ N = 0. ``g=np.zeros(n)`` is the paper's (16).

    Args:
        J: Task Jacobian, m×n.
        F: Task wrench command from ``HybridForce`` (includes p), m [N, N·m].
        N: Null-space projector I − Jᵀ J̄ᵀ, n×n (``TaskSpaceTerms.N``).
        tau_null: Posture torque from ``NullSpaceTorque``, n [N·m].
        tau_friction: Friction compensation τ̂_friction, n [N·m].
        g: Gravity torque ĝ(q) used for p, n [N·m].

    Returns:
        τ, n [N·m].
    """
    # Joint torque τ = Jᵀ F + N (τ_null + ĝ) + τ̂_friction   (13, 16)
    return J.T @ F + N @ (tau_null + g) + tau_friction
