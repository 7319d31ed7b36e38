"""The same fault at 40, 80, 120, 160, 200 km/h, each at the same fraction of its adhesion maximum."""
import exudyn_drive as ed
from exudyn_drive.drive.creep import adhesion_law
from exudyn_drive.series import run_series, write_series_figures, write_series_table

from _common import options

args = options(__doc__, "speed_series")
params = ed.load_parameters()
law = adhesion_law(params)
fraction = 0.005 / law.maximum(200 / 3.6)[0]              # the paper's s0 as a fraction of s_max at 200 km/h
speeds = [40, 80, 120, 160, 200]
cases = [(f"{v} km/h", ed.DriveModel.build(params, s0=fraction * law.maximum(v / 3.6)[0], speed=v / 3.6))
         for v in speeds]
print(f"s0 = {fraction:.3f} s_max(v) at every speed: " + ", ".join(f"{m.s0:.4f}" for _, m in cases))
runs = run_series(cases, args.out, engine=args.engine, t_end=args.t_end)
labels = [lab for lab, _ in cases]
write_series_table(runs, labels, args.out, "speed", speeds, "km/h")
write_series_figures(runs, labels, args.out, "speed", speeds, "speed v [km/h]", "speed series")
print(f"wrote {args.out}/: series.csv, figures/, and one folder per speed")
