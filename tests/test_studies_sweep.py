"""The sweep engine: process pool and Dask give the serial results; a killed sweep resumes."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from exudyn_drive.files import is_own_name
from exudyn_drive.studies.cases import Case, SweepConfig, case_id, case_spec, grid
from exudyn_drive.studies.loadmap import evaluate_load
from exudyn_drive.studies.store import read_csv, write_case
from exudyn_drive.studies.sweep import run_sweep
from exudyn_drive.studies.throughput import benchmark_cases, sweep_throughput

SPEEDS = [120.0, 200.0]
S0 = [0.004, 0.008, 0.012]
CONFIG = SweepConfig(kind="load", modes=80, t_end=0.05)
REPO = Path(__file__).resolve().parents[1]


def _rows_by_point(rows):
    return {(r["speed [km/h]"], r["s0 [-]"]): r for r in rows}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    rep = run_sweep(grid(SPEEDS, S0), CONFIG, evaluate_load, out, workers=1, progress=False, log=None)
    assert rep.complete and len(rep.computed) == 6 and not rep.failed
    return rep


def _assert_same(rows_a, rows_b):
    a, b = _rows_by_point(rows_a), _rows_by_point(rows_b)
    assert a.keys() == b.keys() and len(a) == 6
    for k in a:
        assert a[k].keys() == b[k].keys()
        for col in a[k]:
            x, y = a[k][col], b[k][col]
            if isinstance(x, float) and isinstance(y, float):
                assert x == pytest.approx(y, rel=1e-9, abs=1e-12 * max(1.0, abs(x))), (k, col)
            else:
                assert x == y, (k, col)


def test_serial_rows_have_units_and_events(serial):
    row = serial.rows[0]
    for col in ("speed [km/h]", "s0 [-]", "gear_mesh_force_peak [N]", "silent_block_B_dynamic_force_peak [N]",
                "bearing_B2_dynamic_radial_force_peak [N]", "ring_17_packet_dynamic_torsion_peak [rad]", "claw_clutch_torque_peak [N m]",
                "first_mesh_opening [s]", "impacts [-]", "back_flank_contacts [-]"):
        assert col in row
    assert all(r["complete [-]"] == 1 for r in serial.rows)
    csv_rows = read_csv(serial.out / "results.csv")
    assert len(csv_rows) == 6
    assert csv_rows[0]["gear_mesh_force_peak [N]"] == pytest.approx(serial.rows[0]["gear_mesh_force_peak [N]"], rel=1e-11)


def test_process_pool_matches_serial(serial, tmp_path):
    rep = run_sweep(grid(SPEEDS, S0), CONFIG, evaluate_load, tmp_path, workers=2, progress=False, log=None)
    assert rep.complete and len(rep.computed) == 6
    pids = {json.loads(p.read_text())["pid"] for p in (tmp_path / "cases").glob("[!.]*.json")}
    assert os.getpid() not in pids  # computed in the workers
    _assert_same(serial.rows, rep.rows)


def test_dask_local_cluster_matches_serial(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as lc:
        rep = run_sweep(grid(SPEEDS, S0), CONFIG, evaluate_load, tmp_path, cluster=f"dask:{lc.scheduler_address}",
                        progress=False, log=None)
    assert rep.complete and len(rep.computed) == 6
    _assert_same(serial.rows, rep.rows)


def test_restart_computes_only_missing_cases(serial, tmp_path):
    cases = grid(SPEEDS, S0)
    # "killed" after 2 cases
    first = run_sweep(cases, CONFIG, evaluate_load, tmp_path, max_cases=2, progress=False, log=None)
    assert len(first.computed) == 2 and len(first.missing) == 4 and not first.complete
    files = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "cases").glob("[!.]*.json")}
    assert len(files) == 2
    # a half-written temporary file of the killed run and a corrupt case file must not count
    (tmp_path / "cases" / ".stray.tmp").write_text("{")
    ids = [case_id(case_spec(c, CONFIG)) for c in cases]
    corrupt = next(i for i in ids if f"{i}.json" not in files)
    (tmp_path / "cases" / f"{corrupt}.json").write_text('{"spec": ')
    time.sleep(0.01)
    second = run_sweep(cases, CONFIG, evaluate_load, tmp_path, progress=False, log=None)
    assert sorted(second.skipped) == sorted(Path(n).stem for n in files)
    assert sorted(second.computed) == sorted(set(ids) - {Path(n).stem for n in files})
    assert second.complete
    for name, mtime in files.items():  # the finished cases were not rewritten
        assert (tmp_path / "cases" / name).stat().st_mtime_ns == mtime
    _assert_same(serial.rows, second.rows)
    third = run_sweep(cases, CONFIG, evaluate_load, tmp_path, progress=False, log=None)
    assert third.computed == [] and len(third.skipped) == 6
    # resume=False (--overwrite): every case computed again and its file replaced, the same rows
    fourth = run_sweep(cases, CONFIG, evaluate_load, tmp_path, resume=False, progress=False, log=None)
    assert fourth.skipped == [] and sorted(fourth.computed) == sorted(ids)
    for name, mtime in files.items():
        assert (tmp_path / "cases" / name).stat().st_mtime_ns != mtime
    _assert_same(serial.rows, fourth.rows)


def test_other_options_are_other_cases(serial, tmp_path):
    """A case file of another configuration is never taken for this one."""
    c = Case(120.0, 0.004)
    spec_a = case_spec(c, CONFIG)
    spec_b = case_spec(c, SweepConfig(kind="load", modes=60, t_end=0.05))
    assert case_id(spec_a) != case_id(spec_b)
    # a file under this id but holding another spec is recomputed
    rec = json.loads(next((serial.out / "cases").glob("[!.]*.json")).read_text())
    write_case(tmp_path / "cases" / f"{case_id(spec_b)}.json", rec)
    rep = run_sweep([c], SweepConfig(kind="load", modes=60, t_end=0.05), evaluate_load, tmp_path, progress=False,
                    log=None)
    assert rep.computed == [case_id(spec_b)]


def test_killed_process_resumes_without_loss(tmp_path):
    """SIGKILL a real sweep process mid-way; the rerun computes exactly the missing cases."""
    speeds, s0 = ["80", "160"], ["0.003", "0.006", "0.009", "0.012"]
    cmd = [sys.executable, "-m", "exudyn_drive.cli", "sweep", "--speed-kmh", *speeds, "--s0", *s0,
           "--t-end", "0.2", "--modes", "80", "--out", str(tmp_path), "--no-progress"]
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    cases_dir = tmp_path / "cases"

    def written():  # finished case files, not the temporary file of a write in progress
        return [p for p in cases_dir.glob("*.json") if not is_own_name(p.name)]

    deadline = time.time() + 60
    try:
        while time.time() < deadline and proc.poll() is None:
            if cases_dir.is_dir() and len(list(cases_dir.glob("[!.]*.json"))) >= 2:
                break
            time.sleep(0.01)
        assert proc.poll() is None, f"the sweep ended before it could be killed: {proc.stderr.read().decode()[-500:]}"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    # finished cases only: a kill while a case is written leaves its hidden temporary file .tmp-*.json
    finished = {p.stem: p.stat().st_mtime_ns for p in cases_dir.glob("[!.]*.json")}
    assert 2 <= len(finished) < 8
    cases = grid([float(v) for v in speeds], [float(s) for s in s0])
    rep = run_sweep(cases, SweepConfig(kind="load", modes=80, t_end=0.2), evaluate_load, tmp_path, progress=False,
                    log=None)
    assert sorted(rep.skipped) == sorted(finished)  # none recomputed ...
    assert len(rep.computed) == 8 - len(finished) and rep.complete  # ... none lost
    assert {p.stem: p.stat().st_mtime_ns for p in cases_dir.glob("[!.]*.json") if p.stem in finished} == finished
    assert len(read_csv(tmp_path / "results.csv")) == 8


def test_failing_case_is_reported_not_written(tmp_path):
    calls = []

    def flaky(spec):
        calls.append(spec["s0"])
        if spec["s0"] == 0.008:
            raise RuntimeError("injected failure")
        return evaluate_load(spec)

    rep = run_sweep(grid([200.0], S0), CONFIG, flaky, tmp_path, progress=False, log=None)
    assert sorted(calls) == sorted(S0)
    assert len(rep.computed) == 2 and len(rep.failed) == 1 and "injected failure" in next(iter(rep.failed.values()))
    assert len(list((tmp_path / "cases").glob("[!.]*.json"))) == 2
    rep2 = run_sweep(grid([200.0], S0), CONFIG, evaluate_load, tmp_path, progress=False, log=None)
    assert len(rep2.computed) == 1 and rep2.complete


def test_an_evaluator_of_another_kind_fails_every_case_by_name(tmp_path):
    rep = run_sweep([Case(200.0, 0.005)], SweepConfig(kind="stability", modes=None), evaluate_load, tmp_path,
                    progress=False, log=None)
    assert rep.computed == [] and "the load evaluator computes 'load' cases" in next(iter(rep.failed.values()))


def test_benchmark_cases_are_distinct_operating_points():
    for n in (1, 7, 40, 400):
        cases = benchmark_cases(n)
        assert len(cases) == n == len({(c.speed_kmh, c.s0) for c in cases})
    assert {c.speed_kmh for c in benchmark_cases(400)} == {40.0, 80.0, 120.0, 160.0, 200.0}


def test_throughput_counts_the_cases_computed_in_the_workers_over_the_wall_time():
    d = sweep_throughput(4, 2, t_end=0.05, details=True)
    assert d["n_cases"] == 4 and len(d["case_s"]) == 4  # every case computed (none reused, none failed)
    assert d["cases_per_s"] == pytest.approx(4 / d["wall_s"], rel=1e-12)
    # computed in the pool's processes, never in this one, by at most 2 of them
    assert os.getpid() not in d["worker_pids"] and 1 <= len(d["worker_pids"]) <= 2
    # two workers cannot compute more case time than twice the wall time of the sweep
    assert sum(d["case_s"].values()) <= 2 * d["wall_s"]
    assert d["mean_case_s"] == pytest.approx(sum(d["case_s"].values()) / 4)
