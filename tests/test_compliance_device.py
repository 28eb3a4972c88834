"""The PushCorp-style compliance device baseline (pa10_drake/baselines/compliance_device/)."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from pa10_drake.baselines.compliance_device.device_config import ComplianceDevice, InitialGap
from pa10_drake.baselines.compliance_device.device_diagram import AddComplianceDevicePlant
from pa10_drake.baselines.compliance_device.systems import PneumaticActuator
from pa10_drake.common.config_check import ConfigError
from pa10_drake.control.sampled import PiStep
from pa10_drake.references.time_laws import ForceRamp, MinimumJerkTimeScaling
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.tuning.device_gains import RunDevice, TuneComplianceDevice


def QuinticMove(t, t_start, duration, distance):
    """The carrier's move: D·(s, ṡ, s̈) of the project's quintic law from t_start."""
    s, s_dot, s_ddot = MinimumJerkTimeScaling(t - t_start, duration)
    return distance * s, distance * s_dot, distance * s_ddot


def ForceSetpoint(t, t_contact, f_start, f_target, ramp_time):
    """The device's set-point: the project's force ramp from the contact force."""
    return ForceRamp(t - t_contact, f_start, f_target, ramp_time)

# ---------------------------------------------------------------------------------------
# Pure math
# ---------------------------------------------------------------------------------------


def test_quintic_move_closed_form():
    # Midpoint of a rest-to-rest quintic: s(½) = ½, ṡ = 30·(¼)(¼)/T = 1.875/T, s̈ = 0.
    x, v, a = QuinticMove(2.0, 1.0, 2.0, 0.2)  # τ = (2 − 1)/2 = ½
    assert x == pytest.approx(0.1)
    assert v == pytest.approx(1.875 * 0.2 / 2.0)
    assert a == pytest.approx(0.0, abs=1e-12)
    assert QuinticMove(0.5, 1.0, 2.0, 0.2) == (0.0, 0.0, 0.0)  # before the start
    assert QuinticMove(9.0, 1.0, 2.0, 0.2)[0] == pytest.approx(0.2)  # after the end


def test_force_setpoint_ramps_from_contact_force_to_target():
    assert ForceSetpoint(1.0, 1.0, 1.5, 20.0, 0.5) == pytest.approx(1.5)
    assert ForceSetpoint(1.25, 1.0, 1.5, 20.0, 0.5) == pytest.approx(1.5 + 18.5 / 2)
    assert ForceSetpoint(3.0, 1.0, 1.5, 20.0, 0.5) == pytest.approx(20.0)


def test_pi_step_law_and_anti_windup():
    # Unsaturated: u = 20 + 0.5·2 + 3 = 24;  I⁺ = 3 + 40·1e-3·2 = 3.08
    u, integral = PiStep(2.0, 20.0, 3.0, 0.5, 40.0, 1e-3, -110.0, 110.0)
    assert (u, integral) == (pytest.approx(24.0), pytest.approx(3.08))
    # Saturated high with e > 0: output clamped, integrator frozen
    u, integral = PiStep(2.0, 108.0, 3.0, 0.5, 40.0, 1e-3, -110.0, 110.0)
    assert (u, integral) == (110.0, 3.0)
    # Saturated high but e < 0 (leaving the limit): integrates
    u, integral = PiStep(-2.0, 120.0, 3.0, 0.5, 40.0, 1e-3, -110.0, 110.0)
    assert u == 110.0 and integral == pytest.approx(3.0 - 0.08)


# ---------------------------------------------------------------------------------------
# Systems
# ---------------------------------------------------------------------------------------


def test_pressure_lag_follows_first_order_closed_form():
    tau, T, F_cmd = 0.03, 1e-3, 10.0
    dut = PneumaticActuator(time_constant=tau, period=T, force_min=-110.0, force_max=110.0)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("force_command").FixValue(context, [F_cmd])
    simulator = Simulator(dut, context)
    for n in (10, 30, 90):  # updates at t = 0, T, …, (n−1)T before t = nT
        simulator.AdvanceTo(n * T)
        F = dut.GetOutputPort("force").Eval(simulator.get_context())[0]
        # F(nT) = F_cmd (1 − e^(−nT/τ)); at t = τ: 10 (1 − e^(−1)) = 6.3212 N (63.2 %)
        assert F == pytest.approx(F_cmd * (1.0 - math.exp(-n * T / tau)), rel=1e-12)
    assert dut.GetOutputPort("force").Eval(simulator.get_context())[0] == pytest.approx(
        10.0 * (1.0 - math.exp(-3.0))
    )


def test_pressure_lag_saturates_at_supply_limit():
    dut = PneumaticActuator(time_constant=0.03, period=1e-3, force_min=0.0, force_max=100.0)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("force_command").FixValue(context, [500.0])
    simulator = Simulator(dut, context)
    simulator.AdvanceTo(0.03)
    # The lag tracks sat(500) = 100 N: 100 (1 − e^(−1)) = 63.21 N at one time constant
    assert dut.GetOutputPort("force").Eval(simulator.get_context())[0] == pytest.approx(
        100.0 * (1.0 - math.exp(-1.0))
    )
    dut.GetInputPort("force_command").FixValue(simulator.get_mutable_context(), [-50.0])
    simulator.AdvanceTo(1.0)  # single-acting: cannot pull, decays to 0
    assert dut.GetOutputPort("force").Eval(simulator.get_context())[0] == pytest.approx(
        0.0, abs=1e-9
    )


def _FreeStage(config: ComplianceDevice, actuator_force: float, duration: float):
    """Stage in free air (no wall) under a constant actuator force; returns (y, ẏ) at end."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=config.time_step, discrete_contact_approximation="lagged"),
        builder,
    )
    carrier, device = AddComplianceDevicePlant(plant, config)
    plant.Finalize()
    n = plant.num_actuated_dofs(device)  # stage_pneumatic, stage_friction
    for port, value in (
        (plant.get_actuation_input_port(device), [actuator_force] + [0.0] * (n - 1)),
        (plant.get_desired_state_input_port(device), [0.0] * (2 * n)),
        (plant.get_actuation_input_port(carrier), [0.0]),
        (plant.get_desired_state_input_port(carrier), [0.0, 0.0]),
    ):
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), port)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    x = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(simulator.get_context()), device)
    return x[0], x[1]


def test_slide_friction_holds_stage_below_coulomb_level():
    config = ComplianceDevice()
    y0 = config.stage_initial_extension
    # 0.8 F_c = 2.4 N < F_c = 3 N: the implicit Coulomb actuator holds the stage; it only
    # creeps at F/d_f = 2.4/1e7 = 0.24 µm/s, i.e. < 1 µm in 1 s.
    y, v = _FreeStage(config, 0.8 * config.coulomb_friction, 1.0)
    assert abs(y - y0) < 1e-6
    assert abs(v) < 1e-6


def test_stage_slides_at_coulomb_plus_viscous_above_breakaway():
    config = ComplianceDevice()
    F = config.coulomb_friction + 1.0  # 4 N
    m = config.stage_mass + config.probe_mass  # 1.7 kg
    b = config.viscous_friction  # 50 N·s/m
    # m v̇ = F − F_c − b v  ⇒  v(t) = (F − F_c)/b (1 − e^(−b t/m));  v(0.2) = 0.02·(1 − e^(−5.88))
    _, v = _FreeStage(config, F, 0.2)
    assert v == pytest.approx(
        (F - config.coulomb_friction) / b * (1 - math.exp(-b * 0.2 / m)), rel=0.02
    )


# ---------------------------------------------------------------------------------------
# Closed loop
# ---------------------------------------------------------------------------------------


def test_stage_in_contact_settles_to_commanded_force_with_carrier_still():
    config = ComplianceDevice(motion_start_delay=100.0)  # the carrier never moves
    result = RunDevice(config, duration=3.0)
    assert result["status"] == "ok", result["message"]
    t_c = result["contact_time_s"]
    # Approach at 5 mm/s over a 3 mm gap (plus breakaway of the seals): contact well before 2 s
    assert 0.0 < t_c < 2.0
    m = result["force_error_N"]
    assert m["window_s"][0] == pytest.approx(t_c + 1.0)  # ramp 0.5 s + settle 0.5 s
    assert abs(m["mean"]) < 0.2
    assert m["contact_loss_fraction"] == 0.0
    logs = result["logs"]
    sel = logs["t"] >= m["window_s"][0]
    assert np.max(np.abs(logs["contact_force"][sel, 1] - 20.0)) < 1.0
    assert np.max(np.abs(logs["carrier_x"])) < 1e-5
    # the load cell agrees with the workpiece sensor to its bias + noise (≈ 0.02 + 3σ_lp)
    assert np.mean(logs["measured_force"][sel, 1] - logs["contact_force"][sel, 1]) == pytest.approx(
        config.load_cell.bias[1], abs=0.02
    )


def test_carrier_tracks_its_trajectory():
    config = ComplianceDevice(
        motion_distance=0.05, motion_duration=1.0, motion_start_delay=1.0
    )
    result = RunDevice(config, duration=3.5)
    assert result["status"] == "ok", result["message"]
    logs = result["logs"]
    t_start = result["contact_time_s"] + config.motion_start_delay
    x_d = np.array([QuinticMove(t, t_start, 1.0, 0.05)[0] for t in logs["t"]])
    e = np.abs(x_d - logs["carrier_x"])
    # The set-point is held over the 1 ms interpolation period and the logger sees it one
    # sample late: |e| ≲ 2 T v_max = 2·1e-3·(1.875·0.05/1.0) = 0.19 mm, plus the servo lag.
    assert np.max(e) < 0.3e-3
    # At rest after the move the implicit PD holds it against the wall friction
    # (μ F = 0.1·20 = 2 N / K_p = 1e6 N/m → 2 µm).
    rest = logs["t"] > t_start + 1.2
    assert np.max(e[rest]) < 1e-5
    assert logs["carrier_x"][-1] == pytest.approx(0.05, abs=1e-5)
    # the force loop held contact throughout the move
    assert result["force_error_N"]["contact_loss_fraction"] == 0.0


def test_tune_returns_the_best_row_of_its_table():
    config = ComplianceDevice(motion_start_delay=100.0)
    result = TuneComplianceDevice(
        config, kp_values=(0.5,), ki_values=(5.0, 40.0), wall_tilts=(0.0,), duration=2.6
    )
    assert len(result["table"]) == 2
    best = min(result["table"], key=lambda r: r["score"])
    assert (result["force_kp"], result["force_ki"]) == (best["kp"], best["ki"])
    assert result["score"] == best["score"] == max(best["rms"])


# ---------------------------------------------------------------------------------------
# Config
# ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"time_step": -1.0}, "time_step"),
        ({"controller_period": 7e-4}, "controller_period"),
        ({"stage_mass": 0.0}, "stage_mass"),
        ({"coulomb_friction": -1.0}, "coulomb_friction"),
        ({"force_min": 200.0}, "force_min"),
        ({"force_target": 150.0}, "force_target"),
        ({"discrete_contact_approximation": "tamsi"}, "discrete_contact_approximation"),
        ({"stage_initial_extension": 0.03}, "stage_initial_extension"),
    ],
)
def test_config_validation_names_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=rf"^{field}"):
        ComplianceDevice(**kwargs)


def test_config_rejects_a_wall_the_probe_cannot_reach_or_already_penetrates():
    wall = ComplianceDevice().wall
    too_close = dataclasses.replace(wall, position=[0.1, 0.15, 0.5])
    with pytest.raises(ConfigError, match=r"^wall\.position"):
        ComplianceDevice(wall=too_close)
    sideways = dataclasses.replace(wall, rpy=[0.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match=r"^wall\.rpy"):
        ComplianceDevice(wall=sideways)


def test_config_loads_from_yaml():
    text = "force_target: 10.0\nforce_ki: 30.0\nwall:\n  stiffness: 1.0e5\n"
    config = yaml_load_typed(schema=ComplianceDevice, data=text)
    assert (config.force_target, config.force_ki, config.wall.stiffness) == (10.0, 30.0, 1e5)
    assert InitialGap(config) == pytest.approx(0.003)  # the default wall pose is kept


def test_scenario_chooses_the_device_by_its_tag(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text("dev:\n  controller: !ComplianceDevice {force_target: 10.0, force_ki: 30.0}\n")
    s = LoadScenario(filename=path, scenario_name="dev")
    assert isinstance(s.controller, ComplianceDevice)
    assert (s.controller.force_target, s.controller.force_ki) == (10.0, 30.0)
    # yaml_load_typed sets fields after __post_init__: the loader re-validates
    path.write_text("dev:\n  controller: !ComplianceDevice {force_target: -1.0}\n")
    with pytest.raises(ValueError, match=r"controller\.force_target"):
        LoadScenario(filename=path, scenario_name="dev")
    path.write_text("dev:\n  controller: !ComplianceDevice {force_target: lots}\n")
    with pytest.raises(ValueError, match=r"controller\.force_target: expected a number"):
        LoadScenario(filename=path, scenario_name="dev")
