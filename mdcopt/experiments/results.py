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
from pathlib import Path
from typing import Any

from mdcopt.errors import InputError

COLUMNS = ("family", "cell", "seed", "n", "m", "method", "objective_s", "makespan_s",
           "energy_j", "status", "bound_s", "gap_to_best_bound", "violations", "runtime_s",
           "unserved", "instance", "routes")
KEY = ("family", "cell", "seed", "method")


def key_of(row: dict[str, Any]) -> tuple[str, str, int, str]:
    """The identity of a row."""
    return (str(row["family"]), str(row["cell"]), int(row["seed"]), str(row["method"]))


def repair(path: Path) -> None:
    """Cut off a torn last line (a run killed while writing)."""
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        with path.open("r+b") as f:
            f.truncate(data.rfind(b"\n") + 1)


def read_rows(path: Path) -> list[dict[str, str]]:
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
    if tuple(header) != COLUMNS:
        raise InputError(f"row 1: the header is not mdcopt's ({_header_difference(header)})",
                         source=str(path))
    rows: list[dict[str, str]] = []
    seen: dict[tuple[str, str, int, str], int] = {}
    while True:
        line = reader.line_num + 1
        try:
            record = next(reader, None)
        except csv.Error as exc:
            raise InputError(f"row {line}: {exc}", source=str(path)) from None
        if record is None:
            return rows
        row = _checked(record, line, path)
        key = key_of(row)
        if key in seen:
            raise InputError(f"row {line}: repeats the run of row {seen[key]} "
                             f"({', '.join(map(str, key))})", source=str(path))
        seen[key] = line
        rows.append(row)


def _header_difference(header: list[str]) -> str:
    for k, (got, want) in enumerate(zip(header, COLUMNS, strict=False)):
        if got != want:
            return f"column {k + 1} is {got!r}, expected {want!r}"
    return f"{len(header)} columns, expected {len(COLUMNS)}"


INT_COLUMNS = ("seed", "n", "m", "violations", "unserved")
NUMBER_COLUMNS = ("objective_s", "makespan_s", "energy_j", "bound_s", "gap_to_best_bound",
                  "runtime_s")


def _checked(record: list[str], line: int, path: Path) -> dict[str, str]:
    """A row as a dict, after checking each field's type."""
    from mdcopt.registry import METHODS
    from mdcopt.result import STATUSES

    def bad(column: str, why: str) -> InputError:
        return InputError(f"row {line}: column {column!r} {why}", source=str(path))

    if len(record) != len(COLUMNS):
        raise InputError(f"row {line}: {len(record)} fields, expected {len(COLUMNS)} (a row "
                         "torn or merged with the next?)", source=str(path))
    row = dict(zip(COLUMNS, record, strict=True))
    for column in INT_COLUMNS:
        value = row[column]
        if not value.isdigit():
            raise bad(column, f"must be a whole number >= 0, got {value[:40]!r}")
    for column in NUMBER_COLUMNS:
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
    if not row["family"] or not row["cell"]:
        raise bad("family" if not row["family"] else "cell", "is empty")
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

    def __init__(self, path: Path):
        self.path = path
        repair(path)
        new = not path.exists() or path.stat().st_size == 0
        self._file = path.open("a", encoding="utf-8", newline="")
        if new:
            self._write_line(COLUMNS)

    def _write_line(self, values: Iterable[Any]) -> None:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(list(values))
        self._file.write(buf.getvalue())
        self._file.flush()
        os.fsync(self._file.fileno())

    def write(self, row: dict[str, Any]) -> None:
        """Append one row."""
        self._write_line("" if row.get(c) is None else row[c] for c in COLUMNS)

    def close(self) -> None:
        """Close the file."""
        self._file.close()
