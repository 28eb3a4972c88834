"""The truth against the real arm: which swept truths reproduce the paper's baseline
observations, and what they predict for the multi-rate OSC (issue 26, docs/reproduction.md).

Reads the rows of `diagrams/sweeps/paper_consistency.yaml`'s sweep (`results.jsonl`, one row
per cell × scenario) and decides, on every truth (drive-stiffness factor × friction factor ×
wall stiffness):

- **Fig 3c**: computed torque clearly better than IJC, in the claim's measure
  (`claims.FIG3C_MIN_JOINT_RATIO`: every joint's RMS error at least halved, as the motor
  encoders see it — the paper's measure) — the free-space runs do not see the wall, so one
  pair serves both walls of a (drive, friction) point;
- **Fig 7c at 1 kHz and at 8 kHz**: the paper's conventional OSC (eq 16 as written) cannot
  hold 1 N — its contact force's peak-to-peak exceeds `claims.FIG7_1N_MIN_CONVENTIONAL_P2P`,
  or it loses the wall, or the run stops;
- a truth is **consistent** with the real arm when all three hold.

On the consistent truths it then reports the multi-rate OSC's Fig 4, 5 (high speed) and 7
(1 N) metrics as the paper wrote it and as tuned: predictions, not used to choose the truths.
Pure functions on the rows (`Analyse`), a markdown section (`ConsistencyMarkdown`) and two
figures (`PlotConsistencyMap`, `PlotPredictions`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np

from pa10_drake.paper.claims import (
    FIG3C_MIN_JOINT_RATIO,
    FIG3C_MIN_RATIO,
    FIG7_1N_MIN_CONVENTIONAL_P2P,
    _Finite,
)

# The sweep's results columns (sweep_plan.GridColumn) and scenario labels (the spec's).
DRIVE = "scale(robot.drive.stiffness_k1)"
FRICTION = "scale(robot.friction.coulomb)"
WALL = "robot.wall.stiffness"
IJC = "fig3c_joint_tracking.yaml#ijc"
CT = "fig3c_joint_tracking.yaml#computed_torque"
CONV_1K = "conventional_paper_1N"
CONV_8K = "conventional_paper_8kHz_1N"
# Predictions: (variant, figure) → scenario label.
PREDICTIONS = {
    ("paper", "fig4"): "fig4_line.yaml#multirate_paper",
    ("tuned", "fig4"): "fig4_line.yaml#multirate",
    ("paper", "fig5"): "fig5_star.yaml#multirate_paper_high_speed",
    ("tuned", "fig5"): "fig5_star.yaml#multirate_high_speed",
    ("paper", "fig7"): "multirate_paper_1N",
    ("tuned", "fig7"): "multirate_1N",
}
OBSERVATIONS = ("fig3c", "fig7c_1kHz", "fig7c_8kHz")
OBSERVATION_WORDS = {
    "fig3c": "Fig 3c: CT halves every joint's error against IJC",
    "fig7c_1kHz": "Fig 7c: the paper's conventional OSC cannot hold 1 N at 1 kHz",
    "fig7c_8kHz": "… nor at 8 kHz",
}


def ReadRows(folder: Path) -> list[dict]:
    """The rows of a sweep folder's results.jsonl (a last line cut short is skipped)."""
    rows = []
    for line in (Path(folder) / "results.jsonl").read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return rows


def _Metric(row: Mapping | None, key: str):
    if row is None:
        return None
    return (row.get("metrics") or {}).get(key)


def WorstJointRatio(ijc: Mapping, ct: Mapping, block: str) -> float | None:
    """min over joints of IJC / CT per-joint RMS in the metric block (None if absent)."""
    a = _Metric(ijc, f"{block}.per_joint_rms") or []
    b = _Metric(ct, f"{block}.per_joint_rms") or []
    if len(a) != len(b) or not a:
        return None
    return min(float(x) / float(y) if y else math.inf for x, y in zip(a, b))


def Fig3cHolds(ijc: Mapping | None, ct: Mapping | None,
               block: str = "joint_error_encoder_mrad") -> tuple[bool | None, float | None,
                                                                float | None]:
    """(holds, worst joint's IJC / CT RMS, the all-joints ratio) for one truth, in `block`
    (the encoders' view: the paper's measure); holds None when a run is missing."""
    if ijc is None or ct is None:
        return None, None, None
    total_a, total_b = (_Finite(_Metric(r, f"{block}.rms")) for r in (ijc, ct))
    total = total_a / total_b if total_a is not None and total_b else None
    worst = WorstJointRatio(ijc, ct, block)
    if ijc["status"] != "ok" or ct["status"] != "ok" or worst is None:
        return False, worst, total
    return bool(worst >= FIG3C_MIN_JOINT_RATIO), worst, total


def CannotHold1N(row: Mapping | None) -> tuple[bool | None, float | None]:
    """(the conventional OSC cannot hold 1 N, its peak-to-peak): p-p above the claim's bound,
    contact lost, or the run stopped."""
    if row is None:
        return None, None
    p2p = _Finite(_Metric(row, "force_error_N.peak_to_peak"))
    loss = _Finite(_Metric(row, "force_error_N.contact_loss_fraction"))
    fails = (row["status"] != "ok" or (p2p is not None and p2p > FIG7_1N_MIN_CONVENTIONAL_P2P)
             or (loss is not None and loss > 0.0))
    return bool(fails), p2p


def Analyse(rows: Iterable[Mapping]) -> list[dict]:
    """One record per swept truth (drive, friction, wall): the observations, whether the
    truth is consistent, and the predictions' metrics."""
    rows = list(rows)
    by: dict = {}
    for r in rows:
        c = r["columns"]
        by[(c[DRIVE], c[FRICTION], c[WALL], r["scenario"])] = r
    walls = sorted({r["columns"][WALL] for r in rows if r["scenario"] == CONV_1K})
    points = sorted({(r["columns"][DRIVE], r["columns"][FRICTION]) for r in rows})
    first_wall = min(r["columns"][WALL] for r in rows) if rows else None
    out = []
    for drive, friction in points:
        for wall in walls:
            def Row(label, free_space=False):
                return by.get((drive, friction, first_wall if free_space else wall, label))

            ijc, ct = Row(IJC, True), Row(CT, True)
            fig3c, worst, total = Fig3cHolds(ijc, ct)
            link = WorstJointRatio(ijc, ct, "joint_error_mrad") if ijc and ct else None
            c1, p2p_1 = CannotHold1N(Row(CONV_1K))
            c8, p2p_8 = CannotHold1N(Row(CONV_8K))
            rec = {"drive": drive, "friction": friction, "wall": wall,
                   "fig3c": fig3c, "fig3c_worst_joint_ratio": worst, "fig3c_ratio": total,
                   "fig3c_link_worst_joint_ratio": link,
                   "fig7c_1kHz": c1, "fig7c_1kHz_p2p": p2p_1,
                   "fig7c_8kHz": c8, "fig7c_8kHz_p2p": p2p_8}
            known = [rec[o] for o in OBSERVATIONS]
            rec["consistent"] = None if None in known else all(known)
            for (variant, fig), label in PREDICTIONS.items():
                r = Row(label, free_space=fig != "fig7")
                rec[f"{variant}_{fig}_status"] = r["status"] if r else None
                keys = (("force_error_N.std", "std"), ("force_error_N.peak_to_peak", "p2p"),
                        ("force_error_N.contact_loss_fraction", "loss"),
                        ("force_error_N.rms_from_contact", "rms_from_contact")) \
                    if fig == "fig7" else (
                        ("position_error_mm.rms", "rms"), ("position_error_mm.max", "max"),
                        ("position_error_encoder_mm.rms", "encoder_rms"),
                        ("position_error_encoder_mm.max", "encoder_max"))
                for key, name in keys:
                    rec[f"{variant}_{fig}_{name}"] = _Finite(_Metric(r, key))
            out.append(rec)
    return out


def _Fraction(records: list[dict], key: str) -> tuple[int, int]:
    known = [r[key] for r in records if r[key] is not None]
    return sum(1 for x in known if x), len(known)


def Marginals(records: list[dict]) -> list[tuple[str, float, dict]]:
    """(parameter, level, {observation or "consistent": (holds, of)}) for each level of each
    swept parameter: which parameter decides which observation."""
    out = []
    for param in ("drive", "friction", "wall"):
        for level in sorted({r[param] for r in records}):
            sub = [r for r in records if r[param] == level]
            out.append((param, level, {k: _Fraction(sub, k)
                                       for k in (*OBSERVATIONS, "consistent")}))
    return out


def _Stats(values: list[float]) -> str:
    v = [x for x in values if x is not None]
    if not v:
        return "—"
    return f"{np.median(v):.3g} ({min(v):.3g}–{max(v):.3g})"


PREDICTION_ROWS = (
    ("fig4", "rms", "Fig 4 true-tip RMS [mm]"),
    ("fig4", "max", "Fig 4 true-tip max [mm]"),
    ("fig4", "encoder_rms", "Fig 4 RMS as the encoders see it [mm]"),
    ("fig4", "encoder_max", "Fig 4 max as the encoders see it [mm]"),
    ("fig5", "max", "Fig 5 high speed, true-tip max [mm]"),
    ("fig5", "encoder_max", "Fig 5 high speed, max as the encoders see it [mm]"),
    ("fig7", "std", "Fig 7 1 N force std [N]"),
    ("fig7", "p2p", "Fig 7 1 N force peak-to-peak [N]"),
    ("fig7", "rms_from_contact", "Fig 7 1 N tracking RMS from contact [N]"),
    ("fig7", "loss", "Fig 7 1 N contact loss [share of the window]"),
)


def PredictionTable(records: list[dict]) -> str:
    """Median (range) of each prediction over the consistent truths and over all, for the
    paper's multi-rate OSC and the tuned one, and how many runs did not end ok."""
    consistent = [r for r in records if r["consistent"]]
    head = ("| metric | paper's design, consistent truths | tuned, consistent truths | "
            "paper's design, all truths | tuned, all truths |")
    lines = [head, "|---|---|---|---|---|"]
    for fig, name, words in PREDICTION_ROWS:
        cells = [_Stats([r[f"{v}_{fig}_{name}"] for r in sub])
                 for sub in (consistent, records) for v in ("paper", "tuned")]
        lines.append(f"| {words} | {cells[0]} | {cells[1]} | {cells[2]} | {cells[3]} |")
    for fig in ("fig4", "fig5", "fig7"):
        cells = []
        for sub in (consistent, records):
            for v in ("paper", "tuned"):
                st = [r[f"{v}_{fig}_status"] for r in sub if r[f"{v}_{fig}_status"]]
                bad = sorted({s for s in st if s != "ok"})
                cells.append(f"{sum(s != 'ok' for s in st)} of {len(st)}"
                             + (f" ({', '.join(bad)})" if bad else ""))
        lines.append(f"| {fig.replace('fig', 'Fig ')} runs not ok | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def TruthTable(records: list[dict]) -> str:
    """Every truth: its observations (✓ holds, ✗ not, ? missing) and the measured values."""
    def Mark(x):
        return "?" if x is None else ("✓" if x else "✗")

    def Num(x, fmt="{:.3g}"):
        return "—" if x is None else fmt.format(x)

    lines = ["| drive × | friction × | wall [N/m] | Fig 3c worst-joint IJC/CT, encoders (all; "
             "link side) | Fig 7c 1 kHz p-p [N] | Fig 7c 8 kHz p-p [N] | consistent |",
             "|---|---|---|---|---|---|---|"]
    for r in records:
        lines.append(
            f"| {r['drive']:g} | {r['friction']:g} | {r['wall']:.0e} | "
            f"{Mark(r['fig3c'])} {Num(r['fig3c_worst_joint_ratio'])} "
            f"({Num(r['fig3c_ratio'])}; {Num(r['fig3c_link_worst_joint_ratio'])}) | "
            f"{Mark(r['fig7c_1kHz'])} {Num(r['fig7c_1kHz_p2p'])} | "
            f"{Mark(r['fig7c_8kHz'])} {Num(r['fig7c_8kHz_p2p'])} | "
            f"**{Mark(r['consistent'])}** |")
    return "\n".join(lines)


def ConsistencyMarkdown(records: list[dict], images: Mapping[str, str] | None = None) -> str:
    """The section's tables (the reading is written by hand around them)."""
    n_ok, n = _Fraction(records, "consistent")
    parts = [f"{n_ok} of {n} swept truths reproduce all three baseline observations "
             f"({', '.join(OBSERVATION_WORDS[o] for o in OBSERVATIONS)}); the bounds are the "
             f"claims' (Fig 3c: every joint's IJC / CT RMS as the encoders see it ≥ "
             f"{FIG3C_MIN_JOINT_RATIO:g}, the "
             f"all-joints ratio's bound is {FIG3C_MIN_RATIO:g}; Fig 7c: peak-to-peak > "
             f"{FIG7_1N_MIN_CONVENTIONAL_P2P:g} N, contact lost or the run stopped).", ""]
    for o in OBSERVATIONS:
        k, m = _Fraction(records, o)
        parts.append(f"- {OBSERVATION_WORDS[o]}: {k} of {m}")
    parts += ["", "Which parameter decides each (share of the truths at each level where the "
              "observation holds):", "",
              "| parameter | level | Fig 3c | Fig 7c 1 kHz | Fig 7c 8 kHz | all three |",
              "|---|---|---|---|---|---|"]
    for param, level, fr in Marginals(records):
        cells = " | ".join(f"{a}/{b}" for a, b in (fr[o] for o in (*OBSERVATIONS, "consistent")))
        parts.append(f"| {param} | {level:g} | {cells} |")
    parts += ["", "The multi-rate OSC's predicted precision (median, range):", "",
              PredictionTable(records), "", "Every truth:", "", TruthTable(records)]
    for caption, path in (images or {}).items():
        parts += ["", f"![{caption}]({path})"]
    return "\n".join(parts) + "\n"


def _Plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _Map(ax, records, value_key, holds_key, title, wall=None, log=True):
    """A heatmap of `value_key` over drive × friction (at `wall`, or any wall), ✓ where
    `holds_key` holds."""
    sub = [r for r in records if wall is None or r["wall"] == wall]
    drives = sorted({r["drive"] for r in sub})
    frictions = sorted({r["friction"] for r in sub})
    grid = np.full((len(frictions), len(drives)), np.nan)
    marks = {}
    for r in sub:
        i, j = frictions.index(r["friction"]), drives.index(r["drive"])
        v = r[value_key]
        if v is not None:
            grid[i, j] = math.log10(max(v, 1e-6)) if log else v
        marks[(i, j)] = r[holds_key]
    finite = grid[np.isfinite(grid)]
    lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=lo,
                   vmax=hi if hi > lo else lo + 1.0)
    for (i, j), h in marks.items():
        v = grid[i, j]
        text = "?" if h is None else ("✓" if h else "✗")
        bright = np.isfinite(v) and (v - lo) / max(hi - lo, 1e-12) > 0.6
        if np.isfinite(v):
            text += f"\n{10 ** v if log else v:.2g}"
        ax.text(j, i, text, ha="center", va="center", fontsize=8,
                color="k" if bright else "w", fontweight="bold" if h else "normal")
    ax.set_xticks(range(len(drives)), [f"{d:g}" for d in drives])
    ax.set_yticks(range(len(frictions)), [f"{f:g}" for f in frictions])
    ax.set_xlabel("drive stiffness × catalogue")
    ax.set_ylabel("friction ×")
    ax.set_title(title, fontsize=8)
    return im


def PlotConsistencyMap(path: Path, records: list[dict]) -> None:
    """Where each baseline observation holds over drive stiffness × friction, per wall."""
    plt = _Plt()
    walls = sorted({r["wall"] for r in records})
    fig, axes = plt.subplots(2, 1 + len(walls), figsize=(4.2 * (1 + len(walls)), 7.5))
    _Map(axes[0, 0], records, "fig3c_worst_joint_ratio", "fig3c",
         f"Fig 3c: worst joint's IJC / CT RMS, encoders\n(✓ ≥ {FIG3C_MIN_JOINT_RATIO:g}; no wall)",
         walls[0])
    for k, w in enumerate(walls):
        _Map(axes[0, k + 1], records, "fig7c_1kHz_p2p", "fig7c_1kHz",
             f"Fig 7c, eq 16 at 1 kHz, 1 N: p-p [N]\n(✓ cannot hold 1 N), wall {w:.0e} N/m", w)
        _Map(axes[1, k + 1], records, "fig7c_8kHz_p2p", "fig7c_8kHz",
             f"Fig 7c, eq 16 at 8 kHz, 1 N: p-p [N]\n(✓ cannot hold 1 N), wall {w:.0e} N/m", w)
    counts = {}
    for r in records:
        counts.setdefault((r["drive"], r["friction"]), []).append(r["consistent"])
    summary = [{"drive": d, "friction": f, "wall": None,
                "n": float(sum(bool(x) for x in v)), "all": all(v) if None not in v else None}
               for (d, f), v in counts.items()]
    _Map(axes[1, 0], summary, "n", "all",
         f"all three hold: at how many of the {len(walls)} walls\n(✓ at every wall)", None,
         log=False)
    fig.suptitle("The truth against the real arm: the paper's baseline observations over "
                 "the swept truths (colour: log10 of the value, except the count)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def PlotPredictions(path: Path, records: list[dict]) -> None:
    """The multi-rate OSC's predictions, paper's design vs tuned: every truth (grey) and the
    consistent ones (colour)."""
    plt = _Plt()
    panels = (("fig4", "rms", "Fig 4 true-tip RMS [mm]"),
              ("fig4", "encoder_rms", "Fig 4 RMS, encoders [mm]"),
              ("fig5", "max", "Fig 5 high speed true-tip max [mm]"),
              ("fig7", "std", "Fig 7 1 N force std [N]"),
              ("fig7", "rms_from_contact", "Fig 7 1 N RMS from contact [N]"))
    fig, axes = plt.subplots(1, len(panels), figsize=(3.3 * len(panels), 3.6))
    rng = np.random.default_rng(0)
    for ax, (fig_key, name, title) in zip(axes, panels):
        for x, variant in enumerate(("paper", "tuned")):
            for r in records:
                v = r[f"{variant}_{fig_key}_{name}"]
                if v is None:
                    continue
                ok = r[f"{variant}_{fig_key}_status"] == "ok"
                ax.scatter(x + rng.uniform(-0.15, 0.15), v, s=14 if r["consistent"] else 8,
                           marker="o" if ok else "x",
                           color=f"C{x}" if r["consistent"] else "0.7",
                           zorder=3 if r["consistent"] else 2)
        ax.set_xticks([0, 1], ["paper's", "tuned"])
        ax.set_yscale("log")
        ax.set_title(title, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("colour: truths consistent with the real arm; grey: the others; "
                       "× not ok", fontsize=7)
    fig.suptitle("The multi-rate OSC's predicted precision on the swept truths", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


MAP_PNG = "consistency_map.png"
PREDICTIONS_PNG = "consistency_predictions.png"


def WriteConsistency(folder: Path) -> tuple[list[dict], Path]:
    """consistency.json, consistency.md and the two figures in the sweep `folder`."""
    folder = Path(folder)
    records = Analyse(ReadRows(folder))
    PlotConsistencyMap(folder / MAP_PNG, records)
    PlotPredictions(folder / PREDICTIONS_PNG, records)
    (folder / "consistency.json").write_text(json.dumps(records, indent=1))
    md = folder / "consistency.md"
    md.write_text(ConsistencyMarkdown(records, {"consistency map": MAP_PNG,
                                                "predictions": PREDICTIONS_PNG}))
    return records, md
