"""Every form of each law agrees with the others: numpy, scalar, Exudyn symbolic, the reference engine's
regime matrices, finite differences of the potentials and forces."""
import numpy as np
import pytest

from exudyn_drive.drive import dofs
from exudyn_drive.drive.gear import (BACK_FLANK, CONTACT, GAP, mesh_correction, mesh_correction_affine,
                                     mesh_correction_potential, mesh_regime, mesh_spring_force, mesh_tangent)
from exudyn_drive.drive.ops import NUMPY, SCALAR
from exudyn_drive.reference.system import PiecewiseLinearSystem

K_G, U_G = 2.5e9, 3.0e-4  # the default data's mesh stiffness and backlash
# a grid across the three regimes, the boundaries 0 and -u_G themselves included
DELTA = np.concatenate([np.linspace(-3 * U_G, 2 * U_G, 401), [0.0, -U_G, -0.0]])


def _symbolic(law, *args):
    """Evaluate ``law`` built with Exudyn's symbolic operations at every delta of the grid."""
    exu = pytest.importorskip("exudyn")
    from exudyn_drive.multibody.loads import symbolic_ops

    d = exu.symbolic.Real("delta", 0.0)
    expr = law(d, *args, symbolic_ops())
    out = []
    for x in DELTA:
        d.SetValue(float(x))
        out.append(expr.Evaluate())
    return np.array(out)


@pytest.mark.parametrize("law, args", [(mesh_spring_force, (K_G, U_G)), (mesh_correction, (K_G, U_G)),
                                       (mesh_tangent, (K_G, U_G)), (mesh_correction_potential, (K_G, U_G)),
                                       (mesh_regime, (U_G,))])
def test_numpy_scalar_and_symbolic_forms_of_the_backlash_law_are_identical(law, args):
    vec = law(DELTA, *args, NUMPY)
    scalar = np.array([law(float(x), *args, SCALAR) for x in DELTA])
    np.testing.assert_array_equal(vec, scalar)
    np.testing.assert_array_equal(vec, _symbolic(law, *args))


def test_correction_is_spring_force_minus_the_linear_mesh():
    # eq. (28)-(29): F(delta) = k_G delta + Delta F(delta)
    F, dF = mesh_spring_force(DELTA, K_G, U_G), mesh_correction(DELTA, K_G, U_G)
    np.testing.assert_allclose(F - K_G * DELTA, dF, rtol=0, atol=1e-9 * K_G * U_G)


def test_regimes_at_the_boundaries_and_the_affine_pieces():
    assert mesh_regime(0.0, U_G, SCALAR) == CONTACT  # touching flanks transmit force
    assert mesh_regime(-U_G, U_G, SCALAR) == GAP and mesh_regime(-1.0000001 * U_G, U_G, SCALAR) == BACK_FLANK
    for r in (CONTACT, GAP, BACK_FLANK):
        a, b = mesh_correction_affine(r, K_G, U_G)
        sel = mesh_regime(DELTA, U_G) == r
        np.testing.assert_allclose(a * DELTA[sel] + b, mesh_correction(DELTA[sel], K_G, U_G), rtol=1e-15, atol=0)


def test_potential_and_tangent_are_the_derivatives_by_finite_differences():
    h = 1e-9 * U_G
    inner = DELTA[(np.abs(DELTA) > 10 * h) & (np.abs(DELTA + U_G) > 10 * h)]  # away from the kinks
    dU = (mesh_correction_potential(inner + h, K_G, U_G) - mesh_correction_potential(inner - h, K_G, U_G)) / (2 * h)
    np.testing.assert_allclose(dU, mesh_correction(inner, K_G, U_G), rtol=1e-6, atol=1e-6 * K_G * U_G)
    dF = (mesh_spring_force(inner + h, K_G, U_G) - mesh_spring_force(inner - h, K_G, U_G)) / (2 * h)
    np.testing.assert_allclose(dF, mesh_tangent(inner, K_G, U_G), rtol=1e-6, atol=1e-6 * K_G)
    # the potential is continuous at the kinks (it is an energy)
    for edge in (0.0, -U_G):
        assert abs(mesh_correction_potential(edge + h, K_G, U_G) - mesh_correction_potential(edge - h, K_G, U_G)) \
            < 1e-6 * K_G * U_G**2


def test_reference_engine_regime_matrices_apply_the_same_correction(model):
    """K_r y - f_r = K y - f_c + Delta F(c^T y) c in every regime (the piecewise-linear system of eq. 27)."""
    system = PiecewiseLinearSystem.from_model(model, "backlash")
    rng = np.random.default_rng(3)
    c = system.c / np.linalg.norm(system.c)
    for r, d in ((CONTACT, 1e-4), (GAP, -1e-4), (BACK_FLANK, -5e-4)):
        y = rng.normal(size=system.n) * 1e-5
        y += (d - system.c @ y) * c / (system.c @ c)  # place delta = c^T y in the regime
        assert system.regime_of(float(system.c @ y)) == r
        K_r, f_r = system.regime_matrices(r)
        lhs = K_r @ y - f_r
        rhs = system.K @ y - system.f_const + system.correction(system.c @ y) * system.c
        np.testing.assert_allclose(lhs, rhs, rtol=0, atol=1e-9 * np.abs(rhs).max())


def test_fault_torque_forms_are_identical(model):
    tq = model.torque
    t = np.linspace(0.0, 0.2, 257)
    vec = tq.fault_torque(t)
    np.testing.assert_array_equal(vec, tq(t))  # M(t) for t >= 0 is the fault torque
    scalar = np.array([tq.fault_torque(float(x), SCALAR) for x in t])
    np.testing.assert_allclose(scalar, vec, rtol=1e-14, atol=1e-12 * tq.M0)  # math vs numpy exp, sin
    exu = pytest.importorskip("exudyn")
    from exudyn_drive.multibody.loads import symbolic_ops

    ts = exu.symbolic.Real("t", 0.0)
    expr = tq.fault_torque(ts, symbolic_ops())
    sym = []
    for x in t:
        ts.SetValue(float(x))
        sym.append(expr.Evaluate())
    np.testing.assert_allclose(sym, vec, rtol=1e-14, atol=1e-12 * tq.M0)
    # eq. (33)-(34) with the continuous phase: M(0) = M(s0, v)
    assert tq(0.0) == pytest.approx(tq.M_steady, rel=1e-12)


def test_creep_forms_agree(model):
    """The wheel load N0 is out of every applied form; damping_at is -d f / d q' of the full law (central FD)."""
    law = model.law
    for ct in model.contacts:
        np.testing.assert_array_equal(ct.applied_static_load, ct.f0_bar * np.array([1, 0, 1, 1, 1, 1]))
        qd = np.array([1e-3, 2e-3, -3e-3, 4e-3, -1e-3, 2e-3])
        f = ct.applied_forces(qd, law)
        assert f[1] == 0.0 and ct.forces(qd, law)[1] == ct.N0
        J = np.zeros((6, 6))
        for j in range(6):
            e = np.zeros(6)
            e[j] = 1e-7
            J[:, j] = (ct.applied_forces(qd + e, law) - ct.applied_forces(qd - e, law)) / 2e-7
        np.testing.assert_allclose(ct.damping_at(qd, law), -J, rtol=1e-5, atol=1e-6 * np.abs(J).max())
        # at rest (s = s0) the full law's damping is eq. (24)'s B_bar
        np.testing.assert_allclose(ct.damping_at(np.zeros(6), law), ct.B_bar, rtol=1e-12)
    # the assembled static creep load of eq. (26) is the paper's f_0 without the two wheel loads
    wheel_loads = np.zeros_like(model.f0_paper)
    for ct in model.contacts:
        wheel_loads[dofs.index(f"v_{ct.node}")] = ct.N0
    np.testing.assert_array_equal(model.f0, model.f0_paper - wheel_loads)
