#!/usr/bin/env python3
"""A scenario's references and controller against a robot over LCM.

    python scripts/run_robot.py diagrams/fig4_line.yaml --scenario-name multirate &
    python scripts/run_controller.py diagrams/fig4_line.yaml --scenario-name multirate \
        --out /tmp/lcm_run

Waits for the robot's first lcmt_pa10_status (hardware.startup_timeout), starts the
references from the measured pose, runs the controller (any of the four; both loops of the
multi-rate OSC here) on the robot's clock, advancing to each status's stamp and sending an
lcmt_pa10_command every controller tick. Bad input (a scenario field, an option, an unusable
--out): one line naming it, exit 2, before anything runs; no robot: exit 1; SIGINT / SIGTERM
end the run cleanly (status "interrupted", results up to then; exit 130 / 143). Writes the
same results folder as simulate.py (scenario.yaml, summary.json, log.npz, plots; no replay),
its metrics computed from the status stream (summary.json's metrics_source says how).
docs/hardware.md.

    python scripts/run_controller.py diagrams/fig4_line.yaml --scenario-name multirate --loopback

--loopback puts the simulated robot in the same diagram over memq:// instead (one process,
as fast as the machine goes, deterministic): the boundary's own effect, with the truth's
metrics beside the status stream's (summary.json: truth_metrics, robot)."""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.common.config_check import ConfigError  # noqa: E402

SIGNAL_EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143}


def run(*, scenario, out_dir, label, duration=None, loopback=False, control=None):
    from pa10_drake.hardware.processes import RunController, RunLoopback

    if loopback:
        return RunLoopback(scenario=scenario, out_dir=out_dir, label=label, duration=duration,
                           control=control)
    return RunController(scenario=scenario, out_dir=out_dir, label=label, duration=duration,
                         progress=True, control=control)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario_file", help="a YAML file under diagrams/")
    parser.add_argument("--scenario-name", default=None,
                        help="a top-level key of the file (default: its first scenario)")
    parser.add_argument("--scenario-text", default="{}",
                        help="YAML overrides applied on top, e.g. '{controller: {...}}'")
    parser.add_argument("--lcm-url", default=None,
                        help="LCM URL (default: hardware.lcm_url, udpm://...?ttl=0)")
    parser.add_argument("--duration", type=float, default=None,
                        help="controller seconds to run (default: the scenario's duration)")
    parser.add_argument("--watchdog", type=float, default=None,
                        help="stop when no new status came for this long [s] "
                             "(default: hardware.watchdog_timeout, 0.05)")
    parser.add_argument("--out", default=None,
                        help="results folder (default results/lcm/<file>/<scenario>/)")
    parser.add_argument("--loopback", action="store_true",
                        help="the simulated robot in this process, over memq:// (no "
                             "run_robot.py; --lcm-url is not used)")
    args = parser.parse_args(argv)
    if args.loopback and args.lcm_url is not None:
        print("error: --lcm-url: not used with --loopback (memq:// in this process)",
              file=sys.stderr)
        return 2

    from pa10_drake.hardware.cli import LoadBoundaryScenario
    from pa10_drake.simulation.results_folder import ResultsFolder

    try:
        scenario, name = LoadBoundaryScenario(args.scenario_file, args.scenario_name,
                                              args.scenario_text, args.lcm_url, args.watchdog,
                                              loopback=args.loopback)
        if args.duration is not None and not (math.isfinite(args.duration) and
                                              args.duration > 0):
            raise ConfigError(f"--duration: {args.duration} must be a finite number of "
                              f"seconds > 0")
        stem = Path(args.scenario_file).stem
        out = Path(args.out) if args.out else REPO / "results" / "lcm" / stem / name
        ResultsFolder(out).Check()  # before anything is built or waited for
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    label = f"{stem}/{name}"

    from pa10_drake.hardware.processes import NoRobotError
    from pa10_drake.simulation.runner import RunControl

    control = RunControl()
    received: list[int] = []

    def OnSignal(signum, frame):
        control.Request("interrupted", f"interrupted by {signal.Signals(signum).name}")
        signal.signal(signum, signal.SIG_DFL)  # a second one ends the process at once
        received.append(signum)

    for sig in SIGNAL_EXIT:
        signal.signal(sig, OnSignal)

    if args.loopback:
        print(f"controller ({label}): with the simulated robot over memq://", flush=True)
    else:
        print(f"controller ({label}): waiting for {scenario.hardware.status_channel} on "
              f"{scenario.hardware.lcm_url}", flush=True)
    try:
        result = run(scenario=scenario, out_dir=out, label=label, duration=args.duration,
                     loopback=args.loopback, control=control)
    except NoRobotError as e:
        print(f"error: {e}", file=sys.stderr)
        return SIGNAL_EXIT[received[0]] if received else 1
    except ConfigError as e:  # e.g. another live run holds --out
        print(f"error: {e}", file=sys.stderr)
        return 2
    s = result.summary
    print(f"{label}: status={s['status']} ran {s['simulated_s']:.2f} s in {s['wall_s']:.1f} s "
          f"(real-time factor {s['real_time_factor']:.2f}) over {s['boundary']['lcm_url']}")
    if s["message"]:
        print(f"  {s['message']}")
    for k in ("joint_error_mrad", "position_error_mm", "orientation_error_mrad",
              "force_error_N"):
        if k in s:
            print(f"  {k}: " + json.dumps({a: b for a, b in s[k].items()
                                           if not isinstance(b, list)}))
    b = s["boundary"]
    print(f"  status bits seen: {', '.join(b['status_bits_seen'])}")
    if "response" in b:
        print(f"  response status → command [ms, wall]: {json.dumps(b['response'])}")
    if "robot" in s:
        print(f"  round trip status → command at the driver [ms]: "
              f"{json.dumps(s['robot']['round_trip'])}")
    if "truth_metrics" in s:
        for k, v in s["truth_metrics"].items():
            if isinstance(v, dict):
                print(f"  truth {k}: " + json.dumps({a: b for a, b in v.items()
                                                     if not isinstance(b, list)}))
    if isinstance(s.get("torque"), dict) and s["torque"].get("worst"):
        w = s["torque"]["worst"]
        print(f"  torque (worst joint {w['joint']}): saturated "
              f"{w['saturated_fraction'] * 100:.1f} % of samples, rate RMS "
              f"{w['rate_rms']:.0f} N·m/s")
    print(f"results: {out}")
    if received:
        return SIGNAL_EXIT[received[0]]
    return 0 if s["status"] == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
