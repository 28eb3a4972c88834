"""Sensors of the robot diagram: joint encoders and the wrist force/torque sensor.

Encoders (sampled at T_enc), per joint:

    q̃_k  = res · round(q(t_k) / res)                       quantised angle
    v_k  = (q̃_k − q̃_{k−1}) / T_enc                         backward difference
    ṽ_k  = α ṽ_{k−1} + (1 − α) v_k,  α = exp(−2π f_c T_enc)  first-order low-pass

Wrist F/T sensor (sampled at T_ft): the reaction of the weld `ft_sensor_weld` (force of the
flange on the sensor+tool assembly, F_pc, at the sensor origin Co, in the sensor frame C)
is turned into the wrench the tool exerts on its environment, tool weight compensated, with
the moment about the tool tip P, expressed in world:

    f = R_WC f_pc + m_t g_W
    n = R_WC n_pc + (p_WCo − p_WP) × (R_WC f_pc) + (p_WCm − p_WP) × m_t g_W

(m_t, Cm: mass and COM of sensor+tool; from Newton–Euler of the assembly at rest:
F_pc + W_gravity + F_env→tool = 0, and the tool pushes on the environment with −F_env→tool).
When the tool accelerates the sensor also reads the tool's inertial force, as a real one does.
Then bias b, Gaussian noise (seeded), quantisation to `resolution`, and a first-order
low-pass as above; with `tare_at_start` (default) the mean reading over the first
`tare_duration` is subtracted from every later reading (zero is read while taring), as a real
arm tares its sensor before it moves. The `ideal` switch returns the compensated wrench at
every plant step.

All wrenches are [f (3); n (3)] (see docs/CONVENTIONS.md).
"""


import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

from pa10_drake.common.config_check import (
    CheckFinite,
    CheckLength,
    CheckNonNegative,
    CheckPositive,
    CheckSeed,
)
from pa10_drake.common.filters import LowPassCoefficient, Quantise
from pa10_drake.truth.sensor_kernel import (
    STATE,
    CompiledSensorSample,
    CompiledTrueWrench,
)

N_JOINTS = 7


@dataclass
class EncoderConfig:
    """Joint encoders: quantised angle, differenced and filtered velocity."""

    ideal: bool = False  # True: measured_state = true state
    # PA10: 2048-line encoder ×4 on the motor, gear 50 → 2π/409600 ≈ 1.53e-5 rad (estimated).
    resolution: float = 1.53e-5  # [rad]
    period: float = 5e-4  # [s] sampling period, integer multiple of the plant step
    velocity_cutoff_hz: float = 150.0  # [Hz] first-order low-pass on the differenced velocity

    def __post_init__(self):
        CheckNonNegative("", "resolution", self.resolution)
        CheckPositive("", "period", self.period)
        CheckPositive("", "velocity_cutoff_hz", self.velocity_cutoff_hz)


@dataclass
class ForceSensorConfig:
    """Wrist 6-axis F/T sensor (a JR3 67M25A-class sensor, as on the paper's PA10; docs/truth.md).

    Sources: JR3 register map and filter cascade (Linux comedi `jr3_pci.h`, from the JR3
    manual): internal sampling 8 kHz, filters 500 / 125 / 31.25 / … Hz, ±16384 counts = full
    scale; noise and drift are analogues of strain-gauge 6-axis sensors (ATI, JR3 class).
    """

    ideal: bool = False  # True: the exact weight-compensated wrench, no sampling
    period: float = 5e-4  # [s] the JR3 samples at 8 kHz; read at the plant step here
    # Offset of the raw reading at power-on [N, N, N, N·m, N·m, N·m] (estimated); taring at
    # start removes it, up to the noise averaged over the tare window.
    bias: list[float] = field(default_factory=lambda: [0.03, -0.02, 0.02, 0.001, -0.001, 0.0])
    # [N/√s ×3, N·m/√s ×3] random walk of the offset after the tare: 0.3 N per 10 min (1σ),
    # 0.3/√600 = 0.0122 N/√s (analogue: UR e-series and Valkyrie F/T drift reports,
    # qualitative); the moments scaled by the 10 N·m / 200 N range ratio.
    bias_drift: list[float] = field(
        default_factory=lambda: [0.0122, 0.0122, 0.0122, 6.1e-4, 6.1e-4, 6.1e-4])
    noise_std: list[float] = field(  # [N ×3, N·m ×3] white noise per sample (analogue)
        default_factory=lambda: [0.05, 0.05, 0.05, 0.0025, 0.0025, 0.0025]
    )
    resolution: list[float] = field(  # [N ×3, N·m ×3] full scale / 16384 (200 N, 10 N·m)
        default_factory=lambda: [0.0122, 0.0122, 0.0122, 0.00061, 0.00061, 0.00061]
    )
    cutoff_hz: float = 125.0  # [Hz] JR3 filter2 (first order here; JR3 gives no order)
    seed: int = 0  # noise seed
    # Tare at start, as on a real arm: the mean reading over the first `tare_duration`
    # (the arm holding still) is subtracted from every later reading; during the window the
    # sensor reads zero (it is being tared).
    tare_at_start: bool = True
    tare_duration: float = 0.05  # [s]

    def __post_init__(self):
        CheckPositive("", "period", self.period)
        for name in ("bias", "bias_drift", "noise_std", "resolution"):
            CheckLength("", name, getattr(self, name), 6)
        CheckFinite("", "bias", self.bias)
        CheckNonNegative("", "bias_drift", self.bias_drift)
        CheckNonNegative("", "noise_std", self.noise_std)
        CheckNonNegative("", "resolution", self.resolution)
        CheckPositive("", "cutoff_hz", self.cutoff_hz)
        CheckPositive("", "tare_duration", self.tare_duration)
        CheckSeed("", "seed", self.seed)


class JointEncoders(LeafSystem):
    """Sampled joint encoders (law in the module docstring).

    .. pydrake_system::
        name: encoders
        input_ports: - state (true [q; v], 14)
        output_ports: - measured_state ([q̃; ṽ], 14)
    """

    def __init__(self, config: EncoderConfig):
        super().__init__()
        self._res = float(config.resolution)
        self._T = float(config.period)
        self._alpha = LowPassCoefficient(config.velocity_cutoff_hz, config.period)
        self._state_port = self.DeclareVectorInputPort(name="state", size=2 * N_JOINTS)
        # Discrete state [q̃ (7); ṽ (7); q̃_prev (7)].
        self._xd = self.DeclareDiscreteState(3 * N_JOINTS)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._T, offset_sec=0.0, update=self._Update
        )
        # Unrestricted: applied before the discrete initializations (a controller's sees it)
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._Initialize)
        self.DeclareVectorOutputPort(
            name="measured_state",
            size=2 * N_JOINTS,
            calc=self._CalcOutput,
            prerequisites_of_calc={self.xd_ticket()},
        )

    def _Initialize(self, context, state):
        q = Quantise(self._state_port.Eval(context)[:N_JOINTS], self._res)
        state.get_mutable_discrete_state().set_value(
            self._xd, np.concatenate([q, np.zeros(N_JOINTS), q]))

    # q̃_k = res·round(q/res);  ṽ_k = α ṽ_{k−1} + (1−α)(q̃_k − q̃_{k−1})/T
    def _Update(self, context, discrete_state):
        xd = context.get_discrete_state(self._xd).get_value()
        q = self._state_port.Eval(context)[:N_JOINTS]
        q_new = np.round(q / self._res) * self._res if self._res > 0 else q.copy()
        v_raw = (q_new - xd[:N_JOINTS]) / self._T
        v_new = self._alpha * xd[N_JOINTS : 2 * N_JOINTS] + (1.0 - self._alpha) * v_raw
        out = discrete_state.get_mutable_vector(self._xd).get_mutable_value()
        out[2 * N_JOINTS :] = xd[:N_JOINTS]
        out[:N_JOINTS] = q_new
        out[N_JOINTS : 2 * N_JOINTS] = v_new

    def _CalcOutput(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._xd).get_value()[: 2 * N_JOINTS])


def Cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for 3-vectors (np.cross costs ~15–30 µs a call; this ~1.7 µs: Python floats,
    not NumPy scalars, which take ~5 µs)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


def CompensatedToolWrench(
    F_pc_C: np.ndarray,
    R_WC: np.ndarray,
    p_WCo: np.ndarray,
    p_WP: np.ndarray,
    p_WCm: np.ndarray,
    tool_mass: float,
    gravity_W: np.ndarray,
) -> np.ndarray:
    """Wrench [f; n about P, in W] the tool exerts on its environment (module docstring).

    Args:
        F_pc_C: weld reaction [n; f] as Drake gives it (moment first), at Co, in frame C.
        R_WC: rotation of the sensor frame in world.
        p_WCo, p_WP, p_WCm: sensor origin, tool tip, sensor+tool COM, in world.
        tool_mass: mass of sensor + tool [kg].
        gravity_W: gravity vector [m/s²].
    """
    n_pc_W = R_WC @ F_pc_C[:3]
    f_pc_W = R_WC @ F_pc_C[3:]
    weight = tool_mass * gravity_W
    f = f_pc_W + weight
    n = n_pc_W + Cross(p_WCo - p_WP, f_pc_W) + Cross(p_WCm - p_WP, weight)
    return np.concatenate([f, n])


def DeclareWeldReactionInputs(system: LeafSystem, plant):
    """The two abstract inputs a sensor at a weld reads, `reaction_forces` and `body_poses`
    (shaped like `plant`'s outputs); returns their port handles."""
    reaction = system.DeclareAbstractInputPort(
        name="reaction_forces", model_value=plant.get_reaction_forces_output_port().Allocate())
    poses = system.DeclareAbstractInputPort(
        name="body_poses", model_value=plant.get_body_poses_output_port().Allocate())
    return reaction, poses


class SensorElectronics:
    """A force sensor's electronics on a true reading x: bias b with a random-walk drift b_d,
    seeded Gaussian noise w, quantisation Q and a first-order low-pass (module docstring),
    shared by the PA10's wrist sensor and the Fig 9 device's load cell:

        y₀ = x₀ + b,    y⁺ = α y + (1 − α) Q(x + b + b_d + w),  w ~ N(0, σ²),
        b_d⁺ = b_d + σ_d √T ξ,  α = exp(−2π f_c T)

    Args:
        config: the sensor's settings; `entries` of them are used (6: wrench, 3: force).
    """

    def __init__(self, config: ForceSensorConfig, entries: int = 6):
        self._seed = config.seed
        self._n = entries
        self._alpha = LowPassCoefficient(config.cutoff_hz, config.period)
        self._bias = np.asarray(config.bias[:entries], dtype=float)
        self._noise = np.asarray(config.noise_std[:entries], dtype=float)
        self._walk = np.asarray(config.bias_drift[:entries], dtype=float) * math.sqrt(
            config.period)
        self._drifting = bool(np.any(self._walk > 0))
        res = np.asarray(config.resolution[:entries], dtype=float)
        self._quantise_all = bool(np.all(res > 0))
        self._res = res
        self.Reset()

    def Reset(self) -> None:
        """Restarts the noise sequence (the same noise on every run) and the drift."""
        self._rng = np.random.default_rng(self._seed)
        self._drift = np.zeros(self._n)

    def Initial(self, x: np.ndarray) -> np.ndarray:
        """y₀ = x₀ + b."""
        return x + self._bias

    # b_d⁺ = b_d + σ_d √T ξ;  y⁺ = α y + (1 − α) · Q(x + b + b_d + w),  w ~ N(0, σ²)
    def Next(self, y: np.ndarray, x: np.ndarray) -> np.ndarray:
        """One sample of the reading y⁺ from the previous y and the true x."""
        raw = x + self._bias + self._noise * self._rng.standard_normal(self._n)
        if self._drifting:
            self._drift = self._drift + self._walk * self._rng.standard_normal(self._n)
            raw = raw + self._drift
        raw = np.round(raw / self._res) * self._res if self._quantise_all else \
            Quantise(raw, self._res)
        return self._alpha * y + (1.0 - self._alpha) * raw


def KinematicChain(plant, body) -> tuple[np.ndarray, np.ndarray]:
    """The poses from the world to `body` as `sensor_kernel.SensorRotation`/`SensorPose` read
    them: per joint, root first, R_PF (rows 0–2), R_MB (3–5), the revolute axis (6), p_PF (7)
    and p_MB (8) — a (joints, 9, 3) array; a weld's fixed R_PB in rows 0–2 and p_PB in row 7
    — and the joint's angle index in q (−1: a weld)."""
    joints = {plant.get_joint(j).child_body().index(): plant.get_joint(j)
              for j in plant.GetJointIndices()}
    chain, chain_q = [], []
    while body.index() != plant.world_body().index():
        joint = joints[body.index()]
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
        X_MB = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse()
        entry = np.zeros((9, 3))
        if joint.num_positions() == 0:  # a weld: X_PB fixed
            X_PB = X_PF @ joint.X_FM() @ X_MB
            entry[:3], entry[7] = X_PB.rotation().matrix(), X_PB.translation()
            chain_q.append(-1)
        else:
            entry[:3], entry[3:6] = X_PF.rotation().matrix(), X_MB.rotation().matrix()
            entry[6] = joint.revolute_axis()
            entry[7], entry[8] = X_PF.translation(), X_MB.translation()
            chain_q.append(joint.position_start())
        chain.append(entry)
        body = joint.parent_body()
    return np.array(chain[::-1]), np.array(chain_q[::-1], dtype=np.int64)


def ToolTipPosition(plant):
    """q → p_WP: the tool tip `tool_tip` in world from the plant's joint angles, by the
    kinematic chain to the tool (`KinematicChain`, `sensor_kernel.TipPosition`, compiled):
    no plant context is touched (the safety monitor's tip)."""
    from pa10_drake.truth.sensor_kernel import TipPosition

    tip = plant.GetFrameByName("tool_tip")
    chain, chain_q = KinematicChain(plant, tip.body())
    p_BP = tip.GetFixedPoseInBodyFrame().translation()
    p_WP = np.zeros(3)
    TipPosition(np.zeros(plant.num_positions()), chain, chain_q, p_BP, p_WP)  # compile now

    def Position(q):
        TipPosition(q, chain, chain_q, p_BP, p_WP)
        return p_WP.copy()

    return Position


def SensorRotation(x: np.ndarray, chain: np.ndarray, chain_q: np.ndarray) -> np.ndarray:
    """R_WS(q) from the chain of `KinematicChain` (NumPy; `sensor_kernel.SensorRotation`
    compiled): R_PB = R_PF R_FM(q) R_MB per joint, R_FM = cos q I + (1 − cos q) â âᵀ +
    sin q [â]×, composed from the world."""
    R = np.eye(3)
    for entry, i in zip(chain, chain_q):
        if i < 0:
            R_PB = entry[:3]
        else:
            a = entry[6]
            c, s = np.cos(x[i]), np.sin(x[i])
            K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
            R_FM = c * np.eye(3) + (1.0 - c) * np.outer(a, a) + s * K
            R_PB = (entry[:3] @ R_FM) @ entry[3:6]
        R = R @ R_PB
    return R


class WristSensorModel:
    """The wrist F/T sensor's law at the `ft_sensor_weld` of `plant` (module docstring), apart
    from any system: the assembly's geometry, the kinematic chain to the sensor body, the
    electronics and the tare, and one sample (compiled `sensor_kernel.SensorSample`, or the
    NumPy reference path). Held by `WristForceSensor` (the rigid truth) and by
    `plant_rate.PlantRateTruth` (the default truth, fused with the drive units).

    Sample state (`sensor_kernel.STATE`): y, Σy, n, done, ȳ; then the drift b_d (6).
    """

    def __init__(self, plant, config: ForceSensorConfig):
        self.config = config
        self.weld_index = int(plant.GetJointByName("ft_sensor_weld").index())
        sensor = plant.GetBodyByName("ft_sensor")
        tool = plant.GetBodyByName("tool")
        self.tool_index = tool.index()
        tip = plant.GetFrameByName("tool_tip")
        X_TP = tip.GetFixedPoseInBodyFrame()
        self.p_TP = X_TP.translation()
        # Fixed geometry of the sensor+tool assembly, from the model's default inertias.
        m_s = sensor.default_mass()
        m_t = tool.default_mass()
        p_SScm = sensor.default_com()
        p_TTcm = tool.default_com()
        # Pose of tool body in sensor frame (welded): from the default context.
        ctx = plant.CreateDefaultContext()
        X_WS = plant.EvalBodyPoseInWorld(ctx, sensor)
        X_WT = plant.EvalBodyPoseInWorld(ctx, tool)
        X_ST = X_WS.inverse() @ X_WT
        mass = m_s + m_t
        p_SCm = (m_s * p_SScm + m_t * (X_ST @ p_TTcm)) / mass
        self.p_SP = (X_ST @ X_TP).translation()  # the tool tip in S
        self._weight = mass * plant.gravity_field().gravity_vector()
        self._p_PS = -self.p_SP  # sensor origin from the tip, in S
        self._p_PCm = p_SCm - self.p_SP  # assembly COM from the tip, in S
        self.electronics = SensorElectronics(config, 6)
        e = self.electronics
        # The compiled sample's constants: the electronics rows bias, σ, σ_d √T, resolution
        self.electronics_rows = np.array([e._bias, e._noise, e._walk, e._res])
        self.geometry = np.array([self._p_PS, self._p_PCm, self._weight])
        self.chain, self.chain_q = KinematicChain(plant, sensor)
        self.tare_until = config.tare_duration if config.tare_at_start else -1.0
        self.draws = 12 if e._drifting else 6  # normal draws per sample (noise, drift)
        self.L = {}
        i = 0
        for name, size in STATE + (("drift", 6),):
            self.L[name] = slice(i, i + size)
            i += size
        self.state_size = i
        self.compiled = CompiledSensorSample is not None  # False: the NumPy reference path
        if self.compiled:  # load the compiled sample now (build time)
            F, q = np.ones(6), np.zeros(2 * N_JOINTS)
            CompiledTrueWrench(F, q, self.chain, self.chain_q, self.geometry)
            CompiledSensorSample(F, q, self.chain, self.chain_q, self.geometry,
                                 np.zeros(self.state_size), np.zeros(6), self.electronics_rows,
                                 np.zeros(12), 0.5, 0.0, 1.0)

    def TrueWrench(self, F_C: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The exact compensated wrench from the weld reaction F_C [n; f] (sensor frame) and
        the plant's [q; v] (`CompensatedToolWrench` inlined with the sensor-frame offsets
        precomputed)."""
        if self.compiled:
            return CompiledTrueWrench(F_C, x, self.chain, self.chain_q, self.geometry)
        if not F_C.any():  # sampled port before the plant's first step: all zeros
            return np.zeros(6)  # (a weld carrying the tool is never exactly zero afterwards)
        R_WS = SensorRotation(x, self.chain, self.chain_q)
        # f = R f_pc + m g;  n = R n_pc + (p_Co − p_P) × R f_pc + (p_Cm − p_P) × m g
        f_pc_W = R_WS @ F_C[3:]
        out = np.empty(6)
        out[:3] = f_pc_W + self._weight
        out[3:] = (R_WS @ F_C[:3] + Cross(R_WS @ self._p_PS, f_pc_W)
                   + Cross(R_WS @ self._p_PCm, self._weight))
        return out

    def InitialState(self, F_C: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(sample state, reading) at initialization: y₀ = F_true + b, the noise restarted,
        the reading zero while taring (y₀ without a tare)."""
        self.electronics.Reset()  # same noise on every run
        y0 = self.electronics.Initial(self.TrueWrench(F_C, x))
        s = np.zeros(self.state_size)
        s[self.L["y"]] = y0
        return s, (np.zeros(6) if self.tare_until > 0.0 else y0)

    def Draws(self) -> np.ndarray:
        """The next sample's normal draws (6 noise, then 6 drift when drifting)."""
        return self.electronics._rng.standard_normal(self.draws)

    # y⁺ = α y + (1 − α) · Q(F_true + b + b_d + w),  w ~ N(0, σ²);  output y⁺ − ȳ_tare
    def Sample(self, F_C, x, s, out, xi, t) -> None:
        """One sample in place on the sample state `s` and the reading `out`, with the normal
        draws `xi` (`Draws`), at time t (compiled, or the NumPy reference path)."""
        e = self.electronics
        if self.compiled:
            CompiledSensorSample(F_C, x, self.chain, self.chain_q, self.geometry, s, out,
                                 self.electronics_rows, xi, e._alpha, t, self.tare_until)
            return
        L = self.L
        w = self.TrueWrench(F_C, x)
        raw = w + e._bias + e._noise * xi[:6]
        if e._drifting:
            s[L["drift"]] += e._walk * xi[6:]
            raw = raw + s[L["drift"]]
        raw = np.round(raw / e._res) * e._res if e._quantise_all else Quantise(raw, e._res)
        y = e._alpha * s[L["y"]] + (1.0 - e._alpha) * raw
        s[L["y"]] = y
        if self.tare_until < 0.0:  # no tare
            out[:] = y
        elif s[L["tare_done"]][0] > 0.5:  # tared: subtract the offset
            out[:] = y - s[L["offset"]]
        elif t < self.tare_until - 1e-12:  # taring: accumulate, read zero
            s[L["tare_sum"]] += y
            s[L["tare_count"]] += 1.0
            if not np.isfinite(y).all():  # a faulty reading is never hidden by the tare
                out[:] = y
        else:  # the tare window is over: offset = mean reading over it
            offset = s[L["tare_sum"]] / max(s[L["tare_count"]][0], 1.0)
            s[L["offset"]] = offset
            s[L["tare_done"]] = 1.0
            out[:] = y - offset


def WeldReaction(reaction_forces, weld_index: int) -> np.ndarray:
    """The weld's reaction [n; f] in its child frame from the plant's `reaction_forces`."""
    return reaction_forces[weld_index].get_coeffs()


class WristForceSensor(LeafSystem):
    """Wrist F/T sensor at the `ft_sensor_weld` (law in the module docstring), for the rigid
    truth (the default truth samples it in `plant_rate.PlantRateTruth`).

    .. pydrake_system::
        name: ft_sensor
        input_ports:
        - reaction_forces (plant's reaction forces, abstract)
        - link_state (the plant's [q; v], 14: the sensor's orientation R_WS(q))
        output_ports:
        - measured_wrench ([f; n] tool on environment, about the tip, in world, 6)
    """

    def __init__(self, plant, config: ForceSensorConfig):
        super().__init__()
        self._model = WristSensorModel(plant, config)
        self._reaction_port = self.DeclareAbstractInputPort(
            name="reaction_forces", model_value=plant.get_reaction_forces_output_port().Allocate())
        tool = plant.GetBodyByName("tool")
        self._state_port = self.DeclareVectorInputPort(
            name="link_state", size=plant.num_multibody_states(tool.model_instance()))
        if config.ideal:
            self.DeclareVectorOutputPort(
                name="measured_wrench", size=6, calc=self._CalcIdeal
            )
        else:
            # The private state (`WristSensorModel`); the output y − ȳ (zero while taring).
            self._x = self.DeclareDiscreteState(self._model.state_size)
            self._out = self.DeclareDiscreteState(6)
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=config.period, offset_sec=0.0, update=self._Update
            )
            self.DeclareInitializationDiscreteUpdateEvent(update=self._Initialize)
            self.DeclareStateOutputPort("measured_wrench", self._out)

    def model(self) -> WristSensorModel:
        return self._model

    def _WeldInputs(self, context):
        """(F_C, x): the weld reaction [n; f] in the sensor frame and the plant's [q; v]."""
        F_C = WeldReaction(self._reaction_port.Eval(context), self._model.weld_index)
        return F_C, self._state_port.Eval(context)

    def TrueWrench(self, context) -> np.ndarray:
        """The exact compensated wrench (no sensor effects)."""
        return self._model.TrueWrench(*self._WeldInputs(context))

    def _CalcIdeal(self, context, output):
        output.SetFromVector(self.TrueWrench(context))

    def _Initialize(self, context, discrete_state):
        s, out = self._model.InitialState(*self._WeldInputs(context))
        discrete_state.set_value(self._x, s)
        discrete_state.set_value(self._out, out)

    # y⁺ = α y + (1 − α) · Q(F_true + b + w),  w ~ N(0, σ²);  output y⁺ − ȳ_tare
    def _Update(self, context, discrete_state):
        # the state on entry holds the current values (Drake's update buffer); updated in place
        F_C, x = self._WeldInputs(context)
        self._model.Sample(F_C, x, discrete_state.get_mutable_value(self._x),
                           discrete_state.get_mutable_value(self._out), self._model.Draws(),
                           context.get_time())


def ToolContactWrench(results, tool_index, p_WP: np.ndarray) -> np.ndarray:
    """The wrench the tool exerts on the rest of the world, [f; n about P] in world: the sum
    of `results`' point-contact forces that involve the tool body (`tool_index`)."""
    f = np.zeros(3)
    n = np.zeros(3)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        # contact_force() is the force on body B, applied at the contact point, in W.
        f_B = info.contact_force()
        if info.bodyA_index() == tool_index:
            f_tool_on_env = f_B  # force on B (environment) from A (tool)
        elif info.bodyB_index() == tool_index:
            f_tool_on_env = -f_B
        else:
            continue
        f += f_tool_on_env
        n += Cross(info.contact_point() - p_WP, f_tool_on_env)
    return np.concatenate([f, n])


class ContactWrench(LeafSystem):
    """Truth (logging only): the wrench the tool exerts on the wall, [f; n about tip], world.

    Sums the point-contact forces of `contact_results` that involve the tool body.

    .. pydrake_system::
        name: contact_wrench
        input_ports:
        - contact_results
        - body_poses
        output_ports: - contact_wrench
    """

    def __init__(self, plant):
        super().__init__()
        self._tool = plant.GetBodyByName("tool").index()
        tip = plant.GetFrameByName("tool_tip")
        self._p_TP = tip.GetFixedPoseInBodyFrame().translation()
        self._tool_int = int(self._tool)
        self._results_port = self.DeclareAbstractInputPort(
            name="contact_results", model_value=AbstractValue.Make(ContactResults())
        )
        self._poses_port = self.DeclareAbstractInputPort(
            name="body_poses", model_value=plant.get_body_poses_output_port().Allocate()
        )
        self._plant = plant
        self._zero6 = np.zeros(6)
        self.DeclareVectorOutputPort(name="contact_wrench", size=6, calc=self._Calc)

    def _Calc(self, context, output):
        results = self._results_port.Eval(context)
        if results.num_point_pair_contacts() == 0:  # free space: no pose lookup
            output.SetFromVector(self._zero6)
            return
        X_WT = self._poses_port.Eval(context)[self._tool_int]
        output.SetFromVector(ToolContactWrench(results, self._tool, X_WT @ self._p_TP))
