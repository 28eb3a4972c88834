"""A sweep's results files: `results.jsonl` (the record), `results.csv` (the table),
`sweep.json` (the spec and the scenarios' fingerprints), and reading them back for `--resume`.

results.csv has one row per cell × scenario: `cell`, `scenario`, each swept column (grid, then
random; a list as JSON), `status`, `message`, each metric, `wall_s`. Both files are appended
and flushed row by row; on `--resume` they are first rewritten from the rows that still fit
(results.jsonl is the record: results.csv is made from it).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
from pathlib import Path
from typing import TextIO

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.jsonable import DumpJson, Jsonable
from pa10_drake.sweeps.sweep_plan import SweepPlan
from pa10_drake.sweeps.sweep_spec import SpecData


def CsvColumns(plan: SweepPlan) -> list[str]:
    return ["cell", "scenario", *plan.columns, "status", "message", *plan.spec.metrics,
            "wall_s"]


def _CsvValue(x) -> str:
    x = Jsonable(x)
    if x is None:
        return ""
    if isinstance(x, (list, dict)):
        return json.dumps(x)
    return repr(x) if isinstance(x, float) else str(x)


def CsvRow(plan: SweepPlan, row: dict) -> list[str]:
    values = [row["cell"], row["scenario"], *[row["columns"].get(c) for c in plan.columns],
              row["status"], row["message"], *[row["metrics"].get(m) for m in plan.spec.metrics],
              row["wall_s"]]
    return [_CsvValue(v) for v in values]


class ResultsWriter:
    """Appends rows to results.jsonl and results.csv, flushing each."""

    def __init__(self, plan: SweepPlan, out_dir: Path, rows: list[dict]):
        """Starts both files from `rows` (those already recorded; written aside and moved
        into place, so an interruption leaves the old files whole)."""
        self._plan = plan
        for name, header in (("results.jsonl", None), ("results.csv", CsvColumns(plan))):
            tmp = out_dir / f".{name}.tmp"
            with open(tmp, "w", encoding="utf-8", newline="") as f:
                if header:
                    writer = csv.writer(f)
                    writer.writerow(header)
                    writer.writerows(CsvRow(plan, r) for r in rows)
                else:
                    f.writelines(DumpJson(r, indent=None) + "\n" for r in rows)
            os.replace(tmp, out_dir / name)
        self._jsonl = open(out_dir / "results.jsonl", "a", encoding="utf-8")
        self._csv_file = open(out_dir / "results.csv", "a", encoding="utf-8", newline="")
        self._csv = csv.writer(self._csv_file)

    def Append(self, row: dict) -> None:
        self._jsonl.write(DumpJson(row, indent=None) + "\n")
        self._jsonl.flush()
        self._csv.writerow(CsvRow(self._plan, row))
        self._csv_file.flush()

    def Close(self) -> None:
        self._jsonl.close()
        self._csv_file.close()


def ScenarioFingerprints(plan: SweepPlan) -> dict:
    """{label: sha256 of the resolved, typed scenario}: a changed scenario file or default
    makes old rows another experiment."""
    from pa10_drake.scenario.scenario import DumpScenario

    return {ref.label: hashlib.sha256(DumpScenario(ref.scenario, ref.name).encode()).hexdigest()
            for ref in plan.refs}


def SweepState(plan: SweepPlan) -> dict:
    """sweep.json: the spec, the scenarios' fingerprints, the columns, the cell count, and
    the simulated seconds each scenario's runs take (the spec's `duration`, else the
    scenario's own: what ran, never a null)."""
    return Jsonable({"spec": SpecData(plan.spec), "scenarios": ScenarioFingerprints(plan),
                     "columns": CsvColumns(plan), "cells": len(plan.cells),
                     "durations": {ref.label: plan.spec.duration if plan.spec.duration
                                   is not None else ref.scenario.duration
                                   for ref in plan.refs}})


def _FirstDifference(a, b, path: str = "") -> str | None:
    """The dotted path of the first difference between two JSON values (None if equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            d = _FirstDifference(a.get(k), b.get(k), f"{path}.{k}" if path else k)
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            d = _FirstDifference(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{path} ({json.dumps(a)} → {json.dumps(b)})"


def _Same(a, b) -> bool:
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_Same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300)
    return a == b


def ReadRecorded(plan: SweepPlan, out_dir: Path, log: TextIO) -> list[dict]:
    """The rows of out_dir/results.jsonl, checked against the plan (`resume`). Raises
    ConfigError when the spec, a scenario or a row no longer fits."""
    state_path, rows_path = out_dir / "sweep.json", out_dir / "results.jsonl"
    if not state_path.exists():
        raise ConfigError(f"--resume: {state_path} is missing; not a sweep folder (run "
                          f"without --resume to start one)")
    old = json.loads(state_path.read_text())
    new = SweepState(plan)
    for key, what in (("spec", "the spec"), ("scenarios", "a scenario's resolved config"),
                      ("columns", "the results columns")):
        d = _FirstDifference(old.get(key), new[key])
        if d:
            raise ConfigError(f"--resume: {what} changed since {out_dir} was written, at "
                              f"{d}; its rows would not be this sweep's (use a new --out)")
    rows, seen = [], set()
    lines = rows_path.read_text(encoding="utf-8").splitlines() if rows_path.exists() else []
    labels = [ref.label for ref in plan.refs]
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            if n == len(lines):  # a write cut short: that run is simply missing
                print(f"sweep: dropped the unfinished last line of {rows_path}", file=log)
                continue
            raise ConfigError(f"--resume: {rows_path} line {n} is not JSON") from None
        cell, label = row.get("cell"), row.get("scenario")
        if not (isinstance(cell, int) and 0 <= cell < len(plan.cells) and label in labels):
            raise ConfigError(f"--resume: {rows_path} line {n}: cell {cell!r} / scenario "
                              f"{label!r} is not in this sweep")
        expected = {**plan.cells[cell].grid, **plan.cells[cell].draws}
        got = row.get("columns", {})
        if set(got) != set(expected) or not all(_Same(got[k], expected[k]) for k in expected):
            raise ConfigError(f"--resume: {rows_path} line {n}: cell {cell}'s values differ "
                              f"from the spec's ({got} vs {Jsonable(expected)})")
        if (cell, label) in seen:
            continue
        seen.add((cell, label))
        rows.append(row)
    return rows
