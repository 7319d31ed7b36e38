"""Bad options, divergence, interrupted runs: clear one-line answers and no half-written files."""
import json
import os
import signal
import subprocess
import sys
import time

import dataclasses

import numpy as np
import pytest
from reliability_helpers import sigint_default_in_child, wait_for

from exudyn_drive.cli import main
from exudyn_drive.drive.excitation import ShortCircuitTorque
from exudyn_drive.reference.exact import propagate_exact
from exudyn_drive.reference.system import PiecewiseLinearSystem

BAD_OPTIONS = [
    (["modes", "--s0", "0.7"], "option --s0 = 0.7: outside the adhesion characteristic, expected 0 < s0 <= 0.3"),
    (["modes", "--s0", "-0.01"], "option --s0 = -0.01: outside the adhesion characteristic"),
    (["modes", "--s0", "0"], "option --s0 = 0: outside the adhesion characteristic"),
    (["modes", "--speed-kmh", "400"], "option --speed-kmh = 400: outside the adhesion characteristic, expected 5 to 250 km/h"),
    (["modes", "--speed-kmh", "-5"], "option --speed-kmh = -5"),
    (["run", "--t-end", "-1"], "option --t-end = -1: expected a positive duration in s"),
    (["run", "--t-end", "0"], "option --t-end = 0: expected a positive duration"),
    (["run", "--rate", "0"], "option --rate = 0: expected a positive output rate"),
    (["run", "--rate", "1e9"], "option --rate = 1e+09: expected a positive output rate in 1/s with at most 1e+07 samples"),
    (["run", "--modes", "0"], "option --modes = 0: expected 1 <= M <= 187"),
    (["run", "--modes", "500"], "option --modes = 500: expected 1 <= M <= 187"),
    (["modes", "--params", "/nonexistent/drive.toml"], "parameter file '/nonexistent/drive.toml': not found"),
    (["run", "--engine", "matrix", "--creep", "nonlinear"], "option --creep = nonlinear: only the Exudyn engine has it"),
    (["run", "--engine", "matrix", "--bodies", "craig_bampton"], "option --bodies = craig_bampton: only the Exudyn engine"),
    (["run", "--engine", "exudyn", "--solver", "implicit"], "option --solver = implicit: only the matrix engine has it"),
    (["run", "--cb-modes", "-1"], "option --cb-modes = -1: expected a number of modes >= 0"),
    (["run", "--h", "1e-3"], "option --h = 0.001: expected a time step in s, positive and at most the output interval"),
    (["run", "--engine", "matrix", "--h", "1e-6"], "option --h = 1e-06: the exact propagator has no integration step"),
    (["run", "--event-step", "1e-3"], "option --event-step = 0.001: only the exact solver of the matrix engine"),
    (["run", "--engine", "matrix", "--solver", "implicit", "--event-step", "1e-3"],
     "option --event-step = 0.001: only the exact solver of the matrix engine"),
    (["run", "--engine", "matrix", "--event-step", "1e-5"],
     "option --event-step = 1e-05: expected a time in s of at least the output step 1/rate = 0.0001 s"),
    (["run", "--engine", "matrix", "--event-step", "nan"], "option --event-step = nan: expected a time in s"),
    (["run", "--cb-modes", "4"], "option --cb-modes = 4: only with --bodies craig_bampton"),
    (["run", "--engine", "exudyn", "--modes", "80"], "option --modes = 80: the condensed model runs on the matrix engine"),
    (["run", "--t-end", "0.001", "--rate", "100"], "option --rate = 100: expected at least one output interval"),
    (["validate", "--h", "1e-3"], "option --h = 0.001: expected a time step in s"),
    (["condensation", "--modes-list", "0", "80"], "option --modes-list: 0 master modes, expected 1 <= M <= 187"),
    (["bench", "--repeats", "0"], "option --repeats = 0: expected a positive number of repeats"),
]


@pytest.mark.parametrize("argv,message", BAD_OPTIONS, ids=[" ".join(a) for a, _ in BAD_OPTIONS])
def test_bad_option_gives_one_line_naming_it_and_exit_2(tmp_path, capsys, argv, message):
    if argv[0] in ("run", "validate", "condensation"):
        argv = argv + ["--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_input_error_never_prints_a_traceback_but_debug_does(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[gear]\nk_G = -1\n")
    r = subprocess.run([sys.executable, "-m", "exudyn_drive.cli", "modes", "--params", str(f)],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run([sys.executable, "-m", "exudyn_drive.cli", "--debug", "modes", "--params", str(f)],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "Traceback" in r.stderr and "gear.k_G" in r.stderr


def test_an_internal_value_error_is_not_disguised_as_a_user_error(monkeypatch):
    """Only the package's own input checks become one-line errors; a ValueError from inside numpy propagates."""
    import exudyn_drive.cli as cli

    def shape_bug(args):
        np.zeros(3).reshape(2, 2)

    monkeypatch.setattr(cli, "cmd_params", shape_bug)
    with pytest.raises(ValueError):
        cli.main(["params"])


def test_falling_branch_is_warned_about_not_refused(capsys):
    # the adhesion maximum at 200 km/h is at s = 0.0141 (test_creep.py); s0 = 0.05 lies beyond it
    assert main(["modes", "--s0", "0.05", "--count", "1"]) == 0
    assert "falling branch" in capsys.readouterr().err


def test_a_diverging_run_says_so_and_keeps_what_it_has(monkeypatch):
    # one DOF with strong negative damping: x grows like exp(500 t)
    tq = ShortCircuitTorque(M_steady=0.0, M0=0.0, Omega=1.0, decay=0.0, phase=0.0)
    s = PiecewiseLinearSystem(M=np.eye(1), B=np.array([[-1000.0]]), K=np.array([[1e4]]), c=np.ones(1), k_G=1e4,
                              b_G=0.0, u_G=1e-3, f_const=np.zeros(1), load_shape=np.zeros(1), torque=tq,
                              backlash=False, y0=np.array([1e-4]))
    tr = propagate_exact(s, t_end=1.0, h=1e-3)
    assert not tr.complete and tr.message.startswith("diverged")
    assert 10 < tr.t.size < 1001 and np.all(np.isfinite(tr.y))

    # at 5 ms output on an event grid of 2 output steps (10 ms, the default grid's bound raised to it): it stops at the first output point
    # beyond the limit (1 m; damping -1e5: 1.4e207 m after one step), or before the first non-finite one (damping
    # -1e6: growth by e^2500 per step), as the search on every output step does (found by a review: it stopped at
    # the next point of the event grid, 0.02 instead of 0.015 s)
    from exudyn_drive.reference import exact

    monkeypatch.setattr(exact, "DEFAULT_EVENT_STEP", 1e-2)  # the bound of the default grid, not met by this DOF
    for b, why in ((-1000.0, "diverged: mesh deformation |delta| = 2.9 m at t = 0.015 s"),
                   (-1e5, "diverged: mesh deformation |delta| = 1.4e+207 m at t = 0.005 s"),
                   (-1e6, "diverged: state not finite at t = 0.005 s")):
        sb = dataclasses.replace(s, B=np.array([[b]]))
        with np.errstate(over="ignore", invalid="ignore"):  # the step matrices themselves overflow at b = -1e6
            tr = propagate_exact(sb, t_end=1.0, h=5e-3)
            ref = propagate_exact(sb, t_end=1.0, h=5e-3, event_step=5e-3)
        assert (tr.info["event_grid_stride"], ref.info["event_grid_stride"]) == (2, 1)
        assert not tr.complete and tr.message.startswith(why) and tr.message == ref.message
        assert tr.t.size == ref.t.size and np.all(np.isfinite(tr.y))
        np.testing.assert_allclose(tr.y, ref.y, rtol=1e-12)
    d = np.abs(s.c @ propagate_exact(s, t_end=1.0, h=5e-3).y)
    assert d[-1] > 1.0 >= d[:-1].max()


@pytest.mark.parametrize("damping, u_G, h", [(-20.0, 1e-3, 1e-3), (-40.0, 1e-3, 5e-4), (-80.0, 3e-3, 1e-3)])
def test_a_diverging_backlash_chain_stops_where_the_search_on_every_output_step_stops(monkeypatch, damping, u_G, h):
    """A mass on the mesh spring (200 rad/s, negative damping: the oscillation grows through contact and gap) with a
    stiff second mass (1e5 rad/s), searched every 8 or 16 output steps: it stops at the same output point, with
    the same message, regime changes and states, as the search on every output step. Guards against: it stopped
    up to 14 output steps and two regime changes later (found by a review: between the event grid's points, and
    inside its marked steps, the limit was not checked)."""
    from exudyn_drive.reference import exact

    monkeypatch.setattr(exact, "DEFAULT_EVENT_STEP", 1.0)  # the bound of the default grid, for a system in ms
    M, K = np.diag([1.0, 0.01]), np.array([[4e4 + 1e8, -1e8], [-1e8, 1e8]])
    s = PiecewiseLinearSystem(M=M, B=np.diag([damping, 0.0]), K=K, c=np.array([1.0, 0.0]), k_G=4e4, b_G=0.0, u_G=u_G,
                              f_const=np.zeros(2), load_shape=np.zeros(2),
                              torque=ShortCircuitTorque(M_steady=0.0, M0=0.0, Omega=1.0, decay=0.0, phase=0.0),
                              backlash=True, y0=np.array([2e-3, 2e-3]))
    tr, ref = propagate_exact(s, 20.0, h), propagate_exact(s, 20.0, h, event_step=h)
    assert tr.info["event_grid_stride"] == round(8e-3 / h) and ref.info["event_grid_stride"] == 1
    assert not tr.complete and tr.message.startswith("diverged: mesh deformation") and tr.message == ref.message
    assert tr.t.size == ref.t.size and len(tr.events) == len(ref.events) > 10
    assert [(e.before, e.after) for e in tr.events] == [(e.before, e.after) for e in ref.events]
    assert max(abs(a.time - b.time) for a, b in zip(tr.events, ref.events)) < 1e-10
    np.testing.assert_allclose(tr.y, ref.y, atol=1e-9 * np.abs(ref.y).max())


def _overflowing_pair(damping, u_G, y0, zeta, backlash=True):
    """A mesh mass (200 rad/s) and a stiff mass (1e5 rad/s, damping ratio -zeta) that delta does not see: the
    stiff state overflows while |delta| stays small."""
    return PiecewiseLinearSystem(M=np.diag([1.0, 0.01]), B=np.diag([damping, -2 * zeta * 0.01 * 1e5]),
                                 K=np.diag([4e4, 1e8]), c=np.array([1.0, 0.0]), k_G=4e4, b_G=0.0, u_G=u_G,
                                 f_const=np.zeros(2), load_shape=np.zeros(2), backlash=backlash, y0=np.array([y0, 1e-3]),
                                 torque=ShortCircuitTorque(M_steady=0.0, M0=0.0, Omega=1.0, decay=0.0, phase=0.0))


@pytest.mark.parametrize("case", ["linear", "limit at the last finite sample", "backlash A", "backlash B"])
def test_a_state_that_overflows_where_delta_does_not_look_stops_alike_on_both_grids(monkeypatch, case):
    """Guards against (found by a review): the not-finite message named a window's end instead of the first
    non-finite output point; a |delta| beyond the limit at the last finite point was reported as 'not finite'; and
    a marked step was refined from an infinite state (9 to 14 s in the leaf solver, a spurious regime change
    after the last sample). Each case on a coarse grid (monkeypatched bound) and on every output step."""
    from exudyn_drive.reference import exact

    monkeypatch.setattr(exact, "DEFAULT_EVENT_STEP", 1.0)
    if case in ("linear", "limit at the last finite sample"):
        u_G = 1.0 if case == "linear" else 6.9278147e-09  # the limit 1000 u_G between the last two |delta| peaks
        s, h, t_end, yd0 = _overflowing_pair(-25.0, u_G, -8.2e-10, 0.01, backlash=False), 1e-4, 1.5, 1.14e-7
        want = ("diverged: state not finite at t = 0.7054 s" if case == "linear" else
                "diverged: mesh deformation |delta| = 6.93e-06 m at t = 0.7053 s")
    elif case == "backlash A":
        s, h, t_end, yd0 = _overflowing_pair(-19.46, 6.6e-05, 2.8233525787957426e-3, 0.097), 5e-5, 0.327, 1.34
        want = "diverged: state not finite at t = 0.07275 s"
    else:
        s, h, t_end, yd0 = _overflowing_pair(-37.32, 1.1e-05, -1.1540657818450827e-4, 0.045), 2e-4, 0.741, -0.355
        want = "diverged: state not finite at t = 0.157 s"
    with np.errstate(over="ignore", invalid="ignore"):
        runs = [propagate_exact(s, t_end, h, yd0=np.array([yd0, 0.0]), event_step=es) for es in (None, h)]
    assert runs[0].info["event_grid_stride"] > 1 and runs[1].info["event_grid_stride"] == 1
    for tr in runs:
        assert not tr.complete and tr.message.startswith(want)
        assert np.all(np.isfinite(tr.y)) and all(e.time <= tr.t[-1] for e in tr.events)
    assert runs[0].t.size == runs[1].t.size
    assert [(e.before, e.after) for e in runs[0].events] == [(e.before, e.after) for e in runs[1].events]


def _assert_whole_or_nothing(out):
    """The folder holds a complete result (its manifest verifies, every file parses whole) or no result file."""
    from exudyn_drive.files import verify_output

    from exudyn_drive.files.atomic import OutputError

    if not (out / "manifest.json").exists():
        # killed before the manifest was moved in (it is moved last): whatever files were already moved
        # are not a result; a reader refuses the folder
        with pytest.raises(OutputError):
            verify_output(out)
        return
    listed = verify_output(out)["files"]
    assert {"sensors.csv", "summary.json"} <= set(listed)
    lines = (out / "sensors.csv").read_text().splitlines()
    assert len(lines) == 502 and all(len(x.split(",")) == len(lines[0].split(",")) for x in lines)
    assert json.loads((out / "summary.json").read_text())["samples"] == 501
    for png in (out / "figures").glob("*.png"):
        assert png.read_bytes()[-8:] == b"IEND\xaeB`\x82"  # complete PNG


def test_killed_run_leaves_its_files_all_or_none(tmp_path):
    """SIGKILL at three moments of writing a run's files: the folder holds the whole result or none of it."""
    from exudyn_drive.files import is_own_name

    def staged(out):  # a file of the run in its staging folder
        return out.is_dir() and any(p.is_file() for d in out.glob(".exudyn-drive-stage-*") for p in d.rglob("*"))

    moments = {
        "the first staged file appeared": staged,
        "a figure is staged": lambda out: any(out.glob(".exudyn-drive-stage-*/figures/*.png")),
        "sensors.csv is in place": lambda out: (out / "sensors.csv").exists(),
        "the manifest is in place": lambda out: (out / "manifest.json").exists(),
    }
    for k, (what, condition) in enumerate(moments.items()):
        out = tmp_path / f"k{k}"
        p = subprocess.Popen([sys.executable, "-m", "exudyn_drive.cli", "run", "--engine", "matrix", "--t-end", "0.05",
                              "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            wait_for(lambda: condition(out), p, what)
        finally:
            p.send_signal(signal.SIGKILL)
            p.wait()
        _assert_whole_or_nothing(out)
        if k == 3:  # the manifest in place means committed: every file of the result is there
            assert (out / "summary.json").exists() and len(list((out / "figures").glob("*.png"))) == 7
    # a later run into the folder removes what the killed run left (its staging folder, a temporary file),
    # and never a user's file, however it is named
    out = tmp_path / "k0"  # killed while staging: its staging folder is left
    assert [f for f in os.listdir(out) if f.startswith(".exudyn-drive-stage-")]
    (out / ".tmp-sensors.mine.csv").write_text("a user's file")
    assert main(["run", "--engine", "matrix", "--t-end", "0.005", "--no-figures", "--overwrite", "--out",
                 str(out)]) == 0
    assert not [f for f in os.listdir(out) if is_own_name(f)]
    assert (out / ".tmp-sensors.mine.csv").read_text() == "a user's file"


@pytest.mark.parametrize("delay", [0.0, 2.0])
def test_sigint_stops_a_run_without_a_partial_file(tmp_path, delay):
    """Ctrl-C once the run simulates: status 130 and nothing written, or complete files of a run marked
    incomplete (the engine stopped early and kept what it had), never a half-written file.

    ``delay`` after the run says it starts: at once the interrupt usually lands in the Exudyn build
    (status 130), 2 s later usually in the time integration, which it ends after the current step
    (status 1, an incomplete run); either outcome is checked in full. The run is 1 s of simulated time
    (about 14 s of integration here, 5 times the delay), so that finishing before the interrupt (status 0)
    is a failure: an ignored Ctrl-C."""
    out = tmp_path / "int"
    p = subprocess.Popen([sys.executable, "-m", "exudyn_drive.cli", "run", "--t-end", "1.0", "--no-figures",
                          "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=sigint_default_in_child)
    line = p.stdout.readline()  # printed just before the simulation starts
    assert line.startswith("running the short circuit"), line + p.stderr.read()
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=300)
    if p.returncode == 130:
        assert "interrupted" in err and not (out / "sensors.csv").exists() and not (out / "summary.json").exists()
    else:  # 1: stopped early, what was computed is written
        assert p.returncode == 1, (p.returncode, err[-500:])
        assert (out / "sensors.csv").exists(), (p.returncode, err[-800:], sorted(os.listdir(out)) if out.exists() else None)
        lines = (out / "sensors.csv").read_text().splitlines()
        assert all(len(x.split(",")) == len(lines[0].split(",")) for x in lines)
        summary = json.loads((out / "summary.json").read_text())
        assert summary["complete"] is False and summary["samples"] == len(lines) - 1
        assert 1 < summary["samples"] < 10001 and "interrupt" in summary["message"]
    from exudyn_drive.files import is_own_name

    # no lock file, staging folder or temporary left (an interrupted first run leaves not even its folder)
    assert not out.exists() or not [f for f in os.listdir(out) if is_own_name(f)]
