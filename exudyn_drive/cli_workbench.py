"""The Exudyn workbench on the command line: run's Exudyn-only options, ``view`` and ``animate``."""
from __future__ import annotations

import argparse
import ast
import math
import shutil
import tempfile
from pathlib import Path

from .errors import DriveInputError


def add_run_options(sp: argparse.ArgumentParser) -> None:
    """``run``'s Exudyn-engine options beyond the build choices."""
    sp.add_argument("--stator", choices=("linear", "rigid"), default=None,
                    help="Exudyn engine: the stator with gearbox as a small-rotation rigid body (linear, default, the "
                         "paper's kinematics) or an ObjectRigidBody with finite rotations (rigid)")
    sp.add_argument("--rings", choices=("linear", "rigid"), default=None,
                    help="Exudyn engine: the short-circuit rings as small-rotation (default) or finite-rotation bodies")
    sp.add_argument("--exudyn-sensors", action="store_true",
                    help="Exudyn engine: also write Exudyn's own sensor files (element and connector forces, node "
                         "coordinates, the torque load) into DIR/exudyn_sensors/")
    sp.add_argument("--solution-file", action="store_true",
                    help="Exudyn engine: keep Exudyn's solution file (DIR/exudyn_solution.sol) for exudyn-drive view")
    sp.add_argument("--set", action="append", default=None, metavar="FIELD=VALUE", dest="settings",
                    help="Exudyn engine: a simulation setting, e.g. --set timeIntegration.newton.relativeTolerance=1e-8 "
                         "(repeatable; any field of exudyn.SimulationSettings)")
    sp.add_argument("--verbose", action="store_true", help="Exudyn engine: show Exudyn's own solver output")


def _value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text  # a plain word, e.g. a solver name; Exudyn's own check names a wrong type


def settings_of(pairs: list[str] | None) -> dict | None:
    """``--set FIELD=VALUE`` pairs as a dict of simulation settings (the values as Python literals)."""
    if not pairs:
        return None
    out = {}
    for pair in pairs:
        field, sep, value = pair.partition("=")
        if not sep or not field.strip():
            raise DriveInputError(f"option --set {pair!r}: expected FIELD=VALUE, e.g. "
                                  "timeIntegration.newton.relativeTolerance=1e-8")
        out[field.strip()] = _value(value.strip())
    import exudyn as exu

    from .multibody.settings import apply_changes

    apply_changes(exu.SimulationSettings(), out)  # refuse a wrong field before any work or folder
    return out


def run_options(args: argparse.Namespace) -> tuple[dict, dict]:
    """(the Exudyn-only api.simulate keywords given, their option names)."""
    given = {"stator": args.stator, "rings": args.rings, "simulation_settings": settings_of(args.settings),
             "verbose": args.verbose or None}
    names = {"stator": "--stator", "rings": "--rings", "simulation_settings": "--set", "verbose": "--verbose"}
    kw = {k: v for k, v in given.items() if v is not None}
    if args.exudyn_sensors:
        kw["exudyn_sensor_dir"], names["exudyn_sensor_dir"] = "exudyn_sensors", "--exudyn-sensors"
    if args.solution_file:
        from .workbench import SOLUTION_FILE

        kw["solution_file"], names["solution_file"] = SOLUTION_FILE, "--solution-file"
    return kw, names


def place_in_scratch(kw: dict) -> dict:
    """The files Exudyn writes during the run go to a scratch folder first (made part of the result by `run_files`)."""
    if "exudyn_sensor_dir" not in kw and "solution_file" not in kw:
        return kw
    scratch = Path(tempfile.mkdtemp(prefix="exudyn-drive-run-"))
    return {**kw, **{key: scratch / kw[key] for key in ("exudyn_sensor_dir", "solution_file") if key in kw}}


def run_files(kw: dict, params: Path | None) -> list[tuple[Path, str]]:
    """(source, name in the run folder) of the files Exudyn wrote during the run (sensor files, solution
    file), and the parameter file beside the solution file (``view`` rebuilds the model from it); they
    become part of the run's result (`RunResult.write`, extra_files)."""
    from .workbench import PARAMS_FILE

    files = []
    if "exudyn_sensor_dir" in kw:
        files += [(f, f"exudyn_sensors/{f.name}") for f in sorted(Path(kw["exudyn_sensor_dir"]).glob("*.txt"))]
    if "solution_file" in kw and Path(kw["solution_file"]).exists():
        files.append((Path(kw["solution_file"]), Path(kw["solution_file"]).name))
        if params is not None:  # a copy: the result's files are moved, the user's file stays
            copy = Path(kw["solution_file"]).parent / PARAMS_FILE
            shutil.copyfile(params, copy)
            files.append((copy, PARAMS_FILE))
    return files


def remove_scratch(kw: dict) -> None:
    """Remove the scratch folder of `place_in_scratch` (whatever the run left in it)."""
    for key in ("exudyn_sensor_dir", "solution_file"):
        if key in kw:
            shutil.rmtree(Path(kw[key]).parent, ignore_errors=True)


def cmd_view(args: argparse.Namespace) -> int:
    from .workbench import view

    if not (math.isfinite(args.scale) and args.scale > 0):
        raise DriveInputError(f"option --scale = {args.scale:g}: expected a positive deformation magnification")
    view(args.run_dir, scale=args.scale)
    return 0


def cmd_animate(args: argparse.Namespace) -> int:
    from .workbench import animate_mode, animate_run

    model = args.make_model(args)
    if args.mode is not None:
        paths = animate_mode(model, args.mode, args.out, frames=args.frames, scale=args.scale, overwrite=args.overwrite)
    else:
        if not 0 < args.t_end <= 1.0:
            raise DriveInputError(f"option --t-end = {args.t_end:g}: expected a duration in s, 0 < T <= 1 "
                                  "(every frame is rendered)")
        paths = animate_run(model, args.out, t_end=args.t_end, frames=args.frames, scale=args.scale,
                            overwrite=args.overwrite)
    print(f"wrote {len(paths) - 1} frames and {paths[-1].name} to {args.out}/")
    return 0


def add_commands(sub, make_model) -> None:
    """``view`` and ``animate``; ``make_model(args)`` builds the DriveModel from --params, --s0, --speed-kmh."""
    from .studies.options import add_operating_point, add_output

    sp = sub.add_parser("view", help="replay a run in Exudyn's SolutionViewer (needs run --solution-file)",
                        description="Open Exudyn's SolutionViewer on RUN_DIR/exudyn_solution.sol, with the drive "
                                    "drawn; on a machine without a screen a virtual display is started when Xvfb "
                                    "is installed.")
    sp.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a folder written by exudyn-drive run --solution-file")
    sp.add_argument("--scale", type=float, default=1.0, help="deformation magnification (default 1)")
    sp.set_defaults(func=cmd_view)
    sp = sub.add_parser("animate", help="frames and a GIF of the short circuit (or of mode K) through Exudyn's renderer",
                        description="Render the fault (Exudyn engine, default options) or an undamped mode "
                                    "shape to PNG frames and an animated GIF, with Exudyn's own renderer; without a "
                                    "screen a virtual display is started when Xvfb is installed.")
    add_operating_point(sp)
    sp.add_argument("--t-end", type=float, default=0.02, metavar="T", help="simulated time [s] (default 0.02)")
    sp.add_argument("--frames", type=int, default=10, metavar="N", help="number of frames (default 10)")
    sp.add_argument("--scale", type=float, default=None, metavar="S",
                    help="deformation magnification (default: the largest drawn motion about 5 cm)")
    sp.add_argument("--mode", type=int, default=None, metavar="K",
                    help="animate undamped mode K instead (numbered as in exudyn-drive modes; 1 = rigid rolling)")
    add_output(sp, "out/animate")
    sp.set_defaults(func=cmd_animate, make_model=make_model)
