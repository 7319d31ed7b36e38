"""The set-up a sweep's cases share in each worker process: the drive's operating-point-free matrices.

Between the cases of a sweep over speed, creepage and fault phase only the operating point
changes. Of the drive's matrices (`DriveModel`) the creep damping B_ad, the static loads f_0,
the static state and the gyroscopic Omega G (it scales with the spins, i.e. the speed) depend
on it; the mass matrix, the stiffnesses, the structural and coupling damping, the rigid mode
and the torque shape do not (they come from the parameters without the operating point). They
are assembled once per parameter set and process and handed to every case's model; Omega G
once per speed. The reference engine shares in the same way what follows from them
(`exudyn_drive.cache`: the modes of (K, M), and the transition matrices of a system that recurs,
e.g. in a sweep over the fault phase alone). Every shared value is what the case would compute
itself, bit for bit; ``sharing(False)`` turns all of it off (the benchmark's unshared row).
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from functools import lru_cache

import numpy as np

from .. import cache

# DriveModel's cached matrices that do not depend on the operating point (s0, speed, phase)
SHARED = ("M", "K_subsystems", "B_subsystems", "K_couplings", "B_couplings", "K", "K_without_mesh",
          "torque_shape", "rigid_mode")
SPEED_SHARED = ("G",)  # depend on the speed only


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)  # shared between cases: nobody may change it in place
    return a


class _FixedDeformation:
    """A coupling's deformation matrix D for the drive's geometry, computed once (else computed as usual)."""

    def __init__(self, coupling, geometry):
        self.coupling, self.geometry = coupling, geometry
        self.D = _frozen(type(coupling).deformation_matrix(coupling, geometry))

    def __call__(self, geom):
        return self.D if geom is self.geometry else type(self.coupling).deformation_matrix(self.coupling, geom)


@lru_cache(maxsize=8)
def _base(params):
    """The drive at the data's operating point, its shared matrices computed, its couplings' D fixed.

    Keyed by the parameter set itself (a frozen dataclass: equal sets share, any other value is
    another drive), not by the file it came from."""
    from ..drive.model import DriveModel

    base = DriveModel.build(params)
    for c in base.couplings:  # D of every coupling: the derived signals ask for it case after case
        object.__setattr__(c, "deformation_matrix", _FixedDeformation(c, base.geometry))
    return base, {name: _frozen(getattr(base, name)) for name in SHARED}


@lru_cache(maxsize=64)
def _at_speed(params, speed: float):
    """The drive at a speed (data's s0): the bodies with their spins and Omega G."""
    from ..drive.model import DriveModel

    model = DriveModel.build(params, speed=speed)
    return model, {name: _frozen(getattr(model, name)) for name in SPEED_SHARED}


def drive_at(params, s0: float, speed: float, phase=None):
    """The `DriveModel` of the parameter set ``params`` at (s0, speed [m/s], phase), set up from shared parts.

    What `DriveModel.build` makes per operating point is made here too (the parameters at the
    point, the adhesion law, the two creep contacts, the motor torque); the rest (geometry,
    bodies with their spins, couplings, mesh) and the matrices in `SHARED` and `SPEED_SHARED`
    are those of earlier cases. With sharing off: `DriveModel.build` itself.
    """
    from ..drive import dofs
    from ..drive.creep import CreepContact, adhesion_law
    from ..drive.excitation import ShortCircuitTorque
    from ..drive.model import DriveModel

    s0, speed = float(s0), float(speed)
    ad = params.adhesion
    if not cache.ENABLED or not (0.0 < s0 <= ad.creepage_max and ad.speed_min <= speed <= ad.speed_max):
        return DriveModel.build(params, s0=s0, speed=speed, phase=phase)  # (its error for a point outside)
    base, matrices = _base(params)
    at_speed, speed_matrices = _at_speed(params, float(speed))
    op = params.operating_point
    if s0 != op.s0 or speed != op.speed:
        params = replace(params, operating_point=replace(op, s0=s0, speed=speed))
    law = adhesion_law(params)
    contacts = tuple(CreepContact.from_parameters(params, n, law) for n in dofs.WHEEL_NODES)
    model = replace(base, params=params, s0=s0, speed=speed, bodies=at_speed.bodies, rigid=at_speed.rigid,
                    spinning=at_speed.spinning, contacts=contacts, law=law,
                    torque=ShortCircuitTorque.from_parameters(params, contacts[0].mu0, phase))
    model.__dict__.update(matrices)  # DriveModel's matrices are cached properties, kept in __dict__
    model.__dict__.update(speed_matrices)
    return model


def clear() -> None:
    """Forget every shared value of this process (the next case computes and shares them again)."""
    _base.cache_clear()
    _at_speed.cache_clear()
    cache.clear()


@contextmanager
def sharing(enabled: bool) -> Iterator[None]:
    """Share the set-up between cases (True, the default) or compute every case from scratch (False)."""
    old, cache.ENABLED = cache.ENABLED, bool(enabled)
    try:
        yield
    finally:
        cache.ENABLED = old
