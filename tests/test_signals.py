"""The derived signals' dynamic/total pairs and the absolute spins (analysis/signals.py)."""
from __future__ import annotations

import numpy as np
import pytest

from exudyn_drive.analysis.signals import derived_signals, spin_mode
from exudyn_drive.api import simulate
from exudyn_drive.drive import dofs
from exudyn_drive.drive.subsystems import operating_spins

PAIRS = [(f"silent_block_{b}_dynamic_force", f"silent_block_{b}_total_force") for b in "ABC"] + \
        [(f"bearing_{b}_dynamic_radial_force", f"bearing_{b}_total_radial_force") for b in ("B1", "B2")]


@pytest.fixture(scope="module")
def run(model):
    return simulate(model, engine="matrix", t_end=0.02)


def test_dynamic_parts_vanish_and_totals_carry_the_static_load_before_the_fault(model, run):
    for dyn, tot in PAIRS:
        assert abs(run.signal(dyn).values[0]) <= 1e-9 * abs(run.signal(dyn).values).max(), dyn
        assert run.signal(tot).values[0] > 0.0, tot  # the steady torque loads every support
    tors = run.signal("ring_17_packet_total_torsion").values
    assert run.signal("ring_17_packet_dynamic_torsion").values[0] == pytest.approx(0.0, abs=1e-12)
    # the steady torque enters at the packet (nodes 6-10) and nothing loads the rings: the bars' static torsion
    # is zero, so total and dynamic torsion are the same signal
    dyn = run.signal("ring_17_packet_dynamic_torsion").values
    assert abs(tors[0]) <= 1e-9 * np.abs(dyn).max()
    np.testing.assert_allclose(tors, dyn, atol=1e-9 * np.abs(dyn).max())


def test_block_forces_are_the_springs_at_the_stator_points_static_share_in_the_total_only(model, run):
    """By hand (the stator rigid, small rotations, its node 20 at x_20): a block at p deflects by
    d = u_20 + psi_20 x (p - x_20), its force is k d + c d' in the block's principal frame; the total
    from q, the dynamic part from q - q_static. A total taken from q - q_static, or a dynamic part
    without the static state removed, fails; so does a wrong lever."""
    s20 = dofs.node_start(20)
    x20 = model.geometry.positions[20]
    q_st = model.static_state[:, None]
    for blk in "ABC":
        c = next(c for c in model.couplings if c.name == f"silent_block_{blk}")
        assert (c.node_a, c.node_b) == (20, 0)
        F, r = np.asarray(c.frame), np.asarray(c.point) - x20
        k, b = np.asarray(c.stiffness[:3])[:, None], np.asarray(c.damping[:3])[:, None]

        def force(q, qd):
            d = q[s20:s20 + 3] + np.cross(q[s20 + 3:s20 + 6], r, axis=0)
            dd = qd[s20:s20 + 3] + np.cross(qd[s20 + 3:s20 + 6], r, axis=0)
            return k * (F @ d) + b * (F @ dd)

        total = np.linalg.norm(force(run.q, run.qd), axis=0)
        dynamic = np.linalg.norm(force(run.q - q_st, run.qd), axis=0)
        np.testing.assert_allclose(run.signal(f"silent_block_{blk}_total_force").values, total, rtol=1e-9)
        np.testing.assert_allclose(run.signal(f"silent_block_{blk}_dynamic_force").values, dynamic,
                                   rtol=1e-9, atol=1e-9 * dynamic.max())
        assert total[0] > 0.1 * dynamic.max() and np.ptp(total) > 1e-3 * total[0]  # both shares matter here


def test_rolling_mode_turns_rotor_and_wheelset_in_the_gear_ratio(model):
    """A rigid extra turn of the whole train (the rolling mode: rotor turn r_G/r_P times the wheel side's, the
    pure-rolling condition of the gear pair) leaves the mesh and every spring unloaded; the spins it gives
    are then in the tooth ratio, rotor_speed / wheelset_speed = r_G / r_P = z_G / z_P."""
    g = model.params.gear
    wheel_side = spin_mode((19, *dofs.HOLLOW_NODES, *dofs.WHEELSET_NODES))
    assert wheel_side[dofs.index("phi_19")] == 1.0 and wheel_side.sum() == 13
    a = 2.5  # rad/s more at the wheel
    mode = spin_mode(dofs.BLOCKS[0].nodes) * g.r_G / g.r_P + wheel_side
    assert abs(model.mesh.c_G @ mode) < 1e-12 and np.linalg.norm(model.K @ mode) < 1e-6 * np.linalg.norm(model.K)
    q = model.static_state[:, None]
    sig = {s.name: s.values for s in derived_signals(model, np.zeros(1), q, a * mode[:, None])}
    omega_R, omega_W = (w * (1 + model.s0) for w in operating_spins(model.params))
    assert sig["wheelset_speed"][0] == pytest.approx(omega_W + a, rel=1e-12)
    assert sig["rotor_speed"][0] == pytest.approx(omega_R + a * g.r_G / g.r_P, rel=1e-12)
    assert sig["rotor_speed"][0] / sig["wheelset_speed"][0] == pytest.approx(g.z_G / g.z_P, rel=1e-12)


def test_spins_start_at_rolling_and_follow_the_fault(model, run):
    # steady rolling at creepage s0 (eq. 19: s = s0 + (r phi' - w') / v, so the wheel turns at v (1 + s0) / r);
    # the rotor r_G / r_P = 81 / 23 times as fast
    p = model.params
    omega_W = p.operating_point.speed * (1 + model.s0) / p.wheel_rail.r
    rotor, wheel = run.signal("rotor_speed").values, run.signal("wheelset_speed").values
    assert wheel[0] == pytest.approx(omega_W, rel=1e-12) and rotor[0] == pytest.approx(omega_W * 81 / 23, rel=1e-12)
    assert run.signal("creepage_28").values[0] == pytest.approx(model.s0, rel=1e-9)
    assert np.ptp(rotor) > 1e-3 * rotor[0]  # the short-circuit torque jerks the rotor
    assert run.signal("rotor_speed").unit == "rad/s"


def test_each_signal_computed_alone_is_that_signal_among_all(model, run):
    """derived_signals(names=...) computes only what the named signals need: the same values, bit for bit."""
    every = derived_signals(model, run.t, run.q, run.qd)
    assert len({s.name for s in every}) == len(every) == 25
    for s in every:
        alone, = derived_signals(model, run.t, run.q, run.qd, names=(s.name,))
        assert alone.name == s.name and alone.unit == s.unit and np.array_equal(alone.values, s.values), s.name
    assert derived_signals(model, run.t, run.q, run.qd, names=("no_such_signal",)) == []
