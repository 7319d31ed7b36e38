"""Every engine stops a diverging run with ``complete`` False and the reason, and keeps its data.

Reference values are closed forms (exponential growth of a 1-DOF oscillator, the energy of a
circulatory system that no accounted force feeds) or the reproductions of the defects.
"""
import dataclasses
import json

import numpy as np
import pytest

from exudyn_drive.cli import main
from exudyn_drive.drive import DriveModel
from exudyn_drive.drive.excitation import ShortCircuitTorque
from exudyn_drive.reference.implicit import integrate_implicit
from exudyn_drive.reference.system import PiecewiseLinearSystem

NO_TORQUE = ShortCircuitTorque(M_steady=0.0, M0=0.0, Omega=1.0, decay=0.0, phase=0.0)


def _with(params, section: str, key: str, value: float):
    """The data with one value changed past the loader (and its plausibility check)."""
    return dataclasses.replace(params, **{section: dataclasses.replace(getattr(params, section), **{key: value})})


@pytest.mark.parametrize("section, key, value", [("gear", "k_G", 1e300), ("stator", "m_S", 1e-300)])
def test_the_cli_refuses_a_meaningless_value_by_key_in_one_line(tmp_path, capsys, section, key, value):
    """Guards against: these passed validation and crashed the matrix engine (LinAlgError; NaN to integer)."""
    f = tmp_path / "p.toml"
    f.write_text(f"[{section}]\n{key} = {value!r}\n")
    assert main(["run", "--engine", "matrix", "--t-end", "0.01", "--no-figures", "--params", str(f),
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"key '{section}.{key}'" in err[0] and "implausible" in err[0], err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("solver", ["exact", "implicit"])
@pytest.mark.parametrize("section, key, value", [("gear", "k_G", 1e300), ("stator", "m_S", 1e-300)])
def test_the_matrix_engine_stops_on_degenerate_data_with_the_reason(params, tmp_path, solver, section, key, value):
    """Past the loader: an incomplete run with its reason, written like any other, never a crash."""
    from exudyn_drive.reference.run import run_matrix

    model = DriveModel.build(_with(params, section, key, value))
    r = run_matrix(model, solver=solver, modes=None, t_end=0.003, output_step=1e-4)
    assert not r.complete and r.message
    assert r.t.size >= 1 and np.all(np.isfinite(r.q[:, : max(1, r.t.size - 1)]))
    r.write(tmp_path / "o", figures=False)
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["complete"] is False



def test_data_stiff_enough_for_the_finest_event_level_run_to_the_same_events(params):
    """Guards against: a mesh stiffness the loader accepts (k_G = 2.4e15 N/m) put the propagator's base
    interval at h / 2^20 or finer, and the event search divided by zero (a traceback from `run`). Now the
    base interval is the finest level; reference: the same data at a 128 times finer output step, where
    the base interval lies 7 levels higher and the event search refines below it as usual."""
    from exudyn_drive.reference.exact import MAX_LEVEL, ExactPropagator
    from exudyn_drive.reference.run import build_system

    system = build_system(DriveModel.build(_with(params, "gear", "k_G", 2.4e15)), "backlash")
    coarse = ExactPropagator(system, 1e-4)
    assert coarse.base >= MAX_LEVEL  # the case this test is about
    fine = ExactPropagator(system, 1e-4 / 128)
    assert fine.base == coarse.base - 7 < MAX_LEVEL
    a, b = coarse.run(0.004), fine.run(0.004)
    assert a.complete and b.complete and a.events and len(a.events) == len(b.events)
    for ea, eb in zip(a.events, b.events):
        assert (ea.before, ea.after) == (eb.before, eb.after)
        assert abs(ea.time - eb.time) < 1e-10


def _circulatory(n_out_every=1, c=None):
    """Two unit masses, unit stiffness, and the follower coupling 0.5 (y2, -y1): a circulatory force.

    No force of the energy balance (loads, damping) does its work, yet it pumps energy into the
    motion: the eigenvalues of M^-1 K_total, 1 +- 0.5 i, give a pair lambda = +-sqrt(-(1 +- 0.5 i)) with
    real part 0.2429 (flutter; growth e^(0.486 t) of the energy's envelope).
    """
    K = np.array([[1.0, 0.5], [-0.5, 1.0]])
    return PiecewiseLinearSystem(M=np.eye(2), B=np.zeros((2, 2)), K=K, c=np.zeros(2) if c is None else c, k_G=1.0,
                                 b_G=0.0, u_G=1e-3, f_const=np.zeros(2), load_shape=np.zeros(2), torque=NO_TORQUE,
                                 backlash=False, y0=np.array([1.0, 0.0]))


def test_the_follower_system_flutters_at_the_closed_form_rate():
    """The eigenvalues of the system the two tests below integrate (first-order form of M y'' + K y = 0)
    against the closed form lambda^2 = -(1 +- 0.5 i): the largest real part is Re sqrt(-(1 + 0.5 i))
    = sqrt((sqrt(1.25) - 1) / 2) = 0.24293..., so the energy's envelope grows like e^(0.486 t)."""
    s = _circulatory()
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(s.M, s.K), -np.linalg.solve(s.M, s.B)]])
    lam = np.linalg.eigvals(A)
    assert max(lam.real) == pytest.approx(np.sqrt((np.sqrt(1.25) - 1.0) / 2.0), rel=1e-12)
    closed = np.array([s_ * np.sqrt(-(1.0 + sg * 0.5j)) for sg in (1, -1) for s_ in (1, -1)])
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(closed), rtol=1e-12)


def test_the_implicit_solver_stops_when_energy_grows_beyond_the_work_of_the_forces():
    """Guards against: no energy-growth criterion. The energy's envelope grows like e^(0.486 t) with no
    accounted work; the run stops at the first sample with E - E0 > 10 E0 (E0 = 0.5 J: y0 = (1, 0)), a
    few seconds in (ln 11 / 0.486 = 4.9 s for the envelope), not at 60 s, with every sample up to it."""
    tr = integrate_implicit(_circulatory(), t_end=60.0, h=1e-2, output_every=10)
    assert not tr.complete and "mechanical energy grew" in tr.message
    assert 3.0 < tr.t[-1] < 9.0
    E = 0.5 * (tr.yd ** 2).sum(axis=0) + 0.5 * (tr.y ** 2).sum(axis=0)  # M = I, symmetric part of K = I
    assert E[-1] - 0.5 > 10 * 0.5 >= E[-2] - 0.5  # the first sample past the bound is the last one kept
    assert np.all(np.isfinite(tr.y)) and np.all(np.diff(tr.t) > 0)


def test_the_exact_propagator_is_stopped_after_the_run_by_the_same_criterion():
    from exudyn_drive.reference.exact import propagate_exact
    from exudyn_drive.reference.run import energy_check

    system = _circulatory()
    tr = energy_check(system, propagate_exact(system, t_end=30.0, h=0.05))
    assert not tr.complete and "mechanical energy grew" in tr.message and 3.0 < tr.t[-1] < 9.0
    E = 0.5 * (tr.yd ** 2).sum(axis=0) + 0.5 * (tr.y ** 2).sum(axis=0)
    assert E[-1] - 0.5 > 10 * 0.5 >= E[-2] - 0.5


def test_growth_that_the_damping_feeds_is_physics_and_is_not_stopped():
    """Negative damping b = -2 on a unit oscillator: x ~ e^(t) cos(...); the energy grows by exactly the
    work the damping force does, so the energy criterion must let the run finish."""
    s = PiecewiseLinearSystem(M=np.eye(1), B=np.array([[-2.0]]), K=np.array([[100.0]]), c=np.zeros(1), k_G=1.0,
                              b_G=0.0, u_G=1e-3, f_const=np.zeros(1), load_shape=np.zeros(1), torque=NO_TORQUE,
                              backlash=False, y0=np.array([1.0]))
    tr = integrate_implicit(s, t_end=10.0, h=1e-3, output_every=10)
    assert tr.complete and tr.t[-1] == pytest.approx(10.0)
    assert np.abs(tr.y).max() > 1e3  # it grew (e^10 = 2.2e4 times), and that was physics


def test_the_exudyn_engine_stops_when_energy_grows_beyond_the_work_of_the_forces(model):
    """For Exudyn: a negative damper (-1e5 N m s/rad) on the gear wheel, an object the drive model
    does not know, pumps energy in; the run stops (complete False, the reason) and keeps the samples up to then."""
    import exudyn.itemInterface as eii

    from exudyn_drive.multibody.solve import run_exudyn

    def hook(drive):
        n = drive.items.nodes[19]
        drive.mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[n], massMatrix=np.zeros((1, 1)),
                                                  stiffnessMatrix=np.zeros((1, 1)), dampingMatrix=np.array([[-1e5]])))

    r = run_exudyn(model, t_end=0.01, before_solve=hook)
    assert not r.complete and "mechanical energy grew" in r.message
    assert 2 <= r.t.size < 101 and np.all(np.isfinite(r.q))
    assert r.exudyn_signals is None or all(v.shape[-1] == r.t.size for v in r.exudyn_signals.values())


def test_a_run_that_computes_nothing_is_not_complete(model):
    """Guards against: t_end below one output interval gave 1 sample, "complete": true (the engine itself); and
    the implicit solver and Exudyn reported such a run complete with 2 samples (simulate now refuses it)."""
    from exudyn_drive.api import simulate
    from exudyn_drive.errors import DriveInputError
    from exudyn_drive.reference.run import run_matrix

    r = run_matrix(model, t_end=1e-5, output_step=1e-4)
    assert r.t.size == 1 and not r.complete and "nothing computed" in r.message
    assert r.summary()["complete"] is False
    for engine, options in (("matrix", {}), ("matrix", {"solver": "implicit"}), ("exudyn", {})):
        with pytest.raises(DriveInputError, match="output_step = 0.0001 s: expected at most t_end = 5e-05 s"):
            simulate(model, engine=engine, t_end=5e-5, output_step=1e-4, **options)


def test_a_numerical_failure_inside_the_propagator_becomes_an_incomplete_run(params, model, monkeypatch):
    """What exact.py raised on such data (LinAlgError from np.roots on NaN; ValueError converting NaN to an
    integer): the run ends incomplete with the reason. A ValueError on sound data is a bug and propagates."""
    import exudyn_drive.reference.run as run

    monkeypatch.setattr(run, "screen_data", lambda system: None)  # let the data reach the propagator

    def raising(exc):
        def propagate(system, t_end, h, event_step=None):
            raise exc
        return propagate

    monkeypatch.setattr(run, "propagate_exact", raising(np.linalg.LinAlgError("Array must not contain infs or NaNs")))
    r = run.run_matrix(model, modes=80, t_end=0.001)
    assert not r.complete and "Array must not contain infs or NaNs" in r.message
    monkeypatch.setattr(run, "propagate_exact", raising(ValueError("cannot convert float NaN to integer")))
    r = run.run_matrix(DriveModel.build(_with(params, "stator", "m_S", 1e-300)), t_end=0.001)
    assert not r.complete and "mass matrix is singular" in r.message
    with pytest.raises(ValueError, match="NaN to integer"):
        run.run_matrix(model, modes=80, t_end=0.001)
