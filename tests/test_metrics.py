"""Summary metrics (pa10_drake/simulation/metrics.py) against closed forms."""

import numpy as np
import pytest

from pa10_drake.simulation.metrics import (
    ForceErrorMetrics,
    ForceTrackingRms,
    JointErrorMetrics,
)


def _Ramp():
    """1 kHz samples over 0–4 s. The set-point ramps 0 → 1 N along x over 1–2 s and holds;
    the contact force lags it by 0.2 N during the ramp (a stick-slip climb) and tracks
    exactly from 2.5 s on. Contact at t = 1 s."""
    t = np.arange(0, 4.0 + 1e-9, 1e-3)
    fd = np.zeros((len(t), 6))
    fd[:, 0] = np.clip(t - 1.0, 0.0, 1.0)
    f = fd.copy()
    climbing = (t >= 1.0) & (t < 2.5)
    f[climbing, 0] = np.maximum(fd[climbing, 0] - 0.2, 0.0)
    return t, fd, f


def test_rms_from_contact_sees_the_ramp_the_window_leaves_out():
    t, fd, f = _Ramp()
    out = ForceErrorMetrics(t, fd, f, (3.0, 4.0), contact_time=1.0)
    # The window 3–4 s tracks exactly: std 0, RMS 0.
    assert out["std"] == pytest.approx(0.0, abs=1e-12)
    assert out["rms"] == pytest.approx(0.0, abs=1e-12)
    # From contact (1 s) to the end (4 s): the error is 0.2 N where the lag is whole
    # (fd ≥ 0.2: 1.2–2.5 s) and fd itself below it (1.0–1.2 s: fd = t − 1, ∫(t−1)² dt over
    # 0.2 s = 0.2³/3); RMS² = (0.2² · 1.3 + 0.2³/3) / 3.0.
    expected = np.sqrt((0.04 * 1.3 + 0.008 / 3.0) / 3.0)
    assert out["rms_from_contact"] == pytest.approx(expected, rel=2e-3)
    assert ForceTrackingRms(t, fd, f, 1.0, 4.0) == out["rms_from_contact"]


def test_rms_from_contact_is_nan_without_contact_and_absent_without_a_time():
    t, fd, f = _Ramp()
    assert np.isnan(ForceErrorMetrics(t, fd, f, (3.0, 4.0), contact_time=-1.0)[
        "rms_from_contact"])
    assert "rms_from_contact" not in ForceErrorMetrics(t, fd, f, (3.0, 4.0))
    # an empty window keeps the key too (the run ended before it opened)
    empty = ForceErrorMetrics(t, fd, f, (9.0, 9.5), contact_time=1.0)
    assert np.isnan(empty["std"]) and empty["rms_from_contact"] > 0.0


def test_joint_error_per_joint_rms_and_max():
    t = np.linspace(0.0, 1.0, 101)
    q_d = np.zeros((101, 7))
    q = np.zeros((101, 7))
    q[:, 6] = 0.002 * np.sin(2 * np.pi * t)  # joint 7: a 2 mrad sine
    q[50, 0] = -0.001  # joint 1: one sample of 1 mrad
    out = JointErrorMetrics(t, q_d, q)
    assert out["per_joint_max"][6] == pytest.approx(2.0, rel=1e-3)
    assert out["per_joint_max"][0] == pytest.approx(1.0)
    assert out["per_joint_rms"][0] == pytest.approx(np.sqrt(1.0 / 101))
    assert out["per_joint_max"][1:6] == [0.0] * 5
    assert out["max"] == pytest.approx(max(out["per_joint_max"]))


def test_joint_runs_report_the_error_the_encoders_see_beside_the_true_one():
    """A joint-space run's summary has `joint_error_encoder_mrad` from the encoder readings
    (measured_state) beside `joint_error_mrad` from the true link angles: a constant 1 mrad
    drive deflection on joint 2 shows only in the true one."""
    from pa10_drake.scenario.scenario import Scenario
    from pa10_drake.simulation.runner import MetricsFromLogs

    t = np.linspace(0.0, 1.0, 51)
    desired = np.zeros((51, 14))
    true = np.zeros((51, 14))
    true[:, 1] = -1e-3  # the link sags 1 mrad below its motor
    measured = np.zeros((51, 14))
    measured[:, 6] = 2e-3  # the wrist's motor 2 mrad off
    logs = {"t": t, "desired_state": desired, "true_state": true, "measured_state": measured,
            "actuation": np.zeros((51, 7))}
    out = MetricsFromLogs(Scenario(), logs, task_space=False, tip_trajectory=None,
                          effort_limit=np.full(7, 100.0))
    assert out["joint_error_mrad"]["per_joint_rms"][1] == pytest.approx(1.0)
    assert out["joint_error_mrad"]["per_joint_rms"][6] == pytest.approx(0.0)
    assert out["joint_error_encoder_mrad"]["per_joint_rms"][1] == pytest.approx(0.0)
    assert out["joint_error_encoder_mrad"]["per_joint_max"][6] == pytest.approx(2.0)
