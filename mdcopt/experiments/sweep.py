"""``mdcopt reproduce``: the sweep over the paper's cells, seeds and methods.

One code path decides what runs (:func:`plan_jobs`); what is written, and where it
runs (a local process pool or a Dask cluster), is :func:`mdcopt.experiments.runner.run_jobs`,
which ``mdcopt bench`` shares. A job is one scenario (cell, seed) with the methods
still missing for it; the exact solver runs first, so that the heuristics' gaps to its
bound are known when their rows are written.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mdcopt.evaluator import no_plan_result
from mdcopt.experiments.families import CELLS, COLLECTION, GAP_CURVE, Cell, cell_seed
from mdcopt.experiments.readings import BY_NAME, PAPER, STUDY, Reading
from mdcopt.experiments.results import REPRODUCE, is_legacy, key_of, read_rows
from mdcopt.experiments.runner import run_jobs
from mdcopt.generator import generate
from mdcopt.registry import METHODS, solve
from mdcopt.result import Result
from mdcopt.version import mdcopt_version

DEFAULT_METHODS = ("sc-mdc-ta", "sc-mdc-ta-strict", "cd-mdc-ta", "ortools", "exact")


@dataclass(frozen=True)
class SweepConfig:
    """What a sweep runs. ``quick``: 2 seeds, exact 10 s, OR-Tools 1 s."""

    seeds: int = 30
    methods: tuple[str, ...] = DEFAULT_METHODS
    time_limit_s: float = 60.0
    ortools_s: float = 5.0
    tasks: int = 50
    workers: int = os.cpu_count() or 1
    dask: str | None = None
    resume: bool = False
    gap_curve: bool = True
    collection: bool = True
    readings: bool = True

    @classmethod
    def quick(cls, **overrides: Any) -> SweepConfig:
        """Few seeds and short limits: a few minutes on two cores."""
        base: dict[str, Any] = {"seeds": 2, "time_limit_s": 10.0, "ortools_s": 1.0}
        base.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**base)


Run = tuple[str, str]
"""(method, reading name): one row of a scenario."""


@dataclass(frozen=True)
class Job:
    """One scenario (a cell's seed, under a reading that may change it) and the runs
    to make on it."""

    cell: Cell
    seed: int
    runs: tuple[Run, ...]
    tasks: int
    time_limit_s: float
    ortools_s: float
    known_bound_s: float | None = None
    scenario: str = PAPER  # the reading whose scenario this is

    @property
    def methods(self) -> tuple[str, ...]:
        """The methods of the paper reading's runs."""
        return tuple(m for m, r in self.runs if r == PAPER)


def cells(config: SweepConfig) -> tuple[Cell, ...]:
    """The paper's 12 cells, and the gap-versus-n curve's where asked for."""
    return (*CELLS, *(GAP_CURVE if config.gap_curve else ()),
            *(COLLECTION if config.collection else ()))


def scenario_runs(config: SweepConfig, cell: Cell) -> dict[str, list[Run]]:
    """The runs of a cell's seed, by the scenario they need (``paper``: the cell's)."""
    runs: dict[str, list[Run]] = {PAPER: [(m, PAPER) for m in config.methods]}
    if config.readings and cell in CELLS:
        for reading in STUDY:
            runs.setdefault(reading.scenario, []).extend(
                (m, reading.name) for m in reading.methods)
    return runs


def plan_jobs(config: SweepConfig, done: list[dict[str, str]]) -> list[Job]:
    """Every scenario with the runs not yet in ``done``."""
    finished = {key_of(r) for r in done}
    bounds: dict[tuple[str, str, int, str], float] = {}
    for r in done:
        if r["bound_s"]:
            k = (r["family"], r["cell"], int(r["seed"]), BY_NAME[r["reading"]].scenario)
            bounds[k] = max(bounds.get(k, -math.inf), float(r["bound_s"]))
    jobs = []
    for cell in cells(config):
        for seed in range(config.seeds):
            for scenario, runs in scenario_runs(config, cell).items():
                todo = [(m, r) for m, r in runs
                        if (cell.family, cell.cell, seed, m, r) not in finished]
                # The exact solver first: its bound scores the others.
                todo.sort(key=lambda run: METHODS[run[0]].kind != "exact")
                if todo:
                    jobs.append(Job(cell, seed, tuple(todo), config.tasks,
                                    config.time_limit_s, config.ortools_s,
                                    bounds.get((cell.family, cell.cell, seed, scenario)),
                                    scenario))
    return jobs


def _row(job: Job, result: Result, reading: str, n: int, m: int,
         best_bound: float | None) -> dict[str, Any]:
    obj = result.avg_completion_s
    gap = None
    if best_bound is not None and obj and not result.unserved:
        gap = (obj - best_bound) / obj
    return {
        "family": job.cell.family, "cell": job.cell.cell, "seed": job.seed, "n": n, "m": m,
        "method": result.method, "objective_s": obj, "makespan_s": result.makespan_s,
        "energy_j": result.total_energy_j, "status": result.status, "bound_s": result.bound_s,
        "gap_to_best_bound": gap, "violations": len(result.violations),
        "runtime_s": round(result.runtime_s, 4), "unserved": len(result.unserved),
        "instance": result.instance, "reading": reading, "mdcopt_version": mdcopt_version(),
        "routes": json.dumps(result.routes, separators=(",", ":")),
    }


def run_job(job: Job) -> list[dict[str, Any]]:
    """Generate the job's scenario and make its runs; the rows to write."""
    config = BY_NAME[job.scenario].config(job.cell.config(job.tasks))
    instance = generate(cell_seed(job.cell, job.seed), config)
    results = [_run(job, instance, method, BY_NAME[reading]) for method, reading in job.runs]
    bounds = [r.bound_s for r in results if r.bound_s is not None]
    if job.known_bound_s is not None:
        bounds.append(job.known_bound_s)
    best = max(bounds) if bounds else None
    return [_row(job, r, reading, instance.n, instance.m, best)
            for r, (_, reading) in zip(results, job.runs, strict=True)]


def _run(job: Job, instance: Any, method: str, reading: Reading) -> Result:
    """One method on one scenario under ``reading``'s options."""
    kind = METHODS[method].kind
    options: dict[str, Any] = reading.method_options(method)
    if kind == "exact":
        options["time_limit_s"] = job.time_limit_s
    elif kind == "incumbent":
        options["time_limit_s"] = job.ortools_s
    try:
        return solve(instance, method, "avg", **options)
    except Exception as exc:  # one failing run must not end a sweep of thousands
        return no_plan_result(instance, objective="avg", method=method, status="error",
                              message=f"{type(exc).__name__}: {exc}")


RUN_FILE = "run.json"
"""The configuration of a run, beside its results.csv; a resume must match it."""

MATCHED = ("tasks", "time_limit_s", "ortools_s")
"""What a resume must share with the rows already there (seeds, methods and the gap
curve may grow)."""


def write_run_config(out: Path, config: SweepConfig) -> None:
    """Record what the run's rows are made with."""
    from mdcopt.io import dumps
    from mdcopt.outputs import write_text_atomic

    doc = {"tasks": config.tasks, "time_limit_s": config.time_limit_s,
           "ortools_s": config.ortools_s, "seeds": config.seeds,
           "methods": list(config.methods), "gap_curve": config.gap_curve,
           "collection": config.collection, "readings": config.readings,
           "mdcopt_version": mdcopt_version()}
    write_text_atomic(out / RUN_FILE, dumps(doc))


def check_resume(out: Path, config: SweepConfig, done: list[dict[str, str]]) -> None:
    """Refuse a resume whose configuration differs from the rows' (naming the
    difference): their run.json, or, for a run without one, the rows' n."""
    from mdcopt.errors import InputError
    from mdcopt.io import load_json, read_input_text

    if not done:
        return
    record = out / RUN_FILE
    if record.exists():
        try:
            doc = load_json(read_input_text(record))
        except InputError as exc:
            raise exc.with_source(str(record)) from None
        for key in MATCHED:
            if not isinstance(doc, dict) or doc.get(key) != getattr(config, key):
                had = doc.get(key) if isinstance(doc, dict) else None
                raise InputError(f"the rows were made with {key} = {had}, this resume asks for "
                                 f"{getattr(config, key)}; use the same options or another "
                                 "--out", source=str(record))
        return
    paper = {(c.family, c.cell) for c in CELLS}
    sizes = {int(r["n"]) for r in done if (r["family"], r["cell"]) in paper}
    if sizes and sizes != {config.tasks}:
        raise InputError(f"the rows have n = {sorted(sizes)}, this resume asks for "
                         f"--tasks {config.tasks}", source=str(out / "results.csv"))


def sweep(out: Path, config: SweepConfig, progress: bool | None = None) -> int:
    """Run the sweep into ``out/results.csv``; returns how many runs were written.

    Without ``config.resume`` an existing results.csv is an error (nothing is
    overwritten); with it, finished (family, cell, seed, method) rows are kept and
    skipped.
    """
    from mdcopt.errors import InputError

    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.csv"
    done = read_rows(path)
    if done and not config.resume:
        raise InputError("exists; pass --resume to complete it", source=str(path))
    if is_legacy(path):
        raise InputError("was written by an older mdcopt (no reading and mdcopt_version "
                         "columns): `mdcopt report` reads it, a resume needs another --out",
                         source=str(path))
    check_resume(out, config, done)
    write_run_config(out, config)
    jobs = plan_jobs(config, done)
    return run_jobs(path, REPRODUCE, jobs, run_job, done, config.workers, config.dask, progress)
