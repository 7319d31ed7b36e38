"""Command line: ``exudyn-drive run | validate | modes | condensation | bench | sweep | stability-map | load-map | params``.

A user error (bad parameter file, bad option) prints one line per problem and exits with
status 2; ``--debug`` shows the traceback instead.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .parameters import ParameterError, load_parameters, parameter_table
from .files import OutputError


class UserError(Exception):
    """An error in what the user gave: printed as one line, exit status 2."""


def _add_common(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--params", type=Path, metavar="FILE",
                    help="parameter file (TOML) overriding the default data; only the keys it names")
    sp.add_argument("--s0", type=float, help="longitudinal creepage before the fault (default: from the data)")
    sp.add_argument("--speed-kmh", type=float, help="forward speed in km/h (default: from the data)")
    sp.add_argument("--debug", action="store_true", help="show tracebacks")


def _model(args: argparse.Namespace):
    from .drive import DriveModel

    params = load_parameters(args.params)
    ad = params.adhesion
    if args.s0 is not None and not 0 < args.s0 <= ad.creepage_max:
        raise UserError(f"option --s0 = {args.s0:g}: outside the adhesion characteristic, expected "
                        f"0 < s0 <= {ad.creepage_max:g}")
    if args.speed_kmh is not None and not ad.speed_min * 3.6 <= args.speed_kmh <= ad.speed_max * 3.6:
        raise UserError(f"option --speed-kmh = {args.speed_kmh:g}: outside the adhesion characteristic, expected "
                        f"{ad.speed_min * 3.6:g} to {ad.speed_max * 3.6:g} km/h")
    speed = None if args.speed_kmh is None else args.speed_kmh / 3.6
    model = DriveModel.build(params, s0=args.s0, speed=speed)
    if model.on_falling_branch:
        print(f"warning: s0 = {model.s0:g} lies on the falling branch of the adhesion characteristic at "
              f"{model.speed * 3.6:g} km/h (mu' < 0): the creep damping is negative and the drive may be unstable; "
              "this is physics, not an error", file=sys.stderr)
    return model


def cmd_modes(args: argparse.Namespace) -> int:
    from .analysis.modes import modes_report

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


def cmd_run(args: argparse.Namespace) -> int:
    from .files import prepare_output_dir

    if not (args.t_end > 0 and args.t_end < 1e3):
        raise UserError(f"option --t-end = {args.t_end:g}: expected a positive duration in s (below 1000 s)")
    if not args.rate > 0 or args.rate * args.t_end > 5e7:
        raise UserError(f"option --rate = {args.rate:g}: expected a positive output rate in 1/s with at most 5e7 "
                        f"samples in all (t_end x rate = {args.rate * args.t_end:g})")
    if not 0 < args.h <= 1.0 / args.rate:
        raise UserError(f"option --h = {args.h:g}: expected a time step in s, positive and at most the output "
                        f"interval 1/rate = {1.0 / args.rate:g} s")
    if args.modes is not None and not 1 <= args.modes <= 187:
        raise UserError(f"option --modes = {args.modes}: expected 1 <= M <= 187")
    if args.cb_modes < 0:
        raise UserError(f"option --cb-modes = {args.cb_modes}: expected a number of modes >= 0")
    if args.engine == "matrix":
        for opt, val, default in (("--creep", args.creep, "linear"), ("--mesh-law", args.mesh_law, "symbolic"),
                                  ("--bodies", args.bodies, "full")):
            if val != default:
                raise UserError(f"option {opt} = {val}: only the Exudyn engine has it (--engine exudyn)")
    elif args.solver != "exact":
        raise UserError(f"option --solver = {args.solver}: only the matrix engine has it (--engine matrix)")
    if args.engine == "exudyn" and args.modes is not None:
        raise UserError("option --modes: the condensed model runs on the matrix engine (--engine matrix)")
    out = prepare_output_dir(args.out, args.overwrite)  # fail before the work, not after
    model = _model(args)
    what = "full 187 DOF" if args.modes is None else f"{args.modes} modes"
    if args.engine == "exudyn" and args.bodies == "craig_bampton":
        what = f"Craig-Bampton bodies, {args.cb_modes} fixed-interface modes each"
    solver = args.solver if args.engine == "matrix" else f"generalized-alpha h = {args.h:g} s, {args.mesh_law} mesh law"
    print(f"running the short circuit: engine {args.engine} ({solver}), {args.mesh} mesh, {what}, "
          f"t_end = {args.t_end} s ...", flush=True)
    if args.engine == "matrix":
        from .reference.run import run_matrix

        result = run_matrix(model, mesh=args.mesh, solver=args.solver, modes=args.modes, t_end=args.t_end,
                            output_step=1.0 / args.rate, h=args.h)
    else:
        from .multibody.solve import run_exudyn

        result = run_exudyn(model, mesh=args.mesh, t_end=args.t_end, h=args.h, output_step=1.0 / args.rate,
                            mesh_law=args.mesh_law, creep=args.creep, bodies=args.bodies, cb_modes=args.cb_modes)
    paths = result.write(out, overwrite=True, figures=not args.no_figures)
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
    from .files import prepare_output_dir

    out = prepare_output_dir(args.out, args.overwrite)
    model = _model(args)
    print("cross-validating the Exudyn model against the matrix reference ...", flush=True)
    rep = validate(model, out_dir=out, t_end=args.t_end, h=args.h)
    for c in rep["checks"]:
        flag = "pass" if c["pass"] else ("FAIL" if c["gates"] else "info")
        print(f"  [{flag}] {c['quantity']}: {c['max_rel_diff']:.3e} (tolerance {c['tolerance']:.1e})")
    print(f"{'PASS' if rep['passed'] else 'FAIL'}; wrote {out}/report.md, report.json, figures/")
    return 0 if rep["passed"] else 1


def cmd_condensation(args: argparse.Namespace) -> int:
    from .studies.condensation import condensation_study

    out = Path(args.out)
    from .files import prepare_output_dir

    prepare_output_dir(out, args.overwrite)
    model = _model(args)
    paths = condensation_study(model, out, modes=args.modes_list, horizons=args.horizons,
                               accuracy=args.accuracy, progress=print)
    print(f"wrote {len(paths)} files to {out}/: " + ", ".join(p.name for p in paths))
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import format_table, run_bench, write_json

    print("benchmark (medians of repeated runs in this process; compare ratios, not seconds) ...", flush=True)
    result = run_bench(quick=args.quick, repeats=args.repeats)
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


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="exudyn-drive", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    sp = sub.add_parser("modes", help="eigenfrequencies and damped eigenvalues at an operating point")
    _add_common(sp)
    sp.add_argument("--json", action="store_true", help="print the full result as JSON")
    sp.add_argument("--count", type=int, default=25, help="number of oscillatory modes in the table")
    sp.set_defaults(func=cmd_modes)
    sp = sub.add_parser("run", help="simulate the short circuit; write sensors.csv, summary.json, figures")
    _add_common(sp)
    sp.add_argument("--engine", choices=("exudyn", "matrix"), default="exudyn",
                    help="exudyn: the multibody model (default); matrix: the plain-matrix reference")
    sp.add_argument("--mesh", choices=("backlash", "linear"), default="backlash")
    sp.add_argument("--solver", choices=("exact", "implicit"), default="exact", help="matrix engine only")
    sp.add_argument("--h", type=float, default=1e-5, help="time step of the implicit solvers [s] (default 1e-5)")
    sp.add_argument("--mesh-law", choices=("symbolic", "python"), default="symbolic",
                    help="Exudyn engine: compiled (symbolic) or Python user function for the mesh")
    sp.add_argument("--creep", choices=("linear", "nonlinear"), default="linear",
                    help="Exudyn engine: linearized creep (eq. 22) or the full mu(s, v)")
    sp.add_argument("--bodies", choices=("full", "craig_bampton"), default="full",
                    help="Exudyn engine: full FE bodies or Craig-Bampton reduced ones (coupling nodes kept)")
    sp.add_argument("--cb-modes", type=int, default=8, help="fixed-interface modes per body for --bodies craig_bampton")
    sp.add_argument("--modes", type=int, metavar="M", help="condensed model with M master modes (eq. 36-38)")
    sp.add_argument("--t-end", type=float, default=0.2, help="simulated time after the fault [s]")
    sp.add_argument("--rate", type=float, default=1e4, help="output rate [1/s] (default 10 kHz)")
    sp.add_argument("--out", type=Path, default=Path("out/run"), help="output folder (default out/run)")
    sp.add_argument("--overwrite", action="store_true", help="replace the files of an existing output folder")
    sp.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    sp.set_defaults(func=cmd_run)
    sp = sub.add_parser("validate", help="cross-validate the Exudyn model against the matrix reference")
    _add_common(sp)
    sp.add_argument("--t-end", type=float, default=0.2)
    sp.add_argument("--h", type=float, default=1e-5, help="Exudyn time step [s]")
    sp.add_argument("--out", type=Path, default=Path("out/validate"))
    sp.add_argument("--overwrite", action="store_true")
    sp.set_defaults(func=cmd_validate)
    sp = sub.add_parser("condensation", help="the Fig. 8 study: error (39) against the number of modes")
    _add_common(sp)
    sp.add_argument("--modes-list", type=int, nargs="+", default=None, metavar="M",
                    help="numbers of master modes (default 20, 30, ..., 180, 187)")
    sp.add_argument("--horizons", type=float, nargs="+", default=[0.05, 0.1, 0.2], metavar="T")
    sp.add_argument("--accuracy", type=float, default=0.01, help="error (39) an analyst accepts (default 1 %%)")
    sp.add_argument("--out", type=Path, default=Path("out/condensation"))
    sp.add_argument("--overwrite", action="store_true")
    sp.set_defaults(func=cmd_condensation)
    sp = sub.add_parser("bench", help="time the engines; one table, ratios to the exact propagator")
    sp.add_argument("--quick", action="store_true", help="short events and one repeat (seconds, for CI)")
    sp.add_argument("--repeats", type=int, default=None)
    sp.add_argument("--json", type=Path, metavar="FILE", help="also write {case: {median_s, ratio_to_exact}}")
    sp.add_argument("--debug", action="store_true")
    sp.set_defaults(func=cmd_bench)
    from .studies.cli_entry import add_commands

    add_commands(sub)  # sweep, stability-map, load-map
    sp = sub.add_parser("params", help="list the parameter set with units, labels and sources")
    sp.add_argument("--params", type=Path, metavar="FILE")
    sp.add_argument("--debug", action="store_true")
    sp.set_defaults(func=cmd_params)
    return ap


def _raised_by_our_checks(e: BaseException) -> bool:
    """A ValueError raised by this package's own input checks (not by numpy, scipy, ... inside)."""
    tb = e.__traceback__
    last = None
    while tb is not None:
        last = tb
        tb = tb.tb_next
    return last is not None and Path(last.tb_frame.f_code.co_filename).resolve().is_relative_to(_PACKAGE_DIR)


_PACKAGE_DIR = Path(__file__).resolve().parent


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BrokenPipeError:  # output piped into head & co.
        return 0
    except KeyboardInterrupt:
        if getattr(args, "debug", False):
            raise
        print("exudyn-drive: interrupted; files already in place are complete, nothing half-written was left",
              file=sys.stderr)
        return 130
    except (ParameterError, UserError, OutputError, ValueError) as e:
        if getattr(args, "debug", False) or (type(e) is not ParameterError and isinstance(e, ValueError)
                                             and not _raised_by_our_checks(e)):
            raise
        for line in str(e).splitlines():
            print(f"exudyn-drive: error: {line}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
