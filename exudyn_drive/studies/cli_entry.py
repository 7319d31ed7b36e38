"""The ``sweep``, ``stability-map`` and ``load-map`` subcommands, for ``exudyn-drive``.

``add_commands(subparsers)`` adds them to the main parser's subparsers; every handler takes the
parsed namespace, raises ValueError with a one-line message naming the option for bad input,
prints progress (a bar on stderr), ends by printing what it wrote, and returns the exit status
(0, or 1 when cases failed or are still missing). Standalone: ``python -m
exudyn_drive.studies.cli_entry sweep ...``.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from .loadmap import DEFAULT_S0_RANGE as LOAD_MAP_S0_RANGE
from .stability import DEFAULT_S0_RANGE as STABILITY_MAP_S0_RANGE
from .sweep import DEFAULT_MODES


def _phase(text: str):
    if text in ("data", "default"):
        return None
    if text == "continuous":
        return "continuous"
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a phase in rad, 'continuous' or 'data'") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r}: expected a finite phase in rad")
    return x


def _modes(text: str):
    if text in ("full", "none", "187"):
        return "full"
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of master modes or 'full'") from None


def _add_execution(sp: argparse.ArgumentParser, out: str) -> None:
    sp.add_argument("--workers", type=int, default=1, metavar="N",
                    help="worker processes (local pool or dask-local); 1 = serial in this process")
    sp.add_argument("--cluster", default="local", metavar="local|dask-local|dask:ADDRESS",
                    help="where the cases run: this machine (default), a Dask LocalCluster, or the Dask "
                         "scheduler at ADDRESS (e.g. dask:tcp://head:8786; docs/sweeps.md)")
    sp.add_argument("--out", type=Path, default=Path(out), metavar="DIR",
                    help=f"output folder (default {out}); an existing sweep folder is resumed")
    sp.add_argument("--params", type=Path, metavar="FILE", help="parameter file (TOML) overriding the default data")
    sp.add_argument("--max-cases", type=int, metavar="N", help="compute at most N missing cases, then stop")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar")
    sp.add_argument("--debug", action="store_true", help="show tracebacks")


def _add_simulation(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--phase", type=_phase, nargs="+", default=[None], metavar="P",
                    help="fault phase(s) Omega dt in rad, 'continuous', or 'data' (default: the data's)")
    sp.add_argument("--engine", choices=("matrix", "exudyn"), default="matrix")
    sp.add_argument("--mesh", choices=("backlash", "linear"), default="backlash")
    sp.add_argument("--solver", choices=("exact", "implicit"), default="exact")
    sp.add_argument("--modes", type=_modes, default=None, metavar="M",
                    help=f"master modes of the condensed model (matrix engine; default {DEFAULT_MODES}); 'full' for 187 DOF "
                         "(the Exudyn engine always runs the full model)")
    sp.add_argument("--t-end", type=float, default=0.2, metavar="T", help="simulated time after the fault [s]")
    sp.add_argument("--rate", type=float, default=1e4, metavar="HZ", help="output rate [1/s] (default 10 kHz)")


def _s0_values(args, default: tuple[float, float, int]) -> list[float]:
    if args.s0 is not None and args.s0_range is not None:
        raise ValueError("options --s0 and --s0-range: give one of them")
    if args.s0 is not None:
        return list(args.s0)
    lo, hi, n = args.s0_range if args.s0_range is not None else default
    if not (0 < lo < hi < 0.5) or int(n) != n or n < 1:
        raise ValueError(f"option --s0-range = {lo:g} {hi:g} {n:g}: expected 0 < MIN < MAX < 0.5 and a whole N >= 1")
    return [float(x) for x in np.geomspace(lo, hi, int(n))]


def _check_common(args) -> None:
    if args.workers < 1:
        raise ValueError(f"option --workers = {args.workers}: expected a positive integer")
    if args.max_cases is not None and args.max_cases < 0:
        raise ValueError(f"option --max-cases = {args.max_cases}: expected a non-negative integer")
    if any(not (math.isfinite(v) and v > 0) for v in args.speeds_kmh):
        raise ValueError(f"option --speeds-kmh = {args.speeds_kmh}: expected positive speeds in km/h")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"option --out = {str(out)!r}: exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not (out / "cases").is_dir():
        raise ValueError(f"option --out = {str(out)!r}: exists, is not empty and is not a sweep folder "
                         "(no cases/ in it); choose another folder")


def _config(args, kind: str):
    from .sweep import DEFAULT_MODES, SweepConfig, load_overrides

    overrides, name = load_overrides(args.params)
    if kind == "stability":
        return SweepConfig(kind="stability", modes=None, overrides=overrides, params_name=name)
    if not (math.isfinite(args.rate) and args.rate > 0):
        raise ValueError(f"option --rate = {args.rate}: expected a positive output rate in 1/s")
    modes = args.modes  # None: not given; "full": 187 DOF
    if modes is None:
        modes = DEFAULT_MODES if args.engine == "matrix" else None
    elif modes == "full":
        modes = None
    cfg = SweepConfig(kind="load", engine=args.engine, mesh=args.mesh, solver=args.solver, modes=modes,
                      t_end=args.t_end, h=1.0 / args.rate, overrides=overrides, params_name=name)
    cfg.check()
    return cfg


def _describe(cfg) -> str:
    how = f"engine {cfg.engine}, " + (f"{cfg.solver} solver, " if cfg.engine == "matrix" else "")
    return how + (f"{cfg.mesh} mesh, {'full 187 DOF' if cfg.modes is None else f'{cfg.modes} modes'}, "
                  f"t_end = {cfg.t_end:g} s")


def _finish(rep, paths: list[Path]) -> int:
    out = rep.out
    files = [p for p in paths]
    print(f"wrote {len(rep.computed)} new case files to {out / 'cases'}/ "
          f"({len(rep.case_ids) - len(rep.missing)}/{len(rep.case_ids)} cases finished) and "
          + ", ".join(str(p.relative_to(out)) if p.is_relative_to(out) else str(p) for p in files) + f" in {out}/")
    if rep.failed:
        print(f"{len(rep.failed)} cases failed (rerun to retry them): " + ", ".join(list(rep.failed)[:5]))
    elif rep.missing:
        print(f"{len(rep.missing)} cases still missing; rerun the same command to continue")
    return 0 if rep.complete else 1


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import grid, run_sweep

    _check_common(args)
    cfg = _config(args, "load")
    cases = grid(args.speeds_kmh, args.s0, args.phase)
    print(f"sweep of {len(cases)} cases: {len(args.speeds_kmh)} speeds x {len(args.s0)} creepages x "
          f"{len(args.phase)} phases; {_describe(cfg)}", flush=True)
    rep = run_sweep(cases, cfg, args.out, workers=args.workers, cluster=args.cluster, max_cases=args.max_cases,
                    progress=not args.no_progress)
    return _finish(rep, [rep.csv_path])


def cmd_load_map(args: argparse.Namespace) -> int:
    from .loadmap import load_map

    _check_common(args)
    s0 = _s0_values(args, LOAD_MAP_S0_RANGE)
    cfg = _config(args, "load")
    print(f"load map: {len(args.speeds_kmh)} speeds x {len(s0)} creepages x {len(args.phase)} phases; "
          f"{_describe(cfg)}", flush=True)
    rep, paths = load_map(args.speeds_kmh, s0, args.phase, out=args.out, config=cfg, workers=args.workers,
                          cluster=args.cluster, figures=not args.no_figures, progress=not args.no_progress,
                          max_cases=args.max_cases)
    return _finish(rep, [rep.csv_path, *paths])


def cmd_stability_map(args: argparse.Namespace) -> int:
    from .stability import stability_map

    _check_common(args)
    s0 = _s0_values(args, STABILITY_MAP_S0_RANGE)
    cfg = _config(args, "stability")
    print(f"stability map: {len(args.speeds_kmh)} speeds x {len(s0)} creepages, damped eigenvalues of the "
          f"187-DOF model ({cfg.params_name} data)", flush=True)
    rep, paths = stability_map(args.speeds_kmh, s0, out=args.out, overrides=cfg.overrides,
                               params_name=cfg.params_name, workers=args.workers, cluster=args.cluster,
                               figures=not args.no_figures, progress=not args.no_progress,
                               max_cases=args.max_cases)
    bpath = args.out / "stability_boundary.csv"
    if bpath.exists():
        from .sweep import read_csv

        for b in read_csv(bpath):
            d = b.get("divergence_boundary_s0 [-]")
            print(f"  v = {b['speed [km/h]']:g} km/h: adhesion maximum s_max = {b['s_max [-]']:.5f}, "
                  f"unstable from s0 = " + (f"{d:.5f} (grid, interpolated)" if isinstance(d, float) else
                                            str(b.get("divergence_first_unstable_s0 [-]") or "-")))
    return _finish(rep, [rep.csv_path, *paths])


def _add_map_grid(sp, speeds_kmh, s0_range_default: tuple[float, float, int]) -> None:
    """The speed x creepage grid options of the two maps."""
    sp.add_argument("--speeds-kmh", type=float, nargs="+", default=list(speeds_kmh), metavar="V")
    sp.add_argument("--s0", type=float, nargs="+", metavar="S", help="creepages (default: --s0-range)")
    sp.add_argument("--s0-range", type=float, nargs=3, metavar=("MIN", "MAX", "N"),
                    help="N log-spaced creepages (default {:g} {:g} {:d})".format(*s0_range_default))


def add_commands(subparsers) -> None:
    """Add ``sweep``, ``stability-map`` and ``load-map`` to the ``exudyn-drive`` subparsers."""
    from .loadmap import DEFAULT_SPEEDS_KMH

    sp = subparsers.add_parser("sweep", help="simulate the fault over a grid of operating points (restartable)",
                               description="Simulate the fault for every speed x creepage x phase; one JSON "
                                           "per case in DIR/cases/, gathered in DIR/results.csv. A killed sweep "
                                           "rerun with the same options computes only the missing cases.")
    sp.add_argument("--speeds-kmh", type=float, nargs="+", required=True, metavar="V", help="speeds [km/h]")
    sp.add_argument("--s0", type=float, nargs="+", required=True, metavar="S", help="creepages before the fault [-]")
    _add_simulation(sp)
    _add_execution(sp, "out/sweep")
    sp.set_defaults(func=cmd_sweep)

    sp = subparsers.add_parser("load-map", help="peaks of the drive loads and mesh events over (v, s0, phase)",
                               description="Dynamic-load map: peaks of the mesh force, silent-block, bearing, "
                                           "ring-torsion and clutch loads, mesh openings and impacts; CSV, worst "
                                           "cases, heat maps.")
    _add_map_grid(sp, DEFAULT_SPEEDS_KMH, LOAD_MAP_S0_RANGE)
    _add_simulation(sp)
    _add_execution(sp, "out/load_map")
    sp.add_argument("--no-figures", action="store_true", help="skip the PNG heat maps")
    sp.set_defaults(func=cmd_load_map)

    sp = subparsers.add_parser("stability-map", help="largest real part of the damped eigenvalues over (v, s0)",
                               description="Stability map of eq. (27): largest real part (rolling angle "
                                           "excluded), least damped oscillatory mode, adhesion maximum; CSV and "
                                           "heat map.")
    _add_map_grid(sp, DEFAULT_SPEEDS_KMH, STABILITY_MAP_S0_RANGE)
    _add_execution(sp, "out/stability_map")
    sp.add_argument("--no-figures", action="store_true", help="skip the PNG heat map")
    sp.set_defaults(func=cmd_stability_map)
