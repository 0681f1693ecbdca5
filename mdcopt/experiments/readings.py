"""The readings study: SC-MDC-TA and CD-MDC-TA under each defensible reading of the paper.

A :class:`Reading` is a set of options of the heuristics (``timing``, CD's ``order``)
and, for the parameters the paper leaves open, of the scenario (coverage radius,
deadline slack). Readings that keep the scenario share the paper cell's scenario, so
its exact optimum (computed once, in the ``paper`` reading's rows) scores them; a
reading that changes the scenario is another scenario and has no optimum of its own
in the sweep (its heuristics' reduction is still measured). ``paper/heuristics.md``
says what each reading means.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from mdcopt.generator import ScenarioConfig

HEURISTICS = ("sc-mdc-ta", "sc-mdc-ta-strict", "cd-mdc-ta")
PAPER = "paper"


@dataclass(frozen=True)
class Reading:
    """One reading: its name, what it says, the methods it re-runs and their options."""

    name: str
    summary: str
    methods: tuple[str, ...] = HEURISTICS
    options: tuple[tuple[str, Any], ...] = ()
    coverage_radius_m: float | None = None
    deadline_slack: str | None = None
    sc_from: str | None = None  # a CD-only reading: whose SC-MDC-TA rows it is compared with

    @property
    def scenario(self) -> str:
        """The scenario's name: ``paper`` when the reading keeps the cell's scenario."""
        return self.name if self.changes_scenario else PAPER

    @property
    def changes_scenario(self) -> bool:
        """Whether the reading generates another scenario than the paper cell's."""
        return self.coverage_radius_m is not None or self.deadline_slack is not None

    def config(self, base: ScenarioConfig) -> ScenarioConfig:
        """The scenario of a cell under this reading."""
        changes: dict[str, Any] = {}
        if self.coverage_radius_m is not None:
            changes["coverage_radius_m"] = self.coverage_radius_m
        if self.deadline_slack is not None:
            changes["deadline_slack"] = self.deadline_slack
        return replace(base, **changes)

    def method_options(self, method: str) -> dict[str, Any]:
        """The options of ``method`` under this reading (``order`` is CD-MDC-TA's)."""
        return {k: v for k, v in self.options
                if k != "order" or method == "cd-mdc-ta"}



READINGS: tuple[Reading, ...] = (
    Reading(PAPER, "continuous events, CD-MDC-TA UAV-first, the coverage radius and "
            "deadlines of paper/scenarios.md (mdcopt's defaults)"),
    *(Reading(f"slots-{s:g}", f"time slots of {s:g} s (Algorithm 1 slot by slot)",
              options=(("timing", f"slots:{s:g}"),)) for s in (1.0, 5.0, 10.0)),
    Reading("rounds", "synchronous rounds: every UAV decides together",
            options=(("timing", "rounds"),)),
    Reading("cd-task-first", "CD-MDC-TA gives each task, in order, to its closest idle UAV",
            methods=("cd-mdc-ta",), options=(("order", "task-first"),), sc_from=PAPER),
    Reading("rounds-cd-task-first", "synchronous rounds and CD-MDC-TA task-first",
            methods=("cd-mdc-ta",), options=(("timing", "rounds"), ("order", "task-first")),
            sc_from="rounds"),
    # The generator's radius is 1200 m, raised where a task would be covered by no UAV
    # (1520 m from the edge); 600 and 900 m leave tasks uncovered in most scenarios, so
    # the study widens it: 1600 m (every cell), 2200 m (beyond the area's diagonal: the
    # coverage check never binds).
    *(Reading(f"coverage-{r:g}", f"coverage radius {r:g} m for every UAV",
              coverage_radius_m=r) for r in (1600.0, 2200.0)),
    *(Reading(f"slack-{s}", f"deadline slack {s} times the witness mission",
              deadline_slack=s) for s in ("0.5-1", "2-4")),
)
"""Every reading; ``paper`` first (the sweep's rows of the paper cells)."""

BY_NAME = {r.name: r for r in READINGS}
STUDY = tuple(r for r in READINGS if r.name != PAPER)
"""The readings the study adds to the paper reading's rows."""
