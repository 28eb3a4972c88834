"""The tuning's report (`report.md`), its convergence plot (`tuning_convergence.png`: best so
far against trials, every controller; `tuning_convergence_pareto.png`: the fronts'
hypervolume) and, for two-objective studies, both controllers' Pareto fronts on one figure
(`pareto.png`)."""

from __future__ import annotations

import math
from pathlib import Path


def _F(x, fmt="{:.4g}") -> str:
    if x is None:
        return "—"
    return "∞" if isinstance(x, float) and not math.isfinite(x) else fmt.format(x)


def _Param(v) -> str:
    return v if isinstance(v, str) else f"{v:.4g}"


def WriteTuningReport(records: list[dict], spec, out_dir: Path) -> list[str]:
    o, c, s = spec.objective, spec.constraints, spec.search
    what = (f"two values: the {o.percentile:g}th percentiles over the truths of "
            f"{o.position_metric} and of {o.force_metric}; the shipped point is the front's "
            f"lowest first value with the second ≤ {o.pareto_force_bound:g}" if s.pareto else
            f"value = the {o.percentile:g}th percentile over the truths of J = "
            f"{o.position_metric}/{o.position_scale:g} + {o.force_metric}/{o.force_scale:g}")
    L = ["# Robust tuning (Optuna)", "",
         f"One study per controller, {s.sampler} sampler, "
         f"{'no pruner' if s.pareto else s.pruner + ' pruner'}, budget {s.candidates} trials, "
         f"{spec.truths.samples} truths; {what}. Constraints: no stop, no contact loss, ≤ "
         f"{100 * c.max_saturated_fraction:g} % saturated, torque-rate RMS ≤ "
         f"{c.max_torque_rate_rms:g} N·m/s. Stopping rule: the best improved < "
         f"{100 * s.improvement:g} % over the last third of the trials (from {s.min_trials}).",
         "", "| controller | trials run | pruned | infeasible | failed | runs | wall [min] | "
         "imported | stopped by | chosen trial | its value(s) | hand design's value(s) |",
         "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        hand = r["hand_design"]
        L.append(f"| {r['name']} | {r['trials_run']} | {r['pruned']} | {r['infeasible']} | "
                 f"{r['failed']} | {r['runs']} | {r['wall_s'] / 60:.1f} | "
                 f"{r.get('imported', 0)} | {r['stopped_by']} | "
                 f"{_F(r['winner'], '{}')}"
                 + (" (imported)" if r["winner"] is not None and str(
                     r["trials"][r["winner"]].get("source") or "").startswith("imported")
                    else "") + " | "
                 + (", ".join(_F(v) for v in r["winner_values"]) if r["winner_values"]
                    else "—") + " | "
                 + (", ".join(_F(v) for v in hand["values"]) + ("" if hand["usable"] else
                                                                " (not usable)")
                    if hand and hand["values"] else "—") + " |")
    for r in records:
        if r.get("imported_from"):
            L.append(f"{r['name']}: imported the finished trials of "
                     + ", ".join(f"`{k}`" for k in r["imported_from"])
                     + " (same truths, objective, constraints and search space; not counted "
                     "in its trials run, one step of its convergence curve).")
    L.append("")
    files = ["report.md"]
    for r in records:
        L += [f"## {r['name']} ({', '.join(r['scenarios'])})", ""]
        if r["winner_parameters"]:
            L += ["| parameter | chosen |", "|---|---|"]
            L += [f"| {k} | {_Param(v)} |" for k, v in r["winner_parameters"].items()]
            L.append("")
        else:
            L += ["No trial was feasible on every truth: nothing chosen.", ""]
        if r["front"]:
            L += ["Front (feasible, every truth):", "", "| trial | values |", "|---|---|"]
            L += [f"| {t['number']} | {', '.join(_F(v) for v in t['values'])} |"
                  for t in r["front"]]
            L.append("")
    L += _FrontsCompared(records)
    name = "tuning_convergence_pareto.png" if s.pareto else "tuning_convergence.png"
    if ConvergencePlot(records, out_dir / name):
        L += [f"![convergence]({name})", ""]
        files.append(name)
    if any(r["front"] is not None for r in records) and ParetoPlot(records, spec,
                                                                   out_dir / "pareto.png"):
        L += ["![Pareto fronts](pareto.png)", ""]
        files.append("pareto.png")
    (out_dir / "report.md").write_text("\n".join(L) + "\n")
    return files


def _FrontsCompared(records: list[dict]) -> list[str]:
    """With two controllers' fronts: `CompareFronts` of the first against the second."""
    from pa10_drake.tuning.tuning_search import CompareFronts

    fronts = [r for r in records if r.get("front")]
    if len(fronts) != 2 or any(len(t["values"]) != 2 for r in fronts for t in r["front"]):
        return []
    ra, rb = fronts
    c = CompareFronts([t["values"] for t in ra["front"]], [t["values"] for t in rb["front"]])
    a, b = ra["name"], rb["name"]
    L = [f"## The fronts compared ({a} = a, {b} = b)", "",
         f"- {c['b_dominated_by_a']} of {b}'s {c['n_b']} front points are dominated by a point "
         f"of {a}'s; {c['a_dominated_by_b']} of {a}'s {c['n_a']} by one of {b}'s.",
         f"- Hypervolume up to ({_F(c['reference'][0])}, {_F(c['reference'][1])}): {a} "
         f"{_F(c['hypervolume_a'])}, {b} {_F(c['hypervolume_b'])}.", "",
         f"| force p90 bound | {a}: lowest position p90 | {b}: lowest position p90 | "
         f"{b} / {a} |", "|---|---|---|---|"]
    L += [f"| {_F(x['force'])} | {_F(x['a'])} | {_F(x['b'])} | {_F(x['ratio'], '{:.3g}')} |"
          for x in c["attainment"]]
    return L + [""]


def _Pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def ConvergencePlot(records: list[dict], path: Path) -> bool:
    """Best so far (or the front's hypervolume) against finished trials, per controller."""
    curves = [(r["name"], r["mode"], r["best_curve"]) for r in records if r["best_curve"]]
    if not curves:
        return False
    plt = _Pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for name, mode, curve in curves:
        y = [v if v is not None and math.isfinite(v) else float("nan") for v in curve]
        ax.step(range(1, len(y) + 1), y, where="post", label=name)
    pareto = curves[0][1] == "pareto"
    ax.set_xlabel("finished trials (complete + pruned)")
    ax.set_ylabel("front hypervolume (higher is better)" if pareto else
                  "best feasible value (lower is better)")
    if not pareto:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def ParetoPlot(records: list[dict], spec, path: Path) -> bool:
    """Both controllers' feasible trials and fronts (position p90 against force p90), the
    chosen points ringed, the force bound of the selection rule dashed."""
    plt = _Pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for r, color in zip(records, ("tab:blue", "tab:orange", "tab:green", "tab:red")):
        if r["front"] is None:
            continue
        usable = [t for t in r["trials"] if t["usable"]]
        if usable:
            ax.scatter([t["values"][0] for t in usable], [t["values"][1] for t in usable],
                       s=10, color=color, alpha=0.3)
        front = r["front"]
        if front:
            ax.step([t["values"][0] for t in front], [t["values"][1] for t in front],
                    where="post", color=color, marker="o", ms=4, label=f"{r['name']} front")
        if r["winner_values"]:
            ax.scatter([r["winner_values"][0]], [r["winner_values"][1]], s=90,
                       facecolors="none", edgecolors=color, linewidths=1.5)
    o = spec.objective
    ax.axhline(o.pareto_force_bound, color="gray", ls="--", lw=0.8,
               label=f"selection: force p90 ≤ {o.pareto_force_bound:g}")
    ax.set_xlabel(f"p{o.percentile:g} over truths: {o.position_metric} (Fig 4)")
    ax.set_ylabel(f"p{o.percentile:g} over truths: {o.force_metric} (Fig 7 1 N)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True
