"""Wheel-rail creep from the wheels' real kinematics (eq. 18-24 with the wheel's actual spin).

The creepage is the wheel's circumferential speed at the contact point against the vehicle speed
v, s = (r phi' - v - w') / v: phi' the wheel's twist rate (its absolute spin, `kinematics`), w' the
forward velocity of its centre relative to the bogie frame (the vehicle moves at the constant v:
the locomotive's mass). This is eq. (19) exactly, s = s0 + (r (phi' - Omega_W) - w') / v with Omega_W =
v (1 + s0) / r the steady rolling spin, so `CreepContact.forces` of drive/creep.py takes the
deviation velocities [u', v', w', phi' - Omega_W, theta', psi'] (tilt rates of the swing, seen from
the non-rotating frame) and gives the paper's force vector, linearized (eq. 22) or with the full
mu(s, v) (eq. 18). The wheel load N0 stays out as in the other engines. Force and moment act on the
wheel's cross-section (S components).
"""
from __future__ import annotations

import numpy as np

from ...drive.creep import AdhesionLaw, CreepContact
from .kinematics import swing_twist


def rolling_spin(contact: CreepContact) -> float:
    """The wheel's steady spin at creepage s0 [rad/s]: v (1 + s0) / r."""
    return contact.v * (1.0 + contact.s0) / contact.r


class WheelCreep:
    """The creep force and moment on one wheel from its marker state (pure Python per evaluation)."""

    def __init__(self, contact: CreepContact, law: AdhesionLaw | None, static: bool = False):
        self.contact, self.law, self.static = contact, law, static
        self.spin = 0.0 if static else rolling_spin(contact)
        self.f_static = [float(v) for v in contact.applied_static_load]
        self.B = contact.B_bar
        self.boost = 1.0  # creep damping factor (the static build's relaxation)

    def deviation_velocities(self, A, v, w) -> np.ndarray:
        """[u', v', w', phi' - Omega_W, theta', psi'] of the wheel (node frame S = global)."""
        _, _, _, D = swing_twist(A)
        w = [float(x) for x in w]
        rates = [D[i][0] * w[0] + D[i][1] * w[1] + D[i][2] * w[2] for i in range(3)]
        return np.array([float(v[0]), float(v[1]), float(v[2]), rates[0] - self.spin, rates[1], rates[2]])

    def forces(self, A, v, w) -> list[float]:
        """(6,) force and moment on the wheel (S components); in the static build (nothing spins) the static
        f_0 with the linear creep damping on the wheel's velocities (it damps the relaxation)."""
        dev = self.deviation_velocities(A, v, w)
        if self.static:
            return [float(x) for x in self.f_static - self.boost * (self.B @ dev)]
        f = self.contact.forces(dev, self.law)
        if self.boost != 1.0:
            f = f - (self.boost - 1.0) * (self.B @ dev)
        f[1] = 0.0  # the wheel load N0 is carried by the vehicle (CreepContact.applied_static_load)
        return [float(x) for x in f]
