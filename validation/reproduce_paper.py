"""Reproduce the seed paper: Fig. 5, 7, 8, 9-12, the mode table and paper_comparison.md, into one folder.

    python validation/reproduce_paper.py [--out out/paper]
"""
import argparse
import json

import exudyn_drive as ed
from exudyn_drive import figures
from exudyn_drive.analysis.modes import modes_report
from exudyn_drive.studies.condensation import condensation_study
from exudyn_drive.paper import comparison_rows, default_runs, markdown
from exudyn_drive.files import OutputError, prepare_output_dir, write_atomic
from exudyn_drive.plots import PAPER_FIGURES

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--out", default="out/paper", help="output folder (its earlier reproduction's files are replaced)")
args = ap.parse_args()
try:
    out = prepare_output_dir(args.out, overwrite=True)  # '' is refused, not taken for the current folder
except OutputError as e:
    ap.error(f"argument --out: {e}")
default = ed.paper_case()
paper_like = ed.paper_case(ed.load_parameters(ed.data_file("paper_like_drive.toml")))

print("Fig. 5 and Fig. 7 ...", flush=True)
figures.adhesion_figure(default, out / "fig05_creep_characteristics.png")
figures.torque_figure(default, out / "fig07_short_circuit_torque.png")
print("Fig. 9-12: linear and backlash mesh, both engines ...", flush=True)
backlash, linear = default_runs(default)
exudyn_bl = ed.simulate(default, "exudyn", "backlash")
for stem, (signal, title) in PAPER_FIGURES.items():
    figures.series_figure([backlash, linear, exudyn_bl], ["matrix (exact), backlash mesh", "matrix (exact), linear mesh",
                                                          "Exudyn, backlash mesh"], signal,
                          f"{title}, s0 = 0.005, 200 km/h, N0 = 1e5 N", out / f"{stem}.png")
figures.spectrum_figure(backlash, out / "fig09_gear_mesh_force_spectrum.png")
backlash.write(out / "run_backlash", overwrite=True, figures=False)
linear.write(out / "run_linear", overwrite=True, figures=False)
print("modes ...", flush=True)
figures.mode_shape_figure(default, out / "mode_shapes_default.png")
figures.mode_shape_figure(paper_like, out / "mode_shapes_paper_like.png")
rows = []
for name, model in (("default", default), ("paper_like", paper_like)):
    rep = modes_report(model)
    write_atomic(out / f"modes_{name}.json", json.dumps(rep, indent=1))
    osc = [d for d in rep["damped"] if d["im_hz"] > 0][:15]
    rows.append(f"\n## {name} data\n\n| # | Re [Hz] | Im [Hz] | zeta [%] | label |\n|---|---|---|---|---|")
    rows += [f"| {i + 1} | {d['re_hz']:.4f} | {d['im_hz']:.3f} | {100 * d['zeta']:.2f} | {d['label']} |"
             for i, d in enumerate(osc)]
write_atomic(out / "mode_table.md", "# Lowest damped modes of eq. (27)\n" + "\n".join(rows) + "\n")
print("Fig. 8 (condensation) ...", flush=True)
condensation_study(default, out / "fig08_condensation", progress=None)
print("paper_comparison.md ...", flush=True)
write_atomic(out / "paper_comparison.md", markdown(comparison_rows(default, paper_like, backlash, linear)))
print(f"wrote {out}/: fig05, fig07, fig08_condensation/, fig09-12, spectrum, mode shapes, mode_table.md, "
      "paper_comparison.md, run_backlash/, run_linear/")
