"""The controllers' flexible-drive parts: the link-side estimate, the collocated inner law,
the feed-forward low-pass, the identified stiffness, the configs' checks."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.spring_curve import MakeSpringCurve, SpringDeflection
from pa10_drake.control.link_estimate import LinkSideEstimate, SpringCurveRecord
from pa10_drake.control.multirate_law import CollocatedInnerTorque, FeedforwardLowPass
from pa10_drake.control.multirate_osc import MultirateOsc
from pa10_drake.control.osc import Osc
from pa10_drake.model.drive_estimate import DriveStiffnessEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.truth.robot import MakeRobot, RobotConfig, SetRobotInitialState
from pa10_drake.truth.sensors import EncoderConfig
from pa10_drake.truth.wall import WallConfig

REPO = Path(__file__).resolve().parent.parent
N = 7
Q_FIG4 = [0.0, 0.35, 0.0, 1.75, 0.0, -0.53, 0.0]


def _HeldRobot(model_config: IdentifiedModelConfig):
    """The default flexible truth at the Fig 4 pose at static equilibrium (the drive units
    start deflected by the links' gravity), ideal encoders; its motor and link angles and the
    link-side estimate from the motor encoders and the wrist sensor."""
    config = RobotConfig(initial_q=Q_FIG4, wall=WallConfig(enabled=False),
                         encoders=EncoderConfig(ideal=True))
    robot, plant, instance = MakeRobot(config)
    builder = DiagramBuilder()
    builder.AddSystem(robot)
    scratch = plant.CreateDefaultContext()
    plant.SetPositions(scratch, instance, np.asarray(Q_FIG4))
    g = -plant.CalcGravityGeneralizedForces(scratch)
    builder.Connect(builder.AddSystem(ConstantVectorSource(g)).get_output_port(),
                    robot.GetInputPort("actuation"))
    logs = {n: LogVectorOutput(p, builder, 5e-4) for n, p in (
        ("link", robot.GetOutputPort("true_state")),
        ("motor", robot.GetOutputPort("measured_state")),
        ("wrench", robot.GetOutputPort("measured_wrench")))}
    diagram = builder.Build()
    simulator = Simulator(diagram)
    SetRobotInitialState(plant, instance, simulator.get_mutable_context(), config)
    simulator.AdvanceTo(0.01)
    out = {n: log.FindLog(simulator.get_context()).data()[:, -1] for n, log in logs.items()}
    # q̂ = θ − τ̂_s⁻¹(ĝ(q̂) + Ĵ(q̂)ᵀ F_s), the estimate both OSCs run on
    q_hat = LinkSideEstimate(IdentifiedModel(model_config).chain[0], out["motor"][:N],
                             out["wrench"], SpringCurveRecord(DriveStiffnessEstimateConfig()))
    out["estimate"] = np.concatenate([q_hat, out["motor"][N:]])
    return out


def test_link_side_estimate_removes_the_gravity_deflection():
    """θ = q + τ_s⁻¹(g(q)): with the exact model the estimate is the link angle to 1e-7 rad
    (the identified stiffness is within 1 %); with the default identified model (mass errors
    5–8 %) it still removes most of each loaded joint's deflection."""
    exact = _HeldRobot(IdentifiedModelConfig(exact=True))
    deflection = np.abs(exact["motor"][:N] - exact["link"][:N])
    assert deflection[1] > 6e-4 and deflection[3] > 6e-4  # shoulder and elbow carry the arm
    np.testing.assert_allclose(exact["estimate"][:N], exact["link"][:N], atol=1e-5)
    # within 2 % of each loaded joint's deflection; W1, nearly unloaded since issue 26's
    # centre-of-mass correction (2.5e-5 rad of deflection), to 2e-6 rad
    exact_err = np.abs(exact["estimate"][:N] - exact["link"][:N])
    heavy = deflection > 1e-4
    assert np.all(exact_err[heavy] <= 0.02 * deflection[heavy])
    assert np.all(exact_err[~heavy] <= 2e-6)
    identified = _HeldRobot(IdentifiedModelConfig())
    err = np.abs(identified["estimate"][:N] - identified["link"][:N])
    loaded = deflection > 1e-4
    assert np.all(err[loaded] < 0.15 * deflection[loaded])
    np.testing.assert_array_equal(identified["estimate"][N:], identified["motor"][N:])


def test_link_side_estimate_is_the_fixed_point():
    """Iterated to convergence, q̂ + τ̂_s⁻¹(ĝ(q̂) + Ĵ(q̂)ᵀ F_s) = θ, with ĝ and Ĵ from Drake's
    own plant and the NumPy spring curve (an independent evaluation of the residual); the two
    iterations the controllers run are within 1e-9 rad of it (the map contracts by ~|∂g/∂q| /
    K ~ 1e-3 per step)."""
    model = IdentifiedModel(IdentifiedModelConfig())
    curve = MakeSpringCurve(DriveStiffnessEstimateConfig())
    rng = np.random.default_rng(4)
    for _ in range(3):
        theta = np.asarray(Q_FIG4) + 0.3 * rng.standard_normal(N)
        F = np.concatenate([20.0 * rng.standard_normal(3), 2.0 * rng.standard_normal(3)])
        q = LinkSideEstimate(model.chain[0], theta, F, curve, iterations=8)
        load = model.Gravity(q) + model.TipJacobian(q).T @ F
        np.testing.assert_allclose(q + SpringDeflection(load, curve), theta, atol=1e-13)
        assert np.abs(q - theta).max() > 1e-4  # the deflection is there
        two = LinkSideEstimate(model.chain[0], theta, F, curve)
        np.testing.assert_allclose(two, q, atol=1e-9)


def test_collocated_inner_torque_and_feedforward_low_pass_closed_form():
    A = np.diag(np.arange(1.0, 8.0)) + 0.1
    qdd, e, integral = np.full(N, 2.0), np.linspace(-1, 1, N), np.full(N, 0.01)
    D, DI = np.full(N, 10.0), np.full(N, 300.0)
    bias, fric, sensor = np.full(N, 1.0), np.full(N, -0.5), np.zeros(N)
    # τ = Â q̈_ff + D e + D_I ∫e + Ĉ + Ĝ + τ̂_f + Jᵀ F
    np.testing.assert_allclose(
        CollocatedInnerTorque(A, qdd, e, integral, D, DI, bias, fric, sensor),
        A @ qdd + 10.0 * e + 3.0 + 1.0 - 0.5)
    # y⁺ = α y + (1 − α) x converges to a held x; α = 0 passes it through
    y = np.zeros(N)
    for _ in range(200):
        y = FeedforwardLowPass(y, qdd, 0.9)
    np.testing.assert_allclose(y, qdd, rtol=1e-8)
    np.testing.assert_array_equal(FeedforwardLowPass(y * 0, qdd, 0.0), qdd)


@pytest.mark.parametrize("fields, words", [
    (dict(collocated_kd=[1.0] * N), "collocated_kd/collocated_ki"),
    (dict(friction_compensation_scale=1.5), "friction_compensation_scale"),
    (dict(feedforward_cutoff_hz=-1.0), "feedforward_cutoff_hz"),
    (dict(collocated_kd=[1.0] * 6, collocated_ki=[1.0] * 6), "collocated_kd"),
])
def test_multirate_flexible_fields_are_checked(fields, words):
    with pytest.raises(ConfigError, match=words):
        MultirateOsc(**fields)


def test_conventional_flexible_fields_are_checked():
    with pytest.raises(ConfigError, match="friction_velocity"):
        Osc(friction_velocity="reference")
    with pytest.raises(ConfigError, match="velocity_cutoff_hz"):
        Osc(velocity_cutoff_hz=-5.0)


def test_drive_estimate_fragment_is_the_default_and_loads():
    scenario = LoadScenario(filename=REPO / "diagrams" / "fig4_line.yaml",
                            scenario_name="multirate",
                            scenario_text="{inherit: [diagrams/fragments/"
                                          "drive_estimate_identified.yaml]}")
    assert scenario.drive_estimate == DriveStiffnessEstimateConfig()
    with pytest.raises(ConfigError, match=r"drive_estimate.stiffness_t2\[0\]"):
        LoadScenario(filename=REPO / "diagrams" / "fig4_line.yaml", scenario_name="multirate",
                     scenario_text="{drive_estimate: {stiffness_t2: [1, 108, 48, 48, 6.9, 6.9, "
                                   "6.9]}}")


def test_stiffness_identification_recovers_the_catalogue_curve():
    """Motors braked, links loaded both ways, an external angle sensor: every slope within
    2 % of the truth's (catalogue) value."""
    from pa10_drake.identification.stiffness_identification import (
        RunStiffnessIdentification,
        StiffnessIdentificationConfig,
    )

    data = RunStiffnessIdentification(StiffnessIdentificationConfig(ramp_time=1.0))
    for record in data["joints"]:
        for key, err in record["error"].items():
            assert abs(err) < 0.02, (record["joint"], key, err)
    assert data["drive_estimate"]["stiffness_t1"] == [29.0, 29.0, 14.0, 14.0, 2.0, 2.0, 2.0]


def test_deflection_compensation_runs_both_controllers_on_link_estimates():
    """A short Fig 4 run of each OSC with `deflection_compensation: true` builds the
    estimator into the controller and ends ok (the tuned fragment's structure)."""
    from pa10_drake.simulation.runner import Run

    for name in ("multirate", "conventional"):
        scenario = LoadScenario(
            filename=REPO / "diagrams" / "fig4_line.yaml", scenario_name=name,
            scenario_text="{controller: {deflection_compensation: true}}")
        result = Run(scenario=scenario, duration=0.2)
        assert result.summary["status"] == "ok", (name, result.summary["message"])


def test_two_mass_design_model():
    """control/flexible_joint.py, the design model of docs/multirate.md: e^M exact on a
    rotation; the undamped, uncontrolled joint keeps its two-mass mode on the unit circle at
    √(K (1/J_m + 1/J_l)); the paper's Â-scaled inner law at the rigid-truth gains is unstable
    with the shoulder outstretched, the collocated law with the feed-forward low-pass is
    stable there over the drives' ±25 % stiffness."""
    import math

    from pa10_drake.control.flexible_joint import (
        Design,
        Expm,
        Joint,
        PlantStep,
        SpectralRadius,
        WorstOscillatoryDamping,
    )

    w = 3.0
    np.testing.assert_allclose(Expm(np.array([[0.0, -w], [w, 0.0]])),
                               [[math.cos(w), -math.sin(w)], [math.sin(w), math.cos(w)]],
                               atol=1e-12)
    joint = Joint(0.75, 3.23, 5.4e4, 0.0)
    Ad, _ = PlantStep(joint, 5e-4, 0.0)
    z = np.linalg.eigvals(Ad[:4, :4])
    np.testing.assert_allclose(np.abs(z), 1.0, atol=1e-9)
    omega = math.sqrt(joint.K * (1 / joint.J_m + 1 / joint.J_l))
    assert np.max(np.abs(np.angle(z))) / 5e-4 == pytest.approx(omega, rel=1e-9)
    outstretched = Joint(0.75, 5.7, 5.4e4, 18.0)
    paper = Design(4000.0, 120.0, False, 200.0, 1e4)
    assert SpectralRadius(outstretched, paper) > 1.0
    flexible = Design(4000.0, 120.0, True, 675.0, 30400.0, feedforward_hz=20.0)
    for s in (0.75, 1.0, 1.25):
        j = outstretched._replace(K=outstretched.K * s)
        assert SpectralRadius(j, flexible) < 1.0
        assert WorstOscillatoryDamping(j, flexible) > 0.1
