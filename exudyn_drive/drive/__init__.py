"""The drive model: coordinates, geometry, subsystems, couplings, mesh, creep, torque, assembly."""
from .model import DriveModel

__all__ = ["DriveModel"]
