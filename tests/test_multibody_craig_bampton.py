"""Craig-Bampton reduction: closed forms, exactness properties, convergence; the condensed Exudyn model."""
import contextlib
import importlib.util
import io

import numpy as np
import pytest
import scipy.linalg as sl

from exudyn_drive.analysis.modes import RIGID_TOL_HZ, damped_modes
from exudyn_drive.drive import dofs
from exudyn_drive.fe.beam import Material, Section
from exudyn_drive.fe.shaft import Shaft
from exudyn_drive.multibody.craig_bampton import cb_boundary_nodes
from exudyn_drive.multibody.system import build_exudyn
from exudyn_drive.multibody.craig_bampton import craig_bampton
from exudyn_drive.multibody.solve import run_exudyn
from exudyn_drive.reference.run import run_matrix

STEEL = Material(E=2.1e11, G=8.1e10, density=7850.0)


def _node_dofs(nodes, local_nodes):
    return np.concatenate([6 * local_nodes.index(n) + np.arange(6) for n in nodes])


@pytest.fixture(scope="module")
def rotor(params):
    """The rotor shaft FE (96 coordinates) with Rayleigh elements (the docstrings' measured numbers)."""
    from dataclasses import replace

    from exudyn_drive.drive.subsystems import rotor_shaft

    body = rotor_shaft(replace(params, model=replace(params.model, shear=False)))
    assert body.name == "rotor"
    return body, body.matrices


# ---------------- the numpy reduction ----------------

def test_fixed_interface_frequencies_match_the_discrete_closed_form():
    """Uniform shaft, both end nodes as boundary: the fixed-interface torsion and axial modes are the
    clamped-clamped modes of a chain of linear elements with consistent mass, whose frequencies are known
    exactly: omega_k^2 = 6 c^2 / h^2 (1 - cos t) / (2 + cos t), t = k pi / N (c^2 = G / rho, E / rho)."""
    N, L = 40, 1.0
    mm = Shaft.from_sections([Section(L / N, 0.1, STEEL) for _ in range(N)]).matrices()
    cb = craig_bampton(mm.M, mm.K, np.r_[np.arange(6), 6 * N + np.arange(6)], None)
    h = L / N
    for comp, c2 in ((3, STEEL.G / STEEL.density), (0, STEEL.E / STEEL.density)):
        rows = np.array([k % 6 == comp for k in cb.interior])
        share = (cb.Phi[rows] ** 2).sum(axis=0) / (cb.Phi ** 2).sum(axis=0)
        f = cb.all_frequencies_hz[share > 0.99][:5]
        t = np.arange(1, 6) * np.pi / N
        exact = np.sqrt(6 * c2 / h**2 * (1 - np.cos(t)) / (2 + np.cos(t))) / (2 * np.pi)
        np.testing.assert_allclose(f, exact, rtol=1e-9)
        # and the continuum clamped-clamped frequency k c / (2 L) to the FE's O(h^2) error
        np.testing.assert_allclose(f[0], np.sqrt(c2) / (2 * L), rtol=3e-4)


def test_structure_of_the_reduction(rotor):
    body, mats = rotor
    b = _node_dofs((3, 6, 7, 8, 9, 10, 14, 16), body.nodes)
    cb = craig_bampton(mats.M, mats.K, b, 10)
    nb = b.size
    np.testing.assert_array_equal(cb.T[b], np.hstack([np.eye(nb), np.zeros((nb, 10))]))  # boundary stays physical
    np.testing.assert_allclose(cb.M[nb:, nb:], np.eye(10), atol=1e-12)
    assert np.all(cb.K[:nb, nb:] == 0.0)
    np.testing.assert_allclose(np.diag(cb.K[nb:, nb:]), (2 * np.pi * cb.frequencies_hz) ** 2, rtol=1e-12)
    # K_r = T^T K T with its coupling block zero up to round-off before it was cleaned
    full = cb.T.T @ mats.K @ cb.T
    assert np.abs(full[:nb, nb:]).max() <= 1e-9 * np.abs(full).max()
    np.testing.assert_allclose(cb.projection @ cb.T, np.eye(cb.n_reduced), atol=1e-12)
    np.testing.assert_allclose(cb.reduce(body.beta * mats.K), body.beta * cb.K, rtol=0,
                               atol=1e-9 * body.beta * np.abs(cb.K).max())


def test_all_interior_modes_reproduce_the_full_eigenfrequencies(rotor):
    body, mats = rotor
    b = _node_dofs((3, 14), body.nodes)
    cb = craig_bampton(mats.M, mats.K, b, None)
    assert cb.n_reduced == mats.M.shape[0]
    w_full = sl.eigh(mats.K, mats.M, eigvals_only=True)
    w_red = sl.eigh(cb.K, cb.M, eigvals_only=True)
    # 6 rigid-body modes (free-free shaft) near zero in both; the elastic ones agree to round-off
    assert np.all(np.abs(w_full[:6]) < 1e-6 * w_full[6]) and np.all(np.abs(w_red[:6]) < 1e-6 * w_full[6])
    np.testing.assert_allclose(w_red[6:], w_full[6:], rtol=1e-10)


@pytest.mark.parametrize("n_fixed", [0, 5, 30])
def test_constraint_modes_reproduce_the_static_deflection_under_boundary_loads(rotor, n_fixed):
    """Guyan property: loads on boundary coordinates only -> the reduced static solution is the full one."""
    body, mats = rotor
    bnodes = (3, 6, 10, 14, 16)
    b = _node_dofs(bnodes, body.nodes)
    support = np.zeros(mats.K.shape[0])
    support[b] = np.tile([2e8, 5e8, 5e8, 1e6, 1e6, 1e6], len(bnodes))  # springs to ground on the boundary
    Ks = mats.K + np.diag(support)
    f = np.zeros(Ks.shape[0])
    f[b] = np.random.default_rng(1).normal(size=b.size) * np.tile([1e4, 1e4, 1e4, 1e3, 1e3, 1e3], len(bnodes))
    x = np.linalg.solve(Ks, f)
    cb = craig_bampton(mats.M, mats.K, b, n_fixed)
    Kr = cb.K + cb.T.T @ np.diag(support) @ cb.T  # the supports act on boundary coordinates only
    y = np.linalg.solve(Kr, cb.T.T @ f)
    np.testing.assert_allclose(cb.expand(y), x, rtol=0, atol=1e-10 * np.abs(x).max())
    assert np.all(np.abs(y[cb.n_boundary:]) <= 1e-12 * np.abs(x).max())  # no modal participation
    np.testing.assert_allclose(cb.project(x), y, rtol=0, atol=1e-9 * np.abs(y).max())


def test_lowest_frequencies_converge_from_above_with_the_fixed_interface_modes(rotor):
    """Rotor FE on its two bearings (springs at nodes 3 and 14) with only the bearing nodes physical:
    Rayleigh-Ritz upper bounds, falling monotonically with n_fixed (measured worst of the lowest 8:
    0.72, 0.65, 0.28, 0.061, 1.1e-3, 2.2e-5 for 0, 2, 4, 8, 16, 32 modes)."""
    body, mats = rotor
    b = _node_dofs((3, 14), body.nodes)
    support = np.zeros(mats.K.shape[0])
    support[b] = np.tile([1e8, 3e8, 3e8, 0.0, 0.0, 0.0], 2)
    Ks = mats.K + np.diag(support)
    w_full = sl.eigh(Ks, mats.M, eigvals_only=True)
    elastic = w_full > 1e-6 * w_full.max()
    f_full = np.sqrt(w_full[elastic][:8])
    errors = []
    for n in (0, 2, 4, 8, 16, 32):
        cb = craig_bampton(mats.M, mats.K, b, n)
        w = sl.eigh(cb.K + cb.T.T @ np.diag(support) @ cb.T, cb.M, eigvals_only=True)
        f = np.sqrt(w[w > 1e-6 * w_full.max()][:8])
        e = f / f_full - 1
        assert np.all(e > -1e-10)  # upper bounds
        errors.append(e)
    errors = np.array(errors)
    assert np.all(np.diff(errors, axis=0) <= 1e-10)  # monotone in n_fixed, mode by mode
    assert errors[0].max() > 0.1  # Guyan alone with two boundary nodes is far off ...
    assert errors[4].max() < 3e-3 and errors[5].max() < 1e-4  # ... 16 and 32 fixed-interface modes are not


def test_bad_reduction_inputs_are_refused(rotor):
    body, mats = rotor
    with pytest.raises(ValueError, match="boundary"):
        craig_bampton(mats.M, mats.K, [0, 0, 1], 2)
    with pytest.raises(ValueError, match="n_fixed"):
        craig_bampton(mats.M, mats.K, _node_dofs((3, 14), body.nodes), 85)
    with pytest.raises(ValueError, match="rigid-body"):
        craig_bampton(mats.M, mats.K, [0, 1, 2], 2)  # one node's translations cannot hold the shaft


# ---------------- the condensed Exudyn model ----------------

needs_exudyn = pytest.mark.skipif(importlib.util.find_spec("exudyn") is None, reason="exudyn not installed")
TOL_EIG_CB8 = 1e-6  # lowest 10 damped eigenvalues with 8 fixed-interface modes per body (measured 3.9e-8)



@pytest.fixture(scope="module")
def cb_drive(model):
    return build_exudyn(model, mesh="linear", bodies="craig_bampton", cb_modes=8)


def _eigenvalues(drive):
    with contextlib.redirect_stdout(io.StringIO()):
        lam = np.asarray(drive.mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)[0],
                         dtype=complex)
    lam = lam[lam.imag >= -1e-9 * np.maximum(1.0, np.abs(lam))]
    return lam[np.abs(lam) > 2 * np.pi * RIGID_TOL_HZ]


def test_boundary_nodes_are_the_coupling_and_load_nodes(model):  # numpy only
    assert cb_boundary_nodes(model) == {"rotor": (3, 6, 7, 8, 9, 10, 14, 16), "hollow_shaft": (21, 25),
                                        "wheelset": (27, 28, 30, 31)}


@needs_exudyn
def test_condensed_model_inventory_and_coordinate_maps(model, cb_drive):
    d = cb_drive
    inv = d.inventory
    assert inv["NodeRigidBodyRxyz"] == 31 - 14  # interior nodes 1, 2, 4, 5, 11, 12, 13, 15, 22-24, 26, 29, 32 gone
    assert inv["NodeGenericODE2"] == 1 + 3  # phi_19 and one modal node per body
    assert d.n_ode2 == 187 - 84 + 3 * 8
    assert all(d.item_roles[b] == "ObjectGenericODE2" for b in ("rotor", "hollow_shaft", "wheelset"))
    assert d.R.shape == (dofs.N_DOF, d.n_ode2)
    np.testing.assert_allclose(d.P @ d.R, np.eye(d.n_ode2), atol=1e-12)
    for name, info in d.cb_info.items():
        assert info["n_fixed"] == 8 and info["start_residual_rel"] < 1e-12  # static state in the reduced space
    # the start state of the Exudyn model is model.static_state, interior nodes included
    import exudyn

    q0 = np.asarray(d.mbs.systemData.GetODE2Coordinates(exudyn.ConfigurationType.Initial))
    np.testing.assert_allclose(d.to_paper(q0), model.static_state, rtol=0,
                               atol=1e-12 * np.abs(model.static_state).max())


@needs_exudyn
def test_condensed_linearization_is_the_galerkin_projection_of_the_matrix_model(model, cb_drive):
    with contextlib.redirect_stdout(io.StringIO()):
        lin = [np.asarray(A) for A in cb_drive.mbs.ComputeLinearizedSystem()]
    for A, name in zip(lin, ("M", "K", "B")):
        ref = cb_drive.matrix_to_exudyn(getattr(model, name))
        assert np.abs(A - ref).max() <= 1e-12 * np.abs(ref).max()


@needs_exudyn
def test_condensed_model_reproduces_the_lowest_damped_eigenvalues(model, cb_drive):
    from scipy.optimize import linear_sum_assignment

    lam_m = np.array([m.eigenvalue for m in damped_modes(model)])
    lam_m = lam_m[np.abs(lam_m) > 2 * np.pi * RIGID_TOL_HZ]
    a = lam_m[np.argsort(np.abs(lam_m))][:10]
    b = _eigenvalues(cb_drive)
    cost = np.abs(a[:, None] - b[None, :]) / np.abs(a)[:, None]
    r, c = linear_sum_assignment(cost)
    assert cost[r, c].max() < TOL_EIG_CB8
    # Guyan alone (no modal node) is clearly worse: the fixed-interface modes matter
    g = _eigenvalues(build_exudyn(model, mesh="linear", bodies="craig_bampton", cb_modes=0))
    cost0 = np.abs(a[:, None] - g[None, :]) / np.abs(a)[:, None]
    assert cost0[linear_sum_assignment(cost0)].max() > 10 * cost[r, c].max()


@needs_exudyn
def test_condensed_backlash_run_finds_the_first_opening_and_returns_paper_coordinates(model):
    T, h = 0.006, 1e-5
    ref = run_matrix(model, "backlash", "exact", t_end=T, output_step=1e-4)
    t_ref = ref.event_summary()["first_mesh_opening_s"]
    r = run_exudyn(model, mesh="backlash", t_end=T, h=h, bodies="craig_bampton", cb_modes=8)
    full = run_exudyn(model, mesh="backlash", t_end=T, h=h)
    assert r.complete, r.message
    assert r.q.shape == (dofs.N_DOF, ref.t.size) and r.qd.shape == r.q.shape
    assert abs(r.info["first_mesh_opening_step_s"] - t_ref) < h  # within one step (measured 0.001 h)
    assert r.info["n_ode2"] == 188 - 84 + 24 and r.info["bodies"] == "craig_bampton"
    for name in ("gear_mesh_force", "silent_block_B_dynamic_force", "ring_17_packet_dynamic_torsion", "bearing_B2_dynamic_radial_force"):
        a, f = r.signal(name).values, full.signal(name).values
        assert abs(np.abs(a).max() - np.abs(f).max()) < 5e-3 * np.abs(f).max()
    # an interior node, rebuilt by T: bending of rotor node 12 against the full model
    i = dofs.index("v_12")
    assert np.abs(r.q[i] - full.q[i]).max() < 1e-2 * np.abs(full.q[i] - full.q[i, 0]).max() + 1e-12


@needs_exudyn
def test_bad_condensation_options_are_refused(model):
    with pytest.raises(ValueError, match="bodies"):
        build_exudyn(model, bodies="modal")  # not a body model (full, craig_bampton, ffrf)
    with pytest.raises(ValueError, match="hollow_shaft"):
        build_exudyn(model, bodies="craig_bampton", cb_modes=20)  # the hollow shaft has 18 interior coordinates
