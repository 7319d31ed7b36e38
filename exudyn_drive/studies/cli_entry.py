"""The ``sweep``, ``stability-map`` and ``load-map`` subcommands of ``exudyn-drive``.

``add_commands(subparsers)`` adds them to the main parser's subparsers (`exudyn_drive.cli`);
their options are the shared vocabulary of `options`. Every handler takes the parsed
namespace, raises `DriveInputError` with a one-line message naming the option for bad input,
prints progress (a bar on stderr), ends by printing what it wrote, and returns the exit status
(0, or 1 when cases failed or are still missing).
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from ..errors import DriveInputError
from ..files import output_lock
from .cases import DEFAULT_MODES, SweepConfig, check_case, check_in_characteristic, grid, load_overrides
from .executors import check_execution
from .limits import MAX_CASES, check_cases
from .loadmap import DEFAULT_S0_RANGE as LOAD_MAP_S0_RANGE
from .loadmap import DEFAULT_SPEEDS_KMH as LOAD_MAP_SPEEDS_KMH
from .options import (GridValues, add_operating_point, add_output, add_simulation, check_out, output_step, phase_arg,
                      resolve_modes)
from .stability import DEFAULT_S0_RANGE as STABILITY_MAP_S0_RANGE
from .stability import DEFAULT_SPEEDS_KMH as STABILITY_MAP_SPEEDS_KMH

__all__ = ["add_commands"]


def _add_execution(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--workers", type=int, default=1, metavar="N",
                    help="worker processes (local pool or dask-local); 1 = serial in this process")
    sp.add_argument("--cluster", default="local", metavar="local|dask-local|dask:ADDRESS",
                    help="where the cases run: this machine (default), a Dask LocalCluster, or the Dask "
                         "scheduler at ADDRESS (e.g. dask:tcp://head:8786; docs/sweeps.md)")
    sp.add_argument("--max-cases", type=int, metavar="N", help="compute at most N missing cases, then stop")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_retry(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--retry-incomplete", action="store_true",
                    help="compute again the cases stored incomplete (a simulation that stopped early); by default "
                         "they are reused and reported with their reason")


def _add_phase(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--phase", type=phase_arg, nargs="+", action=GridValues, default=[None], metavar="P",
                    help="fault phase(s) Omega dt in rad, 'continuous', or 'data' (default: the data's)")


def _add_map_s0(sp: argparse.ArgumentParser, s0_range_default: tuple[float, float, int]) -> None:
    sp.add_argument("--s0", type=float, nargs="+", action=GridValues, metavar="S", help="creepages before the fault [-] "
                                                                     "(default: --s0-range)")
    sp.add_argument("--s0-range", type=float, nargs=3, metavar=("MIN", "MAX", "N"),
                    help="N log-spaced creepages (default {:g} {:g} {:d})".format(*s0_range_default))


def _s0_values(args, default: tuple[float, float, int]) -> list[float]:
    if args.s0 is not None and args.s0_range is not None:
        raise DriveInputError("options --s0 and --s0-range: give one of them")
    if args.s0 is not None:
        return list(args.s0)
    lo, hi, n = args.s0_range if args.s0_range is not None else default
    if not (0 < lo < hi < 0.5) or int(n) != n or not 1 <= n <= MAX_CASES:
        raise DriveInputError(f"option --s0-range = {lo:g} {hi:g} {n:g}: expected 0 < MIN < MAX < 0.5 and a whole "
                              f"N from 1 to {MAX_CASES}")
    return [float(x) for x in np.geomspace(lo, hi, int(n))]


def _check_common(args) -> None:
    check_execution(args.workers, args.cluster)
    if args.max_cases is not None and args.max_cases < 0:
        raise DriveInputError(f"option --max-cases = {args.max_cases}: expected a non-negative integer")
    if any(not (math.isfinite(v) and v > 0) for v in args.speed_kmh):
        raise DriveInputError(f"option --speed-kmh = {' '.join(f'{v:g}' for v in args.speed_kmh)}: expected "
                              "positive speeds in km/h")
    check_out(Path(args.out), args.overwrite, sweep=True)


def _load_config(args) -> SweepConfig:
    overrides, name = load_overrides(args.params)
    step = output_step(args.rate, args.t_end)
    cfg = SweepConfig(kind="load", engine=args.engine, mesh=args.mesh, solver=args.solver or "exact",
                      modes=resolve_modes(args.modes, args.engine, DEFAULT_MODES), t_end=args.t_end,
                      output_step=step, h=args.h, overrides=overrides, params_name=name)
    cfg.check()
    return cfg


def _describe(cfg: SweepConfig) -> str:
    how = f"engine {cfg.engine}, " + (f"{cfg.solver} solver, " if cfg.engine == "matrix" else "")
    return how + (f"{cfg.mesh} mesh, {'full 187 DOF' if cfg.modes is None else f'{cfg.modes} modes'}, "
                  f"t_end = {cfg.t_end:g} s")


def _finish(rep, paths: list[Path]) -> int:
    """Print what was written and what is not finished; 0 if every case finished complete, else 1."""
    out = rep.out
    print(f"wrote {len(rep.computed)} new case files to {out / 'cases'}/ "
          f"({len(rep.finished)}/{len(rep.case_ids)} cases finished) and "
          + ", ".join(str(p.relative_to(out)) if p.is_relative_to(out) else str(p) for p in paths) + f" in {out}/")
    if rep.incomplete:
        print(f"{len(rep.incomplete)} cases incomplete (the simulation stopped early; stored with the reason, "
              "--retry-incomplete computes them again):")
        for cid, why in list(rep.incomplete.items())[:5]:
            print(f"  {cid}: {why}")
        if len(rep.incomplete) > 5:
            print(f"  ... and {len(rep.incomplete) - 5} more (results.csv: status, message)")
    if rep.failed:
        print(f"{len(rep.failed)} cases failed (rerun to retry them): " + ", ".join(list(rep.failed)[:5]))
    elif rep.missing:
        print(f"{len(rep.missing)} cases still missing; rerun the same command to continue")
    return 0 if rep.complete else 1


def cmd_sweep(args: argparse.Namespace) -> int:
    from .loadmap import evaluate_load
    from .sweep import run_sweep

    _check_common(args)
    check_cases(len(args.speed_kmh) * len(args.s0) * len(args.phase))
    cfg = _load_config(args)
    cases = grid(args.speed_kmh, args.s0, args.phase)
    for c in cases:
        check_case(c)  # before the output folder is touched
    print(f"sweep of {len(cases)} cases: {len(args.speed_kmh)} speeds x {len(args.s0)} creepages x "
          f"{len(args.phase)} phases; {_describe(cfg)}", flush=True)
    with output_lock(args.out):
        rep = run_sweep(cases, cfg, evaluate_load, args.out, workers=args.workers, cluster=args.cluster,
                        max_cases=args.max_cases, resume=not args.overwrite, retry_incomplete=args.retry_incomplete,
                        progress=not args.no_progress)
    return _finish(rep, [rep.csv_path])


def cmd_load_map(args: argparse.Namespace) -> int:
    from .loadmap import load_map

    _check_common(args)
    s0 = _s0_values(args, LOAD_MAP_S0_RANGE)
    check_cases(len(args.speed_kmh) * len(s0) * len(args.phase))
    cfg = _load_config(args)
    check_in_characteristic(grid(args.speed_kmh, s0), cfg.overrides, "--s0" if args.s0 is not None else "--s0-range")
    print(f"load map: {len(args.speed_kmh)} speeds x {len(s0)} creepages x {len(args.phase)} phases; "
          f"{_describe(cfg)}", flush=True)
    rep, paths = load_map(args.speed_kmh, s0, args.phase, out=args.out, config=cfg, workers=args.workers,
                          cluster=args.cluster, figures=not args.no_figures, progress=not args.no_progress,
                          max_cases=args.max_cases, resume=not args.overwrite, retry_incomplete=args.retry_incomplete)
    return _finish(rep, [rep.csv_path, *paths])


def cmd_stability_map(args: argparse.Namespace) -> int:
    from .stability import stability_map
    from .store import read_csv

    _check_common(args)
    s0 = _s0_values(args, STABILITY_MAP_S0_RANGE)
    check_cases(len(args.speed_kmh) * len(s0))
    overrides, name = load_overrides(args.params)
    check_in_characteristic(grid(args.speed_kmh, s0), overrides, "--s0" if args.s0 is not None else "--s0-range")
    print(f"stability map: {len(args.speed_kmh)} speeds x {len(s0)} creepages, damped eigenvalues of the "
          f"187-DOF model ({name} data)", flush=True)
    rep, paths = stability_map(args.speed_kmh, s0, out=args.out, overrides=overrides, params_name=name,
                               workers=args.workers, cluster=args.cluster, figures=not args.no_figures,
                               progress=not args.no_progress, max_cases=args.max_cases, resume=not args.overwrite)
    bpath = args.out / "stability_boundary.csv"
    if bpath.exists():
        for b in read_csv(bpath):
            d = b.get("divergence_boundary_s0 [-]")
            print(f"  v = {b['speed [km/h]']:g} km/h: adhesion maximum s_max = {b['s_max [-]']:.5f}, "
                  f"unstable from s0 = " + (f"{d:.5f} (grid, interpolated)" if isinstance(d, float) else
                                            str(b.get("divergence_first_unstable_s0 [-]") or "-")))
    return _finish(rep, [rep.csv_path, *paths])


def add_commands(subparsers) -> None:
    """Add ``sweep``, ``load-map`` and ``stability-map`` to the ``exudyn-drive`` subparsers."""
    sp = subparsers.add_parser("sweep", help="simulate the fault over a grid of operating points (restartable)",
                               description="Simulate the fault for every speed x creepage x phase; one JSON "
                                           "per case in DIR/cases/, gathered in DIR/results.csv. A killed sweep "
                                           "rerun with the same options computes only the missing cases. "
                                           f"Default: the matrix engine on the condensed model ({DEFAULT_MODES} "
                                           "master modes, exact propagator), the fast one for many cases.")
    add_operating_point(sp, many=True)
    sp.add_argument("--s0", type=float, nargs="+", action=GridValues, required=True, metavar="S",
                    help="creepages before the fault [-]")
    _add_phase(sp)
    add_simulation(sp, engine_default="matrix", modes_default=DEFAULT_MODES)
    _add_execution(sp)
    _add_retry(sp)
    add_output(sp, "out/sweep", sweep=True)
    sp.set_defaults(func=cmd_sweep)

    sp = subparsers.add_parser("load-map", help="peaks of the drive loads and mesh events over (v, s0, phase)",
                               description="Dynamic-load map: peaks of the mesh force, silent-block, bearing, "
                                           "ring-torsion and clutch loads, mesh openings and impacts; CSV, worst "
                                           "cases, heat maps. Default: the matrix engine on the condensed model "
                                           f"({DEFAULT_MODES} master modes, exact propagator), the fast one for "
                                           "many cases.")
    add_operating_point(sp, many=True, speeds_default=LOAD_MAP_SPEEDS_KMH)
    _add_map_s0(sp, LOAD_MAP_S0_RANGE)
    _add_phase(sp)
    add_simulation(sp, engine_default="matrix", modes_default=DEFAULT_MODES)
    _add_execution(sp)
    _add_retry(sp)
    add_output(sp, "out/load_map", sweep=True)
    sp.add_argument("--no-figures", action="store_true", help="skip the PNG heat maps")
    sp.set_defaults(func=cmd_load_map)

    sp = subparsers.add_parser("stability-map", help="largest real part of the damped eigenvalues over (v, s0)",
                               description="Stability map of eq. (27): largest real part (rolling angle "
                                           "excluded), least damped oscillatory mode, adhesion maximum; CSV and "
                                           "heat map. No simulation: the eigenvalues of the full 187-DOF model.")
    add_operating_point(sp, many=True, speeds_default=STABILITY_MAP_SPEEDS_KMH)
    _add_map_s0(sp, STABILITY_MAP_S0_RANGE)
    _add_execution(sp)
    add_output(sp, "out/stability_map", sweep=True)
    sp.add_argument("--no-figures", action="store_true", help="skip the PNG heat map")
    sp.set_defaults(func=cmd_stability_map)
