"""The finite-rotation drive at rest has the linear model's stiffness: an entry-by-entry cross-check.

Exudyn's FFRF bodies, its connectors and our geometric mesh law, differentiated numerically about the
unloaded reference configuration in the coordinates of the linear reference (crosscheck/ffrf_tangent.py),
against V^T K V of the matrix model's own assembly (eq. 27, linear mesh) on the same Ritz basis. Nothing is
integrated in time; what they share is the component modes, not the assembly.
"""
import numpy as np
import pytest

pytest.importorskip("exudyn")


@pytest.fixture(scope="module")
def tangent(model):
    from exudyn_drive.crosscheck.ffrf_reference import ritz_basis
    from exudyn_drive.crosscheck.ffrf_tangent import StaticTangent, static_drive

    b = static_drive(model, loaded=False)
    T = StaticTangent(b, ritz_basis(model, b.bodies), q0=np.zeros(model.M.shape[0]))
    T.zeroed = ("creep_",)  # the creep's static force: the unloaded drive has none
    b.mbs.SetObjectParameter(b.items.objects["static_gauge"], "activeConnector", False)  # the static solve's aid
    eta = np.zeros(T.V.shape[1])
    J, Q, xs = T.linear_part(eta)
    return T, Q, T.force_stiffness(J, xs)


def test_the_unloaded_drive_at_rest_is_in_equilibrium_at_its_reference_configuration(tangent):
    T, Q, _ = tangent
    assert np.abs(T.forces(T.coordinates(np.zeros(T.V.shape[1])))).max() < 1e-6  # N, N m (measured 4e-9)
    assert np.abs(Q).max() < 1e-6


def test_the_unloaded_drive_at_rest_has_the_linear_models_stiffness_on_the_same_modes(model, tangent):
    """Measured: 6.1e-7 of the largest entry (finite differences of the chart and of Exudyn's forces); the
    static load's share at the data's load would be 1.8e-4 (docs/ffrf.md (b)), a missing connector 1e-3 or more."""
    T, _, K_t = tangent
    K_ref = T.V.T @ model.K @ T.V
    assert np.abs(K_t - K_ref).max() < 1e-5 * np.abs(K_ref).max()
    assert np.abs(K_t - K_t.T).max() < 1e-9 * np.abs(K_t).max()  # a potential: symmetric (measured 2.6e-11)
