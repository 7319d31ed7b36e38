"""The shaft's rotordynamics API: modes with whirl, supports, bearings, Campbell diagram, bad input.

References: the quadratic of a gyroscopic, damped 2-coordinate rotor written with z = v + i w;
ellipse geometry for the orbit parameter; exact whirl speeds and critical speeds of a spinning
pinned-pinned Timoshenko shaft (frequency equation of docs/rotordynamics.md, sect. 3); the
tangential force of a cross-coupled stiffness; Friswell et al. (2010) Ex. 5.9.1 at 4000 rpm.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from exudyn_drive.errors import DriveInputError
from exudyn_drive.fe import (Bearing, Disc, Material, PointSpring, Section, Shaft, campbell, clamped, pinned,
                             rotor_modes)
from exudyn_drive.fe.modal import classify_whirl, orbit_kappa

STEEL = Material(E=210e9, G=80e9, density=7850.0)


# ---- modes of plain matrices ----

@pytest.mark.parametrize("spin,c", [(0.0, 0.0), (300.0, 0.0), (300.0, 40.0), (0.0, 25.0)])
def test_rotor_modes_match_the_complex_coordinate_quadratic(spin: float, c: float) -> None:
    # m v'' + c v' + spin g w' + k v = 0, m w'' + c w' - spin g v' + k w = 0; with z = v + i w:
    # m z'' + (c - i spin g) z' + k z = 0.  A root with Im > 0 is z ~ e^{i w t}: the orbit turns
    # from +y to +z (forward); a root with Im < 0 belongs to conj(z): backward.
    m, k, g = 2.0, 5.0e4, 1.5
    M, K, D = m * np.eye(2), k * np.eye(2), c * np.eye(2)
    G = np.array([[0.0, g], [-g, 0.0]])
    roots = np.roots([m, c - 1j * spin * g, k])
    expected = sorted([(r, "forward") if r.imag > 0 else (np.conj(r), "backward") for r in roots],
                      key=lambda t: (round(t[0].imag, 9), t[1] == "forward"))   # at rest: backward first
    modes = rotor_modes(M, D, G, K, spin, whirl_pairs=[(0, 1)])
    assert len(modes) == 2
    np.testing.assert_allclose(modes.eigenvalues, [e[0] for e in expected], rtol=1e-12)
    assert modes.whirl == tuple(e[1] for e in expected)
    np.testing.assert_allclose(np.abs(modes.kappa), 1.0, rtol=1e-9)           # circular orbits


def test_orbit_parameter_is_the_signed_axis_ratio() -> None:
    # v = a cos(w t + alpha), w = ...: circles, an ellipse with semi-axes 1 and 0.5, a line
    a = np.array([1.0, 1.0, 1.0, 1.0, 2.0 * np.exp(0.3j)])
    b = np.array([-1j, 1j, -0.5j, 0.0, 1.0 * np.exp(0.3j)])
    np.testing.assert_allclose(orbit_kappa(a, b), [1.0, -1.0, 0.5, 0.0, 0.0], atol=1e-12)
    amp = np.ones(3)
    assert classify_whirl(np.array([0.9, 0.2, 0.5]), amp, 1.0) == "forward"
    assert classify_whirl(np.array([-0.9, -0.2, -0.5]), amp, 1.0) == "backward"
    assert classify_whirl(np.array([0.9, -0.2, 0.5]), amp, 1.0) == "mixed"
    assert classify_whirl(np.array([0.0, 0.0, 0.0]), amp, 1.0) == "mixed"             # straight lines
    assert classify_whirl(np.array([0.9, -0.2, 0.5]), np.array([1.0, 1e-6, 1.0]), 1.0) == "forward"
    assert classify_whirl(np.zeros(3), np.zeros(3), 0.0) == "none"                     # no lateral motion


# ---- supports ----

def _uniform(n_el: int, length: float = 1.0, diameter: float = 0.05, shear: bool = False, **kw) -> Shaft:
    return Shaft.from_sections([Section(length / n_el, diameter, STEEL, shear=shear)] * n_el, **kw)


def _rayleigh_pinned_exact(n: int, length: float = 1.0, diameter: float = 0.05) -> float:
    """Simply supported Rayleigh beam: omega^2 = EI k^4 / (rho A + rho I k^2), k = n pi / L."""
    A, I = math.pi * diameter**2 / 4, math.pi * diameter**4 / 64
    k = n * math.pi / length
    return math.sqrt(STEEL.E * I * k**4 / (STEEL.density * (A + I * k * k)))


def _lateral(shaft: Shaft, speed: float = 0.0):
    m = shaft.modes(speed)
    return m.select([k == "lateral" for k in m.kinds])


def test_fixed_coordinates_are_eliminated_not_penalised() -> None:
    exact = _rayleigh_pinned_exact(1)
    ends = pinned(0) + pinned(16) + ((0, "u"), (0, "phi"))
    fixed = _lateral(_uniform(16, fixed=ends)).damped_frequencies[0]
    assert 0.0 < fixed / exact - 1.0 < 2e-6                    # only the h^4 discretisation error
    assert _uniform(16, fixed=ends).system().M.shape == (6 * 17 - 6, 6 * 17 - 6)
    # penalty springs approach it only as 1/k
    gaps = []
    for k in (1e8, 1e9, 1e10):
        springs = [PointSpring(n, kv=k, kw=k) for n in (0, 16)]
        pen = _lateral(_uniform(16, springs=springs, fixed=((0, "u"), (0, "phi")))).damped_frequencies[0]
        gaps.append(fixed - pen)
    assert all(g > 0 for g in gaps)
    np.testing.assert_allclose(np.array(gaps[:-1]) / np.array(gaps[1:]), 10.0, rtol=0.02)


def test_clamped_end_cantilever() -> None:
    # Euler-Bernoulli cantilever (slender: rotary inertia below 1e-4): omega = 1.8751^2 sqrt(EI / (rho A L^4))
    shaft = _uniform(24, length=2.0, diameter=0.02, fixed=clamped(0))
    A, I = math.pi * 0.02**2 / 4, math.pi * 0.02**4 / 64
    exact = 1.8751040687**2 * math.sqrt(STEEL.E * I / (STEEL.density * A * 2.0**4))
    lat = _lateral(shaft).damped_frequencies
    np.testing.assert_allclose(lat[:2], exact, rtol=1e-4)
    assert shaft.modes().n_rigid == 0


def test_bearing_coefficients_enter_k_and_d_by_name() -> None:
    b = Bearing(1, k_vv=1.0, k_vw=2.0, k_wv=-3.0, k_ww=4.0, c_vv=5.0, c_vw=-6.0, c_wv=7.0, c_ww=8.0)
    shaft = _uniform(2, bearings=[b])
    bare = _uniform(2).matrices()
    mats = shaft.matrices()
    vw = [6 + 1, 6 + 2]
    np.testing.assert_allclose((mats.K - bare.K)[np.ix_(vw, vw)], [[1.0, 2.0], [-3.0, 4.0]], atol=1e-6)
    np.testing.assert_array_equal((mats.D - bare.D)[np.ix_(vw, vw)], [[5.0, -6.0], [7.0, 8.0]])
    assert np.count_nonzero(mats.D) == 4


def test_cross_coupled_stiffness_drives_forward_whirl_unstable() -> None:
    # F = -[[k, q], [-q, k]] (v, w): on a forward circular orbit (v, w) = r (cos, sin) the
    # tangential force is +q r, along the motion: it feeds forward whirl and brakes backward whirl.
    q = 2e5
    bearings = [Bearing(n, k_vv=1e7, k_ww=1e7, k_vw=q, k_wv=-q) for n in (0, 8)]
    shaft = _uniform(8, length=0.8, diameter=0.04, bearings=bearings, fixed=((0, "u"), (0, "phi")),
                     discs=[Disc(4, 20.0, 0.2, 0.1)])
    lat = _lateral(shaft, 0.0).select(range(2))
    assert set(lat.whirl) == {"forward", "backward"}
    re = dict(zip(lat.whirl, lat.eigenvalues.real))
    assert re["forward"] > 0.0 > re["backward"]


def test_tabulated_bearing_is_interpolated_and_held_beyond_the_table() -> None:
    b = Bearing(0, k_vv=[1e6, 3e6], k_ww=[2e6, 2e6], c_vv=[10.0, 30.0], speeds=[100.0, 300.0])
    k, c = b.coefficients(200.0)
    np.testing.assert_allclose(k, [[2e6, 0.0], [0.0, 2e6]])
    np.testing.assert_allclose(c, [[20.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(b.coefficients(0.0)[0][0, 0], 1e6)
    np.testing.assert_allclose(b.coefficients(1e4)[0][0, 0], 3e6)
    # a shaft on the table at 200 rad/s has the modes of the shaft on the constant bearing
    table = _uniform(4, bearings=[b, Bearing(4, k_vv=1e6, k_ww=1e6)])
    const = _uniform(4, bearings=[Bearing(0, k_vv=2e6, k_ww=2e6, c_vv=20.0), Bearing(4, k_vv=1e6, k_ww=1e6)])
    np.testing.assert_allclose(table.modes(200.0).eigenvalues, const.modes(200.0).eigenvalues, rtol=1e-12)


@pytest.mark.parametrize("kwargs,match", [
    (dict(k_vv=[1e6, 2e6], speeds=[300.0, 100.0]), r"speeds must be strictly increasing.*speeds\[1\] = 100"),
    (dict(k_vv=[1e6, 2e6], speeds=[0.0, 0.0]), "speeds must be strictly increasing"),
    (dict(k_vv=[1e6, 2e6], speeds=[-1.0, 100.0]), "speeds"),
    (dict(k_vv=[1e6, float("nan")], speeds=[0.0, 100.0]), "k_vv"),
    (dict(k_ww=-1e6), "k_ww"),
    (dict(c_vv=[1.0, -1.0], speeds=[0.0, 1.0]), "c_vv"),
    (dict(k_vw=[1.0, 2.0, 3.0], speeds=[0.0, 1.0]), "k_vw has 3 values, expected 2"),
    (dict(k_wv=[1.0, 2.0]), "k_wv is a table of 2 values but no speeds"),
    (dict(c_ww="stiff"), "c_ww"),
])
def test_bad_bearing_input_is_one_line_naming_the_key(kwargs: dict, match: str) -> None:
    with pytest.raises(DriveInputError, match=match) as exc:
        Bearing(3, **kwargs)
    assert "\n" not in str(exc.value) and "node 3" in str(exc.value)


def test_cross_coupled_coefficients_may_be_negative() -> None:
    Bearing(0, k_vv=1e6, k_ww=1e6, k_vw=-5e5, k_wv=5e5, c_vw=-3.0)


def test_point_spring_takes_named_values_only() -> None:
    s = PointSpring(2, kv=1e6, ktheta=5e3, cw=4.0)
    assert s.stiffness == (0.0, 1e6, 0.0, 0.0, 5e3, 0.0)
    assert s.damping == (0.0, 0.0, 4.0, 0.0, 0.0, 0.0)
    with pytest.raises(TypeError):
        PointSpring(0, (0.0, 1e6, 1e6, 0.0, 0.0, 0.0))          # the unnamed 6-tuple is gone
    with pytest.raises(DriveInputError, match=r"PointSpring at node 0: kpsi = -1.0"):
        PointSpring(0, kpsi=-1.0)
    with pytest.raises(TypeError):
        Disc.from_geometry(0, 0.28, 0.05, 0.07, 7810.0)         # sizes by name only
    d = Disc.from_geometry(0, outer_diameter=0.28, inner_diameter=0.05, thickness=0.07, density=7810.0)
    assert d.mass == pytest.approx(7810.0 * math.pi * (0.14**2 - 0.025**2) * 0.07, rel=1e-14)


def test_bad_shaft_input_names_the_entry() -> None:
    with pytest.raises(DriveInputError, match=r"fixed\[1\]"):
        _uniform(2, fixed=((0, "v"), (0, "x")))
    with pytest.raises(DriveInputError, match=r"fixed\[0\]"):
        _uniform(2, fixed=((3, "v"),))
    with pytest.raises(DriveInputError, match=r"bearings\[0\].node = 5"):
        _uniform(2, bearings=[Bearing(5, k_vv=1.0)])
    with pytest.raises(DriveInputError, match="speed"):
        _uniform(2).modes(float("nan"))


# ---- Campbell diagram ----

def _timoshenko_pinned_critical(n: int, length: float, diameter: float, sign: int) -> float:
    """Spin where the whirl frequency equals the spin (1x) for the pinned-pinned Timoshenko shaft:
    (kGA k^2 - rhoA W^2)(EI k^2 + kGA - rhoI W^2 + s rhoJ W^2) = (kGA k)^2 with omega = spin = W,
    a quadratic in W^2 (s = +1 forward, -1 backward)."""
    nu = STEEL.E / (2 * STEEL.G) - 1
    A, I = math.pi * diameter**2 / 4, math.pi * diameter**4 / 64
    kga = 6 * (1 + nu) / (7 + 6 * nu) * STEEL.G * A
    k, rho = n * math.pi / length, STEEL.density
    a = rho * A * rho * I * (1 - 2 * sign)            # coefficient of W^4 (rhoJ = 2 rhoI)
    b = -(kga * k * k * rho * I * (1 - 2 * sign) + rho * A * (STEEL.E * I * k * k + kga))
    c = kga * STEEL.E * I * k**4
    roots = np.roots([a, b, c])
    return float(math.sqrt(min(r.real for r in roots if abs(r.imag) < 1e-9 * abs(r) and r.real > 0)))


def test_campbell_critical_speeds_of_a_pinned_timoshenko_shaft() -> None:
    length, diam, n_el = 0.5, 0.1, 20
    lateral_only = tuple((n, c) for n in range(n_el + 1) for c in ("u", "phi"))   # smaller eigenproblem
    shaft = _uniform(n_el, length=length, diameter=diam, shear=True,
                     fixed=pinned(0) + pinned(n_el) + lateral_only)
    back, fwd = (_timoshenko_pinned_critical(1, length, diam, s) for s in (-1, 1))
    speeds = np.linspace(0.0, 1.3 * fwd, 8)
    diagram = shaft.campbell(speeds, orders=(1.0,), n_modes=2)
    assert diagram.mac[1:].min() > 0.99                          # branches followed cleanly
    assert diagram.whirl[-1] == ("backward", "forward")
    crit = {c.whirl: c.speed for c in diagram.critical_speeds}
    assert len(diagram.critical_speeds) == 2
    # the mesh error of 20 elements at these modes is about 7e-5 (h^2)
    assert crit["backward"] == pytest.approx(back, rel=1e-4)
    assert crit["forward"] == pytest.approx(fwd, rel=1e-4)
    assert fwd > back
    f = diagram.frequencies
    assert np.all(np.diff(f[:, 1]) > 0) and np.all(np.diff(f[:, 0]) < 0)   # forward stiffens, backward softens


def test_campbell_follows_ex_5_9_1_to_its_4000_rpm_row() -> None:
    steel = Material(E=211e9, G=81.2e9, density=7810.0)
    disc = dict(inner_diameter=0.05, thickness=0.07, density=7810.0)
    shaft = Shaft.from_sections([Section(0.25, 0.05, steel, shear=True)] * 6,
                                [Disc.from_geometry(2, outer_diameter=0.28, **disc),
                                 Disc.from_geometry(4, outer_diameter=0.35, **disc)],
                                bearings=[Bearing(n, k_vv=1e6, k_ww=1e6) for n in (0, 6)])
    rpm = np.linspace(0.0, 4000.0, 9)
    diagram = shaft.campbell(rpm * math.pi / 30, orders=(1.0, 2.0), n_modes=6)
    # book, Timoshenko, 4000 rpm (see tests/test_fe_shaft_textbook.py for the provenance)
    np.testing.assert_allclose(diagram.frequencies[-1], [85.39, 87.80, 251.78, 294.71, 600.18, 827.08], rtol=1e-4)
    assert diagram.whirl[-1] == ("backward", "forward") * 3
    first = [c for c in diagram.critical_speeds if c.branch in (0, 1) and c.line == "1x"]
    assert {c.whirl for c in first} == {"backward", "forward"}
    for c in diagram.critical_speeds:
        assert c.frequency == pytest.approx(float(c.line[:-1]) * c.speed, rel=1e-12)
        m = shaft.modes(c.speed)
        assert np.min(np.abs(m.damped_frequencies - c.frequency)) < 1e-6 * c.frequency


@pytest.mark.parametrize("speeds", [[0.0, -1.0], [0.0, float("nan")], [0.0, 2.0, 1.0], [5.0]])
def test_campbell_refuses_bad_speed_lists(speeds: list[float]) -> None:
    with pytest.raises(DriveInputError, match="speeds") as exc:
        _uniform(2).campbell(speeds)
    assert "\n" not in str(exc.value)
    with pytest.raises(DriveInputError, match="orders"):
        _uniform(2).campbell([0.0, 1.0], orders=(float("nan"),))


def test_campbell_takes_any_matrix_callable() -> None:
    # the generic routine on a 2-coordinate rotor: z-quadratic forward branch w_f(W) crosses 1x at
    # m W^2 - g W^2 - k = 0 (undamped: m w^2 - g W w - k = 0 with w = W)
    m, k, g = 2.0, 5.0e4, 1.5
    at = lambda s: (m * np.eye(2), np.zeros((2, 2)), np.array([[0.0, g], [-g, 0.0]]), k * np.eye(2))
    d = campbell(at, np.linspace(0.0, 400.0, 21), orders=(1.0,), n_modes=2, whirl_pairs=[(0, 1)])
    fwd = [c for c in d.critical_speeds if c.whirl == "forward"]
    back = [c for c in d.critical_speeds if c.whirl == "backward"]
    assert fwd[0].speed == pytest.approx(math.sqrt(k / (m - g)), rel=1e-9)
    assert back[0].speed == pytest.approx(math.sqrt(k / (m + g)), rel=1e-9)
