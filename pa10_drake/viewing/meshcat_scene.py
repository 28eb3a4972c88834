"""What Meshcat draws of a PA10 run beside the robot, live and in the replay.

- `TargetFrameVisualizer`: the desired tool-tip pose X_WE_desired as a triad.
- `ToolPathVisualizer`: the actual tool-tip path p_WE(t) (forward kinematics of the true q)
  as a cyan tube (radius 5 mm, `TubeMesh`; WebGL draws lines one pixel wide) and the
  desired one p_WE_desired(t) as magenta beads (radius 7 mm, every 25 mm, `BeadsMesh`)
  strung on it, so both show where they coincide and the tube leaves the beads where the tip
  is off its path. Both grow as the run goes: a point is added once the tip has moved
  `path_spacing` (the beads: 25 mm) from the last one, and each publish that added points
  draws them as one new segment object. In the recording a segment is hidden at frame 0 and
  shown from its own time on (its `visible` property is animated), so the replay opens with
  no path and draws it as it plays.
- `ForceArrowVisualizer`: the contact force f_contact (cyan, the true force of the tool on
  the wall) beside the desired force f_desired (magenta), both in world, drawn at the tool tip
  as arrows whose heads touch the wall: an arrow for f is |f| / k long (k =
  `newtons_per_meter`, one fixed scale for both), its head at p_tip + s (contact) or
  p_tip + 1.5 s (desired), its tail f/k behind, with s = `arrow_offset` along u = ±unit(d ×
  e), d the task's force direction, e the camera's view direction, the sign that makes u
  point up: the two arrows stand side by side, above the tool as the view opens (clear of the
  wrist). An arrow shorter than 1 mm is hidden.

Each publishes at the Meshcat rate (`logging.meshcat_fps`) and records its transforms and
properties at the publish time, so the replay shows what the live view showed.
`SetView` places the camera the scene was framed for (`visualization.py`).

.. pydrake_system::
    name: tool_path_visualizer
    input_ports:
    - pose_desired ([p [m]; quaternion wxyz], 7)
    - true_state ([q; v], 14)

.. pydrake_system::
    name: force_arrow_visualizer
    input_ports:
    - contact_wrench ([f; n], world, 6 [N, N·m])
    - force_desired ([f; n], world, 6 [N, N·m]; optional: no desired arrow unconnected)
    - true_state ([q; v], 14)
"""

from __future__ import annotations

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import Cylinder, Meshcat, MeshcatCone, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from pa10_drake.viewing.visualization import CameraConfig, SceneCamera, VisualizationConfig

DESIRED_RGBA = Rgba(0.85, 0.0, 0.85, 1.0)  # desired path and desired force: magenta
ACTUAL_RGBA = Rgba(0.0, 0.8, 0.85, 1.0)  # actual path and contact force: cyan
PATHS = "/drake/paths"
FORCES = "/drake/forces"
TARGET = "/drake/target"
N = 7

ACTUAL_PATH_RADIUS = 0.005  # [m] the actual path's tube
BEAD_RADIUS = 0.007  # [m] the desired path's beads
BEAD_SPACING = 0.025  # [m] between the desired path's beads
_TUBE_SIDES = 8
_SHAFT_RADIUS = 0.005  # [m]
_HEAD_LENGTH = 0.025  # [m]
_HEAD_RADIUS = 0.011  # [m]
_MIN_ARROW = 1e-3  # [m] shorter arrows are hidden


class TargetFrameVisualizer(LeafSystem):
    """Draws the desired tool-tip pose as a triad in Meshcat (recorded with the replay).

    .. pydrake_system::
        name: target_visualizer
        input_ports:
        - pose_desired ([p [m]; quaternion wxyz], 7)
    """

    def __init__(self, meshcat: Meshcat, period: float):
        super().__init__()
        self._meshcat = meshcat
        self._port = self.DeclareVectorInputPort(name="pose_desired", size=7)
        for axis, color in ((0, Rgba(1, 0, 0, 1)), (1, Rgba(0, 1, 0, 1)), (2, Rgba(0, 0, 1, 1))):
            path = f"{TARGET}/axis{axis}"
            meshcat.SetObject(path, Cylinder(0.003, 0.06), color)
            R = [RotationMatrix.MakeYRotation(np.pi / 2), RotationMatrix.MakeXRotation(-np.pi / 2),
                 RotationMatrix()][axis]
            offset = np.zeros(3)
            offset[axis] = 0.03
            meshcat.SetTransform(path, RigidTransform(R, offset))
        meshcat.SetObject(f"{TARGET}/origin", Sphere(0.006), Rgba(1, 0.8, 0, 1))
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._Publish)

    def _Publish(self, context):
        x = self._port.Eval(context)
        q = x[3:7] / np.linalg.norm(x[3:7])
        X_WE_desired = RigidTransform(Quaternion(q), x[:3])
        self._meshcat.SetTransform(TARGET, X_WE_desired, context.get_time())


class _TipKinematics:
    """p_WE(q) on a private context of the truth plant (the tool tip's frame)."""

    def __init__(self, plant, instance):
        self._plant = plant
        self._instance = instance
        self._context = plant.CreateDefaultContext()
        self._tip = plant.GetFrameByName("tool_tip")

    def __call__(self, q: np.ndarray) -> np.ndarray:
        self._plant.SetPositions(self._context, self._instance, q)
        return self._tip.CalcPoseInWorld(self._context).translation()


def TubeMesh(points: np.ndarray, radius: float, sides: int = _TUBE_SIDES
             ) -> tuple[np.ndarray, np.ndarray]:
    """(vertices 3 × k·sides, faces 3 × 2(k−1)·sides) of an open tube of `radius` along the
    polyline `points` (k × 3, k ≥ 2): a ring of `sides` vertices about each point, normal to
    the polyline's direction there (the mean of the adjacent segments'), rings joined by
    quads of two triangles."""
    points = np.asarray(points, float)
    k = len(points)
    d = np.diff(points, axis=0)
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    tangents = np.vstack([d[:1], d[:-1] + d[1:], d[-1:]])
    tangents /= np.maximum(np.linalg.norm(tangents, axis=1, keepdims=True), 1e-12)
    # One normal carried along the tube (no twist between rings)
    helper = np.array([0.0, 0.0, 1.0]) if abs(tangents[0, 2]) < 0.9 else np.array([1.0, 0, 0])
    angles = 2.0 * np.pi * np.arange(sides) / sides
    rings = []
    u = np.cross(tangents[0], helper)
    for t in tangents:
        u = u - (u @ t) * t
        u = u / max(np.linalg.norm(u), 1e-12) if np.linalg.norm(u) > 1e-9 else \
            np.cross(t, helper) / max(np.linalg.norm(np.cross(t, helper)), 1e-12)
        w = np.cross(t, u)
        rings.append(np.outer(np.cos(angles), u) + np.outer(np.sin(angles), w))
    vertices = np.vstack([p + radius * ring for p, ring in zip(points, rings)])
    faces = []
    for i in range(k - 1):
        a, b = i * sides, (i + 1) * sides
        for j in range(sides):
            jn = (j + 1) % sides
            faces += [(a + j, b + j, b + jn), (a + j, b + jn, a + jn)]
    return vertices.T, np.array(faces, dtype=np.int32).T


def BeadsMesh(points: np.ndarray, radius: float, rings: int = 4, sectors: int = 8
              ) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of one small UV sphere of `radius` about each of `points` (k × 3):
    `rings` latitude bands of `sectors` quads, the poles shared."""
    lat = np.pi * np.arange(1, rings) / rings  # the rings between the poles
    lon = 2.0 * np.pi * np.arange(sectors) / sectors
    ring = np.array([[np.sin(a) * np.cos(b), np.sin(a) * np.sin(b), np.cos(a)]
                     for a in lat for b in lon])
    unit = np.vstack([[0.0, 0.0, 1.0], ring, [0.0, 0.0, -1.0]])
    south = len(unit) - 1
    faces = []
    for j in range(sectors):
        jn = (j + 1) % sectors
        faces.append((0, 1 + j, 1 + jn))  # the north cap
        last = 1 + (rings - 2) * sectors
        faces.append((south, last + jn, last + j))  # the south cap
        for i in range(rings - 2):
            a, b = 1 + i * sectors, 1 + (i + 1) * sectors
            faces += [(a + j, b + j, b + jn), (a + j, b + jn, a + jn)]
    faces = np.array(faces, dtype=np.int32)
    points = np.asarray(points, float).reshape(-1, 3)
    vertices = np.vstack([p + radius * unit for p in points])
    all_faces = np.vstack([faces + k * len(unit) for k in range(len(points))])
    return vertices.T, all_faces.T.astype(np.int32)


class _GrowingLine:
    """One traced path: its points so far and the segments drawn of them, as a tube
    (`beads` False) or as beads."""

    def __init__(self, meshcat: Meshcat, path: str, rgba: Rgba, radius: float, spacing: float,
                 beads: bool = False):
        self._meshcat = meshcat
        self._path = path
        self._rgba = rgba
        self._radius = radius
        self._spacing = spacing
        self._beads = beads
        self.Reset()

    def Reset(self) -> None:
        self._points: list[np.ndarray] = []
        self._drawn = 0  # points already in a segment
        self._segments = 0
        self._meshcat.Delete(self._path)

    def Add(self, p: np.ndarray, t: float) -> None:
        """Appends p if it is `spacing` from the last point; draws the new points as one
        segment (joined to the last drawn point), shown from t on in the recording."""
        if self._points and np.linalg.norm(p - self._points[-1]) < self._spacing:
            return
        self._points.append(np.array(p, dtype=float))
        # A tube joins the last drawn point; beads are drawn from the first new one
        start = self._drawn if self._beads else max(self._drawn - 1, 0)
        if len(self._points) - start < (1 if self._beads else 2):
            return
        path = f"{self._path}/{self._segments}"
        new = np.array(self._points[start:])
        vertices, faces = BeadsMesh(new, self._radius) if self._beads else \
            TubeMesh(new, self._radius)
        self._meshcat.SetTriangleMesh(path, vertices, faces, self._rgba)
        if t > 0.0:
            self._meshcat.SetProperty(path, "visible", False, 0.0)
        self._meshcat.SetProperty(path, "visible", True, t)
        self._drawn = len(self._points)
        self._segments += 1

    def points(self) -> np.ndarray:
        return np.array(self._points).reshape(-1, 3)


class ToolPathVisualizer(LeafSystem):
    """The desired and the actual tool-tip paths, traced as the run goes (module docstring)."""

    def __init__(self, meshcat: Meshcat, plant, instance, period: float, spacing: float):
        super().__init__()
        self._tip = _TipKinematics(plant, instance)
        self._pose_port = self.DeclareVectorInputPort(name="pose_desired", size=7)
        self._state_port = self.DeclareVectorInputPort(name="true_state", size=2 * N)
        self._desired = _GrowingLine(meshcat, f"{PATHS}/desired", DESIRED_RGBA, BEAD_RADIUS,
                                     max(spacing, BEAD_SPACING), beads=True)
        self._actual = _GrowingLine(meshcat, f"{PATHS}/actual", ACTUAL_RGBA,
                                    ACTUAL_PATH_RADIUS, spacing)
        self.DeclareInitializationPublishEvent(publish=self._Restart)
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._Publish)

    def _Restart(self, context):
        self._desired.Reset()
        self._actual.Reset()
        self._Publish(context)

    def _Publish(self, context):
        t = context.get_time()
        self._desired.Add(self._pose_port.Eval(context)[:3], t)
        # p_WE = forward kinematics of the true q
        self._actual.Add(self._tip(self._state_port.Eval(context)[:N]), t)

    def paths(self) -> dict:
        """{"desired", "actual"}: the traced points so far (k × 3) [m]."""
        return {"desired": self._desired.points(), "actual": self._actual.points()}


def ArrowPlacement(f_W: np.ndarray, head_W: np.ndarray, newtons_per_meter: float
                   ) -> tuple[RigidTransform, float] | None:
    """(X_WA, L): the pose of an arrow frame A (origin at the head's tip, z along f) and its
    length L = |f| / k; None when L is below 1 mm."""
    length = float(np.linalg.norm(f_W)) / newtons_per_meter
    if length < _MIN_ARROW:
        return None
    z = f_W / np.linalg.norm(f_W)
    # R_WA: z_A = f̂, x_A any unit vector normal to it
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    R_WA = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
    return RigidTransform(R_WA, head_W), length


class _Arrow:
    """An arrow in Meshcat: a cone head at the frame's origin pointing along +z, a shaft of
    animated length behind it."""

    def __init__(self, meshcat: Meshcat, path: str, rgba: Rgba):
        self._meshcat = meshcat
        self._path = path
        meshcat.Delete(path)
        # MeshcatCone: apex at the origin, opening along +z; turned to open along −z
        meshcat.SetObject(f"{path}/head", MeshcatCone(_HEAD_LENGTH, _HEAD_RADIUS, _HEAD_RADIUS),
                          rgba)
        meshcat.SetTransform(f"{path}/head", RigidTransform(RotationMatrix.MakeXRotation(np.pi),
                                                            [0.0, 0.0, 0.0]))
        meshcat.SetObject(f"{path}/shaft/cylinder", Cylinder(_SHAFT_RADIUS, 1.0), rgba)
        meshcat.SetProperty(path, "visible", False, 0.0)

    def Draw(self, placement, t: float) -> None:
        if placement is None:
            self._meshcat.SetProperty(self._path, "visible", False, t)
            return
        X_WA, length = placement
        shaft = max(length - _HEAD_LENGTH, 1e-4)
        self._meshcat.SetTransform(self._path, X_WA, t)
        # The shaft from the tail (−L along z) to the head's base (−h)
        self._meshcat.SetTransform(f"{self._path}/shaft",
                                   RigidTransform([0.0, 0.0, -_HEAD_LENGTH - shaft / 2.0]), t)
        self._meshcat.SetProperty(f"{self._path}/shaft/cylinder", "scale", [1.0, 1.0, shaft], t)
        self._meshcat.SetProperty(self._path, "visible", True, t)


class ForceArrowVisualizer(LeafSystem):
    """The contact force beside the desired force, both at one scale (module docstring)."""

    def __init__(self, meshcat: Meshcat, plant, instance, period: float,
                 newtons_per_meter: float, offset: float, force_direction: np.ndarray,
                 view_direction: np.ndarray):
        """
        Args:
            force_direction: d, the task's force direction in world (3).
            view_direction: e, from the view's target towards the camera (3); the arrows
                stand at offset and 1.5 offset along ± unit(d × e), upwards.
        """
        super().__init__()
        self._tip = _TipKinematics(plant, instance)
        self._k = newtons_per_meter
        side = np.cross(force_direction, view_direction)
        if np.linalg.norm(side) < 1e-6:  # looking along the force: stand them along z
            side = np.cross(force_direction, [0.0, 0.0, 1.0])
        if np.linalg.norm(side) < 1e-6:
            side = np.array([1.0, 0.0, 0.0])
        side *= -1.0 if side[2] < 0.0 else 1.0  # up
        self._side = offset * side / np.linalg.norm(side)
        self._contact_port = self.DeclareVectorInputPort(name="contact_wrench", size=6)
        self._desired_port = self.DeclareVectorInputPort(name="force_desired", size=6)
        self._state_port = self.DeclareVectorInputPort(name="true_state", size=2 * N)
        self._contact = _Arrow(meshcat, f"{FORCES}/contact", ACTUAL_RGBA)
        self._desired = _Arrow(meshcat, f"{FORCES}/desired", DESIRED_RGBA)
        self.DeclarePeriodicPublishEvent(period_sec=period, offset_sec=0.0, publish=self._Publish)

    def _Publish(self, context):
        t = context.get_time()
        p_tip = self._tip(self._state_port.Eval(context)[:N])
        f_contact = self._contact_port.Eval(context)[:3]
        self._contact.Draw(ArrowPlacement(f_contact, p_tip + self._side, self._k), t)
        if self._desired_port.HasValue(context):
            f_desired = self._desired_port.Eval(context)[:3]
            self._desired.Draw(ArrowPlacement(f_desired, p_tip + 1.5 * self._side, self._k), t)


def SetView(meshcat: Meshcat, config: CameraConfig, position: np.ndarray,
            target: np.ndarray) -> None:
    """The camera the view opens on: `config.field_of_view`, at `position` looking at
    `target` (kept in `StaticHtml`, so the replay opens on it too)."""
    camera = Meshcat.PerspectiveCamera()
    camera.fov = config.field_of_view
    camera.near = 0.01
    camera.far = 100.0
    meshcat.SetCamera(camera)
    meshcat.SetCameraPose(position, target)


def ScenePoints(plant, instance, q0: np.ndarray, tool_path: np.ndarray, wall) -> dict:
    """The scene's bounds as `SceneCamera` reads them: the link frames at q0, the planned
    tool path, the wall's contact face and its normal (None without a wall), the base."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, instance, q0)
    arm = np.array([plant.EvalBodyPoseInWorld(context, plant.get_body(b)).translation()
                    for b in plant.GetBodyIndices(instance)])
    face = normal = None
    if wall is not None and wall.enabled:
        from pa10_drake.truth.wall import X_WWall

        X_WWa = X_WWall(wall)
        w, h = wall.size[1] / 2.0, wall.size[2] / 2.0
        face = np.array([X_WWa @ np.array([0.0, y, z]) for y in (-w, w) for z in (-h, h)])
        normal = -X_WWa.rotation().matrix()[:, 0]  # −x_Wa: out of the face, towards the robot
    base = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName("base_link", instance)
                                     ).translation()
    return {"arm_points": arm, "tool_path": tool_path, "wall_face": face,
            "wall_normal": normal, "base": base}


def FramedView(config: VisualizationConfig, scene: dict) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, target) of the scenario's view (`visualization.SceneCamera`)."""
    return SceneCamera(config.camera, **scene)
