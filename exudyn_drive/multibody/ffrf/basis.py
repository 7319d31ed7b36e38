"""Component modes of a spinning beam body for `ObjectFFRFreducedOrder`, from our beam FE.

The reference frame carries the rigid motion, so the basis must hold no rigid content. It is

* one static attachment mode per coupling coordinate: the body's deflection under a unit load on
  that coordinate (every coupling, the mesh, the motor torque and the creep load the body only at
  these coordinates, so the static deflection of the drive lies in the span);
* the lowest normal modes of the body on its couplings' own stiffness (as if the far side were
  fixed), for the dynamics between the coupling points;

both computed on an axisymmetric support (the couplings' stiffness averaged over the turn about
the shaft axis) and with the rigid content projected out (M-orthogonal to the six rigid modes of
the frame). A spinning body sees every stationary load turn round it, so the attachment set is
closed under that turn (v with w, theta with psi) and the basis is invariant under the rotation
generator L: the field of a deflection frozen in space while the material spins is then exactly
representable (modal velocities -Omega L_z zeta, `L_z` below).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sl

from ...drive import dofs
from ...drive.model import DriveModel
from ...drive.subsystems import FlexibleBody
from ...errors import DriveInputError

LATERAL_PAIRS = ((1, 2), (4, 5))  # (v, w), (theta, psi): turned into each other by a spin about x
COMPONENTS = dofs.COMPONENTS


@dataclass(frozen=True, eq=False)
class ComponentModes:
    """Phi (6 n, m) on the body's beam coordinates (body frame), M-orthonormal, rigid-content free.

    attachments: (FE node index, component) of the static modes; n_normal: normal modes kept;
    frequencies_hz: the basis' own (free-free Ritz) frequencies; R (6 n, 6): the rigid modes about
    the body origin; L (6 n, 6 n): the turn generator; L_z = Phi^+ L Phi with its residual.
    """

    Phi: np.ndarray
    attachments: tuple[tuple[int, int], ...]
    n_normal: int
    frequencies_hz: np.ndarray
    R: np.ndarray
    L: np.ndarray
    L_z: np.ndarray
    rotation_residual: float

    @property
    def n_modes(self) -> int:
        return int(self.Phi.shape[1])


def rigid_modes(x: np.ndarray) -> np.ndarray:
    """(6 n, 6): unit translations and rotations about the body origin, on beam coordinates."""
    n = len(x)
    R = np.zeros((6 * n, 6))
    for k in range(n):
        R[6 * k:6 * k + 3, 0:3] = np.eye(3)
        r = np.array([x[k], 0.0, 0.0])
        for j in range(3):
            e = np.zeros(3)
            e[j] = 1.0
            R[6 * k:6 * k + 3, 3 + j] = np.cross(e, r)
            R[6 * k + 3 + j, 3 + j] = 1.0
    return R


def rotation_generator(n: int) -> np.ndarray:
    """L with L q = d/d alpha of the field q turned by alpha about x: (v, w) -> (-w, v), (theta, psi) -> (-psi, theta)."""
    L = np.zeros((6 * n, 6 * n))
    for k in range(n):
        for a, b in LATERAL_PAIRS:
            L[6 * k + a, 6 * k + b], L[6 * k + b, 6 * k + a] = -1.0, 1.0
    return L


def turn(n: int, alpha: float) -> np.ndarray:
    """The field turned by alpha about x (exp(alpha L))."""
    T = np.eye(6 * n)
    c, s = np.cos(alpha), np.sin(alpha)
    for k in range(n):
        for a, b in LATERAL_PAIRS:
            i, j = 6 * k + a, 6 * k + b
            T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


def axisymmetric(A: np.ndarray) -> np.ndarray:
    """The turn-invariant part of a body matrix (average of T^T A T over quarter turns)."""
    n = A.shape[0] // 6
    return sum(turn(n, a).T @ A @ turn(n, a) for a in (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi)) / 4.0


def body_index(body: FlexibleBody) -> dict[int, int]:
    """Paper node -> FE node index of the body."""
    return {n: k for k, n in enumerate(body.nodes)}


def coupling_support(model: DriveModel, body: FlexibleBody) -> tuple[np.ndarray, set[tuple[int, int]]]:
    """(K_s, touched): the couplings' stiffness seen from the body (far side fixed), on its beam
    coordinates, and the (FE node, component) pairs loaded by couplings, mesh, torque and creep."""
    geom = model.geometry
    idx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in body.nodes])
    signs = np.concatenate([np.ones(6) for _ in body.nodes])  # beam coordinates are the paper's node frames
    K_s = np.zeros((idx.size, idx.size))
    touched: set[tuple[int, int]] = set()
    own = set(body.nodes)

    def touch(cols: np.ndarray) -> None:
        for i in np.nonzero(cols)[0]:
            touched.add((int(i) // 6, int(i) % 6))

    for c in model.couplings:
        if c.node_a in own and c.node_b in own:
            continue  # internal to the body (the rotor's packet springs): part of its stiffness
        if c.node_a not in own and c.node_b not in own:
            continue
        D = c.deformation_matrix(geom)[:, idx] * signs[None, :]
        k = np.asarray(c.stiffness) + 0.0
        active = (k > 0) | (np.asarray(c.damping) > 0)
        K_s += D.T @ (k[:, None] * D)
        touch(np.any(np.abs(D[active]) > 0, axis=0))
    touch(np.abs(model.mesh.c_G[idx]) > 0)
    touch(np.abs(model.torque_shape[idx]) > 0)
    for ct in model.contacts:
        if ct.node in own:
            k = body_index(body)[ct.node]
            cols = np.zeros(idx.size, dtype=bool)
            cols[6 * k:6 * k + 6] = (np.abs(ct.B_bar).sum(axis=0) + np.abs(ct.applied_static_load)) > 0
            touch(cols)
    closed = set(touched)
    for k, c in touched:  # close under the turn about the shaft axis
        for a, b in LATERAL_PAIRS:
            if c in (a, b):
                closed |= {(k, a), (k, b)}
    return K_s, closed


def body_stiffness(model: DriveModel, body: FlexibleBody) -> np.ndarray:
    """K of the body's FE plus the couplings internal to it (the rotor's packet springs)."""
    K = body.matrices.K.copy()
    idx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in body.nodes])
    own = set(body.nodes)
    for c in model.couplings:
        if c.node_a in own and c.node_b in own:
            K += c.stiffness_matrix(model.geometry)[np.ix_(idx, idx)]
    return K


def normal_modes(K: np.ndarray, M: np.ndarray, count: int) -> np.ndarray:
    """The lowest ``count`` eigenvectors of (K, M) without splitting a degenerate (lateral) pair: a pair that
    does not fit is passed over for the next single mode, so the span stays invariant under the turn."""
    w2, V = sl.eigh(K, M)
    order = np.argsort(w2)
    w2, V = w2[order], V[:, order]
    groups, i = [], 0
    while i < w2.size:
        j = i + 1
        while j < w2.size and abs(w2[j] - w2[i]) <= 1e-7 * max(abs(w2[i]), 1e-300):
            j += 1
        groups.append(list(range(i, j)))
        i = j
    keep: list[int] = []
    for g in groups:
        if len(keep) + len(g) <= count:
            keep += g
        if len(keep) == count:
            break
    return V[:, keep]


def component_modes(model: DriveModel, body: FlexibleBody, n_modes: int, key: str = "ffrf_modes") -> ComponentModes:
    """The body's basis with ``n_modes`` vectors in all: its static attachment modes plus normal modes."""
    M = body.matrices.M
    K = body_stiffness(model, body)
    x = np.asarray(body.shaft.node_x)
    n = x.size
    K_s, touched = coupling_support(model, body)
    K_s = axisymmetric(K_s)
    att = tuple(sorted(touched))
    R = rigid_modes(x)
    RM = R.T @ M @ R
    K_t = 0.5 * (K + K.T) + K_s
    # rigid motions the support leaves free: inertia relief plus a gauge penalty (none for the drive's bodies)
    w0, V0 = sl.eigh(R.T @ K_t @ R, RM)
    free = R @ V0[:, w0 < 1e-9 * max(float(np.abs(w0).max()), 1.0)]
    K_g = K_t
    F = np.zeros((6 * n, len(att)))
    for j, (k, c) in enumerate(att):
        F[6 * k + c, j] = 1.0
    if free.shape[1]:
        Mf = M @ free
        K_g = K_t + np.trace(K_t) / np.trace(Mf.T @ Mf) * (Mf @ Mf.T)
        F = F - Mf @ np.linalg.solve(free.T @ Mf, free.T @ F)
    # M-orthogonal work in y = C^T x (M = C C^T): rigid modes, static span, normal modes
    C = np.linalg.cholesky(0.5 * (M + M.T))
    Qr, _ = np.linalg.qr(C.T @ R)

    def elastic_y(X):
        Y = C.T @ X
        norms = np.maximum(np.linalg.norm(Y, axis=0), 1e-300)
        return (Y - Qr @ (Qr.T @ Y)) / norms[None, :]

    Ux, sx, _ = np.linalg.svd(elastic_y(np.linalg.solve(K_g, F)), full_matrices=False)
    Ux = Ux[:, sx > 1e-8 * sx[0]]  # the support's own rigid motions are in the static span: 6 fewer
    n_static = Ux.shape[1]
    if int(n_modes) == n_modes and n_modes > 6 * n - 6:
        raise DriveInputError(f"{key}[{body.name!r}] = {n_modes}: expected at most {6 * n - 6} component modes "
                              f"(the {body.name.replace('_', ' ')}'s {6 * n} beam coordinates less its 6 rigid motions)")
    if int(n_modes) != n_modes or n_modes < n_static:
        raise DriveInputError(f"{key}[{body.name!r}] = {n_modes}: expected at least {n_static} component modes "
                              f"(the static modes of the {len(att)} coupling coordinates of the "
                              f"{body.name.replace('_', ' ')}, less its 6 rigid motions)")
    Ys = elastic_y(normal_modes(K_g, M, int(n_modes) - n_static))
    Ys = Ys - Ux @ (Ux.T @ Ys)
    Qs, rs = np.linalg.qr(Ys)
    if Ys.shape[1] and np.abs(np.diag(rs)).min() < 1e-8:
        raise DriveInputError(f"{key}[{body.name!r}] = {n_modes}: a normal mode repeats the static modes; "
                              "expected fewer modes")
    n_normal = Ys.shape[1]
    Qy = np.hstack([Ux, Qs])
    Ci = np.linalg.inv(C)
    Kr = Qy.T @ (Ci @ K @ Ci.T) @ Qy
    w2r, V = sl.eigh(0.5 * (Kr + Kr.T))
    Phi = np.linalg.solve(C.T, Qy @ V)  # x = C^-T y: M-orthonormal, rigid-content free
    L = rotation_generator(n)
    Lz = np.linalg.lstsq(Phi, L @ Phi, rcond=None)[0]
    res = float(np.linalg.norm(Phi @ Lz - L @ Phi) / max(np.linalg.norm(L @ Phi), 1e-300))
    return ComponentModes(Phi=Phi, attachments=att, n_normal=n_normal,
                          frequencies_hz=np.sqrt(np.clip(w2r, 0.0, None)) / (2 * np.pi), R=R, L=L, L_z=Lz,
                          rotation_residual=res)
