"""Beam elements of a circular (hollow) shaft, Rayleigh or Timoshenko: 2 nodes, 6 coordinates per node.

Node coordinates, shaft-local frame with x along the axis: q = [u, v, w, phi, theta, psi].
Element coordinates are [q_i, q_j] (12 entries).

* axial (u) and torsion (phi): linear shape functions, consistent mass (Przemieniecki 1968, ch. 11);
* bending in x-y with (v, psi), dv/dx = +psi, and in x-z with (w, theta), dw/dx = -theta:
  Euler-Bernoulli Hermite stiffness, consistent translational mass and the consistent
  rotary-inertia mass of a Rayleigh beam (Przemieniecki 1968; Nelson & McVaugh 1976;
  Friswell et al. 2010, ch. 5).  The x-z matrices are the x-y ones with the sign of the rotation
  coordinates flipped, ``T = diag(1, -1, 1, -1)``, because theta = -dw/dx;
* gyroscopic matrix for unit spin about +x (Nelson & McVaugh 1976; Friswell et al. 2010, ch. 5),
  sign convention as in :mod:`exudyn_drive.fe.rigid`: ``M q'' + Omega G q' + K q = f``;
* ``Section(..., shear=True)``: the Timoshenko element (shear deformation, rotary inertia,
  gyroscopic matrix) of :mod:`exudyn_drive.fe.timoshenko`; psi, theta are then the rotations of
  the cross-section.  ``shear=False`` (the default) is the Rayleigh element, unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..errors import DriveInputError
from .timoshenko import cowper_shear_coefficient, poisson_ratio, timoshenko_bending_patterns

# Element-coordinate indices (12 per element) of each sub-problem, in the order used below.
_AXIAL = [0, 6]                 # u_i, u_j
_TORSION = [3, 9]               # phi_i, phi_j
_XY = [1, 5, 7, 11]             # v_i, psi_i, v_j, psi_j
_XZ = [2, 4, 8, 10]             # w_i, theta_i, w_j, theta_j
_FLIP = np.diag([1.0, -1.0, 1.0, -1.0])  # x-y pattern -> x-z pattern (theta = -dw/dx)


def _positive(name: str, value: float) -> None:
    try:
        ok = math.isfinite(float(value)) and float(value) > 0.0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise DriveInputError(f"{name} must be positive and finite, got {value!r}")


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material: Young's modulus E, shear modulus G (Pa), density (kg/m^3)."""

    E: float
    G: float
    density: float

    def __post_init__(self) -> None:
        for name in ("E", "G", "density"):
            _positive(name, getattr(self, name))


@dataclass(frozen=True)
class Section:
    """Uniform circular (optionally hollow) shaft element; ``shear=True``: Timoshenko, else Rayleigh.

    The Timoshenko element needs the shear coefficient of Cowper's expression
    (:func:`exudyn_drive.fe.timoshenko.cowper_shear_coefficient`, the one Friswell et al. 2010,
    ch. 5, use for hollow circular shafts), defined only for a Poisson's ratio
    nu = E / (2 G) - 1 in (-1, 0.5]; a section with shear=True outside it is refused.
    """

    length: float
    outer_diameter: float
    material: Material
    inner_diameter: float = 0.0
    shear: bool = False

    def __post_init__(self) -> None:
        _positive("length", self.length)
        _positive("outer_diameter", self.outer_diameter)
        if not (math.isfinite(float(self.inner_diameter))
                and 0.0 <= self.inner_diameter < self.outer_diameter):
            raise DriveInputError("inner_diameter must satisfy 0 <= inner_diameter < outer_diameter, "
                                  f"got {self.inner_diameter!r}")
        if not isinstance(self.material, Material):
            raise DriveInputError(f"material must be a Material, got {self.material!r}")
        if not isinstance(self.shear, bool):
            raise DriveInputError(f"shear must be True (Timoshenko) or False (Rayleigh), got {self.shear!r}")
        if self.shear:
            nu = poisson_ratio(self.material.E, self.material.G)
            if not -1.0 < nu <= 0.5:
                raise DriveInputError(
                    f"shear=True: the shear coefficient is undefined for E = {self.material.E:g} Pa, "
                    f"G = {self.material.G:g} Pa (Poisson's ratio E/(2G) - 1 = {nu:.4g}, expected in (-1, 0.5])")

    @property
    def area(self) -> float:
        """Cross-section area pi (Do^2 - Di^2) / 4."""
        return math.pi * (self.outer_diameter**2 - self.inner_diameter**2) / 4.0

    @property
    def second_moment(self) -> float:
        """Second moment of area about a diameter, pi (Do^4 - Di^4) / 64."""
        return math.pi * (self.outer_diameter**4 - self.inner_diameter**4) / 64.0

    @property
    def polar_moment(self) -> float:
        """Polar moment of area J = 2 I (also the torsion constant of a circular tube)."""
        return 2.0 * self.second_moment

    @property
    def shear_coefficient(self) -> float:
        """kappa of Cowper's expression for this section and material (whether or not shear is on)."""
        try:
            return cowper_shear_coefficient(poisson_ratio(self.material.E, self.material.G),
                                            self.inner_diameter / self.outer_diameter)
        except ValueError as exc:
            raise DriveInputError(f"shear coefficient undefined: {exc}") from None

    @property
    def shear_parameter(self) -> float:
        """Phi = 12 E I / (kappa G A L^2) with shear on, 0 for the Rayleigh element."""
        if not self.shear:
            return 0.0
        mat = self.material
        return 12.0 * mat.E * self.second_moment / (self.shear_coefficient * mat.G * self.area * self.length**2)


def _bending_patterns(length: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hermite patterns for (v_i, psi_i, v_j, psi_j), dv/dx = psi (Przemieniecki 1968, ch. 5, 11).

    Returns (stiffness / (EI/L^3), translational mass / (rho A L / 420),
    rotary mass / (rho I / (30 L))), the last being  int N'^T N' dx  times 30 L.
    """
    L = length
    k = np.array([[12, 6 * L, -12, 6 * L],
                  [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                  [-12, -6 * L, 12, -6 * L],
                  [6 * L, 2 * L**2, -6 * L, 4 * L**2]], dtype=float)
    mt = np.array([[156, 22 * L, 54, -13 * L],
                   [22 * L, 4 * L**2, 13 * L, -3 * L**2],
                   [54, 13 * L, 156, -22 * L],
                   [-13 * L, -3 * L**2, -22 * L, 4 * L**2]], dtype=float)
    mr = np.array([[36, 3 * L, -36, 3 * L],
                   [3 * L, 4 * L**2, -3 * L, -L**2],
                   [-36, -3 * L, 36, -3 * L],
                   [3 * L, -L**2, -3 * L, 4 * L**2]], dtype=float)
    return k, mt, mr


def beam_matrices(section: Section) -> tuple[np.ndarray, np.ndarray]:
    """(12, 12) mass and stiffness (M, K) of the section: Timoshenko if ``section.shear``, else Rayleigh."""
    return timoshenko_beam_matrices(section) if section.shear else rayleigh_beam_matrices(section)


def _assemble(section: Section, kb: np.ndarray, mb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axial, torsion and the two bending planes of one element into (12, 12) M, K."""
    L, mat = section.length, section.material
    A, J, rho = section.area, section.polar_moment, mat.density
    bar_k = np.array([[1.0, -1.0], [-1.0, 1.0]]) / L
    bar_m = np.array([[2.0, 1.0], [1.0, 2.0]]) * L / 6.0
    M = np.zeros((12, 12))
    K = np.zeros((12, 12))
    K[np.ix_(_AXIAL, _AXIAL)] = mat.E * A * bar_k
    M[np.ix_(_AXIAL, _AXIAL)] = rho * A * bar_m
    K[np.ix_(_TORSION, _TORSION)] = mat.G * J * bar_k
    M[np.ix_(_TORSION, _TORSION)] = rho * J * bar_m
    K[np.ix_(_XY, _XY)] = kb
    M[np.ix_(_XY, _XY)] = mb
    K[np.ix_(_XZ, _XZ)] = _FLIP @ kb @ _FLIP
    M[np.ix_(_XZ, _XZ)] = _FLIP @ mb @ _FLIP
    return M, K


def timoshenko_beam_matrices(section: Section) -> tuple[np.ndarray, np.ndarray]:
    """(12, 12) mass and stiffness (M, K) of the Timoshenko element (shear parameter of the section,
    computed with shear on whatever ``section.shear`` says); axial and torsion as the Rayleigh element."""
    L, mat = section.length, section.material
    phi = section.shear_parameter if section.shear else _shear_on(section).shear_parameter
    kb, mt, mr = timoshenko_bending_patterns(L, phi)
    kb = mat.E * section.second_moment / L**3 * kb
    mb = mat.density * section.area * L / 420.0 * mt + mat.density * section.second_moment / (30.0 * L) * mr
    return _assemble(section, kb, mb)


def _shear_on(section: Section) -> Section:
    return Section(section.length, section.outer_diameter, section.material, section.inner_diameter, shear=True)


def rayleigh_beam_matrices(section: Section) -> tuple[np.ndarray, np.ndarray]:
    """Return the (12, 12) mass and stiffness matrices (M, K) of a Rayleigh shaft element
    (whatever ``section.shear`` says; :func:`beam_matrices` follows it).

    Axial rod EA/L [[1,-1],[-1,1]], rho A L/6 [[2,1],[1,2]]; torsion GJ/L [[1,-1],[-1,1]],
    rho J L/6 [[2,1],[1,2]]; bending EI/L^3 (Hermite), rho A L/420 (consistent) plus
    rho I/(30 L) (rotary inertia) in both planes (Przemieniecki 1968; Nelson & McVaugh 1976).
    """
    L, mat = section.length, section.material
    kb, mt, mr = _bending_patterns(L)
    kb = mat.E * section.second_moment / L**3 * kb
    mb = mat.density * section.area * L / 420.0 * mt + mat.density * section.second_moment / (30.0 * L) * mr
    return _assemble(section, kb, mb)


def beam_gyroscopic_matrix(section: Section) -> np.ndarray:
    """Return the (12, 12) skew-symmetric gyroscopic matrix for unit spin about +x
    (Timoshenko shape functions if ``section.shear``, the Rayleigh ones otherwise).

    From the kinetic-energy term -rho J Omega int theta (dpsi/dt) dx, psi = dv/dx, theta = -dw/dx:
    G = 2 rho I (B_theta^T B_psi - B_psi^T B_theta) integrated over the element, i.e. the
    x-y/x-z coupling blocks +-(2 rho I / (30 L)) P T with P the rotary-inertia pattern
    (Nelson & McVaugh 1976; Friswell et al. 2010, ch. 5, axes renamed).  For a rigid tilt the
    coupling is +rho J L on G[theta, psi], matching :meth:`Disc.gyroscopic_matrix`.
    """
    L = section.length
    if section.shear:
        _, _, pattern = timoshenko_bending_patterns(L, section.shear_parameter)
    else:
        _, _, pattern = _bending_patterns(L)
    block = 2.0 * section.material.density * section.second_moment / (30.0 * L) * pattern @ _FLIP
    G = np.zeros((12, 12))
    G[np.ix_(_XY, _XZ)] = block       # rows v, psi; columns w, theta
    G[np.ix_(_XZ, _XY)] = -block.T    # rows w, theta; columns v, psi
    return G
