"""``mdcopt bench``: every method on a set of instance files, with gaps.

The job source is the files (JSON, TSPLIB ``.tsp``, VRPLIB ``.vrp``, or folders of
them); the rest — executor, resume, rows appended as each instance finishes, progress —
is :func:`mdcopt.experiments.runner.run_jobs`, as for ``mdcopt reproduce``. A file that
does not parse stops nothing: it gets one ``error`` row per method naming the file and
the field. Each row's ``gap_to_best_bound`` and ``pct_above_best_known`` use the best
bound and best plan among the instance's rows; ``mdcopt report`` recomputes them over
all rows.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mdcopt.errors import InputError
from mdcopt.evaluator import no_plan_result
from mdcopt.experiments.results import BENCH, read_rows
from mdcopt.experiments.runner import run_jobs
from mdcopt.formats import INSTANCE_SUFFIXES, read_instance_file
from mdcopt.registry import METHODS, solve
from mdcopt.result import Objective, Result

DEFAULT_METHODS = ("sc-mdc-ta", "cd-mdc-ta", "ortools", "exact")


@dataclass(frozen=True)
class BenchConfig:
    """What a bench runs."""

    methods: tuple[str, ...] = DEFAULT_METHODS
    objective: Objective = "avg"
    time_limit_s: float = 60.0
    ortools_s: float = 5.0
    workers: int = os.cpu_count() or 1
    dask: str | None = None
    resume: bool = False
    recursive: bool = False
    ignore_capacity: bool = False


@dataclass(frozen=True)
class BenchJob:
    """One instance file and the methods still to run on it."""

    path: str
    methods: tuple[str, ...]
    config: BenchConfig


def instance_files(paths: list[str], recursive: bool = False) -> list[str]:
    """The instance files of ``paths`` (files as given; folders' files with an instance
    suffix, sorted, their sub-folders too if ``recursive``).

    Raises
    ------
    InputError
        For a path that does not exist, or a folder without instance files.
    """
    out: list[str] = []
    for given in paths:
        path = Path(given)
        if path.is_dir():
            pattern = "**/*" if recursive else "*"
            found = sorted(str(p) for p in path.glob(pattern)
                           if p.is_file() and p.suffix.lower() in INSTANCE_SUFFIXES)
            if not found:
                raise InputError("has no .json, .tsp or .vrp files", source=given)
            out.extend(found)
        elif path.exists():
            out.append(given)
        else:
            raise InputError("does not exist", source=given)
    return list(dict.fromkeys(out))


def plan_bench_jobs(files: list[str], config: BenchConfig, done: list[dict[str, str]]
                    ) -> list[BenchJob]:
    """Every file with the methods not yet in ``done`` (the exact solver first)."""
    finished = {BENCH.key_of(r) for r in done}
    jobs = []
    for path in files:
        todo = tuple(sorted((m for m in config.methods if (path, m) not in finished),
                            key=lambda m: METHODS[m].kind != "exact"))
        if todo:
            jobs.append(BenchJob(path, todo, config))
    return jobs


def _options(method: str, config: BenchConfig) -> dict[str, Any]:
    kind = METHODS[method].kind
    if kind == "exact":
        return {"time_limit_s": config.time_limit_s}
    if kind == "incumbent":
        return {"time_limit_s": config.ortools_s}
    return {}


def run_bench_job(job: BenchJob) -> list[dict[str, Any]]:
    """Read the job's file and run its methods; the rows to write."""
    from mdcopt.version import mdcopt_version

    cfg = job.config
    try:
        instance = read_instance_file(job.path, ignore_capacity=cfg.ignore_capacity)
    except InputError as exc:
        return [{"instance": job.path, "n": 0, "m": 0, "method": method,
                 "objective": cfg.objective, "status": "error", "violations": 0,
                 "unserved": 0, "runtime_s": 0.0, "mdcopt_version": mdcopt_version(),
                 "routes": "{}", "message": str(exc)} for method in job.methods]
    results: list[Result] = []
    for method in job.methods:
        try:
            results.append(solve(instance, method, cfg.objective, **_options(method, cfg)))
        except Exception as exc:  # one failing run must not end a bench
            results.append(no_plan_result(instance, objective=cfg.objective, method=method,
                                          status="error", message=f"{type(exc).__name__}: {exc}"))
    bound, known = best_of(results)
    rows = []
    for r in results:
        row = {k: v for k, v in r.to_row().items() if k in BENCH.columns}
        row.update(instance=job.path, n=instance.n, m=instance.m, mdcopt_version=mdcopt_version(),
                   gap_to_best_bound=gap_to(r, bound), pct_above_best_known=pct_above(r, known))
        rows.append(row)
    return rows


def feasible(r: Result) -> bool:
    """Whether a result's plan counts for the best known plan (breaks nothing, serves all)."""
    return r.status in ("optimal", "feasible") and not r.unserved


def best_of(results: list[Result]) -> tuple[float | None, float | None]:
    """The best proven bound and the best feasible objective among ``results``."""
    bounds = [r.bound_s for r in results if r.bound_s is not None]
    plans = [r.objective_s for r in results if feasible(r) and r.objective_s is not None]
    return (max(bounds) if bounds else None), (min(plans) if plans else None)


def gap_to(r: Result, bound: float | None) -> float | None:
    """(objective - bound) / objective of a plan that serves every task."""
    if bound is None or r.objective_s is None or r.unserved or r.status in (
            "error", "infeasible", "no_solution") or not r.objective_s > 0:
        return None
    return (r.objective_s - bound) / r.objective_s


def pct_above(r: Result, known: float | None) -> float | None:
    """100 (objective - best known) / best known, for a plan that serves every task."""
    if known is None or r.objective_s is None or r.unserved or r.status in (
            "error", "infeasible", "no_solution") or not known > 0:
        return None
    return 100.0 * (r.objective_s - known) / known


def bench(paths: list[str], out: Path, config: BenchConfig,
          progress: bool | None = None) -> tuple[int, int]:
    """Run the bench into ``out/results.csv``; returns (rows written, error rows in all).

    Without ``config.resume`` an existing results.csv is an error (nothing is
    overwritten); with it, finished (instance, method) rows are kept and skipped.
    """
    files = instance_files(paths, config.recursive)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.csv"
    done = read_rows(path, BENCH)
    if done and not config.resume:
        raise InputError("exists; pass --resume to complete it", source=str(path))
    jobs = plan_bench_jobs(files, config, done)
    written = run_jobs(path, BENCH, jobs, run_bench_job, done, config.workers, config.dask,
                       progress)
    errors = sum(1 for r in read_rows(path, BENCH) if r["status"] == "error")
    return written, errors


__all__ = ["BenchConfig", "bench", "instance_files"]
