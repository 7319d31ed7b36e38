"""Sensors of the finite-rotation drive: the coordinate record and the paper's quantities from Exudyn.

The coordinate record is one `SensorNode` (Coordinates, Coordinates_t) per node; `paper_map` turns
it into the 187 paper coordinates. The paper's quantities come from Exudyn's own outputs: the
connectors' `SensorObject` (silent blocks: Force; bearings, clutches, copper bars: ForceLocal,
TorqueLocal, Rotation in the principal frame), the motor torque's `SensorLoad`, and the mesh force
the loads computed after every step (`LoadHub.recorded`), each minus its value at the start where the
paper plots dynamic quantities. ``rotor_speed`` and ``wheelset_speed`` are the absolute spins of the
pinion (node 16, about x_RM) and of wheel 28 (about x_S) from the record.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ...drive import dofs
from ..sensors import PaperSensor, _Adder


def add_coordinate_record(drive) -> list:
    """(sensor, node, velocity?) for every node, stored internally; Assemble() afterwards."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    mbs, out = drive.mbs, []
    for n in drive.state_nodes:
        for vel, ovt in ((False, exu.OutputVariableType.Coordinates), (True, exu.OutputVariableType.Coordinates_t)):
            out.append((int(mbs.AddSensor(eii.SensorNode(nodeNumber=n, outputVariableType=ovt, storeInternal=True,
                                                         writeToFile=False))), n, vel))
    drive.sensors = out
    return out


def recorded_states(drive) -> tuple[np.ndarray, dict]:
    """(t, {node: (coords (nt, n), coords_t (nt, n))}) from the coordinate record."""
    mbs = drive.mbs
    data = {(n, vel): np.atleast_2d(np.asarray(mbs.GetSensorStoredData(s))) for s, n, vel in drive.sensors}
    nt = min(d.shape[0] for d in data.values())
    t = next(iter(data.values()))[:nt, 0]
    states = {n: (data[(n, False)][:nt, 1:], data[(n, True)][:nt, 1:]) for n in {n for _, n, _ in drive.sensors}}
    return t, states


def add_paper_sensors(drive, file_dir: str | Path | None = None) -> list[PaperSensor]:
    """Connector and load sensors for the paper's quantities (names in drive.items.sensors)."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    add = _Adder(drive, None if file_dir is None else Path(file_dir))
    ovt = exu.OutputVariableType
    items = drive.items
    out: list[PaperSensor] = []

    def obj(name, var, key=None):
        return add(key or f"{name}_{str(var).split('.')[-1].lower()}", eii.SensorObject,
                   objectNumber=items.objects[name], outputVariableType=var)

    def dyn(v):
        return v - v[:1]

    for blk in "ABC":
        s = obj(f"silent_block_{blk}", ovt.Force)
        if blk == "B":
            out += [PaperSensor(f"silent_block_B_dynamic_force_{ax}", "N", (s,), lambda v, k=k: dyn(v[0][:, k]))
                    for k, ax in enumerate("xyz")]
        out.append(PaperSensor(f"silent_block_{blk}_dynamic_force", "N", (s,),
                               lambda v: np.linalg.norm(v[0] - v[0][:1], axis=1)))
        out.append(PaperSensor(f"silent_block_{blk}_total_force", "N", (s,), lambda v: np.linalg.norm(v[0], axis=1)))
    s = obj("bars_17_6", ovt.Rotation)
    out.append(PaperSensor("ring_17_packet_dynamic_torsion", "rad", (s,), lambda v: dyn(np.unwrap(v[0][:, 0]))))
    out.append(PaperSensor("ring_17_packet_total_torsion", "rad", (s,), lambda v: np.unwrap(v[0][:, 0])))
    for brg in ("B1", "B2"):
        s = obj(f"bearing_{brg}", ovt.ForceLocal)
        out.append(PaperSensor(f"bearing_{brg}_dynamic_radial_force", "N", (s,),
                               lambda v: np.hypot(*(v[0][:, 1:3] - v[0][:1, 1:3]).T)))
        out.append(PaperSensor(f"bearing_{brg}_total_radial_force", "N", (s,), lambda v: np.hypot(*v[0][:, 1:3].T)))
    for name in ("disc_clutch", "claw_clutch"):
        s = obj(name, ovt.TorqueLocal)
        out.append(PaperSensor(f"{name}_torque", "N m", (s,), lambda v: v[0][:, 0]))
    s = add("motor_torque", eii.SensorLoad, loadNumber=items.loads["torque_phi_20"])
    out.append(PaperSensor("motor_torque", "N m", (s,), lambda v: v[0][:, 0]))
    return out


def hub_signals(drive, t: np.ndarray) -> dict[str, np.ndarray]:
    """The mesh force and deformation the loads computed, at the sample times (last step at or before t)."""
    rec = drive.hub.recorded()
    if not rec.size:
        return {}
    i = np.clip(np.searchsorted(rec[:, 0] - drive.t_fault, t + 1e-12, side="right") - 1, 0, rec.shape[0] - 1)
    return {"gear_mesh_force": rec[i, 3], "mesh_deformation": rec[i, 1], "mesh_stiffness": rec[i, 4]}


def speed_signals(drive, q: np.ndarray, qd: np.ndarray) -> dict[str, np.ndarray]:
    """Absolute spins [rad/s]: rotor_speed of the pinion (node 16), wheelset_speed of wheel 28."""
    return {"rotor_speed": drive.omega_R + qd[dofs.index("phi_16")],
            "wheelset_speed": drive.omega_W + qd[dofs.index(f"phi_{dofs.WHEEL_NODES[0]}")]}


def paper_sensor_signals(drive, sensors: list[PaperSensor], t: np.ndarray) -> dict[str, np.ndarray]:
    mbs, items = drive.mbs, drive.items
    data = {name: np.atleast_2d(np.asarray(mbs.GetSensorStoredData(items.sensors[name])))
            for ps in sensors for name in ps.sensors}
    out = {ps.name: np.asarray(ps.combine([data[n][:, 1:] for n in ps.sensors]), dtype=float) for ps in sensors}
    out.update(hub_signals(drive, t))
    return out
