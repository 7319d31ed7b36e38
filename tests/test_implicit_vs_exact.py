"""The implicit integrator is a second opinion on the exact propagator (second, independent formulation)."""
import numpy as np
import pytest

from exudyn_drive.reference.exact import propagate_exact
from exudyn_drive.reference.implicit import integrate_implicit
from exudyn_drive.reference.run import build_system


@pytest.fixture(scope="module")
def linear_pair(model):
    s = build_system(model, "linear")
    return s, propagate_exact(s, 0.02, 1e-4)


def test_implicit_matches_exact_on_the_linear_drive_at_a_fine_step(linear_pair):
    s, ex = linear_pair
    im = integrate_implicit(s, 0.02, 1e-6, output_every=100)
    assert np.abs(im.y - ex.y).max() < 1e-6 * np.abs(ex.y).max()


def test_implicit_error_against_exact_falls_with_the_square_of_the_step(linear_pair):
    s, ex = linear_pair
    errs = []
    for h in (1e-5, 5e-6):
        im = integrate_implicit(s, 0.02, h, output_every=int(round(1e-4 / h)))
        errs.append(np.abs(im.y - ex.y).max())
    order = np.log2(errs[0] / errs[1])
    assert 1.8 < order < 2.2


def test_implicit_and_exact_agree_on_the_backlash_events(model):
    s = build_system(model, "backlash")
    ex = propagate_exact(s, 0.03, 1e-4)
    im = integrate_implicit(s, 0.03, 2e-6, output_every=50)
    assert [(e.before, e.after) for e in im.events] == [(e.before, e.after) for e in ex.events]
    for a, b in zip(im.events, ex.events):
        assert a.time == pytest.approx(b.time, abs=2e-6)  # within one implicit step
    assert np.abs(im.y - ex.y).max() < 1e-3 * np.abs(ex.y).max()
