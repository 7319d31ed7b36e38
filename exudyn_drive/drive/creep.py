"""Wheel-rail creep forces, eq. (18)-(26), with a pluggable adhesion characteristic mu(s, v).

Default characteristic: Polach, Wear 258 (2005) 992-1000, with the speed-dependent friction
coefficient mu = mu_0 [(1 - A) exp(-B w) + A], w = s v the slip velocity, and
mu(s) = (2 mu / pi) [k_A eps / (1 + (k_A eps)^2) + arctan(k_S eps)],
eps = (2/3) C pi a^2 b s / (Q mu), C = (3/8) (G / a) C11 (docs/parameters.md).

Lateral and spin coefficients from Kalker's linear theory, b_ij = f_ij / v with f11 = G a b C11,
f22 = G a b C22, f23 = G (ab)^1.5 C23, f33 = G (ab)^2 C33 (v in m/s).
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from ..parameters.schema import DriveParameters, PolachSet, WheelRail


class AdhesionLaw(Protocol):
    """A longitudinal adhesion characteristic: mu(s, v) and its slope d mu / d s."""

    def mu(self, s: np.ndarray | float, v: float) -> np.ndarray: ...

    def dmu_ds(self, s: np.ndarray | float, v: float) -> np.ndarray: ...


@dataclass(frozen=True)
class PolachAdhesion:
    """Polach's adhesion characteristic (2005); odd in the creepage s."""

    k_A: float
    k_S: float
    mu_0: float
    A: float
    B: float
    a: float
    b: float
    G: float
    C11: float
    Q: float

    @classmethod
    def from_parameters(cls, ps: PolachSet, wr: WheelRail, N0: float) -> "PolachAdhesion":
        return cls(ps.k_A, ps.k_S, ps.mu_0, ps.A, ps.B, wr.a, wr.b, wr.G, wr.C11, N0)

    @property
    def _K(self) -> float:
        C = 3.0 / 8.0 * self.G / self.a * self.C11
        return 2.0 / 3.0 * C * np.pi * self.a**2 * self.b / self.Q

    def friction(self, s: np.ndarray | float, v: float) -> np.ndarray:
        """The speed-dependent friction coefficient mu(w), w = |s| v."""
        w = np.abs(np.asarray(s, dtype=float)) * v
        return self.mu_0 * ((1.0 - self.A) * np.exp(-self.B * w) + self.A)

    def mu(self, s: np.ndarray | float, v: float) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        f = self.friction(s, v)
        eps = self._K * np.abs(s) / f
        ka, ks = self.k_A * eps, self.k_S * eps
        return np.sign(s) * 2.0 * f / np.pi * (ka / (1.0 + ka**2) + np.arctan(ks))

    def dmu_ds(self, s: np.ndarray | float, v: float) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        sa = np.abs(s)
        f = self.friction(s, v)
        df = -self.mu_0 * (1.0 - self.A) * self.B * v * np.exp(-self.B * sa * v)
        eps = self._K * sa / f
        deps = self._K / f - self._K * sa * df / f**2
        ka, ks = self.k_A * eps, self.k_S * eps
        g = ka / (1.0 + ka**2) + np.arctan(ks)
        dg = self.k_A * (1.0 - ka**2) / (1.0 + ka**2) ** 2 + self.k_S / (1.0 + ks**2)
        return 2.0 / np.pi * (df * g + f * dg * deps)

    def maximum(self, v: float) -> tuple[float, float]:
        """(s_max, mu_max): the adhesion maximum at speed v [m/s]."""
        from scipy.optimize import minimize_scalar

        res = minimize_scalar(lambda x: -self.mu(10.0**x, v), bounds=(-5.0, np.log10(0.5)), method="bounded",
                              options={"xatol": 1e-10})
        s = 10.0**res.x
        return float(s), float(self.mu(s, v))


def creep_coefficient_b11(law: AdhesionLaw, s: float, v: float, N0: float) -> float:
    """b11 of eq. (22) at creepage s: N0 d mu / d s / v [N s/m] (v in m/s; the paper's 3.6 / v has km/h)."""
    return float(N0 * law.dmu_ds(s, v) / v)


def adhesion_law(p: DriveParameters) -> PolachAdhesion:
    """The adhesion characteristic the parameters select (Polach, dry or wet set)."""
    return PolachAdhesion.from_parameters(p.adhesion.active, p.wheel_rail, p.operating_point.N0)


@dataclass(frozen=True)
class CreepContact:
    """Creep forces of one wheel (node 28 or 30) at the operating point (s0, v, N0).

    Forces act on the wheel node in its frame (parallel to S) as the rail's force at the
    contact point (0, -r, 0), eq. (20): f = [-A, N, T, -T r, -M, -A r].
    """

    node: int
    r: float
    N0: float
    s0: float
    v: float
    mu0: float
    b11: float
    b22: float
    b23: float
    b33: float

    @classmethod
    def from_parameters(cls, p: DriveParameters, node: int, law: AdhesionLaw | None = None,
                        s0: float | None = None, v: float | None = None) -> "CreepContact":
        law = law or adhesion_law(p)
        op, wr = p.operating_point, p.wheel_rail
        s0 = op.s0 if s0 is None else s0
        v = op.speed if v is None else v
        N0 = op.N0
        ab = wr.a * wr.b
        return cls(node=node, r=wr.r, N0=N0, s0=s0, v=v, mu0=float(law.mu(s0, v)),
                   b11=creep_coefficient_b11(law, s0, v, N0),
                   b22=wr.G * ab * wr.C22 / v, b23=wr.G * ab**1.5 * wr.C23 / v, b33=wr.G * ab**2 * wr.C33 / v)

    @property
    def B_bar(self) -> np.ndarray:
        """The 6 x 6 creep damping matrix of eq. (24)."""
        r, b11, b22, b23, b33 = self.r, self.b11, self.b22, self.b23, self.b33
        return np.array([
            [b22, 0, 0, 0, b23, r * b22],
            [0, 0, 0, 0, 0, 0],
            [0, 0, b11, -r * b11, 0, 0],
            [0, 0, -r * b11, r**2 * b11, 0, 0],
            [-b23, 0, 0, 0, b33, -r * b23],
            [r * b22, 0, 0, 0, r * b23, r**2 * b22],
        ])

    @property
    def f0_bar(self) -> np.ndarray:
        """Static creep force vector of eq. (24)."""
        return np.array([0.0, self.N0, self.mu0 * self.N0, -self.mu0 * self.N0 * self.r, 0.0, 0.0])

    @property
    def applied_static_load(self) -> np.ndarray:
        """f0_bar as the drive feels it: without the wheel load N0.

        The vertical N0 at the contact is carried by the vehicle weight through the primary
        suspension (not modelled): it balances and shifts nothing, so it stays out of the drive's
        load vector (docs/model.md sect. 6). Every engine uses this, not `f0_bar`.
        """
        f = self.f0_bar.copy()
        f[1] = 0.0
        return f

    def applied_forces(self, qd_node: np.ndarray, law: AdhesionLaw | None = None) -> np.ndarray:
        """`forces` without the wheel load N0 (see `applied_static_load`)."""
        f = self.forces(qd_node, law)
        f[1] = 0.0
        return f

    def damping_at(self, qd_node: np.ndarray, law: AdhesionLaw) -> np.ndarray:
        """-d f / d q' of the full law at the current creepage: B_bar with b11(s) (eq. 22, 24)."""
        s = float(self.creepage(np.asarray(qd_node)))
        return replace(self, b11=creep_coefficient_b11(law, s, self.v, self.N0)).B_bar

    def creepage(self, qd_node: np.ndarray) -> np.ndarray:
        """s_i of eq. (19) from the wheel node velocities (6,) or (6, nt)."""
        return self.s0 + (self.r * qd_node[3] - qd_node[2]) / self.v

    def forces(self, qd_node: np.ndarray, law: AdhesionLaw | None = None) -> np.ndarray:
        """Creep force vector f_i of eq. (20) from the wheel node velocities.

        With ``law`` None the longitudinal force is linearized (eq. 22); with a law it is
        the full mu(s_i, v) N0 of eq. (18). Lateral and spin parts are linear (eq. 18).
        """
        ud, _, _, _, thd, psd = qd_node[:6]
        A = self.b22 * (ud + self.r * psd) + self.b23 * thd
        M = -self.b23 * (ud + self.r * psd) + self.b33 * thd
        if law is None:
            T = self.mu0 * self.N0 + self.b11 * (self.r * qd_node[3] - qd_node[2])
        else:
            T = law.mu(self.creepage(qd_node), self.v) * self.N0
        return np.array([-A, np.full_like(np.asarray(A, dtype=float), self.N0), T, -T * self.r, -M, -A * self.r])
