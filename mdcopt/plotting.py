"""Figures: route maps. Functions take the objects and an optional ``ax``, and return
the axes; saving is the caller's business."""

from __future__ import annotations

import math
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.patches import Circle

from mdcopt.instance import Instance
from mdcopt.result import Result

LABEL_MAX_TASKS = 80
"""Above this many tasks, ``labels=True`` labels only the depots and the violations."""


def plot_routes(instance: Instance, result: Result, ax: Axes | None = None,
                coverage: bool = True, labels: bool = True) -> Axes:
    """Route map: tasks, depots, coverage circles and one colour per UAV's route.

    Tasks the plan leaves unserved are drawn as open markers; tasks with a violation
    are ringed in red; collection discs are grey circles and hover points crosses, the
    routes running through them. With ``labels``, task ids stand beside their points (up to
    :data:`LABEL_MAX_TASKS` tasks), depot ids beside the depots, and each ringed task
    names the constraint it breaks (an energy violation is named at the UAV's depot).
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 6.0))
    colours = plt.get_cmap("tab10" if instance.m <= 10 else "tab20")
    xy = instance.task_xy
    served = {t for route in result.routes.values() for t in route}
    broken = {v.task for v in result.violations if v.task}
    points = result.hover_points
    radius = instance.collection_m
    for j in np.flatnonzero(radius > 0).tolist():
        ax.add_patch(Circle(tuple(xy[j]), radius[j], fill=False, color="0.55", lw=0.5,
                            alpha=0.7))
    for i, u in enumerate(instance.uavs):
        c = colours(i % colours.N)
        route = [instance.task_index[t] for t in result.routes.get(u.id, [])]
        stops = np.array([points.get(instance.tasks[j].id, tuple(xy[j])) for j in route],
                         dtype=float).reshape(-1, 2)
        if coverage and math.isfinite(instance.coverage_m[i]):
            ax.add_patch(Circle((u.x, u.y), instance.coverage_m[i], color=c, alpha=0.06, lw=0))
            ax.add_patch(Circle((u.x, u.y), instance.coverage_m[i], fill=False, color=c,
                                alpha=0.4, lw=0.8, ls="--"))
        if route:
            px = [u.x, *stops[:, 0], u.x]
            py = [u.y, *stops[:, 1], u.y]
            ax.plot(px, py, "-", color=c, lw=1.2, label=f"{u.id} ({len(route)} tasks)")
            ax.plot(xy[route, 0], xy[route, 1], "o", color=c, ms=4)
            if points:
                ax.plot(stops[:, 0], stops[:, 1], "x", color=c, ms=4, mew=1.0)
        ax.plot(u.x, u.y, "s", color=c, ms=9, mec="black")
    for j, t in enumerate(instance.tasks):
        if t.id not in served:
            ax.plot(xy[j, 0], xy[j, 1], "o", mfc="none", mec="grey", ms=5)
        if t.id in broken:
            ax.plot(xy[j, 0], xy[j, 1], "o", mfc="none", mec="red", ms=9, mew=1.2)
    if labels:
        _label(ax, instance, result)
    lo = min(xy.min(initial=0.0), instance.depot_xy.min(initial=0.0))
    hi = max(xy.max(initial=0.0), instance.depot_xy.max(initial=0.0))
    pad = 0.05 * (hi - lo or 1.0)
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(lo - pad, hi + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    obj = "-" if result.objective_s is None else f"{result.avg_completion_s:.1f} s"
    ax.set_title(f"{result.method}: avg completion {obj}, {len(result.violations)} violations",
                 fontsize=10)
    if instance.m <= 12:
        ax.legend(loc="best", fontsize=7, framealpha=0.8)
    return ax


def _label(ax: Axes, instance: Instance, result: Result) -> None:
    """Task and depot ids, and the constraints broken, beside their points."""
    xy = instance.task_xy
    text: dict[str, Any] = {"fontsize": 6, "textcoords": "offset points"}
    if instance.n <= LABEL_MAX_TASKS:
        for j, t in enumerate(instance.tasks):
            ax.annotate(t.id, (xy[j, 0], xy[j, 1]), xytext=(3, 3), color="0.25", **text)
    for u in instance.uavs:
        ax.annotate(u.id, (u.x, u.y), xytext=(6, -9), fontweight="bold", **text)
    broken: dict[tuple[float, float], list[str]] = {}
    for v in result.violations:
        if v.task is not None:
            j = instance.task_index[v.task]
            where = (float(xy[j, 0]), float(xy[j, 1]))
        elif v.uav is not None:
            depot = instance.uavs[instance.uav_index[v.uav]]
            where = (depot.x, depot.y)
        else:
            continue
        broken.setdefault(where, []).append(v.constraint)
    for where, kinds in broken.items():
        ax.annotate(", ".join(sorted(set(kinds))), where, xytext=(4, -10), color="red",
                    **text)


def plot_trace(result: Result, ax: Axes | None = None) -> Axes:
    """Incumbent and proven bound of an exact solve over time (``result.extra["trace"]``),
    as steps: the incumbent falls, the bound rises, the gap is the space between."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 3.6))
    trace = result.extra.get("trace") or []
    for column, label, style in ((1, "incumbent (best plan)", "-"), (2, "proven bound", "--")):
        points = [(t, v) for t, *values in trace if (v := values[column - 1]) is not None]
        if points:
            ts, vs = zip(*points, strict=True)
            end = max(result.runtime_s, ts[-1])
            ax.step([*ts, end], [*vs, vs[-1]], style, where="post", label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{result.objective} (s)")
    gap = "" if result.gap is None else f", gap {100 * result.gap:.2f} %"
    ax.set_title(f"{result.method} on {result.instance}: {result.status}{gap}", fontsize=10)
    if trace:
        ax.legend(loc="best", fontsize=8)
    return ax
