"""mdcopt: exact and heuristic task allocation for UAV-assisted maritime data collection."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mdcopt.instance import Instance
    from mdcopt.plan import Plan
    from mdcopt.result import Objective, Result

try:
    __version__ = version("mdcopt")
except PackageNotFoundError:  # run from a source tree that is not installed
    __version__ = "0+unknown"


def refine(instance: Instance, plan: Plan, objective: Objective = "avg",
           method: str = "refine") -> Result:
    """Best hover points for a plan's fixed routes: :func:`mdcopt.hover.refine`
    (imported when called, since cvxpy loads slowly)."""
    from mdcopt.hover import refine as refine_points

    return refine_points(instance, plan, objective, method)
