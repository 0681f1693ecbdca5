"""HiGHS (through Pyomo's persistent ``appsi_highs`` interface) set up for proofs.

Every integer solve whose bound mdcopt reports as proven goes through
:func:`exact_highs`, so that the tolerances below hold for all of them.
"""

from __future__ import annotations

from typing import Any

HIGHS_EXACT_OPTIONS = {"mip_abs_gap": 0.0, "mip_feasibility_tolerance": 1e-9,
                       "primal_feasibility_tolerance": 1e-9}
"""HiGHS's defaults stop at an absolute gap of 1e-6 and let a continuous makespan
undercut the real one by its 1e-6 feasibility tolerance; optimality claims need less."""


def exact_highs() -> Any:
    """A persistent HiGHS solver with zero gaps and 1e-9 tolerances; solutions are
    loaded by the caller (``load_solution`` is off)."""
    from pyomo.contrib.appsi.solvers import Highs

    opt = Highs()
    opt.config.mip_gap = 0.0
    opt.config.load_solution = False
    opt.highs_options = dict(HIGHS_EXACT_OPTIONS)
    return opt
