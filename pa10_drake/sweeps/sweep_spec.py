"""The typed sweep spec (`diagrams/sweeps/*.yaml`) and its plan: cells, draws, overrides.

A spec names the scenarios every cell runs (paired: the same values for each), a full
factorial `grid` over dotted scenario fields, `derived` fields that follow others, and a
Monte-Carlo `random` block crossed with the grid:

    scenario_file: diagrams/fig7_force.yaml
    scenarios: [conventional_1N, multirate_1N, fig4_line.yaml#multirate]
    duration: 4.0                       # optional: every run's simulated time [s]
    grid:
      - {field: controller.gains.kp_motion, values: [4.0e3, 1.6e4]}     # every entry set
      - {field: controller.inner_kp, values: [0.5, 1, 2], mode: scale}  # base × value
      - {field: robot.drive.stiffness_k1, values: [0.5, 1.0], mode: scale,
         also: [robot.drive.stiffness_k2]}                          # the same factor
      - {field: robot.wall.stiffness, values: [2.0e4, 2.0e5],
         only: [conventional_1N]}       # the others keep theirs, run at the first value only
    derived:
      - {field: controller.gains.kd_motion, rule: damping_ratio,
         source: controller.gains.kp_motion, ratio: 1.0}              # K_d = 2 ζ √K_p
    random:
      samples: 32
      seed: 0
      inherit: [../fragments/truth_distribution.yaml]   # its `fields` first (see below)
      fields:
        - {field: robot.wall.stiffness, distribution: loguniform, low: 2.0e4, high: 2.0e5}
        - {field: robot.friction.coulomb, distribution: scale_uniform, low: 0.7, high: 1.3,
           also: [robot.friction.static]}                             # same factors
    metrics: [force_error_N.std, position_error_mm.rms]
    map: {x: controller.gains.kp_motion, y: controller.period, metric: force_error_N.std}
    compare: [[conventional_1N, multirate_1N]]

A scenario entry is a name in `scenario_file` or `other.yaml#name` (relative to the
scenario file's folder). Relative paths of `scenario_file` are read from the working
directory, else from the repository root. A field is a dotted path of the scenario schema
(`robot.wall.stiffness`), optionally one list entry (`controller.gains.kp_force[0]`); it is
checked against each named scenario's loaded config (`controller.inner_kp` exists for
`!MultirateOsc` only) before anything runs.

`random.inherit` (also the tuning spec's `truths.inherit`) lists distribution fragments —
YAML files holding one key, `fields` (the same entries), and optionally their own
`inherit` — read relative to the spec's folder, else the working directory or the
repository root. Their fields come first, in order; an entry of the spec's own `fields` for
the same `field` replaces the inherited one in place (the others are appended).

The plan (the loaded scenarios, the draws, the numbered cells) is `sweep_plan.py`.
"""

# No `from __future__ import annotations`: yaml_load_typed reads the field types as given.
import dataclasses
import math
import re
import typing
from pathlib import Path

from pa10_drake.common.config_check import CheckSeed, CheckYamlTypes, ConfigError, _similar
from pa10_drake.common.input_files import ReadInputFile
from pa10_drake.scenario.scenario_files import DumpYaml, ParseYaml

GRID_MODES = ("set", "scale")
# Distributions: which spec parameters each one takes.
DISTRIBUTIONS = {
    "uniform": ("low", "high"),  # U(low, high) [field units]
    "loguniform": ("low", "high"),  # exp U(ln low, ln high), 0 < low < high [field units]
    "normal": ("mean", "std"),  # N(mean, std²) [field units]
    "scale_uniform": ("low", "high"),  # base × U(low, high) [-]
    "scale_loguniform": ("low", "high"),  # base × exp U(ln low, ln high) [-]
    "scale_normal": ("mean", "std"),  # base × N(mean, std²) [-], mean defaults to 1
}
# Derived fields, computed entry by entry from the source field's value (after the grid and
# the draws). Adding a rule is one line.
DERIVED_RULES = {
    # K_d = 2 ζ √K_p: the PD ë + K_d ė + K_p e = 0 with damping ratio ζ = `ratio`.
    "damping_ratio": lambda source, ratio: 2.0 * ratio * math.sqrt(source),
    # K_I = (K_P / 2 ζ)²: the PI ė + K_P e + K_I ∫e = 0 (s² + K_P s + K_I) with ratio ζ.
    "pi_damping_ratio": lambda source, ratio: (source / (2.0 * ratio)) ** 2,
    # field = ratio × source.
    "proportional": lambda source, ratio: ratio * source,
}
# The most runs (cells × scenarios) one sweep plans: 50× the largest shipped spec; a bigger
# study is split into specs (planning is ~1.5 ms a run, a run ≥ 0.5 s on a core).
MAX_RUNS = 10_000
_PATH = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*(\[(\d+)\])?$")


@dataclasses.dataclass
class GridAxis:
    """One axis of the full-factorial grid."""

    field: str = ""  # dotted scenario field, e.g. robot.wall.stiffness
    values: list[float] = dataclasses.field(default_factory=list)  # [field units] (or [-])
    # "set": the field takes the value (every entry of a list field); "scale": base × value.
    mode: str = "set"
    # More fields given the same value (the same factor, times their own values, for scale).
    also: list[str] = dataclasses.field(default_factory=list)
    # Only these scenarios (labels of `scenarios`) take the axis; the others keep their own
    # value and run only in the cells at the axis' first value (a field that cannot change
    # them, e.g. the wall's stiffness for a free-space run, is not run again for nothing).
    only: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class DerivedField:
    """A field computed from another one in every cell (`DERIVED_RULES`)."""

    field: str = ""  # e.g. controller.gains.kd_motion
    rule: str = ""  # damping_ratio | pi_damping_ratio | proportional
    source: str = ""  # e.g. controller.gains.kp_motion
    ratio: float = 1.0  # ζ [-] (damping rules) or the factor (proportional)


@dataclasses.dataclass
class RandomField:
    """One sampled field (`DISTRIBUTIONS` says which parameters each distribution takes)."""

    field: str = ""
    distribution: str = ""
    low: typing.Optional[float] = None  # uniform bounds [field units]; scale_*: factor [-]
    high: typing.Optional[float] = None
    mean: typing.Optional[float] = None  # normal [field units]; scale_normal: factor (1)
    std: typing.Optional[float] = None
    # A list field: an independent draw per entry (false: one draw for every entry).
    per_entry: bool = True
    # More fields given the same draw (the same factors for scale_*), e.g. the static
    # friction level with the Coulomb one.
    also: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class RandomSpec:
    """Monte-Carlo samples, crossed with the grid (0: the grid only)."""

    samples: int = 0
    seed: int = 0
    fields: list[RandomField] = dataclasses.field(default_factory=list)
    # Distribution fragments whose fields come first (module docstring); kept as a record,
    # `fields` holds the expanded list once loaded.
    inherit: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class MapSpec:
    """The stability map's axes and colour (defaults: the first two grid axes, the first
    metric)."""

    x: str = ""
    y: str = ""
    metric: str = ""


@dataclasses.dataclass
class SweepSpec:
    """A sweep (module docstring)."""

    scenario_file: str = ""
    scenarios: list[str] = dataclasses.field(default_factory=list)
    duration: typing.Optional[float] = None  # [s] every run's simulated time (None: own)
    grid: list[GridAxis] = dataclasses.field(default_factory=list)
    derived: list[DerivedField] = dataclasses.field(default_factory=list)
    random: RandomSpec = dataclasses.field(default_factory=RandomSpec)
    metrics: list[str] = dataclasses.field(default_factory=list)  # dotted summary keys
    map: MapSpec = dataclasses.field(default_factory=MapSpec)
    compare: list[list[str]] = dataclasses.field(default_factory=list)  # [a, b] pairs


def ReadSpecMapping(path: Path, what: str) -> dict:
    """The YAML mapping of a spec file (sweep or tuning); ConfigError naming the file when it
    cannot be read, is not a regular file of a bounded size (`input_files.ReadInputFile`), is
    not YAML, or is not a mapping (`what` says what it should be)."""
    try:
        text = ReadInputFile(path, "a spec YAML file").decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{path}: cannot read the spec ({e})") from None
    data = ParseYaml(text, str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: {what}, got {data!r}")
    return data


def LoadSweepSpec(path: str | Path, *, samples: int | None = None,
                  duration: float | None = None) -> SweepSpec:
    """Reads and checks a spec; `samples`/`duration` override the file's (CLI options).
    Raises ConfigError naming the file and the spec field."""
    path = Path(path)
    data = ReadSpecMapping(path, "a sweep spec is a mapping of fields (scenario_file, "
                                 "scenarios, grid, random, metrics, ...)")
    try:
        if isinstance(data.get("random"), dict):
            data["random"] = ExpandRandomInherit(data["random"], path.parent, "random")
        CheckYamlTypes(data, SweepSpec)
        spec = _LoadTyped(DumpYaml(data))
        if samples is not None:
            spec.random.samples = samples
        if duration is not None:
            spec.duration = duration
        try:
            ValidateSpec(spec)
        except ConfigError as e:  # name the option that set the field
            if samples is not None and str(e).startswith("random.samples"):
                raise ConfigError(f"--samples: {e}") from None
            raise
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None
    return spec


def _LoadTyped(text: str) -> SweepSpec:
    from pydrake.common.yaml import yaml_load_typed

    try:
        return yaml_load_typed(schema=SweepSpec, data=text)
    except (RuntimeError, ValueError) as e:
        raise ConfigError(str(e)) from None


MAX_INHERIT_DEPTH = 8


def _ResolveFragment(path: str, base_dir: Path) -> Path:
    """A fragment path: absolute, or from `base_dir`, the working directory, the repository."""
    p = Path(path)
    if p.is_absolute():
        return p
    for root in (base_dir, Path.cwd(), Path(__file__).resolve().parents[2]):
        if (root / p).exists():
            return root / p
    return base_dir / p


def ExpandRandomInherit(block: dict, base_dir: Path, where: str, depth: int = 0) -> dict:
    """A `random:` (or `truths:`) mapping with the fields of its `inherit` fragments put in
    front of its own (an own entry for the same field replaces the inherited one in place).
    Raises ConfigError naming `where`.inherit[i] and the file."""
    inherit = block.get("inherit") or []
    if not isinstance(inherit, list) or not all(isinstance(x, str) for x in inherit):
        raise ConfigError(f"{where}.inherit: a list of fragment files, got {inherit!r}")
    if not inherit:
        return block
    if depth >= MAX_INHERIT_DEPTH:
        raise ConfigError(f"{where}.inherit: more than {MAX_INHERIT_DEPTH} levels of "
                          f"fragments (a cycle?)")
    fields: list = []
    for i, name in enumerate(inherit):
        file = _ResolveFragment(name, base_dir)
        try:
            data = ReadSpecMapping(file, "a distribution fragment is a mapping with `fields` "
                                         "(and optionally `inherit`)")
        except ConfigError as e:
            raise ConfigError(f"{where}.inherit[{i}]: {e}") from None
        extra = sorted(set(data) - {"fields", "inherit"})
        if extra:
            raise ConfigError(f"{where}.inherit[{i}]: {file}: a distribution fragment holds "
                              f"only `fields` and `inherit`, not {', '.join(extra)}")
        data = ExpandRandomInherit(data, file.parent, f"{where}.inherit[{i}]", depth + 1)
        own = data.get("fields") or []
        if not isinstance(own, list):
            raise ConfigError(f"{where}.inherit[{i}]: {file}: `fields` must be a list")
        fields += own
    for entry in block.get("fields") or []:
        key = entry.get("field") if isinstance(entry, dict) else None
        same = [k for k, f in enumerate(fields) if isinstance(f, dict) and f.get("field") == key]
        if key is not None and same:
            fields[same[0]] = entry
        else:
            fields.append(entry)
    return dict(block, fields=fields)


def SpecData(spec: SweepSpec) -> dict:
    """The spec as plain data (for sweep.json and the report)."""
    return dataclasses.asdict(spec)


def SplitPath(path: str) -> tuple[list[str], int | None]:
    """`a.b.c[2]` → (["a", "b", "c"], 2). Raises ConfigError on another shape."""
    m = _PATH.match(path)
    if not m:
        raise ConfigError(f"'{path}' is not a dotted field path (e.g. robot.wall.stiffness "
                          f"or controller.gains.kp_force[0])")
    index = int(m.group(3)) if m.group(3) is not None else None
    return path.split("[")[0].split("."), index


def ValidateSpec(spec: SweepSpec) -> None:
    """Checks that need no scenario; raises ConfigError naming the spec field."""
    if not spec.scenario_file:
        raise ConfigError("scenario_file: missing; e.g. scenario_file: diagrams/fig7_force.yaml")
    if not spec.scenarios:
        raise ConfigError("scenarios: give at least one scenario of the scenario file")
    for i, name in enumerate(spec.scenarios):
        if spec.scenarios.index(name) != i:
            raise ConfigError(f"scenarios[{i}]: '{name}' is listed twice")
    if spec.duration is not None and not spec.duration > 0:
        raise ConfigError(f"duration: {spec.duration} must be > 0 s (or left out)")
    for i, axis in enumerate(spec.grid):
        where = f"grid[{i}]"
        _CheckPathSyntax(f"{where}.field", axis.field)
        if not axis.values:
            raise ConfigError(f"{where}.values: give at least one value")
        if axis.mode not in GRID_MODES:
            raise ConfigError(f"{where}.mode: '{axis.mode}' is not one of {list(GRID_MODES)}")
        for j, other in enumerate(axis.also):
            _CheckPathSyntax(f"{where}.also[{j}]", other)
        for j, name in enumerate(axis.only):
            if name not in spec.scenarios:
                raise ConfigError(f"{where}.only[{j}]: '{name}' is not one of scenarios "
                                  f"({', '.join(spec.scenarios)})")
        for j, v in enumerate(axis.values):
            if not math.isfinite(v):
                raise ConfigError(f"{where}.values[{j}]: {v} is not finite")
    for i, d in enumerate(spec.derived):
        where = f"derived[{i}]"
        _CheckPathSyntax(f"{where}.field", d.field)
        _CheckPathSyntax(f"{where}.source", d.source)
        if d.rule not in DERIVED_RULES:
            raise ConfigError(f"{where}.rule: '{d.rule}' is not one of {list(DERIVED_RULES)}")
        if not (math.isfinite(d.ratio) and d.ratio > 0):
            raise ConfigError(f"{where}.ratio: {d.ratio} must be > 0")
    r = spec.random
    if r.samples < 0:
        raise ConfigError(f"random.samples: {r.samples} must be >= 0")
    if r.samples > 0 and not r.fields:
        raise ConfigError("random.fields: random.samples > 0 needs at least one field")
    CheckSeed("random", "seed", r.seed)
    runs = math.prod(len(a.values) for a in spec.grid) * max(r.samples, 1) * len(spec.scenarios)
    if runs > MAX_RUNS:
        where = (f"random.samples: {r.samples} with the grid" if r.samples > 1
                 else "grid: its values")
        raise ConfigError(f"{where} and {len(spec.scenarios)} scenario(s) make {runs:,} runs; a "
                          f"sweep plans at most {MAX_RUNS:,} (split it into several specs)")
    for i, f in enumerate(r.fields):
        _CheckRandomField(f"random.fields[{i}]", f)
    _CheckFieldsOnce(spec)
    if not spec.metrics:
        raise ConfigError("metrics: give at least one dotted summary key, e.g. "
                          "position_error_mm.rms or force_error_N.std")
    for i, m in enumerate(spec.metrics):
        if not re.match(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$", m):
            raise ConfigError(f"metrics[{i}]: '{m}' is not a dotted summary key "
                              f"(e.g. force_error_N.std)")
        if spec.metrics.index(m) != i:
            raise ConfigError(f"metrics[{i}]: '{m}' is listed twice")
    grid_fields = [a.field for a in spec.grid]
    for name in ("x", "y"):
        value = getattr(spec.map, name)
        if value and value not in grid_fields:
            raise ConfigError(f"map.{name}: '{value}' is not a grid field (grid: "
                              f"{', '.join(grid_fields) or 'none'})")
    if spec.map.x and spec.map.x == spec.map.y:
        raise ConfigError(f"map.y: the same field as map.x ('{spec.map.x}')")
    if spec.map.metric and spec.map.metric not in spec.metrics:
        raise ConfigError(f"map.metric: '{spec.map.metric}' is not one of metrics "
                          f"({', '.join(spec.metrics)})")
    for i, pair in enumerate(spec.compare):
        if len(pair) != 2 or pair[0] == pair[1]:
            raise ConfigError(f"compare[{i}]: a pair of two different scenarios, got {pair}")
        for name in pair:
            if name not in spec.scenarios:
                raise ConfigError(f"compare[{i}]: '{name}' is not one of scenarios "
                                  f"({', '.join(spec.scenarios)})")


def _CheckPathSyntax(where: str, path: str) -> None:
    if not path:
        raise ConfigError(f"{where}: missing; a dotted scenario field, e.g. robot.wall.stiffness")
    try:
        SplitPath(path)
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None


def _CheckRandomField(where: str, f: RandomField) -> None:
    _CheckPathSyntax(f"{where}.field", f.field)
    for j, other in enumerate(f.also):
        _CheckPathSyntax(f"{where}.also[{j}]", other)
    if f.distribution not in DISTRIBUTIONS:
        close = [d for d in DISTRIBUTIONS if _similar(f.distribution, d)]
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ConfigError(f"{where}.distribution: '{f.distribution}' is unknown{hint} "
                          f"(valid: {', '.join(DISTRIBUTIONS)})")
    takes = DISTRIBUTIONS[f.distribution]
    for name in ("low", "high", "mean", "std"):
        value = getattr(f, name)
        if value is not None and name not in takes:
            raise ConfigError(f"{where}.{name}: {f.distribution} takes {' and '.join(takes)}, "
                              f"not {name}")
        if value is not None and not math.isfinite(value):
            raise ConfigError(f"{where}.{name}: {value} is not finite")
    if f.distribution == "scale_normal" and f.mean is None:
        f.mean = 1.0
    for name in takes:
        if getattr(f, name) is None:
            raise ConfigError(f"{where}.{name}: {f.distribution} needs {' and '.join(takes)}")
    if "low" in takes and not f.low < f.high:
        raise ConfigError(f"{where}.high: {f.high} must be > low ({f.low})")
    if "loguniform" in f.distribution and not f.low > 0:
        raise ConfigError(f"{where}.low: {f.low} must be > 0 for {f.distribution}")
    if "std" in takes and not f.std > 0:
        raise ConfigError(f"{where}.std: {f.std} must be > 0")


def _CheckFieldsOnce(spec: SweepSpec) -> None:
    """A field (or a list entry of it) is set by one spec entry only."""
    seen: list[tuple[str, str, int | None]] = []
    entries = []
    for i, a in enumerate(spec.grid):
        entries.append((f"grid[{i}].field", a.field))
        entries += [(f"grid[{i}].also[{j}]", p) for j, p in enumerate(a.also)]
    for i, f in enumerate(spec.random.fields):
        entries.append((f"random.fields[{i}].field", f.field))
        entries += [(f"random.fields[{i}].also[{j}]", p) for j, p in enumerate(f.also)]
    entries += [(f"derived[{i}].field", d.field) for i, d in enumerate(spec.derived)]
    for where, path in entries:
        names, index = SplitPath(path)
        base = ".".join(names)
        for other_where, other_base, other_index in seen:
            if base == other_base and (index is None or other_index is None
                                       or index == other_index):
                raise ConfigError(f"{where}: {path} is already set by {other_where}; each "
                                  f"field is set by one entry")
        seen.append((where, base, index))
