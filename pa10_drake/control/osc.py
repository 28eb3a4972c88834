"""Conventional force-based operational space controller (paper Section II.A, eqs 3–16).

One rate T. At each sample, on the identified model (`osc_law.Tick`):

    τ = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ) + τ̂_friction(ṽ)                         (16)

with F from (8–12) and τ̂_friction the viscous + Coulomb estimate at the *measured*
velocity (the conventional scheme has no reference joint velocity), or at the trajectory's
q̇_traj = J̄ (I − Ω̄) ẋ_d (`friction_velocity: trajectory`). F_s may be low-passed
(`sensor_cutoff_hz`, 0 = raw), and the law's velocity too (`velocity_cutoff_hz`); with
`deflection_compensation` the law runs on the link-side estimate q̂ (`link_estimate.py`).
Force integral: clamped per axis, contact-loss policy from the gains
(`opspace.ForceIntegralStep`). Torque clamped to the effort limits, held between samples. An
optional `motion_stiffness_scale` s (an operator's live slider) scales K_mp by s and K_md by
√s (`osc_law`). The tick is one compiled call (`ConventionalTick`).

.. pydrake_system::
    name: osc
    input_ports:
    - measured_state ([q̃; ṽ], 14)
    - measured_wrench (F_s, 6)
    - task_reference (pose, twist, acceleration, wrench, selection, frame, posture, …:
      `common/task_reference.py`, 57; the task reference source's port of that name)
    - motion_stiffness_scale (s, 1, optional: 1 when unconnected)
    output_ports:
    - actuation (τ, 7)
    - controller_state ([∫(F_d − F_s) (6); F_s filtered (6); τ (7); ṽ filtered (7)])
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from pydrake.systems.framework import LeafSystem

from pa10_drake.common.compiled import Bound, Compiled
from pa10_drake.common.config_check import CheckChoice, CheckNonNegative, CheckPositive
from pa10_drake.common.filters import LowPassCoefficient
from pa10_drake.common.records import Layout, MakeRecord, RecordType, Size
from pa10_drake.common.task_reference import TASK_REFERENCE_SIZE
from pa10_drake.control import osc_law
from pa10_drake.control.link_estimate import SPRING_CURVE, SpringCurveRecord, UsesLinkEstimate
from pa10_drake.control.osc_gains import OscFields
from pa10_drake.control.osc_law import NewSelection
from pa10_drake.control.sampled import (
    CheckFinite,
    DeclareSampledTorque,
    FrictionVelocity,
    SensorFault,
)
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig
from pa10_drake.model.friction_estimate import (
    FrictionEstimateArrays,
    FrictionEstimateConfig,
    ViscousCoulomb,
)
from pa10_drake.model.identified_model import IdentifiedModel

N = 7


@dataclass
class Osc(OscFields):
    """`controller: !Osc {...}` — the conventional OSC (one rate, eqs 8–16). `gains`,
    `sensor_cutoff_hz` (0: none), `friction_compensation_scale` and
    `deflection_compensation` are the fields both OSCs have (`osc_gains.OscFields`)."""

    period: float = 1e-3  # [s]
    friction_compensation: bool = True  # eq (16) τ̂_friction at the measured velocity
    # where τ̂_friction is evaluated: "measured" ṽ (eq 16) or "trajectory" q̇ = J̄ Ω ẋ_d
    friction_velocity: str = "measured"
    # [Hz] low-pass on the measured velocity the law's damping uses (0: none)
    velocity_cutoff_hz: float = 0.0

    kind: ClassVar[str] = "osc"  # the name in summaries and diagram names
    # The string field's choices (`common/records.py`)
    CHOICES: ClassVar[dict] = {"friction_velocity": FrictionVelocity}

    def __post_init__(self):
        super().__post_init__()
        CheckPositive("", "period", self.period)
        CheckNonNegative("", "velocity_cutoff_hz", self.velocity_cutoff_hz)
        CheckChoice("", "friction_velocity", self.friction_velocity, ["measured", "trajectory"])


# The tick's parameters: every `Osc` field under its own name, and what the system derives
PARAMS = RecordType(Osc, extra=(
    ("sensor_alpha", ()),  # F_s low-pass coefficient at T (0: none)
    ("velocity_alpha", ()),  # ṽ low-pass coefficient at T (0: none)
    ("link_estimate", "?"),  # the law on q̂ (deflection compensation)
    ("curve", SPRING_CURVE),  # the identified drive stiffness
    ("use_friction", "?"),  # τ̂_f on (friction_compensation and an enabled estimate)
    ("coulomb", (N,)), ("viscous", (N,)), ("sign_width", ()),  # s_f τ̂_f's F̂c, σ̂2, w
    ("tau_max", (N,)),  # [N·m] effort limits
))
# The discrete state (and `controller_state`)
STATE = Layout("ConventionalState", (("integral", 6), ("F_s", 6), ("tau", N), ("v_law", N)))


def ConventionalParams(config: Osc, model: IdentifiedModel,
                       friction_estimate: FrictionEstimateConfig,
                       drive_estimate: DriveStiffnessEstimateConfig | None = None) -> np.ndarray:
    """The `PARAMS` record of a configured conventional OSC."""
    Fc, sigma2, width = FrictionEstimateArrays(friction_estimate)
    s_f = config.friction_compensation_scale
    return MakeRecord(
        PARAMS, config,
        sensor_alpha=(LowPassCoefficient(config.sensor_cutoff_hz, config.period)
                      if config.sensor_cutoff_hz > 0 else 0.0),
        velocity_alpha=(LowPassCoefficient(config.velocity_cutoff_hz, config.period)
                        if config.velocity_cutoff_hz > 0 else 0.0),
        link_estimate=UsesLinkEstimate(config.deflection_compensation, drive_estimate),
        curve=SpringCurveRecord(drive_estimate),
        use_friction=config.friction_compensation and friction_estimate.enabled,
        coulomb=s_f * Fc, viscous=s_f * sigma2, sign_width=width, tau_max=model.effort_limit)


@Compiled
def ConventionalTick(params, chain, x, F_raw, task_reference, stiffness_scale, selection,
                     state):
    """The conventional OSC's tick, in place on its state (`STATE`): F_s and the law's
    velocity low-passed, τ_OSC (8–15) at (q̃ or q̂, v_law), + τ̂_f (16) at ṽ or q̇_traj,
    clamped to ±τ_max. Returns 0, or `osc_law.CheckInputs`' code (nothing done)."""
    code = osc_law.CheckInputs(x, F_raw, stiffness_scale)
    if code:
        return code
    p, chain = params[0], chain[0]
    # F_s⁺ = α F_s + (1 − α) F_raw (α = 0: the raw sensor)
    F_s = p.sensor_alpha * state[STATE.F_s] + (1.0 - p.sensor_alpha) * F_raw
    # The law's velocity, optionally low-passed: v_f⁺ = α_v v_f + (1 − α_v) ṽ
    v = x[N:]
    v_law = (p.velocity_alpha * state[STATE.v_law] + (1.0 - p.velocity_alpha) * v
             if p.velocity_alpha != 0.0 else v)
    # The law's joint angles: the link side q̂ (deflection compensation) or the encoders' q̃
    q = osc_law.LawState(chain, x, F_raw, p.link_estimate, p.curve)[:N]
    ref = osc_law.References(task_reference)
    Omega, Omega_bar = osc_law.Selection(selection, ref.force_selection, ref.task_frame)
    # τ_OSC of eqs 8–15 (`osc_law.Tick`)
    tick = osc_law.Tick(p.gains, p.period, chain, q, v_law, F_s, ref, state[STATE.integral],
                        Omega, Omega_bar, stiffness_scale[0])
    tau = tick.tau
    if p.use_friction:
        # τ̂_f at ṽ (eq 16), or at q̇_traj = J̄ (I − Ω̄) ẋ_d
        v_f = (osc_law.TrajectoryVelocity(tick.terms.J_bar, tick.Omega_bar,
                                          ref.velocity_desired)
               if p.friction_velocity == FrictionVelocity.TRAJECTORY else v)
        # τ = τ_OSC + τ̂_f   (16)
        tau = tau + ViscousCoulomb(v_f, p.coulomb, p.viscous, p.sign_width)
    state[STATE.integral], state[STATE.F_s] = tick.integral, F_s
    state[STATE.tau] = np.minimum(np.maximum(tau, -p.tau_max), p.tau_max)
    state[STATE.v_law] = v_law
    return 0


# ----------------------------------------------------------------------------------------
# The inputs both OSCs read

# The operator's input an OSC may read (`viewing/live_controls.py`); optional.
STIFFNESS_SCALE_PORT = "motion_stiffness_scale"


class TaskInputs:
    """The input ports both OSCs declare — `measured_state`, `measured_wrench`, the
    `task_reference` vector (`common/task_reference.py`, the reference source's port) and the
    optional `motion_stiffness_scale` s (refused unless finite and > 0) — and their read at a
    tick."""

    def __init__(self, system: LeafSystem):
        self._x = system.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._F = system.DeclareVectorInputPort(name="measured_wrench", size=6)
        self._ref = system.DeclareVectorInputPort(name="task_reference",
                                                  size=TASK_REFERENCE_SIZE)
        self._scale = system.DeclareVectorInputPort(name=STIFFNESS_SCALE_PORT, size=1)
        self._one = np.ones(1)  # s when unconnected

    def Read(self, context) -> tuple:
        """(x, F_s, the task reference, [s]), s = 1 when its port is unconnected. The tick
        checks them (`osc_law.CheckInputs`)."""
        return (self._x.Eval(context), self._F.Eval(context), self._ref.Eval(context),
                self._scale.Eval(context) if self._scale.HasValue(context) else self._one)

    def RaiseFault(self, code: int, context) -> None:
        """The exception of a tick's refusal (`osc_law.CheckInputs`' code): SensorFault naming
        the port and entry, or ValueError for a stiffness scale that is not > 0."""
        t = context.get_time()
        if code == osc_law.SCALE_NOT_POSITIVE:
            s = self._scale.Eval(context)
            CheckFinite(STIFFNESS_SCALE_PORT, s, t)
            raise ValueError(f"{STIFFNESS_SCALE_PORT}: {s[0]} must be > 0")
        name, port = {osc_law.STATE_NOT_FINITE: ("measured_state", self._x),
                      osc_law.WRENCH_NOT_FINITE: ("measured_wrench", self._F)}[code]
        CheckFinite(name, port.Eval(context), t)
        raise SensorFault(f"'{name}' not finite at t = {t:.4f} s")


class OperationalSpaceController(LeafSystem):
    """The conventional OSC (module docstring)."""

    def __init__(self, config: Osc, model: IdentifiedModel,
                 friction_estimate: FrictionEstimateConfig,
                 drive_estimate: DriveStiffnessEstimateConfig | None = None):
        super().__init__()
        self._params = ConventionalParams(config, model, friction_estimate, drive_estimate)
        self._chain = model.chain
        self._selection = NewSelection()
        self._inputs = TaskInputs(self)
        self._state = DeclareSampledTorque(self, size=Size(STATE), tau=STATE.tau,
                                           period=config.period, update=self._Update)
        # The compiled tick, loaded now (build time), not in the run's first step
        self._compiled = Bound(ConventionalTick, self._params, self._chain, np.zeros(2 * N),
                               np.zeros(6), osc_law.StillReference(), np.ones(1), NewSelection(),
                               np.zeros(Size(STATE)))
        self.use_compiled_tick(True)

    def use_compiled_tick(self, enabled: bool) -> None:
        """`ConventionalTick` compiled (the default) or its `py_func`, the same source
        uncompiled (the laws it calls stay compiled)."""
        self._tick = self._compiled if enabled else ConventionalTick.py_func

    # τ_k = clamp(Jᵀ F + N (τ_null + ĝ) + τ̂_f(ṽ)), eq 16, F from eqs 8–12
    def _Update(self, context, discrete_state):
        x, F_raw, ref, s = self._inputs.Read(context)
        code = self._tick(self._params, self._chain, x, F_raw, ref, s, self._selection,
                          discrete_state.get_mutable_value(self._state))
        if code:
            self._inputs.RaiseFault(code, context)


def MakeOsc(config: Osc, model: IdentifiedModel, friction_estimate: FrictionEstimateConfig,
            drive_estimate: DriveStiffnessEstimateConfig | None = None):
    """The conventional OSC system (with `deflection_compensation` its law runs on q̂)."""
    return OperationalSpaceController(config, model, friction_estimate, drive_estimate)
