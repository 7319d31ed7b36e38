"""The command line: JSON output and one-line errors with exit status 2."""
import json
import subprocess
import sys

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


def test_bench_json_has_the_cases_of_the_issue(tmp_path):
    """The JSON layout only; the benchmark's times are never asserted (shared, noisy machines)."""
    from exudyn_drive.bench import REFERENCE, write_json

    fake = {"t_end_s": 0.05, "repeats": 1, "quick": True, "peak_memory_MiB": 1.0,
            "cases": {k: {"median_s": 1.0, "ratio_to_exact": 1.0} for k in REFERENCE}}
    write_json(fake, tmp_path / "b.json")
    data = json.loads((tmp_path / "b.json").read_text())
    for key in ("exact_full_10khz", "exact_full_100khz", "exact_m80", "implicit_full", "exudyn_full", "exudyn_m80",
                "sweep_400", "exact_m120", "exudyn_full_accurate", "scipy_Radau_1e-8", "scipy_BDF_1e-6",
                "scipy_LSODA_1e-6", "scipy_RK45_1e-6"):
        assert set(data[key]) == {"median_s", "ratio_to_exact", "error"}
