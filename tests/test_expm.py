"""The exact propagator's matrix exponential against published bounds, closed forms and scipy."""

import numpy as np
import pytest
import scipy.linalg as sl

from exudyn_drive.reference.expm import TAYLOR_DEGREES, backward_error_theta, choose_degree, expm, products

# theta_m for u = 2^-53, as printed: m <= 30 from Higham and Al-Mohy, "Computing matrix functions", Acta Numerica 19
# (2010) 159, Table A.3; m >= 35 from Al-Mohy and Higham, SIAM J. Sci. Comput. 33 (2011) 488, Table 3.1
PUBLISHED_THETA = {9: 8.96e-2, 12: 3.00e-1, 16: 7.81e-1, 18: 1.09, 20: 1.44, 25: 2.43, 30: 3.54, 35: 4.7, 40: 6.0,
                   45: 7.2, 50: 8.5}


@pytest.mark.parametrize("m", sorted(PUBLISHED_THETA))
def test_backward_error_theta_reproduces_the_published_table(m):
    """To 0.2 % where three digits are printed (the rounding of the third digit; m = 16 is off by 0.09 %: 0.7803
    against 7.81e-1), to 1 % where two are. A bound for u = 2^-52 would be 1.2 % (m = 50) to 8 % (m = 9) larger."""
    assert backward_error_theta(m) == pytest.approx(PUBLISHED_THETA[m], rel=2e-3 if m < 35 else 1e-2)


def test_the_table_in_the_module_is_what_the_series_gives():
    for m, q, theta in TAYLOR_DEGREES:
        assert m % q == 0
        assert backward_error_theta(m) == pytest.approx(theta, rel=1e-12)


@pytest.mark.parametrize("norm, expected", [(0.1, (12, 3, 0)), (6.08, (42, 6, 0)), (8.0, (48, 6, 0)),
                                            (8.1, (36, 6, 1)), (100.0, (42, 6, 4))])
def test_the_fewest_squarings_come_first_then_the_fewest_products(norm, expected):
    m, q, s = choose_degree(norm)
    assert (m, q, s) == expected
    theta = dict((mm, th) for mm, _, th in TAYLOR_DEGREES)
    assert norm / 2.0**s <= theta[m]  # within the backward-error bound
    # no degree of the table does with fewer squarings, nor with as few squarings and fewer products
    for mm, qq, th in TAYLOR_DEGREES:
        ss = max(0, int(np.ceil(np.log2(norm / th)))) if norm > th else 0
        assert (ss, products(mm, qq)) >= (s, products(m, q))


def _damped_rotations(rng, n_blocks: int, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """X = T D T^-1 with D block diagonal (2x2 blocks [[s, w], [-w, s]] and one Jordan block [[l, 1], [0, l]]), and
    exp(X) = T exp(D) T^-1 in closed form: e^s [[cos w, sin w], [-sin w, cos w]], e^l [[1, 1], [0, 1]]."""
    n = 2 * n_blocks + 2
    D, E = np.zeros((n, n)), np.zeros((n, n))
    for b in range(n_blocks):
        s, w = -scale * rng.uniform(0.0, 0.5), scale * rng.uniform(0.2, 1.0)
        i = 2 * b
        D[i:i + 2, i:i + 2] = [[s, w], [-w, s]]
        E[i:i + 2, i:i + 2] = np.exp(s) * np.array([[np.cos(w), np.sin(w)], [-np.sin(w), np.cos(w)]])
    lam = -0.3 * scale
    D[-2:, -2:] = [[lam, 1.0], [0.0, lam]]
    E[-2:, -2:] = np.exp(lam) * np.array([[1.0, 1.0], [0.0, 1.0]])
    T = np.eye(n) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)  # condition number about 10
    Ti = np.linalg.inv(T)
    return T @ D @ Ti, T @ E @ Ti


@pytest.mark.parametrize("scale", [0.05, 1.0, 3.0, 6.0, 40.0])
def test_expm_of_damped_rotations_matches_the_closed_form(scale):
    """Up to |X|_1 = 8 without squaring, beyond it with (scale 40: |X|_1 about 60)."""
    X, E = _damped_rotations(np.random.default_rng(3), 20, scale)
    assert np.abs(expm(X) - E).max() <= 1e-13 * np.abs(E).max()


@pytest.mark.parametrize("case", ["-8 I", "cluster near -8", "Jordan block at -7", "-100 I"])
def test_a_norm_from_negative_eigenvalues_keeps_its_relative_accuracy(case):
    """A Taylor polynomial of a matrix whose norm comes from negative eigenvalues cancels: without the trace shift
    exp(-8 I) was 9e-11 off, a symmetric cluster near -8 4e-10, the Jordan block 5e-12 (found by a review). Closed
    forms: e^l I; Q diag(e^l) Q^T; e^l [[1, 1], [0, 1]]."""
    rng = np.random.default_rng(0)
    if case == "-8 I":
        X, E = -8.0 * np.eye(3), np.exp(-8.0) * np.eye(3)
    elif case == "-100 I":
        X, E = -100.0 * np.eye(3), np.exp(-100.0) * np.eye(3)
    elif case == "cluster near -8":
        Q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
        lam = -8.0 + rng.uniform(-0.2, 0.0, 6)
        X, E = Q @ np.diag(lam) @ Q.T, Q @ np.diag(np.exp(lam)) @ Q.T
    else:
        X, E = np.array([[-7.0, 1.0], [0.0, -7.0]]), np.exp(-7.0) * np.array([[1.0, 1.0], [0.0, 1.0]])
    assert np.abs(expm(X) - E).max() <= 1e-14 * np.abs(E).max()


def test_expm_agrees_with_scipy_on_the_drive_regime_matrices(model):
    """The full drive's regime matrices at the propagator's base level (|X|_1 = 6.1): no squaring, degree 42;
    scipy's Pade approximant (one squaring) agrees to 7e-15 of the largest entry (measured)."""
    from exudyn_drive.reference.exact import ExactPropagator
    from exudyn_drive.reference.run import build_system

    p = ExactPropagator(build_system(model, "backlash"), 1e-4)
    for A in p.A.values():
        X = A * (p.h / 2.0**p.base)
        assert choose_degree(float(np.abs(X).sum(axis=0).max()))[2] == 0
        E = sl.expm(X)
        assert np.abs(expm(X) - E).max() <= 2e-14 * np.abs(E).max()


def test_expm_refuses_a_matrix_that_is_not_finite():
    X = np.eye(3)
    X[1, 2] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        expm(X)


def _modal_like(rng, n):
    """A matrix with the regime matrices' zero pattern (`transition.ModalPattern`): [0, diag, 0] on top, a dense
    middle, the generator block and zero rows at the bottom."""
    N = 2 * n + 4
    X = np.zeros((N, N))
    X[:n, n:2 * n] = np.diag(rng.uniform(0.5, 2.0, n))
    X[n:2 * n] = rng.standard_normal((n, N))
    X[2 * n:, 2 * n:] = 0.3 * rng.standard_normal((4, 4))  # (zero rows below the generator in the drive's A)
    X[2 * n:2 * n + 2, 2 * n:2 * n + 2] = [[-0.1, 1.3], [-1.3, -0.1]]
    return X


def test_the_modal_patterns_product_is_the_full_product():
    """`ModalPattern.times` (the zero blocks skipped) against numpy's full product; `holds` refuses a matrix
    with an entry where the pattern has a zero."""
    from exudyn_drive.reference.transition import ModalPattern

    rng = np.random.default_rng(2)
    n = 7
    X, Y = _modal_like(rng, n), rng.standard_normal((2 * n + 4, 2 * n + 4))
    pattern = ModalPattern(n)
    out = np.empty_like(Y)
    pattern.times(Y, X, out)
    np.testing.assert_allclose(out, Y @ X, rtol=0, atol=1e-14 * np.abs(Y @ X).max())
    assert pattern.holds(X) and not pattern.holds(X[:-1, :-1]) and not ModalPattern(n + 1).holds(X)
    for i, j in [(0, 0), (2, n + 3), (1, 2 * n + 1), (2 * n + 3, 4), (2 * n, n + 1)]:
        broken = X.copy()
        broken[i, j] = 1e-30
        assert not pattern.holds(broken)


@pytest.mark.parametrize("shift", [False, True], ids=["as given", "trace-shifted"])
def test_expm_with_a_structured_product_equals_expm_and_scipy(shift):
    """expm(X, times_X) (the powers by the pattern's product; with the trace shift and with squarings) against
    scipy's expm."""
    from exudyn_drive.reference.transition import ModalPattern

    rng = np.random.default_rng(4)
    n = 9
    X = _modal_like(rng, n)
    if shift:  # a strongly damped middle block: the trace shift lowers the norm
        X[n:2 * n, n:2 * n] -= 30.0 * np.eye(n)
    for norm in (2.0, 6.0, 40.0):  # no squaring, none, three
        Xs = X * (norm / np.abs(X).sum(axis=0).max())
        pattern = ModalPattern(n)
        E = sl.expm(Xs)
        got = expm(Xs, lambda Y, out: pattern.times(Y, Xs, out))
        assert np.abs(got - E).max() <= 1e-13 * np.abs(E).max(), norm


@pytest.mark.parametrize("case", ["|X| 0.5", "|X| 6", "|X| 7.5", "|X| 40 (squarings)", "trace shift", "v^T u != 0"])
def test_the_exponential_of_a_rank_one_update_from_the_taylor_polynomial_matches_scipy(case):
    """exp(X + u v^T) from exp(X)'s Taylor polynomial and the rank-m correction (`expm_and_update`) against scipy's
    expm (Pade, an independent formula) and against `expm` of the sum; exp(X) bit for bit as `expm` gives it.
    Without and with squarings (|X|_1 = 40: three), with the trace shift (mu != 0: exp(X + u v^T) =
    e^mu exp(X + u v^T - mu I) with X's mu), and with v^T u != 0 (the two traces differ); u scaled so that the
    sum's norm stays within X's degree (the correction, not the fallback, which is asserted)."""
    from exudyn_drive.reference.expm import _plan, column_norm, expm_and_update
    from exudyn_drive.reference.transition import ModalPattern

    rng = np.random.default_rng(5)
    n = 9
    N = 2 * n + 4
    X = _modal_like(rng, n)
    if case == "trace shift":  # a strongly damped middle block: the shift lowers the norm
        X[n:2 * n, n:2 * n] -= 30.0 * np.eye(n)
    norm = {"|X| 0.5": 0.5, "|X| 6": 6.0, "|X| 7.5": 7.5, "|X| 40 (squarings)": 40.0, "trace shift": 6.0,
            "v^T u != 0": 3.0}[case]
    X *= norm / np.abs(X).sum(axis=0).max()
    u, v = np.zeros(N), np.zeros(N)
    u[n:2 * n], v[:n] = rng.standard_normal(n), rng.standard_normal(n)  # the mesh spring's places: v^T u = 0
    if case == "v^T u != 0":  # v near u's direction: v^T u about |u| |v|
        u = rng.standard_normal(N)
        v = u + 0.5 * rng.standard_normal(N)
    Y, _, shift, m, _, s = _plan(X)
    theta = dict((d, t) for d, _, t in TAYLOR_DEGREES)[m]
    u *= 0.5 * (theta * 2.0**s - column_norm(Y)) / column_norm(np.outer(u, v))
    assert column_norm(Y + np.outer(u, v)) / 2.0**s <= theta
    if case == "trace shift":
        assert shift != 0.0
    if case == "v^T u != 0":
        assert v @ u > 0.5 * np.linalg.norm(u) * np.linalg.norm(v)
    else:
        assert v @ u == 0.0
    pattern = ModalPattern(n)
    E, Eg = expm_and_update(X, u, v, lambda Z, out: pattern.times(Z, X, out))
    assert np.array_equal(E, expm(X, lambda Z, out: pattern.times(Z, X, out)))
    ref = sl.expm(X + np.outer(u, v))
    assert np.abs(Eg - ref).max() <= 1e-13 * np.abs(ref).max()
    direct = expm(X + np.outer(u, v))
    assert not np.array_equal(Eg, direct)  # (the correction, not the fallback)
    assert np.abs(Eg - direct).max() <= 1e-14 * np.abs(direct).max()


def test_the_taylor_update_is_the_difference_of_the_two_polynomials():
    """T_m(Y + u v^T) - T_m(Y) (`taylor_update`) against the two Taylor sums term by term, in exact rationals
    (small integer matrices: no rounding in the reference)."""
    from fractions import Fraction
    from math import factorial

    from exudyn_drive.reference.expm import taylor_update

    rng = np.random.default_rng(6)
    n, m = 4, 7
    Y = rng.integers(-2, 3, (n, n)).astype(float)
    u, v = rng.integers(-2, 3, n).astype(float), rng.integers(-2, 3, n).astype(float)

    def taylor_exact(A):
        A = [[Fraction(int(x)) for x in row] for row in A]
        power = [[Fraction(int(i == j)) for j in range(n)] for i in range(n)]
        total = [[Fraction(0)] * n for _ in range(n)]
        for k in range(m + 1):
            for i in range(n):
                for j in range(n):
                    total[i][j] += power[i][j] / factorial(k)
            power = [[sum(power[i][l] * A[l][j] for l in range(n)) for j in range(n)] for i in range(n)]
        return total

    P, Q = taylor_exact(Y + np.outer(u, v)), taylor_exact(Y)
    exact = np.array([[float(P[i][j] - Q[i][j]) for j in range(n)] for i in range(n)])
    got = taylor_update(Y, u, v, m)
    assert np.abs(got - exact).max() <= 1e-13 * np.abs(exact).max()


def test_a_rank_one_update_beyond_the_degrees_bound_falls_back_to_its_own_exponential():
    """Where |X + u v^T - mu I|_1 / 2^s exceeds theta_m of X's degree, the second matrix is expm of the sum itself."""
    from exudyn_drive.reference.expm import expm_and_update

    rng = np.random.default_rng(7)
    X = rng.standard_normal((12, 12))
    X *= 6.0 / np.abs(X).sum(axis=0).max()  # degree 42, theta 6.48, no squaring
    u, v = 3.0 * rng.standard_normal(12), rng.standard_normal(12)
    E, Eg = expm_and_update(X, u, v)
    assert np.array_equal(E, expm(X)) and np.array_equal(Eg, expm(X + np.outer(u, v)))
    assert np.abs(Eg - sl.expm(X + np.outer(u, v))).max() <= 1e-13 * np.abs(Eg).max()


def test_the_gap_flow_from_the_contacts_polynomial_equals_its_own_exponential(model):
    """The full drive's gap regime: its base-level matrix from the contact's Taylor polynomial (`base_matrices`)
    against expm of the gap's own matrix (degree 42 both) and scipy's, to 1e-14 and 2e-14 of the largest entry
    (measured 1.2e-15 and 5.5e-15; the gap's own expm is 6.7e-15 from scipy's); the contact's bit for bit as a `Flow`
    of it alone computes it."""
    from exudyn_drive.reference.exact import ExactPropagator
    from exudyn_drive.reference.run import build_system
    from exudyn_drive.reference.transition import Flow, base_matrices

    p = ExactPropagator(build_system(model, "backlash"), 1e-4)
    tau = p.h / 2.0**p.base
    E, Eg = base_matrices(p.A["stiff"], p.u, p.ell, tau, p.n)
    alone = Flow(p.A["stiff"], p.h, p.base, p.ell, p.u, p.e_b, p.leaf.K, p.n)
    assert np.array_equal(E, alone.matrix(p.base))
    own = expm(p.A["gap"] * tau)
    assert np.abs(Eg - own).max() <= 1e-14 * np.abs(own).max()
    ref = sl.expm(p.A["gap"] * tau)
    assert np.abs(Eg - ref).max() <= 2e-14 * np.abs(ref).max()
