"""Command-line options shared by the scenario scripts (kept out of the way of the physics)."""
import argparse
from pathlib import Path


def options(description: str, default_out: str, engine: bool = True) -> argparse.Namespace:
    """--t-end, --out, and --engine unless the script runs both engines itself (``engine=False``)."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--t-end", type=float, default=0.2, help="simulated time after the fault [s]")
    if engine:
        ap.add_argument("--engine", choices=("exudyn", "matrix"), default="exudyn")
    ap.add_argument("--out", type=Path, default=Path("out") / default_out, help="output folder")
    return ap.parse_args()
