"""The one error type of bad input (raised by the package's own checks, shown as one line by the CLI), and the
checks' shared test of "a number"."""
from __future__ import annotations

import math
import numbers
import sys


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


def finite_number(x) -> bool:
    """The input checks' test of "a number": a finite real (int, float, numpy's; not a bool) that converts to a
    float (a 400-digit integer does not)."""
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        return False
    if isinstance(x, numbers.Integral):
        return abs(int(x)) <= sys.float_info.max
    return math.isfinite(float(x))
