"""What a reference solver returns: sampled states and the mesh events it located."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..drive.gear import MeshEvent


@dataclass(frozen=True, eq=False)
class Trajectory:
    """States y(t), y'(t) of a `PiecewiseLinearSystem` at the output times.

    ``complete`` is False when the run stopped early (divergence); ``message`` says why.
    """

    t: np.ndarray  # (nt,)
    y: np.ndarray  # (n, nt)
    yd: np.ndarray  # (n, nt)
    events: tuple[MeshEvent, ...]
    solver: str
    info: dict = field(default_factory=dict)
    complete: bool = True
    message: str = ""
