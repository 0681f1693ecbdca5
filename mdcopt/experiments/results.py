"""results.csv: the long-format table of a sweep, appended to row by row.

One row per (family, cell, seed, method). Rows are appended and flushed to disk as each
run finishes; a row is one ``write`` of one line, so an interrupted sweep leaves at most
a torn last line, which :func:`read_rows` drops (and :func:`repair` cuts off) so that
``--resume`` reruns that run.

Anything else that is not as written is refused by :func:`read_rows` with one line
naming the file and the row: a header that is not exactly :data:`COLUMNS`, a row with
too few or too many fields, a field of the wrong type (a seed that is not a whole
number, an unknown method or status, a number that is not one, routes that are not a
JSON object of task lists), a key that repeats, bytes that are not UTF-8. Nothing is
appended to such a file: the user repairs it, or starts a fresh run directory.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mdcopt.errors import InputError


@dataclass(frozen=True)
class Table:
    """The layout of one kind of results.csv: its columns, the key that names a run,
    and the columns checked as whole numbers, numbers and text."""

    kind: str
    columns: tuple[str, ...]
    key: tuple[str, ...]
    ints: tuple[str, ...]
    numbers: tuple[str, ...]
    texts: tuple[str, ...]  # must not be empty
    legacy: tuple[str, ...] = ()  # the columns of an older mdcopt's file, still read
    legacy_defaults: tuple[tuple[str, str], ...] = ()  # what its missing columns hold

    def key_of(self, row: dict[str, Any]) -> tuple[Any, ...]:
        """The identity of a row."""
        return tuple(int(row[c]) if c in self.ints else str(row[c]) for c in self.key)


REPRODUCE = Table(
    kind="reproduce",
    columns=("family", "cell", "seed", "n", "m", "method", "objective_s", "makespan_s",
             "energy_j", "status", "bound_s", "gap_to_best_bound", "violations", "runtime_s",
             "unserved", "instance", "reading", "mdcopt_version", "routes"),
    key=("family", "cell", "seed", "method", "reading"),
    ints=("seed", "n", "m", "violations", "unserved"),
    numbers=("objective_s", "makespan_s", "energy_j", "bound_s", "gap_to_best_bound",
             "runtime_s"),
    texts=("family", "cell", "reading"),
    legacy=("family", "cell", "seed", "n", "m", "method", "objective_s", "makespan_s",
            "energy_j", "status", "bound_s", "gap_to_best_bound", "violations", "runtime_s",
            "unserved", "instance", "routes"),
    legacy_defaults=(("reading", "paper"), ("mdcopt_version", "")))
"""The rows of ``mdcopt reproduce``: one per (family, cell, seed, method, reading); the
reading is ``paper`` except in the readings study (``mdcopt/experiments/readings.py``)."""

BENCH = Table(
    kind="bench",
    columns=("instance", "n", "m", "method", "objective", "status", "objective_s",
             "makespan_s", "energy_j", "bound_s", "gap_to_best_bound", "pct_above_best_known",
             "violations", "unserved", "runtime_s", "mdcopt_version", "routes", "message"),
    key=("instance", "method"),
    ints=("n", "m", "violations", "unserved"),
    numbers=("objective_s", "makespan_s", "energy_j", "bound_s", "gap_to_best_bound",
             "pct_above_best_known", "runtime_s"),
    texts=("instance", "objective"))
"""The rows of ``mdcopt bench``: one per (instance file, method)."""

TABLES = (REPRODUCE, BENCH)
COLUMNS = REPRODUCE.columns
KEY = REPRODUCE.key


def key_of(row: dict[str, Any]) -> tuple[Any, ...]:
    """The identity of a row of ``mdcopt reproduce``."""
    return REPRODUCE.key_of(row)


def repair(path: Path) -> None:
    """Cut off a torn last line (a run killed while writing)."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def read_rows(path: Path, table: Table = REPRODUCE) -> list[dict[str, str]]:
    """The complete rows of ``path`` (none if it does not exist), each checked.

    Raises
    ------
    InputError
        Naming the file and the row (its line in the file), for anything that is not
        as :class:`ResultsWriter` writes it.
    """
    if not path.exists():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        data = data[: data.rfind(b"\n") + 1]  # a torn last line: the run is redone
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(f"row {line}: not UTF-8 text (byte {exc.start})",
                         source=str(path)) from None
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = next(reader, None)
    except csv.Error as exc:
        raise InputError(f"row 1: {exc}", source=str(path)) from None
    if header is None:
        return []
    columns = table.columns
    if table.legacy and tuple(header) == table.legacy:
        columns = table.legacy
    elif tuple(header) != table.columns:
        raise InputError(f"row 1: the header is not that of mdcopt {table.kind} "
                         f"({_header_difference(header, table)})", source=str(path))
    rows: list[dict[str, str]] = []
    seen: dict[tuple[Any, ...], int] = {}
    while True:
        line = reader.line_num + 1
        try:
            record = next(reader, None)
        except csv.Error as exc:
            raise InputError(f"row {line}: {exc}", source=str(path)) from None
        if record is None:
            return rows
        row = _checked(record, line, path, table, columns)
        key = table.key_of(row)
        if key in seen:
            raise InputError(f"row {line}: repeats the run of row {seen[key]} "
                             f"({', '.join(map(str, key))})", source=str(path))
        seen[key] = line
        rows.append(row)


def _header(path: Path) -> tuple[str, ...] | None:
    """The first row of ``path`` (None if it cannot be read)."""
    try:
        with path.open(encoding="utf-8", errors="replace", newline="") as f:
            return tuple(next(csv.reader(f), []))
    except OSError:
        return None


def table_of(path: Path) -> Table:
    """The kind of results.csv at ``path``, from its header (reproduce if unknown)."""
    header = _header(path)
    return next((t for t in TABLES if header == t.columns), REPRODUCE)


def _header_difference(header: list[str], table: Table) -> str:
    for k, (got, want) in enumerate(zip(header, table.columns, strict=False)):
        if got != want:
            return f"column {k + 1} is {got!r}, expected {want!r}"
    return f"{len(header)} columns, expected {len(table.columns)}"


INT_COLUMNS = REPRODUCE.ints
NUMBER_COLUMNS = REPRODUCE.numbers


def is_legacy(path: Path, table: Table = REPRODUCE) -> bool:
    """Whether ``path`` was written by an older mdcopt (:attr:`Table.legacy`): it is read,
    with the missing columns' defaults, but not appended to."""
    return bool(table.legacy) and _header(path) == table.legacy


def _checked(record: list[str], line: int, path: Path, table: Table,
             columns: tuple[str, ...]) -> dict[str, str]:
    """A row as a dict (in ``table``'s columns), after checking each field's type."""
    from mdcopt.experiments.readings import BY_NAME
    from mdcopt.registry import METHODS
    from mdcopt.result import STATUSES

    def bad(column: str, why: str) -> InputError:
        return InputError(f"row {line}: column {column!r} {why}", source=str(path))

    if len(record) != len(columns):
        raise InputError(f"row {line}: {len(record)} fields, expected {len(columns)} "
                         "(a row torn or merged with the next?)", source=str(path))
    row = dict(table.legacy_defaults) if columns != table.columns else {}
    row.update(zip(columns, record, strict=True))
    row = {c: row[c] for c in table.columns}
    for column in table.ints:
        value = row[column]
        if not value.isdigit():
            raise bad(column, f"must be a whole number >= 0, got {value[:40]!r}")
    for column in table.numbers:
        value = row[column]
        try:
            number = float(value) if value else 0.0
        except ValueError:
            raise bad(column, f"must be a number or empty, got {value[:40]!r}") from None
        if not math.isfinite(number):
            raise bad(column, f"must be finite, got {value[:40]!r}")
    if row["method"] not in METHODS:
        raise bad("method", f"is not a method of mdcopt: {row['method'][:40]!r}")
    if row["status"] not in STATUSES:
        raise bad("status", f"is not a status: {row['status'][:40]!r}")
    if "reading" in row and row["reading"] not in BY_NAME:
        raise bad("reading", f"is not a reading of mdcopt: {row['reading'][:40]!r}")
    for column in table.texts:
        if not row[column]:
            raise bad(column, "is empty")
    try:
        routes = json.loads(row["routes"])
    except ValueError:
        raise bad("routes", "is not JSON") from None
    if not isinstance(routes, dict) or not all(
            isinstance(v, list) and all(isinstance(t, str) for t in v) for v in routes.values()):
        raise bad("routes", "must be a JSON object of task id lists")
    return row


class ResultsWriter:
    """Appends rows to results.csv, each flushed and synced before the next."""

    def __init__(self, path: Path, table: Table = REPRODUCE):
        self.path, self.table = path, table
        repair(path)
        new = not path.exists() or path.stat().st_size == 0
        self._file = path.open("a", encoding="utf-8", newline="")
        if new:
            self._write_line(table.columns)

    def _write_line(self, values: Iterable[Any]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(list(values))
        self._file.write(buf.getvalue())
        self._file.flush()
        os.fsync(self._file.fileno())

    def write(self, row: dict[str, Any]) -> None:
        """Append one row."""
        self._write_line("" if row.get(c) is None else row[c] for c in self.table.columns)

    def close(self) -> None:
        """Close the file."""
        self._file.close()
