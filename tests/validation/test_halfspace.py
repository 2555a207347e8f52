"""Validation of the half-space propagators against independent closed forms.

The references are independent of roadvib: Boussinesq from ``references.py`` (shared by
the tests), the Pekeris 1955 step-load solution and facts.md's K table written here.
"""

import math

import numpy as np
import pytest

from roadvib.ground import FarField, HalfSpace, Material, rayleigh_pole_factor

from . import references

# facts.md: nu -> K of the paper's Eq. 1
K_TABLE = {
    0.20: 0.167401,
    0.25: 0.155101,
    0.30: 0.143094,
    0.35: 0.131467,
    0.40: 0.120284,
    0.45: 0.109586,
}


def soil(cs, nu=1 / 3, eta=0.0, rho=1900.0):
    cp = cs * math.sqrt((2 - 2 * nu) / (1 - 2 * nu))
    return Material.from_velocities(cs, cp, rho, loss_factor=eta)


@pytest.mark.parametrize(("nu", "k_ref"), sorted(K_TABLE.items()))
def test_pole_factor_matches_table(nu, k_ref):
    # table has 6 significant digits: 1e-5 relative covers its rounding
    K = rayleigh_pole_factor(nu)
    assert abs(K.real) < 1e-12  # purely imaginary
    assert K.imag < 0  # phase -i in the e^{+iωt} convention
    assert abs(abs(K) - k_ref) < 1e-5 * k_ref + 5e-7


def test_pole_factor_quarter_closed_form():
    # facts.md: nu = 1/4, K = xi^3 sqrt(5 + 3 sqrt 3) / 16, xi = sqrt(2 - 2/sqrt 3)
    xi = math.sqrt(2 - 2 / math.sqrt(3))
    expected = xi**3 * math.sqrt(5 + 3 * math.sqrt(3)) / 16
    assert abs(abs(rayleigh_pole_factor(0.25)) - expected) < 1e-12


def test_static_limit_is_boussinesq():
    m = soil(200.0, eta=0.05)
    r = np.array([0.5, 1.0, 3.0, 10.0, 100.0])
    hs = HalfSpace(m)
    ref = references.boussinesq(r, m.shear_modulus, m.poisson_ratio)
    # f = 0 returns the elastic static value: exact to rounding
    np.testing.assert_allclose(hs.green_zz(r, 0.0).real, ref, rtol=1e-12)
    # omega -> 0: with hysteretic damping G* = G (1 + i eta); the dynamic correction is
    # O(k_s r) <= 1e-5 here, so 1e-4 relative
    f = 1e-5 * 200.0 / (2 * np.pi * r.max())
    np.testing.assert_allclose(hs.green_zz(r, f), ref / (1 + 0.05j), rtol=1e-4)


def test_far_field_ratio_tends_to_one():
    m = soil(200.0)  # undamped: Eq. 1 and the exact pole term share the same phase
    hs, ff = HalfSpace(m), FarField(m)
    f = 20.0
    kr = np.geomspace(3, 300, 400)
    r = kr * m.rayleigh_velocity / (2 * np.pi * f)
    ratio = hs.green_zz(r, f) / ff.green_zz(r, f)
    dev = np.abs(np.abs(ratio) - 1)
    # the body waves beat against the Rayleigh wave and fade with distance: measured for
    # nu = 0.25-0.45, |ratio| is within 5 % from k_R r = 35 and within 2 % from k_R r = 70
    # on; it is off by 10 % and more near k_R r = 3-10 (near field)
    assert dev[kr >= 70].max() < 0.02
    assert dev[kr >= 35].max() < 0.05
    assert dev[kr <= 10].max() > 0.1
    assert dev[kr >= 100].max() < dev[(kr >= 10) & (kr < 30)].max()


def test_far_field_damping_forms():
    hyst = soil(200.0, eta=0.04)
    cs = hyst.shear_wave_velocity
    kv = Material.from_velocities(
        cs, hyst.compression_wave_velocity, hyst.density, retardation_time=0.04 / (2 * np.pi * 10.0)
    )
    r, f = 30.0, 10.0
    undamped = FarField(soil(200.0)).green_zz(r, f)
    c_r = hyst.rayleigh_velocity
    omega = 2 * np.pi * f
    # hysteretic exp(-eta w r / 2 c_R); Kelvin-Voigt exp(-D w^2 r / 2 c_R) equal at 10 Hz
    expected = undamped * math.exp(-0.04 * omega * r / (2 * c_r))
    np.testing.assert_allclose(FarField(hyst).green_zz(r, f), expected, rtol=1e-12)
    np.testing.assert_allclose(FarField(kv).green_zz(r, f), expected, rtol=1e-12)


@pytest.mark.parametrize("cs", [50.0, 200.0, 1000.0])
@pytest.mark.parametrize("eta", [0.01, 0.1])
def test_converges_to_refined_reference(cs, eta):
    m = soil(cs, eta=eta)
    r = np.geomspace(1.0, 100.0, 12)[:, None]
    f = np.geomspace(1.0, 100.0, 14)[None, :]
    a = HalfSpace(m).green_zz(r, f)
    b = HalfSpace(m, refine=4).green_zz(r, f)
    scale = references.boussinesq(r, m.shear_modulus, m.poisson_ratio)
    # 1e-3 relative, plus an absolute floor 1e-7 of the static value, reached only where
    # material damping has attenuated the motion by more than 1e4 (real-axis integration:
    # cancellation limit)
    assert np.all(np.abs(a - b) <= 1e-3 * np.abs(b) + 1e-7 * scale)
    strong = np.abs(b) > 1e-4 * scale
    assert np.all(np.abs(a - b)[strong] <= 1e-3 * np.abs(b)[strong])
    assert np.median(np.abs(a / b - 1)) < 1e-5


def test_conjugate_symmetry_and_broadcasting():
    hs = HalfSpace(soil(150.0, eta=0.03))
    g = hs.green_zz(np.array([[2.0], [5.0]]), np.array([-12.0, 12.0]))
    assert g.shape == (2, 2)
    np.testing.assert_allclose(g[:, 0], np.conj(g[:, 1]), rtol=1e-14)


def pekeris_w(tau):
    """Pekeris (1955), nu = 1/4: vertical surface displacement u_z = P/(G r) W(tau).

    Positive along the load; tau = c_s t / r.
    """
    tau = np.asarray(tau, dtype=float)
    g2 = (3 + math.sqrt(3)) / 4  # Rayleigh arrival squared
    b2 = (3 - math.sqrt(3)) / 4
    s3 = math.sqrt(3)
    w = np.zeros_like(tau)
    a = (tau > 1 / s3) & (tau < 1)
    t2 = tau[a] ** 2
    w[a] = (
        6
        - np.sqrt(3 / (t2 - 0.25))
        - np.sqrt((3 * s3 + 5) / (g2 - t2))
        + np.sqrt((3 * s3 - 5) / (t2 - b2))
    ) / (32 * np.pi)
    b = (tau >= 1) & (tau < math.sqrt(g2))
    w[b] = (6 - np.sqrt((3 * s3 + 5) / (g2 - tau[b] ** 2))) / (16 * np.pi)
    w[tau >= math.sqrt(g2)] = 3 / (8 * np.pi)
    return w


def test_pekeris_formula_is_consistent():
    # continuity at the P arrival (W = 0) and at the S arrival, static value after R
    s3 = math.sqrt(3)
    assert abs(pekeris_w(np.array([1 / s3 + 1e-12]))[0]) < 1e-5
    left, right = pekeris_w(np.array([1 - 1e-9, 1 + 1e-9]))
    assert abs(left - right) < 1e-6
    # static value G r w of Boussinesq, nu = 1/4
    assert pekeris_w(np.array([2.0]))[0] == pytest.approx(references.boussinesq(1.0, 1.0, 0.25))


def test_step_response_matches_pekeris():
    cs, r = 100.0, 10.0
    m = Material.from_velocities(cs, cs * math.sqrt(3), 2000.0)  # nu = 1/4, undamped
    dt, n = 2e-5, 2**15
    t = np.arange(n) * dt
    t0, width = 0.02, 2.5e-4  # smoothed step: Gaussian force pulse, integrated
    pulse = np.exp(-0.5 * ((t - t0) / width) ** 2)
    pulse /= pulse.sum() * dt
    freq = np.fft.rfftfreq(n, dt)
    spectrum = np.fft.rfft(pulse)
    keep = np.abs(spectrum) > 1e-10 * np.abs(spectrum[0])
    green = np.zeros(freq.size, dtype=complex)
    green[keep] = HalfSpace(m).green_zz(r, freq[keep])
    u = np.cumsum(np.fft.irfft(spectrum * green, n)) * dt  # response to a unit step force
    tau = cs * (t - t0) / r
    w = u * m.shear_modulus * r
    static = references.boussinesq(1.0, 1.0, 0.25)  # G r w of Boussinesq: 3/(8π)
    # causality: nothing before the P arrival tau = 1/sqrt(3) (smoothing spreads 0.0025)
    assert np.abs(w[(tau > -0.5) & (tau < 0.55)]).max() < 1e-4 * static
    # between P and the Rayleigh arrival, away from the kinks (smoothing width 0.0025 in
    # tau): 1 % of the static value
    window = ((tau > 0.6) & (tau < 0.97)) | ((tau > 1.01) & (tau < 1.05))
    assert np.abs(w[window] - pekeris_w(tau[window])).max() < 0.01 * static
    # after the Rayleigh arrival exactly static (1e-3: smoothing tail and truncation)
    after = (tau > 1.2) & (tau < 5.0)
    assert np.abs(w[after] - static).max() < 1e-3 * static


def test_x_grid_interpolation_matches_direct_quadrature():
    m = soil(200.0, eta=0.03)
    r = np.geomspace(1.0, 30.0, 40)[:, None]
    f = np.linspace(1.0, 100.0, 80)[None, :]
    fast = HalfSpace(m).green_zz(r, f)  # 3200 pairs, one damping factor: x-grid spline
    direct = HalfSpace(m)
    direct._interpolate_above = 10**9
    ref = direct.green_zz(r, f)
    scale = references.boussinesq(r, m.shear_modulus, m.poisson_ratio)
    # the spline acts on the numerically integrated part only: 1e-4 relative + 1e-8 floor
    assert np.all(np.abs(fast - ref) <= 1e-4 * np.abs(ref) + 1e-8 * scale)
    assert np.any(fast != ref)  # the spline path was taken
