"""A sweep's pictures: the stability map of two grid axes and the Monte-Carlo distributions.

- `StabilityMap`: per scenario, a heatmap of one metric over two grid axes (the median over
  the cell's ok runs when other axes or samples share an (x, y) point), with the cells the
  loader refused (×), those that stopped (□, the status written in) and those that lost
  contact (○) marked, and the analytic sampled-loop boundary — the loader's own Jury tests
  (`scenario.CheckSampledLoops`) evaluated on a fine grid of the two axes without simulating,
  other fields at the scenario's values — drawn where it crosses the map.
- `MonteCarloFigure`: per metric, each scenario's values (box + points) and, per compared
  pair (a, b), the paired difference b − a over the cells, with the fraction of cells each
  one wins (`PairWins`: the lower metric wins; a run that finished ok beats one that did
  not).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.patheffects as path_effects  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm, Normalize  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from pa10_drake.sweeps.sweep_plan import (  # noqa: E402
    AppliedValues,
    GridColumn,
    ScenarioRef,
    SweepPlan,
    TypedWithValues,
)

FINE = 90  # points per axis of the analytic boundary's grid
# The boundary: a white dashed line with a black outline, visible on every colour.
_BOUNDARY = {"color": "w", "lw": 1.8, "ls": "--",
             "path_effects": [path_effects.withStroke(linewidth=4.0, foreground="k")]}


def _Finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def Valid(row: dict, metric: str) -> bool:
    """A row with status ok and a finite value of `metric`."""
    return row["status"] == "ok" and _Finite(row["metrics"].get(metric))


def _LogAxis(values) -> bool:
    """A log axis for positive values spanning a factor of 4 or more."""
    v = np.asarray(values, dtype=float)
    return bool(np.all(v > 0) and v.max() / v.min() >= 4.0)


def _Edges(values: np.ndarray, log: bool) -> np.ndarray:
    """Cell edges around sorted values (midpoints; in log space for a log axis)."""
    u = np.log10(values) if log else values.astype(float)
    if len(u) == 1:
        edges = np.array([u[0] - 0.5, u[0] + 0.5]) if log or u[0] == 0 else \
            np.array([u[0] * 0.5, u[0] * 1.5])
    else:
        mid = (u[1:] + u[:-1]) / 2.0
        edges = np.concatenate([[u[0] - (mid[0] - u[0])], mid, [u[-1] + (u[-1] - mid[-1])]])
    return 10.0**edges if log else edges


def MapAxes(plan: SweepPlan):
    """(x axis, y axis, metric) of the stability map, or None without two grid axes."""
    spec = plan.spec
    by_field = {a.field: a for a in spec.grid}
    if spec.map.x and spec.map.y:
        x, y = by_field[spec.map.x], by_field[spec.map.y]
    elif len(spec.grid) >= 2:
        x = by_field[spec.map.x] if spec.map.x else spec.grid[0]
        y = by_field[spec.map.y] if spec.map.y else next(a for a in spec.grid if a is not x)
    else:
        return None
    return x, y, spec.map.metric or spec.metrics[0]


def AnalyticStable(plan: SweepPlan, ref: ScenarioRef, x_axis, y_axis, xs, ys) -> np.ndarray:
    """[len(ys), len(xs)] booleans: do the loader's Jury tests pass at each (x, y)? (the
    scenario's other values; derived fields follow). No simulation."""
    from pa10_drake.scenario.scenario import CheckSampledLoops

    x_col, y_col = GridColumn(x_axis), GridColumn(y_axis)
    stable = np.zeros((len(ys), len(xs)), dtype=bool)
    for j, y in enumerate(ys):
        for i, x in enumerate(xs):
            try:
                values = AppliedValues(plan, ref, {x_col: float(x), y_col: float(y)}, {})
                CheckSampledLoops(TypedWithValues(ref.scenario, values))
                stable[j, i] = True
            except ValueError:  # ConfigError: the sampled loop is unstable
                stable[j, i] = False
    return stable


def _Grid(plan, rows, label, x_axis, y_axis, metric, xu, yu):
    """The per-(x, y) median metric and the marks of one scenario."""
    x_col, y_col = GridColumn(x_axis), GridColumn(y_axis)
    shape = (len(yu), len(xu))
    value = np.full(shape, np.nan)
    refused, stopped, lost = (np.zeros(shape, dtype=bool) for _ in range(3))
    status = np.full(shape, "", dtype=object)
    groups: dict = {}
    for r in rows:
        if r["scenario"] == label:
            key = (r["columns"][y_col], r["columns"][x_col])
            groups.setdefault(key, []).append(r)
    for (y, x), group in groups.items():
        j, i = int(np.searchsorted(yu, y)), int(np.searchsorted(xu, x))
        ok = [r["metrics"][metric] for r in group if Valid(r, metric)]
        if ok:
            value[j, i] = float(np.median(ok))
        refused[j, i] = any(r["status"] == "refused" for r in group)
        bad = [r["status"] for r in group if r["status"] not in ("ok", "refused")]
        stopped[j, i] = bool(bad)
        status[j, i] = max(set(bad), key=bad.count) if bad else \
            ("refused" if refused[j, i] else "")
        lost[j, i] = any(r["status"] == "ok" and _Finite(r.get("contact_loss_fraction"))
                         and r["contact_loss_fraction"] > 0 for r in group)
    return value, refused, stopped, lost, status


def StabilityMap(path: Path, plan: SweepPlan, rows: list[dict]) -> dict | None:
    """Writes the map (module docstring); returns {scenario: whether the analytic boundary
    crosses it}, or None when the spec has fewer than two grid axes."""
    axes = MapAxes(plan)
    if axes is None:
        return None
    x_axis, y_axis, metric = axes
    xu, yu = np.unique(x_axis.values), np.unique(y_axis.values)
    x_log, y_log = _LogAxis(xu), _LogAxis(yu)
    xe, ye = _Edges(xu, x_log), _Edges(yu, y_log)
    grids = {ref.label: _Grid(plan, rows, ref.label, x_axis, y_axis, metric, xu, yu)
             for ref in plan.refs}
    finite = np.concatenate([g[0][np.isfinite(g[0])] for g in grids.values()])
    if finite.size and finite.min() > 0 and finite.max() / finite.min() > 20:
        norm = LogNorm(finite.min(), finite.max())
    else:
        norm = Normalize(*(finite.min(), finite.max()) if finite.size else (0.0, 1.0))
    n = len(plan.refs)
    ncol = min(n, 3)
    nrow = math.ceil(n / ncol)
    fig, axs = plt.subplots(nrow, ncol, figsize=(max(4.6 * ncol + 1.0, 6.4), 4.0 * nrow + 1.0),
                            squeeze=False, layout="constrained")
    fx = np.geomspace(xe[0], xe[-1], FINE) if x_log else np.linspace(xe[0], xe[-1], FINE)
    fy = np.geomspace(ye[0], ye[-1], FINE) if y_log else np.linspace(ye[0], ye[-1], FINE)
    crosses, mesh = {}, None
    cmap = plt.get_cmap("viridis").with_extremes(bad="#dddddd")
    xc, yc = np.meshgrid(xu, yu)
    for k, ref in enumerate(plan.refs):
        ax = axs[k // ncol][k % ncol]
        value, refused, stopped, lost, status = grids[ref.label]
        mesh = ax.pcolormesh(xe, ye, np.ma.masked_invalid(value), cmap=cmap, norm=norm)
        stable = AnalyticStable(plan, ref, x_axis, y_axis, fx, fy)
        crosses[ref.label] = bool(stable.any() and not stable.all())
        if crosses[ref.label]:
            contour = ax.contour(fx, fy, stable.astype(float), levels=[0.5], colors="w",
                                 linewidths=_BOUNDARY["lw"], linestyles="--")
            contour.set_path_effects(_BOUNDARY["path_effects"])
        ax.scatter(xc[refused], yc[refused], marker="x", c="k", s=70, zorder=3)
        ax.scatter(xc[stopped], yc[stopped], marker="s", facecolors="none", edgecolors="r",
                   s=260, linewidths=1.5, zorder=3)
        ax.scatter(xc[lost], yc[lost], marker="o", facecolors="none", edgecolors="m",
                   s=120, linewidths=1.5, zorder=3)
        if value.size <= 64:
            for j in range(len(yu)):
                for i in range(len(xu)):
                    text = f"{value[j, i]:.3g}" if np.isfinite(value[j, i]) else status[j, i]
                    ax.annotate(text.replace("_", " "), (xu[i], yu[j]), xytext=(0, -7),
                                textcoords="offset points", ha="center", va="top",
                                fontsize=6.5, color="k" if np.isfinite(value[j, i]) else "r",
                                bbox={"fc": "w", "alpha": 0.6, "lw": 0, "pad": 0.5})
        ax.set_xscale("log" if x_log else "linear")
        ax.set_yscale("log" if y_log else "linear")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
        ax.set_xlabel(GridColumn(x_axis))
        ax.set_ylabel(GridColumn(y_axis))
        ax.set_title(ref.label, fontsize=10)
    for k in range(n, nrow * ncol):
        axs[k // ncol][k % ncol].set_visible(False)
    fig.colorbar(mesh, ax=axs.ravel().tolist(), label=metric, shrink=0.9)
    handles = [
        Line2D([], [], label="Jury boundary (sampled loop, analytic)", **_BOUNDARY),
        Line2D([], [], marker="x", color="k", ls="", label="refused by the loader"),
        Line2D([], [], marker="s", mfc="none", mec="r", ls="", ms=10, label="stopped (status)"),
        Line2D([], [], marker="o", mfc="none", mec="m", ls="", label="lost contact"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=2 if ncol == 1 else 4,
               fontsize=8)
    fig.suptitle(f"stability map: {metric}", fontsize=11)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return crosses


def WilsonInterval(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a proportion k / n (95 % for the default z): centre
    (k + z²/2) / (n + z²), half-width z √(k(n − k)/n + z²/4) / (n + z²); (NaN, NaN) for
    n = 0. With 32 paired truths and k = 16 it is 0.34–0.66: ±16 points."""
    if n <= 0:
        return float("nan"), float("nan")
    centre = (k + z * z / 2) / (n + z * z)
    half = z * np.sqrt(k * (n - k) / n + z * z / 4) / (n + z * z)
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def PairWins(plan: SweepPlan, rows: list[dict], a: str, b: str, metric: str) -> dict:
    """Paired comparison of scenarios a and b over the cells: `diff` (b − a where both are
    valid), a_wins / b_wins / ties (lower wins; a valid run beats a failed one), neither
    (both failed, or a metric that is not finite though the run was ok) and n (cells with
    both rows)."""
    by_cell: dict = {}
    for r in rows:
        if r["scenario"] in (a, b):
            by_cell.setdefault(r["cell"], {})[r["scenario"]] = r
    out = {"diff": [], "a_wins": 0, "b_wins": 0, "ties": 0, "neither": 0, "n": 0}
    for pair in by_cell.values():
        if a not in pair or b not in pair:
            continue
        out["n"] += 1
        ra, rb = pair[a], pair[b]
        va, vb = Valid(ra, metric), Valid(rb, metric)
        if va and vb:
            d = rb["metrics"][metric] - ra["metrics"][metric]
            out["diff"].append(d)
            out["a_wins" if d > 0 else "b_wins" if d < 0 else "ties"] += 1
        elif va and rb["status"] != "ok":
            out["a_wins"] += 1
        elif vb and ra["status"] != "ok":
            out["b_wins"] += 1
        else:
            out["neither"] += 1
    return out


def _BoxPoints(ax, data: list[np.ndarray], labels: list[str], rng, rotation=15) -> None:
    shown = [d if len(d) else np.array([np.nan]) for d in data]
    ax.boxplot(shown, showfliers=False, widths=0.5)
    for k, d in enumerate(data, 1):
        ax.scatter(k + rng.uniform(-0.15, 0.15, len(d)), d, s=12, alpha=0.7, zorder=3)
    ax.set_xticks(range(1, len(labels) + 1), labels, rotation=rotation, fontsize=7,
                  ha="right" if rotation else "center")


def MonteCarloFigure(path: Path, plan: SweepPlan, rows: list[dict], metric: str) -> bool:
    """Writes one metric's figure (module docstring); False if no run has a value of it."""
    labels = [ref.label for ref in plan.refs]
    data = [np.array([r["metrics"][metric] for r in rows
                      if r["scenario"] == label and Valid(r, metric)]) for label in labels]
    keep = [k for k, d in enumerate(data) if len(d)]
    if not keep:
        return False
    pairs = [(a, b) for a, b in plan.pairs
             if PairWins(plan, rows, a, b, metric)["n"] and len(data[labels.index(a)])
             and len(data[labels.index(b)])]
    rng = np.random.default_rng(0)  # jitter only
    fig, axs = plt.subplots(1, 1 + len(pairs), figsize=(4.4 * (1 + len(pairs)), 4.0),
                            squeeze=False)
    ax = axs[0][0]
    _BoxPoints(ax, [data[k] for k in keep],
               [f"{labels[k]}\n(n={len(data[k])})" for k in keep], rng)
    ax.set_ylabel(metric)
    ax.set_title("per scenario (ok runs)", fontsize=9)
    for p, (a, b) in enumerate(pairs, 1):
        w = PairWins(plan, rows, a, b, metric)
        ax = axs[0][p]
        _BoxPoints(ax, [np.array(w["diff"])], [f"{b}\n− {a}"], rng, rotation=0)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel(f"Δ {metric}")
        ax.set_title(f"{a} wins {w['a_wins'] / w['n']:.0%}\n{b} wins {w['b_wins'] / w['n']:.0%}"
                     f" (n={w['n']} paired)", fontsize=8)
    fig.suptitle(f"Monte-Carlo: {metric} (lower wins)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True
