"""Divergence of an Exudyn run by energy: checked on the output samples after the solve.

Exudyn's own checks end a run whose Newton iteration fails (`solve._solve`) and the states are
checked for finite values; this adds the energy criterion of `analysis.divergence` (the
mechanical energy grown beyond ten times what the work of the loads, the creep and the damping
and the start energy account for), with the energy terms of `analysis.energy.energy_series` in
the paper's coordinates.
"""
from __future__ import annotations

import numpy as np

from ..analysis.divergence import first_energy_growth, growth_message
from ..analysis.energy import energy_series
from ..drive.model import DriveModel


def energy_growth_stop(model: DriveModel, t: np.ndarray, q: np.ndarray, qd: np.ndarray, backlash: bool,
                       law=None) -> tuple[int, str] | None:
    """(index of the first sample that broke the criterion, reason), or None for a sound run."""
    if t.size < 2:
        return None
    E, P_in, P_d = energy_series(model, t, q, qd, backlash, law)
    k = first_energy_growth(t, E, P_in, P_d)
    if k is None:
        return None
    return k, growth_message(float(t[k]), float(E[k]), float(E[0]))
