"""The one error type of bad input: raised by the package's own checks, shown as one line by the CLI."""
from __future__ import annotations


class DriveInputError(ValueError):
    """Input that the package refuses (a parameter, an option, an output folder), with a one-line reason.

    The message names what was wrong and what was expected; several problems may come as several
    lines. The command line prints each line and exits with status 2; any other exception is a
    bug and keeps its traceback.
    """


INTERRUPTED = "interrupted (Ctrl-C"  # how the message of a run that a Ctrl-C ended begins


def is_interruption(message: str) -> bool:
    """Whether an incomplete run's message says a Ctrl-C ended it (not the model or the solver)."""
    return message.startswith(INTERRUPTED)
