"""A run's results folder: checked before any work, owned by one run at a time, written
atomically.

- `ResultsFolder(path).Acquire(label)` refuses, naming the path, a folder that is an existing
  file, cannot be created or is not writable; refuses a second live owner (simulate, a sweep,
  a tuning or the reproduction) of the same folder; removes the temporaries a killed writer
  left; and clears the previous run's result files (`clear=False`: a sweep's or a study's
  folder keeps them), so that a stale `summary.json` can never sit beside a new, truncated
  `log.npz`.
- Ownership is an exclusive `fcntl.flock` on the lock file `.run.lock`, held for the owner's
  life: the kernel drops it when the owner dies, so a lock file left by a dead process is
  taken over, and taking it is one atomic call, so any number of racers get one owner. The
  file records the owner (pid, host, label, start) for the refusal's message.
- Every file is written to a temporary name in the folder (`.<stem>-<8 hex>.tmp<suffix>`,
  created with the user's umask) and renamed into place (`os.replace` is atomic on one file
  system): a reader sees the old file or the new one, never half of one. `summary.json` is
  written last.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import secrets
import socket
import tempfile
import time
from pathlib import Path

import numpy as np

from pa10_drake.common.config_check import ConfigError

LOCK_NAME = ".run.lock"
# What a run writes (and so what the next run into the same folder clears first).
RESULT_FILES = ("summary.json", "log.npz", "scenario.yaml", "replay.html")
RESULT_GLOBS = ("*.png",)
# Temporaries a killed writer may leave: this module's (any name), and the mkstemp names of
# earlier versions (`.log-k2j4_x9a.npz`) for the files a run writes.
TEMPORARY_GLOBS = (".*-????????.tmp.*", ".write-test-*", ".*-*.png",
                   *(f".{Path(n).stem}-*{Path(n).suffix}" for n in RESULT_FILES))


class ResultsFolder:
    """One run's output folder (module docstring)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._lock_fd: int | None = None

    def Check(self) -> None:
        """Raises ConfigError (naming the path) unless the folder exists or can be created,
        and is writable; creates it."""
        p = self.path
        if p.exists() and not p.is_dir():
            raise ConfigError(f"--out {p}: is an existing file, not a folder; give a folder "
                              f"path (it is created if missing)")
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise ConfigError(f"--out {p}: cannot create the folder ({e.strerror}); give a "
                              f"writable location") from None
        try:
            with tempfile.NamedTemporaryFile(dir=p, prefix=".write-test-"):
                pass
        except OSError as e:
            raise ConfigError(f"--out {p}: is not writable ({e.strerror}); give a writable "
                              f"folder") from None

    def Acquire(self, label: str, *, clear: bool = True) -> None:
        """Check, take the lock (refusing a live owner), remove stale temporaries and (if
        `clear`) the previous results."""
        if self._lock_fd is not None:
            return
        self.Check()
        lock = self.path / LOCK_NAME
        while True:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                other = _ReadOwner(lock)
                raise ConfigError(
                    f"--out {self.path}: another run is writing there (pid "
                    f"{other.get('pid', '?')}, {other.get('label', '?')}, started "
                    f"{other.get('started', '?')}); wait for it or choose another "
                    f"folder") from None
            except OSError as e:
                os.close(fd)
                raise ConfigError(f"--out {self.path}: cannot take the lock {lock} "
                                  f"({e.strerror})") from None
            # Locked; but the owner before may have removed the file (Release) between our
            # open and our flock: then the lock is on a file no one else will open. Retry.
            try:
                if os.stat(lock).st_ino == os.fstat(fd).st_ino:
                    break
            except FileNotFoundError:
                pass
            os.close(fd)
        record = {"pid": os.getpid(), "host": socket.gethostname(), "label": label,
                  "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(record).encode(), 0)
        self._lock_fd = fd
        self.RemoveTemporaries()
        if clear:
            self.ClearPrevious()

    def Release(self) -> None:
        """Removes the lock file, then lets go of the lock (the order keeps one owner)."""
        if self._lock_fd is not None:
            (self.path / LOCK_NAME).unlink(missing_ok=True)
            os.close(self._lock_fd)
            self._lock_fd = None

    def ClearPrevious(self) -> None:
        """Removes what an earlier run wrote here (only the result files, nothing else)."""
        for name in RESULT_FILES:
            (self.path / name).unlink(missing_ok=True)
        for pattern in RESULT_GLOBS:
            for f in self.path.glob(pattern):
                f.unlink(missing_ok=True)

    def RemoveTemporaries(self) -> None:
        """Removes the temporaries of writers that were killed (the lock is held: no live
        writer has any here)."""
        for pattern in TEMPORARY_GLOBS:
            for f in self.path.glob(pattern):
                if f.is_file():
                    f.unlink(missing_ok=True)

    @contextlib.contextmanager
    def Atomic(self, name: str):
        """Yields a temporary path in the folder; renamed to `name` when the block ends
        without an exception (and removed if it raised). The file is created with mode 0666
        less the umask, as `open` would create `name` itself."""
        stem, suffix = Path(name).stem, Path(name).suffix
        while True:
            tmp = self.path / f".{stem}-{secrets.token_hex(4)}.tmp{suffix}"
            try:
                os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC,
                                 0o666))
                break
            except FileExistsError:  # pragma: no cover - 1 in 4e9
                continue
        try:
            yield tmp
            os.replace(tmp, self.path / name)
        finally:
            tmp.unlink(missing_ok=True)

    def WriteText(self, name: str, text: str) -> None:
        with self.Atomic(name) as tmp:
            tmp.write_text(text)

    def WriteNpz(self, name: str, arrays: dict) -> None:
        with self.Atomic(name) as tmp:
            with open(tmp, "wb") as f:
                np.savez_compressed(f, **arrays)


def _ReadOwner(lock: Path) -> dict:
    """The record in a lock file held by another process ({} if unreadable; its owner may be
    writing it this very moment, so an empty file is read again a few times)."""
    for _ in range(20):
        try:
            text = lock.read_text()
        except OSError:
            return {}
        if text.strip():
            try:
                other = json.loads(text)
            except ValueError:
                return {}
            return other if isinstance(other, dict) else {}
        time.sleep(0.01)
    return {}
