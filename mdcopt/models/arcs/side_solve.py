"""A branch's integer solve beside the arc loop's own, on the second core.

The arc loop's branches (:mod:`mdcopt.models.arcs.driver`) are independent: each integer
solve lifts the bound of its branch only, and the loop's bound is the least over them.
Where two branches take turns at the bottom (centre seed 4: the 2-route and 3-route
branches, each solve 40-130 s), a second solve at the same time lifts the other one.

A :class:`SideSolve` is one such solve: a copy of the loop's HiGHS model as it stands
for the branch (its routes, its fixings, its cuts, binary legs), in a highspy object of
its own, run in a thread. highspy releases the GIL while HiGHS runs, and a run started
from another thread gets a task scheduler of its own (HiGHS's pull request 818, 2022),
so the two solves share nothing. Only this module's callbacks, which poll
for the stop, take the GIL, briefly.

The solve's result is values of the loop's legs (its final solution and the improving
ones on the way) with its model status and dual bound; the loop separates them as its
own (:meth:`mdcopt.models.arcs.driver.ArcLoop._take_side`). Cuts the loop adds in the
meantime are not in the copy: its model is a relaxation of the branch's as the loop
holds it then, so its bound holds for the branch.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from mdcopt.models.arcs.walk_cut_run import second_core
from mdcopt.models.highs import HIGHS_EXACT_OPTIONS, mip_dual_bound


@dataclass
class SideOutcome:
    """What a side solve ended with: ``status`` is "optimal", "infeasible", "stopped"
    (its stop, the time limit or :meth:`SideSolve.cancel`) or "failed" (any other model
    status, with it in ``failure``); ``bound_s`` its MIP dual bound (-inf: none);
    ``final`` the legs' values of its optimum; ``improving`` those of the solutions it
    found on the way."""

    status: str
    bound_s: float
    final: np.ndarray | None = None
    improving: list[np.ndarray] = field(default_factory=list)
    failure: str = ""


@dataclass(frozen=True)
class SideJob:
    """A copy of the loop's HiGHS model for one branch: ``model`` (highspy's
    ``HighsModel``), the columns of the loop's legs in their order, a MIP start of
    those legs (or None), the time limit in s and ``stop_at``, called from the solve's
    polls for the dual bound at which it may stop (inf: never)."""

    model: Any
    columns: np.ndarray
    start: np.ndarray | None
    time_limit_s: float
    stop_at: Callable[[], float]


class SideRun(Protocol):
    """How a side solve runs: in a thread (:class:`SideSolve`) or at once, in this
    thread (:class:`InlineSide`, for tests). Started on construction."""

    def __init__(self, job: SideJob) -> None: ...

    @staticmethod
    def possible() -> bool:
        """Whether this kind of run can go on here."""
        ...

    @property
    def done(self) -> bool:
        """Whether the solve has ended."""
        ...

    def wait(self, timeout_s: float) -> None:
        """Wait for the end, at most ``timeout_s``."""
        ...

    def cancel(self) -> None:
        """Stop the solve and wait for it (its outcome is then "stopped")."""
        ...

    def outcome(self) -> SideOutcome:
        """Its result, once :attr:`done`."""
        ...


class _Solve:
    """The highspy object of a side solve, set up from its job; :meth:`run` solves."""

    def __init__(self, job: SideJob):
        import highspy

        self.job = job
        self.cancelled = False
        self.improving: list[np.ndarray] = []
        self.error: BaseException | None = None
        self.highs = highspy.Highs()
        self.highs.setOptionValue("output_flag", False)
        self.highs.passModel(job.model)
        for key, option in HIGHS_EXACT_OPTIONS.items():
            self.highs.setOptionValue(key, option)
        self.highs.setOptionValue("mip_rel_gap", 0.0)
        self.highs.setOptionValue("time_limit", max(job.time_limit_s, 1e-3))
        if job.start is not None:
            columns = job.columns.astype(np.int32)
            self.highs.setSolution(len(columns), columns, job.start.astype(float))
        self.highs.cbMipImprovingSolution.subscribe(self._record)
        self.highs.cbMipInterrupt.subscribe(self._poll)

    def _record(self, event: Any) -> None:
        values = np.asarray(event.data_out.mip_solution, dtype=float)
        if values.size > int(self.job.columns.max(initial=-1)):
            self.improving.append(values[self.job.columns].copy())

    def _poll(self, event: Any) -> None:
        dual = mip_dual_bound(event)
        event.data_in.user_interrupt = self.cancelled or (
            dual is not None and dual >= self.job.stop_at())

    def run(self) -> None:
        try:
            self.highs.run()
        except BaseException as error:  # kept for the loop, which reads it as a failure
            self.error = error

    def outcome(self) -> SideOutcome:
        import highspy

        status = self.highs.getModelStatus()
        bound = float(self.highs.getInfo().mip_dual_bound)
        bound = bound if np.isfinite(bound) else -np.inf
        if self.error is not None:
            return SideOutcome("failed", -np.inf, improving=self.improving,
                               failure=f"{type(self.error).__name__}: {self.error}")
        if status == highspy.HighsModelStatus.kOptimal:
            values = np.asarray(self.highs.getSolution().col_value, dtype=float)
            return SideOutcome("optimal", bound, values[self.job.columns], self.improving)
        if status == highspy.HighsModelStatus.kInfeasible:
            return SideOutcome("infeasible", np.inf)
        if status in (highspy.HighsModelStatus.kInterrupt, highspy.HighsModelStatus.kTimeLimit):
            return SideOutcome("stopped", bound, improving=self.improving)
        # Another status (a solve error, a numerical trouble): its bound is not taken.
        return SideOutcome("failed", -np.inf, improving=self.improving,
                           failure=self.highs.modelStatusToString(status))


class SideSolve:
    """A side solve in a thread of its own (see the module docstring)."""

    def __init__(self, job: SideJob):
        self._solve = _Solve(job)
        self._thread = threading.Thread(target=self._solve.run, name="mdcopt-side-solve",
                                        daemon=True)
        self._thread.start()

    @staticmethod
    def possible() -> bool:
        """Only with a second core: on one, the two solves would take turns."""
        return second_core()

    @property
    def done(self) -> bool:
        return not self._thread.is_alive()

    def wait(self, timeout_s: float) -> None:
        self._thread.join(max(timeout_s, 0.0))

    def cancel(self) -> None:
        self._solve.cancelled = True
        self._thread.join()

    def outcome(self) -> SideOutcome:
        return self._solve.outcome()


class InlineSide:
    """A side solve run at once, in this thread: the loop takes its result at its next
    step, as it would a thread's that ended meanwhile (for tests: the same path,
    without the timing)."""

    def __init__(self, job: SideJob):
        self._solve = _Solve(job)
        self._solve.run()

    @staticmethod
    def possible() -> bool:
        return True

    @property
    def done(self) -> bool:
        return True

    def wait(self, timeout_s: float) -> None:
        pass

    def cancel(self) -> None:
        pass

    def outcome(self) -> SideOutcome:
        return self._solve.outcome()
