"""Every parity test can fail: with each reference path's values moved by 1e-6 (relative and
absolute, `pytest --perturb-reference=1e-6`, tests/parity.py), every test marked `parity`
fails on an assertion, each after running a reference path, and every registered reference
path runs. A parity test that passed so would compare a path with itself (Drake's cache
returning the first evaluation) or with a value computed from it."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import parity
import pytest

TESTS = Path(__file__).resolve().parent
DELTA = 1e-6

pytestmark = pytest.mark.skipif(importlib.util.find_spec("numba") is None,
                                reason="numba not installed: no compiled paths to compare")


@pytest.fixture(scope="module")
def perturbed(tmp_path_factory):
    report = tmp_path_factory.mktemp("parity") / "report.json"
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "parity",
         f"--perturb-reference={DELTA}", f"--parity-report={report}", str(TESTS)],
        cwd=TESTS.parent, capture_output=True, text=True, timeout=600)
    assert report.exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(report.read_text()), proc


def test_every_parity_test_fails_when_the_reference_path_is_perturbed(perturbed):
    data, proc = perturbed
    tests = {k: v for k, v in data["tests"].items() if v["parity"]}
    # at least one parity test per reference path (the selection is not empty)
    assert len(tests) >= len(parity.REFERENCE_PATHS), (len(tests), proc.stdout[-3000:])
    passed = sorted(k for k, v in tests.items() if v["outcome"] != "failed")
    assert not passed, f"{len(passed)} of {len(tests)} parity tests pass under a {DELTA} " \
                       f"perturbation of their reference path: {passed}"
    # ... because two values differed, after the perturbed path ran, not by an error.
    wrong = {k: v["exception"] for k, v in tests.items() if v["exception"] != "AssertionError"}
    assert not wrong, wrong
    unreached = sorted(k for k, v in tests.items() if not v["reached"])
    assert not unreached, unreached
    print(f"{len(tests)} of {len(tests)} parity tests fail under the perturbation")


def test_every_reference_path_is_exercised_by_a_parity_test(perturbed):
    data, _ = perturbed
    assert data["paths"] == [ref.name for ref in parity.REFERENCE_PATHS]
    idle = [name for name in data["paths"] if not data["calls"].get(name)]
    assert not idle, f"reference paths no parity test runs (stale entries?): {idle}"
