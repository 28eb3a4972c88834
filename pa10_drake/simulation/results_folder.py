"""A run's results folder: checked before any work, owned by one run at a time, written
atomically.

- `ResultsFolder(path).Acquire(label)` refuses, naming the path, a folder that is an existing
  file, cannot be created or is not writable; refuses a second live run into the same folder
  (a lock file `.run.lock` holds the owner's pid, label and start time; a lock whose pid is
  gone is taken over); and clears the previous run's result files, so that a stale
  `summary.json` can never sit beside a new, truncated `log.npz`.
- Every file is written to a temporary name in the folder and renamed into place
  (`os.replace` is atomic on one file system): a reader sees the old file or the new one,
  never half of one. `summary.json` is written last.
"""

from __future__ import annotations

import contextlib
import json
import os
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


def _PidAlive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class ResultsFolder:
    """One run's output folder (module docstring)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self._locked = False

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

    def Acquire(self, label: str) -> None:
        """Check, take the lock (refusing a live owner) and clear the previous results."""
        if self._locked:
            return
        self.Check()
        lock = self.path / LOCK_NAME
        record = {"pid": os.getpid(), "host": socket.gethostname(), "label": label,
                  "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        for _ in range(2):
            try:
                fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    other = json.loads(lock.read_text())
                except (OSError, ValueError):
                    other = {}
                pid = int(other.get("pid", -1)) if str(other.get("pid", "")).isdigit() else -1
                if pid > 0 and pid != os.getpid() and _PidAlive(pid):
                    raise ConfigError(
                        f"--out {self.path}: another run is writing there (pid {pid}, "
                        f"{other.get('label', '?')}, started {other.get('started', '?')}); "
                        f"wait for it or choose another folder") from None
                lock.unlink(missing_ok=True)  # a stale lock: its owner is gone
                continue
            with os.fdopen(fd, "w") as f:
                json.dump(record, f)
            self._locked = True
            break
        else:
            raise ConfigError(f"--out {self.path}: cannot take the lock {lock}")
        self.ClearPrevious()

    def Release(self) -> None:
        if self._locked:
            (self.path / LOCK_NAME).unlink(missing_ok=True)
            self._locked = False

    def ClearPrevious(self) -> None:
        """Removes what an earlier run wrote here (only the result files, nothing else)."""
        for name in RESULT_FILES:
            (self.path / name).unlink(missing_ok=True)
        for pattern in RESULT_GLOBS:
            for f in self.path.glob(pattern):
                f.unlink(missing_ok=True)

    @contextlib.contextmanager
    def Atomic(self, name: str):
        """Yields a temporary path in the folder; renamed to `name` when the block ends
        without an exception (and removed if it raised)."""
        suffix = Path(name).suffix
        fd, tmp = tempfile.mkstemp(dir=self.path, prefix=f".{Path(name).stem}-", suffix=suffix)
        os.close(fd)
        tmp = Path(tmp)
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
