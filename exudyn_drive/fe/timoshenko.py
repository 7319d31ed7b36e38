"""Shear deformation of a circular (hollow) shaft: the shear coefficient and the Timoshenko patterns.

The Timoshenko element bends in x-y with (v, psi) where psi is the rotation of the cross-section
(no longer dv/dx: the shear strain is gamma = dv/dx - psi).  Its shape functions solve the static
Timoshenko equations on the element exactly (cubic v, quadratic psi, "interdependent
interpolation"; Przemieniecki 1968, ch. 5; Nelson 1980, J. Mech. Design 102, 793-803; Friswell
et al. 2010, Dynamics of Rotating Machines, ch. 5).  With the shear parameter

    Phi = 12 E I / (kappa G A L^2)

the element matrices become those of the Rayleigh element at Phi = 0.  The x-z plane uses the
same patterns with the rotation coordinate's sign flipped (see :mod:`exudyn_drive.fe.beam`).
"""
from __future__ import annotations

import math

import numpy as np


def poisson_ratio(E: float, G: float) -> float:
    """Poisson's ratio nu = E / (2 G) - 1 of an isotropic material."""
    return E / (2.0 * G) - 1.0


def cowper_shear_coefficient(nu: float, diameter_ratio: float) -> float:
    """Shear coefficient kappa of a hollow circular section (Cowper 1966, J. Appl. Mech. 33, 335-340).

        kappa = 6 (1 + nu) (1 + m^2)^2 / ((7 + 6 nu) (1 + m^2)^2 + (20 + 12 nu) m^2),

    m = inner / outer diameter; the expression used for hollow circular shafts in Friswell et al.
    (2010), Dynamics of Rotating Machines, ch. 5 (solid shaft, m = 0: 6 (1 + nu) / (7 + 6 nu),
    0.886 for nu = 0.3).  Defined for an isotropic material, -1 < nu <= 0.5, and 0 <= m < 1;
    outside that ValueError.
    """
    if not (math.isfinite(nu) and -1.0 < nu <= 0.5):
        raise ValueError(f"Poisson's ratio nu = {nu!r} outside (-1, 0.5]")
    if not (math.isfinite(diameter_ratio) and 0.0 <= diameter_ratio < 1.0):
        raise ValueError(f"diameter ratio {diameter_ratio!r} outside [0, 1)")
    m2 = diameter_ratio**2
    r12 = (1.0 + m2) ** 2
    return 6.0 * (1.0 + nu) * r12 / ((7.0 + 6.0 * nu) * r12 + (20.0 + 12.0 * nu) * m2)


def timoshenko_bending_patterns(length: float, phi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Patterns for (v_i, psi_i, v_j, psi_j) of the Timoshenko element with shear parameter ``phi``.

    Returns (stiffness / (E I / L^3), translational mass / (rho A L / 420),
    rotary mass / (rho I / (30 L))), scaled like the Rayleigh patterns of
    :func:`exudyn_drive.fe.beam._bending_patterns` so that phi = 0 gives them back:

    * stiffness  1/(1+Phi) [[12, 6L, -12, 6L], [6L, (4+Phi)L^2, -6L, (2-Phi)L^2], ...];
    * translational mass 1/(2 (1+Phi)^2) [[m1, m2, m3, m4], [m2, m5, -m4, m6], [m3, -m4, m1, -m2],
      [m4, m6, -m2, m5]], m1 = 312 + 588 Phi + 280 Phi^2, m2 = (44 + 77 Phi + 35 Phi^2) L,
      m3 = 108 + 252 Phi + 140 Phi^2, m4 = -(26 + 63 Phi + 35 Phi^2) L,
      m5 = (8 + 14 Phi + 7 Phi^2) L^2, m6 = -(6 + 14 Phi + 7 Phi^2) L^2;
    * rotary mass 1/(1+Phi)^2 [[36, a, -36, a], [a, b, -a, c], [-36, -a, 36, -a], [a, c, -a, b]],
      a = (3 - 15 Phi) L, b = (4 + 5 Phi + 10 Phi^2) L^2, c = (-1 - 5 Phi + 5 Phi^2) L^2

    (Friswell et al. 2010, ch. 5; Nelson 1980).  The gyroscopic matrix of the element is twice
    the rotary pattern's coupling, as for the Rayleigh element (J = 2 I).
    """
    L, p = length, phi
    k = np.array([[12.0, 6 * L, -12.0, 6 * L],
                  [6 * L, (4 + p) * L**2, -6 * L, (2 - p) * L**2],
                  [-12.0, -6 * L, 12.0, -6 * L],
                  [6 * L, (2 - p) * L**2, -6 * L, (4 + p) * L**2]]) / (1.0 + p)
    m1 = 312 + 588 * p + 280 * p**2
    m2 = (44 + 77 * p + 35 * p**2) * L
    m3 = 108 + 252 * p + 140 * p**2
    m4 = -(26 + 63 * p + 35 * p**2) * L
    m5 = (8 + 14 * p + 7 * p**2) * L**2
    m6 = -(6 + 14 * p + 7 * p**2) * L**2
    mt = np.array([[m1, m2, m3, m4],
                   [m2, m5, -m4, m6],
                   [m3, -m4, m1, -m2],
                   [m4, m6, -m2, m5]]) / (2.0 * (1.0 + p) ** 2)
    a = (3 - 15 * p) * L
    b = (4 + 5 * p + 10 * p**2) * L**2
    c = (-1 - 5 * p + 5 * p**2) * L**2
    mr = np.array([[36.0, a, -36.0, a],
                   [a, b, -a, c],
                   [-36.0, -a, 36.0, -a],
                   [a, c, -a, b]]) / (1.0 + p) ** 2
    return k, mt, mr
