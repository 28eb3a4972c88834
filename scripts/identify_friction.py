#!/usr/bin/env python3
"""Virtual friction identification of the PA10, as a lab would run it on the real arm.

Constant-velocity sweeps and breakaway ramps, one joint at a time, on the default truth
(flexible drives, motor encoders) just after power-on, at the Fig 4 start pose; a Coulomb +
viscous fit of what was commanded (the experiment in detail:
pa10_drake/identification/friction_identification.py; docs/friction.md).

Outputs in --out (default results/friction_identification/):
  friction_identification.json   per joint: configured truth, breakaway, fit, sweep points
  friction_estimate.yaml         `friction_estimate: {...}` for --scenario-text / scenarios
  friction_identification.png    measured points, true steady-state curve, fit
  estimate_error.md              the new estimate's error against the truth over the
                                 experiments' poses, loads and times (estimate_error.py)

    python scripts/identify_friction.py                       # 10 speeds per sign, 7 joints
    python scripts/identify_friction.py --quick --out /tmp/f  # 4 speeds per sign (tests)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.identification.friction_identification import RunIdentification  # noqa: E402
from pa10_drake.identification.friction_rig import (  # noqa: E402
    IdentificationConfig,
    QuickConfig,
)

DEFAULT_OUT = REPO / "results" / "friction_identification"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick", action="store_true", help="4 speeds per sign and short windows (tests)"
    )
    parser.add_argument("--out", default=None, help=f"output folder (default {DEFAULT_OUT})")
    args = parser.parse_args(argv)
    config = QuickConfig() if args.quick else IdentificationConfig()
    out = Path(args.out) if args.out else DEFAULT_OUT
    data = RunIdentification(config=config, out_dir=out, quick=args.quick)
    print(
        f"wrote {out}/friction_identification.json, friction_estimate.yaml, "
        f"friction_identification.png, estimate_error.md ({data['simulated_s']:.1f} s simulated in "
        f"{data['wall_s']:.1f} s, {data['cpu_s']:.1f} s CPU)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
