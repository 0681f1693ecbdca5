"""Cap probes: a higher makespan bound from the route-time cuts at caps below the best plan.

The route-time cuts (:mod:`mdcopt.models.arcs.makespan_cuts`) hold for every plan whose
UAVs each finish within their cap. With the cap at a probe value T below the best
plan's makespan, let v be the root LP's value with the cuts at T. A plan within T
satisfies every one of them, so its makespan is at least v; a plan that is not within T
has a makespan above T. So min(v, T) bounds every plan (T where that LP is infeasible),
and v is at least the root LP's value at the best plan's makespan, whose cuts the probe
LP keeps (``paper/exact.md``, section 4).

The probes bisect: a probe with v > T proves T, and the next one goes higher; one with
v <= T proves v, and the next one goes between v and T. A probe that proves nothing
above the best bound (the cap covers' of :mod:`mdcopt.models.routes.cap_cover`, say)
ends them. A probe's own cuts cut off
plans between T and the best plan, so they are removed after it; the probes run in a
HiGHS of their own and leave the loop's model as they found it
(:meth:`mdcopt.models.arcs.driver.ArcLoop.probing`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from mdcopt.models.budget import TimeBudget, TimeUp

if TYPE_CHECKING:
    from mdcopt.models.arcs.driver import ArcLoop

PROBE_TIME_SHARE = 0.3
"""Share of the time left that the probes may take together."""

MAX_PROBES = 8
"""Probes of one solve, at most."""

PROBE_RTOL = 2e-4
"""The probes stop when the bound and the cap still to try are this close (relative to
the best plan)."""


def probe_caps(loop: ArcLoop) -> int:
    """Raise the arc loop's root bound by cap probes (makespan, with a plan, on the
    real legs); returns how many probes ran."""
    ctx = loop.ctx
    if loop.route_time is None or ctx.routes is None:
        return 0
    budget = ctx.budget.share(PROBE_TIME_SHARE * ctx.budget.left_s())
    with loop.probing():
        return _bisect(loop, budget)


def _bisect(loop: ArcLoop, budget: TimeBudget) -> int:
    """The probes' bisection between the loop's bound and the best plan (see the
    module); returns how many probes ran."""
    ctx = loop.ctx
    low, high = max(loop.bound_s(), ctx.bound_s), ctx.value_s
    probes = 0
    while probes < MAX_PROBES and high - low > PROBE_RTOL * high and not ctx.gap_closed:
        cap_s = (low + high) / 2
        try:
            value = loop.probe_lp(cap_s, budget)
        except TimeUp:
            if ctx.budget.expired:
                raise
            break
        probes += 1
        if value is None:
            break
        proven = min(value, cap_s)
        if proven <= ctx.bound_s:  # e.g. below the cap covers' bound: this LP is weaker
            break
        loop.raise_root(proven, "arc cap probe")
        low = max(low, proven)
        if value <= cap_s:
            high = cap_s
    return probes
