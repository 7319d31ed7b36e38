"""The dynamic-load map (worst cases, figures) and the CLI subcommands of the studies."""
import argparse

import numpy as np
import pytest

from exudyn_drive.errors import DriveInputError
from exudyn_drive.studies import cli_entry, options
from exudyn_drive.studies.cases import SweepConfig
from exudyn_drive.studies.loadmap import QUANTITIES, load_map, load_metrics
from exudyn_drive.studies.store import read_csv


@pytest.fixture(scope="module")
def lmap(tmp_path_factory):
    out = tmp_path_factory.mktemp("load_map")
    cfg = SweepConfig(kind="load", modes=80, t_end=0.05)
    rep, paths = load_map([120.0, 200.0], [0.004, 0.02], phases=("continuous", 0.0), out=out, config=cfg,
                          workers=1, progress=False, log=None)
    return out, rep, paths


def test_load_map_files(lmap):
    out, rep, paths = lmap
    assert rep.complete and len(rep.rows) == 8
    names = {p.name for p in paths}
    assert {"load_map.csv", "worst_cases.csv"} <= names
    for name, *_ in QUANTITIES:
        assert f"load_map_{name}.png" in names
    assert "load_map_first_mesh_opening.png" in names and "load_map_impacts.png" in names


def test_worst_cases_pick_the_extremes(lmap):
    out, rep, _ = lmap
    worst = read_csv(out / "worst_cases.csv")
    every = [w for w in worst if w["scope [-]"] == "all points"]
    for name, unit, *_ in QUANTITIES:
        key = f"{name}_peak [{unit}]"
        w = next(w for w in every if w["quantity [-]"] == key)
        best = max(rep.rows, key=lambda r: r[key])
        assert w["worst [unit of quantity]"] == pytest.approx(best[key], rel=1e-11)
        assert (w["speed [km/h]"], w["s0 [-]"]) == (best["speed [km/h]"], best["s0 [-]"])
    w = next(w for w in every if w["quantity [-]"] == "first_mesh_opening [s]")
    assert w["worst [unit of quantity]"] == pytest.approx(min(r["first_mesh_opening [s]"] for r in rep.rows))


def test_metrics_match_the_run(params):
    from exudyn_drive.drive import DriveModel
    from exudyn_drive.reference.run import run_matrix

    res = run_matrix(DriveModel.build(params), modes=80, t_end=0.05)
    spec = {"speed_kmh": 200.0, "s0": 0.005, "phase": None}
    row = load_metrics(res, spec)
    F = res.signal("gear_mesh_force").values
    assert row["gear_mesh_force_peak [N]"] == pytest.approx(np.abs(F).max())
    ev = res.event_summary()
    assert row["first_mesh_opening [s]"] == ev["first_mesh_opening_s"]
    assert row["mesh_contact_losses [-]"] == ev["mesh_contact_losses"]
    # every closing of the gap is an impact; the mesh starts in contact, so closings <= openings
    assert row["mesh_contact_losses [-]"] - 1 <= row["impacts [-]"] <= row["mesh_contact_losses [-]"] + \
        row["back_flank_contacts [-]"]


def _parse(argv):
    ap = argparse.ArgumentParser()
    cli_entry.add_commands(ap.add_subparsers(dest="command", required=True))
    return ap.parse_args(argv)


def test_cli_sweep_end_to_end(tmp_path, capsys):
    args = _parse(["sweep", "--speed-kmh", "200", "--s0", "0.004", "0.006", "--t-end", "0.02", "--out",
                   str(tmp_path / "sw"), "--no-progress"])
    assert args.func(args) == 0
    text = capsys.readouterr().out
    assert "wrote 2 new case files" in text and "results.csv" in text
    assert len(read_csv(tmp_path / "sw" / "results.csv")) == 2
    assert args.func(args) == 0  # resumed: nothing to compute
    assert "wrote 0 new case files" in capsys.readouterr().out


@pytest.mark.parametrize("argv, option", [
    (["sweep", "--speed-kmh", "200", "--s0", "0.7"], "--s0"),
    (["sweep", "--speed-kmh", "-5", "--s0", "0.005"], "--speed-kmh"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--workers", "0"], "--workers"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--cluster", "mpi"], "--cluster"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--t-end", "0"], "--t-end"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--modes", "500"], "--modes"),
    (["load-map", "--s0-range", "0.05", "0.01", "5"], "--s0-range"),
    (["stability-map", "--s0", "0.01", "--s0-range", "0.01", "0.02", "3"], "--s0"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--h", "1e-6"], "--h = 1e-06: the exact propagator has no"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--solver", "implicit", "--h", "1e-3"],
     "--h = 0.001: expected a time step in s, positive and at most the output interval"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--engine", "exudyn", "--solver", "implicit"],
     "--solver = implicit: only the matrix engine has it"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--engine", "exudyn", "--modes", "80"], "--modes = 80"),
    (["sweep", "--speed-kmh", "200", "--s0", "0.005", "--rate", "0"], "--rate = 0"),
])
def test_cli_bad_options_name_the_option(tmp_path, argv, option):
    args = _parse(argv + ["--out", str(tmp_path / "o"), "--no-progress"])
    with pytest.raises(DriveInputError, match=option):
        args.func(args)
    assert not (tmp_path / "o").exists()  # refused before any file


def test_cli_refuses_a_foreign_folder_unless_overwrite(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    argv = ["sweep", "--speed-kmh", "200", "--s0", "0.005", "--t-end", "0.01", "--out", str(tmp_path), "--no-progress"]
    args = _parse(argv)
    with pytest.raises(DriveInputError, match="--out"):
        args.func(args)
    args = _parse(argv + ["--overwrite"])
    assert args.func(args) == 0 and len(read_csv(tmp_path / "results.csv")) == 1


def test_exudyn_engine_through_the_sweep(tmp_path):
    """--engine exudyn: the same row as the matrix engine's full model (short run)."""
    rows = {}
    for engine in ("exudyn", "matrix"):
        args = _parse(["sweep", "--engine", engine, "--modes", "full", "--speed-kmh", "200", "--s0", "0.005",
                       "--t-end", "0.01", "--out", str(tmp_path / engine), "--no-progress"])
        assert args.func(args) == 0
        rows[engine] = read_csv(tmp_path / engine / "results.csv")[0]
    ex, mx = rows["exudyn"], rows["matrix"]
    assert ex["engine [-]"] == "exudyn" and ex["modes [-]"] is None
    assert ex["gear_mesh_force_peak [N]"] == pytest.approx(mx["gear_mesh_force_peak [N]"], rel=1e-3)
    assert ex["first_mesh_opening [s]"] == pytest.approx(mx["first_mesh_opening [s]"], abs=1e-6)


def test_phase_and_modes_parsing():
    assert options.phase_arg("continuous") == "continuous"
    assert options.phase_arg("data") is None
    assert options.phase_arg("0.5") == 0.5
    with pytest.raises(argparse.ArgumentTypeError):
        options.phase_arg("soon")
    assert options.modes_arg("full") == "full" and options.modes_arg("187") == 187  # all modes, a modal basis
    assert options.modes_arg("40") == 40
    with pytest.raises(argparse.ArgumentTypeError):
        options.modes_arg("many")
