"""mdcopt_version: the package version, and the commit of a checkout."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

from mdcopt import __version__
from mdcopt.version import mdcopt_version

ROOT = Path(__file__).resolve().parents[1]


def test_a_checkout_names_its_commit():
    version = mdcopt_version()
    assert version.startswith(__version__)
    if (ROOT / ".git").exists():
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                              text=True, check=True).stdout.strip()
        match = re.fullmatch(re.escape(__version__) + r"\+g([0-9a-f]{12})(\.dirty)?", version)
        assert match and head.startswith(match.group(1))
