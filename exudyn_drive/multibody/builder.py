"""The drive as Exudyn items in the caller's system: `add_drive(mbs, model, **options) -> DriveItems`.

One method per item family (nodes, flexible bodies, rigid bodies, coordinate masses, couplings;
the mesh, creep and torque loads in `loads`). Every number comes from the `DriveModel`
components; nothing here re-derives physics and no item holds the assembled global matrices.
What each drive component becomes in Exudyn, and why, is in docs/model.md sect. 13.
"""
from __future__ import annotations

import numpy as np

from ..drive import dofs
from ..drive.geometry import GROUND
from ..drive.model import DriveModel
from ..errors import DriveInputError
from . import loads
from .coordinates import indices_and_signs, paper_to_global
from .craig_bampton import reduce_bodies
from .helpers import csr, exudyn_modules, zero_jacobian
from .items import DriveItems, ItemRecorder
from .options import BuildOptions


class DriveBuilder(ItemRecorder):
    """Adds the drive's items to ``mbs``, in paper order, and records them in ``items``."""

    def __init__(self, mbs, model: DriveModel, options: BuildOptions, q0: np.ndarray | None = None,
                 qd0: np.ndarray | None = None):
        self.exu, self.eii = exudyn_modules()
        self.mbs, self.model, self.opt = mbs, model, options
        self.geom = model.geometry
        self.q0 = model.static_state if q0 is None else _coordinates("q0", q0)
        self.qd0 = np.zeros(dofs.N_DOF) if qd0 is None else _coordinates("qd0", qd0)
        self.signs = paper_to_global(self.geom)  # q_S = signs * q_paper
        self.items = DriveItems()
        self.reduced = reduce_bodies(model, options.cb_modes) if options.bodies == "craig_bampton" else {}
        self.modal_nodes: dict[str, int] = {}
        self.cb_info: dict[str, dict] = {}
        self.rigid_objects: dict[int, int] = {}  # paper node -> ObjectRigidBody (finite-rotation variants)
        self._ground_coordinate_node = None
        self.gyroscopic = bool(model.params.model.gyroscopic)  # Omega G at the operating spins

    # ---- entry point ----
    def build(self) -> DriveItems:
        self.add_nodes()
        self.items.ground = self.add_object("ground", self.eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
        self.add_flexible_bodies()
        self.add_rigid_bodies()
        self.add_coordinate_masses()
        self.add_couplings()
        loads.add_mesh(self)
        loads.add_creep(self)
        if self.opt.torque:
            loads.add_torque(self)
        return self.items

    # ---- small helpers ----
    def generic(self, name: str, node_list, M=None, K=None, D=None, force=None, force_uf=0, jac_uf=None,
                use_sparse: bool = False) -> int:
        """An ObjectGenericODE2 over the Exudyn nodes of ``node_list`` (paper nodes)."""
        n = sum(1 if n_ == 19 else 6 for n_ in node_list)
        M = np.zeros((n, n)) if M is None else M
        K = np.zeros((n, n)) if K is None else K
        D = np.zeros((n, n)) if D is None else D
        if use_sparse:
            M, K, D = csr(M), csr(K), csr(D)
        kw = dict(name=name, nodeNumbers=[self.items.nodes[n_] for n_ in node_list], massMatrix=M,
                  stiffnessMatrix=K, dampingMatrix=D, jacobianUserFunction=jac_uf or zero_jacobian(n, use_sparse))
        if force is not None:
            kw["forceVector"] = list(map(float, force))
        if force_uf:
            kw["forceUserFunction"] = force_uf
        return self.add_object(name, self.eii.ObjectGenericODE2(**kw))

    def to_S(self, A: np.ndarray, signs: np.ndarray) -> np.ndarray:
        """A node-coordinate matrix turned into S components (signs on both sides)."""
        return signs[:, None] * A * signs[None, :]

    def ground_coordinate_node(self) -> int:
        """A ground node for coordinate markers (created on first use)."""
        if self._ground_coordinate_node is None:
            self._ground_coordinate_node = int(self.mbs.AddNode(self.eii.NodePointGround(
                referenceCoordinates=[0.0, 0.0, 0.0])))
        return self._ground_coordinate_node

    # ---- nodes (paper order), then the modal nodes of reduced bodies ----
    def add_nodes(self) -> None:
        eii, mbs = self.eii, self.mbs
        q0_S, qd0_S = self.signs * self.q0, self.signs * self.qd0
        interior = {n for b in self.model.bodies if b.name in self.reduced for n in b.nodes
                    if n not in self.reduced[b.name][1]}
        for node in range(1, 33):
            s = dofs.node_start(node)
            if node in interior:
                continue
            if node == 19:
                self.items.nodes[19] = int(mbs.AddNode(eii.NodeGenericODE2(
                    name="node_19_phi", referenceCoordinates=[0.0], numberOfODE2Coordinates=1,
                    initialCoordinates=[float(q0_S[s])], initialCoordinates_t=[float(qd0_S[s])])))
                continue
            self.items.nodes[node] = int(mbs.AddNode(eii.NodeRigidBodyRxyz(
                name=f"node_{node}", referenceCoordinates=[*map(float, self.geom.positions[node]), 0.0, 0.0, 0.0],
                initialCoordinates=list(map(float, q0_S[s:s + 6])),
                initialVelocities=list(map(float, qd0_S[s:s + 6])))))
        for body in self.model.bodies:
            if body.name in self.reduced:
                self._add_modal_node(body)

    def _add_modal_node(self, body) -> None:
        cb, bnodes = self.reduced[body.name]
        pidx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in body.nodes])
        y0, yd0 = cb.project(self.q0[pidx]), cb.project(self.qd0[pidx])
        x0 = self.q0[pidx]
        self.cb_info[body.name] = {
            "boundary_nodes": list(bnodes), "interior_nodes": [n for n in body.nodes if n not in bnodes],
            "n_fixed": cb.n_fixed, "n_reduced": cb.n_reduced, "n_full": int(pidx.size),
            "fixed_interface_hz": cb.frequencies_hz.tolist(),
            "next_fixed_interface_hz": (float(cb.all_frequencies_hz[cb.n_fixed])
                                        if cb.n_fixed < cb.all_frequencies_hz.size else None),
            # how far q0 of this body is from the reduced space (0 for a static state under boundary loads)
            "start_residual_rel": float(np.linalg.norm(cb.expand(y0) - x0) / max(np.linalg.norm(x0), 1e-300)),
            "modal_node": None}
        if cb.n_fixed:
            nb = cb.n_boundary
            ni = int(self.mbs.AddNode(self.eii.NodeGenericODE2(
                name=f"{body.name}_modes", referenceCoordinates=[0.0] * cb.n_fixed,
                numberOfODE2Coordinates=cb.n_fixed, initialCoordinates=list(map(float, y0[nb:])),
                initialCoordinates_t=list(map(float, yd0[nb:])))))
            self.modal_nodes[body.name] = ni
            self.items.nodes[f"{body.name}_modes"] = ni
            self.cb_info[body.name]["modal_node"] = ni

    # ---- flexible bodies: FE matrices in the body frame, turned into S ----
    def add_flexible_bodies(self) -> None:
        for body in self.model.bodies:
            if body.name in self.reduced:
                self._add_reduced_body(body)
                continue
            mats = body.matrices
            _, signs = indices_and_signs(self.geom, body.nodes)
            D = body.beta * mats.K + body.gyroscopic_matrix if self.gyroscopic else body.beta * mats.K
            self.generic(body.name, list(body.nodes), M=self.to_S(mats.M, signs), K=self.to_S(mats.K, signs),
                         D=self.to_S(D, signs), use_sparse=self.opt.sparse)

    def _add_reduced_body(self, body) -> None:
        cb, bnodes = self.reduced[body.name]
        _, sb = indices_and_signs(self.geom, bnodes)
        sr = np.concatenate([sb, np.ones(cb.n_fixed)])  # S turn of the boundary coordinates only
        Mr, Kr = self.to_S(cb.M, sr), self.to_S(cb.K, sr)
        Dr = body.beta * Kr
        if self.gyroscopic:
            Dr = Dr + self.to_S(cb.reduce(body.gyroscopic_matrix), sr)
        if self.opt.sparse:
            Mr, Kr, Dr = csr(Mr), csr(Kr), csr(Dr)
        node_numbers = [self.items.nodes[n_] for n_ in bnodes] + ([self.modal_nodes[body.name]] if cb.n_fixed else [])
        self.add_object(body.name, self.eii.ObjectGenericODE2(
            name=body.name, nodeNumbers=node_numbers, massMatrix=Mr, stiffnessMatrix=Kr, dampingMatrix=Dr,
            jacobianUserFunction=zero_jacobian(cb.n_reduced, self.opt.sparse)))

    # ---- rigid bodies: rings 17, 18 and the stator 20 ----
    def add_rigid_bodies(self) -> None:
        for rb in self.model.rigid:
            kind = self.opt.stator if rb.node == 20 else self.opt.rings
            spinning = self.gyroscopic and rb.spin != 0.0
            G = self.to_S(rb.gyroscopic_matrix, indices_and_signs(self.geom, [rb.node])[1]) if spinning else None
            if kind == "linear":  # small rotations: the rigid mass matrix on the body's node
                self.generic(rb.name, [rb.node], M=rb.mass_matrix, D=G)
                continue
            Ixx, Iyy, Izz = rb.inertia  # principal, about the node frame's axes (diagonal to S)
            self.rigid_objects[rb.node] = self.add_object(rb.name, self.eii.ObjectRigidBody(
                name=rb.name, nodeNumber=self.items.nodes[rb.node], mass=rb.mass,
                inertia=[Ixx, Iyy, Izz, 0.0, 0.0, 0.0], centerOfMass=[0.0, 0.0, 0.0]))
            if spinning:  # it does not spin in this model (coordinates are deviations from rolling)
                self.generic(f"gyroscopic_{rb.name}", [rb.node], D=G)
        for si in self.model.spinning if self.gyroscopic else ():
            self.generic(f"gyroscopic_{si.name}", [si.node],
                         D=self.to_S(si.gyroscopic_matrix, indices_and_signs(self.geom, [si.node])[1]))

    # ---- masses on single coordinates: I_G on phi_19, track masses on v_28, v_30 ----
    def add_coordinate_masses(self) -> None:
        for cm in self.model.masses:
            comp, node_s = cm.coordinate.rsplit("_", 1)
            node = int(node_s)
            n = 1 if node == 19 else 6
            M = np.zeros((n, n))
            k = 0 if node == 19 else dofs.COMPONENTS.index(comp)
            M[k, k] = cm.mass
            self.generic(f"mass_{cm.name}", [node], M=M)
        for ic in self.model.inertia_couplings:  # I_G between phi_19 and phi_20 (on the two nodes' coordinates)
            ab = [dofs.index(ic.coordinate_a), dofs.index(ic.coordinate_b)]
            nodes = [dofs.node_of_index(k) for k in ab]
            idx, signs = indices_and_signs(self.geom, nodes)
            i, j = (int(np.flatnonzero(idx == k)[0]) for k in ab)
            M = np.zeros((idx.size, idx.size))
            M[i, j] = M[j, i] = ic.inertia
            self.generic(ic.name, nodes, M=self.to_S(M, signs))

    # ---- couplings ----
    def _marker(self, name, node, point, rigid: bool, rotation: np.ndarray | None = None) -> int:
        """A position (or rigid) marker at ``point``: on the ground or a rigid body with a local offset, else
        at the node; a rigid marker's axes turned by ``rotation`` (its localHT)."""
        eii = self.eii
        if node == GROUND or node in self.rigid_objects:
            body = self.items.ground if node == GROUND else self.rigid_objects[node]
            offset = np.asarray(point, dtype=float) - (0.0 if node == GROUND else self.geom.positions[node])
            if not rigid:
                return self.add_marker(name, eii.MarkerBodyPosition(bodyNumber=body, localPosition=offset.tolist()))
            ht = self.exu.HT(rotation=np.eye(3) if rotation is None else rotation, translation=offset.tolist())
            return self.add_marker(name, eii.MarkerBodyRigid(bodyNumber=body, localHT=ht))
        if not rigid:
            return self.add_marker(name, eii.MarkerNodePosition(nodeNumber=self.items.nodes[node]))
        ht = self.exu.HT(rotation=np.eye(3) if rotation is None else rotation, translation=[0.0, 0.0, 0.0])
        return self.add_marker(name, eii.MarkerNodeRigid(nodeNumber=self.items.nodes[node], localHT=ht))

    def _at_point(self, node, point) -> bool:
        """Can ``node`` carry a marker exactly at ``point``?"""
        if node == 19:
            return False
        if node == GROUND or node in self.rigid_objects:
            return True
        return bool(np.allclose(self.geom.positions[node], point, rtol=0.0, atol=1e-12))

    def add_couplings(self) -> None:
        """Each coupling as the Exudyn item that reproduces its D^T K D exactly (docs/model.md sect. 13)."""
        for c in self.model.couplings:
            k, b = np.asarray(c.stiffness), np.asarray(c.damping)
            F, p = np.asarray(c.frame), np.asarray(c.point)
            a, bn = c.node_a, c.node_b
            both = self._at_point(a, p) and self._at_point(bn, p)
            nz = np.nonzero((k > 0) | (b > 0))[0]
            identity = np.allclose(F, np.eye(3))
            if both and identity and bn == GROUND and len(nz) == 1 and nz[0] < 3 and a not in self.rigid_objects:
                self._coordinate_spring(c, int(nz[0]), k, b)
            elif both and identity and not np.any(k[3:]) and not np.any(b[3:]):
                self._cartesian_spring(c, p, k, b)
            elif both:
                self._rigid_body_spring(c, p, F, k, b)
            else:
                self._coupling_element(c, k, b)

    def _coordinate_spring(self, c, j: int, k, b) -> None:
        """One stiffness on one translation of a node against the ground (the track)."""
        eii = self.eii
        m_g = self.add_marker(f"{c.name}_ground", eii.MarkerNodeCoordinate(
            nodeNumber=self.ground_coordinate_node(), coordinate=j))
        m_n = self.add_marker(f"{c.name}_node", eii.MarkerNodeCoordinate(nodeNumber=self.items.nodes[c.node_a],
                                                                         coordinate=j))
        self.add_object(c.name, eii.ObjectConnectorCoordinateSpringDamper(
            name=c.name, markerNumbers=[m_g, m_n], stiffness=float(k[j]), damping=float(b[j])))

    def _cartesian_spring(self, c, p, k, b) -> None:
        """Translational only, in S, with markers on both sides at the point (silent blocks, journals)."""
        eii = self.eii
        m0 = self._marker(f"{c.name}_0", c.node_b, p, rigid=False)
        m1 = self._marker(f"{c.name}_1", c.node_a, p, rigid=False)
        self.add_object(c.name, eii.ObjectConnectorCartesianSpringDamper(
            name=c.name, markerNumbers=[m0, m1], stiffness=list(map(float, k[:3])), damping=list(map(float, b[:3]))))

    def _rigid_body_spring(self, c, p, F, k, b) -> None:
        """Both sides carry a rigid marker at the point (rotor bearings with the finite-rotation stator)."""
        eii = self.eii
        # marker 0 defines the frame: the stator (or ground) side, whose axes the principal frame is fixed to
        first, second = (c.node_b, c.node_a) if (c.node_b in self.rigid_objects or c.node_b == GROUND) \
            else (c.node_a, c.node_b)
        # the marker frames' axes are the principal directions (rows of F): stiffness acts along them
        m0 = self._marker(f"{c.name}_0", first, p, rigid=True, rotation=F.T)
        m1 = self._marker(f"{c.name}_1", second, p, rigid=True, rotation=F.T)
        self.add_object(c.name, eii.ObjectConnectorRigidBodySpringDamper(
            name=c.name, markerNumbers=[m0, m1], stiffness=np.diag(k).tolist(), damping=np.diag(b).tolist()))

    def _coupling_element(self, c, k, b) -> None:
        """A linear coupling element with the Coupling's own D^T K D and D^T C D over the coupled nodes."""
        cnodes, Dl = coupling_element_layout(self.model, self.items.nodes, c)
        self.generic(c.name, cnodes, K=Dl.T @ (k[:, None] * Dl), D=Dl.T @ (b[:, None] * Dl))


def coupling_element_layout(model: DriveModel, nodes: dict, c) -> tuple[list[int], np.ndarray]:
    """(nodes, D_l) of a coupling element: the coupled paper nodes in Exudyn node order and the 6 x n
    deformation matrix on their Exudyn (S-component) coordinates, d = D_l q_l (principal frame)."""
    geom = model.geometry
    D = c.deformation_matrix(geom) * paper_to_global(geom)[None, :]  # d = D_S q_S (signs are their own inverse)
    cols = np.nonzero(np.any(D != 0.0, axis=0))[0]
    cnodes = sorted({dofs.node_of_index(int(i)) for i in cols}, key=lambda n_: int(nodes[n_]))
    idx, _ = indices_and_signs(geom, cnodes)
    return cnodes, D[:, idx]


def _coordinates(name: str, x) -> np.ndarray:
    """An initial state of the 187 paper coordinates; DriveInputError naming ``name`` otherwise."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise DriveInputError(f"{name}: expected {dofs.N_DOF} numbers (the paper coordinates), got "
                              f"{type(x).__name__}") from None
    if a.shape != (dofs.N_DOF,) or not np.all(np.isfinite(a)):
        raise DriveInputError(f"{name}: expected {dofs.N_DOF} finite numbers (the paper coordinates), got shape "
                              f"{a.shape}" + ("" if a.shape != (dofs.N_DOF,) else " with a non-finite entry"))
    return a
