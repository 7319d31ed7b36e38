"""The Exudyn model in an analyst's hands: add_drive into one's own system, the system kept after the run,
Exudyn's own sensors against the derived signals, the caller's hook and solver settings, errors."""
import numpy as np
import pytest

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as eii  # noqa: E402

from exudyn_drive.drive import dofs  # noqa: E402
from exudyn_drive.errors import DriveInputError  # noqa: E402
from exudyn_drive.multibody import add_drive, build_exudyn  # noqa: E402
from exudyn_drive.multibody.solve import run_exudyn  # noqa: E402
from reliability_helpers import interactive_sigint  # noqa: E402

T = 0.02  # s: the fault's first two torque periods, the mesh opens at 3.7 ms and hammers


@pytest.fixture(scope="module")
def default_run(model):
    return run_exudyn(model, t_end=T)


@pytest.mark.parametrize("variant", [{}, {"mesh_law": "python"}, {"mesh": "linear"}, {"bodies": "craig_bampton"}])
def test_exudyn_sensors_equal_the_derived_signals(model, default_run, variant):
    """Each paper quantity from Exudyn's own outputs (element generalized forces, connector forces, node
    coordinates, the torque load) equals the signal derived from the coordinate record to 1e-9 of its peak."""
    r = default_run if not variant else run_exudyn(model, t_end=T, **variant)
    assert r.complete, r.message
    expected = {"gear_mesh_force", "silent_block_A_dynamic_force", "silent_block_B_dynamic_force",
                "silent_block_C_dynamic_force",
                "silent_block_B_dynamic_force_x", "silent_block_B_dynamic_force_y", "silent_block_B_dynamic_force_z",
                "ring_17_packet_dynamic_torsion", "bearing_B1_dynamic_radial_force", "bearing_B2_dynamic_radial_force",
                "disc_clutch_torque", "claw_clutch_torque", "creepage_28", "creepage_30", "motor_torque",
                "silent_block_A_total_force", "silent_block_B_total_force", "silent_block_C_total_force",
                "ring_17_packet_total_torsion", "bearing_B1_total_radial_force", "bearing_B2_total_radial_force"}
    assert set(r.exudyn_signals) == expected
    for name, values in r.exudyn_signals.items():
        ref = r.signal(name).values
        assert values.shape == ref.shape, name
        assert np.abs(values - ref).max() <= 1e-9 * np.abs(ref).max(), name


def test_add_drive_puts_the_drive_into_the_callers_system_by_the_papers_names(model):
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    own = mbs.AddNode(eii.NodePoint(referenceCoordinates=[5.0, 0.0, 0.0]))  # the caller's item comes first
    items = add_drive(mbs, model, mesh="linear")
    mbs.Assemble()
    assert items.nodes[16] != own and mbs.GetNode(items.nodes[16])["name"] == "node_16"  # the pinion node
    assert mbs.GetObject(items.objects["bearing_B2"])["name"] == "bearing_B2"
    assert items.types["silent_block_B"] == "ObjectGenericODE2" and items.types["journal_27"].startswith("ObjectConn")
    assert {f"torque_phi_{n}" for n in (6, 7, 8, 9, 10, 20)} <= set(items.loads)
    with pytest.raises(KeyError, match="node 99"):
        items.node(99)
    # the pinion node sits at the layout's node 16, and its initial state is the static state
    np.testing.assert_allclose(mbs.GetNode(items.nodes[16])["referenceCoordinates"][:3], model.geometry.positions[16])
    q0 = np.asarray(mbs.GetNodeOutput(items.nodes[16], exu.OutputVariableType.Coordinates,
                                      exu.ConfigurationType.Initial))
    s16 = dofs.node_start(16)
    np.testing.assert_allclose(q0, model.static_state[s16:s16 + 6] * np.array([-1, 1, -1, -1, 1, -1]))


def test_before_solve_adds_the_users_sensors_and_the_result_keeps_the_system(model):
    added = {}

    def hook(drive):
        mbs = drive.mbs
        added["pinion"] = mbs.AddSensor(eii.SensorNode(nodeNumber=drive.items.nodes[16], storeInternal=True,
                                                       outputVariableType=exu.OutputVariableType.Coordinates))
        added["journal"] = mbs.AddSensor(eii.SensorObject(objectNumber=drive.items.objects["journal_27"],
                                                          storeInternal=True,
                                                          outputVariableType=exu.OutputVariableType.Force))
        drive.simulation_settings.timeIntegration.newton.relativeTolerance = 1e-9

    r = run_exudyn(model, t_end=0.005, before_solve=hook)
    assert r.complete, r.message
    mbs = r.drive.mbs
    pin = np.asarray(mbs.GetSensorStoredData(added["pinion"]))
    np.testing.assert_allclose(pin[:, 0], r.t, atol=1e-12)
    s16 = dofs.node_start(16)
    np.testing.assert_allclose(pin[:, 1:].T, r.q[s16:s16 + 6] * np.array([-1, 1, -1, -1, 1, -1])[:, None],
                               rtol=0, atol=1e-12)  # the rotor frame turned into S
    journal = np.asarray(mbs.GetSensorStoredData(added["journal"]))[:, 1:]
    c = next(c for c in model.couplings if c.name == "journal_27")
    ref = c.force(model.geometry, r.q, r.qd)[:3].T
    np.testing.assert_allclose(journal, ref, rtol=0, atol=1e-9 * np.abs(ref).max())  # Exudyn's connector force
    assert r.drive.simulation_settings.timeIntegration.newton.relativeTolerance == 1e-9


def test_simulation_settings_as_a_dict_and_their_errors(model):
    r = run_exudyn(model, t_end=0.002, simulation_settings={"timeIntegration": {"newton": {"relativeTolerance": 1e-8}},
                                                            "linearSolver.solverType": exu.LinearSolverType.EXUdense})
    sim = r.drive.simulation_settings
    assert sim.timeIntegration.newton.relativeTolerance == 1e-8
    assert sim.linearSolver.solverType == exu.LinearSolverType.EXUdense
    with pytest.raises(DriveInputError, match=r"'timeIntegration.newton.relTolerance'.*did you mean "
                                              r"'timeIntegration.newton.relativeTolerance'"):
        run_exudyn(model, t_end=0.002, simulation_settings={"timeIntegration.newton.relTolerance": 1e-8})
    with pytest.raises(DriveInputError, match=r"'timeIntegration.newton.relativeTolerance' = 'tight'"):
        run_exudyn(model, t_end=0.002, simulation_settings={"timeIntegration.newton.relativeTolerance": "tight"})
    with pytest.raises(DriveInputError, match="set by the run"):
        run_exudyn(model, t_end=0.002, simulation_settings={"timeIntegration.endTime": 1.0})
    with pytest.raises(DriveInputError, match="is a group of settings"):
        run_exudyn(model, t_end=0.002, simulation_settings={"timeIntegration.newton": 1})
    with pytest.raises(DriveInputError, match="spectral_radius = -1: expected"):  # was Exudyn's ExudynValueError
        run_exudyn(model, t_end=0.002, spectral_radius=-1)
    base = exu.SimulationSettings()
    base.timeIntegration.newton.relativeTolerance = 1e-7
    r = run_exudyn(model, t_end=0.002, simulation_settings=base)  # the caller's object as the base
    assert r.drive.simulation_settings is base and base.timeIntegration.numberOfSteps == 200


def test_a_hook_that_raises_is_a_one_line_input_error(model):
    def hook(drive):
        raise KeyError("no such sensor")

    with pytest.raises(DriveInputError, match="before_solve raised KeyError"):
        run_exudyn(model, t_end=0.001, before_solve=hook)


def test_a_bug_in_a_user_function_is_raised_not_reported_as_divergence(model):
    def hook(drive):
        mbs = drive.mbs
        n = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0], initialCoordinates=[0.0],
                                            initialCoordinates_t=[0.0], numberOfODE2Coordinates=1))

        def broken(mbs_, t, itemNumber, q, q_t):
            return [1.0 / 0.0]

        mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.eye(1), stiffnessMatrix=np.eye(1),
                                            dampingMatrix=np.zeros((1, 1)), forceUserFunction=broken))

    with pytest.raises(exu.ModelError, match="ZeroDivisionError"):
        run_exudyn(model, t_end=0.001, before_solve=hook)


def test_a_diverging_exudyn_run_stops_incomplete_and_keeps_what_it_has(model):
    """A Newton failure (far too large a step for the stiff mesh, full Newton off) ends the run with a message."""
    r = run_exudyn(model, t_end=0.05, h=5e-3, output_step=5e-3,
                   simulation_settings={"timeIntegration.newton.maxIterations": 2,
                                        "timeIntegration.newton.useModifiedNewton": True,
                                        "timeIntegration.newton.relativeTolerance": 1e-14,
                                        "timeIntegration.newton.absoluteTolerance": 1e-14})
    assert not r.complete and "Exudyn" in r.message
    assert r.t.size >= 1 and np.all(np.isfinite(r.q))


def test_verbose_shows_exudyns_own_solver_output(model, capfd):
    run_exudyn(model, t_end=0.001, verbose=True)
    out = capfd.readouterr().out
    assert "Solver" in out or "solver" in out


@pytest.mark.filterwarnings("error::DeprecationWarning")
@pytest.mark.parametrize("variant", [
    {}, {"mesh_law": "python"}, {"mesh": "linear"}, {"creep": "nonlinear"}, {"bodies": "craig_bampton"},
    {"stator": "rigid"}, {"rings": "rigid"}, {"stator": "rigid", "rings": "rigid", "mesh_law": "python"}])
def test_every_variant_builds_and_runs_without_a_deprecation_warning(model, variant):
    r = run_exudyn(model, t_end=0.0005, **variant)
    assert r.complete and r.t.size == 6
    assert build_exudyn(model, **variant).n_ode2 >= 100


@pytest.mark.filterwarnings("error::DeprecationWarning")
def test_the_finite_rotation_drive_builds_without_a_deprecation_warning(model):
    """The FFRF drive's items (FFRF bodies, rigid bodies, connectors with turned markers, track masses) use
    Exudyn's current arguments; its run takes minutes (docs/ffrf.md), so only the build is checked here."""
    from exudyn_drive.multibody.ffrf.system import add_ffrf_drive
    from exudyn_drive.multibody.options import BuildOptions

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    b = add_ffrf_drive(mbs, model, BuildOptions(bodies="ffrf"))
    mbs.Assemble()
    assert b.items.types["bearing_B2"] == "ObjectConnectorRigidBodySpringDamper"
    assert mbs.GetMarker(mbs.GetObject(b.items.objects["bearing_B2"])["markerNumbers"][0])["markerType"] in (
        "SuperElementRigid", "BodyRigid")
    # couplings between two spinning parts measure their rotation intrinsically (axisymmetric,
    # tests/test_ffrf_connectors.py); a bearing (one side standing) in the stator's frame
    intrinsic = {name: bool(mbs.GetObjectParameter(b.items.objects[name], "useIntrinsicFormulation"))
                 for name in ("disc_clutch", "claw_clutch", "bars_17_6", "bars_18_10", "bearing_B1", "bearing_B2")}
    assert intrinsic == {"disc_clutch": True, "claw_clutch": True, "bars_17_6": True, "bars_18_10": True,
                         "bearing_B1": False, "bearing_B2": False}


def test_ctrl_c_during_the_solve_ends_it_after_the_step_and_keeps_what_was_computed(model):
    """A SIGINT sent from inside the solve (a sensor user function at t >= 2 ms) stops Exudyn at the end of
    that step through its stop flag: the run is incomplete, says why, holds the samples up to then, and the
    process's SIGINT handler and the system's stop flag are as before (the same system solves again)."""
    import os
    import signal

    sent = []

    def hook(drive):
        def ctrl_c(mbs, t, sensor_numbers, factors, config):
            if t >= 2e-3 and not sent:
                sent.append(t)
                os.kill(os.getpid(), signal.SIGINT)
            return [0.0]

        drive.mbs.AddSensor(eii.SensorUserFunction(sensorUserFunction=ctrl_c, storeInternal=True))

    with interactive_sigint():
        r = run_exudyn(model, t_end=0.01, before_solve=hook)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert sent and not r.complete and "the solve ended after the step it was in" in r.message
    assert sent[0] - 1e-4 <= r.t[-1] <= sent[0] + 1e-4 and r.q.shape[1] == r.t.size  # stopped within a sample
    assert not r.drive.mbs.GetRenderEngineStopFlag()


def test_before_solve_cannot_redefine_the_run_and_its_post_step_function_is_kept(model):
    """Guards against (found by a fuzzing review): simulation_settings = None ran to Exudyn's default 1 s and
    was reported complete; an endTime changed there gave a shorter run reported complete; an item that does
    not fit raised Exudyn's ModelError from the second Assemble; a post-step function set there was replaced
    by the mesh-event tracker without a word (0 calls)."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    def no_settings(d):
        d.simulation_settings = None

    def end_time(d):
        d.simulation_settings.timeIntegration.endTime = 0.004

    def bad_sensor(d):
        d.mbs.AddSensor(eii.SensorNode(nodeNumber=10**6, outputVariableType=exu.OutputVariableType.Position))

    for f, message in ((no_settings, "set drive.simulation_settings to NoneType"),
                       (end_time, "changed the simulation setting 'timeIntegration.endTime' from 0.002 to 0.004"),
                       (bad_sensor, "the system does not assemble with what it added: Sensor")):
        with pytest.raises(DriveInputError, match=message):
            run_exudyn(model, t_end=0.002, before_solve=f)
    calls = []

    def post_step(d):
        d.mbs.SetPostStepUserFunction(lambda mbs, t: calls.append(t) or t < 0.001)  # False stops the run

    r = run_exudyn(model, t_end=0.002, before_solve=post_step)
    assert len(calls) == 101 and not r.complete and r.t.size == 11
