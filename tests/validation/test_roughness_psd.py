"""The roughness PSD as the tyres feel it, against realisations (roadvib.stochastic.psd).

References: the realisations of :func:`roadvib.profiles.iso8608` (random phases on the
same band) enveloped by :meth:`Profile.enveloped`, their Welch PSD and their variance, and
the dynamic axle forces of :meth:`VehicleModel.axle_loads` on them.
"""

import numpy as np
import pytest

from roadvib import profiles, vehicles
from roadvib.stochastic import RoughnessPSD, contact_force_std

LENGTH, DX = 400.0, 0.02  # [m]


def test_the_psd_is_the_law_and_band_of_the_realisations():
    """A realisation's harmonics n_i = i / (N Δx) have the deterministic amplitudes
    sqrt(2 G_d(n_i) Δn): the PSD's law summed on them is its variance to round-off (1e-9);
    the continuous integral over the band differs by the stretch below the first harmonic
    at or above n_min (here 0.011 to 0.0125 cycles/m, 90 m waves), 3 % for 400 m."""
    psd = RoughnessPSD.iso8608("C", LENGTH, DX)
    realised = profiles.iso8608("C", LENGTH, DX, seed=3)
    n_fft = realised.z.size
    harmonics = np.arange(n_fft // 2 + 1) / (n_fft * DX)
    riemann = np.sum(psd.raw(harmonics)) / (n_fft * DX)
    assert riemann == pytest.approx(np.var(realised.z), rel=1e-9)
    assert psd.variance() == pytest.approx(np.var(realised.z), rel=0.03)


def test_the_tyre_filters_match_the_welch_psd_of_enveloped_realisations():
    """felt(n) × G_d(n) against the Welch PSD of enveloped realisations, averaged over 16:
    ±1 dB in octave bands from 0.1 to 6 cycles/m, where the envelope (0.2 m) takes off up
    to 10 dB (the Welch estimate of 16 profiles: ~0.3 dB per octave)."""
    psd = RoughnessPSD.iso8608("C", LENGTH, DX, contact_length=0.2)
    welch = []
    for seed in range(16):
        prof = profiles.iso8608("C", LENGTH, DX, seed=seed).enveloped(0.2)
        n, g = prof.spatial_psd(segment_length=50.0)
        welch.append(g)
    welch = np.mean(welch, axis=0)
    for lo in 0.1 * 2.0 ** np.arange(6):
        sel = (n >= lo) & (n < 2 * lo)
        # Welch reads the envelope but not the grid's interpolation (the samples are the
        # grid's): compare with the envelope alone, felt / sinc⁴
        envelope = psd.felt(n[sel]) / np.sinc(n[sel] * DX) ** 4
        ratio = welch[sel].sum() / (psd.raw(n[sel]) * envelope).sum()
        assert abs(10 * np.log10(ratio)) < 1.0, (lo, 10 * np.log10(ratio))


def test_contact_force_std_matches_the_dynamic_axle_loads_of_realisations():
    """σ_F of each axle of the city bus at 30 km/h on class C against the standard
    deviation of the dynamic axle loads over 300 m of 8 realisations: 5 % (their sampling
    spread, ~2 %, plus the realisation's finite band)."""
    bus = vehicles.city_bus()
    psd = RoughnessPSD.iso8608("C", LENGTH, DX, contact_length=0.2)
    stds = []
    for seed in range(8):
        prof = profiles.iso8608("C", LENGTH, DX, seed=seed).enveloped(0.2)
        loads = bus.axle_loads(prof, 8.33, sampling_rate=200.0).per_axle()
        inside = (loads.position[0] > 50.0) & (loads.position[0] < 350.0)
        stds.append(loads.dynamic_force[:, inside].std(axis=1))
    np.testing.assert_allclose(contact_force_std(bus, psd, 8.33), np.mean(stds, axis=0), rtol=0.05)


def test_bad_psd_inputs_name_the_value_and_unit():
    with pytest.raises(ValueError, match="gd_n0"):
        RoughnessPSD(-1.0)
    with pytest.raises(ValueError, match="band"):
        RoughnessPSD(1e-6, band=(1.0, 0.5))
    with pytest.raises(ValueError, match="road_class"):
        RoughnessPSD.iso8608("Z", 10.0, 0.01)
