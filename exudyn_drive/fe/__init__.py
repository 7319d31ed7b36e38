"""In-house finite elements for shafts: Rayleigh beam elements, rigid discs, point springs.

Node coordinates in the shaft-local frame (x = axis): [u, v, w, phi, theta, psi];
dv/dx = psi, dw/dx = -theta; spin Omega about +x; ``M q'' + (D + Omega G) q' + K q = f``.
"""
from .beam import Material, Section, beam_gyroscopic_matrix, rayleigh_beam_matrices
from .rigid import Disc, cross_matrix, rigid_mass_matrix
from .shaft import DOF_NAMES, PointSpring, Shaft, ShaftMatrices, dof

__all__ = [
    "DOF_NAMES", "Disc", "Material", "PointSpring", "Section", "Shaft", "ShaftMatrices",
    "beam_gyroscopic_matrix", "cross_matrix", "dof", "rayleigh_beam_matrices", "rigid_mass_matrix",
]
