"""Plain-text tables for the terminal."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from mdcopt.errors import printable
from mdcopt.instance import Instance
from mdcopt.result import Result


def _fmt(value: float | None, digits: int = 1) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:,.{digits}f}"


def table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """Right-aligned columns (the first left-aligned) under a header and a rule."""
    widths = [max(len(str(r[c])) for r in [header, *rows]) for c in range(len(header))]

    def line(cells: Sequence[str]) -> str:
        first = str(cells[0]).ljust(widths[0])
        rest = [str(c).rjust(w) for c, w in zip(cells[1:], widths[1:], strict=True)]
        return "  ".join([first, *rest]).rstrip()

    return "\n".join([line(header), "  ".join("-" * w for w in widths), *map(line, rows)])


def format_instance(instance: Instance) -> str:
    """The instance's figures: sizes, limits, energy model."""
    def limit(value: float | None, unit: str) -> str:
        return "none" if value is None else f"{value:,.1f} {unit}"

    deadlines = [t.deadline_s for t in instance.tasks if t.deadline_s is not None]
    batteries = [u.battery_j for u in instance.uavs if u.battery_j is not None]
    rows = [
        ("instance", safe(instance.name)),
        ("UAVs, tasks", f"{instance.m}, {instance.n}"),
        ("coverage radius", limit(instance.coverage_radius_m, "m")),
        ("comm radius", limit(instance.comm_radius_m, "m")),
        ("SINR threshold", limit(instance.sinr_threshold_db, "dB")),
        *link_rows(instance),
        ("deadlines", f"{len(deadlines)} tasks, {min(deadlines):,.1f}-{max(deadlines):,.1f} s"
         if deadlines else "none"),
        ("battery", f"{min(batteries):,.0f}-{max(batteries):,.0f} J" if batteries else "none"),
        ("energy model", f"{instance.energy.model}: fly {instance.fly_power_w[0]:.1f} W, "
                         f"hover {instance.hover_power_w:.1f} W"),
        ("total transmission", f"{instance.transmission_s.sum():,.1f} s"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


ROUTE_WIDTH = 100
"""Characters of a route line in the text output (``--full`` prints every task)."""


safe = printable
"""Every id and name printed goes through this (control characters escaped)."""


def route_line(tasks: Sequence[str], full: bool = False, width: int = ROUTE_WIDTH) -> str:
    """Task ids joined by arrows, depot to depot; cut with "..." beyond ``width``
    (the first and the last tasks stay in view) unless ``full``."""
    ids = [safe(t) for t in tasks]
    line = " > ".join(["depot", *ids, "depot"])
    if full or len(line) <= width:
        return line
    head: list[str] = []
    tail: list[str] = []
    room = width - len(f"depot >  ... ({len(ids)} tasks) ...  > depot")
    for k in range(len(ids)):
        pick = ids[k // 2] if k % 2 == 0 else ids[-1 - k // 2]
        if room - len(pick) - 3 < 0:
            break
        room -= len(pick) + 3
        (head if k % 2 == 0 else tail).append(pick)
    return " > ".join(["depot", *head, f"... ({len(ids) - len(head) - len(tail)} more)",
                       *reversed(tail), "depot"])


def format_violations(result: Result) -> list[str]:
    """One line per constraint broken, its worst violations first, with their size."""
    kinds: dict[str, list] = {}
    for v in result.violations:
        kinds.setdefault(v.constraint, []).append(v)
    out = []
    worst_first = sorted(kinds.items(), key=lambda kv: -len(kv[1]))
    for kind, items in worst_first:
        items.sort(key=lambda v: -(v.amount if v.amount is not None else math.inf))
        parts = []
        for v in items[:8]:
            where = safe(v.task) if v.task else ""
            size = ("" if v.amount is None and kind == "duplicate" else
                    " (impossible limit)" if v.amount is None else
                    f" +{v.amount:,.3f} {v.unit}")
            parts.append(f"{where}{' ' if where else ''}on {safe(v.uav or '-')}{size}")
        more = f", ... ({len(items) - 8} more)" if len(items) > 8 else ""
        out.append(f"  {kind} x{len(items)}: " + ", ".join(parts) + more)
    return out


def format_schedule(result: Result, instance: Instance) -> str:
    """Per task: UAV, arrival, finish, deadline and slack (deadline - finish), s; and
    the hover point where the result has hover points."""
    points = result.hover_points
    rows = []
    for t in instance.tasks:
        visit = result.schedule.get(t.id)
        deadline = t.deadline_s
        where = ([f"({points[t.id][0]:,.1f}, {points[t.id][1]:,.1f})" if t.id in points
                  else "above"] if points else [])
        if visit is None:
            rows.append((safe(t.id), "-", "-", "-", _fmt(deadline, 2), "-", *where))
            continue
        slack = None if deadline is None else deadline - visit.finish_s
        rows.append((safe(t.id), safe(visit.uav), _fmt(visit.arrival_s, 2),
                     _fmt(visit.finish_s, 2), _fmt(deadline, 2), _fmt(slack, 2), *where))
    header = ("task", "UAV", "arrival_s", "finish_s", "deadline_s", "slack_s")
    return table((*header, "hover_point_m") if points else header, rows)


LINK_ROWS = 8
"""UAVs listed by ``mdcopt info``'s link radius rows (the rest are counted)."""


def link_summary(instance: Instance, uav: int) -> str:
    """The link radius of ``uav`` over the tasks, min-max with the tasks they concern;
    "unlimited" and "impossible (no task reachable)" told apart."""
    if instance.n == 0:
        return "no tasks"
    radius = np.asarray(instance.link_radius_m(uav, np.arange(instance.n)), dtype=float)
    possible = radius >= 0
    if np.isposinf(radius).all():
        return "unlimited"
    if not possible.any():
        return "impossible (no task reachable)"
    finite = np.flatnonzero(possible & np.isfinite(radius))
    lo, hi = finite[np.argmin(radius[finite])], finite[np.argmax(radius[finite])]
    ids = instance.tasks
    text = (f"{radius[lo]:,.1f} m (all {finite.size} tasks)" if radius[lo] == radius[hi] else
            f"{radius[lo]:,.1f} m ({safe(ids[lo].id)}) - {radius[hi]:,.1f} m "
            f"({safe(ids[hi].id)})")
    if np.isposinf(radius).any():
        text += f", unlimited for {int(np.isposinf(radius).sum())} tasks"
    if not possible.all():
        bad = [safe(ids[j].id) for j in np.flatnonzero(~possible)[:5]]
        text += (f", impossible for {int((~possible).sum())} ({', '.join(bad)}"
                 f"{' ...' if (~possible).sum() > 5 else ''})")
    return text


def link_rows(instance: Instance) -> list[tuple[str, str]]:
    """``mdcopt info``'s link radius rows: one per UAV (the first :data:`LINK_ROWS`)."""
    rows = [(f"link radius {safe(u.id)}", link_summary(instance, i))
            for i, u in enumerate(instance.uavs[:LINK_ROWS])]
    if instance.m > LINK_ROWS:
        rows.append(("link radius", f"... and {instance.m - LINK_ROWS} more UAVs"))
    return rows


def format_result(result: Result, instance: Instance | None = None, *, full: bool = False,
                  tasks: bool = False) -> str:
    """A result for a person: per UAV its route, completion, energy and flight; the
    totals, the bound, the violations with their size, the unserved tasks; with
    ``tasks`` (and the instance) the per-task schedule."""
    rows = [(safe(u), str(len(result.routes.get(u, []))), _fmt(result.completion_s[u], 2),
             _fmt(result.energy_j[u], 0), _fmt(result.flight_m[u]))
            for u in result.completion_s]
    out = [f"{safe(result.instance)} / {result.method}: status {result.status}",
           table(("UAV", "tasks", "completion_s", "energy_j", "flight_m"), rows), "",
           "routes:"]
    width = max((len(safe(u)) for u in result.routes), default=0)
    out += [f"  {safe(u).ljust(width)}  {route_line(ts, full)}"
            for u, ts in result.routes.items()]
    out += ["", f"objective ({result.objective}): {_fmt(result.objective_s, 3)} s   "
                f"avg completion: {_fmt(result.avg_completion_s, 3)} s   "
                f"makespan: {_fmt(result.makespan_s, 3)} s   "
                f"energy: {_fmt(result.total_energy_j, 0)} J"]
    if result.bound_s is not None:
        gap_pct = _fmt((result.gap or 0.0) * 100, 3)
        out.append(f"bound: {_fmt(result.bound_s, 3)} s   gap: {gap_pct} %")
    if result.violations:
        out.append(f"violations ({len(result.violations)}):")
        out += format_violations(result)
    if result.unserved:
        out.append(f"unserved ({len(result.unserved)}): "
                   + ", ".join(safe(t) for t in result.unserved[:20])
                   + (" ..." if len(result.unserved) > 20 else ""))
    if result.message:
        out.append(safe(result.message))
    if tasks and instance is not None:
        out += ["", format_schedule(result, instance)]
    return "\n".join(out)


def gap_to_bound(result: Result, bound_s: float | None) -> float | None:
    """(objective - bound) / objective for a plan that breaks nothing, else None: the
    solver's MIP-gap form."""
    if bound_s is None or not result.feasible or not result.objective_s:
        return None
    return (result.objective_s - bound_s) / result.objective_s


def above_bound(result: Result, bound_s: float | None) -> float | None:
    """(objective - bound) / bound for a plan that breaks nothing, else None: how far
    above the optimum (when ``bound_s`` is the proven optimum) the plan is."""
    if bound_s is None or bound_s <= 0 or not result.feasible or not result.objective_s:
        return None
    return (result.objective_s - bound_s) / bound_s


def format_comparison(results: Sequence[Result], bound_s: float | None = None) -> str:
    """One row per method: status, avg completion, makespan, energy, % above ``bound_s``
    (the best proven bound, e.g. the exact optimum), the MIP-gap form of the same
    distance, violations."""
    rows = []
    for r in results:
        above, gap = above_bound(r, bound_s), gap_to_bound(r, bound_s)
        rows.append((r.method, r.status, _fmt(r.avg_completion_s, 2), _fmt(r.makespan_s, 2),
                     _fmt(r.total_energy_j, 0),
                     "-" if above is None else f"{100 * above:.2f} %",
                     "-" if gap is None else f"{100 * gap:.2f} %",
                     str(len(r.violations)), str(len(r.unserved)), f"{r.runtime_s:.3f}"))
    return table(("method", "status", "avg_s", "makespan_s", "energy_j", "above_bound",
                  "gap_to_bound", "violations", "unserved", "runtime_s"), rows)
