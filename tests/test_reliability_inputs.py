"""A catalogue of hostile input: every refusal is one line naming what was wrong, exit 2, nothing written.

Parameter files that are not TOML in every way a file can fail to be (binary, UTF-16, a folder, a
symbolic link loop, a device, a pipe, huge, nested too deeply), values that parse but mean nothing
(400-digit integers, lists as units, NaN, implausible magnitudes), options beyond the resource
bounds, and output paths that cannot be used.
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from exudyn_drive.cli import main

REPO = Path(__file__).resolve().parents[1]


def _file(tmp_path: Path, kind: str) -> Path:
    """A hostile parameter file of the given kind."""
    f = tmp_path / (f"{kind}.toml" if kind.isalnum() else "text.toml")
    if kind == "binary":
        f.write_bytes(b"\x7fELF\x02\x01\x01\x00" + bytes(range(256)))
    elif kind == "utf16":
        f.write_bytes("[gear]\nk_G = 2e9\n".encode("utf-16"))
    elif kind == "folder":
        f.mkdir()
    elif kind == "loop":
        (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
        (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
        f = tmp_path / "a.toml"
    elif kind == "dangling":
        f.symlink_to(tmp_path / "nowhere.toml")
    elif kind == "fifo":
        os.mkfifo(f)  # opening it would block for ever
    elif kind == "huge":
        f.write_text("# padding\n" * 200_000)
    elif kind == "nul":
        f.write_text("[gear]\nk_G = 2e9\x00\n")
    elif kind == "nested":
        f.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    elif kind == "digits5000":
        f.write_text("[gear]\nk_G = 1" + "0" * 5000 + "\n")
    else:
        f.write_text(kind)
    return f


FILES = [  # (kind or file text, what the one line says)
    ("binary", "not UTF-8 text"),
    ("utf16", "UTF-16 text, expected UTF-8"),
    ("folder", "is a folder, expected a TOML file"),
    ("loop", "a symbolic link loop"),
    ("dangling", "not found"),
    ("fifo", "not a regular file"),
    ("huge", "bytes, expected a TOML file below 1048576 bytes"),
    ("nul", "contains NUL characters"),
    ("nested", "not valid TOML (nested too deeply)"),
    ("digits5000", "not valid TOML (Exceeds the limit (4300 digits)"),
    ("[gear]\nk_G = 1" + "0" * 400 + "\n", "key 'gear.k_G' = (an integer of about 401 digits): expected a finite number"),
    ('[gear]\nk_G = { value = 2e9, unit = ["N/m"] }\n', "key 'gear.k_G': unit = ['N/m'], expected a string"),
    ('[gear]\nk_G = { value = 2e9, unit = 5 }\n', "key 'gear.k_G': unit = 5, expected a string"),
    ('[gear]\nk_G = { value = 2e9, label = 3 }\n', "key 'gear.k_G': label = 3, expected a string"),
    ('[gear]\nk_G = { value = 2e9, unit = "furlong" }\n', "key 'gear.k_G' = 2e+09 furlong: unknown unit 'furlong'"),
    ("[gear]\nk_G = nan\n", "key 'gear.k_G' = nan: expected a finite number in N/m"),
    ("[gear]\nk_G = -inf\n", "key 'gear.k_G' = -inf: expected a finite number in N/m"),
    ('[gear]\nk_G = "2e9"\n', "key 'gear.k_G' = '2e9': expected a finite number"),
    ("[gear]\nk_G = true\n", "key 'gear.k_G' = True: expected a finite number"),
    ("[gear]\nk_G = 1979-05-27\n", "key 'gear.k_G' = datetime.date(1979, 5, 27): expected a finite number"),
    ("[gear]\nk_G = [1, 2]\n", "key 'gear.k_G' = [1, 2]: expected a finite number"),
    ("[gear]\nk_G = 1e300\n", "key 'gear.k_G' = 1e+300 N/m: implausible, more than 1e+06 times above"),
    ("[stator]\nm_S = 1e-300\n", "key 'stator.m_S' = 1e-300 kg: implausible, more than 1e+06 times below"),
    ("[rotor]\nnode_x = [0, 1e300]\n", "key 'rotor.node_x': expected 16 numbers, got 2"),
    ("[rotor]\nnode_x = [0, 0.06, 0.12, 0.22, 0.32, 0.42, 0.5, 0.58, 0.66, 0.74, 0.82, 0.9, 0.97, 1.04, 1.11, 1e300]\n",
     "key 'rotor.node_x' = 1e+300 m: implausible, more than 1e+06 times the largest coordinate"),
    ("[layout]\nsilent_block_B = [-0.35, -1e12, 0.1]\n", "key 'layout.silent_block_B' = -1e+12 m: implausible"),
    ("gear = 5\n", "key 'gear': expected a table of parameters, got 5"),
    ('[gear]\n"k\\nG\\u001b[31m" = 1\n', "key 'gear.k\\nG\\x1b[31m': unknown parameter"),
    ("[gear\n", "not valid TOML"),
]


@pytest.mark.parametrize("kind, message", FILES, ids=[k[:24] for k, _ in FILES])
def test_a_hostile_parameter_file_is_one_line_naming_the_problem(tmp_path, capsys, kind, message):
    """One line, not a traceback, for a binary or UTF-16 file, a folder, a symbolic link loop, a list as
    unit, a 400-digit integer and more of the same kind."""
    f = _file(tmp_path, kind)
    for command in (["params"], ["modes", "--count", "1"]):
        assert main(command + ["--params", str(f)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("exudyn-drive: error: ") and message in err[0], err
        assert len(err[0]) < 400


def test_a_utf8_file_with_a_byte_order_mark_is_read(tmp_path, capsys):
    f = tmp_path / "bom.toml"
    f.write_bytes("\ufeff[gear]\nk_G = 2.4e9\n".encode("utf-8"))
    assert main(["params", "--params", str(f)]) == 0
    assert "gear.k_G" in capsys.readouterr().out


def test_a_hostile_file_gives_no_traceback_in_a_real_process(tmp_path):
    r = subprocess.run([sys.executable, "-m", "exudyn_drive.cli", "params", "--params", str(_file(tmp_path, "binary"))],
                       capture_output=True, text=True, cwd=REPO)
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


OPTIONS = [  # run options beyond the resource bounds, each named with its limit
    (["--engine", "matrix", "--t-end", "999"], "options --t-end = 999 and --rate = 10000: about "),
    (["--engine", "matrix", "--t-end", "100", "--rate", "2e5"], "option --rate = 200000: expected a positive output "
                                                                  "rate in 1/s with at most 1e+07 samples"),
    (["--engine", "matrix", "--solver", "implicit", "--t-end", "100", "--rate", "100", "--h", "1e-8"],
     "option --h = 1e-08: 1e+10 integration steps in t_end = 100 s, the limit is 1e+07 steps"),
    (["--h", "1e-10", "--rate", "1e6", "--t-end", "1e-4"], "option --h = 1e-10: below the smallest time step, the limit is 1e-09 s"),
    (["--t-end", "nan"], "option --t-end = nan: expected a positive duration"),
    (["--rate", "inf"], "option --rate = inf: expected a positive output rate"),
    # a negative number in exponent form is the option's value (argparse took it for an option)
    (["--engine", "matrix", "--solver", "implicit", "--h", "-1e-5"], "option --h = -1e-05: expected a time step"),
    (["--t-end", "-inf"], "option --t-end = -inf: expected a positive duration"),
    # a step that does not divide the output interval: the samples drifted off the grid by up to a step, and
    # validate compared them sample by sample and reported a false FAIL (found by a fuzzing review)
    (["--t-end", "0.002", "--h", "3e-6"], "option --h = 3e-06 s: expected a step that divides output_step = 0.0001 s"),
    (["--engine", "matrix", "--solver", "implicit", "--h", "7e-5"], "option --h = 7e-05 s: expected a step that divides"),
]


@pytest.mark.parametrize("options, message", OPTIONS, ids=[" ".join(o) for o, _ in OPTIONS])
def test_run_refuses_work_beyond_the_resource_bounds_before_allocating(tmp_path, capsys, monkeypatch, options,
                                                                       message):
    """Guards against: --t-end 999 asked for 28 GiB and died with MemoryError."""
    monkeypatch.setenv("EXUDYN_DRIVE_MEMORY_LIMIT", "2G")  # the same limit on every machine
    assert main(["run", *options, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and ("limit" in err[0] or "expected" in err[0]), err
    assert not (tmp_path / "o").exists()


def test_the_memory_limit_follows_the_machine_and_can_be_set(monkeypatch):
    from exudyn_drive.studies.limits import memory_limit

    monkeypatch.delenv("EXUDYN_DRIVE_MEMORY_LIMIT", raising=False)
    limit, source = memory_limit()
    assert limit > 0 and ("available" in source or "fixed" in source)
    monkeypatch.setenv("EXUDYN_DRIVE_MEMORY_LIMIT", "1.5G")
    assert memory_limit() == (1.5 * 2**30, "EXUDYN_DRIVE_MEMORY_LIMIT")


@pytest.mark.parametrize("other, message", [
    (["condensation", "--horizons", "999"], "options --t-end = 999 and --rate = 10000: about"),
    (["condensation", "--horizons", "5e-5"], "option --horizons: 5e-05 s, shorter than the output interval"),
    (["modes", "--count", "-5"], "option --count = -5: expected a positive number of modes"),
    (["bench", "--repeats", "1000000"], "option --repeats = 1000000: expected a positive number of repeats, at most 100"),
    (["validate", "--t-end", "900"], "option --h (default 1e-05 s): 9e+07 integration steps in t_end = 900 s, the "
                                     "limit is 1e+07 steps"),
    (["validate", "--t-end", "900", "--rate", "1000", "--h", "1e-3"], "options --t-end = 900 and --rate = 1000: about"),
])
def test_every_command_has_its_bounds(tmp_path, capsys, monkeypatch, other, message):
    monkeypatch.setenv("EXUDYN_DRIVE_MEMORY_LIMIT", "2G")
    argv = other + (["--out", str(tmp_path / "o")] if other[0] not in ("bench", "modes") else [])
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err



@pytest.mark.parametrize("command", [["bench", "--quick"], ["campbell", "--speed-kmh", "50", "100", "2", "--no-figures"]])
@pytest.mark.parametrize("where, message", [("folder", "is a folder, expected a file name"),
                                            ("missing/x.json", "does not exist")])
def test_a_json_file_that_cannot_be_written_is_refused_before_the_work(tmp_path, capsys, command, where, message):
    """Guards against: "[Errno 21] Is a directory" without the option's name, after 40 s of benchmarking or
    with the Campbell CSVs already written (found by a fuzzing review)."""
    (tmp_path / "folder").mkdir()
    out = ["--out", str(tmp_path / "o")] if command[0] != "bench" else []
    assert main(command + ["--json", str(tmp_path / where)] + out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "option --json" in err[0] and message in err[0], err
    assert not (tmp_path / "o").exists()


def test_an_empty_out_is_refused_not_taken_for_the_current_folder(tmp_path):
    """Guards against: --out "" silently meant the current folder."""
    r = subprocess.run([sys.executable, "-m", "exudyn_drive.cli", "run", "--engine", "matrix", "--t-end", "0.001",
                        "--out", ""], capture_output=True, text=True, cwd=tmp_path,
                       env={**os.environ, "PYTHONPATH": str(REPO)})
    assert r.returncode == 2 and "argument --out: '': expected a folder name" in r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("make, message", [
    (lambda p: (p / "file").write_text("x") and p / "file" / "sub", "cannot create it (Not a directory)"),
    (lambda p: (p / "l1").symlink_to(p / "l2") or (p / "l2").symlink_to(p / "l1") or p / "l1",
     "cannot create it (File exists)"),
    (lambda p: Path("/proc/exudyn-drive-test/out"), "cannot create it"),
])
def test_an_output_path_that_cannot_be_used_is_one_line(tmp_path, capsys, make, message):
    """Any OSError about the output folder is one line, exit 2."""
    out = make(tmp_path)
    assert main(["run", "--engine", "matrix", "--t-end", "0.001", "--no-figures", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_any_oserror_of_a_command_is_one_line_with_the_file_named(monkeypatch, capsys):
    """An OSError nobody turned into an input error still ends in one line and status 2."""
    import exudyn_drive.cli as cli

    def io_failure(args):
        raise PermissionError(13, "Permission denied", "/some/file.csv")

    monkeypatch.setattr(cli, "cmd_params", io_failure)
    assert cli.main(["params"]) == 2
    assert capsys.readouterr().err.strip() == "exudyn-drive: error: /some/file.csv: Permission denied"


# ---- the Python API: every refusal a DriveInputError naming the argument (found by a fuzzing review: these were
# ValueError, TypeError, ZeroDivisionError or AttributeError from deep inside, or were run silently) ----

API_RUNS = [
    ({"output_step": 0}, "output_step = 0: expected a positive time in s"),
    ({"output_step": float("nan")}, "output_step = nan: expected a positive time"),
    ({"t_end": "0.1"}, "t_end = '0.1': expected a positive time"),
    ({"t_end": None}, "t_end = None: expected a positive time"),
    ({"solver": "implicit", "h": 0}, "h = 0: expected a positive time"),
    ({"modes": 1.5}, "modes = 1.5: expected an integer number of master modes from 1 to 187"),
    ({"modes": "full"}, "modes = 'full': expected an integer"),
    ({"modes": True}, "modes = True: expected an integer"),  # was one master mode
    ({"modes": 188}, "modes = 188: expected an integer"),  # was the full model, silently
    ({"h": 1e-5}, "h = 1e-05: the exact propagator has no integration step"),  # was ignored
    ({"solver": "implicit", "h": 1e-3}, "h = 0.001 s: expected a time step at most output_step = 0.0001 s"),
    ({"solver": "implicit", "h": 3e-6}, "h = 3e-06 s: expected a step that divides output_step = 0.0001 s"),
    ({"event_step": 1e-5}, "event_step = 1e-05: expected a time in s of at least output_step = 0.0001 s"),
    ({"event_step": "1e-3"}, "event_step = '1e-3': expected a time in s of at least output_step"),
    ({"event_step": float("inf")}, "event_step = inf: expected a time in s"),
    ({"solver": "implicit", "event_step": 1e-3}, "event_step = 0.001: only the exact solver has an event grid"),
    ({"event_step": True}, "event_step = True: expected a time in s"),
]


def test_an_event_step_equal_to_the_output_step_up_to_rounding_is_taken(model):
    """1/30000 written out to 15 digits is 2e-15 below the output step: accepted by the argument check, it was a
    ValueError from the propagator (found by a review)."""
    import exudyn_drive as ed

    r = ed.simulate(model, "matrix", t_end=0.001, output_step=1 / 30000, modes=20, event_step=3.33333333333333e-05)
    assert r.complete and r.info["event_grid_stride"] == 1


@pytest.mark.parametrize("kwargs, message", API_RUNS, ids=[repr(k) for k, _ in API_RUNS])
def test_simulate_refuses_a_bad_argument_by_name(model, kwargs, message):
    import exudyn_drive as ed
    from exudyn_drive.errors import DriveInputError

    with pytest.raises(DriveInputError, match="^" + re.escape(message)):
        ed.simulate(model, "matrix", **kwargs)


@pytest.mark.parametrize("kwargs, message", [
    ({"phase": "foo"}, "phase = 'foo': expected the fault's phase"),
    ({"phase": float("nan")}, "phase = nan: expected"),  # was accepted; the run then stopped 'state not finite'
    ({"frob": 1}, "paper_case: unknown argument 'frob'"),
    ({"speed": [55]}, "speed = [55]: expected a number in m/s"),
    ({"params": 5}, "params = int: expected DriveParameters"),
])
def test_paper_case_refuses_a_bad_argument_by_name(kwargs, message):
    import exudyn_drive as ed
    from exudyn_drive.errors import DriveInputError

    with pytest.raises(DriveInputError, match=re.escape(message)):
        ed.paper_case(**kwargs)


def test_paper_case_takes_a_parameter_file(tmp_path):
    import exudyn_drive as ed

    f = tmp_path / "p.toml"
    f.write_text("[operating_point]\ns0 = 0.004\n")
    assert ed.paper_case(str(f)).s0 == 0.004 and ed.paper_case(f).s0 == 0.004


@pytest.mark.parametrize("args, kwargs, message", [
    ((), {"overrides": [1]}, "overrides = [1]: expected a dict of sections"),
    ((), {"overrides": {1: 2}}, "overrides = {1: 2}: expected a dict of sections"),
    ((123,), {}, "parameter file 123: expected a path"),
    ((), {"overrides": {"gear": {"k_G": {"value": 1e305, "unit": "MN/m"}}}},
     "key 'gear.k_G' = 1e+305 MN/m: is beyond the floating-point range in N/m"),  # was reported as 'inf N/m'
    ((), {"overrides": {"short_circuit": {"phase": {"value": 1, "unit": "m"}}}},
     "unit 'm' is a length, expected an angle such as 'rad'"),
])
def test_load_parameters_refuses_a_bad_argument_in_one_line(args, kwargs, message):
    from exudyn_drive.parameters import ParameterError, load_parameters

    with pytest.raises(ParameterError) as e:
        load_parameters(*args, **kwargs)
    assert message in str(e.value) and len(str(e.value).splitlines()) == 1, str(e.value)


def test_load_parameters_takes_numpy_numbers_and_tuples():
    import numpy as np

    from exudyn_drive.parameters import load_parameters

    p = load_parameters(overrides={"gear": {"k_G": np.int64(2_000_000_000)}})
    assert p.gear.k_G == 2e9


def test_a_folder_in_the_way_of_a_result_file_is_named(tmp_path, capsys):
    """Guards against: 'cannot move the new files into place (Is a directory)' without the name in the way."""
    out = tmp_path / "o"
    (out / "sensors.csv").mkdir(parents=True)
    assert main(["run", "--engine", "matrix", "--t-end", "0.002", "--no-figures", "--overwrite", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot put 'sensors.csv' in place" in err[0], err
    assert sorted(p.name for p in out.iterdir()) == ["sensors.csv"] and (out / "sensors.csv").is_dir()


@pytest.mark.parametrize("text, message", [
    ('gear = "' + "x" * 500_000 + '"\n', "key 'gear': expected a table of parameters"),
    ("[gear]\n" + "k" * 300_000 + " = 5\n", "unknown parameter"),
    ('[gear]\nk_G = { value = 2e9, unit = "' + "u" * 300_000 + '" }\n', "key 'gear.k_G'"),
    ("[gear]\nk_G = { value = 2e9, label = 5 }\n", "label = 5, expected a string (e.g. label = 'E')"),
])
def test_a_parameter_error_is_one_bounded_line(tmp_path, capsys, text, message):
    """Guards against: a 500 kB 'one-line' error echoing a huge value, key or unit; a label's example given as
    a unit (found by a fuzzing review)."""
    f = tmp_path / "p.toml"
    f.write_text(text)
    assert main(["params", "--params", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and len(err[0]) < 500, err[0][:300]


def test_result_write_refuses_no_folder_and_an_empty_name(model, tmp_path, monkeypatch):
    """Guards against: write(None) was a TypeError, write("") wrote into the current folder."""
    from exudyn_drive.api import simulate
    from exudyn_drive.files import OutputError

    r = simulate(model, "matrix", t_end=0.002)
    monkeypatch.chdir(tmp_path)
    for bad in (None, "", "  ", 5):
        with pytest.raises(OutputError, match="output folder .*: expected a folder name"):
            r.write(bad, figures=False)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kwargs, message", [
    ({"q0": [0.0] * 5}, "q0: expected 187 finite numbers (the paper coordinates), got shape (5,)"),
    ({"q0": "x"}, "q0: expected 187 numbers (the paper coordinates), got str"),
    ({"exudyn_sensor_dir": "FILE"}, "expected a folder for Exudyn's sensor files"),
    ({"t_end": "x"}, "t_end = 'x': expected a positive time in s"),
    ({"spectral_radius": 1.5}, "spectral_radius = 1.5: expected the generalized-alpha spectral radius"),
    ({"graphics": "big"}, "graphics = 'big': expected True, False or a positive deformation scale"),
    ({"graphics": None}, "graphics = None: expected True, False"),
    ({"solution_file": ""}, "solution_file = '': expected a file name"),  # wrote './.sol'
    ({"solution_file": "FOLDER"}, "is a folder, expected a file name"),  # wrote '<folder>.sol' beside it
])
def test_the_exudyn_engine_refuses_a_bad_argument_by_name(model, tmp_path, kwargs, message):
    """Guards against: a numpy broadcast error, Exudyn's ExudynValueError or a TypeError from inside the build
    or the solve (found by a fuzzing review)."""
    from exudyn_drive.api import simulate
    from exudyn_drive.errors import DriveInputError

    if kwargs.get("exudyn_sensor_dir") == "FILE":
        (tmp_path / "f").write_text("")
        kwargs = {"exudyn_sensor_dir": tmp_path / "f"}
    if kwargs.get("solution_file") == "FOLDER":
        kwargs = {"solution_file": tmp_path}
    with pytest.raises(DriveInputError, match=re.escape(message)):
        simulate(model, "exudyn", **{"t_end": 0.001, **kwargs})


def test_the_default_step_divides_any_output_interval(tmp_path):
    """--rate 3000 with the default step: h = 1/3000 / 34 (below 1e-5 s), the samples on the output grid
    (they drifted by up to a step when h = 1e-5 s did not divide the interval)."""
    import csv

    from exudyn_drive.studies.cases import integration_step

    assert integration_step(None, 1e-4) == 1e-5 and integration_step(None, 5e-6) == 5e-6
    assert integration_step(None, 1 / 3000) == pytest.approx(1 / 3000 / 34, rel=1e-15)
    assert main(["run", "--t-end", "0.002", "--rate", "3000", "--no-figures", "--out", str(tmp_path / "o")]) == 0
    t = [float(r[0]) for r in list(csv.reader(open(tmp_path / "o" / "sensors.csv")))[1:]]
    assert len(t) == 7 and max(abs(x - k / 3000) for k, x in enumerate(t)) < 1e-12


@pytest.mark.parametrize("labels, message", [
    (["v=1", "v 1"], "series labels 'v=1' and 'v 1': both would be written into the folder 'v_1'"),
    (["///"], "series label '///': expected letters or digits"),
    ([".."], "series label '..': expected letters or digits (its folder would be '..')"),
])
def test_series_labels_that_would_share_or_leave_the_folder_are_refused(model, tmp_path, labels, message):
    """Guards against: the second of two labels on one folder silently replaced the first; '..' wrote into the
    series folder's parent, '///' into the folder itself (found by a fuzzing review). Nothing is written."""
    from exudyn_drive.errors import DriveInputError
    from exudyn_drive.series import run_series

    with pytest.raises(DriveInputError, match=re.escape(message)):
        run_series([(lab, model) for lab in labels], tmp_path / "s", engine="matrix", t_end=0.001, progress=None)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("case", ["v1", ("v1",), ("v1", "model"), ["v1", None]])
def test_a_series_case_that_is_not_a_label_and_a_model_is_refused_first(model, tmp_path, case):
    """Guards against: a second case that was not (label, DriveModel) failed with AttributeError or ValueError
    after the first case had been simulated and written (found by a fuzzing review). Nothing is written."""
    from exudyn_drive.errors import DriveInputError
    from exudyn_drive.series import run_series

    with pytest.raises(DriveInputError, match=r"^series case 2 = .*: expected a \(label, DriveModel\) pair"):
        run_series([("v0", model), case], tmp_path / "s", engine="matrix", t_end=0.001, progress=None)
    assert list(tmp_path.iterdir()) == []


def test_a_comparison_figure_of_two_operating_points_says_which_is_which(model):
    """Guards against: plot(compare=<a run at another speed>) labelled both curves alike and titled the figure
    with the first run's operating point alone; compare='x' was an AttributeError (found by a fuzzing review)."""
    from exudyn_drive.api import paper_case, simulate
    from exudyn_drive.errors import DriveInputError
    from exudyn_drive.plots import _label, _points_differ, paper_figures

    a = simulate(model, "matrix", t_end=0.002)
    b = simulate(paper_case(speed=120 / 3.6), "matrix", t_end=0.002)
    assert _points_differ([a, b]) and not _points_differ([a, a])
    assert _label(b, True).endswith("s0 = 0.005, v = 120 km/h") and "km/h" not in _label(a)
    with pytest.raises(DriveInputError, match="compare = str: expected a RunResult"):
        paper_figures(a, Path("unused"), compare="x")


def test_a_peak_that_is_zero_at_every_point_is_drawn_at_zero(tmp_path):
    """Guards against: 0/0 (NaN and a RuntimeWarning) for a signal whose peaks are all zero (found by a review)."""
    import warnings

    from exudyn_drive.figures import peaks_figure

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # this call only: the division by zero warned
        assert peaks_figure([1.0, 2.0], {"zero": [0.0, 0.0], "b": [1.0, 2.0]}, "x [-]", "peaks",
                            tmp_path / "p.png").stat().st_size > 5000
