"""What the gyroscopic terms, the shear-deformable shafts and the gearbox wheel's inertia coupling change:
eigenvalues and the paper's four signals.

    python validation/physics_switches.py [--out out/physics_switches]

Five variants of the default data ([model] gyroscopic, shear, gearbox_wheel_coupling): all off (the
paper's physics), each alone, all on (the default). The matrix engine's exact propagator, backlash
mesh, 0.2 s. Writes physics_switches.md (the tables docs/model.md sect. 16 quotes) and prints it.
"""
import argparse
from pathlib import Path

import numpy as np

import exudyn_drive as ed
from exudyn_drive.analysis.modes import damped_modes
from exudyn_drive.files import prepare_output_dir, write_atomic
from exudyn_drive.plots import PAPER_FIGURES

PAPER, DEFAULT = "paper physics (all off)", "default (all on)"
VARIANTS = {PAPER: (False, False, False), "gyroscopic only": (True, False, False), "shear only": (False, True, False),
            "wheel coupling only": (False, False, True), DEFAULT: (True, True, True)}




def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/physics_switches"))
    args = ap.parse_args()
    out = prepare_output_dir(args.out, overwrite=True)
    base = ed.paper_case()
    models = {name: base.with_switches(gyroscopic=g, shear=sh, gearbox_wheel_coupling=c)
              for name, (g, sh, c) in VARIANTS.items()}
    lines = ["# Gyroscopic terms, shear, gearbox wheel coupling: what they change (default data, s0 = 0.005, 200 km/h)", "",
             "## Lowest oscillatory damped eigenvalues [Hz] (label of the default's mode)", "",
             "| # | " + " | ".join(VARIANTS) + " | label |", "|---|" + "---|" * (len(VARIANTS) + 1)]
    modes = {name: [m for m in damped_modes(mdl) if m.oscillatory][:16] for name, mdl in models.items()}
    for k in range(16):
        cells = [f"{modes[n][k].re_hz:.3f} ± {modes[n][k].im_hz:.3f}i" for n in VARIANTS]
        lines.append(f"| {k + 1} | " + " | ".join(cells) + f" | {modes[DEFAULT][k].label} |")
    runs = {name: ed.simulate(mdl, "matrix", "backlash", 0.2) for name, mdl in models.items()}
    ref = runs[PAPER]
    lines += ["", "## The paper's signals, backlash mesh, exact propagator, 0.2 s", "",
              "peak of |signal|; RMS of the difference to the paper-physics run over the RMS of that run", "",
              "| signal | " + " | ".join(VARIANTS) + " |", "|---|" + "---|" * len(VARIANTS)]
    for sig, _title in PAPER_FIGURES.values():
        r0 = ref.signal(sig).values
        cells = []
        for name in VARIANTS:
            v = runs[name].signal(sig).values
            rms = np.sqrt(np.mean((v - r0) ** 2)) / np.sqrt(np.mean(r0**2))
            cells.append(f"{np.abs(v).max():.4g} {ref.signal(sig).unit}" + ("" if runs[name] is ref else f", {rms:.3f}"))
        lines.append(f"| {sig} | " + " | ".join(cells) + " |")
    lines += ["", "| mesh events | " + " | ".join(VARIANTS) + " |", "|---|" + "---|" * len(VARIANTS)]
    ev = {n: r.event_summary() for n, r in runs.items()}
    lines.append("| first opening [s] | " + " | ".join(f"{ev[n]['first_mesh_opening_s']:.6f}" for n in VARIANTS) + " |")
    lines.append("| contact losses | " + " | ".join(str(ev[n]["mesh_contact_losses"]) for n in VARIANTS) + " |")
    lines.append("| back-flank contacts | " + " | ".join(str(ev[n]["back_flank_contacts"]) for n in VARIANTS) + " |")
    text = "\n".join(lines) + "\n"
    write_atomic(out / "physics_switches.md", text)
    print(text)


if __name__ == "__main__":
    main()
