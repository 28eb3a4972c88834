"""How wrong the controllers' friction estimate is, against the truth, over the experiments.

A lab identifies friction once (`identification/friction_identification.py`: cold, at one
pose). The truth's levels then move with what a run does (`truth/friction.py`): they fall as
the drives warm up, W(t), and the Coulomb level rises with the torque the gear transmits,
c_L |τ_L|. In the units the
estimate is written in — the torque the controller must *command* for it, so ÷ k_t (the
torque-constant gain the controllers do not know) — the truth's Coulomb-equivalent level and
viscous coefficient over a run are (mean of the ± levels and of the position ripple):

    F_c,true(t) = [W_c(t) Fc + c_L |τ_L|] / k_t        σ_2,true(t) = W_v(t) σ2 / k_t

with τ_L the gravity torque at the run's start pose plus, for a force experiment, Jᵀ F of
its force target pressed into the wall (J at the start pose: the contact pose is a few cm
away), and t from 0 to the run's duration after `warmup.time_since_power_on`. The error of
the estimate is (F̂c − F_c,true)/F_c,true and (σ̂2 − σ_2,true)/σ_2,true, at the run's start
and end (W is monotonic, so these bound it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pa10_drake.model.identified_model import IdentifiedModel, IdentifiedModelConfig
from pa10_drake.paper.paper_experiments import EXPERIMENTS
from pa10_drake.scenario.scenario import LoadScenario, Scenario
from pa10_drake.truth.friction import CoulombWarmup, MakeFrictionParams, ViscousWarmup

N = 7
REPO = Path(__file__).resolve().parents[2]


def TransmittedLoad(scenario: Scenario, model: IdentifiedModel) -> np.ndarray:
    """|τ_L| at the start pose: gravity, plus Jᵀ F of the force target into the wall [N·m]."""
    q = np.asarray(scenario.robot.initial_q, dtype=float)
    tau = model.Gravity(q).copy()
    task = scenario.task_reference
    if task.force_enabled and task.force_axis < 3 and scenario.robot.wall.enabled:
        from pydrake.math import RollPitchYaw

        # the tool pushes along the wall's x axis (into the wall) with the target force
        normal = RollPitchYaw(scenario.robot.wall.rpy).ToRotationMatrix().matrix()[:, 0]
        J_v = model.TipJacobian(q)[:3]
        tau = tau + J_v.T @ (task.force_target * normal)
    return np.abs(tau)


def TruthLevels(scenario: Scenario, t: float, load: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F_c,true, σ_2,true) at time t of the run (module docstring), commanded units."""
    p = MakeFrictionParams(scenario.robot.friction)
    k_t = np.asarray(scenario.robot.drive.torque_constant_gain, dtype=float)
    if not scenario.robot.friction.enabled:
        return np.zeros(N), np.zeros(N)
    coulomb = (CoulombWarmup(t, p) * p.coulomb + p.load_coefficient * load) / k_t
    viscous = ViscousWarmup(t, p) * p.viscous / k_t
    return coulomb, viscous


def _Error(estimate: np.ndarray, truth: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(truth > 0, (estimate - truth) / truth, np.nan)


def EstimateErrors(experiments=EXPERIMENTS, scenario_text: str = "{}") -> list[dict]:
    """One record per experiment with a PA10 truth: truth levels and errors at start and end."""
    model = IdentifiedModel(IdentifiedModelConfig(exact=True))
    records = []
    for e in experiments:
        if e.name == "compliance_device" or e.figure == "sanity":
            continue
        scenario = LoadScenario(filename=REPO / "diagrams" / f"{e.file}.yaml",
                                scenario_name=e.name, scenario_text=scenario_text)
        estimate = scenario.friction_estimate
        Fc_hat = np.asarray(estimate.coulomb, float) if estimate.enabled else np.zeros(N)
        s2_hat = np.asarray(estimate.viscous, float) if estimate.enabled else np.zeros(N)
        load = TransmittedLoad(scenario, model)
        record = {"experiment": e.key, "figure": e.figure, "load": load,
                  "time_since_power_on": scenario.robot.friction.warmup.time_since_power_on,
                  "duration": scenario.duration}
        for when, t in (("start", 0.0), ("end", scenario.duration)):
            coulomb, viscous = TruthLevels(scenario, t, load)
            record[when] = {"coulomb_true": coulomb, "viscous_true": viscous,
                            "coulomb_error": _Error(Fc_hat, coulomb),
                            "viscous_error": _Error(s2_hat, viscous)}
        record["coulomb_estimate"], record["viscous_estimate"] = Fc_hat, s2_hat
        records.append(record)
    return records


def ErrorTableMarkdown(records: list[dict]) -> str:
    """Per experiment: the Coulomb error per joint in % (its range from the run's start to
    its end, one number when they round alike) and the viscous error's range over the
    joints; a last row with the range over all experiments."""
    def Pct(x):
        return "—" if not np.isfinite(x) else f"{100 * x:+.0f}"

    def Range(a, b):
        a, b = sorted((a, b))
        return Pct(a) if Pct(a) == Pct(b) else f"{Pct(a)}…{Pct(b)}"

    head = "| experiment | τ_L range [N·m] | " + " | ".join(f"F̂c{j + 1}" for j in range(N)) \
        + " | σ̂2 (all joints) |"
    lines = [head, "|" + "---|" * (N + 3)]
    seen = set()
    for r in records:
        # experiments with the same pose, load and duration give the same row
        key = (tuple(np.round(r["load"], 6)), r["duration"])
        if key in seen:
            continue
        seen.add(key)
        cells = [Range(r["start"]["coulomb_error"][j], r["end"]["coulomb_error"][j])
                 for j in range(N)]
        viscous = np.concatenate([r["start"]["viscous_error"], r["end"]["viscous_error"]])
        viscous = viscous[np.isfinite(viscous)]
        lines.append(f"| {r['experiment']} | {r['load'].min():.1f}–{r['load'].max():.1f} | "
                     + " | ".join(cells)
                     + f" | {Range(viscous.min(), viscous.max())} |")
    every = np.array([[r[w]["coulomb_error"] for w in ("start", "end")] for r in records])
    lo, hi = np.nanmin(every, axis=(0, 1)), np.nanmax(every, axis=(0, 1))
    lines.append("| **all** | | " + " | ".join(f"**{Range(a, b)}**" for a, b in zip(lo, hi))
                 + " | |")
    return "\n".join(lines) + "\n"
