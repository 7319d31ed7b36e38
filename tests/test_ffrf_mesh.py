"""The geometric mesh: invariant under a rigid motion of the gearbox, c_G in the small-motion limit,
bounded under rolling, and loads consistent with virtual work.

References: c_G of drive/gear.py (eq. 11-16, tested there against an independent pitch-point
formulation); central finite differences; exact rigid-body kinematics (scipy rotations).
"""
import numpy as np
from scipy.spatial.transform import Rotation

from exudyn_drive.drive import dofs
from exudyn_drive.drive.geometry import T_S_RM
from exudyn_drive.multibody.ffrf.kinematics import compose
from exudyn_drive.multibody.ffrf.mesh import GeometricMesh


def mesh_of(model):
    g = model.mesh
    rho = model.geometry.positions[16] - model.geometry.positions[20]
    return GeometricMesh(g.c_G, rho, np.diag(T_S_RM), g.k_G, g.b_G, g.u_G)


def poses(model, q):
    """Pinion, stator and wheel poses of paper coordinates (nodes 16, 19, 20); the stator finite."""
    geom = model.geometry
    s16, s20, i19 = dofs.node_start(16), dofs.node_start(20), dofs.index("phi_19")
    AS = Rotation.from_rotvec(q[s20 + 3:s20 + 6]).as_matrix()
    xS = geom.positions[20] + q[s20:s20 + 3]
    rel = q[s16:s16 + 6] - np.concatenate([T_S_RM @ (geom.point_motion(20, geom.positions[16]) @ q)[:3],
                                           T_S_RM @ (geom.point_motion(20, geom.positions[16]) @ q)[3:]])
    x16 = xS + AS @ (geom.positions[16] - geom.positions[20] + T_S_RM @ rel[:3])
    A16 = AS @ T_S_RM @ compose(rel[4], rel[5], rel[3])
    AW = AS @ Rotation.from_rotvec([q[i19], 0, 0]).as_matrix()
    return x16, A16, xS, AS, AW


def delta(mesh, P):
    x16, A16, xS, AS, AW = P
    z = np.zeros(3)
    return mesh.evaluate(x16, A16, z, z, xS, AS, z, z, AW, z).delta


def random_state(seed: int, nodes, scale: float) -> np.ndarray:
    """Paper coordinates (187,) with normal random values of size ``scale`` on the coordinates of ``nodes``."""
    rng = np.random.default_rng(seed)
    q = np.zeros(dofs.N_DOF)
    for i in range(dofs.N_DOF):
        if dofs.node_of_index(i) in nodes:
            q[i] = scale * rng.standard_normal()
    return q


def test_small_motion_limit_is_c_G(exact_model):
    m = exact_model
    mesh = mesh_of(m)
    idx = [i for i in range(dofs.N_DOF) if dofs.node_of_index(i) in (16, 19, 20)]
    eps = 1e-7
    grad = np.zeros(len(idx))
    for j, i in enumerate(idx):
        qp, qm = np.zeros(dofs.N_DOF), np.zeros(dofs.N_DOF)
        qp[i], qm[i] = eps, -eps
        grad[j] = (delta(mesh, poses(m, qp)) - delta(mesh, poses(m, qm))) / (2 * eps)
    c = m.mesh.c_G[idx]
    assert np.abs(grad - c).max() < 1e-7 * np.abs(c).max()


def test_a_rigid_motion_of_the_gearbox_changes_nothing(exact_model):
    m = exact_model
    mesh = mesh_of(m)
    q = random_state(5, (16, 19), 1e-4)
    d0 = delta(mesh, poses(m, q))
    x16, A16, xS, AS, AW = poses(m, q)
    G = Rotation.from_rotvec([0.3, -0.2, 0.4]).as_matrix()  # finite: 0.5 rad
    c = np.array([0.1, 0.2, -0.3])
    moved = (G @ x16 + c, G @ A16, G @ xS + c, G @ AS, G @ AW)
    assert abs(delta(mesh, moved) - d0) < 1e-12


def test_rolling_many_turns_leaves_delta_bounded(model):
    m = model
    mesh = mesh_of(m)
    g = m.params.gear
    q = np.zeros(dofs.N_DOF)
    d0 = delta(mesh, poses(m, q))
    for k in range(1, 400):
        a = 0.05 * k  # the pinion turns 3 times, the wheel r_P / r_G as far
        q[dofs.index("phi_16")] = a
        q[dofs.index("phi_19")] = a * g.r_P / g.r_G
        P = poses(m, q)
        mesh.accept(P[0], P[1], P[2], P[3], P[4])
        assert abs(delta(mesh, P) - d0) < 1e-13


def test_loads_are_the_virtual_work_of_the_mesh_force(exact_model):
    m = exact_model
    mesh = mesh_of(m)
    q = random_state(6, (16, 19, 20), 1e-3)
    x16, A16, xS, AS, AW = poses(m, q)
    z = np.zeros(3)
    st = mesh.evaluate(x16, A16, z, z, xS, AS, z, z, AW, z)
    eps = 1e-7

    def d(x16_=x16, A16_=A16, xS_=xS, AS_=AS, AW_=AW):
        return mesh.evaluate(x16_, A16_, z, z, xS_, AS_, z, z, AW_, z).delta

    def rot(dth):
        return Rotation.from_rotvec(dth).as_matrix()

    for k in range(3):
        e = np.eye(3)[k] * eps
        # generalized force = -F d delta / d(virtual displacement or rotation), global components
        assert np.isclose(st.f_pinion[k], -st.force * (d(x16_=x16 + e) - d(x16_=x16 - e)) / (2 * eps), rtol=1e-6)
        assert np.isclose(st.m_pinion[k], -st.force * (d(A16_=rot(e) @ A16) - d(A16_=rot(-e) @ A16)) / (2 * eps),
                          rtol=1e-5, atol=1e-6 * abs(st.force))
        assert np.isclose(st.m_wheel[k], -st.force * (d(AW_=rot(e) @ AW) - d(AW_=rot(-e) @ AW)) / (2 * eps),
                          rtol=1e-5, atol=1e-6 * abs(st.force))
        assert np.isclose(st.f_stator[k], -st.force * (d(xS_=xS + e) - d(xS_=xS - e)) / (2 * eps), rtol=1e-6)
        dS = (d(AS_=rot(e) @ AS, xS_=xS) - d(AS_=rot(-e) @ AS, xS_=xS)) / (2 * eps)
        assert np.isclose(st.m_stator[k], -st.force * dS, rtol=1e-5, atol=1e-6 * abs(st.force))
