"""Errors that mdcopt reports to its users: one family, :class:`MdcoptError`.

Every problem with user input is an :class:`InputError` that knows the file and
the field it concerns, so that the CLI can print one line and exit with status 2.
An option that a solve cannot honour (an unknown model or solver, a solver that a
formulation cannot use) is an :class:`OptionError`, also input. A solver that fails
while running is a :class:`SolverError`.
"""

from __future__ import annotations


def printable(text: object) -> str:
    """``text`` with control characters escaped (``\\x1b``), so that ids and names read
    from files cannot drive the terminal."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))


class MdcoptError(Exception):
    """Base class of every error mdcopt raises on purpose."""


class InputError(MdcoptError, ValueError):
    """Bad user input: a malformed file, a missing or invalid field.

    Parameters
    ----------
    message
        What is wrong, in a few words.
    field
        Path of the offending field, e.g. ``"uavs[1].speed_mps"``; ``None`` for the
        document as a whole.
    source
        The file (or other source) the input came from; ``None`` when unknown.
    """

    def __init__(self, message: str, field: str | None = None, source: str | None = None):
        self.message = message
        self.field = field
        self.source = source
        super().__init__(self.__str__())

    def with_source(self, source: str) -> InputError:
        """Return a copy that names ``source`` as the file."""
        return type(self)(self.message, self.field, source)

    def __str__(self) -> str:
        parts = []
        if self.source:
            parts.append(self.source)
        if self.field:
            parts.append(f"field '{self.field}'")
        parts.append(self.message)
        return printable(": ".join(parts))


class OptionError(InputError):
    """An option a solve cannot honour; ``field`` names the option (``"solver"``,
    ``"model"``, ``"time_limit_s"``; the CLI names its own flag)."""


class SolverError(MdcoptError, RuntimeError):
    """A solver could not run (missing backend, a failed executable)."""
