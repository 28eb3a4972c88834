"""The reference paths of the parity tests, and the perturbation that proves each can fail.

A *parity test* compares a compiled path with its reference twin: today the NumPy paths the
numba kernels of the truth restate (`_StepNumPy`, the NumPy branches of the sensor); for
the controllers, whose laws are one source that numba compiles, that source's `py_func`. Every
parity test carries `@pytest.mark.parity`, and every reference twin is named once, below,
in `REFERENCE_PATHS`: where it lives, when a call is on it, and what it produces.

`conftest.py` wraps each of them before the tests are collected:

- In every run, a test that executes a reference path whose `guard` is set (one reached
  only when a test selects it: `use_compiled_tick(False)` or a direct `py_func` call,
  `StepOnce(compiled=False)`, a
  sensor's `_compiled = None`) but is not marked `parity` fails, naming the path: no
  comparison of two code paths escapes the check below. (Off without numba, where the
  reference paths are the only paths.)
- `pytest --perturb-reference=δ` moves every value a reference path produces by
  δ·(1 + |y|) (relative and absolute δ at once). A parity test that still passes under it
  cannot see its two paths disagree: Drake's cache handing back the first path's result, or
  a reference computed from the value under test. `tests/test_parity_can_fail.py` runs the
  parity tests so, with δ = 1e-6, and asserts that every one fails on an assertion, that
  each reached a reference path, and that every path below was reached.

To register a twin, add a `ReferencePath`: `attribute` is dotted inside `module` (a class
method, a module function, or a numba dispatcher's `py_func`, e.g.
`ReferencePath("pa10_drake.control.osc", "ConventionalTick.py_func", outputs=(7,))`);
`outputs` says what it produces: "return" (its returned arrays) and/or the positions of
the arguments it writes (after `self`): an array, a Drake `DiscreteValues` (every group) or
a `BasicVector`; `active(self)` tells a method's reference branch from its compiled one.
"""

import importlib
from collections import Counter
from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class ReferencePath:
    """One reference twin of a compiled path (module docstring)."""

    module: str
    attribute: str
    outputs: tuple = ("return",)
    active: Callable | None = None  # active(self): the call is on the reference path
    guard: bool = True  # reached only when a test selects it: such a test is a parity test

    @property
    def name(self) -> str:
        return f"{self.module.rsplit('.', 1)[-1]}.{self.attribute}"


def _NumPyModel(self) -> bool:
    """active(self) for a truth model whose NumPy reference path runs when not `compiled`."""
    return not self.compiled


REFERENCE_PATHS = (
    # The controllers' ticks: one source each, compiled by numba; the reference is the same
    # source uncompiled (`py_func`, selected by `use_compiled_tick(False)` or called directly).
    ReferencePath("pa10_drake.control.osc", "ConventionalTick.py_func", outputs=(7,)),
    ReferencePath("pa10_drake.control.multirate_law", "OuterTick.py_func", outputs=(8,)),
    ReferencePath("pa10_drake.control.multirate_law", "InnerTick.py_func", outputs=(6, 7)),
    ReferencePath("pa10_drake.control.joint_pid", "PidTick.py_func", outputs=(3,)),
    ReferencePath("pa10_drake.control.computed_torque", "ComputedTorqueTick.py_func",
                  outputs=(5,)),
    # The drive units' NumPy step (truth/drive_kernel, inside plant_rate.PlantRateStep).
    ReferencePath("pa10_drake.truth.drive_unit", "DriveUnitsModel.StepNumPy"),
    # The wrist sensor's NumPy sample and wrench (truth/sensor_kernel), selected by
    # `WristSensorModel.compiled = False` (`use_compiled_step(False)` on the plant-rate truth).
    ReferencePath("pa10_drake.truth.sensors", "WristSensorModel.Sample", outputs=(3,),
                  active=_NumPyModel),
    ReferencePath("pa10_drake.truth.sensors", "WristSensorModel.TrueWrench",
                  active=_NumPyModel),
    # Pure NumPy functions a compiled one restates; the laws' tests call them too, so
    # reaching them does not make a test a parity test.
    ReferencePath("pa10_drake.truth.sensors", "SensorRotation", guard=False),
)


class Recorder:
    """Which reference paths ran: in the current test, and how often in the session."""

    def __init__(self):
        self.reached: set[str] = set()  # guarded paths run by the current test
        self.all_reached: set[str] = set()  # every path run by the current test
        self.calls: Counter = Counter()

    def Reset(self) -> None:
        self.reached = set()
        self.all_reached = set()


RECORDER = Recorder()


def Perturbed(y, delta: float):
    """y + δ (1 + |y|) for a float array, y itself otherwise."""
    if isinstance(y, np.ndarray) and np.issubdtype(y.dtype, np.floating):
        return y + delta * (1.0 + np.abs(y))
    return y


def _PerturbInPlace(out, delta: float) -> None:
    """Moves an array, every group of a DiscreteValues, or a BasicVector in place."""
    if isinstance(out, np.ndarray):
        out += delta * (1.0 + np.abs(out))
    elif hasattr(out, "num_groups"):  # DiscreteValues
        for i in range(out.num_groups()):
            _PerturbInPlace(out.get_mutable_value(i), delta)
    elif hasattr(out, "get_mutable_value"):  # BasicVector
        _PerturbInPlace(out.get_mutable_value(), delta)
    else:
        raise TypeError(f"parity: cannot perturb an output of type {type(out).__name__}")


def _Wrap(ref: ReferencePath, original: Callable, is_method: bool, delta: float | None):
    def Wrapped(*args, **kwargs):
        if ref.active is not None and not ref.active(args[0]):
            return original(*args, **kwargs)
        RECORDER.calls[ref.name] += 1
        RECORDER.all_reached.add(ref.name)
        if ref.guard:
            RECORDER.reached.add(ref.name)
        result = original(*args, **kwargs)
        if delta is None:
            return result
        offset = 1 if is_method else 0
        for where in ref.outputs:
            if where == "return":
                result = (type(result)(Perturbed(y, delta) for y in result)
                          if isinstance(result, (tuple, list)) else Perturbed(result, delta))
            else:
                _PerturbInPlace(args[offset + where], delta)
        return result

    Wrapped.__name__ = getattr(original, "__name__", ref.attribute)
    Wrapped.__doc__ = getattr(original, "__doc__", None)
    Wrapped.__wrapped__ = original
    return Wrapped


def Install(delta: float | None) -> None:
    """Wraps every reference path (module docstring); perturbs when `delta` is given."""
    for ref in REFERENCE_PATHS:
        owner = importlib.import_module(ref.module)
        *path, name = ref.attribute.split(".")
        for part in path:
            owner = getattr(owner, part)
        is_method = isinstance(owner, type)
        original = owner.__dict__[name] if is_method else getattr(owner, name)
        if getattr(original, "__wrapped__", None) is not None:
            continue  # installed already
        setattr(owner, name, _Wrap(ref, original, is_method, delta))
