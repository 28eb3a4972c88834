#!/usr/bin/env python3
"""The simulated PA10 behind an LCM boundary: what a real PA10 driver would be.

    python scripts/run_robot.py diagrams/fig4_line.yaml --scenario-name multirate
    python scripts/run_robot.py diagrams/fig4_line.yaml --scenario-name multirate \
        --lcm-url 'udpm://239.255.76.67:7667?ttl=0' --duration 10 --watchdog 0.05 --out /tmp/robot

The truth robot, sensors and wall of the scenario, paced to real time: publishes an
lcmt_pa10_status on hardware.status_channel (PA10_STATUS) every encoder period and applies
the latest lcmt_pa10_command from hardware.command_channel (PA10_COMMAND); with no fresh
command for the watchdog time it holds the gravity torque of its own model and says so in
the status word. Runs until --duration, or until SIGINT (Ctrl-C) / SIGTERM end it cleanly
(status "interrupted", exit 130 / 143, --out written). Bad input: one line naming it, exit
2. Start it first, then scripts/run_controller.py with the same scenario and --lcm-url.
docs/hardware.md.
"""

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


def run(*, scenario, duration=None, out_dir=None, control=None):
    from pa10_drake.hardware.processes import RunRobot

    return RunRobot(scenario=scenario, duration=duration, out_dir=out_dir, control=control)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario_file", help="a YAML file under diagrams/")
    parser.add_argument("--scenario-name", default=None,
                        help="a top-level key of the file (default: its first scenario)")
    parser.add_argument("--scenario-text", default="{}",
                        help="YAML overrides applied on top, e.g. '{robot: {wall: ...}}'")
    parser.add_argument("--lcm-url", default=None,
                        help="LCM URL (default: hardware.lcm_url, udpm://...?ttl=0)")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated (= wall) seconds to run (default: until Ctrl-C)")
    parser.add_argument("--watchdog", type=float, default=None,
                        help="hold gravity after this long without a command [s] "
                             "(default: hardware.watchdog_timeout, 0.05)")
    parser.add_argument("--out", default=None,
                        help="write robot_summary.json and robot_log.npz here")
    args = parser.parse_args(argv)

    from pa10_drake.hardware.cli import LoadBoundaryScenario
    from pa10_drake.simulation.results_folder import ResultsFolder

    try:
        scenario, name = LoadBoundaryScenario(args.scenario_file, args.scenario_name,
                                              args.scenario_text, args.lcm_url, args.watchdog)
        if args.duration is not None and not (math.isfinite(args.duration) and
                                              args.duration > 0):
            raise ConfigError(f"--duration: {args.duration} must be a finite number of "
                              f"seconds > 0")
        if args.out is not None:
            ResultsFolder(args.out).Check()  # before anything is built
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    hw = scenario.hardware
    print(f"robot ({Path(args.scenario_file).stem}/{name}): {hw.status_channel} every "
          f"{scenario.robot.encoders.period * 1e3:g} ms, {hw.command_channel} with a "
          f"{hw.watchdog_timeout * 1e3:g} ms watchdog, on {hw.lcm_url}"
          + ("" if args.duration else "; Ctrl-C to stop"), flush=True)
    from pa10_drake.simulation.runner import RunControl

    control = RunControl()
    received: list[int] = []

    def OnSignal(signum, frame):
        control.Request("interrupted", f"interrupted by {signal.Signals(signum).name}")
        signal.signal(signum, signal.SIG_DFL)  # a second one ends the process at once
        received.append(signum)

    for sig in SIGNAL_EXIT:
        signal.signal(sig, OnSignal)
    s = run(scenario=scenario, duration=args.duration, out_dir=args.out, control=control)
    print(f"robot: status={s['status']} ran {s['simulated_s']:.2f} s in {s['wall_s']:.2f} s "
          f"(real-time factor {s['real_time_factor']:.2f})")
    if s["message"]:
        print(f"  {s['message']}")
    print(f"  round trip status → command [ms]: {json.dumps(s['round_trip'])}")
    print(f"  watchdog hold for {100 * s['watchdog_hold_fraction']:.1f} % of the run; "
          f"status bits seen: {', '.join(s['status_bits_seen'])}")
    if args.out:
        print(f"results: {args.out}")
    if received:
        return SIGNAL_EXIT[received[0]]
    return 0 if s["status"] == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
