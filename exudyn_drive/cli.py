"""exudyn-drive: simulate, cross-validate and study the short circuit of the locomotive wheelset drive.

``exudyn-drive [--debug] run | validate | modes | condensation | bench | sweep | load-map |
stability-map | campbell | params``.
Bad input (an option, a parameter file, an output folder: a `DriveInputError`), a file that
cannot be read or written (any OSError: a full disk, permissions) and running out of memory
print one line per problem and exit with status 2; ``exudyn-drive --debug ...`` shows the
traceback instead. A run that stopped early (incomplete) exits with status 1. Any other
exception is a bug and keeps its traceback. The options shared by the commands are
those of `studies.options` (one name, meaning and default each).
"""
from __future__ import annotations

import argparse
import json
import re
import signal
import sys
from pathlib import Path

from .cli_campbell import add_command as add_campbell_command
from .cli_workbench import add_commands as add_workbench_commands
from .cli_workbench import add_run_options, place_in_scratch, remove_scratch, run_files
from .cli_workbench import run_options as workbench_options
from .errors import DriveInputError
from .parameters import load_parameters, parameter_table
from .parameters.checks import s0_outside, speed_outside
from .studies.cases import N_DOF, check_simulation, integration_step, uses_h
from .studies.options import add_h, add_operating_point, add_output, add_simulation, output_step, resolve_modes

ENGINE_NAMES = {"exudyn": "Exudyn", "matrix": "matrix"}
MAX_REPEATS = 100  # bench --repeats


def _model(args: argparse.Namespace):
    from .drive import DriveModel

    params = load_parameters(args.params)
    ad = params.adhesion
    speed = None if args.speed_kmh is None else args.speed_kmh / 3.6
    if args.s0 is not None and s0_outside(ad, args.s0):
        raise DriveInputError(f"option --s0 = {args.s0:g}: {s0_outside(ad, args.s0)}")
    if speed is not None and speed_outside(ad, speed):
        raise DriveInputError(f"option --speed-kmh = {args.speed_kmh:g}: {speed_outside(ad, speed)}")
    model = DriveModel.build(params, s0=args.s0, speed=speed)
    if model.on_falling_branch:
        print(f"warning: s0 = {model.s0:g} lies on the falling branch of the adhesion characteristic at "
              f"{model.speed * 3.6:g} km/h (mu' < 0): the creep damping is negative and the drive may be unstable; "
              "this is physics, not an error", file=sys.stderr)
    return model


def cmd_modes(args: argparse.Namespace) -> int:
    from .analysis.modes import modes_report

    if args.count < 1:
        raise DriveInputError(f"option --count = {args.count}: expected a positive number of modes")
    rep = modes_report(_model(args))
    if args.json:
        print(json.dumps(rep, indent=2))
        return 0
    op = rep["operating_point"]
    print(f"parameters: {rep['parameters']}   s0 = {op['s0']:g}, v = {op['speed_kmh']:g} km/h, N0 = {op['N0']:g} N")
    print(f"DOF: {rep['n_dof']}  " + ", ".join(f"{k} {v}" for k, v in rep["blocks"].items()))
    print(f"rigid-body modes of (37): {rep['rigid_body_modes']}")
    low = rep["lowest_oscillatory"]
    print(f"lowest oscillatory eigenvalue: {low['re_hz']:.4f} +- {low['im_hz']:.4f}i Hz "
          f"(zeta {100 * low['zeta']:.2f} %), {low['label']}")
    print(f"largest real part (stability): {rep['max_real_part_hz']:.4g} Hz")
    osc = [d for d in rep["damped"] if d["im_hz"] > 0]
    print("\ndamped modes of (27), by frequency\n  #   Re [Hz]      Im [Hz]   zeta [%]   label")
    for i, d in enumerate(osc[: args.count]):
        print(f"{i + 1:3d}   {d['re_hz']:9.4f}   {d['im_hz']:9.3f}   {100 * d['zeta']:8.2f}   {d['label']}")
    print("\nundamped modes of (37)\n  #   f [Hz]      label")
    for i, (f, lab) in enumerate(list(zip(rep["undamped_hz"], rep["undamped_labels"]))[: args.count]):
        print(f"{i + 1:3d}   {f:9.3f}   {lab}")
    print(f"({len(osc)} oscillatory damped modes in all; --count N shows more, --json gives all)")
    return 0


def run_options(args: argparse.Namespace) -> dict:
    """``run``'s options as `api.simulate` keywords (engine, mesh, t_end, output_step, ...), checked."""
    from .api import ENGINE_OPTIONS

    step = output_step(args.rate, args.t_end)
    engine, solver = args.engine, args.solver or "exact"
    modes = resolve_modes(args.modes, engine, None)
    check_simulation(engine, args.mesh, solver, modes, args.t_end, step, args.h)
    if args.cb_modes is not None and args.cb_modes < 0:
        raise DriveInputError(f"option --cb-modes = {args.cb_modes}: expected a number of modes >= 0")
    exudyn_only = {"mesh_law": ("--mesh-law", args.mesh_law), "creep": ("--creep", args.creep),
                   "bodies": ("--bodies", args.bodies), "cb_modes": ("--cb-modes", args.cb_modes)}
    given = {key: value for key, (_opt, value) in exudyn_only.items() if value is not None}
    workbench, names = workbench_options(args)
    given.update(workbench)
    exudyn_only.update({key: (names[key], value) for key, value in workbench.items()})
    for key, value in given.items():
        if key not in ENGINE_OPTIONS[engine]:
            other = next(e for e in ENGINE_OPTIONS if key in ENGINE_OPTIONS[e])
            raise DriveInputError(f"option {exudyn_only[key][0]} = {value}: only the {ENGINE_NAMES[other]} engine "
                                  f"has it (--engine {other})")
    if args.cb_modes is not None and args.bodies not in ("craig_bampton", "ffrf"):
        raise DriveInputError(f"option --cb-modes = {args.cb_modes}: only with --bodies craig_bampton or ffrf")
    options = {"solver": solver, "modes": modes} if engine == "matrix" else {}
    if args.event_step is not None:
        if engine != "matrix" or solver != "exact":
            raise DriveInputError(f"option --event-step = {args.event_step:g}: only the exact solver of the matrix "
                                  "engine has an event grid (--engine matrix, --solver exact)")
        if not (args.event_step >= step * (1 - 1e-12) and args.event_step < float("inf")):
            raise DriveInputError(f"option --event-step = {args.event_step:g}: expected a time in s of at least the "
                                  f"output step 1/rate = {step:g} s")
        options["event_step"] = args.event_step
    if uses_h(engine, solver):
        options["h"] = integration_step(args.h, step)
    return {"engine": engine, "mesh": args.mesh, "t_end": args.t_end, "output_step": step, **options, **given}


def cmd_run(args: argparse.Namespace) -> int:
    from .files import output_lock

    kw = run_options(args)
    with output_lock(args.out):  # held until the files are written: a second run into the folder is refused
        return _run(args, kw)


def _run(args: argparse.Namespace, kw: dict) -> int:
    from .api import simulate
    from .files import prepare_output_dir

    out = prepare_output_dir(args.out, args.overwrite)  # fail before the work, not after
    model = _model(args)
    what = "full 187 DOF" if kw.get("modes") is None else f"{kw['modes']} modes"
    if kw.get("bodies") == "craig_bampton":
        from .multibody.options import CB_MODES_DEFAULT

        what = f"Craig-Bampton bodies, {kw.get('cb_modes', CB_MODES_DEFAULT)} fixed-interface modes each"
    elif kw.get("bodies") == "ffrf":  # finite rotations (multibody/ffrf)
        what = "FFRF bodies spinning at speed, finite rotations"
    solver = (kw["solver"] if kw["engine"] == "matrix" else
              f"generalized-alpha h = {kw['h']:g} s, {kw.get('mesh_law', 'symbolic')} mesh law")
    print(f"running the short circuit: engine {kw['engine']} ({solver}), {kw['mesh']} mesh, {what}, "
          f"t_end = {kw['t_end']} s ...", flush=True)
    kw = place_in_scratch(kw)
    try:
        result = simulate(model, **kw)
        paths = result.write(out, overwrite=True, figures=not args.no_figures,
                             extra_files=run_files(kw, args.params))
    finally:
        remove_scratch(kw)
    ev = result.event_summary()
    first = ev["first_mesh_opening_s"]
    print(f"done in {result.wall_time_s:.2f} s: first mesh opening "
          f"{'none' if first is None else f'{first:.6f} s'}, {ev['mesh_contact_losses']} contact losses, "
          f"{ev['back_flank_contacts']} back-flank contacts")
    if not result.complete:
        print(f"warning: the run is incomplete: {result.message}; what was computed is written", file=sys.stderr)
    print(f"wrote {len(paths)} files to {out}/: " + ", ".join(str(p.relative_to(out)) for p in paths))
    return 0 if result.complete else 1


def cmd_validate(args: argparse.Namespace) -> int:
    from .crosscheck.validate import validate
    from .files import output_lock, prepare_output_dir

    step = output_step(args.rate, args.t_end)
    check_simulation("exudyn", "backlash", "exact", None, args.t_end, step, args.h)
    check_simulation("matrix", "backlash", "exact", None, args.t_end, step, None)
    with output_lock(args.out):
        out = prepare_output_dir(args.out, args.overwrite)
        model = _model(args)
        if args.bodies == "ffrf":  # the finite-rotation drive: checks (a)-(d), crosscheck/validate_ffrf.py
            print("checking and measuring the finite-rotation (FFRF) drive; this takes many minutes ...", flush=True)
        else:
            print("cross-validating the Exudyn model against the matrix reference ...", flush=True)
        rep = validate(model, out_dir=out, t_end=args.t_end, h=integration_step(args.h, step), output_step=step,
                       bodies=args.bodies)
    for c in rep["checks"]:
        flag = "pass" if c["pass"] else ("FAIL" if c["gates"] else "info")
        print(f"  [{flag}] {c['quantity']}: {c['max_rel_diff']:.3e} (tolerance {c['tolerance']:.1e})")
    print(f"{'PASS' if rep['passed'] else 'FAIL'}; wrote {out}/report.md, report.json, figures/")
    return 0 if rep["passed"] else 1


def cmd_condensation(args: argparse.Namespace) -> int:
    from .files import output_lock, prepare_output_dir
    from .studies.condensation import condensation_study

    for m in args.modes_list or ():
        if not 1 <= m <= N_DOF:
            raise DriveInputError(f"option --modes-list: {m} master modes, expected 1 <= M <= {N_DOF}")
    for T in args.horizons:
        if not 0 < T < 1e3:
            raise DriveInputError(f"option --horizons: {T:g} s, expected a positive duration in s (below 1000 s)")
        if T < 1e-4:
            raise DriveInputError(f"option --horizons: {T:g} s, shorter than the output interval 1e-4 s; expected "
                                  "at least one interval (the error (39) compares samples after t = 0)")
    if not args.accuracy > 0:
        raise DriveInputError(f"option --accuracy = {args.accuracy:g}: expected a positive error (39)")
    from .studies.limits import check_run_resources

    check_run_resources("matrix", max(args.horizons), 1e-4, None, runs_at_once=2)  # the full and a condensed run
    with output_lock(args.out):
        out = prepare_output_dir(args.out, args.overwrite)
        model = _model(args)
        paths = condensation_study(model, out, modes=args.modes_list, horizons=args.horizons,
                                   accuracy=args.accuracy, progress=print)
    print(f"wrote {len(paths)} files to {out}/: " + ", ".join(p.name for p in paths))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import format_table, run_bench, write_json
    from .files import check_output_file

    if args.repeats is not None and not 1 <= args.repeats <= MAX_REPEATS:
        raise DriveInputError(f"option --repeats = {args.repeats}: expected a positive number of repeats, at most "
                              f"{MAX_REPEATS}")
    if args.json:
        check_output_file(args.json, "--json")
    print("benchmark (medians of repeated runs in this process; compare ratios, not seconds) ...", flush=True)
    result = run_bench(quick=args.quick, repeats=args.repeats, ffrf=not args.no_ffrf)
    print(format_table(result))
    if args.json:
        write_json(result, args.json)
        print(f"wrote {args.json}")
    return 0


def cmd_params(args: argparse.Namespace) -> int:
    load_parameters(args.params)  # validate first
    for row in parameter_table(args.params):
        print(f"{row['key']:45s} {str(row['value']):>28s} {row['unit']:10s} {row['label']:5s} {row['source']}")
    return 0


def _add_run(sub) -> None:
    sp = sub.add_parser("run", help="simulate the short circuit; write sensors.csv, summary.json, figures",
                        description="Simulate the short circuit at one operating point. Default: the Exudyn "
                                    "engine (the multibody model) on the full 187-DOF model; --engine matrix for "
                                    "the plain-matrix reference (exact propagator, or --solver implicit).")
    add_operating_point(sp)
    add_simulation(sp, engine_default="exudyn", modes_default=None)
    sp.add_argument("--event-step", type=float, default=None, metavar="DT",
                    help="matrix engine, exact solver: a finer grid for the mesh events, its longest step [s] (the "
                         "default, the finer of 1e-4 s and 1.7 / omega_mesh, is also the coarsest: 1e-4 s on the "
                         "default data; 1/rate: every output interval, which also finds contact losses of a few "
                         "nanometres; docs/model.md)")
    sp.add_argument("--mesh-law", choices=("symbolic", "python"), default=None,
                    help="Exudyn engine: compiled (symbolic, default) or Python user function for the mesh")
    sp.add_argument("--creep", choices=("linear", "nonlinear"), default=None,
                    help="Exudyn engine: linearized creep (eq. 22, default) or the full mu(s, v)")
    sp.add_argument("--bodies", choices=("full", "craig_bampton", "ffrf"), default=None,
                    help="Exudyn engine: full FE bodies (default), Craig-Bampton reduced ones (coupling nodes kept) "
                         "or ffrf (FFRF bodies spinning at speed, finite rotations throughout; docs/ffrf.md)")
    sp.add_argument("--cb-modes", type=int, default=None, metavar="N",
                    help="fixed-interface modes per body for --bodies craig_bampton (default 8); component modes per "
                         "body for --bodies ffrf")
    add_run_options(sp)
    add_output(sp, "out/run")
    sp.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    sp.set_defaults(func=cmd_run)


class _Parser(argparse.ArgumentParser):
    """argparse, with negative numbers in exponent form (``--h -1e-5``) taken as values, as ``-1`` and
    ``-0.5`` are (Python 3.11's argparse took them for options: "expected one argument"); no option of
    the command looks like a negative number."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="exudyn-drive", description=__doc__.splitlines()[0])
    ap.add_argument("--debug", action="store_true",
                    help="show the traceback of a refused input instead of the one-line message")
    sub = ap.add_subparsers(dest="command", required=True)
    sp = sub.add_parser("modes", help="eigenfrequencies and damped eigenvalues at an operating point")
    add_operating_point(sp)
    sp.add_argument("--json", action="store_true", help="print the full result as JSON")
    sp.add_argument("--count", type=int, default=25, help="number of oscillatory modes in the table")
    sp.set_defaults(func=cmd_modes)
    _add_run(sub)
    sp = sub.add_parser("validate", help="cross-validate the Exudyn model against the matrix reference",
                        description="Run both engines (Exudyn at the step --h and h/2, the matrix engine's exact "
                                    "propagator) and compare them; report.md, report.json, overlay plots.")
    add_operating_point(sp)
    sp.add_argument("--t-end", type=float, default=0.2, metavar="T", help="simulated time after the fault [s] "
                                                                            "(default 0.2)")
    sp.add_argument("--rate", type=float, default=1e4, metavar="HZ", help="output rate [1/s] (default 10 kHz)")
    add_h(sp)
    sp.add_argument("--bodies", choices=("full", "ffrf"), default="full",
                    help="full: the Exudyn model against the matrix reference (default); ffrf: the finite-rotation "
                         "drive, checks (a)-(d) of docs/ffrf.md")
    add_output(sp, "out/validate")
    sp.set_defaults(func=cmd_validate)
    sp = sub.add_parser("condensation", help="the Fig. 8 study: error (39) against the number of modes",
                        description="Error (39) of the condensed model against the full one, linear mesh, matrix "
                                    "engine (exact propagator, output at 10 kHz).")
    add_operating_point(sp)
    sp.add_argument("--modes-list", type=int, nargs="+", default=None, metavar="M",
                    help="numbers of master modes (default 20, 30, ..., 180, 187)")
    sp.add_argument("--horizons", type=float, nargs="+", default=[0.05, 0.1, 0.2], metavar="T",
                    help="horizons T of the error [s] (default 0.05 0.1 0.2)")
    sp.add_argument("--accuracy", type=float, default=0.01, help="error (39) an analyst accepts (default 1 %%)")
    add_output(sp, "out/condensation")
    sp.set_defaults(func=cmd_condensation)
    sp = sub.add_parser("bench", help="time the engines; one table, ratios to the exact propagator")
    sp.add_argument("--quick", action="store_true", help="short events and one repeat (seconds, for CI)")
    sp.add_argument("--repeats", type=int, default=None, help="repeats per case (default 3; 1 with --quick)")
    sp.add_argument("--json", type=Path, metavar="FILE", help="also write {case: {median_s, ratio_to_exact}}")
    sp.add_argument("--no-ffrf", action="store_true",
                    help="leave out the finite-rotation row exudyn_ffrf (one 0.2 s run: 5 to 35 minutes on 2 cores, by load)")
    sp.set_defaults(func=cmd_bench)
    from .studies.cli_entry import add_commands

    add_commands(sub)  # sweep, load-map, stability-map
    add_workbench_commands(sub, _model)  # view, animate
    add_campbell_command(sub)  # campbell
    sp = sub.add_parser("params", help="list the parameter set with units, labels and sources")
    sp.add_argument("--params", type=Path, metavar="FILE",
                    help="parameter file (TOML) overriding the default data; only the keys it names")
    sp.set_defaults(func=cmd_params)
    return ap


def _exit_now(status: int) -> None:
    """End the process with ``status`` at once. Python's own exit can turn a handled Ctrl-C into death
    by SIGINT (status -2): measured in 3 of 10 runs interrupted while Exudyn builds the system
    (CPython remembers a KeyboardInterrupt seen in code run through its C API as unhandled). The
    files are complete by then, and the output lock goes with the process."""
    import os

    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BrokenPipeError:  # output piped into head & co.
        return 0
    except KeyboardInterrupt:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # first thing: a further SIGINT must not kill the exit
        try:
            if args.debug:
                raise
            print("exudyn-drive: interrupted; files already in place are complete, nothing half-written was left",
                  file=sys.stderr)
            if argv is None:  # the program itself: leave with 130 now
                _exit_now(130)
            return 130
        finally:  # called in-process (argv given: scripts, tests): the caller's Ctrl-C works again
            signal.signal(signal.SIGINT, previous)
    except DriveInputError as e:
        if args.debug:
            raise
        for line in str(e).splitlines():
            print(f"exudyn-drive: error: {line}", file=sys.stderr)
        return 2
    except OSError as e:  # a file the command reads or writes (disk full, permissions, ...)
        if args.debug:
            raise
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        print(f"exudyn-drive: error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except MemoryError:
        if args.debug:
            raise
        print("exudyn-drive: error: out of memory; lower --t-end or --rate (or the number of cases)", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
