"""Tests of models/pa10.urdf against closed forms computed from pa10_parameters.md."""

from __future__ import annotations

import importlib.util
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Role, SceneGraph, Sphere
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex, RevoluteJoint

MODELS = Path(__file__).resolve().parents[1] / "models"
URDF = MODELS / "pa10.urdf"

JOINT_NAMES = [f"joint{i}" for i in range(1, 8)]
# Paper limits: ±range [deg], speed [rad/s], torque [N·m] (S1 S2 S3 E1 E2 W1 W2).
RANGE_DEG = [177, 91, 174, 137, 255, 165, 255]
SPEED = [1, 1, 2, 2, 2 * math.pi, 2 * math.pi, 2 * math.pi]
TORQUE = [158, 158, 68, 68, 17, 17, 17]
AXES = [[0, 0, 1], [0, 1, 0]] * 3 + [[0, 0, 1]]
ROTOR_INERTIA = np.array([3.0e-4, 3.0e-4, 8.5e-5, 8.5e-5, 2.3e-6, 2.3e-6, 2.3e-6])
GEAR_RATIO = 50.0
# MHI link masses [kg]: base, link1 … link7.
LINK_MASS = [3.04, 9.78, 8.41, 3.52, 4.31, 3.45, 1.46, 0.24]
FT_MASS = 0.30
G = 9.81  # [m/s²] Drake's default gravity

# Tool from its drawing (aluminium 2700 kg/m³): adapter disc r 0.032 × 0.010, rod
# r 0.008 × 0.100, sphere r 0.010 centred on the rod end; z in the tool frame.
RHO_AL = 2700.0
TOOL_PARTS = [  # (mass [kg], COM z [m])
    (RHO_AL * math.pi * 0.032**2 * 0.010, 0.005),  # 0.086859 kg
    (RHO_AL * math.pi * 0.008**2 * 0.100, 0.060),  # 0.054287 kg
    (RHO_AL * 4.0 / 3.0 * math.pi * 0.010**3, 0.110),  # 0.011310 kg
]
TOOL_MASS = sum(m for m, _ in TOOL_PARTS)  # 0.152456 kg
TOOL_COM_Z = sum(m * z for m, z in TOOL_PARTS) / TOOL_MASS  # 0.004936/0.152456 = 0.03238 m


def make_plant(urdf_text: str | None = None) -> MultibodyPlant:
    """The PA10 in a discrete plant, base welded to the world, finalized (no geometry)."""
    plant = MultibodyPlant(time_step=1e-4)
    parser = Parser(plant)
    if urdf_text is None:
        parser.AddModels(str(URDF))
    else:
        parser.AddModelsFromString(urdf_text, "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    return plant


@pytest.fixture(scope="module")
def plant() -> MultibodyPlant:
    return make_plant()


def test_committed_urdf_matches_generator():
    spec = importlib.util.spec_from_file_location("gen", MODELS / "generate_pa10_urdf.py")
    gen = importlib.util.module_from_spec(spec)
    sys.modules["gen"] = gen  # dataclasses look their module up while it loads
    spec.loader.exec_module(gen)
    assert URDF.read_text() == gen.make_urdf(), "run python3 models/generate_pa10_urdf.py"


def test_joints_limits_and_actuators(plant):
    assert plant.num_positions() == plant.num_velocities() == 7
    assert plant.num_actuators() == 7
    revolute = [
        plant.get_joint(JointIndex(i))
        for i in range(plant.num_joints())
        if isinstance(plant.get_joint(JointIndex(i)), RevoluteJoint)
    ]
    assert [j.name() for j in revolute] == JOINT_NAMES
    for i, name in enumerate(JOINT_NAMES):
        joint = plant.GetJointByName(name, plant.GetModelInstanceByName("pa10"))
        limit = math.radians(RANGE_DEG[i])
        assert joint.position_lower_limits()[0] == pytest.approx(-limit, abs=1e-10)
        assert joint.position_upper_limits()[0] == pytest.approx(limit, abs=1e-10)
        assert joint.velocity_upper_limits()[0] == pytest.approx(SPEED[i], abs=1e-10)
        assert joint.velocity_lower_limits()[0] == pytest.approx(-SPEED[i], abs=1e-10)
        np.testing.assert_allclose(joint.revolute_axis(), AXES[i])
        assert joint.default_damping() == 0.0
        assert joint.velocity_start() == i  # q, v in joint1 … joint7 order
        actuator = plant.GetJointActuatorByName(f"{name}_motor")
        assert actuator.joint().name() == name
        assert actuator.effort_limit() == pytest.approx(TORQUE[i])
        assert actuator.default_rotor_inertia() == pytest.approx(ROTOR_INERTIA[i])
        assert actuator.default_gear_ratio() == GEAR_RATIO
    for name, parent, child in [
        ("ft_sensor_weld", "link7", "ft_sensor"),
        ("tool_weld", "ft_sensor", "tool"),
    ]:
        weld = plant.GetJointByName(name)
        assert weld.type_name() == "weld"
        assert (weld.parent_body().name(), weld.child_body().name()) == (parent, child)


def test_total_mass(plant):
    context = plant.CreateDefaultContext()
    # Arm: 3.04 + 9.78 + 8.41 + 3.52 + 4.31 + 3.45 + 1.46 + 0.24 = 34.21 kg;
    # + sensor 0.30 + tool 0.152456 = 34.662456 kg.
    assert sum(LINK_MASS) == pytest.approx(34.21)
    names = ["base_link"] + [f"link{i}" for i in range(1, 8)]
    for name, mass in zip(names, LINK_MASS):
        assert plant.GetBodyByName(name).default_mass() == pytest.approx(mass, rel=1e-12)
    assert plant.GetBodyByName("ft_sensor").default_mass() == pytest.approx(FT_MASS)
    assert plant.GetBodyByName("tool").default_mass() == pytest.approx(TOOL_MASS, rel=1e-9)
    assert plant.CalcTotalMass(context) == pytest.approx(34.21 + 0.30 + TOOL_MASS, rel=1e-9)


def test_zero_pose_forward_kinematics(plant):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.zeros(7))
    # Set-B heights: S1/S2 0.317; E1 0.317 + 0.45 = 0.767; W1 0.767 + 0.48 = 1.247;
    # flange 1.247 + 0.07 = 1.317; tool face 1.317 + 0.03 (sensor) = 1.347;
    # tip centre 1.347 + 0.01 (adapter) + 0.10 (rod) = 1.457.
    expected_z = {
        "link1": 0.317,
        "link2": 0.317,
        "link3": 0.767,
        "link4": 0.767,
        "link5": 1.247,
        "link6": 1.247,
        "link7": 1.317,
        "ft_sensor": 1.317,
        "tool": 1.347,
        "tool_tip": 1.457,
    }
    for name, z in expected_z.items():
        X_WF = plant.GetFrameByName(name).CalcPoseInWorld(context)
        np.testing.assert_allclose(X_WF.translation(), [0, 0, z], atol=1e-12, err_msg=name)
        np.testing.assert_allclose(X_WF.rotation().matrix(), np.eye(3), atol=1e-12)
    tool_tip = plant.GetFrameByName("tool_tip")
    assert tool_tip.body().name() == "tool"
    # tool_tip in link7 (flange) frame: 0.03 + 0.01 + 0.10 = 0.14 along z.
    X_7T = tool_tip.CalcPose(context, plant.GetFrameByName("link7"))
    np.testing.assert_allclose(X_7T.translation(), [0, 0, 0.14], atol=1e-12)


def test_mass_matrix_contains_reflected_rotor_inertia(plant):
    text = URDF.read_text()
    stripped, count = re.subn(r"<transmission.*?</transmission>", "", text, flags=re.S)
    assert count == 7
    bare = make_plant(stripped)
    assert bare.num_actuators() == 0
    M = plant.CalcMassMatrix(plant.CreateDefaultContext())
    M_bare = bare.CalcMassMatrix(bare.CreateDefaultContext())
    # ρ² Iᵣ = 2500 · [3e-4, 3e-4, 8.5e-5, 8.5e-5, 2.3e-6 ×3] = [0.75, 0.75, 0.2125, 0.2125,
    # 0.00575, 0.00575, 0.00575] kg·m², added on the diagonal only.
    reflected = GEAR_RATIO**2 * ROTOR_INERTIA
    np.testing.assert_allclose(reflected, [0.75, 0.75, 0.2125, 0.2125] + [0.00575] * 3)
    np.testing.assert_allclose(M - M_bare, np.diag(reflected), rtol=0, atol=1e-9)


def test_mass_matrix_symmetric_positive_definite(plant):
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(7)
    lower = plant.GetPositionLowerLimits()
    upper = plant.GetPositionUpperLimits()
    reflected_min = GEAR_RATIO**2 * ROTOR_INERTIA.min()  # 0.00575 kg·m²
    for _ in range(50):
        plant.SetPositions(context, rng.uniform(lower, upper))
        M = plant.CalcMassMatrix(context)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12)
        # M = M_rigid + diag(ρ²Iᵣ) with M_rigid ≻ 0, so λ_min(M) > min ρ²Iᵣ (Weyl).
        assert np.linalg.eigvalsh(M).min() > reflected_min


def test_gravity_torque_with_horizontal_arm(plant):
    context = plant.CreateDefaultContext()
    np.testing.assert_allclose(plant.gravity_field().gravity_vector(), [0, 0, -G])
    q = np.zeros(7)
    q[1] = math.pi / 2  # S2 +90°: the arm points along world +x
    plant.SetPositions(context, q)
    tau_g = plant.CalcGravityGeneralizedForces(context)
    # A COM at distance d along +x feels (d,0,0) × (0,0,−m g) = (0, m g d, 0) about S2:
    # τ_g2 = g Σ mᵢ dᵢ, dᵢ from S2 along the arm (COM table; link frames at the axes):
    #   link2      8.41 × 0.0618                        = 0.51974
    #   link3      3.52 × (0.45 − 0.0929 = 0.3571)      = 1.25699
    #   link4      4.31 × (0.45 + 0.0446 = 0.4946)      = 2.13173
    #   link5      3.45 × (0.93 − 0.1663 = 0.7637)      = 2.63477
    #   link6      1.46 × (0.93 − 0.0315 = 0.8985)      = 1.31181
    #   link7      0.24 × (1.00 − 0.0305 = 0.9695)      = 0.23268
    #   ft_sensor  0.30 × (1.00 + 0.015 = 1.015)        = 0.30450
    #   tool     0.152456 × (1.03 + 0.03238 = 1.06238)  = 0.16197
    #   Σ = 8.55418 kg·m  →  τ_g2 = 9.81 × 8.55418 = 83.916 N·m
    moments = [
        8.41 * 0.0618,
        3.52 * (0.45 - 0.0929),
        4.31 * (0.45 + 0.0446),
        3.45 * (0.93 - 0.1663),
        1.46 * (0.93 - 0.0315),
        0.24 * (1.00 - 0.0305),
        FT_MASS * (1.00 + 0.015),
        TOOL_MASS * (1.03 + TOOL_COM_Z),
    ]
    assert sum(moments) == pytest.approx(8.55418, abs=1e-5)
    assert tau_g[1] == pytest.approx(G * sum(moments), rel=1e-9)
    assert tau_g[1] == pytest.approx(83.916, abs=1e-3)
    # Vertical axes (S1) and axes along the arm (S3, E2, W2) feel no gravity torque.
    np.testing.assert_allclose(tau_g[[0, 2, 4, 6]], 0.0, atol=1e-9)


def test_only_collision_geometry_is_the_tool_tip():
    plant = MultibodyPlant(time_step=1e-4)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    Parser(plant).AddModels(str(URDF))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    inspector = scene_graph.model_inspector()
    proximity = inspector.GetAllGeometryIds(Role.kProximity)
    assert len(proximity) == 1
    (tip,) = proximity
    assert plant.GetBodyFromFrameId(inspector.GetFrameId(tip)).name() == "tool"
    shape = inspector.GetShape(tip)
    assert isinstance(shape, Sphere) and shape.radius() == pytest.approx(0.01)
    np.testing.assert_allclose(inspector.GetPoseInFrame(tip).translation(), [0, 0, 0.11])
    props = inspector.GetProximityProperties(tip)
    assert props.GetProperty("material", "point_contact_stiffness") == 1e6
    assert props.GetProperty("material", "hunt_crossley_dissipation") == 0.0
    assert props.GetProperty("material", "relaxation_time") == 0.0
    friction = props.GetProperty("material", "coulomb_friction")
    assert friction.static_friction() == friction.dynamic_friction() == 0.1
    # Every body is drawn.
    for name in ["base_link"] + [f"link{i}" for i in range(1, 8)] + ["ft_sensor", "tool"]:
        frame_id = plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(name).index())
        assert inspector.NumGeometriesForFrameWithRole(frame_id, Role.kIllustration) > 0
