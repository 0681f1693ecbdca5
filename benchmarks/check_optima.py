"""Cross-check of ``exact.py --verbose`` run files: no proven bound above a plan.

Usage: python benchmarks/check_optima.py [--assume "objective=avg tasks=50 ..."] FILE...

Every line of a scenario (``LABEL sSEED STATUS obj V bound B ...``, as
``exact.py --cells ... --verbose`` prints them) gives a plan's value, scored by the
evaluator, and a bound the solver claims to have proved. For one scenario, no bound
may lie above any plan, whichever run, code or machine each comes from: a claimed
optimum above another run's plan, or a bound above it, is a wrong proof. Runs of
different scenario options (``--objective``, ``--tasks``, ``--uavs``,
``--deadline-slack``, ``--battery-margin``) are compared only among themselves: each
scenario line takes the options of the last options line before it in its file
(``# options: ...``, which ``exact.py --cells`` prints first, so that outputs can be
joined), or of a call's options on a comment line of their own (``# --cells "..."
--seeds 0 --time-limit 600 --objective makespan``, the marker of each call in files
that join several; the options ``exact.py`` defaults to where not given); lines with
none before them take ``--assume`` (for files written before that line was printed),
or are skipped and counted. Prints each conflict, then a count; exits 1 if there is
one.
"""

from __future__ import annotations

import argparse
import re
import shlex
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

SCENARIO_LINE = re.compile(
    r"^\s+(?P<label>.+?) s(?P<seed>\d+)\s+(?P<status>optimal|feasible)\s+"
    r"obj\s+(?P<obj>[-\d.e+]+)\s+bound\s+(?P<bound>[-\d.e+]+|-)")
OPTIONS_PREFIX = "# options:"
CALL_PREFIX = "# --"
OPTIONS = ("objective", "tasks", "uavs", "deadline_slack", "battery_margin")
RTOL = 1e-6
"""Relative tolerance of a conflict: the files print values to 6 decimals."""


def options_line(**options: object) -> str:
    """The options line for a run's output (None: ``-``); ``exact.py --cells`` prints it
    first."""
    return OPTIONS_PREFIX + "".join(
        f" {name}={'-' if value is None else value}" for name, value in options.items())


def options_of(line: str) -> tuple[str, ...] | None:
    """The scenario options of an options line (``# options: objective=avg tasks=50
    ...``, as ``exact.py --cells`` prints it first), without the time limit, or of a
    call line (``# --cells ...``, :func:`call_options`); None for any other line, and
    for a call line that does not parse."""
    if line.startswith(CALL_PREFIX):
        # What follows a call's options on its line is prose: "--uavs 8:", "0.1-0.4, seed 0".
        return call_options(re.split(r":|, ", line[len("# "):])[0])
    if not line.startswith(OPTIONS_PREFIX):
        return None
    pairs = dict(item.split("=", 1) for item in line[len(OPTIONS_PREFIX):].split())
    return tuple(f"{name}={pairs.get(name, '-')}" for name in OPTIONS)


def add_scenario_options(parser: argparse.ArgumentParser) -> None:
    """``exact.py``'s scenario options (:data:`OPTIONS`), with its defaults: declared
    here once, for its command line and for :func:`call_options`."""
    parser.add_argument("--objective", choices=("avg", "makespan"), default="avg")
    parser.add_argument("--tasks", type=int, default=50)
    parser.add_argument("--uavs", type=int, default=None)
    parser.add_argument("--deadline-slack", default=None)
    parser.add_argument("--battery-margin", type=float, default=None)


def call_options(text: str) -> tuple[str, ...] | None:
    """The scenario options of ``exact.py``'s command-line options (``--cells "..."
    --seeds 0 --objective makespan``), with its defaults where not given; None where
    the text does not parse as them."""
    parser = argparse.ArgumentParser(add_help=False, exit_on_error=False)
    add_scenario_options(parser)
    try:
        args, _ = parser.parse_known_args(shlex.split(text))
    except (ValueError, argparse.ArgumentError):
        return None
    return options_of(options_line(**{name: getattr(args, name) for name in OPTIONS}))


@dataclass
class Scenario:
    """What the runs of one scenario found: plans and bounds, each with its file."""

    plans: list[tuple[float, str]] = field(default_factory=list)
    bounds: list[tuple[float, str]] = field(default_factory=list)

    def conflicts(self) -> list[tuple[tuple[float, str], tuple[float, str]]]:
        """(plan, bound) pairs with the bound above the plan."""
        return [(plan, bound) for plan in self.plans for bound in self.bounds
                if bound[0] > plan[0] + RTOL * max(1.0, abs(plan[0]))]


def read_runs(paths: list[Path], assume: tuple[str, ...] | None = None
              ) -> tuple[dict[tuple, Scenario], int]:
    """Scenarios keyed by (options, label, seed), and the count of scenario lines
    skipped for want of an options line before them (or ``assume``), or after one
    that does not parse."""
    scenarios: dict[tuple, Scenario] = defaultdict(Scenario)
    skipped = 0
    for path in paths:
        options = assume
        for line in path.read_text().splitlines():
            if line.startswith((OPTIONS_PREFIX, CALL_PREFIX)):
                options = options_of(line)  # None: the lines after it are skipped
            match = SCENARIO_LINE.match(line)
            if match is None:
                continue
            if options is None:
                skipped += 1
                continue
            scenario = scenarios[options, match["label"], int(match["seed"])]
            scenario.plans.append((float(match["obj"]), path.name))
            if match["bound"] != "-":
                scenario.bounds.append((float(match["bound"]), path.name))
    return scenarios, skipped


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", type=Path)
    parser.add_argument("--assume", help="the options of lines before any options line")
    args = parser.parse_args(argv)
    assume = None if args.assume is None else options_of(f"{OPTIONS_PREFIX} {args.assume}")
    scenarios, skipped = read_runs(args.files, assume)
    if skipped:
        print(f"skipped {skipped} scenario lines with no options line before them")
    found = 0
    for (options, label, seed), scenario in sorted(scenarios.items()):
        for (plan, plan_file), (bound, bound_file) in scenario.conflicts():
            found += 1
            print(f"conflict: {label} s{seed} ({' '.join(options)}): bound {bound:.6f} "
                  f"({bound_file}) above plan {plan:.6f} ({plan_file})")
    print(f"{len(scenarios)} scenarios, {found} conflicts")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
