"""Meshcat: the live server answers while a scenario runs; the replay is framed and draws the
paths; the live sliders reach the controller; the Stop button ends a run cleanly.

The replay test renders `replay.html` in Debian's headless chromium (software WebGL through
SwiftShader, `viewing/screenshots.py`) paused mid-run, and compares it with the same
recording with the robot and wall deleted (`/drake/visualizer`) and with the paths deleted
(`/drake/paths`).
"""

import base64
import importlib.util
import json
import os
import socket
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from pa10_drake.common.task_reference import TASK_REFERENCE
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.simulation.diagram import MakeDiagram
from pa10_drake.simulation.runner import Run
from pa10_drake.truth.robot import SetRobotInitialState
from pa10_drake.viewing import screenshots
from pa10_drake.viewing.meshcat_scene import ACTUAL_RGBA, DESIRED_RGBA

REPO = Path(__file__).resolve().parents[1]
FIG3C = REPO / "diagrams" / "fig3c_joint_tracking.yaml"


def _Scenario():
    return LoadScenario(filename=FIG3C, scenario_name="computed_torque")


def test_live_meshcat_answers_http_while_a_scenario_runs():
    meshcat = Meshcat(MeshcatParams(port=0))  # a free port
    url = meshcat.web_url()
    responses = []  # (request sent, response read, HTTP status, body)
    stop = threading.Event()

    def Poll():
        while not stop.is_set():
            sent = time.perf_counter()
            try:
                with urllib.request.urlopen(url, timeout=5) as r:
                    body = r.read().decode(errors="replace")
                    status = r.status
            except OSError as e:
                status, body = None, str(e)
            responses.append((sent, time.perf_counter(), status, body))
            time.sleep(0.02)

    poller = threading.Thread(target=Poll, daemon=True)
    poller.start()
    start = time.perf_counter()
    result = Run(scenario=_Scenario(), meshcat=meshcat, duration=1.0)
    end = time.perf_counter()
    stop.set()
    poller.join(timeout=10)
    assert result.summary["status"] == "ok", result.summary["message"]
    during = [r for r in responses if start <= r[0] and r[1] <= end]
    assert during, f"no HTTP answer within the run ({end - start:.2f} s): {responses[-1:]}"
    for _, _, status, body in during:
        assert status == 200, body
        assert "<html" in body.lower() and "meshcat" in body.lower(), body[:200]


FIG9 = REPO / "diagrams" / "fig9_contour.yaml"
# Fig 9 shortened: contact in ≈ 0.2 s, 20 N after 0.2 s more, then 0.1 m along the wall in 1 s.
SHORT_FIG9 = """{duration: 1.5, task_reference: {approach_speed: 0.03, force_ramp_time: 0.2,
  trajectory_delay: 0.1, line_duration: 1.0, line_displacement: [0.1, 0.0, 0.0]}}"""


def _Fig9(text: str = SHORT_FIG9):
    return LoadScenario(filename=FIG9, scenario_name="multirate", scenario_text=text)


@pytest.mark.skipif(screenshots.Chromium() is None,
                    reason="chromium is not installed (apt-get install -y chromium) — needed "
                           "to render the Meshcat replay headless")
def test_replay_html_is_framed_and_draws_the_paths(tmp_path):
    meshcat = Meshcat(MeshcatParams(port=0))
    out = tmp_path / "run"
    result = Run(scenario=_Fig9(), meshcat=meshcat, out_dir=out)
    assert result.summary["status"] == "ok", result.summary["message"]
    text = (out / "replay.html").read_text()
    assert 'src="http' not in text  # self-contained: no script fetched from a server
    t = 1.4  # on the wall, 0.09 m along the line
    pages = {"replay": text}
    meshcat.Delete("/drake/visualizer")  # the robot and the wall
    pages["empty"] = meshcat.StaticHtml()
    meshcat.Delete("/drake/paths")
    pages["bare"] = meshcat.StaticHtml()  # neither robot nor paths: arrows and target only
    images = {}
    for name, html in pages.items():
        page = tmp_path / f"{name}.html"
        page.write_text(screenshots.PausedAt(html, t))
        images[name] = screenshots.Screenshot(page, tmp_path / f"{name}.png",
                                              ready=screenshots.ReplayPausedAt(t))
    # Arm and wall: ≥ 10 % of the 1024 × 768 frame (17 % measured; 1.6 % with Meshcat's
    # default camera).
    coverage = screenshots.ChangedPixels(images["replay"], images["empty"]).mean()
    assert coverage >= 0.10, coverage
    # The paths: pixels of their colours in the replay that the arrows do not explain (≈ 120
    # desired, ≈ 75 actual measured on this 0.09 m stretch).
    for rgba in (DESIRED_RGBA, ACTUAL_RGBA):
        rgb = (rgba.r(), rgba.g(), rgba.b())
        path = screenshots.ColourPixels(images["replay"], rgb) & \
            ~screenshots.ColourPixels(images["bare"], rgb)
        assert path.sum() >= 40, (rgb, path.sum())
    # It opens at the start and plays: loaded as is, its animation is playing; at t = 0 no
    # desired path is drawn yet.
    screenshots.Screenshot(out / "replay.html", tmp_path / "opened.png",
                           ready="viewer.animator.actions.length > 0 && viewer.animator.playing",
                           settle_s=0.0)
    start = tmp_path / "start.html"
    start.write_text(screenshots.PausedAt(text, 0.0))
    image = screenshots.Screenshot(start, tmp_path / "start.png",
                                   ready=screenshots.ReplayPausedAt(0.0))
    rgb = (DESIRED_RGBA.r(), DESIRED_RGBA.g(), DESIRED_RGBA.b())
    assert screenshots.ColourPixels(image, rgb).sum() <= 5


def _SliderLabel(station, port: str) -> str:
    return next(s.label for s in station.live.sliders() if s.port == port)


def test_force_slider_reaches_the_controller_within_one_outer_period():
    # No approach and a 10 ms ramp: f_d is the target itself from t = 10 ms.
    scenario = _Fig9("{task_reference: {approach_enabled: false, force_ramp_time: 0.01}}")
    meshcat = Meshcat(MeshcatParams(port=0))
    station = MakeDiagram(scenario, meshcat=meshcat)
    simulator = Simulator(station.diagram)
    root = simulator.get_mutable_context()
    SetRobotInitialState(station.plant, station.instance, root, scenario.robot)
    controller_context = station.controller.GetMyContextFromRoot(root)

    def ForceTargetSeen() -> float:  # |f_d| at the controller's input [N]
        reference = station.controller.GetInputPort("task_reference").Eval(controller_context)
        return float(np.linalg.norm(reference[TASK_REFERENCE.force_desired][:3]))

    simulator.AdvanceTo(0.05)
    assert ForceTargetSeen() == pytest.approx(20.0)
    meshcat.SetSliderValue(_SliderLabel(station, "force_target"), 12.0)
    root.SetTime(root.get_time())  # a fresh evaluation (the slider is no context change)
    assert ForceTargetSeen() == pytest.approx(20.0)  # sampled, not read at any time
    simulator.AdvanceTo(root.get_time() + scenario.controller.outer_period)
    assert ForceTargetSeen() == pytest.approx(12.0)
    # The stiffness scale reaches the controller's own input the same way.
    meshcat.SetSliderValue(_SliderLabel(station, "motion_stiffness_scale"), 0.5)
    simulator.AdvanceTo(root.get_time() + scenario.controller.outer_period)
    scale = station.controller.GetInputPort("motion_stiffness_scale").Eval(controller_context)
    assert scale[0] == pytest.approx(0.5)


class _Page:
    """A minimal websocket client of a Meshcat server, acting as the browser's page does:
    it reads the server's messages and sends the page's slider and button messages (msgpack),
    from its own thread (Meshcat's Python API may only be called from the main thread)."""

    def __init__(self, meshcat, msgpack):
        self._msgpack = msgpack
        self._socket = socket.create_connection(("127.0.0.1", meshcat.port()), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        self._socket.sendall(
            f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{meshcat.port()}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
            f"Sec-WebSocket-Version: 13\r\n\r\n".encode())
        self._stream = self._socket.makefile("rb")
        while self._stream.readline() not in (b"\r\n", b""):  # the 101 response's headers
            pass

    def Receive(self) -> dict:
        """The next message (a websocket frame of the server: unmasked)."""
        head = self._stream.read(2)
        n = head[1] & 0x7F
        if n >= 126:
            n = int.from_bytes(self._stream.read(2 if n == 126 else 8), "big")
        payload = self._stream.read(n)
        try:
            message = self._msgpack.unpackb(payload)
        except ValueError:
            return {}
        return message if isinstance(message, dict) else {}

    def Send(self, message: dict) -> None:
        """One masked binary frame, as a browser sends it."""
        payload = self._msgpack.packb(message)
        mask = os.urandom(4)
        n = len(payload)
        length = bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + n.to_bytes(2, "big")
        self._socket.sendall(bytes([0x82]) + length + mask +
                             bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def WaitForControl(self, starts_with: str) -> str:
        """The name of the first control the server adds whose name starts so."""
        while True:
            m = self.Receive()
            if m.get("type") == "set_control" and str(m.get("name", "")).startswith(starts_with):
                return m["name"]


def test_stop_button_ends_the_run_with_its_results_written(tmp_path):
    msgpack = pytest.importorskip("msgpack")
    meshcat = Meshcat(MeshcatParams(port=0))
    scenario = _Fig9("{duration: 3.0, task_reference: {approach_speed: 0.03}}")
    page = _Page(meshcat, msgpack)

    def Operator():
        """Once the run's controls are there: the force slider to 15 N, then a click on Stop."""
        label = page.WaitForControl("force target")
        page.WaitForControl("Stop")
        page.Send({"type": "slider", "name": label, "value": 15.0})
        time.sleep(0.3)  # let the run sample it (≈ 0.1 s simulated)
        page.Send({"type": "button", "name": "Stop"})

    operator = threading.Thread(target=Operator, daemon=True)
    operator.start()
    out = tmp_path / "run"
    result = Run(scenario=scenario, meshcat=meshcat, out_dir=out)
    operator.join(timeout=10)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "stopped", summary["message"]
    assert result.summary["status"] == "stopped"
    assert 0.0 < summary["simulated_s"] < scenario.duration
    for name in ("scenario.yaml", "log.npz", "replay.html"):
        assert (out / name).stat().st_size > 0, name
    # The slider change is in the log and in the summary's list of changes.
    log = np.load(out / "log.npz")
    assert log["force_target"][0, 0] == pytest.approx(20.0)
    assert log["force_target"][-1, 0] == pytest.approx(15.0)
    assert summary["live_controls"][-1]["force_target"] == pytest.approx(15.0)
    assert meshcat.GetButtonNames() == []  # the run took its controls away


def test_realtime_is_on_by_default_with_meshcat():
    spec = importlib.util.spec_from_file_location("simulate_script",
                                                  REPO / "scripts" / "simulate.py")
    simulate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(simulate)
    scenario = _Fig9()
    assert scenario.simulator.target_realtime_rate == 0.0  # the scenario runs flat out
    rate = {(realtime, meshcat): simulate.Paced(scenario, realtime, meshcat=meshcat)
            .simulator.target_realtime_rate
            for realtime in (None, True, False) for meshcat in (False, True)}
    assert rate == {(None, False): 0.0, (None, True): 1.0, (True, False): 1.0,
                    (True, True): 1.0, (False, False): 0.0, (False, True): 0.0}
