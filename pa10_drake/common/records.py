"""Named numbers for the compiled laws, each block declared once.

- A typed config (a dataclass) *is* the declaration of its record: `RecordType(Config)` is the
  structured dtype with one field per config field, under the config's own name (lists become
  arrays of their default's shape, bools `?`, numbers `f8`, a choice among strings the index of
  its `IntEnum` in the config's `CHOICES`, a nested config a nested record). `MakeRecord` fills
  it from a config instance; the compiled law reads `params.gains.kp_motion`, the YAML's own
  name. Values a system derives (a filter coefficient, scaled arrays) are `extra` fields.
- A flat vector that Drake holds (a discrete state, a port's value) has a `Layout`: one
  declaration of (name, size) pairs gives named index constants (an int for size 1, else a
  slice), `Pack` and `Unpack`; the compiled laws index with them (`state[OUTER.integral]`).

numba freezes a global `Layout` into the code that reads it, so a layout lives in the module of
the compiled code that indexes it (`common/compiled.py` keys the caches on every source anyway).
"""

from __future__ import annotations

import collections
import dataclasses
import enum
from typing import Any, Sequence

import numpy as np

# ----------------------------------------------------------------------------------------
# Records from typed configs


def _FieldDefault(field: dataclasses.Field) -> Any:
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    raise TypeError(f"{field.name}: a record field needs a default (its shape)")


def RecordType(config_type: type, extra: Sequence[tuple] = ()) -> np.dtype:
    """The record of a dataclass config (module docstring), with `extra` (name, shape or
    dtype) fields after its own. A field whose default is None takes its shape from the
    config's `RECORD_SHAPES`, and is left out when it has none there."""
    shapes = getattr(config_type, "RECORD_SHAPES", {})
    choices = getattr(config_type, "CHOICES", {})
    fields = []
    for field in dataclasses.fields(config_type):
        default = _FieldDefault(field)
        if dataclasses.is_dataclass(default):
            fields.append((field.name, RecordType(type(default))))
        elif isinstance(default, bool):
            fields.append((field.name, "?"))
        elif isinstance(default, (int, float)):
            fields.append((field.name, "f8"))
        elif isinstance(default, str):
            if field.name not in choices:
                raise TypeError(f"{config_type.__name__}.{field.name}: a string field needs "
                                "its IntEnum in CHOICES")
            fields.append((field.name, "i8"))
        elif isinstance(default, (list, tuple)):
            fields.append((field.name, "f8", np.shape(default)))
        elif default is None and field.name in shapes:
            fields.append((field.name, "f8", shapes[field.name]))
    for name, kind in extra:
        fields.append((name, kind) if isinstance(kind, (str, np.dtype)) else (name, "f8", kind))
    return np.dtype(fields)


def NewRecord(dtype: np.dtype) -> np.ndarray:
    """A zero 1-element array of the record type `dtype`, as the compiled laws take it: a plain
    array (numba reads it in ~0.1 µs, a `recarray` in ~8) whose element `[0]` reads by
    attribute in Python too (`params[0].gains.kp_motion`, for the uncompiled `py_func`)."""
    return np.rec.array(np.zeros(1, dtype)).view(np.ndarray)


def MakeRecord(dtype: np.dtype, config=None, **values) -> np.ndarray:
    """A `NewRecord` of `dtype` filled from `config`'s fields of the same names (nested
    configs into nested records, a None field with zeros) and then from `values`."""
    record = NewRecord(dtype)
    if config is not None:
        _Fill(record[0], config)
    for name, value in values.items():
        if name not in dtype.names:
            raise KeyError(f"{name}: not a field of the record ({', '.join(dtype.names)})")
        record[0][name] = value
    return record


def _Fill(record, config) -> None:
    choices = getattr(type(config), "CHOICES", {})
    for name in record.dtype.names:
        if not hasattr(config, name):
            continue
        value = getattr(config, name)
        if dataclasses.is_dataclass(value):
            _Fill(record[name], value)
        elif isinstance(value, str):
            record[name] = Choice(choices[name], value)
        elif value is not None:
            record[name] = value


def Choice(kind: type[enum.IntEnum], name: str) -> enum.IntEnum:
    """The member of `kind` whose lower-case name is `name` (a config's string choice)."""
    return kind[name.upper()]


def ChoiceNames(kind: type[enum.IntEnum]) -> list[str]:
    """The config strings of an `IntEnum` of choices: its members' names, lower case."""
    return [member.name.lower() for member in kind]


# ----------------------------------------------------------------------------------------
# Layouts of flat vectors


def Layout(name: str, fields: Sequence[tuple[str, int]]) -> tuple:
    """Named index constants of a flat vector (module docstring): a NamedTuple instance whose
    field `f` is the index of a size-1 field or the slice of a longer one, in order."""
    kind = collections.namedtuple(name, [field for field, _ in fields])
    indices, start = [], 0
    for _, size in fields:
        indices.append(start if size == 1 else slice(start, start + size))
        start += size
    return kind(*indices)


def Size(layout: tuple) -> int:
    """The length of a vector of `layout`."""
    return max(i + 1 if isinstance(i, int) else i.stop for i in layout)


def Pack(layout: tuple, **values) -> np.ndarray:
    """The vector of `layout` with each named field set (unnamed fields 0; matrices
    row-major)."""
    x = np.zeros(Size(layout))
    for name, value in values.items():
        x[getattr(layout, name)] = np.ravel(value) if not np.isscalar(value) else value
    return x


def Unpack(layout: tuple, x: np.ndarray) -> dict[str, Any]:
    """{name: value} of a vector of `layout` (floats for size 1, views otherwise)."""
    return {name: (float(x[index]) if isinstance(index, int) else x[index])
            for name, index in zip(layout._fields, layout)}


def FieldNames(record_type: np.dtype) -> list[str]:
    """Every field name of a record, nested ones dotted (for messages and tests)."""
    out = []
    for name in record_type.names:
        sub = record_type.fields[name][0]
        out += [f"{name}.{n}" for n in FieldNames(sub)] if sub.names else [name]
    return out


