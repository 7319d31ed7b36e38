"""The finite-rotation state as the paper's 187 coordinates: the deviation from steady rolling.

Every FE node of an FFRF body is a cross-section: x = p + A (x_k + Psi_k zeta), R = A Exp(Phi_k zeta)
(the same kinematics as the loads, `loads.BodyPoint`). In its node frame N (T_S,RM for the rotor, S
otherwise) the paper's coordinates are

    u = N^T (x - x_ref),  (phi, theta, psi) = (twist - Omega (t - t_0), swing_y, swing_z)

with the swing-twist split of N^T R (`kinematics`): the tilts as seen from the non-rotating frame,
the twist minus the steady rolling angle (Omega the part's steady spin, t_0 the time the rolling
started; unwrapped along the samples). The rotor and its rings sit in the stator: their poses are
taken relative to the stator's finite motion and the stator's linear rigid motion is added (the
inverse of `steady.initial_state`), so that the linear formulas of the bearings, the copper bars
and the mesh (c_G is invariant under a rigid motion of the gearbox) see the relative deformation
and not the stator's phi^2 r / 2. The gearbox wheel's phi_19 is its twist relative to the stator
(eq. 15); the stator's rotation is its rotation vector. Velocities are the exact rates of these
coordinates. So every derived signal of analysis/signals.py, the CSV, the figures and the summary
read a finite-rotation run as they read a linear one.
"""
from __future__ import annotations

import numpy as np

from ...drive import dofs
from ...drive.geometry import T_S_RM
from .kinematics import ep_angular_velocity_local, ep_rotation, expmap_array, rotation_vector_array, \
    swing_twist_array, tangent_array

RING_NODES = (17, 18)
CARRIED = frozenset(range(1, 19))  # the rotor and its rings sit in the stator's bearings


def _frame(coords: np.ndarray, coords_t: np.ndarray, ref: np.ndarray):
    """(x, A, v, omega global) over nt samples of an Euler-parameter node."""
    c = coords + ref[None, :]
    A = ep_rotation(c[:, 3:7])
    w_local = ep_angular_velocity_local(c[:, 3:7], coords_t[:, 3:7])
    return c[:, :3], A, coords_t[:, :3], np.einsum("tij,tj->ti", A, w_local)


def _left_tangent(theta: np.ndarray) -> np.ndarray:
    """T_l(theta) = Exp(theta) T_r(theta) (spatial angular velocity of Exp(theta) is T_l theta')."""
    return np.einsum("tij,tjk->tik", expmap_array(theta), tangent_array(theta))


def section_states(fb, frame_c, frame_ct, modal, modal_t, frame_ref):
    """Per FE node k of an FFRF body: (x, R, v, omega) arrays over the samples (S components)."""
    p, A, pt, wf = _frame(frame_c, frame_ct, frame_ref)
    out = []
    for k in range(len(fb.body.nodes)):
        c = fb.cloud.centres[k]
        Psi = fb.cloud.T[3 * c:3 * c + 3] @ fb.Phi
        PhR = fb.cloud.Br[3 * c:3 * c + 3] @ fb.Phi
        y = fb.cloud.points[c][None, :] + modal @ Psi.T
        th = modal @ PhR.T
        Ay = np.einsum("tij,tj->ti", A, y)
        x = p + Ay
        R = np.einsum("tij,tjk->tik", A, expmap_array(th))
        v = pt + np.cross(wf, Ay) + np.einsum("tij,tj->ti", A, modal_t @ Psi.T)
        w = wf + np.einsum("tij,tj->ti", A, np.einsum("tij,tj->ti", _left_tangent(th), modal_t @ PhR.T))
        out.append((x, R, v, w))
    return out


def _unwrap_deviation(phi_wrapped: np.ndarray, rolling: np.ndarray, start: float) -> np.ndarray:
    """twist - rolling angle, unwrapped along the samples, on the branch nearest to ``start`` at the first."""
    d = np.unwrap((phi_wrapped - rolling + np.pi) % (2 * np.pi) - np.pi)
    return d + 2 * np.pi * np.round((start - d[0]) / (2 * np.pi))


def paper_coordinates(drive, t: np.ndarray, states: dict) -> tuple[np.ndarray, np.ndarray]:
    """(q, qd) (187, nt) from node states {Exudyn node: (coords (nt, n), coords_t (nt, n))} at times t."""
    geom = drive.model.geometry
    mbs = drive.mbs
    nt = t.size
    q, qd = np.zeros((dofs.N_DOF, nt)), np.zeros((dofs.N_DOF, nt))
    t_roll = t + drive.t_fault  # time since the rolling began
    q_start = drive.q_start

    def ref(n):
        return np.asarray(mbs.GetNodeParameter(n, "referenceCoordinates"), dtype=float)

    nS, nW = drive.items.nodes[20], drive.items.nodes[19]
    xS, AS, vS, wS = _frame(*states[nS], ref(nS))
    _, AW, _, wW = _frame(*states[nW], ref(nW))
    s = dofs.node_start(20)
    q[s:s + 3] = (xS - geom.positions[20][None, :]).T
    qd[s:s + 3] = vS.T
    th = rotation_vector_array(AS)
    q[s + 3:s + 6] = th.T
    qd[s + 3:s + 6] = np.linalg.solve(_left_tangent(th), wS[:, :, None])[:, :, 0].T

    def relative(x, R, v, w):
        """The pose and velocity relative to the stator, as if the stator stood at its reference."""
        d = x - xS
        x_r = geom.positions[20][None, :] + np.einsum("tji,tj->ti", AS, d)
        v_r = np.einsum("tji,tj->ti", AS, v - vS - np.cross(wS, d))
        return x_r, np.einsum("tji,tjk->tik", AS, R), v_r, np.einsum("tji,tj->ti", AS, w - wS)

    def put(node, x, R, v, w, spin, N):
        if node in CARRIED:
            x, R, v, w = relative(x, R, v, w)
        s = dofs.node_start(node)
        q[s:s + 3] = ((x - geom.positions[node][None, :]) @ N).T
        qd[s:s + 3] = (v @ N).T
        E = np.einsum("ji,tjk->tik", N, R)
        phi, tau, phid, taud = swing_twist_array(E, w @ N)
        q[s + 3] = _unwrap_deviation(phi, spin * t_roll, q_start[s + 3])
        q[s + 4:s + 6] = tau.T
        qd[s + 3] = phid - spin
        qd[s + 4:s + 6] = taud.T
        if node in CARRIED:  # the stator's linear rigid motion on top
            G = geom.point_motion(20, geom.positions[node])
            for arr, src in ((q, q), (qd, qd)):
                m = G @ src
                arr[s:s + 3] += N.T @ m[:3]
                arr[s + 3:s + 6] += N.T @ m[3:]

    for fb in drive.bodies.values():
        fc, fct = states[fb.frame_node]
        mc, mct = states[fb.modal_node]
        for node, (x, R, v, w) in zip(fb.body.nodes, section_states(fb, fc, fct, mc, mct, ref(fb.frame_node))):
            put(node, x, R, v, w, fb.spin, fb.A0)
    for node in RING_NODES:
        n = drive.items.nodes[node]
        x, R, v, w = _frame(*states[n], ref(n))
        put(node, x, R, v, w, drive.omega_R, T_S_RM)
    Erel = np.einsum("tji,tjk->tik", AS, AW)
    wrel = np.einsum("tji,tj->ti", AS, wW - wS)
    phi, _, phid, _ = swing_twist_array(Erel, wrel)
    i19 = dofs.index("phi_19")
    q[i19] = _unwrap_deviation(phi, drive.omega_W * t_roll, q_start[i19])
    qd[i19] = phid - drive.omega_W
    return q, qd
