"""The stability map's boundary lies at the adhesion maximum (mu'(s0) = 0), and why."""
import numpy as np
import pytest

from exudyn_drive.drive import DriveModel
from exudyn_drive.studies.stability import (boundary_rows, eigen_summary, stability_boundary, stability_map,
                                            stability_point)
from exudyn_drive.studies.store import read_csv

SPEEDS = [80.0, 200.0]
S0 = [float(x) for x in np.geomspace(0.006, 0.05, 10)]  # grid ratio 1.27


@pytest.fixture(scope="module")
def smap(tmp_path_factory):
    out = tmp_path_factory.mktemp("stability")
    rep, paths = stability_map(SPEEDS, S0, out=out, workers=2, progress=False, log=None)
    assert rep.complete
    return out, rep, paths


def test_files_and_units(smap):
    out, rep, paths = smap
    names = {p.name for p in paths}
    assert {"stability_map.csv", "stability_boundary.csv", "stability_map.png"} <= names
    header = (out / "stability_map.csv").read_text().splitlines()[0]
    for col in ("speed [km/h]", "s0 [-]", "max_real_part [1/s]", "max_real_part [Hz]", "least_damping_ratio [-]",
                "least_damped_mode [-]", "s_max [-]", "dmu_ds(s0) [-]"):
        assert col in header
    assert (out / "stability_map.png").stat().st_size > 10_000
    assert len(read_csv(out / "stability_map.csv")) == len(SPEEDS) * len(S0)


def test_unstable_exactly_where_the_creep_slope_is_negative(smap):
    """On every grid point: Re_max > 0 if and only if mu'(s0) < 0 (b11 < 0)."""
    _, rep, _ = smap
    for r in rep.rows:
        assert (r["max_real_part [1/s]"] > 0) == (r["dmu_ds(s0) [-]"] < 0), r
        assert (r["b11 [N s/m]"] < 0) == (r["dmu_ds(s0) [-]"] < 0)


def test_grid_boundary_brackets_the_adhesion_maximum(smap):
    _, rep, _ = smap
    for b in boundary_rows(rep.rows):
        lo, hi = b["divergence_last_stable_s0 [-]"], b["divergence_first_unstable_s0 [-]"]
        assert lo is not None and hi is not None
        assert lo < b["s_max [-]"] < hi  # within one grid spacing
        assert hi / lo == pytest.approx(S0[1] / S0[0], rel=1e-9)


def test_divergence_boundary_is_the_adhesion_maximum_to_root_tolerance(params):
    """Not 'near': the real eigenvalue crosses zero where psi^T B psi = 2 r^2 b11 psi_w^2 = 0."""
    v = 200.0
    law = DriveModel.build(params, speed=v / 3.6).law
    s_max = law.maximum(v / 3.6)[0]
    s_b = stability_boundary(params, v, 0.8 * s_max, 1.2 * s_max, xtol=1e-11)
    assert s_b == pytest.approx(s_max, rel=1e-7)
    # just past the maximum the unstable mode is the real rolling-velocity mode
    for f, sign in ((0.99, -1), (1.01, 1)):
        e = eigen_summary(DriveModel.build(params, s0=f * s_max, speed=v / 3.6))
        assert np.sign(e["top"].eigenvalue.real) == sign
        assert e["rigid"].eigenvalue == 0.0  # the rolling angle, exactly
    assert e["top"].eigenvalue.imag == 0.0 and "overdamped: drive-chain torsion" in e["top"].label


def test_structural_damping_does_not_act_on_the_rolling_mode(model):
    psi = model.rigid_mode
    rest = psi @ (model.B - model.B_ad) @ psi
    creep = psi @ model.B_ad @ psi
    assert abs(rest) < 1e-12 * abs(creep)
    r = model.contacts[0].r
    w = psi[[model.coordinate_names.index("phi_28"), model.coordinate_names.index("phi_30")]]
    assert creep == pytest.approx(r**2 * sum(c.b11 * wi**2 for c, wi in zip(model.contacts, w)), rel=1e-10)


@pytest.mark.parametrize("gyroscopic, bound", [(True, 1.05), (False, 1.01)])
def test_oscillatory_instability_starts_just_past_the_maximum(params, gyroscopic, bound):
    """Oscillations need the negative creep damping to beat the structural one: past s_max. Measured at
    200 km/h: 1.0286 s_max with the gyroscopic terms (a wheelset bending-z mode at 22.1 Hz, coupled to
    bending y by the wheels' spin), 1.0061 s_max without (the 29.4 Hz one)."""
    from dataclasses import replace

    params = replace(params, model=replace(params.model, gyroscopic=gyroscopic))
    v = 200.0
    s_max = DriveModel.build(params, speed=v / 3.6).law.maximum(v / 3.6)[0]
    s_osc = stability_boundary(params, v, s_max * (1 + 1e-6), 1.2 * s_max, oscillatory=True, xtol=1e-8)
    assert s_max < s_osc < bound * s_max
    row = stability_point(DriveModel.build(params, s0=0.5 * (s_max + s_osc), speed=v / 3.6))
    assert row["unstable [-]"] == 1 and row["oscillatory_unstable [-]"] == 0
