"""Command-line options shared by the scenario scripts (kept out of the way of the physics)."""
import argparse
from pathlib import Path


def options(description: str, default_out: str) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--t-end", type=float, default=0.2, help="simulated time after the fault [s]")
    ap.add_argument("--engine", choices=("exudyn", "matrix"), default="exudyn")
    ap.add_argument("--out", type=Path, default=Path("out") / default_out, help="output folder")
    return ap.parse_args()
