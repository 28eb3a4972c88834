"""Timing instrumentation of the sampled systems' update and output methods (benchmarks only).

A LeafSystem hands Drake a *bound method* when it declares an event or an output port
(`DeclarePeriodicDiscreteUpdateEvent(update=self._Update)`), so a method replaced on an
already built system is never called. `InstrumentMethods` therefore replaces the *class*
attribute with a timing wrapper, and must be entered before the diagram is built; on exit
the original attributes are restored (systems built inside keep their wrappers, which keep
recording into the recorder — harmless once it is dropped).

    with InstrumentMethods({"outer_osc": [(OuterOsc, "_Update")]}) as recorder:
        station = MakeDiagram(scenario)          # binds the wrappers
        simulator.AdvanceTo(1.0)
        ticks = recorder.Take("outer_osc")        # durations [ns], in call order

Each call is timed with `time.perf_counter_ns` around the original method. Calls of
instrumented methods nested inside another (e.g. a reference output computed lazily while
the controller's update evaluates its input ports) are counted in both: `Take` gives the
*inclusive* durations, `TakeSelf` the durations minus the nested instrumented calls.
The wrapper itself costs ~0.3 µs a call (`WrapperOverheadNs` measures it).
"""

from __future__ import annotations

import contextlib
import functools
import statistics
import time
from collections.abc import Iterable, Iterator, Mapping

import numpy as np


class TickRecorder:
    """Durations [ns] of the instrumented calls, per target name."""

    def __init__(self, names: Iterable[str]):
        self._inclusive: dict[str, list[int]] = {name: [] for name in names}
        self._self: dict[str, list[int]] = {name: [] for name in self._inclusive}
        # Nested-time accumulators of the calls in progress (innermost last).
        self._stack: list[list[int]] = []

    def names(self) -> list[str]:
        return list(self._inclusive)

    def Record(self, name: str, inclusive_ns: int, nested_ns: int) -> None:
        self._inclusive[name].append(inclusive_ns)
        self._self[name].append(inclusive_ns - nested_ns)

    def Take(self, name: str) -> list[int]:
        """The inclusive durations of `name` since the last Take, and clears both lists."""
        out = self._inclusive[name]
        self._inclusive[name] = []
        self._self[name] = []
        return out

    def Peek(self, name: str) -> list[int]:
        return list(self._inclusive[name])

    def PeekSelf(self, name: str) -> list[int]:
        return list(self._self[name])

    def TakeSelf(self, name: str) -> tuple[list[int], list[int]]:
        """(inclusive, self) durations of `name`, and clears both lists."""
        out = (self._inclusive[name], self._self[name])
        self._inclusive[name] = []
        self._self[name] = []
        return out

    def Clear(self) -> None:
        for name in self._inclusive:
            self._inclusive[name] = []
            self._self[name] = []


def _Timed(fn, name: str, recorder: TickRecorder):
    perf = time.perf_counter_ns
    stack = recorder._stack

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        nested = [0]
        stack.append(nested)
        t0 = perf()
        try:
            return fn(*args, **kwargs)
        finally:
            dt = perf() - t0
            stack.pop()
            if stack:
                stack[-1][0] += dt
            recorder.Record(name, dt, nested[0])

    wrapper.__wrapped_for_timing__ = True
    return wrapper


@contextlib.contextmanager
def InstrumentMethods(
    targets: Mapping[str, Iterable[tuple[type, str]]],
) -> Iterator[TickRecorder]:
    """Times every call of the given class methods while the context is open.

    Args:
        targets: name → [(class, method name), …]; all methods of one name record into
            the same list (e.g. every output calc of a reference source). A method missing
            from its class raises AttributeError before anything is patched.

    Yields:
        The TickRecorder collecting the durations [ns].
    """
    recorder = TickRecorder(targets)
    plan = []
    for name, methods in targets.items():
        for cls, attr in methods:
            original = cls.__dict__.get(attr)
            if original is None:
                raise AttributeError(f"InstrumentMethods: {cls.__name__} has no method {attr}")
            plan.append((cls, attr, original, name))
    try:
        for cls, attr, original, name in plan:
            setattr(cls, attr, _Timed(original, name, recorder))
        yield recorder
    finally:
        for cls, attr, original, _ in plan:
            setattr(cls, attr, original)


def Summarize(samples_ns: list[int] | np.ndarray) -> dict:
    """{median, p99, mean, n} in µs of a list of durations in ns (NaN when empty)."""
    n = len(samples_ns)
    if n == 0:
        nan = float("nan")
        return {"median": nan, "p99": nan, "mean": nan, "n": 0}
    us = np.asarray(samples_ns, dtype=float) * 1e-3
    return {
        "median": float(np.median(us)),
        "p99": float(np.percentile(us, 99.0)),
        "mean": float(us.mean()),
        "n": int(n),
    }


def TimeCalls(fn, n: int, setup=None) -> list[int]:
    """Durations [ns] of `n` calls of `fn()`, each after an untimed `setup(k)` (if given)."""
    perf = time.perf_counter_ns
    out = [0] * n
    for k in range(n):
        if setup is not None:
            setup(k)
        t0 = perf()
        fn()
        out[k] = perf() - t0
    return out


def WrapperOverheadNs(n: int = 20000) -> float:
    """Median extra cost [ns] of the timing wrapper around an empty method."""

    class _Empty:
        def Method(self):
            return None

    recorder = TickRecorder(["empty"])
    timed = _Timed(_Empty.Method, "empty", recorder)
    obj = _Empty()
    bare = TimeCalls(lambda: _Empty.Method(obj), n)
    wrapped = TimeCalls(lambda: timed(obj), n)
    return float(statistics.median(wrapped) - statistics.median(bare))
