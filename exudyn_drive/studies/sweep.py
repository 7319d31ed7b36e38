"""Sweeps over operating points on an executor: one JSON per case, restartable, one CSV.

``run_sweep(cases, config, evaluate, out_dir)`` computes every case not yet stored in
``out_dir/cases/`` and gathers ``out_dir/results.csv``. ``evaluate(spec) -> row`` computes one
case from its description (`cases.case_spec`) and returns its CSV row (headers with units); it
must be a module-level function, since it travels to worker processes by name: the load map's
`loadmap.evaluate_load`, the stability map's `stability.evaluate_stability`. A row with
``"complete [-]"`` 0 is an incomplete case (the simulation stopped early), ``"message [-]"`` says
why; an evaluator may carry ``columns``, the header of its rows (results.csv has it even when
no case has a row). The executors are in `executors`, the case files in `store`.

The client (the process running the sweep) writes every file and holds the output folder's
lock (`files.output_lock`: a second sweep into the folder is refused); workers only compute and
need neither the output folder nor the parameter file (its contents travel in the case).

Restart: a case whose JSON ``DIR/cases/<id>.json`` exists, passes its checksum and holds the
same case description is not computed again (``resume=False`` computes and replaces it). A
complete case is finished; an incomplete one is stored with its reason, reported as incomplete
(the sweep is not complete) and reused as it is, or computed again with ``retry_incomplete``.
The case id is a readable prefix plus a hash of the full case description (kind, operating
point, engine, solver, modes, duration, output interval, integration step, parameter file, a
digest of the merged data set); the description also holds the code version, and a case
computed by other code is computed again. ``DIR/results.csv`` is regathered from the case files
at the end of every sweep, with the columns ``status [-]`` (complete, incomplete) and
``message [-]``.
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
from ..files import OutputError, clean_dead_leftovers, output_lock
from .cases import Case, SweepConfig, case_id, case_spec, check_case, check_in_characteristic
from .executors import check_execution, completed, describe, make_executor
from .limits import check_cases
from .provenance import code_version
from .store import CASES_DIR, RESULTS_CSV, case_path, load_case, not_a_file, write_case, write_csv

Evaluator = Callable[[dict], dict]


@dataclass
class SweepReport:
    out: Path
    case_ids: list[str]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    incomplete: dict[str, str] = field(default_factory=dict)  # stored but incomplete (this run or before): why
    recomputed: dict[str, str] = field(default_factory=dict)  # stored but not trusted: "checksum", "other spec"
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
    def finished(self) -> list[str]:
        """The cases stored complete."""
        stored = set(self.computed) | set(self.skipped)
        return [c for c in self.case_ids if c in stored and c not in self.incomplete]

    @property
    def complete(self) -> bool:
        """Every case finished: stored, and complete."""
        return not self.missing and not self.incomplete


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
    """Compute one case (in whatever process): {"spec", "row", "complete", "message", "wall_time_s", "host", "pid"}.

    ``row`` depends only on the spec (never on where or when it ran). A worker running other code
    than the sweep's client refuses the case (its description names the client's code version).
    """
    mine = code_version(spec.get("engine") if spec.get("kind") == "load" else None)
    if spec.get("code") not in (None, mine):
        raise DriveInputError(f"this worker runs {mine}, the sweep was started with {spec['code']}: install the same "
                              "version on every machine")
    t0 = time.perf_counter()
    row = evaluate(spec)
    complete = bool(row.get("complete [-]", 1))
    return {"spec": spec, "row": row, "complete": complete, "message": "" if complete else str(row.get("message [-]") or
            "stopped early"), "wall_time_s": time.perf_counter() - t0, "host": socket.gethostname(), "pid": os.getpid()}


def _csv_row(rec: dict) -> dict:
    return {**rec["row"], "status [-]": "complete" if rec.get("complete", True) else "incomplete",
            "message [-]": rec.get("message", "")}


def run_sweep(cases: list[Case], config: SweepConfig, evaluate: Evaluator, out_dir: str | Path, workers: int = 1,
              cluster: str = "local", executor: cf.Executor | None = None, max_cases: int | None = None,
              resume: bool = True, retry_incomplete: bool = False, progress: bool = True,
              log: Callable[[str], None] | None = print) -> SweepReport:
    """Compute the cases not yet stored in ``out_dir/cases/``; gather ``out_dir/results.csv``.

    ``evaluate``: spec -> row (module-level, see the module docstring). ``executor``: any
    `concurrent.futures.Executor` (e.g. a Dask ``client.get_executor()``); overrides
    ``workers``/``cluster``. ``max_cases``: compute at most this many missing cases, then stop
    (a batch-queue time slice; the next call continues). ``resume=False``: compute every case
    again and replace its file. ``retry_incomplete``: compute the stored incomplete cases again.
    """
    t0 = time.perf_counter()
    config.check()
    check_cases(len(cases))
    for c in cases:
        check_case(c)
    check_in_characteristic(cases, config.overrides)
    if max_cases is not None and max_cases < 0:
        raise DriveInputError(f"option --max-cases = {max_cases}: expected a non-negative integer")
    if executor is None:
        check_execution(workers, cluster)
    out = Path(out_dir)
    with output_lock(out):
        return _run_locked(cases, config, evaluate, out, workers, cluster, executor, max_cases, resume,
                           retry_incomplete, progress, log, t0)


def _run_locked(cases, config, evaluate, out: Path, workers, cluster, executor, max_cases, resume, retry_incomplete,
                progress, log, t0) -> SweepReport:
    cases_dir = out / CASES_DIR
    cases_dir.mkdir(parents=True, exist_ok=True)
    clean_dead_leftovers(out)
    specs: dict[str, dict] = {}
    for c in cases:
        s = case_spec(c, config)
        specs.setdefault(case_id(s), s)  # the same case twice is computed once
    report = SweepReport(out=out, case_ids=list(specs))
    records: dict[str, dict] = {}
    todo = []
    for cid, s in specs.items():
        path = case_path(out, cid)
        if not_a_file(path):  # before reading (a pipe would block) and whether or not the case is reused
            raise OutputError(f"case file {str(path)!r}: is not a regular file (a folder or a pipe?); "
                              "expected a case file or nothing there: remove it")
        rec, why = load_case(path, s) if resume else (None, "")
        if why in ("checksum", "other spec", "unreadable"):
            report.recomputed[cid] = why
        if rec is None or (retry_incomplete and not rec.get("complete", True)):
            todo.append(cid)
        else:
            records[cid] = rec
            report.skipped.append(cid)
            if not rec.get("complete", True):
                report.incomplete[cid] = rec.get("message", "")
    if max_cases is not None:
        todo = todo[:max_cases]
    say = log or (lambda _m: None)
    n_inc = len(report.incomplete)
    say(f"sweep: {len(specs)} cases ({config.kind}), {len(report.skipped) - n_inc} already finished in {cases_dir}/"
        + (f", {n_inc} stored incomplete (--retry-incomplete computes them again)" if n_inc else "")
        + (f", {len(report.recomputed)} case files not trusted (checksum or description) and computed again"
           if report.recomputed else "")
        + f", {len(todo)} to compute" + ("" if executor else f" on {describe(workers, cluster)}"))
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
                    report.incomplete.pop(cid, None)
                    if rec["complete"]:
                        bar.update(n, f"{rec['wall_time_s']:.2f} s/case")
                    else:
                        report.incomplete[cid] = rec["message"]
                        bar.update(n, f"{cid} incomplete: {rec['message'][:60]}")
            except BaseException:
                for f in futures:
                    f.cancel()
                raise
    report.rows = [_csv_row(records[cid]) for cid in specs if cid in records]
    columns = list(getattr(evaluate, "columns", ())) + ["status [-]", "message [-]"]
    report.csv_path = write_csv(out / RESULTS_CSV, report.rows, columns=columns)
    report.wall_time_s = time.perf_counter() - t0
    for cid, msg in report.failed.items():
        say(f"  case {cid} failed: {msg}")
    for cid, msg in report.incomplete.items():
        say(f"  case {cid} incomplete: {msg}")
    say(f"sweep: {len(report.computed)} computed, {len(report.skipped)} reused, {len(report.incomplete)} incomplete, "
        f"{len(report.failed)} failed, {len(report.missing)} missing, {report.wall_time_s:.1f} s; wrote {report.csv_path}")
    return report
