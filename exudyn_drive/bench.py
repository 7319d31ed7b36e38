"""`exudyn-drive bench`: one table of run times, medians of repeats in one process, each with its error.

Speed goals are ratios measured in the same run (these machines are shared and noisy), never
timed tests. Every row gives its median wall time, the ratio to the exact propagator on the same
model (`REFERENCE`: the full model at 10 kHz output for assembly, eigen-analysis, the 10 kHz runs
and the scipy peers; at 100 kHz for the h = 1e-5 integrators, implicit and Exudyn; the same
condensed model for the condensed runs) and the error of its result against the exact solution:
the largest difference of the gear mesh force on the common 10 kHz grid over the peak of the exact
force, and the largest difference of the mesh-event times (None when the sequences of regime changes
differ). Every case runs with one BLAS thread (threadpoolctl, when installed), as the sweep workers
do and as the exact propagator does by itself (`reference.exact.BLAS_THREADS`);
``exact_full_10khz_blas_default`` repeats the exact run with the BLAS library's default.
The scipy peers (`reference.scipy_peers`) run once each and not in ``quick`` mode. Every run in this
process starts from scratch (`exudyn_drive.cache` off); the sweep rows share the set-up between cases in
each worker as sweeps do, ``sweep_400_2_workers_unshared`` does not.
"""
from __future__ import annotations

import contextlib
import json
import os
import resource
import statistics
import time
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np

from .analysis.modes import damped_modes
from .api import paper_case, simulate
from .drive.model import DriveModel
from . import cache

EXUDYN_ACCURATE_H = 1.25e-6  # s: the largest halving of 1e-5 s with the gear-force error below 1e-4 (measured)
SCIPY_RUNS = [("Radau", 1e-6), ("Radau", 1e-8), ("BDF", 1e-6), ("BDF", 1e-8), ("LSODA", 1e-6), ("LSODA", 1e-8),
              ("RK45", 1e-6)]
RK45_CAP_S = 60.0  # s of wall time; RK45 on this stiff system would take minutes

REFERENCE = {  # case -> the exact-propagator case it is compared with
    "assembly": "exact_full_10khz", "damped_eigen": "exact_full_10khz",
    "exact_full_10khz": "exact_full_10khz", "exact_full_10khz_blas_default": "exact_full_10khz",
    "exact_full_100khz": "exact_full_100khz", "exact_full_100khz_every_step": "exact_full_100khz",
    "exact_full_linear_10khz": "exact_full_10khz",
    "exact_m80": "exact_m80", "exact_m120": "exact_m120",
    "implicit_full": "exact_full_100khz", "exudyn_full": "exact_full_100khz",
    "exudyn_full_accurate": "exact_full_100khz",
    "exudyn_full_python_mesh": "exact_full_100khz", "exudyn_full_dense": "exact_full_100khz",
    "exudyn_full_linear": "exact_full_100khz", "exudyn_m80": "exact_m80",
    "sweep_400_1_worker": "exact_m80", "sweep_400_2_workers": "exact_m80", "sweep_400_2_workers_unshared": "exact_m80",
    "exudyn_ffrf": "exact_full_100khz",
    **{f"scipy_{m}_1e-{round(-np.log10(r))}": "exact_full_10khz" for m, r in SCIPY_RUNS},
}
ERROR_AGAINST = {  # case -> the exact solution its error is measured against (same mesh model)
    "exact_full_100khz": "exact_full_10khz", "exact_full_100khz_every_step": "exact_full_10khz",
    "exact_m80": "exact_full_10khz", "exact_m120": "exact_full_10khz",
    "implicit_full": "exact_full_10khz", "exudyn_full": "exact_full_10khz", "exudyn_full_accurate": "exact_full_10khz",
    "exudyn_full_python_mesh": "exact_full_10khz", "exudyn_full_dense": "exact_full_10khz",
    "exudyn_full_linear": "exact_full_linear_10khz", "exudyn_m80": "exact_full_10khz",
    **{f"scipy_{m}_1e-{round(-np.log10(r))}": "exact_full_10khz" for m, r in SCIPY_RUNS},
}


class Sampled(NamedTuple):
    """What the error needs of a run: times, coordinates, mesh events, mesh model."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    events: tuple | None
    backlash: bool


def _sampled(result) -> Sampled | None:
    if result is None or not hasattr(result, "q"):
        return None
    return Sampled(result.t, result.q, result.qd, result.events, result.mesh == "backlash")


def run_error(model: DriveModel, run: Sampled, exact: Sampled, grid_step: float = 1e-4) -> dict:
    """Gear-force and event-time error of ``run`` against ``exact`` on their common samples of the 10 kHz grid."""
    def on_grid(t):
        k = np.rint(t / grid_step)
        return {int(i): j for j, i in enumerate(k) if abs(t[j] - i * grid_step) < 1e-3 * grid_step}

    a, b = on_grid(run.t), on_grid(exact.t)
    ks = sorted(set(a) & set(b))
    ia, ib = [a[k] for k in ks], [b[k] for k in ks]
    mesh = model.mesh

    def force(s: Sampled, idx):
        return mesh.force(mesh.c_G @ s.q[:, idx], mesh.c_G @ s.qd[:, idx], backlash=s.backlash)

    F_ex = force(exact, ib)
    compared = run.backlash and exact.backlash and run.events is not None and exact.events is not None
    out = {"gear_force_rel": float(np.abs(force(run, ia) - F_ex).max() / np.abs(F_ex).max()),
           "event_time_s": None, "events_compared": compared, "t_reached_s": float(run.t[-1])}
    if compared:
        ev_ex = [e for e in exact.events if e.time <= run.t[-1]]
        if [(e.before, e.after) for e in run.events] == [(e.before, e.after) for e in ev_ex]:
            out["event_time_s"] = float(max((abs(x.time - y.time) for x, y in zip(run.events, ev_ex)), default=0.0))
    return out


def _median_time(fn: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def cases(model: DriveModel, t_end: float) -> dict[str, Callable[[], object]]:
    p = model.params
    return {
        "assembly": lambda: DriveModel.build(p).B,
        "damped_eigen": lambda: damped_modes(model),
        "exact_full_10khz": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-4),
        "exact_full_100khz": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-5),
        # the events looked for on every output step (before the event grid: the only way)
        "exact_full_100khz_every_step": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-5,
                                                         event_step=1e-5),
        "exact_full_linear_10khz": lambda: simulate(model, "matrix", "linear", t_end=t_end, output_step=1e-4),
        "exact_m80": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-4, modes=80),
        "exact_m120": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-4, modes=120),
        "implicit_full": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-4, solver="implicit",
                                          h=1e-5),
        "exudyn_full": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5),
        "exudyn_full_accurate": lambda: simulate(model, "exudyn", t_end=t_end, h=EXUDYN_ACCURATE_H),
        "exudyn_full_python_mesh": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5, mesh_law="python"),
        "exudyn_full_dense": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5, sparse=False),
        "exudyn_full_linear": lambda: simulate(model, "exudyn", "linear", t_end=t_end, h=1e-5),
        "exudyn_m80": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5, bodies="craig_bampton", cb_modes=8),
    }


def scipy_cases(model: DriveModel, t_end: float) -> dict[str, Callable[[], Sampled]]:
    """solve_ivp with events and restarts on the full system (10 kHz output); RK45 capped in wall time."""
    from .reference.run import build_system
    from .reference.scipy_peers import solve_scipy

    system = build_system(model, "backlash")

    def run(method: str, rtol: float) -> Sampled:
        tr = solve_scipy(system, t_end, 1e-4, method, rtol, max_wall_s=RK45_CAP_S if method == "RK45" else None)
        return Sampled(tr.t, tr.y, tr.yd, tr.events, True)

    return {f"scipy_{m}_1e-{round(-np.log10(r))}": (lambda m=m, r=r: run(m, r)) for m, r in SCIPY_RUNS}


def sweep_cases(quick: bool) -> dict[str, Callable[[], object]]:
    """The 400-case condensed sweep, if the studies package is there (quick: 8 cases, scaled to 400)."""
    try:
        from .studies.throughput import sweep_throughput
    except ImportError:
        return {}
    n = 8 if quick else 400
    out = {}
    for workers in (1, 2):
        key = f"sweep_400_{workers}_worker{'s' if workers > 1 else ''}"
        out[key] = (lambda w=workers: 400.0 / sweep_throughput(n, w))
    out["sweep_400_2_workers_unshared"] = lambda: 400.0 / sweep_throughput(n, 2, shared=False)  # the set-up per case
    return out


# ---- the finite-rotation drive (multibody/ffrf/): one run (a 0.2 s event costs minutes), and its time over the
# small-rotation Exudyn model's (exudyn_full) measured in the same process; the target is at most 5 ----
FFRF_REFERENCE = "exudyn_full"


def ffrf_cases(model: DriveModel, t_end: float) -> dict[str, Callable[[], object]]:
    return {"exudyn_ffrf": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5, bodies="ffrf")}


def add_ffrf_rows(table: dict, model: DriveModel, t_end: float, progress) -> None:
    """The FFRF row: median_s of one run (after a warm-up of its build), ratio_to_exudyn_full."""
    for name, fn in ffrf_cases(model, t_end).items():
        table[name] = {"median_s": _median_time(fn, 1)}
        ref = table.get(FFRF_REFERENCE, {}).get("median_s")
        table[name]["ratio_to_exudyn_full"] = table[name]["median_s"] / ref if ref else None
        if progress:
            progress(f"  {name:30s} {table[name]['median_s']:8.3f} s")
# ---- end of the finite-rotation block ----


def _one_blas_thread():
    """One BLAS thread for the block (threadpoolctl), or nothing when it is not installed."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext(), "library default (threadpoolctl not installed)"
    return threadpool_limits(1, user_api="blas"), "1"


def run_bench(quick: bool = False, repeats: int | None = None, progress: Callable[[str], None] | None = print,
              ffrf: bool = True) -> dict:
    """{case: {median_s, ratio_to_exact, error}} plus peak memory and load; quick: 0.05 s events, one repeat,
    no scipy peers, no FFRF row; ffrf=False: without the FFRF row (5 to 35 minutes on 2 cores, by load)."""
    repeats = repeats or (1 if quick else 3)
    t_end = 0.05 if quick else 0.2
    model = paper_case()
    table: dict[str, dict] = {}
    results: dict[str, Sampled | None] = {}
    load_start = os.getloadavg()
    limit, blas = _one_blas_thread()

    def say(name: str) -> None:
        if progress:
            progress(f"  {name:30s} {table[name]['median_s']:8.3f} s")

    with limit, cache.disabled():  # every run from scratch: repeats of one model would reuse its matrices
        for name, fn in cases(model, t_end).items():
            results[name] = _sampled(fn())  # warm-up (imports, symbolic compilation, caches); kept for the error
            table[name] = {"median_s": _median_time(fn, repeats)}
            say(name)
        if not quick:
            for name, fn in scipy_cases(model, t_end).items():
                t0 = time.perf_counter()
                results[name] = fn()
                table[name] = {"median_s": time.perf_counter() - t0, "runs": 1}
                say(name)
    from .reference import exact

    name, fn = "exact_full_10khz_blas_default", cases(model, t_end)["exact_full_10khz"]
    own, exact.BLAS_THREADS = exact.BLAS_THREADS, None  # the propagator's own limit off too
    try:
        with cache.disabled():
            fn()
            table[name] = {"median_s": _median_time(fn, repeats)}
    finally:
        exact.BLAS_THREADS = own
    say(name)
    with limit:
        for name, fn in sweep_cases(quick).items():
            table[name] = {"median_s": float(fn())}
            say(name)
        if ffrf and not quick:  # the finite-rotation drive (minutes; not in the quick CI bench)
            add_ffrf_rows(table, model, t_end, progress)
    for name, row in table.items():
        ref = table.get(REFERENCE.get(name, ""), {}).get("median_s")
        run, exact = results.get(name), results.get(ERROR_AGAINST.get(name, ""))
        row["error"] = run_error(model, run, exact) if run is not None and exact is not None else None
        reached = row["error"]["t_reached_s"] if row["error"] else t_end
        row["ratio_to_exact"] = row["median_s"] / ref if ref else None
        if row["ratio_to_exact"] is not None and reached < t_end * (1 - 1e-9):  # capped: per simulated time
            row["ratio_to_exact"] *= t_end / max(reached, 1e-12)
            row["extrapolated"] = True
    return {"t_end_s": t_end, "repeats": repeats, "quick": quick, "cases": table, "blas_threads": blas,
            "load_average_start": list(load_start), "load_average_end": list(os.getloadavg()),
            "cpu_count": os.cpu_count(), "peak_memory_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def _error_text(err: dict | None) -> str:
    if not err:
        return ""
    if not err.get("events_compared", True):
        ev = "no mesh events"
    else:
        ev = "event sequence differs" if err["event_time_s"] is None else f"events {err['event_time_s']:.1e} s"
    return f"F {err['gear_force_rel']:.1e}, {ev}"


def format_table(result: dict) -> str:
    lines = [f"benchmark: events of {result['t_end_s']:g} s, median of {result['repeats']} run(s) (scipy: 1); "
             f"BLAS threads {result.get('blas_threads', '?')}; load average "
             f"{result.get('load_average_start', [0])[0]:.1f} -> {result.get('load_average_end', [0])[0]:.1f} on "
             f"{result.get('cpu_count', '?')} cores; peak memory {result['peak_memory_MiB']:.0f} MiB",
             f"{'case':31s} {'median [s]':>10s} {'ratio to exact':>14s}  {'compared with':19s} "
             f"error against the exact solution (F: gear force / peak)"]
    for name, row in result["cases"].items():
        ratio = "" if row["ratio_to_exact"] is None else f"{row['ratio_to_exact']:.3g}"
        ratio += "*" if row.get("extrapolated") else ""
        lines.append(f"{name:31s} {row['median_s']:10.3f} {ratio:>14s}  {REFERENCE.get(name, ''):19s} "
                     f"{_error_text(row.get('error'))}")
        if row.get("ratio_to_exudyn_full"):
            lines[-1] += f"{row['ratio_to_exudyn_full']:.1f} x exudyn_full (same run)"
    if any(row.get("extrapolated") for row in result["cases"].values()):
        lines.append("* capped in wall time: ratio per simulated time (t reached in the JSON's error.t_reached_s)")
    return "\n".join(lines)


def write_json(result: dict, path: Path) -> None:
    from .files import write_atomic

    flat = {k: {"median_s": v["median_s"], "ratio_to_exact": v["ratio_to_exact"], "error": v.get("error"),
                **({"extrapolated": True} if v.get("extrapolated") else {}),
                **({"ratio_to_exudyn_full": v["ratio_to_exudyn_full"]} if "ratio_to_exudyn_full" in v else {})}
            for k, v in result["cases"].items()}
    flat["sweep_400"] = flat.get("sweep_400_2_workers", {"median_s": None, "ratio_to_exact": None, "error": None})
    write_atomic(Path(path), json.dumps({**flat, "_meta": {k: v for k, v in result.items() if k != "cases"}},
                                         indent=2))
