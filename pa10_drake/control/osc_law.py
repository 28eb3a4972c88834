"""One tick of the force-based OSC law (paper eqs 8–15), shared by the conventional
controller and the outer loop of the multi-rate controller, compiled (`common/compiled.py`).

    q̂             = θ − τ̂_s⁻¹(ĝ(q̂) + Ĵ(q̂)ᵀ F_s)     link side (deflection compensation)
    X, Ẋ          = p_WE(q), J ṽ                         tool-tip pose and twist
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

All model quantities come from one evaluation of the identified arm's compiled rigid-body
model (`model/rigid_body.py`) and one `OpspaceTerms` per tick (shared between Λ, μ, p, J̄ and
N). Ω, Ω̄ are rebuilt only when the force selection or the task frame changes (`Selection`).
The gains are the `OscGains` record (`common/records.py`): `gains.kp_motion` is the YAML's
`kp_motion`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from pa10_drake.common import rotations
from pa10_drake.common.compiled import Compiled
from pa10_drake.common.records import Layout, Pack, RecordType, Size
from pa10_drake.common.task_reference import TASK_REFERENCE
from pa10_drake.control import opspace
from pa10_drake.control.link_estimate import LinkSideEstimate
from pa10_drake.control.osc_gains import OscGains
from pa10_drake.model import rigid_body
from pa10_drake.model.rigid_body import ModelQuantities

N = 7
# [s] T_leak of the force integral's LEAK policy (`opspace.ForceIntegralStep`'s default)
LEAK_TIME_CONSTANT = 0.1
# The gains' record (one field per `OscGains` field, same names)
OSC_GAINS = RecordType(OscGains)
# The one rotation → quaternion conversion (`common/rotations.py`), compiled
RotationToQuaternion = Compiled(rotations.RotationToQuaternion)



class TaskReferences(NamedTuple):
    """The reference signals one tick reads (fields of the `task_reference` vector,
    `common/task_reference.py`)."""

    pose_desired: np.ndarray  # [p; quat wxyz] (7)
    velocity_desired: np.ndarray  # (6)
    acceleration_desired: np.ndarray  # (6)
    force_desired: np.ndarray  # (6) world
    force_selection: np.ndarray  # (6) 0/1 flags in the task frame
    task_frame: np.ndarray  # (9) R_WT row-major
    null_posture: np.ndarray  # (14) [q_rest; q̇_rest]


class OscTick(NamedTuple):
    """What one tick produces (besides the torque) for the callers."""

    tau: np.ndarray  # τ_OSC (13), no friction compensation
    integral: np.ndarray  # ∫(F_d − F_s) after this tick (6)
    model: ModelQuantities  # at the law's state
    terms: opspace.TaskSpaceTerms
    Omega_bar: np.ndarray  # force selection in world (6×6)
    force_active: bool


@Compiled
def References(task_reference) -> TaskReferences:
    """The fields of a `task_reference` vector a tick reads (views)."""
    r = task_reference
    return TaskReferences(r[TASK_REFERENCE.pose_desired], r[TASK_REFERENCE.velocity_desired],
                          r[TASK_REFERENCE.acceleration_desired], r[TASK_REFERENCE.force_desired],
                          r[TASK_REFERENCE.force_selection], r[TASK_REFERENCE.task_frame],
                          r[TASK_REFERENCE.null_posture])


# Ω, Ω̄ and the flags and task frame they were built from (`Selection`)
SELECTION = Layout("Selection", (("flags", 6), ("task_frame", 9), ("Omega", 36),
                                 ("Omega_bar", 36)))
SELECTION_SIZE = Size(SELECTION)


def StillReference() -> np.ndarray:
    """A `task_reference` vector of a pose at the origin held still (identity orientation and
    task frame, no force axes): the input of the ticks' load at build time."""
    return Pack(TASK_REFERENCE, pose_desired=[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
                task_frame=np.eye(3))


def NewSelection() -> np.ndarray:
    """An empty `SELECTION` (NaN flags: the first `Selection` builds Ω, Ω̄)."""
    return np.full(SELECTION_SIZE, np.nan)


@Compiled
def Selection(memo, flags, task_frame):
    """(Ω, Ω̄) in world for the task-frame flags (`opspace.SelectionMatrices`), rebuilt in
    `memo` (`SELECTION`) only when the flags or the frame change: a pure function's cache."""
    if not (np.all(memo[SELECTION.flags] == flags)
            and np.all(memo[SELECTION.task_frame] == task_frame)):
        if np.any(flags > 0.5):
            Omega, Omega_bar = opspace.SelectionMatrices(
                task_frame.reshape((3, 3)), np.where(flags > 0.5, 1.0, 0.0))
        else:
            Omega, Omega_bar = np.eye(6), np.zeros((6, 6))
        memo[SELECTION.flags], memo[SELECTION.task_frame] = flags, task_frame
        memo[SELECTION.Omega], memo[SELECTION.Omega_bar] = Omega.ravel(), Omega_bar.ravel()
    return memo[SELECTION.Omega].reshape((6, 6)), memo[SELECTION.Omega_bar].reshape((6, 6))


@Compiled
def LawState(chain, x, F_raw, deflection_compensation, curve):
    """The joint state the law acts on: [q̂; ṽ] on the link-side estimate (deflection
    compensation, `link_estimate.LinkSideEstimate` from the encoders' θ and the raw F_s),
    else the measured [q̃; ṽ]."""
    if not deflection_compensation:
        return x
    return np.concatenate((LinkSideEstimate(chain, x[:N], F_raw, curve), x[N:]))


# Why a tick refused its inputs (0: it did not): the port whose value is not finite, or an
# operator's stiffness scale that is not > 0
STATE_NOT_FINITE, WRENCH_NOT_FINITE, SCALE_NOT_POSITIVE = 1, 2, 3


@Compiled
def CheckInputs(x, F_raw, stiffness_scale) -> int:
    """0, or the code of the first bad input (before any model sees it)."""
    if not math.isfinite(x.sum()):
        return STATE_NOT_FINITE
    if not math.isfinite(F_raw.sum()):
        return WRENCH_NOT_FINITE
    if not (stiffness_scale[0] > 0.0 and math.isfinite(stiffness_scale[0])):
        return SCALE_NOT_POSITIVE
    return 0


@Compiled
def Tick(gains, dt, chain, q, v, F_sensor, ref, integral, Omega, Omega_bar,
         stiffness_scale) -> OscTick:
    """One evaluation of eqs (8–15) at the law's state (module docstring); `stiffness_scale`
    s (a float): K_mp ← s K_mp, K_md ← √s K_md."""
    # Model quantities Â, Ĉ, ĝ, J, J̇q̇ and tool-tip pose, once
    mq = rigid_body.Evaluate(chain, q, v)
    # Λ̂, J̄, μ̂, p̂, N from one solve with Â, eqs 3–5, 7 (`opspace.OpspaceTerms`)
    terms = opspace.OpspaceTerms(mq.A, mq.J, mq.C, mq.g, mq.Jdot_v, gains.singular_threshold,
                                 max(gains.singular_damping, 1e-12))
    # Tool-tip twist Ẋ = J q̇
    xdot = mq.J @ v
    # Pose error [p_d − p; orientation error]
    x_err = opspace.PoseError(ref.pose_desired[:3], ref.pose_desired[3:7], mq.p_WE,
                              RotationToQuaternion(mq.R_WE))
    # Operator's stiffness scale: K_mp ← s K_mp, K_md ← √s K_md (ζ kept)
    Kp = stiffness_scale * gains.kp_motion
    Kd = math.sqrt(stiffness_scale) * gains.kd_motion
    # u_motion = Ẍ_d + K_md (Ẋ_d − Ẋ) + K_mp (X_d − X), eq 11 (`opspace.MotionCommand`)
    u_motion = opspace.MotionCommand(x_err, ref.velocity_desired - xdot,
                                     ref.acceleration_desired, Kp, Kd)
    force_active = np.any(ref.force_selection > 0.5)
    u_force = np.zeros(6)
    integral_next = np.zeros(6)
    if force_active:
        # Contact: the sensed wrench along the force axes above the loss threshold
        policy = gains.contact_loss_policy
        in_contact = (policy == opspace.ContactLossPolicy.INTEGRATE
                      or np.linalg.norm(Omega_bar @ F_sensor) > gains.contact_loss_threshold)
        # ∫(F_d − F_s) of eq 12 along the force axes, clamped, by the contact-loss policy
        integral_next = opspace.ForceIntegralStep(
            integral, Omega_bar @ (ref.force_desired - F_sensor), dt,
            limit=gains.force_integral_limit, in_contact=in_contact, policy=policy,
            leak_time_constant=LEAK_TIME_CONSTANT)
        # u_force = K_FP (F_d − F_s) + K_FI ∫(F_d − F_s) − K_FV Ẋ, eq 12 (`ForceCommand`)
        u_force = opspace.ForceCommand(ref.force_desired, F_sensor, integral_next, xdot,
                                       gains.kp_force, gains.ki_force, gains.kv_force)
    # F = F_motion + F_active-force, eqs 8–10 (`opspace.HybridForce`)
    F = opspace.HybridForce(terms, Omega, Omega_bar, u_motion, u_force,
                            F_sensor if gains.sensor_feedforward else np.zeros(6))
    # τ_null = −K_nD (q̇ − q̇_rest) − K_nP (q − q_rest), eqs 14–15 (`NullSpaceTorque`)
    tau_null = opspace.NullSpaceTorque(q, v, ref.null_posture[:N], ref.null_posture[N:],
                                       gains.null_kp, gains.null_kd)
    # τ_OSC = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ), eq 13 (`opspace.JointTorque`)
    tau = opspace.JointTorque(mq.J, F, terms.N, tau_null, np.zeros(N), g=mq.g)
    return OscTick(tau, integral_next, mq, terms, Omega_bar, force_active)


@Compiled
def TrajectoryVelocity(J_bar, Omega_bar, velocity_desired):
    """q̇_traj = J̄ (I − Ω̄) ẋ_d: the trajectory's joint velocity along the motion axes (zero
    while the arm holds or regulates a force, so encoder noise never toggles a friction
    estimate's sign there)."""
    return J_bar @ (velocity_desired - Omega_bar @ velocity_desired)
