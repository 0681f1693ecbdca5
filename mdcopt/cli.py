"""The ``mdcopt`` command line: ``main(argv=None) -> int``.

Bad input ends with one line on stderr naming the file and the field, and exit
status 2; never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from mdcopt import io
from mdcopt.errors import InputError, OptionError, SolverError
from mdcopt.evaluator import evaluate
from mdcopt.generator import AUTO, DISTRIBUTIONS, TAKEOFFS, ScenarioConfig, generate
from mdcopt.instance import Channel, ConstantEnergy, Instance, RotaryWingEnergy
from mdcopt.models.exact import MODELS
from mdcopt.outputs import check_output_dir, check_output_file, write_text_atomic
from mdcopt.physics import wavelength_m
from mdcopt.plan import Plan
from mdcopt.registry import METHODS, solve
from mdcopt.result import OBJECTIVES, Result
from mdcopt.tables import format_instance, format_result, safe

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_BROKEN_PIPE = 0, 1, 2, 130, 141


def _number_or(keywords: tuple[str, ...]):
    """argparse type: a finite number, or one of ``keywords`` (returned as given)."""
    def convert(text: str) -> float | str | None:
        if text in keywords:
            return None if text == "none" else text
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected a number or {'/'.join(keywords)}, got {text!r}") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        return value
    return convert


def _add_text_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON result document")
    p.add_argument("--full", action="store_true",
                   help="text output: every task of every route (default: cut to a line)")
    p.add_argument("--tasks", action="store_true",
                   help="text output: a per-task table (UAV, arrival, finish, deadline, "
                        "slack)")


def _add_instance(p: argparse.ArgumentParser) -> None:
    p.add_argument("instance", help="instance file: mdcopt JSON, TSPLIB .tsp or VRPLIB .vrp")
    _add_format_options(p)


def _add_format_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--uavs", type=int, default=None, dest="fleet", metavar="M",
                   help=".tsp/.vrp: M UAVs (default: one for TSPLIB, VEHICLES for VRPLIB)")
    p.add_argument("--ignore-capacity", action="store_true",
                   help=".vrp: leave out demands and CAPACITY (not part of this problem)")


def _read(args: argparse.Namespace) -> Instance:
    from mdcopt.formats import read_instance_file

    if args.fleet is not None and args.fleet < 1:
        raise InputError(f"must be >= 1, got {args.fleet}", "--uavs")
    return read_instance_file(args.instance, args.fleet, args.ignore_capacity)


def _add_objective(p: argparse.ArgumentParser) -> None:
    p.add_argument("--objective", choices=OBJECTIVES, default="avg",
                   help="avg: mean completion time over all UAVs (eq. 15); makespan: max")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="mdcopt",
        description="Task allocation for UAV-assisted maritime data collection: the paper's "
                    "heuristics (SC-MDC-TA, CD-MDC-TA), exact optima and their gaps.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("evaluate", help="re-score a plan (or a result file) on an instance",
                       description="Re-score a plan: {\"routes\": {uav: [task, ...]}}.")
    _add_instance(p)
    p.add_argument("plan", help="plan or result JSON file")
    _add_objective(p)
    p.add_argument("--allow-drop", action="store_true", help="unserved tasks are allowed")
    _add_text_options(p)

    p = sub.add_parser("solve", help="solve an instance with a registered method",
                       description="Methods: " + "; ".join(
                           f"{m.name}: {m.summary}" for m in METHODS.values())
                       + ". Statuses: optimal (proven), feasible (a plan; with --exact, "
                         "bound_s is the best bound proven and gap its distance), violated, "
                         "incomplete, infeasible (proven), no_solution (the time limit "
                         "stopped the search before a plan). --exact uses its whole time "
                         "limit unless it proves the answer; Ctrl-C stops it like a time "
                         "limit (exit 130). The result JSON has 'trace': [t_s, incumbent_s, "
                         "bound_s] over time.")
    _add_instance(p)
    p.add_argument("--method", choices=sorted(METHODS), default="sc-mdc-ta")
    p.add_argument("--strict", action="store_true",
                   help="SC-MDC-TA without the fallback (same as --method sc-mdc-ta-strict)")
    p.add_argument("--exact", action="store_true", help="same as --method exact")
    p.add_argument("--timing", default=None, metavar="events|slots:S|rounds",
                   help="heuristics: when idle UAVs decide (default events; slots:5 = at "
                        "the end of 5 s time slots; rounds = all together; "
                        "paper/heuristics.md)")
    p.add_argument("--cd-order", choices=("uav-first", "task-first"), default=None,
                   help="cd-mdc-ta: each idle UAV its closest task (default), or each task "
                        "in order to its closest idle UAV")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="seconds for exact (default 60) and ortools (default 5)")
    p.add_argument("--solver", default="appsi_highs",
                   help="Pyomo solver for the exact integer models (gurobi, cplex, scip, ...)")
    p.add_argument("--model", choices=MODELS, default="auto",
                   help="exact formulation: auto (a portfolio), route-based, arc-based with "
                        "lazy cuts, or the compact teaching model")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="exact: one progress line per event on stderr (time, incumbent, "
                        "bound, gap)")
    p.add_argument("--allow-drop", action="store_true",
                   help="exact/ortools: serve as many tasks as possible, then minimise")
    p.add_argument("--refine", action="store_true",
                   help="then choose the best hover points for the plan's routes (SOCP)")
    _add_objective(p)
    _add_text_options(p)
    p.add_argument("-o", "--output", help="also write the result document to this file")

    p = sub.add_parser("refine", help="best hover points for a plan's routes (an SOCP)",
                       description="Keep each UAV's tasks and order; choose the hover points "
                                   "within each task's collection_radius_m that minimise the "
                                   "objective under every deadline and the battery (cvxpy, "
                                   "Clarabel).")
    _add_instance(p)
    p.add_argument("plan", help="plan or result JSON file")
    _add_objective(p)
    _add_text_options(p)
    p.add_argument("-o", "--output", help="also write the result document to this file")

    p = sub.add_parser("generate", help="write one of the paper's scenarios (Section IV)",
                       description="Write a paper scenario; same seed, same bytes.")
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("-o", "--output", required=True, help="file to write ('-' for stdout)")
    p.add_argument("--tasks", type=int, default=50, help="n (default 50)")
    p.add_argument("--uavs", type=int, default=4, help="m (default 4)")
    p.add_argument("--takeoff", choices=TAKEOFFS, default="corners")
    p.add_argument("--distribution", choices=DISTRIBUTIONS, default="random")
    p.add_argument("--hover", default="0-5", help="none, 0-5, 10-30 or LO-HI seconds")
    p.add_argument("--area-m", type=float, default=1500.0, help="side of the square area")
    p.add_argument("--altitude-m", type=float, default=20.0)
    p.add_argument("--speed-mps", type=float, default=25.0)
    p.add_argument("--tx-power-w", type=float, default=0.1)
    p.add_argument("--coverage-radius-m", type=_number_or((AUTO,)), default=AUTO,
                   help="auto: 1200 m, raised to cover the whole area")
    p.add_argument("--comm-radius-m", type=_number_or(("none",)), default=None)
    p.add_argument("--sinr-threshold-db", type=_number_or(("none",)), default=5.0)
    p.add_argument("--battery-j", type=_number_or((AUTO, "none")), default=AUTO,
                   help="auto: battery margin x the witness plan's largest UAV energy")
    p.add_argument("--battery-margin", type=float, default=1.5)
    p.add_argument("--deadline-slack", default="1-2",
                   help="deadline = witness finish + slack x witness makespan; LO-HI or none")
    p.add_argument("--energy", choices=("constant", "rotary-wing"), default="constant")
    p.add_argument("--fly-power-w", type=float, default=87.0)
    p.add_argument("--hover-power-w", type=float, default=60.0)
    p.add_argument("--carrier-hz", type=float, default=2.4e9)
    p.add_argument("--antenna-gain", type=float, default=1.0)
    p.add_argument("--noise-w", type=float, default=1e-13)
    p.add_argument("--interference-w", type=float, default=5e-13)
    p.add_argument("--gain-form", choices=("friis", "paper"), default="friis")
    p.add_argument("--collection-radius-m", type=float, default=0.0,
                   help="hover points within this distance of each task (default 0: above it)")
    p.add_argument("--name", help="instance name (default: family and seed)")

    p = sub.add_parser("info", help="print an instance's figures")
    _add_instance(p)

    p = sub.add_parser("reproduce", help="run the paper's experiments (Section IV) with gaps",
                       description="Sweep the 12 cells of the paper's four families over "
                                   "seeds and methods into DIR/results.csv, then write "
                                   "DIR/summary.md and DIR/figures/.")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--seeds", type=int, default=None, help="seeds per cell (default 30)")
    p.add_argument("--quick", action="store_true",
                   help="2 seeds, exact 10 s, OR-Tools 1 s: a few minutes")
    p.add_argument("--methods", default=None,
                   help="comma-separated (default sc-mdc-ta,sc-mdc-ta-strict,cd-mdc-ta,"
                        "ortools,exact)")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="exact solver's limit per scenario (default 60 s)")
    p.add_argument("--ortools-time", type=float, default=None, metavar="S",
                   help="OR-Tools' limit per scenario (default 5 s)")
    p.add_argument("--tasks", type=int, default=None, help="n per scenario (default 50)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    p.add_argument("--dask", default=None, metavar="ADDRESS|local",
                   help="run on a Dask cluster (a scheduler address, or 'local')")
    p.add_argument("--resume", action="store_true", help="complete an interrupted sweep")
    p.add_argument("--no-gap-curve", action="store_true",
                   help="skip the gap-versus-n curve (n = 5, 10, ..., 50)")
    p.add_argument("--no-collection", action="store_true",
                   help="skip the collection-radius family (0 / 25 / 50 / 100 m, not in the "
                        "paper)")
    readings = p.add_mutually_exclusive_group()
    readings.add_argument("--readings", action="store_true",
                          help="the readings study only: the heuristics under each reading "
                               "of the paper (paper/heuristics.md) on the 12 cells, with the "
                               "cells' exact optima; no gap curve, no collection family")
    readings.add_argument("--no-readings", action="store_true", help="skip the readings study")
    p.add_argument("--no-report", action="store_true", help="do not write summary and figures")

    p = sub.add_parser("bench", help="run methods on instance files or folders, with gaps",
                       description="Gap analysis on any set of instances: every method on "
                                   "every file (JSON, TSPLIB .tsp, VRPLIB .vrp, or folders "
                                   "of them) into DIR/results.csv, then DIR/summary.md and "
                                   "DIR/figures/ (performance profile, gap ECDF).")
    p.add_argument("paths", nargs="+", metavar="PATH")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--methods", default=None,
                   help="comma-separated (default sc-mdc-ta,cd-mdc-ta,ortools,exact)")
    _add_objective(p)
    p.add_argument("--time-limit", type=float, default=60.0, metavar="S",
                   help="exact solver's limit per instance (default 60 s)")
    p.add_argument("--ortools-time", type=float, default=5.0, metavar="S",
                   help="OR-Tools' limit per instance (default 5 s)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: cores)")
    p.add_argument("--dask", default=None, metavar="ADDRESS|local")
    p.add_argument("--resume", action="store_true", help="complete an interrupted bench")
    p.add_argument("--recursive", action="store_true", help="descend into sub-folders")
    p.add_argument("--ignore-capacity", action="store_true",
                   help=".vrp: leave out demands and CAPACITY")
    p.add_argument("--no-report", action="store_true", help="do not write summary and figures")

    p = sub.add_parser("report", help="rebuild summary.md and figures from DIR/results.csv")
    p.add_argument("directory", metavar="DIR")

    p = sub.add_parser("export", help="write the compact or the arc model as an LP or MPS file",
                       description="Write a model for any MIP solver: the compact model whole "
                                   "(its optimum is the problem's), or the arc model's root "
                                   "with the cuts its root LP separates (a relaxation). "
                                   "Names carry the instance's ids, e.g. x[U1,T3,T5].")
    _add_instance(p)
    p.add_argument("--model", choices=("compact", "arcs"), default="compact")
    _add_objective(p)
    p.add_argument("--format", choices=("lp", "mps"), default=None,
                   help="file format (default: from the output's extension, else lp)")
    p.add_argument("-o", "--output", required=True, help="file to write")

    p = sub.add_parser("convert", help="write a TSPLIB or VRPLIB file as an instance JSON",
                       description="Convert a .tsp or .vrp file (README, 'File formats') "
                                   "to mdcopt's instance JSON.")
    _add_instance(p)
    p.add_argument("-o", "--output", required=True, help="instance JSON to write")

    p = sub.add_parser("schema", help="print the JSON Schema of a document",
                       description="Print the JSON Schema (draft 2020-12) of mdcopt's "
                                   "instance, plan or result documents.")
    p.add_argument("name", choices=("instance", "plan", "result"))

    p = sub.add_parser("demo", help="run the methods on the bundled example")
    p.add_argument("--instance", help="another instance file instead of the bundled example")
    p.add_argument("--out", default="mdcopt-demo", help="folder for the route map and results")
    return parser


def _config(args: argparse.Namespace) -> ScenarioConfig:
    energy = (ConstantEnergy(args.fly_power_w, args.hover_power_w)
              if args.energy == "constant" else RotaryWingEnergy())
    if not 1.0 <= args.carrier_hz <= 1e15:
        raise InputError(f"must be between 1 Hz and 1e15 Hz, got {args.carrier_hz}",
                         "--carrier-hz")
    try:
        channel = Channel(wavelength_m(args.carrier_hz), args.antenna_gain, args.noise_w,
                          args.interference_w, args.gain_form)
    except InputError as exc:
        raise InputError(exc.message, f"--{(exc.field or '').replace('_', '-')}") from None
    return ScenarioConfig(
        tasks=args.tasks, uavs=args.uavs, takeoff=args.takeoff, distribution=args.distribution,
        hover=args.hover, area_m=args.area_m, altitude_m=args.altitude_m,
        speed_mps=args.speed_mps, tx_power_w=args.tx_power_w,
        coverage_radius_m=args.coverage_radius_m, comm_radius_m=args.comm_radius_m,
        sinr_threshold_db=args.sinr_threshold_db, battery_j=args.battery_j,
        battery_margin=args.battery_margin, deadline_slack=args.deadline_slack,
        channel=channel, energy=energy, collection_radius_m=args.collection_radius_m)


def _print_result(result: Result, instance: Instance, args: argparse.Namespace) -> None:
    if args.json:
        sys.stdout.write(io.result_to_json(result))
    else:
        print(format_result(result, instance, full=args.full, tasks=args.tasks))


GENERATED_FIELDS = {"x": "--area-m", "y": "--area-m", "transmission_s": "--hover",
                    "wavelength_m": "--carrier-hz", "deadline_s": "--deadline-slack",
                    "deadline_slack": "--deadline-slack", "energy": "--energy"}
"""The generate option behind a field of the generated instance, where names differ."""


def generate_option(field: str | None) -> str:
    """The ``mdcopt generate`` option an error about ``field`` is about."""
    if not field:
        return "--seed"
    if field.startswith("--"):
        return field
    leaf = field.rsplit(".", 1)[-1]
    return GENERATED_FIELDS.get(leaf, "--" + leaf.replace("_", "-"))


def _cmd_generate(args: argparse.Namespace) -> int:
    if args.output != "-":
        check_output_file(args.output)
    try:
        config = _config(args)
        instance = generate(args.seed, config, args.name)
    except InputError as exc:
        raise InputError(exc.message, generate_option(exc.field), "generate") from None
    text = io.dumps(io.instance_to_dict(instance))
    if args.output == "-":
        sys.stdout.write(text)
    else:
        write_text_atomic(args.output, text)
        print(f"wrote {args.output}: {safe(instance.name)}", file=sys.stderr)
    return EXIT_OK


def _cmd_evaluate(args: argparse.Namespace) -> int:
    instance = _read(args)
    plan = io.read_plan(args.plan, instance)
    result = evaluate(instance, plan, objective=args.objective, allow_drop=args.allow_drop)
    _print_result(result, instance, args)
    return EXIT_OK


def _solve_options(args: argparse.Namespace, method: str) -> dict[str, object]:
    kind = METHODS[method].kind
    if args.time_limit is not None and not args.time_limit > 0:
        raise InputError(f"must be > 0, got {args.time_limit}", "--time-limit", "solve")
    options: dict[str, object] = {}
    if kind in ("exact", "incumbent"):
        if args.time_limit is not None:
            options["time_limit_s"] = args.time_limit
        options["allow_drop"] = args.allow_drop
    elif args.time_limit is not None or args.allow_drop:
        raise InputError(f"applies to exact, ortools and pyvrp, not {method}",
                         "--time-limit" if args.time_limit is not None else "--allow-drop",
                         "solve")
    if args.timing is not None:
        if kind != "heuristic":
            raise InputError(f"applies to the heuristics, not {method}", "--timing", "solve")
        options["timing"] = args.timing
    if args.cd_order is not None:
        if method != "cd-mdc-ta":
            raise InputError(f"applies to cd-mdc-ta, not {method}", "--cd-order", "solve")
        options["order"] = args.cd_order
    if kind == "exact":
        options["solver"] = args.solver
        options["model"] = args.model
        options["verbose"] = args.verbose
    elif args.verbose:
        raise InputError(f"applies to exact, not {method}", "--verbose", "solve")
    return options


FLAGS = {"time_limit_s": "--time-limit", "allow_drop": "--allow-drop", "order": "--cd-order"}
"""CLI flags of the API options whose names differ."""


def _cmd_solve(args: argparse.Namespace) -> int:
    if args.output:
        check_output_file(args.output, inputs=[args.instance])
    instance = _read(args)
    method = "exact" if args.exact else args.method
    if args.strict:
        if method != "sc-mdc-ta":
            raise InputError("--strict applies to sc-mdc-ta only", "--strict", "solve")
        method = "sc-mdc-ta-strict"
    try:
        result = solve(instance, method, args.objective, **_solve_options(args, method))
    except OptionError as exc:
        flag = FLAGS.get(exc.field or "", f"--{(exc.field or '').replace('_', '-')}")
        raise InputError(exc.message, flag, "solve") from None
    status = EXIT_INTERRUPTED if result.extra.get("exact", {}).get("interrupted") else EXIT_OK
    if args.refine and result.routes and result.status not in ("infeasible", "no_solution"):
        from mdcopt.hover import refine

        result = refine(instance, Plan.from_routes(instance, result.routes), args.objective,
                        method=f"{result.method}+refine")
    _write_and_print(result, instance, args)
    return status


def _write_and_print(result: Result, instance: Instance, args: argparse.Namespace) -> None:
    """Write ``-o`` (if asked) and print; a result that cannot be written is printed."""
    if args.output:
        try:
            io.write_json(args.output, result.to_dict())
        except InputError:
            # The result is not lost: it goes to stdout, whatever was asked for.
            sys.stdout.write(io.result_to_json(result))
            raise
    _print_result(result, instance, args)


def _cmd_refine(args: argparse.Namespace) -> int:
    from mdcopt.hover import refine

    if args.output:
        check_output_file(args.output, inputs=[args.instance, args.plan])
    instance = _read(args)
    plan = io.read_plan(args.plan, instance)
    _write_and_print(refine(instance, plan, args.objective), instance, args)
    return EXIT_OK


def _cmd_info(args: argparse.Namespace) -> int:
    print(format_instance(_read(args)))
    return EXIT_OK


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from mdcopt.experiments.report import report
    from mdcopt.experiments.sweep import DEFAULT_METHODS, SweepConfig, sweep

    methods = _methods(args.methods, DEFAULT_METHODS, "reproduce")
    for name in ("seeds", "tasks", "workers"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise InputError(f"must be >= 1, got {value}", f"--{name}", "reproduce")
    for name in ("time_limit", "ortools_time"):
        value = getattr(args, name)
        if value is not None and not value > 0:
            raise InputError(f"must be > 0, got {value}", f"--{name.replace('_', '-')}",
                             "reproduce")
    overrides = {"seeds": args.seeds, "methods": methods, "time_limit_s": args.time_limit,
                 "ortools_s": args.ortools_time, "tasks": args.tasks, "workers": args.workers,
                 "dask": args.dask, "resume": args.resume,
                 "gap_curve": not (args.no_gap_curve or args.readings),
                 "collection": not (args.no_collection or args.readings),
                 "readings": not args.no_readings}
    if args.quick:
        config = SweepConfig.quick(**overrides)
    else:
        config = SweepConfig(**{k: v for k, v in overrides.items() if v is not None})
    out = check_output_dir(args.out, () if args.no_report else ("figures",))
    written = sweep(out, config)
    print(f"{written} runs written to {out / 'results.csv'}", file=sys.stderr)
    if not args.no_report:
        print(f"report: {report(out)}", file=sys.stderr)
    return EXIT_OK


def _methods(text: str | None, default: tuple[str, ...], command: str) -> tuple[str, ...]:
    methods = tuple(m for m in (text or ",".join(default)).split(",") if m)
    for m in methods:
        if m not in METHODS:
            raise InputError(f"unknown method {m!r} (known: {', '.join(METHODS)})",
                             "--methods", command)
    return methods


def _cmd_bench(args: argparse.Namespace) -> int:
    from mdcopt.experiments.bench import DEFAULT_METHODS, BenchConfig, bench, instance_files
    from mdcopt.experiments.report import report

    methods = _methods(args.methods, DEFAULT_METHODS, "bench")
    for name in ("time_limit", "ortools_time"):
        if not getattr(args, name) > 0:
            raise InputError(f"must be > 0, got {getattr(args, name)}",
                             f"--{name.replace('_', '-')}", "bench")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"must be >= 1, got {args.workers}", "--workers", "bench")
    instance_files(args.paths, args.recursive)  # refuse missing paths before anything
    out = check_output_dir(args.out, () if args.no_report else ("figures",))
    config = BenchConfig(methods=methods, objective=args.objective,
                         time_limit_s=args.time_limit, ortools_s=args.ortools_time,
                         workers=args.workers or BenchConfig().workers, dask=args.dask,
                         resume=args.resume, recursive=args.recursive,
                         ignore_capacity=args.ignore_capacity)
    written, errors = bench(args.paths, out, config)
    print(f"{written} runs written to {out / 'results.csv'}", file=sys.stderr)
    if not args.no_report:
        print(f"report: {report(out)}", file=sys.stderr)
    if errors:
        print(f"mdcopt: {errors} runs ended in error (see the 'message' column)",
              file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    from mdcopt.experiments.report import report

    print(report(check_output_dir(args.directory, ("figures",))))
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from mdcopt.models.export import export_model

    check_output_file(args.output, inputs=[args.instance])
    instance = _read(args)
    suffix = Path(args.output).suffix.lower().lstrip(".")
    fmt = args.format or (suffix if suffix in ("lp", "mps") else "lp")
    comment = export_model(instance, args.model, args.objective, fmt, args.output)
    print(f"wrote {args.output}: {comment.splitlines()[0]}", file=sys.stderr)
    return EXIT_OK


def _cmd_convert(args: argparse.Namespace) -> int:
    check_output_file(args.output, inputs=[args.instance])
    instance = _read(args)
    write_text_atomic(args.output, io.dumps(io.instance_to_dict(instance)))
    print(f"wrote {args.output}: {safe(instance.name)}, {instance.m} UAVs, {instance.n} tasks",
          file=sys.stderr)
    return EXIT_OK


def _cmd_schema(args: argparse.Namespace) -> int:
    from mdcopt.schema import schema_text

    sys.stdout.write(schema_text(args.name))
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    from mdcopt.demo import run_demo

    return run_demo(args.instance, check_output_dir(args.out))


COMMANDS = {"evaluate": _cmd_evaluate, "solve": _cmd_solve, "generate": _cmd_generate,
            "info": _cmd_info, "reproduce": _cmd_reproduce, "bench": _cmd_bench,
            "report": _cmd_report, "refine": _cmd_refine, "export": _cmd_export,
            "convert": _cmd_convert, "schema": _cmd_schema, "demo": _cmd_demo}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``mdcopt`` command line; returns the exit status."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse has printed its usage line and error
        return int(exc.code or 0)
    try:
        return COMMANDS[args.command](args)
    except InputError as exc:
        print(f"mdcopt: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SolverError as exc:
        print(f"mdcopt: solver error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print("mdcopt: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (`mdcopt ... | head`): stop quietly, and keep Python
        # from complaining again when it flushes stdout at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if __name__ == "__main__":
    sys.exit(main())
