"""Fuzzing the scenario loader: mutated real scenario files never raise anything but the
project's ConfigError (a one-line, named error), whatever the mutation.

Hypothesis takes a real scenario file of `diagrams/` (its blocks, `inherit` lists and
scenarios, as written) and applies a few mutations anywhere in the tree: deleted keys, junk
keys, nulls, wrong types (strings, lists, mappings, booleans, tags), extreme and non-finite
numbers, wrong list lengths. The loader may
accept the result (a valid scenario) or refuse it with ConfigError; any other exception is a
bug (it would reach the user as a traceback).
"""

import math
import re
import tempfile
from pathlib import Path  # noqa: I001

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario import LoadScenario
from pa10_drake.scenario.scenario_files import DumpYaml, ReadScenarioFile, TaggedMapping

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"
CASES = 2000
FUZZ_DIR = Path(tempfile.mkdtemp(prefix="pa10_fuzz_"))


BASES = [(path.name, ReadScenarioFile(path)) for path in sorted(DIAGRAMS.glob("*.yaml"))]


def _Paths(data, prefix=()):
    """Every key path into the data (mappings and list entries)."""
    out = [prefix] if prefix else []
    if isinstance(data, dict):
        for k, v in data.items():
            out += _Paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _Paths(v, prefix + (i,))
    return out


JUNK = st.one_of(
    st.none(), st.booleans(), st.text(max_size=8),
    st.integers(min_value=-10**12, max_value=10**12),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -0.0, 1e-308,
                     5e-324, 1e30, -1.0]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=9),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
    st.just(TaggedMapping("!Nope", {})), st.just(TaggedMapping("!Osc", {"period": -1.0})),
)


def _Mutate(data, path, op, value):
    node = data
    for p in path[:-1]:
        node = node[p]
    last = path[-1]
    if op == "delete":
        if isinstance(node, dict):
            del node[last]
        else:
            del node[last]
    elif op == "replace":
        node[last] = value
    elif op == "junk_key" and isinstance(node, dict):
        node[f"junk_{abs(hash(str(value))) % 1000}"] = value
    elif op == "extend" and isinstance(node[last], list):
        node[last] = node[last] + [value]


@settings(max_examples=CASES, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(st.data())
def test_only_config_errors_escape_the_loader(data):
    import copy

    file_name, original = data.draw(st.sampled_from(BASES), label="file")
    names = [k for k in original if not k.startswith("_")]
    name = data.draw(st.sampled_from(names), label="scenario")
    scenario = copy.deepcopy(original)
    for _ in range(data.draw(st.integers(min_value=1, max_value=3), label="mutations")):
        paths = _Paths(scenario)
        if not paths:
            break
        path = data.draw(st.sampled_from(paths), label="path")
        op = data.draw(st.sampled_from(["delete", "replace", "replace", "junk_key", "extend"]),
                       label="op")
        # (a copy: st.just hands out the same object every time)
        _Mutate(scenario, path, op, copy.deepcopy(data.draw(JUNK, label="value")))
    target = FUZZ_DIR / file_name  # the same folder as diagrams/ has no fragments: fine
    try:
        text = DumpYaml(scenario)
    except Exception:  # a value PyYAML cannot even write: not a loader case
        return
    target.write_text(text)
    try:
        LoadScenario(filename=target, scenario_name=name)
    except ConfigError as e:
        message = str(e)
        assert "\n" not in message.strip(), message
        assert not re.search(r"\b\w+Config\.", message), message  # no class names
    # Anything else propagates and fails the test with the input Hypothesis found.


def test_the_fuzzer_sees_every_scenario_file():
    assert len(BASES) >= 6 and sum(len(d) for _, d in BASES) >= 30
    with pytest.raises(ConfigError):
        LoadScenario(filename=DIAGRAMS / "fig4_line.yaml", scenario_name="multirate",
                     scenario_text="{robot: {initial_q: .nan}}")
