"""The walk LP over the arc model's cuts, run beside the arc loop in a process of its own.

On a machine with a second core, the walk LP's column generation
(:func:`mdcopt.models.arcs.walk_cuts.run_job`) runs there while the loop goes on, and
the loop takes its bound and barred legs when they come (``paper/exact.md``, section
4). Run in line instead, it cost the scenarios it did not help its whole time (edge
seed 5: 75 s to 231 s, measured); beside, at the loop's priority, the loop ran 13-24 %
slower while it ran (edge seed 21, alternating runs). That core is not idle: HiGHS
1.16's MIP search uses it for part of its work (measured on one branch's solve of the
centre cell, seed 22: 34.7 s with ``threads`` = 1, 19.5 s by default, with 29.0 s of CPU
time), so the child runs below the loop (:data:`CHILD_NICENESS`) and takes what that
search leaves.

The child is a fresh interpreter running this module (``python -m``), not a fork: the
parent holds HiGHS's threads, which a fork does not copy, and a ``multiprocessing``
spawn would import the user's ``__main__`` again. It gets its own session, so a Ctrl-C
at the terminal reaches the parent alone, which ends the child. Job and result travel
as pickles through a private temporary directory (a result cannot fill a pipe); the
result is written under another name and renamed, so a child killed while it writes
leaves none. The loop's bound travels the other way the same way (:meth:`WalkCutRun.floor`):
the child reads it every round and stops once its LP has fallen to it, so that a walk
LP that cannot lift the loop's bound any more gives its core back to HiGHS's search.
"""

from __future__ import annotations

import math
import os
import pickle
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Protocol

import mdcopt
from mdcopt.models.arcs.walk_cuts import WalkCutBound, WalkCutJob, run_job


def second_core() -> bool:
    """Whether this process may run on at least two cores."""
    affinity = getattr(os, "sched_getaffinity", None)
    cores = len(affinity(0)) if affinity is not None else (os.cpu_count() or 1)
    return cores >= 2


class WalkCutRun(Protocol):
    """A run of a :class:`WalkCutJob` that the loop polls."""

    failure: str | None
    """Why the run gave nothing, if it failed (a line for the solve's message)."""

    def __init__(self, job: WalkCutJob) -> None:
        """Start running ``job``."""
        ...

    @staticmethod
    def possible() -> bool:
        """Whether runs of this kind can run here (and be worth it)."""
        ...

    def ready(self) -> bool:
        """Whether the run has ended (with a result, None, or a failure)."""
        ...

    def floor(self, bound_s: float) -> None:
        """Tell the run the bound the loop has proven now: its rounds stop once its LP
        falls to it (it could not lift the loop's bound then)."""
        ...

    def take(self) -> WalkCutBound | None:
        """The result of a run that is :meth:`ready`."""
        ...

    def close(self) -> None:
        """End the run (at once, if it is still going) and free what it holds."""
        ...


class InlineRun:
    """The job run at once, in this process (for tests: in line the step costs the loop
    its whole time, ``paper/exact.md``, section 4)."""

    def __init__(self, job: WalkCutJob):
        self.failure: str | None = None
        self._result = run_job(job)

    @staticmethod
    def possible() -> bool:
        return True

    def ready(self) -> bool:
        return True

    def floor(self, bound_s: float) -> None:
        pass  # it has ended

    def take(self) -> WalkCutBound | None:
        return self._result

    def close(self) -> None:
        pass


CHILD_NICENESS = 10
"""How much lower than the loop the child runs (``nice``): HiGHS's MIP search uses the
second core for part of its work, and the child takes what it leaves."""


def child_niceness() -> int:
    """The child's niceness: this process's plus :data:`CHILD_NICENESS`, at most 19."""
    return min(19, os.getpriority(os.PRIO_PROCESS, 0) + CHILD_NICENESS)


class BesideRun:
    """The job run in a child interpreter (see the module docstring)."""

    def __init__(self, job: WalkCutJob):
        self.failure: str | None = None
        self._dir = tempfile.TemporaryDirectory(prefix="mdcopt-walk-cuts-")
        folder = Path(self._dir.name)
        self._job, self._out, self._err = (folder / "job.pickle", folder / "result.pickle",
                                           folder / "stderr.txt")
        self._floor, self._floor_s = folder / "floor.txt", -math.inf
        self._job.write_bytes(pickle.dumps(job, protocol=pickle.HIGHEST_PROTOCOL))
        # The child imports the same mdcopt as this process, wherever that came from.
        env = dict(os.environ)
        here = str(Path(mdcopt.__file__).resolve().parents[1])
        env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH")) if p)
        with self._err.open("wb") as err:
            self._child = subprocess.Popen(
                [sys.executable, "-m", __name__, str(self._job), str(self._out),
                 str(self._floor)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err, env=env,
                start_new_session=True)
        if hasattr(os, "setpriority"):  # POSIX; elsewhere the child runs as the loop does
            os.setpriority(os.PRIO_PROCESS, self._child.pid, child_niceness())

    @staticmethod
    def possible() -> bool:
        """With a second core only: on one, the child would take the loop's."""
        return second_core()

    def ready(self) -> bool:
        return self._child.poll() is not None

    def floor(self, bound_s: float) -> None:
        if bound_s > self._floor_s and self._child.poll() is None:
            self._floor_s = bound_s
            _write(self._floor, repr(bound_s).encode())

    def take(self) -> WalkCutBound | None:
        if self._child.returncode == 0 and self._out.exists():
            try:
                result: WalkCutBound | None = pickle.loads(self._out.read_bytes())
            except (OSError, EOFError, pickle.UnpicklingError) as exc:
                self.failure = f"its result could not be read ({exc})"
                return None
            return result
        lines = self._err.read_text(errors="replace").strip().splitlines()
        self.failure = (f"its process ended with status {self._child.returncode}"
                        + (f": {lines[-1]}" if lines else ""))
        return None

    def close(self) -> None:
        if self._child.poll() is None:
            self._child.kill()
            self._child.wait()
        self._dir.cleanup()


class WalkCutWatch:
    """A run as the arc loop sees it: looked at from the loop's steps, and at most every
    ``poll_s`` from an integer solve's callback; its result kept until the loop takes
    it. A run that failed, or gave no bound, says so through ``note``."""

    def __init__(self, run: WalkCutRun, poll_s: float, note: Callable[[str], None]):
        self.run: WalkCutRun | None = run
        self.poll_s, self.note = poll_s, note
        self.found: WalkCutBound | None = None
        self._next_poll = 0.0

    def due(self) -> bool:
        """Whether an integer solve's callback is to look at the run now: at most every
        ``poll_s`` while it goes; always once it has ended (its result is kept)."""
        if self.run is None:
            return True
        now = time.monotonic()
        if now < self._next_poll:
            return False
        self._next_poll = now + self.poll_s
        return True

    def result(self) -> WalkCutBound | None:
        """The run's result not yet taken (None: none yet, or none at all)."""
        run = self.run
        if run is None:
            return self.found
        if run.ready():
            self.found = run.take()
            run.close()
            self.run = None
            if run.failure is not None:
                self.note(f"walk LP with the arc model's cuts: failed, {run.failure}")
            elif self.found is None:
                self.note("walk LP with the arc model's cuts: no bound (no grid in memory, "
                          "no round in time, or its LP fell to the loop's bound)")
        return self.found

    def take(self) -> WalkCutBound | None:
        """The result, once: the loop has taken it."""
        found, self.found = self.result(), None
        return found

    def floor(self, bound_s: float) -> None:
        """Tell a run still going the loop's bound (:meth:`WalkCutRun.floor`)."""
        if self.run is not None:
            self.run.floor(bound_s)

    def close(self) -> None:
        """End the run if it is still going (the message says so)."""
        if self.run is not None:
            if not self.run.ready():
                self.note("walk LP with the arc model's cuts: still running when the arc "
                          "model ended, stopped")
            self.run.close()
            self.run = None


def _write(path: Path, data: bytes) -> None:
    """Write ``data`` under another name, then rename: a reader sees all or nothing."""
    part = path.with_suffix(".part")
    part.write_bytes(data)
    os.replace(part, path)


def read_floor(path: Path) -> float:
    """The loop's bound the parent last wrote to ``path`` (-inf: none yet)."""
    try:
        return float(path.read_text())
    except (OSError, ValueError):
        return -math.inf


def main(argv: list[str] | None = None) -> int:
    """``python -m mdcopt.models.arcs.walk_cut_run JOB RESULT FLOOR``: run the pickled
    job in JOB, its rounds stopping at the bound in FLOOR (:func:`read_floor`), and
    write its result to RESULT."""
    job_path, out_path, floor_path = map(Path, sys.argv[1:] if argv is None else argv)
    job: WalkCutJob = pickle.loads(job_path.read_bytes())
    found = run_job(job, floor=partial(read_floor, floor_path))
    _write(out_path, pickle.dumps(found, protocol=pickle.HIGHEST_PROTOCOL))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
