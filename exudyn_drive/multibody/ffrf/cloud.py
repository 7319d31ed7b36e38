"""A beam FE body as the point cloud an `ObjectFFRFreducedOrder` needs (3 coordinates per mesh node).

`ObjectFFRFreducedOrder` describes a flexible body by mesh points that move as x_p + Psi_p zeta
in the body frame, with a lumped point mass each. Our bodies are beams (6 coordinates per FE
node: u, v, w, phi, theta, psi, shaft axis x). The cloud attaches points rigidly to cross-sections:

    u_p = N_t(x) q + (N_r(x) q) x r_p,

with N_t, N_r the element's own shape functions at the station x (Hermite for the Rayleigh
element, the interdependent Timoshenko interpolation with shear on) and r_p the point's offset
from the station's centre. Per element, 4 Gauss stations (exact for the cubic translations) carry
a ring of 3 equal masses at radius sqrt((R_o^2 + R_i^2) / 2): the ring reproduces rho A, the
polar rho J and the diametral rho I of the section, so T^T diag(m) T is the element's consistent
mass matrix to round-off (`tests/test_ffrf_cloud.py`). Discs: a ring (two layers at +-a when the
diametral inertia exceeds half the polar one) with their m, I_p, I_d exactly. Massless marker
rings (4 points) sit at every FE node and, as rigid levers, at coupling points off the nodes
("arms"); `MarkerSuperElementRigid` on such a ring gives the cross-section's translation and
rotation, torsion included.

Linear point motions lose the second-order rotation of the cross-sections; a spinning body then
feels a spurious centrifugal softening of its elastic rotations. `PointCloud.spin_stiffening` is
the matrix that restores it (K_sc per unit Omega^2).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...fe.rigid import cross_matrix
from ...fe.shaft import Shaft

N_GAUSS = 4     # stations per element: exact mass for cubic translations
N_MASS_RING = 3  # points per mass ring: isotropic second moments for n >= 3
N_MARKER_RING = 4


def station_matrices(xi: float, L: float, phi: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(3 x 12) translation N_t and rotation N_r of the cross-section at xi in [0, 1] of an element of
    length L, shear parameter phi (0: Rayleigh/Hermite; > 0: Timoshenko interdependent interpolation,
    Friswell et al. 2010, ch. 5). Element coordinates [u, v, w, phi, theta, psi] at both nodes;
    dv/dx = psi and dw/dx = -theta for the Rayleigh element."""
    d = 1.0 + phi
    # x-y plane, coordinates (v_i, psi_i, v_j, psi_j)
    Hv = np.array([1 - 3 * xi**2 + 2 * xi**3 + phi * (1 - xi),
                   L * (xi - 2 * xi**2 + xi**3 + 0.5 * phi * (xi - xi**2)),
                   3 * xi**2 - 2 * xi**3 + phi * xi,
                   L * (-xi**2 + xi**3 - 0.5 * phi * (xi - xi**2))]) / d
    Hp = np.array([6.0 * (-xi + xi**2) / L,
                   1 - 4 * xi + 3 * xi**2 + phi * (1 - xi),
                   6.0 * (xi - xi**2) / L,
                   -2 * xi + 3 * xi**2 + phi * xi]) / d
    Nt = np.zeros((3, 12))
    Nr = np.zeros((3, 12))
    Nt[0, 0], Nt[0, 6] = 1 - xi, xi          # axial u
    Nr[0, 3], Nr[0, 9] = 1 - xi, xi          # torsion phi
    Nt[1, [1, 5, 7, 11]] = Hv                 # v from (v, psi)
    Nr[2, [1, 5, 7, 11]] = Hp                 # psi from (v, psi)
    flip = np.array([1.0, -1.0, 1.0, -1.0])   # x-z plane: the x-y pattern with theta = -psi
    Nt[2, [2, 4, 8, 10]] = Hv * flip          # w from (w, theta)
    Nr[1, [2, 4, 8, 10]] = -Hp * flip         # theta from (w, theta)
    return Nt, Nr


def ring(n: int, radius: float, phase: float = 0.0) -> np.ndarray:
    """n points on a circle of ``radius`` in the cross-section plane (x = 0)."""
    a = phase + 2 * np.pi * np.arange(n) / n
    return np.stack([np.zeros(n), radius * np.cos(a), radius * np.sin(a)], axis=1)


@dataclass(frozen=True, eq=False)
class PointCloud:
    """Points rigidly attached to cross-sections of a beam body (body frame = FE frame).

    points (n_p, 3) reference positions; masses (n_p,); T (3 n_p, n_q) point displacements from the
    beam coordinates; Br (3 n_p, n_q) rotation of each point's cross-section; offsets (n_p, 3) from
    the station centre; rings: marker key (FE node index or arm name) -> massless ring point ids;
    centres: key -> massless centre point id.
    """

    points: np.ndarray
    masses: np.ndarray
    T: np.ndarray
    Br: np.ndarray
    offsets: np.ndarray
    rings: dict = field(default_factory=dict)
    centres: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.points.shape[0]

    def mass_matrix(self) -> np.ndarray:
        """The beam-coordinate mass matrix of the cloud, T^T diag(m) T."""
        m3 = np.repeat(self.masses, 3)
        return self.T.T @ (m3[:, None] * self.T)

    def spin_stiffening(self) -> np.ndarray:
        """K_sc per unit Omega^2 on the beam coordinates (spin about the body x axis): the second-order
        rotation of the cross-sections, sum_p m_p B_p^T [|r_perp|^2 I - sym(r_perp r^T)] B_p."""
        K = np.zeros((self.T.shape[1],) * 2)
        for p in np.nonzero(self.masses)[0]:
            r = self.offsets[p]
            rp = np.array([0.0, r[1], r[2]])
            J = self.masses[p] * ((rp @ rp) * np.eye(3) - 0.5 * (np.outer(rp, r) + np.outer(r, rp)))
            B = self.Br[3 * p:3 * p + 3]
            K += B.T @ J @ B
        return 0.5 * (K + K.T)


class _Builder:
    def __init__(self, n_q: int):
        self.n_q = n_q
        self.pts, self.ms, self.Ts, self.Brs, self.offs = [], [], [], [], []

    def add(self, pos, mass, Nt, Nr, off) -> int:
        off = np.asarray(off, dtype=float)
        self.pts.append(np.asarray(pos, dtype=float))
        self.ms.append(float(mass))
        self.offs.append(off)
        self.Ts.append(Nt - cross_matrix(off) @ Nr)  # u_p = N_t q + (N_r q) x off
        self.Brs.append(Nr)
        return len(self.pts) - 1

    def node(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        Nt, Nr = np.zeros((3, self.n_q)), np.zeros((3, self.n_q))
        Nt[:, 6 * k:6 * k + 3] = np.eye(3)
        Nr[:, 6 * k + 3:6 * k + 6] = np.eye(3)
        return Nt, Nr


def point_cloud(shaft: Shaft, arms: dict | None = None, marker_radius: float | None = None) -> PointCloud:
    """The cloud of a `Shaft` (beam elements and discs; springs and bearings are not mass).

    arms: name -> (FE node index, offset (3,) in the body frame): a massless marker ring and centre at
    x_node + offset, rigidly attached to that node's cross-section (a rigid lever).
    """
    x = np.asarray(shaft.node_x, dtype=float)
    nn = x.size
    b = _Builder(6 * nn)
    gx, gw = np.polynomial.legendre.leggauss(N_GAUSS)
    gx, gw = 0.5 * (gx + 1.0), 0.5 * gw
    for e, sec in enumerate(shaft.sections):
        L = x[e + 1] - x[e]
        Ro, Ri = sec.outer_diameter / 2, sec.inner_diameter / 2
        rho = np.sqrt((Ro**2 + Ri**2) / 2)
        mline = sec.material.density * sec.area
        for xi, w in zip(gx, gw):
            Nt_e, Nr_e = station_matrices(xi, L, sec.shear_parameter)
            Nt, Nr = np.zeros((3, b.n_q)), np.zeros((3, b.n_q))
            Nt[:, 6 * e:6 * e + 12], Nr[:, 6 * e:6 * e + 12] = Nt_e, Nr_e
            centre = np.array([x[e] + xi * L, 0.0, 0.0])
            for off in ring(N_MASS_RING, rho):
                b.add(centre + off, w * L * mline / N_MASS_RING, Nt, Nr, off)
    for d in shaft.discs:
        Nt, Nr = b.node(d.node)
        centre = np.array([x[d.node], 0.0, 0.0])
        if d.polar_inertia == 0.0:
            a = np.sqrt(d.transverse_inertia / d.mass) if d.transverse_inertia > 0 else 0.0
            for s in ((-1.0, 1.0) if a else (0.0,)):
                off = np.array([s * a, 0.0, 0.0])
                b.add(centre + off, d.mass / (2 if a else 1), Nt, Nr, off)
            continue
        rho = np.sqrt(d.polar_inertia / d.mass)
        a2 = (d.transverse_inertia - d.polar_inertia / 2) / d.mass
        if a2 < -1e-12 * d.transverse_inertia / d.mass:
            raise ValueError(f"disc at node {d.node}: transverse inertia {d.transverse_inertia:g} < polar / 2 "
                             f"({d.polar_inertia / 2:g}): not a mass distribution")
        layers = (0.0,) if a2 <= 1e-14 else (-np.sqrt(a2), np.sqrt(a2))
        for a in layers:
            for off in ring(N_MASS_RING, rho, phase=np.pi / N_MASS_RING):
                off = off + np.array([a, 0.0, 0.0])
                b.add(centre + off, d.mass / (len(layers) * N_MASS_RING), Nt, Nr, off)
    rings, centres = {}, {}

    def marker(key, k, arm):
        Nt, Nr = b.node(k)
        secs = [shaft.sections[e] for e in (k - 1, k) if 0 <= e < len(shaft.sections)]
        R = marker_radius or max(s.outer_diameter for s in secs) / 4
        base = np.array([x[k], 0.0, 0.0]) + arm
        rings[key] = [b.add(base + off, 0.0, Nt, Nr, arm + off) for off in ring(N_MARKER_RING, R)]
        centres[key] = b.add(base, 0.0, Nt, Nr, arm)

    for k in range(nn):
        marker(k, k, np.zeros(3))
    for name, (k, arm) in (arms or {}).items():
        marker(name, int(k), np.asarray(arm, dtype=float))
    return PointCloud(np.array(b.pts), np.array(b.ms), np.vstack(b.Ts), np.vstack(b.Brs), np.array(b.offs),
                      rings, centres)
