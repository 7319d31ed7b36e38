"""The finite-rotation drive checked and measured: checks (a)-(d) of docs/ffrf.md, with their figures.

    PYTHONPATH=. python validation/ffrf_validation.py [--parts abcd] [--t-end 0.02] [--out out/ffrf_validation]

The same as ``exudyn-drive validate --bodies ffrf`` with a choice of parts, so that the slow parts can
run in separate processes (each FFRF run starts from the relative equilibrium of steady rolling, a few
seconds; a run of 0.02 s costs about 0.5-1 minute on one core). Writes report.md, report.json and figures/ to --out:

* figures/b_small_fault.png: (b) the small fault, scaled back, against the matrix model on the FFRF modes;
* figures/c_<signal>.png: (c) the full short circuit, FFRF against the linear models, the four paper signals;
* figures/d_gear_force_spectrum.png: (d) the gear-force spectrum with k_G constant and varying.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from exudyn_drive.api import paper_case
from exudyn_drive.crosscheck.validate_ffrf import validate_ffrf


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", default="abcd", help="which of the checks (a)-(d) to run (default abcd)")
    ap.add_argument("--t-end", type=float, default=0.02, help="simulated time after t = 0 [s] (default 0.02)")
    ap.add_argument("--out", type=Path, default=Path("out/ffrf_validation"))
    args = ap.parse_args()
    t0 = time.perf_counter()
    rep = validate_ffrf(paper_case(), out_dir=args.out, t_end=args.t_end, parts=args.parts)
    for c in rep["checks"]:
        flag = "pass" if c["pass"] else ("FAIL" if c["gates"] else "info")
        print(f"  [{flag}] {c['quantity']}: {c['max_rel_diff']:.3e} (tolerance {c['tolerance']:.1e})")
    print(f"{'PASS' if rep['passed'] else 'FAIL'} in {time.perf_counter() - t0:.0f} s; wrote {args.out}/report.md")


if __name__ == "__main__":
    main()
