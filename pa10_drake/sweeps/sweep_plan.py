"""A sweep's plan: the loaded scenarios, their fields, the seeded draws, the numbered cells,
and each cell's values and scenario overrides (the spec is `sweep_spec.py`).

Cells are numbered grid-major (the first grid axis slowest), then by sample. Sample s draws
its values in field order from one `numpy.random.default_rng(seed)` stream, sample by
sample, so the first samples stay the same when `random.samples` grows. A field is checked
against each named scenario's loaded config (`controller.inner_kp` exists for
`!MultirateOsc` only) before anything runs.
"""

import copy
import dataclasses
import itertools
import math
from pathlib import Path

import numpy as np

from pa10_drake.common.config_check import ConfigError, _similar
from pa10_drake.sweeps.sweep_spec import (
    DERIVED_RULES,
    GridAxis,
    RandomField,
    RandomSpec,
    SplitPath,
    SweepSpec,
)

REPO = Path(__file__).resolve().parents[2]


def _FieldNames(obj) -> list[str] | None:
    """Field names of a config object (a dataclass or a Drake config struct), else None."""
    if dataclasses.is_dataclass(obj):
        return [f.name for f in dataclasses.fields(obj)]
    fields = getattr(type(obj), "__fields__", None)
    if fields is not None and not isinstance(obj, (list, dict)):
        return [f.name for f in fields]
    return None


def _IsNumber(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def FieldBase(scenario, path: str):
    """The value of a dotted field in a loaded `Scenario` (a number or a list of numbers).

    Raises ConfigError naming the path, with a "did you mean" (and the controller's type:
    `controller.*` fields depend on it)."""
    names, index = SplitPath(path)
    obj = scenario
    for depth, name in enumerate(names):
        valid = _FieldNames(obj)
        prefix = ".".join(names[:depth])
        if valid is None:
            raise ConfigError(f"{path}: {prefix} is a value, not a config with fields")
        if name not in valid:
            close = [n for n in valid if _similar(name, n)]
            hint = f"; did you mean '{close[0]}'?" if close else f" '{name}'"
            owner = f", a !{type(obj).__name__}" if prefix == "controller" else ""
            raise ConfigError(f"{path}: unknown field{hint} (valid under "
                              f"{prefix or 'the scenario'}{owner}: {', '.join(valid)})")
        obj = getattr(obj, name)
    if index is not None:
        if not isinstance(obj, list):
            raise ConfigError(f"{path}: {'.'.join(names)} is not a list; drop the [{index}]")
        if index >= len(obj):
            raise ConfigError(f"{path}: index {index} is out of range ({'.'.join(names)} has "
                              f"{len(obj)} entries)")
        obj = obj[index]
    if _IsNumber(obj) or (isinstance(obj, list) and obj and all(_IsNumber(x) for x in obj)):
        return obj
    raise ConfigError(f"{path}: a sweep sets numbers or lists of numbers; this field holds "
                      f"{obj!r}")


@dataclasses.dataclass
class ScenarioRef:
    """One scenario of the spec, loaded once (its values are the bases of scale_*)."""

    label: str  # as the spec lists it (`conventional_1N`, `fig4_line.yaml#multirate`)
    filename: Path
    name: str
    scenario: object  # the loaded `Scenario`
    bases: dict  # {field path: value in the scenario}
    lists: dict  # {a.b: the whole list} of every indexed path a.b[i]


@dataclasses.dataclass
class Cell:
    """One grid point × one sample: `grid` {column: value}, `draws` {column: draw}."""

    index: int
    grid: dict
    draws: dict
    sample: int  # -1 without random fields


@dataclasses.dataclass
class SweepPlan:
    spec: SweepSpec
    refs: list[ScenarioRef]
    cells: list[Cell]
    grid_columns: list[str]  # one per grid axis, in order
    random_columns: list[str]  # one per random field, in order
    pairs: list[tuple[str, str]]  # (a, b) compared scenarios

    @property
    def columns(self) -> list[str]:
        return self.grid_columns + self.random_columns


def GridColumn(axis: GridAxis) -> str:
    """The results column of a grid axis: the field, or `scale(field)` for mode scale."""
    return f"scale({axis.field})" if axis.mode == "scale" else axis.field


def RandomColumn(f: RandomField) -> str:
    """The results column of a sampled field: the field, or `scale(field)` for scale_*."""
    return f"scale({f.field})" if f.distribution.startswith("scale_") else f.field


def ResolvePath(path: str, base_dir: Path | None = None) -> Path:
    """A spec's relative path: from `base_dir` (if given), the working directory, else the
    repository root."""
    p = Path(path)
    if p.is_absolute():
        return p
    for root in ([base_dir] if base_dir else []) + [Path.cwd(), REPO]:
        if (root / p).exists():
            return root / p
    return p


def PlanSweep(spec: SweepSpec) -> SweepPlan:
    """Loads every scenario, checks every field path against it, draws the samples and
    numbers the cells. Raises ConfigError naming the spec field; runs nothing."""
    from pa10_drake.scenario.scenario import LoadScenario

    scenario_file = ResolvePath(spec.scenario_file)
    if not scenario_file.exists():
        raise ConfigError(f"scenario_file: {spec.scenario_file} does not exist (relative paths "
                          f"are read from the working directory or the repository root)")
    # (where, path, the scenario labels it applies to: None for all)
    paths = []
    for i, a in enumerate(spec.grid):
        only = set(a.only) or None
        paths.append((f"grid[{i}].field", a.field, only))
        paths += [(f"grid[{i}].also[{j}]", p, only) for j, p in enumerate(a.also)]
    fields = []
    for i, f in enumerate(spec.random.fields):
        fields.append((f"random.fields[{i}].field", f.field))
        fields += [(f"random.fields[{i}].also[{j}]", p) for j, p in enumerate(f.also)]
    for i, d in enumerate(spec.derived):
        fields += [(f"derived[{i}].field", d.field), (f"derived[{i}].source", d.source)]
    paths += [(where, path, None) for where, path in fields]
    refs = []
    for i, label in enumerate(spec.scenarios):
        filename, name = scenario_file, label
        if "#" in label:
            other, name = label.split("#", 1)
            filename = ResolvePath(other, scenario_file.parent)
        try:
            scenario = LoadScenario(filename=filename, scenario_name=name)
        except ConfigError as e:
            raise ConfigError(f"scenarios[{i}]: {e}") from None
        bases, lists = {}, {}
        for where, path, only in paths:
            if only is not None and label not in only:
                continue
            try:
                bases[path] = FieldBase(scenario, path)
            except ConfigError as e:
                raise ConfigError(f"{where}: {e} (in scenario {label})") from None
            names, index = SplitPath(path)
            if index is not None:
                lists[".".join(names)] = FieldBase(scenario, ".".join(names))
        refs.append(ScenarioRef(label, filename, name, scenario, bases, lists))
    _CheckShapes(spec, refs)
    grid_columns = [GridColumn(a) for a in spec.grid]
    random_columns = [RandomColumn(f) for f in spec.random.fields]
    for i, col in enumerate(grid_columns + random_columns):
        if (grid_columns + random_columns).index(col) != i:
            raise ConfigError(f"two entries give the results column '{col}'")
    draws = DrawSamples(spec.random, refs[0].bases)
    points = list(itertools.product(*[a.values for a in spec.grid]))
    cells = []
    for point in points:
        grid = dict(zip(grid_columns, point))
        for s, sample in enumerate(draws or [None]):
            cells.append(Cell(len(cells), grid, dict(zip(random_columns, sample or [])),
                              s if sample is not None else -1))
    pairs = [tuple(p) for p in spec.compare] or [
        (spec.scenarios[k], spec.scenarios[k + 1]) for k in range(0, len(spec.scenarios) - 1, 2)]
    return SweepPlan(spec, refs, cells, grid_columns, random_columns, pairs)


def _CheckShapes(spec: SweepSpec, refs: list[ScenarioRef]) -> None:
    """Per-entry draws and derived rules need the same list lengths in every scenario."""
    def Length(v):
        return len(v) if isinstance(v, list) else None

    for i, f in enumerate(spec.random.fields):
        n = Length(refs[0].bases[f.field])
        for ref in refs:
            for j, path in enumerate([f.field] + f.also):
                if Length(ref.bases[path]) != n:
                    where = f"random.fields[{i}]" + (f".also[{j - 1}]" if j else ".field")
                    raise ConfigError(f"{where}: {path} has {Length(ref.bases[path]) or 1} "
                                      f"entries in {ref.label}, {f.field} has {n or 1} in "
                                      f"{refs[0].label}; a draw needs the same shape")
    for i, d in enumerate(spec.derived):
        for ref in refs:
            if Length(ref.bases[d.field]) != Length(ref.bases[d.source]):
                raise ConfigError(f"derived[{i}]: {d.field} and {d.source} have different "
                                  f"lengths in {ref.label}")


def _Draw(rng: np.random.Generator, f: RandomField, size: int):
    """`size` values of one distribution (module `DISTRIBUTIONS`)."""
    kind = f.distribution.removeprefix("scale_")
    if kind == "uniform":
        return rng.uniform(f.low, f.high, size)
    if kind == "loguniform":
        return np.exp(rng.uniform(math.log(f.low), math.log(f.high), size))
    return rng.normal(f.mean, f.std, size)


def DrawSamples(random: RandomSpec, bases: dict) -> list[list]:
    """[sample][field] draws: a float, or a list (one per entry of a list field with
    `per_entry`). Seeded; sample by sample, field by field (module docstring)."""
    rng = np.random.default_rng(random.seed)
    samples = []
    for _ in range(random.samples):
        row = []
        for f in random.fields:
            base = bases[f.field]
            if isinstance(base, list) and f.per_entry:
                row.append([float(x) for x in _Draw(rng, f, len(base))])
            else:
                row.append(float(_Draw(rng, f, 1)[0]))
        samples.append(row)
    return samples


def _Apply(base, value, scale: bool):
    """The field's new value: `value` (broadcast over a list field) or base × value (entry
    by entry when both are lists)."""
    if isinstance(base, list):
        values = value if isinstance(value, list) else [value] * len(base)
        return [b * v if scale else v for b, v in zip(base, values)]
    return base * value if scale else value


def AppliedValues(plan: SweepPlan, ref: ScenarioRef, grid: dict, draws: dict) -> dict:
    """{field path: value} for one scenario of a cell; grid columns absent from `grid` (and
    draws absent from `draws`) keep the scenario's values. Raises ConfigError when a derived
    rule cannot be applied (e.g. √ of a negative gain)."""
    spec = plan.spec
    values = {}
    for axis, col in zip(spec.grid, plan.grid_columns):
        if col in grid and (not axis.only or ref.label in axis.only):
            for path in [axis.field] + axis.also:
                values[path] = _Apply(ref.bases[path], grid[col], axis.mode == "scale")
    for f, col in zip(spec.random.fields, plan.random_columns):
        if col in draws:
            for path in [f.field] + f.also:
                values[path] = _Apply(ref.bases[path], draws[col],
                                      f.distribution.startswith("scale_"))
    for i, d in enumerate(spec.derived):
        source = values.get(d.source, ref.bases[d.source])
        rule = DERIVED_RULES[d.rule]
        try:
            values[d.field] = ([rule(s, d.ratio) for s in source] if isinstance(source, list)
                               else rule(source, d.ratio))
        except (ValueError, ZeroDivisionError) as e:
            raise ConfigError(f"derived[{i}]: {d.rule} of {d.source} = {source}: {e}") from None
    for path, v in values.items():
        if isinstance(ref.bases[path], int) and not isinstance(ref.bases[path], bool):
            if not float(v).is_integer():
                raise ConfigError(f"{path}: an integer field, got {v}")
            values[path] = int(v)
    return values


def RunsIn(plan: SweepPlan, ref: ScenarioRef, cell: Cell) -> bool:
    """Whether `ref` runs in `cell`: not where an axis it does not take (`only`) is at
    another value than its first (the run would repeat the first one's)."""
    for axis, col in zip(plan.spec.grid, plan.grid_columns):
        if axis.only and ref.label not in axis.only and cell.grid.get(col) != axis.values[0]:
            return False
    return True


def Overrides(values: dict, lists: dict) -> dict:
    """The nested override mapping (`{robot: {wall: {stiffness: 2e4}}}`) of {path: value};
    a list entry `a.b[i]` replaces the whole list (`lists[a.b]`, the scenario's) with its
    other entries kept. An untagged `controller:` mapping merges into the scenario's tagged
    controller (`scenario_files.DeepMerge`)."""
    out: dict = {}
    for path, value in values.items():
        names, index = SplitPath(path)
        node = out
        for name in names[:-1]:
            node = node.setdefault(name, {})
        if index is not None:
            full = node.get(names[-1]) or list(lists[".".join(names)])
            full[index] = value
            value = full
        node[names[-1]] = value
    return out


def TypedWithValues(scenario, values: dict):
    """A copy of a loaded `Scenario` with {path: value} set (only the objects on each path
    are copied): for the analytic checks, which need no YAML round trip."""
    for path, value in values.items():
        names, index = SplitPath(path)
        scenario = _SetPath(scenario, names, index, value)
    return scenario


def _SetPath(obj, names: list[str], index: int | None, value):
    child = getattr(obj, names[0])
    if len(names) > 1:
        new = _SetPath(child, names[1:], index, value)
    elif index is not None:
        new = list(child)
        new[index] = value
    else:
        new = value
    if dataclasses.is_dataclass(obj):
        return dataclasses.replace(obj, **{names[0]: new})
    out = copy.copy(obj)
    setattr(out, names[0], new)
    return out
