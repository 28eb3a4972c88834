"""Scenario files and how they compose: a rule the project owns, not the YAML library's.

A scenario file is one YAML mapping. Its top-level keys that start with `_` are **blocks**
(shared settings, never run); every other key is a **scenario**. A scenario or a block may
name what it builds on with `inherit:`

    _base:     {duration: 3.0, robot: {initial_q: [...], plant: {time_step: 5.0e-4}}}
    _ideal:    {robot: {plant: {time_step: 1.0e-4}, friction: {enabled: false}}}
    multirate_ideal:
      inherit: [_base, _ideal]
      controller: ...

**Resolution** (`ResolveScenario`): start from an empty mapping, deep-merge each inherited
entry in the order listed — *later entries override earlier ones, key by key* — then the
scenario's own keys on top. Deep merge: mappings merge recursively, keeping sibling keys
(`_ideal`'s `robot.plant.time_step` leaves `_base`'s `robot.initial_q` in place);
an untagged mapping merged into a `!Tagged` one keeps the tag; anything else (a list, a
scalar, null, or a mapping under a different `!Tag`) replaces.
An `inherit` entry is

- `_block` — a block of the same file;
- `fragments/x.yaml` — a whole fragment file (a mapping of scenario fields), the path
  relative to the file that names it;
- `fragments/x.yaml#_block` — one block of another file.

Blocks and fragments may inherit in turn (cycles are refused). `--scenario-text` overrides
are resolved the same way (their `inherit` paths relative to the working directory) and
merged on top of the resolved scenario.

Refused, with the file and line: YAML merge keys (`<<:`, whose precedence PyYAML 6.0.4 and
6.0.3 disagree on, yaml/pyyaml#953), duplicate keys, non-string keys at the top level, an
empty file, a file that is not UTF-8 or not a mapping. Plain anchors and aliases (`*x` as a
whole value) are allowed: an alias is one value, with no precedence to decide.

YAML 1.2 floats without a dot (`1e-4`, `5e4`) are read as floats, as Drake's own YAML reader
does (PyYAML alone reads them as strings). `!Tag` mappings (Drake's tagged unions) are kept
with their tag through resolution and dumped back for `yaml_load_typed`.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path

import yaml

from pa10_drake.common.config_check import ConfigError
from pa10_drake.common.input_files import ReadInputFile

INHERIT_KEY = "inherit"


class TaggedMapping(dict):
    """A YAML mapping with a local tag (`!MultirateOsc {...}`): a Drake tagged-union value."""

    def __init__(self, tag: str, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.tag = tag

    def __deepcopy__(self, memo):
        return TaggedMapping(self.tag, copy.deepcopy(dict(self), memo))

    def __repr__(self) -> str:
        return f"{self.tag} {dict.__repr__(self)}"


def _Where(node) -> str:
    mark = getattr(node, "start_mark", None)
    return f"line {mark.line + 1}" if mark is not None else "?"


# LibYAML's parser when PyYAML has it (it is ~10× faster), the pure-Python one otherwise; the
# constructor and resolver (where the project's rules live) are Python either way.
_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_BaseDumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


class _Loader(_BaseLoader):
    """SafeLoader that refuses merge keys and duplicate keys, reads YAML 1.2 floats and
    keeps local tags on mappings."""

    def flatten_mapping(self, node):
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise ConfigError(
                    f"{self.name}: {_Where(key_node)}: YAML merge keys ('<<:') are not used "
                    f"here (PyYAML releases disagree on their precedence); list the blocks "
                    f"to build on with '{INHERIT_KEY}: [_block, ...]' instead"
                )
        super().flatten_mapping(node)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    raise ConfigError(
                        f"{self.name}: {_Where(key_node)}: a mapping key must be a plain "
                        f"value, got {key!r}") from None
                if key in seen:
                    raise ConfigError(
                        f"{self.name}: {_Where(key_node)}: duplicate key '{key}' (first at "
                        f"{seen[key]}); each key may appear once in a mapping")
                seen[key] = _Where(key_node)
        return super().construct_mapping(node, deep=deep)


# YAML 1.2 floats: "1e-4", "5e4", "1.0e4" (PyYAML's 1.1 resolver needs a dot and a sign).
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def _ConstructTagged(loader: _Loader, tag_suffix: str, node):
    tag = "!" + tag_suffix
    if not isinstance(node, yaml.MappingNode):
        raise ConfigError(f"{loader.name}: {_Where(node)}: the tag {tag} must mark a mapping")
    return TaggedMapping(tag, loader.construct_mapping(node, deep=True))


_Loader.add_multi_constructor("!", _ConstructTagged)


class _Dumper(_BaseDumper):
    pass


def _RepresentTagged(dumper: _Dumper, data: TaggedMapping):
    return dumper.represent_mapping(data.tag, dict(data))


_Dumper.add_representer(TaggedMapping, _RepresentTagged)


# The deepest nesting of mappings and lists a file or --scenario-text may have (the schema's
# deepest field, robot.friction.ripple[i].amplitude[j], is 6 levels down), and the most
# values it may expand to through aliases (a "billion laughs" is refused, not built).
MAX_DEPTH = 32
MAX_VALUES = 1_000_000


def _CheckNodeTree(root, name: str) -> None:
    """Refuses a YAML node tree nested deeper than MAX_DEPTH (or an alias inside itself) or
    expanding to more than MAX_VALUES values; iterative, each shared node visited once."""
    depth, size = {}, {}  # id(node) → its subtree's depth and expanded size
    stack = [(root, False)]
    active = set()
    while stack:
        node, done = stack.pop()
        key = id(node)
        children = ([n for pair in node.value for n in pair]
                    if isinstance(node, yaml.MappingNode)
                    else node.value if isinstance(node, yaml.SequenceNode) else [])
        if done:
            active.discard(key)
            depth[key] = 1 + max((depth[id(c)] for c in children), default=0)
            size[key] = 1 + sum(size[id(c)] for c in children)
            if depth[key] > MAX_DEPTH:
                raise ConfigError(f"{name}: {_Where(node)}: nested more than {MAX_DEPTH} "
                                  f"levels deep; a scenario is a few levels of mappings")
            if size[key] > MAX_VALUES:
                raise ConfigError(f"{name}: {_Where(node)}: expands to more than "
                                  f"{MAX_VALUES:,} values (through aliases)")
            continue
        if key in depth:
            continue
        if key in active or len(active) > MAX_DEPTH:
            raise ConfigError(f"{name}: {_Where(node)}: nested more than {MAX_DEPTH} levels "
                              f"deep (or an alias inside its own anchor)")
        active.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in children if id(c) not in depth)


def ParseYaml(text: str, name: str = "<text>"):
    """Parses YAML text with the project's rules (module docstring). Raises ConfigError."""
    loader = _Loader(text)
    loader.name = name
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _CheckNodeTree(node, name)
        return loader.construct_document(node)
    except ConfigError:  # the project's own rules (merge keys, duplicates, depth), as raised
        raise
    except yaml.YAMLError as e:
        raise ConfigError(f"{name}: not valid YAML: {' '.join(str(e).split())}") from None
    except (ValueError, TypeError, OverflowError) as e:  # e.g. an int too large to convert
        raise ConfigError(f"{name}: cannot read a value: {e}") from None
    except RecursionError:  # the pure-Python parser on deep nesting (LibYAML stops at 1000)
        raise ConfigError(f"{name}: nested too deeply to read") from None
    finally:
        loader.dispose()


def DumpYaml(data) -> str:
    """YAML text of parsed data (tags kept), for Drake's `yaml_load_typed`."""
    return yaml.dump(data, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=100)


def ReadScenarioFile(path: str | Path) -> dict:
    """The top-level mapping of a scenario or fragment file. Raises ConfigError naming the
    file on: missing, a directory or another file that is not a regular one (a FIFO,
    /dev/zero), larger than `input_files.MAX_INPUT_BYTES`, not UTF-8, empty, not a mapping,
    a non-string key, nested deeper than `MAX_DEPTH`."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"scenario file not found: {path}")
    if path.is_dir():
        raise ConfigError(f"{path}: is a directory; give a scenario YAML file (e.g. "
                          f"diagrams/fig4_line.yaml)")
    raw = ReadInputFile(path, "a scenario YAML file")  # a regular file, of a bounded size
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: is not UTF-8 text (byte {e.start}); save it as UTF-8 "
                          f"YAML") from None
    data = ParseYaml(text, str(path))
    if data is None:
        raise ConfigError(f"{path}: is empty; a scenario file is a mapping of scenario names "
                          f"to scenarios")
    if not isinstance(data, dict):
        kind = {list: "a list", str: "a string", int: "a number", float: "a number",
                bool: "a boolean"}.get(type(data), type(data).__name__)
        raise ConfigError(f"{path}: the top level must be a mapping of scenario names to "
                          f"scenarios, got {kind}")
    for key in data:
        if not isinstance(key, str):
            raise ConfigError(f"{path}: top-level key {key!r} is not a string; scenario and "
                              f"block names are strings")
    return data


def ScenarioNamesIn(data: dict) -> list[str]:
    """The scenario names of a parsed file: top-level keys that are not `_blocks`."""
    return [k for k in data if not str(k).startswith("_")]


def DeepMerge(base, override):
    """`override` deep-merged onto `base` (module docstring); neither argument is changed.

    Mappings merge key by key (recursively). An untagged mapping merges into a tagged one and
    keeps its tag (`{controller: {outer_period: 0.004}}` over `controller: !MultirateOsc
    {...}` changes one field); a mapping under a different tag, a list, a scalar or null
    replaces."""
    override_tag = getattr(override, "tag", None)
    if isinstance(base, dict) and isinstance(override, dict) and \
            override_tag in (None, getattr(base, "tag", None)):
        out = copy.deepcopy(base)
        for key, value in override.items():
            out[key] = DeepMerge(base[key], value) if key in base else copy.deepcopy(value)
        return out
    return copy.deepcopy(override)


class _Resolver:
    def __init__(self):
        self._files: dict[Path, dict] = {}

    def File(self, path: Path) -> dict:
        path = path.resolve()
        if path not in self._files:
            self._files[path] = ReadScenarioFile(path)
        return self._files[path]

    def Resolve(self, entry: dict, where: str, base_dir: Path, file_data: dict | None,
                file_path: Path | None, stack: tuple) -> dict:
        if entry is None:
            return {}
        if not isinstance(entry, dict):
            raise ConfigError(f"{where}: expected a mapping of scenario fields, got {entry!r}")
        inherit = entry.get(INHERIT_KEY, [])
        if isinstance(inherit, str):
            inherit = [inherit]
        if not isinstance(inherit, list) or not all(isinstance(x, str) for x in inherit):
            raise ConfigError(f"{where}.{INHERIT_KEY}: expected a list of block names or "
                              f"fragment paths, got {inherit!r}")
        out: dict = {}
        for ref in inherit:
            out = DeepMerge(out, self.Lookup(ref, where, base_dir, file_data, file_path, stack))
        own = {k: v for k, v in entry.items() if k != INHERIT_KEY}
        return DeepMerge(out, own)

    def Lookup(self, ref: str, where: str, base_dir: Path, file_data, file_path, stack):
        if ref.startswith("_"):
            if file_data is None:
                raise ConfigError(f"{where}.{INHERIT_KEY}: '{ref}' names a block, but there is "
                                  f"no file to take it from; use 'path.yaml#{ref}'")
            path, key, data = file_path, ref, file_data
        else:
            name, _, key = ref.partition("#")
            try:
                path = (base_dir / name).resolve()
                found = path.exists()
            except (OSError, ValueError) as e:  # a name too long, a NUL byte
                raise ConfigError(f"{where}.{INHERIT_KEY}: '{ref[:80]}': not a usable file "
                                  f"name ({e.__class__.__name__})") from None
            if not found:
                raise ConfigError(f"{where}.{INHERIT_KEY}: '{ref}': no file {path}")
            data = self.File(path)
            key = key or None
        ident = (str(path), key)
        if ident in stack:
            chain = " → ".join(f"{Path(p).name}#{k}" if k else Path(p).name
                               for p, k in stack + (ident,))
            raise ConfigError(f"{where}.{INHERIT_KEY}: inheritance cycle {chain}")
        if key is None:
            entry = data
        else:
            if key not in data:
                blocks = [k for k in data if str(k).startswith("_")]
                raise ConfigError(f"{where}.{INHERIT_KEY}: no block '{key}' in {path.name} "
                                  f"(blocks: {', '.join(blocks) or 'none'})")
            entry = data[key]
        label = f"{path.name}#{key}" if key else path.name
        return self.Resolve(entry, label, path.parent, data, path, stack + (ident,))


def ResolveScenario(path: str | Path, scenario_name: str, data: dict | None = None) -> dict:
    """The fully composed mapping of one scenario of a file (module docstring); `data` is
    the file's parsed top level when the caller has read it already."""
    path = Path(path)
    data = ReadScenarioFile(path) if data is None else data
    names = ScenarioNamesIn(data)
    if scenario_name not in names:
        raise ConfigError(f"{path}: no scenario '{scenario_name}' (available: "
                          f"{', '.join(names) or 'none'})")
    return _Resolver().Resolve(data[scenario_name], scenario_name, path.parent.resolve(),
                               data, path.resolve(), ((str(path.resolve()), scenario_name),))


def ResolveOverrides(text: str, base_dir: Path | None = None) -> dict:
    """`--scenario-text` YAML as a mapping, its `inherit` entries resolved (paths relative to
    `base_dir`, default the working directory)."""
    data = ParseYaml(text, "--scenario-text")
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"--scenario-text must be a YAML mapping of scenario fields, "
                          f"got {text!r}")
    return _Resolver().Resolve(data, "--scenario-text", (base_dir or Path.cwd()).resolve(),
                               None, None, ())
