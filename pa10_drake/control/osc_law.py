"""One tick of the force-based OSC law (paper eqs 8–15), shared by the conventional
controller and the outer loop of the multi-rate controller.

    X, Ẋ          = p_WE(q̃), J ṽ                         tool-tip pose and twist
    u_motion       = Ẍ_d + K_md (Ẋ_d − Ẋ) + K_mp (X_d − X)                       (11)
    u_force        = K_FP (F_d − F_s) + K_FI ∫(F_d − F_s) − K_FV Ẋ               (12)
    F_motion       = Λ̂ Ω u_motion + μ̂ + p̂                                          (9)
    F_active-force = Λ̂ Ω̄ u_force + F_s                                              (10)
    F              = F_motion + F_active-force                                       (8)
    τ_OSC          = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ)                              (13)
    τ_null         = −K_nD (q̇ − q̇_rest) − K_nP (q − q_rest)                     (14–15)

An operator's stiffness scale s (the live slider, `viewing/live_controls.py`; 1 in every
scenario) scales the motion stiffness and keeps its damping ratio ζ = K_md / (2 √K_mp):

    K_mp ← s K_mp,   K_md ← √s K_md

All model quantities come from one `IdentifiedModel.Evaluate` and one `OpspaceTerms` per
tick (shared between Λ, μ, p, J̄ and N). Ω, Ω̄ are rebuilt only when the force selection or
the task frame changes. Pure NumPy apart from the model call; no Drake objects allocated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pa10_drake.common.rotations import RotationToQuaternion
from pa10_drake.control import opspace, osc_kernel
from pa10_drake.control.osc_gains import OscGains
from pa10_drake.model.identified_model import IdentifiedModel, ModelQuantities

N = 7
# [s] T_leak of the force integral's LEAK policy (`opspace.ForceIntegralStep`'s default)
LEAK_TIME_CONSTANT = 0.1


@dataclass
class TaskReferences:
    """The reference signals one tick reads (port names of `TaskReferenceSource`)."""

    pose_desired: np.ndarray  # [p; quat wxyz] (7)
    velocity_desired: np.ndarray  # (6)
    acceleration_desired: np.ndarray  # (6)
    force_desired: np.ndarray  # (6) world
    force_selection: np.ndarray  # (6) 0/1 flags in the task frame
    task_frame: np.ndarray  # (9) R_WT row-major
    null_posture: np.ndarray  # (14) [q_rest; q̇_rest]


@dataclass
class OscTick:
    """What one tick produces (besides the torque) for the callers."""

    tau: np.ndarray  # τ_OSC (13), no friction compensation
    integral: np.ndarray  # ∫(F_d − F_s) after this tick (6)
    model: ModelQuantities
    terms: opspace.TaskSpaceTerms
    Omega_bar: np.ndarray  # force selection in world (6×6)
    force_active: bool


class OscLaw:
    """Holds the constant gains and the selection cache of the OSC law."""

    def __init__(self, gains: OscGains, model: IdentifiedModel, period: float):
        self._model = model
        self._dt = period
        self._Kp = np.asarray(gains.kp_motion, float)
        self._Kd = np.asarray(gains.kd_motion, float)
        self._KFP = np.asarray(gains.kp_force, float)
        self._KFI = np.asarray(gains.ki_force, float)
        self._KFV = np.asarray(gains.kv_force, float)
        self._I_max = np.asarray(gains.force_integral_limit, float)
        self._KnP = np.asarray(gains.null_kp, float)
        self._KnD = np.asarray(gains.null_kd, float)
        self._policy = opspace.ContactLossPolicy(gains.contact_loss_policy)
        self._always_integrate = self._policy is opspace.ContactLossPolicy.INTEGRATE
        self._loss_threshold = gains.contact_loss_threshold
        self._feedforward = gains.sensor_feedforward
        self._inertia_config = opspace.TaskSpaceInertiaConfig(
            singular_threshold=gains.singular_threshold,
            damping=max(gains.singular_damping, 1e-12),
        )
        self._selection_key = None
        self._zero6 = np.zeros(6)
        self._zero7 = np.zeros(N)
        self._zero6.flags.writeable = self._zero7.flags.writeable = False  # shared constants
        self._Omega = np.eye(6)
        self._Omega_bar = np.zeros((6, 6))

    def KernelArrays(self, sensor_alpha: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(G, S): this law's gains and scalars as `osc_kernel` reads them (`GAINS`,
        `SCALARS`); `sensor_alpha` is the caller's low-pass on F_s (0: none)."""
        G = np.zeros((len(osc_kernel.GAINS), N))
        for row, gains in enumerate((self._Kp, self._Kd, self._KFP, self._KFI, self._KFV,
                                     self._I_max, self._KnP, self._KnD)):
            size = 6 if row < 6 else N
            G[row, :size] = np.broadcast_to(gains, (size,))
        scalars = {
            "dt": self._dt, "policy": osc_kernel.POLICY_CODES[self._policy.value],
            "loss_threshold": self._loss_threshold, "feedforward": float(self._feedforward),
            "singular_threshold": self._inertia_config.singular_threshold,
            "damping": self._inertia_config.damping,
            "leak_time_constant": LEAK_TIME_CONSTANT, "sensor_alpha": sensor_alpha,
        }
        return G, np.array([scalars[name] for name in osc_kernel.SCALARS], dtype=float)

    def Selection(self, flags: np.ndarray, task_frame: np.ndarray):
        """(Ω, Ω̄) in world, cached while the flags and task frame stay the same."""
        key = (flags.tobytes(), task_frame.tobytes())
        if key != self._selection_key:
            if np.any(flags > 0.5):
                self._Omega, self._Omega_bar = opspace.SelectionMatrices(
                    task_frame.reshape(3, 3), np.where(flags > 0.5, 1.0, 0.0)
                )
            else:
                self._Omega, self._Omega_bar = np.eye(6), np.zeros((6, 6))
            self._selection_key = key
        return self._Omega, self._Omega_bar

    def Tick(self, q, v, F_sensor, ref: TaskReferences, integral,
             stiffness_scale: float = 1.0) -> OscTick:
        """One evaluation of eqs (8–15) at the measured state (module docstring);
        `stiffness_scale` s: K_mp ← s K_mp, K_md ← √s K_md."""
        # Model quantities Â, Ĉ, ĝ, J, J̇q̇ and tool-tip pose, once
        mq = self._model.Evaluate(q, v)
        # Λ̂, J̄, μ̂, p̂, N from one Cholesky of Â   (3–5, 7)
        terms = opspace.OpspaceTerms(mq.A, mq.J, mq.C, mq.g, mq.Jdot_v,
                                     config=self._inertia_config)
        # Tool-tip twist Ẋ = J q̇
        xdot = mq.J @ v
        # Pose error [p_d − p; orientation error]
        x_err = opspace.PoseError(ref.pose_desired[:3], ref.pose_desired[3:7], mq.p_WE,
                                  RotationToQuaternion(mq.R_WE))
        # Operator's stiffness scale: K_mp ← s K_mp, K_md ← √s K_md (ζ kept)
        Kp, Kd = (self._Kp, self._Kd) if stiffness_scale == 1.0 else \
            (stiffness_scale * self._Kp, np.sqrt(stiffness_scale) * self._Kd)
        # u_motion = Ẍ_d + K_md (Ẋ_d − Ẋ) + K_mp (X_d − X)   (11)
        u_motion = opspace.MotionCommand(x_err, ref.velocity_desired - xdot,
                                         ref.acceleration_desired, Kp, Kd)
        # Selection Ω, Ω̄ in world from the task-frame flags
        Omega, Omega_bar = self.Selection(ref.force_selection, ref.task_frame)
        force_active = bool((ref.force_selection > 0.5).any())
        if force_active:
            # u_force = K_FP (F_d − F_s) + K_FI ∫(F_d − F_s) − K_FV Ẋ   (12)
            F_err = Omega_bar @ (ref.force_desired - F_sensor)
            in_contact = self._always_integrate or (
                float(np.linalg.norm(Omega_bar @ F_sensor)) > self._loss_threshold)
            integral = opspace.ForceIntegralStep(integral, F_err, self._dt, limit=self._I_max,
                                                 in_contact=in_contact, policy=self._policy,
                                                 leak_time_constant=LEAK_TIME_CONSTANT)
            u_force = opspace.ForceCommand(ref.force_desired, F_sensor, integral, xdot,
                                           self._KFP, self._KFI, self._KFV)
        else:
            integral = u_force = self._zero6  # read-only below; copied into the state
        # F = F_motion + F_active-force: (9) + (10) = (8)
        F = opspace.HybridForce(terms, Omega, Omega_bar, u_motion, u_force,
                                F_sensor if self._feedforward else self._zero6)
        # τ_null = −K_nD (q̇ − q̇_rest) − K_nP (q − q_rest)   (14–15)
        tau_null = opspace.NullSpaceTorque(q, v, ref.null_posture[:N], ref.null_posture[N:],
                                           self._KnP, self._KnD)
        # τ_OSC = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ)   (13)
        tau = opspace.JointTorque(mq.J, F, terms.N, tau_null, self._zero7, g=mq.g)
        return OscTick(tau, integral, mq, terms, Omega_bar, force_active)
