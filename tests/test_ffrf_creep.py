"""Creep from the wheel's real kinematics: eq. (19) exactly, the paper's forces at the deviation velocities.

References: the creepage definition s = (r omega - v - w') / v (the circumferential speed of the contact
point against the vehicle speed, Kalker/Polach), drive/creep.py's eq. (20)-(24) for the force law.
"""
import numpy as np
from scipy.spatial.transform import Rotation

from exudyn_drive.multibody.ffrf.creep import WheelCreep, rolling_spin
from exudyn_drive.multibody.ffrf.kinematics import compose


def test_steady_rolling_has_creepage_s0_and_the_static_creep_force(model):
    ct = model.contacts[0]
    wc = WheelCreep(ct, None)
    A = compose(0.0, 0.0, 1.3)
    f = wc.forces(A.tolist(), [0.0, 0.0, 0.0], (A @ [wc.spin, 0, 0]).tolist())
    assert np.allclose(f, ct.applied_static_load, rtol=1e-12, atol=1e-9)
    assert np.isclose(rolling_spin(ct) * ct.r / ct.v - 1.0, ct.s0, rtol=1e-12)


def test_creepage_is_the_contact_points_slip_and_tilts_are_seen_non_rotating(model):
    ct = model.contacts[1]
    for law in (None, model.law):
        wc = WheelCreep(ct, law)
        # a wheel turning 3 % faster than rolling at s0, moving forward at 0.4 m/s, tilting at (2, -1) rad/s
        tau, tau_dot, phi_dot = np.array([2e-3, -1e-3]), np.array([2.0, -1.0]), 1.03 * wc.spin
        A = compose(*tau, 0.7)
        dt = 1e-7
        Ap = compose(*(tau + dt * tau_dot), 0.7 + dt * phi_dot)
        W = Rotation.from_matrix(Ap @ A.T).as_rotvec() / dt  # the spatial angular velocity of that motion
        v = np.array([0.01, 0.0, 0.4])
        dev = wc.deviation_velocities(A.tolist(), v, W)
        assert np.allclose(dev[3:], [phi_dot - wc.spin, *tau_dot], rtol=1e-5)
        s = (ct.r * phi_dot - ct.v - v[2]) / ct.v  # eq. (19) in total velocities
        assert np.isclose(ct.creepage(dev), s, rtol=1e-5)
        assert np.allclose(wc.forces(A.tolist(), v, W), ct.applied_forces(dev, law), rtol=1e-9)
