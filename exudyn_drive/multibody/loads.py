"""The gear mesh, the creep forces and the short-circuit torque as Exudyn items (for `DriveBuilder`).

The laws are the drive's own (`drive.gear`, `drive.creep`, `drive.excitation`), evaluated with
Exudyn's symbolic operations where the item takes a compiled user function.
"""
from __future__ import annotations

import numpy as np

from ..drive import dofs
from ..drive.gear import mesh_spring_force, mesh_tangent
from ..drive.ops import SCALAR, Ops
from .coordinates import indices_and_signs
from .helpers import keep_alive


def symbolic_ops() -> Ops:
    """Exudyn's symbolic operations (compiled user functions)."""
    import exudyn as exu

    esym = exu.symbolic
    return Ops(where=esym.IfThenElse, const=esym.Real, exp=esym.exp, sin=esym.sin)


def _symbolic(builder, function, kind: str, item_type: str):
    import exudyn as exu

    sym = exu.advancedUtilities.CreateSymbolicUserFunction(builder.mbs, function, kind, itemTypeName=item_type)
    keep_alive(builder.mbs, sym)
    return sym


# ---- gear mesh on the 13 coordinates of nodes 16, 19, 20 ----
def add_mesh(builder) -> None:
    """The mesh on delta = c_G^T q (eq. 28-32): an element with the mesh damping b_G c c^T, and the
    spring as k_G c c^T (linear), a Python force user function (python) or a compiled backlash law on
    an auxiliary coordinate z = c_G^T q (symbolic)."""
    b, model, opt = builder, builder.model, builder.opt
    gm = model.mesh
    mesh_nodes = sorted({dofs.node_of_index(int(i)) for i in np.nonzero(gm.c_G)[0]},
                        key=lambda n: int(b.items.nodes[n]))
    midx, _ = indices_and_signs(b.geom, mesh_nodes)
    c13 = (b.signs * gm.c_G)[midx]
    outer = np.outer(c13, c13)
    if opt.mesh == "linear":
        b.generic("gear_mesh", mesh_nodes, K=gm.k_G * outer, D=gm.b_G * outer)
    elif opt.mesh_law == "python":
        kG, uG = gm.k_G, gm.u_G

        def mesh_force(mbs_, t, itemNumber, q, q_t):
            return (-float(gm.spring_force(float(c13 @ q)))) * c13

        def mesh_jacobian(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t):
            return (fODE2 * mesh_tangent(float(c13 @ q), kG, uG, SCALAR)) * outer

        b.generic("gear_mesh", mesh_nodes, D=gm.b_G * outer, force_uf=mesh_force, jac_uf=mesh_jacobian)
    else:
        _add_symbolic_mesh(b, mesh_nodes, c13, outer)


def _add_symbolic_mesh(b, mesh_nodes, c13, outer) -> None:
    eii, gm = b.eii, b.model.mesh
    o_mesh = b.generic("gear_mesh", mesh_nodes, D=gm.b_G * outer)
    n_aux = int(b.mbs.AddNode(eii.NodeGenericODE2(
        name="mesh_deformation", referenceCoordinates=[0.0], numberOfODE2Coordinates=1,
        initialCoordinates=[float(gm.c_G @ b.q0)], initialCoordinates_t=[float(gm.c_G @ b.qd0)])))
    b.items.nodes["mesh_deformation"] = n_aux
    m_q = b.add_marker("gear_mesh_coordinates", eii.MarkerObjectODE2Coordinates(objectNumber=o_mesh))
    m_z = b.add_marker("mesh_deformation", eii.MarkerNodeCoordinates(nodeNumber=n_aux))  # reference value 0
    ref = np.concatenate([[*b.geom.positions[n], 0, 0, 0] if n != 19 else [0.0] for n in mesh_nodes])
    # X1 z - X0 q13 - offset = 0 -> z = c^T q13 (the object's marker includes the reference coordinates)
    b.add_object("mesh_constraint", eii.ObjectConnectorCoordinateVector(
        name="mesh_constraint", markerNumbers=[m_q, m_z], scalingMarker0=[list(map(float, c13))],
        scalingMarker1=[[1.0]], offset=[-float(c13 @ ref)]))
    m_g = b.add_marker("mesh_spring_ground", eii.MarkerNodeCoordinate(nodeNumber=b.ground_coordinate_node(),
                                                                       coordinate=0))
    m_z1 = b.add_marker("mesh_spring_z", eii.MarkerNodeCoordinate(nodeNumber=n_aux, coordinate=0))
    ops = symbolic_ops()

    def backlash_law(mbs_, t, itemNumber, displacement, velocity, stiffness, damping, offset):
        return mesh_spring_force(displacement, gm.k_G, gm.u_G, ops)

    sym = _symbolic(b, backlash_law, "springForceUserFunction", "ObjectConnectorCoordinateSpringDamper")
    b.add_object("gear_mesh_spring", eii.ObjectConnectorCoordinateSpringDamper(
        name="gear_mesh_spring", markerNumbers=[m_g, m_z1], stiffness=gm.k_G, damping=0.0,
        springForceUserFunction=sym))


# ---- creep forces at the wheel nodes (eq. 18-26) ----
def add_creep(b) -> None:
    """One ObjectGenericODE2 force element per wheel node: linear (damping B_bar, constant f_0 without
    N0) or the full mu(s, v) as a force user function with its velocity Jacobian."""
    for ct in b.model.contacts:
        name = f"creep_{ct.node}"
        f0 = ct.applied_static_load if b.opt.static_loads else np.zeros(6)
        if b.opt.creep == "linear":
            b.generic(name, [ct.node], D=ct.B_bar, force=f0)
            continue
        law = b.model.law
        # without the static loads the constant part of the longitudinal force stays out as well
        shift = np.zeros(6) if b.opt.static_loads else ct.f0_bar * np.array([0, 0, 1, 1, 0, 0])

        def creep_force(mbs_, t, itemNumber, q, q_t, ct=ct, law=law, shift=shift):
            return ct.applied_forces(np.asarray(q_t), law) - shift

        def creep_jacobian(mbs_, t, itemNumber, q, q_t, fODE2, fODE2_t, ct=ct, law=law):
            return fODE2_t * ct.damping_at(np.asarray(q_t), law)  # LHS derivative: -(d f / d q')

        b.generic(name, [ct.node], force_uf=creep_force, jac_uf=creep_jacobian)


# ---- short-circuit torque, eq. (35) ----
def add_torque(b) -> None:
    """M(t) as LoadCoordinate on phi_6 ... phi_10 (one fifth each, in S) and phi_20; the load user
    function is the drive's own M(t), compiled with the symbolic mesh law, Python otherwise."""
    eii, model = b.eii, b.model
    tq = model.torque
    shape_S = b.signs * model.torque_shape
    names = dofs.coordinate_names()
    symbolic = b.opt.mesh_law == "symbolic"
    if symbolic:
        ops = symbolic_ops()

        def torque_load(mbs_, t, load):
            return load * tq.fault_torque(t, ops)
    else:
        def torque_load(mbs_, t, load):
            return load * float(tq(t))
    for i in np.nonzero(shape_S)[0]:
        node = dofs.node_of_index(int(i))
        name = f"torque_{names[i]}"
        mk = b.add_marker(name, eii.MarkerNodeCoordinate(nodeNumber=b.items.nodes[node],
                                                         coordinate=int(i - dofs.node_start(node))))
        uf = _symbolic(b, torque_load, "loadUserFunction", "LoadCoordinate") if symbolic else torque_load
        li = int(b.mbs.AddLoad(eii.LoadCoordinate(name=name, markerNumber=mk, load=float(shape_S[i]),
                                                  loadUserFunction=uf)))
        b.items.loads[name] = li
        b.items.types[name] = "LoadCoordinate"
