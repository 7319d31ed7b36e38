"""Short-circuit torque eq. (33)-(35)."""
import numpy as np
import pytest

from exudyn_drive.drive import dofs


def test_steady_torque_is_eq_33(model, params):
    g, op = params.gear, params.operating_point
    mu0 = model.contacts[0].mu0
    assert model.torque.M_steady == pytest.approx(2 * mu0 * op.N0 * params.wheel_rail.r * g.r_P / g.r_G)
    # an independent computation (docs/parameters.md): 10.9 kN m at s0 = 0.005, 200 km/h with Polach dry
    assert model.torque.M_steady == pytest.approx(10.9e3, rel=0.01)


def test_default_phase_makes_the_torque_continuous_and_it_dies_out(model):
    M = model.torque
    assert M(-1e-9) == pytest.approx(M.M_steady)
    assert M(0.0) == pytest.approx(M.M_steady, rel=1e-12)
    assert M.M0 == pytest.approx(5 * M.M_steady)
    t = np.linspace(0, 0.3, 300001)
    Mt = M(t)
    assert np.abs(Mt[t > 0.2]).max() < 0.03 * M.M0  # "gone in 0.2 s" (decay 27 1/s)
    crossings = np.count_nonzero(np.diff(np.sign(Mt[t < 0.2])) != 0)
    assert crossings == pytest.approx(2 * 90 * 0.2, abs=1)  # 90 Hz


def test_load_vector_is_eq_35(model):
    shape = model.torque_shape
    for node in dofs.PACKET_NODES:
        assert shape[dofs.index(f"phi_{node}")] == pytest.approx(0.2)
    assert shape[dofs.index("phi_20")] == 1.0
    assert np.count_nonzero(shape) == 6
    np.testing.assert_allclose(model.load(0.01), model.torque(0.01) * shape + model.f0)
