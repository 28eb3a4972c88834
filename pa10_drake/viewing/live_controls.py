"""An operator's hands on a running experiment: Meshcat sliders as a source system, and the
pause and stop buttons.

`LiveControls` is the source of the operator's inputs to the task-space controllers:

    force_target            f_target [N] (N·m on a moment axis) → reference `force_target`
    motion_stiffness_scale  s [-] → the OSC's `motion_stiffness_scale`: K_mp ← s K_mp,
                            K_md ← √s K_md (`control/osc_law.py`)
    null_amplitude          a [rad] → reference `null_amplitude`: q_rest(t) = q_rest₀ +
                            a sin(2πft + φ) e_j (`references/task.py`)

Each output is one discrete state (held, zero-order hold), initialised to the scenario's value
(f_target = `task_reference.force_target`, s = 1, a = `task_reference.null_amplitude`). With
a Meshcat the system adds one slider per input (the force target only when the task has a
force set-point) and samples them once per controller period T, one plant step h before each
controller sample (offset T − h; T / 2 when T = h):

    x⁺ = slider values          at t = kT + offset

so a value set at time t reaches the controller at its next sample, within T. Without a
Meshcat no update is declared: the diagram is the same, and the scenario's values hold. The
states are logged (`log.npz`: `force_target`, `motion_stiffness_scale`, `null_amplitude`).

Slider ranges (`visualization.controls`): the force target from 0 to twice the scenario's (at
least 10, at most half of `safety.max_contact_force`); s over `stiffness_scale_range`, its
upper end lowered to where the sampled motion loop stays stable (`CheckSampledPd` at s K_mp,
√s K_md); a within ± max(2 |a|, 0.5) rad.

`RunButtons` adds "Pause" and "Stop" buttons and is polled by the run's simulator monitor
(`runner._Simulate`): Pause holds the simulation (the button becomes "Resume"), Stop asks the
run's `RunControl` for status "stopped"; the run then ends cleanly and writes its results.

.. pydrake_system::
    name: live_controls
    output_ports:
    - force_target (1 [N])
    - motion_stiffness_scale (1 [-])
    - null_amplitude (1 [rad])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydrake.systems.framework import LeafSystem

from pa10_drake.common.config_check import ConfigError
from pa10_drake.control.multirate_osc import MultirateOsc
from pa10_drake.control.stability import CheckSampledPd

PORTS = ("force_target", "motion_stiffness_scale", "null_amplitude")
PAUSE, RESUME, STOP = "Pause", "Resume", "Stop"
PAUSE_KEY = "KeyP"  # the keyboard shortcut of Pause / Resume


@dataclass(frozen=True)
class Slider:
    """One Meshcat slider feeding the output port `port`."""

    port: str
    label: str
    low: float
    high: float
    step: float
    value: float


def _Step(span: float) -> float:
    """A round slider step giving ≥ 100 steps over `span`."""
    return 10.0 ** math.floor(math.log10(span / 100.0))


def StableStiffnessScale(controller, s_max: float) -> float:
    """The largest s ≤ s_max for which the sampled motion loop at s K_mp, √s K_md stays
    stable (the Jury test of `CheckSampledPd`), by bisection from s = 1 (always stable: the
    scenario passed its check)."""
    g = controller.gains
    period = controller.outer_period if isinstance(controller, MultirateOsc) \
        else controller.period

    def Stable(s: float) -> bool:
        try:
            CheckSampledPd("", [s * k for k in g.kp_motion],
                           [math.sqrt(s) * k for k in g.kd_motion], period)
        except ConfigError:
            return False
        return True

    if Stable(s_max):
        return s_max
    lo, hi = 1.0, s_max
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if Stable(mid) else (lo, mid)
    return lo


def LiveSliders(scenario) -> tuple[dict, list[Slider]]:
    """({port: the scenario's value}, the sliders) of a task-space scenario (module
    docstring)."""
    ref = scenario.task_reference
    controls = scenario.visualization.controls
    values = {"force_target": ref.force_target, "motion_stiffness_scale": 1.0,
              "null_amplitude": ref.null_amplitude}
    sliders = []
    if ref.force_enabled:
        f = ref.force_target
        high = controls.force_target_max or min(max(2.0 * abs(f), 10.0),
                                                0.5 * scenario.safety.max_contact_force)
        high = max(high, abs(f))
        low, high = (0.0, high) if f >= 0 else (-high, 0.0)
        unit = "N" if ref.force_axis < 3 else "N·m"
        sliders.append(Slider("force_target", f"force target [{unit}]", low, high,
                              _Step(high - low), f))
    lo, hi = controls.stiffness_scale_range
    hi = StableStiffnessScale(scenario.controller, hi)
    # Labels short enough for Meshcat's panel (≈ 16 characters show)
    sliders.append(Slider("motion_stiffness_scale", "stiffness ×s", lo, hi, 0.01, 1.0))
    a = ref.null_amplitude
    a_max = max(controls.null_amplitude_max or max(2.0 * abs(a), 0.5), abs(a))
    sliders.append(Slider(
        "null_amplitude",
        f"null q{ref.null_joint + 1} amp. [rad]",
        -a_max, a_max, 0.01, a))
    return values, sliders


def SampleOffset(period: float, plant_step: float) -> float:
    """One plant step before each controller sample (half a period when they coincide)."""
    return period - plant_step if period > plant_step + 1e-12 else 0.5 * period


class LiveControls(LeafSystem):
    """The operator's inputs, from Meshcat sliders or held at the scenario's values (module
    docstring)."""

    def __init__(self, values: dict, sliders: list[Slider], period: float, offset: float,
                 meshcat=None):
        """
        Args:
            values: {port: initial value} for every port of `PORTS`.
            sliders: the sliders to add (only with a Meshcat).
            period, offset: when the sliders are sampled [s].
            meshcat: the Meshcat the sliders live in, or None (values held).
        """
        super().__init__()
        self._meshcat = meshcat
        self._state = {}
        for name in PORTS:
            self._state[name] = self.DeclareDiscreteState([float(values[name])])
            self.DeclareStateOutputPort(name, self._state[name])
        self._sliders = list(sliders) if meshcat is not None else []
        for s in self._sliders:
            meshcat.AddSlider(s.label, s.low, s.high, s.step, s.value)
        if self._sliders:
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=offset,
                                                    update=self._Update)

    def sliders(self) -> list[Slider]:
        return list(self._sliders)

    # x⁺ = slider values
    def _Update(self, context, discrete_state):
        for s in self._sliders:
            value = self._meshcat.GetSliderValue(s.label)
            if value != context.get_discrete_state(self._state[s.port]).GetAtIndex(0):
                discrete_state.get_mutable_vector(self._state[s.port]).SetAtIndex(0, value)


class RunButtons:
    """Pause / Resume and Stop in Meshcat, polled by the run's monitor (module docstring)."""

    def __init__(self, meshcat, control):
        self._meshcat = meshcat
        self._control = control
        self.paused = False
        meshcat.AddButton(PAUSE, PAUSE_KEY)
        meshcat.AddButton(STOP)

    def Poll(self) -> None:
        """Reads the clicks since the last poll: Pause ↔ Resume, Stop → `RunControl`."""
        m = self._meshcat
        if self._meshcat.GetButtonClicks(STOP) > 0:
            self._control.Request("stopped", "stopped from Meshcat")
        name = RESUME if self.paused else PAUSE
        if m.GetButtonClicks(name) > 0:
            m.DeleteButton(name)
            self.paused = not self.paused
            m.AddButton(RESUME if self.paused else PAUSE, PAUSE_KEY)

    def Remove(self) -> None:
        """Takes the buttons away (the run is over: they would do nothing)."""
        for name in (PAUSE, RESUME, STOP):
            self._meshcat.DeleteButton(name, strict=False)
