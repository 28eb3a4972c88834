"""The default truth's plant-rate system: the 7 drive units with their motor encoders and the
wrist F/T sensor, stepped in one update per plant step (one compiled call), and the
contact-wrench truth.

At every plant step h (periodic update, offset 0), from the plant's outputs at that instant:

- the drive units (amplifier, motor, motor-side LuGre friction, harmonic-drive spring) and
  their motor encoders — `drive_unit.py` holds the equations, `DriveUnitsModel` the law;
- the wrist F/T sensor, every `ft_sensor.period` (an integer multiple of h): the weld
  reaction of the plant's `reaction_forces` turned into the tool's wrench, then bias, drift,
  noise, quantisation, low-pass and tare — `sensors.py` holds the equations,
  `WristSensorModel` the law.

Drake evaluates every discrete update of an instant from the state before it, and neither
part reads the other's state, so one update for both gives the same values as two systems
(`drive_units`, `ft_sensor` before issue 25): the cost is one Python call, one compiled call
(`PlantRateStep`) and the plant's reaction forces read once per step instead of two of each.
The sensor's noise comes from its seeded generator in blocks (the same sequence as one draw
per sample, `numpy.random.Generator` draws one normal after the other); its bias drift is
part of the state.

On demand (no state; evaluated by the loggers, the safety monitor and the controllers):

- `contact_wrench`: the wrench the tool exerts on the wall, the tool's point-contact forces
  of `contact_results` summed, [f; n about the tool tip P] in world, with p_WP(q) through the
  sensor's kinematic chain (`sensor_kernel.TipPosition`) — logging and safety only; zero
  without reading the contact results while `generalized_contact_forces` is zero (free space);
- `measured_wrench` of an ideal sensor (`ft_sensor.ideal`): the compensated wrench itself;
- `motor_state`, `applied_torque`, `transmission_torque`: views of the drive units' state.

.. pydrake_system::
    name: plant_rate_truth
    input_ports:
    - actuation (τ_c, the controllers' joint torque commands [N·m], 7)
    - link_state ([q; q̇] of the plant [rad, rad/s], 14)
    - reaction_forces (the plant's, abstract; with the sensor)
    - contact_results (the plant's, abstract; with the sensor)
    - generalized_contact_forces (the plant's on the arm [N·m], 7; with the sensor)
    output_ports:
    - generalized_force (τ_out to the plant's applied generalized force [N·m], 7)
    - measured_state ([θ̃; ṽ] of the motor encoders [rad, rad/s], 14)
    - motor_state ([θ; θ̇] true, 14)
    - applied_torque (τ_a, the motors' torque after the amplifier [N·m], 7)
    - transmission_torque (τ_t, the harmonic drives' torque on the links [N·m], 7)
    - measured_wrench (wrist F/T reading: tool on environment, [f; n about tip], world, 6;
      with the sensor)
    - contact_wrench (true wrench of the tool on the wall, same convention, 6; with the sensor)
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import LeafSystem

from pa10_drake.truth.drive_kernel import CompiledDriveStep
from pa10_drake.truth.drive_unit import DriveUnitsModel, N
from pa10_drake.truth.sensor_kernel import CompiledSensorSample, TipPosition
from pa10_drake.truth.sensors import ToolContactWrench, WeldReaction, WristSensorModel

DRAW_BLOCK = 512  # samples of the sensor's normal draws fetched from its generator at once
_NO_REACTION = np.zeros(6)  # placeholders of the compiled step's sensor arguments
_NO_WRENCH = np.zeros(6)


def PlantRateStep(x, measured, tau_out, cmd, link, t, P, S, ripple_a, ripple_f, ripple_p,
                  sensor_at, sample, F_C, wrench, chain, chain_q, geometry, electronics, xi,
                  alpha, tare_until):
    """One plant step of the drive units (`drive_kernel.DriveStep` on x[:sensor_at]) and, when
    `sample`, of the wrist sensor (`sensor_kernel.SensorSample` on x[sensor_at:]), in place;
    t is the step's time (the drive units' step ends at t + h = t + S[0])."""
    DriveStep(x[:sensor_at], measured, tau_out, cmd, link, t + S[0], P, S, ripple_a, ripple_f,
              ripple_p)
    if sample:
        SensorSample(F_C, link, chain, chain_q, geometry, x[sensor_at:], wrench, electronics,
                     xi, alpha, t, tare_until)


try:  # compiled; without numba the system steps the NumPy laws
    import numba

    if CompiledDriveStep is None or CompiledSensorSample is None:
        raise ImportError
    DriveStep, SensorSample = CompiledDriveStep, CompiledSensorSample
    CompiledPlantRateStep = numba.njit(cache=True)(PlantRateStep)
except ImportError:  # pragma: no cover
    CompiledPlantRateStep = None


class PlantRateTruth(LeafSystem):
    """The drive units, motor encoders, wrist F/T sensor and contact-wrench truth of the
    default truth (module docstring)."""

    def __init__(self, drives: DriveUnitsModel, sensor: WristSensorModel | None = None,
                 plant=None):
        """
        Args:
            drives: the drive units' law (it holds the plant step h).
            sensor: the wrist F/T sensor's law; None: no sensor (a plant without the
                `ft_sensor_weld`), no `measured_wrench`, `contact_wrench` or their inputs.
            plant: the MultibodyPlant (its output ports' types), needed with a sensor.
        """
        super().__init__()
        self._drives = drives
        self._sensor = sensor
        h = drives.time_step
        self._cmd_port = self.DeclareVectorInputPort(name="actuation", size=N)
        self._link_port = self.DeclareVectorInputPort(name="link_state", size=2 * N)
        self._sampled = sensor is not None and not sensor.config.ideal
        # The private state: the drive units' (`DriveUnitsModel.L`), then the sensor's
        # (`WristSensorModel.L`) and its sample count; the encoders' reading, τ_out and the
        # sensor's reading are state output ports (the diagram reads them at every step).
        self._sensor_at = drives.state_size
        size = drives.state_size + (sensor.state_size + 1 if self._sampled else 0)
        self._count_at = size - 1
        self._state = self.DeclareDiscreteState(size)
        self._measured = self.DeclareDiscreteState(2 * N)
        self._tau_out = self.DeclareDiscreteState(N)
        self._wrench = self.DeclareDiscreteState(6) if self._sampled else None
        if sensor is not None:
            self._reaction_port = self.DeclareAbstractInputPort(
                name="reaction_forces",
                model_value=plant.get_reaction_forces_output_port().Allocate())
            self._contact_port = self.DeclareAbstractInputPort(
                name="contact_results", model_value=AbstractValue.Make(ContactResults()))
            self._contact_force_port = self.DeclareVectorInputPort(
                name="generalized_contact_forces", size=N)
            self._ft_every = max(1, int(round(sensor.config.period / h)))
            self._draws = np.zeros(0)
            self._draw_at = 0
        # The compiled step's sensor arguments (placeholders without a sampled sensor)
        if self._sampled:
            self._sensor_args = (sensor.chain, sensor.chain_q, sensor.geometry,
                                 sensor.electronics_rows)
            self._sensor_scalars = (sensor.electronics._alpha, sensor.tare_until)
            self._no_draws = np.zeros(sensor.draws)
        else:
            self._sensor_args = (np.zeros((0, 9, 3)), np.zeros(0, np.int64), np.zeros((3, 3)),
                                 np.zeros((4, 6)))
            self._sensor_scalars = (0.0, -1.0)
            self._no_draws = np.zeros(6)
        self.use_compiled_step(True)
        # An unrestricted initialization: Drake applies those before the discrete ones, so a
        # controller initialising from `measured_state` sees the drives already in place.
        self.DeclareInitializationUnrestrictedUpdateEvent(update=self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=h, offset_sec=0.0, update=self._Update)
        self._DeclareOutputs()
        if self._compiled is not None:  # load the compiled step now (build time), not mid-run
            x, m, f, w = np.zeros(size), np.zeros(2 * N), np.zeros(N), np.zeros(6)
            self._Step(x, m, f, w, np.zeros(N), np.zeros(2 * N), 0.0, False, None, None)

    def _DeclareOutputs(self):
        """The state output ports and the on-demand outputs (module docstring)."""
        L = self._drives.L
        state_ticket = {self.xd_ticket()}

        def View(name, parts):
            def Calc(context, output):
                x = context.get_discrete_state(self._state).get_value()
                output.SetFromVector(np.concatenate([x[L[p]] for p in parts])
                                     if len(parts) > 1 else x[L[parts[0]]])
            self.DeclareVectorOutputPort(name=name, size=N * len(parts), calc=Calc,
                                         prerequisites_of_calc=state_ticket)

        self.DeclareStateOutputPort("generalized_force", self._tau_out)
        self.DeclareStateOutputPort("measured_state", self._measured)
        View("motor_state", ("theta", "theta_dot"))
        View("applied_torque", ("tau_a",))
        View("transmission_torque", ("tau_t",))
        if self._sensor is None:
            return
        inputs = {self.input_port_ticket(self._link_port.get_index())}
        if self._sampled:
            self.DeclareStateOutputPort("measured_wrench", self._wrench)
        else:
            self.DeclareVectorOutputPort(
                name="measured_wrench", size=6, calc=self._CalcIdealWrench,
                prerequisites_of_calc=inputs | {
                    self.input_port_ticket(self._reaction_port.get_index())})
        self.DeclareVectorOutputPort(
            name="contact_wrench", size=6, calc=self._CalcContactWrench,
            prerequisites_of_calc=inputs | {
                self.input_port_ticket(self._contact_port.get_index()),
                self.input_port_ticket(self._contact_force_port.get_index())})

    # --- handles for builders and tests --------------------------------------------------

    def joint_damping(self) -> np.ndarray:
        """D = d + h k_ref: the joint damping the plant must carry (`drive_unit.py`)."""
        return self._drives.joint_damping()

    def drives(self) -> DriveUnitsModel:
        return self._drives

    def sensor(self) -> WristSensorModel | None:
        return self._sensor

    def state_groups(self) -> tuple[int, int, int]:
        """The discrete-state groups (private state, encoders' reading, τ_out)."""
        return self._state, self._measured, self._tau_out

    def use_compiled_step(self, enabled: bool) -> None:
        """Chooses the compiled step (`PlantRateStep`, the default when numba is installed)
        or the NumPy laws (`DriveUnitsModel.StepNumPy`, `WristSensorModel.Sample`)."""
        self._compiled = CompiledPlantRateStep if enabled else None
        if self._sensor is not None:
            self._sensor.compiled = enabled and CompiledSensorSample is not None

    def SetMotorState(self, context, theta, theta_dot) -> None:
        """Puts the motors at θ, θ̇ (link units) in this system's `context` (after the
        simulator's initialization), bristles relaxed, encoders reading θ."""
        state = context.get_mutable_discrete_state(self._state)
        x = state.get_value().copy()
        measured = context.get_mutable_discrete_state(self._measured)
        d, m, f = self._drives.MotorState(x[:self._sensor_at], measured.get_value(),
                                          self._link_port.Eval(context), theta, theta_dot,
                                          context.get_time())
        x[:self._sensor_at] = d
        state.SetFromVector(x)
        measured.SetFromVector(m)
        context.get_mutable_discrete_state(self._tau_out).SetFromVector(f)

    # --- the sensor's inputs -------------------------------------------------------------

    def _WeldReaction(self, context) -> np.ndarray:
        """F_C: the weld reaction [n; f] in the sensor frame (the plant's reaction forces)."""
        return WeldReaction(self._reaction_port.Eval(context), self._sensor.weld_index)

    def _NextDraws(self) -> np.ndarray:
        """The next sample's normal draws, from the block fetched from the sensor's
        generator (refilled every `DRAW_BLOCK` samples)."""
        n = self._sensor.draws
        if self._draw_at + n > self._draws.size:
            self._draws = self._sensor.electronics._rng.standard_normal(n * DRAW_BLOCK)
            self._draw_at = 0
        xi = self._draws[self._draw_at:self._draw_at + n]
        self._draw_at += n
        return xi

    # --- events --------------------------------------------------------------------------

    # Drive units at rest-equilibrium (`DriveUnitsModel.InitialState`); the sensor's first
    # reading y₀ = F_true + b (zero while taring), its noise restarted, its count such that
    # the first update (t = 0) samples.
    def _Initialize(self, context, state):
        link = self._link_port.Eval(context)
        x = np.zeros(context.get_discrete_state(self._state).size())
        x[:self._sensor_at], measured, tau_out = self._drives.InitialState(link)
        discrete_state = state.get_mutable_discrete_state()
        if self._sampled:
            s, wrench = self._sensor.InitialState(self._WeldReaction(context), link)
            x[self._sensor_at:self._count_at] = s
            x[self._count_at] = self._ft_every - 1
            self._draws, self._draw_at = np.zeros(0), 0  # the restarted generator's draws
            discrete_state.set_value(self._wrench, wrench)
        discrete_state.set_value(self._state, x)
        discrete_state.set_value(self._measured, measured)
        discrete_state.set_value(self._tau_out, tau_out)

    # One plant step: the drive units (every step) and the sensor (every `ft_every` steps)
    def _Update(self, context, discrete_state):
        link = self._link_port.Eval(context)
        cmd = self._cmd_port.Eval(context)
        # Drake hands the update the current values: the step writes them in place
        x = discrete_state.get_mutable_value(self._state)
        measured = discrete_state.get_mutable_value(self._measured)
        tau_out = discrete_state.get_mutable_value(self._tau_out)
        wrench, F_C, xi = None, None, None
        sample = False
        if self._sampled:
            wrench = discrete_state.get_mutable_value(self._wrench)
            count = x[self._count_at] + 1.0
            sample = count >= self._ft_every
            x[self._count_at] = 0.0 if sample else count
            if sample:
                F_C, xi = self._WeldReaction(context), self._NextDraws()
        self._Step(x, measured, tau_out, wrench, cmd, link, context.get_time(), sample, F_C, xi)

    def _Step(self, x, measured, tau_out, wrench, cmd, link, t, sample, F_C, xi):
        """`PlantRateStep` (compiled) or the NumPy laws, in place."""
        drives, sensor, at = self._drives, self._sensor, self._sensor_at
        if self._compiled is None:
            x[:at], measured[:], tau_out[:] = drives.StepNumPy(
                x[:at], measured, cmd, link, t + drives.time_step)
            if sample:
                sensor.Sample(F_C, link, x[at:self._count_at], wrench, xi, t)
            return
        self._compiled(x, measured, tau_out, cmd, link, t, *drives.kernel_args, at, sample,
                       F_C if sample else _NO_REACTION, _NO_WRENCH if wrench is None else wrench,
                       *self._sensor_args, xi if sample else self._no_draws,
                       *self._sensor_scalars)

    # --- on-demand outputs ---------------------------------------------------------------

    def _CalcIdealWrench(self, context, output):
        output.SetFromVector(self._sensor.TrueWrench(self._WeldReaction(context),
                                                     self._link_port.Eval(context)))

    def _CalcContactWrench(self, context, output):
        # Free space (no contact force on any joint): zero, without copying the contact
        # results into Python
        if not self._contact_force_port.Eval(context).any():
            output.SetFromVector(np.zeros(6))
            return
        results = self._contact_port.Eval(context)
        s = self._sensor
        p_WP = np.empty(3)
        TipPosition(self._link_port.Eval(context), s.chain, s.chain_q, s.p_SP, p_WP)
        output.SetFromVector(ToolContactWrench(results, s.tool_index, p_WP))
