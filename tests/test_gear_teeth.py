"""Tooth numbers and the mesh-stiffness variation in the data: consistent with the radii, or a named error."""
import pytest

from exudyn_drive.parameters import ParameterError, load_parameters


def test_default_tooth_numbers_fit_the_rolling_radii():
    g = load_parameters().gear
    assert (g.z_P, g.z_G) == (23, 81) and g.z_G / g.z_P == pytest.approx(g.r_G / g.r_P, rel=1e-4)
    assert g.k_G_variation == 0.0  # constant mesh stiffness, as in the paper


@pytest.mark.parametrize("gear, message", [
    ({"z_P": 24}, "contradicts r_G / r_P"),          # 81 / 24 = 3.375 against 3.522
    ({"z_G": 0}, "both tooth numbers or neither"),
    ({"z_P": 22.5, "z_G": 79.2375}, "'gear.z_P' = 22.5: expected a whole number of teeth"),
    ({"k_G_variation": 0.5}, "'gear.k_G_variation' = 0.5: expected an amplitude in [0, 0.5)"),
    ({"k_G_variation": -0.1}, "'gear.k_G_variation'"),
])
def test_bad_teeth_or_variation_name_the_key(gear, message):
    with pytest.raises(ParameterError, match=None) as e:
        load_parameters(overrides={"gear": gear})
    assert any(message in line for line in e.value.lines), e.value.lines


def test_no_tooth_numbers_is_allowed():
    g = load_parameters(overrides={"gear": {"z_P": 0, "z_G": 0}}).gear
    assert g.z_P == g.z_G == 0
