"""Motor torque before and during the short circuit, eq. (33)-(35).

M(t) = M(s0, v) - M_C(t), M(s0, v) = 2 mu(s0, v) N0 r omega_W / omega_M   (eq. 33)
M_C(t) = M(s0, v) H(t) + M0 exp(-D Omega t) sin(Omega (t - dt))          (eq. 34)
so for t >= 0, M(t) = -M0 exp(-D Omega t) sin(Omega (t - dt)); the phase Omega dt that makes
M(t) continuous at t = 0 satisfies M0 sin(Omega dt) = M(s0, v) (docs/parameters.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DriveInputError, finite_number
from ..parameters.schema import DriveParameters
from . import dofs
from .ops import NUMPY, Ops


@dataclass(frozen=True)
class ShortCircuitTorque:
    """The motor air-gap torque M(t) [N m], rotor sense (paper, eq. 33-34)."""

    M_steady: float  # M(s0, v)
    M0: float
    Omega: float  # rad/s
    decay: float  # D Omega, 1/s
    phase: float  # Omega dt, rad

    @classmethod
    def from_parameters(cls, p: DriveParameters, mu0: float, phase: float | str | None = None) -> "ShortCircuitTorque":
        op, g, sc = p.operating_point, p.gear, p.short_circuit
        M_steady = 2.0 * mu0 * op.N0 * p.wheel_rail.r * g.r_P / g.r_G  # omega_W / omega_M = r_P / r_G
        M0 = sc.amplitude_ratio * M_steady
        phase = sc.phase if phase is None else phase
        if not (phase == "continuous" or finite_number(phase)):
            raise DriveInputError(f"phase = {phase!r}: expected the fault's phase Omega dt, a finite angle in rad, "
                                  "or 'continuous'")
        if phase == "continuous":
            if M0 < abs(M_steady):
                raise DriveInputError(f"key 'short_circuit.amplitude_ratio' = {sc.amplitude_ratio}: "
                                      "a continuous torque needs M0 >= M(s0, v), expected a ratio >= 1")
            phase = float(np.arcsin(M_steady / M0)) if M0 > 0 else 0.0
        return cls(M_steady=M_steady, M0=M0, Omega=2 * np.pi * sc.frequency, decay=sc.decay, phase=float(phase))

    def fault_torque(self, t, ops: Ops = NUMPY):
        """M(t) for t >= 0, eq. (33)-(34): -M0 exp(-D Omega t) sin(Omega t - Omega dt)."""
        c = ops.const
        return c(-self.M0) * ops.exp(c(-self.decay) * t) * ops.sin(c(self.Omega) * t - c(self.phase))

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """M(t): the steady torque for t < 0, eq. (33)-(34) for t >= 0."""
        t = np.asarray(t, dtype=float)
        return np.where(t < 0, self.M_steady, self.fault_torque(t))


def torque_load_shape() -> np.ndarray:
    """Eq. (35): f_M(t) = M(t) * shape; 1/5 on phi_6 ... phi_10 and 1 on phi_20."""
    shape = np.zeros(dofs.N_DOF)
    for node in dofs.PACKET_NODES:
        shape[dofs.index(f"phi_{node}")] = 1.0 / 5.0
    shape[dofs.index("phi_20")] = 1.0
    return shape
