"""SIGINT and SIGTERM end every phase of a script promptly, with the documented exit codes.

A script calls `Install()` first. From then on the first SIGINT or SIGTERM is recorded
(`Received()`), and what it does depends on where the script is:

- before `Arm()` — importing, loading and checking its inputs: nothing is held and nothing
  written yet, so the process prints one line and ends at once (`os._exit`; an exception
  raised inside the import of a compiled module such as pydrake would surface as an
  ImportError instead);
- inside `Deferred(callback)` — a simulation, whose monitor polls a stop request at every
  plant step, or a loop that calls `Check()` at safe points (a sweep waiting on its
  workers) — the handler calls `callback(signal name)` and returns; the work stops at its
  next poll and keeps its results;
- anywhere else after `Arm()` (building the diagram, writing results, serving Meshcat,
  waiting for Enter, starting a Dask cluster) it raises `Interrupted`, a BaseException like
  KeyboardInterrupt, so that no `except Exception` swallows it while every `finally` still
  runs (`Cause` finds it behind an exception that a library raised from it).

The script then prints one line and exits with `Interrupted.exit_code`: 130 for SIGINT, 143
for SIGTERM (128 + the signal's number), through `Exit`, which skips the interpreter's
teardown after a signal (with pydrake and matplotlib loaded it takes 0.5–1 s). A second
signal of the same kind ends the process at once (the handler restores the default action
after the first).
"""

from __future__ import annotations

import contextlib
import os
import signal
from typing import Callable

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(BaseException):
    """A signal asked the script to end (module docstring)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.name = signal.Signals(signum).name
        self.exit_code = 128 + signum


_received: list[Interrupted] = []  # the first signal, once one came
_deferred: list[Callable | None] = []  # the innermost Deferred's callback last
_armed = [False]


def _OnSignal(signum, frame) -> None:
    signal.signal(signum, signal.SIG_DFL)  # a second one ends the process at once
    if not _received:
        _received.append(Interrupted(signum))
    if _deferred:
        if _deferred[-1] is not None:
            _deferred[-1](signal.Signals(signum).name)
        return
    if not _armed[0]:  # nothing held yet: end now (os.write: no buffered stream re-entered)
        os.write(2, f"interrupted by {signal.Signals(signum).name}\n".encode())
        os._exit(128 + signum)
    raise Interrupted(signum)


def Install() -> None:
    """Handles SIGINT and SIGTERM as the module docstring says (main thread only); until
    `Arm()` a signal ends the process at once."""
    _armed[0] = False
    for sig in SIGNALS:
        signal.signal(sig, _OnSignal)


def Arm() -> None:
    """From here a signal outside `Deferred` raises `Interrupted` (the script now holds
    something its `finally` blocks release, or results to keep)."""
    _armed[0] = True


def Cause(error: BaseException) -> Interrupted | None:
    """The `Interrupted` that `error` is, or was raised from (a library may turn it into its
    own exception), else None."""
    seen = set()
    while error is not None and id(error) not in seen:
        if isinstance(error, Interrupted):
            return error
        seen.add(id(error))
        error = error.__cause__ or error.__context__
    return None


def Received() -> Interrupted | None:
    """The first signal received since `Install`, as an `Interrupted` (None: none yet)."""
    return _received[0] if _received else None


def Check() -> None:
    """Raises the received signal's `Interrupted` (a safe point of a `Deferred` loop)."""
    if _received:
        raise _received[0]


@contextlib.contextmanager
def Deferred(callback: Callable[[str], None] | None = None):
    """Within the block a signal calls `callback(name)` (if given) instead of raising."""
    _deferred.append(callback)
    try:
        yield
    finally:
        _deferred.pop()


def Exit(code: int) -> None:
    """Ends the script with `code`: `sys.exit`, or after a signal `os._exit` once stdout and
    stderr are flushed and multiprocessing's exit hooks have run (every file is written and
    every lock released by then)."""
    import sys

    if not _received:
        sys.exit(code)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    util = sys.modules.get("multiprocessing.util")
    if util is not None:  # unlink its semaphores (else its resource tracker warns of leaks)
        try:
            util._exit_function()
        except Exception:
            pass
    os._exit(code)
