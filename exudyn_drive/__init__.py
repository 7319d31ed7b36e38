"""exudyn_drive: short-circuit dynamics of a locomotive wheelset drive (matrix reference and Exudyn model)."""
from .api import DriveModel, RunResult, data_file, load_parameters, paper_case, simulate

__all__ = ["DriveModel", "RunResult", "data_file", "load_parameters", "paper_case", "simulate"]
__version__ = "0.1.0"
