"""The suite's pytest hooks: the `parity` marker, the reference-path guard and the
`--perturb-reference` perturbation (`parity.py` says what they are for)."""

import importlib.util
import json

import parity
import pytest


def pytest_addoption(parser):
    group = parser.getgroup("parity", "parity tests (tests/parity.py)")
    group.addoption("--perturb-reference", type=float, default=None, metavar="DELTA",
                    help="move every value a reference path produces by DELTA·(1 + |y|)")
    group.addoption("--parity-report", default=None, metavar="FILE",
                    help="write each test's outcome and the reference paths it ran (JSON)")


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "parity: compares a compiled path with its reference twin (tests/parity.py)")
    parity.Install(config.getoption("--perturb-reference"))
    config._parity_report = {}
    # Without numba the reference paths are the only paths: nothing to guard.
    config._parity_guard = importlib.util.find_spec("numba") is not None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    parity.RECORDER.Reset()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if call.when != "call":
        return
    config = item.config
    marked = item.get_closest_marker("parity") is not None
    reached = sorted(parity.RECORDER.reached)
    if config._parity_guard and reached and not marked and report.passed:
        report.outcome = "failed"
        report.longrepr = (
            f"{item.nodeid} runs the reference path(s) {', '.join(reached)} but is not "
            "marked @pytest.mark.parity: mark it, so that tests/test_parity_can_fail.py "
            "proves its comparison can fail (tests/parity.py)")
    if config.getoption("--parity-report"):
        excinfo = call.excinfo
        config._parity_report[item.nodeid] = {
            "parity": marked,
            "outcome": report.outcome,
            "exception": excinfo.typename if excinfo is not None else None,
            "reached": sorted(parity.RECORDER.all_reached),
        }


def pytest_sessionfinish(session):
    path = session.config.getoption("--parity-report")
    if path:
        with open(path, "w") as f:
            json.dump({"tests": session.config._parity_report,
                       "calls": dict(parity.RECORDER.calls),
                       "paths": [ref.name for ref in parity.REFERENCE_PATHS]}, f, indent=1)
