"""s0 from the rising branch through the adhesion maximum into the falling branch, at 200 km/h."""
import numpy as np

import exudyn_drive as ed
from exudyn_drive.drive.creep import adhesion_law
from exudyn_drive.series import run_series, write_series_figures, write_series_table

from _common import options

args = options(__doc__, "creepage_series")
params = ed.load_parameters()
s_max = adhesion_law(params).maximum(200 / 3.6)[0]
creepages = list(np.round(s_max * np.array([0.2, 0.35, 0.6, 1.0, 1.5, 2.5]), 5))
cases = [(f"s0={s:g}", ed.DriveModel.build(params, s0=s)) for s in creepages]
for (lab, m) in cases:
    if m.on_falling_branch:
        print(f"note: {lab} is on the falling branch (mu' < 0): negative creep damping")
runs = run_series(cases, args.out, engine=args.engine, t_end=args.t_end)
labels = [lab for lab, _ in cases]
write_series_table(runs, labels, args.out, "s0", creepages, "-")
write_series_figures(runs, labels, args.out, "s0", creepages, f"creepage s0 [-] (adhesion maximum at {s_max:.4f})",
                     "creepage series, 200 km/h")
print(f"wrote {args.out}/: series.csv, figures/, and one folder per creepage")
