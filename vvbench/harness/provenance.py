"""Provenance of a campaign: versions, machine and commit, as row columns."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from pathlib import Path


@functools.lru_cache(maxsize=1)
def provenance() -> dict:
    """Columns that say where and with what a campaign ran.

    ``git_commit`` is the commit of the vvbench source tree, with ``-dirty``
    when it has uncommitted changes, or ``None`` for an install without git.
    """
    import numpy

    import vvbench

    return {
        "vvbench_version": vvbench.__version__,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "machine": machine(),
        "git_commit": git_commit(Path(vvbench.__file__).resolve().parent),
    }


def machine() -> str:
    """The host, its architecture, OS and core count, in one string."""
    return f"{platform.node()} {platform.machine()} {platform.system()} {os.cpu_count()} cores"


def git_commit(path: Path) -> str | None:
    """Commit of the git tree holding ``path``, ``-dirty`` if it has changes."""
    def git(*args):
        return subprocess.run(["git", "-C", str(path), *args], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()

    try:
        commit = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    return commit + ("-dirty" if dirty else "")


