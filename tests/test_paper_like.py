"""The paper_like data file reproduces the paper's lowest eigenvalue, and says what it changed."""
import json
import tomllib

import pytest

from exudyn_drive.cli import main
from exudyn_drive.parameters import PAPER_LIKE_FILE, data_file, parameter_table

# Paper, sect. 5: "couple of complex eigenvalues -0.0258 +- i 2.88 [Hz]" (damping ratio about 0.9 %).
PAPER_RE_HZ, PAPER_IM_HZ = -0.0258, 2.88


def test_paper_like_file_ships_inside_the_package_and_labels_every_change_C():
    path = data_file(PAPER_LIKE_FILE)
    assert "paper_like" in path.name
    raw = tomllib.loads(path.read_text())
    assert raw["meta"]["name"] == "paper_like"
    changed = []

    def walk(node, prefix):
        for key, e in node.items():
            if isinstance(e, dict) and "value" in e:
                changed.append((prefix + key, e))
            elif isinstance(e, dict):
                walk(e, f"{prefix}{key}.")

    walk({k: v for k, v in raw.items() if k != "meta"}, "")
    assert changed
    for key, e in changed:
        assert e["label"] == "C", key
        assert "plausib" in e["source"], key  # each says how far from plausible


def test_paper_like_reproduces_the_paper_eigenvalue(capsys):
    assert main(["modes", "--json", "--params", str(data_file(PAPER_LIKE_FILE))]) == 0
    rep = json.loads(capsys.readouterr().out)
    low = rep["lowest_oscillatory"]
    assert low["im_hz"] == pytest.approx(PAPER_IM_HZ, rel=0.02)
    assert low["re_hz"] == pytest.approx(PAPER_RE_HZ, rel=0.10)
    assert rep["rigid_body_modes"] == 1 and rep["n_dof"] == 187


def test_default_data_differ_from_the_paper_and_the_table_keeps_sources(capsys):
    # the default is physically plausible and does not hit the paper's value (docs/model.md sect. 9)
    default = {r["key"]: r for r in parameter_table()}
    assert default["silent_blocks.loss_factor"]["value"] == 0.15  # rubber 0.1-0.2, not the paper_like 0.005
    assert main(["modes", "--json"]) == 0
    low = json.loads(capsys.readouterr().out)["lowest_oscillatory"]
    assert abs(low["im_hz"] - PAPER_IM_HZ) > 0.02 * PAPER_IM_HZ or abs(low["re_hz"] - PAPER_RE_HZ) > 0.1 * abs(PAPER_RE_HZ)
    rows = {r["key"]: r for r in parameter_table(data_file(PAPER_LIKE_FILE))}
    assert rows["silent_blocks.loss_factor"]["value"] == 0.005 and rows["silent_blocks.loss_factor"]["label"] == "C"
    assert rows["gear.k_G"]["label"] == "E"  # unchanged keys keep the default's label
