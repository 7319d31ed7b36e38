"""Derived signals (the paper's Fig. 9-12 quantities and more, docs/model.md sect. 12): one place, from coordinates and velocities, for every engine.

Each signal is a named, unit-carrying time series. "Dynamic" means minus its value in the
static state before the fault (the paper's Fig. 10-12 plot dynamic quantities).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..drive import dofs
from ..drive.gear import BACK_FLANK, CONTACT, GAP
from ..drive.model import DriveModel


@dataclass(frozen=True)
class Signal:
    name: str
    unit: str
    values: np.ndarray
    description: str = ""

    @property
    def header(self) -> str:
        return f"{self.name} [{self.unit}]"


def _coupling(model: DriveModel, name: str):
    return next(c for c in model.couplings if c.name == name)


def derived_signals(model: DriveModel, t: np.ndarray, q: np.ndarray, qd: np.ndarray,
                    backlash: bool = True) -> list[Signal]:
    """The Fig. 9-12 quantities and the other outputs of a run, from q, q' (187 x nt)."""
    geom, mesh = model.geometry, model.mesh
    q_st = model.static_state[:, None]
    zero = np.zeros_like(q)
    out: list[Signal] = []
    delta = mesh.c_G @ q
    delta_dot = mesh.c_G @ qd
    F = mesh.force(delta, delta_dot, backlash=backlash)
    out.append(Signal("gear_mesh_force", "N", F, "mesh force F(delta) + b_G delta' (eq. 28), Fig. 9"))
    out.append(Signal("mesh_deformation", "m", delta, "delta = c_G^T q, > 0 in traction contact"))
    regime = mesh.regime(delta) if backlash else np.full(delta.shape, CONTACT)
    out.append(Signal("mesh_regime", "-", regime.astype(float), f"{CONTACT} contact, {GAP} gap, {BACK_FLANK} back flank"))
    # silent blocks: dynamic force on the stator's support, stator frame components
    for blk in ("A", "B", "C"):
        c = _coupling(model, f"silent_block_{blk}")
        f = c.force(geom, q, qd) - c.force(geom, q_st, zero[:, :1])
        comps = f[:3]
        if blk == "B":
            for axis, comp in zip("xyz", comps):
                out.append(Signal(f"silent_block_B_force_{axis}", "N", comp, f"dynamic force of silent block B, {axis}_S"))
        out.append(Signal(f"silent_block_{blk}_force", "N", np.linalg.norm(comps, axis=0),
                          f"magnitude of the dynamic force of silent block {blk}" + (", Fig. 10" if blk == "B" else "")))
    bars = _coupling(model, "bars_17_6")
    tors = bars.deformation_matrix(geom)[3] @ (q - q_st)
    out.append(Signal("ring_17_packet_torsion", "rad", tors, "dynamic torsion phi_17 - phi_6 of the copper bars, Fig. 11"))
    for brg in ("B1", "B2"):
        c = _coupling(model, f"bearing_{brg}")
        f = c.force(geom, q, qd) - c.force(geom, q_st, zero[:, :1])
        out.append(Signal(f"bearing_{brg}_radial_force", "N", np.hypot(f[1], f[2]),
                          f"dynamic radial force of bearing {brg}" + (", Fig. 12" if brg == "B2" else "")))
    for name in ("disc_clutch", "claw_clutch"):
        c = _coupling(model, name)
        out.append(Signal(f"{name}_torque", "N m", c.force(geom, q, qd)[3], f"torque transmitted by the {name.replace('_', ' ')}"))
    for ct in model.contacts:
        s = dofs.node_start(ct.node)
        out.append(Signal(f"creepage_{ct.node}", "-", ct.creepage(qd[s:s + 6]), f"longitudinal creepage of wheel {ct.node}, eq. (19)"))
    out.append(Signal("motor_torque", "N m", model.torque(t), "air-gap torque M(t), eq. (33)-(34)"))
    return out


def mesh_events(t: np.ndarray, regime: np.ndarray) -> dict:
    """First mesh opening and counts of contact losses and back-flank contacts from a sampled regime."""
    r = np.asarray(regime).astype(int)
    losses = int(np.sum((r[:-1] == CONTACT) & (r[1:] != CONTACT)))
    back = int(np.sum((r[:-1] != BACK_FLANK) & (r[1:] == BACK_FLANK)))
    opened = np.nonzero(r != CONTACT)[0]
    return {"first_mesh_opening_s": float(t[opened[0]]) if opened.size else None,
            "mesh_contact_losses": losses, "back_flank_contacts": back}
