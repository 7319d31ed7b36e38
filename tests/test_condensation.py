"""Modal condensation eq. (36)-(38) and error (39)."""
import numpy as np
import pytest

from exudyn_drive.analysis.condensation import error_39, master_modes
from exudyn_drive.studies.condensation import condensation_errors, smallest_adequate_m


def test_master_modes_are_m_orthonormal_and_include_the_rigid_mode(model):
    V = master_modes(model, 40)
    np.testing.assert_allclose(V.T @ model.M @ V, np.eye(40), atol=1e-9)
    # the rolling mode lies in the span of the master modes
    psi = model.rigid_mode
    resid = psi - V @ (V.T @ model.M @ psi)
    assert np.linalg.norm(resid) < 1e-8 * np.linalg.norm(psi)


def test_error_39_by_hand():
    q = np.array([[1.0, -2.0, 4.0], [0.5, 0.5, -0.5]])
    qm = q + np.array([[0.1, 0.0, -0.4], [0.0, 0.05, 0.0]])
    # paper form: (0.1/1 + 0 + 0.4/4 + 0 + 0.05/0.5 + 0) / 6
    assert error_39(q, qm)["paper"] == pytest.approx((0.1 + 0.1 + 0.1) / 6)
    # peak form: row peaks 4 and 0.5
    assert error_39(q, qm)["peak"] == pytest.approx((0.1 / 4 + 0.4 / 4 + 0.05 / 0.5) / 6)


def test_delta_decreases_with_m_and_vanishes_at_m_equal_n(model):
    rows = condensation_errors(model, modes=(20, 50, 100, 187), horizons=(0.1,))
    err = [r["delta_peak"] for r in rows]
    assert all(a > b for a, b in zip(err, err[1:]))
    assert err[-1] < 1e-12
    assert smallest_adequate_m(rows, 0.1, 1e-3) == 50
