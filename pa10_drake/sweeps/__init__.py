"""Parameter sweeps on Dask: a spec (grid, derived fields, Monte-Carlo draws) → a plan of
cells → runs of `simulation.runner.Run` in workers → results, plots and a report.

    sweep_spec.py     the typed spec (`diagrams/sweeps/*.yaml`)
    sweep_plan.py     the plan: scenarios, fields, seeded draws, cells, overrides
    sweep_runner.py   RunSweep: the cells on a Dask cluster, resumable
    sweep_results.py  results.jsonl / results.csv / sweep.json, read back on --resume
    sweep_plots.py    stability maps and Monte-Carlo distributions
    sweep_report.py   report.md
"""
