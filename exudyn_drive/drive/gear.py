"""Gear mesh between pinion (node 16) and gearbox wheel (node 19): eq. (11)-(17), (28)-(32).

Misprints handled (MODEL.md sect. 3): delta_19 of eq. (14) has six entries, derived here
from (11)-(12); the phi_19 coefficient is r_G cos(alpha) cos(beta) (eq. 16, 32), and
K_P,G = k_G c_G c_G^T follows from E_d = 1/2 k_G d_n^2, which settles eq. (17).

Sign: with this layout the paper's d_n is negative under traction; we use the total mesh
deformation delta = -d_n = c_G^T q (c_G flipped), so that traction gives delta_st > 0
(MODEL.md sect. 5). K_P,G is unchanged by the flip.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..parameters.schema import Gear
from . import dofs
from .geometry import DriveGeometry

CONTACT, GAP, BACK_FLANK = 0, 1, 2
REGIME_NAMES = {CONTACT: "contact", GAP: "gap", BACK_FLANK: "back_flank"}


@dataclass(frozen=True)
class MeshEvent:
    """A change of the mesh regime at ``time`` [s] (0 contact, 1 gap, 2 back flank)."""

    time: float
    before: int
    after: int


def regime_of(delta: float, u_G: float) -> int:
    """The mesh regime of a total deformation delta (eq. 29 in total coordinates), scalar and fast."""
    if delta >= 0.0:
        return CONTACT
    return GAP if delta >= -u_G else BACK_FLANK


def correction_of(delta: float, k_G: float, u_G: float) -> float:
    """Delta F(delta) of eq. (29) in total coordinates: F(delta) - k_G delta, scalar."""
    if delta >= 0.0:
        return 0.0
    return -k_G * delta if delta >= -u_G else k_G * u_G


def tangent_of(delta: float, k_G: float, u_G: float) -> float:
    """d F / d delta of the mesh spring: 0 in the gap, k_G on either flank."""
    return 0.0 if regime_of(delta, u_G) == GAP else k_G


def normal_vector(alpha: float, beta: float) -> np.ndarray:
    """e_n in (xi, eta, zeta), eq. (12)."""
    return np.array([np.cos(alpha) * np.cos(beta), np.sin(alpha), np.cos(alpha) * np.sin(beta)])


def delta_16(g: Gear) -> np.ndarray:
    """Coefficients of q_16 (rotor frame) in d_n, eq. (14)."""
    ca, sa, cb, sb, cg, sg = (np.cos(g.alpha), np.sin(g.alpha), np.cos(g.beta), np.sin(g.beta),
                              np.cos(g.gamma), np.sin(g.gamma))
    return np.array([ca * sb, ca * cb * cg - sa * sg, ca * cb * sg + sa * cg,
                     -g.r_P * ca * cb, g.r_P * ca * sb * cg, g.r_P * ca * sb * sg])


def delta_19(g: Gear) -> np.ndarray:
    """Coefficients of q_19 (gearbox frame) in d_n, eq. (14) with its misprint removed."""
    ca, sa, cb, sb, cg, sg = (np.cos(g.alpha), np.sin(g.alpha), np.cos(g.beta), np.sin(g.beta),
                              np.cos(g.gamma), np.sin(g.gamma))
    return np.array([ca * sb, -ca * cb * cg + sa * sg, ca * cb * sg + sa * cg,
                     g.r_G * ca * cb, g.r_G * ca * sb * cg, -g.r_G * ca * sb * sg])


def c_G_paper(g: Gear, geom: DriveGeometry) -> np.ndarray:
    """The paper's c_G of eq. (32): d_n = c_G^T q, via q_19 = T_19,20 q_20 + phi_19 e_4 (eq. 15-16)."""
    c = np.zeros(dofs.N_DOF)
    s16 = dofs.node_start(16)
    c[s16:s16 + 6] = delta_16(g)
    c += delta_19(g) @ geom.node_motion(19)
    return c


@dataclass(frozen=True)
class GearMesh:
    """The mesh on the total normal deformation delta = c_G^T q (eq. 28-29 in total coordinates).

    Force law (MODEL.md sect. 5): F = k_G delta (delta >= 0, contact), 0 (-u_G <= delta < 0,
    gap), k_G (delta + u_G) (delta < -u_G, back flank), plus b_G d(delta)/dt in every regime
    (eq. 28, B_P,G constant as in eq. 30). ``linear`` means k_G delta for every delta.
    """

    c_G: np.ndarray
    k_G: float
    b_G: float
    u_G: float

    @classmethod
    def from_parameters(cls, g: Gear, geom: DriveGeometry) -> "GearMesh":
        return cls(c_G=-c_G_paper(g, geom), k_G=g.k_G, b_G=g.beta_G * g.k_G, u_G=g.u_G)

    @property
    def stiffness_matrix(self) -> np.ndarray:
        """K_P,G = k_G c_G c_G^T (eq. 17)."""
        return self.k_G * np.outer(self.c_G, self.c_G)

    @property
    def damping_matrix(self) -> np.ndarray:
        """B_P,G = b_G c_G c_G^T (after eq. 32)."""
        return self.b_G * np.outer(self.c_G, self.c_G)

    def regime(self, delta: np.ndarray | float) -> np.ndarray:
        d = np.asarray(delta)
        return np.where(d >= 0, CONTACT, np.where(d >= -self.u_G, GAP, BACK_FLANK))

    def spring_force(self, delta: np.ndarray | float, backlash: bool = True) -> np.ndarray:
        """Elastic mesh force F(delta) [N], positive when the flanks press in traction."""
        d = np.asarray(delta, dtype=float)
        if not backlash:
            return self.k_G * d
        return np.where(d >= 0, self.k_G * d, np.where(d >= -self.u_G, 0.0, self.k_G * (d + self.u_G)))

    def correction(self, delta: np.ndarray | float) -> np.ndarray:
        """Delta F of eq. (29) in total coordinates: F(delta) - k_G delta."""
        return self.spring_force(delta) - self.k_G * np.asarray(delta, dtype=float)

    def force(self, delta: np.ndarray | float, delta_dot: np.ndarray | float, backlash: bool = True) -> np.ndarray:
        """Total mesh force F = F(delta) + b_G d(delta)/dt [N] (eq. 28)."""
        return self.spring_force(delta, backlash) + self.b_G * np.asarray(delta_dot, dtype=float)
