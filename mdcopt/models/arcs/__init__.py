"""The arc model with lazily added cuts, for large UAV classes.

* :mod:`~mdcopt.models.arcs.model` — the Pyomo model (:func:`build_arc_model`) and plans
  in its terms;
* :mod:`~mdcopt.models.arcs.cuts` — subtour, deadline and energy cuts and their
  separation;
* :mod:`~mdcopt.models.arcs.driver` — the root LP and the branches on the number of
  routes.
"""

from mdcopt.models.arcs.driver import solve_arcs
from mdcopt.models.arcs.model import build_arc_model

__all__ = ["build_arc_model", "solve_arcs"]
