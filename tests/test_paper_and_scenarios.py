"""Scenario scripts run (short horizon) and write what they promise; the paper table's reproduced rows hold."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

import exudyn_drive as ed
from exudyn_drive.paper import comparison_rows, default_runs, markdown

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ["short_circuit_200kmh", "speed_series", "creepage_series", "fault_phase", "your_drive", "exudyn_sensors"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_runs_and_writes_parseable_outputs(tmp_path, name):
    out = tmp_path / name
    r = subprocess.run([sys.executable, str(ROOT / "scenarios" / f"{name}.py"), "--t-end", "0.01", "--out", str(out)],
                       capture_output=True, text=True, cwd=ROOT / "scenarios", timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"wrote {out}" in r.stdout
    summaries = list(out.rglob("summary.json"))
    assert summaries
    for s in summaries:
        d = json.loads(s.read_text())
        assert d["complete"] and d["t_end_s"] == pytest.approx(0.01)
        with open(s.parent / "sensors.csv") as f:
            rows = list(csv.reader(f))
        assert rows[0][0] == "time [s]" and len(rows) == 102
    if (out / "my_sensors.csv").exists():  # the analyst's own Exudyn sensors, exported
        rows = list(csv.reader(open(out / "my_sensors.csv")))
        assert rows[0][0] == "time [s]" and len(rows) == 102 and all(len(x) == 4 for x in rows)
    if (out / "series.csv").exists():
        rows = list(csv.reader(open(out / "series.csv")))
        assert len(rows) >= 3 and all(len(x) == len(rows[0]) for x in rows)
    assert list(out.rglob("*.png"))


@pytest.fixture(scope="module")
def table():
    default = ed.paper_case()
    paper_like = ed.paper_case(ed.load_parameters(ed.data_file("paper_like_drive.toml")))
    backlash, linear = default_runs(default)
    return comparison_rows(default, paper_like, backlash, linear, condensation_T=0.05)


def test_paper_comparison_reproduced_rows(table):
    status = {r.quantity: r.status for r in table}
    for q in ("degrees of freedom (Tab. 1)", "blocks RM, G, S, H, W (Tab. 1)", "rigid-body modes of (37)",
              "frequency of the short-circuit torque", "motor torque after 0.2 s",
              "condensation m = 80 suitable (Fig. 8)", "linear vs backlash: gear force differs much (Fig. 9)",
              "linear vs backlash: ring 17 / packet torsion differs less (Fig. 11)",
              "linear vs backlash: bearing B2 differs less than the gear force (Fig. 12)",
              "dominant frequencies of the response (gear force, backlash mesh)"):
        assert status[q] == "reproduced", q
    assert status["lowest oscillatory eigenvalue, paper_like data"] == "calibrated"
    for r in table:
        if r.status == "different":
            assert r.note, r.quantity  # every difference says why
    text = markdown(table)
    assert text.count("| reproduced |") == 10 and "| calibrated |" in text
    assert status["condensation m = 80 with the backlash mesh"] == "different"


def test_condensed_backlash_model_needs_more_than_80_modes():
    """Full model vs m = 80, 120, 160 (exact propagator): the back-flank impacts need the higher modes.
    Measured (default data): full 17 losses / 15 back-flank contacts; m = 80: 12 / 0; m = 120: 13 / 14
    (one grazing back-flank contact and four short openings missed); m = 160: 17 / 15."""
    model = ed.paper_case()
    full, m80, m120, m160 = (ed.simulate(model, "matrix", modes=m).event_summary() for m in (None, 80, 120, 160))
    assert full["back_flank_contacts"] > 10 and m80["back_flank_contacts"] == 0
    assert full["back_flank_contacts"] - 1 <= m120["back_flank_contacts"] <= full["back_flank_contacts"]
    assert abs(m120["mesh_contact_losses"] - full["mesh_contact_losses"]) <= 4
    assert (m160["back_flank_contacts"], m160["mesh_contact_losses"]) == \
        (full["back_flank_contacts"], full["mesh_contact_losses"])


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_refuses_bad_options_before_it_writes(tmp_path, name):
    """Guards against: your_drive.py wrote its parameter file, then a DriveInputError traceback for --t-end -1,
    and a FileExistsError traceback for an --out that is a file (found by a fuzzing review)."""
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    for options, message in ((["--t-end", "-1", "--out", str(tmp_path / "o")], "argument --t-end: -1: expected"),
                             (["--out", str(a_file)], "argument --out:")):
        r = subprocess.run([sys.executable, str(ROOT / "scenarios" / f"{name}.py"), *options],
                           capture_output=True, text=True, cwd=ROOT / "scenarios", timeout=120)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, r.stderr[-800:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_reproduce_paper_refuses_an_empty_out_and_a_file(tmp_path):
    """Guards against: --out '' wrote the whole reproduction into the current folder, over what was there;
    an --out that is a file ended in a traceback (found by a fuzzing review)."""
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    for out, message in (("", "expected a folder name"), (str(a_file), "exists and is not a folder")):
        r = subprocess.run([sys.executable, str(ROOT / "validation" / "reproduce_paper.py"), "--out", out],
                           capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, r.stderr[-800:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
