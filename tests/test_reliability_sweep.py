"""Sweeps: a case is finished only when complete; the cache trusts only what matches (data, code, checksum).

Incomplete cases come from a real divergence (the falling branch of the adhesion characteristic:
s0 = 0.05 at 200 km/h, beyond the adhesion maximum s_max = 0.0141, test_creep.py), which the exact
propagator stops when the mesh deformation passes 1000 u_G (about 2.2 s in).
"""
import json
import time
from pathlib import Path

import pytest

from exudyn_drive.cli import main
from exudyn_drive.studies.cases import Case, SweepConfig, case_id, case_spec
from exudyn_drive.studies.loadmap import evaluate_load
from exudyn_drive.studies.store import read_csv
from exudyn_drive.studies.sweep import run_sweep
from reliability_helpers import interactive_sigint

DIVERGING = ["sweep", "--modes", "20", "--speed-kmh", "200", "--s0", "0.05", "--t-end", "3", "--rate", "1000",
             "--no-progress"]
FAST = SweepConfig(kind="load", modes=20, t_end=0.01)


def _case_files(out: Path) -> dict:
    return {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("[!.]*.json")}


def test_an_incomplete_case_is_stored_with_its_reason_shown_and_never_counted_finished(tmp_path, capsys):
    """Guards against: exit 0, no reason stored, and a rerun reused the diverged case as finished forever."""
    out = tmp_path / "sw"
    assert main(DIVERGING + ["--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "(0/1 cases finished)" in text and "1 cases incomplete" in text and "diverged: mesh deformation" in text
    (name, mtime), = _case_files(out).items()
    rec = json.loads((out / "cases" / name).read_text())
    assert rec["complete"] is False and rec["message"].startswith("diverged: mesh deformation")
    row, = read_csv(out / "results.csv")
    assert row["status [-]"] == "incomplete" and row["message [-]"] == rec["message"] and row["complete [-]"] == 0
    time.sleep(0.01)
    assert main(DIVERGING + ["--out", str(out)]) == 1  # reused as it is (deterministic), and still reported
    assert "1 cases incomplete" in capsys.readouterr().out and _case_files(out) == {name: mtime}
    assert main(DIVERGING + ["--retry-incomplete", "--out", str(out)]) == 1  # computed again on request
    assert "1 new case files" in capsys.readouterr().out and _case_files(out)[name] != mtime


def test_results_csv_has_its_header_when_every_case_fails(tmp_path, monkeypatch):
    """Guards against: results.csv was a lone newline when every case failed (pandas raised EmptyDataError)."""
    pd = pytest.importorskip("pandas")
    import exudyn_drive.studies.loadmap as loadmap

    def broken(*args, **kw):
        raise RuntimeError("injected failure")

    monkeypatch.setattr(loadmap, "simulate_signals", broken)
    out = tmp_path / "sw"
    assert main(["sweep", "--speed-kmh", "120", "200", "--s0", "0.005", "--modes", "20", "--t-end", "0.01",
                 "--no-progress", "--out", str(out)]) == 1
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 0 and {"speed [km/h]", "s0 [-]", "gear_mesh_force_peak [N]", "status [-]",
                             "message [-]"} <= set(df.columns)


def test_an_edited_case_file_fails_its_checksum_and_is_computed_again(tmp_path):
    """Guards against: an edited case file was reused without an integrity check."""
    cases = [Case(200.0, 0.005)]
    first = run_sweep(cases, FAST, evaluate_load, tmp_path, progress=False, log=None)
    cid, = first.computed
    path = tmp_path / "cases" / f"{cid}.json"
    rec = json.loads(path.read_text())
    true_peak = rec["row"]["gear_mesh_force_peak [N]"]
    rec["row"]["gear_mesh_force_peak [N]"] = 1.0  # still valid JSON, now a lie
    path.write_text(json.dumps(rec))
    second = run_sweep(cases, FAST, evaluate_load, tmp_path, progress=False, log=None)
    assert second.computed == [cid] and second.recomputed == {cid: "checksum"}
    assert second.rows[0]["gear_mesh_force_peak [N]"] == pytest.approx(true_peak, rel=1e-12)


def test_a_change_of_the_default_data_is_a_new_case(tmp_path, monkeypatch):
    """Guards against: the key covered only the user's overrides; after an upgrade that changes the default data
    the old cases were reused without notice."""
    import exudyn_drive.parameters.load as load
    from exudyn_drive.studies import cases as cases_module

    sweep_cases = [Case(200.0, 0.005)]
    first = run_sweep(sweep_cases, FAST, evaluate_load, tmp_path, progress=False, log=None)
    changed = tmp_path / "default_drive.toml"
    text = load.data_file("default_drive.toml").read_text()
    assert "k_G = { value = 2.5e9," in text
    changed.write_text(text.replace("k_G = { value = 2.5e9,", "k_G = { value = 2.6e9,"))
    monkeypatch.setattr(load, "data_file", lambda name: changed if name == "default_drive.toml" else Path(name))
    caches = [c for c in (cases_module._parameters, getattr(load, "_default_parameters", None)) if c is not None]
    for cache in caches:
        cache.cache_clear()
    try:
        second = run_sweep(sweep_cases, FAST, evaluate_load, tmp_path, progress=False, log=None)
    finally:
        monkeypatch.undo()
        for cache in caches:
            cache.cache_clear()
    assert second.skipped == [] and len(second.computed) == 1 and second.computed != first.computed
    assert (second.rows[0]["gear_mesh_force_peak [N]"] != first.rows[0]["gear_mesh_force_peak [N]"])


def test_a_case_computed_by_other_code_is_computed_again_under_its_name(tmp_path, monkeypatch):
    """Guards against: the key did not know the code; now the description holds the code version (the file name
    stays: the same case, recomputed into the same file)."""
    from exudyn_drive.studies import provenance
    from exudyn_drive.studies import sweep as sweep_module

    cases = [Case(200.0, 0.005)]
    first = run_sweep(cases, FAST, evaluate_load, tmp_path, progress=False, log=None)
    real = provenance.code_version
    for where in (provenance, sweep_module):  # the client's description and the worker's check: the new code
        monkeypatch.setattr(where, "code_version", lambda engine=None: real(engine) + "-edited")
    second = run_sweep(cases, FAST, evaluate_load, tmp_path, progress=False, log=None)
    assert second.computed == first.computed and second.recomputed == {first.computed[0]: "other spec"}
    rec = json.loads((tmp_path / "cases" / f"{first.computed[0]}.json").read_text())
    assert rec["spec"]["code"].endswith("-edited")


def test_a_worker_running_other_code_refuses_the_case():
    from exudyn_drive.errors import DriveInputError
    from exudyn_drive.studies.sweep import run_case

    spec = {**case_spec(Case(200.0, 0.005), FAST), "code": "exudyn_drive 0.0.1+0123456789abcdef"}
    with pytest.raises(DriveInputError, match="install the same version on every machine"):
        run_case(evaluate_load, spec)


def test_every_option_and_the_data_are_in_the_case_id():
    base = case_spec(Case(200.0, 0.005), FAST)
    variants = [SweepConfig(kind="load", modes=21, t_end=0.01), SweepConfig(kind="load", modes=20, t_end=0.02),
                SweepConfig(kind="load", modes=20, t_end=0.01, mesh="linear"),
                SweepConfig(kind="load", modes=20, t_end=0.01, output_step=5e-5),
                SweepConfig(kind="load", modes=20, t_end=0.01, solver="implicit", h=5e-6),
                SweepConfig(kind="load", modes=None, t_end=0.01, engine="exudyn"),
                SweepConfig(kind="load", modes=20, t_end=0.01, overrides={"gear": {"k_G": 2.4e9}})]
    ids = {case_id(base)} | {case_id(case_spec(Case(200.0, 0.005), v)) for v in variants}
    ids |= {case_id(case_spec(Case(200.0, 0.005, "continuous"), FAST))}
    assert len(ids) == len(variants) + 2
    assert case_spec(Case(200.0, 0.005), variants[-1])["data"] != base["data"]  # the merged data differ


@pytest.mark.parametrize("argv, message", [
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--t-end", "999", "--max-cases", "0"],
     "options --t-end = 999 and --rate = 10000: about "),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--solver", "implicit", "--h", "1e-9", "--t-end", "100",
      "--rate", "100"], "option --h = 1e-09: 1e+11 integration steps in t_end = 100 s, the limit is 1e+07 steps"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--engine", "exudyn", "--modes", "full", "--h", "1e-12"],
     "option --h = 1e-12: below the smallest time step, the limit is 1e-09 s"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--workers", "100000"],
     "option --workers = 100000: expected a positive integer, at most 256"),
    (["stability-map", "--s0-range", "0.002", "0.1", "200000"], "option --s0-range = 0.002 0.1 200000"),
    (["load-map", "--speed-kmh", *[str(v) for v in range(10, 210)], "--s0-range", "0.002", "0.1", "1000"],
     "the grid has 200000 cases, the limit is 100000"),
])
def test_sweeps_have_the_resource_bounds_of_run(tmp_path, capsys, monkeypatch, argv, message):
    """Guards against: the sweeps lacked the limits of run; each refusal names the option and the limit."""
    monkeypatch.setenv("EXUDYN_DRIVE_MEMORY_LIMIT", "2G")
    assert main(argv + ["--no-progress", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "o").exists()



@pytest.mark.parametrize("argv, message", [
    (["sweep", "--speed-kmh", "300", "--s0", "0.005"], "option --speed-kmh = 300: outside the adhesion "
     "characteristic, expected 5 to 250 km/h (adhesion.speed_min, speed_max)"),
    (["sweep", "--speed-kmh", "200", "2", "--s0", "0.005"], "option --speed-kmh = 2: outside the adhesion"),
    (["load-map", "--s0", "0.45"], "option --s0 = 0.45: outside the adhesion characteristic, "
     "expected 0 < s0 <= 0.3 (adhesion.creepage_max)"),
    (["stability-map", "--speed-kmh", "300"], "option --speed-kmh = 300: outside the adhesion"),
    (["stability-map", "--s0-range", "0.001", "0.4", "3"], "option --s0-range = 0.4: outside the adhesion"),
])
def test_a_sweep_outside_the_adhesion_characteristic_is_refused_before_it_starts(tmp_path, capsys, argv, message):
    """Guards against: every case failed alike (exit 1, 'rerun to retry them', which cannot help) and an
    output folder with an empty cases/ and a header-only results.csv was left. The range (5 to 250 km/h,
    s0 up to 0.3) is the default data's adhesion characteristic (parameters/data/default_drive.toml)."""
    assert main(argv + ["--no-progress", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "o").exists()

def test_a_ctrl_c_ending_an_exudyn_case_stops_the_sweep_and_stores_no_case(tmp_path, capsys, monkeypatch):
    """Guards against: a Ctrl-C that ends an Exudyn solve early (the run keeps what it computed, marked
    'interrupted') stored as an incomplete case and reused by the next sweep as if the case diverged."""
    import os
    import signal
    import threading

    import exudyn_drive.multibody.solve as solve

    real_solve, timers = solve._solve, []

    def solve_then_ctrl_c(*args):  # the SIGINT lands 0.5 s into the solve (the 0.2 s run takes about 3 s)
        timers.append(threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)))
        timers[-1].start()
        return real_solve(*args)

    monkeypatch.setattr(solve, "_solve", solve_then_ctrl_c)
    out = tmp_path / "sw"
    with interactive_sigint():
        status = main(["sweep", "--engine", "exudyn", "--modes", "full", "--speed-kmh", "200", "--s0", "0.005",
                       "--t-end", "0.2", "--rate", "1000", "--no-progress", "--out", str(out)])
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # main() in-process gives it back
    assert timers and status == 130 and "interrupted" in capsys.readouterr().err
    assert not _case_files(out)


@pytest.mark.parametrize("kind", ["folder", "pipe"])
def test_a_case_file_that_is_not_a_file_is_named_and_a_pipe_does_not_block(tmp_path, capsys, kind):
    """Guards against (found by a fuzzing review): a case file replaced by a folder ended the rerun with a bare
    '[Errno 21] Is a directory' (OutputError's own message was lost once errno was set); a pipe blocked the
    rerun for ever (it was opened to be read)."""
    import os

    argv = ["sweep", "--modes", "20", "--speed-kmh", "200", "--s0", "0.004", "--t-end", "0.002", "--no-progress",
            "--out", str(tmp_path / "o")]
    assert main(argv) == 0
    (case,) = (tmp_path / "o" / "cases").glob("*.json")
    case.unlink()
    case.mkdir() if kind == "folder" else os.mkfifo(case)
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"case file '{case}': is not a regular file" in err[0], err
    # results.csv in the way: the writer's own message, naming the file
    (case.rmdir() if kind == "folder" else case.unlink())
    (tmp_path / "o" / "results.csv").unlink()
    (tmp_path / "o" / "results.csv").mkdir()
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"exudyn-drive: error: cannot write '{tmp_path / 'o' / 'results.csv'}': Is a directory", err


def test_a_repeated_grid_option_adds_its_values_and_a_value_given_twice_counts_once():
    """Guards against (found by a fuzzing review): --phase 0 --phase 1 kept only the last; duplicate values were
    counted in the announced number of cases ('4 cases ... 2 phases') and computed once."""
    from exudyn_drive.cli import build_parser

    a = build_parser().parse_args(["sweep", "--speed-kmh", "200", "120", "200", "--s0", "0.004", "0.004", "--phase",
                                   "0", "--phase", "1", "continuous", "continuous", "0"])
    assert a.speed_kmh == [200.0, 120.0] and a.s0 == [0.004] and a.phase == [0.0, 1.0, "continuous"]
    assert build_parser().parse_args(["sweep", "--speed-kmh", "200", "--s0", "0.004"]).phase == [None]
    m = build_parser().parse_args(["load-map", "--s0", "0.004", "--s0", "0.005", "0.004"])
    assert m.s0 == [0.004, 0.005]
