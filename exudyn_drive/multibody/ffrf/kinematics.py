"""Rotations of spinning parts: the swing-twist split, its rates, and the unbounded spin angle.

A spinning part's rotation relative to its node frame is split as R = S(tau) R_x(phi): the twist
phi about the shaft axis (the spin, unbounded once unwrapped) after the swing S, a rotation about
an axis perpendicular to x with rotation vector (0, tau_y, tau_z) (the tilt of the shaft axis, seen
from the non-rotating node frame). To first order (phi, tau_y, tau_z) are the paper's (phi, theta,
psi) about the rolling state. The rates follow from the quaternion rate q' = 1/2 [0, w] q with w
the spatial angular velocity (node-frame components).

Scalar functions (Python floats) serve the user functions evaluated in every Newton iteration;
the ``*_array`` forms the post-processing over a whole run.
"""
from __future__ import annotations

import math

import numpy as np


def wrap(a: float) -> float:
    """a in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class Unwrapper:
    """An unbounded angle from wrapped values; ``accept`` only with accepted (converged) states."""

    def __init__(self, angle0: float = 0.0):
        self.prev = float(angle0)
        self.prev_wrapped = wrap(angle0)

    def value(self, wrapped: float) -> float:
        return self.prev + wrap(wrapped - self.prev_wrapped)

    def accept(self, wrapped: float) -> None:
        self.prev = self.value(wrapped)
        self.prev_wrapped = wrapped


def quaternion(R) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (nested rows), Shepperd's method."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
    tr = r00 + r11 + r22
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        return 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    if r00 >= r11 and r00 >= r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        return (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    if r11 >= r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        return (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
    return (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s


def swing_twist(R) -> tuple[float, float, float, list[list[float]]]:
    """(phi wrapped, tau_y, tau_z, D) of R = S(tau) R_x(phi); D (3 x 3, rows phi', tau_y', tau_z') maps
    the spatial angular velocity to the rates (tau = 2 (q_s,y, q_s,z), the swing quaternion's vector part)."""
    w, x, y, z = quaternion(R)
    if w < 0.0:  # the same rotation; keeps the swing's scalar part positive
        w, x, y, z = -w, -x, -y, -z
    n2 = w * w + x * x
    n = math.sqrt(n2)
    phi = 2.0 * math.atan2(x, w)
    sy, sz = (y * w - z * x) / n, (z * w + y * x) / n
    D = [[0.0] * 3 for _ in range(3)]
    for j in range(3):
        o = (1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0, 1.0 if j == 2 else 0.0)
        wd = -0.5 * (x * o[0] + y * o[1] + z * o[2])
        xd = 0.5 * (w * o[0] + o[1] * z - o[2] * y)
        yd = 0.5 * (w * o[1] + o[2] * x - o[0] * z)
        zd = 0.5 * (w * o[2] + o[0] * y - o[1] * x)
        nd = (w * wd + x * xd) / n
        D[0][j] = 2.0 * (w * xd - x * wd) / n2
        D[1][j] = 2.0 * ((yd * w + y * wd - zd * x - z * xd) * n - sy * n * nd) / n2
        D[2][j] = 2.0 * ((zd * w + z * wd + yd * x + y * xd) * n - sz * n * nd) / n2
    return wrap(phi), 2.0 * sy, 2.0 * sz, D


def compose(tau_y: float, tau_z: float, phi: float) -> np.ndarray:
    """The rotation matrix S(tau) R_x(phi) with the swing-twist coordinates of `swing_twist` (its inverse)."""
    from scipy.spatial.transform import Rotation

    sy, sz = 0.5 * tau_y, 0.5 * tau_z
    qs = np.array([sy * 0.0, sy, sz, math.sqrt(max(1.0 - sy * sy - sz * sz, 0.0))])  # (x, y, z, w)
    qt = np.array([math.sin(0.5 * phi), 0.0, 0.0, math.cos(0.5 * phi)])
    return (Rotation.from_quat(qs) * Rotation.from_quat(qt)).as_matrix()


# ---- arrays over a run (post-processing) ----
def quaternion_array(R: np.ndarray) -> np.ndarray:
    """(nt, 4) unit quaternions of (nt, 3, 3) rotation matrices, scalar part >= 0."""
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(R).as_quat()  # (x, y, z, w)
    q = np.column_stack([q[:, 3], q[:, :3]])
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)


def swing_twist_array(R: np.ndarray, w: np.ndarray | None = None):
    """Vectorized `swing_twist`: (phi wrapped, tau (nt, 2)) and, with the spatial angular velocity w (nt, 3),
    the rates (phi' (nt,), tau' (nt, 2))."""
    q = quaternion_array(R)
    qw, qx, qy, qz = q.T
    n2 = qw * qw + qx * qx
    n = np.sqrt(n2)
    phi = 2.0 * np.arctan2(qx, qw)
    sy, sz = (qy * qw - qz * qx) / n, (qz * qw + qy * qx) / n
    tau = 2.0 * np.column_stack([sy, sz])
    phi = (phi + np.pi) % (2 * np.pi) - np.pi
    if w is None:
        return phi, tau
    o0, o1, o2 = w.T
    wd = -0.5 * (qx * o0 + qy * o1 + qz * o2)
    xd = 0.5 * (qw * o0 + o1 * qz - o2 * qy)
    yd = 0.5 * (qw * o1 + o2 * qx - o0 * qz)
    zd = 0.5 * (qw * o2 + o0 * qy - o1 * qx)
    nd = (qw * wd + qx * xd) / n
    phid = 2.0 * (qw * xd - qx * wd) / n2
    tyd = 2.0 * ((yd * qw + qy * wd - zd * qx - qz * xd) * n - sy * n * nd) / n2
    tzd = 2.0 * ((zd * qw + qz * wd + yd * qx + qy * xd) * n - sz * n * nd) / n2
    return phi, tau, phid, np.column_stack([tyd, tzd])


def ep_rotation(ep: np.ndarray) -> np.ndarray:
    """(nt, 3, 3) rotation matrices of Euler parameters (nt, 4) (normalized first)."""
    ep = ep / np.linalg.norm(ep, axis=1)[:, None]
    e0, e1, e2, e3 = ep.T
    return np.stack([
        np.stack([e0**2 + e1**2 - e2**2 - e3**2, 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)], axis=1),
        np.stack([2 * (e1 * e2 + e0 * e3), e0**2 - e1**2 + e2**2 - e3**2, 2 * (e2 * e3 - e0 * e1)], axis=1),
        np.stack([2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), e0**2 - e1**2 - e2**2 + e3**2], axis=1)], axis=1)


def ep_angular_velocity_local(ep: np.ndarray, ep_t: np.ndarray) -> np.ndarray:
    """(nt, 3) body-frame angular velocity 2 G_local(ep) ep_t."""
    e0, e1, e2, e3 = ep.T
    G = np.stack([np.stack([-e1, e0, e3, -e2], 1), np.stack([-e2, -e3, e0, e1], 1),
                  np.stack([-e3, e2, -e1, e0], 1)], axis=1)
    return 2.0 * np.einsum("tij,tj->ti", G, ep_t)


def ep_rates(ep: np.ndarray, omega_local: np.ndarray) -> np.ndarray:
    """Euler-parameter rates (4,) of a body-frame angular velocity (3,): 1/2 G_local^T omega."""
    e0, e1, e2, e3 = ep
    G = np.array([[-e1, e0, e3, -e2], [-e2, -e3, e0, e1], [-e3, e2, -e1, e0]])
    return 0.5 * G.T @ omega_local


def rotation_vector_array(R: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_rotvec()


def expmap_array(theta: np.ndarray) -> np.ndarray:
    """(nt, 3, 3) Exp of rotation vectors (nt, 3)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_rotvec(theta).as_matrix()


def tangent_array(theta: np.ndarray) -> np.ndarray:
    """(nt, 3, 3) right tangent map T(theta): body angular velocity of Exp(theta) = T(theta) theta'."""
    a = np.linalg.norm(theta, axis=1)
    small = a < 1e-8
    a_ = np.where(small, 1.0, a)
    c1 = np.where(small, 0.5, (1.0 - np.cos(a_)) / a_**2)
    c2 = np.where(small, 1.0 / 6.0, (a_ - np.sin(a_)) / a_**3)
    S = np.zeros((theta.shape[0], 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -theta[:, 2], theta[:, 1], -theta[:, 0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = theta[:, 2], -theta[:, 1], theta[:, 0]
    return np.eye(3)[None] - c1[:, None, None] * S + c2[:, None, None] * (S @ S)
