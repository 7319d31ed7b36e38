"""The workbench on the command line: Exudyn's own files beside sensors.csv, animate, view, their errors."""
import json
import re
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("exudyn")

from exudyn_drive.cli import main  # noqa: E402
from exudyn_drive.workbench import SOLUTION_FILE, run_model, solution_rows  # noqa: E402


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "exudyn_drive.cli", *map(str, args)], capture_output=True, text=True)


def test_run_keeps_exudyns_sensor_files_and_solution_file_beside_sensors_csv(tmp_path):
    out = tmp_path / "run"
    params = tmp_path / "mine.toml"  # the user's parameter file: copied into the run folder, kept where it is
    params.write_text('[model]\ngyroscopic = true\n')
    assert main(["run", "--t-end", "0.005", "--no-figures", "--exudyn-sensors", "--solution-file", "--stator",
                 "linear", "--set", "timeIntegration.newton.relativeTolerance=1e-9", "--params", str(params),
                 "--out", str(out)]) == 0
    assert params.read_text() == '[model]\ngyroscopic = true\n'
    assert (out / "manifest.json").exists() and "exudyn_sensors/bearing_B2_force.txt" in (out / "manifest.json").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["exudyn_build"]["stator"] == "linear" and summary["samples"] == 51
    # Exudyn's own sensor file: '#' header lines, then time and the bearing element's generalized forces
    rows = np.loadtxt(out / "exudyn_sensors" / "bearing_B2_force.txt", comments="#", delimiter=",")
    assert rows.shape == (51, 13)
    np.testing.assert_allclose(rows[:, 0], np.arange(51) * 1e-4, atol=1e-12)
    # the solution file holds the same samples; the run folder rebuilds the same model for the viewer
    sol = solution_rows(out)
    assert sol.shape[0] == 51
    model, build = run_model(out)
    assert model.s0 == summary["operating_point"]["s0"] and build["mesh_law"] == "symbolic"
    assert not list(out.rglob(".tmp-*"))


def test_animate_writes_non_blank_frames_and_a_gif_without_a_screen(tmp_path):
    from PIL import Image

    from exudyn_drive.multibody.render import colour_fractions, is_blank

    out = tmp_path / "anim"
    assert main(["animate", "--t-end", "0.004", "--frames", "3", "--out", str(out)]) == 0
    frames = sorted(out.glob("frame*.png"))
    assert len(frames) == 3
    for f in frames:
        assert not is_blank(f)
        shares = colour_fractions(f)
        assert shares["wheels"] > 0.01 and shares["packet"] > 0.001 and shares["gears"] > 0.001, shares  # the drive's colours are there
    gif = Image.open(out / "short_circuit.gif")
    assert gif.n_frames == 3


@pytest.mark.parametrize("args, message", [
    (["animate", "--frames", "0"], "option --frames = 0"),
    (["animate", "--scale", "-1"], "option --scale = -1"),
    (["animate", "--mode", "999"], "option --mode = 999"),
    (["run", "--set", "timeIntegration.newton.relativeTolerence=1e-8"], "did you mean 'timeIntegration.newton.relativeTolerance'"),
    (["run", "--set", "nonsense"], "expected FIELD=VALUE"),
    # Exudyn checks this range only when the solve starts (was a traceback; found by a fuzzing review)
    (["run", "--t-end", "0.002", "--set", "parallel.numberOfThreads=100000"],
     "Exudyn refused them: simulationSettings.numberOfThreads is out of range(1..1024)"),
    (["run", "--engine", "matrix", "--solution-file"], "option --solution-file"),
])
def test_bad_workbench_input_is_one_line_and_writes_nothing(tmp_path, args, message):
    out = tmp_path / "nothing"
    r = _cli(*args, "--out", out)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_view_needs_a_solution_file(tmp_path):
    assert main(["run", "--t-end", "0.001", "--no-figures", "--out", str(tmp_path / "r")]) == 0
    r = _cli("view", tmp_path / "r")
    assert r.returncode == 2 and SOLUTION_FILE in r.stderr and "--solution-file" in r.stderr
    r = _cli("view", tmp_path / "missing")
    assert r.returncode == 2 and ("summary.json" in r.stderr or SOLUTION_FILE in r.stderr), r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_view_refuses_a_solution_file_it_cannot_show(tmp_path, capsys):
    """Guards against (found by a fuzzing review): a garbage or empty solution file was a ValueError traceback;
    a Craig-Bampton run's file in a full-model folder Exudyn's 'incompatible size of vectors'; a summary.json
    without the operating point a KeyError; --scale -5 a message without the option's name."""
    import shutil

    from exudyn_drive.api import paper_case, simulate

    run = tmp_path / "r"
    assert main(["run", "--t-end", "0.001", "--no-figures", "--solution-file", "--out", str(run)]) == 0
    assert solution_rows(run).shape == (11, 190)  # time, 188 coordinates, one data coordinate
    good = (run / SOLUTION_FILE).read_bytes()
    simulate(paper_case(), "exudyn", t_end=0.001, bodies="craig_bampton", cb_modes=8,
             solution_file=tmp_path / "cb.sol")
    cases = [(b"hello world\n" * 10, "cannot be read (ValueError: ERROR in LoadSolution: file header corrupted)"),
             (b"", "cannot be read"), ((tmp_path / "cb.sol").read_bytes(), "has 128 coordinates, the run's model 188")]
    for content, message in cases:
        (run / SOLUTION_FILE).write_bytes(content)
        capsys.readouterr()
        assert main(["view", str(run)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err
    (run / SOLUTION_FILE).write_bytes(good)
    assert main(["view", str(run), "--scale", "-5"]) == 2
    assert "option --scale = -5: expected a positive" in capsys.readouterr().err
    summary = json.loads((run / "summary.json").read_text())
    del summary["operating_point"]
    shutil.copy(run / "summary.json", tmp_path / "summary.bak")
    (run / "summary.json").write_text(json.dumps(summary))
    assert main(["view", str(run)]) == 2
    assert "summary.json lacks the run's operating point" in capsys.readouterr().err


def test_animate_refuses_bad_options_by_name_and_leaves_no_folder(model, tmp_path):
    """Guards against (found by a fuzzing review): fps='x', scale='2', size='big', an unknown keyword were
    TypeError/ValueError; mode=True was taken as mode 1; more frames than samples rendered fewer without a
    word; a failure after the folder was made left it empty."""
    from exudyn_drive.errors import DriveInputError
    from exudyn_drive.workbench import animate_mode, animate_run

    out = tmp_path / "a"
    for kw, message in (({"fps": "x"}, "option --fps = 'x'"), ({"scale": "2"}, "option --scale = '2'"),
                        ({"size": "big"}, "size = 'big': expected (width, height)"),
                        ({"frob": 1}, "option 'frob' for engine 'exudyn'"),
                        ({"frames": 500}, "option --frames = 500: the run has 21 samples"),
                        ({"t_end": -1.0}, "t_end = -1"), ({"h": -1.0}, "h = -1")):
        with pytest.raises(DriveInputError, match=re.escape(message)):
            animate_run(model, out, **{"t_end": 0.002, "frames": 2, **kw})
        assert not out.exists()
    for mode in (True, "3"):
        with pytest.raises(DriveInputError, match=re.escape(f"option --mode = {mode!r}")):
            animate_mode(model, mode, out, frames=2)
        assert not out.exists()
