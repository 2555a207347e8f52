"""LayeredHalfSpace.rayleigh_dispersion against disba, an independent oracle.

disba (Luu 2021; Herrmann's surf96 in numba) finds the fundamental Rayleigh mode by its own
period equation (Dunkin's delta matrices) and root search; it shares nothing with roadvib's
stiffness recursion. Units for disba: thickness [km], v_p and v_s [km/s], density [g/cm³],
periods [s] ascending; the last row is the half-space (its thickness is ignored).

Tolerance 1e-5 relative: disba stops refining a bracketed root when the bracket is below
1e-6 c, roadvib bisects to rounding; measured worst 7e-7 over the three profiles. A wrong
layer order, unit, density or Poisson ratio moves c by far more than 1e-3.

disba's search steps in phase velocity by ``dc`` from 0.9 c_R of the slowest material. With
its default dc = 5 m/s it steps over the root of the pavement-over-alluvium profile (c within
0.3-5 m/s of the half-space c_s) and follows a spurious branch above the half-space c_s
(c = 250-450 m/s, not a trapped mode); dc = 0.01 m/s resolves it.

The first call compiles disba's numba kernels (~20 s once; cached on disk afterwards).
"""

from __future__ import annotations

import numpy as np
import pytest

from roadvib.ground import Layer, LayeredHalfSpace, Material

disba = pytest.importorskip("disba")

RTOL = 1e-5  # see the module docstring
DC = 1e-5  # disba's phase-velocity search step [km/s] = 0.01 m/s: see the module docstring


def soft_over_stiff():
    soft = Material.from_velocities(100.0, 200.0, 1800.0)
    stiff = Material.from_velocities(300.0, 600.0, 2000.0)
    return LayeredHalfSpace([Layer(2.0, soft)], stiff)


def two_layers_increasing():
    top = Material.from_velocities(120.0, 260.0, 1800.0)
    middle = Material.from_velocities(200.0, 420.0, 1900.0)
    bottom = Material.from_velocities(350.0, 700.0, 2000.0)
    return LayeredHalfSpace([Layer(1.5, top), Layer(4.0, middle)], bottom)


def paper_pavement_over_alluvium():
    # examples/paper_case_study.toml (damping dropped: the dispersion is of the elastic
    # profile). Stiff over soft: the fundamental mode is trapped (c < c_s of the alluvium,
    # 117.85 m/s) only below ~6 Hz; roadvib gives NaN above (leaky), so only 0.3-5 Hz here.
    asphalt = Material(5.0e9, 0.35, 2400.0)
    base = Material(3.0e8, 0.35, 2100.0)
    subbase = Material(1.5e8, 0.35, 1950.0)
    alluvium = Material(7.0e7, 0.40, 1800.0)
    return LayeredHalfSpace(
        [Layer(0.10, asphalt), Layer(0.25, base), Layer(0.30, subbase)], alluvium
    )


PROFILES = [
    (soft_over_stiff, [1.0, 3.0, 10.0, 20.0, 50.0, 100.0, 200.0]),
    (two_layers_increasing, [1.0, 3.0, 10.0, 20.0, 50.0, 100.0, 200.0]),
    (paper_pavement_over_alluvium, [0.3, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0]),
]


def disba_fundamental_rayleigh(model, frequency):
    """disba's fundamental-mode Rayleigh phase velocity [m/s] at ``frequency`` [Hz]."""
    materials = [layer.material for layer in model.layers] + [model.halfspace]
    thickness = [layer.thickness for layer in model.layers] + [1.0]  # half-space: ignored
    pd = disba.PhaseDispersion(
        np.array(thickness) / 1e3,
        np.array([m.compression_wave_velocity for m in materials]) / 1e3,
        np.array([m.shear_wave_velocity for m in materials]) / 1e3,
        np.array([m.density for m in materials]) / 1e3,
        dc=DC,
    )
    period = 1.0 / np.asarray(frequency)[::-1]  # ascending
    curve = pd(period, mode=0, wave="rayleigh")
    np.testing.assert_allclose(curve.period, period, rtol=1e-12)  # one value per period
    return curve.velocity[::-1] * 1e3


@pytest.mark.parametrize(("profile", "frequency"), PROFILES, ids=[p.__name__ for p, _ in PROFILES])
def test_fundamental_rayleigh_mode_matches_disba(profile, frequency):
    model = profile()
    f = np.array(frequency)
    got = model.rayleigh_dispersion(f)
    assert np.all(np.isfinite(got)), got  # the mode is trapped at every frequency here
    want = disba_fundamental_rayleigh(model, f)
    np.testing.assert_allclose(got, want, rtol=RTOL)
