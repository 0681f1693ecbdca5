"""The one registry of solution methods, shared by the CLI, the Python API and the
experiment runner.

Each method takes an instance and an objective (plus its own options) and returns a
:class:`mdcopt.result.Result` scored by the evaluator. Modules are imported when a
method runs, not when mdcopt is imported.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from importlib import import_module
from typing import Any

from mdcopt.errors import OptionError
from mdcopt.instance import Instance
from mdcopt.result import OBJECTIVES, Objective, Result


@dataclass(frozen=True)
class Method:
    """A registered solution method.

    ``target`` is ``"module:function"``; ``fixed`` are keyword options the name
    implies (``sc-mdc-ta-strict`` is SC-MDC-TA with ``strict=True``).
    """

    name: str
    summary: str
    target: str
    fixed: tuple[tuple[str, Any], ...] = ()
    kind: str = "heuristic"

    def load(self) -> Callable[..., Result]:
        """Import and return the solver function."""
        module, func = self.target.split(":")
        return getattr(import_module(module), func)


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method("sc-mdc-ta", "SC-MDC-TA, the paper's algorithm (literal)",
               "mdcopt.heuristics.sc_mdc_ta:solve_sc_mdc_ta"),
        Method("sc-mdc-ta-strict", "SC-MDC-TA without the fallback: breaks no constraint",
               "mdcopt.heuristics.sc_mdc_ta:solve_sc_mdc_ta", (("strict", True),)),
        Method("cd-mdc-ta", "CD-MDC-TA, the paper's closest-distance benchmark",
               "mdcopt.heuristics.cd_mdc_ta:solve_cd_mdc_ta"),
        Method("ortools", "OR-Tools routing, guided local search (no bound)",
               "mdcopt.models.routing:solve_ortools", kind="incumbent"),
        Method("pyvrp", "PyVRP, hybrid genetic search (no bound; makespan by descending caps)",
               "mdcopt.models.pyvrp_search:solve_pyvrp", kind="incumbent"),
        Method("exact", "exact: proven optimum, or best plan with a proven bound",
               "mdcopt.models.exact:solve_exact", kind="exact"),
    )
}


def solve(instance: Instance, method: str = "sc-mdc-ta", objective: Objective = "avg",
          **options: Any) -> Result:
    """Solve ``instance`` with a registered method.

    Parameters
    ----------
    instance
        The problem.
    method
        A name in :data:`METHODS`.
    objective
        ``"avg"`` (eq. 15) or ``"makespan"``.
    **options
        The method's own options (e.g. ``time_limit_s`` for exact methods).

    Returns
    -------
    Result
        Scored by :func:`mdcopt.evaluator.evaluate`.

    Raises
    ------
    OptionError
        For an unknown method, objective or option of the method.
    """
    if method not in METHODS:
        raise OptionError(f"unknown method {method!r} (known: {', '.join(METHODS)})", "method")
    if objective not in OBJECTIVES:
        raise OptionError(f"must be one of {', '.join(OBJECTIVES)}", "objective")
    entry = METHODS[method]
    func = entry.load()
    accepted = set(inspect.signature(func).parameters) - {"instance", "objective"}
    accepted -= {name for name, _ in entry.fixed}
    for name in options:
        if name not in accepted:
            raise OptionError(f"{method} takes no option {name!r} (it takes: "
                              f"{', '.join(sorted(accepted)) or 'none'})", name)
    return func(instance, objective=objective, **dict(entry.fixed), **options)
