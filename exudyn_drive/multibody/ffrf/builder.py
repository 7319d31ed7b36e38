"""The finite-rotation drive: FFRF shafts, rigid rings, gearbox wheel and stator, real connectors, loads.

What each part becomes (docs/ffrf.md):

* rotor shaft (nodes 1-16 with the packet bodies, the packet springs and the pinion), hollow
  shaft (21-25) and wheelset (26-32): `ObjectFFRFreducedOrder` (`bodies`), spinning about their
  axes; a coupling point off an FE node is a massless rigid-arm ring of the cloud;
* rings 17, 18, the gearbox wheel 19 and the stator 20: `ObjectRigidBody` on Euler-parameter
  nodes; the wheel turns in the stator on a revolute joint (its mass and transverse inertia are
  taken out of the stator's, so the pair is the data's stator plus I_G about the wheel axis);
* bearings, clutches and copper bars: `ObjectConnectorRigidBodySpringDamper` between markers at
  the coupling point (marker 0 on the coupling's node_b, so that its ForceLocal is the force of
  `Coupling.force`); silent blocks, journals and track: `ObjectConnectorCartesianSpringDamper`
  to the ground; the track mass: an `ObjectMass1D` moving vertically with the wheel centre;
* the gear mesh, creep and motor torque: `loads`.

Connector damping between two spinning markers acts on their relative angular velocity, which
for a deflection frozen in space contains Omega (e_1 - e_0), the spin times the relative tilt: a
rotating damping the paper's linear coupling damping does not have. A skew rotational stiffness
d Omega (e_x x theta) in the joint frame cancels it to first order (`spin_compensation`). Such a
connector measures its relative rotation intrinsically, not by Tait-Bryan angles, so that it is
axisymmetric (`coupling_connector`).

``static=True`` builds the same drive for Exudyn's static solver: nothing spins (no spin stiffening
or compensation), the creep is its static force f_0, the torque the steady one, a torsion gauge holds
the free rolling mode, and a Jacobian-only mesh element tells Newton the mesh stiffness. Its solution is
the first guess of the run's start, the relative equilibrium of steady rolling (`relative_equilibrium`).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from ...drive import dofs
from ...drive.geometry import GROUND, T_S_RM
from ...drive.model import DriveModel
from ...drive.subsystems import FlexibleBody
from ..items import DriveItems, ItemRecorder
from .basis import component_modes
from .bodies import FFRFBody, add_ffrf_body
from .cloud import point_cloud
from .creep import WheelCreep, rolling_spin
from .loads import (BodyPoint, LoadHub, RigidFrame, add_creep_jacobian, add_loads, add_mesh_jacobian,
                    add_motor_torque)
from .mesh import GeometricMesh
from .options import FFRFOptions

GAUGE_STIFFNESS = 1e7  # N m/rad, the static solve's hold on the rolling mode
GAUGE_DAMPING = 2e5  # N m s/rad: about critical for the drive chain's rolling inertia on the gauge
WHEEL_MASS = 100.0  # kg, taken out of the stator (the split is bookkeeping: the joint makes them one body)


def rolling_spins(model: DriveModel) -> tuple[float, float]:
    """(Omega_R, Omega_W) [rad/s] of steady rolling at creepage s0: Omega_W = v (1 + s0) / r about +x_S,
    Omega_R = Omega_W r_G / r_P about +x_RM."""
    g = model.params.gear
    om_w = rolling_spin(model.contacts[0])
    return om_w * g.r_G / g.r_P, om_w


def steady_torque(model: DriveModel) -> Callable:
    """The torque law of steady rolling: M(s0, v) at every t (``law(t, ops)``)."""
    M = model.torque.M_steady
    return lambda t, ops: ops.const(M)


def fault_torque(model: DriveModel, scale: float = 1.0) -> Callable:
    """The short-circuit torque (eq. 33-34) for t >= 0; ``scale`` multiplies its change from the steady value."""
    tq = model.torque
    if scale == 1.0:
        return tq.fault_torque
    M = tq.M_steady
    return lambda t, ops: ops.const(M * (1.0 - scale)) + ops.const(scale) * tq.fault_torque(t, ops)


def spin_compensation(damping: np.ndarray, spin: float) -> np.ndarray:
    """6 x 6 skew stiffness (joint frame, spin about its x) cancelling the rotating part d Omega (theta x e_x)
    of the rotational damping between two markers spinning at ``spin``."""
    K = np.zeros((6, 6))
    d_y, d_z = float(damping[4]), float(damping[5])
    K[4, 5], K[5, 4] = -d_y * spin, d_z * spin
    return K


def coupling_connector(eii, name: str, markers: list[int], stiffness, damping, spin_a: float, spin_b: float,
                       compensate: bool = True):
    """The `ObjectConnectorRigidBodySpringDamper` of a coupling (diagonal stiffness and damping, joint axes of
    the markers) between parts spinning at ``spin_a`` and ``spin_b`` [rad/s] (0: not spinning).

    Between two spinning parts (clutches, copper bars) the relative rotation is measured intrinsically (the
    rotation vector of the SE(3) logarithm, in the mid frame), which is axisymmetric: turning both sides
    together about the shaft axis changes nothing. Tait-Bryan angles in a joint frame that turns with the
    shaft are not: a relative tilt beta frozen in space adds beta^2 / 4 sin(2 gamma) to the torsion angle at
    the turn gamma, a twice-per-revolution torque k_phi beta^2 / 4 (about 60 N m per clutch on the default data,
    docs/ffrf.md sect. 4). With one side standing (bearings: no rotational stiffness) the connector measures
    in marker 0's frame, the standing side. ``compensate``: add `spin_compensation` at the common spin."""
    k, d = np.asarray(stiffness, dtype=float), np.asarray(damping, dtype=float)
    K = np.diag(k)
    spin = min(spin_a, spin_b)
    if compensate and spin:
        K = K + spin_compensation(d, spin)
    return eii.ObjectConnectorRigidBodySpringDamper(
        name=name, markerNumbers=list(markers), stiffness=K.tolist(), damping=np.diag(d).tolist(),
        useIntrinsicFormulation=bool(spin_a) and bool(spin_b))


class FFRFDriveBuilder(ItemRecorder):
    """Adds the finite-rotation drive to ``mbs``; ``build()`` returns its `DriveItems`."""

    def __init__(self, mbs, model: DriveModel, options: FFRFOptions, static: bool = False,
                 torque: Callable[[float], float] | None = None, backlash: bool = True, creep: str = "linear",
                 damping_factor: float = 1.0):
        import exudyn as exu
        import exudyn.itemInterface as eii

        self.exu, self.eii = exu, eii
        self.mbs, self.model, self.opt, self.static = mbs, model, options, static
        self.geom = model.geometry
        self.items = DriveItems()
        self.omega_R, self.omega_W = rolling_spins(model)
        self.torque = torque or steady_torque(model)
        self.backlash, self.creep = backlash, creep
        self.damping_factor = float(damping_factor)  # all damping scaled (the static build's relaxation)
        self.bodies: dict[str, FFRFBody] = {}
        self.body_of: dict[int, tuple[FFRFBody, int]] = {}  # paper node -> (body, FE index)
        self.rigid: dict[int, int] = {}   # paper node (17-20) -> ObjectRigidBody
        self.rigid_frames: dict[int, np.ndarray] = {}
        self.hub: LoadHub | None = None

    def build(self) -> DriveItems:
        self.items.ground = self.add_object("ground", self.eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
        self.add_flexible_bodies()
        self.add_rigid_bodies()
        self.add_couplings()
        self.add_track_masses()
        self.add_loads()
        if self.static:
            self.add_gauge()
        return self.items

    # ---- flexible bodies ----
    def _arms(self, body: FlexibleBody, A0: np.ndarray) -> dict:
        """Coupling points off the body's FE nodes: name -> (FE index, offset in the body frame)."""
        arms = {}
        own = {n: k for k, n in enumerate(body.nodes)}
        for c in self.model.couplings:
            for n in (c.node_a, c.node_b):
                if n in own and not np.allclose(self.geom.positions[n], c.point, atol=1e-12, rtol=0):
                    arms[c.name] = (own[n], A0.T @ (np.asarray(c.point) - self.geom.positions[n]))
        return arms

    def add_flexible_bodies(self) -> None:
        spins = {"rotor": self.omega_R, "hollow_shaft": self.omega_W, "wheelset": self.omega_W}
        for body in self.model.bodies:
            A0 = self.geom.frames[body.nodes[0]]
            origin = self.geom.positions[body.nodes[0]] - A0 @ np.array([body.shaft.node_x[0], 0.0, 0.0])
            modes = component_modes(self.model, body, self.opt.modes_of(body.name))
            fb = FFRFBody(name=body.name, body=body, cloud=point_cloud(body.shaft, self._arms(body, A0)), modes=modes,
                          origin=origin, A0=A0, spin=spins[body.name])
            add_ffrf_body(self.mbs, self.model, fb, self.static, self.damping_factor)
            self.bodies[body.name] = fb
            self.items.objects[body.name] = fb.object
            self.items.types[body.name] = "ObjectFFRFreducedOrder"
            self.items.objects[f"{body.name}_structural_damping"] = fb.damping_object
            self.items.types[f"{body.name}_structural_damping"] = "ObjectGenericODE2"
            self.items.nodes[f"{body.name}_frame"] = fb.frame_node
            self.items.nodes[f"{body.name}_modes"] = fb.modal_node
            for k, n in enumerate(body.nodes):
                self.body_of[n] = (fb, k)
                self.items.markers[f"node_{n}"] = fb.rings[k]
                self.items.markers[f"node_{n}_centre"] = fb.centres[k]
            for name in fb.cloud.rings:
                if isinstance(name, str):
                    self.items.markers[f"{name}_arm"] = fb.rings[name]
                    self.items.markers[f"{name}_arm_centre"] = fb.centres[name]

    # ---- rigid bodies ----
    def _rigid(self, name: str, node: int, inertia, A: np.ndarray, position) -> int:
        res = self.mbs.CreateRigidBody(name=name, inertia=inertia, referencePosition=list(map(float, position)),
                                       referenceRotationMatrix=np.asarray(A, dtype=float),
                                       nodeType=self.exu.NodeType.RotationEulerParameters, returnDict=True)
        obj, nd = int(res["bodyNumber"]), int(res["nodeNumber"])
        self.items.objects[name] = obj
        self.items.types[name] = "ObjectRigidBody"
        self.items.nodes[node] = nd
        self.rigid[node] = obj
        self.rigid_frames[node] = np.asarray(A, dtype=float)
        return obj

    def add_rigid_bodies(self) -> None:
        from exudyn.utilities import RigidBodyInertia

        p = self.model.params
        for rb in self.model.rigid:
            if rb.node == 20:
                continue
            inertia = RigidBodyInertia(mass=rb.mass, inertiaTensor=np.diag(rb.inertia))
            self._rigid(rb.name, rb.node, inertia, self.geom.frames[rb.node], self.geom.positions[rb.node])
        st = next(rb for rb in self.model.rigid if rb.node == 20)
        I_G = p.gearbox_wheel.I_G
        r19 = self.geom.positions[19] - self.geom.positions[20]
        wheel = RigidBodyInertia(mass=WHEEL_MASS, inertiaTensor=np.diag([I_G, I_G / 2, I_G / 2]), inertiaTensorAtCOM=True)
        w20 = wheel.Translated(r19)  # about the stator centre
        total = np.diag(st.inertia)
        stator = RigidBodyInertia(mass=st.mass - WHEEL_MASS, inertiaTensor=total - w20.Inertia(),
                                  com=-WHEEL_MASS * r19 / (st.mass - WHEEL_MASS))
        self._rigid("stator", 20, stator, np.eye(3), self.geom.positions[20])
        self._rigid("gearbox_wheel", 19, wheel, np.eye(3), self.geom.positions[19])
        eii = self.eii
        self.items.objects["gearbox_wheel_bearing"] = int(self.mbs.CreateRevoluteJoint(
            name="gearbox_wheel_bearing", itemNumbers=[self.rigid[20], self.rigid[19]],
            position=list(map(float, self.geom.positions[19])), axis=[1.0, 0.0, 0.0], useGlobalFrame=True))
        self.items.types["gearbox_wheel_bearing"] = "ObjectJointRevoluteZ"
        self.add_marker("stator_centre", eii.MarkerBodyRigid(bodyNumber=self.rigid[20], localPosition=[0.0, 0.0, 0.0]))
        self.add_marker("gearbox_wheel", eii.MarkerBodyRigid(bodyNumber=self.rigid[19], localPosition=[0.0, 0.0, 0.0]))

    # ---- couplings ----
    def _on_rigid(self, node: int, point) -> tuple[int, np.ndarray, list[float]]:
        """(body, its frame A in S, the body-frame offset of ``point``) for ground or a rigid-body node."""
        body = self.items.ground if node == GROUND else self.rigid[node]
        A = np.eye(3) if node == GROUND else self.rigid_frames[node]
        offset = A.T @ (np.asarray(point, dtype=float) - (0.0 if node == GROUND else self.geom.positions[node]))
        return body, A, list(map(float, offset))

    def marker(self, name: str, node: int, point, rigid: bool, arm: str | None = None) -> tuple[int, np.ndarray]:
        """A marker at ``point`` on ``node`` (ground, rigid body or FFRF cross-section) and its frame in S."""
        if node == GROUND or node in self.rigid:
            body, A, offset = self._on_rigid(node, point)
            cls = self.eii.MarkerBodyRigid if rigid else self.eii.MarkerBodyPosition
            return self.add_marker(name, cls(bodyNumber=body, localPosition=offset)), A
        fb, k = self.body_of[node]
        key = arm if arm in fb.cloud.rings else k
        return (fb.rings[key] if rigid else fb.centres[key]), fb.A0

    def turned_marker(self, name: str, node: int, point, arm: str | None, F: np.ndarray) -> int:
        """A rigid marker at ``point`` on ``node`` whose axes are those of the frame F (rows: its axes in S):
        localHT turns the marker's own frame A (body -> S) by A^T F^T."""
        if node == GROUND or node in self.rigid:
            body, A, offset = self._on_rigid(node, point)
            return self.add_marker(name, self.eii.MarkerBodyRigid(
                name=name, bodyNumber=body, localHT=self.exu.HT(rotation=(A.T @ np.asarray(F).T).tolist(),
                                                                translation=offset)))
        ring, A = self.marker(name, node, point, True, arm)  # the cross-section's ring marker, turned
        m = self.mbs.GetMarker(ring)
        return self.add_marker(name, self.eii.MarkerSuperElementRigid(
            name=name, bodyNumber=m["bodyNumber"], meshNodeNumbers=list(m["meshNodeNumbers"]),
            weightingFactors=list(m["weightingFactors"]), useAlternativeApproach=m["useAlternativeApproach"],
            localHT=self.exu.HT(rotation=(A.T @ np.asarray(F).T).tolist(), translation=list(m["offset"]))))

    def spin_of(self, node: int) -> float:
        if node in self.body_of:
            return self.body_of[node][0].spin
        if node in (17, 18):
            return self.omega_R
        if node == 19:
            return self.omega_W
        return 0.0

    def add_couplings(self) -> None:
        eii = self.eii
        for c in self.model.couplings:
            a, b = c.node_a, c.node_b
            if a in self.body_of and b in self.body_of and self.body_of[a][0] is self.body_of[b][0]:
                continue  # internal (packet springs): in the body's stiffness
            k, d = np.asarray(c.stiffness, dtype=float), self.damping_factor * np.asarray(c.damping, dtype=float)
            F = np.asarray(c.frame)
            if GROUND in (a, b) and not np.any(k[3:]) and not np.any(d[3:]) and np.allclose(F, np.eye(3)):
                m0, _ = self.marker(f"{c.name}_0", b, c.point, False, c.name)
                m1, _ = self.marker(f"{c.name}_1", a, c.point, False, c.name)
                self.add_object(c.name, eii.ObjectConnectorCartesianSpringDamper(
                    name=c.name, markerNumbers=[m0, m1], stiffness=list(map(float, k[:3])),
                    damping=list(map(float, d[:3]))))
                continue
            # each marker's axes turned to the coupling's principal frame F (its localHT)
            m0 = self.turned_marker(f"{c.name}_0", b, c.point, c.name, F)
            m1 = self.turned_marker(f"{c.name}_1", a, c.point, c.name, F)
            self.add_object(c.name, coupling_connector(eii, c.name, [m0, m1], k, d, self.spin_of(a), self.spin_of(b),
                                                       compensate=not self.static))

    def add_track_masses(self) -> None:
        """m_R moving vertically with the wheel centre (the paper's track mass on v_28, v_30)."""
        eii = self.eii
        up = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # local x -> global y
        for cm in self.model.masses:
            if not cm.coordinate.startswith("v_"):
                continue
            node = int(cm.coordinate.split("_")[1])
            n1 = int(self.mbs.AddNode(eii.Node1D(name=f"track_{node}", referenceCoordinates=[0.0],
                                                 initialCoordinates=[0.0], initialVelocities=[0.0])))
            self.items.nodes[f"track_{node}"] = n1
            o = self.add_object(f"mass_{cm.name}", eii.ObjectMass1D(
                name=f"mass_{cm.name}", mass=cm.mass, nodeNumber=n1,
                referencePosition=list(map(float, self.geom.positions[node])), referenceRotation=up.tolist()))
            mk = self.add_marker(f"mass_{cm.name}", eii.MarkerBodyPosition(bodyNumber=o, localPosition=[0.0, 0.0, 0.0]))
            fb, k = self.body_of[node]
            self.add_object(f"{cm.name}_joint", eii.ObjectJointSpherical(
                name=f"{cm.name}_joint", markerNumbers=[fb.centres[k], mk], constrainedAxes=[0, 1, 0]))

    # ---- loads ----
    def add_loads(self) -> None:
        m = self.model
        gm = m.mesh
        rho_ref = self.geom.positions[16] - self.geom.positions[20]
        g = m.params.gear
        mesh = GeometricMesh(gm.c_G, rho_ref, np.diag(T_S_RM), gm.k_G, gm.b_G, gm.u_G,
                             variation=0.0 if self.static else g.k_G_variation, z_P=g.z_P, backlash=self.backlash)
        law = m.law if self.creep == "nonlinear" else None
        mbs = self.mbs
        wheels, markers = [], {"wheel": self.items.markers["gearbox_wheel"], "stator": self.items.markers["stator_centre"]}
        for ct in m.contacts:
            fb, k = self.body_of[ct.node]
            wc = WheelCreep(ct, law, static=self.static)
            wc.boost = self.damping_factor
            wheels.append((ct.node, BodyPoint(mbs, fb, k), wc))
            markers[f"wheel_{ct.node}"] = fb.rings[k]
        fb16, k16 = self.body_of[16]
        markers["pinion"] = fb16.rings[k16]
        mesh.damping_boost = self.damping_factor
        self.hub = LoadHub(mbs, mesh, BodyPoint(mbs, fb16, k16), RigidFrame(mbs, self.items.nodes[19]),
                           RigidFrame(mbs, self.items.nodes[20]), wheels)
        add_loads(self, self.hub, markers)
        if self.opt.load_jacobians:  # Jacobian-only elements: Newton sees the mesh stiffness and creep damping
            add_mesh_jacobian(self, self.hub, [fb16.frame_node, fb16.modal_node, self.items.nodes[19],
                                               self.items.nodes[20]])
            fw = self.bodies["wheelset"]
            add_creep_jacobian(self, self.hub, [fw.frame_node, fw.modal_node])
        torque_markers = {n: self.body_of[n][0].rings[self.body_of[n][1]] for n in dofs.PACKET_NODES}
        add_motor_torque(self, self.torque, torque_markers, self.items.markers["stator_centre"])

    def add_gauge(self) -> None:
        """A torsion spring from the ground to wheel 28 for the static solve: the rolling mode is free, the
        steady loads are balanced on it (eq. 33), so the gauge carries only their imbalance."""
        eii = self.eii
        fb, k = self.body_of[dofs.WHEEL_NODES[0]]
        mg = self.add_marker("static_gauge_ground", eii.MarkerBodyRigid(
            bodyNumber=self.items.ground, localPosition=list(map(float, self.geom.positions[dofs.WHEEL_NODES[0]]))))
        K, D = np.zeros((6, 6)), np.zeros((6, 6))
        K[3, 3], D[3, 3] = GAUGE_STIFFNESS, GAUGE_DAMPING
        self.add_object("static_gauge", eii.ObjectConnectorRigidBodySpringDamper(
            name="static_gauge", markerNumbers=[mg, fb.rings[k]], stiffness=K.tolist(), damping=D.tolist()))
