"""Where the cases of a sweep run: in this process, a local process pool, or Dask distributed.

- ``cluster="local"``, ``workers=1``: in this process, one case after the other (serial).
- ``cluster="local"``, ``workers=N > 1``: `concurrent.futures.ProcessPoolExecutor` with N
  worker processes (spawned; BLAS limited to one thread per worker).
- ``cluster="dask:ADDRESS"``: an existing Dask distributed scheduler, e.g.
  ``dask:tcp://10.0.0.5:8786``, through `distributed.Client(ADDRESS).get_executor()`.
- ``cluster="dask-local"``: a `distributed.LocalCluster` with N worker processes on this machine
  (the same code path as a real cluster; handy to check a setup).

Running across machines (Dask, see also docs/sweeps.md)::

    # every machine: the same Python environment with exudyn_drive and dask[distributed]
    head$    dask scheduler                                    # listens on tcp://head:8786
    nodeK$   OMP_NUM_THREADS=1 EXUDYN_DRIVE_THREADS=1 dask worker tcp://head:8786 --nworkers 2 --nthreads 1
    client$  exudyn-drive sweep --cluster dask:tcp://head:8786 --speed-kmh 80 120 160 200 \\
                 --s0 0.003 0.005 0.01 0.02 --out out/sweep
"""
from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from contextlib import ExitStack, contextmanager
from typing import Callable, Iterable, Iterator

from ..errors import DriveInputError

# BLAS threads, and the exact propagator's own (`reference.exact.thread_count`)
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "EXUDYN_DRIVE_THREADS")
MAX_WORKERS = 256  # worker processes of one sweep (a Dask cluster brings its own)


@contextmanager
def single_threaded_children():
    """Children started in the block use one BLAS thread each, and one thread in the exact propagator (N
    workers on N cores)."""
    old = {k: os.environ.get(k) for k in THREAD_VARS}
    os.environ.update({k: "1" for k in THREAD_VARS})
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes (start it inside `single_threaded_children`)."""
    return cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))


class SerialExecutor(cf.Executor):
    """Runs each case in this process when its result is asked for (keeps the same code path)."""

    def __init__(self):
        self._pending: list[tuple[cf.Future, Callable, tuple]] = []

    def submit(self, fn, *args, **kwargs):
        f: cf.Future = cf.Future()
        self._pending.append((f, fn, args))
        return f

    def run_all(self) -> Iterator[cf.Future]:
        while self._pending:
            f, fn, args = self._pending.pop(0)
            if f.set_running_or_notify_cancel():
                try:
                    f.set_result(fn(*args))
                except BaseException as e:  # noqa: BLE001 - handed to the caller through the future
                    if isinstance(e, KeyboardInterrupt):
                        raise
                    f.set_exception(e)
            yield f


def completed(executor: cf.Executor, futures: Iterable[cf.Future]) -> Iterator[cf.Future]:
    """The futures as they finish (the serial executor computes each when it is asked for)."""
    return executor.run_all() if isinstance(executor, SerialExecutor) else cf.as_completed(list(futures))


def check_execution(workers: int, cluster: str) -> None:
    """Refuse a bad ``--workers`` or ``--cluster`` before any work (DriveInputError)."""
    if not (isinstance(workers, int) and 1 <= workers <= MAX_WORKERS):
        raise DriveInputError(f"option --workers = {workers}: expected a positive integer, at most {MAX_WORKERS}")
    if cluster == "dask:":
        raise DriveInputError("option --cluster = 'dask:': expected dask:ADDRESS, e.g. dask:tcp://head:8786")
    if not (cluster in ("local", "dask-local") or cluster.startswith("dask:")):
        raise DriveInputError(f"option --cluster = {cluster!r}: expected 'local', 'dask-local' or 'dask:ADDRESS'")


def make_executor(stack: ExitStack, workers: int = 1, cluster: str = "local") -> cf.Executor:
    """The executor for ``--workers`` and ``--cluster``; cleaned up with ``stack``."""
    check_execution(workers, cluster)
    if cluster == "local":
        if workers == 1:
            return SerialExecutor()
        stack.enter_context(single_threaded_children())
        ex = process_pool(workers)
        stack.callback(ex.shutdown, wait=True, cancel_futures=True)
        return ex
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise DriveInputError(f"option --cluster = {cluster!r}: needs Dask distributed; "
                              "pip install \"dask[distributed]\"") from None
    if cluster == "dask-local":
        stack.enter_context(single_threaded_children())
        lc = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                              dashboard_address=None))
        client = stack.enter_context(Client(lc))
    else:
        try:
            client = stack.enter_context(Client(cluster[len("dask:"):], timeout="20s"))
        except OSError as e:
            raise DriveInputError(f"option --cluster = {cluster!r}: cannot reach the Dask scheduler ({e})") from None
    return client.get_executor(pure=False)


def describe(workers: int, cluster: str) -> str:
    """Where the cases run, in words."""
    if cluster == "local":
        return "this process (serial)" if workers == 1 else f"a local process pool of {workers} workers"
    if cluster == "dask-local":
        return f"a Dask LocalCluster of {workers} worker processes"
    return f"the Dask cluster {cluster[5:]}"
