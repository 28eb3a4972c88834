"""The Section III study: claims and report from synthetic summaries, and the quick study.

The unit tests build summaries by hand (what `simulation.runner.Run` writes) and check the claims'
arithmetic and the report's 'why' paragraphs; the last test runs
`scripts/reproduce_paper.py --quick` in a subprocess (a few minutes) and checks its outputs.
"""

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

from pa10_drake.paper import claims as claims_module
from pa10_drake.paper import reproduction_report
from pa10_drake.paper.paper_experiments import PAPER_8KHZ_RUNS, PAPER_RUNS

REPO = Path(__file__).resolve().parent.parent
FIELDS = ("id", "figure", "claim", "paper", "measured", "measured_encoder", "unit", "holds")
FIGURES = ("fig3c", "fig4", "fig5", "fig6", "fig7", "fig9")


def _Motion(rms, mx, per_axis_rms=(0.01, 0.02, 0.03), status="ok"):
    return {"status": status, "message": "" if status == "ok" else "stopped by safety",
            "simulated_s": 3.0, "wall_s": 6.0, "real_time_factor": 0.5,
            "position_error_mm": {"rms": rms, "max": mx, "final": rms,
                                  "per_axis_rms": list(per_axis_rms),
                                  "per_axis_max": [2 * x for x in per_axis_rms]}}


def _Force(std, p2p, rms, loss=0.0, status="ok"):
    return {"status": status, "message": "", "simulated_s": 7.0, "wall_s": 14.0,
            "real_time_factor": 0.5, "contact_time_s": 1.5,
            "force_error_N": {"mean": 0.01, "std": std, "rms": rms, "peak_to_peak": p2p,
                              "contact_loss_fraction": loss, "window_s": [3.0, 7.0]}}


def _Joint(rms, per_joint, encoder=None):
    """A joint run; `encoder` (rms, per_joint): the errors the encoders see (default: the
    link-side ones halved)."""
    e_rms, e_per = encoder or (rms / 2, [x / 2 for x in per_joint])
    return {"status": "ok", "message": "", "simulated_s": 6.0, "wall_s": 6.0,
            "real_time_factor": 1.0,
            "joint_error_mrad": {"rms": rms, "max": 3 * rms, "per_joint_rms": per_joint,
                                 "per_joint_max": [3 * x for x in per_joint]},
            "joint_error_encoder_mrad": {"rms": e_rms, "max": 3 * e_rms, "per_joint_rms": e_per,
                                         "per_joint_max": [3 * x for x in e_per]}}


def _AllHold() -> dict:
    """Summaries for which every claim holds (the paper's picture): the tuned runs, the
    paper designs' twins with the same numbers, and the 8 kHz conventional runs."""
    results = _Tuned()
    for key, paper in PAPER_RUNS.items():
        results[paper] = copy.deepcopy(results[key])
    results[PAPER_8KHZ_RUNS["1N"]] = _Force(0.7, 2.5, 0.8)  # p-p 2.5 > 1 N: cannot hold 1 N
    results[PAPER_8KHZ_RUNS["10N"]] = _Force(0.3, 1.2, 0.35)  # std 0.3 ≤ 2 × 0.2 N
    return results


def _Tuned() -> dict:
    return {
        "fig3c_joint_tracking/ijc": _Joint(10.0, [5, 10, 6, 8, 4, 3, 2]),
        "fig3c_joint_tracking/computed_torque": _Joint(1.0, [0.5, 1, 0.6, 0.8, 0.4, 0.3, 0.2]),
        "fig4_line/conventional": _Motion(0.6, 2.0),
        "fig4_line/multirate": _Motion(0.05, 0.09),
        "fig5_star/multirate_low_speed": _Motion(0.03, 0.08),
        "fig5_star/multirate_high_speed": _Motion(0.04, 0.095),
        "fig6_null_space/multirate_null_a": _Motion(0.04, 0.1),
        "fig6_null_space/multirate_null_b": _Motion(0.05, 0.12),
        "fig7_force/multirate_1N": _Force(0.05, 0.3, 0.06),
        "fig7_force/conventional_1N": _Force(0.8, 3.0, 0.9),
        "fig7_force/multirate_10N": _Force(0.2, 0.8, 0.25),
        "fig7_force/conventional_10N": _Force(1.5, 6.0, 1.6),
        "fig9_contour/multirate": _Force(0.4, 2.0, 0.5),
        "fig9_contour/compliance_device": _Force(0.5, 2.2, 0.6),
        "fig4_line/multirate_ideal": _Motion(0.003, 0.01),
        "fig4_line/conventional_ideal": _Motion(0.004, 0.02),
    }


def _ById(claims):
    return {c["id"]: c for c in claims}


def test_every_claim_has_the_fields_and_holds_on_the_papers_picture():
    claims = claims_module.MakeClaims(_AllHold())
    assert [c["id"] for c in claims] == list(claims_module.CLAIM_IDS)
    for c in claims:
        assert all(f in c for f in FIELDS), c["id"]
        assert c["holds"] is True, (c["id"], c["criterion"], c["measured"])
    by = _ById(claims)
    # IJC / CT: 10.0 / 1.0 = 10; conventional / multi-rate: 0.6 / 0.05 = 12.
    assert by["fig3c_ct_over_ijc_rms_ratio"]["measured"] == pytest.approx(10.0)
    assert by["fig4_conventional_over_multirate_rms_ratio"]["measured"] == pytest.approx(12.0)
    # Null ratio: max(0.04, 0.05) / min(...) = 1.25; max over both runs: 0.12 mm.
    assert by["fig6_null_ratio"]["measured"] == pytest.approx(1.25)
    assert by["fig6_max_mm"]["measured"] == pytest.approx(0.12)
    assert by["fig9_device_rms_N"]["measured"] == pytest.approx(0.6)
    # every joint's IJC / CT is 10: the worst joint's ratio 10 ≥ 2
    assert by["fig3c_ct_over_ijc_min_joint_ratio"]["measured"] == pytest.approx(10.0)
    assert by["fig7_1N_conventional_8kHz_peak_to_peak_N"]["measured"] == pytest.approx(2.5)
    text = reproduction_report.MakeReport(claims, {"Fig 4": "fig4.png"}, "- truth line")
    assert "18 of 18 claims hold" in text
    assert "## Claims that do not hold" not in text
    assert "![Fig 4](fig4.png)" in text
    assert text.index("truth line") < text.index("## Claims")


def test_position_claims_carry_the_error_the_encoders_see():
    """Beside the true tool tip's error, each position claim carries the same metric from
    `position_error_encoder_mm` (the paper's measurement); other claims carry None."""
    results = _AllHold()
    for key, (rms, mx) in {"fig4_line/conventional_paper": (0.3, 1.0),
                           "fig4_line/multirate_paper": (0.1, 0.2),
                           "fig4_line/conventional": (0.4, 1.0),
                           "fig4_line/multirate": (0.05, 0.3)}.items():
        results[key]["position_error_encoder_mm"] = {"rms": rms, "max": mx, "final": rms}
    by = _ById(claims_module.MakeClaims(results))
    assert by["fig4_conventional_over_multirate_rms_ratio"]["measured_encoder"] == \
        pytest.approx(3.0)
    assert by["fig4_multirate_max_mm"]["measured_encoder"] == pytest.approx(0.2)
    # the tuned twins' encoder view beside: 0.4 / 0.05 = 8, max 0.3 mm
    assert by["fig4_conventional_over_multirate_rms_ratio"]["tuned"]["measured_encoder"] == \
        pytest.approx(8.0)
    assert by["fig4_multirate_max_mm"]["tuned"]["measured_encoder"] == pytest.approx(0.3)
    assert by["fig5_low_speed_max_mm"]["measured_encoder"] is None  # not in its summary
    table = reproduction_report.ClaimsTable(claims_module.MakeClaims(results))
    assert "as the encoders see it" in table and "0.2 mm" in table


def test_a_failing_position_claim_gets_a_why_paragraph_naming_the_dominant_axis():
    results = _AllHold()
    # z dominates: 0.3² / (0.01² + 0.02² + 0.3²) = 0.09 / 0.0905 → 99 %.
    results["fig5_star/multirate_paper_high_speed"] = _Motion(0.2, 0.45, (0.01, 0.02, 0.3))
    claims = claims_module.MakeClaims(results)
    c = _ById(claims)["fig5_high_speed_max_mm"]
    assert c["holds"] is False and c["measured"] == pytest.approx(0.45)
    text = reproduction_report.MakeReport(claims, {}, "truth")
    assert "### `fig5_high_speed_max_mm` (does not hold)" in text
    why = text.split("### `fig5_high_speed_max_mm` (does not hold)")[1]
    assert "the z axis dominates" in why and "99 %" in why
    assert "real-time factor of 0.5" in why


def test_contact_loss_fails_the_1N_claim_and_is_reported():
    results = _AllHold()
    results["fig7_force/multirate_paper_1N"] = _Force(0.05, 0.3, 0.06, loss=0.12)
    claims = claims_module.MakeClaims(results)
    c = _ById(claims)["fig7_1N_multirate_std_N"]
    assert c["holds"] is False  # std 0.05 ≤ 0.1 N but contact lost for 12 % of the window
    why = reproduction_report.WhyParagraph(c)
    assert "contact is lost for 12.0 % of the window" in why


def test_a_run_that_did_not_end_ok_cannot_support_a_claim():
    results = _AllHold()
    results["fig4_line/multirate_paper"] = _Motion(0.05, 0.09, status="safety_stop")
    c = _ById(claims_module.MakeClaims(results))["fig4_multirate_max_mm"]
    assert c["measured"] == pytest.approx(0.09) and c["holds"] is False
    assert "ended `safety_stop`" in reproduction_report.WhyParagraph(c)


def test_an_absent_run_is_not_measured_with_its_reason():
    results = _AllHold()
    del results["fig9_contour/compliance_device"]
    results["fig4_line/multirate_ideal"] = {"status": "not_run",
                                            "message": "no scenario multirate_ideal"}
    by = _ById(claims_module.MakeClaims(results))
    for cid in ("fig9_multirate_rms_N", "fig9_device_rms_N", "sanity_ideal_multirate_max_mm"):
        assert by[cid]["holds"] is None, cid
    assert by["fig9_device_rms_N"]["measured"] is None
    assert "fig9_contour/compliance_device is absent" in by["fig9_device_rms_N"]["note"]
    assert "no scenario multirate_ideal" in by["sanity_ideal_multirate_max_mm"]["note"]
    text = reproduction_report.MakeReport(list(by.values()), {}, "truth")
    assert "### `fig9_device_rms_N` (not measured)" in text
    assert "not measured" in text.split("## Claims")[1].split("\n")[2]


def test_conventional_chatter_claims_compare_with_the_multirate_run():
    results = _AllHold()
    # conventional 10 N p-p 1.2 N < 2 × multi-rate 0.8 N = 1.6 N: no chatter; std 0.3 > 0.2.
    results["fig7_force/conventional_paper_10N"] = _Force(0.3, 1.2, 0.4)
    by = _ById(claims_module.MakeClaims(results))
    assert by["fig7_10N_conventional_peak_to_peak_N"]["holds"] is False
    assert by["fig7_10N_multirate_std_N"]["holds"] is True
    # the multi-rate std (0.2 N) is not below a conventional std of 0.15 N
    results["fig7_force/conventional_paper_10N"] = _Force(0.15, 1.2, 0.4)
    assert _ById(claims_module.MakeClaims(results))["fig7_10N_multirate_std_N"]["holds"] is False


def test_claims_are_judged_on_the_paper_designs_with_the_tuned_twin_beside():
    """The conventional OSC's 1 N claim is decided by the paper's eq 16 run; the tuned run
    (which holds 1 N here) is shown beside, in the table and in `tuned`; claims with no tuned
    twin (the 8 kHz runs, Fig 3c) carry None."""
    results = _AllHold()
    results["fig7_force/conventional_1N"] = _Force(0.003, 0.01, 0.03)  # the tuned holds 1 N
    claims = claims_module.MakeClaims(results)
    c = _ById(claims)["fig7_1N_conventional_peak_to_peak_N"]
    assert c["holds"] is True and c["measured"] == pytest.approx(3.0)
    assert c["evidence"][0]["run"] == "fig7_force/conventional_paper_1N"
    assert c["tuned"]["holds"] is False and c["tuned"]["measured"] == pytest.approx(0.01)
    assert c["tuned"]["runs"] == ["fig7_force/conventional_1N"]
    by = _ById(claims)
    assert by["fig7_1N_conventional_8kHz_peak_to_peak_N"]["tuned"] is None
    assert by["fig3c_ct_over_ijc_rms_ratio"]["tuned"] is None
    table = reproduction_report.ClaimsTable(claims)
    assert "tuned: measured (encoders)" in table
    row = next(line for line in table.splitlines()
               if "`fig7_1N_conventional_peak_to_peak_N`" in line)
    assert row.endswith("| 0.01 N | **no** |")
    runs = [dict(s, run=k) for k, s in results.items()]
    for r in runs:
        if r["run"] == "fig7_force/conventional_paper_1N":
            r["force_error_N"]["rms_from_contact"] = 0.8
    text = reproduction_report.MakeReport(claims, {}, "truth", runs=runs)
    section = text.split("## The paper's designs and the tuned ones")[1].split("\n## ")[0]
    assert "measured* joint velocity" in section and "F̂c·tanh(v/w)" in section
    assert "| `fig7_force/conventional_paper_1N` |" in section and "| 0.8 |" in section


def test_fig3c_is_judged_joint_by_joint_as_the_encoders_see_it():
    """CT ten times better overall but, as the encoders see it, worse than IJC on the wrist:
    the all-joints ratio (link side) holds, the worst joint's in the paper's measure
    (1 / 1.5 = 0.667 < 2) does not; the report tabulates both views."""
    results = _AllHold()
    results["fig3c_joint_tracking/computed_torque"] = _Joint(
        1.0, [0.5, 1, 0.6, 0.8, 0.4, 0.3, 0.2],
        encoder=(0.5, [0.25, 0.5, 0.3, 0.4, 0.2, 0.15, 1.5]))
    claims = claims_module.MakeClaims(results)
    by = _ById(claims)
    assert by["fig3c_ct_over_ijc_rms_ratio"]["holds"] is True
    assert by["fig3c_ct_over_ijc_rms_ratio"]["measured_encoder"] == pytest.approx(10.0)
    c = by["fig3c_ct_over_ijc_min_joint_ratio"]
    assert c["holds"] is False and c["measured"] == pytest.approx(2 / 3)
    assert "the worst is joint 7" in c["note"] and "on the true link angles" in c["note"]
    runs = [dict(s, run=k) for k, s in results.items()]
    text = reproduction_report.MakeReport(claims, {}, "truth", runs=runs)
    table = text.split("## Fig 3c joint by joint")[1]
    # joint 7: link 2 / 0.2 = 10; encoders 1 / 1.5 = 0.667 (RMS and max)
    assert "| 7 | 2 | 0.2 | 10 | 1 | 1.5 | 0.667 | 0.667 |" in table


def test_truth_differences_ignore_the_experiments_own_fields():
    ref = {"robot": {"plant": {"time_step": 5e-4}, "initial_q": [0.0] * 7,
                     "wall": {"enabled": False, "position": [0, 0, 0], "stiffness": 5e4},
                     "friction": {"enabled": True}},
           "identified_model": {"exact": False}, "friction_estimate": {"enabled": True},
           "controller": {"name": "osc"}}
    other = copy.deepcopy(ref)
    other["robot"]["initial_q"] = [1.0] * 7
    other["robot"]["wall"].update(enabled=True, position=[0.8, 0, 0.5])
    other["controller"]["name"] = "multirate_osc"
    assert reproduction_report.TruthDifferences(ref, other) == []
    other["robot"]["friction"]["enabled"] = False
    other["robot"]["wall"]["stiffness"] = 1e5
    assert reproduction_report.TruthDifferences(ref, other) == [
        "robot.friction.enabled = False", "robot.wall.stiffness = 100000.0"]


def test_describe_truth_states_friction_model_errors_and_sensors():
    from pa10_drake.scenario.scenario import Scenario

    text = reproduction_report.DescribeTruth(Scenario())
    for word in ("LuGre", "Identified model: link masses scaled", "Encoders:", "flexible harmonic",
                 "load dependence", "warm-up", "amplifier first-order lag", "at the motors",
                 "Wrist F/T sensor:", "torque-constant gain"):
        assert word in text, word


def test_quick_study_writes_every_output(tmp_path):
    out = tmp_path / "quick"
    proc = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "reproduce_paper.py"), "--quick", "--out",
         str(out)], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    claims = json.loads((out / "claims.json").read_text())
    by = _ById(claims)
    assert set(claims_module.CLAIM_IDS) <= set(by)
    for c in claims:
        assert all(f in c for f in FIELDS), c["id"]
    assert (out / "report.md").read_text().startswith("# ")
    for name in FIGURES:
        assert (out / f"{name}.png").stat().st_size > 10_000, name
    assert (out / "runs" / "fig4_line_multirate" / "summary.json").exists()
    for cid in ("sanity_ideal_multirate_max_mm", "sanity_ideal_conventional_max_mm"):
        assert by[cid]["measured"] is not None and by[cid]["measured"] <= 0.05, by[cid]
        assert by[cid]["holds"] is True, by[cid]


def test_the_study_on_two_workers_is_the_serial_study(tmp_path):
    """--workers 2 runs the experiments in two processes, the longest first; the study
    record lists them in the table's order with the serial study's results, to the bit."""
    only = ["fig4_line/multirate_ideal", "fig4_line/multirate_paper",
            "fig3c_joint_tracking/ijc"]
    studies = {}
    for name, extra in (("serial", []), ("parallel", ["--workers", "2"])):
        out = tmp_path / name
        proc = subprocess.run(
            [sys.executable, str(REPO / "scripts" / "reproduce_paper.py"), "--quick",
             "--no-meshcat", "--out", str(out), "--only", *only, *extra], cwd=REPO,
            capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        studies[name] = json.loads((out / "study.json").read_text())
    a, b = studies["serial"], studies["parallel"]
    assert (a["workers"], b["workers"]) == (1, 2) and "--workers 2" in b["command"]
    assert [r["run"] for r in b["runs"]] == [r["run"] for r in a["runs"]]
    assert len(a["runs"]) == 3
    for ra, rb in zip(a["runs"], b["runs"]):
        assert ra["status"] == rb["status"] == "ok", ra["run"]
        for key in ("joint_error_mrad", "position_error_mm", "torque", "joint_error_encoder_mrad"):
            assert ra.get(key) == rb.get(key), (ra["run"], key)
        assert ra.get("position_error_mm") or ra.get("joint_error_mrad"), ra["run"]
    assert (tmp_path / "parallel" / "runs" / "fig4_line_multirate_paper" / "summary.json").exists()
    claims = {n: [(c["id"], c["measured"], c["holds"]) for c in json.loads(
        (tmp_path / n / "claims.json").read_text())] for n in studies}
    assert claims["parallel"] == claims["serial"]
    assert any(m is not None for _, m, _ in claims["serial"])
