"""Sweeps over operating points on an executor: one JSON per case, restartable, one CSV.

``run_sweep(cases, config, evaluate, out_dir)`` computes every case not yet finished in
``out_dir/cases/`` and gathers ``out_dir/results.csv``. ``evaluate(spec) -> row`` computes one
case from its description (`cases.case_spec`) and returns its CSV row (headers with units); it
must be a module-level function, since it travels to worker processes by name: the load map's
`loadmap.evaluate_load`, the stability map's `stability.evaluate_stability`. The executors are
in `executors`, the case files in `store`.

The client (the process running the sweep) writes every file; workers only compute and need
neither the output folder nor the parameter file (its contents travel in the case).

Restart: a case whose JSON ``DIR/cases/<id>.json`` exists with the same case description is
finished and is not computed again (``resume=False`` computes and replaces it). The case id is
a readable prefix plus a hash of the full case description (kind, operating point, engine,
solver, modes, duration, output interval, integration step, parameters): a sweep with other
options never mistakes another's cases for its own. ``DIR/results.csv`` is regathered from the
case files at the end of every sweep.
"""
from __future__ import annotations

import concurrent.futures as cf
import os
import socket
import sys
import time
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from ..errors import DriveInputError
from .cases import Case, SweepConfig, case_id, case_spec, check_case
from .executors import check_execution, completed, describe, make_executor
from .store import CASES_DIR, RESULTS_CSV, case_path, read_case, write_case, write_csv

Evaluator = Callable[[dict], dict]


@dataclass
class SweepReport:
    out: Path
    case_ids: list[str]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    rows: list[dict] = field(default_factory=list)
    case_times: dict[str, float] = field(default_factory=dict)  # compute time of each computed case [s]
    case_pids: dict[str, int] = field(default_factory=dict)  # process that computed it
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


def run_case(evaluate: Evaluator, spec: dict) -> dict:
    """Compute one case (in whatever process): {"spec", "row", "wall_time_s", "host", "pid"}.

    ``row`` depends only on the spec (never on where or when it ran).
    """
    t0 = time.perf_counter()
    row = evaluate(spec)
    return {"spec": spec, "row": row, "wall_time_s": time.perf_counter() - t0,
            "host": socket.gethostname(), "pid": os.getpid()}


def run_sweep(cases: list[Case], config: SweepConfig, evaluate: Evaluator, out_dir: str | Path, workers: int = 1,
              cluster: str = "local", executor: cf.Executor | None = None, max_cases: int | None = None,
              resume: bool = True, progress: bool = True, log: Callable[[str], None] | None = print) -> SweepReport:
    """Compute the cases not yet finished in ``out_dir/cases/``; gather ``out_dir/results.csv``.

    ``evaluate``: spec -> row (module-level, see the module docstring). ``executor``: any
    `concurrent.futures.Executor` (e.g. a Dask ``client.get_executor()``); overrides
    ``workers``/``cluster``. ``max_cases``: compute at most this many missing cases, then stop
    (a batch-queue time slice; the next call continues). ``resume=False``: compute every case
    again and replace its file.
    """
    t0 = time.perf_counter()
    config.check()
    for c in cases:
        check_case(c)
    if max_cases is not None and max_cases < 0:
        raise DriveInputError(f"option --max-cases = {max_cases}: expected a non-negative integer")
    if executor is None:
        check_execution(workers, cluster)
    out = Path(out_dir)
    cases_dir = out / CASES_DIR
    cases_dir.mkdir(parents=True, exist_ok=True)
    specs: dict[str, dict] = {}
    for c in cases:
        s = case_spec(c, config)
        specs.setdefault(case_id(s), s)  # the same case twice is computed once
    report = SweepReport(out=out, case_ids=list(specs))
    records: dict[str, dict] = {}
    todo = []
    for cid, s in specs.items():
        rec = read_case(case_path(out, cid), s) if resume else None
        if rec is None:
            todo.append(cid)
        else:
            records[cid] = rec
            report.skipped.append(cid)
    if max_cases is not None:
        todo = todo[:max_cases]
    say = log or (lambda _m: None)
    say(f"sweep: {len(specs)} cases ({config.kind}), {len(report.skipped)} already finished in {cases_dir}/, "
        f"{len(todo)} to compute" + ("" if executor else f" on {describe(workers, cluster)}"))
    if todo:
        bar = Progress(len(todo), enabled=progress)
        with ExitStack() as stack:
            ex = executor or make_executor(stack, workers, cluster)
            futures = {ex.submit(run_case, evaluate, specs[cid]): cid for cid in todo}
            try:
                for n, fut in enumerate(completed(ex, futures), 1):
                    cid = futures[fut]
                    try:
                        rec = fut.result()
                    except Exception as e:  # noqa: BLE001 - one bad case must not stop the sweep
                        report.failed[cid] = f"{type(e).__name__}: {e}".splitlines()[0]
                        bar.update(n, f"{cid} failed")
                        continue
                    write_case(case_path(out, cid), rec)
                    records[cid] = rec
                    report.computed.append(cid)
                    report.case_times[cid] = rec["wall_time_s"]
                    report.case_pids[cid] = rec["pid"]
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
