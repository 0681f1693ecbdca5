"""Loading the scripts of ``benchmarks/`` as modules."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

import pytest

BENCHMARKS = Path(__file__).parents[2] / "benchmarks"


def load_benchmark(name: str) -> ModuleType:
    """The script ``benchmarks/<name>.py`` as a module (the scripts import each other by
    name, so their folder is on the path while it loads)."""
    sys.path.insert(0, str(BENCHMARKS))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(BENCHMARKS))


@pytest.fixture(scope="module")
def check() -> ModuleType:
    """``benchmarks/check_optima.py``."""
    return load_benchmark("check_optima")


@pytest.fixture(scope="module")
def exact() -> ModuleType:
    """``benchmarks/exact.py``."""
    return load_benchmark("exact")
