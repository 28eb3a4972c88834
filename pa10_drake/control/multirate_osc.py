"""The multi-rate OSC (paper Section II.B, Fig 2): outer OSC + model integration at Δt,
inner joint-velocity computed-torque PI at δt = Δt / k. The laws are in `osc_law` (8–15)
and `multirate_law` (18–21); these systems read ports, call the compiled ticks
(`multirate_law.OuterTick`, `InnerTick`) and hold the results.

Outer loop (`OuterOsc`), at t_k = k Δt, from the measured state (q, q̇) — the link-side
estimate q̂ with `deflection_compensation` (`link_estimate.py`) — and F_s:

    τ_OSC = Jᵀ F + (I − Jᵀ J̄ᵀ)(τ_null + ĝ)                      (8–13, `osc_law`)
    q̈     = Â⁻¹ (τ_OSC − Ĉ − Ĝ − Jᵀ F_s)                          (20)

It holds, as named signals for the inner loop: q̇ at the sample and q̈ (the reference
q̇_desired(t_k + τ) = q̇ + q̈ τ of the Euler step (21), and the feed-forward q̈_desired = q̈),
t_k, and the model terms Â, Ĉ + Ĝ, Jᵀ F_s and P_f = J̄ Ω̄ J (they change little over Δt; this
keeps the inner tick free of model calls). Over the period the inner loop follows either the
held end value (`reference_mode: hold`: q̇_desired = q̇ + q̈ Δt, the paper's form) or the model
trajectory (`interpolate`: q̇_desired(t) = q̇ + q̈ (t − t_k)).

Inner loop (`InnerVelocityLoop`), at every δt:

    e        = q̇_desired − ṽ
    u        = q̈_desired + K_P e + K_I ∫e dt                         (19)
    τ_JSC    = Â u + Ĉ + Ĝ + τ̂_fric + Jᵀ F_s                         (18)

- τ̂_fric: the viscous + Coulomb estimate at the reference velocity q̇_desired (default:
  free of encoder noise, the paper's motivation) or at ṽ (`friction_velocity: measured`).
- Anti-windup: the integral is clamped per joint and not integrated on a joint whose torque
  is saturated in the error's direction. `integral_policy: carry` keeps ∫e across outer
  periods (the paper); `reset` zeroes it at each new outer sample.
- Before the first outer sample (the instant t = 0) the inner loop holds the arm,
  τ = Ĉ + Ĝ at the measured state.

Force path (`improved_force_path`, docs/multirate.md; `false` runs the plain paper law):
- the outer loop low-passes F_s (`sensor_cutoff_hz`) and the inner loop uses *that* held
  value in Jᵀ F_s, so eq 18 cancels exactly the Jᵀ F_s that eq 20 removed, instead of
  feeding the raw sensor (and the tool's inertial force) back at the inner rate;
- along force-controlled task directions the inner loop is split with P_f = J̄ Ω̄ J:
  e_f = P_f e, e_m = e − e_f, u = q̈_desired + K_P (e_m + s e_f) + K_I ∫ (e_m + s_I e_f),
  s = `force_axis_inner_scale`, s_I = `force_axis_integral_scale` (default 0).
  Against a stiff wall an inner integral of e_f is a second integrator of the force error
  (through the wall's stiffness) in series with the outer force PI, and gives a slow,
  poorly damped force oscillation; the outer force PI alone owns the force axes;
- at contact engagement (force selection switching on) the inner integral is reset.

.. pydrake_system::
    name: multirate_osc
    input_ports:
    - measured_state ([q̃; ṽ], 14)
    - measured_wrench (F_s, 6)
    - task_reference (the task references, as `osc`)
    - motion_stiffness_scale (s, 1, optional: 1 when unconnected; as `osc`)
    output_ports:
    - actuation (τ, 7 [N·m])
    - outer_sample (the outer loop's held signals and state, `multirate_law.SAMPLE`)
    - sample_velocity (q̇ at t_k, 7 [rad/s]) · model_acceleration (q̈ of eq 20, 7 [rad/s²])
    - inner_integral (∫e, 7 [rad])
"""

from dataclasses import dataclass, field
from typing import ClassVar, Optional

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer

from pa10_drake.common.compiled import Bound
from pa10_drake.common.config_check import (
    CheckChoice,
    CheckLength,
    CheckNonNegative,
    CheckPositive,
    ConfigError,
)
from pa10_drake.common.filters import LowPassCoefficient
from pa10_drake.common.records import ChoiceNames, MakeRecord, Pack, RecordType, Size
from pa10_drake.control.link_estimate import SPRING_CURVE, SpringCurveRecord, UsesLinkEstimate
from pa10_drake.control.multirate_law import (
    INNER_STATE,
    SAMPLE,
    InnerTick,
    IntegralPolicy,
    OuterTick,
    ReferenceMode,
)
from pa10_drake.control.osc import TaskInputs
from pa10_drake.control.osc_gains import OscFields
from pa10_drake.control.osc_law import NewSelection, StillReference
from pa10_drake.control.sampled import FRICTION_VELOCITIES, CheckFinite, FrictionVelocity
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig
from pa10_drake.model.friction_estimate import FrictionEstimateArrays, FrictionEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel

N = 7


@dataclass
class MultirateOsc(OscFields):
    """`controller: !MultirateOsc {...}` — the multi-rate OSC (outer eqs 8–13, 20–21 at Δt;
    inner eqs 18–19 at δt). `gains` (paper: K_mp = 4000, K_md = 120), the F_s low-pass
    `sensor_cutoff_hz`, `friction_compensation_scale` and `deflection_compensation` are the
    fields both OSCs have (`osc_gains.OscFields`)."""

    outer_period: float = 2e-3  # [s] Δt (500 Hz)
    inner_period: float = 5e-4  # [s] δt (2 kHz), Δt / δt must be an integer
    # Inner PI per joint (acceleration units: the torque scales with Â, so the light wrist
    # joints need larger K_P, K_I to break stiction as fast as the heavy ones). Tuned on
    # Fig 4/5: uniform 150 / 4000 gave Fig 4 RMS 0.122 mm, these 0.084 mm.
    inner_kp: list[float] = field(  # K_P [1/s]
        default_factory=lambda: [200.0, 200.0, 300.0, 300.0, 400.0, 400.0, 400.0]
    )
    inner_ki: list[float] = field(  # K_I [1/s²]
        default_factory=lambda: [1e4, 1e4, 2e4, 2e4, 4e4, 4e4, 4e4]
    )
    inner_integral_limit: list[float] = field(default_factory=lambda: [0.01] * N)  # [rad]
    # Reference over the outer period: "hold" (paper: q̇_d = q̇ + q̈ Δt held) or
    # "interpolate" (q̇_d(t) = q̇ + q̈ (t − t_k)). Measured (default truth): hold gives Fig 4
    # RMS 0.071 mm vs 0.093, Fig 6 ratio 1.23 vs 1.9, Fig 7 1 N std 0.030 N vs 0.040.
    reference_mode: str = "hold"
    # τ̂_f of eq (18) evaluated at the "reference" joint velocity q̇_desired, the "measured"
    # one, or the "trajectory"'s q̇_traj = J̄ Ω ẋ_d (motion axes; control/sampled.py)
    friction_velocity: str = "reference"
    # ∫(q̇_d − q̇) across outer periods: "carry" (paper) or "reset" at each outer sample.
    integral_policy: str = "carry"
    # Force path (docs/multirate.md); `improved_force_path: false` runs the plain paper law.
    improved_force_path: bool = True
    sensor_cutoff_hz: float = 30.0  # [Hz] low-pass on F_sensor in the Jᵀ F_sensor terms
    force_axis_inner_scale: float = 1.0  # [-] inner K_P scale along force directions
    force_axis_integral_scale: float = 0.0  # [-] inner K_I scale along force directions

    # Flexible drives (docs/multirate.md, "Flexible drives"). Collocated inner PI in torque
    # units, (18'): null keeps the paper's Â (K_P e + K_I ∫e); lists replace it by
    # D e + D_I ∫e on each joint's own motor (K_P, K_I then unused).
    collocated_kd: Optional[list[float]] = None  # D [N·m·s/rad]
    collocated_ki: Optional[list[float]] = None  # D_I [N·m/rad]
    feedforward_cutoff_hz: float = 0.0  # [Hz] low-pass on q̈_desired in eqs 18/19 (0: none)

    kind: ClassVar[str] = "multirate_osc"  # the name in summaries and diagram names
    # The string fields' choices and the optional lists' shapes (`common/records.py`)
    CHOICES: ClassVar[dict] = {"reference_mode": ReferenceMode,
                               "friction_velocity": FrictionVelocity,
                               "integral_policy": IntegralPolicy}
    RECORD_SHAPES: ClassVar[dict] = {"collocated_kd": (N,), "collocated_ki": (N,)}

    def __post_init__(self):
        super().__post_init__()
        CheckPositive("", "outer_period", self.outer_period)
        CheckPositive("", "inner_period", self.inner_period)
        for name in ("inner_kp", "inner_ki", "inner_integral_limit"):
            CheckLength("", name, getattr(self, name), N)
            CheckNonNegative("", name, getattr(self, name))
        CheckChoice("", "reference_mode", self.reference_mode, ChoiceNames(ReferenceMode))
        CheckChoice("", "friction_velocity", self.friction_velocity, FRICTION_VELOCITIES)
        CheckChoice("", "integral_policy", self.integral_policy, ChoiceNames(IntegralPolicy))
        CheckNonNegative("", "force_axis_inner_scale", self.force_axis_inner_scale)
        CheckNonNegative("", "force_axis_integral_scale", self.force_axis_integral_scale)
        if (self.collocated_kd is None) != (self.collocated_ki is None):
            raise ConfigError("collocated_kd/collocated_ki: give both (the collocated inner "
                              "PI) or neither (the paper's Â-scaled K_P, K_I)")
        for name in ("collocated_kd", "collocated_ki"):
            if getattr(self, name) is not None:
                CheckLength("", name, getattr(self, name), N)
                CheckNonNegative("", name, getattr(self, name))
        CheckNonNegative("", "feedforward_cutoff_hz", self.feedforward_cutoff_hz)


# The ticks' parameters: every `MultirateOsc` field under its own name, and what the systems
# derive from them and from the model's estimates
PARAMS = RecordType(MultirateOsc, extra=(
    ("sensor_alpha", ()),  # F_s low-pass coefficient at Δt (0: none)
    ("feedforward_beta", ()),  # q̈_ff low-pass coefficient at δt (0: none)
    ("collocated", "?"),  # the collocated inner law (18')
    ("link_estimate", "?"),  # the outer law on q̂ (deflection compensation)
    ("curve", SPRING_CURVE),  # the identified drive stiffness
    ("coulomb", (N,)), ("viscous", (N,)), ("sign_width", ()),  # s_f τ̂_f's F̂c, σ̂2, w
    ("tau_max", (N,)),  # [N·m] effort limits
))


def MultirateParams(config: MultirateOsc, model: IdentifiedModel,
                    friction_estimate: FrictionEstimateConfig,
                    drive_estimate: DriveStiffnessEstimateConfig | None = None) -> np.ndarray:
    """The `PARAMS` record of a configured multi-rate OSC."""
    Fc, sigma2, width = FrictionEstimateArrays(friction_estimate)
    s_f = config.friction_compensation_scale
    return MakeRecord(
        PARAMS, config,
        sensor_alpha=(LowPassCoefficient(config.sensor_cutoff_hz, config.outer_period)
                      if (config.improved_force_path and config.sensor_cutoff_hz > 0) else 0.0),
        feedforward_beta=(LowPassCoefficient(config.feedforward_cutoff_hz, config.inner_period)
                          if config.feedforward_cutoff_hz > 0 else 0.0),
        collocated=config.collocated_kd is not None,
        link_estimate=UsesLinkEstimate(config.deflection_compensation, drive_estimate),
        curve=SpringCurveRecord(drive_estimate),
        coulomb=s_f * Fc, viscous=s_f * sigma2, sign_width=width, tau_max=model.effort_limit)


def EmptyOuterSample() -> np.ndarray:
    """What the outer loop holds before its first sample (`SAMPLE`, not sampled)."""
    return Pack(SAMPLE, A=np.eye(N))


class OuterOsc(LeafSystem):
    """Outer loop at Δt: OSC torque (eqs 8–13) and model acceleration (eq 20) (module
    docstring).

    Discrete state: the held sample `outer_sample` (`multirate_law.SAMPLE`: sampled, t_k, q̇,
    q̈, Â, Ĉ + Ĝ, Jᵀ F_s, J, P_f, force active, q̇_traj; then its own ∫(F_d − F_s) of eq
    (12) and the filtered F_s), also the output port of that name. The tick is one call of
    `multirate_law.OuterTick`, the link-side estimate included.
    """

    def __init__(self, config: MultirateOsc, model: IdentifiedModel,
                 drive_estimate: DriveStiffnessEstimateConfig | None = None):
        super().__init__()
        self._params = MultirateParams(config, model, FrictionEstimateConfig(), drive_estimate)
        self._chain = model.chain
        self._selection = NewSelection()
        self._inputs = TaskInputs(self)
        self._sample = self.DeclareDiscreteState(EmptyOuterSample())
        self.DeclareStateOutputPort("outer_sample", self._sample)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=config.outer_period, offset_sec=0.0, update=self._Update
        )
        # The compiled tick, loaded now (build time), not in the run's first step
        self._compiled = Bound(OuterTick, self._params, self._chain, np.zeros(2 * N),
                               np.zeros(6), StillReference(), np.ones(1), 0.0, NewSelection(),
                               EmptyOuterSample())
        self.use_compiled_tick(True)

    def use_compiled_tick(self, enabled: bool) -> None:
        """`multirate_law.OuterTick` compiled (the default) or its `py_func`, the same source
        uncompiled (the laws it calls stay compiled)."""
        self._tick = self._compiled if enabled else OuterTick.py_func

    # τ_OSC from eqs 8–13;  q̈ = Â⁻¹(τ_OSC − Ĉ − Ĝ − Jᵀ F_s), eq 20
    def _Update(self, context, discrete_state):
        x, F_raw, ref, s = self._inputs.Read(context)
        code = self._tick(self._params, self._chain, x, F_raw, ref, s, context.get_time(),
                          self._selection, discrete_state.get_mutable_value(self._sample))
        if code:
            self._inputs.RaiseFault(code, context)


class InnerVelocityLoop(LeafSystem):
    """Inner loop at δt: joint-velocity computed-torque PI (18–19) (module docstring).

    Discrete state: the held torque (7, output `actuation`) and `multirate_law.INNER_STATE`
    [∫e (7, output `inner_integral`); q̈_ff (7); what it last saw of the outer loop: t_k,
    force active]. The tick is one call of `multirate_law.InnerTick`.
    """

    def __init__(self, config: MultirateOsc, model: IdentifiedModel,
                 friction_estimate: FrictionEstimateConfig):
        super().__init__()
        self._params = MultirateParams(config, model, friction_estimate)
        self._chain = model.chain
        self._improved = config.improved_force_path
        self._interpolate = config.reference_mode == "interpolate"
        self._x_port = self.DeclareVectorInputPort(name="measured_state", size=2 * N)
        self._F_port = self.DeclareVectorInputPort(name="measured_wrench", size=6)
        self._sample_port = self.DeclareVectorInputPort(name="outer_sample",
                                                        size=Size(SAMPLE))
        self._tau = self.DeclareDiscreteState(N)
        self._state = self.DeclareDiscreteState(Size(INNER_STATE))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=config.inner_period, offset_sec=0.0, update=self._Update
        )
        self.DeclareStateOutputPort("actuation", self._tau)
        self.DeclareVectorOutputPort(
            name="inner_integral", size=N, calc=self._CalcIntegral,
            prerequisites_of_calc={self.xd_ticket()})
        self._F_zero = np.zeros(6)
        # The compiled tick, loaded now (build time), not in the run's first step
        self._compiled = Bound(InnerTick, self._params, self._chain, np.zeros(2 * N),
                               EmptyOuterSample(), self._F_zero, 0.0, np.zeros(N),
                               np.zeros(Size(INNER_STATE)))
        self.use_compiled_tick(True)

    def use_compiled_tick(self, enabled: bool) -> None:
        """`multirate_law.InnerTick` compiled (the default) or its `py_func`."""
        self._tick = self._compiled if enabled else InnerTick.py_func

    def _CalcIntegral(self, context, output):
        output.SetFromVector(
            context.get_discrete_state(self._state).get_value()[INNER_STATE.integral])

    # u = q̈_d + K_P e + K_I ∫e, eq 19;  τ = Â u + Ĉ + Ĝ + τ̂_f + Jᵀ F_s, eq 18
    def _Update(self, context, discrete_state):
        x = self._x_port.Eval(context)
        # t is read by the interpolating reference only; the raw F_s by the paper's law only
        code = self._tick(self._params, self._chain, x, self._sample_port.Eval(context),
                          self._F_zero if self._improved else self._F_port.Eval(context),
                          context.get_time() if self._interpolate else 0.0,
                          discrete_state.get_mutable_value(self._tau),
                          discrete_state.get_mutable_value(self._state))
        if code:
            CheckFinite("measured_state", x, context.get_time())


def MakeMultirateOsc(config: MultirateOsc, model: IdentifiedModel,
                     friction_estimate: FrictionEstimateConfig,
                     drive_estimate: DriveStiffnessEstimateConfig | None = None) -> Diagram:
    """The outer and inner loops as one controller Diagram with the conventional ports; with
    `deflection_compensation` the outer loop's law runs on q̂ (the inner loop keeps the
    motors' own velocity). The sample's fields are split (a Demultiplexer, evaluated only
    when read) for the exported `sample_velocity` and `model_acceleration`."""
    builder = DiagramBuilder()
    outer = builder.AddNamedSystem("outer_osc", OuterOsc(config, model, drive_estimate))
    inner = builder.AddNamedSystem("inner_loop",
                                   InnerVelocityLoop(config, model, friction_estimate))
    builder.Connect(outer.GetOutputPort("outer_sample"), inner.GetInputPort("outer_sample"))
    for name in ("measured_state", "measured_wrench"):
        builder.ExportInput(inner.GetInputPort(name), name)
        builder.ConnectInput(name, outer.GetInputPort(name))
    for i in range(outer.num_input_ports()):
        port = outer.get_input_port(i)
        if port.get_name() not in ("measured_state", "measured_wrench"):
            builder.ExportInput(port, port.get_name())
    sizes = [1 if isinstance(i, int) else i.stop - i.start for i in SAMPLE]
    fields = builder.AddNamedSystem("outer_sample_fields", Demultiplexer(sizes))
    builder.Connect(outer.GetOutputPort("outer_sample"), fields.get_input_port())
    builder.ExportOutput(inner.GetOutputPort("actuation"), "actuation")
    builder.ExportOutput(outer.GetOutputPort("outer_sample"), "outer_sample")
    for name, field_name in (("sample_velocity", "v"), ("model_acceleration", "qdd")):
        builder.ExportOutput(fields.get_output_port(SAMPLE._fields.index(field_name)), name)
    builder.ExportOutput(inner.GetOutputPort("inner_integral"), "inner_integral")
    diagram = builder.Build()
    diagram.set_name("multirate_osc")
    return diagram
