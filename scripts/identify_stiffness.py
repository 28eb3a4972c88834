#!/usr/bin/env python3
"""Virtual identification of the harmonic drives' stiffness (the controllers' link-side
estimate, docs/multirate.md): motors braked, each link loaded slowly both ways, the link angle
read by an external sensor; a three-segment fit with the catalogue breakpoints
(pa10_drake/identification/stiffness_identification.py).

Outputs in --out (default results/stiffness_identification/):
  stiffness_identification.json, drive_estimate.yaml, stiffness_identification.png

    python scripts/identify_stiffness.py
    cp results/stiffness_identification/drive_estimate.yaml \
       diagrams/fragments/drive_estimate_identified.yaml
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.identification.stiffness_identification import (  # noqa: E402
    RunStiffnessIdentification,
)

DEFAULT_OUT = REPO / "results" / "stiffness_identification"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=str(DEFAULT_OUT), help="output folder")
    args = parser.parse_args(argv)
    data = RunStiffnessIdentification(out_dir=Path(args.out))
    for r in data["joints"]:
        e = r["error"]
        print(f"  {r['joint']}: K̂1 {r['fit']['k1']:.4g} ({100 * e['k1']:+.1f} %), K̂2 "
              f"{r['fit']['k2']:.4g} ({100 * e['k2']:+.1f} %), K̂3 {r['fit']['k3']:.4g} "
              f"({100 * e['k3']:+.1f} %) N·m/rad")
    print(f"wrote {args.out}/stiffness_identification.json, drive_estimate.yaml, "
          f"stiffness_identification.png ({data['simulated_s']:.0f} s simulated in "
          f"{data['wall_s']:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
