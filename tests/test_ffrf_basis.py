"""Component modes of the spinning bodies: rigid-content free, turn invariant, the static state inside.

References: the rigid modes (translations and rotations about the body origin, exact kinematics),
a finite turn of the field about the shaft axis written out in the test (which the modal generator
L_z must reproduce), and the linear model's static state (drive/model.py), which the basis must
represent.
"""
import numpy as np
import pytest

from exudyn_drive.drive import dofs
from exudyn_drive.errors import DriveInputError
from exudyn_drive.multibody.ffrf.basis import component_modes
from exudyn_drive.multibody.ffrf.options import MODES_DEFAULT, FFRFOptions


@pytest.fixture(scope="module")
def bases(model):
    return {b.name: (b, component_modes(model, b, MODES_DEFAULT[b.name])) for b in model.bodies}


def test_basis_is_free_of_rigid_content_and_M_orthonormal(bases):
    for body, cm in bases.values():
        M = body.matrices.M
        assert np.abs(cm.R.T @ M @ cm.Phi).max() < 1e-10 * np.abs(M).max()
        assert np.allclose(cm.Phi.T @ M @ cm.Phi, np.eye(cm.n_modes), atol=1e-10)


def _turned_by_hand(n_nodes: int, alpha: float) -> np.ndarray:
    """The beam's field turned by alpha about its x axis, written out here: per node (u, v, w, phi, theta, psi),
    the displacement (v, w) and the rotation vector's (theta, psi) turn as plane vectors; u and phi stay."""
    c, s = np.cos(alpha), np.sin(alpha)
    T = np.eye(6 * n_nodes)
    for k in range(n_nodes):
        for a, b in ((1, 2), (4, 5)):
            i, j = 6 * k + a, 6 * k + b
            T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


@pytest.mark.parametrize("alpha", [0.3, 2.0])
def test_basis_is_invariant_under_the_turn_about_the_axis_and_L_z_generates_it(bases, alpha):
    """A finite turn of the field maps the component modes into their span, and the modal generator the FFRF uses
    (frozen deflections: zeta(t) = exp(-Omega t L_z) zeta_0) is that turn: T(alpha) Phi = Phi exp(alpha L_z)."""
    from scipy.linalg import expm

    for body, cm in bases.values():
        assert cm.rotation_residual < 1e-9
        T = _turned_by_hand(cm.Phi.shape[0] // 6, alpha)
        TPhi = T @ cm.Phi
        scale = np.linalg.norm(cm.Phi)
        np.testing.assert_allclose(TPhi, cm.Phi @ expm(alpha * cm.L_z), atol=1e-9 * scale, err_msg=body.name)
        TR = T @ cm.R  # the rigid modes about the origin turn into each other too
        assert np.linalg.norm(TR - cm.R @ np.linalg.lstsq(cm.R, TR, rcond=None)[0]) < 1e-9 * np.linalg.norm(cm.R)


def test_static_deflection_of_the_drive_lies_in_rigid_plus_component_modes(model, bases):
    q = model.static_state
    for body, cm in bases.values():
        idx = np.concatenate([np.asarray(dofs.node_indices(n)) for n in body.nodes])
        V = np.hstack([cm.R, cm.Phi])
        y = np.linalg.lstsq(V, q[idx], rcond=None)[0]
        assert np.linalg.norm(V @ y - q[idx]) < 1e-9 * np.linalg.norm(q[idx])


def test_too_few_component_modes_name_the_key(model):
    rotor = model.bodies[0]
    with pytest.raises(DriveInputError, match=r"ffrf_modes\['rotor'\] = 5: expected at least 20"):
        component_modes(model, rotor, 5)
    with pytest.raises(DriveInputError, match="ffrf_modes"):
        FFRFOptions.from_value({"stator": 3})
    with pytest.raises(DriveInputError, match="ffrf_modes"):
        FFRFOptions.from_value(2.5)
