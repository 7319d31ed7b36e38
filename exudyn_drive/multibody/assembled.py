"""`ExudynDrive`: an assembled Exudyn model of the drive and how to read it in the paper's coordinates
(built by `system.build_exudyn`; the finite-rotation drive's `ffrf.system.FFRFDrive` extends it)."""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from ..drive.model import DriveModel
from .items import DriveItems
from .options import BuildOptions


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
