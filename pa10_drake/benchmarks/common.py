"""What every benchmark section shares: options (full vs --quick), the frozen scenario files,
the machine and code state, timed runs of a scenario."""

from __future__ import annotations

import datetime
import hashlib
import importlib.metadata
import math
import os
import platform
import shutil
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from pa10_drake.common.pa10 import REPO_DIR as REPO

DIAGRAMS = REPO / "diagrams"


EXPERIMENT_FILES = (
    "fig3c_joint_tracking",
    "fig4_line",
    "fig5_star",
    "fig6_null_space",
    "fig7_force",
    "fig9_contour",
)


# Issue 25's targets: in-diagram tick medians [µs] (the real-time factors' targets are
# relative to the MuJoCo job of the same run: `side_by_side.RATIO_TARGETS`,
# `EXPERIMENT_FRACTION`)
TICK_TARGETS_US = {"outer_osc": 60.0, "inner_loop": 10.0, "conventional_osc": 60.0}


DEFAULT_SENSOR_PERIOD = 5e-4  # [s] encoders and F/T of the default truth


DEFAULT_PLANT_STEP = 5e-4  # [s]


REFERENCE_CONTROLLER_PORTS = (
    "pose_desired",
    "velocity_desired",
    "acceleration_desired",
    "force_desired",
    "force_selection",
    "task_frame",
    "null_posture",
)


# Conventional OSC reaches the multi-rate OSC when it is at most this factor worse.
REACH_TOLERANCE = 1.10


@dataclass
class Options:
    """How much of everything to run (full vs --quick)."""

    quick: bool
    rtf_runs: int  # runs per experiment
    rtf_cap: float  # [s] simulated seconds per run, at most
    tick_duration: float  # [s] in-diagram run for the tick costs
    contact_tick_duration: float  # [s] Fig 7 in-contact tick run (0: skipped)
    isolated_calls: int
    cold_calls: int  # isolated calls after a cache flush each
    floor_calls: int
    ablation_duration: float  # [s]
    sweep_fig4_duration: float  # [s]
    sweep_fig7_duration: float  # [s]
    profile_duration: float  # [s]
    mujoco_rounds: int  # rounds of the side-by-side (MuJoCo and project runs alternated)
    mujoco_cap: float | None  # [s] each MuJoCo run at most (None: its whole experiment)
    mujoco_project_cap: float  # [s] each project run of the side-by-side at most
    throughput_pairs: int  # tuning pairs per worker of the throughput block
    lever_rounds: int  # alternating rounds of the levers section
    lever_cap: float  # [s] each lever run at most


def MakeOptions(quick: bool) -> Options:
    if quick:
        return Options(
            quick=True,
            rtf_runs=1,
            rtf_cap=0.3,
            tick_duration=0.3,
            contact_tick_duration=0.0,
            isolated_calls=300,
            cold_calls=20,
            floor_calls=300,
            ablation_duration=0.3,
            sweep_fig4_duration=0.7,
            sweep_fig7_duration=0.3,
            profile_duration=0.3,
            mujoco_rounds=1,
            mujoco_cap=0.3,
            mujoco_project_cap=0.3,
            throughput_pairs=1,
            lever_rounds=1,
            lever_cap=0.3,
        )
    return Options(
        quick=False,
        rtf_runs=3,
        rtf_cap=3.0,
        tick_duration=1.5,
        contact_tick_duration=3.5,
        isolated_calls=3000,
        cold_calls=200,
        floor_calls=5000,
        ablation_duration=2.0,
        sweep_fig4_duration=3.0,
        sweep_fig7_duration=6.0,
        profile_duration=3.0,
        mujoco_rounds=3,
        mujoco_cap=None,
        mujoco_project_cap=float("inf"),
        throughput_pairs=3,
        lever_rounds=2,
        lever_cap=float("inf"),
    )


def _Err(e: BaseException) -> str:
    lines = traceback.format_exception_only(type(e), e)
    return "".join(lines).strip().splitlines()[0][:400]


def _Nan() -> float:
    return float("nan")


def FreezeScenarios() -> Path:
    """Copies diagrams/*.yaml (and fragments) to a temporary folder that every later `Load`
    reads, so files edited while the benchmark runs do not change it half-way."""
    global DIAGRAMS
    frozen = Path(tempfile.mkdtemp(prefix="pa10_benchmark_diagrams_"))
    shutil.copytree(
        REPO / "diagrams",
        frozen,
        dirs_exist_ok=True,
        ignore=shutil.ignore_patterns("*.svg", "*.dot", "*.png"),
    )
    DIAGRAMS = frozen
    return frozen


def CodeState() -> dict:
    """Digest and newest modification time of the code and scenarios being measured."""
    import pa10_drake

    files = sorted(Path(pa10_drake.__file__).parent.rglob("*.py"))
    files += sorted(DIAGRAMS.rglob("*.yaml"))
    digest = hashlib.sha256()
    for f in files:
        digest.update(f.name.encode())
        digest.update(f.read_bytes())
    newest = max(files, key=lambda f: f.stat().st_mtime)
    return {
        "sha256": digest.hexdigest()[:16],
        "files": len(files),
        "package": str(Path(pa10_drake.__file__).parent),
        "newest_file": f"{newest.name} "
        f"{datetime.datetime.fromtimestamp(newest.stat().st_mtime):%H:%M:%S}",
    }


def Load(stem: str, name: str, overrides: dict | None = None):
    from pa10_drake.scenario.scenario import LoadScenario

    text = yaml.safe_dump(overrides) if overrides else "{}"
    return LoadScenario(filename=DIAGRAMS / f"{stem}.yaml", scenario_name=name, scenario_text=text)


def MachineInfo() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass

    def Version(dist: str) -> str:
        try:
            return importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            return "unknown"

    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "drake": Version("drake"),
        "numpy": np.__version__,
        "mujoco": Version("mujoco"),
        "platform": platform.platform(),
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "load_average_start": list(os.getloadavg()),
    }


def PaperExperiments() -> list[tuple[str, str]]:
    """(file stem, scenario name) of every PA10 scenario of the paper-experiment files."""
    from pa10_drake.scenario.scenario import ScenarioNames

    out = []
    for stem in EXPERIMENT_FILES:
        for name in ScenarioNames(DIAGRAMS / f"{stem}.yaml"):
            if "compliance_device" in name:  # the paper's non-PA10 baseline (own runner)
                continue
            out.append((stem, name))
    return out


def TimedRun(scenario, duration: float) -> dict:
    """Builds (untimed) and simulates a scenario; wall and process CPU time of the
    simulation (Initialize + AdvanceTo), status as `simulation.runner.Run` reports it."""
    station, simulator, root = _Build(scenario)
    status = "ok"
    c0, t0 = time.process_time(), time.perf_counter()
    try:
        simulator.Initialize()
        simulator.AdvanceTo(duration)
    except Exception as e:  # a diverged run still has a speed
        status = f"error: {_Err(e)}"
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if station.safety.stop is not None:
        status = station.safety.stop.status
    simulated = float(root.get_time())
    return {
        "simulated_s": simulated,
        "wall_s": wall,
        "cpu_s": cpu,
        "status": status,
        "real_time_factor": simulated / wall,
        "cpu_real_time_factor": simulated / cpu,
    }


def _Build(scenario):
    """(station, simulator, root context) of a scenario, initial state set."""
    from pydrake.systems.analysis import Simulator

    from pa10_drake.simulation.diagram import MakeDiagram
    from pa10_drake.truth.robot import SetRobotInitialState

    station = MakeDiagram(scenario)
    simulator = Simulator(station.diagram)
    simulator.set_target_realtime_rate(0.0)
    root = simulator.get_mutable_context()
    SetRobotInitialState(station.plant, station.instance, root, scenario.robot)
    return station, simulator, root


def _Simulate(scenario, duration: float):
    """Builds and runs a scenario; returns (station, root context, wall s, CPU s)."""
    station, simulator, root = _Build(scenario)
    c0, t0 = time.process_time(), time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(duration)
    return station, root, time.perf_counter() - t0, time.process_time() - c0


def _Find(cells, controller, outer, inner, h=None, sensor=None):
    for c in cells:
        if (
            c["controller"] == controller
            and c["outer_hz"] == outer
            and c["inner_hz"] == inner
            and (h is None or abs(c["plant_step_s"] - h) < 1e-12)
            and (sensor is None or abs(c["sensor_period_s"] - sensor) < 1e-12)
        ):
            return c
    return None


def _Finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def _F(x, fmt="{:.1f}") -> str:
    return fmt.format(x) if _Finite(x) else "–"
