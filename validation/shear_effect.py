"""Effect of shear deformation (Timoshenko elements) in the drive's three shafts on its eigenfrequencies.

    python validation/shear_effect.py [--params FILE] [--count 20] [--markdown]

Builds the drive twice, with the data switch ``model.shear`` off (the paper's Rayleigh elements)
and on (every shaft section of the rotor, hollow shaft and wheelset with ``shear=True``, the
default data), and lists the lowest undamped
eigenfrequencies of eq. (37) side by side, each Timoshenko mode paired with the Rayleigh mode of
largest MAC (mass-weighted).  Nothing else changes (same data, same operating point).
"""
from __future__ import annotations

import argparse

import numpy as np

from exudyn_drive.analysis.modes import undamped_modes
from exudyn_drive.drive.model import DriveModel
from exudyn_drive.parameters import load_parameters


def build(path: str | None, shear: bool) -> DriveModel:
    return DriveModel.build(load_parameters(path, overrides={"model": {"shear": shear}}))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params")
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args(argv)
    ray, tim = build(args.params, False), build(args.params, True)
    assert not any(s.shear for b in ray.bodies for s in b.shaft.sections)
    assert all(s.shear for b in tim.bodies for s in b.shaft.sections)
    mr, mt = undamped_modes(ray), undamped_modes(tim)
    n0 = mr.n_rigid
    rows = []
    for i in range(n0, n0 + args.count):
        # MAC with the M-weighted inner product (both shape sets are M-orthonormal for their own M)
        mac = (mr.shapes.T @ ray.M @ mt.shapes[:, i]) ** 2
        j = int(np.argmax(mac))
        fr, ft = mr.frequencies_hz[j], mt.frequencies_hz[i]
        rows.append((i - n0 + 1, mt.labels[i], fr, ft, ft / fr - 1.0, float(mac[j])))
    head = ("mode", "label (Timoshenko)", "Rayleigh [Hz]", "Timoshenko [Hz]", "change [%]", "MAC [-]")
    if args.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for r in rows:
            print(f"| {r[0]} | {r[1]} | {r[2]:.3f} | {r[3]:.3f} | {100 * r[4]:+.3f} | {r[5]:.3f} |")
    else:
        print(f"{head[0]:>4}  {head[1]:<40} {head[2]:>14} {head[3]:>16} {head[4]:>11} {head[5]:>8}")
        for r in rows:
            print(f"{r[0]:>4}  {r[1]:<40} {r[2]:>14.3f} {r[3]:>16.3f} {100 * r[4]:>+11.3f} {r[5]:>8.3f}")
    print(f"largest change: {100 * max(abs(r[4]) for r in rows):.3f} % (rigid modes: {n0})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
