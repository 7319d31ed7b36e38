"""The one error type of bad input: raised by the package's own checks, shown as one line by the CLI."""
from __future__ import annotations


class DriveInputError(ValueError):
    """Input that the package refuses (a parameter, an option, an output folder), with a one-line reason.

    The message names what was wrong and what was expected; several problems may come as several
    lines. The command line prints each line and exits with status 2; any other exception is a
    bug and keeps its traceback.
    """
