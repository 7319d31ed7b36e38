"""What a step of the finite-rotation drive costs, and what the levers buy (docs/ffrf.md, cost).

One process: the small-rotation Exudyn model (h = 1e-5 s) and FFRF variants over the same fault
window; per variant the solve time per step, Newton iterations per step, Jacobian updates, and the
accuracy against the reference variant (h = 1e-5 s, Newton relative tolerance 1e-8, default modes):
max |signal - reference| / peak over the four paper signals (the FFRF's own forces).

    PYTHONPATH=. python validation/ffrf_cost.py [--t-end 0.02] [--out out/ffrf_cost]
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from exudyn_drive.api import paper_case, simulate
from exudyn_drive.multibody.ffrf.run import run_ffrf
from exudyn_drive.plots import PAPER_FIGURES

SIGNALS = tuple(sig for sig, _ in PAPER_FIGURES.values())
STATIC_ONLY = {"rotor": 20, "hollow_shaft": 6, "wheelset": 13}
VARIANTS = {  # name -> run_ffrf keywords
    "reference: h 1e-5, tol 1e-8": {},
    "tol 1e-6": {"tol": 1e-6},
    "tol 1e-4": {"tol": 1e-4},
    "h 2e-5, tol 1e-6": {"h": 2e-5, "tol": 1e-6},
    "h 5e-5, tol 1e-6": {"h": 5e-5, "tol": 1e-6},
    "static modes only, tol 1e-6": {"ffrf_modes": STATIC_ONLY, "tol": 1e-6},
    "no load Jacobians, tol 1e-6": {"load_jacobians": False, "tol": 1e-6},
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=0.02)
    ap.add_argument("--out", type=Path, default=Path("out/ffrf_cost"))
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args()
    model = paper_case()
    T = args.t_end
    rows = {"load_average_start": os.getloadavg()}
    simulate(model, "exudyn", t_end=0.002, h=1e-5)  # warm-up
    t0 = time.perf_counter()
    small = simulate(model, "exudyn", t_end=T, h=1e-5)
    rows["small-rotation exudyn, h 1e-5"] = {"solve_s": small.info["solve_s"], "wall_s": time.perf_counter() - t0,
                                             "us_per_step": small.info["solve_s"] / (T / 1e-5) * 1e6}
    print(rows["small-rotation exudyn, h 1e-5"], flush=True)
    ref = None
    for name, kw in VARIANTS.items():
        if args.only and name not in args.only and not name.startswith("reference"):
            continue
        kw = dict(kw)
        h = kw.pop("h", 1e-5)
        tol = kw.pop("tol", 1e-8)
        t0 = time.perf_counter()
        r = run_ffrf(model, t_end=T, h=h, output_step=1e-4,
                     simulation_settings={"timeIntegration.newton.relativeTolerance": tol}, **kw)
        steps = round(T / h)
        row = {"h": h, "tol": tol, "solve_s": r.info["solve_s"], "build_s": r.info["build_s"],
               "us_per_step": r.info["solve_s"] / steps * 1e6,
               "us_per_simulated_1e-5_s": r.info["solve_s"] / (T / 1e-5) * 1e6,
               "newton_per_step": r.info.get("newtonStepsCount", 0) / steps,
               "jacobians": r.info.get("newtonJacobiCount"), "complete": r.complete, "n_ode2": r.info["n_ode2"]}
        row["ratio_to_small_rotation"] = row["us_per_simulated_1e-5_s"] / rows["small-rotation exudyn, h 1e-5"]["us_per_step"]
        sig = {k: r.exudyn_signals[k] for k in SIGNALS}
        if ref is None:
            ref = sig
        else:
            n = min(len(ref[SIGNALS[0]]), len(sig[SIGNALS[0]]))
            row["error_vs_reference"] = {k: float(np.abs(sig[k][:n] - ref[k][:n]).max() / np.abs(ref[k][:n]).max())
                                         for k in SIGNALS}
        rows[name] = row
        print(name, {k: v for k, v in row.items()}, flush=True)
    rows["load_average_end"] = os.getloadavg()
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "cost.json").write_text(json.dumps(rows, indent=2, default=float))
    print("wrote", args.out / "cost.json")


if __name__ == "__main__":
    main()
