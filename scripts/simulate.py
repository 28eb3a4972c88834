#!/usr/bin/env python3
"""The main job: simulate one scenario, write its results, optionally watch it in Meshcat.

    python scripts/simulate.py                       # the default scenario
    python scripts/simulate.py diagrams/fig4_line.yaml --scenario-name multirate --meshcat

Writes scenario.yaml, summary.json, log.npz, PNG plots and replay.html into --out (default
results/<file>/<scenario>/), each file atomically. Bad input (a scenario field, an option, an
unusable --out) is refused with one line naming it, exit code 2, before anything runs.
SIGINT / SIGTERM end every phase within a second, without a traceback (exit codes 130 /
143): while loading or building, nothing is written; while simulating, the run stops at the
next step (status "interrupted", results up to then); while writing, the plots and the
replay are skipped (summary.json says so); while Meshcat serves (--wait, or the Enter
prompt), the process ends. Exit code 1: the run ended with a status other than "ok"
(Meshcat's Stop button gives "stopped").

With --meshcat the run is paced to real time (--no-realtime: as fast as it goes) and can be
steered from the page (docs/meshcat.md): sliders for the force target, a stiffness scale on
K_mp/K_md and the null-space amplitude; Pause / Resume (key P) and Stop buttons.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.common import interrupts  # noqa: E402
from pa10_drake.common.config_check import ConfigError  # noqa: E402

DEFAULT_FILE = REPO / "diagrams" / "fig9_contour.yaml"
DEFAULT_NAME = "multirate"


def DefaultScenario() -> tuple[Path, str]:
    """The most complete scenario available: the multi-rate run along the wall (Fig 9)."""
    return DEFAULT_FILE, DEFAULT_NAME


def run(*, scenario, meshcat=None, out_dir, label, duration=None, control=None):
    """Runs the scenario; a signal stops it (`common/interrupts.py`, `runner.Run`)."""
    from pa10_drake.simulation.runner import Run

    return Run(scenario=scenario, meshcat=meshcat, out_dir=out_dir, label=label,
               duration=duration, progress=True, control=control)


def main(argv=None) -> int:
    interrupts.Install()  # first: a signal while loading ends the process at once
    try:
        return _Main(argv)
    except BaseException as e:  # a signal while building, or while Meshcat serves
        cause = interrupts.Cause(e)
        if cause is None:
            raise
        print(f"interrupted by {cause.name}", file=sys.stderr, flush=True)
        return cause.exit_code


def _Parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario_file", nargs="?", default=None,
                        help="a YAML file under diagrams/ (default: the Fig 9 contour file)")
    parser.add_argument("--scenario-name", default=None,
                        help="a top-level key of the file (default: multirate, or the first)")
    parser.add_argument("--scenario-text", default="{}",
                        help="YAML overrides applied on top, e.g. '{duration: 1.0}'")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated seconds (finite, > 0)")
    parser.add_argument("--out", default=None, help="results folder")
    parser.add_argument("--meshcat", action="store_true",
                        help="print the Meshcat URL and keep serving until Enter")
    parser.add_argument("--wait", type=float, default=None,
                        help="with --meshcat: serve this many seconds instead of waiting "
                             "for Enter")
    parser.add_argument("--realtime", action=argparse.BooleanOptionalAction, default=None,
                        help="pace the simulation to real time (simulator."
                             "target_realtime_rate: 1); default: on with --meshcat")
    return parser


def _PrintSummary(label: str, s: dict) -> None:
    """The run's status, message, error metrics and worst-joint torque, one line each."""
    keys = [k for k in ("joint_error_mrad", "position_error_mm", "orientation_error_mrad",
                        "force_error_N") if k in s]
    print(f"{label}: status={s['status']} simulated {s['simulated_s']:.2f} s in "
          f"{s['wall_s']:.1f} s (real-time factor {s['real_time_factor']:.2f})")
    if s["message"]:
        print(f"  {s['message']}")
    if s.get("interrupted"):
        print(f"  interrupted {s['interrupted']}")
    for k in keys:
        print(f"  {k}: " + json.dumps({a: b for a, b in s[k].items()
                                       if not isinstance(b, list)}))
    if isinstance(s.get("torque"), dict) and s["torque"].get("worst"):
        w = s["torque"]["worst"]
        print(f"  torque (worst joint {w['joint']}): saturated "
              f"{w['saturated_fraction'] * 100:.1f} % of samples, rate RMS "
              f"{w['rate_rms']:.0f} N·m/s, sign flips {w['sign_flip_fraction'] * 100:.1f} %")


def _Main(argv) -> int:
    args = _Parser().parse_args(argv)

    from pa10_drake.scenario.scenario import LoadScenario
    from pa10_drake.simulation.results_folder import ResultsFolder

    if args.scenario_file is None:
        path, name = DefaultScenario()
        name = args.scenario_name or name
    else:
        path = Path(args.scenario_file)
        name = args.scenario_name
    try:
        if args.duration is not None and not (math.isfinite(args.duration) and
                                              args.duration > 0):
            raise ConfigError(f"--duration: {args.duration} must be a finite number of "
                              f"seconds > 0")
        if args.wait is not None and not (math.isfinite(args.wait) and args.wait >= 0):
            raise ConfigError(f"--wait: {args.wait} must be a finite number of seconds >= 0")
        if args.wait is not None and not args.meshcat:
            raise ConfigError("--wait: serves Meshcat after the run; give it with --meshcat")
        scenario = LoadScenario(filename=path, scenario_name=name,
                                scenario_text=args.scenario_text)
        scenario = Paced(scenario, args.realtime, meshcat=args.meshcat)
        name = name or _FirstScenario(path)
        out = Path(args.out) if args.out else REPO / "results" / path.stem / name
        ResultsFolder(out).Check()  # before anything is built or simulated
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    label = f"{path.stem}/{name}"

    from pydrake.geometry import Meshcat, MeshcatParams

    import pa10_drake.simulation.runner  # noqa: F401  (every import before Arm: see below)

    # One Meshcat per run, created here: live view with --meshcat, always the replay.
    meshcat = Meshcat(MeshcatParams() if args.meshcat else MeshcatParams(port=0))
    if args.meshcat:
        print(f"Meshcat: {meshcat.web_url()}", flush=True)
    # From here a signal raises Interrupted (the run's folder is taken next) or, while
    # simulating, stops the run at its next step (runner.Run).
    interrupts.Arm()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = run(scenario=scenario, meshcat=meshcat, out_dir=out, label=label,
                         duration=args.duration)
        except ConfigError as e:  # e.g. another live run holds --out
            print(f"error: {e}", file=sys.stderr)
            return 2
        except BaseException as e:
            cause = interrupts.Cause(e)
            if cause is None:
                raise
            print(f"interrupted by {cause.name} while building {label}: nothing was "
                  f"simulated", file=sys.stderr, flush=True)
            return cause.exit_code
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    s = result.summary
    _PrintSummary(label, s)
    print(f"results: {out}", flush=True)
    if interrupts.Received():
        return interrupts.Received().exit_code
    if args.meshcat:
        # A signal raises Interrupted out of the sleep or the prompt (main returns 130/143).
        if args.wait is not None:
            print(f"Meshcat is serving for {args.wait:g} s (Ctrl-C ends it sooner)",
                  file=sys.stderr, flush=True)
            time.sleep(args.wait)
        else:
            print("Meshcat is serving; press Enter to quit.", file=sys.stderr, flush=True)
            try:
                input()
            except EOFError:
                pass
    return 0 if s["status"] == "ok" else 1


def Paced(scenario, realtime: bool | None, *, meshcat: bool = False):
    """The scenario with `simulator.target_realtime_rate` 1 (realtime True) or 0 (False);
    realtime None is True with a Meshcat, and leaves the scenario unchanged without one; a
    scenario's own rate above 0 is kept when realtime is True."""
    import copy
    import dataclasses

    if realtime is None and meshcat:
        realtime = True
    if realtime is None:
        return scenario
    rate = scenario.simulator.target_realtime_rate
    simulator = copy.copy(scenario.simulator)
    simulator.target_realtime_rate = (rate if rate > 0 else 1.0) if realtime else 0.0
    return dataclasses.replace(scenario, simulator=simulator)


def _FirstScenario(path: Path) -> str:
    from pa10_drake.scenario.scenario import ScenarioNames

    return ScenarioNames(path)[0]


if __name__ == "__main__":
    interrupts.Exit(main())
