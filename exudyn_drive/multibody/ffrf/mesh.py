"""The gear mesh from where the teeth are: pinion and gearbox wheel poses relative to the gearbox (stator).

The mesh deformation is eq. (11)-(12) applied to the actual relative motion, without linearizing
the rotations: the pinion's translation and rotation relative to the stator frame (pinion pose
A_S^T (x_16 - x_S), E_16 = T^T A_S^T A_16 in the rotor frame), split into its twist phi_16 (the
unbounded spin) and its swing (tilts tau_y, tau_z), and the gearbox wheel's twist phi_19 relative to
the stator:

    delta = c_u . u_16 + c_phi phi_16 + c_tau . tau_16 + c_19 phi_19

with the coefficients of c_G (drive/gear.py). For involute flanks the normal advance is the base
radius times the angle at any size, so the twists enter linearly; in rolling c_phi Omega_R +
c_19 Omega_W = 0 and delta stays bounded however far the gears turn. A rigid motion of the whole
gearbox changes nothing (relative poses); the small-motion limit is c_G^T q exactly (test).

The force F = F_spring(delta) + b_G delta' with the three-regime law of drive/gear.py, k_G possibly
varying with the tooth engagement, k_G(phi_16) = k_G (1 + a cos(z_P phi_16)). Its generalized forces
follow from virtual work, d delta = g . (virtual motion): force -F A_S T c_u and torque -F A_S T g on
the pinion, torque -F c_19 A_S e_x on the wheel, the reactions on the stator (at its centre).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...drive.gear import mesh_regime, mesh_spring_force
from ...drive.ops import SCALAR
from .kinematics import Unwrapper, swing_twist


def _mat(A) -> list[list[float]]:
    """Nested rows of floats from nested rows or a flat sequence of 9."""
    if len(A) == 3:
        return [[float(x) for x in row] for row in A]
    A = [float(a) for a in np.ravel(A)]
    return [A[0:3], A[3:6], A[6:9]]


def _mT_v(A, v):  # A^T v
    return [A[0][i] * v[0] + A[1][i] * v[1] + A[2][i] * v[2] for i in range(3)]


def _m_v(A, v):  # A v
    return [A[i][0] * v[0] + A[i][1] * v[1] + A[i][2] * v[2] for i in range(3)]


def _mT_m(A, B):  # A^T B
    return [[sum(A[k][i] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


@dataclass
class MeshState:
    """One evaluation: deformation [m], its rate [m/s], force [N], the engagement stiffness [N/m] and the
    generalized forces (global components): pinion force/torque, wheel torque, stator force/torque."""

    delta: float
    delta_dot: float
    force: float
    k: float
    f_pinion: list
    m_pinion: list
    m_wheel: list
    f_stator: list
    m_stator: list
    phi_16: float
    phi_19: float


class GeometricMesh:
    """delta, its rate and the mesh loads from the poses of pinion, wheel and stator (pure floats).

    c_G: the drive's mesh vector (187); rho_ref: reference pinion centre relative to the stator centre
    (S); T: the rotor frame in S (diagonal signs); k_G, b_G, u_G: the law; variation a and teeth z_P:
    k_G(phi_16); backlash False: k_G delta for every delta.
    """

    def __init__(self, c_G, rho_ref, T_diag, k_G: float, b_G: float, u_G: float, variation: float = 0.0,
                 z_P: float = 0.0, backlash: bool = True):
        from ...drive import dofs

        s16 = dofs.node_start(16)
        self.cu = [float(v) for v in c_G[s16:s16 + 3]]
        self.cp, self.cy, self.cz = (float(v) for v in c_G[s16 + 3:s16 + 6])
        self.c19 = float(c_G[dofs.index("phi_19")])
        self.rho_ref = [float(v) for v in rho_ref]
        self.s = [float(v) for v in T_diag]
        self.k_G, self.b_G, self.u_G = float(k_G), float(b_G), float(u_G)
        self.variation, self.z_P = float(variation), float(z_P)
        self.backlash = bool(backlash)
        self.unwrap16 = Unwrapper(0.0)
        self.unwrap19 = Unwrapper(0.0)
        self.damping_boost = 1.0  # mesh damping factor of the static relaxation (static build)

    def stiffness(self, phi_16: float) -> float:
        """k_G(phi_16): the mesh stiffness at the pinion's angle relative to the gearbox."""
        if not self.variation:
            return self.k_G
        return self.k_G * (1.0 + self.variation * math.cos(self.z_P * phi_16))

    def _relative(self, x16, A16, xS, AS, AW):
        AS, A16, AW = _mat(AS), _mat(A16), _mat(AW)
        s = self.s
        d = [float(x16[i]) - float(xS[i]) for i in range(3)]
        rho = _mT_v(AS, d)
        u = [s[i] * (rho[i] - self.rho_ref[i]) for i in range(3)]       # rotor-frame components
        R = _mT_m(AS, A16)
        E = [[s[i] * R[i][j] for j in range(3)] for i in range(3)]  # T^T A_S^T A_16 (A_16 = A_S T E)
        W = _mT_m(AS, AW)
        return AS, d, u, E, W

    def twists(self, x16, A16, xS, AS, AW) -> tuple[float, float]:
        """The wrapped twists of pinion and wheel relative to the stator (for the unwrappers)."""
        AS, d, u, E, W = self._relative(x16, A16, xS, AS, AW)
        return swing_twist(E)[0], swing_twist(W)[0]

    def accept(self, x16, A16, xS, AS, AW) -> None:
        p16, p19 = self.twists(x16, A16, xS, AS, AW)
        self.unwrap16.accept(p16)
        self.unwrap19.accept(p19)

    def evaluate(self, x16, A16, v16, w16, xS, AS, vS, wS, AW, wW) -> MeshState:
        AS_, d, u, E, W = self._relative(x16, A16, xS, AS, AW)
        s = self.s
        phi_w, ty, tz, D = swing_twist(E)
        phi16 = self.unwrap16.value(phi_w)
        p19_w, _, _, D19 = swing_twist(W)
        phi19 = self.unwrap19.value(p19_w)
        cu, cp, cy, cz, c19 = self.cu, self.cp, self.cy, self.cz, self.c19
        delta = cu[0] * u[0] + cu[1] * u[1] + cu[2] * u[2] + cp * phi16 + cy * ty + cz * tz + c19 * phi19
        # rates: relative velocity and angular velocities seen in the stator frame
        wS_, w16_, wW_ = [float(v) for v in wS], [float(v) for v in w16], [float(v) for v in wW]
        dv = [float(v16[i]) - float(vS[i]) for i in range(3)]
        rel_v = _mT_v(AS_, [dv[i] - c for i, c in enumerate(_cross(wS_, d))])
        ud = [s[i] * rel_v[i] for i in range(3)]
        wr = _mT_v(AS_, [w16_[i] - wS_[i] for i in range(3)])
        wE = [s[i] * wr[i] for i in range(3)]                              # spatial angular velocity of E
        g = [cp * D[0][j] + cy * D[1][j] + cz * D[2][j] for j in range(3)]   # d delta / d(rotation of E)
        wWr = _mT_v(AS_, [wW_[i] - wS_[i] for i in range(3)])
        h = D19[0]                                                           # d phi_19 / d(rotation of W)
        delta_dot = (cu[0] * ud[0] + cu[1] * ud[1] + cu[2] * ud[2] + g[0] * wE[0] + g[1] * wE[1] + g[2] * wE[2]
                     + c19 * (h[0] * wWr[0] + h[1] * wWr[1] + h[2] * wWr[2]))
        k = self.stiffness(phi16)
        F = ((mesh_spring_force(delta, k, self.u_G, SCALAR) if self.backlash else k * delta)
             + self.b_G * self.damping_boost * delta_dot)
        w = _m_v(AS_, [s[i] * cu[i] for i in range(3)])                     # d delta / d x_16 (global)
        gm = _m_v(AS_, [s[i] * g[i] for i in range(3)])                     # d delta / d theta_16 (global)
        hw = _m_v(AS_, [c19 * h[i] for i in range(3)])                       # d delta / d theta_W (global)
        f_p = [-F * w[i] for i in range(3)]
        m_p = [-F * gm[i] for i in range(3)]
        m_w = [-F * hw[i] for i in range(3)]
        dxw = _cross(d, w)
        m_s = [F * (dxw[i] + gm[i] + hw[i]) for i in range(3)]
        return MeshState(delta, delta_dot, F, k, f_p, m_p, m_w, [F * w[i] for i in range(3)], m_s, phi16, phi19)

    def regime(self, delta: float) -> int:
        return int(mesh_regime(delta, self.u_G, SCALAR)) if self.backlash else 0
