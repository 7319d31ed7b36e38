"""Exudyn sensors of the drive: the coordinate record of a run, and the paper's quantities from Exudyn's
own outputs (element and connector forces, node coordinates, loads).

Every sensor is one of Exudyn's C++ sensors (no Python call per sample): `SensorBody` with
``Force`` on a coupling element (its generalized forces, which give back the coupling's force and
moment), `SensorObject` on a connector, `SensorNode`, `SensorLoad`. `paper_sensor_signals` turns
their stored data into the named signals of `analysis.signals` (magnitudes, the part minus the
static state), so a run's sensors.csv can be checked against Exudyn's own forces.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..drive import dofs
from ..errors import DriveInputError
from .builder import coupling_element_layout
from .coordinates import indices_and_signs
from .system import ExudynDrive

COORDINATE_RECORD = "coordinate_record"


def _eii():
    import exudyn as exu
    import exudyn.itemInterface as eii

    return exu, eii


def add_coordinate_record(drive: ExudynDrive) -> list:
    """Coordinates and velocities of every ODE2 coordinate, stored internally (the run's q, q').

    One `SensorBody` per FE body (all its nodes' coordinates at once; with Craig-Bampton bodies its
    boundary nodes and modal coordinates), one `SensorNode` for every node not in an FE body (rings,
    gearbox wheel, stator, the mesh coordinate). Needs a new Assemble() afterwards.
    """
    exu, eii = _eii()
    mbs, items = drive.mbs, drive.items
    out = []
    in_body = set()
    kinds = ((False, exu.OutputVariableType.Coordinates), (True, exu.OutputVariableType.Coordinates_t))
    for body in drive.model.bodies:
        obj = items.objects[body.name]
        idx = np.asarray(mbs.systemData.GetObjectLTGODE2(obj), dtype=int)  # the body's coordinates, in order
        in_body |= set(body.nodes)
        for vel, ovt in kinds:
            out.append((mbs.AddSensor(eii.SensorBody(bodyNumber=obj, outputVariableType=ovt, storeInternal=True,
                                                     writeToFile=False)), idx, vel))
    extra = [(n, items.nodes[n]) for n in range(1, 33) if n not in in_body]
    if "mesh_deformation" in items.nodes:
        extra.append(("mesh_deformation", items.nodes["mesh_deformation"]))
    for n, ni in extra:
        size = 1 if n in (19, "mesh_deformation") else 6
        idx = mbs.GetNodeODE2Index(ni) + np.arange(size)
        for vel, ovt in kinds:
            out.append((mbs.AddSensor(eii.SensorNode(nodeNumber=ni, outputVariableType=ovt, storeInternal=True,
                                                     writeToFile=False)), idx, vel))
    drive.sensors = out
    return out


@dataclass(frozen=True)
class PaperSensor:
    """Exudyn sensors (by name in ``items.sensors``) and how their stored values give one signal."""

    name: str
    unit: str
    sensors: tuple[str, ...]
    combine: Callable[[list[np.ndarray]], np.ndarray]  # stored values (nt, k), time excluded -> (nt,)


class _Adder:
    """Adds named sensors once (several quantities may share one), writing files into ``file_dir``."""

    def __init__(self, drive: ExudynDrive, file_dir: Path | None):
        self.exu, self.eii = _eii()
        self.drive, self.file_dir = drive, file_dir

    def __call__(self, name: str, sensor_class, **kw) -> str:
        items = self.drive.items
        if name not in items.sensors:
            files = {"writeToFile": False}
            if self.file_dir is not None:
                files = {"writeToFile": True, "fileName": str(Path(self.file_dir) / f"{name}.txt")}
            items.sensors[name] = int(self.drive.mbs.AddSensor(sensor_class(name=name, storeInternal=True,
                                                                            **files, **kw)))
        return name


def _coupling_force(add: _Adder, c) -> tuple[str, Callable[[np.ndarray], np.ndarray]]:
    """A sensor of the force the coupling transmits, and its stored values -> f (6, nt) in the principal frame."""
    drive, exu, eii = add.drive, add.exu, add.eii
    obj = drive.items.objects[c.name]
    kind = drive.items.types[c.name]
    force = exu.OutputVariableType.Force
    if kind == "ObjectGenericODE2":  # generalized forces g = D_l^T f: f = (D_l D_l^T)^-1 D_l g
        _, Dl = coupling_element_layout(drive.model, drive.items.nodes, c)
        A = np.linalg.solve(Dl @ Dl.T, Dl)
        return add(f"{c.name}_force", eii.SensorBody, bodyNumber=obj, outputVariableType=force), lambda g: A @ g.T
    F = np.asarray(c.frame)
    if kind == "ObjectConnectorRigidBodySpringDamper":  # ForceLocal: in the joint frame = the principal frame
        name = add(f"{c.name}_force", eii.SensorObject, objectNumber=obj,
                   outputVariableType=exu.OutputVariableType.ForceLocal)
        return name, lambda g: np.vstack([g[:, :3].T, np.zeros((3, g.shape[0]))])
    name = add(f"{c.name}_force", eii.SensorObject, objectNumber=obj, outputVariableType=force)
    if kind == "ObjectConnectorCoordinateSpringDamper":
        j = int(np.nonzero(np.asarray(c.stiffness) > 0)[0][0])
        return name, lambda g: np.eye(6)[:, [j]] @ g.T
    return name, lambda g: np.vstack([F @ g[:, :3].T, np.zeros((3, g.shape[0]))])  # global -> principal frame


def _node_record(add: _Adder, node: int, velocity: bool) -> tuple[str, np.ndarray]:
    exu, eii = add.exu, add.eii
    ovt = exu.OutputVariableType.Coordinates_t if velocity else exu.OutputVariableType.Coordinates
    name = add(f"node_{node}_{'velocities' if velocity else 'coordinates'}", eii.SensorNode,
               nodeNumber=add.drive.items.nodes[node], outputVariableType=ovt)
    return name, indices_and_signs(add.drive.model.geometry, [node])[1]


def add_paper_sensors(drive: ExudynDrive, file_dir: str | Path | None = None) -> list[PaperSensor]:
    """Sensors for the paper's quantities (gear mesh force, silent blocks, ring torsion, bearings, clutches,
    creepages, motor torque); names in ``drive.items.sensors``. Needs a new Assemble() afterwards."""
    if file_dir is not None and (not isinstance(file_dir, (str, Path)) or not str(file_dir).strip()
                                 or (Path(file_dir).exists() and not Path(file_dir).is_dir())):
        raise DriveInputError(f"exudyn_sensor_dir = {str(file_dir)!r}: expected a folder for Exudyn's sensor files "
                              "(missing or a folder; not a file)")
    add = _Adder(drive, None if file_dir is None else Path(file_dir))
    model, eii = drive.model, add.eii
    geom, q_st = model.geometry, model.static_state
    zero = np.zeros((dofs.N_DOF, 1))
    coupling = {c.name: c for c in model.couplings}
    out: list[PaperSensor] = [_mesh_sensor(add)]

    def static_force(c):
        return c.force(geom, q_st[:, None], zero)[:, 0]

    for blk in "ABC":
        c = coupling[f"silent_block_{blk}"]
        s, to_f = _coupling_force(add, c)
        f0 = static_force(c)

        def dyn(g, to_f=to_f, f0=f0):
            return to_f(g)[:3] - f0[:3, None]

        if blk == "B":
            out += [PaperSensor(f"silent_block_B_dynamic_force_{ax}", "N", (s,), lambda v, k=k, dyn=dyn: dyn(v[0])[k])
                    for k, ax in enumerate("xyz")]
        out.append(PaperSensor(f"silent_block_{blk}_dynamic_force", "N", (s,),
                               lambda v, dyn=dyn: np.linalg.norm(dyn(v[0]), axis=0)))
        out.append(PaperSensor(f"silent_block_{blk}_total_force", "N", (s,),
                               lambda v, to_f=to_f: np.linalg.norm(to_f(v[0])[:3], axis=0)))
    bars = coupling["bars_17_6"]
    cnodes, Dl = coupling_element_layout(model, drive.items.nodes, bars)
    recs = [_node_record(add, n, False) for n in cnodes]
    tors0 = float(bars.deformation_matrix(geom)[3] @ q_st)
    out.append(PaperSensor("ring_17_packet_dynamic_torsion", "rad", tuple(r for r, _ in recs),
                           lambda v: Dl[3] @ np.vstack([x.T for x in v]) - tors0))
    out.append(PaperSensor("ring_17_packet_total_torsion", "rad", tuple(r for r, _ in recs),
                           lambda v: Dl[3] @ np.vstack([x.T for x in v])))
    for brg in ("B1", "B2"):
        c = coupling[f"bearing_{brg}"]
        s, to_f = _coupling_force(add, c)
        f0 = static_force(c)
        out.append(PaperSensor(f"bearing_{brg}_dynamic_radial_force", "N", (s,),
                               lambda v, to_f=to_f, f0=f0: np.hypot(*(to_f(v[0])[1:3] - f0[1:3, None]))))
        out.append(PaperSensor(f"bearing_{brg}_total_radial_force", "N", (s,),
                               lambda v, to_f=to_f: np.hypot(*to_f(v[0])[1:3])))
    for name in ("disc_clutch", "claw_clutch"):
        s, to_f = _coupling_force(add, coupling[name])
        out.append(PaperSensor(f"{name}_torque", "N m", (s,), lambda v, to_f=to_f: to_f(v[0])[3]))
    for ct in model.contacts:
        s, signs = _node_record(add, ct.node, True)
        out.append(PaperSensor(f"creepage_{ct.node}", "-", (s,),
                               lambda v, ct=ct, signs=signs: ct.creepage(signs[:, None] * v[0].T)))
    if "torque_phi_20" in drive.items.loads:  # the stator's share of eq. (35) is M(t) itself
        s = add("motor_torque", eii.SensorLoad, loadNumber=drive.items.loads["torque_phi_20"])
        out.append(PaperSensor("motor_torque", "N m", (s,), lambda v: v[0][:, 0]))
    return out


def _mesh_sensor(add: _Adder) -> PaperSensor:
    """F(delta) + b_G delta' (eq. 28): the mesh element's generalized forces projected on c, plus the
    compiled spring's force where the spring is a connector on the mesh coordinate (symbolic law)."""
    drive, exu, eii = add.drive, add.exu, add.eii
    items, gm = drive.items, drive.model.mesh
    mesh_nodes = sorted({dofs.node_of_index(int(i)) for i in np.nonzero(gm.c_G)[0]}, key=lambda n: int(items.nodes[n]))
    midx, msign = indices_and_signs(drive.model.geometry, mesh_nodes)
    c13 = msign * gm.c_G[midx]
    proj = c13 / (c13 @ c13)
    force = exu.OutputVariableType.Force
    s = add("gear_mesh_element_force", eii.SensorBody, bodyNumber=items.objects["gear_mesh"], outputVariableType=force)
    if "gear_mesh_spring" not in items.objects:
        return PaperSensor("gear_mesh_force", "N", (s,), lambda v: v[0] @ proj)
    s2 = add("gear_mesh_spring_force", eii.SensorObject, objectNumber=items.objects["gear_mesh_spring"],
             outputVariableType=force)
    return PaperSensor("gear_mesh_force", "N", (s, s2), lambda v: v[0] @ proj + v[1][:, 0])


def paper_sensor_signals(drive: ExudynDrive, paper_sensors: list[PaperSensor]) -> dict[str, np.ndarray]:
    """Signal name -> values over the stored samples, from Exudyn's stored sensor data."""
    mbs, items = drive.mbs, drive.items
    data = {name: np.atleast_2d(np.asarray(mbs.GetSensorStoredData(items.sensors[name])))
            for ps in paper_sensors for name in ps.sensors}
    out = {}
    for ps in paper_sensors:
        out[ps.name] = np.asarray(ps.combine([data[n][:, 1:] for n in ps.sensors]), dtype=float)  # without t
    return out
