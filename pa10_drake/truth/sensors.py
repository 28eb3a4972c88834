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
    """The rotations from the world to `body` as `sensor_kernel.SensorRotation` reads them:
    per joint, root first, R_PF, R_MB and the revolute axis (a (joints, 7, 3) array; a weld's
    fixed R_PF R_FM R_MB in rows 0–2) and the joint's angle index in q (−1: a weld)."""
    joints = {plant.get_joint(j).child_body().index(): plant.get_joint(j)
              for j in plant.GetJointIndices()}
    chain, chain_q = [], []
    while body.index() != plant.world_body().index():
        joint = joints[body.index()]
        R_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame().rotation().matrix()
        R_MB = joint.frame_on_child().GetFixedPoseInBodyFrame().rotation().inverse().matrix()
        entry = np.zeros((7, 3))
        if joint.num_positions() == 0:  # a weld: R_PB fixed
            entry[:3] = R_PF @ joint.X_FM().rotation().matrix() @ R_MB
            chain_q.append(-1)
        else:
            entry[:3], entry[3:6] = R_PF, R_MB
            entry[6] = joint.revolute_axis()
            chain_q.append(joint.position_start())
        chain.append(entry)
        body = joint.parent_body()
    return np.array(chain[::-1]), np.array(chain_q[::-1], dtype=np.int64)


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


class WristForceSensor(LeafSystem):
    """Wrist F/T sensor at the `ft_sensor_weld` (law in the module docstring).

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
        self._config = config
        self._weld_index = int(plant.GetJointByName("ft_sensor_weld").index())
        self._sensor_body = int(plant.GetBodyByName("ft_sensor").index())
        tool = plant.GetBodyByName("tool")
        self._tool_body = int(tool.index())
        sensor = plant.GetBodyByName("ft_sensor")
        tip = plant.GetFrameByName("tool_tip")
        X_TP = tip.GetFixedPoseInBodyFrame()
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
        self._mass = m_s + m_t
        self._p_SCm = (m_s * p_SScm + m_t * (X_ST @ p_TTcm)) / self._mass
        self._p_SP = (X_ST @ X_TP).translation()
        self._gravity = plant.gravity_field().gravity_vector()
        self._weight = self._mass * self._gravity
        self._p_PS = -self._p_SP  # sensor origin from the tip, in S
        self._p_PCm = self._p_SCm - self._p_SP  # assembly COM from the tip, in S
        self._electronics = SensorElectronics(config, 6)
        self._compiled = CompiledSensorSample  # None: the NumPy reference path
        # The compiled sample's constants: the electronics rows bias, σ, σ_d √T, resolution
        e = self._electronics
        self._electronics_rows = np.array([e._bias, e._noise, e._walk, e._res])
        self._geometry = np.array([self._p_PS, self._p_PCm, self._weight])
        self._chain, self._chain_q = KinematicChain(plant, sensor)
        if self._compiled is not None:  # load the compiled sample now (build time)
            F, q = np.ones(6), np.zeros(2 * N_JOINTS)
            CompiledTrueWrench(F, q, self._chain, self._chain_q, self._geometry)
            self._compiled(F, q, self._chain, self._chain_q, self._geometry,
                           np.zeros(sum(n for _, n in STATE)), np.zeros(6),
                           self._electronics_rows, np.zeros(6), np.zeros(12), 0.5, 0.0, 1.0)

        self._reaction_port = self.DeclareAbstractInputPort(
            name="reaction_forces", model_value=plant.get_reaction_forces_output_port().Allocate())
        self._state_port = self.DeclareVectorInputPort(
            name="link_state", size=plant.num_multibody_states(tool.model_instance()))
        if config.ideal:
            self.DeclareVectorOutputPort(
                name="measured_wrench", size=6, calc=self._CalcIdeal
            )
        else:
            # The private state `sensor_kernel.STATE`: y, the filtered raw reading; the tare's
            # running sum and sample count and whether it is done; the offset (the tare's
            # mean, 0 without a tare). The output y − offset (zero while taring).
            self._L = {}
            i = 0
            for name, size in STATE:
                self._L[name] = slice(i, i + size)
                i += size
            self._x = self.DeclareDiscreteState(i)
            self._out = self.DeclareDiscreteState(6)
            self._tare_until = config.tare_duration if config.tare_at_start else -1.0
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=config.period, offset_sec=0.0, update=self._Update
            )
            self.DeclareInitializationDiscreteUpdateEvent(update=self._Initialize)
            self.DeclareStateOutputPort("measured_wrench", self._out)

    def _WeldInputs(self, context):
        """(F_C, x): the weld reaction [n; f] in the sensor frame and the plant's [q; v]."""
        F_C = self._reaction_port.Eval(context)[self._weld_index].get_coeffs()
        return F_C, self._state_port.Eval(context)

    def TrueWrench(self, context) -> np.ndarray:
        """The exact compensated wrench (no sensor effects; `CompensatedToolWrench` inlined
        with the sensor-frame offsets precomputed)."""
        F_C, x = self._WeldInputs(context)
        if self._compiled is not None:
            return CompiledTrueWrench(F_C, x, self._chain, self._chain_q, self._geometry)
        if not F_C.any():  # sampled port before the plant's first step: all zeros
            return np.zeros(6)  # (a weld carrying the tool is never exactly zero afterwards)
        R_WS = SensorRotation(x, self._chain, self._chain_q)
        # f = R f_pc + m g;  n = R n_pc + (p_Co − p_P) × R f_pc + (p_Cm − p_P) × m g
        f_pc_W = R_WS @ F_C[3:]
        out = np.empty(6)
        out[:3] = f_pc_W + self._weight
        out[3:] = (R_WS @ F_C[:3] + Cross(R_WS @ self._p_PS, f_pc_W)
                   + Cross(R_WS @ self._p_PCm, self._weight))
        return out

    def _CalcIdeal(self, context, output):
        output.SetFromVector(self.TrueWrench(context))

    def _Initialize(self, context, discrete_state):
        self._electronics.Reset()  # same noise on every run
        y0 = self._electronics.Initial(self.TrueWrench(context))
        x = np.zeros(discrete_state.get_vector(self._x).size())
        x[self._L["y"]] = y0
        discrete_state.set_value(self._x, x)
        taring = self._tare_until > 0.0
        discrete_state.set_value(self._out, np.zeros(6) if taring else y0)

    # y⁺ = α y + (1 − α) · Q(F_true + b + w),  w ~ N(0, σ²);  output y⁺ − ȳ_tare
    def _Update(self, context, discrete_state):
        e = self._electronics
        # the state on entry holds the current values (Drake's update buffer); updated in place
        x = discrete_state.get_mutable_value(self._x)
        out = discrete_state.get_mutable_value(self._out)
        if self._compiled is not None:
            F_C, q = self._WeldInputs(context)
            xi = e._rng.standard_normal(12 if e._drifting else 6)
            self._compiled(F_C, q, self._chain, self._chain_q, self._geometry, x, out,
                           self._electronics_rows, e._drift, xi, e._alpha, context.get_time(),
                           self._tare_until)
            return
        # The NumPy reference path (the same sample, step by step)
        L = self._L
        y = e.Next(x[L["y"]], self.TrueWrench(context))
        x[L["y"]] = y
        if self._tare_until < 0.0:  # no tare
            out[:] = y
        elif x[L["tare_done"]][0] > 0.5:  # tared: subtract the offset
            out[:] = y - x[L["offset"]]
        elif context.get_time() < self._tare_until - 1e-12:  # taring: accumulate, read zero
            x[L["tare_sum"]] += y
            x[L["tare_count"]] += 1.0
            if not np.isfinite(y).all():  # a faulty reading is never hidden by the tare
                out[:] = y
        else:  # the tare window is over: offset = mean reading over it
            offset = x[L["tare_sum"]] / max(x[L["tare_count"]][0], 1.0)
            x[L["offset"]] = offset
            x[L["tare_done"]] = 1.0
            out[:] = y - offset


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
        p_WP = X_WT @ self._p_TP
        f = np.zeros(3)
        n = np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            # contact_force() is the force on body B, applied at the contact point, in W.
            f_B = info.contact_force()
            if info.bodyA_index() == self._tool:
                f_tool_on_env = f_B  # force on B (environment) from A (tool)
            elif info.bodyB_index() == self._tool:
                f_tool_on_env = -f_B
            else:
                continue
            f += f_tool_on_env
            n += Cross(info.contact_point() - p_WP, f_tool_on_env)
        output.SetFromVector(np.concatenate([f, n]))
