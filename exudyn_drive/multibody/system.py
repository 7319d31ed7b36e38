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

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..drive.model import DriveModel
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


@dataclass(eq=False)
class ExudynDrive:
    """An assembled Exudyn model of the drive and how to read it in the paper's coordinates."""

    model: DriveModel
    SC: object
    mbs: object
    items: DriveItems
    options: BuildOptions
    P: np.ndarray  # (n_ode2, 187): q_exu = P q_paper
    R: np.ndarray  # (187, n_ode2): q_paper = R q_exu
    cb: dict = field(default_factory=dict)  # body name -> CraigBampton (bodies="craig_bampton")
    cb_info: dict = field(default_factory=dict)  # per body: boundary nodes, modes, frequencies, start residual
    sensors: list = field(default_factory=list)  # (sensor, ODE2 indices, velocity?) of the coordinate record
    simulation_settings: object | None = None  # the run's exudyn.SimulationSettings (set by run_exudyn)
    graphics: object | None = None  # the drive's DriveGraphics, when drawn

    @property
    def n_ode2(self) -> int:
        return self.P.shape[0]

    @property
    def aux_index(self) -> int | None:
        """ODE2 index of the mesh coordinate z (symbolic mesh law), else None."""
        n = self.items.nodes.get("mesh_deformation")
        return None if n is None else int(self.mbs.GetNodeODE2Index(n))

    @property
    def inventory(self) -> dict[str, int]:
        """Exudyn item type -> count, over nodes, objects, markers, loads and sensors."""
        mbs, out = self.mbs, {}
        sd = mbs.systemData
        for count, get, key, prefix in ((sd.NumberOfNodes, mbs.GetNode, "nodeType", "Node"),
                                        (sd.NumberOfObjects, mbs.GetObject, "objectType", "Object"),
                                        (sd.NumberOfMarkers, mbs.GetMarker, "markerType", "Marker"),
                                        (sd.NumberOfLoads, mbs.GetLoad, "loadType", "Load"),
                                        (sd.NumberOfSensors, mbs.GetSensor, "sensorType", "Sensor")):
            for i in range(count()):
                kind = prefix + get(i)[key]
                out[kind] = out.get(kind, 0) + 1
        return dict(sorted(out.items()))

    @property
    def item_roles(self) -> dict[str, str]:
        """Drive component -> Exudyn type (the bodies, couplings, mesh and loads of the drive)."""
        return dict(self.items.types)

    def to_exudyn(self, q_paper: np.ndarray) -> np.ndarray:
        return self.P @ q_paper

    def to_paper(self, q_exu: np.ndarray) -> np.ndarray:
        """Paper coordinates (187,) or (187, nt) from Exudyn ODE2 coordinates (auxiliaries dropped;
        Craig-Bampton interior nodes rebuilt by T)."""
        return self.R @ q_exu

    def matrix_to_exudyn(self, A: np.ndarray) -> np.ndarray:
        """A 187 x 187 paper-coordinate matrix (M, B, K) in Exudyn coordinates (without auxiliaries):
        R^T A R (= P A P^T for full bodies; the Galerkin projection for Craig-Bampton bodies)."""
        return self.R.T @ A @ self.R

    @cached_property
    def mesh_vector(self) -> np.ndarray:
        """delta = mesh_vector . q_exu (zero on auxiliaries)."""
        return self.R.T @ self.model.mesh.c_G


def build_exudyn(model: DriveModel, q0: np.ndarray | None = None, qd0: np.ndarray | None = None,
                 **options) -> ExudynDrive:
    """A new SystemContainer with the drive in it, assembled; options: see `BuildOptions`
    (``bodies="ffrf"``: the finite-rotation drive in steady rolling, an `ffrf.system.FFRFDrive`)."""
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
