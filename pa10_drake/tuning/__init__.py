"""Choosing gains: one robust tuning procedure for every controller on the sweeps' runner,
and the Fig 9 device's force-PI grid search.

    tuning_spec.py    the typed spec (`diagrams/tuning/*.yaml`)
    tuning_search.py  RunTuning: an Optuna study per controller over sampled truths
    tuning_report.py  report.md and the objective maps
    device_gains.py   TuneComplianceDevice: the device's force PI by grid search
"""
