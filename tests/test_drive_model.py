"""The assembled drive: Tab. 1, eq. (4), (27), (37); the rigid-body mode and the static state."""
import numpy as np
import pytest
import scipy.linalg as sl

from exudyn_drive.drive import DriveModel, dofs


def test_coordinates_follow_table_1():
    names = dofs.coordinate_names()
    assert len(names) == 187 == len(set(names))
    assert dofs.block_sizes() == {"rotor": 108, "gearbox_wheel": 1, "stator": 6, "hollow_shaft": 30, "wheelset": 42}
    # Tab. 1 sequence (1-based): 109 phi_19, 110-115 stator, 116-145 H, 146-187 W
    assert names[108] == "phi_19" and names[109] == "u_20" and names[114] == "psi_20"
    assert names[115] == "u_21" and names[145] == "u_26" and names[186] == "psi_32"
    assert names[0] == "u_1" and names[107] == "psi_18"
    assert dofs.index("v_28") == 145 + 2 * 6 + 1


def test_mass_matrix_is_block_diagonal_eq_4_but_for_the_gearbox_wheel_coupling(model, params):
    """Eq. (4) blocks; the one entry outside them is I_G between phi_19 and phi_20 (data switch
    model.gearbox_wheel_coupling, on in the default data, off: exactly the paper's block-diagonal M)."""
    i19, i20 = dofs.index("phi_19"), dofs.index("phi_20")
    assert model.with_switches(gearbox_wheel_coupling=True) is model  # the default data have it on
    for coupled in (True, False):
        m = model.with_switches(gearbox_wheel_coupling=coupled)
        M = m.M.copy()
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        assert M[i19, i20] == (params.gearbox_wheel.I_G if coupled else 0.0)
        M[i19, i20] = M[i20, i19] = 0.0
        for a in dofs.BLOCKS:
            for b in dofs.BLOCKS:
                if a is not b:
                    assert not M[a.start:a.start + a.size, b.start:b.start + b.size].any()
    # total masses: stator 3000 kg, rotor = shaft steel + 5 x 100 packet + 2 x 25 rings + 25 pinion
    assert M[dofs.index("u_20"), dofs.index("u_20")] == 3000.0


def test_gearbox_wheel_kinetic_energy_is_that_of_a_wheel_turning_in_the_turning_gearbox(model, params):
    """Closed form: the wheel (polar inertia I_G) turns at phi_19' relative to the gearbox, which turns at
    phi_20' with the stator; the wheel's absolute spin is phi_19' + phi_20' (eq. 15), so the kinetic energy
    is I_G (phi_19' + phi_20')^2 / 2 plus the rest of the stator, (I_xx - I_G) phi_20'^2 / 2 (the data's
    stator inertia I_xx includes the wheel)."""
    I_G, I_xx = params.gearbox_wheel.I_G, params.stator.I_xx
    for a, b in ((1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (2.0, -0.5), (0.3, 1.7)):
        qd = np.zeros(dofs.N_DOF)
        qd[dofs.index("phi_19")], qd[dofs.index("phi_20")] = a, b
        T = 0.5 * qd @ model.M @ qd
        assert T == pytest.approx(0.5 * I_G * (a + b) ** 2 + 0.5 * (I_xx - I_G) * b ** 2, rel=1e-14)


def test_rotor_mass_is_shaft_steel_plus_packet_rings_and_pinion(model, params):
    r = params.rotor
    lengths = np.diff(r.node_x)
    steel = params.steel.density * np.pi / 4 * np.sum(lengths * np.array(r.element_outer_diameter) ** 2)
    expect = steel + 5 * r.packet_body_mass + 2 * r.ring_mass + r.pinion_mass
    iu = [dofs.index(f"v_{n}") for n in range(1, 19)]
    ones = np.ones(len(iu))
    assert ones @ model.M[np.ix_(iu, iu)] @ ones == pytest.approx(expect, rel=1e-12)


def test_stiffness_of_eq_27_is_symmetric_psd(model):
    K = model.K
    np.testing.assert_allclose(K, K.T, atol=1e-7 * np.abs(K).max())
    w = sl.eigh(K, model.M, eigvals_only=True)
    assert w.min() > -1e-6


def test_eq_37_has_exactly_one_rigid_mode_turning_rotor_and_wheelset_in_the_gear_ratio(model, params):
    w2, V = sl.eigh(model.K, model.M)
    f = np.sqrt(np.abs(w2)) / (2 * np.pi)
    assert np.sum(f < 1e-3) == 1 and f[1] > 1.0
    v = V[:, 0]
    ratio = v[dofs.index("phi_8")] / v[dofs.index("phi_29")]
    assert ratio == pytest.approx(params.gear.r_G / params.gear.r_P, rel=1e-6)  # 0.405 / 0.115
    # every rotor node turns alike, every axle node alike; no translation
    rot = [v[dofs.index(f"phi_{n}")] for n in range(1, 19)]
    np.testing.assert_allclose(rot, rot[0], rtol=1e-6)
    trans = [v[dofs.index(f"{c}_{n}")] for n in (1, 8, 16, 20, 23, 28) for c in "uvw"]
    assert np.abs(trans).max() < 1e-6 * abs(rot[0])
    assert abs(v @ model.M @ model.rigid_mode) == pytest.approx(1.0, rel=1e-6)


def test_static_loads_are_balanced_on_the_rigid_mode_and_the_static_state_solves_K_q_f(model):
    f = model.f_static
    assert abs(model.rigid_mode @ f) < 1e-9 * np.abs(f).max()
    q = model.static_state
    np.testing.assert_allclose(model.K @ q, f, atol=1e-6 * np.abs(f).max())
    assert abs(model.rigid_mode @ model.M @ q) < 1e-12


def test_damping_of_eq_27_contains_the_creep_blocks(model):
    B = model.B
    for c in model.contacts:
        s = dofs.node_start(c.node)
        np.testing.assert_allclose(model.B_ad[s:s + 6, s:s + 6], c.B_bar)
    sym = B - model.B_ad - model.G  # the dissipative part: symmetric, positive semi-definite
    np.testing.assert_allclose(sym, sym.T, atol=1e-9 * np.abs(sym).max())
    assert np.linalg.eigvalsh(sym).min() > -1e-9 * np.abs(sym).max()


def test_gyroscopic_matrix_is_the_spinning_parts_polar_inertia_times_their_spin(model, params):
    """G is skew (gyroscopic forces do no work) and carries, per spinning part, Omega I_p on its tilts:
    the rotor's packet bodies and pinion at Omega_R = v/r r_G/r_P, the wheels at v/r, the gearbox wheel's
    I_G at v/r on the stator's tilts (fe/rigid.py sign convention: G[theta, psi] = +I_p)."""
    G = model.G
    np.testing.assert_allclose(G, -G.T, atol=0)
    v, r = params.operating_point.speed, params.wheel_rail.r
    omega_W = v / r
    omega_R = omega_W * params.gear.r_G / params.gear.r_P
    assert omega_R == pytest.approx(313.04, rel=1e-4) and omega_W == pytest.approx(88.89, rel=1e-4)
    th, ps = dofs.index("theta_20"), dofs.index("psi_20")
    assert G[th, ps] == pytest.approx(params.gearbox_wheel.I_G * omega_W, rel=1e-12)  # nothing else on node 20
    # a ring (rigid, on its own node): I_polar Omega_R, nothing else on its tilts
    th, ps = dofs.index("theta_17"), dofs.index("psi_17")
    assert G[th, ps] == pytest.approx(params.rotor.ring_polar_inertia * omega_R, rel=1e-12)
    # a wheel node: the wheel's polar inertia plus the axle's distributed share, at omega_W
    th, ps = dofs.index("theta_28"), dofs.index("psi_28")
    assert params.wheelset.wheel_polar_inertia * omega_W < G[th, ps] < 1.05 * params.wheelset.wheel_polar_inertia * omega_W
    from dataclasses import replace

    off = DriveModel.build(replace(params, model=replace(params.model, gyroscopic=False)))
    assert not off.G.any()
    np.testing.assert_allclose(off.B, model.B - model.G, rtol=0, atol=1e-12 * np.abs(model.B).max())
