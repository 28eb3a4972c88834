"""The device's four small sampled systems (each has its law and ports in its docstring): the
pneumatic actuator, the load cell, the device's force controller and the carrier servo.
They reuse the project's time law (`references.time_laws`), PI with anti-windup
(`control.sampled.PiStep`) and force-sensor electronics (`truth.sensors.SensorElectronics`).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem

from pa10_drake.baselines.compliance_device.device_config import DEVICE_AXIS_W, ComplianceDevice
from pa10_drake.control.sampled import PiStep
from pa10_drake.references.time_laws import ForceRamp, MinimumJerkTimeScaling
from pa10_drake.truth.sensors import (
    DeclareWeldReactionInputs,
    ForceSensorConfig,
    SensorElectronics,
)


def PressureLagStep(F_act: float, F_cmd: float, decay: float, F_min: float, F_max: float) -> float:
    """F_act,k+1 = sat(F_cmd) + (F_act,k − sat(F_cmd)) e^(−T/τ_p); decay = e^(−T/τ_p)."""
    F_sat = min(max(F_cmd, F_min), F_max)
    return F_sat + (F_act - F_sat) * decay



class PneumaticActuator(LeafSystem):
    """Pressure regulator + cylinder: first-order lag of the net force with supply limits.

        F_act,k+1 = sat(F_cmd,k) + (F_act,k − sat(F_cmd,k)) e^(−T/τ_p)

    .. pydrake_system::
        name: pneumatic
        input_ports: - force_command (F_cmd [N], 1)
        output_ports: - force (F_act [N], 1, held between samples)
    """

    def __init__(self, *, time_constant: float, period: float, force_min: float, force_max: float):
        super().__init__()
        self._decay = math.exp(-period / time_constant)
        self._limits = (float(force_min), float(force_max))
        self._command_port = self.DeclareVectorInputPort(name="force_command", size=1)
        self._F = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._Update
        )
        self.DeclareStateOutputPort(name="force", state_index=self._F)

    # F_act,k+1 = sat(F_cmd,k) + (F_act,k − sat(F_cmd,k)) e^(−T/τ_p)
    def _Update(self, context, discrete_state):
        F = context.get_discrete_state(self._F).GetAtIndex(0)
        F_cmd = self._command_port.Eval(context)[0]
        discrete_state.get_mutable_vector(self._F).SetAtIndex(
            0, PressureLagStep(F, F_cmd, self._decay, *self._limits)
        )


class LoadCell(LeafSystem):
    """The module's load cell at `load_cell_weld`: force only (law in the module docstring).

    The force part of `sensors.CompensatedToolWrench`: with F_pc the weld reaction (stage on
    probe, at the probe origin To, in the probe frame T), the force the probe exerts on its
    environment is f = R_WT f_pc + m_p g_W; then the wrist sensor's electronics
    (`SensorElectronics`: bias, noise, quantisation, low-pass) on the force entries.

    .. pydrake_system::
        name: load_cell
        input_ports:
        - reaction_forces (plant's reaction forces, abstract)
        - body_poses (plant's body poses, abstract)
        output_ports:
        - measured_force (f, probe on environment, world [N], 3)
    """

    def __init__(self, plant: MultibodyPlant, config: ForceSensorConfig):
        super().__init__()
        self._weld = int(plant.GetJointByName("load_cell_weld").index())
        tool = plant.GetBodyByName("tool")
        self._tool = int(tool.index())
        self._weight_W = tool.default_mass() * plant.gravity_field().gravity_vector()
        self._reaction_port, self._poses_port = DeclareWeldReactionInputs(self, plant)
        if config.ideal:
            self.DeclareVectorOutputPort(
                name="measured_force",
                size=3,
                calc=lambda c, out: out.SetFromVector(self.TrueForce(c)),
            )
            return
        self._electronics = SensorElectronics(config, 3)  # force entries of the F/T model
        self._y = self.DeclareDiscreteState(3)
        self.DeclareInitializationDiscreteUpdateEvent(update=self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=config.period, offset_sec=0.0, update=self._Update
        )
        self.DeclareStateOutputPort(name="measured_force", state_index=self._y)

    def TrueForce(self, context) -> np.ndarray:
        """f = R_WT f_pc + m_p g_W: the weight-compensated force of the probe on its
        environment, world [N]."""
        f_pc_T = self._reaction_port.Eval(context)[self._weld].translational()
        R_WT = self._poses_port.Eval(context)[self._tool].rotation().matrix()
        return R_WT @ f_pc_T + self._weight_W

    def _Initialize(self, context, discrete_state):
        self._electronics.Reset()
        discrete_state.set_value(self._y, self._electronics.Initial(self.TrueForce(context)))

    # y⁺ = α y + (1 − α) · Q(f_true + b + w),  w ~ N(0, σ²)
    def _Update(self, context, discrete_state):
        y = context.get_discrete_state(self._y).get_value()
        discrete_state.set_value(self._y, self._electronics.Next(y, self.TrueForce(context)))


class DeviceForceController(LeafSystem):
    """The module's controller: approach velocity PI, contact detection, force PI.

    Law in the module docstring. State [mode, I, F_cmd, t_c, F₀, F_sp] (t_c = −1 before
    contact); every output is held between samples.

    .. pydrake_system::
        name: device_controller
        input_ports:
        - measured_force (load-cell reading f [N], 3)
        - stage_state ([y; ẏ] of the stroke sensor, 2)
        output_ports:
        - force_command (F_cmd [N], 1)
        - force_desired (F_sp n̂ [N], 3)
        - contact_time (t_c [s], −1 before contact, 1)
    """

    _MODE, _I, _U, _TC, _F0, _FSP = range(6)

    def __init__(self, config: ComplianceDevice):
        super().__init__()
        self._c = config
        self._T = config.controller_period
        self._force_port = self.DeclareVectorInputPort(name="measured_force", size=3)
        self._stage_port = self.DeclareVectorInputPort(name="stage_state", size=2)
        self._x = self.DeclareDiscreteState(np.array([0.0, 0.0, 0.0, -1.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._T, offset_sec=0.0, update=self._Update
        )
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort(
            name="force_command", size=1, calc=self._CalcCommand, prerequisites_of_calc=ticket
        )
        self.DeclareVectorOutputPort(
            name="force_desired", size=3, calc=self._CalcDesired, prerequisites_of_calc=ticket
        )
        self.DeclareVectorOutputPort(
            name="contact_time", size=1, calc=self._CalcContactTime, prerequisites_of_calc=ticket
        )

    def _Update(self, context, discrete_state):
        c = self._c
        x = context.get_discrete_state(self._x).get_value().copy()
        t = context.get_time()
        # Force along the device axis f = n̂·F_meas; stroke velocity ẏ
        f = float(DEVICE_AXIS_W @ self._force_port.Eval(context))
        v = self._stage_port.Eval(context)[1]
        # Contact detection f ≥ F_thr; bumpless switch I ← F_cmd − c_ff F₀
        if x[self._MODE] == 0.0 and f >= c.contact_threshold:
            x[self._MODE], x[self._TC], x[self._F0] = 1.0, t, f
            x[self._I] = x[self._U] - c.force_feedforward * f
        if x[self._MODE] == 0.0:
            # Approach: F_cmd = k_v (v_app − ẏ) + I
            x[self._U], x[self._I] = PiStep(
                c.approach_speed - v,
                0.0,
                x[self._I],
                c.approach_kv,
                c.approach_ki,
                self._T,
                c.force_min,
                c.force_max,
            )
        else:
            # Force: F_sp(t), e = F_sp − f, F_cmd = c_ff F_sp + k_p e + I
            F_sp = ForceRamp(t - x[self._TC], x[self._F0], c.force_target, c.force_ramp_time)
            x[self._FSP] = F_sp
            x[self._U], x[self._I] = PiStep(
                F_sp - f,
                c.force_feedforward * F_sp,
                x[self._I],
                c.force_kp,
                c.force_ki,
                self._T,
                c.force_min,
                c.force_max,
            )
        discrete_state.set_value(self._x, x)

    def _CalcCommand(self, context, output: BasicVector):
        output.SetAtIndex(0, context.get_discrete_state(self._x).GetAtIndex(self._U))

    def _CalcDesired(self, context, output: BasicVector):
        output.SetFromVector(
            DEVICE_AXIS_W * context.get_discrete_state(self._x).GetAtIndex(self._FSP)
        )

    def _CalcContactTime(self, context, output: BasicVector):
        output.SetAtIndex(0, context.get_discrete_state(self._x).GetAtIndex(self._TC))


class CarrierServo(LeafSystem):
    """The arm's interpolator: quintic x move after contact, sampled set-point + feed-forward.

        x_d = x₀ + D s(τ), τ = (t − t_c − t_delay)/T_move;  outputs [x_d; ẋ_d] to the
        implicit PD actuator and m_x ẍ_d as its feed-forward force.

    .. pydrake_system::
        name: carrier_servo
        input_ports: - contact_time (t_c [s], < 0 before contact, 1)
        output_ports:
        - desired_state ([x_d; ẋ_d], 2)
        - feedforward_force (m_x ẍ_d [N], 1)
    """

    def __init__(
        self,
        *,
        x0: float,
        distance: float,
        duration: float,
        start_delay: float,
        moving_mass: float,
        period: float,
    ):
        super().__init__()
        self._x0, self._D, self._T_move = x0, distance, duration
        self._delay, self._m = start_delay, moving_mass
        self._contact_port = self.DeclareVectorInputPort(name="contact_time", size=1)
        self._x = self.DeclareDiscreteState(np.array([x0, 0.0, 0.0]))  # [x_d, ẋ_d, m ẍ_d]
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=period, offset_sec=0.0, update=self._Update
        )
        ticket = {self.xd_ticket()}
        self.DeclareVectorOutputPort(
            name="desired_state",
            size=2,
            prerequisites_of_calc=ticket,
            calc=lambda c, out: out.SetFromVector(c.get_discrete_state(self._x).value()[:2]),
        )
        self.DeclareVectorOutputPort(
            name="feedforward_force",
            size=1,
            prerequisites_of_calc=ticket,
            calc=lambda c, out: out.SetAtIndex(0, c.get_discrete_state(self._x).GetAtIndex(2)),
        )

    def DesiredAt(self, t: float, t_contact: float) -> tuple[float, float, float]:
        """x_d, ẋ_d, ẍ_d at t for contact time t_contact (< 0: no contact yet)."""
        if t_contact < 0.0:
            return self._x0, 0.0, 0.0
        # x_d = x₀ + D s(τ), τ = (t − t_c − t_delay)/T_move (the quintic law)
        s, s_dot, s_ddot = MinimumJerkTimeScaling(t - t_contact - self._delay, self._T_move)
        return self._x0 + self._D * s, self._D * s_dot, self._D * s_ddot

    def _Update(self, context, discrete_state):
        x_d, v_d, a_d = self.DesiredAt(context.get_time(), self._contact_port.Eval(context)[0])
        discrete_state.set_value(self._x, np.array([x_d, v_d, self._m * a_d]))
