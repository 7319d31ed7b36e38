"""``exudyn-drive campbell``: the drive's Campbell diagram over speed (`studies.campbell`).

``add_command(subparsers)`` adds the subcommand to the main parser (`exudyn_drive.cli`).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from .errors import DriveInputError
from .studies.campbell import (DEFAULT_F_MAX_HZ, DEFAULT_SPEED_RANGE_KMH, DEFAULT_ZETA_MAX, LINE_NAMES,
                               creepage_fraction, drive_campbell, speed_grid)
from .studies.options import add_output

__all__ = ["add_command"]


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number") from None


def add_command(sub) -> None:
    lo, hi, n = DEFAULT_SPEED_RANGE_KMH
    sp = sub.add_parser(
        "campbell", help="Campbell diagram of the drive: damped eigenfrequencies and damping over speed",
        description="Damped eigenfrequencies and damping ratios of eq. (27) over the forward speed, the creep "
                    "coefficients, the spins and s0 (the same fraction of the adhesion maximum at every speed) "
                    "following the speed; branches followed by MAC, labelled, with their whirl; excitation lines "
                    "rotor 1x, wheelset 1x, the fault torque and the gear mesh (with tooth numbers); their "
                    "crossings with the branches, the lightly damped ones printed. Writes campbell.png, "
                    "campbell_branches.csv, campbell_lines.csv, campbell_crossings.csv.")
    sp.add_argument("--params", type=Path, metavar="FILE",
                    help="parameter file (TOML) overriding the default data; only the keys it names")
    sp.add_argument("--speed-kmh", "--speeds-kmh", dest="speed_range", type=_number, nargs=3,
                    metavar=("MIN", "MAX", "N"), default=None,
                    help=f"N equally spaced speeds from MIN to MAX [km/h] (default {lo:g} {hi:g} {n}); a MIN below "
                         "adhesion.speed_min (5 km/h) is lifted to it: the creep coefficients f_ij / v are singular "
                         "at v = 0 and the adhesion characteristic starts there")
    sp.add_argument("--f-max", type=_number, default=DEFAULT_F_MAX_HZ, metavar="HZ",
                    help=f"follow the oscillatory modes below HZ at the first speed (default {DEFAULT_F_MAX_HZ:g})")
    sp.add_argument("--zeta-max", type=_number, default=DEFAULT_ZETA_MAX, metavar="ZETA",
                    help=f"a crossing is lightly damped below this damping ratio (default {DEFAULT_ZETA_MAX:g}: "
                         "amplification factor 1/(2 zeta) above 2.5, API 684)")
    sp.add_argument("--no-refine", action="store_true",
                    help="crossings by linear interpolation on the speed grid instead of root finding (faster)")
    sp.add_argument("--json", type=Path, metavar="FILE", help="also write the diagram and the crossings as JSON")
    add_output(sp, "out/campbell")
    sp.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    sp.set_defaults(func=cmd_campbell)


def _check(args: argparse.Namespace) -> None:
    if not (math.isfinite(args.f_max) and args.f_max > 0):
        raise DriveInputError(f"option --f-max = {args.f_max:g}: expected a positive frequency in Hz")
    if not (math.isfinite(args.zeta_max) and 0 < args.zeta_max <= 1):
        raise DriveInputError(f"option --zeta-max = {args.zeta_max:g}: expected a damping ratio in (0, 1]")


def cmd_campbell(args: argparse.Namespace) -> int:
    from .files import check_output_file, prepare_output_dir
    from .parameters import load_parameters
    from .studies.campbell_files import write_campbell

    _check(args)
    if args.json:
        check_output_file(args.json, "--json")
    params = load_parameters(args.params)
    lo, hi, n = args.speed_range or DEFAULT_SPEED_RANGE_KMH
    speeds = speed_grid(params, lo, hi, n)
    out = prepare_output_dir(args.out, args.overwrite)
    if speeds[0] > lo:
        print(f"note: the diagram starts at adhesion.speed_min = {speeds[0]:g} km/h, not {lo:g} km/h (the creep "
              "coefficients b_ij = f_ij / v are singular at v = 0)")
    print(f"Campbell diagram: {len(speeds)} speeds {speeds[0]:g}-{speeds[-1]:g} km/h, s0 = "
          f"{creepage_fraction(params):.4g} s_max(v), modes below {args.f_max:g} Hz, gyroscopic terms "
          f"{'on' if params.model.gyroscopic else 'off'} ...", flush=True)
    t0 = time.perf_counter()

    def progress(count: int) -> None:
        if sys.stderr.isatty():
            print(f"\r  {count} eigenvalue problems solved", end="", file=sys.stderr, flush=True)

    d = drive_campbell(params, speeds, f_max_hz=args.f_max, zeta_max=args.zeta_max, refine=not args.no_refine,
                       progress=progress)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    title = (f"Campbell diagram of the drive ({params.meta.name} data, gyroscopic terms "
             f"{'on' if d.gyroscopic else 'off'}, s0 = {creepage_fraction(params):.3g} s_max(v))")
    paths = write_campbell(d, params, out, title, figure=not args.no_figures, json_path=args.json)
    light = d.lightly_damped_crossings
    print(f"done in {time.perf_counter() - t0:.1f} s: {d.n_branches} branches, {len(d.crossings)} crossings with "
          f"the excitation lines, {len(light)} lightly damped (zeta < {d.zeta_max:g}):")
    print("  line          speed [km/h]  freq. [Hz]  zeta [-]  whirl     mode")
    for c in light:
        print(f"  {LINE_NAMES.get(c.line, c.line):12s}  {c.speed_kmh:12.2f}  {c.frequency_hz:10.2f}  "
              f"{c.damping_ratio:8.4f}  {c.whirl:8s}  {c.label}")
    print(f"wrote {len(paths)} files: " + ", ".join(str(p) for p in paths))
    return 0
