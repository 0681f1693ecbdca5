"""mdcopt: exact and heuristic task allocation for UAV-assisted maritime data collection."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("mdcopt")
except PackageNotFoundError:  # run from a source tree that is not installed
    __version__ = "0+unknown"
