"""Reading a user's input file (a scenario, a fragment, a sweep or tuning spec) safely.

`ReadInputFile(path)` reads only a regular file, and at most `MAX_INPUT_BYTES`: a FIFO would
block the open forever and `/dev/zero` would fill the memory. The file is opened with
`O_NONBLOCK` (a FIFO's open returns at once) and checked with `fstat` on the open
descriptor, so what is checked is what is read. Every refusal is a ConfigError naming the
file.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from pa10_drake.common.config_check import ConfigError

# [bytes] the largest input file read (the shipped scenario files are < 10 kB each)
MAX_INPUT_BYTES = 4 * 1024 * 1024

_KINDS = ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISSOCK, "a socket"))


def ReadInputFile(path: str | Path, what: str = "a YAML file",
                  limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of the regular file `path`; ConfigError naming it when it is missing, not a
    regular file (`what` says what to give instead), unreadable, or larger than `limit`."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory; give {what}") from None
    except OSError as e:
        raise ConfigError(f"{path}: cannot be read ({e.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = next((name for test, name in _KINDS if test(mode)), "not a regular file")
            raise ConfigError(f"{path}: is {kind}, not a regular file; give {what}")
        chunks, size = [], 0
        while size <= limit:
            try:
                chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            except OSError as e:
                if e.errno == errno.EINTR:  # pragma: no cover - retried by Python itself
                    continue
                raise ConfigError(f"{path}: cannot be read ({e.strerror})") from None
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise ConfigError(f"{path}: is larger than {limit // (1024 * 1024)} MiB; an input "
                              f"file this big is not {what}")
        return b"".join(chunks)
    finally:
        os.close(fd)
