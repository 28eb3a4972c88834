"""The tuning's report (`report.md`) and objective maps (`objective_<controller>.png`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def _F(x, fmt="{:.3g}") -> str:
    if x is None:
        return "∞"  # JSON null: an infinite (infeasible) score
    return "∞" if isinstance(x, float) and not math.isfinite(x) else fmt.format(x)


def _Param(v) -> str:
    return v if isinstance(v, str) else f"{v:.4g}"


def WriteTuningReport(records: list[dict], spec, out_dir: Path) -> list[str]:
    o, c, s = spec.objective, spec.constraints, spec.search
    L = ["# Robust tuning", "",
         f"Objective per truth J = {o.position_metric}/{o.position_scale:g} + "
         f"{o.force_metric}/{o.force_scale:g}; score = its {o.percentile:g}th percentile over "
         f"the truths; infeasible (score ∞) if any run stopped, lost contact, saturated a "
         f"torque in > {100 * c.max_saturated_fraction:g} % of samples or had a torque-rate RMS "
         f"> {c.max_torque_rate_rms:g} N·m/s. Stage 1: {s.candidates} Latin-hypercube "
         f"candidates{' + the scenario values' if s.include_scenario_values else ''} × "
         f"{s.stage1_truths} truths; stage 2: the {s.finalists} best × all "
         f"{spec.truths.samples} truths.", ""]
    files = ["report.md"]
    for rec in records:
        w = rec["winner_score"]
        L += [f"## {rec['name']} ({', '.join(rec['scenarios'])})", "",
              f"{rec['runs']} runs in {rec['wall_s'] / 60:.1f} min. Winner: candidate "
              f"{rec['winner']} — score {_F(w['score'])}, median J {_F(w['median'])}, "
              f"{'feasible' if w['feasible'] else 'infeasible'} on {w['truths']} truths.", "",
              "| parameter | value |", "|---|---|"]
        L += [f"| {k} | {_Param(v)} |" for k, v in rec["winner_parameters"].items()]
        L += ["", "Finalists (stage 2, all truths):", "",
              "| candidate | score | median J | feasible | parameters |", "|---|---|---|---|---|"]
        for i in rec["finalists"]:
            cand = rec["candidates"][i]
            st = cand["stage2"]
            L.append(f"| {i} | {_F(st['score'])} | {_F(st['median'])} | {st['feasible']} | "
                     + ", ".join(f"{k} {_Param(v)}" for k, v in cand["parameters"].items())
                     + " |")
        infeasible = sum(not cand["stage1"]["feasible"] for cand in rec["candidates"])
        L += ["", f"Stage 1: {infeasible} of {len(rec['candidates'])} candidates infeasible "
              f"on the first {s.stage1_truths} truths.", ""]
        name = f"objective_{rec['name']}.png"
        if ObjectiveMap(rec, out_dir / name):
            L += [f"![objective map]({name})", ""]
            files.append(name)
    (out_dir / "report.md").write_text("\n".join(L) + "\n")
    return files


def ObjectiveMap(rec: dict, path: Path) -> bool:
    """Stage-1 score against each numeric parameter (log axes where the search was log);
    infeasible candidates as × at the top."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cands = [c for c in rec["candidates"] if "scenario" not in c["parameters"]]
    if not cands:
        return False
    names = [k for k, v in cands[0]["parameters"].items() if not isinstance(v, str)]
    if not names:
        return False
    scores = np.array([np.inf if c["stage1"]["score"] is None else c["stage1"]["score"]
                       for c in cands], dtype=float)
    finite = scores[np.isfinite(scores)]
    top = (finite.max() * 1.3) if finite.size else 1.0
    cols = min(4, len(names))
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    for ax, n in zip(axes.flat, names):
        x = np.array([c["parameters"][n] for c in cands])
        ok = np.isfinite(scores)
        ax.scatter(x[ok], scores[ok], s=14, c="tab:blue")
        ax.scatter(x[~ok], np.full((~ok).sum(), top), marker="x", s=14, c="tab:red")
        if x.min() > 0 and x.max() / x.min() > 8:
            ax.set_xscale("log")
        ax.set_xlabel(n, fontsize=8)
        ax.set_ylabel("stage-1 score", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle(f"{rec['name']}: p90 objective per candidate (× infeasible)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return True
