"""Creep: Polach's characteristic, its slope, Kalker coefficients and B_ad of eq. (24)."""
import numpy as np
import pytest

from exudyn_drive.drive.creep import CreepContact, adhesion_law


def _polach_by_hand(params, s, v):
    """Polach, Wear 258 (2005) 992-1000, eq. for F / Q written out here from the paper, not from the code:
    mu = mu_0 ((1 - A) e^(-B s v) + A), eps = (2/3) (3/8) (G / a) C11 pi a^2 b s / (Q mu),
    F / Q = (2 mu / pi) (k_A eps / (1 + (k_A eps)^2) + atan(k_S eps))."""
    ps, wr, Q = params.adhesion.active, params.wheel_rail, params.operating_point.N0
    mu = ps.mu_0 * ((1 - ps.A) * np.exp(-ps.B * s * v) + ps.A)
    eps = 2 / 3 * 3 / 8 * wr.G / wr.a * wr.C11 * np.pi * wr.a**2 * wr.b * s / (Q * mu)
    return 2 * mu / np.pi * (ps.k_A * eps / (1 + (ps.k_A * eps) ** 2) + np.arctan(ps.k_S * eps))


def test_polach_maximum_matches_the_formula_evaluated_on_a_dense_grid(params):
    """Reference: the formula by hand on 2e5 creepages (a grid search, no optimizer): dry data, max 0.34428 at
    s = 0.01410 at 200 km/h and 0.43506 at 0.03296 at 40 km/h (also an independent prototype's 0.344 / 0.0141 and
    0.435 / 0.033, docs/parameters.md)."""
    law = adhesion_law(params)
    grid = np.geomspace(1e-5, 0.5, 200_001)
    for v in (200 / 3.6, 40 / 3.6):
        mu_grid = _polach_by_hand(params, grid, v)
        k = int(np.argmax(mu_grid))
        s, mu = law.maximum(v)
        assert mu == pytest.approx(mu_grid[k], rel=1e-8)  # a flat maximum: mu to 1e-8, s to the grid's spacing
        assert s == pytest.approx(grid[k], rel=2e-4)
        np.testing.assert_allclose(law.mu(grid[::1000], v), mu_grid[::1000], rtol=1e-12)
    assert law.mu(0.005, 200 / 3.6) < law.maximum(200 / 3.6)[1]  # s0 = 0.005 on the rising branch


def test_polach_initial_slope_is_the_closed_form(params):
    # From Polach's formula at s -> 0: d mu/ds = (k_A + k_S) G a b C11 / (2 Q) (derived by hand).
    law, wr, ps = adhesion_law(params), params.wheel_rail, params.adhesion.dry
    expect = (ps.k_A + ps.k_S) * wr.G * wr.a * wr.b * wr.C11 / (2 * params.operating_point.N0)
    assert law.dmu_ds(1e-9, 55.0) == pytest.approx(expect, rel=1e-6)


@pytest.mark.parametrize("condition", ["dry", "wet"])
@pytest.mark.parametrize("s", [1e-4, 0.005, 0.0141, 0.05, 0.2])
def test_slope_is_the_derivative_of_mu(params, condition, s):
    from dataclasses import replace
    p = replace(params, adhesion=replace(params.adhesion, condition=condition))
    law = adhesion_law(p)
    for v in (40 / 3.6, 200 / 3.6):
        h = 1e-5 * s
        fd = (law.mu(s + h, v) - law.mu(s - h, v)) / (2 * h)
        assert law.dmu_ds(s, v) == pytest.approx(fd, rel=1e-6, abs=1e-6)


def test_kalker_coefficients_at_200_kmh(params):
    # computed independently from Kalker's coefficients (docs/parameters.md): at 200 km/h b22 = 2.80e5 N s/m, b23 = 897 N s, b33 = 2.28 N m s
    c = CreepContact.from_parameters(params, 28)
    assert c.b22 == pytest.approx(2.80e5, rel=0.005)
    assert c.b23 == pytest.approx(897, rel=0.005)
    assert c.b33 == pytest.approx(2.28, rel=0.01)


def test_B_ad_is_minus_the_velocity_jacobian_of_the_creep_law(params):
    """Eq. (24) against central differences of the nonlinear law (18)-(20) at rest."""
    c = CreepContact.from_parameters(params, 28)
    law = adhesion_law(params)
    h = 1e-7
    J = np.column_stack([(c.forces(h * e, law) - c.forces(-h * e, law)) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(-J, c.B_bar, rtol=1e-6, atol=1e-6 * np.abs(c.B_bar).max())
    np.testing.assert_allclose(c.forces(np.zeros(6), law), c.f0_bar, rtol=1e-12)
    np.testing.assert_allclose(c.forces(np.zeros(6)), c.f0_bar, rtol=1e-12)


def test_b11_has_the_sign_of_the_slope(params):
    # falling branch (s beyond the maximum at 0.0141 for 200 km/h): negative damping
    assert CreepContact.from_parameters(params, 28, s0=0.005).b11 > 0
    assert CreepContact.from_parameters(params, 28, s0=0.05).b11 < 0


def test_creep_force_on_the_wheel_is_the_rail_force_at_the_contact_point(params):
    # docs/model.md sect. 6: f = [-A, N, T, -T r, -M, -A r] is F at (0, -r, 0) plus the spin moment
    c = CreepContact.from_parameters(params, 28)
    f = c.forces(np.array([0.01, 0, 0.02, 0.3, 0.05, 0.1]))
    F = f[:3]
    moment = np.cross([0.0, -c.r, 0.0], F)
    np.testing.assert_allclose(f[3], moment[0])
    np.testing.assert_allclose(f[5], moment[2])
