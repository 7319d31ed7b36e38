"""The Exudyn multibody model: inventory, linearization, eigenvalues, short runs against the exact propagator."""
import contextlib
import io

import numpy as np
import pytest

pytest.importorskip("exudyn")

from exudyn_drive.analysis.modes import damped_modes  # noqa: E402
from exudyn_drive.drive import dofs  # noqa: E402
from exudyn_drive.multibody.coordinates import paper_to_global  # noqa: E402
from exudyn_drive.multibody.system import build_exudyn  # noqa: E402
from exudyn_drive.multibody.solve import run_exudyn, static_residual  # noqa: E402
from exudyn_drive.crosscheck.validate import linearization_checks  # noqa: E402
from exudyn_drive.reference.run import run_matrix  # noqa: E402

PAPER_SIGNALS = ("gear_mesh_force", "silent_block_B_dynamic_force", "ring_17_packet_dynamic_torsion", "bearing_B2_dynamic_radial_force")



@pytest.fixture(scope="module")
def linear_drive(model):
    return build_exudyn(model, mesh="linear")


@pytest.fixture(scope="module")
def linearized(linear_drive):
    with contextlib.redirect_stdout(io.StringIO()):
        return tuple(np.asarray(A) for A in linear_drive.mbs.ComputeLinearizedSystem())


def test_inventory_has_bodies_connectors_and_loads(model):
    d = build_exudyn(model, mesh="backlash", mesh_law="symbolic")
    inv = d.inventory
    roles = d.item_roles
    for body in ("rotor", "hollow_shaft", "wheelset"):
        assert roles[body] == "ObjectGenericODE2"
    assert inv["NodeRigidBodyRxyz"] == 31 and inv["NodeGenericODE2"] == 2  # phi_19 and the mesh coordinate
    assert inv["ObjectConnectorCartesianSpringDamper"] == 2  # journals
    assert inv["ObjectConnectorCoordinateSpringDamper"] == 3  # track x 2, mesh law
    assert inv["ObjectConnectorCoordinateVector"] == 1  # z = c_G^T q
    assert inv["LoadCoordinate"] == 6  # torque on phi_6..phi_10 and phi_20
    assert all(c.name in roles for c in model.couplings)
    assert roles["gear_mesh"] == "ObjectGenericODE2" and "creep_28" in roles and "creep_30" in roles
    assert d.n_ode2 == 188


def test_rigid_variant_inventory(model):
    d = build_exudyn(model, mesh="linear", stator="rigid", rings="rigid")
    inv, roles = d.inventory, d.item_roles
    assert inv["ObjectRigidBody"] == 3
    assert roles["stator"] == roles["ring_17"] == "ObjectRigidBody"
    assert roles["bearing_B1"] == roles["bearing_B2"] == "ObjectConnectorRigidBodySpringDamper"
    assert roles["silent_block_B"] == "ObjectConnectorCartesianSpringDamper"


def test_coordinate_map_is_signed_permutation(linear_drive):
    P = linear_drive.P
    assert P.shape == (dofs.N_DOF, dofs.N_DOF)
    assert np.array_equal(np.abs(P) @ np.ones(dofs.N_DOF), np.ones(dofs.N_DOF))
    np.testing.assert_array_equal(np.diag(P), paper_to_global(linear_drive.model.geometry))
    q = np.random.default_rng(0).normal(size=dofs.N_DOF)
    np.testing.assert_array_equal(linear_drive.to_paper(linear_drive.to_exudyn(q)), q)


@pytest.mark.parametrize("k, name", [(0, "M"), (1, "K"), (2, "B")])
def test_linearized_matrices_equal_matrix_model(model, linear_drive, linearized, k, name):
    ref = linear_drive.matrix_to_exudyn(getattr(model, name))
    assert np.abs(linearized[k] - ref).max() <= 1e-12 * np.abs(ref).max()


def test_python_backlash_mesh_and_nonlinear_creep_linearize_to_the_same(model):
    d = build_exudyn(model, mesh="backlash", mesh_law="python", creep="nonlinear")
    with contextlib.redirect_stdout(io.StringIO()):
        M, K, D = (np.asarray(A) for A in d.mbs.ComputeLinearizedSystem())
    for A, R in ((M, model.M), (K, model.K), (D, model.B)):
        Rm = d.matrix_to_exudyn(R)
        assert np.abs(A - Rm).max() <= 1e-9 * np.abs(Rm).max()


def test_damped_eigenvalues_agree(model):
    checks, info = linearization_checks(model)
    by_q = {c["quantity"].split(" (")[0].split(":")[0]: c for c in checks}
    eig = next(c for c in checks if c["quantity"].startswith("damped eigenvalues"))
    assert eig["pass"] and eig["max_rel_diff"] < 1e-8 and eig["matched"] == eig["of"]
    assert next(c for c in checks if c["quantity"].startswith("rigid-body mode"))["pass"]
    assert len(by_q) >= 3
    lo = info["lowest_oscillatory_hz"]
    assert abs(lo["exudyn"][1] - lo["matrix"][1]) < 1e-8 * lo["matrix"][1]
    assert len(damped_modes(model)) == info["n_matched"] + 1  # + the rigid-body mode


def test_static_state_is_an_equilibrium_of_the_exudyn_model(model, linear_drive):
    with contextlib.redirect_stdout(io.StringIO()):
        assert static_residual(linear_drive) < 1e-9


def test_short_linear_run_agrees_with_exact_propagator(model):
    T = 0.01
    ref = run_matrix(model, "linear", "exact", t_end=T, output_step=1e-4)
    r1 = run_exudyn(model, mesh="linear", t_end=T, h=1e-5)
    r2 = run_exudyn(model, mesh="linear", t_end=T, h=5e-6)
    assert r1.complete and r1.engine == "exudyn" and r1.q.shape == (dofs.N_DOF, ref.t.size)
    np.testing.assert_allclose(r1.t, ref.t, atol=1e-12)
    for name in PAPER_SIGNALS:
        a, b, r = r1.signal(name).values, r2.signal(name).values, ref.signal(name).values
        peak = np.abs(r).max()
        e1, e2 = np.abs(a - r).max() / peak, np.abs(b - r).max() / peak
        assert e1 < 5e-4  # generalized-alpha, O(h^2)
        assert 3.0 < e1 / e2 < 5.0  # second-order convergence: the difference is the integrator's
        assert np.abs((4 * b - a) / 3 - r).max() / peak < 1e-5  # Richardson: the models agree


def test_short_backlash_run_finds_first_opening_within_one_step(model):
    T = 0.006
    ref = run_matrix(model, "backlash", "exact", t_end=T, output_step=1e-4)
    t_ref = ref.event_summary()["first_mesh_opening_s"]
    assert t_ref is not None
    for law in ("symbolic", "python"):
        r = run_exudyn(model, mesh="backlash", t_end=T, h=1e-5, mesh_law=law)
        assert r.complete, r.message
        assert abs(r.info["first_mesh_opening_step_s"] - t_ref) < 1e-5
        s = r.summary()
        assert s["engine"] == "exudyn" and s["first_mesh_opening_s"] is not None


def test_symbolic_and_python_mesh_laws_agree(model):
    a = run_exudyn(model, mesh="backlash", t_end=0.006, mesh_law="symbolic")
    b = run_exudyn(model, mesh="backlash", t_end=0.006, mesh_law="python")
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-9 * np.abs(b.q).max())


def test_bad_options_are_refused(model):
    with pytest.raises(ValueError, match="mesh"):
        build_exudyn(model, mesh="gear")
    with pytest.raises(ValueError, match="creep"):
        build_exudyn(model, creep="wet")
    with pytest.raises(ValueError, match="t_end"):
        run_exudyn(model, t_end=-1.0)


def test_validate_command_passes_on_the_falling_branch_and_writes_its_report(tmp_path, capsys):
    """`exudyn-drive validate` at s0 = 0.02 (past the adhesion maximum at 0.0141, b11 < 0), short horizon."""
    import json

    from exudyn_drive.cli import main

    out = tmp_path / "val"
    assert main(["validate", "--s0", "0.02", "--t-end", "0.02", "--out", str(out)]) == 0
    assert "falling branch" in capsys.readouterr().err
    rep = json.loads((out / "report.json").read_text())
    assert rep["passed"] and all(c["pass"] for c in rep["checks"] if c["gates"])
    assert {"quantity", "max_rel_diff", "tolerance", "pass"} <= set(rep["checks"][0])
    assert rep["inventory"]["ObjectGenericODE2"] >= 3 and any("Load" in k for k in rep["inventory"])
    assert (out / "report.md").exists() and list((out / "figures").glob("*.png"))


def test_energy_balance_holds_with_the_nonlinear_creep_law(model):
    """The creep forces enter the input work as they act (full mu(s, v)), not as their linearization."""
    from exudyn_drive.multibody.solve import run_exudyn

    for creep in ("linear", "nonlinear"):
        r = run_exudyn(model, mesh="linear", t_end=0.02, creep=creep)
        assert r.summary()["creep"] == creep
        assert r.diagnostics()["energy_balance_residual"] < 1e-4, creep
