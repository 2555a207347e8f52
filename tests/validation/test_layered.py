"""Validation of LayeredHalfSpace against the half-space and Rayleigh-wave limits.

References are written here: the Lamb kernel, Boussinesq, the Rayleigh cubic.
"""

import math

import numpy as np
import pytest

from roadvib.ground import HalfSpace, Layer, LayeredHalfSpace, Material


def rayleigh_speed(cs, cp):
    """Root in (0, 1) of X^3 - 8X^2 + (24 - 16 q)X - 16(1 - q), X = (c_R/c_s)^2."""
    q = (cs / cp) ** 2
    roots = np.roots([1, -8, 24 - 16 * q, -16 * (1 - q)])
    x = [z.real for z in roots if abs(z.imag) < 1e-9 and 0 < z.real < 1]
    return cs * math.sqrt(x[0])


def lamb_kernel(material, k, f):
    """k times the vertical surface flexibility of a half-space, -k k_s² ν_p / (G* F)."""
    phi = material.complex_factor(f)
    omega = 2 * np.pi * f
    G = material.shear_modulus * phi
    ks2 = material.density * omega**2 / G
    kp2 = material.density * omega**2 / (material.p_wave_modulus * phi)
    nu_p = np.sqrt(k**2 - kp2 + 0j)
    nu_s = np.sqrt(k**2 - ks2 + 0j)
    F = (2 * k**2 - ks2) ** 2 - 4 * k**2 * nu_p * nu_s
    return -k * ks2 * nu_p / (G * F)


SOIL = Material.from_velocities(150.0, 300.0, 1900.0, loss_factor=0.05)
PAVEMENT = Material.from_velocities(1000.0, 1800.0, 2300.0, loss_factor=0.05)
BASE = Material.from_velocities(300.0, 550.0, 2100.0, loss_factor=0.05)
SUBBASE = Material.from_velocities(200.0, 400.0, 2000.0, loss_factor=0.05)


def test_kernel_of_halfspace_is_lamb():
    lay = LayeredHalfSpace([], SOIL)
    k = np.geomspace(0.01, 50, 30)
    np.testing.assert_allclose(lay.kernel(k, 20.0), lamb_kernel(SOIL, k, 20.0), rtol=1e-10)


def test_identical_layers_kernel_is_halfspace():
    lay = LayeredHalfSpace([Layer(1.0, SOIL), Layer(2.5, SOIL)], SOIL)
    k = np.geomspace(0.01, 50, 30)
    # the recursion must reproduce the half-space impedance: rounding only
    np.testing.assert_allclose(lay.kernel(k, 20.0), lamb_kernel(SOIL, k, 20.0), rtol=1e-9)


def test_identical_layers_green_is_halfspace():
    lay = LayeredHalfSpace([Layer(1.0, SOIL), Layer(2.5, SOIL)], SOIL)
    r = np.geomspace(1.0, 100.0, 10)[:, None]
    f = np.geomspace(1.0, 100.0, 12)[None, :]
    a = lay.green_zz(r, f)
    b = HalfSpace(SOIL, refine=4).green_zz(r, f)
    scale = (1 - SOIL.poisson_ratio) / (2 * np.pi * SOIL.shear_modulus * r)
    # two different integration schemes of the same integral: 1e-3 relative plus a floor
    # 1e-7 of the static value (reached only where damping attenuates by > 1e4)
    assert np.all(np.abs(a - b) <= 1e-3 * np.abs(b) + 1e-7 * scale)
    assert np.median(np.abs(a / b - 1)) < 1e-5


def test_identical_layers_static_is_boussinesq():
    lay = LayeredHalfSpace([Layer(0.5, SOIL)], SOIL)
    r = np.array([1.0, 4.0, 20.0])
    bous = (1 - SOIL.poisson_ratio) / (2 * np.pi * SOIL.shear_modulus * r)
    # f = 0: the real part at k_s r = 0.01 (correction O((k_s r)^2 log)): 1e-3
    np.testing.assert_allclose(lay.green_zz(r, 0.0).real, bous, rtol=1e-3)


def test_static_limit_soft_layer_between_halfspace_values():
    soft = Material.from_velocities(100.0, 200.0, 1800.0, loss_factor=0.02)
    stiff = Material.from_velocities(400.0, 800.0, 2000.0, loss_factor=0.02)
    lay = LayeredHalfSpace([Layer(2.0, soft)], stiff)

    def bous(m, r):
        return (1 - m.poisson_ratio) / (2 * np.pi * m.shear_modulus * r)

    # near the load (r << h) the soft layer governs (its Boussinesq value, reduced by the
    # stiff base below: 0.8-1.0); far away (r = 100 h) the layer is a thin free cover of
    # the stiff half-space: its Boussinesq value within 1 %
    near = lay.green_zz(0.2, 0.0).real
    far = lay.green_zz(200.0, 0.0).real
    assert 0.8 < near / bous(soft, 0.2) < 1.0
    assert far / bous(stiff, 200.0) == pytest.approx(1.0, rel=1e-2)


def test_three_layers_converge():
    lay = LayeredHalfSpace([Layer(0.2, PAVEMENT), Layer(0.3, BASE), Layer(1.5, SUBBASE)], SOIL)
    ref = LayeredHalfSpace(lay.layers, SOIL, refine=3)
    r = np.geomspace(1.0, 100.0, 9)[:, None]
    f = np.geomspace(1.0, 100.0, 11)[None, :]
    a, b = lay.green_zz(r, f), ref.green_zz(r, f)
    scale = (1 - SOIL.poisson_ratio) / (2 * np.pi * SOIL.shear_modulus * r)
    # same tolerance as above; refine=3 has 3x narrower panels and a 3x longer tail
    assert np.all(np.abs(a - b) <= 1e-3 * np.abs(b) + 1e-7 * scale)


def test_dispersion_limits_soft_over_stiff():
    soft = Material.from_velocities(100.0, 200.0, 1800.0, loss_factor=0.02)
    stiff = Material.from_velocities(300.0, 600.0, 2000.0, loss_factor=0.02)
    lay = LayeredHalfSpace([Layer(2.0, soft)], stiff)
    c = lay.rayleigh_dispersion(np.array([0.3, 200.0]))
    c_top = rayleigh_speed(100.0, 200.0)
    c_bottom = rayleigh_speed(300.0, 600.0)
    # wavelength 0.5 m << h: the top layer's c_R (0.1 %); wavelength 900 m >> h: the
    # half-space's c_R (0.5 %, the layer still lowers it slightly)
    assert c[1] == pytest.approx(c_top, rel=1e-3)
    assert c[0] == pytest.approx(c_bottom, rel=5e-3)
    mid = lay.rayleigh_dispersion(np.geomspace(1.0, 100.0, 20))
    assert np.all(np.diff(mid) < 0)  # normally dispersive: velocity falls with frequency


def test_dispersion_matches_kernel_peak():
    soft = Material.from_velocities(100.0, 200.0, 1800.0, loss_factor=0.01)
    stiff = Material.from_velocities(300.0, 600.0, 2000.0, loss_factor=0.01)
    lay = LayeredHalfSpace([Layer(2.0, soft)], stiff)
    f = 30.0
    c = lay.rayleigh_dispersion(np.array([f]))[0]
    k = np.linspace(2 * np.pi * f / 299.0, 2 * np.pi * f / 80.0, 20000)
    peak = k[np.argmax(np.abs(lay.kernel(k, f)))]
    # the lightly damped kernel peaks at the slowest mode: 0.5 % (pole width ~ eta/2)
    assert 2 * np.pi * f / peak == pytest.approx(c, rel=5e-3)


def test_no_layers_is_halfspace():
    lay = LayeredHalfSpace([], SOIL)
    r = np.array([[1.5], [12.0]])
    f = np.array([[2.0, 40.0]])
    # different integration schemes for the same integral: 1e-4
    np.testing.assert_allclose(lay.green_zz(r, f), HalfSpace(SOIL).green_zz(r, f), rtol=1e-4)
    c = lay.rayleigh_dispersion(np.array([5.0, 50.0]))
    np.testing.assert_allclose(c, rayleigh_speed(150.0, 300.0), rtol=1e-9)
