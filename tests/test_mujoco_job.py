"""The MuJoCo side of the speed comparison (pa10_drake/benchmarks/mujoco_*.py).

The MJCF is generated from models/pa10.urdf: without mujoco its structure is checked; with
mujoco (the `bench` extra) its mass matrix, bias forces and tool tip equal the truth plant's
(Drake, rotors' inertia included) to round-off, and the job runs. The test extra does not
install mujoco: those tests skip, and the benchmark's section says mujoco is missing.
"""

import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pa10_drake.benchmarks.mujoco_model import MjcfFromUrdf, ReadUrdf

N = 7


def test_mjcf_has_the_urdf_bodies_joints_armature_and_tip():
    root = ET.fromstring(MjcfFromUrdf(time_step=5e-4, wall_x=0.7))
    bodies = [b.get("name") for b in root.iter("body")]
    assert bodies == ["base_link"] + [f"link{i}" for i in range(1, 8)] + ["ft_sensor", "tool"]
    joints = list(root.iter("joint"))
    assert [j.get("name") for j in joints] == [f"joint{i}" for i in range(1, 8)]
    # ρ² I_r: 50² × 3e-4 = 0.75 kg·m² on the shoulder (models/pa10.urdf)
    assert float(joints[0].get("armature")) == pytest.approx(0.75)
    assert ReadUrdf()["armature"]["joint1"] == pytest.approx(0.75)
    (site,) = root.iter("site")
    assert site.get("name") == "tip" and site.get("pos") == "0 0 0.11"
    geoms = {g.get("name") for g in root.iter("geom")}
    assert geoms == {"wall", "tool_tip_collision"}
    assert float(root.find("worldbody/geom").get("pos").split()[0]) == pytest.approx(0.75)
    # a controller's model: masses scaled, no joint friction
    model = ET.fromstring(MjcfFromUrdf(time_step=5e-4, mass_scale=1.1, friction=False))
    masses = [float(i.get("mass")) for i in model.iter("inertial")]
    base = [float(i.get("mass")) for i in root.iter("inertial")]
    np.testing.assert_allclose(masses, 1.1 * np.array(base))
    assert all(j.get("frictionloss") is None for j in model.iter("joint"))


def test_mjcf_dynamics_equal_the_truth_plant():
    """M(q), C(q, q̇) q̇ − g… as MuJoCo's qfrc_bias = C q̇ − τ_g, and the tool tip, at a
    random state: the MJCF is the truth's own arm (to round-off)."""
    mujoco = pytest.importorskip("mujoco")
    from pydrake.multibody.plant import MultibodyPlant

    from pa10_drake.common.pa10 import ParsePa10

    m = mujoco.MjModel.from_xml_string(MjcfFromUrdf(time_step=5e-4))
    d = mujoco.MjData(m)
    plant = MultibodyPlant(0.0)
    ParsePa10(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v = rng.uniform(-1.5, 1.5, N), rng.uniform(-1.0, 1.0, N)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        M = np.zeros((N, N))
        try:  # mujoco ≥ 4: (m, d, dst); before: (m, dst, qM)
            mujoco.mj_fullM(m, d, M)
        except TypeError:
            mujoco.mj_fullM(m, M, d.qM)
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        np.testing.assert_allclose(M, plant.CalcMassMatrix(context), atol=1e-12)
        bias = plant.CalcBiasTerm(context) - plant.CalcGravityGeneralizedForces(context)
        np.testing.assert_allclose(d.qfrc_bias, bias, atol=1e-11)
        np.testing.assert_allclose(
            d.site("tip").xpos, plant.GetFrameByName("tool_tip").CalcPoseInWorld(context)
            .translation(), atol=1e-14)


@pytest.mark.parametrize("experiment", ["free", "contact"])
def test_mujoco_job_runs(experiment):
    pytest.importorskip("mujoco")
    from pa10_drake.benchmarks.mujoco_job import RunMujocoJob

    r = RunMujocoJob(experiment, duration=0.6)
    assert r["completed"] and r["simulated_s"] == pytest.approx(0.6)
    for key in ("rtf", "cpu_rtf", "outer_tick_us", "inner_tick_us", "physics_us_per_step"):
        assert r[key] > 0.0, key
    if experiment == "contact":  # the wall 1 mm away, approached at 2 mm/s from 0.2 s
        assert r["t_contact"] is not None and 0.2 < r["t_contact"] < 0.6
    else:  # the line starts at 0.3 s: the tip follows within a few mm
        assert r["metrics"]["max_move_mm"] < 5.0


def test_side_by_side_without_mujoco_says_so(monkeypatch):
    from pa10_drake.benchmarks.common import MakeOptions
    from pa10_drake.benchmarks.side_by_side import SideBySide

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco → ImportError
    messages = []
    out = SideBySide(MakeOptions(quick=True), messages.append)
    assert out["available"] is False and "pip install" in out["note"]
    assert messages == [out["note"]]


def test_before_tree_is_the_commit_unpacked():
    """The throughput's 'before' code: `git archive` of the commit into a fresh folder."""
    import shutil
    import subprocess

    from pa10_drake.benchmarks.batch_jobs import BEFORE_COMMIT, BeforeTree, TuningPair
    from pa10_drake.benchmarks.common import REPO

    if subprocess.run(["git", "-C", str(REPO), "cat-file", "-e", BEFORE_COMMIT],
                      capture_output=True).returncode != 0:
        pytest.skip(f"{BEFORE_COMMIT} is not in this clone's history")
    tree = BeforeTree(BEFORE_COMMIT)
    try:
        assert (tree / "pa10_drake" / "truth" / "robot.py").exists()
        assert not (tree / "pa10_drake" / "truth" / "plant_rate.py").exists()  # before 25
        jobs = TuningPair("multirate", quick=False, root=tree)
        assert [j[1] for j in jobs] == ["multirate", "multirate_1N"]
        assert jobs[1][3] == 5.0 and "deflection_compensation" in jobs[0][2]
        assert all(j[0].startswith(str(tree)) for j in jobs)
    finally:
        shutil.rmtree(tree, ignore_errors=True)
