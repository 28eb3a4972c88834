"""What one experiment is: the typed `Scenario` that names every part of a run (truth, model,
controller, reference, safety, logging, viewing, hardware), loaded from the scenario files of
`diagrams/` and checked before anything is built.

    scenario.py        Scenario and its sections, LoadScenario, ValidateScenario (the
                       sampled-loop checks), DumpScenario
    scenario_files.py  the file format and how scenarios compose (`inherit:`, overrides)

It sits above every config it aggregates and below everything that builds or runs one.
"""
