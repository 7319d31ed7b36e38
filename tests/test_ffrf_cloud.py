"""The FFRF point cloud reproduces the beam's inertia; the spin stiffening is the lost rotation term.

References: the beam element's consistent mass matrix (fe/beam.py, Przemieniecki's and Friswell's
patterns, tested there against closed forms) as an independent formulation of the same shape
functions; closed forms for the total mass rho A L + sum of discs and the polar inertia.
"""
import numpy as np
import pytest

from exudyn_drive.fe.beam import Material, Section
from exudyn_drive.fe.rigid import Disc
from exudyn_drive.fe.shaft import Shaft
from exudyn_drive.multibody.ffrf.cloud import point_cloud, station_matrices

STEEL = Material(E=2.1e11, G=8.08e10, density=7850.0)


def shaft(shear: bool) -> Shaft:
    x = (0.0, 0.1, 0.25, 0.3)
    secs = tuple(Section(length=b - a, outer_diameter=d, inner_diameter=di, material=STEEL, shear=shear)
                 for a, b, d, di in zip(x[:-1], x[1:], (0.12, 0.2, 0.1), (0.0, 0.05, 0.02)))
    return Shaft(x, secs, (Disc(1, 40.0, 0.8, 0.6), Disc(3, 10.0, 0.05, 0.03)))


@pytest.mark.parametrize("shear", [False, True])
def test_cloud_mass_matrix_is_the_beams_consistent_mass(shear):
    s = shaft(shear)
    c = point_cloud(s)
    M = s.matrices().M
    assert np.abs(c.mass_matrix() - M).max() <= 1e-12 * np.abs(M).max()


def test_cloud_total_mass_and_polar_inertia_closed_form():
    s = shaft(True)
    c = point_cloud(s)
    m_beam = sum(STEEL.density * sec.area * sec.length for sec in s.sections)
    J_beam = sum(STEEL.density * sec.polar_moment * sec.length for sec in s.sections)
    r2 = c.offsets[:, 1] ** 2 + c.offsets[:, 2] ** 2
    assert np.isclose(c.masses.sum(), m_beam + 50.0, rtol=1e-13)
    assert np.isclose(c.masses @ r2, J_beam + 0.8 + 0.05, rtol=1e-12)


def test_station_matrices_interpolate_the_nodes():
    for phi in (0.0, 4.0):
        Nt0, Nr0 = station_matrices(0.0, 0.3, phi)
        Nt1, Nr1 = station_matrices(1.0, 0.3, phi)
        assert np.allclose(Nt0[:, :3], np.eye(3)) and np.allclose(Nr0[:, 3:6], np.eye(3))
        assert np.allclose(Nt1[:, 6:9], np.eye(3)) and np.allclose(Nr1[:, 9:12], np.eye(3))
        assert np.allclose(Nt0[:, 6:], 0) and np.allclose(Nr1[:, :6], 0)


def test_spin_stiffening_of_a_rigid_twist_is_the_polar_inertia():
    # a rigid twist phi of a spinning body has no centrifugal effect; linear point motions r phi add a
    # spurious -Omega^2 I_p phi^2 / 2 that K_sc must restore: phi^T K_sc phi = I_p (all mass)
    s = shaft(False)
    c = point_cloud(s)
    n = len(s.node_x)
    twist = np.zeros(6 * n)
    twist[3::6] = 1.0
    r2 = c.offsets[:, 1] ** 2 + c.offsets[:, 2] ** 2
    assert np.isclose(twist @ c.spin_stiffening() @ twist, c.masses @ r2, rtol=1e-12)
