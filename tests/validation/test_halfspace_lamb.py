"""HalfSpace.green_zz against the independent Lamb integral of ``_lamb_reference.py``.

The reference integrates the Lamb kernel with complex moduli by adaptive quadrature
(``scipy.integrate.quad_vec``) along the real wavenumber axis; it shares no code with
roadvib's pole-extraction scheme. Both use e^{+iωt}, displacement positive along the force,
and damping as complex moduli: hysteretic G(1 + iη), λ(1 + iη) (f > 0), Kelvin-Voigt
G(1 + iωD), λ(1 + iωD); the reference is fed ``Material.complex_shear_modulus`` /
``complex_lame_lambda`` at each frequency.

Tolerance, from the measured agreement (4 Poisson ratios x 3 loss factors, 1-50 Hz x 1-50 m,
and a Kelvin-Voigt case): |G - G_ref| <= 1e-4 |G_ref| + 1e-5 w_static.
- relative 1e-4: worst measured 1.7e-5 (median 3e-6), roadvib's default quadrature (it
  agrees with ``HalfSpace(refine=4)`` to 1e-5; against the reference, ``refine=4`` is within
  1e-6 where |G| is near the static value): ~6x margin.
- absolute floor 1e-5 of the Boussinesq value w_static: the reference adds ``limit / r``
  (the static-like part) to a numerical integral that nearly cancels it where damping has
  attenuated the wave (|G| < 1e-2 w_static at k_s r ~ 130); there it is off by up to 1.4e-6
  of w_static (``refine=4`` agrees with roadvib's default, not with the reference): ~7x.
A wrong sign, factor 2π, Poisson ratio or damping convention is off by > 1e-2.
"""

from __future__ import annotations

import numpy as np
import pytest

from roadvib.ground import HalfSpace, Material

from . import _lamb_reference, references

RTOL = 1e-4  # relative: see the module docstring
FLOOR = 1e-5  # absolute, in units of the static (Boussinesq) value: see the module docstring

# (distance [m], frequency [Hz]): k_s r = 1.6 ... 27 for c_s ~ 120 m/s. These are the points
# where the reference is quick (0.2-0.7 s each); the near field k_s r < 0.3 (20 s each) and the
# far field k_s r ~ 130 (3 s each) are in the slow grid below.
PAIRS = [(30.0, 1.0), (1.0, 50.0), (10.0, 10.0), (50.0, 3.0), (20.0, 25.0)]

# Poisson ratio and damping; E = 70 MPa, ρ = 1800 kg/m³ (the paper's alluvium: c_s 116-125 m/s)
CASES = [
    (0.25, {"loss_factor": 0.02}),
    (0.33, {"loss_factor": 0.05}),
    (0.40, {"loss_factor": 0.10}),
    (0.45, {"loss_factor": 0.05}),
    (0.33, {"retardation_time": 5e-4}),  # Kelvin-Voigt: η = ωD = 0.003-0.16 over 1-50 Hz
]
CASE_IDS = ["nu0.25-eta0.02", "nu0.33-eta0.05", "nu0.40-eta0.10", "nu0.45-eta0.05", "nu0.33-kv5e-4"]


def _material(nu, damping):
    return Material(7e7, nu, 1800.0, **damping)


def _reference(material, distance, frequency):
    f = float(frequency)
    return _lamb_reference.lamb_green_zz(
        distance,
        f,
        material.complex_shear_modulus(f),
        material.complex_lame_lambda(f),
        material.density,
    )


def _check(material, r, got, want):
    static = references.boussinesq(r, material.shear_modulus, material.poisson_ratio)
    bound = RTOL * np.abs(want) + FLOOR * static
    assert np.all(np.abs(got - want) <= bound), np.abs(got / want - 1)
    # the points resolve the phase convention: a conjugated (e^{-iωt}) answer would miss
    # by 2 |Im G|, more than 100x the tolerance somewhere
    assert np.max(2 * np.abs(want.imag) / bound) > 100


@pytest.mark.parametrize(("nu", "damping"), CASES, ids=CASE_IDS)
def test_green_zz_matches_lamb_integral(nu, damping):
    m = _material(nu, damping)
    r = np.array([p[0] for p in PAIRS])
    f = np.array([p[1] for p in PAIRS])
    want = np.array([_reference(m, ri, fi)[0] for ri, fi in PAIRS])
    direct = HalfSpace(m).green_zz(r, f)
    _check(m, r, direct, want)
    if m.damping_kind == "hysteretic":
        # the same points inside a 4489-pair call: one damping factor for all frequencies
        # and many pairs, so roadvib takes its x-grid spline path (docs/propagation.md)
        r_grid = np.union1d(r, np.geomspace(1.0, 50.0, 64))
        f_grid = np.union1d(f, np.linspace(1.0, 50.0, 64))
        grid = HalfSpace(m).green_zz(r_grid[:, None], f_grid[None, :])
        got = grid[np.searchsorted(r_grid, r), np.searchsorted(f_grid, f)]
        _check(m, r, got, want)
        assert np.any(got != direct)  # the spline path was taken (differs by ~5e-6)


@pytest.mark.slow
@pytest.mark.parametrize(("nu", "damping"), CASES, ids=CASE_IDS)
def test_green_zz_matches_lamb_integral_full_grid(nu, damping):
    # 1-50 Hz x 1-50 m, near field (k_s r = 0.05) to far field (k_s r ~ 130); about 1 min
    # per case (the reference's adaptive quadrature)
    m = _material(nu, damping)
    r = np.geomspace(1.0, 50.0, 6)
    hs = HalfSpace(m)
    for f in (1.0, 3.0, 10.0, 25.0, 50.0):
        _check(m, r, hs.green_zz(r, f), _reference(m, r, f))
