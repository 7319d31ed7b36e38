"""Array, scalar (and, in the Exudyn build, symbolic) operations: each law is written once with them."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Ops:
    """The operations a law is written with, so that one definition serves every engine.

    ``where(condition, a, b)`` chooses elementwise, ``const(x)`` makes a constant of the kind the
    law computes with (a float, or an Exudyn symbolic Real), ``exp`` and ``sin`` as their names say.
    `NUMPY` evaluates on arrays, `SCALAR` on Python floats (fast in per-step loops); the Exudyn build
    supplies the symbolic operations for its compiled user functions.
    """

    where: Callable
    const: Callable
    exp: Callable
    sin: Callable


NUMPY = Ops(where=np.where, const=float, exp=np.exp, sin=np.sin)
SCALAR = Ops(where=lambda c, a, b: a if c else b, const=float, exp=math.exp, sin=math.sin)
