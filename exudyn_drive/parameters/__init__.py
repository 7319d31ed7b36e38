"""Drive parameters: schema (frozen dataclasses), units, loader and checks."""
from .load import DEFAULT_FILE, PAPER_LIKE_FILE, ParameterError, data_file, load_parameters, parameter_table
from .schema import DriveParameters

__all__ = ["DEFAULT_FILE", "PAPER_LIKE_FILE", "DriveParameters", "ParameterError", "data_file",
           "load_parameters", "parameter_table"]
