"""The parameter file: units, labels, sources, user overrides, and bad input named by key."""
import math
import tomllib

import numpy as np
import pytest

from exudyn_drive.parameters import ParameterError, data_file, load_parameters, parameter_table


def test_default_values_arrive_in_si_units(params):
    # docs/parameters.md: 200 km/h, backlash 0.3 mm, helix 15 deg, contact a = 8.30 mm
    assert params.operating_point.speed == pytest.approx(200 / 3.6)
    assert params.gear.u_G == pytest.approx(0.3e-3)
    assert params.gear.beta == pytest.approx(math.radians(15))
    assert params.wheel_rail.a == pytest.approx(8.30e-3)
    assert params.wheel_rail.G == pytest.approx(80.8e9)


def test_every_default_entry_has_unit_label_and_source():
    rows = parameter_table()
    assert len(rows) > 100
    for row in rows:
        assert row["label"] in {"S", "D", "E", "C"}, row
        assert row["source"].strip(), row
        assert isinstance(row["unit"], str), row


def test_layout_numbers_of_parameters_md_are_consistent():
    # Recomputed here from the raw layout numbers of docs/parameters.md, not through our loader's checks.
    raw = tomllib.loads(data_file("default_drive.toml").read_text())
    lay, gear, rotor = raw["layout"], raw["gear"], raw["rotor"]
    p19 = np.array(lay["point_19"]["value"])
    dy = lay["rotor_axis_y"]["value"] - p19[1]
    dz = lay["rotor_axis_z"]["value"] - p19[2]
    assert math.hypot(dy, dz) == pytest.approx(gear["r_P"]["value"] + gear["r_G"]["value"], abs=1e-4)  # 0.52 m
    assert math.degrees(math.atan2(dy, dz)) == pytest.approx(gear["gamma"]["value"], abs=0.01)  # 15 deg
    x_pinion = lay["rotor_x_origin"]["value"] - rotor["node_x"]["value"][-1]
    assert x_pinion == pytest.approx(p19[0], abs=1e-9)  # gear plane x_S = -0.45 m
    # bearings B1 (node 3) at x_S = 0.61 and B2 (node 14) at x_S = -0.31 (docs/parameters.md)
    assert lay["rotor_x_origin"]["value"] - rotor["node_x"]["value"][2] == pytest.approx(0.61)
    assert lay["rotor_x_origin"]["value"] - rotor["node_x"]["value"][13] == pytest.approx(-0.31)


def test_user_file_overrides_only_its_keys(tmp_path, params):
    f = tmp_path / "mine.toml"
    f.write_text('[gear]\nk_G = 2.0e9\nu_G = { value = 0.2, unit = "mm" }\n'
                 '[operating_point]\nspeed = { value = 40.0, unit = "m/s" }\n')
    p = load_parameters(f)
    assert p.gear.k_G == 2.0e9
    assert p.gear.u_G == pytest.approx(0.2e-3)
    assert p.operating_point.speed == pytest.approx(40.0)
    assert p.gear.r_P == params.gear.r_P and p.rotor == params.rotor


def test_plain_number_takes_the_default_files_unit(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text("[operating_point]\nspeed = 160\n[gear]\nu_G = 0.25\n")  # km/h and mm in the default file
    p = load_parameters(f)
    assert p.operating_point.speed == pytest.approx(160 / 3.6)
    assert p.gear.u_G == pytest.approx(0.25e-3)


BAD = [
    ("[gear]\nk_G = -2.5e9\n", "key 'gear.k_G' = -2.5e+09 N/m: expected > 0"),
    ("[gear]\nk_G = 0\n", "key 'gear.k_G' = 0 N/m: expected > 0"),
    ("[gear]\nk_G = nan\n", "key 'gear.k_G' = nan: expected a finite number in N/m"),
    ("[gear]\nk_G = inf\n", "key 'gear.k_G' = inf: expected a finite number in N/m"),
    ("[gear]\nk_G = \"stiff\"\n", "key 'gear.k_G' = 'stiff': expected a finite number in N/m"),
    ("[gear]\nk_GG = 1e9\n", "key 'gear.k_GG': unknown parameter; did you mean 'gear.k_G'?"),
    ("[gearbox]\nI_G = 30\n", "key 'gearbox': unknown parameter; did you mean"),
    ("[gear]\nu_G = 0\n", "key 'gear.u_G' = 0 mm: expected > 0"),
    ("[gear]\nu_G = { value = 0.3, unit = \"N\" }\n", "key 'gear.u_G' = 0.3 N: unit 'N' is a force, expected a length"),
    ("[gear]\nu_G = { value = 0.3, unit = \"furlong\" }\n", "unknown unit 'furlong'"),
    ("[gear]\nalpha = 95\n", "key 'gear.alpha' = 95 deg: expected an angle between -90 and 90 deg"),
    ("[rotor]\npacket_body_mass = -100\n", "key 'rotor.packet_body_mass' = -100 kg: expected > 0"),
    ("[rotor]\nnode_x = [0.0, 1.0]\n", "key 'rotor.node_x': expected 16 numbers, got 2"),
    ("[rotor_bearings]\nB1_k_eta = -1e9\n", "key 'rotor_bearings.B1_k_eta' = -1e+09 N/m: expected > 0"),
    ("[silent_blocks]\nC_k = [1e7, -1e7, 1e7]\n", "key 'silent_blocks.C_k' = [1e+07, -1e+07, 1e+07]: expected every entry > 0"),
    ("[operating_point]\ns0 = 0.7\n", "key 'operating_point.s0' = 0.7 -: expected a creepage between 0 and 0.5"),
    ("[operating_point]\ns0 = -0.01\n", "expected a creepage between 0 and 0.5"),
    ("[operating_point]\nspeed = -200\n", "key 'operating_point.speed' = -200 km/h: expected > 0"),
    ("[adhesion]\ncondition = \"damp\"\n", "key 'adhesion.condition' = 'damp': expected one of ['dry', 'wet']"),
    ("[adhesion.dry]\nA = 1.5\n", "key 'adhesion.dry.A' = 1.5 -: expected between 0 and 1"),
    ("[layout]\npoint_19 = [-0.45, -0.2, -0.40228]\n", "key 'layout.point_19' = [-0.45, -0.2, -0.40228]: centre distance"),
    ("[gear]\nr_G = 0.5\n", "expected r_P + r_G = 0.61500 m"),
    ("[gear]\ngamma = 20\n", "key 'gear.gamma' = 20.000 deg: the layout puts the centre line at 15.000 deg"),
    ("[layout]\npoint_19 = [-0.40, -0.10459, -0.40228]\n", "expected the gear plane at the pinion"),
    ("[hollow_shaft]\ninner_diameter = 0.35\n", "key 'hollow_shaft.inner_diameter' = 0.35 m: expected less than the outer diameter"),
    ("[rotor]\nring_17_x = 2.0\n", "key 'rotor.ring_17_x' = 2.0 m: expected a position on the rotor shaft"),
    ("[gear]\nk_G = { value = 1e9, units = \"N/m\" }\n", "key 'gear.k_G': expected a number or a table with 'value'"),
    ("[gear]\nk_G\n", "not valid TOML"),
    ("gear = 5\n", "key 'gear': expected a table of parameters"),
    ("[adhesion]\nspeed_min = 300\n", "key 'adhesion.speed_min' = 300 km/h: expected below adhesion.speed_max"),
    ("[operating_point]\nspeed = 300\n", "key 'operating_point.speed' = 300 km/h: outside the adhesion characteristic"),
    ("[operating_point]\ns0 = 0.4\n", "key 'operating_point.s0' = 0.4: outside the adhesion characteristic"),
    ("[adhesion]\nmodel = 5\n", "key 'adhesion.model' = 5: expected one of ['polach']"),
    ("[adhesion]\nmodel = \"polak\"\n", "did you mean 'polach'?"),
    ("[meta]\nname = 5\n", "key 'meta.name' = 5: expected a string"),
    ("[rotor]\nnode_x = [0.0, 0.06, 0.12, 0.22, 0.32, 0.42, 0.50, 0.58, 0.66, 0.74, 0.82, 0.90, 0.97, 1.04, 1.11, \"x\"]\n",
     "key 'rotor.node_x'"),
    ("[rotor]\nnode_x = [0.0, 0.06, 0.12, 0.22, 0.32, 0.42, 0.50, 0.58, 0.66, 0.74, 0.82, 0.90, 0.97, 1.11, 1.04, 1.18]\n",
     "expected strictly increasing node positions"),
    ("[layout]\nsilent_block_A = [0.55, 0.25]\n", "key 'layout.silent_block_A': expected 3 numbers, got 2"),
    ("[rotor]\nelement_outer_diameter = [0.10, 0.10, 0.13, 0.13, 0.16, 0.16, 0.16, 0.16, 0.16, 0.16, 0.13, 0.13, 0.13, 0.10, -0.1]\n",
     "expected every entry > 0"),
    ("[silent_blocks]\nloss_factor = -0.1\n", "key 'silent_blocks.loss_factor' = -0.1 -: expected >= 0"),
    ("[short_circuit]\nphase = \"contiguous\"\n", "did you mean 'continuous'?"),
    ("[short_circuit]\nfrequency = 0\n", "key 'short_circuit.frequency' = 0 Hz: expected > 0"),
    ("[track]\nk_R = { value = 8.1e7, unit = \"N m/rad\" }\n", "is a rotational stiffness, expected a stiffness"),
    ("[disc_clutch]\nk_torsion = { value = 2e6, unit = \"N/m\" }\n", "is a stiffness, expected a rotational stiffness"),
    ("[wheelset]\nwheel_mass = true\n", "key 'wheelset.wheel_mass' = True: expected a finite number in kg"),
]


@pytest.mark.parametrize("text,message", BAD, ids=[m[:40] for _, m in BAD])
def test_bad_parameter_file_is_rejected_with_the_key_named(tmp_path, text, message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError) as e:
        load_parameters(f)
    assert any(message in line for line in e.value.lines), e.value.lines
    assert all("\n" not in line for line in e.value.lines)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ParameterError, match="not found"):
        load_parameters(tmp_path / "nope.toml")


def test_all_problems_are_reported_together(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[gear]\nk_G = -1\nk_GG = 2\n[rotor]\npacket_body_mass = 0\n")
    with pytest.raises(ParameterError) as e:
        load_parameters(f)
    assert len(e.value.lines) == 3
