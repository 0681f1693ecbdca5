"""The route model: set partitioning over the routes of each UAV class.

* :mod:`~mdcopt.models.routes.labeling` — routes, pricing queries, elementary labeling;
* :mod:`~mdcopt.models.routes.subset_table` and :mod:`~mdcopt.models.routes.ng` — the
  subset DP and the ng-route relaxation, used by
  :class:`~mdcopt.models.routes.pricer.ClassPricer`, one per class;
* :mod:`~mdcopt.models.routes.master` — the master LP (highspy) and the integer master
  (Pyomo, or highspy arrays for HiGHS);
* :mod:`~mdcopt.models.routes.driver` — column generation, enumeration, proof.
"""

from mdcopt.models.routes.driver import solve_routes

__all__ = ["solve_routes"]
