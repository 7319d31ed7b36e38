"""Swing-twist split, its rates and the unbounded spin angle.

References: scipy's rotations (quaternions, rotation vectors) as an independent implementation;
central finite differences of the angles along an exact rotation history R(t) = Exp(t w) R0.
"""
import math

import numpy as np
from scipy.spatial.transform import Rotation

from exudyn_drive.multibody.ffrf.kinematics import Unwrapper, compose, swing_twist, swing_twist_array


def test_compose_inverts_swing_twist_and_the_twist_is_about_x():
    rng = np.random.default_rng(3)
    for _ in range(20):
        ty, tz, phi = 0.2 * rng.standard_normal(), 0.2 * rng.standard_normal(), rng.uniform(-3, 3)
        R = compose(ty, tz, phi)
        p, a, b, _ = swing_twist(R.tolist())
        assert np.allclose([p, a, b], [phi, ty, tz], atol=1e-12)
        S = R @ Rotation.from_rotvec([-phi, 0, 0]).as_matrix()  # the swing: its axis is perpendicular to x
        assert abs(Rotation.from_matrix(S).as_rotvec()[0]) < 1e-12


def test_rates_are_the_derivatives_of_the_angles():
    R0 = compose(0.05, -0.03, 1.2)
    w = np.array([300.0, 2.0, -1.5])  # spatial angular velocity [rad/s]
    dt = 1e-7
    ang = [swing_twist((Rotation.from_rotvec(s * dt * w).as_matrix() @ R0).tolist())[:3] for s in (-1, 1)]
    fd = (np.array(ang[1]) - np.array(ang[0])) / (2 * dt)
    _, _, _, D = swing_twist(R0.tolist())
    assert np.allclose(np.array(D) @ w, fd, rtol=1e-6, atol=1e-6)
    phi, tau, phid, taud = swing_twist_array(R0[None], w[None])
    assert np.allclose([phid[0], *taud[0]], np.array(D) @ w, rtol=1e-12)
    assert np.isclose(phi[0], 1.2) and np.allclose(tau[0], [0.05, -0.03])


def test_unwrapper_follows_many_turns_from_accepted_states():
    u = Unwrapper(0.0)
    for k in range(1, 2000):
        a = 0.03 * k  # about ten turns
        wrapped = (a + math.pi) % (2 * math.pi) - math.pi
        assert math.isclose(u.value(wrapped), a, abs_tol=1e-9)
        u.accept(wrapped)
