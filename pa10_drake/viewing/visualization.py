"""The scenario's `visualization:` section and the view a run opens on (pure NumPy).

The camera frames the scene from its bounds: the arm's links at the start pose (grown by a
link radius), the tool tip's planned path, and the part of the wall's face near them. The view
direction e (from the target towards the camera) is a three-quarter view of the tool–wall
contact: the wall's face normal n (towards the robot; without a wall, the horizontal direction
from the tool tip back to the base) turned about world z by the azimuth ψ and raised by the
elevation θ,

    e = cos θ (R_z(ψ) n) + sin θ ẑ.

With the camera at C = T + d e looking at T, a point p (r = p − T; right, up: the image axes)
lies at depth z = d − r·e and in the image iff |r·right| ≤ z tan(½ fov_x) and
|r·up| ≤ z tan(½ fov_y); the tightest distance is the largest over the points of

    d = r·e + max(|r·right| / tan(½ fov_x), |r·up| / tan(½ fov_y)),

times `margin`. T starts at the centre of the points' box and is moved once to the centre of
their image, then d is computed again (`FrameCamera`). The horizontal field of view is the one
of a 4:3 window (fov_x = 2 atan(4/3 tan(½ fov_y))): wider windows see more, never less.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types as given.
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from pa10_drake.common.config_check import (
    CheckFinite,
    CheckLength,
    CheckPositive,
    CheckRange,
    ConfigError,
)

ASPECT = 4.0 / 3.0  # [-] the narrowest window the view is framed for (1024 × 768)
LINK_RADIUS = 0.09  # [m] the PA10's links reach this far beyond their frames' origins
WALL_NEIGHBOURHOOD = 0.05  # [m] the wall's face is framed this far around the arm's box


@dataclass
class CameraConfig:
    """The view the live page and the replay open on (module docstring). Each of `position`
    and `target` left out is computed from the scene's bounds."""

    position: Optional[list[float]] = None  # [m] camera C in world; None: framed
    target: Optional[list[float]] = None  # [m] the point T it looks at; None: framed
    # [deg] ψ: the view turned about world z from the wall's normal (−45: Fig 9's path, along
    # +x, trails towards the camera from the tool)
    azimuth: float = -45.0
    elevation: float = 30.0  # [deg] θ: the view raised above the horizontal
    field_of_view: float = 45.0  # [deg] vertical (Meshcat's own camera has 75)
    margin: float = 1.05  # [-] distance beyond the tightest fit (1: the bounds touch the edge)

    def __post_init__(self):
        for name in ("position", "target"):
            value = getattr(self, name)
            if value is not None:
                CheckLength("", name, value, 3)
                CheckFinite("", name, value)
        if self.position is not None and self.target is not None and \
                np.linalg.norm(np.subtract(self.position, self.target)) < 1e-3:
            raise ConfigError(f"position: {self.position} is the target; the camera must "
                              f"stand apart from the point it looks at")
        CheckFinite("", "azimuth", self.azimuth)
        CheckRange("", "elevation", self.elevation, -89.0, 89.0)
        CheckRange("", "field_of_view", self.field_of_view, 10.0, 120.0)
        CheckRange("", "margin", self.margin, 0.5, 5.0)


@dataclass
class LiveControlsConfig:
    """Ranges of the live sliders (`live_controls.py`); each starts at the scenario's value."""

    # [N] (N·m on a moment axis) largest force target; None: twice the scenario's, ≥ 10
    force_target_max: Optional[float] = None
    # [-] range of the stiffness scale s (K_mp ← s K_mp, K_md ← √s K_md); the upper end is
    # lowered to where the sampled motion loop stays stable (Jury test)
    stiffness_scale_range: list[float] = field(default_factory=lambda: [0.1, 2.0])
    # [rad] largest |a| of the null-space posture sinusoid; None: max(2 |a|, 0.5)
    null_amplitude_max: Optional[float] = None

    def __post_init__(self):
        if self.force_target_max is not None:
            CheckPositive("", "force_target_max", self.force_target_max)
        CheckLength("", "stiffness_scale_range", self.stiffness_scale_range, 2)
        CheckPositive("", "stiffness_scale_range", self.stiffness_scale_range)
        lo, hi = self.stiffness_scale_range
        if not lo <= 1.0 <= hi:
            raise ConfigError(f"stiffness_scale_range: {self.stiffness_scale_range} must "
                              f"contain 1 (the scenario's gains), low end first")
        if self.null_amplitude_max is not None:
            CheckPositive("", "null_amplitude_max", self.null_amplitude_max)


@dataclass
class VisualizationConfig:
    """What Meshcat shows of a run, live and in `replay.html` (docs/meshcat.md)."""

    camera: CameraConfig = field(default_factory=CameraConfig)
    controls: LiveControlsConfig = field(default_factory=LiveControlsConfig)
    # [N/m] the force arrows' fixed scale: a force f is drawn |f| / newtons_per_meter long
    # (20 N: 0.1 m, about the probe's length, so the arrows stay clear of the wrist)
    newtons_per_meter: float = 200.0
    # [m] the contact-force arrow stands this far beside the tool (clear of the wrist's
    # silhouette), the desired-force arrow 1.5 times as far
    arrow_offset: float = 0.06
    paths: bool = True  # [-] draw the desired and actual tool-tip paths
    path_spacing: float = 0.001  # [m] a path gets a new point once the tip moved this far

    def __post_init__(self):
        CheckPositive("", "newtons_per_meter", self.newtons_per_meter)
        CheckRange("", "arrow_offset", self.arrow_offset, 0.0, 0.5)
        CheckPositive("", "path_spacing", self.path_spacing)


def ViewDirection(normal: np.ndarray, azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """e = cos θ (R_z(ψ) n) + sin θ ẑ with n made horizontal and unit (module docstring)."""
    n = np.array([normal[0], normal[1], 0.0], dtype=float)
    if np.linalg.norm(n) < 1e-9:  # a floor or ceiling "wall": look from −x
        n = np.array([-1.0, 0.0, 0.0])
    n /= np.linalg.norm(n)
    psi, theta = math.radians(azimuth_deg), math.radians(elevation_deg)
    # R_z(ψ) n
    n_psi = np.array([math.cos(psi) * n[0] - math.sin(psi) * n[1],
                      math.sin(psi) * n[0] + math.cos(psi) * n[1], 0.0])
    return math.cos(theta) * n_psi + math.sin(theta) * np.array([0.0, 0.0, 1.0])


def _ImageAxes(e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(right, up) of a camera looking along −e with world z up as far as possible."""
    right = np.cross(-e, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-9:  # looking straight down or up
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    return right, np.cross(right, -e)


def _HalfTangents(fov_y_deg: float, aspect: float) -> tuple[float, float]:
    tan_y = math.tan(math.radians(fov_y_deg) / 2.0)
    return aspect * tan_y, tan_y


def FitDistance(points: np.ndarray, target: np.ndarray, e: np.ndarray, fov_y_deg: float,
                aspect: float = ASPECT) -> float:
    """The smallest d with every point inside the view from T + d e (module docstring)."""
    tan_x, tan_y = _HalfTangents(fov_y_deg, aspect)
    right, up = _ImageAxes(e)
    r = np.asarray(points, float) - target
    # d = r·e + max(|r·right| / tan(½ fov_x), |r·up| / tan(½ fov_y))
    d = r @ e + np.maximum(np.abs(r @ right) / tan_x, np.abs(r @ up) / tan_y)
    return float(np.max(d))


def FrameCamera(points: np.ndarray, e: np.ndarray, fov_y_deg: float, margin: float,
                aspect: float = ASPECT) -> tuple[np.ndarray, np.ndarray]:
    """(C, T): the camera and target that frame `points` (n × 3) seen along −e."""
    points = np.asarray(points, float)
    e = np.asarray(e, float) / np.linalg.norm(e)
    right, up = _ImageAxes(e)
    target = 0.5 * (points.min(axis=0) + points.max(axis=0))
    d = FitDistance(points, target, e, fov_y_deg, aspect)
    # Centre the points' image: shift T by the middle of their angular extents at depth d
    r = points - target
    z = d - r @ e
    x, y = (r @ right) / z, (r @ up) / z
    target = target + d * (0.5 * (x.min() + x.max()) * right + 0.5 * (y.min() + y.max()) * up)
    d = FitDistance(points, target, e, fov_y_deg, aspect) * margin
    return target + d * e, target


def BoxCorners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 8 corners of the box [lo, hi] (8 × 3)."""
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


def WallFacePatch(face_corners: np.ndarray, around_lo: np.ndarray,
                  around_hi: np.ndarray) -> np.ndarray:
    """The corners of the wall face's bounding box clipped to the box [around_lo, around_hi]
    (the part of a large wall next to the arm); empty (0 × 3) when they do not meet."""
    lo = np.maximum(face_corners.min(axis=0), around_lo)
    hi = np.minimum(face_corners.max(axis=0), around_hi)
    if np.any(lo > hi):
        return np.zeros((0, 3))
    return BoxCorners(lo, hi)


def SceneCamera(config: CameraConfig, arm_points: np.ndarray, tool_path: np.ndarray,
                wall_face: Optional[np.ndarray], wall_normal: Optional[np.ndarray],
                base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(C, T) of the scenario's view: the config's position and target where given, framed
    from the bounds otherwise (module docstring).

    Args:
        arm_points: the link frames' origins at the start pose (n × 3) [m].
        tool_path: the tool tip's planned positions (m × 3) [m].
        wall_face: the wall's contact-face corners (4 × 3) [m], or None without a wall.
        wall_normal: the face's normal towards the robot (3), or None without a wall.
        base: the arm's base position (3) [m].
    """
    lo = np.minimum(arm_points.min(axis=0), tool_path.min(axis=0)) - LINK_RADIUS
    hi = np.maximum(arm_points.max(axis=0), tool_path.max(axis=0)) + LINK_RADIUS
    points = [BoxCorners(lo, hi), tool_path]
    if wall_face is not None:
        points.append(WallFacePatch(wall_face, lo - WALL_NEIGHBOURHOOD,
                                    hi + WALL_NEIGHBOURHOOD))
        normal = wall_normal
    else:
        normal = base - tool_path[0]
    points = np.vstack(points)
    e = ViewDirection(normal, config.azimuth, config.elevation)
    if config.position is not None and config.target is not None:
        return np.asarray(config.position, float), np.asarray(config.target, float)
    if config.target is not None:  # framed distance along e from the given target
        target = np.asarray(config.target, float)
        d = FitDistance(points, target, e, config.field_of_view) * config.margin
        return target + d * e, target
    position, target = FrameCamera(points, e, config.field_of_view, config.margin)
    if config.position is not None:  # the given camera, looking at the framed target
        position = np.asarray(config.position, float)
    return position, target
