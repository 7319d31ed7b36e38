"""The 5 x 20 load map on the default data (two fault phases), and the sweep throughput.

    python validation/load_map.py [OUT]            (default out/validation/load_map)

Same as ``exudyn-drive load-map --workers 2 --phase continuous 0``, then the throughput of a
40-case condensed-model sweep with 1 and 2 workers (`sweep_throughput`).
"""
import sys
import time
from pathlib import Path

from exudyn_drive.studies.loadmap import load_map
from exudyn_drive.studies.throughput import sweep_throughput


def main(out: Path) -> None:
    t0 = time.perf_counter()
    rep, paths = load_map(phases=("continuous", 0.0), out=out, workers=2)
    print(f"5 x 20 x 2 load map: {time.perf_counter() - t0:.1f} s; wrote {len(paths)} files to {out}/")
    for w in (1, 2):
        d = sweep_throughput(40, w, details=True)
        print(f"throughput, {w} worker(s): {d['cases_per_s']:.2f} cases/s ({d['wall_s']:.1f} s for 40 cases, "
              f"{d['mean_case_s']:.3f} s per case in a worker)")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/validation/load_map"))
