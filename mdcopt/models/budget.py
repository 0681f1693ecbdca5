"""The time budget of a solve: the one clock every path and every solver call asks.

A :class:`TimeBudget` knows its limit, what is left of it, and whether the user
interrupted the solve (Ctrl-C). Solver calls take their limit from
:meth:`TimeBudget.call_limit_s`, which never hands out a time that is zero or
negative: it raises :class:`TimeUp` instead, and the path stops where it is, keeping
what it has proven. A share of the budget (OR-Tools' part of an exact solve, a quick
integer solve) is a child budget that ends no later than its parent.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from collections.abc import Callable, Iterator


class TimeUp(Exception):  # noqa: N818 - a signal to stop, not an error
    """The budget has run out (or the user interrupted): stop and keep what is proven."""


class _Interrupt:
    """Shared by a budget and its shares: set once, by the SIGINT handler."""

    def __init__(self) -> None:
        self.set = False
        self.hooks: list[Callable[[], None]] = []

    def fire(self) -> None:
        self.set = True
        for hook in list(self.hooks):
            with contextlib.suppress(Exception):
                hook()


class TimeBudget:
    """A wall-clock limit of ``limit_s`` seconds from now.

    Parameters
    ----------
    limit_s
        Seconds; ``math.inf`` for no limit.
    clock
        A ``time.perf_counter``-like function (tests pass a clock of their own).
    """

    def __init__(self, limit_s: float, clock: Callable[[], float] = time.perf_counter,
                 _parent: TimeBudget | None = None):
        self.limit_s = float(limit_s)
        self.clock = clock
        self.start = clock()
        self._parent = _parent
        self._interrupt: _Interrupt = (_parent._interrupt if _parent is not None
                                       else _Interrupt())

    def elapsed_s(self) -> float:
        """Seconds since the budget started."""
        return self.clock() - self.start

    def left_s(self) -> float:
        """Seconds left (0 when used up or interrupted; never negative)."""
        if self._interrupt.set:
            return 0.0
        left = self.limit_s - self.elapsed_s()
        if self._parent is not None:
            left = min(left, self._parent.left_s())
        return max(0.0, left)

    @property
    def expired(self) -> bool:
        """Whether nothing is left."""
        return self.left_s() <= 0.0

    @property
    def interrupted(self) -> bool:
        """Whether the user interrupted the solve."""
        return self._interrupt.set

    def deadline(self) -> float:
        """The clock value at which the budget ends (for loops that poll the clock)."""
        return self.clock() + self.left_s()

    def call_limit_s(self) -> float:
        """The time limit for the next solver call: what is left, or :class:`TimeUp`."""
        left = self.left_s()
        if left <= 0.0:
            raise TimeUp("interrupted" if self.interrupted else "time limit")
        return left

    def check(self) -> None:
        """Raise :class:`TimeUp` when the budget has run out."""
        self.call_limit_s()

    def share(self, seconds: float) -> TimeBudget:
        """A part of what is left: at most ``seconds``, ending no later than this one."""
        return TimeBudget(min(seconds, self.left_s()), self.clock, _parent=self)

    def interrupt(self) -> None:
        """Stop the solve as if its time were up (the SIGINT handler calls this)."""
        self._interrupt.fire()

    @contextlib.contextmanager
    def on_interrupt(self, hook: Callable[[], None]) -> Iterator[None]:
        """Call ``hook`` (e.g. a solver's cancel) if the user interrupts meanwhile."""
        self._interrupt.hooks.append(hook)
        try:
            yield
        finally:
            self._interrupt.hooks.remove(hook)

    @contextlib.contextmanager
    def catch_sigint(self) -> Iterator[None]:
        """While inside, Ctrl-C interrupts this budget instead of raising
        KeyboardInterrupt (in the main thread only; elsewhere nothing changes)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def handler(signum: int, frame: object) -> None:
            self.interrupt()

        previous = signal.signal(signal.SIGINT, handler)
        try:
            yield
        finally:
            signal.signal(signal.SIGINT, previous)


def unlimited() -> TimeBudget:
    """A budget without a limit."""
    return TimeBudget(math.inf)
