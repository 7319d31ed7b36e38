"""Command-line options shared by the scenario scripts (kept out of the way of the physics)."""
import argparse
import math
from pathlib import Path


def _duration(text: str) -> float:
    x = float(text)
    if not (math.isfinite(x) and 0 < x < 1e3):
        raise argparse.ArgumentTypeError(f"{text}: expected a positive duration in s (below 1000 s)")
    return x


def options(description: str, default_out: str, engine: bool = True) -> argparse.Namespace:
    """--t-end, --out, and --engine unless the script runs both engines itself (``engine=False``); a bad
    value is argparse's one-line error (exit 2) before anything is computed or written."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--t-end", type=_duration, default=0.2, help="simulated time after the fault [s]")
    if engine:
        ap.add_argument("--engine", choices=("exudyn", "matrix"), default="exudyn")
    ap.add_argument("--out", type=Path, default=Path("out") / default_out, help="output folder")
    args = ap.parse_args()
    if (args.out.exists() and not args.out.is_dir()) or any(p.exists() and not p.is_dir() for p in args.out.parents):
        ap.error(f"argument --out: {str(args.out)!r} is (or lies under) a file, expected a folder")
    return args
