"""Material properties against closed forms (facts.md: Rayleigh speeds checked numerically)."""

import math

import numpy as np
import pytest

from roadvib.ground import Layer, Material, rayleigh_velocity_ratio

# c_R / c_s from facts.md (independently checked table, 6 digits).
RAYLEIGH_TABLE = [
    (0.20, 0.910996),
    (0.25, 0.919402),
    (0.30, 0.927413),
    (0.35, 0.935013),
    (0.40, 0.942195),
    (0.45, 0.948960),
]


@pytest.mark.parametrize(("nu", "ratio"), RAYLEIGH_TABLE)
def test_rayleigh_ratio_matches_reference_table(nu, ratio):
    # the table has 6 significant digits: agreement to half a unit in the last place
    assert abs(rayleigh_velocity_ratio(nu) - ratio) < 5e-7


def test_rayleigh_ratio_quarter_poisson_closed_form():
    # ν = 1/4: X = 2 - 2/√3 is a root of the Rayleigh cubic (Lamb 1904)
    assert rayleigh_velocity_ratio(0.25) == pytest.approx(math.sqrt(2 - 2 / math.sqrt(3)), 1e-14)


def test_from_velocities_round_trip():
    m = Material.from_velocities(150.0, 300.0, 1900.0, loss_factor=0.05)
    assert m.shear_wave_velocity == pytest.approx(150.0, rel=1e-14)
    assert m.compression_wave_velocity == pytest.approx(300.0, rel=1e-14)
    assert m.poisson_ratio == pytest.approx(1 / 3, rel=1e-14)  # (cp/cs)² = 4 -> ν = 1/3


def test_damping_forms_are_distinct_and_odd_in_frequency():
    f = np.array([-10.0, 10.0])
    hyst = Material(1e8, 0.3, 2000.0, loss_factor=0.04)
    kv = Material(1e8, 0.3, 2000.0, retardation_time=1e-3)
    np.testing.assert_allclose(hyst.complex_factor(f), [1 - 0.04j, 1 + 0.04j])
    np.testing.assert_allclose(kv.complex_factor(f), 1 + 1j * 2 * np.pi * f * 1e-3)
    np.testing.assert_allclose(kv.loss_factor_at(10.0), 2 * np.pi * 10 * 1e-3)
    assert hyst.damping_kind == "hysteretic" and kv.damping_kind == "kelvin_voigt"


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"poisson_ratio": 0.5}, r"poisson_ratio must be in \(-1, 0.5\)"),
        ({"density": -1800.0}, r"density must be > 0 kg/m3, got -1800.0"),
        ({"youngs_modulus": 0.0}, r"youngs_modulus must be > 0 Pa"),
        ({"loss_factor": 0.05, "retardation_time": 1e-3}, r"not both"),
    ],
)
def test_bad_material_is_rejected(kwargs, message):
    args = {"youngs_modulus": 1e8, "poisson_ratio": 0.3, "density": 2000.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        Material(**args)


def test_velocities_implying_bad_poisson_ratio():
    with pytest.raises(ValueError, match="compression_wave_velocity must be >"):
        Material.from_velocities(100.0, 110.0, 1800.0)


def test_layer_thickness_positive():
    with pytest.raises(ValueError, match="thickness must be > 0 m"):
        Layer(-0.1, Material(1e8, 0.3, 2000.0))
