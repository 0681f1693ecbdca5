"""results.csv: the long-format table of a sweep, appended to row by row.

One row per (family, cell, seed, method). Rows are appended and flushed to disk as each
run finishes; a row is one ``write`` of one line, so an interrupted sweep leaves at most
a torn last line, which :func:`read_rows` drops (and :func:`repair` cuts off) so that
``--resume`` reruns that run.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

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
    """The complete rows of ``path`` (none if it does not exist)."""
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows = list(csv.DictReader(io.StringIO(text)))
    return [r for r in rows if all(r.get(c) is not None for c in COLUMNS)]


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
