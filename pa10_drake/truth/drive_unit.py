"""The PA10's drive units: amplifier, motor, motor-side friction, harmonic-drive spring and
motor encoder of all 7 joints, as one system stepped with the plant (docs/truth.md).

Per joint, in link units (θ = motor angle / ρ, torques × ρ), after the command delay line:

    τ_a'  = (k_t sat(τ_c) − τ_a) / τ_amp                    amplifier current loop, 1st order
    J_m θ̈ = τ_a − τ_t − τ_f                                motor + wave generator
    τ_t   = τ_s(θ − q) + d (θ̇ − q̇)                         harmonic drive: three-segment spring
                                                            τ_s (K1 to T1, K2 to T2, K3 beyond)
                                                            and structural damping d
    τ_f   = LuGre(θ̇, θ; t, |τ_t|)                          friction at the motor side
                                                            (`friction.py`: Stribeck, asymmetry,
                                                            ripple, load dependence, warm-up)
    link:  A(q) q̈ + … = τ_t                               (the MultibodyPlant)
    encoder: θ̃ = res·round(θ/res), ṽ = low-pass of the backward difference

`MakeRobot` takes the reflected rotor inertia J_m = ρ² I_r out of the plant (it lives here),
feeds τ_t to the plant's applied generalized force and the encoders read θ.

Integration (one update per plant step h; the plant steps first, so the update at t_k sees
the link already at t_{k+1}, x⁺ = (q⁺, q̇⁺)): symplectic Euler for motor and link together.
Both are kicked by the same spring torque S_k = τ_s(θ_k − q_k), evaluated at the pair of
angles both had at t_k — the link in the plant's step t_k → t_{k+1}, the motor in this
update — so the scheme neither damps nor excites the drive's modes (stable for
√(K(1/J_m + 1/J_l)) h < 2); the dampers and the bristle are implicit:

1. amplifier, exact for a held command: τ_a⁺ = β τ_a + (1 − β) k_t sat(τ_c), β = e^(−2π f h);
2. motor: with D (below), the viscous term σ2 W_v(t) and the bristle — a spring-damper
   towards its anchor (w, ẇ), clamped at ±L as SAP does for the rigid truth:

       θ̇⁺ (J + h D + h σ2) = J θ̇ + h [τ_a⁺ − S_k + D q̇⁺ − b⁺]
       b⁺ = σ0 (θ + h θ̇⁺ − w) + σ1(θ̇) (θ̇⁺ − ẇ)   (solved jointly), or ±L when |b⁺| > L

   θ⁺ = θ + h θ̇⁺; the bristle's new anchor from the exact exponential plastic flow
   (`friction.LuGreAnchorStep`) at the level g(θ̇⁺, θ⁺, t⁺, |τ_t|);
3. S_{k+1} = τ_s(θ⁺ − q⁺), both at t_{k+1}; the plant's next step gets
   τ_out = S_{k+1} + D θ̇⁺, the plant carrying joint damping D (implicit in the plant), so
   that the link sees S_{k+1} + D (θ̇⁺ − q̇⁺⁺). D = d + h k_ref: the structural damper d, and
   k_ref = 0 on every joint whose two-mass mode is resolved, √(K3/J_l) h < `EXPLICIT_LIMIT`
   (`ImplicitLinkStiffness`); k_ref = K3 on the others — the wrist roll's ≈ 590 Hz mode,
   above the 1 kHz Nyquist rate of a 5e-4 s step —, where h k_ref (θ̇⁺ − q̇) stands for the
   spring's change over the step (linearly implicit: the mode a 5e-4 s step cannot resolve
   is damped instead of unstable). The transmission torque (logs, load dependence) is
   τ_t = S_{k+1} + d (θ̇⁺ − q̇⁺).

The system stepping them is `plant_rate.PlantRateTruth` (its ports there), which samples the
wrist F/T sensor in the same update; `DriveUnitsModel` here holds their parameters, their
initial state and one step (the compiled `drive_kernel.DriveStep`, or `StepNumPy`).
"""

from __future__ import annotations

import math

import numpy as np

from pa10_drake.common.filters import LowPassCoefficient
from pa10_drake.common.spring_curve import (  # noqa: F401  (re-exported for the truth's users)
    MakeSpringCurve,
    SpringCurve,
    SpringDeflection,
    SpringEnergy,
    SpringTangent,
    SpringTorque,
)
from pa10_drake.truth.drive import DriveConfig
from pa10_drake.truth.drive_kernel import LAYOUT as KERNEL_LAYOUT
from pa10_drake.truth.drive_kernel import PARAMS as KERNEL_PARAMS
from pa10_drake.truth.drive_kernel import SCALARS as KERNEL_SCALARS
from pa10_drake.truth.drive_kernel import CompiledDriveStep
from pa10_drake.truth.friction import (
    BristleDamping,
    FrictionConfig,
    FrictionLevel,
    LuGreAnchorStep,
    MakeFrictionParams,
    ViscousWarmup,
)
from pa10_drake.truth.sensors import EncoderConfig

N = 7
# √(K3/J_l)·h below which a joint's spring couples to its link explicitly (symplectic Euler
# is stable below 2 and accurate well below 1)
EXPLICIT_LIMIT = 1.0


# ----------------------------------------------------------------------------------------
# The spring's coupling to the plant (pure; the curve itself is common/spring_curve.py)


def ImplicitLinkStiffness(curve: SpringCurve, link_inertia: np.ndarray, h: float) -> np.ndarray:
    """k_ref per joint (module docstring): 0 where √(K3/J_l) h < EXPLICIT_LIMIT, else K3."""
    omega_h = np.sqrt(curve.K3 / np.asarray(link_inertia, float)) * h
    return np.where(omega_h < EXPLICIT_LIMIT, 0.0, curve.K3)


def JointDamping(drive: DriveConfig, implicit_stiffness: np.ndarray, h: float) -> np.ndarray:
    """D = d + h k_ref: the joint damping the plant carries (module docstring, step 3)."""
    return np.asarray(drive.transmission_damping, float) + h * np.asarray(implicit_stiffness)


# ----------------------------------------------------------------------------------------
# One motor step (pure)


def MotorStep(theta, theta_dot, spring, q_dot, tau_a, w, w_dot, J, D, sigma0, sigma1,
              viscous, limit, h):
    """The motor step of the module docstring (2), all joints at once.

    Args:
        spring: τ_s(θ − q) at the step's start (the pair the link's last step used).
        D: the joint damping d + h k_ref.

    Returns:
        (θ⁺, θ̇⁺, b⁺) — the bristle torque b⁺ after the clamp at ±`limit`.
    """
    # J θ̇ + h [τ_a − τ_s(θ − q) + D q̇]: the spring at the step's start
    rhs = J * theta_dot + h * (tau_a - spring + D * q_dot)
    A = J + h * D + h * viscous
    # b⁺ = F0 + (h σ0 + σ1) θ̇⁺, F0 = σ0 (θ − w) − σ1 ẇ
    F0 = sigma0 * (theta - w) - sigma1 * w_dot
    c = h * sigma0 + sigma1
    theta_dot_next = (rhs - h * F0) / (A + h * c)
    b = F0 + c * theta_dot_next
    # Clamped bristle (sliding at the limit): b⁺ = ±L, θ̇⁺ = (rhs − h b⁺)/A
    clamped = np.abs(b) > limit
    if clamped.any():
        b = np.where(clamped, np.copysign(limit, b), b)
        theta_dot_next = np.where(clamped, (rhs - h * b) / A, theta_dot_next)
    return theta + h * theta_dot_next, theta_dot_next, b


def AmplifierDecay(bandwidth_hz: float, h: float) -> float:
    """β = e^(−2π f h) of the current loop over one step (0: no lag)."""
    return math.exp(-2.0 * math.pi * bandwidth_hz * h) if bandwidth_hz > 0 else 0.0


# ----------------------------------------------------------------------------------------
# The system


def _Layout(*fields):
    out, i = {}, 0
    for name, size in fields:
        out[name] = slice(i, i + size)
        i += size
    return out, i


class DriveUnitsModel:
    """The 7 drive units' law (module docstring): parameters, state layout, initial state and
    one step; `plant_rate.PlantRateTruth` steps it."""

    def __init__(self, drive: DriveConfig, friction: FrictionConfig, encoders: EncoderConfig,
                 *, time_step: float, motor_inertia: np.ndarray, effort_limit: np.ndarray,
                 implicit_stiffness: np.ndarray, static_torque=None,
                 command_delay_steps: int = 0):
        """
        Args:
            drive, friction, encoders: the truth's settings.
            time_step: h, the plant step [s] (this system updates at every plant step).
            motor_inertia: J_m = ρ² I_r per joint [kg·m²].
            effort_limit: the amplifiers' torque limits (URDF effort) [N·m].
            implicit_stiffness: k_ref per joint (`ImplicitLinkStiffness`) [N·m/rad].
            static_torque: callable q → the torque the links need at rest (gravity), to start
                the springs at static equilibrium (θ₀ = q₀ + φ(τ), τ_a = τ); None: zero.
            command_delay_steps: whole plant steps the command waits before the amplifier
                (the controller's latency beyond the encoders' sample-and-hold).
        """
        h = float(time_step)
        self._h = self.time_step = h
        self._curve = MakeSpringCurve(drive)
        self._J = np.asarray(motor_inertia, float) * drive.motor_inertia_scale
        self._d = np.asarray(drive.transmission_damping, float)
        self._k_ref = np.asarray(implicit_stiffness, float)
        self._D = JointDamping(drive, self._k_ref, h)  # the plant's (robot.py sets it)
        self._kt = np.asarray(drive.torque_constant_gain, float)
        self._tau_max = np.asarray(effort_limit, float) if drive.saturate else np.full(N, np.inf)
        self._beta = AmplifierDecay(drive.amplifier_bandwidth_hz, h)
        self._friction_on = friction.enabled
        self._fp = MakeFrictionParams(friction, self._tau_max if drive.saturate
                                      else np.asarray(effort_limit, float))
        if friction.enabled:
            self._sigma0 = self._fp.bristle_stiffness
            self._sigma1 = self._fp.bristle_damping
            self._limit = self._fp.effort_limit
        else:
            self._sigma0 = self._sigma1 = np.zeros(N)
            self._limit = np.full(N, np.inf)
        self._static_torque = static_torque
        self._delay = int(command_delay_steps)
        # Encoders on the motors
        self._enc_ideal = encoders.ideal
        self._enc_every = max(1, int(round(encoders.period / h))) if not encoders.ideal else 1
        self._enc_T = self._enc_every * h
        self._res = float(encoders.resolution)
        self._alpha = LowPassCoefficient(encoders.velocity_cutoff_hz, self._enc_T) \
            if not encoders.ideal else 0.0
        # The private state (`drive_kernel`'s docstring); the encoders' reading and τ_out
        # are two more state groups of the system stepping it.
        self.L, self.state_size = _Layout(
            ("theta", N), ("theta_dot", N), ("w", N), ("w_dot", N), ("tau_a", N),
            ("tau_t", N), ("spring", N), ("enc_prev", N),
            ("enc_count", 1), ("delay", N * max(self._delay, 1)),
        )
        assert tuple(self.L)[:len(KERNEL_LAYOUT)] == KERNEL_LAYOUT
        self.kernel_args = self._KernelArgs()
        if CompiledDriveStep is not None:  # load the compiled step now (build time), not mid-run
            CompiledDriveStep(np.zeros(self.state_size), np.zeros(2 * N), np.zeros(N),
                              np.zeros(N), np.zeros(2 * N), 0.0, *self.kernel_args)

    def joint_damping(self) -> np.ndarray:
        """D = d + h k_ref: the joint damping the plant must carry (module docstring)."""
        return self._D.copy()

    def _Reading(self, theta, theta_dot, enc_v):
        """The encoders' reading [θ̃; ṽ] of motors at θ (θ̇ with ideal encoders)."""
        if self._enc_ideal:
            return np.concatenate([theta, theta_dot])
        return np.concatenate([self._Quantise(theta), enc_v])

    def MotorState(self, x, measured, link, theta, theta_dot, t):
        """(private state, encoders' reading, τ_out) with the motors put at θ, θ̇ (link units)
        from the state `x` and reading `measured`, the links at `link` = [q; q̇], at time t:
        bristles relaxed, encoders reading θ."""
        L = self.L
        x = np.array(x, float)
        theta, theta_dot = np.asarray(theta, float), np.asarray(theta_dot, float)
        x[L["theta"]], x[L["theta_dot"]] = theta, theta_dot
        spring = SpringTorque(theta - link[:N], self._curve)
        x[L["spring"]] = spring
        x[L["tau_t"]] = spring + self._d * (theta_dot - link[N:])
        x[L["w"]], x[L["w_dot"]] = self._Anchor(theta, theta_dot, np.zeros(N), x[L["tau_t"]], t)
        x[L["enc_prev"]] = self._Quantise(theta)
        return x, self._Reading(theta, theta_dot, measured[N:]), spring + self._D * theta_dot

    def _Quantise(self, theta):
        return np.rint(theta / self._res) * self._res if self._res > 0 else theta.copy()

    # θ₀ = q₀ + φ(τ_static(q₀)), θ̇₀ = q̇₀, τ_a = τ_static, relaxed bristles, encoders read θ₀
    def InitialState(self, link):
        """(private state, encoders' reading, τ_out) at rest-equilibrium with the links at
        `link` = [q; q̇] (the springs carry τ_static(q), the motors at θ₀)."""
        L = self.L
        q, v = link[:N], link[N:]
        tau0 = self._static_torque(q) if self._static_torque else np.zeros(N)
        theta = q + SpringDeflection(tau0, self._curve)
        x = np.zeros(self.state_size)
        x[L["theta"]], x[L["theta_dot"]] = theta, v
        x[L["tau_a"]] = tau0
        x[L["tau_t"]] = x[L["spring"]] = tau0
        x[L["w"]], x[L["w_dot"]] = self._Anchor(theta, v, np.zeros(N), tau0, 0.0)
        x[L["enc_prev"]] = self._Quantise(theta)
        x[L["delay"]] = np.tile(tau0, max(self._delay, 1))
        x[L["enc_count"]] = self._enc_every - 1  # the first update (t = 0) samples
        return x, self._Reading(theta, v, np.zeros(N)), tau0 + self._D * v

    def _Anchor(self, theta, theta_dot, z, tau_t, t):
        if not self._friction_on:
            return theta, theta_dot
        g = FrictionLevel(theta_dot, theta, t, self._fp, tau_t)
        return LuGreAnchorStep(theta, theta_dot, z, g, self._sigma0, self._h)

    def StepOnce(self, s, measured, cmd, link, t_next, compiled: bool):
        """(private state, encoders' reading, τ_out) after one step from state `s` and reading
        `measured`, with the command and link state at time t_next − h (new arrays)."""
        s, measured, cmd, link = (np.array(a, float) for a in (s, measured, cmd, link))
        if compiled:
            tau_out = np.zeros(N)
            CompiledDriveStep(s, measured, tau_out, cmd, link, t_next, *self.kernel_args)
            return s, measured, tau_out
        return self.StepNumPy(s, measured, cmd, link, t_next)

    def _KernelArgs(self):
        fp, c = self._fp, self._curve
        rows = {
            "J": self._J, "D": self._D, "d": self._d, "kt": self._kt, "tau_max": self._tau_max,
            "sigma0": self._sigma0, "sigma1": self._sigma1, "vd": fp.bristle_damping_velocity,
            "limit": self._limit, "coulomb": fp.coulomb,
            "static_minus_coulomb": fp.static_minus_coulomb, "vs": fp.stribeck_velocity,
            "delta": fp.stribeck_exponent, "viscous": fp.viscous, "alpha": fp.asymmetry,
            "c_load": fp.load_coefficient, "K1": c.K1, "K2": c.K2, "K3": c.K3, "T1": c.T1,
            "T2": c.T2, "phi1": c.phi1, "phi2": c.phi2,
        }
        P = np.array([np.broadcast_to(np.asarray(rows[n], float), (N,)) for n in KERNEL_PARAMS])
        scalars = {
            "h": self._h, "beta": self._beta, "warm_c": fp.warm_coulomb,
            "warm_v": fp.warm_viscous, "tau_th": fp.warmup_time_constant,
            "t0": fp.time_since_power_on, "friction_on": float(self._friction_on),
            "delay": float(self._delay), "enc_ideal": float(self._enc_ideal),
            "enc_every": float(self._enc_every), "enc_T": self._enc_T, "res": self._res,
            "enc_alpha": self._alpha,
        }
        S = np.array([scalars[n] for n in KERNEL_SCALARS], dtype=float)
        H = fp.ripple_amplitude.shape[0]
        return (P, S, np.ascontiguousarray(fp.ripple_amplitude.reshape(H, N)),
                np.ascontiguousarray(fp.ripple_frequency.reshape(H)),
                np.ascontiguousarray(fp.ripple_phase.reshape(H, N)))

    def StepNumPy(self, s, measured, cmd, link, t_next):
        """The reference step (module docstring), vectorised over the joints: returns the new
        (private state, encoders' reading, τ_out)."""
        L = self.L
        h = self._h
        x = s.copy()
        meas = measured.copy()
        q, v = link[:N], link[N:]
        # Command delay line (the controller's latency beyond the sample-and-hold)
        if self._delay:
            buf = s[L["delay"]]
            x[L["delay"]] = np.concatenate([buf[N:], cmd])
            cmd = buf[:N]
        # 1. Amplifier: τ_a⁺ = β τ_a + (1 − β) k_t sat(τ_c)
        target = self._kt * np.minimum(np.maximum(cmd, -self._tau_max), self._tau_max)
        tau_a = self._beta * s[L["tau_a"]] + (1.0 - self._beta) * target
        # 2. Motor step, implicit, link frozen at x⁺
        theta, theta_dot, w = s[L["theta"]], s[L["theta_dot"]], s[L["w"]]
        viscous = self._fp.viscous * ViscousWarmup(t_next, self._fp) if self._friction_on \
            else 0.0
        # σ1(θ̇) = σ1 exp(−(θ̇/v_d)²): the bristle's damping in presliding only (passive)
        sigma1 = BristleDamping(theta_dot, self._fp) if self._friction_on else self._sigma1
        theta_n, theta_dot_n, _ = MotorStep(
            theta, theta_dot, s[L["spring"]], v, tau_a, w, s[L["w_dot"]], self._J, self._D,
            self._sigma0, sigma1, viscous, self._limit, h)
        # 3. The spring at the new, simultaneous pair (θ⁺, q⁺): the torque of the plant's
        # next step and of the next motor step; τ_t for the logs and the load dependence
        spring = SpringTorque(theta_n - q, self._curve)
        x[L["spring"]] = spring
        tau_out = spring + self._D * theta_dot_n
        tau_t = spring + self._d * (theta_dot_n - v)
        x[L["tau_t"]] = tau_t
        x[L["tau_a"]] = tau_a
        x[L["theta"]], x[L["theta_dot"]] = theta_n, theta_dot_n
        # Bristle: z⁺ = θ⁺ − w, then the anchor for the next step
        x[L["w"]], x[L["w_dot"]] = self._Anchor(theta_n, theta_dot_n, theta_n - w, tau_t,
                                                t_next)
        # Encoders on the motors, every `enc_every` steps (ideal: θ⁺, θ̇⁺ themselves)
        if self._enc_ideal:
            meas = np.concatenate([theta_n, theta_dot_n])
        else:
            count = s[L["enc_count"]][0] + 1.0
            if count >= self._enc_every:
                count = 0.0
                enc = self._Quantise(theta_n)
                prev = measured[:N]
                meas[N:] = self._alpha * measured[N:] + (1.0 - self._alpha) * (
                    enc - prev) / self._enc_T
                x[L["enc_prev"]] = prev
                meas[:N] = enc
            x[L["enc_count"]] = count
        return x, meas, tau_out
