"""Component modes of the spinning bodies: rigid-content free, turn invariant, the static state inside.

References: the rigid modes (translations and rotations about the body origin, exact kinematics),
the turn generator L (the derivative of a rotation of the field about the shaft axis), and the
linear model's static state (drive/model.py), which the basis must represent.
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


def test_basis_is_invariant_under_the_turn_about_the_axis(bases):
    for _, cm in bases.values():
        assert cm.rotation_residual < 1e-9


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
