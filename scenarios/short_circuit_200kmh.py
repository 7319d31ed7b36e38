"""The paper's case: s0 = 0.005, v = 200 km/h, N0 = 1e5 N, 0.2 s; linear and backlash mesh, both engines."""
import exudyn_drive as ed
from exudyn_drive.figures import series_figure, spectrum_figure
from exudyn_drive.plots import PAPER_FIGURES

from _common import options

args = options(__doc__, "short_circuit_200kmh", engine=False)  # it runs both engines
model = ed.paper_case()                                   # default data, the paper's operating point
runs, labels = [], []
for engine in ("exudyn", "matrix"):
    for mesh in ("backlash", "linear"):
        run = ed.simulate(model, engine=engine, mesh=mesh, t_end=args.t_end)
        run.write(args.out / f"{engine}_{mesh}", overwrite=True)
        runs.append(run)
        labels.append(f"{engine}, {mesh} mesh")
        print(f"{engine:7s} {mesh:8s}: first mesh opening {run.event_summary()['first_mesh_opening_s']}, "
              f"peak gear force {abs(run.signal('gear_mesh_force').values).max() / 1e3:.1f} kN, "
              f"{run.wall_time_s:.2f} s")
for stem, (signal, title) in PAPER_FIGURES.items():
    series_figure(runs, labels, signal, f"{title}: both engines, both mesh models", args.out / f"{stem}.png")
spectrum_figure(runs[0], args.out / "gear_mesh_force_spectrum.png")
print(f"wrote {args.out}/: one folder per engine and mesh (sensors.csv, summary.json, figures/), "
      "the overlaid Fig. 9-12 and the gear-force spectrum")
