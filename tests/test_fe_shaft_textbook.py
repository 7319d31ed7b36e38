"""Friswell, Penny, Garvey & Lees, Dynamics of Rotating Machines (CUP 2010), Example 5.9.1.

Reference values from /work/shared/reference/textbook_rotor_5_9_1.md: the book's (Timoshenko)
values as pinned in ROSS's public test suite (ross/tests/test_examples.py); the Rayleigh rows
recomputed with ROSS 2.3.0 with shear deformation switched off.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from exudyn_drive.fe import Disc, Material, PointSpring, Section, Shaft, ShaftMatrices

STEEL = Material(E=211e9, G=81.2e9, density=7810.0)
RPM_4000 = 4000 * 2 * math.pi / 60

BOOK_0 = [86.66, 86.66, 274.31, 274.31, 716.78, 716.78]            # book, Timoshenko, 0 rpm
RAYLEIGH_6_0 = [86.71, 86.71, 274.75, 274.75, 717.11, 717.11]      # ROSS 2.3.0, no shear
RAYLEIGH_6_4000 = [85.44, 87.85, 252.11, 295.30, 600.51, 827.71]   # ROSS 2.3.0, no shear
RAYLEIGH_48_0 = [86.71, 86.71, 274.74, 274.74, 716.95, 716.95]     # ROSS 2.3.0, no shear
TORSION_MODE = 650.41                                              # reference file, not bending


def _rotor(n_el: int) -> Shaft:
    assert n_el % 3 == 0
    sections = [Section(1.5 / n_el, 0.05, STEEL) for _ in range(n_el)]
    discs = [Disc.from_geometry(n_el // 3, 0.28, 0.05, 0.07, STEEL.density),       # x = 0.5 m
             Disc.from_geometry(2 * n_el // 3, 0.35, 0.05, 0.07, STEEL.density)]   # x = 1.0 m
    bearing = (0.0, 1e6, 1e6, 0.0, 0.0, 0.0)
    springs = [PointSpring(0, bearing), PointSpring(n_el, bearing)]
    return Shaft.from_sections(sections, discs, springs)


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
    # the torsional mode of the two discs against each other
    assert np.min(np.abs(other - TORSION_MODE)) / TORSION_MODE < 1e-4


def test_lateral_frequencies_0rpm_6_elements() -> None:
    lateral = _lateral_0rpm(6)
    np.testing.assert_allclose(lateral, RAYLEIGH_6_0, rtol=1e-4)
    np.testing.assert_allclose(lateral, BOOK_0, rtol=2e-3)


def test_lateral_frequencies_0rpm_48_elements() -> None:
    lateral = _lateral_0rpm(48)
    np.testing.assert_allclose(lateral, RAYLEIGH_48_0, rtol=1e-4)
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
    np.testing.assert_allclose(omega, RAYLEIGH_6_4000, rtol=2e-4)
    np.testing.assert_allclose(omega, [85.39, 87.80, 251.78, 294.71, 600.18, 827.08],
                               rtol=3e-3)  # book Timoshenko row at 4000 rpm
    # undamped: purely imaginary eigenvalues
    assert max(f[2] for f in found[:6]) < 1e-6 * omega.max()
    # spin splits each pair into a backward (lower) and a forward (higher) whirl
    whirl = [f[1] for f in found[:6]]
    assert whirl[0] < -0.1 and whirl[1] > 0.1
    assert whirl[2] < -0.1 and whirl[3] > 0.1
