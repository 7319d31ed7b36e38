"""Spring-damper couplings between subsystems (paper, sect. 3 and 4; docs/model.md sect. 4).

Every coupling is one `Coupling`: a point ``point`` (in S) seen from two nodes, a principal
frame, and six principal stiffnesses and dampings (three translations, three rotations).
Its deformation is d = T (J_a - J_b) q, with J the point motions of `DriveGeometry` and T =
blockdiag(F, F) the turn from S into the principal frame F; its energy is 1/2 d^T K d, so
K_c = D^T K D (the identity dE/dq = K q of the paper, eq. 9). The rotor bearings are eq.
(6)-(10) in this form; the silent blocks, clutches, journals, track, packet and copper-bar
springs are the same form with other points and stiffnesses.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DriveInputError
from ..parameters.schema import Clutch, DriveParameters
from .geometry import GROUND, T_S_RM, DriveGeometry


@dataclass(frozen=True)
class Coupling:
    """A linear 6-component spring-damper between the same point on two nodes.

    name: signal-friendly name (``silent_block_B``); node_a, node_b: paper node numbers
    (0 = bogie frame / ground); point: where it acts, in S; frame: rows are the principal
    directions (xi, eta, zeta) in S; stiffness, damping: 6 principal values
    [k_xi, k_eta, k_zeta, k_rot_xi, k_rot_eta, k_rot_zeta]; subsystem: the block whose
    K it belongs to (``rotor`` for the packet and copper-bar springs) or ``coupling``.
    """

    name: str
    node_a: int
    node_b: int
    point: tuple[float, float, float]
    frame: tuple[tuple[float, ...], ...]
    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    subsystem: str = "coupling"

    def __post_init__(self) -> None:
        for label, values in (("stiffness", self.stiffness), ("damping", self.damping)):
            if len(values) != 6 or not all(np.isfinite(v) and v >= 0 for v in values):
                raise DriveInputError(f"coupling {self.name!r} {label} = {values}: expected 6 finite values >= 0")
        F = np.asarray(self.frame)
        if F.shape != (3, 3) or not np.allclose(F @ F.T, np.eye(3), atol=1e-12):
            raise DriveInputError(f"coupling {self.name!r} frame: expected a 3 x 3 rotation matrix")

    def deformation_matrix(self, geom: DriveGeometry) -> np.ndarray:
        """6 x 187 D with d = D q in the principal frame."""
        F = np.asarray(self.frame)
        T = np.block([[F, np.zeros((3, 3))], [np.zeros((3, 3)), F]])
        p = np.asarray(self.point)
        return T @ (geom.point_motion(self.node_a, p) - geom.point_motion(self.node_b, p))

    def stiffness_matrix(self, geom: DriveGeometry) -> np.ndarray:
        D = self.deformation_matrix(geom)
        return D.T @ (np.asarray(self.stiffness)[:, None] * D)

    def damping_matrix(self, geom: DriveGeometry) -> np.ndarray:
        D = self.deformation_matrix(geom)
        return D.T @ (np.asarray(self.damping)[:, None] * D)

    def force(self, geom: DriveGeometry, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Force and moment (principal frame) the coupling exerts on node_b; q, qd: (187,) or (187, nt)."""
        D = self.deformation_matrix(geom)
        k = np.asarray(self.stiffness)
        c = np.asarray(self.damping)
        if q.ndim == 2:
            k, c = k[:, None], c[:, None]
        return k * (D @ q) + c * (D @ qd)


def _principal_frame(alpha: float) -> np.ndarray:
    """T_i of eq. (8): turn by the principal-direction angle alpha about x."""
    c, s = np.cos(alpha), np.sin(alpha)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _frame(F: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in F)


def _pt(x: np.ndarray) -> tuple[float, float, float]:
    return (float(x[0]), float(x[1]), float(x[2]))


def rotor_bearings(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    """B1 (node 3, radial-axial) and B2 (node 14, k_xi14 = 0) to the stator, eq. (6)-(10).

    The principal frame is T_i T_S,RM: eq. (7) measures the deformation in the rotor frame.
    """
    b = p.rotor_bearings
    out = []
    for name, node, k, alpha in (("bearing_B1", 3, (b.B1_k_axial, b.B1_k_eta, b.B1_k_zeta), b.B1_alpha),
                                 ("bearing_B2", 14, (0.0, b.B2_k_eta, b.B2_k_zeta), b.B2_alpha)):
        stiff = (*k, 0.0, 0.0, 0.0)
        out.append(Coupling(name, node_a=node, node_b=20, point=_pt(geom.positions[node]),
                            frame=_frame(_principal_frame(alpha) @ T_S_RM), stiffness=stiff,
                            damping=tuple(b.beta_B * x for x in stiff)))
    return out


def silent_blocks(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    """A, B, C: stator to the bogie frame, K_S,BF = sum T_X^T K_X T_X (docs/model.md sect. 4).

    Viscous damping from the loss factor at the reference frequency: b = eta k / (2 pi f).
    """
    sb, lay = p.silent_blocks, p.layout
    beta = sb.loss_factor / (2 * np.pi * sb.reference_frequency)
    out = []
    for name, k, point in (("silent_block_A", sb.A_k, lay.silent_block_A),
                           ("silent_block_B", sb.B_k, lay.silent_block_B),
                           ("silent_block_C", sb.C_k, lay.silent_block_C)):
        stiff = (*k, 0.0, 0.0, 0.0)
        out.append(Coupling(name, node_a=20, node_b=GROUND, point=_pt(np.asarray(point)),
                            frame=_frame(np.eye(3)), stiffness=stiff, damping=tuple(beta * x for x in stiff)))
    return out


def _clutch(name: str, c: Clutch, node_a: int, node_b: int, point: np.ndarray) -> Coupling:
    stiff = (c.k_axial, c.k_radial, c.k_radial, c.k_torsion, c.k_tilting, c.k_tilting)
    return Coupling(name, node_a, node_b, _pt(point), _frame(np.eye(3)), stiff, tuple(c.beta * x for x in stiff))


def clutches(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    """Disc clutch DS (gearbox wheel 19 - hollow shaft 21) and claw clutch CC (25 - wheel 30)."""
    return [_clutch("disc_clutch", p.disc_clutch, 19, 21, geom.positions[21]),
            _clutch("claw_clutch", p.claw_clutch, 25, 30, geom.positions[25])]


def primary_suspension(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    """Journals 27 and 31 to the bogie frame: lateral (x), vertical (y), longitudinal (z)."""
    ps = p.primary_suspension
    stiff = (ps.k_lateral, ps.k_vertical, ps.k_longitudinal, 0.0, 0.0, 0.0)
    damp = (ps.b_lateral, ps.b_vertical, ps.b_longitudinal, 0.0, 0.0, 0.0)
    return [Coupling(f"journal_{n}", n, GROUND, _pt(geom.positions[n]), _frame(np.eye(3)), stiff, damp)
            for n in (27, 31)]


def track(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    """Track under each wheel: k_R, b_R from v_28 (v_30) to the ground (docs/model.md sect. 3, 4).

    The track mass m_R is added to the vertical mass of the wheel node in the wheelset block.
    """
    t = p.track
    return [Coupling(f"track_{n}", n, GROUND, _pt(geom.positions[n]), _frame(np.eye(3)),
                     (0.0, t.k_R, 0.0, 0.0, 0.0, 0.0), (0.0, t.b_R, 0.0, 0.0, 0.0, 0.0)) for n in (28, 30)]


def packet_springs(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    """Springs between neighbouring packet bodies (nodes 6-10), at the midpoints, rotor frame.

    Acting at the midpoint keeps a rigid turn of the pair free of strain.
    """
    r = p.rotor
    stiff = (r.packet_k_axial, r.packet_k_shear, r.packet_k_shear,
             r.packet_k_torsion, r.packet_k_bending, r.packet_k_bending)
    out = []
    for a in (6, 7, 8, 9):
        mid = 0.5 * (geom.positions[a] + geom.positions[a + 1])
        out.append(Coupling(f"packet_{a}_{a + 1}", a, a + 1, _pt(mid), _frame(T_S_RM), stiff,
                            tuple(r.beta_RM * x for x in stiff), subsystem="rotor"))
    return out


def copper_bars(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    """Copper bars: ring 17 to packet node 6, ring 18 to node 10, acting at the ring centre.

    The Fig. 11 quantity, phi_17 - phi_6, is the torsional deformation of ``bars_17_6``.
    """
    r = p.rotor
    stiff = (r.bars_k_axial, r.bars_k_radial, r.bars_k_radial, r.bars_k_torsion, r.bars_k_bending, r.bars_k_bending)
    return [Coupling(f"bars_{ring}_{node}", ring, node, _pt(geom.positions[ring]), _frame(T_S_RM), stiff,
                     tuple(r.beta_RM * x for x in stiff), subsystem="rotor")
            for ring, node in ((17, 6), (18, 10))]


def all_couplings(p: DriveParameters, geom: DriveGeometry) -> list[Coupling]:
    return [*packet_springs(p, geom), *copper_bars(p, geom), *rotor_bearings(p, geom), *silent_blocks(p, geom),
            *clutches(p, geom), *primary_suspension(p, geom), *track(p, geom)]
