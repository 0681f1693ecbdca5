"""What a person reads: the text output of results and instances."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from mdcopt import io
from mdcopt.evaluator import evaluate
from mdcopt.plan import Plan
from mdcopt.tables import format_instance, format_result, route_line

DATA = Path(__file__).parent / "data"


def golden():
    instance = io.read_instance(DATA / "tiny.json")
    plan = Plan.from_routes(instance, {"U1": ["T1", "T3"], "U2": ["T2"]})
    return instance, evaluate(instance, plan)


def test_text_output_shows_routes_and_on_request_the_schedule():
    instance, result = golden()
    text = format_result(result, instance)
    assert "U1  depot > T1 > T3 > depot" in text
    assert "U2  depot > T2 > depot" in text
    assert "arrival_s" not in text
    table = format_result(result, instance, tasks=True).splitlines()
    header = next(k for k, line in enumerate(table) if line.startswith("task"))
    rows = {line.split()[0]: line.split() for line in table[header + 2:]}
    # U1 (0,0) -> T1 (30,40): 50 m at 10 m/s, arrival 5.00, hover 2 s, finish 7.00,
    # deadline 100 -> slack 93.00; -> T3 (50,80): 44.72 m, arrival 11.47, finish 11.97.
    assert rows["T1"] == ["T1", "U1", "5.00", "7.00", "100.00", "93.00"]
    assert rows["T3"][:4] == ["T3", "U1", "11.47", "11.97"] and rows["T3"][4:] == ["-", "-"]
    assert rows["T2"][:2] == ["T2", "U2"]


def test_long_routes_are_cut_unless_full():
    tasks = [f"T{k}" for k in range(200)]
    short = route_line(tasks)
    assert len(short) <= 100 and "more)" in short
    assert short.startswith("depot > T0 > ") and short.endswith("> T199 > depot")
    assert route_line(tasks, full=True).count(">") == 201


def test_violations_name_the_task_the_size_and_the_worst_first():
    instance, _ = golden()
    tight = dataclasses.replace(instance, tasks=tuple(
        dataclasses.replace(t, deadline_s=6.0) for t in instance.tasks))
    result = evaluate(tight, Plan.from_routes(tight, {"U1": ["T1", "T3"], "U2": ["T2"]}))
    line = next(x for x in format_result(result, tight).splitlines() if "deadline x" in x)
    # T3 finishes at 11.97 s (5.97 s late), T1 at 7 (1 s late), T2 at 5.47 (on time).
    assert line.strip().startswith("deadline x2: T3 on U1 +5.972 s, T1 on U1 +1.000 s")


def test_control_characters_in_ids_are_escaped():
    instance, result = golden()
    shown = format_result(dataclasses.replace(result, instance="evil\x1b[2J"), instance)
    assert "\x1b" not in shown and "\\x1b[2J" in shown


def test_info_tells_unlimited_impossible_and_ranges_apart():
    instance, _ = golden()
    assert "link radius U1      unlimited" in format_instance(instance)
    limited = dataclasses.replace(instance, comm_radius_m=60.0)
    assert "link radius U2      60.0 m (all 3 tasks)" in format_instance(limited)
    hopeless = dataclasses.replace(instance, sinr_threshold_db=300.0)
    assert "impossible (no task reachable)" in format_instance(hopeless)
    mixed = dataclasses.replace(instance, sinr_threshold_db=5.0, tasks=tuple(
        dataclasses.replace(t, tx_power_w=p) for t, p in zip(instance.tasks, (0.1, 1.0, 1e-30),
                                                              strict=True)))
    line = next(x for x in format_instance(mixed).splitlines() if x.startswith("link radius U1"))
    assert "(T1) - " in line and "(T2)" in line and "impossible for 1 (T3)" in line
