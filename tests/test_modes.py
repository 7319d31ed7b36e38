"""Modal analysis: undamped (37), damped (27), labels; checked against an independent state-space solve."""
import numpy as np
import scipy.linalg as sl

from exudyn_drive.analysis.modes import damped_modes, label, lowest_oscillatory, modes_report, undamped_modes
from exudyn_drive.drive import dofs


def test_undamped_modes_are_m_orthonormal_with_one_rigid_mode(model):
    und = undamped_modes(model)
    assert und.n_rigid == 1 and len(und.frequencies_hz) == 187
    V = und.shapes
    np.testing.assert_allclose(V.T @ model.M @ V, np.eye(187), atol=1e-8)
    assert und.labels[0].startswith("rigid")


def test_damped_eigenvalues_agree_with_a_generalized_eigensolve(model):
    # independent route: the pencil (A, E) of the first-order form, without inverting M
    n = 187
    Z, I = np.zeros((n, n)), np.eye(n)
    lam = sl.eig(np.block([[Z, I], [-model.K, -model.B]]), np.block([[I, Z], [Z, model.M]]), right=False)
    lam = lam[lam.imag > 1e-9 * np.abs(lam)]  # oscillatory pairs (a real one may carry round-off in Im)
    # complex pairs, the nearly critically damped ones included (`oscillatory` also asks zeta < 0.999)
    ours = np.array([m.eigenvalue for m in damped_modes(model) if m.eigenvalue.imag > 1e-9 * abs(m.eigenvalue)])
    assert len(ours) == len(lam)  # the same number of complex pairs: none missed, none extra
    for l in lam[np.argsort(np.abs(lam))][:40]:  # and the reverse direction
        assert np.min(np.abs(ours - l)) < 3e-6 * abs(l)
    for l in ours[:40]:
        # the pencil route is itself only good to about 1e-6 here: eigenvalues span 1 to 3e6 1/s
        assert np.min(np.abs(lam - l)) < 3e-6 * abs(l)


def test_damped_eigenpairs_have_a_tiny_backward_error(model):
    """Residual of the quadratic eigenproblem, independent of how it was solved."""
    from exudyn_drive.analysis.modes import damped_shapes
    M, B, K = model.M, model.B, model.K
    nM, nB, nK = (np.linalg.norm(X, 2) for X in (M, B, K))
    for lam, v in damped_shapes(M, B, K):
        if abs(lam) < 1e-6:
            continue
        q = v / lam
        r = (lam**2 * M + lam * B + K) @ q
        eta = np.linalg.norm(r) / ((abs(lam) ** 2 * nM + abs(lam) * nB + nK) * np.linalg.norm(q))
        assert eta < 1e-12, lam


def test_default_drive_is_stable_and_its_lowest_mode_is_rotor_torsion_with_stator(model):
    low = lowest_oscillatory(damped_modes(model))
    assert low.eigenvalue.real < 0
    assert 3.0 < low.im_hz < 12.0  # an independent prototype with the same data: 7.5 Hz, 12-30 % (docs/parameters.md)
    assert 0.05 < low.zeta < 0.35
    assert low.label.startswith("rotor torsion")
    # "with stator": the stator (with gearbox) carries a fifth or more of the mode's kinetic energy
    from exudyn_drive.analysis.modes import damped_shapes, energy_shares
    lam, v = min(damped_shapes(model.M, model.B, model.K), key=lambda lv: abs(lv[0] - low.eigenvalue))
    assert abs(lam - low.eigenvalue) < 1e-9 * abs(lam)
    shares = energy_shares(model.M, v)
    assert shares[("rotor", "torsion")] == max(shares.values())
    assert sum(e for (block, _), e in shares.items() if block == "stator") > 0.2


def test_labels_name_the_dominant_subsystem_and_motion(model):
    M = np.eye(187)
    shape = np.zeros(187)
    shape[dofs.index("phi_20")] = 1.0
    assert label(M, shape) == "stator torsion"
    shape = np.zeros(187)
    for n in range(1, 17):
        shape[dofs.index(f"v_{n}")] = np.sin(np.pi * n / 17)
    assert label(M, shape) == "rotor bending y"
    shape = np.zeros(187)
    shape[dofs.index("phi_8")] = 1.0
    shape[dofs.index("phi_29")] = 1.0
    assert label(M, shape) == "drive-chain torsion"


def test_modes_report_has_the_cli_keys(model):
    rep = modes_report(model)
    assert rep["n_dof"] == 187 and rep["rigid_body_modes"] == 1
    assert rep["blocks"] == {"rotor": 108, "gearbox_wheel": 1, "stator": 6, "hollow_shaft": 30, "wheelset": 42}
    assert set(rep["lowest_oscillatory"]) >= {"re_hz", "im_hz", "label"}
    assert all(set(d) == {"re_hz", "im_hz", "zeta", "label"} for d in rep["damped"])
    assert len(rep["undamped_hz"]) == 187
