"""Friswell, Penny, Garvey & Lees, Dynamics of Rotating Machines (CUP 2010), Example 5.9.1.

Reference values: the book's natural frequencies (Timoshenko elements, 6 elements) to two
decimals, as the ROSS rotordynamics package pins them in its public test suite
(ross/tests/test_examples.py, example 1); the Rayleigh rows are ROSS 2.3.0's results for the
same rotor with shear deformation switched off (shear_effects=False), rounded to two decimals. The
torsion mode's reference is the exact continuous solution (transfer matrices), computed in the test.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from exudyn_drive.fe import Bearing, Disc, Material, Section, Shaft, ShaftMatrices

STEEL = Material(E=211e9, G=81.2e9, density=7810.0)
RPM_4000 = 4000 * 2 * math.pi / 60

BOOK_0 = [86.66, 86.66, 274.31, 274.31, 716.78, 716.78]            # book, Timoshenko, 0 rpm
BOOK_4000 = [85.39, 87.80, 251.78, 294.71, 600.18, 827.08]         # book, Timoshenko, 4000 rpm
RAYLEIGH_6_0 = [86.71, 86.71, 274.75, 274.75, 717.11, 717.11]      # ROSS 2.3.0, no shear
RAYLEIGH_6_4000 = [85.44, 87.85, 252.11, 295.30, 600.51, 827.71]   # ROSS 2.3.0, no shear
RAYLEIGH_48_0 = [86.71, 86.71, 274.74, 274.74, 716.95, 716.95]     # ROSS 2.3.0, no shear


def _rotor(n_el: int, shear: bool = False) -> Shaft:
    assert n_el % 3 == 0
    sections = [Section(1.5 / n_el, 0.05, STEEL, shear=shear) for _ in range(n_el)]
    disc = dict(inner_diameter=0.05, thickness=0.07, density=STEEL.density)
    discs = [Disc.from_geometry(n_el // 3, outer_diameter=0.28, **disc),        # x = 0.5 m
             Disc.from_geometry(2 * n_el // 3, outer_diameter=0.35, **disc)]    # x = 1.0 m
    bearings = [Bearing(node, k_vv=1e6, k_ww=1e6) for node in (0, n_el)]
    return Shaft.from_sections(sections, discs, bearings=bearings)


def _lateral_mask(mats: ShaftMatrices) -> np.ndarray:
    mask = np.zeros(mats.M.shape[0], dtype=bool)
    for node in range(mats.n_nodes):
        for name in ("v", "w", "theta", "psi"):
            mask[mats.dof(node, name)] = True
    return mask


def _lateral_fraction(mats: ShaftMatrices, mode: np.ndarray) -> float:
    """Share of the modal kinetic energy (mass-weighted norm) in v, w, theta, psi."""
    lat = _lateral_mask(mats)
    total = np.real(np.conj(mode) @ mats.M @ mode)
    part = np.real(np.conj(mode[lat]) @ mats.M[np.ix_(lat, lat)] @ mode[lat])
    return float(part / total)


def _modes_0rpm(mats: ShaftMatrices) -> tuple[np.ndarray, np.ndarray]:
    w2, vecs = sla.eigh(mats.K, mats.M)
    omega = np.sqrt(np.clip(w2, 0.0, None))
    frac = np.array([_lateral_fraction(mats, vecs[:, i]) for i in range(len(w2))])
    return omega, frac


def _lateral_0rpm(n_el: int, count: int = 6) -> np.ndarray:
    omega, frac = _modes_0rpm(_rotor(n_el).matrices())
    assert np.all((frac > 0.999) | (frac < 0.001))  # modes separate cleanly
    return omega[frac > 0.999][:count]


def test_disc_properties_from_geometry() -> None:
    d2, d4 = _rotor(6).discs
    assert (d2.node, d4.node) == (2, 4)
    assert d2.mass == pytest.approx(32.590, abs=5e-4)
    assert d2.transverse_inertia == pytest.approx(0.17809, abs=5e-6)
    assert d2.polar_inertia == pytest.approx(0.32956, abs=5e-6)
    assert d4.mass == pytest.approx(51.525, abs=5e-4)
    assert d4.transverse_inertia == pytest.approx(0.42358, abs=5e-6)
    assert d4.polar_inertia == pytest.approx(0.80508, abs=5e-6)


def test_non_lateral_modes_at_0rpm() -> None:
    omega, frac = _modes_0rpm(_rotor(6).matrices())
    other = omega[frac < 0.001]
    # unsupported axial and torsional rigid-body modes
    assert np.sum(other < 1.0) == 2
    # the torsional mode of the two discs against each other (650.407 rad/s, the exact solution below)
    exact = _exact_torsion_mode()
    assert np.min(np.abs(other - exact)) / exact < 1e-6


def _exact_torsion_mode() -> float:
    """The lowest elastic torsion mode of the free-free shaft with its two discs, continuous and exact: transfer
    matrices of the uniform shaft (theta, T) -> (cos bL theta + sin bL / (G J b) T, -G J b sin bL theta + cos bL T),
    b = omega sqrt(rho / G), the discs' jumps T -> T - omega^2 I_p theta; its root of T(1.5 m) = 0."""
    from scipy.optimize import brentq

    J = math.pi * 0.05**4 / 32
    d2, d4 = _rotor(6).discs

    def end_torque(w: float) -> float:
        b = w * math.sqrt(STEEL.density / STEEL.G)
        c, s_, GJb = math.cos(0.5 * b), math.sin(0.5 * b), STEEL.G * J * b
        th, T = 1.0, 0.0
        for Ip in (d2.polar_inertia, d4.polar_inertia, 0.0):
            th, T = c * th + s_ / GJb * T, -GJb * s_ * th + c * T
            T -= w**2 * Ip * th
        return T

    return brentq(end_torque, 500.0, 800.0, xtol=1e-12)


def test_torsion_mode_converges_at_second_order_to_the_exact_solution() -> None:
    """Linear torsion elements with consistent mass: the error falls fourfold per halving of the elements
    (measured 7.6e-7, 1.9e-7, 4.8e-8, 1.2e-8 for 6 to 48 elements)."""
    exact = _exact_torsion_mode()
    errors = []
    for n in (6, 12, 24, 48):
        omega, frac = _modes_0rpm(_rotor(n).matrices())
        other = omega[frac < 0.001]
        errors.append(float(np.min(np.abs(other - exact)) / exact))
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(rates - 2.0) < 0.1), rates
    assert errors[0] < 1e-6


# The Rayleigh references carry two decimals: agreement to their rounding (0.005 rad/s) is
# agreement to 0.0057 % or better for the lowest pair.
ROUNDING = 0.005 + 1e-9


def test_lateral_frequencies_0rpm_6_elements() -> None:
    lateral = _lateral_0rpm(6)
    np.testing.assert_allclose(lateral, RAYLEIGH_6_0, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(lateral, BOOK_0, rtol=2e-3)


def test_lateral_frequencies_0rpm_48_elements() -> None:
    lateral = _lateral_0rpm(48)
    np.testing.assert_allclose(lateral, RAYLEIGH_48_0, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(lateral, BOOK_0, rtol=2e-3)


def _whirl(mode: np.ndarray, node: int) -> float:
    """Normalised orbit direction at ``node``: > 0 forward (turning from +y to +z with the
    spin about +x), < 0 backward.  For q = Re(a e^{i w t}) in v and Re(b e^{i w t}) in w,
    mean(v w' - w v') = -w Im(conj(a) b)."""
    a, b = mode[6 * node + 1], mode[6 * node + 2]
    return float(-np.imag(np.conj(a) * b) / (abs(a) ** 2 + abs(b) ** 2))


def test_lateral_frequencies_4000rpm_gyroscopic() -> None:
    mats = _rotor(6).matrices()
    n = mats.M.shape[0]
    minv_k = np.linalg.solve(mats.M, mats.K)
    minv_g = np.linalg.solve(mats.M, RPM_4000 * mats.G)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv_k, -minv_g]])
    lam, x = sla.eig(a)
    found = []
    for i in np.flatnonzero(lam.imag > 1.0):
        q = x[:n, i]
        if _lateral_fraction(mats, q) > 0.999:
            found.append((lam[i].imag, _whirl(q, 2), abs(lam[i].real)))
    found.sort()
    omega = np.array([f[0] for f in found[:6]])
    np.testing.assert_allclose(omega, RAYLEIGH_6_4000, rtol=0, atol=ROUNDING)
    np.testing.assert_allclose(omega, [85.39, 87.80, 251.78, 294.71, 600.18, 827.08],
                               rtol=3e-3)  # book Timoshenko row at 4000 rpm
    # undamped: purely imaginary eigenvalues
    assert max(f[2] for f in found[:6]) < 1e-6 * omega.max()
    # spin splits each pair into a backward (lower) and a forward (higher) whirl
    whirl = [f[1] for f in found[:6]]
    assert whirl[0] < -0.1 and whirl[1] > 0.1
    assert whirl[2] < -0.1 and whirl[3] > 0.1


def _lateral(shaft: Shaft, speed: float, count: int = 6):
    m = shaft.modes(speed)
    return m.select([k == "lateral" for k in m.kinds]).select(range(count))


@pytest.mark.parametrize("rpm,book", [(0, BOOK_0), (4000, BOOK_4000)])
def test_timoshenko_rows_of_the_book(rpm: int, book: list[float]) -> None:
    lat = _lateral(_rotor(6, shear=True), rpm * 2 * math.pi / 60)
    np.testing.assert_allclose(lat.damped_frequencies, book, rtol=1e-3)
    # measured: 4.7e-5 at worst (87.796 against the book's 87.80 at 4000 rpm)
    np.testing.assert_allclose(lat.damped_frequencies, book, rtol=5e-5)
    np.testing.assert_allclose(lat.damping_ratios, 0.0, atol=1e-9)     # undamped rotor
    assert lat.whirl == ("backward", "forward") * 3                    # at rest: the circular pair


@pytest.mark.parametrize("shear", [False, True])
def test_shaft_modes_reproduce_the_rayleigh_and_timoshenko_rows_at_4000rpm(shear: bool) -> None:
    lat = _lateral(_rotor(6, shear=shear), RPM_4000)
    ref = BOOK_4000 if shear else RAYLEIGH_6_4000
    np.testing.assert_allclose(lat.damped_frequencies, ref, rtol=5e-5 if shear else 0, atol=0 if shear else ROUNDING)
    assert lat.whirl == ("backward", "forward") * 3
    assert np.all(np.abs(lat.kappa[:, 1]) > 0.5)                       # the lowest forward whirl: near-circular


def test_shear_lowers_every_bending_frequency() -> None:
    ray = _lateral(_rotor(6), RPM_4000).damped_frequencies
    tim = _lateral(_rotor(6, shear=True), RPM_4000).damped_frequencies
    assert np.all(tim < ray)


def test_forward_whirl_stiffens_and_backward_softens_with_spin() -> None:
    shaft = _rotor(6, shear=True)
    speeds = np.linspace(0.0, 2 * RPM_4000, 9)
    table = np.array([_lateral(shaft, s).damped_frequencies for s in speeds])
    whirl = [_lateral(shaft, s).whirl for s in speeds[1:]]
    assert all(w == ("backward", "forward") * 3 for w in whirl)
    forward, backward = table[:, 1::2], table[:, 0::2]
    assert np.all(np.diff(forward, axis=0) > 0.0)
    assert np.all(np.diff(backward, axis=0) < 0.0)
