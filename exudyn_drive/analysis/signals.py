"""Derived signals (the paper's Fig. 9-12 quantities and more, docs/model.md sect. 12): one place,
from coordinates and velocities, for every engine.

Each signal is a named, unit-carrying time series. A force named ``..._dynamic_...`` is minus its
value in the static state before the fault (the paper's Fig. 10-12 plot dynamic quantities); its
``..._total_...`` twin includes the static share (what a bearing or silent block carries). The gear
mesh force and the clutch torques are totals. ``rotor_speed`` and ``wheelset_speed`` are absolute
spins [rad/s]: steady rolling at the creepage s0 (wheels at v (1 + s0) / r) plus the deviation the
coordinates describe.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..drive import dofs
from ..drive.gear import BACK_FLANK, CONTACT, GAP
from ..drive.model import DriveModel
from ..drive.subsystems import operating_spins


@dataclass(frozen=True)
class Signal:
    name: str
    unit: str
    values: np.ndarray
    description: str = ""

    @property
    def header(self) -> str:
        return f"{self.name} [{self.unit}]"


class ModalCoordinates:
    """Coordinates q = V y (n x nt) kept as V (n x m) and y (m x nt): only the rows of q that are read are formed.

    A linear functional L @ q (L: k x n or n) is evaluated on the coordinates it reads, the
    columns S where L is not zero: L[:, S] @ q[S], with q[S] = V[S] @ y formed once per row and
    kept. `derived_signals` reads 45 of the 187 rows of a condensed run's q and 69 of q'. The
    values are those of L @ (V @ y) up to the order of the sums: about 1e-12 of a signal's peak,
    up to 7e-11 where a functional cancels large coordinates (the torsion of a drive that diverged
    to |delta| = 1000 u_G); (L @ V) @ y, about as fast, differed by up to 4e-10 there. Rows q[i],
    q[a:b] are arrays.
    """

    __array_ufunc__ = None  # ndarray @ ModalCoordinates calls __rmatmul__; no silent conversion to an array

    def __init__(self, V: np.ndarray, y: np.ndarray):
        if V.ndim != 2 or y.ndim != 2 or V.shape[1] != y.shape[0]:
            raise ValueError(f"ModalCoordinates: V {V.shape} and y {y.shape} do not multiply")
        self.V, self.y = V, y
        self.shape = (V.shape[0], y.shape[1])
        self.ndim = 2
        self._rows: dict[int, np.ndarray] = {}

    def rows(self, index) -> np.ndarray:
        """q[index] (k x nt) for the row numbers ``index``; the rows not formed yet are formed together."""
        missing = [int(i) for i in index if int(i) not in self._rows]
        if missing:
            self._rows.update(zip(missing, self.V[missing] @ self.y))
        if not len(index):
            return np.empty((0, self.shape[1]))
        return np.array([self._rows[int(i)] for i in index])

    def __rmatmul__(self, L) -> np.ndarray:
        L = np.asarray(L)
        L2 = L.reshape(1, -1) if L.ndim == 1 else L
        S = np.flatnonzero(np.any(L2 != 0.0, axis=0))
        out = L2[:, S] @ self.rows(S)
        return out[0] if L.ndim == 1 else out

    def __getitem__(self, rows) -> np.ndarray:
        if isinstance(rows, tuple):
            raise TypeError("ModalCoordinates: only rows can be taken (q[i], q[a:b])")
        index = np.arange(self.shape[0])[rows]
        return self.rows(np.atleast_1d(index))[0] if np.ndim(index) == 0 else self.rows(index)


def _coupling(model: DriveModel, name: str):
    return next(c for c in model.couplings if c.name == name)


def derived_signals(model: DriveModel, t: np.ndarray, q: np.ndarray, qd: np.ndarray,
                    backlash: bool = True, names=None) -> list[Signal]:
    """The Fig. 9-12 quantities and the other outputs of a run, from q, q' (187 x nt).

    Every signal is a function of linear functionals of q and q' only: q and q' are multiplied from
    the left (L @ q) and their rows taken (q[i], q[a:b]), nothing else; so they may also be
    `ModalCoordinates` (q = V y kept as V and y, only the rows read formed). ``names``: only the
    signals of these names (None: all), computed with what they need only.
    """

    def wanted(*group: str) -> bool:
        return names is None or any(n in names for n in group)

    geom, mesh = model.geometry, model.mesh
    q_st = model.static_state[:, None]
    at_rest = np.zeros((q_st.shape[0], 1))  # the velocities of the static state
    out: list[Signal] = []
    if wanted("gear_mesh_force", "mesh_deformation", "mesh_regime"):
        delta = mesh.c_G @ q
        delta_dot = mesh.c_G @ qd
        F = mesh.force(delta, delta_dot, backlash=backlash)
        out.append(Signal("gear_mesh_force", "N", F, "mesh force F(delta) + b_G delta' (eq. 28), Fig. 9"))
        out.append(Signal("mesh_deformation", "m", delta, "delta = c_G^T q, > 0 in traction contact"))
        regime = mesh.regime(delta) if backlash else np.full(delta.shape, CONTACT)
        out.append(Signal("mesh_regime", "-", regime.astype(float),
                          f"{CONTACT} contact, {GAP} gap, {BACK_FLANK} back flank"))
    # silent blocks: force on the stator's support, stator frame components; dynamic = minus the static state
    for blk in ("A", "B", "C"):
        if not wanted(*(f"silent_block_B_dynamic_force_{axis}" for axis in "xyz" if blk == "B"),
                      f"silent_block_{blk}_dynamic_force", f"silent_block_{blk}_total_force"):
            continue
        c = _coupling(model, f"silent_block_{blk}")
        f_total = c.force(geom, q, qd)[:3]
        comps = f_total - c.force(geom, q_st, at_rest)[:3]
        if blk == "B":
            for axis, comp in zip("xyz", comps):
                out.append(Signal(f"silent_block_B_dynamic_force_{axis}", "N", comp,
                                  f"dynamic force of silent block B, {axis}_S"))
        out.append(Signal(f"silent_block_{blk}_dynamic_force", "N", np.linalg.norm(comps, axis=0),
                          f"magnitude of the dynamic force of silent block {blk}"
                          + (", Fig. 10" if blk == "B" else "")))
        out.append(Signal(f"silent_block_{blk}_total_force", "N", np.linalg.norm(f_total, axis=0),
                          f"magnitude of the total force of silent block {blk} (static share included)"))
    if wanted("ring_17_packet_dynamic_torsion", "ring_17_packet_total_torsion"):
        bars = _coupling(model, "bars_17_6")
        d_torsion = bars.deformation_matrix(geom)[3]
        tors_total = d_torsion @ q
        tors0 = d_torsion @ model.static_state
        out.append(Signal("ring_17_packet_dynamic_torsion", "rad", tors_total - tors0,
                          "dynamic torsion phi_17 - phi_6 of the copper bars, Fig. 11"))
        out.append(Signal("ring_17_packet_total_torsion", "rad", tors_total,
                          "total torsion phi_17 - phi_6 of the copper bars (static share included)"))
    for brg in ("B1", "B2"):
        if not wanted(f"bearing_{brg}_dynamic_radial_force", f"bearing_{brg}_total_radial_force"):
            continue
        c = _coupling(model, f"bearing_{brg}")
        f_total = c.force(geom, q, qd)
        f = f_total - c.force(geom, q_st, at_rest)
        out.append(Signal(f"bearing_{brg}_dynamic_radial_force", "N", np.hypot(f[1], f[2]),
                          f"dynamic radial force of bearing {brg}" + (", Fig. 12" if brg == "B2" else "")))
        out.append(Signal(f"bearing_{brg}_total_radial_force", "N", np.hypot(f_total[1], f_total[2]),
                          f"total radial force of bearing {brg} (static share included)"))
    for name in ("disc_clutch", "claw_clutch"):
        if wanted(f"{name}_torque"):
            c = _coupling(model, name)
            out.append(Signal(f"{name}_torque", "N m", c.force(geom, q, qd)[3],
                              f"torque transmitted by the {name.replace('_', ' ')}"))
    for ct in model.contacts:
        if wanted(f"creepage_{ct.node}"):
            s = dofs.node_start(ct.node)
            out.append(Signal(f"creepage_{ct.node}", "-", ct.creepage(qd[s:s + 6]),
                              f"longitudinal creepage of wheel {ct.node}, eq. (19)"))
    if wanted("motor_torque"):
        out.append(Signal("motor_torque", "N m", model.torque(t), "air-gap torque M(t), eq. (33)-(34)"))
    # steady rolling at the creepage s0 of eq. (19): the wheels turn at v (1 + s0) / r, the rotor r_G / r_P faster
    omega_R, omega_W = (w * (1.0 + model.s0) for w in operating_spins(model.params))
    for name, nodes, nominal in (("rotor_speed", dofs.BLOCKS[0].nodes, omega_R),
                                 ("wheelset_speed", dofs.WHEELSET_NODES, omega_W)):
        if not wanted(name):
            continue
        e = spin_mode(nodes)
        J = e @ model.M @ e
        out.append(Signal(name, "rad/s", nominal + (e @ model.M @ qd) / J,
                          f"absolute spin: the rolling value {nominal:.4g} rad/s plus the angular-momentum-weighted "
                          "mean of the nodes' spin deviations"))
    return out if names is None else [s for s in out if s.name in names]


def spin_mode(nodes) -> np.ndarray:
    """The unit rigid turn of ``nodes`` about their shaft axis (phi of each node = 1, all else 0)."""
    e = np.zeros(dofs.N_DOF)
    for n in nodes:
        e[dofs.node_start(n) + (0 if n == 19 else 3)] = 1.0  # the gearbox wheel has phi_19 only
    return e


def mesh_events(t: np.ndarray, regime: np.ndarray) -> dict:
    """First mesh opening and counts of contact losses and back-flank contacts from a sampled regime."""
    r = np.asarray(regime).astype(int)
    losses = int(np.sum((r[:-1] == CONTACT) & (r[1:] != CONTACT)))
    back = int(np.sum((r[:-1] != BACK_FLANK) & (r[1:] == BACK_FLANK)))
    opened = np.nonzero(r != CONTACT)[0]
    return {"first_mesh_opening_s": float(t[opened[0]]) if opened.size else None,
            "mesh_contact_losses": losses, "back_flank_contacts": back}
