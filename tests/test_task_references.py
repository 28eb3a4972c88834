"""Tests of pa10_drake.references.task against closed forms."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from pa10_drake.references.task import (
    MakeMainTrajectory,
    TaskFrameWrench,
    TaskReferenceConfig,
    TaskReferenceSource,
)
from pa10_drake.references.task_trajectories import (
    HoldTrajectory,
    LineTrajectory,
    OrientationSlerp,
    StarTrajectory,
    StarVisitOrder,
)
from pa10_drake.references.time_laws import (
    ApproachDistance,
    ForceRamp,
    MinimumJerkTimeScaling,
    SinusoidalRestPosture,
)

H = 1e-6  # [s] central-difference step


def CentralDifference(f, t, h=H):
    return (np.asarray(f(t + h)) - np.asarray(f(t - h))) / (2.0 * h)


# ----------------------------------------------------------------------------------------
# Time laws
# ----------------------------------------------------------------------------------------


def test_quintic_closed_forms():
    T = 2.0
    # s(0) = 0, ṡ(0) = s̈(0) = 0;  s(T) = 1, ṡ(T) = s̈(T) = 0
    assert MinimumJerkTimeScaling(0.0, T) == (0.0, 0.0, 0.0)
    assert MinimumJerkTimeScaling(T, T) == (1.0, 0.0, 0.0)
    # Just inside the ends: ṡ ≈ 30τ²/T → 0, s̈ ≈ 60τ/T² → 0
    for t in (1e-6, T - 1e-6):
        s, s_dot, s_ddot = MinimumJerkTimeScaling(t, T)
        assert abs(s_dot) < 1e-9 and abs(s_ddot) < 1e-4
    # Midpoint: s = 10/8 − 15/16 + 6/32 = 0.5; ṡ = (30/4 − 60/8 + 30/16)/T = 15/(8T); s̈ = 0
    s, s_dot, s_ddot = MinimumJerkTimeScaling(T / 2, T)
    assert s == pytest.approx(0.5, abs=1e-15)
    assert s_dot == pytest.approx(15.0 / 8.0 / T, rel=1e-14)
    assert s_ddot == pytest.approx(0.0, abs=1e-14)
    # τ = 1/4: s = 10/64 − 15/256 + 6/1024 = 0.103515625
    assert MinimumJerkTimeScaling(0.25, 1.0)[0] == pytest.approx(0.103515625, rel=1e-14)
    # The peak of ṡ is at τ = ½ and is 15/(8T) (ds/dτ·L/T for a distance L)
    ts = np.linspace(0.0, T, 2001)
    assert max(MinimumJerkTimeScaling(t, T)[1] for t in ts) == pytest.approx(15 / 16, rel=1e-12)
    # Held outside [0, T]
    assert MinimumJerkTimeScaling(-1.0, T) == (0.0, 0.0, 0.0)
    assert MinimumJerkTimeScaling(3.0, T) == (1.0, 0.0, 0.0)
    # ṡ and s̈ are the time derivatives of s and ṡ
    for t in (0.3, 0.9, 1.7):
        s_dot_fd = CentralDifference(lambda x: MinimumJerkTimeScaling(x, T)[0], t)
        s_ddot_fd = CentralDifference(lambda x: MinimumJerkTimeScaling(x, T)[1], t)
        assert MinimumJerkTimeScaling(t, T)[1] == pytest.approx(s_dot_fd, rel=1e-7)
        assert MinimumJerkTimeScaling(t, T)[2] == pytest.approx(s_ddot_fd, rel=1e-6)
    # Zero duration is a step
    assert MinimumJerkTimeScaling(0.0, 0.0) == (1.0, 0.0, 0.0)
    assert MinimumJerkTimeScaling(-1e-9, 0.0) == (0.0, 0.0, 0.0)


def test_approach_distance_smooth_start():
    v, T_r = 0.02, 0.5
    # End of the ramp: d = v T_r (5/2 − 3 + 1) = v T_r / 2 = 0.005 m, ḋ = v, d̈ = 0
    d, d_dot, d_ddot = ApproachDistance(T_r, v, T_r)
    assert (d, d_dot, d_ddot) == pytest.approx((0.005, v, 0.0), abs=1e-15)
    # Cruise: d(1.5) = v (1.5 − 0.25) = 0.025 m
    assert ApproachDistance(1.5, v, T_r) == pytest.approx((0.025, v, 0.0), abs=1e-15)
    assert ApproachDistance(-0.1, v, T_r) == (0.0, 0.0, 0.0)
    # Mid-ramp: ḋ = v s(½) = v/2;  d = v T_r (5/32 − 3/32 + 1/64) = v T_r · 5/64
    d, d_dot, _ = ApproachDistance(T_r / 2, v, T_r)
    assert d == pytest.approx(v * T_r * 5 / 64, rel=1e-14)
    assert d_dot == pytest.approx(v / 2, rel=1e-14)
    for t in (0.1, 0.3, T_r - 1e-3, 0.9):
        assert ApproachDistance(t, v, T_r)[1] == pytest.approx(
            CentralDifference(lambda x: ApproachDistance(x, v, T_r)[0], t), rel=1e-7
        )
        assert ApproachDistance(t, v, T_r)[2] == pytest.approx(
            CentralDifference(lambda x: ApproachDistance(x, v, T_r)[1], t), rel=1e-6, abs=1e-9
        )
    # No ramp: d = v t
    assert ApproachDistance(0.3, v, 0.0) == pytest.approx((0.006, v, 0.0))


def test_force_ramp_and_task_frame_wrench():
    # f(t) = f₀ + (f_T − f₀) s(t/T): f₀ before, mean at T/2, f_T after
    assert ForceRamp(-0.1, 2.0, 10.0, 1.0) == 2.0
    assert ForceRamp(0.5, 2.0, 10.0, 1.0) == pytest.approx(6.0, abs=1e-14)
    assert ForceRamp(0.25, 0.0, 10.0, 1.0) == pytest.approx(1.03515625, rel=1e-14)
    assert ForceRamp(1.0, 2.0, 10.0, 1.0) == 10.0
    assert ForceRamp(0.0, 0.0, 10.0, 0.0) == 10.0  # step
    # Task frame rotated 90° about world z: task x = world y; task moment z = world z.
    R_WT = RollPitchYaw(0.0, 0.0, math.pi / 2).ToRotationMatrix().matrix()
    np.testing.assert_allclose(TaskFrameWrench(5.0, 0, R_WT), [0, 5, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(TaskFrameWrench(2.0, 4, R_WT), [0, 0, 0, -2, 0, 0], atol=1e-15)


def test_null_posture_sinusoid_and_derivative():
    q0 = np.linspace(-0.3, 0.3, 7)
    a, f, phi, j = 0.2, 0.5, 0.1, 0
    for t in (0.0, 0.4, 1.3):
        q, q_dot = SinusoidalRestPosture(t, q0, j, a, f, phi)
        expected = q0.copy()
        expected[j] += a * math.sin(2 * math.pi * f * t + phi)
        np.testing.assert_allclose(q, expected, atol=1e-15)
        # q̇_j = 2πfa cos(2πft + φ), other joints still
        assert q_dot[j] == pytest.approx(2 * math.pi * f * a * math.cos(2 * math.pi * f * t + phi))
        np.testing.assert_array_equal(np.delete(q_dot, j), 0.0)
        q_dot_fd = CentralDifference(lambda x: SinusoidalRestPosture(x, q0, j, a, f, phi)[0], t)
        np.testing.assert_allclose(q_dot, q_dot_fd, atol=1e-8)
    # Quarter period, φ = 0: q_j = q₀ⱼ + a, q̇_j = 0
    q, q_dot = SinusoidalRestPosture(0.5, q0, 3, a, f, 0.0)
    assert q[3] == pytest.approx(q0[3] + a) and q_dot[3] == pytest.approx(0.0, abs=1e-15)


# ----------------------------------------------------------------------------------------
# Translational trajectories
# ----------------------------------------------------------------------------------------


def test_line_reaches_goal_and_velocity_is_derivative():
    p_start = np.array([0.5, -0.1, 0.4])
    delta = np.array([0.0, 0.2, 0.0])  # Fig 4: 0.2 m in +y in 2 s
    line = LineTrajectory(p_start, delta, duration=2.0, t_start=1.0)
    assert (line.start_time(), line.end_time()) == (1.0, 3.0)
    # Held before/after; the goal with zero velocity and acceleration at t_start + T
    np.testing.assert_array_equal(line.position(0.0), p_start)
    np.testing.assert_allclose(line.position(3.0), p_start + delta, atol=1e-15)
    np.testing.assert_allclose(line.position(10.0), p_start + delta, atol=1e-15)
    for t in (0.5, 1.0, 3.0, 4.0):
        np.testing.assert_array_equal(line.velocity(t), 0.0)
        np.testing.assert_array_equal(line.acceleration(t), 0.0)
    np.testing.assert_allclose(line.velocity(3.0 - 1e-6), 0.0, atol=1e-12)
    # Midpoint p_start + Δ/2 at the peak speed 15/8 · 0.2/2 = 0.1875 m/s
    np.testing.assert_allclose(line.position(2.0), p_start + delta / 2, atol=1e-15)
    np.testing.assert_allclose(line.velocity(2.0), [0.0, 0.1875, 0.0], atol=1e-14)
    # ṗ and p̈ are the time derivatives of p and ṗ
    for t in (1.2, 1.9, 2.6):
        np.testing.assert_allclose(line.velocity(t), CentralDifference(line.position, t), atol=1e-9)
        np.testing.assert_allclose(
            line.acceleration(t), CentralDifference(line.velocity, t), atol=1e-7
        )


def test_hold_trajectory():
    hold = HoldTrajectory([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(hold.position(5.0), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(hold.velocity(5.0), 0.0)
    np.testing.assert_array_equal(hold.acceleration(5.0), 0.0)


def test_star_visits_points_in_star_order():
    N, k, T = 5, 2, 1.0
    # Chord of the pentagram 2r sin(πk/N) = 0.1 m → 0.1 m/s average over a 1 s segment
    chord = 0.1
    r = chord / (2 * math.sin(math.pi * k / N))
    c = np.array([0.6, 0.0, 0.5])
    star = StarTrajectory(c, r, N, T, plane_axes=(1, 2), step=k, start_angle=0.0, t_start=0.5)
    assert StarVisitOrder(5, 2) == [0, 2, 4, 1, 3, 0]
    assert star.visit_order == [0, 2, 4, 1, 3, 0]
    # Pᵢ = c + r (cos θᵢ ŷ + sin θᵢ ẑ), θᵢ = 2πi/5
    for i in range(N):
        theta = 2 * math.pi * i / N
        np.testing.assert_allclose(
            star.vertices[i], c + r * np.array([0, math.cos(theta), math.sin(theta)]), atol=1e-15
        )
    # Waypoints: centre, P0, P2, P4, P1, P3, P0, centre; waypoint m at t_start + m T
    assert star.end_time() == pytest.approx(0.5 + (N + 2) * T)
    np.testing.assert_array_equal(star.position(0.0), c)
    for m, i in enumerate(star.visit_order, start=1):
        t = 0.5 + m * T
        np.testing.assert_allclose(star.position(t), star.vertices[i], atol=1e-14)
        np.testing.assert_allclose(star.velocity(t), 0.0, atol=1e-14)  # stop at every vertex
        np.testing.assert_allclose(star.acceleration(t), 0.0, atol=1e-12)
    np.testing.assert_allclose(star.position(star.end_time()), c, atol=1e-14)
    # Each chord segment is a straight line: at mid-segment p = (P_a + P_b)/2
    np.testing.assert_allclose(
        star.position(0.5 + 1.5 * T), (star.vertices[0] + star.vertices[2]) / 2, atol=1e-14
    )
    # Peak speed: chords 15/8 · 0.1/1 = 0.1875 m/s; the lead-in/out (length r) is slower
    ts = np.linspace(0.5, star.end_time(), 7001)
    speeds = [np.linalg.norm(star.velocity(t)) for t in ts]
    assert max(speeds) == pytest.approx(15 / 8 * chord / T, rel=1e-6)
    # Motion stays in the plane x = c_x
    assert max(abs(star.position(t)[0] - c[0]) for t in ts) < 1e-15
    for t in (1.7, 3.2, 5.9):
        np.testing.assert_allclose(star.velocity(t), CentralDifference(star.position, t), atol=1e-9)


def test_star_starting_at_first_point_has_no_lead_in():
    c = np.zeros(3)
    P0 = np.array([0.05, 0.0, 0.0])
    star = StarTrajectory(c, 0.05, 5, 2.0, plane_axes=(0, 1), start_angle=0.0, p_start=P0)
    assert star.end_time() == pytest.approx(5 * 2.0)  # N segments
    np.testing.assert_allclose(star.position(0.0), P0, atol=1e-15)
    np.testing.assert_allclose(star.position(2.0), star.vertices[2], atol=1e-15)
    np.testing.assert_allclose(star.position(10.0), P0, atol=1e-15)


def test_main_trajectory_is_relative_and_starts_at_zero():
    for kind, start_at_center in (("line", True), ("star", True), ("star", False), ("hold", True)):
        cfg = TaskReferenceConfig(kind=kind, star_start_at_center=start_at_center)
        main = MakeMainTrajectory(cfg)
        np.testing.assert_allclose(main.position(0.0), 0.0, atol=1e-15)
        np.testing.assert_array_equal(main.velocity(0.0), 0.0)
    # star_start_at_center = False: the start pose is P₀ and the centre is r away
    cfg = TaskReferenceConfig(kind="star", star_start_at_center=False, star_radius=0.05)
    star = MakeMainTrajectory(cfg)
    np.testing.assert_allclose(star.vertices[0], 0.0, atol=1e-15)  # P₀ is the start
    center = star.vertices.mean(axis=0)  # a regular polygon's centroid is its centre
    np.testing.assert_allclose(np.linalg.norm(center), 0.05, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(star.vertices - center, axis=1), 0.05, rtol=1e-12)
    assert star.end_time() == pytest.approx(5 * cfg.star_segment_time)


# ----------------------------------------------------------------------------------------
# Orientation
# ----------------------------------------------------------------------------------------


def test_orientation_slerp_endpoints_and_world_angular_velocity():
    R0 = RollPitchYaw(0.3, -0.2, 0.5).ToRotationMatrix()
    R1 = RollPitchYaw(-0.1, 0.4, 1.2).ToRotationMatrix()
    slerp = OrientationSlerp(R0.ToQuaternion().wxyz(), R1.ToQuaternion().wxyz(), 2.0, 1.0)

    def R_of(t):
        return RotationMatrix(Quaternion(slerp.orientation(t)))

    np.testing.assert_allclose(R_of(0.0).matrix(), R0.matrix(), atol=1e-12)
    np.testing.assert_allclose(R_of(3.0).matrix(), R1.matrix(), atol=1e-12)
    np.testing.assert_array_equal(slerp.angular_velocity(3.0), 0.0)
    # World angular velocity: R(t+h) R(t)ᵀ ≈ exp([ω] 2h) (two-sided)
    for t in (1.3, 2.0, 2.7):
        dR = R_of(t + H) @ R_of(t - H).inverse()
        angle_axis = dR.ToAngleAxis()
        omega_fd = angle_axis.axis() * angle_axis.angle() / (2 * H)
        np.testing.assert_allclose(slerp.angular_velocity(t), omega_fd, atol=1e-7)
        np.testing.assert_allclose(
            slerp.angular_acceleration(t), CentralDifference(slerp.angular_velocity, t), atol=1e-6
        )
    # Total rotation angle = |ω₀| T, with ω at mid-time = ω₀ · T · 15/(8T)
    angle = (R1 @ R0.inverse()).ToAngleAxis().angle()
    assert np.linalg.norm(slerp.angular_velocity(2.0)) == pytest.approx(angle / 2.0 * 15 / 8)


# ----------------------------------------------------------------------------------------
# TaskReferenceSource
# ----------------------------------------------------------------------------------------

P0 = np.array([0.55, -0.05, 0.45])
QUAT0 = RollPitchYaw(math.pi, 0.1, 0.2).ToQuaternion().wxyz()
X_WE_START = np.concatenate((P0, QUAT0))
Q_REST = np.array([0.0, 0.3, 0.0, 1.2, 0.0, 0.8, 0.0])
PERIOD = 0.01


def Outputs(dut, context):
    return {port: dut.GetOutputPort(port).Eval(context).copy() for port in PORT_NAMES}


PORT_NAMES = (
    "pose_desired",
    "velocity_desired",
    "acceleration_desired",
    "force_desired",
    "force_selection",
    "force_active",
    "task_frame",
    "null_posture",
    "contact_time",
    "approach_failed",
)


def test_source_ports_and_no_direct_feedthrough():
    dut = TaskReferenceSource(TaskReferenceConfig(), P0, QUAT0, Q_REST, PERIOD)
    inputs = [dut.get_input_port(i).get_name() for i in range(dut.num_input_ports())]
    assert inputs == ["measured_wrench", "force_target", "null_amplitude"]
    sizes = {
        dut.get_output_port(i).get_name(): dut.get_output_port(i).size()
        for i in range(dut.num_output_ports())
    }
    assert sizes == {
        "pose_desired": 7, "velocity_desired": 6, "acceleration_desired": 6,
        "force_desired": 6, "force_selection": 6, "force_active": 1, "task_frame": 9,
        "null_posture": 14, "contact_time": 1, "approach_failed": 1, "task_reference": 57,
    }  # fmt: skip
    # Outputs depend on (t, state) only: the wrench feedback closes no algebraic loop.
    wrench = dut.GetInputPort("measured_wrench").get_index()
    for i in range(dut.num_output_ports()):
        assert not dut.HasDirectFeedthrough(wrench, i), dut.get_output_port(i).get_name()
    # The operator's optional inputs feed the outputs they set (and, formally, the others:
    # the law computes every output as one vector, split by a Demultiplexer).
    fed = {(dut.get_input_port(i).get_name(), dut.get_output_port(j).get_name())
           for i in (1, 2) for j in range(dut.num_output_ports())
           if dut.HasDirectFeedthrough(i, j)}
    assert {("force_target", "force_desired"), ("null_amplitude", "null_posture")} <= fed


def test_operator_inputs_replace_the_force_target_and_null_amplitude():
    cfg = TaskReferenceConfig(kind="hold", force_enabled=True, force_axis=0,
                              force_target=10.0, force_ramp_time=1.0, null_joint=2,
                              null_amplitude=0.3, null_frequency=0.5, null_phase=0.0)
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("measured_wrench").FixValue(context, np.zeros(6))
    context.SetTime(2.5)  # after the ramp; 2πft = 2.5π: sin = 1, cos = 0
    # Unconnected: the config's values, f_d = 10 N, q_rest = q_rest₀ + 0.3 e₂
    assert dut.GetOutputPort("force_desired").Eval(context)[0] == pytest.approx(10.0)
    q_rest = dut.GetOutputPort("null_posture").Eval(context)[:7]
    assert q_rest[2] == pytest.approx(Q_REST[2] + 0.3)
    # Connected: f_d = 25 N (the ramp is over), q_rest = q_rest₀ − 0.1 e₂ sin(2.5π)
    dut.GetInputPort("force_target").FixValue(context, [25.0])
    dut.GetInputPort("null_amplitude").FixValue(context, [-0.1])
    assert dut.GetOutputPort("force_desired").Eval(context)[0] == pytest.approx(25.0)
    q_rest = dut.GetOutputPort("null_posture").Eval(context)[:7]
    assert q_rest[2] == pytest.approx(Q_REST[2] - 0.1)
    # Mid-ramp (t = 0.5 s, s = ½ for the minimum-jerk law) the ramp ends at the new target.
    context.SetTime(0.5)
    assert dut.GetOutputPort("force_desired").Eval(context)[0] == pytest.approx(12.5)


def test_source_line_with_force_without_approach():
    cfg = TaskReferenceConfig(
        kind="line",
        start_delay=0.5,
        line_displacement=[0.0, 0.2, 0.0],
        line_duration=2.0,
        force_enabled=True,
        force_axis=0,
        force_target=10.0,
        force_ramp_time=1.0,
        task_frame_rpy=[0.0, 0.0, math.pi / 2],  # task x = world y
        null_joint=0,
        null_amplitude=0.3,
        null_frequency=0.25,
    )
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("measured_wrench").FixValue(context, np.zeros(6))

    # Before the start delay: the start pose at rest, no force, constant posture
    context.SetTime(0.3)
    y = Outputs(dut, context)
    np.testing.assert_allclose(y["pose_desired"], X_WE_START, atol=1e-15)
    np.testing.assert_array_equal(y["velocity_desired"], 0.0)
    np.testing.assert_array_equal(y["force_desired"], 0.0)
    np.testing.assert_array_equal(y["force_selection"], 0.0)
    assert y["force_active"][0] == 0.0 and y["contact_time"][0] == -1.0
    np.testing.assert_array_equal(y["null_posture"], np.concatenate((Q_REST, np.zeros(7))))
    np.testing.assert_allclose(
        y["task_frame"], [0, -1, 0, 1, 0, 0, 0, 0, 1], atol=1e-15
    )  # R_z(90°) row-major

    # t = 1.5: 1 s into the 2 s line (mid-way), 1 s into the 1 s force ramp
    context.SetTime(1.5)
    y = Outputs(dut, context)
    np.testing.assert_allclose(y["pose_desired"][:3], P0 + [0.0, 0.1, 0.0], atol=1e-15)
    np.testing.assert_allclose(y["pose_desired"][3:], QUAT0, atol=1e-15)
    np.testing.assert_allclose(y["velocity_desired"], [0, 0.1875, 0, 0, 0, 0], atol=1e-14)
    # 10 N along task x = world y
    np.testing.assert_allclose(y["force_desired"], [0, 10.0, 0, 0, 0, 0], atol=1e-14)
    np.testing.assert_array_equal(y["force_selection"], [1, 0, 0, 0, 0, 0])
    assert y["force_active"][0] == 1.0
    # q₁ = 0.3 sin(2π·0.25·1.0) = 0.3, q̇₁ = 0 (a quarter period after the start delay)
    assert y["null_posture"][0] == pytest.approx(0.3)
    assert y["null_posture"][7] == pytest.approx(0.0, abs=1e-15)

    # Mid-ramp t = 1.0: f = 10 s(½) = 5 N
    context.SetTime(1.0)
    np.testing.assert_allclose(
        dut.GetOutputPort("force_desired").Eval(context), [0, 5.0, 0, 0, 0, 0], atol=1e-14
    )


def ApproachConfig(**overrides):
    base = dict(
        kind="line",
        start_delay=0.1,
        line_displacement=[0.1, 0.0, 0.0],
        line_duration=1.0,
        force_enabled=True,
        force_axis=2,
        force_target=10.0,
        force_ramp_time=0.5,
        task_frame_rpy=[math.pi, 0.0, 0.0],  # task z = world −z
        approach_enabled=True,
        approach_direction=[0.0, 0.0, -1.0],  # down onto a table
        approach_speed=0.02,
        approach_ramp_time=0.2,
        contact_threshold=1.0,
        contact_debounce=1,  # latch on the first sample above the threshold (exact timing)
        approach_timeout=2.0,
    )
    base.update(overrides)
    return TaskReferenceConfig(**base)


def test_approach_latch_starts_main_phase_at_contact():
    cfg = ApproachConfig()
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    wrench = dut.GetInputPort("measured_wrench")
    u = np.array([0.0, 0.0, -1.0])

    # Free space: the reference descends, d(0.405) = 0.02 (0.405 − 0.1) = 0.0061 m
    wrench.FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.505)
    y = Outputs(dut, context)
    assert y["contact_time"][0] == -1.0 and y["force_active"][0] == 0.0
    np.testing.assert_array_equal(y["force_selection"], 0.0)
    np.testing.assert_array_equal(y["force_desired"], 0.0)
    np.testing.assert_allclose(y["pose_desired"][:3], P0 + 0.0061 * u, atol=1e-15)
    np.testing.assert_allclose(y["velocity_desired"][:3], 0.02 * u, atol=1e-15)

    # Below the threshold (0.5 N down) and a large force across the direction: no latch
    wrench.FixValue(context, np.array([5.0, 0.0, -0.5, 0.0, 0.0, 0.0]))
    simulator.AdvanceTo(0.535)
    assert dut.GetOutputPort("contact_time").Eval(context)[0] == -1.0

    # Touch: the tool pushes 3 N down (uᵀf = 3 ≥ 1); the latch fires at the next sample 0.54
    wrench.FixValue(context, np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0]))
    simulator.AdvanceTo(0.7)
    t_c = dut.GetOutputPort("contact_time").Eval(context)[0]
    assert t_c == pytest.approx(0.54, abs=1e-9)
    # Frozen where contact was detected: d(0.44) = 0.02 (0.44 − 0.1) = 0.0068 m
    p_c = P0 + 0.0068 * u
    main = dut.main_trajectory()
    probe = context.Clone()
    for tau in (0.0, 0.16, 0.5, 1.0, 2.0):
        probe.SetTime(t_c + tau)
        y = Outputs(dut, probe)
        # Main trajectory from t_c: p_c + 0.1 x̂ s(τ/1 s)
        s, s_dot, _ = MinimumJerkTimeScaling(tau, 1.0)
        np.testing.assert_allclose(y["pose_desired"][:3], p_c + [0.1 * s, 0, 0], atol=1e-12)
        np.testing.assert_allclose(y["pose_desired"][:3], p_c + main.position(tau), atol=1e-15)
        np.testing.assert_allclose(y["velocity_desired"][:3], [0.1 * s_dot, 0, 0], atol=1e-12)
        np.testing.assert_allclose(y["pose_desired"][3:], QUAT0, atol=1e-15)
        # Ramp from the engaged 3 N (task z) to 10 N over 0.5 s, world −z
        f = 3.0 + 7.0 * MinimumJerkTimeScaling(tau, 0.5)[0]
        np.testing.assert_allclose(y["force_desired"], [0, 0, -f, 0, 0, 0], atol=1e-12)
        np.testing.assert_array_equal(y["force_selection"], [0, 0, 1, 0, 0, 0])
        assert y["force_active"][0] == 1.0 and y["approach_failed"][0] == 0.0
    # Just before the latch the approach reference was at p_c too (continuous position)
    probe.SetTime(t_c)
    probe.SetDiscreteState(np.array([-1.0, -1.0, 0.0, 0.0]))
    np.testing.assert_allclose(dut.GetOutputPort("pose_desired").Eval(probe)[:3], p_c, atol=1e-15)

    # The latch holds when the force goes away (e.g. a bounce)
    wrench.FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.8)
    assert dut.GetOutputPort("contact_time").Eval(context)[0] == t_c


class SpringTable(LeafSystem):
    """Fake environment: a table at height z_T pushing back on the *reference* tip.

    F = [0, 0, −k max(0, z_T − z), 0, 0, 0] (the force the tool exerts on the table).
    """

    def __init__(self, z_table, stiffness):
        super().__init__()
        self._pose = self.DeclareVectorInputPort(name="pose", size=7)
        self.DeclareVectorOutputPort(name="wrench", size=6, calc=self._Calc)
        self._z, self._k = z_table, stiffness

    def _Calc(self, context, output):
        z = self._pose.Eval(context)[2]
        output.SetFromVector([0, 0, -self._k * max(0.0, self._z - z), 0, 0, 0])


def test_approach_latch_in_closed_loop_with_a_spring_table():
    # Table 5.05 mm below the start; 1000 N/m: 1 N after 1 mm of penetration, i.e. at
    # d = 6.05 mm = 0.02 (τ − 0.1) → τ = 0.4025 s after the 0.1 s delay → t = 0.5025 s;
    # the latch fires at the next 10 ms sample, t_c = 0.51 s.
    builder = DiagramBuilder()
    source = builder.AddNamedSystem(
        "task_reference", TaskReferenceSource(ApproachConfig(), P0, QUAT0, Q_REST, PERIOD)
    )
    table = builder.AddNamedSystem("table", SpringTable(P0[2] - 0.00505, 1000.0))
    builder.Connect(source.GetOutputPort("pose_desired"), table.get_input_port())
    builder.Connect(table.get_output_port(), source.GetInputPort("measured_wrench"))
    diagram = builder.Build()  # no algebraic loop: the source's outputs depend on (t, x) only
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.6)
    context = source.GetMyContextFromRoot(simulator.get_context())
    assert source.GetOutputPort("contact_time").Eval(context)[0] == pytest.approx(0.51, abs=1e-9)
    # Frozen 0.02 (0.51 − 0.2) = 6.2 mm down: engaged at 1000 · 1.15 mm = 1.15 N (task z = −z)
    np.testing.assert_allclose(
        source.GetOutputPort("pose_desired").Eval(context)[:3],
        P0 + [0.1 * MinimumJerkTimeScaling(0.09, 1.0)[0], 0, -0.0062],
        atol=1e-12,
    )
    f = 1.15 + (10.0 - 1.15) * MinimumJerkTimeScaling(0.09, 0.5)[0]
    np.testing.assert_allclose(
        source.GetOutputPort("force_desired").Eval(context), [0, 0, -f, 0, 0, 0], atol=1e-9
    )


def test_contact_is_not_latched_during_start_delay_and_ramp_from_zero():
    cfg = ApproachConfig(force_ramp_from_contact=False, start_delay=0.1)
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.GetInputPort("measured_wrench").FixValue(context, [0, 0, -3.0, 0, 0, 0])
    simulator.AdvanceTo(0.2)
    # Already in contact at t = 0: latched at the first sample t ≥ start_delay
    assert dut.GetOutputPort("contact_time").Eval(context)[0] == pytest.approx(0.1, abs=1e-9)
    context.SetTime(0.1 + 0.25)  # mid-ramp from 0: f = 10 s(½) = 5 N along world −z
    np.testing.assert_allclose(
        dut.GetOutputPort("force_desired").Eval(context), [0, 0, -5, 0, 0, 0], atol=1e-12
    )
    np.testing.assert_allclose(
        dut.GetOutputPort("pose_desired").Eval(context)[:3],
        P0 + [0.1 * MinimumJerkTimeScaling(0.25, 1.0)[0], 0, 0],
        atol=1e-12,
    )


def test_approach_timeout_sets_approach_failed_and_stops():
    cfg = ApproachConfig(approach_timeout=0.3)
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.GetInputPort("measured_wrench").FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.35)
    assert dut.GetOutputPort("approach_failed").Eval(context)[0] == 0.0
    simulator.AdvanceTo(0.6)
    y = Outputs(dut, context)
    assert y["approach_failed"][0] == 1.0
    assert y["contact_time"][0] == -1.0 and y["force_active"][0] == 0.0
    np.testing.assert_array_equal(y["force_desired"], 0.0)
    np.testing.assert_array_equal(y["velocity_desired"], 0.0)
    # Timed out at the first sample t ≥ 0.1 + 0.3; held at p₀ + u d(t_fail − 0.1)
    t_fail = dut.law().GetMyContextFromRoot(context).get_discrete_state_vector().GetAtIndex(1)
    assert 0.4 - 1e-9 <= t_fail <= 0.41 + 1e-9
    d = 0.02 * (t_fail - 0.1 - 0.1)
    np.testing.assert_allclose(y["pose_desired"][:3], P0 + [0, 0, -d], atol=1e-15)
    # A later contact no longer latches
    dut.GetInputPort("measured_wrench").FixValue(context, [0, 0, -3.0, 0, 0, 0])
    simulator.AdvanceTo(0.7)
    assert dut.GetOutputPort("contact_time").Eval(context)[0] == -1.0


def test_free_space_hold_with_null_sinusoid_in_simulator():
    cfg = TaskReferenceConfig(
        kind="hold", null_joint=0, null_amplitude=0.2, null_frequency=0.5, null_phase=0.0
    )
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.GetInputPort("measured_wrench").FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.5)  # a quarter period: q₁ = q_rest₁ + 0.2, q̇₁ = 0
    y = Outputs(dut, context)
    np.testing.assert_allclose(y["pose_desired"], X_WE_START, atol=1e-15)
    np.testing.assert_array_equal(y["velocity_desired"], 0.0)
    np.testing.assert_array_equal(y["acceleration_desired"], 0.0)
    expected_q = Q_REST + [0.2, 0, 0, 0, 0, 0, 0]
    np.testing.assert_allclose(y["null_posture"][:7], expected_q, atol=1e-15)
    np.testing.assert_allclose(y["null_posture"][7:], 0.0, atol=1e-15)
    context.SetTime(1.0)  # half period: q̇₁ = 0.2 · 2π · 0.5 · cos(π) = −0.2π
    assert dut.GetOutputPort("null_posture").Eval(context)[7] == pytest.approx(-0.2 * math.pi)
    assert y["contact_time"][0] == -1.0 and y["approach_failed"][0] == 0.0


def test_posture_before_the_main_phase_holds_the_sinusoid_at_its_phase():
    """Before t_s the rest posture is q_rest₀ + a sin(φ) e_j, still (the sinusoid at τ = 0),
    and after the force ran once, an earlier time's output has none of it (each evaluation
    starts from the run's fixed parts)."""
    cfg = TaskReferenceConfig(
        kind="line", start_delay=0.5, line_displacement=[0.0, 0.2, 0.0], line_duration=2.0,
        force_enabled=True, force_axis=0, force_target=10.0, force_ramp_time=1.0,
        null_joint=3, null_amplitude=0.2, null_frequency=0.5, null_phase=math.pi / 6)
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("measured_wrench").FixValue(context, np.zeros(6))
    context.SetTime(1.5)
    assert Outputs(dut, context)["force_active"][0] == 1.0
    context.SetTime(0.2)
    y = Outputs(dut, context)
    expected = Q_REST + np.array([0, 0, 0, 0.2 * 0.5, 0, 0, 0])  # 0.2 sin(π/6) on joint 4
    np.testing.assert_allclose(y["null_posture"][:7], expected, atol=1e-15)
    np.testing.assert_array_equal(y["null_posture"][7:], 0.0)
    np.testing.assert_array_equal(y["force_desired"], 0.0)
    np.testing.assert_array_equal(y["force_selection"], 0.0)
    assert y["force_active"][0] == 0.0
    np.testing.assert_allclose(y["pose_desired"], X_WE_START, atol=1e-15)


# ----------------------------------------------------------------------------------------
# Configuration
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "field_name, value",
    [
        ("kind", "circle"),
        ("start_delay", -1.0),
        ("trajectory_delay", -0.1),
        ("line_displacement", [0.0, 0.2]),
        ("line_duration", 0.0),
        ("star_radius", 0.0),
        ("star_points", 2),
        ("star_step", 5),
        ("star_plane", [1, 1]),
        ("star_plane", [0, 3]),
        ("null_joint", 7),
        ("null_frequency", -1.0),
        ("null_amplitude", math.nan),
        ("force_axis", 6),
        ("force_target", math.inf),
        ("force_ramp_time", -0.5),
        ("task_frame_rpy", [0.0, 0.0]),
        ("approach_direction", [1.0, 1.0, 0.0]),
        ("approach_speed", 0.0),
        ("approach_ramp_time", -1.0),
        ("contact_threshold", 0.0),
        ("approach_timeout", 0.0),
    ],
)
def test_config_validation_names_the_field(field_name, value):
    with pytest.raises(ValueError, match=rf"^{field_name}(\[\d\])?: "):
        TaskReferenceConfig(**{field_name: value})


def test_config_star_step_must_be_coprime():
    # 6 points with step 2 visit only 0, 2, 4
    with pytest.raises(ValueError, match="^star_step: "):
        TaskReferenceConfig(star_points=6, star_step=2)
    TaskReferenceConfig(star_points=7, star_step=3)  # the heptagram is fine


def test_config_loads_from_yaml_and_source_revalidates():
    data = """
kind: star
star_radius: 0.06
star_segment_time: 2.0
star_plane: [1, 2]
force_enabled: true
task_frame_rpy: [0.0, 0.0, 0.0]
approach_enabled: true
approach_direction: [1.0, 0.0, 0.0]
"""
    cfg = yaml_load_typed(schema=TaskReferenceConfig, data=data)
    assert cfg.kind == "star" and cfg.star_plane == [1, 2] and cfg.approach_enabled
    assert dataclasses.replace(cfg) == cfg  # valid
    TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    # yaml_load_typed does not re-run __post_init__ on loaded values; the source does.
    bad = yaml_load_typed(schema=TaskReferenceConfig, data="approach_direction: [0.0, 2.0, 0.0]")
    with pytest.raises(ValueError, match="^approach_direction: "):
        TaskReferenceSource(bad, P0, QUAT0, Q_REST, PERIOD)


def test_source_argument_validation():
    with pytest.raises(ValueError, match="^TaskReferenceSource.period: "):
        TaskReferenceSource(TaskReferenceConfig(), P0, QUAT0, Q_REST, 0.0)
    with pytest.raises(ValueError, match="^TaskReferenceSource.q_rest: "):
        TaskReferenceSource(TaskReferenceConfig(), P0, QUAT0, Q_REST[:6], PERIOD)
    with pytest.raises(ValueError, match="^TaskReferenceSource.p_WE_start: "):
        TaskReferenceSource(TaskReferenceConfig(), X_WE_START, QUAT0, Q_REST, PERIOD)
    with pytest.raises(ValueError, match="^TaskReferenceSource.quat_WE_start: "):
        TaskReferenceSource(TaskReferenceConfig(), P0, np.zeros(4), Q_REST, PERIOD)


def test_contact_latch_needs_debounce_consecutive_samples():
    # contact_debounce = 3: a 2-sample spike does not latch; 3 samples in a row do, at the
    # third sample.
    cfg = ApproachConfig(contact_debounce=3)
    dut = TaskReferenceSource(cfg, P0, QUAT0, Q_REST, PERIOD)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    wrench = dut.GetInputPort("measured_wrench")
    push = np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0])
    wrench.FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.3 - 1e-6)
    wrench.FixValue(context, push)
    simulator.AdvanceTo(0.3 + PERIOD + 1e-6)  # samples 0.30 and 0.30 + T above
    wrench.FixValue(context, np.zeros(6))
    simulator.AdvanceTo(0.4)
    assert dut.GetOutputPort("contact_time").Eval(context)[0] == -1.0
    t0 = context.get_time()
    wrench.FixValue(context, push)
    simulator.AdvanceTo(t0 + 10 * PERIOD)
    t_c = dut.GetOutputPort("contact_time").Eval(context)[0]
    # Samples at t0 + T, t0 + 2T, t0 + 3T (t0 itself was evaluated with zeros) → third one.
    assert t_c > t0 and t_c == pytest.approx(t0 + 3 * PERIOD, abs=PERIOD * 1.01)
