"""The motor rotor shaft in our FE and in ROSS: natural frequencies and whirl at 0 and 3000 rpm.

    pip install ross-rotordynamics "plotly<6"     (or: pip install ".[ross]")
    python validation/compare_ross.py [--params FILE] [--markdown] [--rpm 0 3000]

Both codes get the same input, built from the data set: the 15 shaft elements of the rotor
(nodes 1-16), the five packet bodies on nodes 6-10 and the pinion on node 16 as rigid discs,
the short-circuit rings 17 and 18 lumped as discs onto the packet-end nodes 6 and 10 they are
attached to (their 0.07 m axial offset and the copper bars' flexibility left out), bearings B1
(node 3: radial k_eta = k_zeta, axial k_axial) and B2 (node 14, radial) to a rigid ground with
their stiffness-proportional damping beta_B k.  Left out: the packet's inter-body springs (ROSS
has no spring between two nodes of one shaft here), the shaft's proportional damping beta_RM,
the stator (held fixed) and the gear mesh.  Torsion is unsupported in both (one rigid mode each,
not listed).  Printed for Rayleigh elements (ROSS: shear_effects=False) and Timoshenko elements.
"""
from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import warnings


from exudyn_drive.drive import subsystems
from exudyn_drive.drive.dofs import PACKET_NODES
from exudyn_drive.fe import Bearing, Disc, PointSpring, Section, Shaft
from exudyn_drive.parameters import load_parameters
from exudyn_drive.parameters.schema import DriveParameters

INSTALL = "ROSS is not installed: pip install ross-rotordynamics \"plotly<6\"   (or pip install \".[ross]\")"
RING_NODES = (PACKET_NODES[0] - 1, PACKET_NODES[-1] - 1)    # 0-based shaft nodes of paper nodes 6, 10
B1, B2 = 2, 13                                             # 0-based shaft nodes of paper nodes 3, 14


def our_rotor(p: DriveParameters, shear: bool) -> Shaft:
    body = subsystems.rotor_shaft(p).shaft
    sections = tuple(Section(s.length, s.outer_diameter, s.material, s.inner_diameter, shear=shear)
                     for s in body.sections)
    r, b = p.rotor, p.rotor_bearings
    rings = tuple(Disc(n, r.ring_mass, r.ring_polar_inertia, r.ring_transverse_inertia) for n in RING_NODES)
    bearings = (Bearing(B1, k_vv=b.B1_k_eta, k_ww=b.B1_k_zeta, c_vv=b.beta_B * b.B1_k_eta, c_ww=b.beta_B * b.B1_k_zeta),
                Bearing(B2, k_vv=b.B2_k_eta, k_ww=b.B2_k_zeta, c_vv=b.beta_B * b.B2_k_eta, c_ww=b.beta_B * b.B2_k_zeta))
    axial = (PointSpring(B1, ku=b.B1_k_axial, cu=b.beta_B * b.B1_k_axial),)
    return Shaft(body.node_x, sections, body.discs + rings, axial, bearings)


def ross_rotor(p: DriveParameters, shear: bool):
    import ross as rs

    shaft = our_rotor(p, shear)
    mat = shaft.sections[0].material
    steel = rs.Material(name="drive_steel", rho=mat.density, E=mat.E, G_s=mat.G)
    elements = [rs.ShaftElement(L=s.length, idl=s.inner_diameter, odl=s.outer_diameter, material=steel, n=i,
                                shear_effects=shear) for i, s in enumerate(shaft.sections)]
    discs = [rs.DiskElement(n=d.node, m=d.mass, Id=d.transverse_inertia, Ip=d.polar_inertia) for d in shaft.discs]
    b = p.rotor_bearings
    bearings = [rs.BearingElement(n=B1, kxx=b.B1_k_eta, kyy=b.B1_k_zeta, cxx=b.beta_B * b.B1_k_eta,
                                  cyy=b.beta_B * b.B1_k_zeta, kzz=b.B1_k_axial, czz=b.beta_B * b.B1_k_axial),
                rs.BearingElement(n=B2, kxx=b.B2_k_eta, kyy=b.B2_k_zeta, cxx=b.beta_B * b.B2_k_eta,
                                  cyy=b.beta_B * b.B2_k_zeta)]
    return rs.Rotor(elements, discs, bearings)


def ours(p: DriveParameters, shear: bool, speed: float, count: int) -> list[tuple[float, float, str, str]]:
    """(damped frequency Hz, damping ratio, whirl, kind) of the lowest ``count`` modes."""
    m = our_rotor(p, shear).modes(speed)
    return [(float(f) / (2 * math.pi), float(z), w, k)
            for f, z, w, k in zip(m.damped_frequencies, m.damping_ratios, m.whirl, m.kinds)][:count]


_ROSS_KIND = {"Lateral": "lateral", "Axial": "axial", "Torsional": "torsion"}


def theirs(p: DriveParameters, shear: bool, speed: float, count: int) -> list[tuple[float, float, str, str]]:
    rotor = ross_rotor(p, shear)
    modal = rotor.run_modal(speed, num_modes=2 * (count + 4), sparse=False)
    whirl = modal.whirl_direction()
    out = []
    for k in range(len(modal.wd)):
        if modal.wd[k] < 1e-3 * max(modal.wd):      # the rigid torsion mode
            continue
        zeta = modal.log_dec[k] / math.sqrt(4 * math.pi**2 + modal.log_dec[k] ** 2)
        kind = _ROSS_KIND.get(modal.shapes[k].mode_type, modal.shapes[k].mode_type)
        out.append((float(modal.wd[k]) / (2 * math.pi), float(zeta), str(whirl[k]).lower(), kind))
    return out[:count]


def table(p: DriveParameters, rpms: list[float], count: int) -> list[list[str]]:
    rows = []
    for shear in (False, True):
        element = "Timoshenko" if shear else "Rayleigh"
        for rpm in rpms:
            speed = rpm * math.pi / 30
            a, b = ours(p, shear, speed, count), theirs(p, shear, speed, count)
            for i, (x, y) in enumerate(zip(a, b)):
                kind = x[3] if x[3] == y[3] else f"{x[3]} / {y[3]}"
                whirl = x[2] if x[2] == y[2] else f"{x[2]} / {y[2]}"
                rows.append([element, f"{rpm:g}", str(i + 1), kind, f"{x[0]:.3f}", f"{y[0]:.3f}",
                             f"{(x[0] / y[0] - 1):+.1e}", f"{x[1]:.2e}", f"{y[1]:.2e}", whirl])
    return rows


HEADER = ["element", "speed [rpm]", "mode", "kind (ours / ROSS)", "ours [Hz]", "ROSS [Hz]", "rel. diff [-]",
          "zeta ours [-]", "zeta ROSS [-]", "whirl (ours / ROSS)"]


@contextlib.contextmanager
def _quiet():
    """Silence file descriptors 1 and 2 (ROSS's dependencies print notices from C on import)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), 1)
        os.dup2(null.fileno(), 2)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", help="parameter file (default: the default data set)")
    ap.add_argument("--rpm", type=float, nargs="+", default=[0.0, 3000.0], help="rotor speeds [rpm]")
    ap.add_argument("--count", type=int, default=10, help="modes per speed")
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = ap.parse_args(argv)
    try:
        with _quiet():
            import ross  # noqa: F401
    except ImportError:
        print(INSTALL)
        return 1
    except Exception as exc:   # e.g. ROSS 2.3.0 under plotly 7: a ValueError while importing
        print(f"ROSS is installed but does not import ({type(exc).__name__}); pip install \"plotly<6\" fixes ROSS 2.3.0")
        return 1
    p = load_parameters(args.params) if args.params else load_parameters()
    with _quiet():
        rows = table(p, args.rpm, args.count)
    if args.markdown:
        print("| " + " | ".join(HEADER) + " |")
        print("|" + "---|" * len(HEADER))
        for r in rows:
            print("| " + " | ".join(r) + " |")
    else:
        widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(HEADER)]
        print("  ".join(h.ljust(w) for h, w in zip(HEADER, widths)))
        for r in rows:
            print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
    worst = max(abs(float(r[6])) for r in rows)
    print(f"largest relative difference of the frequencies: {worst:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
