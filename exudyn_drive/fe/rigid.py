"""Rigid bodies attached to shaft nodes: cross-product operator, rigid mass matrix, discs.

Node coordinates (shaft-local frame, x = shaft axis): q = [u, v, w, phi, theta, psi],
translations along x, y, z and small rotations about x, y, z.

Gyroscopic sign convention (used here and in :func:`exudyn_drive.fe.beam.beam_gyroscopic_matrix`):
the spin speed Omega is positive about +x (right hand).  The equations of motion read
``M q'' + Omega G q' + K q = f`` with, for a disc of polar inertia Ip,
``G[theta, psi] = +Ip`` and ``G[psi, theta] = -Ip``.  This follows from the angular momentum
``H = Ip Omega e_x'`` of the tilted disc, ``e_x' = e_x + (0, theta, psi) x e_x = (1, psi, -theta)``:
``dH/dt`` gives the moments ``M_y = Id theta'' + Ip Omega psi'`` and
``M_z = Id psi'' - Ip Omega theta'`` (cf. Friswell et al. 2010, ch. 3 and ch. 5, with their axis z renamed x).
With it, forward whirl (orbit turning with the spin, from +y towards +z) stiffens with speed.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..errors import DriveInputError

THETA, PSI = 4, 5  # local indices of the rotations about y and z in a node's 6 coordinates


def cross_matrix(r: np.ndarray) -> np.ndarray:
    """Return the (3, 3) skew matrix R with ``R @ a == np.cross(r, a)``."""
    x, y, z = np.asarray(r, dtype=float).reshape(3)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def rigid_mass_matrix(mass: float, inertia: np.ndarray) -> np.ndarray:
    """Return diag(m E3, I): (6, 6) mass matrix of a rigid body, coordinates at its centre.

    ``inertia`` is the (3, 3) inertia tensor about the centre of mass (symmetric).
    """
    inertia = np.asarray(inertia, dtype=float)
    if inertia.shape != (3, 3):
        raise ValueError(f"inertia must be a (3, 3) array, got shape {inertia.shape}")
    if not np.allclose(inertia, inertia.T, rtol=1e-12, atol=0.0):
        raise ValueError("inertia must be symmetric")
    if not (math.isfinite(mass) and mass > 0.0):
        raise ValueError(f"mass must be positive and finite, got {mass!r}")
    m = np.zeros((6, 6))
    m[:3, :3] = mass * np.eye(3)
    m[3:, 3:] = inertia
    return m


@dataclass(frozen=True)
class Disc:
    """Rigid, axisymmetric disc at a shaft node (0-based), centre on the shaft axis.

    ``polar_inertia`` is about the shaft axis x, ``transverse_inertia`` about a diameter.
    """

    node: int
    mass: float
    polar_inertia: float
    transverse_inertia: float

    def __post_init__(self) -> None:
        if int(self.node) != self.node or self.node < 0:
            raise DriveInputError(f"Disc: node must be a non-negative integer, got {self.node!r}")
        for name in ("mass", "polar_inertia", "transverse_inertia"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise DriveInputError(f"Disc at node {self.node}: {name} must be non-negative and finite, "
                                      f"got {value!r}")

    @classmethod
    def from_geometry(cls, node: int, *, outer_diameter: float, thickness: float, density: float,
                      inner_diameter: float = 0.0) -> "Disc":
        """Annular cylinder (all sizes by name, m and kg/m^3): m = rho pi (Ro^2 - Ri^2) t,
        Ip = m (Ro^2 + Ri^2) / 2, Id = m (3 (Ro^2 + Ri^2) + t^2) / 12 (thick hollow cylinder,
        e.g. Friswell et al. 2010, ch. 5)."""
        for name, value in (("outer_diameter", outer_diameter), ("thickness", thickness),
                            ("density", density)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise DriveInputError(f"Disc.from_geometry: {name} must be positive and finite, got {value!r}")
        if not (isinstance(inner_diameter, (int, float)) and 0.0 <= inner_diameter < outer_diameter):
            raise DriveInputError(f"Disc.from_geometry: inner_diameter must satisfy 0 <= inner_diameter < "
                                  f"outer_diameter = {outer_diameter!r}, got {inner_diameter!r}")
        ro2, ri2 = (outer_diameter / 2.0) ** 2, (inner_diameter / 2.0) ** 2
        m = density * math.pi * (ro2 - ri2) * thickness
        return cls(node, m, m * (ro2 + ri2) / 2.0, m * (3.0 * (ro2 + ri2) + thickness**2) / 12.0)

    def mass_matrix(self) -> np.ndarray:
        """(6, 6) mass matrix diag(m, m, m, Ip, Id, Id)."""
        m, ip, idd = self.mass, self.polar_inertia, self.transverse_inertia
        return np.diag([m, m, m, ip, idd, idd])

    def gyroscopic_matrix(self) -> np.ndarray:
        """(6, 6) skew gyroscopic matrix for unit spin about +x: G[theta, psi] = +Ip = -G[psi, theta]."""
        g = np.zeros((6, 6))
        g[THETA, PSI] = self.polar_inertia
        g[PSI, THETA] = -self.polar_inertia
        return g
