"""The five mutually isolated subsystems and their matrices (paper, sect. 2, eq. 1-4).

Rotor RM: 15 Rayleigh beam elements on nodes 1-16 (our FE), packet bodies (mass and inertia on
nodes 6-10, docs/model.md sect. 3), pinion on node 16, rings 17 and 18 as rigid bodies; K_RM also
holds the packet inter-body springs and the copper bars (couplings with subsystem ``rotor``).
Gearbox wheel G: I_G on phi_19. Stator S: rigid body at node 20 (eq. 2). Hollow shaft H and
wheelset W: beams with rigid discs; the track mass m_R sits on v_28 and v_30.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fe.beam import Material, Section
from ..fe.rigid import Disc, rigid_mass_matrix
from ..fe.shaft import Shaft
from ..parameters.schema import DriveParameters
from . import dofs


@dataclass(frozen=True)
class FlexibleBody:
    """A shaft FE body: nodes (paper numbers), its matrices in its own frame, damping factor beta, and its
    spin at the operating point [rad/s] about its own +x axis (pure rolling)."""

    name: str
    nodes: tuple[int, ...]
    shaft: Shaft
    beta: float
    spin: float = 0.0

    @property
    def matrices(self):
        return self.shaft.matrices()

    @property
    def gyroscopic_matrix(self) -> np.ndarray:
        """Omega G of the shaft, its discs included (M q'' + (D + Omega G) q' + K q = f, fe/shaft.py)."""
        return self.spin * self.matrices.G


@dataclass(frozen=True)
class RigidBody:
    """A rigid body with its 6 coordinates at its centre of gravity (node); ``spin`` [rad/s] about the node
    frame's x axis at the operating point (the rings turn with the rotor, the stator stands)."""

    name: str
    node: int
    mass: float
    inertia: tuple[float, float, float]  # principal, about the node frame's axes
    spin: float = 0.0

    @property
    def mass_matrix(self) -> np.ndarray:
        return rigid_mass_matrix(self.mass, np.diag(self.inertia))

    @property
    def gyroscopic_matrix(self) -> np.ndarray:
        """Omega G of the body on its 6 coordinates: spin times the polar inertia I_xx (fe/rigid.py)."""
        return self.spin * Disc(0, self.mass, self.inertia[0], self.inertia[1]).gyroscopic_matrix()


@dataclass(frozen=True)
class SpinningInertia:
    """A polar inertia spinning inside a body without coordinates of its own: the gearbox wheel in the
    gearbox (its torsion is phi_19, its tilts are the stator's). Gyroscopic on the node's tilt coordinates."""

    name: str
    node: int
    polar_inertia: float
    spin: float

    @property
    def gyroscopic_matrix(self) -> np.ndarray:
        return self.spin * Disc(0, 0.0, self.polar_inertia, 0.0).gyroscopic_matrix()


@dataclass(frozen=True)
class CoordinateMass:
    """A mass (or inertia) on one coordinate: I_G on phi_19, the track mass m_R on v_28."""

    name: str
    coordinate: str
    mass: float


@dataclass(frozen=True)
class InertiaCoupling:
    """A mass-matrix term between two coordinates: ``inertia`` at (a, b) and (b, a) of M. The gearbox wheel
    turns by phi_19 relative to the gearbox, which turns by phi_20 with the stator (eq. 15), so its
    kinetic energy is I_G (phi_19' + phi_20')^2 / 2: I_G on phi_19 (`CoordinateMass`), I_G on phi_20
    (inside the stator's I_xx: the data's stator includes the wheel) and I_G between the two."""

    name: str
    coordinate_a: str
    coordinate_b: str
    inertia: float


def _steel(p: DriveParameters) -> Material:
    return Material(E=p.steel.E, G=p.steel.G, density=p.steel.density)


def operating_spins(p: DriveParameters) -> tuple[float, float]:
    """(Omega_R, Omega_W) [rad/s] of pure rolling at the operating speed: omega_W = v / r about +x of
    the stator frame, omega_M = omega_W r_G / r_P about +x of the rotor frame (paper, sect. 2)."""
    omega_W = p.operating_point.speed / p.wheel_rail.r
    return omega_W * p.gear.r_G / p.gear.r_P, omega_W


def rotor_shaft(p: DriveParameters) -> FlexibleBody:
    r, mat = p.rotor, _steel(p)
    x = r.node_x
    shear = p.model.shear
    sections = [Section(length=x[e + 1] - x[e], outer_diameter=r.element_outer_diameter[e], material=mat, shear=shear,
                        inner_diameter=r.element_inner_diameter[e]) for e in range(15)]
    discs = [Disc(node - 1, r.packet_body_mass, r.packet_body_polar_inertia, r.packet_body_transverse_inertia)
             for node in dofs.PACKET_NODES]
    discs.append(Disc(15, r.pinion_mass, r.pinion_polar_inertia, r.pinion_transverse_inertia))
    return FlexibleBody("rotor", dofs.ROTOR_SHAFT_NODES, Shaft(tuple(x), tuple(sections), tuple(discs)), r.beta_RM,
                        operating_spins(p)[0])


def hollow_shaft(p: DriveParameters) -> FlexibleBody:
    h, mat = p.hollow_shaft, _steel(p)
    x = h.node_x
    sections = [Section(length=x[e + 1] - x[e], outer_diameter=h.outer_diameter, material=mat, shear=p.model.shear,
                        inner_diameter=h.inner_diameter) for e in range(4)]
    discs = (Disc(0, h.disc_21_mass, h.disc_21_polar_inertia, h.disc_21_transverse_inertia),
             Disc(4, h.disc_25_mass, h.disc_25_polar_inertia, h.disc_25_transverse_inertia))
    return FlexibleBody("hollow_shaft", dofs.HOLLOW_NODES, Shaft(tuple(x), tuple(sections), discs), h.beta_H,
                        operating_spins(p)[1])


def wheelset(p: DriveParameters) -> FlexibleBody:
    w, mat = p.wheelset, _steel(p)
    x = w.node_x
    sections = [Section(length=x[e + 1] - x[e], outer_diameter=w.axle_diameter, material=mat, shear=p.model.shear)
                for e in range(6)]
    discs = (Disc(1, w.journal_mass, 0.0, 0.0),
             Disc(2, w.wheel_mass, w.wheel_polar_inertia, w.wheel_transverse_inertia),
             Disc(4, w.wheel_mass, w.wheel_polar_inertia, w.wheel_transverse_inertia),
             Disc(5, w.journal_mass, 0.0, 0.0))
    return FlexibleBody("wheelset", dofs.WHEELSET_NODES, Shaft(tuple(x), tuple(sections), discs), w.beta_W,
                        operating_spins(p)[1])


def flexible_bodies(p: DriveParameters) -> tuple[FlexibleBody, ...]:
    return rotor_shaft(p), hollow_shaft(p), wheelset(p)


def rigid_bodies(p: DriveParameters) -> tuple[RigidBody, ...]:
    r, s = p.rotor, p.stator
    ring = (r.ring_polar_inertia, r.ring_transverse_inertia, r.ring_transverse_inertia)
    omega_R = operating_spins(p)[0]
    return (RigidBody("ring_17", 17, r.ring_mass, ring, omega_R), RigidBody("ring_18", 18, r.ring_mass, ring, omega_R),
            RigidBody("stator", 20, s.m_S, (s.I_xx, s.I_yy, s.I_zz)))


def spinning_inertias(p: DriveParameters) -> tuple[SpinningInertia, ...]:
    """The gearbox wheel (I_G, at omega_W) spinning in the gearbox, which tilts with the stator (node 20)."""
    return (SpinningInertia("gearbox_wheel", 20, p.gearbox_wheel.I_G, operating_spins(p)[1]),)


def coordinate_masses(p: DriveParameters) -> tuple[CoordinateMass, ...]:
    return (CoordinateMass("gearbox_wheel", "phi_19", p.gearbox_wheel.I_G),
            CoordinateMass("track_28", "v_28", p.track.m_R), CoordinateMass("track_30", "v_30", p.track.m_R))


def inertia_couplings(p: DriveParameters) -> tuple[InertiaCoupling, ...]:
    """The gearbox wheel's coupling of phi_19 and phi_20 when ``model.gearbox_wheel_coupling`` is on (the
    paper's block-diagonal M of eq. 4 leaves it out)."""
    if not p.model.gearbox_wheel_coupling:
        return ()
    return (InertiaCoupling("gearbox_wheel_coupling", "phi_19", "phi_20", p.gearbox_wheel.I_G),)


def place(body: FlexibleBody) -> tuple[np.ndarray, np.ndarray]:
    """Global 187 x 187 mass and stiffness of a flexible body (its nodes' own frames)."""
    mats = body.matrices
    idx = np.concatenate([np.arange(dofs.node_start(n), dofs.node_start(n) + 6) for n in body.nodes])
    M = np.zeros((dofs.N_DOF, dofs.N_DOF))
    K = np.zeros_like(M)
    M[np.ix_(idx, idx)] = mats.M
    K[np.ix_(idx, idx)] = mats.K
    return M, K


def place_block(A: np.ndarray, nodes) -> np.ndarray:
    """A matrix on the coordinates of ``nodes`` (6 each, paper order) placed into the global 187 x 187."""
    idx = np.concatenate([np.arange(dofs.node_start(n), dofs.node_start(n) + 6) for n in nodes])
    G = np.zeros((dofs.N_DOF, dofs.N_DOF))
    G[np.ix_(idx, idx)] = A
    return G


def gyroscopic_matrix(p: DriveParameters) -> np.ndarray:
    """The global Omega G at the operating spins: shafts with their discs, rings, the gearbox wheel."""
    G = sum(place_block(b.gyroscopic_matrix, b.nodes) for b in flexible_bodies(p))
    G = G + sum(place_block(rb.gyroscopic_matrix, [rb.node]) for rb in rigid_bodies(p))
    return G + sum(place_block(si.gyroscopic_matrix, [si.node]) for si in spinning_inertias(p))


def mass_matrix(p: DriveParameters) -> np.ndarray:
    """Global M of eq. (4): diag[M_RM, I_G, M_S, M_H, M_W] (track masses in M_W), plus the gearbox wheel's
    coupling of phi_19 and phi_20 when the data switch it on (`inertia_couplings`)."""
    M = np.zeros((dofs.N_DOF, dofs.N_DOF))
    for body in flexible_bodies(p):
        M += place(body)[0]
    for rb in rigid_bodies(p):
        s = dofs.node_start(rb.node)
        M[s:s + 6, s:s + 6] += rb.mass_matrix
    for cm in coordinate_masses(p):
        i = dofs.index(cm.coordinate)
        M[i, i] += cm.mass
    for ic in inertia_couplings(p):
        i, j = dofs.index(ic.coordinate_a), dofs.index(ic.coordinate_b)
        M[i, j] += ic.inertia
        M[j, i] += ic.inertia
    return M
