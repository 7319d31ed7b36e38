"""The 5 x 40 stability map on the default data, and the boundary's relation to s_max(v).

    python validation/stability_map.py [OUT]       (default out/validation/stability_map)

Same as ``exudyn-drive stability-map --workers 2``, plus root searches of the divergence and
oscillatory boundaries at each speed, printed against the adhesion maximum.
"""
import sys
import time
from pathlib import Path

from exudyn_drive.drive.creep import adhesion_law
from exudyn_drive.parameters import load_parameters
from exudyn_drive.studies.stability import stability_boundary, stability_map


def main(out: Path) -> None:
    t0 = time.perf_counter()
    rep, paths = stability_map(out=out, workers=2)
    print(f"5 x 40 map: {time.perf_counter() - t0:.1f} s; wrote " + ", ".join(p.name for p in paths))
    params = load_parameters()
    law = adhesion_law(params)
    print("speed [km/h]  s_max [-]    divergence s0 [-]  rel. diff    oscillatory s0 [-]  past s_max")
    for v in (40.0, 80.0, 120.0, 160.0, 200.0):
        s_max = law.maximum(v / 3.6)[0]
        s_d = stability_boundary(params, v, 0.7 * s_max, 1.3 * s_max, xtol=1e-12)
        s_o = stability_boundary(params, v, s_max * (1 + 1e-6), 1.3 * s_max, oscillatory=True, xtol=1e-9)
        print(f"{v:12g}  {s_max:.8f}   {s_d:.8f}         {(s_d - s_max) / s_max:+.1e}     {s_o:.6f}"
              f"            {(s_o - s_max) / s_max:+.2%}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/validation/stability_map"))
