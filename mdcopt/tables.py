"""Plain-text tables for the terminal."""

from __future__ import annotations

import math
from collections.abc import Sequence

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
    link = instance.link_radius_m(0, 0) if instance.n else math.inf
    rows = [
        ("instance", instance.name),
        ("UAVs, tasks", f"{instance.m}, {instance.n}"),
        ("coverage radius", limit(instance.coverage_radius_m, "m")),
        ("comm radius", limit(instance.comm_radius_m, "m")),
        ("SINR threshold", limit(instance.sinr_threshold_db, "dB")),
        ("link radius (U1, T1)", "none" if not math.isfinite(link) else f"{link:,.1f} m"),
        ("deadlines", f"{len(deadlines)} tasks, {min(deadlines):,.1f}-{max(deadlines):,.1f} s"
         if deadlines else "none"),
        ("battery", f"{min(batteries):,.0f}-{max(batteries):,.0f} J" if batteries else "none"),
        ("energy model", f"{instance.energy.model}: fly {instance.fly_power_w[0]:.1f} W, "
                         f"hover {instance.hover_power_w:.1f} W"),
        ("total transmission", f"{instance.transmission_s.sum():,.1f} s"),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)


def format_result(result: Result) -> str:
    """Per-UAV table of a result, its totals, violations and unserved tasks."""
    rows = [
        (u, str(len(result.routes.get(u, []))), _fmt(result.flight_m[u]),
         _fmt(result.completion_s[u]), _fmt(result.energy_j[u], 0))
        for u in result.completion_s
    ]
    out = [
        f"{result.instance} / {result.method}: status {result.status}",
        table(("UAV", "tasks", "flight_m", "completion_s", "energy_j"), rows),
        "",
        f"objective ({result.objective}): {_fmt(result.objective_s, 3)} s   "
        f"avg completion: {_fmt(result.avg_completion_s, 3)} s   "
        f"makespan: {_fmt(result.makespan_s, 3)} s   "
        f"energy: {_fmt(result.total_energy_j, 0)} J",
    ]
    if result.bound_s is not None:
        gap_pct = _fmt((result.gap or 0.0) * 100, 3)
        out.append(f"bound: {_fmt(result.bound_s, 3)} s   gap: {gap_pct} %")
    if result.violations:
        kinds: dict[str, int] = {}
        for v in result.violations:
            kinds[v.constraint] = kinds.get(v.constraint, 0) + 1
        out.append("violations: " + ", ".join(f"{k} x{c}" for k, c in sorted(kinds.items())))
    if result.unserved:
        out.append(f"unserved ({len(result.unserved)}): " + ", ".join(result.unserved[:20])
                   + (" ..." if len(result.unserved) > 20 else ""))
    if result.message:
        out.append(result.message)
    return "\n".join(out)


def gap_to_bound(result: Result, bound_s: float | None) -> float | None:
    """(objective - bound) / objective for a plan that breaks nothing, else None."""
    if bound_s is None or not result.feasible or not result.objective_s:
        return None
    return (result.objective_s - bound_s) / result.objective_s


def format_comparison(results: Sequence[Result], bound_s: float | None = None) -> str:
    """One row per method: status, avg completion, makespan, energy, gap to ``bound_s``
    (the best proven bound, e.g. the exact optimum), violations."""
    rows = []
    for r in results:
        gap = gap_to_bound(r, bound_s)
        rows.append((r.method, r.status, _fmt(r.avg_completion_s, 2), _fmt(r.makespan_s, 2),
                     _fmt(r.total_energy_j, 0), "-" if gap is None else f"{100 * gap:.2f} %",
                     str(len(r.violations)), str(len(r.unserved)), f"{r.runtime_s:.3f}"))
    return table(("method", "status", "avg_s", "makespan_s", "energy_j", "gap_to_bound",
                  "violations", "unserved", "runtime_s"), rows)
