"""Gear mesh: c_G against eq. (11)-(12) by finite differences and against the contact-point geometry."""
import numpy as np
import pytest

from exudyn_drive.drive import dofs
from exudyn_drive.drive.gear import GearMesh


def d_n_paper(q, g, p19, p20=np.zeros(3)):
    """d_n written straight from eq. (11)-(12) and (15); q19 from the stator motion by hand."""
    s16 = dofs.node_start(16)
    u16, v16, w16, phi16, th16, ps16 = q[s16:s16 + 6]
    s20 = dofs.node_start(20)
    u20 = q[s20:s20 + 3]
    rot20 = q[s20 + 3:s20 + 6]
    # point 19 moves with the stator: u19 = u20 + rot20 x (p19 - p20)
    u19, v19, w19 = u20 + np.cross(rot20, p19 - p20)
    phi19 = rot20[0] + q[dofs.index("phi_19")]
    th19, ps19 = rot20[1], rot20[2]
    ca, sa = np.cos(g.alpha), np.sin(g.alpha)
    cb, sb = np.cos(g.beta), np.sin(g.beta)
    cg, sg = np.cos(g.gamma), np.sin(g.gamma)
    rP, rG = g.r_P, g.r_G
    d = np.array([
        (v16 - v19) * cg + (w16 + w19) * sg - rP * phi16 + rG * phi19,
        -(v16 - v19) * sg + (w16 + w19) * cg,
        u16 + u19 + rP * cg * th16 + rG * cg * th19 + rP * sg * ps16 - rG * sg * ps19,
    ])
    return np.array([ca * cb, sa, ca * sb]) @ d


def test_c_G_is_the_gradient_of_d_n_of_eq_11_12(model, params):
    rng = np.random.default_rng(1)
    q0 = rng.normal(size=dofs.N_DOF) * 1e-4
    h = 1e-6
    p19 = np.array(params.layout.point_19)
    grad = np.array([(d_n_paper(q0 + h * e, params.gear, p19) - d_n_paper(q0 - h * e, params.gear, p19)) / (2 * h)
                     for e in np.eye(dofs.N_DOF)])
    # our delta = -d_n (docs/model.md sect. 5)
    np.testing.assert_allclose(-grad, model.mesh.c_G, atol=1e-9)
    assert np.count_nonzero(np.abs(model.mesh.c_G) > 1e-12) == 13  # q_16, phi_19, q_20


def test_c_G_agrees_with_the_relative_motion_of_the_contact_point(exact_model, params):
    """Second formulation: rigid motion of pinion and wheel at the pitch point, projected on the tooth normal."""
    model = exact_model
    g, geom = params.gear, model.geometry
    c_line = geom.positions[19] - geom.positions[16]  # pinion -> wheel, in the plane x = const
    c_line /= np.linalg.norm(c_line)
    pitch = geom.positions[16] + g.r_P * c_line
    # (xi, eta, zeta) of eq. (11): tangential, along the centre line, axial (rotor axis, -x_S)
    xi = np.cross(np.array([1.0, 0, 0]), c_line)
    eta = c_line
    zeta = np.array([-1.0, 0, 0])
    e_n = np.array([np.cos(g.alpha) * np.cos(g.beta), np.sin(g.alpha), np.cos(g.alpha) * np.sin(g.beta)])
    n_S = e_n @ np.vstack([xi, eta, zeta])
    rel = geom.point_motion(16, pitch)[:3] - geom.point_motion(19, pitch)[:3]
    c_geom = n_S @ rel
    # d_n = e_n . (pinion - wheel) in (xi, eta, zeta); delta = -d_n
    np.testing.assert_allclose(-c_geom, model.mesh.c_G, atol=1e-12)


def test_K_PG_is_the_hessian_of_the_mesh_energy_of_eq_11_12(model, params):
    """K_P,G from E_d = 1/2 k_G d_n^2 with d_n written straight from eq. (11)-(12): the finite-difference
    Hessian (on the 13 mesh coordinates and a few others, which must stay zero) settles eq. (17)."""
    K = model.mesh.stiffness_matrix
    p19 = np.array(params.layout.point_19)
    k_G = params.gear.k_G
    idx = np.concatenate([np.nonzero(model.mesh.c_G)[0], [0, 50, 120, 170]])  # mesh coordinates and others
    h = 1e-5

    def energy(q):
        return 0.5 * k_G * d_n_paper(q, params.gear, p19) ** 2

    E = np.eye(dofs.N_DOF)
    H = np.array([[(energy(h * (E[i] + E[j])) - energy(h * (E[i] - E[j])) - energy(h * (E[j] - E[i]))
                    + energy(-h * (E[i] + E[j]))) / (4 * h * h) for j in idx] for i in idx])
    np.testing.assert_allclose(K[np.ix_(idx, idx)], H, rtol=1e-6, atol=1e-6 * np.abs(H).max())
    w = np.linalg.eigvalsh(K)
    assert np.sum(w > 1e-6 * w.max()) == 1 and w.min() > -1e-6 * w.max()  # one spring: rank one


def test_traction_presses_the_flanks_with_the_torque_over_r_P(model, params):
    # torque balance of the rotor about its axis: M(s0, v) = r_P cos(alpha) cos(beta) F_mesh
    g = params.gear
    F = model.mesh.k_G * model.delta_static
    assert model.delta_static > 0
    assert F == pytest.approx(model.torque.M_steady / (g.r_P * np.cos(g.alpha) * np.cos(g.beta)), rel=1e-8)


def test_backlash_law_has_three_regimes_and_is_continuous():
    mesh = GearMesh(c_G=np.zeros(3), k_G=2.0e9, b_G=0.0, u_G=3e-4)
    d = np.array([1e-4, 0.0, -1e-4, -3e-4, -4e-4])
    np.testing.assert_allclose(mesh.spring_force(d), [2e5, 0.0, 0.0, 0.0, -2e5])
    np.testing.assert_array_equal(mesh.regime(d), [0, 0, 1, 1, 2])
    np.testing.assert_allclose(mesh.spring_force(d, backlash=False), 2e9 * d)
    # eq. (29): correction = F - k_G delta
    np.testing.assert_allclose(mesh.correction(d), mesh.spring_force(d) - 2e9 * d)
    eps = 1e-12
    for edge in (0.0, -3e-4):
        assert abs(mesh.spring_force(edge + eps) - mesh.spring_force(edge - eps)) < 1e-2
