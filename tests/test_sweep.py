"""Sweeps on Dask (pa10_drake/sweeps/, scripts/sweep.py): a 2×2 grid on a
2-worker LocalCluster, failing cells recorded, --resume, a real `dask scheduler` + `dask
worker`, bad field paths refused before anything runs, seeded sampling, the analytic
boundary and the paired comparison. Runs are 0.05–0.1 s long."""

from __future__ import annotations

import csv
import json
import math
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.sweeps.sweep_plan import (
    AppliedValues,
    DrawSamples,
    PlanSweep,
    TypedWithValues,
)
from pa10_drake.sweeps.sweep_plots import AnalyticStable, PairWins
from pa10_drake.sweeps.sweep_report import WriteReport
from pa10_drake.sweeps.sweep_runner import RunSweep
from pa10_drake.sweeps.sweep_spec import (
    GridAxis,
    RandomField,
    RandomSpec,
    SweepSpec,
    ValidateSpec,
)

REPO = Path(__file__).resolve().parent.parent
SCRIPT = REPO / "scripts" / "sweep.py"
FIG7 = str(REPO / "diagrams" / "fig7_force.yaml")
SCENARIOS = ["conventional_1N", "multirate_1N"]

# A 2×2 grid: K_mp 4000 (fine) or 1e7 (the loader's Jury test refuses it), × a safety bound
# on the tool-tip error of 1e-6 m (the run stops at once: "tracking_error") or the default.
GRID_SPEC = f"""
scenario_file: {FIG7}
scenarios: [conventional_1N, multirate_1N]
duration: 0.1
grid:
  - {{field: controller.gains.kp_motion, values: [4000.0, 1.0e7]}}
  - {{field: safety.max_position_error, values: [1.0e-6, 0.05]}}
derived:
  - {{field: controller.gains.kd_motion, rule: damping_ratio,
     source: controller.gains.kp_motion, ratio: 1.0}}
metrics: [position_error_mm.rms, force_error_N.std]
"""
COLUMNS = ["cell", "scenario", "controller.gains.kp_motion", "safety.max_position_error",
           "status", "message", "position_error_mm.rms", "force_error_N.std", "wall_s"]


def _Write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _Csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _Jsonl(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory):
    """The 2×2 grid × 2 scenarios on a 2-worker LocalCluster, run folders kept."""
    root = tmp_path_factory.mktemp("grid")
    spec = _Write(root / "grid.yaml", GRID_SPEC)
    outcome = RunSweep(spec_path=spec, out_dir=root / "out", workers=2, keep_runs=True)
    return spec, root / "out", outcome


def test_grid_sweep_writes_one_row_per_cell_and_scenario(grid_sweep):
    _, out, outcome = grid_sweep
    rows = _Csv(out / "results.csv")
    assert list(rows[0].keys()) == COLUMNS
    assert sorted((int(r["cell"]), r["scenario"]) for r in rows) == \
        [(c, s) for c in range(4) for s in SCENARIOS]
    assert len(_Jsonl(out / "results.jsonl")) == 8 and outcome.ran == 8
    # Cells are grid-major: cell 1 is K_mp 4000 with the default bound; both scenarios ran.
    for r in rows:
        if r["cell"] == "1":
            assert float(r["controller.gains.kp_motion"]) == 4000.0
            assert float(r["safety.max_position_error"]) == 0.05
            assert r["status"] == "ok" and float(r["position_error_mm.rms"]) >= 0.0
            assert float(r["wall_s"]) > 0.0
    # Both workers took part (one process each).
    assert len({r["worker"] for r in outcome.rows}) == 2


def test_grid_values_reach_the_simulated_scenario(grid_sweep):
    """The kept run's scenario.yaml (what Run simulated) holds the cell's K_mp and the
    derived K_md = 2 ζ √K_mp = 2·√4000 = 126.49 at ζ = 1."""
    _, out, outcome = grid_sweep
    row = next(r for r in outcome.rows if r["cell"] == 1 and r["scenario"] == "multirate_1N")
    scenario = LoadScenario(filename=Path(row["run_dir"]) / "scenario.yaml")
    assert scenario.controller.gains.kp_motion == [4000.0] * 6
    assert scenario.controller.gains.kd_motion == pytest.approx([2.0 * math.sqrt(4000.0)] * 6)
    assert scenario.safety.max_position_error == 0.05
    assert type(scenario.controller).__name__ == "MultirateOsc"  # the tag kept


def test_failing_cells_are_recorded_and_the_others_run(grid_sweep):
    _, out, outcome = grid_sweep
    status = {(r["cell"], r["scenario"]): r for r in outcome.rows}
    for s in SCENARIOS:
        # K_mp = 1e7: refused by the loader's Jury test, the message names the field.
        for cell in (2, 3):
            assert status[cell, s]["status"] == "refused"
            assert "kp_motion/kd_motion" in status[cell, s]["message"]
            assert "unstable" in status[cell, s]["message"]
        # A 1 µm tracking bound: the safety monitor stops the run.
        assert status[0, s]["status"] == "tracking_error"
        assert "max_position_error" in status[0, s]["message"]
        assert status[1, s]["status"] == "ok"
    report = (out / "report.md").read_text()
    assert "| scenario | ok | refused | tracking_error | total |" in report
    assert "| multirate_1N | 1 | 2 | 1 | 4 |" in report
    assert (out / "stability_map.png").stat().st_size > 0


def test_resume_runs_only_the_missing_cells(grid_sweep, tmp_path):
    spec, out, _ = grid_sweep
    copy = tmp_path / "out"
    shutil.copytree(out, copy)
    rows = _Jsonl(copy / "results.jsonl")
    dropped = [(r["cell"], r["scenario"]) for r in rows[::3]]  # 3 of 8 rows
    kept = [r for k, r in enumerate(rows) if k % 3]
    (copy / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in kept)
                                        + '{"cell": 1, "scen')  # and a line cut short
    outcome = RunSweep(spec_path=spec, out_dir=copy, workers=1, resume=True)
    assert outcome.ran == len(dropped) == 3
    after = _Jsonl(copy / "results.jsonl")
    assert len(after) == 8
    # The kept rows were not run again (same worker time, to the digit); the dropped ones
    # were (new rows, appended after the kept ones).
    assert after[:len(kept)] == kept
    assert sorted((r["cell"], r["scenario"]) for r in after[len(kept):]) == sorted(dropped)
    assert len(_Csv(copy / "results.csv")) == 8  # rewritten from results.jsonl
    # Nothing missing: nothing runs.
    assert RunSweep(spec_path=spec, out_dir=copy, resume=True).ran == 0
    # A spec that no longer fits the rows is refused before anything runs.
    changed = _Write(tmp_path / "changed.yaml", GRID_SPEC.replace("1.0e7", "2.0e7"))
    with pytest.raises(ConfigError, match=r"--resume: the spec changed .*grid\[0\]\.values"):
        RunSweep(spec_path=changed, out_dir=copy, resume=True)
    with pytest.raises(ConfigError, match="already holds results.jsonl; pass --resume"):
        RunSweep(spec_path=spec, out_dir=copy)


def _FreePort() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _DaskCli() -> Path | None:
    path = Path(sys.executable).parent / "dask"
    return path if path.exists() else (Path(p) if (p := shutil.which("dask")) else None)


@pytest.mark.skipif(_DaskCli() is None, reason="the `dask` command is not on this venv's PATH")
def test_sweep_through_a_dask_scheduler_and_worker(tmp_path):
    """A real `dask scheduler` and `dask worker` on 127.0.0.1, and scripts/sweep.py
    --scheduler tcp://127.0.0.1:PORT."""
    dask = str(_DaskCli())
    port = _FreePort()
    address = f"tcp://127.0.0.1:{port}"
    spec = _Write(tmp_path / "tiny.yaml", f"""
scenario_file: {FIG7}
scenarios: [conventional_1N, multirate_1N]
duration: 0.05
grid:
  - {{field: robot.wall.stiffness, values: [2.0e4, 1.0e5]}}
metrics: [position_error_mm.rms]
""")
    log = open(tmp_path / "dask.log", "w")
    procs = []
    try:
        procs.append(subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=log, stderr=log))
        procs.append(subprocess.Popen(
            [dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--host",
             "127.0.0.1", "--no-dashboard"], stdout=log, stderr=log))
        out = tmp_path / "out"
        done = subprocess.run([sys.executable, str(SCRIPT), str(spec), "--out", str(out),
                               "--scheduler", address], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 0, done.stderr
        rows = _Jsonl(out / "results.jsonl")
        assert sorted((r["cell"], r["scenario"]) for r in rows) == \
            [(c, s) for c in range(2) for s in SCENARIOS]
        assert all(r["status"] == "ok" for r in rows)
        # Run by the external worker (a LocalCluster would have its own scheduler).
        from dask.distributed import Client

        with Client(address, timeout="10s") as client:
            workers = set(client.scheduler_info()["workers"])
        assert {r["worker"].split(" pid ")[0] for r in rows} <= workers and workers
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
        log.close()


@pytest.mark.parametrize("field, expected", [
    ("robot.wal.stiffness", "grid[1].field: robot.wal.stiffness: unknown field; did you "
                            "mean 'wall'?"),
    # exists for !MultirateOsc only: refused for the !Osc scenario
    ("controller.inner_kp", "grid[1].field: controller.inner_kp: unknown field 'inner_kp' "
                            "(valid under controller, a !Osc:"),
])
def test_bad_field_path_is_refused_before_anything_runs(tmp_path, field, expected):
    spec = _Write(tmp_path / "bad.yaml", GRID_SPEC.replace("safety.max_position_error", field))
    out = tmp_path / "out"
    started = time.perf_counter()
    done = subprocess.run([sys.executable, str(SCRIPT), str(spec), "--out", str(out)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0]
    assert "Traceback" not in done.stderr
    assert not out.exists()  # nothing ran, nothing was written
    assert time.perf_counter() - started < 30.0


def _Spec(scenarios=SCENARIOS, **kwargs) -> SweepSpec:
    spec = SweepSpec(scenario_file=FIG7, scenarios=list(scenarios),
                     metrics=["force_error_N.std"], **kwargs)
    ValidateSpec(spec)
    return spec


def test_spec_errors_name_the_field():
    cases = [
        (dict(grid=[GridAxis("robot.wall.stiffness", [1.0], mode="scal")]),
         r"grid\[0\]\.mode: 'scal' is not one of \['set', 'scale'\]"),
        (dict(random=RandomSpec(2, 0, [RandomField("robot.wall.stiffness", "loguniform",
                                                   low=0.0, high=1.0)])),
         r"random\.fields\[0\]\.low: 0.0 must be > 0 for loguniform"),
        (dict(random=RandomSpec(2, 0, [RandomField("robot.wall.stiffness", "normal",
                                                   mean=1.0)])),
         r"random\.fields\[0\]\.std: normal needs mean and std"),
        (dict(random=RandomSpec(2, 0, [RandomField("robot.friction.static", "uniform",
                                                   low=1.0, high=2.0,
                                                   also=["robot.friction.static"])])),
         r"random\.fields\[0\]\.also\[0\]: robot\.friction\.static is already set"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ConfigError, match=message):
            _Spec(**kwargs)


def test_sampling_is_seeded_and_reproducible():
    fields = [RandomField("a", "uniform", low=2.0, high=3.0),
              RandomField("b", "loguniform", low=1e4, high=1e6),
              RandomField("c", "normal", mean=5.0, std=0.5),
              RandomField("d", "scale_uniform", low=0.7, high=1.3)]
    bases = {"a": 0.0, "b": 1.0, "c": 0.0, "d": [1.0, 2.0, 3.0]}
    first = DrawSamples(RandomSpec(4000, 7, fields), bases)
    assert first == DrawSamples(RandomSpec(4000, 7, fields), bases)
    assert first != DrawSamples(RandomSpec(4000, 8, fields), bases)
    # More samples keep the first ones (drawn sample by sample).
    assert DrawSamples(RandomSpec(10, 7, fields), bases) == first[:10]
    a, b, c = (np.array([s[k] for s in first]) for k in range(3))
    d = np.array([s[3] for s in first])
    assert d.shape == (4000, 3)  # one factor per entry of the list field
    assert 2.0 <= a.min() and a.max() <= 3.0
    assert 1e4 <= b.min() and b.max() <= 1e6
    # log-uniform: ln b is uniform on [ln 1e4, ln 1e6], mean ln 1e5 (σ/√n ≈ 0.019).
    assert np.mean(np.log(b)) == pytest.approx(math.log(1e5), abs=0.1)
    assert np.mean(c) == pytest.approx(5.0, abs=0.05) and np.std(c) == pytest.approx(0.5, 0.05)
    assert 0.7 <= d.min() and d.max() <= 1.3


def test_scale_distribution_multiplies_the_scenario_base():
    """scale_uniform on the Coulomb levels (with `also` on the static ones): each entry is
    factor × that scenario's base, the same factors for both fields and both scenarios."""
    spec = _Spec(random=RandomSpec(3, 1, [
        RandomField("robot.friction.coulomb", "scale_uniform", low=0.7, high=1.3,
                    also=["robot.friction.static"]),
        RandomField("identified_model.mass_scale", "scale_uniform", low=0.92, high=1.08,
                    per_entry=False)]))
    plan = PlanSweep(spec)
    assert len(plan.cells) == 3 and plan.random_columns == [
        "scale(robot.friction.coulomb)", "scale(identified_model.mass_scale)"]
    for cell in plan.cells:
        factors = cell.draws["scale(robot.friction.coulomb)"]
        k = cell.draws["scale(identified_model.mass_scale)"]
        assert len(factors) == 7 and isinstance(k, float)
        for ref in plan.refs:
            s = ref.scenario
            values = AppliedValues(plan, ref, cell.grid, cell.draws)
            assert values["robot.friction.coulomb"] == pytest.approx(
                [f * c for f, c in zip(factors, s.robot.friction.coulomb)])
            assert values["robot.friction.static"] == pytest.approx(
                [f * c for f, c in zip(factors, s.robot.friction.static)])
            assert values["identified_model.mass_scale"] == pytest.approx(
                [k * m for m in s.identified_model.mass_scale])


def test_analytic_boundary_is_the_jury_condition():
    """K_d = 2√K_p (ζ = 1) at period T: the sampled PD is stable iff K_p T² + 4 √K_p T < 4,
    i.e. √K_p T < −2 + √8 = 0.8284: K_p* = 0.6863 / T² (2.745e6 at 5e-4 s, 6.863e5 at 1e-3)."""
    spec = _Spec(scenarios=["conventional_1N"],  # controller.period: an !Osc field
                 grid=[GridAxis("controller.gains.kp_motion", [1e4]),
                       GridAxis("controller.period", [5e-4])],
                 derived=[_Derived()])
    plan = PlanSweep(spec)
    ref = plan.refs[0]
    base_period = ref.scenario.controller.period
    x_axis, y_axis = spec.grid
    periods = [5e-4, 1e-3]
    k_star = [(math.sqrt(8.0) - 2.0) ** 2 / T**2 for T in periods]
    stable = AnalyticStable(plan, ref, x_axis, y_axis, [0.97 * k_star[0], 1.03 * k_star[0],
                                                         0.97 * k_star[1], 1.03 * k_star[1]],
                            periods)
    assert stable.tolist() == [[True, False, True, True], [False, False, True, False]]
    # The base scenario object is not modified by the copies.
    assert ref.scenario.controller.period == base_period
    other = 1e-3 if base_period != 1e-3 else 5e-4
    changed = TypedWithValues(ref.scenario, {"controller.period": other})
    assert changed.controller.period == other and ref.scenario.controller.period == base_period


def _Derived():
    from pa10_drake.sweeps.sweep_spec import DerivedField

    return DerivedField("controller.gains.kd_motion", "damping_ratio",
                        "controller.gains.kp_motion", 1.0)


def _Row(cell, scenario, status, value):
    return {"cell": cell, "scenario": scenario, "status": status, "message": "",
            "columns": {}, "metrics": {"force_error_N.std": value},
            "contact_loss_fraction": 0.0, "wall_s": 0.1}


def test_paired_comparison_and_monte_carlo_report(tmp_path):
    """4 paired samples: b lower twice, a lower once, a stopped once (b wins that one)."""
    spec = _Spec(random=RandomSpec(4, 0, [RandomField("robot.wall.stiffness", "uniform",
                                                      low=2e4, high=5e4)]))
    plan = PlanSweep(spec)
    a, b = SCENARIOS
    rows = [_Row(0, a, "ok", 0.05), _Row(0, b, "ok", 0.03),
            _Row(1, a, "ok", 0.04), _Row(1, b, "ok", 0.02),
            _Row(2, a, "ok", 0.01), _Row(2, b, "ok", 0.02),
            _Row(3, a, "diverged", None), _Row(3, b, "ok", 0.03)]
    w = PairWins(plan, rows, a, b, "force_error_N.std")
    assert (w["n"], w["a_wins"], w["b_wins"], w["ties"], w["neither"]) == (4, 1, 3, 0, 0)
    assert w["diff"] == pytest.approx([-0.02, -0.02, 0.01])
    spec_file = _Write(tmp_path / "mc.yaml", "# the spec as written\n")
    files = WriteReport(plan, rows, tmp_path, spec_file)
    assert files == ["report.md", "montecarlo_force_error_N_std.png"]
    report = (tmp_path / "report.md").read_text()
    assert ("| conventional_1N | multirate_1N | force_error_N.std | 4 | -0.02 | 25% (5–70) | "
            "75% (30–95) |") in report
    assert "| conventional_1N | force_error_N.std | 3/4 |" in report


@pytest.mark.parametrize("path", sorted((REPO / "diagrams" / "sweeps").glob("*.yaml")),
                         ids=lambda p: p.stem)
def test_shipped_specs_plan_without_running(path):
    """Every spec in diagrams/sweeps/ loads, its fields exist in its scenarios, its cells are
    numbered; the Monte-Carlo spec has ≥ 32 sampled truths over both OSCs, Fig 4 and Fig 7."""
    from pa10_drake.sweeps.sweep_spec import LoadSweepSpec

    plan = PlanSweep(LoadSweepSpec(path))
    spec = plan.spec
    assert len(plan.cells) == math.prod(len(a.values) for a in spec.grid) * max(
        spec.random.samples, 1)
    if path.stem == "montecarlo":
        assert spec.random.samples >= 32
        kinds = {(r.filename.stem, type(r.scenario.controller).__name__) for r in plan.refs}
        assert kinds == {(f, c) for f in ("fig4_line", "fig7_force")
                         for c in ("Osc", "MultirateOsc")}


def test_grid_also_gives_the_same_factor_and_only_restricts_an_axis():
    """`also`: the drive's three segments scaled by one factor; `only`: the wall axis varies
    the force run only, the free-space Fig 4 run keeps its own wall and runs once."""
    from pa10_drake.sweeps.sweep_plan import RunsIn

    spec = _Spec(scenarios=["conventional_1N", "fig4_line.yaml#multirate"], grid=[
        GridAxis("robot.drive.stiffness_k1", [0.5, 1.0], mode="scale",
                 also=["robot.drive.stiffness_k2", "robot.drive.stiffness_k3"]),
        GridAxis("robot.wall.stiffness", [2e4, 2e5], only=["conventional_1N"])])
    plan = PlanSweep(spec)
    force, free = plan.refs
    assert len(plan.cells) == 4
    runs = [(c.index, r.label) for c in plan.cells for r in plan.refs if RunsIn(plan, r, c)]
    # the Fig 4 run only where the wall axis is at its first value (cells 0 and 2)
    assert runs == [(0, "conventional_1N"), (0, "fig4_line.yaml#multirate"),
                    (1, "conventional_1N"), (2, "conventional_1N"),
                    (2, "fig4_line.yaml#multirate"), (3, "conventional_1N")]
    cell = plan.cells[1]  # stiffness × 0.5, wall 2e5
    values = AppliedValues(plan, force, cell.grid, cell.draws)
    d = force.scenario.robot.drive
    for k in ("k1", "k2", "k3"):
        assert values[f"robot.drive.stiffness_{k}"] == pytest.approx(
            [0.5 * x for x in getattr(d, f"stiffness_{k}")])
    assert values["robot.wall.stiffness"] == 2e5
    free_values = AppliedValues(plan, free, plan.cells[0].grid, {})
    assert "robot.wall.stiffness" not in free_values
    assert free_values["robot.drive.stiffness_k3"] == pytest.approx(
        [0.5 * x for x in free.scenario.robot.drive.stiffness_k3])
    # an axis field is checked only against the scenarios it applies to
    spec = _Spec(scenarios=["conventional_1N", "multirate_1N"], grid=[
        GridAxis("controller.period", [5e-4], only=["conventional_1N"])])  # an !Osc field
    assert len(PlanSweep(spec).cells) == 1
    with pytest.raises(ConfigError, match=r"grid\[0\]\.only\[0\]: 'nope' is not one of"):
        _Spec(grid=[GridAxis("robot.wall.stiffness", [1.0], only=["nope"])])
    with pytest.raises(ConfigError, match=r"grid\[0\]\.also\[0\]: robot\.wall\.stiffness is "
                                          r"already set by grid\[0\]\.field"):
        _Spec(grid=[GridAxis("robot.wall.stiffness", [1.0], also=["robot.wall.stiffness"])])


def test_random_fields_inherit_a_distribution_fragment(tmp_path):
    """A spec's random.inherit puts the fragment's fields first; an own entry for the same
    field replaces the inherited one in place; a fragment with other keys is refused."""
    from pa10_drake.sweeps.sweep_spec import LoadSweepSpec

    _Write(tmp_path / "base.yaml", "fields:\n"
           "  - {field: robot.wall.stiffness, distribution: loguniform, low: 2.0e4, high: 2.0e5}\n")
    _Write(tmp_path / "dist.yaml", "inherit: [base.yaml]\nfields:\n"
           "  - {field: robot.friction.coulomb, distribution: scale_uniform, low: 0.7,"
           " high: 1.3, also: [robot.friction.static]}\n")
    spec = _Write(tmp_path / "mc.yaml", f"scenario_file: {FIG7}\nscenarios: [conventional_1N]\n"
                  "metrics: [force_error_N.std]\nrandom:\n  samples: 3\n  seed: 1\n"
                  "  inherit: [dist.yaml]\n  fields:\n"
                  "    - {field: robot.wall.stiffness, distribution: uniform, low: 1.0e4,"
                  " high: 3.0e4}\n"
                  "    - {field: robot.wall.dissipation, distribution: uniform, low: 5.0,"
                  " high: 10.0}\n")
    loaded = LoadSweepSpec(spec)
    assert [(f.field, f.distribution) for f in loaded.random.fields] == [
        ("robot.wall.stiffness", "uniform"), ("robot.friction.coulomb", "scale_uniform"),
        ("robot.wall.dissipation", "uniform")]
    assert loaded.random.inherit == ["dist.yaml"]
    assert len(PlanSweep(loaded).cells) == 3
    _Write(tmp_path / "bad.yaml", "samples: 4\nfields: []\n")
    spec = _Write(tmp_path / "mc2.yaml", f"scenario_file: {FIG7}\nscenarios: [conventional_1N]\n"
                  "metrics: [force_error_N.std]\nrandom: {samples: 1, inherit: [bad.yaml]}\n")
    with pytest.raises(ConfigError, match=r"random\.inherit\[0\]: .*bad\.yaml: a distribution "
                                          r"fragment holds only `fields` and `inherit`, not "
                                          r"samples"):
        LoadSweepSpec(spec)
    spec = _Write(tmp_path / "mc3.yaml", f"scenario_file: {FIG7}\nscenarios: [conventional_1N]\n"
                  "metrics: [force_error_N.std]\nrandom: {samples: 1, inherit: [none.yaml]}\n")
    with pytest.raises(ConfigError, match=r"random\.inherit\[0\]: .*none\.yaml: no such file"):
        LoadSweepSpec(spec)


def test_wilson_interval_closed_forms():
    from pa10_drake.sweeps.sweep_plots import WilsonInterval

    # 32 of 32: the lower end is n / (n + z²) = 32 / 35.84; half of 32: 0.5 ± z·√8/35.84
    z = 1.959964
    lo, hi = WilsonInterval(32, 32)
    assert lo == pytest.approx(32 / (32 + z * z)) and hi == 1.0
    lo, hi = WilsonInterval(16, 32)
    assert (lo + hi) / 2 == pytest.approx(0.5)
    assert hi - lo == pytest.approx(2 * z * math.sqrt(8 + z * z / 4) / (32 + z * z))
    assert hi - lo == pytest.approx(0.32, abs=0.01)  # the issue's ±15–16 points
    lo, hi = WilsonInterval(0, 10)
    assert lo == 0.0 and hi > 0.2
    assert all(math.isnan(x) for x in WilsonInterval(0, 0))
