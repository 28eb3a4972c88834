"""The levers that were measured and not kept (docs/benchmarks.md, "Levers measured"): the
contact model and its discrete approximation, and the logging period, on the tuning's pair.

Each variant is a `--scenario-text` override of Fig 7 1 N multi-rate (5 s: approach, contact,
1 N regulation) and, for logging, of Fig 4 multi-rate (3 s); `rounds` alternating rounds, the
process CPU time of `simulation.runner.Run` (build included, the same in every variant) and
the metrics the summary computes from the run's log:

    levers: [{"round", "scenario", "variant", "override", "cpu_s", "wall_s", "status",
              "force_error_N" | "position_error_mm", "load_average"}, ...]
"""

from __future__ import annotations

import os
import time

from pa10_drake.benchmarks.common import Load, Options, _Err

DEFAULT = "default (hydroelastic_with_fallback, lagged, log 2 ms)"
VARIANTS = {  # label: scenario override
    DEFAULT: {},
    "point, lagged": {"robot": {"plant": {"contact_model": "point"}}},
    "hydroelastic_with_fallback, similar": {
        "robot": {"plant": {"discrete_contact_approximation": "similar"}}},
    "point, similar": {"robot": {"plant": {"contact_model": "point",
                                           "discrete_contact_approximation": "similar"}}},
    "log 20 ms": {"logging": {"period": 0.02}},
}
# (file stem, scenario, full-run duration [s], the variants it runs)
JOBS = (("fig7_force", "multirate_1N", 5.0, tuple(VARIANTS)),
        ("fig4_line", "multirate", 3.0, (DEFAULT, "log 20 ms")))


def Levers(opts: Options, log) -> list[dict]:
    from pa10_drake.simulation.runner import Run

    rows = []
    Run(scenario=Load("fig4_line", "multirate"), duration=0.01)  # numba's cache, untimed
    for r in range(opts.lever_rounds):
        for stem, name, duration, variants in JOBS:
            for label in variants:
                row = {"round": r, "scenario": f"{stem}/{name}", "variant": label,
                       "override": VARIANTS[label]}
                try:
                    scenario = Load(stem, name, VARIANTS[label] or None)
                    d = min(duration, opts.lever_cap)
                    c0, w0 = time.process_time(), time.perf_counter()
                    summary = Run(scenario=scenario, duration=d).summary
                    row.update(duration_s=d, cpu_s=time.process_time() - c0,
                               wall_s=time.perf_counter() - w0, status=summary.get("status"))
                    for key in ("force_error_N", "position_error_mm"):
                        if isinstance(summary.get(key), dict):
                            row[key] = summary[key]
                except Exception as e:  # one broken variant must not hide the others
                    row["error"] = _Err(e)
                row["load_average"] = list(os.getloadavg())
                log(f"lever {stem}/{name} {label}: CPU {row.get('cpu_s', float('nan')):.2f} s "
                    f"{row.get('error', '')}")
                rows.append(row)
    return rows
