"""`exudyn-drive bench`: one table of run times, medians of repeats measured in one process.

Speed goals are ratios measured in the same run (these machines are shared and noisy), never
timed tests. Each time is also given relative to the exact propagator for the same model and
output rate: full model at 10 kHz for assembly, eigen-analysis and the 10 kHz runs; full model
at 100 kHz for the h = 1e-5 integrators (implicit, Exudyn); m = 80 for the condensed runs.
"""
from __future__ import annotations

import json
import resource
import statistics
import time
from pathlib import Path
from typing import Callable

from .analysis.modes import damped_modes
from .api import paper_case, simulate
from .drive.model import DriveModel

REFERENCE = {  # case -> the exact-propagator case it is compared with
    "assembly": "exact_full_10khz", "damped_eigen": "exact_full_10khz",
    "exact_full_10khz": "exact_full_10khz", "exact_full_100khz": "exact_full_100khz",
    "exact_full_linear_10khz": "exact_full_10khz", "exact_m80": "exact_m80",
    "implicit_full": "exact_full_100khz", "exudyn_full": "exact_full_100khz",
    "exudyn_full_python_mesh": "exact_full_100khz", "exudyn_full_dense": "exact_full_100khz",
    "exudyn_full_linear": "exact_full_100khz", "exudyn_m80": "exact_m80",
    "sweep_400_1_worker": "exact_m80", "sweep_400_2_workers": "exact_m80",
    "exudyn_ffrf": "exact_full_100khz",
}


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
        "exact_full_linear_10khz": lambda: simulate(model, "matrix", "linear", t_end=t_end, output_step=1e-4),
        "exact_m80": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-4, modes=80),
        "implicit_full": lambda: simulate(model, "matrix", t_end=t_end, output_step=1e-4, solver="implicit",
                                          h=1e-5),
        "exudyn_full": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5),
        "exudyn_full_python_mesh": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5, mesh_law="python"),
        "exudyn_full_dense": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5, sparse=False),
        "exudyn_full_linear": lambda: simulate(model, "exudyn", "linear", t_end=t_end, h=1e-5),
        "exudyn_m80": lambda: simulate(model, "exudyn", t_end=t_end, h=1e-5, bodies="craig_bampton", cb_modes=8),
    }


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
            progress(f"  {name:28s} {table[name]['median_s']:8.3f} s")
# ---- end of the finite-rotation block ----


def run_bench(quick: bool = False, repeats: int | None = None, progress: Callable[[str], None] | None = print) -> dict:
    """{case: {median_s, ratio_to_exact}} plus peak memory; quick: 0.05 s events, one repeat."""
    repeats = repeats or (1 if quick else 3)
    t_end = 0.05 if quick else 0.2
    model = paper_case()
    table: dict[str, dict] = {}
    for name, fn in cases(model, t_end).items():
        fn()  # warm-up: imports, symbolic compilation, caches
        table[name] = {"median_s": _median_time(fn, repeats)}
        if progress:
            progress(f"  {name:28s} {table[name]['median_s']:8.3f} s")
    for name, fn in sweep_cases(quick).items():
        table[name] = {"median_s": float(fn())}
        if progress:
            progress(f"  {name:28s} {table[name]['median_s']:8.3f} s")
    if not quick:  # finite-rotation block (minutes; not in the quick CI bench)
        add_ffrf_rows(table, model, t_end, progress)
    for name, row in table.items():
        ref = table.get(REFERENCE.get(name, ""), {}).get("median_s")
        row["ratio_to_exact"] = row["median_s"] / ref if ref else None
    return {"t_end_s": t_end, "repeats": repeats, "quick": quick, "cases": table,
            "peak_memory_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def format_table(result: dict) -> str:
    lines = [f"benchmark: events of {result['t_end_s']:g} s, median of {result['repeats']} run(s); "
             f"peak memory {result['peak_memory_MiB']:.0f} MiB",
             f"{'case':30s} {'median [s]':>11s} {'ratio to exact':>15s}  compared with"]
    for name, row in result["cases"].items():
        ratio = "" if row["ratio_to_exact"] is None else f"{row['ratio_to_exact']:.2f}"
        extra = (f"; {row['ratio_to_exudyn_full']:.1f} x exudyn_full" if row.get("ratio_to_exudyn_full") else "")
        lines.append(f"{name:30s} {row['median_s']:11.3f} {ratio:>15s}  {REFERENCE.get(name, '')}{extra}")
    return "\n".join(lines)


def write_json(result: dict, path: Path) -> None:
    from .files import write_atomic

    flat = {k: {"median_s": v["median_s"], "ratio_to_exact": v["ratio_to_exact"],
                **({"ratio_to_exudyn_full": v["ratio_to_exudyn_full"]} if "ratio_to_exudyn_full" in v else {})}
            for k, v in result["cases"].items()}
    flat["sweep_400"] = flat.get("sweep_400_2_workers", {"median_s": None, "ratio_to_exact": None})
    write_atomic(Path(path), json.dumps({**flat, "_meta": {k: v for k, v in result.items() if k != "cases"}},
                                         indent=2))
