"""scripts/draw_diagrams.py writes a Graphviz diagram per scenario (run as a user would)."""

import shutil
import subprocess
import sys
from pathlib import Path

from pa10_drake.scenario.scenario import ScenarioNames

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "scripts" / "draw_diagrams.py"
FIG3C = REPO / "diagrams" / "fig3c_joint_tracking.yaml"


def test_draw_diagrams_writes_dot_per_scenario(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), str(FIG3C), "--out", str(tmp_path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    for name in ScenarioNames(FIG3C):
        dot = tmp_path / f"fig3c_joint_tracking_{name}.dot"
        assert dot.exists(), list(tmp_path.iterdir())
        text = dot.read_text()
        assert text.lstrip().startswith("digraph")
        # The top-level systems and the controller/robot connection are drawn.
        for system in ("controller", "robot", "reference", "safety"):
            assert system in text, system
        assert "actuation" in text and "measured_state" in text
        if shutil.which("dot"):
            svg = dot.with_suffix(".svg")
            assert svg.exists() and "<svg" in svg.read_text()
    # Nothing else was written: one .dot (+ .svg) per scenario of that file only.
    stems = {p.stem for p in tmp_path.iterdir()}
    assert stems == {f"fig3c_joint_tracking_{n}" for n in ScenarioNames(FIG3C)}


def test_draw_diagrams_draws_the_compliance_device_baseline(tmp_path):
    fig9 = REPO / "diagrams" / "fig9_contour.yaml"
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), str(fig9), "--out", str(tmp_path)],
        cwd=REPO, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "fig9_contour_compliance_device.dot").read_text()
    # The device's own diagram (not the PA10's): its plant and force controller are drawn.
    assert text.lstrip().startswith("digraph")
    assert "carrier_servo" in text and "load_cell" in text
    assert "safety" not in text  # the PA10 diagram's monitor is not in the device's
