"""ISO 8608 random roughness: spectrum, variance and reproducibility."""

import numpy as np
import pytest

from roadvib import profiles
from roadvib.profiles import ISO8608_CLASSES, ISO8608_N0


def test_class_geometric_means_from_facts():
    # facts.md: A 16, B 64, C 256, D 1024 ... H 262144 [1e-6 m³]
    expected = dict(zip("ABCDEFGH", [16, 64, 256, 1024, 4096, 16384, 65536, 262144], strict=True))
    for letter, value in expected.items():
        assert ISO8608_CLASSES[letter] == pytest.approx(value * 1e-6, rel=1e-15)


def test_variance_equals_integral_of_psd():
    # A sum of cosines on the record's harmonics has variance Σ A_i²/2 = Σ G_d(n_i) Δn over
    # the band. With N dx = 1000 m, Δn = 1e-3 cycles/m and the band edges 0.05 and 2 are
    # harmonics; Euler–Maclaurin: Σ f Δn = ∫ f dn + (f(a) + f(b)) Δn / 2 + O(Δn² f'),
    # with ∫ G0 n0² n^-2 dn = G0 n0² (1/a - 1/b) for w = 2.
    dx, n_points = 0.05, 20000
    road = profiles.iso8608(
        "C", (n_points - 1) * dx, dx, seed=3, spatial_frequency_range=(0.05, 2.0)
    )
    assert road.z.size == n_points
    g0, a, b, dn = 256e-6, 0.05, 2.0, 1.0 / (n_points * dx)
    integral = g0 * ISO8608_N0**2 * (1 / a - 1 / b)
    ends = 0.5 * dn * g0 * ISO8608_N0**2 * (a**-2 + b**-2)
    # the O(Δn² f') remainder is ~ Δn² G0 n0² / a³ / 12 ~ 7e-5 relative: allow 1e-3
    assert road.z.var() == pytest.approx(integral + ends, rel=1e-3)


def test_ensemble_psd_within_statistical_bounds():
    length, dx = 400.0, 0.05
    n_real = 16
    psds = []
    for seed in range(n_real):
        road = profiles.iso8608("D", length, dx, seed=seed)
        n, g = road.spatial_psd(segment_length=25.0)
        psds.append(g)
    mean = np.mean(psds, axis=0)
    band = (n > 0.1) & (n < 2.0)
    target = 1024e-6 * (n[band] / ISO8608_N0) ** -2
    ratio = mean[band] / target
    # Welch with 31 segments x 16 realisations: each bin averages ~500 nearly independent
    # periodogram values, so the relative standard error is ~5 %; with window leakage on
    # the n^-2 slope a ±20 % band is > 4 sigma and catches a factor-2 class error.
    assert np.all(np.abs(ratio - 1) < 0.2), ratio
    # and the log-slope is -w = -2, two-sided. Measured -2.023 for these seeds; ten
    # independent 16-seed ensembles give -2.014 ... -2.028 (standard deviation 0.004 about
    # a common offset of -0.02): ±0.1 keeps the worst of them 0.07 (18 sigma) inside, while
    # a generator with the wrong waviness (w = 1.5 or 2.5) is off by 0.5.
    slope = np.polyfit(np.log(n[band]), np.log(mean[band]), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.1)


def test_same_seed_same_profile_other_seed_other_profile():
    a = profiles.iso8608("C", 50.0, 0.01, seed=42)
    b = profiles.iso8608("C", 50.0, 0.01, seed=42)
    c = profiles.iso8608("C", 50.0, 0.01, seed=43)
    np.testing.assert_array_equal(a.z, b.z)
    assert not np.allclose(a.z, c.z)


def test_explicit_gd_and_waviness():
    a = profiles.iso8608(None, 200.0, 0.05, seed=1, gd_n0=4e-6, waviness=2.0)
    b = profiles.iso8608("A", 200.0, 0.05, seed=1)
    # class A is 16e-6: amplitudes scale with sqrt(G): factor 2
    np.testing.assert_allclose(b.z, 2 * a.z, rtol=1e-12)


def test_seed_required_and_class_checked():
    with pytest.raises(ValueError, match="seed is required"):
        profiles.iso8608("C", 100.0, 0.01)
    with pytest.raises(ValueError, match="road_class must be one of A-H"):
        profiles.iso8608("Z", 100.0, 0.01, seed=1)
