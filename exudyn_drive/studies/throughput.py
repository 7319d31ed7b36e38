"""Throughput of a load sweep in cases per second: the benchmark's sweep rows (`exudyn-drive bench`)."""
from __future__ import annotations

import math
import os
import tempfile
import time

from ..errors import DriveInputError
from .cases import Case, SweepConfig, grid
from .executors import process_pool, single_threaded_children
from .loadmap import evaluate_load, evaluate_load_unshared
from .sweep import run_sweep

BENCH_SPEEDS_KMH = (40.0, 80.0, 120.0, 160.0, 200.0)
BENCH_S0_RANGE = (0.002, 0.05)


def benchmark_cases(n_cases: int) -> list[Case]:
    """n distinct operating points: 5 speeds 40-200 km/h x creepages 0.002-0.05 (log spaced)."""
    import numpy as np

    n_s = max(1, math.ceil(n_cases / len(BENCH_SPEEDS_KMH)))
    s0s = [float(x) for x in np.geomspace(*BENCH_S0_RANGE, n_s)]
    return grid(BENCH_SPEEDS_KMH, s0s)[:n_cases]


def sweep_throughput(n_cases: int, workers: int, modes: int | None = 80, t_end: float = 0.2,
                     include_startup: bool = True, details: bool = False, shared: bool = True) -> float | dict:
    """Cases per second of a load sweep (condensed model, exact solver, backlash mesh).

    Always through a `ProcessPoolExecutor` of ``workers`` processes (also for 1), so 1 against 2
    workers compares like with like. ``include_startup``: count the pool's start (spawning
    processes, importing numpy/scipy/the package) as a user sees it; False starts and warms the
    pool first. Files go to a temporary folder that is removed. ``details=True`` returns a dict
    (cases_per_s, wall_s, n_cases, workers, mean case time, the worker processes that computed
    the cases) instead of the number. ``shared=False``: every case set up from scratch
    (`loadmap.evaluate_load_unshared`), as sweeps did before the set-up was shared (`shared`); the row
    comes from the run in modal coordinates either way (`api.simulate_signals`).
    """
    if n_cases < 1:
        raise DriveInputError(f"n_cases = {n_cases}: expected a positive number of cases")
    cases = benchmark_cases(n_cases)
    config = SweepConfig(kind="load", modes=modes, t_end=t_end)
    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp, single_threaded_children():
        t0 = time.perf_counter()
        with process_pool(workers) as ex:
            if not include_startup:
                list(ex.map(_warm_up_sleep, range(workers)))
                t0 = time.perf_counter()
            rep = run_sweep(cases, config, evaluate_load if shared else evaluate_load_unshared, tmp, executor=ex,
                            progress=False, log=None)
            wall = time.perf_counter() - t0
    if rep.failed:
        raise RuntimeError(f"benchmark sweep: {len(rep.failed)} cases failed, e.g. {next(iter(rep.failed.values()))}")
    rate = n_cases / wall
    if not details:
        return rate
    return {"cases_per_s": rate, "wall_s": wall, "n_cases": n_cases, "workers": workers, "modes": modes,
            "shared": shared, "t_end_s": t_end, "include_startup": include_startup,
            "mean_case_s": sum(rep.case_times.values()) / max(1, len(rep.case_times)),
            "case_s": dict(rep.case_times), "worker_pids": sorted(set(rep.case_pids.values()))}


def _warm_up() -> int:
    """Import the engine in a fresh worker (used to start a pool before timing it)."""
    from ..reference import run  # noqa: F401
    from . import loadmap, stability  # noqa: F401

    return os.getpid()


def _warm_up_sleep(_i: int) -> int:
    """Warm one worker; the short sleep makes the pool hand one warm-up to each process."""
    _warm_up()
    time.sleep(0.3)
    return os.getpid()
