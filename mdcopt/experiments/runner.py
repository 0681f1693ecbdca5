"""Running jobs into a results.csv: the executor, resume and progress that ``mdcopt
reproduce`` and ``mdcopt bench`` share (only their jobs differ).

A job is a picklable object; ``run(job)`` returns its rows. Rows are appended, flushed
and fsynced as each job finishes, a key already in the file is never written again, and
tqdm shows progress on a terminal. The executor is a spawn process pool whose workers
die with their parent, or a Dask cluster (``"local"`` or a scheduler address).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from mdcopt.experiments.results import ResultsWriter, Table

DASK_CONNECT_TIMEOUT_S = 5.0
"""How long a sweep waits for a Dask scheduler address to answer."""


def die_with_parent() -> None:
    """Worker initializer: on Linux, ask the kernel to end this process when its parent
    dies (a killed sweep must not leave solvers running at 100 % CPU)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # 1 = PR_SET_PDEATHSIG
    except OSError:
        return
    if os.getppid() == 1:  # the parent died before the request: go now
        os._exit(1)


@contextmanager
def executor(workers: int, dask: str | None
             ) -> Iterator[tuple[Callable[..., Any], Callable[[list[Any]], Iterator[Any]]]]:
    """(submit(fn, job), as_completed) of a process pool or a Dask cluster."""
    if dask is None:
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                                   initializer=die_with_parent)
        try:
            yield pool.submit, as_completed
        finally:
            pool.shutdown(wait=False, cancel_futures=True)
        return
    from distributed import Client, LocalCluster
    from distributed import as_completed as dask_completed

    cluster = None
    if dask == "local":
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(dask, timeout=DASK_CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as exc:
            from mdcopt.errors import InputError

            raise InputError(f"cannot reach the Dask scheduler at {dask!r} within "
                             f"{DASK_CONNECT_TIMEOUT_S:.0f} s ({type(exc).__name__})",
                             "--dask") from None
    try:
        yield (lambda fn, job: client.submit(fn, job, pure=False)), dask_completed
    finally:
        client.close()
        if cluster is not None:
            cluster.close()



def run_jobs(path: Path, table: Table, jobs: Sequence[Any], run: Callable[[Any], list[dict]],
             done: list[dict[str, str]], workers: int, dask: str | None,
             progress: bool | None = None) -> int:
    """Run ``jobs`` and append their rows to ``path``; returns how many were written."""
    from tqdm import tqdm

    finished = {table.key_of(r) for r in done}
    writer = ResultsWriter(path, table)
    total = sum(len(getattr(j, "methods", (None,))) for j in jobs)
    show = sys.stderr.isatty() if progress is None else progress
    bar = tqdm(total=total, unit="run", disable=not show)
    written = 0
    try:
        with executor(workers, dask) as (submit, completed):
            futures: list[Future[Any]] = [submit(run, job) for job in jobs]
            for future in completed(futures):
                for row in future.result():
                    key = table.key_of(row)
                    if key in finished:  # never twice, whatever the executor retried
                        continue
                    writer.write(row)
                    finished.add(key)
                    written += 1
                    bar.update(1)
    finally:
        bar.close()
        writer.close()
    return written
