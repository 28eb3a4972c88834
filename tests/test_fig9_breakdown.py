"""The Fig 9 breakdown's measurements (pa10_drake/paper/fig9_breakdown.py) against closed
forms on synthetic signals: phases that tile the run, Parseval over the bands, reversals
of a sine, and the controller rows' scaling of the case's own gains."""

import numpy as np
import pytest

from pa10_drake.paper import fig9_breakdown as f9

DT = 0.002


def _T(duration=8.5):
    return np.arange(0.0, duration, DT)


def test_the_phases_tile_contact_to_end():
    p = f9.Fig9Phases(1.5, 1.0, 1.5, 4.0, 8.5)
    spans = list(p.values())
    assert spans[0][0] == 1.5 and spans[-1][1] == 8.5
    for (a0, a1), (b0, b1) in zip(spans, spans[1:]):
        assert a1 == pytest.approx(b0)
        assert a1 > a0
    assert p["move, accelerating half"] == pytest.approx((3.0, 5.0))
    assert p["move, decelerating half"] == pytest.approx((5.0, 7.0))


def test_phase_rms_and_share_of_a_step():
    t = _T()
    e = np.where(t < 5.0, 1.0, 3.0)
    phases = f9.Fig9Phases(1.5, 1.0, 1.5, 4.0, 8.5)
    rms = f9.PhaseRms(t, e, phases)
    assert rms["ramp"] == pytest.approx(1.0)
    assert rms["move, decelerating half"] == pytest.approx(3.0)
    share = f9.PhaseShare(t, e, phases)
    assert sum(share.values()) == pytest.approx(1.0)
    # ∑e² per phase ∝ duration × level²: hold is 1.5 s at 9, accelerating half 2 s at 1
    assert share["hold"] / share["move, accelerating half"] == pytest.approx(9 * 1.5 / 2.0,
                                                                             rel=1e-2)


@pytest.mark.parametrize("freq, band", [(0.75, "0–2 Hz"), (7.0, "2–20 Hz"), (60.0, "20–250 Hz")])
def test_a_sine_lands_in_its_band_with_its_rms(freq, band):
    t = _T()
    span = (1.0, 5.0)  # 4 s: a whole number of periods of each frequency
    e = 0.3 + 0.8 * np.sin(2 * np.pi * freq * t)
    bands = f9.BandRms(t, e, span)
    assert bands[band] == pytest.approx(0.8 / np.sqrt(2), rel=1e-3)
    for name, v in bands.items():
        if name != band:
            assert v < 1e-3 * bands[band]


def test_bands_add_in_quadrature_to_the_std():
    rng = np.random.default_rng(3)
    t = _T()
    e = rng.normal(size=len(t)).cumsum() * 0.01 + rng.normal(size=len(t)) * 0.1
    span = (2.0, 6.0)
    bands = f9.BandRms(t, e, span)
    sel = (t >= span[0]) & (t < span[1])
    assert np.sqrt(sum(v**2 for v in bands.values())) == pytest.approx(np.std(e[sel]), rel=1e-9)


def test_reversals_of_a_sine_and_the_error_near_them():
    t = _T(4.0)
    v = np.column_stack([np.sin(2 * np.pi * 1.0 * t + 0.1), np.ones_like(t)])
    assert len(f9.Reversals(v[:, 0])) == 8  # 2 per period, 4 periods
    assert len(f9.Reversals(v[:, 1])) == 0
    # e is 1 within 10 ms of a reversal of joint 1 and 0 elsewhere
    flips = t[f9.Reversals(v[:, 0])]
    e = np.where(np.min(np.abs(t[:, None] - flips[None, :]), axis=1) <= 0.010, 1.0, 0.0)
    out = f9.ReversalRms(t, e, v, (0.0, 4.0), half_width=0.010)
    assert out[0]["reversals"] == 8
    assert out[0]["rms_near_N"] == pytest.approx(1.0)
    assert out[1]["reversals"] == 0 and np.isnan(out[1]["rms_near_N"])


def test_the_force_error_is_along_the_commanded_direction():
    n = 5
    logs = {"force_desired": np.tile([0.0, 20.0, 0.0, 0, 0, 0], (n, 1)),
            "contact_wrench": np.tile([2.0, 19.0, 5.0, 0, 0, 0], (n, 1))}
    e, d = f9.ForceAlongNormal(logs)
    np.testing.assert_allclose(d, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(e, 1.0)


def test_a_controller_row_scales_the_cases_own_gains():
    from pa10_drake.scenario.scenario import LoadScenario

    row = dict(f9.FIG9_ROWS)["force loop's gains ×2 (K_pf, K_if)"]
    for case in ("multirate", "conventional"):
        c = LoadScenario(filename=f9.FIG9, scenario_name=case).controller
        o = f9._Override(f9.FIG9, case, row)["controller"]
        np.testing.assert_allclose(o["gains"]["kp_force"], 2 * np.asarray(c.gains.kp_force))
        np.testing.assert_allclose(o["gains"]["ki_force"], 2 * np.asarray(c.gains.ki_force))


def test_every_row_loads():
    """Every row's override names real fields and values: it loads, or only the force loop's
    stability check refuses it (at stiff shipped gains the ×0.5 filter and ×2 integral rows
    are unstable, and the breakdown records them as refused rows)."""
    from pa10_drake.common.config_check import ConfigError
    from pa10_drake.scenario.scenario import LoadScenario
    from pa10_drake.scenario.scenario_files import DumpYaml

    loaded = 0
    for label, override in f9.FIG9_ROWS:
        for case in ("multirate", "conventional"):
            try:
                LoadScenario(filename=f9.FIG9, scenario_name=case,
                             scenario_text=DumpYaml(f9._Override(f9.FIG9, case, override)))
                loaded += 1
            except ConfigError as e:
                assert "make the sampled force loop unstable" in str(e), (label, case, str(e))
                assert any(k in label for k in ("filter", "gains", "integral")), (label, case)
    assert loaded >= 2 * len(f9.FIG9_ROWS) - 4


def test_the_force_gain_scale_multiplies_under_every_row():
    from pa10_drake.scenario.scenario import LoadScenario

    c = LoadScenario(filename=f9.FIG9, scenario_name="multirate").controller
    rows = dict(f9.FIG9_ROWS)
    plain = f9._Override(f9.FIG9, "multirate", rows["rigid drives (truth)"], 3.0)
    np.testing.assert_allclose(plain["controller"]["gains"]["kp_force"],
                               3 * np.asarray(c.gains.kp_force))
    assert plain["robot"]["drive"]["elastic"] is False
    both = f9._Override(f9.FIG9, "multirate", rows["force loop's integral ×2 (K_if)"], 3.0)
    np.testing.assert_allclose(both["controller"]["gains"]["ki_force"],
                               6 * np.asarray(c.gains.ki_force))
    np.testing.assert_allclose(both["controller"]["gains"]["kp_force"],
                               3 * np.asarray(c.gains.kp_force))
    # the device has no OSC gains: its override is the row's own
    assert f9._Override(f9.FIG9, "compliance_device", {}, 3.0) == {}
