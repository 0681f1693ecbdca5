"""The report of a bench directory: summary.md, the performance profile, the gap ECDF.

Over all rows of an instance: the best proven bound (the largest ``bound_s``) and the
best known plan (the least objective of a plan that breaks nothing and serves every
task). Per row: % above the best proven bound, 100 (objective - bound) / bound, and %
above the best known plan.

The Dolan-Moré performance profile of a method s is rho_s(tau), the fraction of
instances on which s's objective is at most tau times the best objective any method
reached there (a method without a feasible plan counts as infinitely far). rho_s(1) is
the share of instances s wins; the height where a curve levels off is the share it
solves at all.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from mdcopt.experiments.report import METHOD_ORDER, save_figure

FEASIBLE = ("optimal", "feasible")


def with_bests(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with each instance's best bound and best known plan, and the % above each."""
    df = df.copy()
    ok = df["status"].isin(FEASIBLE) & (df["unserved"] == 0)
    df["best_bound_s"] = df.groupby("instance")["bound_s"].transform("max")
    df["best_known_s"] = df["objective_s"].where(ok).groupby(df["instance"]).transform("min")
    served = ok | ((df["status"] == "violated") & (df["unserved"] == 0))
    with np.errstate(divide="ignore", invalid="ignore"):
        df["pct_above_bound"] = np.where(
            served & (df["best_bound_s"] > 0),
            100 * (df["objective_s"] - df["best_bound_s"]) / df["best_bound_s"], np.nan)
        df["pct_above_known"] = np.where(
            served & (df["best_known_s"] > 0),
            100 * (df["objective_s"] - df["best_known_s"]) / df["best_known_s"], np.nan)
    return df


def performance_profile(df: pd.DataFrame, taus: np.ndarray | None = None
                        ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(taus, {method: rho(tau)}) of the feasible plans' objectives (see the module
    docstring); ``taus`` default to every ratio that occurs, and 1."""
    ok = df[df["status"].isin(FEASIBLE) & (df["unserved"] == 0)]
    table = ok.pivot_table(index="instance", columns="method", values="objective_s",
                           aggfunc="min")
    instances = sorted(set(df["instance"]))
    methods = [m for m in METHOD_ORDER if m in set(df["method"])] + sorted(
        set(df["method"]) - set(METHOD_ORDER))
    values = table.reindex(index=instances, columns=methods).to_numpy(dtype=float)
    solved = ~np.isnan(values)
    best = np.where(solved, values, np.inf).min(axis=1, initial=np.inf)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = np.where(best > 0, values / best, np.where(values == best, 1.0, np.inf))
    ratios = np.where(solved, ratios, np.inf)
    if taus is None:
        taus = np.unique(np.concatenate([[1.0], ratios[np.isfinite(ratios)]]))
    rho = {m: np.array([(ratios[:, k] <= t * (1 + 1e-12)).mean() for t in taus])
           for k, m in enumerate(methods)}
    return taus, rho


def _pct(values: pd.Series) -> str:
    v = values.dropna()
    if v.empty:
        return "- | - | -"
    return f"{v.mean():.2f} | {v.median():.2f} | {v.max():.2f}"


def summary_markdown(df: pd.DataFrame) -> str:
    """The bench's summary.md."""
    df = with_bests(df)
    n_inst = df["instance"].nunique()
    methods = [m for m in METHOD_ORDER if m in set(df["method"])] + sorted(
        set(df["method"]) - set(METHOD_ORDER))
    wins = df[df["pct_above_known"].abs() <= 1e-7]
    lines = [
        "# Bench summary", "",
        f"{n_inst} instances, {len(df)} runs; objective {', '.join(sorted(set(df['objective'])))}. "
        "% above the bound is 100 (objective - best proven bound) / best proven bound, over "
        "all rows of an instance; % above the best known uses the best plan that breaks "
        "nothing and serves every task. A win is a plan equal to the best known.", "",
        "| method | instances | solved | proven optimal | % above bound: mean | median | max "
        "| % above best known: mean | median | max | wins | mean runtime s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for m in methods:
        part = df[df["method"] == m]
        solved = int((part["status"].isin(FEASIBLE) & (part["unserved"] == 0)).sum())
        lines.append(
            f"| {m} | {part['instance'].nunique()} | {solved} | "
            f"{int((part['status'] == 'optimal').sum())} | {_pct(part['pct_above_bound'])} | "
            f"{_pct(part['pct_above_known'])} | {int((wins['method'] == m).sum())} | "
            f"{part['runtime_s'].mean():.2f} |")
    lines += ["", "## Performance profile", "",
              "`figures/performance_profile.png`: for each method, the fraction of instances "
              "(y) on which its objective is within a factor tau (x) of the best any method "
              "found there (Dolan and Moré 2002). Read it left to right: the height at tau = 1 "
              "is the share of instances the method wins, a curve that rises fast is close to "
              "the best everywhere, and the height where it levels off is the share it solves "
              "at all. `figures/gap_ecdf.png`: per method, the share of instances within x % "
              "of the best proven bound.", "",
              "## Per instance", "",
              "| instance | n | m | best bound s | best known s | "
              + " | ".join(methods) + " |",
              "|" + "---|" * (5 + len(methods))]
    for inst, part in df.groupby("instance", sort=True):
        cells = []
        for m in methods:
            r = part[part["method"] == m]
            if r.empty:
                cells.append("-")
                continue
            row = r.iloc[0]
            obj = "-" if pd.isna(row["objective_s"]) or row["status"] in (
                "error", "infeasible", "no_solution") else f"{row['objective_s']:.3f}"
            cells.append(f"{obj} ({row['status']})")
        first = part.iloc[0]
        bound = "-" if pd.isna(first["best_bound_s"]) else f"{first['best_bound_s']:.3f}"
        known = "-" if pd.isna(first["best_known_s"]) else f"{first['best_known_s']:.3f}"
        lines.append(f"| {inst} | {int(first['n'])} | {int(first['m'])} | {bound} | {known} | "
                     + " | ".join(cells) + " |")
    errors = df[df["status"] == "error"]
    if not errors.empty:
        lines += ["", "## Errors", ""]
        lines += [f"- {r.instance} / {r.method}: {r.message}" for r in errors.itertuples()]
    return "\n".join(lines) + "\n"


def figures(df: pd.DataFrame, out: Path) -> list[Path]:
    """figures/performance_profile.png and figures/gap_ecdf.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    taus, rho = performance_profile(df)
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    top = max(float(taus.max()), 1.0) * 1.05
    for m, values in rho.items():
        ax.step([*taus, top], [*values, values[-1]], where="post", label=m)
    ax.set_xlabel("tau (objective / best objective of the instance)")
    ax.set_ylabel("fraction of instances")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Performance profile", fontsize=10)
    ax.legend(fontsize=8)
    profile = save_figure(fig, out / "performance_profile.png")
    fig, ax = plt.subplots(figsize=(6.0, 4.0))
    gaps = with_bests(df)
    for m in rho:
        v = np.sort(gaps.loc[gaps["method"] == m, "pct_above_bound"].dropna().to_numpy())
        if v.size:
            ax.step(v, np.arange(1, v.size + 1) / df["instance"].nunique(), where="post",
                    label=m)
    ax.set_xlabel("% above the best proven bound")
    ax.set_ylabel("fraction of instances")
    ax.set_title("Gap ECDF", fontsize=10)
    ax.legend(fontsize=8)
    return [profile, save_figure(fig, out / "gap_ecdf.png")]
