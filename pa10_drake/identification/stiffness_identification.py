"""Virtual identification of the harmonic drives' stiffness, as the catalogue measures it and
a lab can repeat it on the arm: each motor held by its brake (the wave generator locked), a
known torque applied to the link from outside (weights on a lever, raised and lowered slowly
in both directions), the link angle read by an external sensor (a dial gauge or laser
tracker on the lever: the motor encoders cannot see the deflection).

With the motor locked and the load applied slowly the drive is quasi-static: the spring
carries the external torque and the link's gravity, τ_s(θ − q) = −(τ_ext − g(q)), and the
motor-side friction does not enter (the motor does not move). The model's gravity ĝ is
subtracted (the lab has no other), so its error stays in the estimate. Both directions and
both branches are fitted together: the compliances 1/K1, 1/K2, 1/K3 are least squares on

    φ(τ) = τ/K1 (|τ| ≤ T1);  T1/K1 + (τ − T1)/K2 (≤ T2);  T1/K1 + (T2 − T1)/K2 + (τ − T2)/K3

(odd in τ), with the catalogue's breakpoints T1, T2 (the gear size's, known to a lab).

In the simulation the brake is the motor's inertia scaled ×1e8 (it cannot move in the
experiment's seconds) and the external sensor is the true link angle plus white noise of
`sensor_noise` (a 1 µrad-class laser tracker on a 1 m lever, est.).

Outputs (`RunStiffnessIdentification`, `scripts/identify_stiffness.py`):
  stiffness_identification.json   per joint: truth, fit, error
  drive_estimate.yaml             `drive_estimate: {...}` for scenarios (the controllers')
  stiffness_identification.png    deflection against torque, measured, truth and fit
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from pa10_drake.common.jsonable import Jsonable
from pa10_drake.common.spring_curve import MakeSpringCurve, SpringDeflection

N = 7


@dataclass
class StiffnessIdentificationConfig:
    """The locked-motor experiment (module docstring)."""

    time_step: float = 5e-4  # [s] plant step
    # The test pose [rad]: the arm upright, where no joint carries gravity
    q_test: list[float] = field(default_factory=lambda: [0.0] * N)
    # Peak external torque, a fraction of each joint's effort limit (covers K3 on every joint:
    # 0.8 × 158 = 126 > T2 = 108 N·m at the shoulder)
    peak_fraction: float = 0.8
    ramp_time: float = 2.0  # [s] 0 → +peak, then → −peak in 2×, → 0: one cycle 4 × ramp_time
    sensor_noise: float = 2e-6  # [rad] the external angle sensor's white noise (est.)
    seed: int = 0

    def __post_init__(self):
        from pa10_drake.common.config_check import (
            CheckLength,
            CheckNonNegative,
            CheckPositive,
            CheckRange,
            CheckSeed,
        )
        CheckPositive("", "time_step", self.time_step)
        CheckLength("", "q_test", self.q_test, N)
        CheckRange("", "peak_fraction", self.peak_fraction, 0.0, 1.0, low_open=True)
        CheckPositive("", "ramp_time", self.ramp_time)
        CheckNonNegative("", "sensor_noise", self.sensor_noise)
        CheckSeed("", "seed", self.seed)


def TriangleTorque(t: np.ndarray, peak: np.ndarray, T: float) -> np.ndarray:
    """τ(t): 0 → +peak in T, → −peak in 2T, → 0 in T, smoothed at the turns by the
    interpolation of the samples (shape (len(t), 7))."""
    s = np.clip(t / T, 0.0, 4.0)[:, None]
    shape = np.where(s <= 1.0, s, np.where(s <= 3.0, 2.0 - s, s - 4.0))
    return shape * np.asarray(peak)[None, :]


def FitCompliances(tau: np.ndarray, phi: np.ndarray, T1: float, T2: float):
    """Least squares φ = c1 min(|τ|, T1) + c2 clip(|τ| − T1, 0, T2 − T1) + c3 max(|τ| − T2, 0)
    (times sign τ) → (K̂1, K̂2, K̂3, RMS residual [rad]); K̂ = inf for a segment the data
    never reach (no information there: the estimate keeps the previous segment's slope)."""
    a = np.abs(tau)
    Phi = np.column_stack((np.minimum(a, T1), np.clip(a - T1, 0.0, T2 - T1),
                           np.maximum(a - T2, 0.0))) * np.sign(tau)[:, None]
    used = np.abs(Phi).max(axis=0) > 0
    c = np.zeros(3)
    c[used], *_ = np.linalg.lstsq(Phi[:, used], phi, rcond=None)
    for i in range(1, 3):
        if not used[i]:
            c[i] = c[i - 1]
    rms = float(np.sqrt(np.mean((phi - Phi @ c) ** 2)))
    return 1.0 / c[0], 1.0 / c[1], 1.0 / c[2], rms


def _Round(x: float) -> float:
    return float(f"{x:.4g}")


class _BrakedRun(NamedTuple):
    """What the braked-motor experiment recorded (every 10 plant steps)."""

    peak: np.ndarray  # the peak external torque per joint [N·m]
    tau_spring: np.ndarray  # the torque the spring carries (samples × 7) [N·m]
    phi: np.ndarray  # θ − q_ext, the deflection the gauge and the encoders show [rad]
    theta: np.ndarray  # the motor encoders [rad]


def _RunBraked(config: StiffnessIdentificationConfig, truth) -> _BrakedRun:
    """The truth robot with its motors braked at q_test, each link loaded by the triangle
    torque through `external_torque`, the link angle read by the external gauge."""
    from pydrake.multibody.plant import MultibodyPlantConfig
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig
    from pa10_drake.truth.robot import MakeRobot, WallConfig
    from pa10_drake.truth.sensors import ForceSensorConfig

    truth = dataclasses.replace(
        truth,
        plant=MultibodyPlantConfig(
            time_step=config.time_step,
            discrete_contact_approximation=truth.plant.discrete_contact_approximation),
        initial_q=list(config.q_test), initial_v=[0.0] * N, wall=WallConfig(enabled=False),
        ft_sensor=ForceSensorConfig(ideal=True),
        drive=dataclasses.replace(truth.drive, motor_inertia_scale=1e8))  # the brakes
    robot, plant, instance = MakeRobot(truth, external_torque=True)
    effort = np.array([plant.get_joint_actuator(i).effort_limit()
                       for i in plant.GetJointActuatorIndices(instance)])[:N]
    peak = config.peak_fraction * effort
    T = config.ramp_time
    t_knots = np.linspace(0.0, 4.0 * T, 401)
    tau_ext = TriangleTorque(t_knots, peak, T)
    builder = DiagramBuilder()
    builder.AddSystem(robot)
    # The motors hold their gravity torque at the test pose (the brake's reaction)
    model = IdentifiedModel(IdentifiedModelConfig())
    g_hat = model.Gravity(np.asarray(config.q_test, float))
    hold = builder.AddSystem(ConstantVectorSource(g_hat))
    builder.Connect(hold.get_output_port(), robot.GetInputPort("actuation"))
    weights = builder.AddSystem(TrajectorySource(PiecewisePolynomial.CubicShapePreserving(
        t_knots, tau_ext.T, zero_end_point_derivatives=True)))
    builder.Connect(weights.get_output_port(), robot.GetInputPort("external_torque"))
    h = config.time_step
    motor_log = LogVectorOutput(robot.GetOutputPort("measured_state"), builder, 10 * h)
    link_log = LogVectorOutput(robot.GetOutputPort("true_state"), builder, 10 * h)
    tau_log = LogVectorOutput(weights.get_output_port(), builder, 10 * h)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), instance,
                       np.asarray(config.q_test, float))
    simulator.AdvanceTo(4.0 * T)
    theta = motor_log.FindLog(context).data()[:N].T  # motor encoders
    q_true = link_log.FindLog(context).data()[:N].T
    rng = np.random.default_rng(config.seed)
    q_ext = q_true + config.sensor_noise * rng.standard_normal(q_true.shape)  # the gauge
    tau = tau_log.FindLog(context).data().T
    # The spring carries the external torque less the gravity change (ĝ, the lab's model)
    g_now = np.array([model.Gravity(q) for q in q_ext])
    tau_spring = -(tau - (g_now - g_hat))
    return _BrakedRun(peak, tau_spring, theta - q_ext, theta)


def _JointRecord(j: int, run: _BrakedRun, curve) -> dict:
    """Joint j's fit against the truth's curve (the truth for the record only)."""
    K1, K2, K3, rms = FitCompliances(run.tau_spring[:, j], run.phi[:, j], curve.T1[j],
                                     curve.T2[j])
    return {
        "joint": f"joint{j + 1}", "peak_torque": float(run.peak[j]),
        "truth": {"k1": float(curve.K1[j]), "k2": float(curve.K2[j]),
                  "k3": float(curve.K3[j]), "t1": float(curve.T1[j]),
                  "t2": float(curve.T2[j])},
        "fit": {"k1": K1, "k2": K2, "k3": K3, "rms_deflection_error": rms},
        "error": {"k1": K1 / curve.K1[j] - 1, "k2": K2 / curve.K2[j] - 1,
                  "k3": K3 / curve.K3[j] - 1},
        "motor_motion_rad": float(np.ptp(run.theta[:, j])),
    }


def RunStiffnessIdentification(config: StiffnessIdentificationConfig | None = None,
                               out_dir: Path | None = None, truth=None) -> dict:
    """The experiment (module docstring); writes the outputs to `out_dir` if given."""
    from pa10_drake.truth.robot import RobotConfig

    config = config or StiffnessIdentificationConfig()
    wall0, cpu0 = time.perf_counter(), time.process_time()
    truth = truth or RobotConfig()
    run = _RunBraked(config, truth)
    curve = MakeSpringCurve(truth.drive)
    records = [_JointRecord(j, run, curve) for j in range(N)]
    estimate = {"drive_estimate": {
        "enabled": True,
        "stiffness_k1": [_Round(r["fit"]["k1"]) for r in records],
        "stiffness_k2": [_Round(r["fit"]["k2"]) for r in records],
        "stiffness_k3": [_Round(r["fit"]["k3"]) for r in records],
        "stiffness_t1": [float(x) for x in curve.T1],
        "stiffness_t2": [float(x) for x in curve.T2],
    }}
    data = {"description": "Virtual stiffness identification, motors braked, links loaded "
                           "(pa10_drake/identification/stiffness_identification.py)",
            "config": dataclasses.asdict(config), "joints": records,
            "drive_estimate": estimate["drive_estimate"],
            "simulated_s": 4.0 * config.ramp_time, "wall_s": time.perf_counter() - wall0,
            "cpu_s": time.process_time() - cpu0}
    if out_dir is not None:
        from pa10_drake.scenario.scenario_files import DumpYaml

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "stiffness_identification.json").write_text(
            json.dumps(Jsonable(data), indent=1))
        (out_dir / "drive_estimate.yaml").write_text(
            "# Harmonic-drive stiffness identified by scripts/identify_stiffness.py (motors "
            "braked, links loaded)\n" + DumpYaml(estimate))
        PlotStiffness(data, run.tau_spring, run.phi, curve,
                      out_dir / "stiffness_identification.png")
    return data


def PlotStiffness(data, tau_spring, phi, curve, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(12.4, 5.0))
    for j, ax in enumerate(axes.flat[:N]):
        r = data["joints"][j]
        ax.plot(tau_spring[:, j], phi[:, j] * 1e3, ".", ms=1.0, color="0.6", label="measured")
        tau = np.linspace(-r["peak_torque"], r["peak_torque"], 200)
        truth = np.array([SpringDeflection(np.full(N, x), curve)[j] for x in tau])
        ax.plot(tau, truth * 1e3, lw=1.0, color="k", label="truth τ_s⁻¹")
        f = r["fit"]
        fit = np.array([_FitDeflection(x, f, curve.T1[j], curve.T2[j]) for x in tau])
        ax.plot(tau, fit * 1e3, "--", lw=1.0, color="tab:red", label="fit")
        ax.set_title(f"{r['joint']}: K̂1 {f['k1']:.3g} ({100 * r['error']['k1']:+.1f} %)",
                     fontsize=8)
        ax.set_xlabel("spring torque [N·m]", fontsize=7)
        ax.set_ylabel("θ − q [mrad]", fontsize=7)
        ax.tick_params(labelsize=7)
    axes.flat[0].legend(fontsize=6)
    axes.flat[-1].axis("off")
    fig.suptitle("Harmonic-drive stiffness: motors braked, links loaded, link angle by an "
                 "external sensor", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def _FitDeflection(tau: float, fit: dict, T1: float, T2: float) -> float:
    a = abs(tau)
    phi = (min(a, T1) / fit["k1"] + min(max(a - T1, 0.0), T2 - T1) / fit["k2"]
           + max(a - T2, 0.0) / fit["k3"])
    return phi if tau >= 0 else -phi
