"""The controllers' rate sweep: the conventional OSC at 0.5–8 kHz, the multi-rate OSC's
outer × inner rates, on the Fig 4 move and Fig 7 1 N."""

from __future__ import annotations

import time
from dataclasses import dataclass

from pa10_drake.benchmarks.common import (
    DEFAULT_PLANT_STEP,
    DEFAULT_SENSOR_PERIOD,
    Load,
    Options,
    _Err,
    _Nan,
)


@dataclass
class SweepCell:
    controller: str  # "osc" | "multirate_osc"
    outer_hz: float
    inner_hz: float | None
    plant_step: float | None = None  # [s] None: min(5e-4, fastest period)
    sensor_period: float | None = None  # [s] None: min(5e-4, fastest period)
    note: str = ""
    paper_gains: bool = False  # conventional OSC with the paper's K_mp = 4000, K_md = 120

    def Fastest(self) -> float:
        return 1.0 / (self.inner_hz if self.inner_hz else self.outer_hz)

    def Overrides(self) -> dict:
        h = self.plant_step or min(DEFAULT_PLANT_STEP, self.Fastest())
        sensor = self.sensor_period or min(DEFAULT_SENSOR_PERIOD, self.Fastest())
        robot = {
            "plant": {"time_step": h},
            "encoders": {"period": sensor},
            "ft_sensor": {"period": sensor},
        }
        if self.controller == "osc":
            controller = {"period": 1.0 / self.outer_hz}
            if self.paper_gains:
                controller["gains"] = {"kp_motion": [4000.0] * 6, "kd_motion": [120.0] * 6}
        else:
            controller = {
                "outer_period": 1.0 / self.outer_hz,
                "inner_period": 1.0 / self.inner_hz,
            }
        return {"robot": robot, "controller": controller}


def SweepCells(quick: bool) -> list[SweepCell]:
    if quick:
        return [
            SweepCell("osc", 1000.0, None),
            SweepCell("osc", 2000.0, None),
            SweepCell("multirate_osc", 500.0, 2000.0),
            SweepCell("multirate_osc", 1000.0, 2000.0),
        ]
    cells = [SweepCell("osc", hz, None) for hz in (500.0, 1000.0, 2000.0, 4000.0, 8000.0)]
    cells += [
        SweepCell("multirate_osc", outer, inner)
        for inner in (2000.0, 4000.0)
        for outer in (250.0, 500.0, 1000.0)
    ]
    cells.append(
        SweepCell(
            "osc",
            8000.0,
            None,
            plant_step=1.25e-4,
            sensor_period=DEFAULT_SENSOR_PERIOD,
            note="control: 8 kHz OSC, sensors at 2 kHz",
        )
    )
    cells.append(
        SweepCell(
            "multirate_osc",
            500.0,
            2000.0,
            plant_step=1.25e-4,
            sensor_period=DEFAULT_SENSOR_PERIOD,
            note="control: the 8 kHz cell's plant step",
        )
    )
    cells += [
        SweepCell("osc", hz, None, paper_gains=True, note="paper gains K_mp 4000, K_md 120")
        for hz in (1000.0, 8000.0)
    ]
    return cells


SWEEP_SCENARIOS = {
    "osc": ("conventional", "conventional_1N"),
    "multirate_osc": ("multirate", "multirate_1N"),
}


def RateSweep(opts: Options, log) -> list[dict]:
    from pa10_drake.simulation.runner import Run

    out = []
    for cell in SweepCells(opts.quick):
        overrides = cell.Overrides()
        row = {
            "controller": cell.controller,
            "outer_hz": cell.outer_hz,
            "inner_hz": cell.inner_hz,
            "plant_step_s": overrides["robot"]["plant"]["time_step"],
            "sensor_period_s": overrides["robot"]["encoders"]["period"],
            "note": cell.note,
            "paper_gains": cell.paper_gains,
            "fig4_position_rms_mm": _Nan(),
            "fig4_position_max_mm": _Nan(),
            "fig7_force_std_N": _Nan(),
            "fig7_contact_loss_fraction": _Nan(),
            "real_time_factor": _Nan(),
        }
        fig4, fig7 = SWEEP_SCENARIOS[cell.controller]
        sim_total, wall_total, cpu_total = 0.0, 0.0, 0.0
        for stem, name, duration, key in (
            ("fig4_line", fig4, opts.sweep_fig4_duration, "fig4"),
            ("fig7_force", fig7, opts.sweep_fig7_duration, "fig7"),
        ):
            try:
                scenario = Load(stem, name, overrides)
                c0 = time.process_time()
                s = Run(scenario=scenario, duration=duration, label=f"{stem}/{name}").summary
                cpu_total += time.process_time() - c0
            except Exception as e:
                row[f"{key}_error"] = _Err(e)
                continue
            row[f"{key}_status"] = s["status"]
            row[f"{key}_duration_s"] = duration
            row[f"{key}_real_time_factor"] = s["real_time_factor"]
            sim_total += s["simulated_s"]
            wall_total += s["wall_s"]
            if key == "fig4":
                pos = s.get("position_error_mm", {})
                row["fig4_position_rms_mm"] = pos.get("rms", _Nan())
                row["fig4_position_max_mm"] = pos.get("max", _Nan())
            else:
                force = s.get("force_error_N", {})
                row["fig7_force_std_N"] = force.get("std", _Nan())
                row["fig7_contact_loss_fraction"] = force.get("contact_loss_fraction", _Nan())
                row["fig7_force_mean_error_N"] = force.get("mean", _Nan())
        if wall_total > 0:
            row["real_time_factor"] = sim_total / wall_total
            # CPU of the whole Run (build and metrics included): a lower bound.
            row["cpu_real_time_factor"] = sim_total / cpu_total
        log(
            f"sweep {cell.controller:13s} {cell.outer_hz:6.0f}/{cell.inner_hz or 0:5.0f} Hz "
            f"h={row['plant_step_s']:.3g}: fig4 rms {row['fig4_position_rms_mm']:.3f} mm, "
            f"fig7 std {row['fig7_force_std_N']:.3f} N, RTF {row['real_time_factor']:.2f}"
        )
        out.append(row)
    return out
