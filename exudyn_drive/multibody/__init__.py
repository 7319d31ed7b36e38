"""The Exudyn multibody engine: the drive assembled by Exudyn from bodies, connectors and loads."""
from .items import DriveItems
from .options import BuildOptions
from .system import ExudynDrive, add_drive, build_exudyn

__all__ = ["BuildOptions", "DriveItems", "ExudynDrive", "add_drive", "build_exudyn"]
