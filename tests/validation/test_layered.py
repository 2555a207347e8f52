"""Validation of LayeredHalfSpace against the half-space and Rayleigh-wave limits.

References, independent of roadvib: the Lamb kernel and a direct 6x6 boundary-value solve
written here; Boussinesq and the Rayleigh cubic from ``references.py``.
"""

import numpy as np
import pytest

from roadvib.ground import HalfSpace, Layer, LayeredHalfSpace, Material

from . import references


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
    scale = references.boussinesq(r, SOIL.shear_modulus, SOIL.poisson_ratio)
    # two different integration schemes of the same integral: 1e-3 relative plus a floor
    # 1e-7 of the static value (reached only where damping attenuates by > 1e4)
    assert np.all(np.abs(a - b) <= 1e-3 * np.abs(b) + 1e-7 * scale)
    assert np.median(np.abs(a / b - 1)) < 1e-5


def test_identical_layers_static_is_boussinesq():
    lay = LayeredHalfSpace([Layer(0.5, SOIL)], SOIL)
    r = np.array([1.0, 4.0, 20.0])
    bous = references.boussinesq(r, SOIL.shear_modulus, SOIL.poisson_ratio)
    # f = 0: the real part at k_s r = 0.01 (correction O((k_s r)^2 log)): 1e-3
    np.testing.assert_allclose(lay.green_zz(r, 0.0).real, bous, rtol=1e-3)


def test_static_limit_soft_layer_between_halfspace_values():
    soft = Material.from_velocities(100.0, 200.0, 1800.0, loss_factor=0.02)
    stiff = Material.from_velocities(400.0, 800.0, 2000.0, loss_factor=0.02)
    lay = LayeredHalfSpace([Layer(2.0, soft)], stiff)

    def bous(m, r):
        return references.boussinesq(r, m.shear_modulus, m.poisson_ratio)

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
    scale = references.boussinesq(r, SOIL.shear_modulus, SOIL.poisson_ratio)
    # same tolerance as above; refine=3 has 3x narrower panels and a 3x longer tail
    assert np.all(np.abs(a - b) <= 1e-3 * np.abs(b) + 1e-7 * scale)


def test_dispersion_limits_soft_over_stiff():
    soft = Material.from_velocities(100.0, 200.0, 1800.0, loss_factor=0.02)
    stiff = Material.from_velocities(300.0, 600.0, 2000.0, loss_factor=0.02)
    lay = LayeredHalfSpace([Layer(2.0, soft)], stiff)
    c = lay.rayleigh_dispersion(np.array([0.3, 200.0]))
    c_top = references.rayleigh_speed(100.0, 200.0)
    c_bottom = references.rayleigh_speed(300.0, 600.0)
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
    np.testing.assert_allclose(c, references.rayleigh_speed(150.0, 300.0), rtol=1e-9)


def _modes(material, omega, phi, k):
    """Plane P-SV waves e^{-ikx + mz} (z down): list of (m, displacement, stress).

    Displacements from the potentials, checked against Navier's equations; stresses
    from Hooke's law, tau_xz = G(u_x,z + u_z,x), sigma_zz = lambda div u + 2G u_z,z.
    """
    G = material.shear_modulus * phi
    lam = material.lame_lambda * phi
    rho = material.density
    nu_p = np.sqrt(k**2 - rho * omega**2 / (lam + 2 * G) + 0j)
    nu_s = np.sqrt(k**2 - rho * omega**2 / G + 0j)
    modes = []
    for m, a in (
        (-nu_p, (-1j * k, -nu_p)),  # P down: grad of e^{-ikx - nu_p z}
        (-nu_s, (nu_s, -1j * k)),  # S down: curl of e^{-ikx - nu_s z}
        (nu_p, (-1j * k, nu_p)),  # P up
        (nu_s, (-nu_s, -1j * k)),  # S up
    ):
        ax, az = a
        # Navier: both components vanish for a valid wave
        nx = -(lam + 2 * G) * k**2 * ax + G * m**2 * ax - 1j * k * m * (lam + G) * az
        nz = -G * k**2 * az + (lam + 2 * G) * m**2 * az - 1j * k * m * (lam + G) * ax
        nx, nz = nx + rho * omega**2 * ax, nz + rho * omega**2 * az
        assert abs(nx) + abs(nz) < 1e-9 * (abs(G) * k**2 * (abs(ax) + abs(az)))
        tau = G * (m * ax - 1j * k * az)
        sigma = -1j * k * lam * ax + (lam + 2 * G) * m * az
        modes.append((m, np.array([ax, az]), np.array([tau, sigma])))
    return modes


def layer_over_halfspace_kernel(top, h, bottom, k, f):
    """k u_z(0) for a unit downward surface stress, by one global 6x6 solve."""
    omega = 2 * np.pi * f
    lm = _modes(top, omega, top.complex_factor(f), k)
    hm = _modes(bottom, omega, bottom.complex_factor(f), k)[:2]  # radiation: down only
    A = np.zeros((6, 6), dtype=complex)
    rhs = np.zeros(6, dtype=complex)
    # layer modes: down-going referred to z = 0, up-going to z = h (bounded factors)
    for j, (m, disp, stress) in enumerate(lm):
        at0 = 1.0 if j < 2 else np.exp(-m * h)
        at_h = np.exp(m * h) if j < 2 else 1.0
        A[0:2, j] = stress * at0  # surface: tau = 0, sigma = -1 (downward load)
        A[2:4, j] = disp * at_h  # interface: displacement continuity
        A[4:6, j] = stress * at_h  # interface: stress continuity
    for j, (_, disp, stress) in enumerate(hm):
        A[2:4, 4 + j] = -disp
        A[4:6, 4 + j] = -stress
    rhs[1] = -1.0
    c = np.linalg.solve(A, rhs)
    uz = sum(c[j] * lm[j][1][1] * (1.0 if j < 2 else np.exp(-lm[j][0] * h)) for j in range(4))
    return k * uz


@pytest.mark.parametrize("f", [5.0, 40.0])
def test_recursion_matches_global_solve(f):
    top = Material.from_velocities(100.0, 200.0, 1800.0, loss_factor=0.03)
    bottom = Material.from_velocities(300.0, 600.0, 2000.0, loss_factor=0.03)
    lay = LayeredHalfSpace([Layer(2.0, top)], bottom)
    k = np.geomspace(0.05, 3.0, 15) * 2 * np.pi * f / 100.0
    ref = np.array([layer_over_halfspace_kernel(top, 2.0, bottom, kk, f) for kk in k])
    # two exact formulations of the same boundary-value problem: rounding only
    np.testing.assert_allclose(lay.kernel(k, f), ref, rtol=1e-8)
