#!/usr/bin/env python3
"""Writes the Graphviz diagram of every scenario: `<file>_<scenario>.dot` (+ `.svg`).

    python scripts/draw_diagrams.py                      # every YAML under diagrams/
    python scripts/draw_diagrams.py diagrams/fig3c_joint_tracking.yaml --out /tmp/d

For each scenario of each file: `MakeDiagram(scenario).diagram.GetGraphvizString(max_depth=2)`
into `<out>/<file stem>_<scenario>.dot`, rendered to `.svg` with `dot -Tsvg` where Graphviz's
`dot` is installed.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from pa10_drake.common.config_check import ConfigError  # noqa: E402

DIAGRAMS = REPO / "diagrams"


def run(*, files: list[Path], out_dir: Path) -> tuple[list[Path], list[str]]:
    """Writes the .dot (and .svg) of every scenario of `files` into `out_dir`.

    Returns:
        The written files, and one error line per scenario that could not be drawn.
    """
    from pa10_drake.baselines.compliance_device.device_diagram import MakeComplianceDeviceDiagram
    from pa10_drake.scenario.scenario import LoadScenario, ScenarioNames
    from pa10_drake.simulation.diagram import MakeDiagram
    from pa10_drake.simulation.runner import ComplianceDeviceFor

    out_dir.mkdir(parents=True, exist_ok=True)
    dot = shutil.which("dot")
    written, errors = [], []
    for path in files:
        try:
            names = ScenarioNames(path)
        except Exception as e:  # unreadable file: report it and go on with the others
            errors.append(f"{path}: {e}")
            continue
        for name in names:
            try:
                scenario = LoadScenario(filename=path, scenario_name=name)
            except ConfigError as e:
                errors.append(str(e))
                continue
            if scenario.controller.kind == "compliance_device":  # its own plant (Fig 9)
                diagram, _ = MakeComplianceDeviceDiagram(ComplianceDeviceFor(scenario))
            else:
                diagram = MakeDiagram(scenario).diagram
            dot_path = out_dir / f"{path.stem}_{name}.dot"
            dot_path.write_text(diagram.GetGraphvizString(max_depth=2))
            written.append(dot_path)
            if dot is not None:
                svg_path = dot_path.with_suffix(".svg")
                subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg_path)], check=True)
                written.append(svg_path)
    return written, errors


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "files", nargs="*", type=Path, help="scenario files (default: every diagrams/*.yaml)"
    )
    parser.add_argument(
        "--out", type=Path, default=DIAGRAMS, help="output folder (default: diagrams/)"
    )
    args = parser.parse_args(argv)
    files = args.files or sorted(DIAGRAMS.glob("*.yaml"))
    written, errors = run(files=files, out_dir=args.out)
    for path in written:
        print(path)
    for line in errors:
        print(f"error: {line}", file=sys.stderr)
    if shutil.which("dot") is None:
        print("note: Graphviz `dot` not found; wrote .dot files only", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
