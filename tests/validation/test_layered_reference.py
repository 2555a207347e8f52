"""LayeredHalfSpace's fast wavenumber integration against a brute-force one, and its kernel
against extended precision.

The fast path shares J0 through a Chebyshev table, interpolates the kernel on smooth pieces
in wavenumber and frequency, and (loss factors) shares the wave terms of all frequencies.
The reference here does none of that: for each frequency the remainder ``_remainder`` (the
kernel minus its large-k asymptote, the quantity the fast path integrates) is evaluated at
every node of 10-point Gauss panels and multiplied by ``scipy.special.j0`` directly:

- [0, 1.6 ω/c_s,min]: panels of η ω/(8 c_s,min), 4x narrower than the fast path's and
  no wider than a quarter J0 period at the largest distance;
- beyond, to 24/h_1 past that (the interface term decayed by e^-48, twice the fast
  path's e^-24) and at least 40 ω/c_s1: panels of half a J0 period, a quarter of k_ref
  and a quarter of 1/(total thickness).

Both add the same closed-form transform of the asymptote, so the comparison is of the
quadrature alone; the kernel is checked by test_layered.py (6x6 solve, Lamb, limits) and
by the precision test below.
"""

import numpy as np
import pytest
from scipy import special

from roadvib.ground import Layer, LayeredHalfSpace, Material
from roadvib.ground.layered_kernel import surface_stiffness

GL_X, GL_W = np.polynomial.legendre.leggauss(10)


def _panels(lo, hi, width):
    n = max(1, int(np.ceil((hi - lo) / width)))
    edges = np.linspace(lo, hi, n + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return (mid[:, None] + half[:, None] * GL_X).ravel(), (half[:, None] * GL_W).ravel()


def brute_force_green(lay, r, frequencies):
    """green_zz (n_r, n_f) by direct quadrature of the remainder (module docstring)."""
    cs_min = min(m.shear_wave_velocity for m in lay.materials)
    top = lay.materials[0]
    h_top = lay.layers[0].thickness
    depth = sum(layer.thickness for layer in lay.layers)
    out = np.empty((r.size, len(frequencies)), dtype=complex)
    for j, f in enumerate(frequencies):
        eta = max(min(m.loss_factor_at(f) for m in lay.materials), 2e-3)
        k_ref = 2 * np.pi * f / cs_min
        k_c = 1.6 * k_ref
        k_end = max(k_c + 24.0 / h_top, 40 * 2 * np.pi * f / top.shear_wave_velocity)
        ka, wa = _panels(0.0, k_c, min(eta * k_ref / 8, 0.5 * np.pi / r.max()))
        kb, wb = _panels(k_c, k_end, min(np.pi / r.max(), k_ref / 4, 0.25 / depth))
        k, w = np.r_[ka, kb], np.r_[wa, wb]
        integrand = lay._remainder(k, f) * w
        out[:, j] = special.j0(r[:, None] * k[None, :]) @ integrand / (2 * np.pi)
        out[:, j] += lay._asymptote_green(r, f)
    return out


def paper_pavement():
    # examples/paper_case_study.toml: asphalt, granular base, subbase over alluvium
    return LayeredHalfSpace(
        [
            Layer(0.10, Material(5.0e9, 0.35, 2400.0, loss_factor=0.10)),
            Layer(0.25, Material(3.0e8, 0.35, 2100.0, loss_factor=0.06)),
            Layer(0.30, Material(1.5e8, 0.35, 1950.0, loss_factor=0.06)),
        ],
        Material(7.0e7, 0.40, 1800.0, loss_factor=0.05),
    )


def benchmark_pavement():
    # benchmarks/bench_propagation.py
    return LayeredHalfSpace(
        [
            Layer(0.2, Material.from_velocities(1000.0, 1800.0, 2300.0, loss_factor=0.05)),
            Layer(0.3, Material.from_velocities(300.0, 550.0, 2100.0, loss_factor=0.05)),
            Layer(1.5, Material.from_velocities(200.0, 400.0, 2000.0, loss_factor=0.05)),
        ],
        Material.from_velocities(150.0, 300.0, 1900.0, loss_factor=0.05),
    )


def soft_over_stiff():
    # light damping and poles of higher modes between ω/c_s of the half-space and ω/c_s1
    soft = Material.from_velocities(100.0, 200.0, 1800.0, loss_factor=0.02)
    stiff = Material.from_velocities(400.0, 800.0, 2000.0, loss_factor=0.02)
    return LayeredHalfSpace([Layer(2.0, soft)], stiff)


def thick_stiff_over_soft():
    # 6 m of stiff soil over very soft ground: sharp leaky modes near ω/c of the layers,
    # narrower than the default panels (the fast path splits them; without: 1e-3)
    def soil(c_s, nu, eta, rho):
        c_p = c_s * np.sqrt(2 * (1 - nu) / (1 - 2 * nu))
        return Material.from_velocities(c_s, c_p, rho, loss_factor=eta)

    return LayeredHalfSpace(
        [Layer(2.5, soil(400.0, 0.25, 0.10, 2100.0)), Layer(3.5, soil(250.0, 0.3, 0.06, 2000.0))],
        soil(90.0, 0.37, 0.09, 1800.0),
    )


def kelvin_voigt_top():
    # frequency-dependent damping: the fast path cannot share wave terms across frequencies
    top = Material.from_velocities(120.0, 260.0, 1800.0, retardation_time=2e-4)
    middle = Material.from_velocities(200.0, 420.0, 1900.0, loss_factor=0.03)
    bottom = Material.from_velocities(350.0, 700.0, 2000.0, loss_factor=0.03)
    return LayeredHalfSpace([Layer(1.5, top), Layer(4.0, middle)], bottom)


PROFILES = [
    paper_pavement,
    benchmark_pavement,
    soft_over_stiff,
    thick_stiff_over_soft,
    kelvin_voigt_top,
]


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: p.__name__)
def test_fast_integration_matches_brute_force(profile):
    lay = profile()
    r = np.geomspace(1.0, 80.0, 8)
    # many frequencies in one call, so that the fast path groups them and interpolates the
    # smooth pieces in frequency; the reference on a subset (Kelvin-Voigt: ωD >= 2e-3)
    f = np.geomspace(2.0 if profile is kelvin_voigt_top else 0.2, 100.0, 48)
    subset = [0, 12, 24, 33, 40, 47]
    fast = lay.green_zz(r[:, None], f[None, :])[:, subset]
    reference = brute_force_green(lay, r, f[subset])
    static = np.abs(lay.green_zz(r, 0.0))[:, None]
    seen = np.abs(reference) > 1e-4 * static
    err = np.abs(fast - reference)[seen] / np.abs(reference)[seen]
    # requirement 1e-3 wherever |G| > 1e-4 of the static value (docs/propagation.md).
    # Measured at most 2e-6 (thick layers over soft ground; 1e-7 on the others, median
    # 3e-11); the previous integration (direct J0, no grading at branch points, no
    # splitting) gave 3e-4 on the pavements.
    # 1e-5 leaves two orders for round-off and catches a lost order of the quadrature.
    assert err.max() < 1e-5, f"max relative error {err.max():.2e}"
    assert np.median(err) < 1e-8


def test_kernel_keeps_its_digits_far_beyond_the_shear_wavenumber():
    # stiff pavement over soft alluvium at 0.1 Hz and 1 mHz, k up to 1e6 ω/c_s,min: the
    # plain P/S basis lost up to 4 log10(k c_s/ω) digits here (K wrong by 10-45 % at
    # k ~ 100-500 ω/c_s). Extended precision (64-bit mantissa) is the reference; 1e-11
    # allows round-off growing with the layer count.
    lay = paper_pavement()
    for f in (0.1, 1e-3):
        k = np.geomspace(1e-2, 1e6, 400) * 2 * np.pi * f / 117.85
        phis = [np.full(k.shape, m.complex_factor(f)) for m in lay.materials]

        def flexibility(real, cplx, k=k, phis=phis, f=f):
            omega = np.full(k.shape, 2 * np.pi * f, dtype=real)
            K = surface_stiffness(
                lay.layers, lay.halfspace, omega, [p.astype(cplx) for p in phis], k.astype(cplx)
            )
            return K[0] / (K[0] * K[3] - K[1] * K[2])

        double = flexibility(float, complex)
        extended = flexibility(np.longdouble, np.clongdouble)
        np.testing.assert_allclose(double, extended.astype(complex), rtol=1e-11)


def test_kernel_is_quasi_static_far_beyond_the_shear_wavenumber():
    # for k >> ω/c_s the kernel is static plus O((ω/k c_s)²), evaluated at the true
    # frequency (no raised quasi-static frequency any more): between f and f/10 at
    # k >= 1e3 ω/c_s,min it changes by < 1e-6 (measured 2e-8; loss factors, so the same
    # complex moduli at both frequencies)
    lay = paper_pavement()
    f = 0.5
    k = np.geomspace(1e3, 1e5, 50) * 2 * np.pi * f / 117.85
    np.testing.assert_allclose(lay.kernel(k, f), lay.kernel(k, f / 10), rtol=1e-6)
