"""``mdcopt report DIR``: summary.md and the figures, rebuilt from results.csv alone.

Reductions of SC-MDC-TA against CD-MDC-TA are computed per seed,
``(CD - SC) / CD``, and summarised by their mean and a 95 % Student-t confidence
interval over seeds. Distances from the optimum use the best proven bound of each
scenario (the exact solver's), recomputed here from every row of that scenario, and
are reported the way readers of a results section expect: **% above** the bound,
``(objective - bound) / bound`` (the optimum where it is proven). The solver's MIP
gap, ``(objective - bound) / objective``, is kept as ``gap_to_best_bound``.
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
from mdcopt.experiments.readings import BY_NAME, PAPER, READINGS
from mdcopt.experiments.results import read_rows
from mdcopt.generator import generate
from mdcopt.plan import Plan

FAMILY_TITLES = {"hover": "Hover time", "takeoff": "Take-off positions",
                 "distribution": "Task distributions", "uavs": "UAV numbers"}
METHOD_ORDER = ("sc-mdc-ta", "sc-mdc-ta-strict", "cd-mdc-ta", "ortools", "pyvrp", "exact")


def load(path: Path) -> pd.DataFrame:
    """results.csv as a typed frame, with gaps recomputed from the best bound."""
    df = pd.DataFrame(read_rows(path))
    if df.empty:
        return df
    for col in ("seed", "n", "m", "violations", "unserved"):
        df[col] = df[col].astype(int)
    for col in ("objective_s", "makespan_s", "energy_j", "bound_s", "runtime_s"):
        df[col] = pd.to_numeric(df[col], errors="coerce")
    # A reading that changes the scenario is another scenario: bounds are not shared.
    df["scenario"] = [BY_NAME[r].scenario for r in df["reading"]]  # read_rows checked them
    keys = [df.family, df.cell, df.seed, df.scenario]
    best = df["bound_s"].groupby(keys).transform("max")
    df["best_bound_s"] = best
    served = df["unserved"] == 0
    df["gap_to_best_bound"] = np.where(served, (df["objective_s"] - best) / df["objective_s"],
                                       np.nan)
    df["above_best_bound"] = np.where(served & (best > 0), (df["objective_s"] - best) / best,
                                      np.nan)
    # The best plan that breaks nothing: the distance to it is a lower bound on the truth.
    feasible = df["status"].isin(["optimal", "feasible"]) & served
    known = df["objective_s"].where(feasible).groupby(keys).transform("min")
    df["gap_to_best_known"] = (df["objective_s"] - known) / df["objective_s"]
    df["above_best_known"] = (df["objective_s"] - known) / known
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


def summary_markdown(everything: pd.DataFrame) -> str:
    """The summary report (see the module docstring)."""
    df = everything[everything.reading == PAPER]
    methods = [m for m in METHOD_ORDER if m in set(df.method)]
    seeds = df.groupby(["family", "cell"]).seed.nunique()
    lines = [
        "# Reproduction of the paper's Section IV, with optimality gaps",
        "",
        f"{len(everything)} runs ({len(everything) - len(df)} of them in the readings "
        f"study); seeds per cell: {int(seeds.min())}-{int(seeds.max())}; "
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
    lines += optimum_markdown(df, methods)
    lines += readings_markdown(everything)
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
        "The likely reasons (the order is not a ranking):" if disagreements else
        f"None of the {compared - undetermined} comparable reductions falls outside our 95 % "
        "intervals.")
    if disagreements:
        lines += [
            "",
            "Each is measured by a reading in \"Which reading gives the paper's numbers\" "
            "above (coverage and deadline slack for 1, slots and rounds for 2, strict for 3).",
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
              "`<family>_boxplots.png` (over seeds), `gap_vs_n.png` (% above the optimum "
              "against n, not in the paper), `readings.png` (SC's reduction per reading "
              "and cell).", ""]
    return "\n".join(lines)


def _proven(part: pd.DataFrame) -> str:
    ex = part[part.method == "exact"]
    return f"{int((ex.status == 'optimal').sum())}/{len(ex)}" if len(ex) else "-"


def optimum_markdown(df: pd.DataFrame, methods: list[str]) -> list[str]:
    """How far each method is above the optimum, per cell, and against n."""
    lines = [
        "",
        "## What the paper lacks: how far above the optimum",
        "",
        "% above = 100 (objective - best proven bound) / best proven bound, of the average "
        "completion time: the % above the optimum where the exact solver proved it "
        "('exact optimal' counts those seeds), an upper estimate of it elsewhere. Mean ± "
        "95 % CI over seeds; plans that break constraints are included (they can be below "
        "the constrained optimum: negative). 'exact MIP gap' is the solver's own measure, "
        "(objective - bound) / objective, of its unproven runs (max over seeds).",
        "",
        "| family | cell | " + " | ".join(f"{m} % above" for m in methods)
        + " | exact optimal | exact MIP gap max % |",
        "|---|---|" + "---|" * (len(methods) + 2),
    ]
    known_rows = []
    for c in CELLS:
        part = df[(df.family == c.family) & (df.cell == c.cell)]
        if part.empty:
            continue
        ex = part[part.method == "exact"]
        worst = ex.gap_to_best_bound[ex.status != "optimal"].max() if len(ex) else math.nan
        lines.append(f"| {c.family} | {c.cell} | "
                     + " | ".join(_gap_cells(part, methods, "above_best_bound"))
                     + f" | {_proven(part)} | "
                     + ("-" if math.isnan(worst) else f"{100 * worst:.2f}") + " |")
        known_rows.append(f"| {c.family} | {c.cell} | "
                          + " | ".join(_gap_cells(part, methods, "above_best_known")) + " |")
    lines += [
        "",
        "The same against the best plan any method found that breaks nothing (a lower "
        "bound on the true distance; equal to the above where the optimum is proven):",
        "",
        "| family | cell | " + " | ".join(f"{m} % above best known" for m in methods) + " |",
        "|---|---|" + "---|" * len(methods),
        *known_rows,
    ]
    curve = df[df.family == "gap-vs-n"]
    if curve.empty:
        return lines
    others = [m for m in methods if m != "exact"]
    lines += ["", "### % above the optimum against n (m = 4, corners, random, hover 0-5 s)",
              "", "| n | exact optimal | " + " | ".join(f"{m} % above" for m in others) + " |",
              "|---|---|" + "---|" * len(others)]
    for n_txt in sorted(set(curve.cell), key=int):
        part = curve[curve.cell == n_txt]
        lines.append(f"| {n_txt} | {_proven(part)} | "
                     + " | ".join(_gap_cells(part, others, "above_best_bound")) + " |")
    return lines


def reading_pairs(df: pd.DataFrame, reading: str, family: str, cell: str,
                  sc_method: str = "sc-mdc-ta") -> tuple[pd.DataFrame, pd.DataFrame]:
    """The SC and CD rows of a reading in a cell, by seed (a CD-only reading takes its
    SC rows from the reading it names)."""
    part = df[(df.family == family) & (df.cell == cell)]
    spec = BY_NAME[reading]
    sc_reading = spec.sc_from or reading
    sc = part[(part.reading == sc_reading) & (part.method == sc_method)].set_index("seed")
    cd = part[(part.reading == reading) & (part.method == "cd-mdc-ta")].set_index("seed")
    return sc, cd


def reading_reduction(df: pd.DataFrame, reading: str, family: str, cell: str,
                      column: str = "objective_s",
                      sc_method: str = "sc-mdc-ta") -> tuple[float, float, int]:
    """Mean reduction of SC against CD under ``reading``, % (95 % half-width, seeds),
    over the seeds where SC served every task (a plan that leaves tasks out is not
    comparable: its average is over fewer tasks' routes)."""
    sc, cd = reading_pairs(df, reading, family, cell, sc_method)
    seeds = sc.index[sc.unserved == 0].intersection(cd.index)
    return mean_ci(100 * (cd.loc[seeds, column] - sc.loc[seeds, column])
                   / cd.loc[seeds, column])


Variant = tuple[str, str, str]
"""(label, reading, SC method): one row of the readings matrix."""


def reading_variants(df: pd.DataFrame) -> list[Variant]:
    """Every reading in ``df`` with SC-MDC-TA literal, then with SC-MDC-TA strict (the
    paper's text: a UAV without an eligible task returns home)."""
    present = [r.name for r in READINGS if (df.reading == r.name).any()]
    return ([(name, name, "sc-mdc-ta") for name in present]
            + [(f"{name}, strict", name, "sc-mdc-ta-strict") for name in present
               if (df.method == "sc-mdc-ta-strict").any()])


def reading_matrix(df: pd.DataFrame) -> dict[str, list[tuple[float, float, int]]]:
    """SC's time reduction against CD (mean, 95 % half-width, seeds) per reading variant
    (:func:`reading_variants`), one entry per cell of :data:`CELLS`."""
    return {label: [reading_reduction(df, reading, c.family, c.cell, sc_method=sc)
                    for c in CELLS] for label, reading, sc in reading_variants(df)}


def readings_markdown(df: pd.DataFrame) -> list[str]:
    """"Which reading gives the paper's numbers": SC's reduction against CD and each
    heuristic's % above the optimum, per reading and cell."""
    present = [r for r in READINGS if (df.reading == r.name).any()]
    if len(present) < 2:
        return []
    lines = [
        "",
        "## Which reading gives the paper's numbers",
        "",
        "Each reading (`paper/heuristics.md`) re-runs the heuristics on the paper cells' "
        "scenarios; a reading that changes the scenario (coverage radius, deadline slack) "
        "has no exact optimum of its own here. Time reduction of SC-MDC-TA against "
        "CD-MDC-TA, %, mean over seeds (the seeds where SC served every task), the paper's "
        "value first; each reading with SC-MDC-TA literal (Algorithm 2's fallback) and "
        "strict (the text's 'returns to its initial point').",
        "",
        "| reading | " + " | ".join(f"{c.family} {c.cell}" for c in CELLS)
        + " | cells agreeing |",
        "|---|" + "---|" * (len(CELLS) + 1),
        "| **the paper** | " + " | ".join(f"{PAPER_REDUCTIONS[(c.family, c.cell)][0]:.1f}"
                                         for c in CELLS) + " | |",
    ]
    matrix = reading_matrix(df)
    agreeing: dict[str, list[str]] = {}
    for label, row in matrix.items():
        agreeing[label] = [f"{c.family} {c.cell}"
                           for c, (mean, half, _) in zip(CELLS, row, strict=True)
                           if _agrees(PAPER_REDUCTIONS[(c.family, c.cell)][0], mean, half)
                           == "yes"]
        cols = ["-" if math.isnan(mean) else f"{mean:.1f}" for mean, _, _ in row]
        lines.append(f"| {label} | " + " | ".join(cols) + f" | {len(agreeing[label])} |")
    lines += ["", "'cells agreeing': cells whose 95 % interval holds the paper's time "
              "reduction.", ""]
    lines += [_top_cells_sentence(df, matrix, agreeing)]
    lines += ["", "### Per reading and cell", "",
              "Reductions, %, mean ± 95 % CI (time; energy; SC-MDC-TA strict's time, over the "
              "seeds where strict served every task: 'strict seeds'); % above the best proven "
              "bound of the cell's scenario where the reading keeps it.",
              "", "| reading | family | cell | time % | energy % | strict time % | SC % above "
              "| strict % above | CD % above | seeds | strict seeds |", "|---" * 11 + "|"]
    for r in present:
        for c in CELLS:
            t = reading_reduction(df, r.name, c.family, c.cell)
            if t[2] == 0:
                continue
            e = reading_reduction(df, r.name, c.family, c.cell, "energy_j")
            st = reading_reduction(df, r.name, c.family, c.cell, sc_method="sc-mdc-ta-strict")
            above = []
            for m in ("sc-mdc-ta", "sc-mdc-ta-strict", "cd-mdc-ta"):
                sc, cd = reading_pairs(df, r.name, c.family, c.cell, m)
                rows = cd if m == "cd-mdc-ta" else sc
                above.append("-" if r.changes_scenario or rows.empty else
                             _fmt(*mean_ci(100 * rows.above_best_bound)[:2]))
            lines.append(f"| {r.name} | {c.family} | {c.cell} | {_fmt(*t[:2])} | "
                         f"{_fmt(*e[:2])} | {_fmt(*st[:2])} | " + " | ".join(above)
                         + f" | {t[2]} | {st[2]} |")
    return lines


def _nanmean(values: list[float]) -> float:
    """The mean of the finite values; NaN (without a warning) when there are none."""
    finite = [v for v in values if not math.isnan(v)]
    return sum(finite) / len(finite) if finite else math.nan


def _top_cells_sentence(df: pd.DataFrame, matrix: dict[str, list[tuple[float, float, int]]],
                        agreeing: dict[str, list[str]]) -> str:
    """Which readings reach the paper's largest reductions (19.7-24.2 %), in words."""
    top = [c for c in CELLS if PAPER_REDUCTIONS[(c.family, c.cell)][0] >= 19.0]
    means = {label: [row[CELLS.index(c)][0] for c in top] for label, row in matrix.items()}
    hold = [label for label in means
            if sum(f"{c.family} {c.cell}" in agreeing[label] for c in top) * 2 > len(top)]
    over = [label for label, v in means.items()
            if all(x >= PAPER_REDUCTIONS[(c.family, c.cell)][0]
                   for x, c in zip(v, top, strict=True))]
    best = max(means, key=lambda k: _nanmean(means[k]))
    most = max(agreeing, key=lambda k: len(agreeing[k]))
    return ("**The paper's largest reductions** (" + ", ".join(f"{c.family} {c.cell}"
                                                               for c in top) + "): "
            + (f"held within the 95 % interval in most of them by {'; '.join(hold)}. "
               if hold else "no reading holds them within its 95 % interval in most of them. ")
            + (f"Reached or exceeded in all of them by {'; '.join(over)}{_how(df, over, top)}. "
               if over else "No reading reaches them in all of them. ")
            + f"The largest mean reduction there is {_nanmean(means[best]):.1f} % ({best}). "
            + f"Most cells agreeing: {most} ({len(agreeing[most])} of {len(CELLS)}).")


def _how(df: pd.DataFrame, labels: list[str], top: list[Any]) -> str:
    """How readings reach a reduction: each heuristic's % above the optimum there."""
    parts = []
    for label, reading, sc in reading_variants(df):
        if label not in labels or BY_NAME[reading].changes_scenario:
            continue
        sc_rows, cd_rows = [], []
        for c in top:
            sc_part, cd_part = reading_pairs(df, reading, c.family, c.cell, sc)
            sc_rows.append(sc_part.above_best_bound)
            cd_rows.append(cd_part.above_best_bound)
        above_sc = 100 * pd.concat(sc_rows).mean()
        above_cd = 100 * pd.concat(cd_rows).mean()
        parts.append(f"{label}: SC {above_sc:.1f} % and CD {above_cd:.1f} % above the optimum")
    return f" ({'; '.join(parts)})" if parts else ""


def readings_figure(df: pd.DataFrame, out: Path) -> Path | None:
    """A heat map of SC's time reduction against CD, readings by cells, the paper on top."""
    import matplotlib.pyplot as plt

    if len({reading for _, reading, _ in reading_variants(df)}) < 2:
        return None
    matrix = reading_matrix(df)
    grid = np.array([[PAPER_REDUCTIONS[(c.family, c.cell)][0] for c in CELLS]]
                    + [[mean for mean, _, _ in row] for row in matrix.values()])
    fig, ax = plt.subplots(figsize=(11, 0.45 * len(grid) + 1.6))
    limit = float(np.nanmax(np.abs(grid)))
    image = ax.imshow(grid, cmap="RdBu", vmin=-limit, vmax=limit, aspect="auto")
    for (y, x), v in np.ndenumerate(grid):
        dark = not math.isnan(v) and abs(v) > 0.6 * limit
        ax.text(x, y, "-" if math.isnan(v) else f"{v:.1f}", ha="center", va="center",
                fontsize=7, color="white" if dark else "black")
    ax.set_xticks(range(len(CELLS)), [f"{c.family}\n{c.cell}" for c in CELLS], fontsize=7)
    ax.set_yticks(range(len(grid)), ["the paper", *matrix], fontsize=8)
    ax.axhline(0.5, color="black", linewidth=1)
    fig.colorbar(image, ax=ax, label="time reduction of SC against CD (%)")
    ax.set_title("Which reading gives the paper's numbers (mean over seeds)", fontsize=10)
    return save_figure(fig, out / "readings.png")


def figures(df: pd.DataFrame, out: Path) -> list[Path]:
    """Write the figures; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    readings = readings_figure(df, out)
    written += [readings] if readings else []
    df = df[df.reading == PAPER]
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
                           .above_best_bound * 100) for n in ns]
            ax.errorbar(ns, [p[0] for p in pts],
                        yerr=[0.0 if math.isnan(p[1]) else p[1] for p in pts],
                        marker="o", capsize=3, label=method)
        ax.set_xlabel("tasks n (m = 4, corners, random, hover 0-5 s)")
        ax.set_ylabel("% above the optimum (best proven bound)")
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
