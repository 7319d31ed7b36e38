"""Checks of the Rayleigh shaft element against geometry and closed-form solutions.

Reference values come from rigid-body kinematics and closed-form continuum solutions, never
from the element code itself.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from exudyn_drive.fe import (Disc, Material, PointSpring, Section, Shaft, beam_gyroscopic_matrix,
                             cross_matrix, dof, rayleigh_beam_matrices, rigid_mass_matrix)

STEEL = Material(E=210e9, G=80e9, density=7850.0)
LENGTH = 1.0
DIAMETER = 0.05


def _rigid_motions(x_nodes: tuple[float, ...]) -> np.ndarray:
    """Columns: the 6 rigid motions (translations x, y, z; rotations about x, y, z) of nodes
    on the x axis, from the small-rotation field d = t + r x p with p = (x, 0, 0):
    u = t_x, v = t_y + r_z x, w = t_z - r_y x, and the node rotations equal r."""
    cols = []
    for t, r in [(e, np.zeros(3)) for e in np.eye(3)] + [(np.zeros(3), e) for e in np.eye(3)]:
        q = []
        for x in x_nodes:
            q += list(t + np.cross(r, [x, 0.0, 0.0])) + list(r)
        cols.append(q)
    return np.array(cols).T


def _element(section: Section):
    m, k = rayleigh_beam_matrices(section)
    return m, k, beam_gyroscopic_matrix(section)


@pytest.mark.parametrize("inner", [0.0, 0.03])
def test_element_matrices_symmetric_definite(inner: float) -> None:
    sec = Section(0.3, DIAMETER, STEEL, inner_diameter=inner)
    m, k, g = _element(sec)
    assert m.shape == k.shape == g.shape == (12, 12)
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-14 * abs(m).max())
    np.testing.assert_allclose(k, k.T, rtol=0, atol=1e-14 * abs(k).max())
    np.testing.assert_allclose(g, -g.T, rtol=0, atol=1e-14 * abs(g).max())  # skew
    assert abs(g).max() > 0.0
    assert np.linalg.eigvalsh(m).min() > 0.0
    ev = np.linalg.eigvalsh(k)
    scale = ev.max()
    assert ev.min() > -1e-10 * scale
    assert int(np.sum(ev < 1e-10 * scale)) == 6  # free element: 6 rigid-body modes only
    assert np.sort(ev)[6] > 1e-8 * scale


def test_rigid_motions_null_space_and_mass() -> None:
    sec = Section(0.4, DIAMETER, STEEL, inner_diameter=0.02)
    m, k, g = _element(sec)
    r = _rigid_motions((0.0, sec.length))
    assert np.abs(k @ r).max() < 1e-9 * np.abs(k).max() * sec.length
    # Rigid translation: kinetic energy of the mass rho A L; rotation about x: rho J L
    # (continuum values for the element, rho * volume and rho * polar moment * length).
    rho, L = STEEL.density, sec.length
    area = math.pi * (DIAMETER**2 - 0.02**2) / 4
    polar = math.pi * (DIAMETER**4 - 0.02**4) / 32
    for i in range(3):
        assert r[:, i] @ m @ r[:, i] == pytest.approx(rho * area * L, rel=1e-12)
    assert r[:, 3] @ m @ r[:, 3] == pytest.approx(rho * polar * L, rel=1e-12)
    # Rigid rotation about y (or z) about the node at x = 0: rho A L^3/3 + rho I L (transverse
    # inertia of a slender cylinder about its end, plus the rotary inertia of the slices).
    second = polar / 2
    for i in (4, 5):
        assert r[:, i] @ m @ r[:, i] == pytest.approx(rho * area * L**3 / 3 + rho * second * L,
                                                      rel=1e-12)
    # Gyroscopic coupling of a rigid tilt = polar inertia rho J L of the spinning slices, with the
    # same sign as a disc's G[theta, psi] = +Ip (spin about +x).
    assert r[:, 4] @ g @ r[:, 5] == pytest.approx(rho * polar * L, rel=1e-12)
    disc_g = Disc(0, 1.0, 2.0, 1.0).gyroscopic_matrix()
    assert disc_g[4, 5] == pytest.approx(2.0) and disc_g[5, 4] == pytest.approx(-2.0)


def _sub_problem(n_el: int, names: tuple[str, ...], fixed: set[tuple[int, str]]):
    sec = Section(LENGTH / n_el, DIAMETER, STEEL)
    mats = Shaft.from_sections([sec] * n_el).matrices()
    idx = [mats.dof(node, nm) for node in range(n_el + 1) for nm in names
           if (node, nm) not in fixed]
    return mats.K[np.ix_(idx, idx)], mats.M[np.ix_(idx, idx)]


def _observed_order(h: np.ndarray, err: np.ndarray) -> float:
    return float(np.polyfit(np.log(h), np.log(np.abs(err)), 1)[0])


@pytest.mark.parametrize("name,modulus", [("u", "E"), ("phi", "G")])
def test_clamped_free_rod_converges_h2(name: str, modulus: str) -> None:
    # Clamped-free rod: f_n = (2n - 1)/(4 L) sqrt(E/rho) (axial), sqrt(G/rho) (torsion).
    c = math.sqrt(getattr(STEEL, modulus) / STEEL.density)
    exact = np.array([(2 * n - 1) / (4 * LENGTH) * c for n in (1, 2, 3)])
    meshes = np.array([8, 16, 32])
    errors = []
    for n_el in meshes:
        k, m = _sub_problem(int(n_el), (name,), {(0, name)})
        f = np.sqrt(sla.eigh(k, m, eigvals_only=True)[:3]) / (2 * math.pi)
        errors.append(f / exact - 1.0)
    errors = np.array(errors)
    assert np.all(errors > 0)  # consistent mass: upper bounds
    assert np.abs(errors[-1]).max() < 3e-3
    for mode in range(3):
        assert 1.8 <= _observed_order(1.0 / meshes, errors[:, mode]) <= 2.2


def _rayleigh_simply_supported(n: np.ndarray) -> np.ndarray:
    """Exact Rayleigh beam, simply supported: EI w'''' + rho A w.. - rho I w..'' = 0 with
    w = sin(k x): omega^2 = EI k^4 / (rho A (1 + (I/A) k^2)), k = n pi / L."""
    area = math.pi * DIAMETER**2 / 4
    second = math.pi * DIAMETER**4 / 64
    k = n * math.pi / LENGTH
    return np.sqrt(STEEL.E * second * k**4 / (STEEL.density * area * (1 + second / area * k**2)))


def test_simply_supported_beam_converges_h4_both_planes() -> None:
    n = np.arange(1, 4)
    exact = _rayleigh_simply_supported(n)
    meshes = np.array([4, 8, 16])
    per_plane = []
    for plane in (("v", "psi"), ("w", "theta")):
        errors = []
        for n_el in meshes:
            k, m = _sub_problem(int(n_el), plane, {(0, plane[0]), (int(n_el), plane[0])})
            errors.append(np.sqrt(sla.eigh(k, m, eigvals_only=True)[:3]) / exact - 1.0)
        errors = np.array(errors)
        assert np.all(errors > 0)
        assert np.abs(errors[-1]).max() < 1e-4
        for mode in range(3):
            assert 3.5 <= _observed_order(1.0 / meshes, errors[:, mode]) <= 4.5
        per_plane.append(errors)
    np.testing.assert_allclose(per_plane[0], per_plane[1], rtol=1e-9, atol=1e-13)
    # The rotary inertia is really in: Euler-Bernoulli (no rotary term) differs by far more
    # than the discretisation error of the third mode.
    area, second = math.pi * DIAMETER**2 / 4, math.pi * DIAMETER**4 / 64
    kn = 3 * math.pi / LENGTH
    euler = math.sqrt(STEEL.E * second * kn**4 / (STEEL.density * area))
    assert euler / exact[2] - 1.0 > 50 * abs(per_plane[0][-1, 2])


def test_validation_messages() -> None:
    with pytest.raises(ValueError, match="density"):
        Material(1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="E"):
        Material(float("nan"), 1.0, 1.0)
    with pytest.raises(ValueError, match="length"):
        Section(-1.0, 0.05, STEEL)
    with pytest.raises(ValueError, match="inner_diameter"):
        Section(1.0, 0.05, STEEL, inner_diameter=0.05)
    sec = Section(0.5, 0.05, STEEL)
    with pytest.raises(ValueError, match=r"sections\[1\]"):
        Shaft((0.0, 0.5, 1.2), (sec, sec))
    with pytest.raises(ValueError, match=r"discs\[0\]"):
        Shaft.from_sections([sec, sec], discs=[Disc(3, 1.0, 1.0, 1.0)])


def _spinning_simply_supported(n: int, spin: float, length: float, diameter: float):
    """Exact whirl speeds of a spinning, simply supported, uniform Rayleigh shaft.

    With v = a sin(k x), w = b sin(k x) (exact eigenfunctions, k = n pi / L) the Lagrangian
    gives (rho A + rho I k^2) omega^2 -+ rho J spin k^2 omega - EI k^4 = 0, J = 2 I; the root
    with '-' is the forward whirl, the one with '+' the backward whirl (e.g. Friswell et al.
    2010, ch. 5; Lee 1993, Vibration Analysis of Rotors, ch. 4).  Returns (backward, forward)."""
    area, second = math.pi * diameter**2 / 4, math.pi * diameter**4 / 64
    k = n * math.pi / length
    m = STEEL.density * (area + second * k**2)
    c = STEEL.density * 2 * second * spin * k**2
    stiff = STEEL.E * second * k**4
    root = math.sqrt(c * c + 4 * m * stiff)
    return (root - c) / (2 * m), (root + c) / (2 * m)


def test_spinning_simply_supported_shaft_whirl_speeds() -> None:
    # Stubby shaft at a spin twice its first natural frequency: the shaft's own gyroscopic
    # matrix splits the pairs strongly.
    length, diameter = 0.5, 0.1
    spin = 2.0 * _spinning_simply_supported(1, 0.0, length, diameter)[0]
    exact = np.array([_spinning_simply_supported(n, spin, length, diameter) for n in (1, 2, 3)])
    meshes = np.array([4, 8, 16])
    errors = []
    for n_el in meshes:
        sec = Section(length / n_el, diameter, STEEL)
        mats = Shaft.from_sections([sec] * int(n_el)).matrices()
        ends = (0, int(n_el))
        idx = [mats.dof(node, nm) for node in range(n_el + 1) for nm in ("v", "w", "theta", "psi")
               if not (node in ends and nm in ("v", "w"))]
        m, k, g = (a[np.ix_(idx, idx)] for a in (mats.M, mats.K, mats.G))
        n = len(idx)
        state = np.block([[np.zeros((n, n)), np.eye(n)],
                          [-np.linalg.solve(m, k), -np.linalg.solve(m, spin * g)]])
        lam, vecs = sla.eig(state)
        keep = np.flatnonzero(lam.imag > 0)
        keep = keep[np.argsort(lam.imag[keep])][:6]
        omega = lam.imag[keep]
        # whirl direction at quarter span (no nodal point of modes 1-3):
        # mean(v w' - w v') / omega = -Im(conj(a) b), > 0 turning with the spin (forward)
        mid = int(n_el) // 4
        a = vecs[idx.index(mats.dof(mid, "v")), keep]
        b = vecs[idx.index(mats.dof(mid, "w")), keep]
        whirl = -np.imag(np.conj(a) * b) / (abs(a) ** 2 + abs(b) ** 2)
        assert np.all(whirl[0::2] < -0.4) and np.all(whirl[1::2] > 0.4)  # backward, forward
        errors.append(omega / exact.ravel() - 1.0)
    errors = np.array(errors)
    assert np.abs(errors[-1, :4]).max() < 3e-5
    assert np.abs(errors[-1]).max() < 2e-4
    for mode in range(4):
        assert 3.5 <= _observed_order(1.0 / meshes, errors[:, mode]) <= 4.5


def test_rigid_helpers() -> None:
    r, a = np.array([0.3, -1.2, 2.0]), np.array([-0.7, 0.4, 1.1])
    np.testing.assert_allclose(cross_matrix(r) @ a, np.cross(r, a), rtol=1e-15)
    inertia = np.array([[2.0, 0.1, 0.0], [0.1, 3.0, 0.2], [0.0, 0.2, 4.0]])
    m = rigid_mass_matrix(5.0, inertia)
    np.testing.assert_array_equal(m[:3, :3], 5.0 * np.eye(3))
    np.testing.assert_array_equal(m[3:, 3:], inertia)
    np.testing.assert_array_equal(m[:3, 3:], 0.0)
    disc = Disc(1, 7.0, 0.5, 0.3)
    np.testing.assert_array_equal(np.diag(disc.mass_matrix()), [7.0, 7.0, 7.0, 0.5, 0.3, 0.3])


def test_assembly_springs_discs_and_dof_indices() -> None:
    sec = Section(0.25, DIAMETER, STEEL)
    spring = PointSpring(1, ku=1.0, kv=2.0, kw=3.0, kphi=4.0, ktheta=5.0, kpsi=6.0,
                         cu=0.1, cv=0.2, cw=0.3, cphi=0.4, ctheta=0.5, cpsi=0.6)
    disc = Disc(2, 7.0, 0.5, 0.3)
    shaft = Shaft.from_sections([sec] * 4, discs=[disc], springs=[spring], x0=0.5)
    np.testing.assert_allclose(shaft.node_x, [0.5, 0.75, 1.0, 1.25, 1.5], rtol=1e-15)
    bare = Shaft.from_sections([sec] * 4, x0=0.5).matrices()
    mats = shaft.matrices()
    assert mats.n_nodes == 5 and mats.M.shape == (30, 30)
    assert dof(3, "theta") == mats.dof(3, "theta") == 22
    with pytest.raises(ValueError, match="name"):
        dof(0, "x")
    with pytest.raises(ValueError, match="node"):
        mats.dof(5, "u")
    names = ("u", "v", "w", "phi", "theta", "psi")
    dk = np.diag(mats.K - bare.K)
    expected_k = np.zeros(30)
    expected_k[[dof(1, n) for n in names]] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    np.testing.assert_allclose(dk, expected_k, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(np.diag(mats.D)[[dof(1, n) for n in names]], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert np.count_nonzero(mats.D) == 6
    np.testing.assert_allclose(np.diag(mats.M - bare.M)[[dof(2, n) for n in names]],
                               [7.0, 7.0, 7.0, 0.5, 0.3, 0.3], rtol=1e-12)
    dg = mats.G - bare.G
    assert dg[dof(2, "theta"), dof(2, "psi")] == pytest.approx(0.5)
    assert dg[dof(2, "psi"), dof(2, "theta")] == pytest.approx(-0.5)
    assert np.count_nonzero(np.abs(dg) > 1e-12) == 2
