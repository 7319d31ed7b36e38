"""Sweeps over operating points on an existing executor: one JSON per case, restartable, one CSV.

A sweep is a list of cases (speed [km/h], creepage s0, fault phase) and one `SweepConfig`
(what to compute: ``kind`` "load" = simulate the fault, "stability" = damped eigenvalues; the
engine, mesh model, solver, number of master modes, duration, parameter overrides). Each case
is evaluated by the module-level function `evaluate(spec)` on an executor:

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
    nodeK$   OMP_NUM_THREADS=1 dask worker tcp://head:8786 --nworkers 2 --nthreads 1
    client$  exudyn-drive sweep --cluster dask:tcp://head:8786 --speeds-kmh 80 120 160 200 \\
                 --s0 0.003 0.005 0.01 0.02 --out out/sweep

The client (the machine running ``exudyn-drive sweep``) writes every file; workers only compute
and need neither the output folder nor the parameter file (its contents travel in the case).

Restart: a case whose JSON ``DIR/cases/<id>.json`` exists with the same case description is
finished and is not computed again; the file is written to a temporary name in the same folder
and renamed into place (`os.replace`) when the case has finished, so a killed sweep leaves
complete case files or none (a stray hidden temporary file at most, which is ignored). The case
id is a readable prefix plus a hash of the full case description (kind, operating point, engine,
solver, modes, duration, parameters): a sweep with other options never mistakes another's cases
for its own. ``DIR/results.csv`` is regathered from the case files at the end of every sweep.
"""
from __future__ import annotations

import concurrent.futures as cf
import csv
import hashlib
import io
import json
import math
import multiprocessing
import os
import socket
import sys
import tempfile
import time
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterable, Iterator

KINDS = ("load", "stability")
ENGINES = ("matrix", "exudyn")
MESHES = ("backlash", "linear")
SOLVERS = ("exact", "implicit")
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
RESULTS_CSV = "results.csv"


# ---------------------------------------------------------------- cases and configuration
@dataclass(frozen=True)
class Case:
    """One operating point: speed [km/h], creepage s0 [-], fault phase (rad, "continuous", None = data)."""

    speed_kmh: float
    s0: float
    phase: float | str | None = None


def grid(speeds_kmh: Iterable[float], s0: Iterable[float], phases: Iterable[float | str | None] = (None,)) -> list[Case]:
    """All combinations, phase slowest, then speed, then s0."""
    return [Case(float(v), float(s), p) for p in phases for v in speeds_kmh for s in s0]


# Master modes of the condensed model by default. Error (39) of the linear model is 8e-6 at
# m = 80, but the backlash model needs more: at the paper's point m = 80 finds none of the
# 18 back-flank contacts of the full model (10 of 15 contact losses, gear-force peak -7.6 %);
# m = 100 finds them (peaks within 0.6 %), m = 120 matches the full model's events.
DEFAULT_MODES = 120


@dataclass(frozen=True)
class SweepConfig:
    """What every case computes. ``overrides``: a parsed parameter file (nested dict, as in TOML)."""

    kind: str = "load"
    engine: str = "matrix"
    mesh: str = "backlash"
    solver: str = "exact"
    modes: int | None = DEFAULT_MODES
    t_end: float = 0.2
    h: float = 1e-4
    overrides: dict | None = None
    params_name: str = "default"

    def check(self) -> None:
        """Raise ValueError naming the option for a bad value."""
        if self.kind not in KINDS:
            raise ValueError(f"kind = {self.kind!r}: expected one of {KINDS}")
        if self.engine not in ENGINES:
            raise ValueError(f"option --engine = {self.engine!r}: expected one of {ENGINES}")
        if self.mesh not in MESHES:
            raise ValueError(f"option --mesh = {self.mesh!r}: expected one of {MESHES}")
        if self.solver not in SOLVERS:
            raise ValueError(f"option --solver = {self.solver!r}: expected one of {SOLVERS}")
        if self.modes is not None and not 1 <= self.modes <= 187:
            raise ValueError(f"option --modes = {self.modes}: expected 1 <= M <= 187 (or none for the full model)")
        if not (math.isfinite(self.t_end) and self.t_end > 0):
            raise ValueError(f"option --t-end = {self.t_end}: expected a positive duration in s")
        if not (math.isfinite(self.h) and 0 < self.h <= self.t_end):
            raise ValueError(f"option --rate: output step h = {self.h} s, expected 0 < h <= t_end")
        if self.engine == "exudyn" and self.kind == "load":
            exudyn_runner()  # fail before the work
            if self.modes is not None:
                raise ValueError(f"option --modes = {self.modes}: the Exudyn engine runs the full 187-DOF model; "
                                 "omit --modes (or use --engine matrix for a condensed model)")


def check_case(case: Case) -> None:
    if not (math.isfinite(case.speed_kmh) and case.speed_kmh > 0):
        raise ValueError(f"option --speeds-kmh: {case.speed_kmh} is not a positive speed in km/h")
    if not 0 < case.s0 < 0.5:
        raise ValueError(f"option --s0: {case.s0} is not a creepage between 0 and 0.5 (exclusive)")
    p = case.phase
    if not (p is None or p == "continuous" or (isinstance(p, (int, float)) and math.isfinite(p))):
        raise ValueError(f"option --phase: {p!r} is not a phase in rad or 'continuous'")


def case_spec(case: Case, config: SweepConfig) -> dict:
    """The full, JSON-serialisable description of one case; it travels to the worker."""
    spec = {"kind": config.kind, "speed_kmh": case.speed_kmh, "s0": case.s0,
            "overrides": config.overrides or {}, "params_name": config.params_name}
    if config.kind == "load":
        spec.update(phase=case.phase, engine=config.engine, mesh=config.mesh,
                    solver=config.solver if config.engine == "matrix" else None,
                    modes=config.modes, t_end=config.t_end, h=config.h)
    else:  # eigenvalues: no phase, no engine; modes=None is the full model
        spec.update(modes=config.modes)
    return spec


def case_id(spec: dict) -> str:
    """Readable and unique: ``load_v200_s0.005_pcontinuous_1a2b3c4d5e6f``."""
    digest = hashlib.sha1(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:12]
    phase = spec.get("phase", "-")
    ph = "data" if phase is None else (phase if isinstance(phase, str) else f"{phase:.6g}")
    return f"{spec['kind']}_v{spec['speed_kmh']:.6g}_s{spec['s0']:.6g}_p{ph}_{digest}"


# ---------------------------------------------------------------- the worker side
@lru_cache(maxsize=8)
def _parameters(overrides_json: str):
    from ..parameters import load_parameters

    overrides = json.loads(overrides_json)
    return load_parameters(None, overrides=overrides or None)


def exudyn_runner() -> Callable:
    """`exudyn_drive.multibody.solve.run_exudyn`, or ValueError saying it is not available."""
    try:
        from ..multibody.solve import run_exudyn
    except ImportError as e:  # the Exudyn engine is built in parallel and may be absent
        raise ValueError(f"option --engine = 'exudyn': the Exudyn engine is not available here "
                         f"(exudyn_drive.multibody.solve.run_exudyn: {e}); use --engine matrix") from None
    return run_exudyn


def simulate(model, spec: dict):
    """Run the fault with the engine the spec names; returns a `RunResult`."""
    if spec["engine"] == "matrix":
        from ..reference.run import run_matrix

        return run_matrix(model, mesh=spec["mesh"], solver=spec["solver"], modes=spec["modes"],
                          t_end=spec["t_end"], output_step=spec["h"])
    import inspect

    run_exudyn = exudyn_runner()
    # run_exudyn(model, mesh, t_end, h [integration step], output_step, ...): our h is the output step
    wanted = {"mesh": spec["mesh"], "t_end": spec["t_end"], "output_step": spec["h"]}
    sig = inspect.signature(run_exudyn).parameters
    kwargs = {k: v for k, v in wanted.items() if k in sig}
    if "h" in sig and "output_step" in kwargs:  # the integration step must not exceed the output step
        default_h = sig["h"].default
        if isinstance(default_h, float) and default_h > spec["h"]:
            kwargs["h"] = spec["h"]
    return run_exudyn(model, **kwargs)


def evaluate(spec: dict) -> dict:
    """Compute one case (in whatever process); returns {"spec", "row", "wall_time_s", "host", "pid"}.

    ``row`` maps CSV headers ("speed [km/h]", "gear_mesh_force_peak [N]", ...) to numbers or
    strings; it depends only on the spec (never on where or when it ran).
    """
    t0 = time.perf_counter()
    from ..drive.model import DriveModel

    params = _parameters(json.dumps(spec["overrides"], sort_keys=True))
    kw = {"phase": spec["phase"]} if spec["kind"] == "load" else {}
    model = DriveModel.build(params, s0=spec["s0"], speed=spec["speed_kmh"] / 3.6, **kw)
    if spec["kind"] == "load":
        from .loadmap import load_metrics

        row = load_metrics(simulate(model, spec), spec)
    else:
        from .stability import stability_point

        row = stability_point(model, modes=spec["modes"])
    return {"spec": spec, "row": row, "wall_time_s": time.perf_counter() - t0,
            "host": socket.gethostname(), "pid": os.getpid()}


def _warm_up() -> int:
    """Import the engine in a fresh worker (used to start a pool before timing it)."""
    from ..reference import run  # noqa: F401
    from . import loadmap, stability  # noqa: F401

    return os.getpid()


# ---------------------------------------------------------------- the driver side
@dataclass
class SweepReport:
    out: Path
    case_ids: list[str]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    rows: list[dict] = field(default_factory=list)
    case_times: dict[str, float] = field(default_factory=dict)  # compute time of each computed case [s]
    wall_time_s: float = 0.0
    csv_path: Path | None = None

    @property
    def missing(self) -> list[str]:
        have = set(self.computed) | set(self.skipped)
        return [c for c in self.case_ids if c not in have]

    @property
    def complete(self) -> bool:
        return not self.missing


class Progress:
    """A plain progress bar on stderr: ``[#####-----] 12/40 cases  3.1 s elapsed  ETA 7 s``."""

    def __init__(self, total: int, label: str = "cases", stream=None, enabled: bool = True, width: int = 30):
        self.total, self.label, self.width = total, label, width
        self.stream = stream or sys.stderr
        self.enabled = enabled and total > 0
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self.done = 0
        self._last_decile = -1

    def update(self, done: int, note: str = "") -> None:
        self.done = done
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        eta = el / done * (self.total - done) if done else float("nan")
        n = int(self.width * done / self.total)
        line = (f"[{'#' * n}{'-' * (self.width - n)}] {done}/{self.total} {self.label}  {el:.1f} s elapsed"
                + (f"  ETA {eta:.0f} s" if done and done < self.total else "") + (f"  {note}" if note else ""))
        if self.tty:
            self.stream.write("\r" + line.ljust(100)[:160])
            if done == self.total:
                self.stream.write("\n")
        else:  # a log file: one line per tenth
            dec = int(10 * done / self.total)
            if dec != self._last_decile or done == self.total:
                self._last_decile = dec
                self.stream.write(line + "\n")
        self.stream.flush()


def read_case(path: Path, spec: dict | None = None) -> dict | None:
    """The record of a finished case, or None if absent, unreadable or of another spec."""
    try:
        rec = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or "row" not in rec:
        return None
    if spec is not None and json.dumps(rec.get("spec"), sort_keys=True) != json.dumps(spec, sort_keys=True):
        return None
    return rec


def write_case(path: Path, record: dict) -> Path:
    """Write the case JSON through a temporary file in the same folder (results.atomic_path)."""
    from ..files import write_atomic

    return write_atomic(path, json.dumps(record, indent=1, default=str))


def write_csv(path: Path, rows: list[dict]) -> Path:
    """One row per case; the header is the union of the rows' keys (each 'name [unit]')."""
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in rows:
        w.writerow(["" if r.get(k) is None else (format(r[k], ".12g") if isinstance(r[k], float) else r[k])
                    for k in keys])
    from ..files import write_atomic

    return write_atomic(path, buf.getvalue())


def read_csv(path: Path) -> list[dict]:
    """The rows of a results CSV, numbers as floats."""
    out = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            row = {}
            for k, v in r.items():
                try:
                    row[k] = float(v) if v != "" else None
                except ValueError:
                    row[k] = v
            out.append(row)
    return out


@contextmanager
def _single_threaded_children():
    """Children started in the block use one BLAS thread each (N workers on N cores)."""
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


class _SerialExecutor(cf.Executor):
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


def make_executor(stack: ExitStack, workers: int = 1, cluster: str = "local") -> cf.Executor:
    """The executor for ``--workers`` and ``--cluster``; cleaned up with ``stack``."""
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"option --workers = {workers}: expected a positive integer")
    if cluster == "local":
        if workers == 1:
            return _SerialExecutor()
        stack.enter_context(_single_threaded_children())
        ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
        stack.callback(ex.shutdown, wait=True, cancel_futures=True)
        return ex
    if cluster == "dask-local" or cluster.startswith("dask:"):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ValueError(f"option --cluster = {cluster!r}: needs Dask distributed; "
                             "pip install \"dask[distributed]\"") from None
        if cluster == "dask-local":
            stack.enter_context(_single_threaded_children())
            lc = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                  dashboard_address=None))
            client = stack.enter_context(Client(lc))
        else:
            address = cluster[len("dask:"):]
            if not address:
                raise ValueError("option --cluster = 'dask:': expected dask:ADDRESS, e.g. dask:tcp://head:8786")
            try:
                client = stack.enter_context(Client(address, timeout="20s"))
            except OSError as e:
                raise ValueError(f"option --cluster = {cluster!r}: cannot reach the Dask scheduler ({e})") from None
        return client.get_executor(pure=False)
    raise ValueError(f"option --cluster = {cluster!r}: expected 'local', 'dask-local' or 'dask:ADDRESS'")


def run_sweep(cases: list[Case], config: SweepConfig, out_dir: str | Path, workers: int = 1, cluster: str = "local",
              executor: cf.Executor | None = None, max_cases: int | None = None, progress: bool = True,
              log: Callable[[str], None] | None = print) -> SweepReport:
    """Compute the cases not yet finished in ``out_dir/cases/``; gather ``out_dir/results.csv``.

    ``executor``: any `concurrent.futures.Executor` (e.g. a Dask ``client.get_executor()``);
    overrides ``workers``/``cluster``. ``max_cases``: compute at most this many missing cases,
    then stop (a batch-queue time slice; the next call continues).
    """
    t0 = time.perf_counter()
    config.check()
    for c in cases:
        check_case(c)
    if max_cases is not None and max_cases < 0:
        raise ValueError(f"option --max-cases = {max_cases}: expected a non-negative integer")
    out = Path(out_dir)
    cases_dir = out / "cases"
    cases_dir.mkdir(parents=True, exist_ok=True)
    specs: dict[str, dict] = {}
    for c in cases:
        s = case_spec(c, config)
        specs.setdefault(case_id(s), s)  # the same case twice is computed once
    report = SweepReport(out=out, case_ids=list(specs))
    records: dict[str, dict] = {}
    todo = []
    for cid, s in specs.items():
        rec = read_case(cases_dir / f"{cid}.json", s)
        if rec is None:
            todo.append(cid)
        else:
            records[cid] = rec
            report.skipped.append(cid)
    if max_cases is not None:
        todo = todo[:max_cases]
    say = log or (lambda _m: None)
    say(f"sweep: {len(specs)} cases ({config.kind}), {len(report.skipped)} already finished in {cases_dir}/, "
        f"{len(todo)} to compute" + ("" if executor else f" on {_where(workers, cluster)}"))
    if todo:
        bar = Progress(len(todo), enabled=progress)
        with ExitStack() as stack:
            ex = executor or make_executor(stack, workers, cluster)
            futures = {ex.submit(evaluate, specs[cid]): cid for cid in todo}
            done_iter = ex.run_all() if isinstance(ex, _SerialExecutor) else cf.as_completed(futures)
            try:
                for n, fut in enumerate(done_iter, 1):
                    cid = futures[fut]
                    try:
                        rec = fut.result()
                    except Exception as e:  # noqa: BLE001 - one bad case must not stop the sweep
                        report.failed[cid] = f"{type(e).__name__}: {e}".splitlines()[0]
                        bar.update(n, f"{cid} failed")
                        continue
                    write_case(cases_dir / f"{cid}.json", rec)
                    records[cid] = rec
                    report.computed.append(cid)
                    report.case_times[cid] = rec["wall_time_s"]
                    bar.update(n, f"{rec['wall_time_s']:.2f} s/case")
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    report.rows = [records[cid]["row"] for cid in specs if cid in records]
    report.csv_path = write_csv(out / RESULTS_CSV, report.rows)
    report.wall_time_s = time.perf_counter() - t0
    for cid, msg in report.failed.items():
        say(f"  case {cid} failed: {msg}")
    say(f"sweep: {len(report.computed)} computed, {len(report.skipped)} reused, {len(report.failed)} failed, "
        f"{len(report.missing)} missing, {report.wall_time_s:.1f} s; wrote {report.csv_path}")
    return report


def _where(workers: int, cluster: str) -> str:
    if cluster == "local":
        return "this process (serial)" if workers == 1 else f"a local process pool of {workers} workers"
    if cluster == "dask-local":
        return f"a Dask LocalCluster of {workers} worker processes"
    return f"the Dask cluster {cluster[5:]}"


def load_overrides(path: str | Path | None) -> tuple[dict | None, str]:
    """A parameter file as the nested override dict sent to the workers (validated here first)."""
    if path is None:
        return None, "default"
    import tomllib

    from ..parameters import load_parameters

    p = Path(path)
    params = load_parameters(p)  # ParameterError (a ValueError) names the key
    with open(p, "rb") as f:
        return tomllib.load(f), params.meta.name


# ---------------------------------------------------------------- benchmark helper (issue 7)
def benchmark_cases(n_cases: int) -> list[Case]:
    """n distinct operating points: 5 speeds 40-200 km/h x creepages 0.002-0.05 (log spaced)."""
    import numpy as np

    speeds = [40.0, 80.0, 120.0, 160.0, 200.0]
    n_s = max(1, math.ceil(n_cases / len(speeds)))
    s0s = [float(x) for x in np.geomspace(0.002, 0.05, n_s)]
    return grid(speeds, s0s)[:n_cases]


def sweep_throughput(n_cases: int, workers: int, modes: int | None = 80, t_end: float = 0.2,
                     include_startup: bool = True, details: bool = False) -> float | dict:
    """Cases per second of a load sweep (condensed model, exact solver, backlash mesh).

    Always through a `ProcessPoolExecutor` of ``workers`` processes (also for 1), so 1 against 2
    workers compares like with like. ``include_startup``: count the pool's start (spawning
    processes, importing numpy/scipy/the package) as a user sees it; False starts and warms the
    pool first. Files go to a temporary folder that is removed. ``details=True`` returns a dict
    (cases_per_s, wall_s, n_cases, workers, mean case time) instead of the number.
    """
    if n_cases < 1:
        raise ValueError(f"n_cases = {n_cases}: expected a positive number of cases")
    cases = benchmark_cases(n_cases)
    config = SweepConfig(kind="load", modes=modes, t_end=t_end)
    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp, _single_threaded_children():
        t0 = time.perf_counter()
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as ex:
            if not include_startup:
                list(ex.map(_warm_up_sleep, range(workers)))
                t0 = time.perf_counter()
            rep = run_sweep(cases, config, tmp, executor=ex, progress=False, log=None)
            wall = time.perf_counter() - t0
    if rep.failed:
        raise RuntimeError(f"benchmark sweep: {len(rep.failed)} cases failed, e.g. {next(iter(rep.failed.values()))}")
    rate = n_cases / wall
    if not details:
        return rate
    return {"cases_per_s": rate, "wall_s": wall, "n_cases": n_cases, "workers": workers, "modes": modes,
            "t_end_s": t_end, "include_startup": include_startup,
            "mean_case_s": sum(rep.case_times.values()) / max(1, len(rep.case_times))}


def _warm_up_sleep(_i: int) -> int:
    """Warm one worker; the short sleep makes the pool hand one warm-up to each process."""
    _warm_up()
    time.sleep(0.3)
    return os.getpid()
