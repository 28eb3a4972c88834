"""A sweep's report: `out_dir/report.md` with the spec, the counts by status, the tables and
the figures (`sweep_plots.py`), written from the rows of results.jsonl."""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np

from pa10_drake.sweeps.sweep_plan import SweepPlan
from pa10_drake.sweeps.sweep_plots import (
    MapAxes,
    MonteCarloFigure,
    PairWins,
    StabilityMap,
    Valid,
    WilsonInterval,
)

MAX_TABLE_ROWS = 120  # longer tables point to results.csv
MAX_MESSAGES = 30


def _SafeName(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in text)


def _Fmt(x) -> str:
    if x is None:
        return "–"
    if isinstance(x, list):
        return "[" + ", ".join(_Fmt(v) for v in x[:3]) + (", …]" if len(x) > 3 else "]")
    if isinstance(x, float):
        return f"{x:.4g}" if math.isfinite(x) else "–"
    return str(x)


def _Wins(k: int, n: int) -> str:
    """k of n as a percentage with its 95 % Wilson interval, e.g. '69 % (51–82)'."""
    lo, hi = WilsonInterval(k, n)
    return f"{k / n:.0%} ({lo * 100:.0f}–{hi * 100:.0f})"


def _Table(header: list[str], body: list[list]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_Fmt(v) if not isinstance(v, str) else v for v in row) + " |"
              for row in body]
    return lines


def _CellText(row: dict | None, metric: str) -> str:
    """A cell of the grid table: the metric, its status if not ok, and lost contact."""
    if row is None:
        return "–"
    if row["status"] != "ok":
        return f"*{row['status']}*"
    lost = row.get("contact_loss_fraction")
    note = f" (contact lost {lost:.0%})" if isinstance(lost, float) and lost > 0 else ""
    return _Fmt(row["metrics"].get(metric)) + note


def MissingMetrics(plan: SweepPlan, rows: list[dict]) -> list[str]:
    """Metrics that no ok run of any scenario reported (a misspelt key, or one this kind of
    run does not compute)."""
    ok = [r for r in rows if r["status"] == "ok"]
    return [m for m in plan.spec.metrics if ok and all(r["metrics"].get(m) is None for r in ok)]


def _Head(plan: SweepPlan, rows: list[dict], spec_path: Path) -> list[str]:
    """The title, the spec, the runs by status and the metrics no ok run reported."""
    spec = plan.spec
    labels = [ref.label for ref in plan.refs]
    lines = [f"# Sweep: {spec_path.name}", "",
             f"{len(plan.cells)} cells × {len(labels)} scenarios ({', '.join(labels)}); "
             f"{len(rows)} runs recorded in `results.csv` / `results.jsonl`. Scenario file: "
             f"`{spec.scenario_file}`; duration: "
             f"{f'{spec.duration:g} s' if spec.duration else 'each scenario own'}.", "",
             "## Spec", "", "```yaml", spec_path.read_text(encoding="utf-8").rstrip(), "```"]
    if spec.random.samples:
        lines += ["", f"(ran with random.samples = {spec.random.samples})"]
    statuses = sorted({r["status"] for r in rows}, key=lambda s: (s != "ok", s))
    counts = {label: Counter(r["status"] for r in rows if r["scenario"] == label)
              for label in labels}
    lines += ["", "## Runs by status", ""]
    lines += _Table(["scenario", *statuses, "total"],
                    [[label, *[str(counts[label][s]) for s in statuses],
                      str(sum(counts[label].values()))] for label in labels])
    missing = MissingMetrics(plan, rows)
    if missing:
        lines += ["", f"**No ok run reported {', '.join(missing)}**: check the key against a "
                  f"run's summary.json."]
    return lines


def _StabilitySection(plan: SweepPlan, rows: list[dict],
                      out_dir: Path) -> tuple[list[str], list[str]]:
    """The stability map of two grid axes (the figure and its legend), if the spec has one."""
    lines, files = [], []
    crosses = StabilityMap(out_dir / "stability_map.png", plan, rows) if rows else None
    if crosses is not None:
        _, _, metric = MapAxes(plan)
        files.append("stability_map.png")
        lines += ["", "## Stability map", "", "![stability map](stability_map.png)", "",
                  f"Colour: {metric} (median over the ok runs of each cell; grey: no ok run). "
                  "× refused by the loader (a Jury test or a bound), □ stopped (its status "
                  "written in), ○ lost contact. Dashed: the boundary of the loader's sampled-"
                  "loop Jury tests evaluated on a fine grid without simulating (the other "
                  "fields at the scenario's values): "
                  + "; ".join(f"{k}: {'drawn' if v else 'not crossed on this map'}"
                              for k, v in crosses.items()) + "."]
    return lines, files


def _MonteCarloSection(plan: SweepPlan, rows: list[dict],
                       out_dir: Path) -> tuple[list[str], list[str]]:
    """The distributions per scenario, the paired comparison and their figures."""
    spec = plan.spec
    labels = [ref.label for ref in plan.refs]
    lines, files = [], []
    if spec.random.samples:
        lines += ["", "## Monte-Carlo", "",
                  "Per scenario over all cells (ok runs with a finite value):", ""]
        body = []
        for label in labels:
            for m in spec.metrics:
                v = np.array([r["metrics"][m] for r in rows
                              if r["scenario"] == label and Valid(r, m)])
                n_all = sum(1 for r in rows if r["scenario"] == label)
                if not len(v) and all(r["status"] == "ok" for r in rows
                                      if r["scenario"] == label):
                    continue  # a metric this scenario does not compute
                body.append([label, m, f"{len(v)}/{n_all}"] + (
                    [float(np.median(v)), float(np.mean(v)), float(np.percentile(v, 10)),
                     float(np.percentile(v, 90)), float(np.max(v))] if len(v) else [None] * 5))
        lines += _Table(["scenario", "metric", "n", "median", "mean", "p10", "p90", "max"], body)
        if plan.pairs:
            lines += ["", "Paired over the cells (the same sampled truth): Δ = b − a; the "
                      "lower metric wins, a run that finished ok beats one that did not; "
                      "'neither': both failed, or the metric is not finite.", ""]
            body = []
            for a, b in plan.pairs:
                for m in spec.metrics:
                    w = PairWins(plan, rows, a, b, m)
                    if not w["n"] or w["neither"] == w["n"]:
                        continue  # no cell to compare (e.g. a force metric on Fig 4)
                    d = np.array(w["diff"])
                    body.append([a, b, m, str(w["n"]), float(np.median(d)) if len(d) else None,
                                 _Wins(w["a_wins"], w["n"]), _Wins(w["b_wins"], w["n"]),
                                 str(w["ties"]), str(w["neither"])])
            lines += _Table(["a", "b", "metric", "n", "median Δ", "a wins (95 % CI)",
                             "b wins (95 % CI)", "ties", "neither"], body)
        for m in spec.metrics:
            name = f"montecarlo_{_SafeName(m)}.png"
            if MonteCarloFigure(out_dir / name, plan, rows, m):
                files.append(name)
                lines += ["", f"![{m}]({name})"]
    return lines, files


def _CellsSection(plan: SweepPlan, rows: list[dict]) -> list[str]:
    """One row per cell of a small grid without draws: each scenario's first metric."""
    spec = plan.spec
    labels = [ref.label for ref in plan.refs]
    lines = []
    if spec.grid and len(plan.cells) <= MAX_TABLE_ROWS and not spec.random.samples:
        lines += ["", "## Cells", "", f"Each scenario's {spec.metrics[0]} (or its status; and "
                  "the fraction of the force window out of contact when not 0):", ""]
        by_key = {(r["cell"], r["scenario"]): r for r in rows}
        body = []
        for cell in plan.cells:
            row = [str(cell.index), *[_Fmt(cell.grid[c]) for c in plan.grid_columns]]
            for label in labels:
                row.append(_CellText(by_key.get((cell.index, label)), spec.metrics[0]))
            body.append(row)
        lines += _Table(["cell", *plan.grid_columns, *labels], body)
    return lines


def _FailedSection(rows: list[dict]) -> list[str]:
    """The runs that did not finish ok, with their messages."""
    lines = []
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        lines += ["", "## Runs that did not finish ok", ""]
        lines += _Table(["cell", "scenario", "status", "message"],
                        [[str(r["cell"]), r["scenario"], r["status"],
                          r["message"].replace("|", "/")] for r in failed[:MAX_MESSAGES]])
        if len(failed) > MAX_MESSAGES:
            lines += ["", f"… and {len(failed) - MAX_MESSAGES} more in results.csv."]
    return lines


def WriteReport(plan: SweepPlan, rows: list[dict], out_dir: Path, spec_path: Path) -> list[str]:
    """Writes the figures and report.md into `out_dir`; returns the file names."""
    lines = _Head(plan, rows, spec_path)
    stability, files = _StabilitySection(plan, rows, out_dir)
    montecarlo, mc_files = _MonteCarloSection(plan, rows, out_dir)
    lines += stability + montecarlo + _CellsSection(plan, rows) + _FailedSection(rows)
    files += mc_files
    (out_dir / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return ["report.md", *files]
