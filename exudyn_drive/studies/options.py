"""The command-line vocabulary shared by ``run``, ``validate``, ``sweep`` and the maps.

One name, one meaning, one check for every option that more than one command has:

- ``--params FILE``, ``--s0 S``, ``--speed-kmh V``: the parameter file and the operating point
  (one value for a run, a list for the sweeps).
- ``--engine exudyn|matrix``, ``--mesh backlash|linear``, ``--solver exact|implicit`` (matrix
  engine), ``--modes M|full`` (master modes of the condensed model, matrix engine).
- ``--t-end T`` [s], ``--rate HZ`` the output rate [1/s] (output interval 1/rate), ``--h DT`` the
  integration step [s] of the fixed-step integrators (Exudyn, ``--solver implicit``; the exact
  propagator has none), default 1e-5 s, or the largest step below it that divides the output interval.
- ``--out DIR``, ``--overwrite``.

Every check raises `DriveInputError` with one line naming the option, the value and what was
expected; the command line prints it and exits with status 2.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

from ..errors import DriveInputError
from ..files.folder import user_entries
from .cases import DEFAULT_H
from .limits import MAX_SAMPLES
from .store import is_sweep_folder


ENGINE_CHOICES = ("exudyn", "matrix")
ENGINE_HELP = {  # why each command defaults to its engine
    "exudyn": "one run of the tool's main model, the multibody one",
    "matrix": "a sweep runs hundreds of cases, and the matrix engine's exact propagator on the condensed "
              "model is the fast one",
}


def modes_arg(text: str) -> int | str:
    """``--modes``: a number M of master modes (187: the complete modal basis), or 'full' (the 187
    physical coordinates, no modal transformation)."""
    if text in ("full", "none"):
        return "full"
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a number of master modes or 'full'") from None


def out_arg(text: str) -> Path:
    """``--out``: a folder name; an empty one is refused (it would silently mean the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("'': expected a folder name ('.' for the current folder)")
    return Path(text)


def phase_arg(text: str):
    """``--phase``: Omega dt in rad, 'continuous', or 'data' (the data's short_circuit.phase)."""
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


class GridValues(argparse.Action):
    """``nargs="+"`` values of a sweep's grid: a repeated option adds to them (argparse's own keeps the last
    only), and a value given twice counts once (the grid has each case once)."""

    def __call__(self, parser, namespace, values, option_string=None):
        current = getattr(namespace, self.dest, None)
        current = [] if current is None or current is self.default else list(current)
        for v in values:
            if v not in current:
                current.append(v)
        setattr(namespace, self.dest, current)


def add_operating_point(sp: argparse.ArgumentParser, many: bool = False, speeds_default=None) -> None:
    """``--params``, ``--s0``, ``--speed-kmh``; ``many``: lists of values (the sweeps' grid)."""
    sp.add_argument("--params", type=Path, metavar="FILE",
                    help="parameter file (TOML) overriding the default data; only the keys it names")
    if not many:
        sp.add_argument("--s0", type=float, metavar="S",
                        help="longitudinal creepage before the fault [-] (default: from the data)")
        sp.add_argument("--speed-kmh", type=float, metavar="V", help="forward speed [km/h] (default: from the data)")
        return
    sp.add_argument("--speed-kmh", type=float, nargs="+", action=GridValues, metavar="V", required=speeds_default is None,
                    default=None if speeds_default is None else list(speeds_default),
                    help="forward speeds [km/h]" + ("" if speeds_default is None else
                                                    " (default " + " ".join(f"{v:g}" for v in speeds_default) + ")"))


def add_simulation(sp: argparse.ArgumentParser, engine_default: str, modes_default: int | None) -> None:
    """``--engine --mesh --solver --modes --t-end --rate --h`` (``--phase`` is the sweeps' own)."""
    sp.add_argument("--engine", choices=ENGINE_CHOICES, default=engine_default,
                    help=f"exudyn: the multibody model; matrix: the plain-matrix reference (default {engine_default}: "
                         f"{ENGINE_HELP[engine_default]})")
    sp.add_argument("--mesh", choices=("backlash", "linear"), default="backlash",
                    help="gear mesh: three-regime backlash law or linear (default backlash)")
    sp.add_argument("--solver", choices=("exact", "implicit"), default=None,
                    help="matrix engine: exact event-driven propagator (default) or implicit Newmark")
    what = "full, all 187 coordinates" if modes_default is None else f"{modes_default}"
    sp.add_argument("--modes", type=modes_arg, default=None, metavar="M|full",
                    help=f"matrix engine: condensed model with M master modes (eq. 36-38) or 'full' "
                         f"(default {what}; the Exudyn engine runs the full model)")
    sp.add_argument("--t-end", type=float, default=0.2, metavar="T", help="simulated time after the fault [s] "
                                                                            "(default 0.2)")
    sp.add_argument("--rate", type=float, default=1e4, metavar="HZ", help="output rate [1/s] (default 10 kHz)")
    add_h(sp)


def add_h(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--h", type=float, default=None, metavar="DT",
                    help=f"integration step [s] of Exudyn and of --solver implicit, dividing 1/rate into whole steps "
                         f"(default {DEFAULT_H:g}, or the largest step below it that divides 1/rate; the exact "
                         "propagator has none)")


def add_output(sp: argparse.ArgumentParser, default_out: str, sweep: bool = False) -> None:
    """``--out``, ``--overwrite`` (a sweep folder is resumed; --overwrite recomputes its cases)."""
    if sweep:
        sp.add_argument("--out", type=out_arg, default=Path(default_out), metavar="DIR",
                        help=f"output folder (default {default_out}); an existing sweep folder is resumed: only "
                             "the missing cases are computed")
        sp.add_argument("--overwrite", action="store_true",
                        help="compute every case again and replace the files (also in a folder that is not a sweep's)")
        return
    sp.add_argument("--out", type=out_arg, default=Path(default_out), metavar="DIR",
                    help=f"output folder (default {default_out})")
    sp.add_argument("--overwrite", action="store_true", help="replace the files of an existing output folder")


def check_t_end(t_end: float) -> float:
    if not (math.isfinite(t_end) and 0 < t_end < 1e3):
        raise DriveInputError(f"option --t-end = {t_end:g}: expected a positive duration in s (below 1000 s)")
    return t_end


def output_step(rate: float, t_end: float) -> float:
    """The output interval 1/rate [s], after checking ``--t-end`` and ``--rate``."""
    check_t_end(t_end)
    if not (math.isfinite(rate) and rate > 0) or rate * t_end > MAX_SAMPLES:
        raise DriveInputError(f"option --rate = {rate:g}: expected a positive output rate in 1/s with at most "
                              f"{MAX_SAMPLES:.0e} samples in all (t_end x rate = {rate * t_end:g})")
    if rate * t_end < 1:
        raise DriveInputError(f"option --rate = {rate:g}: expected at least one output interval in t_end = "
                              f"{t_end:g} s (rate >= 1/t_end)")
    return 1.0 / rate


def resolve_modes(modes: int | str | None, engine: str, default: int | None) -> int | None:
    """``--modes`` as the engines take it: None = all 187 coordinates."""
    if modes is None:
        return default if engine == "matrix" else None
    return None if modes == "full" else modes


def check_out(out: Path, overwrite: bool, sweep: bool = False) -> None:
    """Refuse an output path that is a file, or (sweeps) a foreign non-empty folder without --overwrite."""
    if out.exists() and not out.is_dir():
        raise DriveInputError(f"option --out = {str(out)!r}: exists and is not a folder")
    if sweep and not overwrite and out.is_dir() and user_entries(out) and not is_sweep_folder(out):
        raise DriveInputError(f"option --out = {str(out)!r}: exists, is not empty and is not a sweep folder "
                              "(no cases/ in it); choose another folder or pass --overwrite")
