"""`Compiled`, the one decorator of the controllers' compiled laws: numba's `njit(cache=True)`
with a cache that any edit of a compiled source invalidates (and `Inline` for tiny helpers).

A law is written once, in NumPy that numba compiles; the decorated function is what runs, and
its `py_func` is the same source uncompiled (as is the whole package under `NUMBA_DISABLE_JIT=1`).

numba keys a function's on-disk cache on its own file only, so a tick compiled in one module
keeps a stale copy of a law it calls from another module after that law is edited. Here the
cache of every function in `pa10_drake/common`, `control` and `model` is keyed on the contents
of all three folders instead (one hash at import, ~1 ms).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba
from numba.core import caching

_PACKAGE = Path(__file__).resolve().parents[1]
_FOLDERS = ("common", "control", "model")


def _SourcesHash() -> str:
    hasher = hashlib.sha256()
    for folder in _FOLDERS:
        for path in sorted((_PACKAGE / folder).glob("*.py")):
            hasher.update(path.name.encode())
            hasher.update(path.read_bytes())
    return hasher.hexdigest()


_STAMP = _SourcesHash()


class _PackageCacheLocator(caching.InTreeCacheLocator):
    """numba's in-tree cache (`__pycache__`), stamped with the hash of all compiled sources."""

    def get_source_stamp(self):
        return _STAMP

    @classmethod
    def from_function(cls, py_func, py_file):
        path = Path(py_file).resolve()
        if path.parent.parent != _PACKAGE or path.parent.name not in _FOLDERS:
            return None
        return super().from_function(py_func, py_file)


_IMPL = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # numba < 0.68: _CacheImpl
if _PackageCacheLocator not in _IMPL._locator_classes:
    _IMPL._locator_classes.insert(0, _PackageCacheLocator)

# The decorator: compiled (no Python objects), cached on disk.
Compiled = numba.njit(cache=True)
# A tiny helper (3-vector arithmetic) that numba inlines into the compiled code calling it:
# compiled as part of its callers (half their compile time, measured), no cache of its own.
Inline = numba.njit(inline="always")


def Bound(function, *example_args):
    """`function` compiled for the argument types of `example_args` (loaded or compiled now,
    with that call), as a callable that skips numba's per-call type dispatch: a tick called
    with the same kinds of arrays every time saves ~4 µs a call on a large record argument
    (numba types a structured array field by field on every call). Arguments of other types
    must go through `function` itself. Under `NUMBA_DISABLE_JIT=1`, `function` itself."""
    function(*example_args)
    overloads = getattr(function, "overloads", None)
    if not overloads:  # numba disabled: a plain function
        return function
    types = tuple(function.typeof_pyval(a) for a in example_args)
    return overloads[types].entry_point if types in overloads else function
