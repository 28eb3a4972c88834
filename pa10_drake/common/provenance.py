"""What a run ran with: package versions and the code's git commit (`summary.json` `versions`)."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from importlib import metadata

from pa10_drake.common.pa10 import REPO_DIR


def _Version(distribution: str) -> str | None:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def _Git(*args: str) -> str | None:
    # GIT_OPTIONAL_LOCKS=0: `git status` must not take the index lock (a git killed with its
    # run would leave the lock behind, and a user's own git would find it taken)
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0")
    try:
        out = subprocess.run(["git", *args], cwd=REPO_DIR, capture_output=True, text=True,
                             timeout=10, env=env)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def Versions() -> dict:
    """{python, drake, numpy, pyyaml, pa10_drake, git_commit, git_dirty} (None if unknown)."""
    commit = _Git("rev-parse", "HEAD")
    status = _Git("status", "--porcelain", "--untracked-files=no") if commit else None
    return {
        "python": platform.python_version(),
        "drake": _Version("drake"),
        "numpy": _Version("numpy"),
        "pyyaml": _Version("PyYAML"),
        "pa10_drake": _Version("pa10_drake"),
        "git_commit": commit,
        "git_dirty": bool(status) if status is not None else None,
    }
