"""The static load's stiffness in the finite-rotation drive, item by item, and what it explains of check (b).

    PYTHONPATH=. python validation/ffrf_load_stiffness.py [--t-end 0.02] [--turn RAD] [--out out/ffrf_load_stiffness]

Check (b) of docs/ffrf.md: the FFRF drive's small fault misses the linear model (on the same
component modes) by a part proportional to the static load (silent block B 3.5e-3 at the data's
load). This script measures the FFRF's own stiffness at rest about its loaded static equilibrium,
in the coordinates of that linear model (q = q_static + V eta, V = `ffrf_reference.ritz_basis`):

    Q(eta) = J(eta)^T f(x(eta)),   K_t = -dQ/deta = -J^T df/deta - sum_i f_i d^2 x_i / deta^2,

x(eta) the Exudyn coordinates of the paper state (`steady.initial_state`), f Exudyn's ODE2 forces at
rest (`MainSolverStatic.ComputeODE2RHS`), J = dx/deta; central differences. The constraint forces do
no work along the chart (it keeps every joint and Euler-parameter constraint), so Q is the whole
generalized force. Built on the static drive (nothing spins; a torsion gauge holds the rolling angle),
at the data's s0 and at s0 / 4, each at its own FFRF equilibrium (one Newton step from the linear
static state). The load's part G = (K_t(s0) - K_t(s0/4)) / (1 - M(s0/4) / M(s0)) (M the steady
torque) splits by item: each connector group switched off (`activeConnector`), the mesh and creep
loads zeroed, the chart's curvature term. Then the reference of (b) with G (or one item's part)
added to its K against the FFRF's small fault at the data's load. Prints a table (about 7 minutes
on a free core; ``--turn``: the tangent again with the drive rolled rigidly, twice that), writes report.md
to --out.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from exudyn_drive.api import paper_case
from exudyn_drive.crosscheck.ffrf_reference import ritz_basis
from exudyn_drive.crosscheck.ffrf_tangent import StaticTangent, static_drive
from exudyn_drive.crosscheck.validate_ffrf import PAPER_SIGNALS, dynamic_signals, reference_signals, small_deviation
from exudyn_drive.drive import dofs
from exudyn_drive.drive.model import DriveModel
from exudyn_drive.files import write_atomic

CONNECTOR_GROUPS = {"clutches": ("disc_clutch", "claw_clutch"), "bearings B1, B2": ("bearing_B1", "bearing_B2"),
                    "silent blocks": ("silent_block_A", "silent_block_B", "silent_block_C"),
                    "copper bars": ("bars_17_6", "bars_18_10"), "journals": ("journal_27", "journal_31"),
                    "track": ("track_28", "track_30"), "gauge (static only)": ("static_gauge",)}
LOAD_GROUPS = {"gear mesh": "mesh_", "creep": "creep_"}


def tangent_by_item(model: DriveModel, progress=print, turn: float = 0.0) -> tuple[dict[str, np.ndarray], np.ndarray, dict]:
    """The tangent stiffness at the FFRF's static equilibrium and its parts by item; the basis V; the FFRF bodies.

    ``turn`` [rad]: the drive rolled rigidly first (the rotor turned by ``turn``, the wheel side in the gear ratio)."""
    psi = model.rigid_mode
    q0 = model.static_state + turn / psi[dofs.index("phi_6")] * psi
    b = static_drive(model, q=q0)
    V = ritz_basis(model, b.bodies)
    T = StaticTangent(b, V, q0=q0)
    eta = np.zeros(V.shape[1])
    J, Q0, xs = T.linear_part(eta)
    eta = np.linalg.solve(T.force_stiffness(J, xs) + T.curvature(eta), Q0)  # one Newton step to the equilibrium
    J, Q, xs = T.linear_part(eta)
    parts = {"all": T.force_stiffness(J, xs), "chart curvature": T.curvature(eta)}
    for name, objects in CONNECTOR_GROUPS.items():
        for o in objects:
            T.mbs.SetObjectParameter(b.items.objects[o], "activeConnector", False)
        parts[name] = parts["all"] - T.force_stiffness(J, xs)
        for o in objects:
            T.mbs.SetObjectParameter(b.items.objects[o], "activeConnector", True)
    for name, prefix in LOAD_GROUPS.items():
        T.zeroed = (prefix,)
        parts[name] = parts["all"] - T.force_stiffness(J, xs)
        T.zeroed = ()
    parts["total"] = parts["all"] + parts["chart curvature"]
    progress(f"  s0 = {model.s0:g}: |Q| {np.abs(Q0).max():.4g} -> {np.abs(Q).max():.3g} after one Newton step")
    return parts, V, b.bodies


def reference_miss(model: DriveModel, bodies, t, ffrf: dict, t_end: float, dK: np.ndarray | None) -> list[float]:
    """Max |FFRF - reference| / peak of the reference per paper signal, the reference's K plus dK."""
    t_ref, sig = reference_signals(model, bodies, t_end, float(t[1] - t[0]), dK)
    n = min(t_ref.size, t.size)
    return [float(np.abs(ffrf[k][:n] - sig[k][:n]).max() / np.abs(sig[k][:n]).max()) for k in PAPER_SIGNALS]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=0.02, help="simulated time of the small fault [s] (default 0.02)")
    ap.add_argument("--out", type=Path, default=Path("out/ffrf_load_stiffness"))
    ap.add_argument("--turn", type=float, default=None,
                    help="also the tangent with the drive rolled by this rotor angle [rad] (invariance; 6 minutes more)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    model, low = paper_case(), paper_case(s0=0.25 * paper_case().s0)
    ratio = low.torque.M_steady / model.torque.M_steady
    print(f"tangent stiffness at rest: s0 = {model.s0:g} and {low.s0:g} (steady torque ratio {ratio:.4f})")
    K1, V, bodies = tangent_by_item(model)
    K4, V4, _ = tangent_by_item(low)
    assert np.array_equal(V, V4)
    G = {name: (K1[name] - K4[name]) / (1.0 - ratio) for name in K1}
    K_ref = V.T @ model.K @ V
    gauge = K1["gauge (static only)"]
    zero_load = float(np.abs(K1["total"] - G["total"] - gauge - K_ref).max() / np.abs(K_ref).max())
    lines = ["# The static load's stiffness of the finite-rotation drive, by item", "",
             f"Tangent stiffness at rest in the coordinates of check (b)'s reference ({V.shape[1]} Ritz coordinates), "
             f"at s0 = {model.s0:g} and {low.s0:g}; G = its part per unit of the data's load.", "",
             f"- extrapolated to zero load (the gauge's spring removed), against the linear model's V^T K V: "
             f"max |difference| / max |V^T K V| = {zero_load:.2e}",
             f"- the load's part: max |G| / max |V^T K V| = {np.abs(G['total']).max() / np.abs(K_ref).max():.2e}", "",
             "Check (b) at the data's load (FFRF small fault at h = 1e-5 s, scaled back) against its reference "
             "with G, or one item's part of it, added to K (max |difference| / peak):", "",
             "| reference | " + " | ".join(PAPER_SIGNALS) + " |", "|---|" + "---:|" * len(PAPER_SIGNALS)]
    t, dq, dqd, _, _ = small_deviation(model, args.t_end, 1e-5, 1e-4)  # check (b) at h = 1e-5 s
    ffrf = dynamic_signals(model, t, dq, dqd)
    groups = [*CONNECTOR_GROUPS, *LOAD_GROUPS]
    rest = G["all"] - sum(G[name] for name in groups)  # the motor torque and the bodies' own forces
    rows = [("as check (b): no load stiffness", None), ("+ G (all items)", G["total"])]
    rows += [(f"+ {name} alone", G[name]) for name in ("chart curvature", *groups)]
    rows += [("+ gear mesh and bearings B1, B2 together", G["gear mesh"] + G["bearings B1, B2"]),
             ("+ the rest alone (motor torque, bodies)", rest)]
    for label, dK in rows:
        miss = reference_miss(model, bodies, t, ffrf, args.t_end, dK)
        lines.append(f"| {label} | " + " | ".join(f"{x:.2e}" for x in miss) + " |")
        print(f"  {label:40s}", "  ".join(f"{x:.2e}" for x in miss), flush=True)
    if args.turn is not None:  # a rigid rolling of the drive must not change the static tangent
        R1, _, _ = tangent_by_item(model, turn=args.turn)
        R4, _, _ = tangent_by_item(low, turn=args.turn)
        G_turned = (R1["total"] - R4["total"]) / (1.0 - ratio)
        lines += ["", f"Rolled rigidly by {args.turn:g} rad (rotor): K_t at the data's load changes by "
                  f"{np.abs(R1['total'] - K1['total']).max() / np.abs(K1['total']).max():.1e} of its largest entry, "
                  f"G by {np.abs(G_turned - G['total']).max() / np.abs(G['total']).max():.1e} of its largest entry"]
        print(lines[-1])
    lines += ["", f"({time.perf_counter() - t0:.0f} s)"]
    args.out.mkdir(parents=True, exist_ok=True)
    write_atomic(args.out / "report.md", "\n".join(lines) + "\n")
    print("\n".join(lines[:8]))
    print(f"wrote {args.out}/report.md")


if __name__ == "__main__":
    main()
