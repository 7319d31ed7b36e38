"""exudyn-drive run: the files it writes and how it refuses a bad output folder."""
import csv
import json
import os

import pytest

from exudyn_drive.cli import main


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "case"
    assert main(["run", "--engine", "matrix", "--t-end", "0.03", "--out", str(out)]) == 0
    return out


def test_run_writes_sensors_summary_and_figures(run_dir):
    with open(run_dir / "sensors.csv") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert header[0] == "time [s]"
    assert all(h.endswith("]") and " [" in h for h in header)
    assert {"gear_mesh_force [N]", "silent_block_B_dynamic_force [N]", "ring_17_packet_dynamic_torsion [rad]",
            "bearing_B2_dynamic_radial_force [N]", "creepage_28 [-]", "motor_torque [N m]", "mesh_regime [-]"} <= set(header)
    assert len(rows) == 1 + 301 and all(len(r) == len(header) for r in rows)
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["engine"] == "matrix" and s["mesh"] == "backlash"
    assert s["first_mesh_opening_s"] is not None and 0 < s["first_mesh_opening_s"] < 0.03
    assert s["mesh_contact_losses"] >= 1 and "back_flank_contacts" in s
    peak = s["peaks"]["gear_mesh_force [N]"]
    assert set(peak) == {"max", "min", "t_max", "t_min"}
    figs = sorted(p.name for p in (run_dir / "figures").iterdir())
    assert {"fig09_gear_mesh_force.png", "fig10_silent_block_B_force.png", "fig11_ring_17_packet_torsion.png",
            "fig12_bearing_B2_radial_force.png"} <= set(figs)
    assert not [p for p in run_dir.rglob(".*")]  # no temporary files left


def test_csv_reads_with_pandas_as_is(run_dir):
    pd = pytest.importorskip("pandas")
    df = pd.read_csv(run_dir / "sensors.csv")
    assert df.columns[0] == "time [s]" and df["time [s]"].iloc[-1] == pytest.approx(0.03)


def test_existing_folder_needs_overwrite(run_dir, capsys):
    assert main(["run", "--t-end", "0.001", "--out", str(run_dir)]) == 2
    err = capsys.readouterr().err
    assert "exists and is not empty; pass --overwrite" in err


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_unwritable_folder_is_named(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    assert main(["run", "--t-end", "0.001", "--out", str(ro / "x")]) == 2
    assert "not writable" in capsys.readouterr().err


def test_output_path_that_is_a_file_is_refused(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["run", "--t-end", "0.001", "--out", str(f)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err


@pytest.mark.parametrize("extra, stride", [([], 8), (["--event-step", "1e-5"], 1)])
def test_run_at_100_khz_searches_the_event_grid_or_every_output_step(tmp_path, extra, stride):
    """--rate 100000 on the matrix engine: mesh events looked for on every 8th output point by default,
    on every one with --event-step 1/rate; the summary's solver statistics say which."""
    out = tmp_path / "fine"
    assert main(["run", "--engine", "matrix", "--rate", "100000", "--t-end", "0.01", "--no-figures", *extra,
                 "--out", str(out)]) == 0
    stats = json.loads((out / "summary.json").read_text())["diagnostics"]["solver_statistics"]
    assert stats["event_grid_stride"] == stride and stats["event_grid_step"] == pytest.approx(stride * 1e-5)


def test_run_with_craig_bampton_bodies_writes_its_files(tmp_path):
    """The Exudyn engine's reduced bodies from the command line (default fixed-interface modes)."""
    out = tmp_path / "cb"
    assert main(["run", "--bodies", "craig_bampton", "--t-end", "0.002", "--no-figures", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["samples"] == 21


def test_run_with_ffrf_bodies_writes_the_same_files_with_the_absolute_spins(tmp_path):
    """The finite-rotation engine from the command line: the same CSV, summary and figures as the other engines,
    the spins absolute (about 314.6 and 89.3 rad/s at 200 km/h, v (1 + s0) / r times r_G / r_P for the rotor)."""
    out = tmp_path / "ffrf"
    assert main(["run", "--bodies", "ffrf", "--t-end", "0.001", "--out", str(out)]) == 0
    with open(out / "sensors.csv") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert {"gear_mesh_force [N]", "rotor_speed [rad/s]", "wheelset_speed [rad/s]"} <= set(header)
    assert len(rows) == 1 + 11
    rotor = [float(r[header.index("rotor_speed [rad/s]")]) for r in rows[1:]]
    wheel = [float(r[header.index("wheelset_speed [rad/s]")]) for r in rows[1:]]
    assert min(rotor) > 300.0 and max(rotor) < 330.0 and min(wheel) > 85.0 and max(wheel) < 95.0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["samples"] == 11
    assert "fig09_gear_mesh_force.png" in {p.name for p in (out / "figures").iterdir()}
