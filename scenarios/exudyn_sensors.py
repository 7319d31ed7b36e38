"""Work in Exudyn: your own sensors on the drive, a tighter Newton tolerance, PlotSensor, CSV export."""
import csv

import matplotlib

matplotlib.use("Agg")  # figures to files; drop this line to see them on screen

import exudyn as exu  # noqa: E402
import exudyn.itemInterface as eii  # noqa: E402
from exudyn.plot import PlotSensor  # noqa: E402

import exudyn_drive as ed  # noqa: E402

from _common import options  # noqa: E402

args = options(__doc__, "exudyn_sensors", engine=False)  # Exudyn only
args.out.mkdir(parents=True, exist_ok=True)
mine = {}


def add_my_sensors(drive):
    """Called with the assembled drive before the solve: drive.SC, drive.mbs, drive.items (the paper's names)."""
    mbs, items = drive.mbs, drive.items
    mine["pinion"] = mbs.AddSensor(eii.SensorNode(      # pinion node 16: displacement in the stator frame S
        name="pinion_displacement", nodeNumber=items.nodes[16], storeInternal=True,
        outputVariableType=exu.OutputVariableType.Displacement))
    mine["mesh"] = mbs.AddSensor(eii.SensorObject(      # a connector: Exudyn reports its force
        name="my_gear_mesh_force", objectNumber=items.objects["gear_mesh_spring"], storeInternal=True,
        outputVariableType=exu.OutputVariableType.Force))  # the compiled backlash law on delta = c_G^T q
    drive.simulation_settings.timeIntegration.newton.relativeTolerance = 1e-11  # anything Exudyn offers


model = ed.paper_case()
run = ed.simulate(model, engine="exudyn", t_end=args.t_end, before_solve=add_my_sensors)
mbs = run.drive.mbs                                       # the system is kept: read any sensor
PlotSensor(mbs, mine["pinion"], components=[1, 2], labels=["v_16 (y_S)", "w_16 (z_S)"], fontSize=9,
           xLabel="time [s]", yLabel="pinion displacement [m]", fileName=str(args.out / "pinion_displacement.png"))
PlotSensor(mbs, mine["mesh"], components=[0], labels=["F(delta), three-regime law"], fontSize=9,
           xLabel="time [s]", yLabel="gear mesh spring force [N]", fileName=str(args.out / "gear_mesh_spring_force.png"))
with open(args.out / "my_sensors.csv", "w", newline="") as f:  # units in the header
    w = csv.writer(f)
    w.writerow(["time [s]", "pinion_v [m]", "pinion_w [m]", "gear_mesh_spring_force [N]"])
    for p, m in zip(mbs.GetSensorStoredData(mine["pinion"]), mbs.GetSensorStoredData(mine["mesh"])):
        w.writerow([p[0], p[2], p[3], m[1]])
run.write(args.out / "run", overwrite=True, figures=False)  # and the project's own sensors.csv
b2 = run.exudyn_signals["bearing_B2_dynamic_radial_force"]           # the paper's quantities from Exudyn's sensors
print(f"peak bearing B2 radial force (dynamic) from Exudyn's sensors: {abs(b2).max() / 1e3:.1f} kN")
print(f"wrote {args.out}/: my_sensors.csv, pinion_displacement.png, gear_mesh_spring_force.png, run/")
