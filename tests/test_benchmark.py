"""scripts/benchmark.py --quick writes a benchmark.json of the documented structure.

Structure only: no assertion on any timing (they depend on the machine and its load).
One subprocess run of the quick benchmark (~1.5 min on the 2-core machine: the side-by-side,
the study and Monte-Carlo in small, the throughput block, every section of issue 16).
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SYSTEMS = (
    "outer_osc",
    "inner_loop",
    "conventional_osc",
    "drive_units",
    "ft_sensor",
    "reference",
    "computed_torque",
    "joint_pid",
)
FLOOR = (
    "CalcMassMatrix",
    "CalcBiasTerm",
    "CalcGravityGeneralizedForces",
    "CalcJacobianSpatialVelocity",
    "CalcBiasSpatialAcceleration",
    "SetPositions+SetVelocities",
    "np.linalg.cholesky 7x7",
    "two np.linalg.solve",
    "opspace.OpspaceTerms",
)
CELL_FIELDS = (
    "controller",
    "outer_hz",
    "inner_hz",
    "fig4_position_rms_mm",
    "fig4_position_max_mm",
    "fig7_force_std_N",
    "fig7_contact_loss_fraction",
    "real_time_factor",
)
EXPERIMENT_FILES = (
    "fig3c_joint_tracking",
    "fig4_line",
    "fig5_star",
    "fig6_null_space",
    "fig7_force",
    "fig9_contour",
)


def _Positive(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x) and x > 0


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("benchmark")
    proc = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "benchmark.py"), "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=REPO,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads((out / "benchmark.json").read_text()), out


def test_top_level_keys_and_markdown(quick):
    data, out = quick
    for key in ("machine", "real_time_factor", "tick_us", "floor_us", "rate_sweep", "mujoco",
                "study", "montecarlo", "throughput", "conclusions"):
        assert key in data, key
    text = (out / "benchmarks.md").read_text()
    assert "| system |" in text and "Rate sweep" in text and "8 kHz" in text
    assert "## Targets (issue 25)" in text and "Tuning throughput" in text
    assert "## Levers" in text
    assert ("Per simulated ms" in text) == (data["profile"].get("tool") == "pyinstrument")
    assert data["settings"]["section_load_average"]["mujoco"]  # the load at each section


def test_side_by_side_with_mujoco(quick):
    """The MuJoCo job beside Fig 4 / Fig 7 multi-rate and their ratios, or (without mujoco)
    a note that says how to install it."""
    mj, targets = quick[0]["mujoco"], quick[0]["conclusions"]["targets"]
    if not mj["available"]:
        assert "pip install" in mj["note"]
        return
    for experiment in ("free", "contact"):
        assert _Positive(mj[experiment]["rtf_median"])
        assert _Positive(mj[experiment]["outer_tick_us_median"])
    for key in ("fig4_multirate", "fig7_1N_multirate"):
        ratio = mj["ratios"][key]
        assert _Positive(ratio["wall"]) and _Positive(ratio["cpu"])
        assert targets[f"mujoco_ratio_{key}"]["target"] == ratio["target"]
    rtf = targets["real_time_factor"]
    assert _Positive(rtf["threshold"]) and rtf["fraction"] == 0.4
    assert not any(name.endswith("_ideal") for name in rtf["below"])


def test_batch_jobs_and_throughput(quick):
    data = quick[0]
    for key in ("study", "montecarlo"):
        job = data[key]
        assert job["returncode"] == 0, job.get("error")
        assert _Positive(job["wall_s"]) and job["runs"] >= 1
    assert data["montecarlo"]["runs"] == 6  # --quick: one sample × the six scenarios
    tp = data["throughput"]
    assert _Positive(tp["after"]["pairs_per_hour"]) and tp["after"]["pairs"] == 2
    assert tp["after"]["statuses"] == ["ok"]
    assert "skipped" in tp["before"]  # the full run measures the before tree


def test_machine(quick):
    m = quick[0]["machine"]
    for key in ("cpu", "cores", "python", "drake", "numpy", "date"):
        assert m.get(key), key
    assert m["cores"] >= 1


def test_real_time_factor_per_experiment(quick):
    rtf = quick[0]["real_time_factor"]
    # Every paper-experiment file contributes at least one `file/scenario` label.
    for stem in EXPERIMENT_FILES:
        assert any(label.startswith(stem + "/") for label in rtf), stem
    for label, entry in rtf.items():
        assert "error" not in entry, (label, entry.get("error"))
        assert entry["runs"] == 1  # --quick
        for key in ("median", "min", "max"):
            assert _Positive(entry[key]), (label, key)
        assert entry["min"] <= entry["median"] <= entry["max"]


def test_tick_us_both_modes(quick):
    tick = quick[0]["tick_us"]
    for name in SYSTEMS:
        assert name in tick, name
        assert "error" not in tick[name], (name, tick[name].get("error"))
        for mode in ("in_diagram", "isolated"):
            d = tick[name][mode]
            assert _Positive(d["median"]) and _Positive(d["p99"]), (name, mode)
            assert d["p99"] >= d["median"]
            assert d["n"] > 0


def test_floor(quick):
    floor = quick[0]["floor_us"]
    for name in FLOOR:
        assert _Positive(floor[name]["median"]), name
        assert _Positive(floor[name]["p99"]), name


def test_rate_sweep_cells(quick):
    cells = quick[0]["rate_sweep"]
    controllers = {c["controller"] for c in cells}
    assert controllers == {"osc", "multirate_osc"}
    for c in cells:
        for key in CELL_FIELDS:
            assert key in c, key
        assert _Positive(c["real_time_factor"])
        assert c["fig4_status"] == "ok" and c["fig7_status"] == "ok"
        # Quick runs: Fig 4 (0.7 s) reaches its motion window (after 0.5 s); the Fig 7
        # regulation window starts later (null). Either way the fields are there.
        assert c["fig4_position_rms_mm"] is None or _Positive(c["fig4_position_rms_mm"])
        if c["controller"] == "osc":
            assert c["inner_hz"] is None
        else:
            assert c["inner_hz"] % c["outer_hz"] == 0


def test_truth_block(quick):
    """The truth robot alone and its bare plant, measured in the same run (issue 13)."""
    truth = quick[0]["truth"]
    for key in ("rtf", "us_per_step", "plant_only_us_per_step"):
        assert _Positive(truth[key]), key
    assert truth["elastic"] is True
    # the arm holds its pose under its gravity torques (friction and the drives' springs)
    assert truth["held_drift_rad"] < 1e-3
    # pressed on the wall: the bare plant's wall carries the push (J⁺ᵀ of τ − g, settling:
    # the quick run is 0.3 s); the truth's joint friction holds most of it, but the tip stays
    # on the wall (measured 0.84 N of 10)
    contact = truth["contact"]
    for key in ("rtf", "us_per_step", "plant_only_us_per_step"):
        assert _Positive(contact[key]), key
    assert 0.5 < contact["plant_only_contact_force_N"] / contact["push_N"] < 1.5
    assert contact["contact_force_N"] > 0.1
    floor = quick[0]["conclusions"]["floor"]
    assert set(floor) == {"free_truth_alone", "free_plant_alone", "contact_truth_alone",
                          "contact_plant_alone"} or not quick[0]["mujoco"].get("available")


def test_profile_per_simulated_ms(quick):
    """The profile's parts per simulated ms (pyinstrument): every sample in one part, and the
    controllers, the truth and Drake's step each seen."""
    prof = quick[0]["profile"]
    if prof.get("tool") != "pyinstrument":
        pytest.skip("pyinstrument not installed: cProfile gives no stacks")
    from pa10_drake.benchmarks import profile

    parts = prof["per_simulated_ms_us"]
    for part in (profile.DRAKE_STEP, profile.CONTROLLERS, profile.TRUTH):
        assert parts.get(part, 0.0) > 0.0, part
    assert set(parts) <= {profile.DRAKE_STEP, profile.CONTROLLERS, profile.LINK_ESTIMATE,
                          profile.TRUTH, profile.SERVICES}


def test_profile_category_is_the_deepest_project_file():
    from pa10_drake.benchmarks.profile import (
        CONTROLLERS,
        DRAKE_STEP,
        LINK_ESTIMATE,
        SERVICES,
        TRUTH,
        Category,
    )

    root = "/x/pa10_drake/"
    assert Category("/usr/lib/numpy/linalg.py", "", CONTROLLERS) == CONTROLLERS  # inherited
    assert Category(root + "control/multirate_osc.py", "OuterOsc", DRAKE_STEP) == CONTROLLERS
    assert Category(root + "control/link_estimate.py", "", CONTROLLERS) == LINK_ESTIMATE
    assert Category(root + "truth/plant_rate.py", "", DRAKE_STEP) == TRUTH
    assert Category(root + "truth/sensors.py", "ContactWrench", DRAKE_STEP) == SERVICES
    assert Category(root + "references/task.py", "", CONTROLLERS) == SERVICES
    assert Category(root + "simulation/logs.py", "", DRAKE_STEP) == SERVICES
    assert Category(root + "model/rigid_body.py", "", CONTROLLERS) == CONTROLLERS


def test_levers_rows(quick):
    """Every variant of the levers section ran on its scenario, with its CPU time and load."""
    from pa10_drake.benchmarks.levers import JOBS

    rows = quick[0]["levers"]
    expected = [(f"{stem}/{name}", v) for stem, name, _, variants in JOBS for v in variants]
    assert [(r["scenario"], r["variant"]) for r in rows] == expected  # --quick: one round
    for r in rows:
        assert "error" not in r, r.get("error")
        assert _Positive(r["cpu_s"]) and r["status"] == "ok" and len(r["load_average"]) == 3
