"""The virtual friction identification (scripts/identify_friction.py,
identification/friction_identification.py).

The end-to-end test runs `--quick` once (all 7 joints, 4 speeds per sign; ~30 s of CPU)
on the default truth (flexible drives, motor encoders, cold) and checks the experiment
against it: the breakaway of the slow torque ramps within 5 % of the loaded,
ripple-modulated static level (Fs + c_L|g|) r(q_test)/k_t, each fitted sweep point within
5 % of the truth's friction over its window, the YAML fragment usable as a scenario
override, and the estimate's error table written.
The pure helpers (fit, sweep timing, ramp) are checked against closed forms.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pa10_drake.model.friction_estimate import FrictionEstimateConfig
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.truth.drive import DriveConfig
from pa10_drake.truth.friction import FrictionConfig

REPO = Path(__file__).resolve().parent.parent
SCRIPT = REPO / "scripts" / "identify_friction.py"
KEYS = {
    "joint",
    "Fc",
    "Fs",
    "viscous",
    "breakaway_configured",
    "breakaway_measured",
    "fit_coulomb",
    "fit_viscous",
    "fit_rms_error",
}


def _Script():
    """The identification's pure helpers (rig and fit), as one namespace."""
    from types import SimpleNamespace

    from pa10_drake.identification import friction_identification, friction_rig

    names = {**vars(friction_rig), **vars(friction_identification)}
    return SimpleNamespace(**{k: v for k, v in names.items() if not k.startswith('__')})


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("friction_identification")
    completed = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--out", str(out)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert completed.returncode == 0, completed.stdout + completed.stderr
    data = json.loads((out / "friction_identification.json").read_text())
    return out, data


def _RippleFactor(q: float, i: int, config: FrictionConfig) -> float:
    # r(q) = 1 + Σₕ Aₕ sin(2π fₕ q + φₕ), written out independently of friction.py
    return 1.0 + sum(
        h.amplitude[i] * math.sin(2.0 * math.pi * h.frequency * q + h.phase[i])
        for h in config.ripple
    )


def test_every_joint_reported_with_the_configured_truth(quick_run):
    _, data = quick_run
    truth = FrictionConfig()
    assert [r["joint"] for r in data["joints"]] == [f"joint{i}" for i in range(1, 8)]
    for i, record in enumerate(data["joints"]):
        assert KEYS <= record.keys(), KEYS - record.keys()
        assert record["Fc"] == pytest.approx(truth.coulomb[i])
        assert record["Fs"] == pytest.approx(truth.static[i])
        assert record["viscous"] == pytest.approx(truth.viscous[i])


def _LoadedStatic(i: int, q_test, truth: FrictionConfig) -> float:
    """Fs' = Fs + c_L |g(q_test)| (cold: W = 1), the truth gravity written out here."""
    from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig

    g = IdentifiedModel(IdentifiedModelConfig(exact=True)).Gravity(np.asarray(q_test))
    return truth.static[i] + truth.load_coefficient[i] * abs(g[i])


def test_breakaway_configured_is_the_loaded_ripple_modulated_static_level(quick_run):
    _, data = quick_run
    truth = FrictionConfig()
    k_t = DriveConfig().torque_constant_gain
    q_test = data["config"]["q_test"]
    for i, record in enumerate(data["joints"]):
        r = _RippleFactor(q_test[i], i, truth)
        Fs = _LoadedStatic(i, q_test, truth) / k_t[i]  # in commanded torque
        # two-sided mean ½[Fs'(1+α) + Fs'(1−α)] r = Fs' r; per sign Fs' (1 ± α) r
        assert record["breakaway_configured"] == pytest.approx(Fs * r, rel=1e-9)
        alpha = truth.asymmetry[i]
        assert record["breakaway_configured_positive"] == pytest.approx(
            Fs * (1.0 + alpha) * r, rel=1e-9
        )
        assert record["breakaway_configured_negative"] == pytest.approx(
            Fs * (1.0 - alpha) * r, rel=1e-9
        )
    # joint 2 carries the arm: its load adds 0.15 · 40.6 ≈ 6 N·m to the 10.1 N·m static level
    assert data["joints"][1]["load_at_q_test"] == pytest.approx(40.6, abs=0.1)


def test_measured_breakaway_within_5_percent_on_every_joint(quick_run):
    _, data = quick_run
    for record in data["joints"]:
        measured, configured = record["breakaway_measured"], record["breakaway_configured"]
        assert math.isfinite(measured), record["joint"]
        assert abs(measured / configured - 1.0) < 0.05, (record["joint"], measured, configured)


def test_sweep_points_measure_the_truth_and_the_fit_is_near_it(quick_run):
    """Each fitted sweep point (|v| ≥ fit_min_speed), less the gravity-model error, is the
    truth's friction over its window within 5 % (+ 0.05 N·m of encoder noise); the fit is
    finite and its F̂c between half the Coulomb and the loaded breakaway level."""
    _, data = quick_run
    fit_min = data["config"]["fit_min_speed"]
    for record in data["joints"]:
        dg = record["gravity_model_error_at_q_test"]
        for p in record["points"]:
            if abs(p["v_command"]) < fit_min:
                continue
            measured, truth = p["tau_mean"] - dg, p["truth_window_mean"]
            assert abs(measured - truth) < 0.05 * abs(truth) + 0.05, (record["joint"], p)
        fit_c, fit_v, rms = record["fit_coulomb"], record["fit_viscous"], record["fit_rms_error"]
        assert all(math.isfinite(x) for x in (fit_c, fit_v, rms)), record["joint"]
        assert 0.5 * record["Fc"] <= fit_c <= 1.1 * record["breakaway_configured"], (
            record["joint"], fit_c)
        assert 0.0 <= rms < 0.05 * record["breakaway_configured"], (record["joint"], rms)


def test_estimate_error_table_written(quick_run):
    out, data = quick_run
    table = (out / "estimate_error.md").read_text()
    assert "fig4_line/conventional" in table and "**all**" in table
    # the default experiments run warm (30 min after power-on): the cold estimate is high
    fig4 = next(r for r in data["estimate_error"] if r["experiment"] == "fig4_line/conventional")
    assert all(e > 0.1 for e in fig4["start"]["coulomb_error"][2:3])


def test_yaml_fragment_loads_as_a_scenario_override(quick_run):
    out, data = quick_run
    fragment = (out / "friction_estimate.yaml").read_text()
    scenario = LoadScenario(
        filename=REPO / "diagrams" / "fig4_line.yaml",
        scenario_name="multirate",
        scenario_text=fragment,
    )
    estimate = scenario.friction_estimate
    assert isinstance(estimate, FrictionEstimateConfig)
    assert estimate.enabled
    assert estimate.sign_width == pytest.approx(0.01)
    for i, record in enumerate(data["joints"]):
        # the estimate is the fit, floored at 0 (a negative slope is not a friction)
        assert estimate.coulomb[i] == pytest.approx(max(record["fit_coulomb"], 0.0), rel=1e-3)
        assert estimate.viscous[i] == pytest.approx(max(record["fit_viscous"], 0.0), rel=1e-3)
    assert (out / "friction_identification.png").stat().st_size > 10_000


def test_fit_recovers_coulomb_viscous_and_offset_exactly():
    script = _Script()
    v = np.array([0.05, 0.1, 0.5, -0.05, -0.1, -0.5])
    # τ = 3 sign(v) + 7 v + 0.2  →  (F̂c, σ̂2, b, rms) = (3, 7, 0.2, 0)
    tau = 3.0 * np.sign(v) + 7.0 * v + 0.2
    Fc, sigma2, b, rms = script.FitCoulombViscous(v, tau)
    assert (Fc, sigma2, b) == pytest.approx((3.0, 7.0, 0.2), abs=1e-12)
    assert rms == pytest.approx(0.0, abs=1e-12)


def test_sweep_passes_q_test_at_constant_speed_mid_window():
    script = _Script()
    config = script.IdentificationConfig()
    q_hold = np.asarray(config.q_test)
    for v in (0.001, -0.02, 0.5):
        plan = script.PlanSweep(config, v, q_test=q_hold[3])
        reference = script.SweepReference(plan, q_hold, joint=3)
        t_mid = 0.5 * (plan.window_start + plan.window_end)
        # q_d(t_mid) = q_test, q̇_d = v through the window, the other joints held
        assert reference.value(t_mid)[3, 0] == pytest.approx(q_hold[3], abs=1e-12)
        for t in (plan.window_start, t_mid, plan.window_end):
            assert reference.EvalDerivative(t, 1)[3, 0] == pytest.approx(v, rel=1e-9)
        np.testing.assert_allclose(
            np.delete(reference.value(t_mid)[:, 0], 3), np.delete(q_hold, 3), atol=1e-12
        )
        # window = clip(0.01 rad / |v|, 0.25 s, 1 s)
        window = min(max(0.01 / abs(v), 0.25), 1.0)
        assert plan.window_end - plan.window_start == pytest.approx(window)


def test_ramp_rises_smoothly_then_slowly():
    script = _Script()
    config = script.IdentificationConfig()
    t, tau = script.RampProfile(config, prior=-2.0)
    # 0 → 0.85·P in 0.2 s, then 0.25·P per second up to 2·P: ends at 0.2 + 1.15/0.25 s
    assert tau[0] == 0.0
    assert tau[t == 0.2][0] == pytest.approx(-1.7)
    assert t[-1] == pytest.approx(4.8)
    assert tau[-1] == pytest.approx(-4.0)
    assert np.all(np.diff(tau) <= 0.0)
