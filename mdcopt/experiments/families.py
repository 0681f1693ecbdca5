"""The paper's four experiment families (Section IV) and their 12 cells.

Each family varies one factor and keeps the paper's defaults elsewhere. The paper does
not state the defaults of each family; its numbers hint at them: the 24.2 % time
reduction recurs for hover 0-5 s, corner take-off and random tasks with 4 UAVs, so that
is the default of the hover, take-off and distribution families; the UAV-number
family's 4-UAV cell repeats the centre take-off's 15.2 %, so the UAV family takes off
from the centre. Every scenario has n = 50 tasks (the paper's n) unless ``tasks`` says
otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

from mdcopt.generator import ScenarioConfig


@dataclass(frozen=True)
class Cell:
    """One cell of a family: its label, and the scenario it generates."""

    family: str
    cell: str
    hover: str = "0-5"
    takeoff: str = "corners"
    distribution: str = "random"
    uavs: int = 4
    tasks: int | None = None  # None: the sweep's n
    collection_radius_m: float = 0.0

    def config(self, tasks: int) -> ScenarioConfig:
        """The scenario's parameters."""
        return ScenarioConfig(tasks=self.tasks or tasks, uavs=self.uavs, takeoff=self.takeoff,
                              distribution=self.distribution, hover=self.hover,
                              collection_radius_m=self.collection_radius_m)


CELLS: tuple[Cell, ...] = (
    Cell("hover", "none", hover="none"),
    Cell("hover", "0-5", hover="0-5"),
    Cell("hover", "10-30", hover="10-30"),
    Cell("takeoff", "center", takeoff="center"),
    Cell("takeoff", "corners", takeoff="corners"),
    Cell("takeoff", "edge", takeoff="edge"),
    Cell("distribution", "random", distribution="random"),
    Cell("distribution", "uniform", distribution="uniform"),
    Cell("distribution", "clustered", distribution="clustered"),
    Cell("uavs", "2", takeoff="center", uavs=2),
    Cell("uavs", "3", takeoff="center", uavs=3),
    Cell("uavs", "4", takeoff="center", uavs=4),
)

GAP_CURVE_N = tuple(range(5, 55, 5))
GAP_CURVE: tuple[Cell, ...] = tuple(Cell("gap-vs-n", str(n), tasks=n) for n in GAP_CURVE_N)
"""Not in the paper: each heuristic's gap to the optimum against n (m = 4, corners)."""

COLLECTION_RADII_M = (0.0, 25.0, 50.0, 100.0)
COLLECTION: tuple[Cell, ...] = tuple(Cell("collection", f"{r:g}", collection_radius_m=r)
                                     for r in COLLECTION_RADII_M)
"""Not in the paper: hover points within a collection radius (corners, n = 50). The four
radii share their scenarios (one seed stream), so the optimum's shortening is paired."""

PAPER_REDUCTIONS: dict[tuple[str, str], tuple[float, float]] = {
    ("hover", "none"): (19.7, 19.9), ("hover", "0-5"): (24.2, 25.5),
    ("hover", "10-30"): (10.9, 13.6),
    ("takeoff", "center"): (15.2, 16.0), ("takeoff", "corners"): (24.2, 25.5),
    ("takeoff", "edge"): (5.3, 5.6),
    ("distribution", "random"): (24.2, 25.5), ("distribution", "uniform"): (5.6, 5.9),
    ("distribution", "clustered"): (11.0, 11.6),
    ("uavs", "2"): (4.2, 4.2), ("uavs", "3"): (-4.6, -4.9), ("uavs", "4"): (15.2, 16.0),
}
"""The paper's reductions of SC-MDC-TA against CD-MDC-TA, % (completion time, energy)."""

SEED_STRIDE = 1000
"""The scenario seed of (cell k, seed s) is ``k * SEED_STRIDE + s``: cells never share one."""


def cell_seed(cell: Cell, seed: int) -> int:
    """The generator seed of a cell's ``seed``-th scenario (the collection cells share
    the stream of the first of them)."""
    cells = (*CELLS, *GAP_CURVE, COLLECTION[0])
    first = COLLECTION[0] if cell in COLLECTION else cell
    return cells.index(first) * SEED_STRIDE + seed
