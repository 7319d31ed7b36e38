"""Gear mesh between pinion (node 16) and gearbox wheel (node 19): eq. (11)-(17), (28)-(32).

Misprints handled (docs/model.md sect. 5): delta_19 of eq. (14) has six entries, derived here
from (11)-(12); the phi_19 coefficient is r_G cos(alpha) cos(beta) (eq. 16, 32), and
K_P,G = k_G c_G c_G^T follows from E_d = 1/2 k_G d_n^2, which settles eq. (17).

Sign: with this layout the paper's d_n is negative under traction; we use the total mesh
deformation delta = -d_n = c_G^T q (c_G flipped), so that traction gives delta_st > 0
(docs/model.md sect. 5). K_P,G is unchanged by the flip.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..parameters.schema import Gear
from . import dofs
from .geometry import DriveGeometry
from .ops import NUMPY, Ops

CONTACT, GAP, BACK_FLANK = 0, 1, 2
REGIME_NAMES = {CONTACT: "contact", GAP: "gap", BACK_FLANK: "back_flank"}


@dataclass(frozen=True)
class MeshEvent:
    """A change of the mesh regime at ``time`` [s] (0 contact, 1 gap, 2 back flank)."""

    time: float
    before: int
    after: int


# ---- the three-regime backlash law (eq. 28-29 in total coordinates), written once ----
def mesh_regime(delta, u_G: float, ops: Ops = NUMPY):
    """The mesh regime of a total deformation delta: CONTACT (delta >= 0), GAP, BACK_FLANK (delta < -u_G)."""
    c = ops.const
    return ops.where(delta >= c(0.0), c(CONTACT), ops.where(delta >= c(-u_G), c(GAP), c(BACK_FLANK)))


def mesh_spring_force(delta, k_G: float, u_G: float, ops: Ops = NUMPY):
    """Elastic mesh force F(delta) [N]: k_G delta, 0 in the gap, k_G (delta + u_G) on the back flank."""
    c = ops.const
    return ops.where(delta >= c(0.0), c(k_G) * delta,
                     ops.where(delta >= c(-u_G), c(0.0), c(k_G) * (delta + c(u_G))))


def mesh_correction_affine(regime: int, k_G: float, u_G: float) -> tuple[float, float]:
    """(a, b) with Delta F = a delta + b inside one regime (eq. 29): contact (0, 0), gap (-k_G, 0),
    back flank (0, k_G u_G). The reference engine's regime matrices are K + a c c^T and f - b c."""
    return {CONTACT: (0.0, 0.0), GAP: (-k_G, 0.0), BACK_FLANK: (0.0, k_G * u_G)}[int(regime)]


def mesh_correction(delta, k_G: float, u_G: float, ops: Ops = NUMPY):
    """Delta F of eq. (29) in total coordinates, F(delta) - k_G delta: 0, -k_G delta, k_G u_G."""
    c = ops.const
    (a0, b0), (a1, b1), (a2, b2) = (mesh_correction_affine(r, k_G, u_G) for r in (CONTACT, GAP, BACK_FLANK))
    return ops.where(delta >= c(0.0), c(a0) * delta + c(b0),
                     ops.where(delta >= c(-u_G), c(a1) * delta + c(b1), c(a2) * delta + c(b2)))


def mesh_tangent(delta, k_G: float, u_G: float, ops: Ops = NUMPY):
    """d F / d delta of the mesh spring: k_G on either flank, 0 in the gap."""
    c = ops.const
    return ops.where(delta >= c(0.0), c(k_G), ops.where(delta >= c(-u_G), c(0.0), c(k_G)))


def mesh_correction_potential(delta, k_G: float, u_G: float, ops: Ops = NUMPY):
    """U(delta) with dU/d delta = Delta F: 0 in contact, -k_G delta^2 / 2 in the gap, linear beyond."""
    c = ops.const
    return ops.where(delta >= c(0.0), c(0.0),
                     ops.where(delta >= c(-u_G), c(-0.5 * k_G) * delta**2,
                               c(-0.5 * k_G * u_G**2) + c(k_G * u_G) * (delta + c(u_G))))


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

    Force law (docs/model.md sect. 5): F = k_G delta (delta >= 0, contact), 0 (-u_G <= delta < 0,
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
        """CONTACT, GAP or BACK_FLANK (integers) of each delta."""
        return mesh_regime(np.asarray(delta, dtype=float), self.u_G).astype(int)

    def spring_force(self, delta: np.ndarray | float, backlash: bool = True) -> np.ndarray:
        """Elastic mesh force F(delta) [N], positive when the flanks press in traction."""
        d = np.asarray(delta, dtype=float)
        if not backlash:
            return self.k_G * d
        return mesh_spring_force(d, self.k_G, self.u_G)

    def correction(self, delta: np.ndarray | float) -> np.ndarray:
        """Delta F of eq. (29) in total coordinates: F(delta) - k_G delta."""
        return mesh_correction(np.asarray(delta, dtype=float), self.k_G, self.u_G)

    def force(self, delta: np.ndarray | float, delta_dot: np.ndarray | float, backlash: bool = True) -> np.ndarray:
        """Total mesh force F = F(delta) + b_G d(delta)/dt [N] (eq. 28)."""
        return self.spring_force(delta, backlash) + self.b_G * np.asarray(delta_dot, dtype=float)
