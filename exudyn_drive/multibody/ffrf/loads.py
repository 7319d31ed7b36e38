"""The gear mesh, the creep forces and the motor torque of the finite-rotation drive as Exudyn loads.

Mesh and creep are `LoadForceVector` / `LoadTorqueVector` items on the markers of the pinion and
wheel cross-sections, the gearbox wheel and the stator, with Python load user functions sharing
one evaluation per residual: the first of them (Exudyn evaluates loads in the order they were
added) reads the system coordinates once and computes the poses and velocities of pinion, wheels,
gearbox wheel and stator from the FFRF frames and modal coordinates (`BodyPoint`), then the mesh
and creep forces; the others return their part. No load Jacobian: the modified Newton iteration
keeps the Jacobian of the bodies and connectors. The motor torque is compiled (symbolic) and needs
no Python at all. A pre-step function carries the unbounded twists forward from accepted states,
a post-step function records the mesh after every step (events and the mesh-force signal).
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .creep import WheelCreep
from .mesh import GeometricMesh, MeshState


def _mm(A, B):
    return [[A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j] for j in range(3)] for i in range(3)]


def _mv(A, v):
    return [A[0][0] * v[0] + A[0][1] * v[1] + A[0][2] * v[2], A[1][0] * v[0] + A[1][1] * v[1] + A[1][2] * v[2],
            A[2][0] * v[0] + A[2][1] * v[1] + A[2][2] * v[2]]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _ep_frame(c, ct):
    """(x, A, v, omega global) of Euler-parameter node coordinates c, ct (7 floats each, reference included)."""
    e0, e1, e2, e3 = c[3:7]
    d0, d1, d2, d3 = ct[3:7]
    A = [[e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3, 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)],
         [2 * (e1 * e2 + e0 * e3), e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3, 2 * (e2 * e3 - e0 * e1)],
         [2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3]]
    wl = [2 * (-e1 * d0 + e0 * d1 + e3 * d2 - e2 * d3), 2 * (-e2 * d0 - e3 * d1 + e0 * d2 + e1 * d3),
          2 * (-e3 * d0 + e2 * d1 - e1 * d2 + e0 * d3)]
    return c[0:3], A, ct[0:3], _mv(A, wl)


class RigidFrame:
    """Pose and velocity of an Euler-parameter node from the system coordinates (after Assemble)."""

    def __init__(self, mbs, node: int):
        self.mbs, self.node = mbs, node
        self.ltg = None

    def _init(self):
        self.ltg = np.asarray(self.mbs.systemData.GetNodeLTGODE2(self.node), dtype=int)
        self.ref = np.asarray(self.mbs.GetNodeParameter(self.node, "referenceCoordinates"), dtype=float)

    def evaluate(self, q, qt):
        if self.ltg is None:
            self._init()
        return _ep_frame((q[self.ltg] + self.ref).tolist(), qt[self.ltg].tolist())


class BodyPoint:
    """A cross-section of an FFRF body (centre point of a marker ring): pose and velocity in S.

    x = p + A (x_loc + Psi zeta), R = A Exp(Phi_theta zeta); the angular velocity is the exact rate of R
    (left tangent map), so steady rolling has exactly the spin and a frozen deflection."""

    def __init__(self, mbs, fb, key):
        c = fb.cloud.centres[key]
        self.frame = RigidFrame(mbs, fb.frame_node)
        self.mbs, self.modal_node = mbs, fb.modal_node
        self.ltg_m = None
        self.x_loc = fb.cloud.points[c].copy()
        self.Psi = fb.cloud.T[3 * c:3 * c + 3] @ fb.Phi
        self.PhiR = fb.cloud.Br[3 * c:3 * c + 3] @ fb.Phi

    def evaluate(self, q, qt):
        if self.ltg_m is None:
            self.ltg_m = np.asarray(self.mbs.systemData.GetNodeLTGODE2(self.modal_node), dtype=int)
        p, A, pt, wf = self.frame.evaluate(q, qt)
        z, zt = q[self.ltg_m], qt[self.ltg_m]
        y = (self.x_loc + self.Psi @ z).tolist()
        yt = (self.Psi @ zt).tolist()
        th = (self.PhiR @ z).tolist()
        tht = (self.PhiR @ zt).tolist()
        a2 = th[0] * th[0] + th[1] * th[1] + th[2] * th[2]
        a = math.sqrt(a2)
        if a < 1e-8:
            s1, c1, c2 = 1.0, 0.5, 1.0 / 6.0
        else:
            s1, c1, c2 = math.sin(a) / a, (1.0 - math.cos(a)) / a2, (a - math.sin(a)) / (a2 * a)
        S = [[0.0, -th[2], th[1]], [th[2], 0.0, -th[0]], [-th[1], th[0], 0.0]]
        SS = _mm(S, S)
        E = [[(1.0 if i == j else 0.0) + s1 * S[i][j] + c1 * SS[i][j] for j in range(3)] for i in range(3)]
        Tl = [[(1.0 if i == j else 0.0) + c1 * S[i][j] + c2 * SS[i][j] for j in range(3)] for i in range(3)]
        Ay = _mv(A, y)
        x = [p[i] + Ay[i] for i in range(3)]
        wxa = _cross(wf, Ay)
        Ayt = _mv(A, yt)
        v = [pt[i] + wxa[i] + Ayt[i] for i in range(3)]
        Aw = _mv(A, _mv(Tl, tht))
        w = [wf[i] + Aw[i] for i in range(3)]
        return x, _mm(A, E), v, w


class LoadHub:
    """One evaluation of mesh and creep per residual, for all their loads."""

    def __init__(self, mbs, mesh: GeometricMesh, pinion: BodyPoint, wheel: RigidFrame, stator: RigidFrame,
                 wheels: list[tuple[int, BodyPoint, WheelCreep]]):
        self.mbs, self.mesh = mbs, mesh
        self.pinion, self.wheel, self.stator, self.wheels = pinion, wheel, stator, wheels
        self.values: dict[str, list] = {}
        self.state: MeshState | None = None
        self.record: list[tuple[float, float, float, float, float]] = []  # t, delta, delta', F, k

    def _coordinates(self, configuration=None):
        sd = self.mbs.systemData
        if configuration is None:
            return np.asarray(sd.GetODE2Coordinates()), np.asarray(sd.GetODE2Coordinates_t())
        return (np.asarray(sd.GetODE2Coordinates(configuration=configuration)),
                np.asarray(sd.GetODE2Coordinates_t(configuration=configuration)))

    def poses(self, q, qt):
        x16, R16, v16, w16 = self.pinion.evaluate(q, qt)
        xS, AS, vS, wS = self.stator.evaluate(q, qt)
        _, AW, _, wW = self.wheel.evaluate(q, qt)
        return (x16, R16, v16, w16), (xS, AS, vS, wS), (AW, wW)

    def update(self, t: float, q=None, qt=None) -> None:
        if q is None:
            q, qt = self._coordinates()
        (x16, R16, v16, w16), (xS, AS, vS, wS), (AW, wW) = self.poses(q, qt)
        st = self.mesh.evaluate(x16, R16, v16, w16, xS, AS, vS, wS, AW, wW)
        self.state = st
        vals = self.values
        vals["mesh_pinion_force"] = st.f_pinion
        vals["mesh_pinion_torque"] = st.m_pinion
        vals["mesh_wheel_torque"] = st.m_wheel
        vals["mesh_stator_force"] = st.f_stator
        vals["mesh_stator_torque"] = st.m_stator
        for node, point, creep in self.wheels:
            _, R, v, w = point.evaluate(q, qt)
            f = creep.forces(R, v, w)
            vals[f"creep_{node}_force"], vals[f"creep_{node}_torque"] = f[:3], f[3:]

    # ---- solver hooks ----
    def pre_step(self, mbs, t) -> bool:
        (x16, R16, _, _), (xS, AS, _, _), (AW, _) = self.poses(*self._coordinates())
        self.mesh.accept(x16, R16, xS, AS, AW)
        return True

    def post_step(self, mbs, t) -> bool:
        self.update(t)
        st = self.state
        self.record.append((float(t), st.delta, st.delta_dot, st.force, st.k))
        return True

    def recorded(self) -> np.ndarray:
        """(n_steps, 5): t, delta [m], delta' [m/s], F [N], k(phi_16) [N/m] after every step."""
        return np.array(self.record, dtype=float).reshape(-1, 5)


def add_loads(builder, hub: LoadHub, markers: dict[str, int]) -> None:
    """Mesh and creep loads (the hub's trigger first); names in builder.items.loads."""
    eii = builder.eii
    vals = hub.values
    first = [True]

    def add(name, cls, marker, key):
        if first[0]:
            def f(mbs, t, load):
                hub.update(t)
                return vals[key]
        else:
            def f(mbs, t, load):
                return vals[key]
        first[0] = False
        li = int(builder.mbs.AddLoad(cls(name=name, markerNumber=marker, loadVector=[0.0, 0.0, 0.0],
                                         loadVectorUserFunction=f)))
        builder.items.loads[name] = li
        builder.items.types[name] = cls.__name__

    add("gear_mesh_pinion_force", eii.LoadForceVector, markers["pinion"], "mesh_pinion_force")
    add("gear_mesh_pinion_torque", eii.LoadTorqueVector, markers["pinion"], "mesh_pinion_torque")
    add("gear_mesh_wheel_torque", eii.LoadTorqueVector, markers["wheel"], "mesh_wheel_torque")
    add("gear_mesh_stator_force", eii.LoadForceVector, markers["stator"], "mesh_stator_force")
    add("gear_mesh_stator_torque", eii.LoadTorqueVector, markers["stator"], "mesh_stator_torque")
    for node, _, _ in hub.wheels:
        add(f"creep_{node}_force", eii.LoadForceVector, markers[f"wheel_{node}"], f"creep_{node}_force")
        add(f"creep_{node}_torque", eii.LoadTorqueVector, markers[f"wheel_{node}"], f"creep_{node}_torque")


def add_motor_torque(builder, torque: Callable, torque_markers: dict[int, int], stator_marker: int) -> None:
    """M(t) about x_RM = -x_S, 1/5 on each packet cross-section, and its reaction +M about x_S on the stator
    (eq. 35), as compiled (symbolic) LoadTorqueVector items. ``torque(t, ops)`` is the torque law."""
    import exudyn as exu

    from ..loads import _symbolic, symbolic_ops

    esym = exu.symbolic
    ops = symbolic_ops()
    eii = builder.eii
    share = 1.0 / len(torque_markers)

    def make(factor):
        def uf(mbs, t, load):
            return [torque(t, ops) * esym.Real(factor), esym.Real(0.0), esym.Real(0.0)]
        return _symbolic(builder, uf, "loadVectorUserFunction", "LoadTorqueVector")

    for node, m in torque_markers.items():
        name = f"torque_phi_{node}"
        li = int(builder.mbs.AddLoad(eii.LoadTorqueVector(name=name, markerNumber=m, loadVector=[0.0, 0.0, 0.0],
                                                          loadVectorUserFunction=make(-share))))
        builder.items.loads[name], builder.items.types[name] = li, "LoadTorqueVector"
    li = int(builder.mbs.AddLoad(eii.LoadTorqueVector(name="torque_phi_20", markerNumber=stator_marker,
                                                      loadVector=[0.0, 0.0, 0.0], loadVectorUserFunction=make(1.0))))
    builder.items.loads["torque_phi_20"], builder.items.types["torque_phi_20"] = li, "LoadTorqueVector"


class MeshJacobian:
    """Jacobian-only element of the mesh: k(phi) g g^T and b_G g g^T, g = d delta / dq over the rotor frame and
    modes, the gearbox wheel and the stator (finite differences of the hub's kinematics at the state of each
    Jacobian update). It adds no force; it tells Newton the stiffness the mesh loads do not report."""

    def __init__(self, mbs, hub: LoadHub, nodes: list[int], eps: float = 1e-8):
        self.mbs, self.hub, self.nodes, self.eps = mbs, hub, nodes, eps
        self.ltg = None

    def gradient(self) -> np.ndarray:
        if self.ltg is None:
            self.ltg = np.array([int(i) for n in self.nodes for i in self.mbs.systemData.GetNodeLTGODE2(n)])
        sd = self.mbs.systemData
        q, qt = np.array(sd.GetODE2Coordinates()), np.array(sd.GetODE2Coordinates_t())
        mesh = self.hub.mesh

        def delta(x):
            (x16, R16, v16, w16), (xS, AS, vS, wS), (AW, wW) = self.hub.poses(x, qt)
            return mesh.evaluate(x16, R16, v16, w16, xS, AS, vS, wS, AW, wW).delta

        d0 = delta(q)
        g = np.zeros(self.ltg.size)
        for j, i in enumerate(self.ltg):
            x = q.copy()
            x[i] += self.eps
            g[j] = (delta(x) - d0) / self.eps
        return g

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        g = self.gradient()
        st = self.hub.state
        k = st.k if st is not None else self.hub.mesh.k_G
        if self.hub.mesh.backlash and st is not None and -self.hub.mesh.u_G <= st.delta < 0.0:
            k = 0.0
        return (fODE2 * k + fODE2_t * self.hub.mesh.b_G * self.hub.mesh.damping_boost) * np.outer(g, g)


def add_mesh_jacobian(builder, hub: LoadHub, nodes: list[int]) -> int:
    """The `MeshJacobian` element (an ObjectGenericODE2 without mass, stiffness, damping or force)."""
    eii = builder.eii
    mj = MeshJacobian(builder.mbs, hub, nodes)
    n = sum(int(builder.mbs.GetNode(nd)["nodeType"] == "GenericODE2") * 0 for nd in nodes)  # sizes below
    sizes = []
    for nd in nodes:
        node = builder.mbs.GetNode(nd)
        sizes.append(len(node["referenceCoordinates"]))
    n = sum(sizes)
    Z = np.zeros((n, n))
    builder.mesh_jacobian = mj
    return builder.add_object("gear_mesh_jacobian", eii.ObjectGenericODE2(
        name="gear_mesh_jacobian", nodeNumbers=nodes, massMatrix=Z, stiffnessMatrix=Z, dampingMatrix=Z,
        jacobianUserFunction=mj.jacobian))


class CreepJacobian:
    """Jacobian-only element of the creep forces: sum over the wheels of G^T B G, G = d(deviation velocities) /
    dq' over the wheelset frame and modes (finite differences at each Jacobian update), B the creep damping at
    the current creepage. It adds no force."""

    def __init__(self, mbs, hub: LoadHub, nodes: list[int], eps: float = 1e-6):
        self.mbs, self.hub, self.nodes, self.eps = mbs, hub, nodes, eps
        self.ltg = None

    def jacobian(self, mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        if self.ltg is None:
            self.ltg = np.array([int(i) for n in self.nodes for i in self.mbs.systemData.GetNodeLTGODE2(n)])
        sd = self.mbs.systemData
        qa, qt = np.array(sd.GetODE2Coordinates()), np.array(sd.GetODE2Coordinates_t())
        J = np.zeros((self.ltg.size, self.ltg.size))
        for _, point, creep in self.hub.wheels:
            def dev(v):
                _, R, vel, w = point.evaluate(qa, v)
                return creep.deviation_velocities(R, vel, w)

            d0 = dev(qt)
            G = np.zeros((6, self.ltg.size))
            for j, i in enumerate(self.ltg):
                v = qt.copy()
                v[i] += self.eps
                G[:, j] = (dev(v) - d0) / self.eps
            B = creep.contact.B_bar if creep.law is None else creep.contact.damping_at(d0, creep.law)
            J += G.T @ (creep.boost * B) @ G
        return fODE2_t * J


def add_creep_jacobian(builder, hub: LoadHub, nodes: list[int]) -> int:
    """The `CreepJacobian` element (an ObjectGenericODE2 without mass, stiffness, damping or force)."""
    n = sum(len(builder.mbs.GetNode(nd)["referenceCoordinates"]) for nd in nodes)
    Z = np.zeros((n, n))
    cj = CreepJacobian(builder.mbs, hub, nodes)
    builder.creep_jacobian = cj
    return builder.add_object("creep_jacobian", builder.eii.ObjectGenericODE2(
        name="creep_jacobian", nodeNumbers=nodes, massMatrix=Z, stiffnessMatrix=Z, dampingMatrix=Z,
        jacobianUserFunction=cj.jacobian))
