"""One OSC tick compiled (numba): eqs (3)–(15) of `osc_law.OscLaw.Tick` on the identified
model's raw quantities, and each controller's own end of the tick — the multi-rate outer
loop's eq (20) and held sample (`OuterTick`), the conventional controller's friction
compensation and clamp (`ConventionalTick`). The laws are written out in `opspace`,
`osc_law` and `multirate_law`; this module is their hot path, one call per tick, and the
tests compare it with them to round-off (`tests/test_compiled_ticks.py`). Without numba the
controllers run the NumPy path.

The same maths by another route where NumPy has no cheap call:

- A⁻¹Jᵀ (7) and Â⁻¹ of (20) from one Cholesky factor Â = L Lᵀ (the NumPy path: an LU
  solve each);
- Λ = (Λ⁻¹)⁻¹ from a Cholesky factor of Λ⁻¹ whenever κ(Λ⁻¹) ≤ κ_max is certain from the
  bound κ₂ ≤ ‖Λ⁻¹‖_F ‖Λ‖_F; otherwise Λ⁻¹ = V diag(σ) Vᵀ by cyclic Jacobi rotations and
  the policy of `opspace._DampedSymmetricInverse` (exact inverse below κ_max, damped above).

Inputs are Drake's own arrays (`IdentifiedModel.EvaluateRaw`): Jacobian and bias acceleration
rows [ω; v], the gravity *force* (−ĝ) and the tool-tip pose as a 3×4 [R | p].

Gains `G` (8×7, rows padded): K_mp, K_md, K_FP, K_FI, K_FV, I_max (6 each), K_nP, K_nD (7).
Scalars `S`: see `SCALARS`. A nonzero return is an error code (`ERRORS`): the caller raises
the NumPy path's exception.
"""

from __future__ import annotations

import math

import numpy as np

N = 7
# Rows of the gain matrix G
GAINS = ("kp_motion", "kd_motion", "kp_force", "ki_force", "kv_force", "force_integral_limit",
         "null_kp", "null_kd")
# Entries of the scalar vector S
SCALARS = ("dt", "policy", "loss_threshold", "feedforward", "singular_threshold", "damping",
           "leak_time_constant", "sensor_alpha")
# ContactLossPolicy → code in S
POLICY_CODES = {"integrate": 0, "reset": 1, "freeze": 2, "leak": 3}
# Return codes
OK, STATE_NOT_FINITE, WRENCH_NOT_FINITE, MODEL_NOT_FINITE, NOT_POSITIVE_DEFINITE, \
    BAD_QUAT_DESIRED, BAD_QUAT_CURRENT = range(7)
ERRORS = {
    MODEL_NOT_FINITE: "A, J: J A⁻¹ Jᵀ is not finite; A and J must be finite",
    NOT_POSITIVE_DEFINITE: "A: joint mass matrix must be symmetric positive definite "
                           "(J A⁻¹ Jᵀ has a negative eigenvalue)",
    BAD_QUAT_DESIRED: "quat_desired: must be a finite nonzero quaternion [w, x, y, z]",
    BAD_QUAT_CURRENT: "quat_current: must be a finite nonzero quaternion [w, x, y, z]",
}
# Drake's spatial [ω; v] rows → the project's [v; ω]
_ROWS = (3, 4, 5, 0, 1, 2)
_SMALL_ANGLE = 1e-8  # opspace._SMALL_ANGLE


# ----------------------------------------------------------------------------------------
# Small dense linear algebra (n ≤ 7)


def _Cholesky(A, L):
    """L (lower) with A = L Lᵀ from A's lower triangle; False if A is not positive definite."""
    n = A.shape[0]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        L[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / d
        for i in range(j):
            L[i, j] = 0.0
    return True


def _CholeskySolveVector(L, x):
    """x ← (L Lᵀ)⁻¹ x (forward then back substitution)."""
    n = L.shape[0]
    for i in range(n):
        s = x[i]
        for k in range(i):
            s -= L[i, k] * x[k]
        x[i] = s / L[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= L[k, i] * x[k]
        x[i] = s / L[i, i]


def _CholeskySolveMatrix(L, X):
    """X ← (L Lᵀ)⁻¹ X, column by column (X n×m)."""
    n = L.shape[0]
    for c in range(X.shape[1]):
        for i in range(n):
            s = X[i, c]
            for k in range(i):
                s -= L[i, k] * X[k, c]
            X[i, c] = s / L[i, i]
        for i in range(n - 1, -1, -1):
            s = X[i, c]
            for k in range(i + 1, n):
                s -= L[k, i] * X[k, c]
            X[i, c] = s / L[i, i]


def _JacobiEigen(M, w, V):
    """M = V diag(w) Vᵀ for a symmetric M (cyclic Jacobi; M is overwritten), w ascending."""
    n = M.shape[0]
    for i in range(n):
        for j in range(n):
            V[i, j] = 1.0 if i == j else 0.0
    for _ in range(50):
        off = 0.0
        scale = 0.0
        for i in range(n):
            scale += M[i, i] * M[i, i]
            for j in range(i + 1, n):
                off += M[i, j] * M[i, j]
        # off-diagonal norm below 1e-15 of the diagonal's: converged to round-off
        if off <= 1e-30 * scale or off == 0.0:
            break
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = M[p, q]
                if apq == 0.0:
                    continue
                theta = (M[q, q] - M[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(theta) + math.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / math.sqrt(t * t + 1.0)
                s = t * c
                for k in range(n):  # columns p, q
                    mkp, mkq = M[k, p], M[k, q]
                    M[k, p] = c * mkp - s * mkq
                    M[k, q] = s * mkp + c * mkq
                for k in range(n):  # rows p, q
                    mpk, mqk = M[p, k], M[q, k]
                    M[p, k] = c * mpk - s * mqk
                    M[q, k] = s * mpk + c * mqk
                M[p, q] = M[q, p] = 0.0
                for k in range(n):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p] = c * vkp - s * vkq
                    V[k, q] = s * vkp + c * vkq
    for i in range(n):
        w[i] = M[i, i]
    # ascending order (insertion sort of eigenpairs)
    for i in range(1, n):
        j = i
        while j > 0 and w[j - 1] > w[j]:
            w[j - 1], w[j] = w[j], w[j - 1]
            for k in range(n):
                V[k, j - 1], V[k, j] = V[k, j], V[k, j - 1]
            j -= 1


def _TaskInertia(Lambda_inv, threshold, damping, Lambda):
    """Λ from the symmetric PSD Λ⁻¹ (3), the policy of `opspace._DampedSymmetricInverse`;
    returns an error code."""
    m = Lambda_inv.shape[0]
    total = 0.0
    for i in range(m):
        for j in range(m):
            total += Lambda_inv[i, j]
    if not math.isfinite(total):
        return MODEL_NOT_FINITE
    # Fast route: Λ = (R Rᵀ)⁻¹ when κ₂ ≤ ‖Λ⁻¹‖_F ‖Λ‖_F ≤ κ_max
    R = np.zeros((m, m))
    if _Cholesky(Lambda_inv, R):
        for i in range(m):
            for j in range(m):
                Lambda[i, j] = 1.0 if i == j else 0.0
        _CholeskySolveMatrix(R, Lambda)
        a = 0.0
        b = 0.0
        for i in range(m):
            for j in range(m):
                a += Lambda_inv[i, j] * Lambda_inv[i, j]
                b += Lambda[i, j] * Lambda[i, j]
        if math.sqrt(a) * math.sqrt(b) <= threshold:
            return OK
    # Eigen-decomposition Λ⁻¹ = V diag(σ) Vᵀ, σ ascending
    M = Lambda_inv.copy()
    sigma = np.zeros(m)
    V = np.zeros((m, m))
    _JacobiEigen(M, sigma, V)
    sigma_min, sigma_max = sigma[0], sigma[m - 1]
    # An indefinite A shows as a clearly negative eigenvalue of J A⁻¹ Jᵀ
    if sigma_min < -1e-9 * max(abs(sigma_max), 1e-300):
        return NOT_POSITIVE_DEFINITE
    # No task authority at all (J = 0): Λ = 0
    if sigma_max <= 0.0:
        Lambda[:, :] = 0.0
        return OK
    condition_number = sigma_max / sigma_min if sigma_min > 0.0 else np.inf
    d = np.zeros(m)
    if condition_number <= threshold:
        # Well conditioned: exact inverse Λ = V diag(1/σ) Vᵀ
        for k in range(m):
            d[k] = 1.0 / sigma[k]
    else:
        # Damping onset ε = σ_max / κ_max; λ² = λ_max² (1 − (σ_min/ε)²), λ_max = damping·σ_max
        epsilon = sigma_max / threshold
        r = max(sigma_min, 0.0) / epsilon
        lambda_sq = (damping * sigma_max) ** 2 * (1.0 - r * r)
        # Damped inverse Λ = V diag(σ / (σ² + λ²)) Vᵀ
        for k in range(m):
            s = max(sigma[k], 0.0)
            d[k] = s / (s * s + lambda_sq)
    for i in range(m):
        for j in range(m):
            acc = 0.0
            for k in range(m):
                acc += V[i, k] * d[k] * V[j, k]
            Lambda[i, j] = acc
    return OK


# ----------------------------------------------------------------------------------------
# The pose error (`rotations.RotationToQuaternion`, `opspace.OrientationError`)


def _Quaternion(X, quat):
    """Unit quaternion [w, x, y, z] of R = X[:, :3] (Shepperd's method, as the NumPy one)."""
    tr = X[0, 0] + X[1, 1] + X[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        quat[0] = 0.25 * s
        quat[1] = (X[2, 1] - X[1, 2]) / s
        quat[2] = (X[0, 2] - X[2, 0]) / s
        quat[3] = (X[1, 0] - X[0, 1]) / s
        return
    i = 0
    if X[1, 1] > X[i, i]:
        i = 1
    if X[2, 2] > X[i, i]:
        i = 2
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + X[i, i] - X[j, j] - X[k, k])
    quat[0] = (X[k, j] - X[j, k]) / s
    quat[1 + i] = 0.25 * s
    quat[1 + j] = (X[j, i] + X[i, j]) / s
    quat[1 + k] = (X[k, i] + X[i, k]) / s


def _OrientationError(qd, qc, out):
    """Rotation vector of q_d ⊗ q⁻¹ into out[3:6]; an error code for a bad quaternion."""
    nd = math.sqrt(qd[0] * qd[0] + qd[1] * qd[1] + qd[2] * qd[2] + qd[3] * qd[3])
    if not (math.isfinite(nd) and nd > 0.0):
        return BAD_QUAT_DESIRED
    nc = math.sqrt(qc[0] * qc[0] + qc[1] * qc[1] + qc[2] * qc[2] + qc[3] * qc[3])
    if not (math.isfinite(nc) and nc > 0.0):
        return BAD_QUAT_CURRENT
    w_d, x_d, y_d, z_d = qd[0] / nd, qd[1] / nd, qd[2] / nd, qd[3] / nd
    w, x, y, z = qc[0] / nc, qc[1] / nc, qc[2] / nc, qc[3] / nc
    # w_e = w_d w + v_d·v;  vec(q_e) = w v_d − w_d v − v_d × v
    w_e = w_d * w + x_d * x + y_d * y + z_d * z
    e0 = w * x_d - w_d * x - (y_d * z - z_d * y)
    e1 = w * y_d - w_d * y - (z_d * x - x_d * z)
    e2 = w * z_d - w_d * z - (x_d * y - y_d * x)
    if w_e < 0.0:
        w_e, e0, e1, e2 = -w_e, -e0, -e1, -e2
    sin_half = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if sin_half < _SMALL_ANGLE:
        k = 2.0 / w_e
    else:
        k = 2.0 * math.atan2(sin_half, w_e) / sin_half
    out[3], out[4], out[5] = k * e0, k * e1, k * e2
    return OK


# ----------------------------------------------------------------------------------------
# The law


def _Osc(A, C, tau_g, J_wv, Ab, X, q, v, F_s, pose_d, vel_d, acc_d, F_d, flags, null,
         Omega, Omega_bar, integral, G, S, tau, integral_next, J, J_bar, L, g):
    """τ_OSC (8–15) into `tau` and ∫(F_d − F_s) into `integral_next`; fills J ([v; ω]),
    J̄, the Cholesky factor L of Â and ĝ for the caller. Returns (code, force active)."""
    m = 6
    # Model quantities in the project's conventions: J = [J_v; J_ω], J̇q̇, ĝ = −(gravity force)
    Jdot_v = np.empty(m)
    for r in range(m):
        for c in range(N):
            J[r, c] = J_wv[_ROWS[r], c]
        Jdot_v[r] = Ab[_ROWS[r]]
    for i in range(N):
        g[i] = -tau_g[i]
    # A⁻¹ Jᵀ from the Cholesky factor Â = L Lᵀ
    total = 0.0
    for i in range(N):
        for j in range(N):
            total += A[i, j]
        for r in range(m):
            total += J[r, i]
    if not math.isfinite(total):
        return MODEL_NOT_FINITE, False
    if not _Cholesky(A, L):
        return NOT_POSITIVE_DEFINITE, False
    A_inv_JT = np.empty((N, m))
    for i in range(N):
        for r in range(m):
            A_inv_JT[i, r] = J[r, i]
    _CholeskySolveMatrix(L, A_inv_JT)
    # Inverse task-space inertia Λ⁻¹ = J A⁻¹ Jᵀ, symmetrised   (3)
    P = np.empty((m, m))
    for r in range(m):
        for c in range(m):
            acc = 0.0
            for k in range(N):
                acc += J[r, k] * A_inv_JT[k, c]
            P[r, c] = acc
    Lambda_inv = np.empty((m, m))
    for r in range(m):
        for c in range(m):
            Lambda_inv[r, c] = 0.5 * (P[r, c] + P[c, r])
    # Task-space inertia Λ, damped near singularities   (3)
    Lambda = np.empty((m, m))
    code = _TaskInertia(Lambda_inv, S[4], S[5], Lambda)
    if code != OK:
        return code, False
    # Dynamically consistent inverse J̄ = A⁻¹ Jᵀ Λ   (7)
    for i in range(N):
        for c in range(m):
            acc = 0.0
            for k in range(m):
                acc += A_inv_JT[i, k] * Lambda[k, c]
            J_bar[i, c] = acc
    # μ = J̄ᵀ C − Λ J̇ q̇ (4);  p = J̄ᵀ ĝ (5);  Ẋ = J q̇
    mu = np.empty(m)
    p = np.empty(m)
    xdot = np.empty(m)
    for r in range(m):
        a = 0.0
        b = 0.0
        for i in range(N):
            a += J_bar[i, r] * C[i]
            b += J_bar[i, r] * g[i]
        lj = 0.0
        for k in range(m):
            lj += Lambda[r, k] * Jdot_v[k]
        mu[r] = a - lj
        p[r] = b
        acc = 0.0
        for i in range(N):
            acc += J[r, i] * v[i]
        xdot[r] = acc
    # Pose error [p_d − p; orientation error]
    x_err = np.empty(m)
    for r in range(3):
        x_err[r] = pose_d[r] - X[r, 3]
    quat = np.zeros(4)
    _Quaternion(X, quat)
    code = _OrientationError(pose_d[3:7], quat, x_err)
    if code != OK:
        return code, False
    # u_motion = Ẍ_d + K_md (Ẋ_d − Ẋ) + K_mp (X_d − X)   (11)
    u_motion = np.empty(m)
    for r in range(m):
        u_motion[r] = acc_d[r] + G[1, r] * (vel_d[r] - xdot[r]) + G[0, r] * x_err[r]
    force_active = False
    for r in range(m):
        if flags[r] > 0.5:
            force_active = True
    u_force = np.zeros(m)
    F_ff = np.zeros(m)
    for r in range(m):
        integral_next[r] = 0.0
    if force_active:
        # u_force = K_FP (F_d − F_s) + K_FI ∫(F_d − F_s) − K_FV Ẋ   (12)
        dt = S[0]
        policy = int(S[1])
        F_err = np.empty(m)
        OF = 0.0
        for r in range(m):
            a = 0.0
            b = 0.0
            for c in range(m):
                a += Omega_bar[r, c] * (F_d[c] - F_s[c])
                b += Omega_bar[r, c] * F_s[c]
            F_err[r] = a
            OF += b * b
        in_contact = policy == 0 or math.sqrt(OF) > S[2]
        for r in range(m):
            lim = G[5, r]
            if in_contact:
                value = integral[r] + dt * F_err[r]
            elif policy == 1:
                value = 0.0
            else:
                value = integral[r]
            value = min(max(value, -lim), lim)
            if not in_contact and policy == 3:
                value = value * math.exp(-dt / S[6])
            integral_next[r] = value
        for r in range(m):
            u_force[r] = (G[2, r] * (F_d[r] - F_s[r]) + G[3, r] * integral_next[r]
                          - G[4, r] * xdot[r])
    if S[3] > 0.5:
        for r in range(m):
            F_ff[r] = F_s[r]
    # F = Λ̂ Ω u_motion + μ̂ + p̂ (9)  +  Λ̂ Ω̄ u_force + F_s (10)   = (8)
    Ou = np.empty(m)
    Obu = np.empty(m)
    for r in range(m):
        a = 0.0
        b = 0.0
        for c in range(m):
            a += Omega[r, c] * u_motion[c]
            b += Omega_bar[r, c] * u_force[c]
        Ou[r] = a
        Obu[r] = b
    F = np.empty(m)
    for r in range(m):
        a = 0.0
        b = 0.0
        for c in range(m):
            a += Lambda[r, c] * Ou[c]
            b += Lambda[r, c] * Obu[c]
        F[r] = (a + mu[r] + p[r]) + (b + F_ff[r])
    # τ_null + ĝ with τ_null = −K_nD (q̇ − q̇_rest) − K_nP (q − q_rest)   (14–15)
    tn = np.empty(N)
    for i in range(N):
        tn[i] = (-G[7, i] * (v[i] - null[N + i]) - G[6, i] * (q[i] - null[i])) + g[i]
    # τ_OSC = Jᵀ F + N (τ_null + ĝ),  N = I − Jᵀ J̄ᵀ   (13)
    Nmat = np.empty((N, N))
    for i in range(N):
        for j in range(N):
            acc = 0.0
            for r in range(m):
                acc += J[r, i] * J_bar[j, r]
            Nmat[i, j] = (1.0 if i == j else 0.0) - acc
    for i in range(N):
        a = 0.0
        b = 0.0
        for r in range(m):
            a += J[r, i] * F[r]
        for j in range(N):
            b += Nmat[i, j] * tn[j]
        tau[i] = a + b
    return OK, force_active


def _TrajectoryVelocity(J_bar, Omega_bar, vel_d, out):
    """out = J̄ (ẋ_d − Ω̄ ẋ_d), the joint velocity of the trajectory's motion axes."""
    w = np.empty(6)
    for r in range(6):
        acc = 0.0
        for c in range(6):
            acc += Omega_bar[r, c] * vel_d[c]
        w[r] = vel_d[r] - acc
    for i in range(N):
        acc = 0.0
        for r in range(6):
            acc += J_bar[i, r] * w[r]
        out[i] = acc


def _Finite(x):
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i]
    return math.isfinite(s)


def OuterTick(A, C, tau_g, J_wv, Ab, X, x, F_raw, pose_d, vel_d, acc_d, F_d, flags, null,
              Omega, Omega_bar, G, S, t, private, sample):
    """The outer loop's tick (`multirate_osc.OuterOsc`): F_s = α F_s,prev + (1 − α) F_raw,
    τ_OSC (8–15), q̈ = Â⁻¹(τ_OSC − Ĉ − Ĝ − Jᵀ F_s) (20) and the held sample
    (`multirate_osc.SAMPLE`), in place on `private` [∫ (6); F_s (6)] and `sample`."""
    if not _Finite(x):
        return STATE_NOT_FINITE
    if not _Finite(F_raw):
        return WRENCH_NOT_FINITE
    alpha = S[7]
    F_s = np.empty(6)
    for r in range(6):
        F_s[r] = alpha * private[6 + r] + (1.0 - alpha) * F_raw[r]
    q = x[:N]
    v = x[N:]
    tau = np.empty(N)
    integral = np.empty(6)
    J = np.empty((6, N))
    J_bar = np.empty((N, 6))
    L = np.zeros((N, N))
    g = np.empty(N)
    code, force_active = _Osc(A, C, tau_g, J_wv, Ab, X, q, v, F_s, pose_d, vel_d, acc_d,
                              F_d, flags, null, Omega, Omega_bar, private[:6], G, S, tau,
                              integral, J, J_bar, L, g)
    if code != OK:
        return code
    # q̈ = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_s)   (20), with the sample's bias and sensor torque
    qdd = np.empty(N)
    bias = np.empty(N)
    JTF = np.empty(N)
    for i in range(N):
        bias[i] = C[i] + g[i]
        acc = 0.0
        for r in range(6):
            acc += J[r, i] * F_s[r]
        JTF[i] = acc
        qdd[i] = tau[i] - bias[i] - acc
    _CholeskySolveVector(L, qdd)
    for r in range(6):
        private[r] = integral[r]
        private[6 + r] = F_s[r]
    # The sample: [sampled; t_k; q̇; q̈; Â; Ĉ + Ĝ; Jᵀ F_s; J; P_f; force active]
    sample[0] = 1.0
    sample[1] = t
    k = 2
    for i in range(N):
        sample[k + i] = v[i]
        sample[k + N + i] = qdd[i]
    k += 2 * N
    for i in range(N):
        for j in range(N):
            sample[k + N * i + j] = A[i, j]
    k += N * N
    for i in range(N):
        sample[k + i] = bias[i]
        sample[k + N + i] = JTF[i]
    k += 2 * N
    for r in range(6):
        for j in range(N):
            sample[k + N * r + j] = J[r, j]
    k += 6 * N
    # Joint-velocity component along the force axes P_f = J̄ Ω̄ J (zero without force axes)
    if force_active:
        JbO = np.empty((N, 6))
        for i in range(N):
            for c in range(6):
                acc = 0.0
                for r in range(6):
                    acc += J_bar[i, r] * Omega_bar[r, c]
                JbO[i, c] = acc
        for i in range(N):
            for j in range(N):
                acc = 0.0
                for c in range(6):
                    acc += JbO[i, c] * J[c, j]
                sample[k + N * i + j] = acc
    else:
        for i in range(N * N):
            sample[k + i] = 0.0
    k += N * N
    sample[k] = 1.0 if force_active else 0.0
    k += 1
    # q̇_traj = J̄ (I − Ω̄) ẋ_d: the trajectory's joint velocity along the motion axes
    _TrajectoryVelocity(J_bar, Omega_bar, vel_d, sample[k:k + N])
    return OK


def ConventionalTick(A, C, tau_g, J_wv, Ab, X, x, v_law, F_raw, pose_d, vel_d, acc_d, F_d,
                     flags, null, Omega, Omega_bar, G, S, friction, friction_at_trajectory,
                     tau_max, state):
    """The conventional OSC's tick (`osc.OperationalSpaceController`), in place on its state
    [∫ (6); F_s (6); τ (7); v_law (7)]: F_s low-passed, τ_OSC (8–15) at (q̃, v_law),
    + τ̂_f (16) when `friction` has rows (F̂c, σ̂2, [w, …]) — at ṽ, or with
    `friction_at_trajectory` at q̇_traj = J̄ (I − Ω̄) ẋ_d — clamped to ±τ_max."""
    if not _Finite(x):
        return STATE_NOT_FINITE
    if not _Finite(F_raw):
        return WRENCH_NOT_FINITE
    alpha = S[7]
    F_s = np.empty(6)
    for r in range(6):
        F_s[r] = alpha * state[6 + r] + (1.0 - alpha) * F_raw[r]
    tau = np.empty(N)
    integral = np.empty(6)
    J = np.empty((6, N))
    J_bar = np.empty((N, 6))
    L = np.zeros((N, N))
    g = np.empty(N)
    code, _ = _Osc(A, C, tau_g, J_wv, Ab, X, x[:N], v_law, F_s, pose_d, vel_d, acc_d, F_d,
                   flags, null, Omega, Omega_bar, state[:6], G, S, tau, integral, J, J_bar,
                   L, g)
    if code != OK:
        return code
    use_friction = friction.shape[0] > 0
    v_f = np.empty(N)
    if use_friction and friction_at_trajectory:
        _TrajectoryVelocity(J_bar, Omega_bar, vel_d, v_f)
    else:
        for i in range(N):
            v_f[i] = x[N + i]
    for i in range(N):
        value = tau[i]
        if use_friction:
            # τ̂_f = F̂c tanh(v_f/w) + σ̂2 v_f   (16)
            value = value + (friction[0, i] * math.tanh(v_f[i] / friction[2, 0])
                             + friction[1, i] * v_f[i])
        state[12 + i] = min(max(value, -tau_max[i]), tau_max[i])
        state[19 + i] = v_law[i]
    for r in range(6):
        state[r] = integral[r]
        state[6 + r] = F_s[r]
    return OK


try:  # the compiled kernels; the controllers run their NumPy path without numba
    import numba

    _Cholesky = numba.njit(cache=True)(_Cholesky)
    _CholeskySolveVector = numba.njit(cache=True)(_CholeskySolveVector)
    _CholeskySolveMatrix = numba.njit(cache=True)(_CholeskySolveMatrix)
    _JacobiEigen = numba.njit(cache=True)(_JacobiEigen)
    _TaskInertia = numba.njit(cache=True)(_TaskInertia)
    _Quaternion = numba.njit(cache=True)(_Quaternion)
    _OrientationError = numba.njit(cache=True)(_OrientationError)
    _Osc = numba.njit(cache=True)(_Osc)
    _Finite = numba.njit(cache=True)(_Finite)
    _TrajectoryVelocity = numba.njit(cache=True)(_TrajectoryVelocity)
    CompiledOuterTick = numba.njit(cache=True)(OuterTick)
    CompiledConventionalTick = numba.njit(cache=True)(ConventionalTick)
except ImportError:  # pragma: no cover - numba is a dependency; this is the safety net
    CompiledOuterTick = CompiledConventionalTick = None
