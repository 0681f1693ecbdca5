"""Pricing and enumeration for one UAV class, whatever its size.

A class of at most :data:`SUBSET_DP_MAX_TASKS` tasks has the full subset table (exact
pricing and enumeration by table look-ups); a larger one the ng-route relaxation (a
valid lower bound on every elementary route's reduced cost) plus elementary labeling
(usable routes for the LP, and the enumeration pruned by the ng completion bounds).
"""

from __future__ import annotations

from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import ClassData
from mdcopt.models.routes.labeling import Labeling, LabelLimit, PricingQuery, Route
from mdcopt.models.routes.ng import NgRelaxation
from mdcopt.models.routes.subset_table import SUBSET_DP_MAX_TASKS, SubsetTable

PRICE_COLUMNS = 40
"""New columns per slot and pricing round."""

ENUMERATION_LABELS = 3_000_000
"""Labels one enumeration may create before it gives up (memory: a few GiB)."""


class ClassPricer:
    """Routes of class ``cls`` priced or enumerated at given duals."""

    def __init__(self, data: ClassData, cls: int, budget: TimeBudget):
        self.data, self.cls = data, cls
        small = 0 < data.size <= SUBSET_DP_MAX_TASKS
        self.table = SubsetTable(data, budget) if small else None
        self.ng = NgRelaxation(data) if not small and data.size else None

    @property
    def method(self) -> str:
        """How this class is priced."""
        return "subset DP" if self.table is not None else "ng-route pricing"

    def price(self, query: PricingQuery, budget: TimeBudget) -> list[tuple[float, Route]]:
        """Routes with negative reduced cost, most negative first. The first one's
        reduced cost is a lower bound on every elementary route's (exact for the
        table; the ng relaxation's minimum otherwise); none means none below 0."""
        if self.table is not None:
            return self.table.routes_below(self.cls, query.duals, query.mu, query.weight,
                                           query.threshold, limit=PRICE_COLUMNS)
        if self.ng is None:
            return []
        found = self.ng.price(self.cls, query.duals, query.mu, query.weight,
                              limit=PRICE_COLUMNS)
        found += Labeling(self.data, self.cls, query, keep_per_node=6,
                          budget=budget).run()[:PRICE_COLUMNS]
        found.sort(key=lambda item: item[0])
        return found

    def enumerate(self, query: PricingQuery, budget: TimeBudget,
                  limit: int | None = None) -> list[Route]:
        """Every task set's cheapest route with reduced cost <= ``query.threshold``
        (with ``limit``: only the ``limit`` cheapest, table classes only, no proof).

        Raises
        ------
        LabelLimit
            If the labeling needs more than :data:`ENUMERATION_LABELS` labels.
        TimeUp
            If the budget runs out.
        """
        if self.table is not None:
            found = self.table.routes_below(self.cls, query.duals, query.mu, query.weight,
                                            query.threshold, limit=limit,
                                            max_cost_s=query.max_cost_s, budget=budget)
            return [route for _, route in found]
        if limit is not None or self.ng is None:
            return []
        bounds = self.ng.completion_bounds(query.duals, query.mu, query.weight)
        labels = Labeling(self.data, self.cls, query, same_set_only=True,
                          max_labels=ENUMERATION_LABELS, budget=budget, ng=self.ng,
                          ng_bounds=bounds)
        return [route for _, route in labels.run()]


__all__ = ["ClassPricer", "LabelLimit"]
