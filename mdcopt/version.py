"""The version a result is made with: the package's, and the git commit when mdcopt runs
from a checkout (a result must say which code made it; a release number alone does not
name the commit of an editable install)."""

from __future__ import annotations

import subprocess
from functools import lru_cache
from pathlib import Path

from mdcopt import __version__


@lru_cache(maxsize=1)
def mdcopt_version() -> str:
    """``__version__``, plus ``+g<commit>`` when run from a git checkout (and
    ``.dirty`` when tracked files differ from that commit).

    Examples: ``0.4.0`` (an installed release), ``0.4.0+g1a2b3c4d5e6f`` (a checkout).
    """
    source = Path(__file__).resolve().parent.parent
    if not (source / ".git").exists():
        return __version__
    try:
        commit = _git(source, "rev-parse", "--short=12", "HEAD")
        dirty = _git(source, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return __version__
    return f"{__version__}+g{commit}" + (".dirty" if dirty else "")


def _git(cwd: Path, *args: str) -> str:
    done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=10, check=True)
    return done.stdout.strip()
