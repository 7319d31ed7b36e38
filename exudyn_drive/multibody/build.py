"""The drive as an Exudyn multibody system, assembled by Exudyn from bodies, connectors and loads.

Every number comes from the `DriveModel` components; nothing here re-derives physics and no item
holds the assembled global matrices.

Nodes and coordinates
---------------------
One Exudyn node per paper node, created in paper order (nodes 1-32), so Exudyn's ODE2 vector is
the paper's q of eq. (5) up to the frame of the rotor nodes:

* FE nodes (rotor 1-16, hollow shaft 21-25, wheelset 26-32), rings 17, 18 and the stator 20:
  `NodeRigidBodyRxyz` (3 translations, 3 small Tait-Bryan rotations) at the node's position,
  components in the global frame = stator frame S. The rotor's paper coordinates are in the
  rotor frame, T_S,RM = diag(-1, 1, -1): q_S = blockdiag(T, T) q_RM for nodes 1-18.
* node 19: `NodeGenericODE2` with the single coordinate phi_19 (eq. 15).
* fast mesh variant only: one more `NodeGenericODE2` coordinate, the mesh deformation z = c_G^T q.

`ExudynDrive.P` is the map q_exu = P q_paper (rows: Exudyn ODE2 coordinates; a signed
permutation on the 187 paper coordinates, zero rows for auxiliary coordinates).

Items
-----
* rotor shaft, hollow shaft, wheelset: `ObjectGenericODE2` with the body's FE M, K and D = beta K
  (turned into S for the rotor) on its nodes, with a jacobianUserFunction returning an empty
  matrix so that Exudyn adds K and D analytically (notes: otherwise the Jacobian is numerical).
* rings 17, 18 and the stator 20 (model.rigid): by default (``stator="linear"``,
  ``rings="linear"``) small-rotation rigid bodies, i.e. an `ObjectGenericODE2` with the rigid mass
  matrix diag(m E, I) on the body's `NodeRigidBodyRxyz` -- the paper's linear kinematics. With
  ``"rigid"`` they are `ObjectRigidBody` items (finite rotations). Measured on the default data:
  the static state turns the stator by phi_20 = -0.0215 rad in its silent blocks; with a finite-
  rotation stator the bearing points then move by (A - E) r instead of phi x r, a second-order
  difference of about phi^2 |r| / 2 = 1e-4 m that the stiff bearings (against a linear FE rotor,
  which cannot follow a finite rotation) turn into spurious forces of the order of the static
  bearing loads (static residual 1.27 of the static loads, B2 radial force 14 % off after
  0.02 s). `ObjectRigidBody` rings add the gyroscopic and finite-rotation terms the linear
  model lacks (a floor of about 3e-5 of the peaks that does not shrink with h). Hence linear by
  default; the rigid variants stay for comparison (`validate` diagnostics).
* coordinate masses of model.masses (I_G on phi_19, track masses m_R on v_28, v_30): one
  `ObjectGenericODE2` each, a mass matrix on its node only.
* couplings (model.couplings), each as the Exudyn item that reproduces its D^T K D exactly:
    - `ObjectConnectorCoordinateSpringDamper` when it is one stiffness on one coordinate of a
      node against the ground (the track),
    - `ObjectConnectorCartesianSpringDamper` when it is translational only, in the S frame, and
      the coupling point can carry markers on both sides (silent blocks A, B, C, journals),
    - `ObjectConnectorRigidBodySpringDamper` (marker frames = the principal frame) when both
      sides can carry a rigid marker at the coupling point (with ``stator="rigid"``: the rotor
      bearings B1, B2, a rotor node marker and a stator body marker at the same point),
    - otherwise a linear coupling element: an `ObjectGenericODE2` over the coupled nodes with
      the Coupling's own D^T K D and D^T C D (packet springs, copper bars, claw clutch, disc
      clutch; with the default linear stator also the bearings and silent blocks). Why: Exudyn's connectors apply force and torque at each marker's own position,
      so two markers at different points violate the moment balance (measured: 2.4 % of the
      stiffness wrong, 5 % with useIntrinsicFormulation); a `MarkerNodeRigid` cannot be offset
      from its node (its localHT translation "must be zero for now" in 1.13), and these couplings
      act at a point away from an FE node (packet midpoints, ring centres, the claws away from
      wheel node 30). The disc clutch moreover sees the gearbox wheel, whose 6-DOF motion
      q_19 = T_19,20 q_20 + phi_19 e_4 (eq. 15) is no Exudyn node: its element lives on the
      13 coordinates of nodes 20, 19, 21.
* gear mesh (model.mesh), on delta = c_G^T q over the 13 coordinates of nodes 16, 19, 20:
    - ``mesh_law="python"``: an `ObjectGenericODE2` over nodes 16, 19, 20 with the mesh damping
      b_G c c^T as its damping matrix and the spring force F(delta) of the three-regime law as a
      Python forceUserFunction; its jacobianUserFunction returns the analytic k_r c c^T
      (k_r = k_G in contact and on the back flank, 0 in the gap),
    - ``mesh_law="symbolic"`` (fast): the same element without spring force, an auxiliary
      coordinate z tied to c_G^T q by `ObjectConnectorCoordinateVector`, and an
      `ObjectConnectorCoordinateSpringDamper` on z whose spring force is a compiled symbolic
      backlash law (no Python call per step),
    - ``mesh="linear"``: the element carries k_G c c^T as its stiffness matrix (no user function).
* loads: the short-circuit torque as `LoadCoordinate` on phi_6 ... phi_10 (one fifth each, minus
  sign: the paper's phi is about the rotor's x = -x_S) and on phi_20 (eq. 35), M(t) as a load
  user function (symbolic with the symbolic mesh law, Python otherwise).
* creep (model.contacts), one `ObjectGenericODE2` force element per wheel node: ``"linear"``:
  damping matrix B_bar (eq. 24, non-symmetric) and the constant f_0 as its force vector (the N0
  entry left out, as in model.f0); ``"nonlinear"``: the force f_i(q') of eq. (18)-(20) with the
  full mu(s, v) of model.law as forceUserFunction, with its analytic velocity Jacobian.

Condensed bodies (``bodies="craig_bampton"``)
---------------------------------------------
Each flexible body is reduced by `craig_bampton` (numpy): the FE nodes that carry couplings,
loads, the mesh or creep (`cb_boundary_nodes`: rotor 3, 6-10, 14, 16 -- bearings, packet
springs and torque, copper bars to the rings, pinion; hollow shaft 21, 25; wheelset 27, 28, 30,
31 -- journals, wheels with creep and track, claw clutch on 30) stay physical
`NodeRigidBodyRxyz` nodes, so every connector, element and load attaches exactly as in the full
model; the interior nodes are replaced by one `NodeGenericODE2` per body (``<body>_modes``)
holding ``cb_modes`` fixed-interface modal coordinates. The body is one `ObjectGenericODE2` over
[boundary nodes..., modal node] with M_r = T^T M T, K_r = T^T K T and D_r = beta K_r (turned into
S on the boundary coordinates). ``ExudynDrive.R`` (187 x n_ode2) rebuilds the paper coordinates,
interior nodes included: q_paper = R q_exu; ``ExudynDrive.P`` projects (P R = I). Since the
static loads act on boundary nodes only, the static state lies in the reduced space (Guyan
property): its modal coordinates are zero up to round-off (`ExudynDrive.cb_info`).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from ..drive import dofs
from ..drive.gear import tangent_of
from ..drive.geometry import GROUND
from ..drive.model import DriveModel

MESH_MODELS = ("backlash", "linear")
MESH_LAWS = ("symbolic", "python")
CREEP_MODELS = ("linear", "nonlinear")
STATOR_MODELS = ("linear", "rigid")
BODY_MODELS = ("full", "craig_bampton")
CB_MODES_DEFAULT = 8  # fixed-interface modes per body (the lowest are 4.6 kHz rotor, see cb_info)
_ROTOR_SIGN = np.array([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0])  # blockdiag(T_S,RM, T_S,RM) diagonal


def _exudyn():
    import exudyn as exu
    import exudyn.itemInterface as eii

    return exu, eii


def node_sign(node: int) -> np.ndarray:
    """Diagonal of the map paper node coordinates -> S components (rotor frame for nodes 1-18)."""
    if node == 19:
        return np.ones(1)
    return _ROTOR_SIGN.copy() if node <= 18 else np.ones(6)


def paper_to_global() -> np.ndarray:
    """The 187 signs s with q_S = s * q_paper (node-wise in paper order)."""
    return np.concatenate([node_sign(n) for n in range(1, 33)])


@dataclass(eq=False)
class ExudynDrive:
    """A built (assembled) Exudyn model of the drive and how to read it."""

    model: DriveModel
    SC: object
    mbs: object
    mesh: str
    mesh_law: str
    creep: str
    stator: str
    P: np.ndarray  # (n_ode2, 187): q_exu = P q_paper
    nodes: dict[int, int]  # paper node -> Exudyn node index
    items: dict[str, tuple[str, int]]  # name -> (Exudyn type, index)
    sensors: list[tuple[object, np.ndarray, bool]] = field(default_factory=list)  # (sensor, ODE2 indices, velocity?)
    aux_index: int | None = None  # ODE2 index of the mesh coordinate z (symbolic variant)
    keep_alive: list = field(default_factory=list)  # symbolic user functions must outlive the run
    bodies: str = "full"
    R: np.ndarray | None = None  # (187, n_ode2): q_paper = R q_exu (default P^T, the signed permutation)
    cb: dict = field(default_factory=dict)  # body name -> CraigBampton (bodies="craig_bampton")
    cb_info: dict = field(default_factory=dict)  # per body: boundary nodes, modes, frequencies, start residual

    def __post_init__(self):
        if self.R is None:
            self.R = self.P.T.copy()

    @property
    def n_ode2(self) -> int:
        return self.P.shape[0]

    @property
    def inventory(self) -> dict[str, int]:
        """Exudyn item type -> count, over nodes, objects, markers, loads and sensors."""
        mbs, out = self.mbs, {}

        def add(kind):
            out[kind] = out.get(kind, 0) + 1

        for i in range(mbs.systemData.NumberOfNodes()):
            add("Node" + mbs.GetNode(i)["nodeType"])
        for i in range(mbs.systemData.NumberOfObjects()):
            add("Object" + mbs.GetObject(i)["objectType"])
        for i in range(mbs.systemData.NumberOfMarkers()):
            add("Marker" + mbs.GetMarker(i)["markerType"])
        for i in range(mbs.systemData.NumberOfLoads()):
            add("Load" + mbs.GetLoad(i)["loadType"])
        for i in range(mbs.systemData.NumberOfSensors()):
            add("Sensor" + mbs.GetSensor(i)["sensorType"])
        return dict(sorted(out.items()))

    @property
    def item_roles(self) -> dict[str, str]:
        """Model item name -> Exudyn type (the bodies, couplings, mesh and loads of the drive)."""
        return {name: kind for name, (kind, _) in self.items.items()}

    def to_exudyn(self, q_paper: np.ndarray) -> np.ndarray:
        return self.P @ q_paper

    def to_paper(self, q_exu: np.ndarray) -> np.ndarray:
        """Paper coordinates (187,) or (187, nt) from Exudyn ODE2 coordinates (auxiliaries dropped;
        Craig-Bampton interior nodes rebuilt by T)."""
        return self.R @ q_exu

    def matrix_to_exudyn(self, A: np.ndarray) -> np.ndarray:
        """A 187 x 187 paper-coordinate matrix (M, B, K) in Exudyn coordinates (without auxiliaries):
        R^T A R (= P A P^T for full bodies; the Galerkin projection for Craig-Bampton bodies)."""
        return self.R.T @ A @ self.R


def _csr(A: np.ndarray):
    return sp.csr_matrix(np.where(np.abs(A) > 0, A, 0.0))


def _zero_jacobian_dense(n: int):
    Z = np.zeros((n, n))

    def jac(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        return Z

    return jac


def _zero_jacobian_sparse(n: int):
    exu, _ = _exudyn()
    Z = exu.MatrixContainer()
    Z.Initialize(n, n, False)  # an empty sparse n x n matrix: Exudyn adds K and D itself

    def jac(mbs, t, itemNumber, q, q_t, fODE2, fODE2_t):
        return Z

    return jac


def cb_boundary_nodes(model: DriveModel) -> dict[str, tuple[int, ...]]:
    """Body name -> its FE nodes that carry a coupling, the mesh, a creep contact or a load (paper order).

    Read off the model: the nodes a coupling's deformation matrix, c_G or the torque shape touch,
    and the creep contact nodes. Default data: rotor 3, 6-10, 14, 16; hollow shaft 21, 25;
    wheelset 27, 28, 30, 31.
    """
    used: set[int] = set()
    for c in model.couplings:
        D = c.deformation_matrix(model.geometry)
        used |= {_node_of_index(int(i)) for i in np.nonzero(np.any(D != 0.0, axis=0))[0]}
    used |= {_node_of_index(int(i)) for i in np.nonzero(model.mesh.c_G)[0]}
    used |= {_node_of_index(int(i)) for i in np.nonzero(model.torque_shape)[0]}
    used |= {ct.node for ct in model.contacts}
    return {b.name: tuple(n for n in b.nodes if n in used) for b in model.bodies}


def _cb_modes_of(cb_modes, name: str) -> int | None:
    if isinstance(cb_modes, dict):
        return cb_modes.get(name, CB_MODES_DEFAULT)
    return cb_modes


def reduce_bodies(model: DriveModel, cb_modes=CB_MODES_DEFAULT) -> dict:
    """Body name -> (CraigBampton, boundary nodes) for every flexible body of ``model``.

    cb_modes: fixed-interface modes per body, an int (all bodies), None (all interior modes) or
    a dict body name -> int.
    """
    from .craig_bampton import craig_bampton

    out = {}
    for body, bnodes in zip(model.bodies, cb_boundary_nodes(model).values()):
        local = np.concatenate([6 * body.nodes.index(n) + np.arange(6) for n in bnodes])
        mats = body.matrices
        n = _cb_modes_of(cb_modes, body.name)
        n_int = 6 * (len(body.nodes) - len(bnodes))
        if n is not None and (int(n) != n or not 0 <= n <= n_int):
            raise ValueError(f"cb_modes = {n} for {body.name}: expected an integer 0 ... {n_int} (its interior "
                             f"coordinates: nodes {[k for k in body.nodes if k not in bnodes]}), or None for all")
        out[body.name] = (craig_bampton(mats.M, mats.K, local, n), bnodes)
    return out


def build_exudyn(model: DriveModel, mesh: str = "backlash", mesh_law: str = "symbolic", creep: str = "linear",
                 q0: np.ndarray | None = None, qd0: np.ndarray | None = None, sparse: bool = True,
                 torque: bool = True, static_loads: bool = True, stator: str = "linear",
                 rings: str = "linear", bodies: str = "full", cb_modes=CB_MODES_DEFAULT) -> ExudynDrive:
    """Build and assemble the Exudyn model of ``model``.

    q0, qd0: initial paper coordinates (default: ``model.static_state`` at rest, see `solve`).
    sparse: the FE bodies' K and D as sparse matrices (10x cheaper per step than dense).
    torque, static_loads: include the short-circuit torque loads and the constant creep loads
    f_0 (off for a pure linearization).
    bodies: "full" (one node per FE node) or "craig_bampton" (coupling nodes physical, interior
    as ``cb_modes`` fixed-interface modes per body: int, None = all, or dict body name -> int).
    """
    if bodies not in BODY_MODELS:
        raise ValueError(f"bodies = {bodies!r}: expected one of {BODY_MODELS}")
    if mesh not in MESH_MODELS:
        raise ValueError(f"mesh = {mesh!r}: expected one of {MESH_MODELS}")
    if mesh_law not in MESH_LAWS:
        raise ValueError(f"mesh_law = {mesh_law!r}: expected one of {MESH_LAWS}")
    if creep not in CREEP_MODELS:
        raise ValueError(f"creep = {creep!r}: expected one of {CREEP_MODELS}")
    if stator not in STATOR_MODELS:
        raise ValueError(f"stator = {stator!r}: expected one of {STATOR_MODELS}")
    exu, eii = _exudyn()
    geom = model.geometry
    q0 = model.static_state if q0 is None else np.asarray(q0, dtype=float)
    qd0 = np.zeros(dofs.N_DOF) if qd0 is None else np.asarray(qd0, dtype=float)
    s_glob = paper_to_global()
    q0_S, qd0_S = s_glob * q0, s_glob * qd0

    reduced = reduce_bodies(model, cb_modes) if bodies == "craig_bampton" else {}
    interior_nodes = {n for b in model.bodies if b.name in reduced for n in b.nodes
                      if n not in reduced[b.name][1]}

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    items: dict[str, tuple[str, int]] = {}
    keep: list = []

    def add_object(name, obj):
        idx = mbs.AddObject(obj)
        items[name] = (type(obj).__name__, int(idx))
        return idx

    # ---- nodes, paper order ----
    nodes: dict[int, int] = {}
    for node in range(1, 33):
        s = dofs.node_start(node)
        if node in interior_nodes:
            continue
        if node == 19:
            nodes[node] = mbs.AddNode(eii.NodeGenericODE2(
                name="node_19_phi", referenceCoordinates=[0.0], numberOfODE2Coordinates=1,
                initialCoordinates=[float(q0_S[s])], initialCoordinates_t=[float(qd0_S[s])]))
            continue
        nodes[node] = mbs.AddNode(eii.NodeRigidBodyRxyz(
            name=f"node_{node}", referenceCoordinates=[*map(float, geom.positions[node]), 0.0, 0.0, 0.0],
            initialCoordinates=list(map(float, q0_S[s:s + 6])),
            initialVelocities=list(map(float, qd0_S[s:s + 6]))))
    modal_nodes: dict[str, int] = {}
    cb_info: dict[str, dict] = {}
    for body in model.bodies:
        if body.name not in reduced:
            continue
        cb, bnodes = reduced[body.name]
        pidx = np.concatenate([np.arange(dofs.node_start(n), dofs.node_start(n) + 6) for n in body.nodes])
        y0, yd0 = cb.project(q0[pidx]), cb.project(qd0[pidx])
        x0 = q0[pidx]
        cb_info[body.name] = {
            "boundary_nodes": list(bnodes), "interior_nodes": [n for n in body.nodes if n not in bnodes],
            "n_fixed": cb.n_fixed, "n_reduced": cb.n_reduced, "n_full": int(pidx.size),
            "fixed_interface_hz": cb.frequencies_hz.tolist(),
            "next_fixed_interface_hz": (float(cb.all_frequencies_hz[cb.n_fixed])
                                        if cb.n_fixed < cb.all_frequencies_hz.size else None),
            # how far q0 of this body is from the reduced space (0 for a static state under boundary loads)
            "start_residual_rel": float(np.linalg.norm(cb.expand(y0) - x0) / max(np.linalg.norm(x0), 1e-300))}
        if cb.n_fixed:
            nb = cb.n_boundary
            modal_nodes[body.name] = mbs.AddNode(eii.NodeGenericODE2(
                name=f"{body.name}_modes", referenceCoordinates=[0.0] * cb.n_fixed,
                numberOfODE2Coordinates=cb.n_fixed, initialCoordinates=list(map(float, y0[nb:])),
                initialCoordinates_t=list(map(float, yd0[nb:]))))
    ground = add_object("ground", eii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))

    def gmat(node_list):
        """Node-wise signs and the paper indices of a list of nodes."""
        idx = np.concatenate([np.arange(dofs.node_start(n), dofs.node_start(n) + (1 if n == 19 else 6))
                              for n in node_list])
        return idx, s_glob[idx]

    def fe_matrix(A, signs):
        return signs[:, None] * A * signs[None, :]

    def generic(name, node_list, M=None, K=None, D=None, force=None, force_uf=0, jac_uf=None, use_sparse=False):
        n = sum(1 if n_ == 19 else 6 for n_ in node_list)
        M = np.zeros((n, n)) if M is None else M
        K = np.zeros((n, n)) if K is None else K
        D = np.zeros((n, n)) if D is None else D
        if use_sparse:
            K, D, jac = _csr(K), _csr(D), (jac_uf or _zero_jacobian_sparse(n))
            M = _csr(M)
        else:
            jac = jac_uf or _zero_jacobian_dense(n)
        kw = dict(name=name, nodeNumbers=[nodes[n_] for n_ in node_list], massMatrix=M, stiffnessMatrix=K,
                  dampingMatrix=D, jacobianUserFunction=jac)
        if force is not None:
            kw["forceVector"] = list(map(float, force))
        if force_uf:
            kw["forceUserFunction"] = force_uf
        return add_object(name, eii.ObjectGenericODE2(**kw))

    # ---- flexible bodies (FE matrices in the body frame -> S) ----
    for body in model.bodies:
        if body.name in reduced:
            cb, bnodes = reduced[body.name]
            _, sb = gmat(bnodes)
            sr = np.concatenate([sb, np.ones(cb.n_fixed)])  # S turn of the boundary coordinates only
            Mr, Kr = fe_matrix(cb.M, sr), fe_matrix(cb.K, sr)
            Dr = body.beta * Kr
            if sparse:
                Mr, Kr, Dr, jac = _csr(Mr), _csr(Kr), _csr(Dr), _zero_jacobian_sparse(cb.n_reduced)
            else:
                jac = _zero_jacobian_dense(cb.n_reduced)
            node_numbers = [nodes[n_] for n_ in bnodes] + ([modal_nodes[body.name]] if cb.n_fixed else [])
            add_object(body.name, eii.ObjectGenericODE2(
                name=body.name, nodeNumbers=node_numbers, massMatrix=Mr, stiffnessMatrix=Kr, dampingMatrix=Dr,
                jacobianUserFunction=jac))
            continue
        mats = body.matrices
        _, signs = gmat(body.nodes)
        generic(body.name, list(body.nodes), M=fe_matrix(mats.M, signs), K=fe_matrix(mats.K, signs),
                D=fe_matrix(body.beta * mats.K, signs), use_sparse=sparse)

    # ---- rigid bodies: rings and stator ----
    for rb in model.rigid:
        if (rb.node == 20 and stator == "linear") or (rb.node != 20 and rings == "linear"):
            # small-rotation stator: its rigid mass matrix on node 20 (couplings become linear elements)
            generic(rb.name, [rb.node], M=rb.mass_matrix)
            continue
        Ixx, Iyy, Izz = rb.inertia  # principal, node frame axes (the rotor frame is diagonal to S)
        add_object(rb.name, eii.ObjectRigidBody(nodeNumber=nodes[rb.node], physicsMass=rb.mass,
                                                physicsInertia=[Ixx, Iyy, Izz, 0.0, 0.0, 0.0],
                                                physicsCenterOfMass=[0.0, 0.0, 0.0]))
    rigid_of = {rb.node: items[rb.name][1] for rb in model.rigid if items[rb.name][0] == "ObjectRigidBody"}

    # ---- coordinate masses (I_G on phi_19, track masses on v_28, v_30) ----
    for cm in model.masses:
        comp, node_s = cm.coordinate.rsplit("_", 1)
        node = int(node_s)
        n = 1 if node == 19 else 6
        M = np.zeros((n, n))
        k = 0 if node == 19 else dofs.COMPONENTS.index(comp)
        M[k, k] = cm.mass
        generic(f"mass_{cm.name}", [node], M=M)

    # ---- markers ----
    def _marker(node, point, body_marker, node_marker):
        """A marker at ``point``: on the ground or a rigid body with a local offset, else at the node."""
        if node == GROUND:
            return mbs.AddMarker(body_marker(bodyNumber=ground, localPosition=list(map(float, point))))
        if node in rigid_of:
            offset = np.asarray(point) - geom.positions[node]
            return mbs.AddMarker(body_marker(bodyNumber=rigid_of[node], localPosition=list(map(float, offset))))
        return mbs.AddMarker(node_marker(nodeNumber=nodes[node]))

    def marker_rigid(node, point):
        """Rigid marker at ``point`` on ``node`` (the principal frame is the connector's rotationMarker)."""
        return _marker(node, point, eii.MarkerBodyRigid, eii.MarkerNodeRigid)

    def marker_position(node, point):
        return _marker(node, point, eii.MarkerBodyPosition, eii.MarkerNodePosition)

    def at_point(node, point):
        """Can ``node`` carry a marker exactly at ``point``?"""
        if node == 19:
            return False
        if node == GROUND or node in rigid_of:
            return True
        return bool(np.allclose(geom.positions[node], point, rtol=0.0, atol=1e-12))

    ground_coord_node = None

    # ---- couplings ----
    P_sign = np.diag(s_glob)
    for c in model.couplings:
        k, b = np.asarray(c.stiffness), np.asarray(c.damping)
        F = np.asarray(c.frame)
        p = np.asarray(c.point)
        a, bn = c.node_a, c.node_b
        both = at_point(a, p) and at_point(bn, p)
        nz = np.nonzero((k > 0) | (b > 0))[0]
        identity = np.allclose(F, np.eye(3))
        if (both and identity and bn == GROUND and len(nz) == 1 and nz[0] < 3 and a not in rigid_of):
            # one stiffness on one translation of a node against the ground: CoordinateSpringDamper
            if ground_coord_node is None:
                ground_coord_node = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
            j = int(nz[0])
            m_g = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground_coord_node, coordinate=j))
            m_n = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[a], coordinate=j))
            add_object(c.name, eii.ObjectConnectorCoordinateSpringDamper(
                name=c.name, markerNumbers=[m_g, m_n], stiffness=float(k[j]), damping=float(b[j])))
        elif both and identity and not np.any(k[3:]) and not np.any(b[3:]):
            m0, m1 = marker_position(bn, p), marker_position(a, p)
            add_object(c.name, eii.ObjectConnectorCartesianSpringDamper(
                name=c.name, markerNumbers=[m0, m1], stiffness=list(map(float, k[:3])),
                damping=list(map(float, b[:3]))))
        elif both:
            # marker 0 defines the frame: the stator (or ground) side, whose axes the principal frame is fixed to
            first, second = (bn, a) if (bn in rigid_of or bn == GROUND) else (a, bn)
            m0, m1 = marker_rigid(first, p), marker_rigid(second, p)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                add_object(c.name, eii.ObjectConnectorRigidBodySpringDamper(
                    name=c.name, markerNumbers=[m0, m1], stiffness=np.diag(k).tolist(), damping=np.diag(b).tolist(),
                    rotationMarker0=F.T.tolist(), rotationMarker1=F.T.tolist()))
        else:
            # linear coupling element with the Coupling's own D^T K D, D^T C D
            D = c.deformation_matrix(geom) @ P_sign  # d = D_S q_S (P_sign is its own inverse)
            cols = np.nonzero(np.any(D != 0.0, axis=0))[0]
            cnodes = sorted({_node_of_index(i) for i in cols}, key=lambda n_: int(nodes[n_]))
            idx, _ = gmat(cnodes)
            Dl = D[:, idx]
            generic(f"coupling_{c.name}", cnodes, K=Dl.T @ (k[:, None] * Dl), D=Dl.T @ (b[:, None] * Dl))
            items[c.name] = items.pop(f"coupling_{c.name}")

    # ---- gear mesh on the 13 coordinates of nodes 16, 19, 20 ----
    gm = model.mesh
    mesh_nodes = sorted({_node_of_index(i) for i in np.nonzero(gm.c_G)[0]}, key=lambda n_: int(nodes[n_]))
    midx, msign = gmat(mesh_nodes)
    c13 = (s_glob * gm.c_G)[midx]
    outer = np.outer(c13, c13)
    aux_index = None
    if mesh == "linear":
        generic("gear_mesh", mesh_nodes, K=gm.k_G * outer, D=gm.b_G * outer)
    elif mesh_law == "python":
        kG, uG = gm.k_G, gm.u_G

        def mesh_force(mbs_, t, itemNumber, q, q_t):
            delta = float(c13 @ q)
            return (-float(gm.spring_force(delta))) * c13

        def mesh_jacobian(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t):
            delta = float(c13 @ q)
            k_r = tangent_of(delta, kG, uG)
            return (fODE2 * k_r) * outer

        generic("gear_mesh", mesh_nodes, D=gm.b_G * outer, force_uf=mesh_force, jac_uf=mesh_jacobian)
    else:
        esym = exu.symbolic
        o_mesh = generic("gear_mesh", mesh_nodes, D=gm.b_G * outer)
        delta0 = float(gm.c_G @ q0)
        n_aux = mbs.AddNode(eii.NodeGenericODE2(name="mesh_deformation", referenceCoordinates=[0.0],
                                                numberOfODE2Coordinates=1, initialCoordinates=[delta0],
                                                initialCoordinates_t=[float(gm.c_G @ qd0)]))
        m_q = mbs.AddMarker(eii.MarkerObjectODE2Coordinates(objectNumber=o_mesh))
        m_z = mbs.AddMarker(eii.MarkerNodeCoordinates(nodeNumber=n_aux))  # reference value 0
        ref = np.concatenate([[*geom.positions[n_], 0, 0, 0] if n_ != 19 else [0.0] for n_ in mesh_nodes])
        # X1 z - X0 q13 - offset = 0 -> z = c^T q13 (marker of the object includes reference coordinates)
        add_object("mesh_constraint", eii.ObjectConnectorCoordinateVector(
            markerNumbers=[m_q, m_z], scalingMarker0=[list(map(float, c13))], scalingMarker1=[[1.0]],
            offset=[-float(c13 @ ref)]))
        if ground_coord_node is None:
            ground_coord_node = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
        m_g = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground_coord_node, coordinate=0))
        m_z1 = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=n_aux, coordinate=0))
        kG, uG = esym.Real(gm.k_G), esym.Real(gm.u_G)
        zero = esym.Real(0.0)

        def backlash_law(mbs_, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            d = displacement
            return esym.IfThenElse(d >= zero, kG * d, esym.IfThenElse(d >= -uG, zero, kG * (d + uG)))

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sym = exu.advancedUtilities.CreateSymbolicUserFunction(
                mbs, backlash_law, "springForceUserFunction", itemTypeName="ObjectConnectorCoordinateSpringDamper")
            add_object("gear_mesh_spring", eii.ObjectConnectorCoordinateSpringDamper(
                markerNumbers=[m_g, m_z1], stiffness=gm.k_G, damping=0.0, springForceUserFunction=sym))
        keep.append(sym)
        aux_index = -1  # resolved after Assemble

    # ---- creep forces at the wheel nodes ----
    for ct in model.contacts:
        node = ct.node
        f0 = ct.f0_bar.copy()
        f0[1] = 0.0  # N0 is carried through the primary suspension (model.f0)
        if not static_loads:
            f0[:] = 0.0
        if creep == "linear":
            generic(f"creep_{node}", [node], D=ct.B_bar, force=f0)
        else:
            law, v, r, N0 = model.law, ct.v, ct.r, ct.N0
            skip_N = np.array([1.0, 0.0, 1.0, 1.0, 1.0, 1.0])
            shift = ct.f0_bar * np.array([0, 0, 1, 1, 0, 0]) if not static_loads else 0.0

            def creep_force(mbs_, t, itemNumber, q, q_t, ct=ct, law=law, shift=shift):
                return (ct.forces(np.asarray(q_t), law) - shift) * skip_N

            def creep_jacobian(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t, ct=ct, law=law, v=v, N0=N0):
                s = float(ct.creepage(np.asarray(q_t)))
                B = replace(ct, b11=float(N0 * law.dmu_ds(s, v) / v)).B_bar  # d f / d q' = -B(s)
                return fODE2_t * B  # LHS derivative: -(d f / d q')

            generic(f"creep_{node}", [node], force_uf=creep_force, jac_uf=creep_jacobian)

    # ---- short-circuit torque, eq. (35) ----
    if torque:
        tq = model.torque
        shape_S = s_glob * model.torque_shape
        symbolic_loads = mesh_law == "symbolic"
        for i in np.nonzero(shape_S)[0]:
            node = _node_of_index(int(i))
            comp = int(i - dofs.node_start(node))
            mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=nodes[node], coordinate=comp))
            factor = float(shape_S[i])
            name = f"torque_{dofs.coordinate_names()[i]}"
            if symbolic_loads:
                esym = exu.symbolic
                M0, a, Om, ph = (esym.Real(tq.M0), esym.Real(tq.decay), esym.Real(tq.Omega), esym.Real(tq.phase))

                def torque_load(mbs_, t, load):
                    return load * (-M0 * esym.exp(-a * t) * esym.sin(Om * t - ph))

                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    sym = exu.advancedUtilities.CreateSymbolicUserFunction(
                        mbs, torque_load, "loadUserFunction", itemTypeName="LoadCoordinate")
                li = mbs.AddLoad(eii.LoadCoordinate(name=name, markerNumber=mk, load=factor, loadUserFunction=sym))
                keep.append(sym)
            else:
                def torque_load(mbs_, t, load, tq=tq):
                    return load * float(tq(t))

                li = mbs.AddLoad(eii.LoadCoordinate(name=name, markerNumber=mk, load=factor,
                                                    loadUserFunction=torque_load))
            items[name] = ("LoadCoordinate", int(li))

    mbs.Assemble()

    # ---- coordinate map ----
    n_ode2 = mbs.systemData.ODE2Size()
    P = np.zeros((n_ode2, dofs.N_DOF))
    R = np.zeros((dofs.N_DOF, n_ode2))
    for node, ni in nodes.items():
        i0 = mbs.GetNodeODE2Index(ni)
        idx, signs = gmat([node])
        P[i0 + np.arange(len(idx)), idx] = signs
        R[idx, i0 + np.arange(len(idx))] = signs
    for body in model.bodies:
        if body.name not in reduced:
            continue
        cb, bnodes = reduced[body.name]
        nb = cb.n_boundary
        pidx = np.concatenate([np.arange(dofs.node_start(n), dofs.node_start(n) + 6) for n in body.nodes])
        _, sb = gmat(bnodes)
        e_b = np.concatenate([mbs.GetNodeODE2Index(nodes[n]) + np.arange(6) for n in bnodes])
        R[np.ix_(pidx, e_b)] = cb.T[:, :nb] * sb[None, :]
        if cb.n_fixed:
            e_m = mbs.GetNodeODE2Index(modal_nodes[body.name]) + np.arange(cb.n_fixed)
            R[np.ix_(pidx, e_m)] = cb.T[:, nb:]
            Q = cb.projection
            P[np.ix_(e_m, pidx)] = Q[nb:, :]
        cb_info[body.name]["modal_node"] = int(modal_nodes[body.name]) if cb.n_fixed else None
    drive = ExudynDrive(model=model, SC=SC, mbs=mbs, mesh=mesh, mesh_law=mesh_law, creep=creep, stator=stator, P=P,
                        nodes=nodes, items=items, keep_alive=keep, bodies=bodies, R=R,
                        cb={k: v[0] for k, v in reduced.items()}, cb_info=cb_info)
    if aux_index is not None:
        drive.aux_index = int(mbs.GetNodeODE2Index(n_aux))
    return drive


def _node_of_index(i: int) -> int:
    """Paper node owning the 0-based global paper index i."""
    for b in dofs.BLOCKS:
        if b.start <= i < b.start + b.size:
            return 19 if b.name == "gearbox_wheel" else b.nodes[(i - b.start) // 6]
    raise ValueError(f"index {i}: expected 0 <= i < {dofs.N_DOF}")
