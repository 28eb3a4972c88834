"""One run of one scenario: the diagram, the simulation in chunks, the safety stop, and the
results written from its logs.

    diagram.py         MakeDiagram: reference → controller → robot (+ loggers, viewing)
    runner.py          Run → Result: simulate, stop cleanly, judge, write summary and logs
    safety.py          SafetyMonitor: stops a run that went wrong, saying what and when
    metrics.py         the summary's error metrics from the logs (pure NumPy)
    plots.py           a run's PNG plots
    results_folder.py  ResultsFolder: one run's folder, locked and written atomically
"""
