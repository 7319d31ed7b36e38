"""Property-based tests (hypothesis) of the parameter loader and the coupling builder."""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from exudyn_drive.drive.couplings import Coupling
from exudyn_drive.parameters import ParameterError, load_parameters
from exudyn_drive.parameters.checks import PLAUSIBLE_FACTOR

POSITIVE_KEYS = [("gear", "k_G", "N/m"), ("rotor", "packet_k_torsion", "N m/rad"), ("stator", "m_S", "kg"),
                 ("track", "k_R", "N/m"), ("wheelset", "wheel_mass", "kg"), ("rotor_bearings", "B2_k_eta", "N/m")]
anything = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12), st.text(max_size=5),
                     st.booleans(), st.lists(st.floats(), max_size=3))


@settings(max_examples=60, deadline=None)
@given(key=st.sampled_from(POSITIVE_KEYS), value=anything)
def test_loader_accepts_a_valid_value_and_names_the_key_of_an_invalid_one(key, value):
    section, name, unit = key
    try:
        p = load_parameters(overrides={section: {name: {"value": value, "unit": unit}}})
    except ParameterError as e:
        assert all(f"'{section}.{name}'" in line for line in e.lines), e.lines
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
        default = getattr(getattr(load_parameters(), section), name)
        plausible = ok and default / PLAUSIBLE_FACTOR <= value <= default * PLAUSIBLE_FACTOR
        assert not plausible, (value, e.lines)
        assert ok or "implausible" not in e.lines[0]
        return
    assert getattr(getattr(p, section), name) == pytest.approx(float(value))
    assert value > 0


@settings(max_examples=40, deadline=None)
@given(name=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=12))
def test_unknown_keys_are_rejected_by_name(name):
    assume(name not in {"r_P", "r_G", "alpha", "beta", "gamma", "k_G", "beta_G", "u_G"})
    with pytest.raises(ParameterError) as e:
        load_parameters(overrides={"gear": {name: 1.0}})
    assert f"'gear.{name}'" in e.value.lines[0] and "unknown parameter" in e.value.lines[0]


def rotation(q):
    q = np.asarray(q, float)
    q = q / np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


nodes = st.sampled_from([3, 6, 14, 16, 17, 19, 20, 21, 25, 28, 30])
quat = st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1)
stiff = st.lists(st.floats(0, 1e10), min_size=6, max_size=6)
vec3 = st.lists(st.floats(-1, 1), min_size=3, max_size=3)


@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(a=nodes, b=nodes, q=quat, k=stiff, point=vec3, shift=vec3, turn=vec3)
def test_any_valid_coupling_is_symmetric_psd_and_free_of_strain_under_rigid_motion(exact_model, a, b, q, k, point,
                                                                                   shift, turn):
    assume(a != b)
    F = rotation(q)
    c = Coupling("fuzz", a, b, tuple(point), tuple(map(tuple, F)), tuple(k), tuple(0.01 * x for x in k))
    geom = exact_model.geometry
    K = c.stiffness_matrix(geom)
    scale = max(1.0, np.abs(K).max())
    np.testing.assert_allclose(K, K.T, atol=1e-9 * scale)
    assert np.linalg.eigvalsh(K).min() > -1e-8 * scale
    from test_couplings import rigid_motion
    qr = rigid_motion(exact_model, np.array(shift), np.array(turn))  # any translation and small rotation
    assert np.abs(c.deformation_matrix(geom) @ qr).max() < 1e-12


@settings(max_examples=40, deadline=None)
@given(k=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=6, max_size=6))
def test_invalid_coupling_stiffness_gives_the_named_error(k):
    assume(not all(math.isfinite(x) and x >= 0 for x in k))
    with pytest.raises(ValueError, match="coupling 'fuzz' stiffness"):
        Coupling("fuzz", 3, 20, (0, 0, 0), tuple(map(tuple, np.eye(3))), tuple(k), (0.0,) * 6)


def test_a_frame_that_is_not_a_rotation_is_refused():
    with pytest.raises(ValueError, match="coupling 'fuzz' frame: expected a 3 x 3 rotation matrix"):
        Coupling("fuzz", 3, 20, (0, 0, 0), ((1, 0, 0), (0, 2, 0), (0, 0, 1)), (1.0,) * 6, (0.0,) * 6)
