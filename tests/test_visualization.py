"""The framed view (`viewing/visualization.py`): every point of the scene in the picture,
the tightest fit touching its edge; the scenario's `visualization.camera` overrides it and is
checked like every other field."""

import math
from pathlib import Path

import numpy as np
import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.viewing.visualization import (
    ASPECT,
    CameraConfig,
    FrameCamera,
    SceneCamera,
    ViewDirection,
)

FIG9 = Path(__file__).resolve().parents[1] / "diagrams" / "fig9_contour.yaml"


def _ImageCoordinates(points, C, T, fov_y_deg):
    """(x / (z tan ½fov_x), y / (z tan ½fov_y)) of each point seen from C looking at T, world z
    up: |both| ≤ 1 inside the picture."""
    f = (T - C) / np.linalg.norm(T - C)
    right = np.cross(f, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, f)
    r = points - C
    z = r @ f
    tan_y = math.tan(math.radians(fov_y_deg) / 2.0)
    return (r @ right) / (z * ASPECT * tan_y), (r @ up) / (z * tan_y)


def test_framed_camera_sees_every_point_and_fits_tightly():
    rng = np.random.default_rng(0)
    points = rng.uniform([-0.3, 0.2, 0.0], [0.4, 0.9, 1.2], size=(50, 3))
    e = ViewDirection(np.array([0.0, -1.0, 0.0]), -45.0, 30.0)
    # e = cos 30° R_z(−45°)(−ŷ) + sin 30° ẑ = (−0.612, −0.612, 0.5)
    np.testing.assert_allclose(e, [-0.6124, -0.6124, 0.5], atol=1e-4)
    C, T = FrameCamera(points, e, fov_y_deg=45.0, margin=1.0)
    np.testing.assert_allclose((C - T) / np.linalg.norm(C - T), e, atol=1e-12)
    x, y = _ImageCoordinates(points, C, T, 45.0)
    extent = max(np.abs(x).max(), np.abs(y).max())
    assert extent <= 1.0 + 1e-9  # all inside ...
    assert extent >= 0.95  # ... and one at the edge (the centring leaves a few %)
    # A margin of 1.2 moves the camera back along e: the points then fill less of the view.
    C2, _ = FrameCamera(points, e, fov_y_deg=45.0, margin=1.2)
    assert np.linalg.norm(C2 - T) > np.linalg.norm(C - T)


def test_camera_position_and_target_override_the_framing():
    scene = dict(arm_points=np.zeros((3, 3)), tool_path=np.array([[0.0, 0.7, 0.5]]),
                 wall_face=None, wall_normal=None, base=np.zeros(3))
    C, T = SceneCamera(CameraConfig(position=[2.0, 0.0, 1.0], target=[0.0, 0.5, 0.5]), **scene)
    np.testing.assert_array_equal(C, [2.0, 0.0, 1.0])
    np.testing.assert_array_equal(T, [0.0, 0.5, 0.5])
    scenario = LoadScenario(filename=FIG9, scenario_name="multirate", scenario_text=(
        "{visualization: {camera: {position: [2.0, 0.0, 1.0], target: [0.0, 0.5, 0.5]}}}"))
    assert scenario.visualization.camera.position == [2.0, 0.0, 1.0]


@pytest.mark.parametrize("text, field", [
    ("{visualization: {camera: {elevation: 95}}}", "visualization.camera.elevation"),
    ("{visualization: {camera: {position: [1, 2]}}}", "visualization.camera.position"),
    ("{visualization: {camera: {position: [0, 0, 1], target: [0, 0, 1]}}}",
     "visualization.camera.position"),
    ("{visualization: {newtons_per_meter: 0}}", "visualization.newtons_per_meter"),
])
def test_bad_camera_fields_are_refused_by_name(text, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        LoadScenario(filename=FIG9, scenario_name="multirate", scenario_text=text)
