"""Couplings: the bearings against eq. (9)-(10) written out, PSD, and free of strain under rigid motion."""
import numpy as np
import pytest

from exudyn_drive.drive import dofs
from exudyn_drive.drive.couplings import rotor_bearings, silent_blocks
from exudyn_drive.fe.rigid import cross_matrix


def test_bearing_stiffness_is_eq_9_10(model, params):
    b = params.rotor_bearings
    T_SRM = np.diag([-1.0, 1.0, -1.0])
    K = np.zeros((dofs.N_DOF, dofs.N_DOF))
    for node, Kd, alpha in ((3, np.diag([b.B1_k_axial, b.B1_k_eta, b.B1_k_zeta]), 0.3),
                            (14, np.diag([0.0, b.B2_k_eta, b.B2_k_zeta]), -0.2)):
        c, s = np.cos(alpha), np.sin(alpha)
        Ti = np.array([[1, 0, 0], [0, c, s], [0, -s, c]])  # eq. (8)
        Ri = cross_matrix(model.geometry.positions[node])  # radius vector of the bearing centre from point 20
        Ti20 = Ti @ T_SRM @ np.hstack([np.eye(3), Ri.T])  # eq. (10)
        iu = np.arange(dofs.node_start(node), dofs.node_start(node) + 3)
        i20 = np.arange(dofs.node_start(20), dofs.node_start(20) + 6)
        # eq. (9) blocks
        K[np.ix_(iu, iu)] += Ti.T @ Kd @ Ti
        K[np.ix_(iu, i20)] += -Ti.T @ Kd @ Ti20
        K[np.ix_(i20, iu)] += -Ti20.T @ Kd @ Ti
        K[np.ix_(i20, i20)] += Ti20.T @ Kd @ Ti20
    from dataclasses import replace
    p2 = replace(params, rotor_bearings=replace(b, B1_alpha=0.3, B2_alpha=-0.2))
    ours = sum(c.stiffness_matrix(model.geometry) for c in rotor_bearings(p2, model.geometry))
    np.testing.assert_allclose(ours, K, atol=1e-6 * np.abs(K).max())


def test_silent_blocks_are_sum_of_T_X_K_X_T_X(model, params):
    K = np.zeros((6, 6))
    for k, point in ((params.silent_blocks.A_k, params.layout.silent_block_A),
                     (params.silent_blocks.B_k, params.layout.silent_block_B),
                     (params.silent_blocks.C_k, params.layout.silent_block_C)):
        T = np.hstack([np.eye(3), cross_matrix(np.array(point)).T])
        K += T.T @ np.diag(k) @ T
    i20 = slice(dofs.node_start(20), dofs.node_start(20) + 6)
    ours = sum(c.stiffness_matrix(model.geometry) for c in silent_blocks(params, model.geometry))
    np.testing.assert_allclose(ours[i20, i20], K, rtol=1e-12, atol=1e-6)
    assert np.count_nonzero(ours) == np.count_nonzero(ours[i20, i20])


def rigid_motion(model, t, w):
    """Every node moved rigidly: translation t, small rotation w (S components), from geometry."""
    q = np.zeros(dofs.N_DOF)
    for node, x in model.geometry.positions.items():
        if node == 19:
            continue  # phi_19 is relative to the stator: zero when everything turns together
        A = model.geometry.frames[node]
        s = dofs.node_start(node)
        q[s:s + 3] = A.T @ (t + np.cross(w, x))
        q[s + 3:s + 6] = A.T @ w
    return q


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_internal_couplings_feel_no_rigid_motion(exact_model, seed):
    model = exact_model
    rng = np.random.default_rng(seed)
    q = rigid_motion(model, rng.normal(size=3), rng.normal(size=3))
    for c in model.couplings:
        if 0 in (c.node_a, c.node_b):
            continue
        d = c.deformation_matrix(model.geometry) @ q
        assert np.abs(d).max() < 1e-12, c.name
    assert abs(model.mesh.c_G @ q) < 1e-12
    for b in model.bodies:
        from exudyn_drive.drive.subsystems import place
        assert np.abs(place(b)[1] @ q).max() < 1e-6 * np.abs(place(b)[1]).max(), b.name


def test_every_coupling_stiffness_is_symmetric_psd(model):
    for c in model.couplings:
        K = c.stiffness_matrix(model.geometry)
        np.testing.assert_allclose(K, K.T, atol=1e-9 * max(1.0, np.abs(K).max()))
        assert np.linalg.eigvalsh(K).min() > -1e-9 * np.abs(K).max(), c.name


def test_copper_bar_torsion_is_phi_17_minus_phi_6(model):
    bars = next(c for c in model.couplings if c.name == "bars_17_6")
    D = bars.deformation_matrix(model.geometry)
    expect = np.zeros(dofs.N_DOF)
    expect[dofs.index("phi_17")] = 1.0
    expect[dofs.index("phi_6")] = -1.0
    np.testing.assert_allclose(D[3], expect, atol=1e-14)
