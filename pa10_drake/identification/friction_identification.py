"""Virtual friction identification of the PA10, as a lab would run it on the real arm.

The experiment of the paper's ref. [3], run on the default truth robot (`MakeRobot`:
flexible drives with the friction on the motors, motor encoders, torque-constant errors,
amplifier lag; wall disabled) **just after power-on** (cold: `warmup.time_since_power_on`
0 — each run starts cold; the whole experiment simulates ≈ 190 s, over which the truth's
levels would fall by ≈ 4 %), one joint at a time at the test pose q_test (default: the Fig 4
start pose [0, 0.35, 0, 1.75, 0, −0.53, 0] rad). A lab sees only what it commands and what
the encoders read, so that is all the fit uses:

1. **Constant-velocity sweeps.** For each speed |v| (log-spaced, 0.001 … 0.5 rad/s) and
   each sign, one run from rest: the joint's reference accelerates smoothly to v, runs on
   at constant v, and passes q_test in the middle of the measuring window; the run ends
   with the window. The joint follows under a joint-velocity PI on its motor encoder, the
   other six are locked by a joint PD; all seven get the identified model's feed-forward:

       e = q_d − q̃ = ∫(q̇_d − ṽ) dt,   ė = q̇_d − ṽ           (PI on velocity ≡ PD on q)
       τ_model = Â(q̃) q̈_d + Ĉ(q̃, ṽ) + ĝ(q̃)                  identified model, not truth
       τ = τ_model + m ⊙ (K_p e + K_d ė) + τ_r

   (m: servo mask, 1 except the ramped joint; τ_r: the breakaway ramp, else 0). The friction
   sample is the commanded torque minus the model's gravity/inertia terms,

       τ_f = τ − τ_model − Â_j(q_test) q̈        (q̈ by differencing ṽ; q̈_d = 0 there)

   and its mean over the window is one point of the friction–velocity curve. The window is
   0.01 rad long at high speed but at least 0.25 s (the links ring on the drives' springs at
   6–25 Hz: a window must hold several periods), after 0.3 s of settling.
2. **Breakaway ramps.** From rest at q_test (relaxed bristles), the joint's servo is off
   (m_j = 0) and τ_r,j rises smoothly to 85 % of the friction the slowest fitted sweep
   measured in that direction (0.2 s), then at 25 % of it per second up to 200 %. The
   breakaway torque τ_b is τ − τ_model at the first sample where the encoder has moved
   1e-3 rad (ten times the bristles' presliding). One ramp per sign:

       breakaway_measured = (τ_b+ − τ_b−)/2     the identified model's gravity error
                                                (and any constant offset) cancels
       breakaway_configured = Fs' r(q_test)/k_t = ½[Fs'(1+α) + Fs'(1−α)] r(q_test)/k_t,
                                                Fs' = Fs + c_L |g(q_test)| (cold, loaded)

   the per-sign values against Fs'(1 ± α) r(q_test)/k_t are reported as well.
3. **Least-squares fit** over the sweep points with |v| ≥ 0.05 rad/s (= 5 vs: the
   Stribeck excess has decayed there, and the curve is Coulomb + viscous):
   τ = F̂c sign(v) + σ̂2 v + b, the offset b absorbing the gravity-model error at q_test and
   the asymmetry's even part (the speeds are symmetric, so b does not change F̂c or σ̂2).
   F̂c, σ̂2 are written as the controllers' `friction_estimate`.

What the estimate then carries, as on a real arm: the load the drives transmit at q_test
(c_L |g(q_test)|: joint 2 carries ≈ 42 N·m there), the cold levels, the torque-constant
errors (everything is in commanded torque, ÷ k_t), the ripple averaged by the windows, and
whatever the encoders' quantisation leaves in the means. Its error against the truth over
the experiments (warm, other loads) is `estimate_error.py`'s table.

Outputs (`RunIdentification(config=..., out_dir=...)`, which `scripts/identify_friction.py`
calls):
  friction_identification.json   per joint: configured truth, breakaway, fit, sweep points
  friction_estimate.yaml         `friction_estimate: {...}` for --scenario-text / scenarios
  friction_identification.png    measured points, true steady-state curve, fit
  estimate_error.md              the new estimate's error over the experiments
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np

from pa10_drake.common.jsonable import Jsonable
from pa10_drake.identification.friction_rig import (
    IdentificationConfig,
    IdentificationRobotConfig,
    MakeBench,
    N,
    PlanSweep,
    RampProfile,
    RampTrajectory,
    RunSegment,
    SweepReference,
    _Bench,
    _Constant,
)
from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig
from pa10_drake.paper.estimate_error import ErrorTableMarkdown, EstimateErrors
from pa10_drake.scenario.scenario_files import DumpYaml
from pa10_drake.truth.friction import (
    FrictionLevel,
    FrictionParams,
    LuGreSteadyState,
    MakeFrictionParams,
    StribeckCurve,
)

BREAKAWAY_MARKER_SPEED = 5e-4  # [rad/s] where the figure draws the ramps' breakaway


def FitCoulombViscous(v: np.ndarray, tau: np.ndarray) -> tuple[float, float, float, float]:
    """Least squares τ ≈ F̂c sign(v) + σ̂2 v + b → (F̂c, σ̂2, b, RMS residual)."""
    # Regressors Φ = [sign v, v, 1], θ = argmin ‖Φ θ − τ‖²
    Phi = np.column_stack((np.sign(v), v, np.ones_like(v)))
    theta, *_ = np.linalg.lstsq(Phi, tau, rcond=None)
    residual = tau - Phi @ theta
    return float(theta[0]), float(theta[1]), float(theta[2]), float(np.sqrt(np.mean(residual**2)))


def FrictionSamples(log: dict, joint: int, A_row: np.ndarray) -> np.ndarray:
    """τ_f = τ − τ_model − Â_j q̈ per sample [N·m] (q̈ by differencing the encoders' velocity
    ṽ, as a lab must; used where q̈_d = 0).

    Args:
        log: a `RunSegment` log.
        joint: 0-based joint index.
        A_row: row j of the identified mass matrix Â(q_test).
    """
    q_ddot = np.gradient(log["v_measured"], log["t"], axis=0)
    # τ_f = τ − τ_model − Â_j q̈
    return log["tau"][:, joint] - log["tau_model"][:, joint] - q_ddot @ A_row


def BreakawayTorque(log: dict, joint: int, angle: float) -> float:
    """Breakaway torque of a ramp [N·m]: τ − τ_model of the joint at the first sample where
    its encoder has moved more than `angle` from where the ramp started (far beyond the
    bristles' presliding, ≈ Fs/σ0 ≈ 1e-4 rad); NaN if it never moved that far. The servo is
    off on that joint, so this is the ramp's torque τ_r, read without differencing the
    encoders (whose one-count steps, 1.5e-5 rad in 5e-4 s, are 0.03 rad/s of velocity)."""
    q = log["q_measured"][:, joint]
    moved = np.flatnonzero(np.abs(q - q[0]) > angle)
    if moved.size == 0:
        return math.nan
    k = moved[0]
    return float(log["tau"][k, joint] - log["tau_model"][k, joint])


def _Round(x: float, digits: int = 5) -> float:
    return float(f"{x:.{digits}g}") if math.isfinite(x) else x


def _SweepPoint(bench: _Bench, config: IdentificationConfig, joint: int, v_command: float,
                params: FrictionParams, gain: np.ndarray, A_row: np.ndarray) -> tuple[dict, float]:
    """One constant-velocity sweep of `joint` at `v_command` [rad/s]: the friction the
    encoders show over its window, with the truth's over the same samples (for the record);
    returns (its point, the simulated time [s])."""
    q_test = np.asarray(config.q_test, dtype=float)
    plan = PlanSweep(config, v_command, q_test[joint])
    q0 = q_test.copy()
    q0[joint] = plan.q_start
    log = RunSegment(
        bench,
        q0=q0,
        reference=SweepReference(plan, q_test, joint),
        torque_offset=_Constant(np.zeros(N)),
        mask=np.ones(N),
        duration=plan.window_end,
    )
    w = (log["t"] >= plan.window_start) & (log["t"] <= plan.window_end)
    tau_f = FrictionSamples(log, joint, A_row)[w]
    v_w = log["v_measured"][w, joint]
    # Truth over the same samples: mean of the LuGre steady state where friction
    # acts (the motor, θ, θ̇), at the transmitted load |τ_t| and the time t, in
    # commanded-torque units (÷ k_t: what the command must add)
    truth = np.mean(
        [
            LuGreSteadyState(vk, qk, tk, params, np.abs(tau_k))[1][joint]
            for vk, qk, tk, tau_k in zip(log["theta_dot"][w], log["theta"][w],
                                         log["t"][w], log["tau_transmission"][w])
        ]
    ) / gain[joint]
    point = {
        "v_command": v_command,
        "v_mean": float(np.mean(v_w)),
        "v_std": float(np.std(v_w)),
        "tau_mean": float(np.mean(tau_f)),
        "tau_std": float(np.std(tau_f)),
        "truth_window_mean": float(truth),
        "window_s": [plan.window_start, plan.window_end],
        "q_window_rad": [float(log["q_measured"][w, joint][0]),
                         float(log["q_measured"][w, joint][-1])],
    }
    return point, log["simulated_s"]


def _Breakaway(bench: _Bench, config: IdentificationConfig, joint: int,
               prior: float) -> tuple[float, float]:
    """One slow torque ramp on `joint` from rest at q_test, the others held, scaled by the
    friction `prior` [N·m] a sweep measured in that direction; returns (the breakaway torque
    [N·m], the simulated time [s])."""
    q_test = np.asarray(config.q_test, dtype=float)
    mask = np.ones(N)
    mask[joint] = 0.0
    t, tau_r = RampProfile(config, prior)
    log = RunSegment(
        bench,
        q0=q_test,
        reference=_Constant(q_test),
        torque_offset=RampTrajectory(t, tau_r, joint),
        mask=mask,
        duration=t[-1],
        stop_joint=joint,
        stop_angle=2.0 * config.breakaway_angle,
    )
    return BreakawayTorque(log, joint, config.breakaway_angle), log["simulated_s"]


def IdentifyJoint(
    bench: _Bench,
    config: IdentificationConfig,
    joint: int,
    params: FrictionParams,
    gravity_error: np.ndarray,
    load: np.ndarray,
    gain: np.ndarray,
) -> dict:
    """Sweeps, ramps and fit of one joint; returns its JSON record.

    Args:
        bench: from `MakeBench(config)`.
        config: the experiment.
        joint: 0-based joint index.
        params: the truth friction (for the configured values and the truth columns only).
        gravity_error: g/k_t − ĝ at q_test: what the command must carry at rest beyond the
            identified model's gravity (model error and torque-constant error; for the
            record only: a lab cannot know it) [N·m].
        load: |g(q_test)|, the torque the drives transmit at rest (truth columns) [N·m].
        gain: the truth's torque-constant gains k_t (truth columns: the command a friction
            torque needs is τ_f / k_t).
    """
    q_test = np.asarray(config.q_test, dtype=float)
    A_row = bench.model.MassMatrix(q_test)[joint].copy()
    points = []
    simulated = 0.0  # [s] over all runs of this joint
    for sign in (1.0, -1.0):
        for speed in sorted(config.speeds):
            point, seconds = _SweepPoint(bench, config, joint, sign * speed, params, gain, A_row)
            points.append(point)
            simulated += seconds
    v_pts = np.array([p["v_mean"] for p in points])
    tau_pts = np.array([p["tau_mean"] for p in points])
    fit = np.abs(v_pts) >= config.fit_min_speed
    Fc_fit, viscous_fit, offset_fit, rms = FitCoulombViscous(v_pts[fit], tau_pts[fit])

    # Breakaway: one slow ramp per sign from rest at q_test, scaled by the friction the
    # slowest fitted sweep (|v| ≥ fit_min_speed) measured in that direction.
    slowest = min(v for v in config.speeds if v >= config.fit_min_speed)
    breakaway = {}
    for sign in (1.0, -1.0):
        prior = next(p["tau_mean"] for p in points if p["v_command"] == sign * slowest)
        breakaway[sign], seconds = _Breakaway(bench, config, joint, prior)
        simulated += seconds

    # Configured levels at q_test (v → 0⁺ / 0⁻ with the asymmetry; r(q_test); cold; the
    # load the drive transmits at rest, |g(q_test)|), in commanded-torque units (÷ k_t)
    Fs = params.coulomb[joint] + params.static_minus_coulomb[joint]
    tiny = np.full(N, 1e-12)
    level_plus = FrictionLevel(tiny, q_test, 0.0, params, load)[joint] / gain[joint]
    level_minus = FrictionLevel(-tiny, q_test, 0.0, params, load)[joint] / gain[joint]
    return {
        "joint": f"joint{joint + 1}",
        "Fc": float(params.coulomb[joint]),
        "Fs": float(Fs),
        "viscous": float(params.viscous[joint]),
        "breakaway_configured": 0.5 * (level_plus + level_minus),
        "breakaway_measured": 0.5 * (breakaway[1.0] - breakaway[-1.0]),
        "fit_coulomb": Fc_fit,
        "fit_viscous": viscous_fit,
        "fit_rms_error": rms,
        "fit_offset": offset_fit,
        "breakaway_configured_positive": float(level_plus),
        "breakaway_measured_positive": breakaway[1.0],
        "breakaway_configured_negative": float(level_minus),
        "breakaway_measured_negative": -breakaway[-1.0],
        "gravity_model_error_at_q_test": float(gravity_error[joint]),
        "ripple_factor_at_q_test": float(
            FrictionLevel(np.zeros(N), q_test, 0.0, params)[joint] / Fs
        ),
        "load_at_q_test": float(load[joint]),
        "torque_constant_gain": float(gain[joint]),
        "simulated_s": simulated,
        "points": points,
    }


def EstimateFragment(joints: list[dict], sign_width: float) -> dict:
    """`friction_estimate` mapping from the fit (joints not identified keep the default)."""
    default = FrictionEstimateConfig()
    coulomb, viscous = list(default.coulomb), list(default.viscous)
    for record in joints:
        i = int(record["joint"].removeprefix("joint")) - 1
        coulomb[i] = _Round(max(record["fit_coulomb"], 0.0), 4)
        viscous[i] = _Round(max(record["fit_viscous"], 0.0), 4)
    return {
        "friction_estimate": {
            "enabled": True,
            "coulomb": coulomb,
            "viscous": viscous,
            "sign_width": float(sign_width),
        }
    }


def FragmentText(fragment: dict) -> str:
    """The YAML fragment file: a comment line and one flow mapping."""
    import yaml

    body = yaml.safe_dump(fragment, default_flow_style=True, width=10_000, sort_keys=False)
    return (
        "# Viscous + Coulomb friction estimate identified by scripts/identify_friction.py\n" + body
    )


def RunIdentification(*, config: IdentificationConfig, out_dir: Path,
                      quick: bool = False) -> dict:
    """Runs the experiment; writes the JSON, the YAML fragment and the PNG; returns the data."""
    out_dir.mkdir(parents=True, exist_ok=True)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    bench = MakeBench(config)
    truth = IdentificationRobotConfig(config.time_step, config.q_test, config.truth)
    params = MakeFrictionParams(truth.friction)
    gain = np.asarray(truth.drive.torque_constant_gain, dtype=float)
    q_test = np.asarray(config.q_test, dtype=float)
    g_true = IdentifiedModel(IdentifiedModelConfig(exact=True)).Gravity(q_test)
    gravity_error = g_true / gain - bench.model.Gravity(q_test)
    records = []
    for j in config.joints:
        t0, c0 = time.perf_counter(), time.process_time()
        record = IdentifyJoint(bench, config, j - 1, params, gravity_error, np.abs(g_true),
                               gain)
        record["wall_s"] = time.perf_counter() - t0
        record["cpu_s"] = time.process_time() - c0
        records.append(record)
        print(
            f"  {record['joint']}: breakaway {record['breakaway_measured']:.4f} "
            f"(configured {record['breakaway_configured']:.4f}) N·m, fit Fc "
            f"{record['fit_coulomb']:.4f} N·m, σ2 {record['fit_viscous']:.4f} N·m·s/rad, "
            f"rms {record['fit_rms_error']:.4f} N·m  [{record['simulated_s']:.1f} s simulated "
            f"in {record['wall_s']:.1f} s]",
            flush=True,
        )
    fragment = EstimateFragment(records, config.sign_width)
    (out_dir / "friction_estimate.yaml").write_text(FragmentText(fragment))
    data = {
        "description": "Virtual friction identification on the truth robot (see "
        "scripts/identify_friction.py and docs/friction.md)",
        "quick": quick,
        "units": {"torque": "N·m", "viscous": "N·m·s/rad", "velocity": "rad/s"},
        "config": dataclasses.asdict(config),
        "wall_s": time.perf_counter() - wall0,
        "cpu_s": time.process_time() - cpu0,
        "simulated_s": sum(r["simulated_s"] for r in records),
        "friction_estimate": fragment["friction_estimate"],
        "joints": records,
    }
    # The new estimate's error against the truth over the experiments (estimate_error.py)
    errors = EstimateErrors(scenario_text=DumpYaml(fragment))
    data["estimate_error"] = errors
    (out_dir / "estimate_error.md").write_text(
        "Friction estimate error against the truth, % (docs/truth.md; "
        "pa10_drake/paper/estimate_error.py)\n\n" + ErrorTableMarkdown(errors))
    (out_dir / "friction_identification.json").write_text(json.dumps(Jsonable(data), indent=1))
    PlotCurves(data, params, out_dir / "friction_identification.png")
    return data


# The sweep direction's colour in the friction curves
COLORS = {1.0: "tab:blue", -1.0: "tab:red"}


def _PlotJoint(ax, record: dict, params, q_test: np.ndarray, fit_min: float,
               speeds: np.ndarray) -> None:
    """One joint's axes: the measured points and breakaway per direction, the truth's
    steady state at q_test, the fit, and the symmetric Stribeck curve."""
    j = int(record["joint"].removeprefix("joint")) - 1
    # Measured τ − τ_model = τ_f/k_t + (g/k_t − ĝ)(q_test): shown without the latter
    dg = record["gravity_model_error_at_q_test"]
    for sign in (1.0, -1.0):
        c = COLORS[sign]
        pts = [p for p in record["points"] if np.sign(p["v_command"]) == sign]
        ax.plot(
            [abs(p["v_mean"]) for p in pts],
            [sign * (p["tau_mean"] - dg) for p in pts],
            "o",
            ms=3.5,
            color=c,
        )
        # Breakaway of the ramp in this direction (less the gravity-model error)
        key = "breakaway_measured_positive" if sign > 0 else "breakaway_measured_negative"
        ax.plot([BREAKAWAY_MARKER_SPEED], [record[key] - sign * dg], ">", ms=5, color=c)
        # Truth: LuGre steady state at q_test (asymmetry, ripple r(q_test), cold, load
        # |g(q_test)|), in commanded-torque units
        load = np.full(N, record["load_at_q_test"])
        truth = [
            sign * LuGreSteadyState(np.full(N, sign * s), q_test, 0.0, params, load)[1][j]
            / record["torque_constant_gain"]
            for s in speeds
        ]
        ax.plot(speeds, truth, "-", lw=1.0, color=c, alpha=0.6)
        # Fit: F̂c sign v + σ̂2 v + b, shown from the fit's minimum speed
        vf = speeds[speeds >= fit_min]
        ax.plot(
            vf,
            record["fit_coulomb"]
            + record["fit_viscous"] * vf
            + sign * (record["fit_offset"] - dg),
            "--",
            lw=1.0,
            color=c,
        )
    # Symmetric Stribeck curve at the ripple-scaled levels (the odd part of the truth)
    r = record["ripple_factor_at_q_test"]
    extra = params.load_coefficient[j] * record["load_at_q_test"]
    stribeck = StribeckCurve(
        speeds,
        (params.coulomb[j] + extra) * r,
        (params.coulomb[j] + params.static_minus_coulomb[j] + extra) * r,
        params.stribeck_velocity[j],
        params.stribeck_exponent[j],
        params.viscous[j],
    ) / record["torque_constant_gain"]
    ax.plot(speeds, stribeck, ":", lw=1.0, color="k")
    ax.axvline(fit_min, color="0.8", lw=0.8, zorder=0)
    ax.set_xscale("log")
    ax.set_title(
        f"{record['joint']}: F̂c {record['fit_coulomb']:.2f}, σ̂2 {record['fit_viscous']:.2f}",
        fontsize=8,
    )
    ax.tick_params(labelsize=7)
    ax.set_xlabel("|v| [rad/s]", fontsize=7)
    ax.set_ylabel("|τ_f| [N·m]", fontsize=7)


def PlotCurves(data: dict, params, path: Path) -> None:
    """Per joint: |τ| vs |v| (log), both directions: points, truth at q_test, fit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    q_test = np.asarray(data["config"]["q_test"], dtype=float)
    fit_min = data["config"]["fit_min_speed"]
    records = data["joints"]
    cols = 4
    rows = math.ceil(len(records) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.1 * cols, 2.5 * rows), squeeze=False)
    speeds = np.geomspace(4e-4, 1.0, 200)
    for ax, record in zip(axes.flat, records):
        _PlotJoint(ax, record, params, q_test, fit_min, speeds)
    for ax in list(axes.flat)[len(records) :]:
        ax.axis("off")
    handles = [
        plt.Line2D([], [], marker="o", ls="", color="tab:blue", ms=4, label="measured, v > 0"),
        plt.Line2D([], [], marker="o", ls="", color="tab:red", ms=4, label="measured, v < 0"),
        plt.Line2D([], [], marker=">", ls="", color="0.4", ms=5, label="breakaway (ramp)"),
        plt.Line2D([], [], ls="-", color="0.4", label="truth at q_test (LuGreSteadyState)"),
        plt.Line2D([], [], ls=":", color="k", label="Stribeck curve · r(q_test)"),
        plt.Line2D([], [], ls="--", color="0.4", label="fit F̂c sign v + σ̂2 v + b"),
    ]
    legend_ax = list(axes.flat)[-1] if len(records) < rows * cols else axes.flat[0]
    legend_ax.legend(handles=handles, loc="center", fontsize=7, frameon=False)
    fig.suptitle(
        "Friction–velocity curves at q_test, sign-folded (|τ_f| vs |v|); measured "
        "τ − τ_model less the command's gravity error (g/k_t − ĝ)(q_test)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=80, pil_kwargs={"optimize": True})
    plt.close(fig)
