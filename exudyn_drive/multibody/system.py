"""The drive in an Exudyn system: `add_drive` (Exudyn's helper habit) and `build_exudyn` (SC, mbs, items).

    import exudyn as exu
    from exudyn_drive.multibody import add_drive
    SC = exu.SystemContainer(); mbs = SC.AddSystem()
    items = add_drive(mbs, model, mesh="backlash")          # the drive's items, by the paper's names
    mbs.Assemble()

or, with the coordinate map to the paper's 187 coordinates:

    drive = build_exudyn(model)                             # drive.SC, drive.mbs, drive.items (assembled)
    drive.items.nodes[16], drive.items.objects["bearing_B2"], drive.to_paper(q_exudyn)
"""
from __future__ import annotations

import numpy as np

from ..drive.model import DriveModel
from .assembled import ExudynDrive
from .builder import DriveBuilder
from .coordinates import coordinate_map
from .items import DriveItems
from .options import BuildOptions


def add_drive(mbs, model: DriveModel, q0: np.ndarray | None = None, qd0: np.ndarray | None = None,
              **options) -> DriveItems:
    """Add the drive's nodes, bodies, connectors, mesh and loads to ``mbs``; return what was created.

    q0, qd0: start coordinates and velocities in paper coordinates (default: ``model.static_state``
    at rest); options: see `BuildOptions`. Call ``mbs.Assemble()`` afterwards, as with any Exudyn item.
    With ``bodies="ffrf"`` the finite-rotation drive (its initial state is not set: `build_exudyn` starts
    it in steady rolling).
    """
    opt = BuildOptions(**options)
    if opt.bodies == "ffrf":  # finite rotations: multibody/ffrf/
        from .ffrf.system import add_ffrf_drive

        return add_ffrf_drive(mbs, model, opt).items
    return DriveBuilder(mbs, model, opt, q0, qd0).build()


def build_exudyn(model: DriveModel, q0: np.ndarray | None = None, qd0: np.ndarray | None = None,
                 **options) -> ExudynDrive:
    """A new SystemContainer with the drive in it, assembled; options: see `BuildOptions`
    (``bodies="ffrf"``: the finite-rotation drive in steady rolling, an `ffrf.system.FFRFDrive`, its start
    tuned for h = 1e-5 s and spectral radius 0.9, ``drive.start``; `ffrf.system.build_ffrf` takes others)."""
    import exudyn as exu

    opt = BuildOptions(**options)
    if opt.bodies == "ffrf":  # finite rotations: multibody/ffrf/
        from .ffrf.system import build_ffrf

        return build_ffrf(model, opt, q0=q0)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    builder = DriveBuilder(mbs, model, opt, q0, qd0)
    items = builder.build()
    mbs.Assemble()
    P, R = coordinate_map(mbs, model, items.nodes, builder.reduced, builder.modal_nodes)
    return ExudynDrive(model=model, SC=SC, mbs=mbs, items=items, options=opt, P=P, R=R,
                       cb={k: v[0] for k, v in builder.reduced.items()}, cb_info=builder.cb_info)
