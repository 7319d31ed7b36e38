"""The Timoshenko shaft element against a second formulation and a closed form of our own.

References that do not come from the element code:
* the element matrices integrated numerically from shape functions that solve the static
  Timoshenko equations on the element (built here from scratch, Gauss quadrature);
* Cowper's shear coefficients at their published limits (solid circle, thin-walled tube);
* the exact whirl speeds of a pinned-pinned uniform Timoshenko shaft, at rest and spinning
  (frequency equation derived in docs/rotordynamics.md, sect. 3), with the convergence order.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from exudyn_drive.errors import DriveInputError
from exudyn_drive.fe import (Material, Section, Shaft, beam_gyroscopic_matrix, beam_matrices, pinned,
                             rayleigh_beam_matrices, timoshenko_beam_matrices)

STEEL = Material(E=210e9, G=80e9, density=7850.0)
XY = [1, 5, 7, 11]        # v_i, psi_i, v_j, psi_j in the element's 12 coordinates
XZ = [2, 4, 8, 10]        # w_i, theta_i, w_j, theta_j
FLIP = np.diag([1.0, -1.0, 1.0, -1.0])


def _cowper(nu: float, m: float) -> float:
    """Cowper (1966), hollow circle, m = inner/outer diameter (typed in again, not imported)."""
    return 6 * (1 + nu) * (1 + m * m) ** 2 / ((7 + 6 * nu) * (1 + m * m) ** 2 + (20 + 12 * nu) * m * m)


def _quadrature_element(L: float, EI: float, kGA: float, rhoA: float, rhoI: float):
    """(K, M, rotary part of M) of the x-y plane from the static Timoshenko solution: kGA (v'' - psi') = 0 and
    EI psi'' + kGA (v' - psi) = 0 give v cubic, psi = v' + 6 c3 EI / kGA (c3: the cubic coefficient);
    M = int rhoA Nv Nv^T + rhoI Npsi Npsi^T, K = int EI Npsi' Npsi'^T + kGA (Nv' - Npsi)(...)^T."""
    s = 6.0 * EI / kGA

    def basis(x: float):
        v = np.array([1.0, x, x * x, x**3])
        dv = np.array([0.0, 1.0, 2 * x, 3 * x * x])
        psi = dv + np.array([0.0, 0.0, 0.0, s])
        dpsi = np.array([0.0, 0.0, 2.0, 6 * x])
        return v, dv, psi, dpsi

    v0, _, p0, _ = basis(0.0)
    v1, _, p1, _ = basis(L)
    C = np.linalg.inv(np.array([v0, p0, v1, p1]))    # polynomial coefficients of the 4 shape functions
    xg, wg = np.polynomial.legendre.leggauss(6)
    K, Mt, Mr = (np.zeros((4, 4)) for _ in range(3))
    for xi, wi in zip(xg, wg):
        x, w = 0.5 * L * (xi + 1.0), 0.5 * L * wi
        v, dv, psi, dpsi = (b @ C for b in basis(x))
        gamma = dv - psi
        K += w * (EI * np.outer(dpsi, dpsi) + kGA * np.outer(gamma, gamma))
        Mt += w * rhoA * np.outer(v, v)
        Mr += w * rhoI * np.outer(psi, psi)
    return K, Mt + Mr, Mr


@pytest.mark.parametrize("length,inner", [(0.05, 0.0), (0.2, 0.06), (0.02, 0.09)])
def test_element_matches_integrated_static_shape_functions(length: float, inner: float) -> None:
    sec = Section(length, 0.1, STEEL, inner_diameter=inner, shear=True)
    A = math.pi * (0.1**2 - inner**2) / 4
    I = math.pi * (0.1**4 - inner**4) / 64
    kappa = _cowper(STEEL.E / (2 * STEEL.G) - 1, inner / 0.1)
    K4, M4, R4 = _quadrature_element(length, STEEL.E * I, kappa * STEEL.G * A, STEEL.density * A,
                                     STEEL.density * I)
    M, K = beam_matrices(sec)
    G = beam_gyroscopic_matrix(sec)
    np.testing.assert_allclose(K[np.ix_(XY, XY)], K4, rtol=1e-11, atol=1e-11 * abs(K4).max())
    np.testing.assert_allclose(M[np.ix_(XY, XY)], M4, rtol=1e-11, atol=1e-11 * abs(M4).max())
    np.testing.assert_allclose(K[np.ix_(XZ, XZ)], FLIP @ K4 @ FLIP, rtol=1e-11, atol=1e-11 * abs(K4).max())
    np.testing.assert_allclose(M[np.ix_(XZ, XZ)], FLIP @ M4 @ FLIP, rtol=1e-11, atol=1e-11 * abs(M4).max())
    # spinning slices: G couples the planes with 2 rho I int Npsi Npsi^T (J = 2 I), skew
    np.testing.assert_allclose(G[np.ix_(XY, XZ)], 2 * R4 @ FLIP, rtol=1e-11, atol=1e-11 * abs(R4).max())
    np.testing.assert_allclose(G, -G.T, atol=0)
    # axial and torsion rows as the Rayleigh element's
    Mr, Kr = rayleigh_beam_matrices(sec)
    for idx in ([0, 6], [3, 9]):
        np.testing.assert_array_equal(M[np.ix_(idx, idx)], Mr[np.ix_(idx, idx)])
        np.testing.assert_array_equal(K[np.ix_(idx, idx)], Kr[np.ix_(idx, idx)])


def test_small_shear_parameter_tends_to_the_rayleigh_element() -> None:
    # a long, thin element has Phi ~ 5e-5: the Timoshenko matrices differ from the Rayleigh ones by O(Phi)
    sec = Section(10.0, 0.05, STEEL, shear=True)
    phi = sec.shear_parameter
    assert 1e-5 < phi < 1e-4
    Mr, Kr = rayleigh_beam_matrices(sec)
    Mt, Kt = timoshenko_beam_matrices(sec)
    for t, r in ((Kt, Kr), (Mt, Mr)):
        t, r = t[np.ix_(XY, XY)], r[np.ix_(XY, XY)]
        diff = abs(t - r).max() / abs(r).max()
        assert 0.1 * phi < diff < 3 * phi


def test_rigid_motions_strain_free() -> None:
    sec = Section(0.07, 0.12, STEEL, inner_diameter=0.04, shear=True)
    _, K = beam_matrices(sec)
    L = sec.length
    # rigid translation in y and rigid rotation about z (v = x r, psi = r): no strain, no shear
    for q in (np.array([1.0, 0.0, 1.0, 0.0]), np.array([0.0, 1.0, L, 1.0])):
        full = np.zeros(12)
        full[XY] = q
        assert np.abs(K @ full).max() < 1e-9 * np.abs(K).max()
    ev = np.linalg.eigvalsh(K)
    assert int(np.sum(ev < 1e-10 * ev.max())) == 6


def test_cowper_shear_coefficient_limits() -> None:
    # Cowper (1966): solid circle 6 (1 + nu) / (7 + 6 nu); thin-walled tube 2 (1 + nu) / (4 + 3 nu)
    nu = STEEL.E / (2 * STEEL.G) - 1
    assert Section(0.1, 0.05, STEEL).shear_coefficient == pytest.approx(6 * (1 + nu) / (7 + 6 * nu), rel=1e-14)
    thin = Section(0.1, 0.05, STEEL, inner_diameter=0.05 * (1 - 1e-7)).shear_coefficient
    assert thin == pytest.approx(2 * (1 + nu) / (4 + 3 * nu), rel=1e-6)
    assert Section(0.1, 0.05, STEEL).shear_parameter == 0.0      # Rayleigh: no shear


def test_shear_switch_refuses_an_undefined_shear_coefficient() -> None:
    bad = Material(E=210e9, G=50e9, density=7850.0)             # nu = 1.1: not an isotropic solid
    Section(0.1, 0.05, bad)                                      # the Rayleigh element does not need it
    with pytest.raises(DriveInputError, match=r"shear=True.*Poisson's ratio") as exc:
        Section(0.1, 0.05, bad, shear=True)
    assert "\n" not in str(exc.value)
    with pytest.raises(DriveInputError, match="shear must be True"):
        Section(0.1, 0.05, STEEL, shear="yes")


# ---- closed form: pinned-pinned uniform Timoshenko shaft ----

def _pinned_exact(n: int, length: float, diameter: float, spin: float = 0.0, sign: int = 1) -> float:
    """Lowest root omega > 0 of (kGA k^2 - rhoA w^2)(EI k^2 + kGA - rhoI w^2 + s rhoJ spin w) = (kGA k)^2,
    k = n pi / L, s = +1 forward, -1 backward (docs/rotordynamics.md, sect. 3)."""
    A, I = math.pi * diameter**2 / 4, math.pi * diameter**4 / 64
    kga = _cowper(STEEL.E / (2 * STEEL.G) - 1, 0.0) * STEEL.G * A
    k = n * math.pi / length
    rho = STEEL.density
    P = np.array([-rho * A, 0.0, kga * k * k])
    Q = np.array([-rho * I, sign * rho * 2 * I * spin, STEEL.E * I * k * k + kga])
    poly = np.polysub(np.polymul(P, Q), [kga * kga * k * k])
    roots = np.roots(poly)
    return float(min(r.real for r in roots if abs(r.imag) < 1e-6 * abs(r) and r.real > 0))


def _pinned_fe(n_el: int, length: float, diameter: float, shear: bool = True):
    sec = Section(length / n_el, diameter, STEEL, shear=shear)
    return Shaft.from_sections([sec] * n_el, fixed=pinned(0) + pinned(n_el) + ((0, "u"), (0, "phi")))


def _order(h: np.ndarray, err: np.ndarray) -> float:
    return float(np.polyfit(np.log(h), np.log(np.abs(err)), 1)[0])


LENGTH, DIAM = 0.5, 0.1       # L/D = 5: shear lowers the three pairs by 3.3, 10.4 and 17.6 %


def test_pinned_pinned_at_rest_converges_h2() -> None:
    # The element's shear strain v' - psi is constant along it (its shape functions solve the
    # static equations, where the shear force is constant), while the vibrating shaft's varies:
    # the frequencies converge with h^2 (the Rayleigh element, Phi = 0: h^4), with a constant
    # proportional to the shear flexibility (measured, docs/rotordynamics.md, sect. 3).
    exact = np.array([_pinned_exact(n, LENGTH, DIAM) for n in (1, 2, 3)])
    rayleigh = _pinned_fe(32, LENGTH, DIAM, shear=False).modes(0.0)
    ray = rayleigh.select([k == "lateral" for k in rayleigh.kinds]).damped_frequencies[0:6:2]
    assert np.all(ray / exact - 1 > [0.004, 0.02, 0.04])         # shear matters here
    meshes = np.array([8, 16, 32])
    errors = []
    for n_el in meshes:
        m = _pinned_fe(int(n_el), LENGTH, DIAM).modes(0.0)
        lat = m.select([k == "lateral" for k in m.kinds]).damped_frequencies
        np.testing.assert_allclose(lat[0:6:2], lat[1:6:2], rtol=1e-12)   # pairs at rest
        errors.append(lat[0:6:2] / exact - 1.0)
    errors = np.array(errors)
    assert np.all(errors > 0)                                    # consistent mass: upper bounds
    assert np.all(errors[-1] < [3e-5, 4e-4, 1.5e-3])
    orders = [_order(1.0 / meshes, errors[:, k]) for k in range(3)]
    assert all(1.9 <= p <= 2.1 for p in orders), orders


def test_pinned_pinned_spinning_whirl_speeds_converge() -> None:
    spin = 2.0 * _pinned_exact(1, LENGTH, DIAM)
    exact = np.array([[_pinned_exact(n, LENGTH, DIAM, spin, s) for s in (-1, 1)] for n in (1, 2, 3)]).ravel()
    meshes = np.array([8, 16, 32])
    errors = []
    for n_el in meshes:
        m = _pinned_fe(int(n_el), LENGTH, DIAM).modes(spin)
        lat = m.select([k == "lateral" for k in m.kinds])
        assert lat.whirl[:6] == ("backward", "forward") * 3
        errors.append(lat.damped_frequencies[:6] / exact - 1.0)
    errors = np.array(errors)
    assert np.all(np.abs(errors[-1]) < np.repeat([4e-5, 4e-4, 1.5e-3], 2))
    for k in range(6):
        assert 1.9 <= _order(1.0 / meshes, errors[:, k]) <= 2.1
