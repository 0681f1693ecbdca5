"""Branches on how many routes each class flies, for the timed route LP.

The timed route LP (:mod:`mdcopt.models.routes.time_bound`) caps each class's routes
at its UAVs, and where a UAV may stay home its LP can fly a class's walks in part: on
``--deadline-slack 0.1-0.4``, clustered, seed 0 (four classes of one UAV each) the root
LP is 106.441 against a best plan of 114.225, while with the class of 33 tasks made to
fly its route it is 110.896, and with that class made to stay home the plans left are
all above the best one (``paper/exact.md``, section 4).

So the plans are split by their route counts: a branch (:class:`RouteCounts`) lets
class c fly between ``fewest[c]`` and ``most[c]`` routes, and splitting class c gives
the plans that fly all ``most[c]`` routes and those that fly fewer. Every plan is in
exactly one open branch of the tree (a closed one holds no plan below the best), so the
least bound over the open branches bounds the optimum. A branch's LP is the root's,
with the class rows' bounds changed (:meth:`WalkLP.set_counts`), priced on the coarse
grid from every walk found so far; its duals give the branch's bound by
:func:`mdcopt.models.routes.walk_lp.dual_bound` with the branch's counts, and the
enumeration then works in each open branch with its own duals and counts.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.classes import ClassData
from mdcopt.models.context import SolveContext
from mdcopt.models.routes.cap_walks import CapWalks
from mdcopt.models.routes.walk_lp import RouteCounts
from mdcopt.tolerances import proves

if TYPE_CHECKING:  # time_bound runs the tree
    from mdcopt.models.routes.time_bound import TimedRounds

COUNT_TIME_SHARE = 0.3
"""Share of the time left that growing the tree may take."""

MAX_BRANCH_LPS = 24
"""Branch LPs solved, at most."""

SHORTFALL = 0.1
"""A class is split only where its LP flies at least this many routes fewer than its
most: where it flies nearly all, the split lifted little, and its LPs are time the
enumeration needs (tight seed 0 from the centre with 4 UAVs flew 3.97 of 4 routes,
the split lifted 142.288 to 142.311; from the edge class 2 flew 0.942 of 1, 155.511 to
155.553; clustered, the first split was of a class flying 0.342 of its route, 106.441
to 110.896; ``paper/exact.md``, section 4)."""

SOURCE = "timed route LP, route-count branches"


@dataclass
class CountBranch:
    """One branch: its route counts, its column generation (None until it ran), the
    bound proven for its plans, and the routes of each class its LP flew last."""

    counts: RouteCounts
    rounds: TimedRounds | None
    bound_s: float
    usage: NDArray[np.float64]

    def split_class(self) -> int | None:
        """The class whose LP falls furthest short of its most routes, by at least
        :data:`SHORTFALL`, if any."""
        short = np.asarray(self.counts.most, dtype=float) - self.usage
        open_ = [c for c in range(short.size)
                 if self.counts.fewest[c] < self.counts.most[c] and short[c] >= SHORTFALL]
        return max(open_, key=lambda c: short[c]) if open_ else None


class CountTree:
    """The open branches on the route counts; the solve's bound is the least of theirs.

    Parameters
    ----------
    ctx
        The solve (its best plan closes branches; its bound is raised).
    datas
        The classes.
    root
        The root's column generation (its LP is reused for the branches).
    """

    def __init__(self, ctx: SolveContext, datas: list[ClassData], root: TimedRounds):
        self.ctx, self.datas, self.root = ctx, datas, root
        self.open = [CountBranch(root.route_counts, root, root.best, root.lp.usage())]
        self.solved = 0

    def bound_s(self) -> float:
        """The least bound over the open branches (inf: none is open)."""
        return min((b.bound_s for b in self.open), default=np.inf)

    def grow(self, walks: list[tuple[int, CapWalks]], budget: TimeBudget) -> None:
        """Split the open branch of least bound that has a class to split, until none
        has, :data:`MAX_BRANCH_LPS` LPs are solved or ``budget`` runs out."""
        self.root.lp.budget = budget  # the branches' LP solves run within the tree's share
        with contextlib.suppress(TimeUp):
            while self.solved < MAX_BRANCH_LPS and not self.ctx.gap_closed:
                splittable = [b for b in self.open if b.split_class() is not None]
                if not splittable:
                    return
                self._split(min(splittable, key=lambda b: b.bound_s), walks, budget)

    def _split(self, branch: CountBranch, walks: list[tuple[int, CapWalks]],
               budget: TimeBudget) -> None:
        c = branch.split_class()
        assert c is not None
        children = [CountBranch(counts, None, branch.bound_s, np.asarray(counts.most, float))
                    for counts in branch.counts.split(c)]
        self.open.remove(branch)
        self.open.extend(children)
        try:
            for child in children:
                self._solve(child, walks, budget)
        except TimeUp:
            if any(child.rounds is None or child.rounds.duals is None for child in children):
                self.open = [b for b in self.open if b not in children] + [branch]
            raise
        finally:
            self._close()

    def _solve(self, branch: CountBranch, walks: list[tuple[int, CapWalks]],
               budget: TimeBudget) -> None:
        """The branch's column generation, from every walk found so far."""
        lp = self.root.lp
        lp.set_counts(branch.counts)
        branch.rounds = dataclasses.replace(
            self.root, source=SOURCE, counts=branch.counts, report=self._reporter(branch),
            best=-np.inf, value=np.inf, given=[], duals=None)
        self.solved += 1
        branch.rounds.run(walks, budget)
        branch.usage = lp.usage()

    def _reporter(self, branch: CountBranch) -> Callable[[float, str], None]:
        def report(bound_s: float, source: str) -> None:
            branch.bound_s = max(branch.bound_s, bound_s)
            self._close(source)
        return report

    def _close(self, source: str = SOURCE) -> None:
        """Drop the branches whose bound proves no plan of theirs beats the best plan,
        and raise the solve's bound to the least of the rest."""
        if self.ctx.routes is None:
            return
        self.open = [b for b in self.open if not proves(b.bound_s, self.ctx.value_s)]
        self.ctx.raise_bound(min(self.bound_s(), self.ctx.value_s), source)


def count_branches(ctx: SolveContext, datas: list[ClassData], root: TimedRounds,
                   walks: list[tuple[int, CapWalks]]) -> CountTree:
    """The tree grown from the root's LP within :data:`COUNT_TIME_SHARE` of the time
    left (only the root when no class's LP flies fewer routes than it may)."""
    tree = CountTree(ctx, datas, root)
    tree.grow(walks, ctx.budget.share(COUNT_TIME_SHARE * ctx.budget.left_s()))
    ctx.stats["timed_count_branch_lps"] = tree.solved
    ctx.stats["timed_count_branches_open"] = len(tree.open)
    if tree.solved:
        ctx.note(f"timed route LP: {tree.solved} LPs of branches on the route counts, "
                 f"{len(tree.open)} open, the least bound {tree.bound_s():.6f}")
    return tree
