"""The set-up a sweep's cases share (studies/shared.py, exudyn_drive/cache.py) changes no result.

The reference throughout is the same computation without sharing: `DriveModel.build` for the
drive, `evaluate_load_unshared` for a case, `reference.cache.disabled()` for the propagator, and
the mesh law of `drive.gear.mesh_regime` for the propagator's regime tests.
"""
import dataclasses
import functools
import math

import numpy as np
import pytest

from exudyn_drive.drive.gear import BACK_FLANK, CONTACT, GAP, mesh_regime
from exudyn_drive.drive.model import DriveModel
from exudyn_drive.drive.ops import SCALAR
from exudyn_drive import cache
from exudyn_drive.reference.exact import ExactPropagator
from exudyn_drive.reference.hermite import outside, regime_scalar
from exudyn_drive.reference.run import build_system
from exudyn_drive.studies import shared
from exudyn_drive.studies.cases import Case, SweepConfig, case_spec, grid, parameters_of
from exudyn_drive.studies.loadmap import evaluate_load, evaluate_load_unshared
from exudyn_drive.studies.stability import evaluate_stability
from exudyn_drive.studies.store import read_csv
from exudyn_drive.studies.sweep import run_sweep

CONFIG = SweepConfig(kind="load", modes=80, t_end=0.03)
MATRICES = [n for n, v in vars(DriveModel).items() if isinstance(v, functools.cached_property)]
POINTS = [(0.003, 40 / 3.6, None), (0.02, 160 / 3.6, 0.3), (0.01, 40 / 3.6, "continuous"), (0.04, 200 / 3.6, None)]


DEFAULT = parameters_of(None)


@pytest.fixture(autouse=True)
def fresh_caches():
    shared.clear()
    yield
    shared.clear()


def _assert_same_drive(a: DriveModel, b: DriveModel) -> None:
    for f in dataclasses.fields(DriveModel):  # components: equal values (repr covers arrays and tuples)
        assert repr(getattr(a, f.name)) == repr(getattr(b, f.name)), f.name
    for name in MATRICES:  # every matrix and load, bit for bit
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("overrides", [None, {"model": {"gyroscopic": False}}, {"gear": {"k_G": 2.0e9}}])
def test_a_shared_drive_is_the_drive_built_from_scratch(overrides):
    for s0, speed, phase in POINTS:  # later points reuse what the first built
        a = shared.drive_at(parameters_of(overrides), s0, speed, phase)
        b = DriveModel.build(parameters_of(overrides), s0=s0, speed=speed, phase=phase)
        _assert_same_drive(a, b)


def test_shared_matrices_cannot_be_changed_in_place():
    a = shared.drive_at(DEFAULT, 0.005, 200 / 3.6)
    with pytest.raises(ValueError):
        a.M[0, 0] = 1.0
    b = shared.drive_at(DEFAULT, 0.01, 120 / 3.6)
    assert b.M is a.M  # shared, not copied: what a case writes would reach every later one
    assert not np.shares_memory(a.B, b.B)  # the creep damping is the case's own


def test_a_point_outside_the_adhesion_data_fails_as_without_sharing():
    with pytest.raises(ValueError) as shared_err:
        shared.drive_at(DEFAULT, 0.7, 100 / 3.6)
    with pytest.raises(ValueError) as own_err:
        DriveModel.build(parameters_of(None), s0=0.7, speed=100 / 3.6)
    assert str(shared_err.value) == str(own_err.value)


def test_shared_and_unshared_sweeps_write_the_same_results(tmp_path):
    cases = grid([80.0, 200.0], [0.004, 0.03]) + [Case(200.0, 0.004, 0.5), Case(200.0, 0.004, "continuous")]
    a = run_sweep(cases, CONFIG, evaluate_load, tmp_path / "shared", progress=False, log=None)
    b = run_sweep(cases, CONFIG, evaluate_load_unshared, tmp_path / "unshared", progress=False, log=None)
    assert a.complete and b.complete and len(a.computed) == 6
    assert a.case_ids == b.case_ids  # the same case keys: a store written one way is reused the other
    assert (tmp_path / "shared" / "results.csv").read_text() == (tmp_path / "unshared" / "results.csv").read_text()
    assert read_csv(tmp_path / "shared" / "results.csv")[0]["mesh_contact_losses [-]"] >= 1  # the mesh opened
    # and the other way round: the unshared store is complete for a shared rerun
    c = run_sweep(cases, CONFIG, evaluate_load, tmp_path / "unshared", progress=False, log=None)
    assert c.computed == [] and len(c.skipped) == 6


def test_shared_and_unshared_stability_cases_agree():
    cfg = SweepConfig(kind="stability", modes=None)
    for s0, kmh in ((0.003, 80.0), (0.03, 200.0)):
        spec = case_spec(Case(kmh, s0), cfg)
        with shared.sharing(False):
            own = evaluate_stability(spec)
        assert evaluate_stability(spec) == own


def test_a_phase_sweep_reuses_the_transition_matrices_and_its_result():
    """Only the fault phase differs: the regime matrices are the same, their flows are computed once."""
    model_a = shared.drive_at(DEFAULT, 0.005, 200 / 3.6, 0.0)
    model_b = shared.drive_at(DEFAULT, 0.005, 200 / 3.6, 1.2)
    sys_a, sys_b = build_system(model_a, "backlash", 60), build_system(model_b, "backlash", 60)
    pa = ExactPropagator(sys_a, 1e-4)
    pa.run(0.02)
    pb = ExactPropagator(sys_b, 1e-4)
    shared_run = pb.run(0.02)
    assert pb.flow(CONTACT) is pa.flow(CONTACT) and pb.flow(GAP) is pa.flow(GAP)
    with cache.disabled():
        pc = ExactPropagator(sys_b, 1e-4)
        own_run = pc.run(0.02)
        assert pc.flow(CONTACT) is not pa.flow(CONTACT)
    assert np.array_equal(shared_run.y, own_run.y) and np.array_equal(shared_run.yd, own_run.yd)
    assert shared_run.events == own_run.events and len(own_run.events) >= 1


def test_cached_flows_skip_the_base_matrices_and_the_lookup_finds_them(monkeypatch):
    """A second propagator of the same system finds both flows in the cache (`cache.lookup`) and computes no base
    matrix (the contact's Taylor polynomial, the most of a flow's work); with the cache off nothing is found."""
    system = build_system(shared.drive_at(DEFAULT, 0.005, 200 / 3.6, 0.0), "backlash", 60)
    pa = ExactPropagator(system, 1e-4)
    pa.run(0.01)
    assert cache.lookup("flow", pa._flow_digest("gap")) is pa.flow(GAP)
    assert cache.lookup("flow", pa._flow_digest("stiff")) is pa.flow(CONTACT)

    def refuse():
        raise AssertionError("base matrices computed although both flows are cached")
    pb = ExactPropagator(system, 1e-4)
    monkeypatch.setattr(pb, "_base_matrices", refuse)
    pb.run(0.01)
    assert pb.flow(GAP) is pa.flow(GAP) and pb.flow(CONTACT) is pa.flow(CONTACT)
    with cache.disabled():
        assert cache.lookup("flow", pa._flow_digest("gap")) is None


@pytest.mark.parametrize("evicted", ["gap", "stiff"])
def test_a_flow_computed_beside_a_cached_one_is_the_one_computed_from_scratch(evicted):
    """One of the two flows in the cache, the other not (evicted): the run is the one with nothing cached, bit for
    bit (the gap's base matrix comes from the contact's polynomial either way, `ExactPropagator._build_flow`)."""
    system = build_system(shared.drive_at(DEFAULT, 0.005, 200 / 3.6, 0.0), "backlash", 60)
    with cache.disabled():
        own = ExactPropagator(system, 1e-4).run(0.02)
    pa = ExactPropagator(system, 1e-4)
    pa.run(0.02)
    with cache._LOCK:
        del cache._STORE["flow"][pa._flow_digest(evicted)]
    pb = ExactPropagator(system, 1e-4)
    run = pb.run(0.02)
    kept = {"gap": CONTACT, "stiff": GAP}[evicted]
    assert pb.flow(kept) is pa.flow(kept)
    assert np.array_equal(run.y, own.y) and np.array_equal(run.yd, own.yd) and run.events == own.events


def test_a_system_with_other_damping_gets_its_own_flows():
    """Speed and creepage change the creep damping: nothing of the transition matrices may be reused."""
    pa = ExactPropagator(build_system(shared.drive_at(DEFAULT, 0.005, 200 / 3.6), "backlash", 40), 1e-4)
    pb = ExactPropagator(build_system(shared.drive_at(DEFAULT, 0.006, 200 / 3.6), "backlash", 40), 1e-4)
    assert pa.flow(CONTACT) is not pb.flow(CONTACT)
    assert not np.array_equal(pa.flow(CONTACT).matrix(0), pb.flow(CONTACT).matrix(0))


def test_cache_keys_tell_shapes_dtypes_and_values_apart():
    a = np.arange(6.0)
    assert cache.digest(a) == cache.digest(a.copy())
    assert cache.digest(a) != cache.digest(a.reshape(2, 3))  # same bytes, other shape
    assert cache.digest(a) != cache.digest(a.astype(np.float32).astype(np.float64) + 1e-12)
    assert cache.digest(np.zeros(2, np.int64)) != cache.digest(np.zeros(2, np.float64))
    assert cache.digest(a, 1) != cache.digest(a, 2)
    assert cache.digest(np.asfortranarray(np.ones((3, 2)))) == cache.digest(np.ones((3, 2)))


def test_the_cache_stores_nothing_when_off_and_keeps_the_newest_entries():
    calls = []

    def compute(i):
        calls.append(i)
        return [i]  # a new object per computation

    with cache.disabled():
        cache.cached("t", b"k", lambda: compute(-1))
        cache.cached("t", b"k", lambda: compute(-1))
    assert calls == [-1, -1]
    first = {i: cache.cached("t", bytes([i]), lambda i=i: compute(i)) for i in range(cache.MAX_ENTRIES + 3)}
    assert calls[2:] == list(range(cache.MAX_ENTRIES + 3))
    newest = cache.MAX_ENTRIES + 2
    assert cache.cached("t", bytes([newest]), lambda: compute(99)) is first[newest]  # a hit: the stored object
    cache.cached("t", bytes([0]), lambda: compute(0))  # the oldest was evicted: computed again
    assert calls[-1] == 0 and 99 not in calls


def test_the_propagators_regime_tests_follow_the_mesh_law():
    u = 1.3e-4
    values = [0.0, -0.0, 1e-9, -1e-12, -u, np.nextafter(-u, 0), np.nextafter(-u, -1), -2 * u, 5e-3,
              math.inf, -math.inf, math.nan, np.nextafter(0.0, -1), np.nextafter(0.0, 1)]
    v = np.array(values)
    law = mesh_regime(v, u)  # the law as every engine evaluates it
    for x, r in zip(values, law):
        assert regime_scalar(x, u) == int(mesh_regime(x, u, SCALAR)) == int(r)
    for r in (CONTACT, GAP, BACK_FLANK, 7):
        assert np.array_equal(outside(r, v, u), (law != r) | np.isnan(v)), r
    rng = np.random.default_rng(3)
    w = rng.normal(scale=2 * u, size=(7, 50))
    for r in (CONTACT, GAP, BACK_FLANK):
        assert np.array_equal(outside(r, w, u), mesh_regime(w, u) != r)
