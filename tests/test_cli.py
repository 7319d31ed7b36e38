"""The command line: JSON output and one-line errors with exit status 2."""
import json
import subprocess
import sys

import pytest

from exudyn_drive.cli import main


def test_modes_json_reports_187_dof_and_one_rigid_mode(capsys):
    assert main(["modes", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["n_dof"] == 187 and rep["rigid_body_modes"] == 1
    assert rep["lowest_oscillatory"]["im_hz"] > 0


def test_modes_table_runs_at_another_operating_point(capsys):
    assert main(["modes", "--s0", "0.01", "--speed-kmh", "120", "--count", "3"]) == 0
    out = capsys.readouterr().out
    assert "v = 120 km/h" in out and "lowest oscillatory eigenvalue" in out


def test_bad_parameter_file_gives_one_line_per_problem_and_exit_2(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[gear]\nk_G = -1\n")
    r = subprocess.run([sys.executable, "-m", "exudyn_drive.cli", "modes", "--params", str(f)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == "exudyn-drive: error: key 'gear.k_G' = -1 N/m: expected > 0"
    assert "Traceback" not in r.stderr


def test_bad_option_is_named(capsys):
    assert main(["modes", "--speed-kmh", "-5"]) == 2
    assert "--speed-kmh" in capsys.readouterr().err


def test_bench_json_holds_the_medians_and_ratios_of_a_real_run(tmp_path, monkeypatch):
    """A real quick benchmark of three cases, written by write_json and read back (times never asserted)."""
    import exudyn_drive.bench as bench

    keep = ("assembly", "exact_full_10khz", "exact_m80")
    real_cases = bench.cases
    monkeypatch.setattr(bench, "cases", lambda model, t_end: {k: f for k, f in real_cases(model, t_end).items()
                                                              if k in keep})
    monkeypatch.setattr(bench, "sweep_cases", lambda quick: {})
    result = bench.run_bench(quick=True, progress=None)
    bench.write_json(result, tmp_path / "b.json")
    data = json.loads((tmp_path / "b.json").read_text())
    # the exact run again with the BLAS library's own thread count (the propagator limits it to one)
    assert set(data) == {*keep, "exact_full_10khz_blas_default", "sweep_400", "_meta"}
    assert all(set(data[k]) == {"median_s", "ratio_to_exact", "error"} for k in keep)
    for k in keep:
        assert data[k]["median_s"] == result["cases"][k]["median_s"] > 0
    # each time is divided by the exact-propagator case of bench.REFERENCE measured in the same run
    assert data["exact_full_10khz"]["ratio_to_exact"] == 1.0 and data["exact_m80"]["ratio_to_exact"] == 1.0
    assert data["assembly"]["ratio_to_exact"] == pytest.approx(
        data["assembly"]["median_s"] / data["exact_full_10khz"]["median_s"], rel=1e-12)
    assert data["sweep_400"]["median_s"] is None  # no sweep in this run
    assert data["_meta"]["quick"] is True and data["_meta"]["repeats"] == 1 and data["_meta"]["t_end_s"] == 0.05
    assert data["_meta"]["peak_memory_MiB"] > 0
    table = bench.format_table(result)
    assert all(k in table for k in keep)


def test_bench_has_its_sweep_rows():
    """The benchmark finds the sweep throughput helper (it drops the rows silently when the import fails)."""
    from exudyn_drive.bench import sweep_cases

    assert set(sweep_cases(quick=True)) == {"sweep_400_1_worker", "sweep_400_2_workers", "sweep_400_2_workers_unshared"}


class _Stop(Exception):
    """Raised by the recording stand-in of api.simulate once it has the call."""


def _record_simulate(monkeypatch, target, name="simulate"):
    calls = []

    def fake(model, **kw):
        calls.append(kw)
        raise _Stop

    monkeypatch.setattr(target, name, fake)
    return calls


@pytest.mark.parametrize("options, expected", [
    (["--engine", "matrix", "--modes", "120"],
     {"engine": "matrix", "mesh": "backlash", "t_end": 0.05, "output_step": 1e-4, "solver": "exact", "modes": 120}),
    (["--engine", "matrix", "--modes", "full", "--solver", "implicit", "--rate", "2e4", "--mesh", "linear"],
     {"engine": "matrix", "mesh": "linear", "t_end": 0.05, "output_step": 5e-5, "solver": "implicit", "modes": None,
      "h": 1e-5}),
    (["--engine", "matrix", "--modes", "80", "--solver", "implicit", "--h", "2e-5"],
     {"engine": "matrix", "mesh": "backlash", "t_end": 0.05, "output_step": 1e-4, "solver": "implicit", "modes": 80,
      "h": 2e-5}),
    (["--engine", "exudyn", "--rate", "2e5"],  # the default step 1e-5 s capped at the output interval
     {"engine": "exudyn", "mesh": "backlash", "t_end": 0.05, "output_step": 5e-6, "h": 5e-6}),
])
def test_run_and_sweep_give_api_simulate_the_same_call(tmp_path, monkeypatch, options, expected):
    """One vocabulary: the same options mean the same simulation in `run` (api.simulate) and in `sweep`
    (api.simulate_signals, the same run without forming q)."""
    import exudyn_drive.api as api
    import exudyn_drive.studies.loadmap as loadmap

    run_calls = _record_simulate(monkeypatch, api)
    with pytest.raises(_Stop):
        main(["run", "--t-end", "0.05", "--out", str(tmp_path / "run"), *options])
    sweep_calls = _record_simulate(monkeypatch, loadmap, "simulate_signals")
    assert main(["sweep", "--speed-kmh", "200", "--s0", "0.005", "--t-end", "0.05", "--no-progress",
                 "--out", str(tmp_path / "sweep"), *options]) == 1  # the one case "failed" (stopped)
    assert len(run_calls) == len(sweep_calls) == 1
    for got in (run_calls[0], sweep_calls[0]):
        assert got.keys() == expected.keys()
        for k, v in expected.items():
            assert got[k] == pytest.approx(v, rel=1e-12) if isinstance(v, float) else got[k] == v, k


def test_debug_is_an_option_of_the_root_parser_only(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[gear]\nk_G = -1\n")
    r = subprocess.run([sys.executable, "-m", "exudyn_drive.cli", "modes", "--params", str(f), "--debug"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "unrecognized arguments: --debug" in r.stderr
