"""Results as pandas DataFrames: a results.csv of ``reproduce`` or ``bench``, or a list
of :class:`mdcopt.result.Result`."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import pandas as pd

from mdcopt.experiments.results import TABLES, read_rows, table_of
from mdcopt.result import Result

INT_COLUMNS = {c for t in TABLES for c in t.ints}
FLOAT_COLUMNS = {c for t in TABLES for c in t.numbers} | {"avg_completion_s", "gap"}
"""The tables' typed columns, and the two of :meth:`Result.to_row` they do not have."""


def _typed(df: pd.DataFrame) -> pd.DataFrame:
    for column in df.columns:
        if column in INT_COLUMNS:
            df[column] = df[column].astype("int64")
        elif column in FLOAT_COLUMNS:
            df[column] = pd.to_numeric(df[column].replace("", None), errors="coerce") \
                .astype("float64")
    if "routes" in df.columns:
        df["routes"] = [json.loads(r) if isinstance(r, str) else r for r in df["routes"]]
    return df


def read_results(path: str | Path) -> pd.DataFrame:
    """The rows of a results.csv (the file, or a run directory holding it) as a typed
    DataFrame: whole numbers as int64, measures as float64 (NaN where empty), routes as
    dicts; for ``reproduce`` and ``bench`` runs alike.

    Raises
    ------
    InputError
        If the file is not as mdcopt writes it (naming the file and the row).
    """
    file = Path(path)
    if file.is_dir():
        file = file / "results.csv"
    table = table_of(file)
    rows = read_rows(file, table)
    return _typed(pd.DataFrame(rows, columns=list(table.columns)))


def results_frame(results: Iterable[Result]) -> pd.DataFrame:
    """A DataFrame of :meth:`Result.to_row` rows, typed as :func:`read_results` types."""
    rows = [r.to_row() for r in results]
    columns = list(rows[0]) if rows else list(Result.__dataclass_fields__)
    return _typed(pd.DataFrame(rows, columns=columns))
