"""Typed-config helpers: validation that names the field, and a YAML pre-check.

`pydrake.common.yaml.yaml_load_typed` gives clear errors for unknown keys but a bare
``could not convert string to float`` for a string where a float belongs. `CheckYamlTypes`
walks the parsed YAML against the dataclass schema first, so every error names the dotted
field path (``controller.gains.kp_motion``) and what would be valid; non-finite numbers are
refused wherever a number belongs. Numbers are checked as numbers: an integer too large for a
float (a 400-digit literal) or outside the 64-bit range of an integer field is refused, and
so is a ratio of periods that overflows (`time_step: 5e-324`).
"""

from __future__ import annotations

import dataclasses
import math
import sys
import types
import typing
from collections.abc import Sequence

# An integer field's range (what numpy, Drake and the OS take as a seed, a count or an index).
INT_RANGE = (-(2**63), 2**63 - 1)
# The largest period ratio `CheckMultiple` takes: more steps per period than this is a
# vanishing base step (a denormal such as 5e-324 makes the ratio infinite).
MAX_RATIO = 1e9


def ShowNumber(x) -> str:
    """A number as an error message shows it: itself, or "an integer of 400 digits"."""
    if isinstance(x, int) and not isinstance(x, bool) and x.bit_length() > 64:
        return f"an integer of about {int(x.bit_length() * math.log10(2)) + 1} digits"
    return repr(x) if isinstance(x, str) else f"{x}"


def FitsFloat(x) -> bool:
    """True unless `x` is an integer too large to convert to a float."""
    return not isinstance(x, int) or abs(x) <= sys.float_info.max


class ConfigError(ValueError):
    """A scenario or config value is invalid; the message starts with the dotted field path
    from the scenario root (`robot.friction.drift_fraction: 2.0; must be in [0, 1)`).

    A config's own `__post_init__` names its fields relative to itself (`drift_fraction: …`);
    whoever knows where the config sits in the scenario prefixes the path (`Within`)."""

    def Within(self, prefix: str) -> "ConfigError":
        """The same error with `prefix.` in front of its field path."""
        return ConfigError(f"{prefix}.{self}" if prefix else str(self))


def FieldPath(owner: str, name: str) -> str:
    """`owner.name`, or `name` when the owner is the config itself (owner "")."""
    return f"{owner}.{name}" if owner else name


def _Entries(values):
    """[(suffix, x)]: "" for a scalar, "[i]" (or "[i][j]") for list entries."""
    if not isinstance(values, (list, tuple)):
        return [("", values)]
    out = []
    for i, v in enumerate(values):
        out += [(f"[{i}]{suffix}", x) for suffix, x in _Entries(v)]
    return out


def CheckLength(owner: str, name: str, values: Sequence, n: int) -> None:
    """Raises ConfigError unless ``values`` has exactly ``n`` entries."""
    if len(values) != n:
        raise ConfigError(f"{FieldPath(owner, name)}: expected {n} values, got {len(values)}")


def CheckFinite(owner: str, name: str, values) -> None:
    """Raises ConfigError if a scalar or any list entry is NaN/Inf (or not a number)."""
    for suffix, x in _Entries(values):
        try:
            finite = math.isfinite(float(x))
        except (TypeError, ValueError):
            raise ConfigError(f"{FieldPath(owner, name)}{suffix}: {x!r} is not a number") \
                from None
        except OverflowError:
            raise ConfigError(f"{FieldPath(owner, name)}{suffix}: {ShowNumber(x)} is too "
                              f"large for a number; give a finite number") from None
        if not finite:
            raise ConfigError(f"{FieldPath(owner, name)}{suffix}: {x} is not finite; give a "
                              f"finite number")


def CheckNonNegative(owner: str, name: str, values) -> None:
    """Raises ConfigError if a scalar or any list entry is negative or not finite."""
    CheckFinite(owner, name, values)
    for suffix, x in _Entries(values):
        if x < 0:
            raise ConfigError(f"{FieldPath(owner, name)}{suffix}: {x} is negative; must be >= 0")


def CheckPositive(owner: str, name: str, values) -> None:
    """Raises ConfigError if a scalar or any list entry is <= 0 or not finite."""
    CheckFinite(owner, name, values)
    for suffix, x in _Entries(values):
        if x <= 0:
            raise ConfigError(f"{FieldPath(owner, name)}{suffix}: {x} must be > 0")


def CheckRange(owner: str, name: str, values, low: float, high: float, *,
               low_open: bool = False, high_open: bool = False) -> None:
    """Raises ConfigError unless every entry lies in [low, high] (ends open as asked)."""
    CheckFinite(owner, name, values)
    lo, hi = ("(" if low_open else "["), (")" if high_open else "]")
    for suffix, x in _Entries(values):
        if (x < low or (low_open and x == low)) or (x > high or (high_open and x == high)):
            raise ConfigError(f"{FieldPath(owner, name)}{suffix}: {x}; must be in "
                              f"{lo}{low:g}, {high:g}{hi}")


def CheckSeed(owner: str, name: str, value) -> None:
    """Raises ConfigError unless ``value`` is an integer in [0, 2^63) (numpy's generators
    refuse a negative seed, and only when the run builds them)."""
    if isinstance(value, bool) or not isinstance(value, int) or \
            not 0 <= value <= INT_RANGE[1]:
        raise ConfigError(f"{FieldPath(owner, name)}: {ShowNumber(value)}; a seed is an "
                          f"integer >= 0 (below 2^63)")


def CheckChoice(owner: str, name: str, value: str, choices: Sequence[str]) -> None:
    """Raises ConfigError unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise ConfigError(f"{FieldPath(owner, name)}: '{value}' is not one of {list(choices)}")


def CheckMultiple(owner: str, name: str, period: float, base: float, base_name: str) -> int:
    """Returns period/base as an int; raises ConfigError unless it is an integer >= 1 (and
    at most MAX_RATIO: a vanishing base would make it overflow)."""
    ratio = period / base
    if not ratio <= MAX_RATIO:  # inf (a denormal base), nan, or absurdly many steps
        raise ConfigError(
            f"{FieldPath(owner, name)}: {period:g} s is more than {MAX_RATIO:g} steps of "
            f"{base_name} ({base:g} s); give a {base_name} that is not vanishingly small")
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-6 * max(1.0, ratio):
        raise ConfigError(
            f"{FieldPath(owner, name)}: {period:g} s is not an integer multiple of {base_name} "
            f"({base:g} s); use e.g. {max(k, 1) * base:g} s"
        )
    return k


def RevalidateTree(obj, path: str = "") -> None:
    """Re-runs every dataclass's `__post_init__` in a loaded config tree (yaml_load_typed fills
    dataclasses field by field, after their checks ran on the defaults), prefixing each error
    with where the config sits (`robot.friction.ripple[1].amplitude: …`)."""
    if isinstance(obj, (list, tuple)):
        for i, item in enumerate(obj):
            RevalidateTree(item, f"{path}[{i}]")
        return
    if not dataclasses.is_dataclass(obj):
        return
    for f in dataclasses.fields(obj):
        RevalidateTree(getattr(obj, f.name), FieldPath(path, f.name))
    post = getattr(obj, "__post_init__", None)
    if post is not None:
        try:
            post()
        except ConfigError as e:
            raise e.Within(path) from None


def _FieldTypes(schema) -> dict | None:
    """{field name: type} of a dataclass or of a Drake config struct bound with
    `DefAttributesUsingSerialize` (MultibodyPlantConfig, SimulatorConfig); None otherwise."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    if hasattr(schema, "__fields__") and isinstance(schema, type):
        try:
            from pydrake.common.yaml import _enumerate_field_types

            return dict(_enumerate_field_types(schema))
        except Exception:  # pragma: no cover - a Drake without this helper
            return None
    return None


def _UnionMembers(hint) -> list:
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return [a for a in args if _FieldTypes(a) is not None]


def CheckYamlTypes(data, schema, path: str = "") -> None:
    """Walks parsed YAML ``data`` against the config ``schema``; raises ConfigError naming the
    dotted field path on an unknown key or a value of the wrong type."""
    fields = _FieldTypes(schema)
    if fields is None:
        return
    if data is None:
        raise ConfigError(f"{path or 'scenario'}: null is not allowed here; give a mapping "
                          f"of its fields, or leave the key out for the defaults")
    if not isinstance(data, dict):
        raise ConfigError(f"{path or 'scenario'}: expected a mapping of fields, got {data!r}")
    names = list(fields)
    for key, value in data.items():
        shown = str(key) if str(key).isprintable() else repr(key)  # one line, always
        field_path = f"{path}.{shown}" if path else shown
        if key not in fields:
            close = [n for n in names if _similar(str(key), n)]
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise ConfigError(f"{field_path}: unknown field{hint} (valid: {', '.join(names)})")
        _CheckValue(value, fields[key], field_path)


def _CheckValue(value, hint, path: str) -> None:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return
        members = _UnionMembers(hint)
        if len(members) > 1:
            _CheckTaggedValue(value, members, path)
            return
        hint = [a for a in args if a is not type(None)][0]
        origin, args = typing.get_origin(hint), typing.get_args(hint)
    if _FieldTypes(hint) is not None:
        if getattr(value, "tag", None) not in (None, "!" + hint.__name__):
            raise ConfigError(f"{path}: the tag {value.tag} does not fit here; expected a "
                              f"mapping of {hint.__name__} fields")
        CheckYamlTypes(value, hint, path)
        return
    if origin is list:
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        for i, v in enumerate(value):
            _CheckValue(v, args[0] if args else typing.Any, f"{path}[{i}]")
        return
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        if not FitsFloat(value):
            raise ConfigError(f"{path}: {ShowNumber(value)} is too large for a number; give "
                              f"a finite number")
        if not math.isfinite(value):
            raise ConfigError(f"{path}: {value} is not finite; give a finite number")
        return
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        if not INT_RANGE[0] <= value <= INT_RANGE[1]:
            raise ConfigError(f"{path}: {ShowNumber(value)} is out of range for an integer "
                              f"(-2^63 … 2^63 - 1)")
        return
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return


def _CheckTaggedValue(value, members: list, path: str) -> None:
    """A tagged-union value (`controller: !MultirateOsc {...}`): the tag picks the member;
    an untagged mapping is the first member (Drake's rule)."""
    tags = ", ".join("!" + m.__name__ for m in members)
    if value is None:
        raise ConfigError(f"{path}: expected one of {tags} with its fields, got null")
    if not isinstance(value, dict):
        raise ConfigError(f"{path}: expected one of {tags} with its fields (e.g. "
                          f"`{path.split('.')[-1]}: {'!' + members[-1].__name__} {{}}`), "
                          f"got {value!r}")
    tag = getattr(value, "tag", None)
    if tag is None:
        member = members[0]
        try:
            CheckYamlTypes(value, member, path)
        except ConfigError as e:
            raise ConfigError(f"{e} (an untagged `{path.split('.')[-1]}` is !{member.__name__};"
                              f" tag it to choose another: {tags})") from None
        return
    for member in members:
        if tag == "!" + member.__name__:
            CheckYamlTypes(value, member, path)
            return
    close = [m.__name__ for m in members if _similar(tag[1:], m.__name__)
             or m.__name__.lower().startswith(tag[1:].lower())]
    hint = f"; did you mean !{close[0]}?" if close else ""
    raise ConfigError(f"{path}: unknown type {tag}{hint} (valid: {tags})")


def _similar(a: str, b: str) -> bool:
    """Crude misspelling test: same letters give or take two edits."""
    if abs(len(a) - len(b)) > 2:
        return False
    prev = list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        cur = [i]
        for j, cb in enumerate(b, 1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (ca != cb)))
        prev = cur
    return prev[-1] <= 2
