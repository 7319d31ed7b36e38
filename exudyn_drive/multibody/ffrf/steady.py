"""Steady rolling as the start of the finite-rotation run.

1. The linear model's static state q_st is carried into finite rotations: the stator turns by
   Exp(q_20 rotation) (0.0215 rad on the default data); the rotor, its rings and the gearbox wheel
   sit in the stator, so their state relative to the stator's rigid motion is put on top of the
   stator's finite motion (otherwise the bearings would see phi^2 r / 2 of spurious deflection);
   hollow shaft and wheelset take their own state. Each FFRF body's node coordinates are fitted by
   rigid motion plus component modes (exact: the static deflection lies in the span, `basis`).
2. Rolling: every spinning part turns at its steady spin about its own axis, the deflections stay
   frozen in space (modal velocities -Omega L_z zeta), the stator stands (`initial_state` gives these
   velocities with the coordinates).
3. The relative equilibrium: the finite-rotation equilibrium differs from the non-spinning one at
   second order (centrifugal and gyroscopic terms, the creep at the rolling spin), so Newton moves
   the configuration to the exact steady rolling of the discrete drive, whose velocities
   (`relative_equilibrium.RollingKinematics`) replace those of step 2.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ...drive import dofs
from ...drive.geometry import T_S_RM
from .kinematics import compose, ep_rates, ep_rotation

ROTOR_PARTS = (*range(1, 19),)  # nodes carried by the stator: rotor shaft, rings (19 separately)


def ep_of(A: np.ndarray, ref: np.ndarray | None = None) -> np.ndarray:
    """Euler parameters (e0, e1, e2, e3) of a rotation matrix, in the hemisphere of ``ref``."""
    x, y, z, w = Rotation.from_matrix(A).as_quat()
    ep = np.array([w, x, y, z])
    if ref is not None and ep @ ref < 0:
        ep = -ep
    return ep


def expm(theta: np.ndarray) -> np.ndarray:
    """Exp of a rotation vector."""
    return Rotation.from_rotvec(np.asarray(theta, dtype=float)).as_matrix()


def expm_generator(A: np.ndarray) -> np.ndarray:
    import scipy.linalg as sl

    return sl.expm(A)


@dataclass(frozen=True)
class StatorMotion:
    """The stator's finite pose from its paper coordinates: x = x_20 + u, A = Exp(rotation)."""

    u: np.ndarray
    A: np.ndarray
    x20: np.ndarray

    def carry(self, X: np.ndarray) -> np.ndarray:
        """Where the stator's material point at reference X is."""
        return self.x20 + self.u + self.A @ (np.asarray(X) - self.x20)


def stator_rigid_at(model, q: np.ndarray, node: int) -> np.ndarray:
    """The stator's linear rigid motion (paper coordinates q) at ``node``, in the node's frame (6,)."""
    geom = model.geometry
    G = geom.point_motion(20, geom.positions[node]) @ q  # S components
    A = geom.frames[node]
    return np.concatenate([A.T @ G[:3], A.T @ G[3:]])


def initial_state(builder, q: np.ndarray) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Exudyn node -> (coordinates, velocities) of steady rolling around the paper state q (187,)."""
    model, geom = builder.model, builder.geom
    mbs = builder.mbs
    s20 = dofs.node_start(20)
    st = StatorMotion(u=q[s20:s20 + 3].copy(), A=expm(q[s20 + 3:s20 + 6]), x20=geom.positions[20])
    out: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def rigid_node(n_exu: int, x: np.ndarray, A: np.ndarray, omega_local: np.ndarray) -> None:
        ref = np.asarray(mbs.GetNodeParameter(n_exu, "referenceCoordinates"), dtype=float)
        ep = ep_of(A, ref[3:7])
        coords = np.concatenate([x - ref[:3], ep - ref[3:7]])
        vel = np.concatenate([np.zeros(3), ep_rates(ep, omega_local)])
        out[n_exu] = (coords, vel)

    for name, fb in builder.bodies.items():
        nodes = fb.body.nodes
        idx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in nodes])
        qb = q[idx].copy()
        in_stator = nodes[0] in ROTOR_PARTS
        if in_stator:
            qb -= np.concatenate([stator_rigid_at(model, q, n) for n in nodes])
        V = np.hstack([fb.modes.R, fb.Phi])
        y = np.linalg.lstsq(V, qb, rcond=None)[0]
        r, zeta_p = y[:6], y[6:]
        # frame: the rigid twist alpha about the body axis, then the swing; the body frame sees the
        # (non-rotating) elastic field turned back by alpha
        alpha = r[3]
        zeta = expm_generator(-alpha * fb.modes.L_z) @ zeta_p
        P_rel = fb.origin + fb.A0 @ r[:3]
        A_rel = fb.A0 @ compose(r[4], r[5], alpha)
        P, A = (st.carry(P_rel), st.A @ A_rel) if in_stator else (P_rel, A_rel)
        rigid_node(fb.frame_node, P, A, np.array([fb.spin, 0.0, 0.0]))
        out[fb.modal_node] = (zeta, -fb.spin * fb.modes.L_z @ zeta)
    for node in (17, 18):
        s = dofs.node_start(node)
        qr = q[s:s + 6] - stator_rigid_at(model, q, node)
        x = st.carry(geom.positions[node] + T_S_RM @ qr[:3])
        A = st.A @ T_S_RM @ compose(qr[4], qr[5], qr[3])
        rigid_node(builder.items.nodes[node], x, A, np.array([builder.omega_R, 0.0, 0.0]))
    phi19 = q[dofs.index("phi_19")]
    rigid_node(builder.items.nodes[19], st.carry(geom.positions[19]), st.A @ expm([phi19, 0.0, 0.0]),
               np.array([builder.omega_W, 0.0, 0.0]))
    rigid_node(builder.items.nodes[20], geom.positions[20] + st.u, st.A, np.zeros(3))
    for node in dofs.WHEEL_NODES:
        key = f"track_{node}"
        if key in builder.items.nodes:
            fb, k = builder.body_of[node]
            coords, _ = out[fb.frame_node]
            x = fb.origin + coords[:3]
            ref = np.asarray(mbs.GetNodeParameter(fb.frame_node, "referenceCoordinates"), dtype=float)
            A = ep_rotation((ref[3:7] + coords[3:7])[None])[0]
            zeta = out[fb.modal_node][0]
            c = fb.cloud.centres[k]
            local = fb.cloud.points[c] + (fb.cloud.T[3 * c:3 * c + 3] @ fb.Phi) @ zeta
            y = (x + A @ local)[1] - geom.positions[node][1]
            out[builder.items.nodes[key]] = (np.array([y]), np.zeros(1))
    return out


def at_rest(builder, q: np.ndarray) -> None:
    """The static build (``static=True``) at rest at the paper state q, its torsion gauge holding the wheelset's
    rolling angle there (call Assemble() afterwards)."""
    mbs = builder.mbs
    apply_state(mbs, {n: (c, 0.0 * v) for n, (c, v) in initial_state(builder, q).items()})
    offset = np.zeros(6)
    offset[3] = q[dofs.index(f"phi_{dofs.WHEEL_NODES[0]}")]
    mbs.SetObjectParameter(builder.items.objects["static_gauge"], "offset", offset.tolist())


def apply_state(mbs, state: dict[int, tuple[np.ndarray, np.ndarray]]) -> None:
    """Set the nodes' initial coordinates and velocities (call Assemble() afterwards)."""
    for n, (c, v) in state.items():
        mbs.SetNodeParameter(n, "initialCoordinates", [float(x) for x in c])
        key = "initialCoordinates_t" if "initialCoordinates_t" in mbs.GetNode(n) else "initialVelocities"
        mbs.SetNodeParameter(n, key, [float(x) for x in v])


def current_state(mbs, nodes) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """The nodes' current coordinates and velocities (as `apply_state` takes them)."""
    import exudyn as exu

    ovt = exu.OutputVariableType
    return {n: (np.atleast_1d(np.asarray(mbs.GetNodeOutput(n, ovt.Coordinates), dtype=float)).copy(),
                np.atleast_1d(np.asarray(mbs.GetNodeOutput(n, ovt.Coordinates_t), dtype=float)).copy()) for n in nodes}
