"""The scipy peers of the benchmark (solve_ivp with events and restarts) against closed forms."""
import numpy as np
import pytest

from exudyn_drive.drive.excitation import ShortCircuitTorque
from exudyn_drive.drive.gear import BACK_FLANK, CONTACT, GAP
from exudyn_drive.reference.exact import propagate_exact
from exudyn_drive.reference.scipy_peers import compare, gear_force, solve_scipy
from exudyn_drive.reference.system import PiecewiseLinearSystem

NO_TORQUE = ShortCircuitTorque(M_steady=0.0, M0=0.0, Omega=1.0, decay=0.0, phase=0.0)


def one_dof(m=2.0, k=8.0e3, u=1e-3, x0=2e-3):
    """A mass on the mesh spring alone (delta = x), released from x0 at rest."""
    return PiecewiseLinearSystem(M=np.array([[m]]), B=np.zeros((1, 1)), K=np.array([[k]]), c=np.array([1.0]),
                                 k_G=k, b_G=0.0, u_G=u, f_const=np.zeros(1), load_shape=np.zeros(1),
                                 torque=NO_TORQUE, backlash=True, y0=np.array([x0]))


@pytest.mark.parametrize("method", ["Radau", "BDF", "LSODA", "RK45"])
def test_backlash_oscillator_events_match_the_closed_form(method):
    """Released from x0 > 0 at rest (closed form by hand, as in test_exact): contact quarter period
    pi / (2 w), flight u / (x0 w) to the back flank, half a period there, flight back."""
    m, k, u, x0 = 2.0, 8.0e3, 1e-3, 2e-3
    w = np.sqrt(k / m)
    tr = solve_scipy(one_dof(m, k, u=u, x0=x0), 0.1, 1e-3, method, rtol=1e-10)
    t1 = np.pi / (2 * w)
    t2 = t1 + u / (x0 * w)
    t3 = t2 + np.pi / w
    t4 = t3 + u / (x0 * w)
    expect = [(t1, CONTACT, GAP), (t2, GAP, BACK_FLANK), (t3, BACK_FLANK, GAP), (t4, GAP, CONTACT)]
    assert tr.complete and len(tr.events) == 4
    for ev, (te, a, b) in zip(tr.events, expect):
        assert (ev.before, ev.after) == (a, b)
        assert ev.time == pytest.approx(te, abs=1e-8)  # solve_ivp's event location at rtol 1e-10
    x_bf = -u - x0 * np.sin(w * (tr.t - t2))  # amplitude on the back flank
    sel = (tr.t > t2) & (tr.t < t3)
    np.testing.assert_allclose(tr.y[0, sel], x_bf[sel], atol=1e-8 * x0)


def test_compare_measures_the_error_of_a_coarse_run():
    """compare(): a loose rtol gives a larger gear-force and event-time error than a tight one, both
    against the exact propagator, and the mesh force is k_G x on contact (1 DOF: delta = x)."""
    s = one_dof()
    ex = propagate_exact(s, 0.1, 1e-3)
    loose = compare(ex, solve_scipy(s, 0.1, 1e-3, "LSODA", rtol=1e-5), s)
    tight = compare(ex, solve_scipy(s, 0.1, 1e-3, "LSODA", rtol=1e-10), s)
    assert tight["gear_force_rel"] < 1e-6 < loose["gear_force_rel"] < 1e-2
    assert tight["event_time_s"] < loose["event_time_s"]
    F = gear_force(s, ex.y, ex.yd)
    on = s.c @ ex.y >= 0
    np.testing.assert_allclose(F[on], s.k_G * ex.y[0, on])


def test_a_wall_time_cap_ends_the_run_early_and_says_so():
    tr = solve_scipy(one_dof(), 0.1, 1e-3, "RK45", rtol=1e-12, max_wall_s=0.0)
    assert not tr.complete and tr.message.startswith("stopped at t = 0")
    assert tr.t.size == 1
