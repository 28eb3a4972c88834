"""Fuzzing the scenario loader: mutated real scenario files never raise anything but the
project's ConfigError (a one-line, named error), whatever the mutation.

The shipped `diagrams/*.yaml` and `diagrams/fragments/` are copied into a temporary folder
with the same layout, so that every `inherit` resolves: all 36 unmutated scenarios load
there (asserted: a fuzz whose cases stop at "inherit: no file" tests nothing). Then a seeded
generator makes `CASES` cases of four kinds:

- **file**: a scenario file mutated in place, beside `fragments/` (its blocks, `inherit`
  lists and scenarios as written);
- **fragment**: a fragment file mutated in place, and a scenario that inherits it loaded;
- **resolved**: the fully resolved scenario (every field of the schema written out, so every
  field's own checks are reached) mutated and loaded from one file;
- **text**: an unmutated scenario with a `--scenario-text` override that puts a junk value at
  a field's path (or nests 40–999 levels deep).

A mutation deletes a key or entry, replaces a value, adds a junk key or appends to a list; the
junk (`JUNK`) holds the numeric edge cases: NaN, ±inf, ±1e308, denormals (5e-324, 1e-310),
±0, huge integers (2^63, 2^64, a 400-digit one), negative seeds, and wrong types, tags,
strings, nesting. The loader may accept a case (a valid scenario) or refuse it with a
ConfigError of one line without class names; anything else is an escape — a traceback for
the user. The test reports its counts (`-s` prints them) and asserts 36 unmutated loads and
0 escapes.
"""

import copy
import math
import random
import re
import shutil
from pathlib import Path

import pytest

from pa10_drake.common.config_check import ConfigError
from pa10_drake.scenario.scenario import LoadScenario, ScenarioData
from pa10_drake.scenario.scenario_files import DumpYaml, ReadScenarioFile, TaggedMapping

DIAGRAMS = Path(__file__).resolve().parents[1] / "diagrams"
CASES = 2000
SEED = 23
UNMUTATED = 36  # the scenarios of diagrams/*.yaml (13 of them the paper's designs, issue 26)

DEEP = {"a": 1}
for _ in range(40):  # deeper than scenario_files.MAX_DEPTH
    DEEP = {"a": DEEP}
JUNK = [
    math.nan, math.inf, -math.inf, 1e308, -1e308, 1.7976931348623157e308,
    5e-324, -5e-324, 1e-310, 2.2250738585072014e-308, 0.0, -0.0, 1e30, -1.0, 1e-9,
    10**400, -(10**400), 2**63, 2**63 - 1, -(2**63) - 1, 2**64, 2**31, -1, 0, 1, 7,
    True, False, None, "", "nan", "1e400", "x" * 10_000, "ünïcödé", "0x10",
    [], [0.0] * 9, [math.nan] * 7, [10**400] * 7, [[1.0, 2.0]], [None], {}, {"a": 1},
    {"junk": {"deeper": [1, 2]}}, DEEP,
    TaggedMapping("!Nope", {}), TaggedMapping("!Osc", {"period": -1.0}),
    TaggedMapping("!MultirateOsc", {"inner_period": 5e-324}),
]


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


def _Mutate(data, rng: random.Random) -> str:
    """One random mutation of `data` in place; returns what it did."""
    paths = _Paths(data)
    if not paths:
        return "none"
    path = rng.choice(paths)
    node = data
    for p in path[:-1]:
        node = node[p]
    last = path[-1]
    op = rng.choice(["delete", "replace", "replace", "replace", "junk_key", "extend"])
    value = copy.deepcopy(rng.choice(JUNK))
    if op == "delete":
        del node[last]
    elif op == "replace":
        node[last] = value
    elif op == "junk_key" and isinstance(node, dict):
        node[f"junk_{rng.randrange(1000)}"] = value
    elif op == "extend" and isinstance(node[last], list):
        node[last] = node[last] + [value]
    else:
        node[last] = value
        op = "replace"
    shown = value if not isinstance(value, (str, int)) or len(str(value)[:30]) < 30 \
        else f"{str(value)[:20]}…"
    return f"{op} {'.'.join(map(str, path))} = {shown!r}"[:160]


def _Override(path: tuple, value) -> dict:
    """{a: {b: value}} for the key path (a, b): an override putting `value` there (list
    indices end the path: the whole list is replaced)."""
    keys = []
    for p in path:
        if not isinstance(p, str):
            break
        keys.append(p)
    out = value
    for k in reversed(keys):
        out = {k: out}
    return out if isinstance(out, dict) else {"duration": out}


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory):
    """diagrams/*.yaml and diagrams/fragments/ copied (the same layout: inherit resolves)."""
    root = tmp_path_factory.mktemp("fuzz") / "diagrams"
    root.mkdir()
    for path in DIAGRAMS.glob("*.yaml"):
        shutil.copy(path, root / path.name)
    shutil.copytree(DIAGRAMS / "fragments", root / "fragments")
    return root


def _Scenarios(root: Path) -> list[tuple[Path, str]]:
    return [(path, name) for path in sorted(root.glob("*.yaml"))
            for name in ReadScenarioFile(path) if not name.startswith("_")]


def test_only_config_errors_escape_the_loader(fuzz_dir, capsys):
    scenarios = _Scenarios(fuzz_dir)
    counts = {"unmutated_loaded": 0, "loaded": 0, "refused": 0}
    escapes = []
    # Unmutated: every shipped scenario loads from the copy, and its resolved data too.
    resolved = {}
    for path, name in scenarios:
        loaded = LoadScenario(filename=path, scenario_name=name)
        resolved[(path, name)] = ScenarioData(loaded)
        counts["unmutated_loaded"] += 1
    fragments = sorted((fuzz_dir / "fragments").glob("*.yaml"))
    users = {f: [(p, n) for p, n in scenarios if f.name in p.read_text()] for f in fragments}
    fragments = [f for f in fragments if users[f]]
    parsed = {f: ReadScenarioFile(f) for f in [p for p, _ in scenarios] + fragments}
    rng = random.Random(SEED)
    kinds = ["file"] * 4 + ["resolved"] * 3 + ["text"] * 2 + ["fragment"]
    for case in range(CASES):
        kind = rng.choice(kinds)
        path, name = rng.choice(scenarios)
        text, target, restore, what = "{}", path, None, []
        if kind in ("file", "fragment"):
            target = path if kind == "file" else rng.choice(fragments)
            if kind == "fragment":
                path, name = rng.choice(users[target])
            restore = target.read_text()
            data = copy.deepcopy(parsed[target])
            for _ in range(rng.randint(1, 3)):
                what.append(_Mutate(data, rng))
            content = data
        elif kind == "resolved":
            data = copy.deepcopy(resolved[(path, name)])
            for _ in range(rng.randint(1, 3)):
                what.append(_Mutate(data, rng))
            target, name, content = fuzz_dir / "_resolved.yaml", "x", {"x": data}
        else:  # text
            field = rng.choice(_Paths(resolved[(path, name)]))
            if rng.random() < 0.1:
                depth = rng.randint(40, 999)
                text = "{a: " * depth + "1" + "}" * depth
                what.append(f"nested {depth} deep")
            else:
                value = copy.deepcopy(rng.choice(JUNK))
                text = DumpYaml(_Override(field, value))
                what.append(f"text {'.'.join(map(str, field))}")
            content = None
        if content is not None:
            try:
                yaml_text = DumpYaml(content)
            except Exception:  # a value PyYAML cannot even write: not a loader case
                continue
            target.write_text(yaml_text)
        try:
            LoadScenario(filename=path if kind != "resolved" else target, scenario_name=name,
                         scenario_text=text)
            counts["loaded"] += 1
        except ConfigError as e:
            counts["refused"] += 1
            message = str(e)
            if "\n" in message.strip() or re.search(r"\b\w+Config\.", message):
                escapes.append((case, kind, path.name, name, what, "ConfigError", message))
        except Exception as e:  # anything else reaches the user as a traceback
            escapes.append((case, kind, path.name, name, what, type(e).__name__,
                            str(e)[:200]))
        finally:
            if restore is not None:
                target.write_text(restore)
    counts["escapes"] = len(escapes)
    with capsys.disabled():
        print(f"\nloader fuzz: {CASES} cases: {counts}")
    assert counts["unmutated_loaded"] == UNMUTATED
    assert not escapes, "\n".join(map(str, escapes[:10]))
    assert counts["loaded"] + counts["refused"] >= 2000  # cases that reached the loader
    assert counts["refused"] > 500 and counts["loaded"] > 50  # both outcomes exercised


def test_the_fuzzer_sees_every_scenario_file():
    bases = [ReadScenarioFile(path) for path in sorted(DIAGRAMS.glob("*.yaml"))]
    assert len(bases) >= 6 and sum(len(d) for d in bases) >= 30
    assert sum(1 for d in bases for k in d if not k.startswith("_")) == UNMUTATED
    with pytest.raises(ConfigError):
        LoadScenario(filename=DIAGRAMS / "fig4_line.yaml", scenario_name="multirate",
                     scenario_text="{robot: {initial_q: .nan}}")
