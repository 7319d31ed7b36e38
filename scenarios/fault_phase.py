"""The short-circuit phase Omega dt over a full period; the worst case of each peak load reported."""
import numpy as np

import exudyn_drive as ed
from exudyn_drive.series import PEAK_SIGNALS, run_series, write_series_figures, write_series_table

from _common import options

args = options(__doc__, "fault_phase")
params = ed.load_parameters()
phases = list(np.round(np.linspace(0, 2 * np.pi, 8, endpoint=False), 4))
cases = [(f"phase={p:g}rad", ed.DriveModel.build(params, phase=float(p))) for p in phases]
runs = run_series(cases, args.out, engine=args.engine, t_end=args.t_end)
labels = [lab for lab, _ in cases]
write_series_table(runs, labels, args.out, "phase", phases, "rad")
write_series_figures(runs, labels, args.out, "phase", phases, "phase Omega dt [rad]", "fault phase scan")
for sig in PEAK_SIGNALS:
    peaks = [abs(r.signal(sig).values).max() for r in runs]
    k = int(np.argmax(peaks))
    print(f"worst {sig}: {peaks[k]:.4g} {runs[k].signal(sig).unit} at phase {phases[k]:g} rad")
print(f"wrote {args.out}/: series.csv, figures/, and one folder per phase")
