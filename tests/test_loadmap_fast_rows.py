"""The load map's rows from runs kept in their system's coordinates (`api.simulate_signals`, q not formed)
are the rows of the runs' `RunResult` (`api.simulate`): peaks to 1e-10, or to the rounding of the coordinates
they are differences of, everything else identical."""
import numpy as np
import pytest

from exudyn_drive.reference.run import SystemRun
from exudyn_drive.studies.cases import Case, SweepConfig, case_spec
from exudyn_drive.studies.loadmap import LOAD_COLUMNS, load_metrics, simulate_case

CASES = [  # (case, config): rising branch; another speed and a numeric phase; the falling branch, diverging
    (Case(200.0, 0.005), SweepConfig(kind="load", modes=80, t_end=0.2)),
    (Case(80.0, 0.01, 1.1), SweepConfig(kind="load", modes=120, t_end=0.1)),
    (Case(200.0, 0.05), SweepConfig(kind="load", modes=80, t_end=2.5)),
    (Case(120.0, 0.004, "continuous"), SweepConfig(kind="load", modes=40, solver="implicit", t_end=0.02)),
]
NUMBERS = tuple(c for c in LOAD_COLUMNS if "_peak [" in c or "_dynamic_factor [" in c)


@pytest.mark.parametrize("case, config", CASES)
def test_rows_without_forming_q_equal_the_rows_of_the_run_result(case, config):
    spec = case_spec(case, config)
    fast, formed = simulate_case(spec, formed=False), simulate_case(spec)
    assert isinstance(fast, SystemRun)
    a, b = load_metrics(fast, spec), load_metrics(formed, spec)
    assert list(a) == list(b) == list(LOAD_COLUMNS)
    # A peak formed from q in two ways (V y row by row, or q = V y first) rounds differently; where it is a
    # difference of large angles (the diverging run's torsion of ring 17, 0.99 rad from angles of up to 2.1e5 rad)
    # by up to a few ulps of them: measured 2.6e-10 to 2.9e-10 rad there (1.2e-15 to 1.4e-15 of max |q|, which is
    # an angle, phi_16; 2.6e-10 relative). The floor is for the angles' peaks [rad] only.
    floor = 1e-14 * float(np.abs(formed.q).max())
    for col in LOAD_COLUMNS:
        if col in NUMBERS and a[col] is not None:
            assert a[col] == pytest.approx(b[col], rel=1e-10, abs=floor if col.endswith("[rad]") else 0.0), col
        else:  # times of the peaks, event counts, first opening, outcome: identical
            assert a[col] == b[col], col
    if case.s0 == 0.05:  # the falling branch: the run diverged and stopped early, both ways
        assert not a["complete [-]"] and a["message [-]"].startswith("diverged") and a["t_end [s]"] < 2.5
    else:
        assert a["complete [-]"] == 1 and a["mesh_contact_losses [-]"] >= 1
