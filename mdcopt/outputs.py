"""Writing files safely: outputs checked before the work, written through a temporary
file and a rename, never over one of the inputs.

A failed write never leaves half a file where a good one was, and a check that fails
costs nothing: it runs before any solve.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

from mdcopt.errors import InputError


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_output_file(path: str | Path, inputs: Iterable[str | Path] = ()) -> Path:
    """Refuse an output file that is one of the inputs, a directory, or in a folder
    that does not exist or cannot be written; returns the path.

    Raises
    ------
    InputError
        Naming the output (source) and what is wrong.
    """
    out = Path(path)
    for given in inputs:
        if _same(out, Path(given)) or out.resolve() == Path(given).resolve():
            raise InputError(f"is also an input ({given}); choose another output file",
                             source=str(out))
    if out.is_dir():
        raise InputError("is a directory, not a file", source=str(out))
    if out.exists() and not out.is_file():
        raise InputError("is not a regular file", source=str(out))
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"cannot write: folder {parent} does not exist", source=str(out))
    _probe(parent, str(out))
    return out


def check_output_dir(path: str | Path, subdirs: Iterable[str] = ()) -> Path:
    """Create the folder (and ``subdirs``) if needed and check that files can be
    written there; returns the path."""
    out = Path(path)
    for folder in (out, *(out / s for s in subdirs)):
        if folder.exists() and not folder.is_dir():
            raise InputError("exists and is not a folder", source=str(folder))
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create the folder: {exc.strerror}",
                             source=str(folder)) from None
        _probe(folder, str(folder))
    return out


def _probe(folder: Path, source: str) -> None:
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".mdcopt-probe-"):
            pass
    except OSError as exc:
        raise InputError(f"cannot write there: {exc.strerror or exc}", source=source) from None


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, then rename it over ``path``.

    Raises
    ------
    InputError
        If the file cannot be written (the old file, if any, is left as it was).
    """
    out = Path(path)
    tmp = None
    try:
        fd, tmp = tempfile.mkstemp(dir=out.parent if str(out.parent) else ".",
                                   prefix=f".{out.name}.", suffix=".tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out)
        tmp = None
    except OSError as exc:
        raise InputError(f"cannot write: {exc.strerror or exc}", source=str(out)) from None
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
