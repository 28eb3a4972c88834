"""Second, independent routes to quantities the package computes one way, used by the tests as
oracles (they are not on any hot path, so they live here and not in the package).

- `TaskSpaceInertia`, `DynamicallyConsistentInverse`: Λ and J̄ by a Cholesky factor of A and
  triangular solves, against `opspace.OpspaceTerms`' single LU solve; Λ from Λ⁻¹ by a
  singular value decomposition and the damping law written out here (exact: a linear
  solve), against `opspace`'s eigen-decomposition. Nothing of the package's arithmetic is
  reused, so a comparison with them is one of two routes.
"""

import numpy as np

from pa10_drake.control.opspace import TaskSpaceInertiaConfig

Array = np.ndarray


def _CholeskyFactor(A: Array) -> Array:
    """Lower Cholesky factor L of A = L Lᵀ; ValueError if A is not positive definite."""
    try:
        return np.linalg.cholesky(A)
    except np.linalg.LinAlgError as error:
        raise ValueError(
            "A: joint mass matrix must be symmetric positive definite (Cholesky failed)"
        ) from error


def TaskSpaceInertia(
    A: Array,
    J: Array,
    *,
    singular_threshold: float = TaskSpaceInertiaConfig.singular_threshold,
    damping: float = TaskSpaceInertiaConfig.damping,
) -> Array:
    """Task-space inertia Λ = (J A⁻¹ Jᵀ)⁻¹   (3), bounded near singularities.

    Λ⁻¹ = J A⁻¹ Jᵀ is formed by Cholesky solves (A is never inverted) and inverted exactly
    when κ(Λ⁻¹) ≤ ``singular_threshold``, otherwise by the variable damped inverse of the
    module docstring, which guarantees ‖Λ‖₂ ≤ √((2·damping)⁻² + κ_max²) / σ_max(Λ⁻¹).

    Args:
        A: Joint mass matrix, n×n, symmetric positive definite [kg·m², kg].
        J: Task Jacobian, m×n, rows [linear; angular] [m, 1].
        singular_threshold: κ_max, condition number of Λ⁻¹ at which damping starts [-].
        damping: λ_max / σ_max(Λ⁻¹), damping at an exact singularity [-].

    Returns:
        Λ, m×m, symmetric positive semidefinite [kg, kg·m²].

    Raises:
        ValueError: A is not positive definite, A or J is not finite, or the threshold /
            damping is invalid.
    """
    config = TaskSpaceInertiaConfig(singular_threshold=singular_threshold, damping=damping)
    # Cholesky factor A = L Lᵀ
    L = _CholeskyFactor(A)
    # Y = L⁻¹ Jᵀ
    Y = np.linalg.solve(L, J.T)
    # Inverse task-space inertia Λ⁻¹ = J A⁻¹ Jᵀ = Yᵀ Y   (3)
    Lambda_inv = Y.T @ Y
    # Task-space inertia Λ = (Λ⁻¹)⁻¹, damped near singularities   (3)
    return _BoundedInverse(Lambda_inv, config.singular_threshold, config.damping)


def _BoundedInverse(Lambda_inv: Array, kappa_max: float, damping: float) -> Array:
    """Λ from the symmetric PSD Λ⁻¹ by the policy of opspace's docstring, a second route:
    Λ⁻¹ = U diag(s) Uᵀ by an SVD (s descending); exact below κ_max (a linear solve), else
    Λ = U diag(s / (s² + λ²)) Uᵀ with λ² = (damping·s_max)² (1 − (s_min/ε)²), ε = s_max/κ_max."""
    U, s, _ = np.linalg.svd(Lambda_inv)
    s_max, s_min = s[0], s[-1]
    if s_max <= 0.0:  # no task authority
        return np.zeros_like(Lambda_inv)
    if s_min > 0.0 and s_max / s_min <= kappa_max:
        return np.linalg.solve(Lambda_inv, np.eye(len(s)))
    epsilon = s_max / kappa_max
    lambda_sq = (damping * s_max) ** 2 * (1.0 - (s_min / epsilon) ** 2)
    return (U * (s / (s * s + lambda_sq))) @ U.T


def DynamicallyConsistentInverse(A: Array, J: Array, Lambda: Array) -> Array:
    """Dynamically consistent generalised inverse J̄ = A⁻¹ Jᵀ Λ   (7).

    Args:
        A: Joint mass matrix, n×n, symmetric positive definite.
        J: Task Jacobian, m×n.
        Lambda: Task-space inertia Λ, m×m (from ``TaskSpaceInertia``).

    Returns:
        J̄, n×m. J J̄ = I when Λ is the exact inverse.

    Raises:
        ValueError: A is not positive definite.
    """
    # Cholesky factor A = L Lᵀ
    L = _CholeskyFactor(A)
    # A⁻¹ Jᵀ = L⁻ᵀ (L⁻¹ Jᵀ)
    A_inv_JT = np.linalg.solve(L.T, np.linalg.solve(L, J.T))
    # Dynamically consistent inverse J̄ = A⁻¹ Jᵀ Λ   (7)
    return A_inv_JT @ Lambda
