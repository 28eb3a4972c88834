"""The multi-rate OSC on one flexible joint, linearised: the design model of docs/multirate.md
("Flexible drives"). Pure functions; nothing here runs in a controller.

One joint of the default truth (`truth/drive_unit.py`) without friction, in link units:

    J_m θ̈ = τ_a − K (θ − q) − d (θ̇ − q̇)      J_l q̈ = K (θ − q) + d (θ̇ − q̇)
    τ̇_a = ω_a (u_{k−1} − τ_a)                  (amplifier lag; u applied one step late)

sampled every h with a zero-order hold; the encoder's velocity ṽ_k = α ṽ_{k−1} + (1 − α)
(θ_k − θ_{k−1})/h. The controller, as `multirate_osc.py` with one joint and the task axis
along it (Λ = Â = J_m + J_l): every outer period Δt = n h the outer PD gives q̈ = −K_mp θ_k −
K_md ṽ_k and the held reference q̇_d = ṽ_k + q̈ Δt (hold mode, eq 21); every h the inner law

    paper (18–19):   u = Â (q̈_ff + K_P e + K_I ∫e)
    collocated (18'): u = Â q̈_ff + D e + D_I ∫e,   e = q̇_d − ṽ,  q̈_ff = LPF(q̈)

`CascadeMonodromy` is the map of the whole state over one outer period; its eigenvalues z
give the loop's modes, s = ln z / Δt (frequencies above 1/(2Δt) appear folded).

The hand designs the tuning enqueues (docs/tuning.md): `MultirateHandDesign` (docs/
multirate.md's), and `ConventionalHandDesign`, the conventional OSC in the same model
(`ConventionalDesign`: one loop, u = Â q̈), both judged by `WorstDamping` over the design
joints and the truth distribution's drive stiffness.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


def Expm(M: np.ndarray) -> np.ndarray:
    """e^M by scaling and squaring with a 16-term Taylor series (small dense matrices)."""
    norm = np.linalg.norm(M, 1)
    s = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0 else 0
    A = M / 2.0**s
    E = np.eye(len(M))
    T = np.eye(len(M))
    for k in range(1, 17):
        T = T @ A / k
        E = E + T
    for _ in range(s):
        E = E @ E
    return E


class Joint(NamedTuple):
    """One flexible joint (link units)."""

    J_m: float  # [kg·m²] motor (reflected rotor)
    J_l: float  # [kg·m²] link, about the joint at the pose
    K: float  # [N·m/rad] the spring's tangent stiffness
    d: float  # [N·m·s/rad] structural damping


class Design(NamedTuple):
    """The controller of one joint (module docstring)."""

    kp_motion: float  # K_mp [1/s²]
    kd_motion: float  # K_md [1/s]
    collocated: bool  # the inner law (18') (True) or the paper's (18–19)
    kp: float  # K_P [1/s] (paper) or D [N·m·s/rad] (collocated)
    ki: float  # K_I [1/s²] (paper) or D_I [N·m/rad] (collocated)
    feedforward_hz: float = 0.0  # q̈_ff low-pass (0: none)
    outer_steps: int = 4  # n = Δt / h
    h: float = 5e-4  # [s] inner period = plant step
    velocity_hz: float = 150.0  # the encoders' velocity filter
    amplifier_hz: float = 1000.0


def PlantStep(joint: Joint, h: float, amplifier_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_d, B_d) of x = [θ, θ̇, q, q̇, τ_a] over h with u held (module docstring)."""
    Jm, Jl, K, d = joint
    wa = 2.0 * math.pi * amplifier_hz
    A = np.zeros((5, 5))
    B = np.zeros((5, 1))
    A[0, 1] = A[2, 3] = 1.0
    A[1, :4] = [-K / Jm, -d / Jm, K / Jm, d / Jm]
    A[3, :4] = [K / Jl, d / Jl, -K / Jl, -d / Jl]
    if amplifier_hz > 0:
        A[1, 4] = 1.0 / Jm
        A[4, 4], B[4, 0] = -wa, wa
    else:
        B[1, 0] = 1.0 / Jm
    M = np.zeros((6, 6))
    M[:5, :5], M[:5, 5:] = A, B
    E = Expm(M * h)
    return E[:5, :5], E[:5, 5:]


def CascadeMonodromy(joint: Joint, design: Design) -> np.ndarray:
    """The linear map of the loop's state over one outer period (module docstring)."""
    Ad, Bd = PlantStep(joint, design.h, design.amplifier_hz)
    h, n = design.h, design.outer_steps
    alpha = math.exp(-2.0 * math.pi * design.velocity_hz * h)
    beta = math.exp(-2.0 * math.pi * design.feedforward_hz * h) if design.feedforward_hz else 0.0
    A_hat = joint.J_m + joint.J_l
    # z = [x (5), θ_prev, ṽ, ∫e, u_prev, q̇_d, q̈, q̈_ff]
    size = 12

    def Step(z: np.ndarray, k: int) -> np.ndarray:
        z = z.copy()
        x = z[:5]
        theta = x[0]
        v = alpha * z[6] + (1.0 - alpha) * (theta - z[5]) / h
        if k % n == 0:
            z[10] = -design.kp_motion * theta - design.kd_motion * v
            z[9] = v + z[10] * h * n
        z[11] = beta * z[11] + (1.0 - beta) * z[10]
        e = z[9] - v
        integral = z[7] + e * h
        if design.collocated:
            u = A_hat * z[11] + design.kp * e + design.ki * integral
        else:
            u = A_hat * (z[11] + design.kp * e + design.ki * integral)
        x_next = Ad @ x + (Bd * z[8]).ravel()  # the command of the previous step acts
        z[:5], z[5], z[6], z[7], z[8] = x_next, theta, v, integral, u
        return z

    M = np.zeros((size, size))
    for i in range(size):
        z = np.zeros(size)
        z[i] = 1.0
        for k in range(n):
            z = Step(z, k)
        M[:, i] = z
    return M


def Modes(joint: Joint, design: Design) -> list[tuple[float, float, float]]:
    """(|z|, f [Hz], ζ) of every mode, largest |z| first (f folded above 1/(2Δt))."""
    T = design.outer_steps * design.h
    out = []
    for z in np.linalg.eigvals(CascadeMonodromy(joint, design)):
        if abs(z) < 1e-9:
            continue
        s = np.log(z) / T
        out.append((float(abs(z)), float(abs(s.imag) / (2 * math.pi)),
                    float(-s.real / max(abs(s), 1e-12))))
    return sorted(out, reverse=True)


def WorstOscillatoryDamping(joint: Joint, design: Design, min_hz: float = 3.0) -> float:
    """The smallest damping ratio among the oscillatory modes (< 0: unstable)."""
    return min((zeta for _, f, zeta in Modes(joint, design) if f > min_hz), default=1.0)


def SpectralRadius(joint: Joint, design: Design) -> float:
    return Modes(joint, design)[0][0]


# -- Hand designs (the tuning's enqueued starting points, docs/tuning.md) ----------------------

# The joints of docs/multirate.md's table (link units; K the catalogue K1, d the truth's
# structural damping, pa10_drake/truth/drive.py): shoulder at the Fig 4 pose and outstretched,
# elbow, wrist pitch.
DESIGN_JOINTS = (Joint(0.75, 3.23, 5.4e4, 18.0), Joint(0.75, 5.7, 5.4e4, 18.0),
                 Joint(0.21, 1.0, 2.5e4, 6.1), Joint(0.0058, 0.0085, 3.4e3, 0.35))
# The truth distribution's drive stiffness, × the catalogue (fragments/truth_distribution.yaml)
DESIGN_STIFFNESS_SCALES = (0.4, 0.7, 1.0)
# The smallest damping ratio a hand design must keep on every joint and stiffness
DESIGN_MIN_DAMPING = 0.03


def MultirateHandDesign() -> dict:
    """The multi-rate OSC's hand design of docs/multirate.md ("Flexible drives"): K_mp 4000,
    K_md 120, the collocated inner PI D = J_m ω_v (×1 of the ω_v 900 / 1700 rad/s bases),
    D_I = 45 D, the feed-forward low-pass 20 Hz, the friction estimate's share 0.6 at the
    reference velocity."""
    return {"kp_motion": 4000.0, "kd_motion": 120.0, "inner_d": 1.0, "inner_d_wrist": 1.0,
            "inner_i": 45.0, "feedforward_hz": 20.0, "friction_scale": 0.6,
            "friction_velocity": "reference"}


def ConventionalDesign(kp_motion: float, kd_motion: float, velocity_hz: float,
                       period: float) -> Design:
    """The conventional OSC on one joint in the same model: one loop at `period`, the PD's
    q̈ = −K_mp θ − K_md ṽ applied as u = Â q̈ (collocated law with D = D_I = 0, no
    feed-forward filter, one step per outer period), ṽ the `velocity_hz` low-pass."""
    return Design(kp_motion, kd_motion, True, 0.0, 0.0, feedforward_hz=0.0, outer_steps=1,
                  h=period, velocity_hz=velocity_hz)


def WorstDamping(design_of, joints=DESIGN_JOINTS, scales=DESIGN_STIFFNESS_SCALES) -> float:
    """The smallest oscillatory damping ratio over the design joints and stiffness scales
    (< 0: unstable somewhere); `design_of(joint)` gives the design on that joint."""
    worst = math.inf
    for joint in joints:
        for s in scales:
            j = joint._replace(K=joint.K * s)
            d = design_of(j)
            modes = Modes(j, d)
            if d.kp == d.ki == 0.0:  # ∫e feeds nothing back: its mode z = 1 is not the loop's
                modes = [m for m in modes if not (abs(m[0] - 1.0) < 1e-9 and m[1] == 0.0)]
            if modes and modes[0][0] >= 1.0:
                return -1.0
            worst = min([worst] + [zeta for _, f, zeta in modes if f > 3.0])
    return worst


def ConventionalHandDesign() -> dict:
    """The conventional OSC's hand design from the same model (`ConventionalDesign`): the
    largest K_mp of a √2 grid (1000–64000) for which some ζ ∈ {0.7, 0.85, 1.0} (K_md =
    2ζ√K_mp), velocity low-pass ∈ {50, 100, 200, 400} Hz and period ∈ {0.5, 1} ms keep every
    design joint, at every stiffness scale, stable with damping ≥ DESIGN_MIN_DAMPING; among
    those, the one of largest worst damping. Deterministic (no truth is simulated)."""
    best = None
    for i in range(12, -1, -1):
        kp = 1000.0 * 2.0 ** (i / 2)
        for zeta in (0.7, 0.85, 1.0):
            kd = 2.0 * zeta * math.sqrt(kp)
            for hz in (50.0, 100.0, 200.0, 400.0):
                for period in (0.0005, 0.001):
                    worst = WorstDamping(lambda j: ConventionalDesign(kp, kd, hz, period))
                    if worst >= DESIGN_MIN_DAMPING and (best is None or worst > best[0]):
                        best = (worst, {"kp_motion": kp, "kd_motion": kd, "velocity_hz": hz,
                                        "period": period})
        if best is not None:
            return {**best[1], "worst_damping": best[0]}
    raise ValueError("ConventionalHandDesign: no design of the grid is stable on every joint")
