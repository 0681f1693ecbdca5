"""``mdcopt report DIR``: summary.md and the figures, rebuilt from results.csv alone.

Reductions of SC-MDC-TA against CD-MDC-TA are computed per seed,
``(CD - SC) / CD``, and summarised by their mean and a 95 % Student-t confidence
interval over seeds. Gaps use the best proven bound of each scenario (the exact
solver's), recomputed here from every row of that scenario.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from mdcopt.experiments.families import (
    CELLS,
    COLLECTION,
    GAP_CURVE,
    PAPER_REDUCTIONS,
    cell_seed,
)
from mdcopt.experiments.results import read_rows
from mdcopt.generator import generate
from mdcopt.plan import Plan

FAMILY_TITLES = {"hover": "Hover time", "takeoff": "Take-off positions",
                 "distribution": "Task distributions", "uavs": "UAV numbers"}
METHOD_ORDER = ("sc-mdc-ta", "sc-mdc-ta-strict", "cd-mdc-ta", "ortools", "exact")


def load(path: Path) -> pd.DataFrame:
    """results.csv as a typed frame, with gaps recomputed from the best bound."""
    df = pd.DataFrame(read_rows(path))
    if df.empty:
        return df
    for col in ("seed", "n", "m", "violations", "unserved"):
        df[col] = df[col].astype(int)
    for col in ("objective_s", "makespan_s", "energy_j", "bound_s", "runtime_s"):
        df[col] = pd.to_numeric(df[col], errors="coerce")
    scenario = df.groupby(["family", "cell", "seed"])
    best = scenario["bound_s"].transform("max")
    df["best_bound_s"] = best
    df["gap_to_best_bound"] = np.where(df["unserved"] == 0,
                                       (df["objective_s"] - best) / df["objective_s"], np.nan)
    # The best plan that breaks nothing: a gap to it is a lower bound on the true gap.
    feasible = df["status"].isin(["optimal", "feasible"]) & (df["unserved"] == 0)
    known = df["objective_s"].where(feasible).groupby([df.family, df.cell, df.seed]) \
        .transform("min")
    df["gap_to_best_known"] = (df["objective_s"] - known) / df["objective_s"]
    return df


def mean_ci(values: pd.Series) -> tuple[float, float, int]:
    """Mean and 95 % confidence half-width (Student t) of the finite values, and their count."""
    v = values.dropna().to_numpy(dtype=float)
    if v.size == 0:
        return math.nan, math.nan, 0
    if v.size == 1:
        return float(v[0]), math.nan, 1
    half = stats.t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)
    return float(v.mean()), float(half), int(v.size)


def reductions(df: pd.DataFrame, family: str, cell: str) -> dict[str, tuple[float, float, int]]:
    """Per-seed reductions of SC-MDC-TA against CD-MDC-TA, % (time and energy)."""
    part = df[(df.family == family) & (df.cell == cell)]
    sc = part[part.method == "sc-mdc-ta"].set_index("seed")
    cd = part[part.method == "cd-mdc-ta"].set_index("seed")
    seeds = sc.index.intersection(cd.index)
    time_red = 100 * (cd.loc[seeds, "objective_s"] - sc.loc[seeds, "objective_s"]) / \
        cd.loc[seeds, "objective_s"]
    energy_red = 100 * (cd.loc[seeds, "energy_j"] - sc.loc[seeds, "energy_j"]) / \
        cd.loc[seeds, "energy_j"]
    return {"time": mean_ci(time_red), "energy": mean_ci(energy_red)}


def _gap_cells(part: pd.DataFrame, methods: list[str], column: str) -> list[str]:
    """Each method's mean gap +- its 95 % half-width, in %, as table cells."""
    out = []
    for m in methods:
        mean, half, _ = mean_ci(100 * part[part.method == m][column])
        out.append(_fmt(mean, half, digits=2))
    return out


def _fmt(mean: float, half: float, digits: int = 1) -> str:
    if math.isnan(mean):
        return "-"
    if math.isnan(half):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {half:.{digits}f}"


def _agrees(paper: float, mean: float, half: float) -> str:
    if math.isnan(mean) or math.isnan(half):
        return "n/a"
    return "yes" if abs(paper - mean) <= half else "**no**"


def summary_markdown(df: pd.DataFrame) -> str:
    """The summary report (see the module docstring)."""
    methods = [m for m in METHOD_ORDER if m in set(df.method)]
    seeds = df.groupby(["family", "cell"]).seed.nunique()
    lines = [
        "# Reproduction of the paper's Section IV, with optimality gaps",
        "",
        f"{len(df)} runs; seeds per cell: {int(seeds.min())}-{int(seeds.max())}; "
        f"n = {', '.join(map(str, sorted(df[df.family != 'gap-vs-n'].n.unique())))} tasks. "
        "Reductions are SC-MDC-TA (literal) against CD-MDC-TA, per seed, "
        "mean ± 95 % CI (Student t). 'agrees' says whether the paper's number lies in "
        "our interval.",
        "",
        "## SC-MDC-TA against CD-MDC-TA: the paper's reductions beside ours",
        "",
        "| family | cell | paper time % | ours time % | agrees | paper energy % | ours "
        "energy % | agrees |",
        "|---|---|---|---|---|---|---|---|",
    ]
    disagreements = undetermined = compared = 0
    identical: list[str] = []
    for c in CELLS:
        if not ((df.family == c.family) & (df.cell == c.cell)).any():
            continue
        paper_t, paper_e = PAPER_REDUCTIONS[(c.family, c.cell)]
        red = reductions(df, c.family, c.cell)
        sc = df[(df.family == c.family) & (df.cell == c.cell) & (df.method == "sc-mdc-ta")]
        cd = df[(df.family == c.family) & (df.cell == c.cell) & (df.method == "cd-mdc-ta")]
        if len(sc) and sc.set_index("seed").routes.sort_index().equals(
                cd.set_index("seed").routes.sort_index()):
            identical.append(f"{c.family} {c.cell}")
        agree_t, agree_e = _agrees(paper_t, *red["time"][:2]), _agrees(paper_e, *red["energy"][:2])
        disagreements += (agree_t == "**no**") + (agree_e == "**no**")
        undetermined += (agree_t == "n/a") + (agree_e == "n/a")
        compared += 2
        lines.append(f"| {c.family} | {c.cell} | {paper_t:.1f} | {_fmt(*red['time'][:2])} | "
                     f"{agree_t} | {paper_e:.1f} | {_fmt(*red['energy'][:2])} | {agree_e} |")
    lines += [
        "",
        "## What the paper lacks: gaps to the best proven bound",
        "",
        "Gap = (objective - best proven bound) / objective of the average completion time, "
        "mean ± 95 % CI over seeds; plans that break constraints are included (their gap "
        "can be negative: a plan that breaks a limit can beat the constrained optimum). "
        "'exact optimal' counts the seeds where the exact solver proved the optimum.",
        "",
        "| family | cell | " + " | ".join(f"{m} gap %" for m in methods) + " | exact optimal |",
        "|---|---|" + "---|" * (len(methods) + 1),
    ]
    gap_rows = []
    for c in CELLS:
        part = df[(df.family == c.family) & (df.cell == c.cell)]
        if part.empty:
            continue
        cells_txt = _gap_cells(part, methods, "gap_to_best_bound")
        ex = part[part.method == "exact"]
        opt = f"{int((ex.status == 'optimal').sum())}/{len(ex)}" if len(ex) else "-"
        lines.append(f"| {c.family} | {c.cell} | " + " | ".join(cells_txt) + f" | {opt} |")
        known_txt = _gap_cells(part, methods, "gap_to_best_known")
        gap_rows.append(f"| {c.family} | {c.cell} | " + " | ".join(known_txt) + " |")
    lines += [
        "",
        "Where the exact solver stops at its time limit the bound is weak, and the gap to "
        "it says little. The gap to the best plan any method found that breaks nothing is "
        "then the better guide; it is a lower bound on the true gap.",
        "",
        "| family | cell | " + " | ".join(f"{m} gap to best known %" for m in methods) + " |",
        "|---|---|" + "---|" * len(methods),
        *gap_rows,
    ]
    curve = df[df.family == "gap-vs-n"]
    if not curve.empty:
        lines += ["", "### Gap to the optimum against n (m = 4, corners, random, hover 0-5 s)",
                  "", "| n | exact optimal | " + " | ".join(f"{m} gap %" for m in methods
                                                          if m != "exact") + " |",
                  "|---|---|" + "---|" * len([m for m in methods if m != "exact"])]
        for n_txt in sorted(set(curve.cell), key=int):
            part = curve[curve.cell == n_txt]
            ex = part[part.method == "exact"]
            cols = _gap_cells(part, [m for m in methods if m != "exact"], "gap_to_best_bound")
            lines.append(f"| {n_txt} | {int((ex.status == 'optimal').sum())}/{len(ex)} | "
                         + " | ".join(cols) + " |")
    lines += collection_markdown(df, methods)
    lines += [
        "",
        "## Constraints the literal algorithms broke",
        "",
        "Violations per run (mean) and the share of runs with at least one; the evaluator "
        "checks coverage, link, deadline, energy and duplicates.",
        "",
        "| family | cell | " + " | ".join(f"{m} violations/run | {m} runs broken"
                                          for m in methods if m in ("sc-mdc-ta", "cd-mdc-ta"))
        + " |",
        "|---|---|" + "---|" * 2 * len([m for m in methods if m in ("sc-mdc-ta", "cd-mdc-ta")]),
    ]
    for c in CELLS:
        part = df[(df.family == c.family) & (df.cell == c.cell)]
        if part.empty:
            continue
        cols = []
        for m in ("sc-mdc-ta", "cd-mdc-ta"):
            if m in methods:
                v = part[part.method == m].violations
                cols += [f"{v.mean():.2f}", f"{100 * (v > 0).mean():.0f} %"]
        lines.append(f"| {c.family} | {c.cell} | " + " | ".join(cols) + " |")
    lines += ["", "## Where our numbers disagree with the paper's, and why", ""]
    if undetermined:
        lines.append(f"{undetermined} of {compared} comparisons have no interval (fewer than "
                     "two seeds, or no spread): run more seeds to judge them.")
    lines.append(
        f"{disagreements} of the {compared} reductions fall outside our 95 % intervals. "
        "The likely reasons, in the order we think they matter:" if disagreements else
        f"None of the {compared - undetermined} comparable reductions falls outside our 95 % "
        "intervals.")
    if disagreements:
        lines += [
            "",
            "1. **Unstated parameters.** The paper gives no coverage radius, deadlines, battery, "
            "SINR threshold or channel constants; ours (`paper/scenarios.md`) are chosen so that "
            "every scenario is feasible. SC-MDC-TA differs from CD-MDC-TA only where a quality "
            "check or the auction changes a choice, so how binding these limits are decides "
            "the size of the reduction.",
            "2. **Simultaneous decisions are rare.** In continuous time UAVs become idle one "
            "at a time after t = 0, so the reverse auction (the part of SC-MDC-TA that differs "
            "most from the closest-distance rule) acts almost only at take-off. The paper's "
            "time slots batch idle UAVs, giving the auction more to do.",
            "3. **The literal fallback.** A UAV without an eligible task takes its nearest task "
            "anyway (Algorithm 2), exactly what CD-MDC-TA does, which pulls the two algorithms "
            "together late in a mission.",
            "4. **Task layouts.** The paper's tasks come from one electronic chart; ours are "
            "random draws of the named distributions, with the variance that brings.",
        ]
        if identical:
            lines += ["", "In these cells SC-MDC-TA produced exactly CD-MDC-TA's routes on every "
                      f"seed: {', '.join(identical)}. From the centre every UAV covers the "
                      "whole area, so no quality check binds, and the take-off auction between "
                      "co-located UAVs breaks its ties by UAV index, as CD-MDC-TA does."]
    lines += ["", "## Files", "",
              "`results.csv` (one row per family, cell, seed, method), `figures/`: "
              "`routes_<family>_<cell>.png` (SC-MDC-TA's routes, seed 0), "
              "`<family>_means.png` (completion time and energy per cell and method), "
              "`<family>_boxplots.png` (over seeds), `gap_vs_n.png` (not in the paper).", ""]
    return "\n".join(lines)


def figures(df: pd.DataFrame, out: Path) -> list[Path]:
    """Write the figures; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    methods = [m for m in METHOD_ORDER if m in set(df.method)]
    for c in CELLS:
        part = df[(df.family == c.family) & (df.cell == c.cell) & (df.method == "sc-mdc-ta")]
        if part.empty:
            continue
        row = part.sort_values("seed").iloc[0]
        instance = generate(cell_seed(c, int(row.seed)), c.config(int(row.n)))
        plan = Plan.from_routes(instance, json.loads(row.routes))
        from mdcopt.evaluator import evaluate

        result = evaluate(instance, plan, method="sc-mdc-ta")
        written.append(route_map(instance, result, f"SC-MDC-TA, "
                                 f"{FAMILY_TITLES[c.family].lower()}: {c.cell}",
                                 out / f"routes_{c.family}_{c.cell}.png"))
    written += collection_maps(df, out)
    for family, title in FAMILY_TITLES.items():
        part = df[df.family == family]
        if part.empty:
            continue
        cell_names = [c.cell for c in CELLS if c.family == family]
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        width = 0.8 / len(methods)
        for k, method in enumerate(methods):
            for ax, col, scale in ((axes[0], "objective_s", 1.0), (axes[1], "energy_j", 1e-3)):
                means, halves = [], []
                for cell in cell_names:
                    mean, half, _ = mean_ci(part[(part.cell == cell) & (part.method == method)]
                                            [col] * scale)
                    means.append(mean)
                    halves.append(0.0 if math.isnan(half) else half)
                ax.bar(np.arange(len(cell_names)) + k * width, means, width, yerr=halves,
                       label=method, capsize=2)
        for ax, label in ((axes[0], "average completion time (s)"), (axes[1], "energy (kJ)")):
            ax.set_xticks(np.arange(len(cell_names)) + 0.4 - width / 2, cell_names)
            ax.set_ylabel(label)
            ax.set_title(title, fontsize=10)
        axes[0].legend(fontsize=7)
        written.append(save_figure(fig, out / f"{family}_means.png"))

        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for ax, col, label in ((axes[0], "objective_s", "average completion time (s)"),
                               (axes[1], "energy_j", "energy (J)")):
            data, labels = [], []
            for cell in cell_names:
                for method in ("sc-mdc-ta", "cd-mdc-ta"):
                    v = part[(part.cell == cell) & (part.method == method)][col].dropna()
                    data.append(v.to_numpy())
                    labels.append(f"{cell}\n{'SC' if method.startswith('sc') else 'CD'}")
            ax.boxplot(data, tick_labels=labels)
            ax.set_ylabel(label)
            ax.set_title(f"{title}: SC-MDC-TA vs CD-MDC-TA over seeds", fontsize=10)
            ax.tick_params(axis="x", labelsize=7)
        written.append(save_figure(fig, out / f"{family}_boxplots.png"))
    curve = df[df.family == "gap-vs-n"]
    if not curve.empty:
        fig, ax = plt.subplots(figsize=(6, 4))
        ns = sorted({int(c.cell) for c in GAP_CURVE if c.cell in set(curve.cell)})
        for method in methods:
            if method == "exact":
                continue
            pts = [mean_ci(curve[(curve.cell == str(n)) & (curve.method == method)]
                           .gap_to_best_bound * 100) for n in ns]
            ax.errorbar(ns, [p[0] for p in pts],
                        yerr=[0.0 if math.isnan(p[1]) else p[1] for p in pts],
                        marker="o", capsize=3, label=method)
        ax.set_xlabel("tasks n (m = 4, corners, random, hover 0-5 s)")
        ax.set_ylabel("gap to the best proven bound (%)")
        ax.set_title("Heuristics against the optimum", fontsize=10)
        ax.legend(fontsize=8)
        written.append(save_figure(fig, out / "gap_vs_n.png"))
    return written


def collection_maps(df: pd.DataFrame, out: Path) -> list[Path]:
    """The exact solver's routes of seed 0 for each collection radius, with the discs and
    the hover points (the SOCP's, recomputed from the routes: results.csv keeps routes)."""
    from mdcopt.hover import refine

    written = []
    for c in COLLECTION:
        part = df[(df.family == c.family) & (df.cell == c.cell) & (df.method == "exact")]
        if part.empty:
            continue
        row = part.sort_values("seed").iloc[0]
        instance = generate(cell_seed(c, int(row.seed)), c.config(int(row.n)))
        result = refine(instance, Plan.from_routes(instance, json.loads(row.routes)),
                        method="exact")
        written.append(route_map(instance, result, f"exact, collection radius {c.cell} m",
                                 out / f"routes_collection_{c.cell}.png"))
    return written


def route_map(instance: Any, result: Any, title: str, path: Path) -> Path:
    """One route map (labelled, :func:`mdcopt.plotting.plot_routes`) saved to ``path``."""
    import matplotlib.pyplot as plt

    from mdcopt.plotting import plot_routes

    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    plot_routes(instance, result, ax=ax)
    ax.set_title(f"{title}\navg completion {result.avg_completion_s:.1f} s", fontsize=9)
    return save_figure(fig, path)


def save_figure(fig: Any, path: Path) -> Path:
    """Lay out, save (110 dpi) and close a figure; returns its path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def collection_markdown(df: pd.DataFrame, methods: list[str]) -> list[str]:
    """The collection family's section: how much each radius shortens the best plan, and
    each heuristic's % above it (the heuristics hover above the tasks)."""
    part = df[df.family == "collection"]
    if part.empty:
        return []
    ex = part[part.method == "exact"].set_index(["cell", "seed"])
    if ex.empty:
        return []
    base = ex.xs("0", level="cell")["objective_s"] if "0" in set(part.cell) else None
    lines = ["", "### Hover points within a collection radius (not in the paper)", "",
             "Corners, random tasks, hover 0-5 s, n as above; the four radii share their "
             "scenarios. The exact solver chooses hover points (bound from the route and arc "
             "models on legs shortened by the radii); the heuristics hover above the tasks. "
             "Shorter: 100 (exact at 0 m - exact at r) / exact at 0 m, per seed; % above: "
             "100 (heuristic - exact) / exact, mean over seeds.", "",
             "| radius m | exact optimal | exact avg s | shorter than 0 m % | "
             + " | ".join(f"{m} % above exact" for m in methods if m != "exact") + " |",
             "|---|---|---|---|" + "---|" * len([m for m in methods if m != "exact"])]
    for c in COLLECTION:
        if c.cell not in set(ex.index.get_level_values("cell")):
            continue
        mine = ex.xs(c.cell, level="cell")
        shorter = ("-" if base is None else
                   _fmt(*mean_ci(100 * (base - mine["objective_s"]) / base)[:2]))
        cols = []
        for m in methods:
            if m == "exact":
                continue
            h = part[(part.cell == c.cell) & (part.method == m)].set_index("seed")
            pct = 100 * (h["objective_s"] - mine["objective_s"]) / mine["objective_s"]
            cols.append(_fmt(*mean_ci(pct)[:2]))
        lines.append(f"| {c.cell} | {int((mine.status == 'optimal').sum())}/{len(mine)} | "
                     f"{mine['objective_s'].mean():.2f} | {shorter} | " + " | ".join(cols)
                     + " |")
    return lines


def report(directory: Path) -> Path:
    """Rebuild ``summary.md`` and ``figures/`` in ``directory`` from its results.csv (a
    ``reproduce`` run, or a ``bench`` run, told apart by the header)."""
    from mdcopt.errors import InputError
    from mdcopt.experiments.results import BENCH, table_of
    from mdcopt.outputs import write_text_atomic

    path = directory / "results.csv"
    if not path.exists():
        raise InputError("does not exist: nothing to report", source=str(path))
    if table_of(path) is BENCH:
        from mdcopt.experiments import bench_report
        from mdcopt.experiments.frames import read_results

        bench_df = read_results(path)
        if bench_df.empty:
            raise InputError("no results to report", source=str(path))
        write_text_atomic(directory / "summary.md", bench_report.summary_markdown(bench_df))
        bench_report.figures(bench_df, directory / "figures")
        return directory / "summary.md"
    df = load(path)
    if df.empty:
        raise InputError("no results to report", source=str(path))
    write_text_atomic(directory / "summary.md", summary_markdown(df))
    figures(df, directory / "figures")
    return directory / "summary.md"
