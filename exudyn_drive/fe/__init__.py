"""In-house finite elements for shafts: Rayleigh and Timoshenko beam elements, rigid discs,
supports (point springs, bearings, fixed coordinates), modes with whirl, Campbell diagrams.

Node coordinates in the shaft-local frame (x = axis): [u, v, w, phi, theta, psi];
dv/dx = psi, dw/dx = -theta (Rayleigh); spin Omega about +x; ``M q'' + (D + Omega G) q' + K q = f``.
"""
from .beam import (Material, Section, beam_gyroscopic_matrix, beam_matrices, rayleigh_beam_matrices,
                   timoshenko_beam_matrices)
from .campbell import Campbell, CriticalSpeed, campbell
from .modal import Modes, complex_modes, mac, rotor_modes
from .rigid import Disc, cross_matrix, rigid_mass_matrix
from .shaft import DOF_NAMES, Shaft, ShaftMatrices, ShaftSystem, dof
from .supports import Bearing, PointSpring, clamped, pinned
from .timoshenko import cowper_shear_coefficient

__all__ = [
    "Bearing", "Campbell", "CriticalSpeed", "DOF_NAMES", "Disc", "Material", "Modes", "PointSpring", "Section",
    "Shaft", "ShaftMatrices", "ShaftSystem", "beam_gyroscopic_matrix", "beam_matrices", "campbell", "clamped",
    "complex_modes", "cowper_shear_coefficient", "cross_matrix", "dof", "mac", "pinned", "rayleigh_beam_matrices",
    "rigid_mass_matrix", "rotor_modes", "timoshenko_beam_matrices",
]
