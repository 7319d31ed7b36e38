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


def test_delta_decreases_with_m(model):
    """More master modes, smaller error (39). (m = n, the full model itself in modal coordinates, is
    tests/test_exact.py::test_condensation_with_all_modes_reproduces_the_full_model.)"""
    rows = condensation_errors(model, modes=(20, 50, 100), horizons=(0.1,))
    err = [r["delta_peak"] for r in rows]
    assert all(a > b for a, b in zip(err, err[1:]))


def test_smallest_adequate_m_needs_every_larger_m_to_be_adequate_too():
    """By hand: errors 0.5, 0.02, 0.05, 0.001, 0.002 at m = 10 ... 50; for the accuracy 0.03 the answer
    is 40 (m = 20 meets it, but m = 30 does not), for 0.1 it is 20, for 1e-4 none."""
    rows = [{"m": m, "T": 0.1, "delta_peak": e} for m, e in zip((10, 20, 30, 40, 50), (0.5, 0.02, 0.05, 0.001, 0.002))]
    rows += [{"m": 10, "T": 0.2, "delta_peak": 0.0}]  # another horizon: not mixed in
    assert smallest_adequate_m(rows, 0.1, 0.03) == 40
    assert smallest_adequate_m(rows, 0.1, 0.1) == 20
    assert smallest_adequate_m(rows, 0.1, 1e-4) is None
