"""Looking at the Exudyn model: frames and a GIF of the short circuit or of a mode shape, and Exudyn's
SolutionViewer on a stored run. Exudyn's own renderer draws; without a screen a virtual display is used."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .drive.model import DriveModel
from .errors import DriveInputError, finite_number
from .files import check_folder_name, prepare_output_dir
from .parameters import load_parameters

SOLUTION_FILE = "exudyn_solution.sol"  # what `run --solution-file` leaves in the run folder
PARAMS_FILE = "params.toml"  # the run's parameter file, copied beside it (when one was given)


def _check(frames: int, scale: float | None, fps: float, size=(800, 600)) -> None:
    """The animation's options (named as the command line names them: the API takes the same)."""
    if not finite_number(frames) or int(frames) != frames or frames < 1:
        raise DriveInputError(f"option --frames = {frames!r}: expected a number of frames >= 1")
    if scale is not None and not (finite_number(scale) and scale > 0):
        raise DriveInputError(f"option --scale = {scale!r}: expected a positive magnification of the deformation")
    if not (finite_number(fps) and 0 < fps <= 100):
        raise DriveInputError(f"option --fps = {fps!r}: expected frames per second in (0, 100]")
    if not (isinstance(size, (tuple, list)) and len(size) == 2
            and all(finite_number(x) and int(x) == x and 16 <= x <= 8192 for x in size)):
        raise DriveInputError(f"size = {size!r}: expected (width, height) in pixels, 16 to 8192 each")


def _prepare_after(out: str | Path, overwrite: bool):
    """The output folder, checked now and created only when called (after the work): a failed animation
    leaves no empty folder. An existing folder is prepared at once (it stays either way)."""
    path = check_folder_name(out)
    if path.exists():
        prepare_output_dir(path, overwrite)
    elif any(p.exists() and not p.is_dir() for p in path.parents):
        raise DriveInputError(f"output folder {str(path)!r}: lies under a file, expected a folder")
    return lambda: prepare_output_dir(path, overwrite)


def animate_run(model: DriveModel, out: str | Path, t_end: float = 0.02, frames: int = 10, scale: float | None = None,
                fps: float = 10.0, overwrite: bool = False, size=(800, 600), **options) -> list[Path]:
    """PNG frames and short_circuit.gif of the fault on the Exudyn model (options: `run_exudyn`'s).

    scale: deformation magnification (None: chosen so the largest drawn motion is 5 cm).
    """
    from .multibody.display import x_display
    from .multibody.render import render_frames, states_from_run, write_gif
    from .multibody.solve import run_exudyn

    from .api import check_engine_options

    _check(frames, scale, fps, size)
    check_engine_options("exudyn", {k: v for k, v in options.items() if k != "output_step"})
    step = options.get("output_step", 1e-4)
    if finite_number(t_end) and finite_number(step) and t_end > 0 and step > 0 and frames > round(t_end / step) + 1:
        raise DriveInputError(f"option --frames = {frames}: the run has {round(t_end / step) + 1} samples (t_end = "
                              f"{t_end:g} s every {step:g} s); expected at most that many frames, or a longer --t-end")
    prepare = _prepare_after(out, overwrite)
    with x_display(size):  # no display, no run and no folder
        r = run_exudyn(model, t_end=t_end, graphics=True, **options)
        if not r.complete:
            raise DriveInputError(f"the run stopped early ({r.message}); nothing rendered")
        out = prepare()
        drive = r.drive
        states = states_from_run(r.t, drive.P @ r.q, frames)
        drive.graphics.scale = scale if scale is not None else drive.graphics.suggest_scale(states)
        paths = render_frames(drive.SC, drive.mbs, states, out, size=size, caption=drive.graphics.caption())
    return paths + [write_gif(paths, Path(out) / "short_circuit.gif", fps)]


def animate_mode(model: DriveModel, mode: int, out: str | Path, frames: int = 24, scale: float | None = None,
                 fps: float = 12.0, overwrite: bool = False, size=(800, 600)) -> list[Path]:
    """PNG frames and mode_<K>.gif of undamped mode K of eq. (37), numbered as `exudyn-drive modes`
    lists them (1 = the rigid rolling of the drive chain, drawn turning)."""
    from .analysis.modes import undamped_modes
    from .multibody.display import x_display
    from .multibody.graphics import add_graphics
    from .multibody.render import animate_mode as render_mode, write_gif
    from .multibody.system import build_exudyn

    _check(frames, scale, fps, size)
    und = undamped_modes(model)
    n = len(und.frequencies_hz)
    if not finite_number(mode) or int(mode) != mode or not 1 <= mode <= n:
        raise DriveInputError(f"option --mode = {mode!r}: expected a mode number 1 ... {n} (exudyn-drive modes)")
    k = int(mode) - 1
    prepare = _prepare_after(out, overwrite)
    with x_display(size):
        out = prepare()
        drive = build_exudyn(model, mesh="linear")
        g = add_graphics(drive.mbs, model, drive.items, scale=1.0 if scale is None else scale,
                         without_rolling=k >= und.n_rigid)
        drive.mbs.Assemble()
        f = float(und.frequencies_hz[k])
        amplitude = 0.3 if k < und.n_rigid else 0.02  # m: a visible turn of the wheel rim, or 2 cm of motion
        paths = render_mode(drive.SC, drive.mbs, g, drive.P @ und.shapes[:, k], out, frames=frames,
                            amplitude=amplitude, frequency_hz=f if f > 1e-3 else None, size=size,
                            caption=f"mode {mode}: {f:.3f} Hz, {und.labels[k]}", prefix=f"mode_{mode}_")
    return paths + [write_gif(paths, Path(out) / f"mode_{mode}.gif", fps)]


def run_model(run_dir: str | Path) -> tuple[DriveModel, dict]:
    """The model and the Exudyn build options of a run folder written by `exudyn-drive run`."""
    run_dir = Path(run_dir)
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError) as e:
        raise DriveInputError(f"run folder {str(run_dir)!r}: no readable summary.json ({e})") from None
    if summary.get("engine") != "exudyn" or "exudyn_build" not in summary:
        raise DriveInputError(f"run folder {str(run_dir)!r}: not a run of the Exudyn engine")
    params_file = run_dir / PARAMS_FILE
    params = load_parameters(params_file if params_file.exists() else None)
    try:
        op = summary["operating_point"]
        s0, speed = float(op["s0"]), float(op["speed_kmh"]) / 3.6
        build = dict(summary["exudyn_build"])
    except (KeyError, TypeError, ValueError) as e:
        raise DriveInputError(f"run folder {str(run_dir)!r}: summary.json lacks the run's operating point or build "
                              f"({type(e).__name__}: {e}); expected the summary exudyn-drive run wrote") from None
    return DriveModel.build(params, s0=s0, speed=speed), build


def view(run_dir: str | Path, scale: float = 1.0) -> None:
    """Exudyn's SolutionViewer on the solution file of a run (``exudyn-drive run --solution-file``)."""

    from .multibody.display import x_display
    from .multibody.graphics import add_graphics
    from .multibody.system import build_exudyn

    run_dir = Path(run_dir)
    solution = _load_solution(run_dir)
    model, build = run_model(run_dir)
    drive = build_exudyn(model, **build)
    add_graphics(drive.mbs, model, drive.items, scale=scale)
    drive.mbs.Assemble()
    n, n_file = drive.mbs.systemData.ODE2Size(), int(np.asarray(solution.get("columnsExported", [-1]))[0])
    if n_file != n:
        raise DriveInputError(f"run folder {str(run_dir)!r}: {SOLUTION_FILE} has {n_file} coordinates, the run's "
                              f"model {n}; expected the solution file of this run")
    with x_display():
        drive.mbs.SolutionViewer(solution)


def _load_solution(run_dir: Path) -> dict:
    """Exudyn's solution file of a run folder, checked: present, readable, at least one row of time and coordinates."""
    from exudyn.utilities import LoadSolutionFile

    path = Path(run_dir) / SOLUTION_FILE
    if not path.is_file():
        raise DriveInputError(f"run folder {str(run_dir)!r}: no {SOLUTION_FILE}; write one with exudyn-drive run "
                              "--solution-file")
    try:
        solution = LoadSolutionFile(str(path), verbose=False)
        data = np.atleast_2d(np.asarray(solution["data"], dtype=float))
    except Exception as e:  # Exudyn's reader raises what its parsing meets (ValueError, KeyError, ...)
        raise DriveInputError(f"solution file {str(path)!r}: cannot be read ({type(e).__name__}: {e}); expected "
                              "the file exudyn-drive run --solution-file wrote") from None
    if data.shape[0] < 1 or data.shape[1] < 2:
        raise DriveInputError(f"solution file {str(path)!r}: holds no time step (empty or truncated); expected the "
                              "file exudyn-drive run --solution-file wrote")
    solution["data"] = data
    return solution


def solution_rows(run_dir: str | Path) -> np.ndarray:
    """The rows of a run folder's solution file (time and coordinates), for checks and custom plots."""
    return _load_solution(Path(run_dir))["data"]
