"""Craig-Bampton component-mode reduction of one flexible body (numpy / scipy only).

A body's coordinates x (n) split into boundary (interface) coordinates x_b, kept physical, and
interior coordinates x_i. The interior motion is approximated by the static constraint modes
Psi (interior response to a unit boundary displacement with no interior load) plus n_fixed
fixed-interface normal modes Phi (interior eigenmodes with the boundary clamped, M_ii-
orthonormal):

    x = T y,   y = [x_b; eta],   T = [[I, 0], [Psi, Phi]] (rows back in the body's own order),
    Psi = -K_ii^-1 K_ib,   K_ii Phi = M_ii Phi diag(omega^2),   Phi^T M_ii Phi = I.

The reduced matrices are the Galerkin projections M_r = T^T M T, K_r = T^T K T; K_r is block
diagonal, [[K_bb - K_bi K_ii^-1 K_ib, 0], [0, diag(omega^2)]], and the modal block of M_r is I
(Craig & Bampton 1968; Craig & Kurdila, Fundamentals of Structural Dynamics, 2006, ch. 17).
Properties used by the drive model and checked in tests/test_multibody_craig_bampton.py:

* with every interior mode kept, T is square and invertible: the reduced eigenvalues are the
  full ones;
* the constraint modes alone (Guyan) reproduce the static deflection under loads on the
  boundary coordinates exactly (the interior equilibrium K_ib x_b + K_ii x_i = 0 is what defines
  Psi); so a static state whose loads act only on boundary nodes has eta = 0;
* Rayleigh-Ritz: the reduced eigenfrequencies of a supported body are upper bounds that fall
  monotonically as fixed-interface modes are added (nested subspaces).

Requirement: K_ii must be positive definite, i.e. the boundary coordinates must restrain every
rigid-body motion of the body (true for the drive's shafts: each keeps at least two full nodes).
A damping proportional to K (D = beta K) stays proportional: T^T D T = beta K_r.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl

from ..drive import dofs
from ..drive.model import DriveModel
from ..errors import DriveInputError
from .options import CB_MODES_DEFAULT


@dataclass(frozen=True, eq=False)
class CraigBampton:
    """A Craig-Bampton reduced body.

    M, K: reduced (n_b + n_fixed) square matrices on y = [x_b; eta];
    T: (n, n_b + n_fixed), x = T y (x in the body's original coordinate order);
    boundary, interior: the indices of x_b and x_i in x;
    frequencies_hz: the kept fixed-interface eigenfrequencies (ascending);
    all_frequencies_hz: every fixed-interface eigenfrequency (for truncation choices);
    Psi (n_i, n_b), Phi (n_i, n_fixed): constraint and fixed-interface modes; M_ii: the interior
    mass block (for the modal projection).
    """

    M: np.ndarray
    K: np.ndarray
    T: np.ndarray
    boundary: np.ndarray
    interior: np.ndarray
    frequencies_hz: np.ndarray
    all_frequencies_hz: np.ndarray
    Psi: np.ndarray
    Phi: np.ndarray
    M_ii: np.ndarray

    @property
    def n_boundary(self) -> int:
        return int(self.boundary.size)

    @property
    def n_fixed(self) -> int:
        return int(self.Phi.shape[1])

    @property
    def n_reduced(self) -> int:
        return self.n_boundary + self.n_fixed

    def expand(self, y: np.ndarray) -> np.ndarray:
        """Physical coordinates x = T y; y (n_r,) or (n_r, nt)."""
        return self.T @ y

    @property
    def projection(self) -> np.ndarray:
        """(n_r, n) matrix Q with y = Q x: x_b kept, eta = Phi^T M_ii (x_i - Psi x_b).

        Q T = I; for x in the range of T, T Q x = x (the M-orthogonal projection on the modes).
        """
        nb, n = self.n_boundary, self.T.shape[0]
        Q = np.zeros((self.n_reduced, n))
        Q[np.arange(nb), self.boundary] = 1.0
        A = self.Phi.T @ self.M_ii
        Q[nb:, self.interior] = A
        Q[nb:, self.boundary] = -A @ self.Psi
        return Q

    def project(self, x: np.ndarray) -> np.ndarray:
        """Reduced coordinates y = Q x of physical coordinates x (see `projection`)."""
        return self.projection @ x

    def reduce(self, A: np.ndarray) -> np.ndarray:
        """Galerkin projection T^T A T of a matrix on the body's coordinates (e.g. D = beta K)."""
        A = np.asarray(A, dtype=float)
        R = self.T.T @ A @ self.T
        return _sym(R) if np.array_equal(A, A.T) else R


def _sym(A: np.ndarray) -> np.ndarray:
    return 0.5 * (A + A.T)


def craig_bampton(M: np.ndarray, K: np.ndarray, boundary, n_fixed: int | None) -> CraigBampton:
    """Reduce (M, K) with the coordinates ``boundary`` kept physical and ``n_fixed`` fixed-interface modes.

    boundary: indices into the n coordinates (any order; kept in the given order in y);
    n_fixed: number of lowest fixed-interface modes, 0 (Guyan) ... n_interior; None = all.
    """
    M = np.asarray(M, dtype=float)
    K = np.asarray(K, dtype=float)
    n = M.shape[0]
    if M.shape != (n, n) or K.shape != (n, n):
        raise DriveInputError(f"M {M.shape}, K {K.shape}: expected two square matrices of the same size")
    b = np.asarray(boundary, dtype=int).ravel()
    if b.size == 0 or np.any(b < 0) or np.any(b >= n) or np.unique(b).size != b.size:
        raise DriveInputError(f"boundary: expected distinct indices in 0..{n - 1}, got {list(b)}")
    mask = np.ones(n, dtype=bool)
    mask[b] = False
    i = np.nonzero(mask)[0]
    ni = i.size
    if n_fixed is None:
        n_fixed = ni
    if int(n_fixed) != n_fixed or not 0 <= n_fixed <= ni:
        raise DriveInputError(f"n_fixed = {n_fixed}: expected an integer 0 ... {ni} (the interior coordinates)")
    n_fixed = int(n_fixed)
    nb = b.size
    Kii, Kib = K[np.ix_(i, i)], K[np.ix_(i, b)]
    Mii = M[np.ix_(i, i)]
    if ni:
        try:
            cho = sl.cho_factor(_sym(Kii))
        except np.linalg.LinAlgError:
            raise DriveInputError("K_ii is not positive definite: the boundary coordinates do not restrain every "
                                  "rigid-body motion of the body") from None
        w2, V = sl.eigh(_sym(Kii), _sym(Mii))
        if w2[0] <= 1e-10 * w2[-1]:  # a (numerically) free interior: Cholesky alone may not notice
            raise DriveInputError(f"K_ii is singular (lowest fixed-interface omega^2 = {w2[0]:.3g}): the boundary "
                                  "coordinates do not restrain every rigid-body motion of the body")
        Psi = -sl.cho_solve(cho, Kib)
        # M_ii-orthonormal (eigh's normalization), sign fixed: largest entry positive
        V = V * np.where(V[np.argmax(np.abs(V), axis=0), np.arange(ni)] < 0, -1.0, 1.0)
        f_all = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
        Phi = V[:, :n_fixed]
    else:
        Psi, Phi, f_all = np.zeros((0, nb)), np.zeros((0, 0)), np.zeros(0)
    T = np.zeros((n, nb + n_fixed))
    T[b, np.arange(nb)] = 1.0
    T[np.ix_(i, np.arange(nb))] = Psi
    T[np.ix_(i, nb + np.arange(n_fixed))] = Phi
    Mr = _sym(T.T @ M @ T)
    Kr = _sym(T.T @ K @ T)
    # the exact block structure (removes round-off in the zero blocks)
    Kr[:nb, nb:] = 0.0
    Kr[nb:, :nb] = 0.0
    if n_fixed:
        Kr[nb:, nb:] = np.diag(w2[:n_fixed])
        Mr[nb:, nb:] = np.eye(n_fixed)
    return CraigBampton(M=Mr, K=Kr, T=T, boundary=b, interior=i, frequencies_hz=f_all[:n_fixed],
                        all_frequencies_hz=f_all, Psi=Psi, Phi=Phi, M_ii=Mii)


# ---------------------------------------------------------------- the drive's bodies
def cb_boundary_nodes(model: DriveModel) -> dict[str, tuple[int, ...]]:
    """Body name -> its FE nodes that carry a coupling, the mesh, a creep contact or a load (paper order).

    Read off the model: the nodes a coupling's deformation matrix, c_G or the torque shape touch,
    and the creep contact nodes. Default data: rotor 3, 6-10, 14, 16; hollow shaft 21, 25;
    wheelset 27, 28, 30, 31. Every connector, element and load then attaches to a physical node.
    """
    used: set[int] = set()
    for c in model.couplings:
        D = c.deformation_matrix(model.geometry)
        used |= {dofs.node_of_index(int(i)) for i in np.nonzero(np.any(D != 0.0, axis=0))[0]}
    used |= {dofs.node_of_index(int(i)) for i in np.nonzero(model.mesh.c_G)[0]}
    used |= {dofs.node_of_index(int(i)) for i in np.nonzero(model.torque_shape)[0]}
    used |= {ct.node for ct in model.contacts}
    return {b.name: tuple(n for n in b.nodes if n in used) for b in model.bodies}


def _cb_modes_of(cb_modes, name: str) -> int | None:
    if isinstance(cb_modes, dict):
        return cb_modes.get(name, CB_MODES_DEFAULT)
    return cb_modes


def reduce_bodies(model: DriveModel, cb_modes=CB_MODES_DEFAULT) -> dict[str, tuple[CraigBampton, tuple[int, ...]]]:
    """Body name -> (CraigBampton, boundary nodes) for every flexible body of ``model``.

    cb_modes: fixed-interface modes per body, an int (all bodies), None (all interior modes) or
    a dict body name -> int.
    """
    out = {}
    for body, bnodes in zip(model.bodies, cb_boundary_nodes(model).values()):
        local = np.concatenate([6 * body.nodes.index(n) + np.arange(6) for n in bnodes])
        mats = body.matrices
        n = _cb_modes_of(cb_modes, body.name)
        n_int = 6 * (len(body.nodes) - len(bnodes))
        if n is not None and (int(n) != n or not 0 <= n <= n_int):
            raise DriveInputError(f"cb_modes = {n} for {body.name}: expected an integer 0 ... {n_int} (its interior "
                                  f"coordinates: nodes {[k for k in body.nodes if k not in bnodes]}), or None for all")
        out[body.name] = (craig_bampton(mats.M, mats.K, local, n), bnodes)
    return out
