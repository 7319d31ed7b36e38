"""The drive's Campbell diagram (`studies.campbell`, `exudyn-drive campbell`).

What can fail: a branch jumping to another mode between speeds, a wrong whirl direction or label,
a crossing that is not where a direct eigenvalue solve puts the line, the operating point not
following the speed, bad input accepted. References: a direct solve of eq. (27) at the speed
(`analysis.modes.damped_modes`, its own state-space formulation, not the tracker's); the orbit
sense from sampling the motion Re(x e^{i w t}) over one period (signed area, not the orbit-parameter
formula); the excitation frequencies from the data (v / r, r_G / r_P, the fault's 90 Hz); the speed
series' creepage rule s0(v) = 0.005 s_max(v) / s_max(200 km/h).
"""
from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from exudyn_drive.analysis.modes import damped_modes, damped_shapes
from exudyn_drive.cli import main
from exudyn_drive.drive import DriveModel, dofs
from exudyn_drive.drive.creep import adhesion_law
from exudyn_drive.errors import DriveInputError
from exudyn_drive.parameters import data_file, load_parameters
from exudyn_drive.studies.campbell import drive_campbell, excitation_lines, speed_grid


def _model_at(params, v_kmh: float) -> DriveModel:
    """The drive at v with the speed series' creepage (scenarios/speed_series.py): 0.005 s_max(v) / s_max(200)."""
    law = adhesion_law(params)
    s0 = 0.005 / law.maximum(200 / 3.6)[0] * law.maximum(v_kmh / 3.6)[0]
    return DriveModel.build(params, s0=s0, speed=v_kmh / 3.6)


def _direct(params, v_kmh: float, eigenvalue: complex):
    """(eigenvalue, velocity shape, mass matrix) of the direct solve nearest to ``eigenvalue``."""
    m = _model_at(params, v_kmh)
    pairs = damped_shapes(m.M, m.B, m.K)
    lam, x = min(pairs, key=lambda p: abs(p[0] - eigenvalue))
    return lam, x, m.M


def _orbit_sense(x: np.ndarray, nodes) -> np.ndarray:
    """Signed area of each node's orbit (v, w) = Re((x_v, x_w) e^{i t}) sampled over a period; > 0 turns +y -> +z."""
    t = np.linspace(0.0, 2 * np.pi, 721)
    out = []
    for n in nodes:
        v = np.real(x[dofs.index(f"v_{n}")] * np.exp(1j * t))
        w = np.real(x[dofs.index(f"w_{n}")] * np.exp(1j * t))
        out.append(0.5 * np.sum(v[:-1] * w[1:] - w[:-1] * v[1:]))
    return np.array(out)


@pytest.fixture(scope="module")
def fine(params):
    """100-130 km/h in 10 km/h steps, the branches below 130 Hz, crossings on the grid only."""
    return drive_campbell(params, np.linspace(100.0, 130.0, 4), f_max_hz=130.0, refine=False)


@pytest.fixture(scope="module")
def wide(params):
    """50, 150, 250 km/h, the branches below 420 Hz (the rotor's bending pair near 380 Hz included)."""
    return drive_campbell(params, [50.0, 150.0, 250.0], f_max_hz=420.0, refine=False)


def test_the_creepage_and_the_lines_follow_the_speed(params, fine):
    # the speed series' rule, and the lines from the data: v / r, times r_G / r_P, the fault's 90 Hz, z_P x rotor
    law = adhesion_law(params)
    v = fine.speeds_kmh / 3.6
    expected_s0 = [0.005 / law.maximum(200 / 3.6)[0] * law.maximum(x)[0] for x in v]
    np.testing.assert_allclose(fine.s0, expected_s0, rtol=1e-12)
    wheel = v / params.wheel_rail.r / (2 * np.pi)
    np.testing.assert_allclose(fine.lines_hz["wheelset_1x"], wheel, rtol=1e-12)
    np.testing.assert_allclose(fine.lines_hz["rotor_1x"], wheel * 0.405 / 0.115, rtol=1e-12)   # r_G, r_P of the data
    np.testing.assert_allclose(fine.lines_hz["gear_mesh"], 23 * wheel * 0.405 / 0.115, rtol=1e-12)
    np.testing.assert_allclose(fine.lines_hz["fault_torque"], 90.0, rtol=1e-12)


def test_every_branch_point_is_an_eigenvalue_of_a_direct_solve_with_its_label(params, fine):
    # the same matrices solved by damped_modes: the eigenvalue to 1e-9 and the same energy label
    for k in (0, len(fine.speeds_kmh) - 1):
        direct = [m for m in damped_modes(_model_at(params, fine.speeds_kmh[k])) if m.oscillatory]
        for b in range(fine.n_branches):
            lam = fine.real_parts[k, b] + 2j * np.pi * fine.frequencies_hz[k, b]
            near = min(direct, key=lambda m: abs(m.eigenvalue - lam))
            assert abs(near.eigenvalue - lam) < 1e-9 * abs(lam), (k, b)
            assert near.label == fine.labels[k][b], (k, b, near.label, fine.labels[k][b])


def test_branches_stay_on_their_mode_from_speed_to_speed(fine):
    # MAC of every step near 1, and no branch moves by more than half the gap to its nearest neighbour
    assert fine.mac.min() > 0.9, fine.mac.min(axis=0)
    f = fine.frequencies_hz
    for k in range(len(fine.speeds_kmh) - 1):
        for b in range(fine.n_branches):
            gap = min(np.abs(np.delete(f[k], b) - f[k, b]))
            if gap > 1.0:
                assert abs(f[k + 1, b] - f[k, b]) < 0.5 * gap, (k, b, f[k, b], f[k + 1, b], gap)
    assert all(fine.branch_label(b) == fine.labels[0][b] == fine.labels[-1][b] for b in range(fine.n_branches)
               if not fine.labels[0][b].startswith(("stator", "wheelset")))   # creep-free modes keep their label


def test_the_rotor_whirl_directions_agree_with_the_sampled_orbits_and_the_gyroscopic_split(params, wide):
    # the rotor's bending pair near 380 Hz: a forward and a backward branch at every speed
    rotor = [b for b in range(wide.n_branches) if wide.branch_label(b).startswith("rotor bending")
             and 360 < wide.frequencies_hz[0, b] < 400]
    whirls = {wide.whirl[k][b] for k in range(3) for b in rotor}
    assert whirls == {"forward", "backward"}, whirls
    for b in rotor:
        w = wide.whirl[-1][b]
        lam = wide.real_parts[-1, b] + 2j * np.pi * wide.frequencies_hz[-1, b]
        lam_d, x, _ = _direct(params, wide.speeds_kmh[-1], lam)
        assert abs(lam_d - lam) < 1e-9 * abs(lam)
        sense = _orbit_sense(x, dofs.ROTOR_SHAFT_NODES)
        moving = np.abs(sense) > 1e-2 * np.abs(sense).max()
        assert np.all(np.sign(sense[moving]) == (1 if w == "forward" else -1)), (b, w, sense)
        # gyroscopic stiffening: forward whirl rises with the rotor's spin, backward whirl falls
        df = np.diff(wide.frequencies_hz[:, b])
        assert np.all(df > 0.5) if w == "forward" else np.all(df < -0.5), (b, w, wide.frequencies_hz[:, b])


def test_without_gyroscopic_terms_the_rotor_pair_does_not_split_with_speed(params):
    p = replace(params, model=replace(params.model, gyroscopic=False))
    d = drive_campbell(p, [50.0, 250.0], f_max_hz=420.0, refine=False, lines=("rotor_1x",))
    rotor = [b for b in range(d.n_branches) if d.branch_label(b).startswith("rotor bending")
             and 360 < d.frequencies_hz[0, b] < 400]
    assert len(rotor) == 2
    assert np.abs(d.frequencies_hz[1, rotor] - d.frequencies_hz[0, rotor]).max() < 0.05   # Hz; 20 Hz with them
    assert not d.gyroscopic


def test_refined_crossings_are_where_a_direct_solve_has_the_line_frequency(params):
    # the window holds the 90 Hz fault line's crossing with a hollow-shaft bending mode (83.0 km/h on the
    # default data) and two of the rotor's 1x line
    d = drive_campbell(params, [82.0, 87.0], f_max_hz=100.0, lines=("fault_torque", "rotor_1x"))
    fault = [c for c in d.crossings if c.line == "fault_torque"]
    rotor = [c for c in d.crossings if c.line == "rotor_1x"]
    assert fault and rotor
    for c in fault + rotor:
        assert 82.0 < c.speed_kmh < 87.0
        v = c.speed_kmh / 3.6
        line_hz = 90.0 if c.line == "fault_torque" else v / params.wheel_rail.r * 0.405 / 0.115 / (2 * np.pi)
        assert c.frequency_hz == pytest.approx(line_hz, rel=1e-12)
        direct = [m for m in damped_modes(_model_at(params, c.speed_kmh)) if m.oscillatory]
        near = min(direct, key=lambda m: abs(m.im_hz - line_hz))
        assert near.im_hz == pytest.approx(line_hz, rel=1e-8), (c, near)
        assert near.zeta == pytest.approx(c.damping_ratio, rel=1e-6)
        assert near.label == c.label
        assert c.lightly_damped == (c.damping_ratio < d.zeta_max)


def test_the_default_grid_starts_at_the_adhesion_characteristics_first_speed(params):
    v = speed_grid(params, 0.0, 250.0, 50)
    np.testing.assert_allclose(v, np.arange(5.0, 251.0, 5.0))   # adhesion.speed_min = 5 km/h, 5 km/h steps
    np.testing.assert_allclose(speed_grid(params, 20.0, 40.0, 3), [20.0, 30.0, 40.0])


def test_tooth_numbers_decide_the_gear_mesh_line(params):
    assert "gear_mesh" in excitation_lines(params)
    p = replace(params, gear=replace(params.gear, z_P=0.0, z_G=0.0))
    assert set(excitation_lines(p)) == {"rotor_1x", "wheelset_1x", "fault_torque"}
    with pytest.raises(DriveInputError, match="gear.z_P"):
        drive_campbell(p, [100.0, 110.0], lines=("gear_mesh",))


@pytest.mark.parametrize("speeds,expected", [
    (["-5", "250", "10"], "--speed-kmh MIN = -5"),
    (["nan", "250", "10"], "--speed-kmh MIN = nan"),
    (["0", "inf", "10"], "--speed-kmh MAX = inf"),
    (["100", "100", "10"], "expected MIN < MAX"),
    (["200", "100", "10"], "expected MIN < MAX"),
    (["0", "250", "1"], "--speed-kmh N = 1"),
    (["0", "250", "4.5"], "--speed-kmh N = 4.5"),
    (["50", "100", "100000000"], "--speed-kmh N = 1e+08: expected an integer number of speeds from 2 to 2000"),  # was not bounded: ran for ever
    (["0", "300", "10"], "adhesion.speed_max"),
    (["0", "4", "10"], "adhesion.speed_min"),
])
def test_bad_speed_ranges_are_one_line_naming_the_option(tmp_path, capsys, speeds, expected):
    assert main(["campbell", "--speed-kmh", *speeds, "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0] and "--speed-kmh" in err[0], err
    assert not (tmp_path / "c").exists()


def test_bad_arguments_of_the_api_are_refused(params):
    for speeds in ([5.0], [5.0, float("nan")], [10.0, 5.0], [1.0, 10.0], [100.0, 300.0]):
        with pytest.raises(DriveInputError, match="speeds_kmh"):
            drive_campbell(params, speeds)
    with pytest.raises(DriveInputError, match="zeta_max"):
        drive_campbell(params, [10.0, 20.0], zeta_max=0.0)
    with pytest.raises(DriveInputError, match="f_max_hz"):
        drive_campbell(params, [10.0, 20.0], f_max_hz=float("nan"))


def test_the_command_writes_the_tables_with_units_the_figure_and_the_json(tmp_path, capsys):
    import csv
    import json

    out = tmp_path / "c"
    rc = main(["campbell", "--speed-kmh", "0", "250", "2", "--f-max", "15", "--no-refine", "--out", str(out),
               "--json", str(tmp_path / "c.json")])
    assert rc == 0
    printed = capsys.readouterr().out
    assert "starts at adhesion.speed_min = 5 km/h" in printed
    with open(out / "campbell_branches.csv") as f:
        header = next(csv.reader(f))
    assert header == ["speed [km/h]", "s0 [-]", "branch [-]", "frequency [Hz]", "damping_ratio [-]",
                      "real_part [1/s]", "mac [-]", "whirl [-]", "label [-]"]
    with open(out / "campbell_lines.csv") as f:
        assert next(csv.reader(f)) == ["speed [km/h]", "rotor_1x [Hz]", "wheelset_1x [Hz]", "fault_torque [Hz]",
                                       "gear_mesh [Hz]"]
    with open(out / "campbell_crossings.csv") as f:
        rows = list(csv.DictReader(f))
    data = json.loads((tmp_path / "c.json").read_text())
    assert len(rows) == len(data["crossings"]) > 0 and data["speeds_kmh"] == [5.0, 250.0]
    assert (out / "campbell.png").stat().st_size > 10_000
    lightly = [r for r in rows if r["lightly_damped [-]"] == "1"]
    assert f"{len(lightly)} lightly damped (zeta < 0.2)" in printed
    assert math.isclose(float(rows[0]["speed [km/h]"]), min(float(r["speed [km/h]"]) for r in rows))


def test_paper_like_data_draws_no_gyroscopic_split_and_says_so(tmp_path, capsys):
    p = load_parameters(data_file("paper_like_drive.toml"))
    assert not p.model.gyroscopic
    rc = main(["campbell", "--params", str(data_file("paper_like_drive.toml")), "--speed-kmh", "100", "200", "2",
               "--f-max", "12", "--no-refine", "--no-figures", "--out", str(tmp_path / "p")])
    assert rc == 0
    assert "gyroscopic terms off" in capsys.readouterr().out
    assert not (tmp_path / "p" / "campbell.png").exists()


def test_arguments_of_the_wrong_kind_are_refused_by_name(params, model):
    """Guards against (found by a fuzzing review): AttributeError for params None or a DriveModel, ValueError for
    speeds ['a', 'b'], TypeError for f_max_hz 'x' and for progress=5 once computing had started; lines='gear_mesh'
    was taken letter by letter; refine='no' was taken as True."""
    for args, kw, message in (((None, [10.0, 20.0]), {}, "params = NoneType"),
                              ((model, [10.0, 20.0]), {}, "params = DriveModel"),
                              ((params, ["a", "b"]), {}, "speeds_kmh = ['a', 'b']"),
                              ((params, [10.0, 20.0]), {"f_max_hz": "x"}, "f_max_hz = 'x': expected a number"),
                              ((params, [10.0, 20.0]), {"lines": "gear_mesh"}, "lines = 'gear_mesh': expected a list"),
                              ((params, [10.0, 20.0]), {"progress": 5}, "progress = 5: expected a function"),
                              ((params, [10.0, 20.0]), {"refine": "no"}, "refine = 'no': expected True or False")):
        with pytest.raises(DriveInputError, match=re.escape(message)):
            drive_campbell(*args, **kw)
