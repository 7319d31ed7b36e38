"""Start from your own parameter file: a copy of the default with a few values changed."""
from pathlib import Path

import exudyn_drive as ed

from _common import options

args = options(__doc__, "your_drive")
my_file = args.out / "my_drive.toml"
my_file.parent.mkdir(parents=True, exist_ok=True)
my_file.write_text(                                        # only the keys you change; units as you like
    '[gear]\nk_G = { value = 2.0e9, unit = "N/m" }\nu_G = { value = 0.2, unit = "mm" }\n'
    '[silent_blocks]\nC_k = { value = [1e6, 5e6, 1e6], unit = "N/m" }\n')
params = ed.load_parameters(my_file)                       # every value checked, errors name the key
model = ed.DriveModel.build(params)
run = ed.simulate(model, engine=args.engine, t_end=args.t_end)
run.write(args.out / "run", overwrite=True)
base = ed.simulate(ed.paper_case(), engine=args.engine, t_end=args.t_end)
for name in ("gear_mesh_force", "silent_block_B_dynamic_force", "bearing_B2_dynamic_radial_force"):
    mine, default = abs(run.signal(name).values).max(), abs(base.signal(name).values).max()
    print(f"peak {name}: {mine:.4g} (yours) vs {default:.4g} (default) {run.signal(name).unit}")
print(f"wrote {Path(my_file)} and {args.out}/run/ (sensors.csv, summary.json, figures/)")
