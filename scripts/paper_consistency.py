#!/usr/bin/env python3
"""The truth against the real arm: reads a `paper_consistency` sweep and says on which truths
the paper's baseline observations hold and what they predict (pa10_drake/paper/consistency.py,
docs/reproduction.md).

    python scripts/sweep.py diagrams/sweeps/paper_consistency.yaml --workers 2 \\
        --out results/sweeps/paper_consistency
    python scripts/paper_consistency.py results/sweeps/paper_consistency [--docs]

Writes consistency.json, consistency.md, consistency_map.png and consistency_predictions.png
into the sweep's folder; `--docs` also puts the two figures into docs/images/ (the section of
docs/reproduction.md that reads them is written by hand).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.paper.consistency import MAP_PNG, PREDICTIONS_PNG, WriteConsistency  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", help="the sweep's results folder (holds results.jsonl)")
    parser.add_argument("--docs", action="store_true",
                        help="also copy the figures into docs/images/")
    args = parser.parse_args(argv)
    folder = Path(args.folder)
    if not (folder / "results.jsonl").exists():
        parser.error(f"folder: {folder} holds no results.jsonl (run the sweep first)")
    records, md = WriteConsistency(folder)
    if args.docs:
        from pa10_drake.paper.reproduction import _SmallPng

        for name in (MAP_PNG, PREDICTIONS_PNG):
            _SmallPng(folder / name, REPO / "docs" / "images" / name)
    print(md.read_text())
    print(f"wrote {md} and the figures ({len(records)} truths)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
