"""The expected passage over a rough road (roadvib.stochastic) against independent references.

References:

- **Monte Carlo of the deterministic path**: realisations of the same road
  (:func:`roadvib.profiles.iso8608`, enveloped by :meth:`Profile.enveloped`) through
  :meth:`VehicleModel.axle_loads`, :func:`roadvib.loads.window`, :meth:`Site.response` and
  :func:`roadvib.reception.assessment.receiver_metrics`, on one prepared site (the city bus at
  30 km/h on class C over a half-space, receivers 4 m and 8 m off the lane axis). The
  band energies are quadratic in the road, so their expectation is the same for the
  library's random-phase roads (deterministic amplitudes sqrt(2 G_d Δn)) and for a
  Gaussian road; their spread is not: a 1/3-octave band at 2 Hz holds ~3 harmonics of a
  60 m road, and fixed amplitudes make its energy less variable than the Gaussian law the
  spectral path states (passage.py: "A Gaussian road ... with random phases"). The
  quantiles are therefore checked against a Monte Carlo of Gaussian roads
  (:func:`_gaussian_road`: the same harmonics with Rayleigh amplitudes).
- **The deterministic path itself**, for a road that is one harmonic of the basis: a
  cosine profile's response is the harmonic response h_i of
  :class:`~roadvib.stochastic.HarmonicBasis` (the site is up-positive, h_i along the
  downward force: y = -(A/2) Re[e^{iφ} h_i]).
- **Limits**: a smooth road (G_d -> 0) is the deterministic static-load pass; two identical
  decoupled axles a wheelbase L apart filter the spectrum by |1 + e^{-iωL/v}|²
  = 4 cos²(ωL/(2v)) (Lombaert et al. 2000's "wheelbase filtering").

Two tests pin defects that writing them found and that were fixed: the band variance
from every bin where a band is a few bins wide, and the peak law of a pass that its
deterministic part dominates (exact interval integration of the crossing rate, bounded by
the marginal law).
"""

from dataclasses import dataclass, replace

import numpy as np
import pytest
import scipy.fft
from scipy import stats

from roadvib import profiles, vehicles
from roadvib.ground import HalfSpace, Material
from roadvib.ground.site import build_site, geometry_of_loads
from roadvib.loads import window
from roadvib.profiles import ISO8608_CLASSES, ISO8608_N0, Profile
from roadvib.reception import assessment, metrics
from roadvib.reception.assessment import BAND_PADDED_DURATION
from roadvib.stochastic import RoughnessPSD, expected_passage, harmonic_bases
from roadvib.vehicles import Axle, HalfCar
from roadvib.vehicles.presets import tuned_suspension

SOIL = Material.from_velocities(150.0, 300.0, 1800.0, loss_factor=0.05)
RECEIVERS = np.array([[30.0, 4.0], [30.0, 8.0]])  # (x, y) [m]: 4 and 8 m off the lane axis
SPEED = 8.33  # [m/s], 30 km/h
ROAD, DX, CONTACT = 60.0, 0.02, 0.2  # road length, grid step, tyre contact length [m]
RATE, F_MAX = 200.0, 50.0  # [Hz]
STRETCH = (10.0, 50.0, 10.0)  # propagated stretch and its ramps [m]
N_MC = 64  # realisations of the default Monte Carlo
DB = 10.0 / np.log(10.0)  # [dB] per unit relative change (linearised)


@dataclass
class Passage:
    """A prepared site with its deterministic pass and expected passage."""

    vehicle: object
    site: object
    loads: object  # propagated loads of the smooth road
    taper: np.ndarray
    mean: object  # site.response(loads)
    psd: RoughnessPSD
    stats: object  # PassageStatistics


def _taper(full, *stretch):
    """The window :func:`roadvib.loads.window` puts on the forces of ``full`` [-]."""
    static = np.broadcast_to(full.static_force[:, None], full.force.shape).copy()
    tapered = window(full.with_force(static), *stretch)
    return tapered.force[0] / tapered.static_force[0]


def _bus_pass(road):
    return window(vehicles.city_bus().axle_loads(road, SPEED, sampling_rate=RATE), *STRETCH)


def _bus() -> Passage:
    """The city bus at 30 km/h on class C over the half-space (the Monte Carlo's site)."""
    vehicle = vehicles.city_bus()
    full = vehicle.axle_loads(profiles.flat(ROAD, DX), SPEED, sampling_rate=RATE)
    loads = window(full, *STRETCH)
    site = build_site(geometry_of_loads(HalfSpace(SOIL), loads, RECEIVERS, F_MAX))
    taper = _taper(full, *STRETCH)
    mean = site.response(loads)
    psd = RoughnessPSD.iso8608("C", ROAD, DX, contact_length=CONTACT)
    stats_ = expected_passage(
        site, loads, taper=taper, vehicle=vehicle, psd=psd, mean_motion=mean, band_high=F_MAX
    )
    return Passage(vehicle, site, loads, taper, mean, psd, stats_)


@pytest.fixture(scope="module")
def bus():
    return _bus()


def _gaussian_road(seed: int) -> Profile:
    """A Gaussian class C road on the harmonics of :func:`profiles.iso8608` (same grid,
    band and PSD), each with a complex Gaussian coefficient of mean square A_i² instead of
    the fixed amplitude A_i = sqrt(2 G_d(n_i) Δn) and a random phase."""
    rng = np.random.default_rng(seed)
    n_points = round(ROAD / DX) + 1
    dn = 1.0 / (n_points * DX)
    n = np.arange(n_points // 2 + 1) * dn
    band = (n >= max(0.011, 1.0 / ROAD)) & (n <= 1.0 / (4.0 * DX))
    amplitude = np.zeros(n.size)
    amplitude[band] = np.sqrt(2.0 * ISO8608_CLASSES["C"] * (n[band] / ISO8608_N0) ** -2.0 * dn)
    coefficient = (rng.standard_normal(n.size) + 1j * rng.standard_normal(n.size)) / np.sqrt(2)
    z = np.fft.irfft(0.5 * n_points * amplitude * coefficient, n=n_points)
    return Profile(DX * np.arange(n_points), z)


def _iso_road(seed: int) -> Profile:
    return profiles.iso8608("C", ROAD, DX, seed=seed)


@dataclass
class MonteCarlo:
    """Realisations through the deterministic path, per realisation and receiver."""

    ppv: np.ndarray  # (n, n_rec) [m/s]
    bands: np.ndarray  # band mean squares (n, n_rec, n_bands) [m²/s²]
    energy: np.ndarray  # ∫ v² dt (n, n_rec) [m²/s]
    nominal: np.ndarray  # band nominal frequencies [Hz]


def _monte_carlo(passage, road, seeds) -> MonteCarlo:
    """The realisations ``road(seed)``, enveloped, on the prepared site: vehicle loads,
    window, site.response and receiver_metrics, as a scenario's run does."""
    ppv, bands, energy = [], [], []
    for seed in seeds:
        motion = passage.site.response(_bus_pass(road(seed).enveloped(CONTACT)))
        values = assessment.receiver_metrics(motion, F_MAX)
        ppv.append(values["ppv_m_s"])
        bands.append(values["band_velocity_m_s"] ** 2)
        energy.append(np.sum(motion.velocity**2, axis=1) / RATE)
    return MonteCarlo(np.array(ppv), np.array(bands), np.array(energy), values["band_nominal_hz"])


@pytest.fixture(scope="module")
def iso_mc(bus):
    return _monte_carlo(bus, _iso_road, range(N_MC))


@pytest.fixture(scope="module")
def gauss_mc(bus):
    return _monte_carlo(bus, _gaussian_road, range(1000, 1000 + N_MC))


def _spectral_bands(stats_, key="mean"):
    """Band mean squares [m²/s²] of the expected passage, (n_rec, n_bands)."""
    return np.array([b[key] / b["duration_s"] for b in stats_.bands])


def _quantile_sd_db(samples, p):
    """Standard deviation [dB] of the p-quantile of ``len(samples)`` draws per band, for
    the gamma law of the samples' own mean and variance (asymptotic order statistic:
    sqrt(p (1 - p) / N) / f(q), relative to q)."""
    mean, var = samples.mean(0), samples.var(0, ddof=1)
    shape, scale = mean**2 / var, var / mean
    q = stats.gamma.ppf(p, shape, scale=scale)
    density = stats.gamma.pdf(q, shape, scale=scale)
    return DB * np.sqrt(p * (1 - p) / samples.shape[0]) / (density * q)


def _band_range(nominal, low=2.0, high=50.0):
    return (nominal >= low) & (nominal <= high)


# -- (a) Monte Carlo ------------------------------------------------------------------------
def _check_band_means(spectral, samples, nominal, *, within_db, z_max, ci_below_db=np.inf):
    """Expected band mean squares against the Monte Carlo's sample means, 2-50 Hz: within
    ``within_db`` everywhere and within z_max standard errors where the MC's 95 %
    interval is tighter than ``ci_below_db``. Returns the worst margins."""
    sel = _band_range(nominal)
    n = samples.shape[0]
    mc = samples.mean(0)
    diff = DB * np.log(spectral / mc)[:, sel]
    se_db = DB * samples.std(0, ddof=1)[:, sel] / (np.sqrt(n) * mc[:, sel])
    assert np.all(np.abs(diff) <= within_db), np.round(diff, 2)
    tight = 1.96 * se_db < ci_below_db
    z = np.abs(diff) / se_db
    assert np.all(z[tight] <= z_max), (np.round(diff, 2), np.round(1.96 * se_db, 2))
    return np.abs(diff).max(), z[tight].max(initial=0.0)


def _family_z(n_comparisons: int) -> float:
    """|z| bound of a family-wise two-sided 95 % test over ``n_comparisons`` (Bonferroni)."""
    return float(stats.norm.ppf(1.0 - 0.025 / n_comparisons))


def test_expected_band_energies_match_a_monte_carlo_of_the_road(bus, iso_mc):
    """E[band mean square] is exact (a quadratic measure: no Gaussian or Rice
    approximation), so the only tolerance is the Monte Carlo's own: 64 realisations
    resolve the 2-50 Hz band energies to a 95 % interval of 0.23-0.87 dB (shape
    mean²/var ~ 1.5-20 per band). Required: ±1 dB in every band (> the widest interval),
    and inside the MC's 95 % interval, from its sample standard deviation, wherever that
    is tighter than ±0.5 dB (14 of the 26 band-receiver pairs; receiver_metrics stops at
    31.5 Hz, the highest band a frequency_max of 50 Hz holds in full: the 40 and 50 Hz
    bands are checked at 80 Hz in test_rough_road_paths.py).

    The interval is family-wise (Bonferroni over those pairs: |z| <= 3.0, not 1.96): a
    per-pair 95 % interval is missed by ~1 pair in 20 by chance alone -- it holds for
    seeds 0-63 (worst 0.88 of the interval) but fails 5 of the next 7 blocks of 64 seeds
    (1-3 pairs out, up to 1.56 of the interval) with the spectral answer unchanged.
    Measured: |Δ| <= 0.47 dB, |z| <= 1.72 (0.88 × 1.96)."""
    np.testing.assert_array_equal(iso_mc.nominal, bus.stats.bands[0]["band_nominal_hz"])
    sel = _band_range(iso_mc.nominal)
    se = iso_mc.bands.std(0, ddof=1) / (np.sqrt(N_MC) * iso_mc.bands.mean(0))
    tight = (1.96 * DB * se < 0.5)[:, sel]
    _check_band_means(
        _spectral_bands(bus.stats),
        iso_mc.bands,
        iso_mc.nominal,
        within_db=1.0,
        z_max=_family_z(int(tight.sum())),
        ci_below_db=0.5,
    )
    # and the record's whole energy, E ∫ v² dt = 2 ∫ E|V(f)|² df (the expected ESD's
    # normalisation), within the family-wise 95 % interval of the two receivers (±5 %
    # here; measured 3.1 and 3.5 %, 0.4 % with 512 realisations)
    df = bus.site.geometry.frequencies[1]
    esd = bus.stats.velocity_esd
    expected = (2.0 * esd[:, 1:].sum(axis=1) + esd[:, 0]) * df
    mc = iso_mc.energy
    half = _family_z(2) * mc.std(0, ddof=1) / np.sqrt(N_MC)
    assert np.all(np.abs(expected - mc.mean(0)) <= half), (expected, mc.mean(0))


def test_ppv_median_and_95_percent_quantile_match_the_monte_carlo(bus, iso_mc):
    """The PPV law is counted over 1000 Gaussian draws of the passage (the law of Gaussian
    roads: test_rough_road_paths.py checks its coverage). 64 samples give the median to
    ~2 % and the 95 % quantile to ~4 % (one standard deviation; PPV spread ~15 %), so the
    brief's ±15 % (median) and ±20 % (95 %) are > 3.5 standard deviations; the mean
    (~1.8 % standard error) to ±8 %. Measured on these seeds (0-63): median 5.6 / 7.3 %,
    95 % -1.9 / +2.2 %, mean 4.2 / 4.4 % above the law (2.3-2.4 standard errors; 384
    other roads, seeds 3000-3383: the mean +0.4 / -1.0 %). With Rice's Poisson crossings
    (before) the law was ~4 % higher and these seeds read 0.1-2.7 % off."""
    ppv = iso_mc.ppv
    for r, law in enumerate(bus.stats.ppv):
        assert np.median(ppv[:, r]) == pytest.approx(law["p50"], rel=0.15)
        assert np.quantile(ppv[:, r], 0.95) == pytest.approx(law["p95"], rel=0.20)
        assert ppv[:, r].mean() == pytest.approx(law["mean"], rel=0.08)


def _check_band_quantiles(stats_, samples, nominal, *, within_db, resolved_db, p05_from=2.0):
    """PassageStatistics.bands p05/p95 against the samples' quantiles, in the 2-50 Hz
    bands where the sample quantile's standard deviation is <= ``resolved_db`` (and the
    p05 from ``p05_from`` Hz). Returns the worst |Δ| [dB] and the bands compared."""
    sel = _band_range(nominal)
    worst, compared = 0.0, {}
    for key, p in (("p05", 0.05), ("p95", 0.95)):
        spectral = _spectral_bands(stats_, key)
        mc = np.quantile(samples, p, axis=0)
        diff = DB * np.log(spectral / mc)
        keep = sel & (_quantile_sd_db(samples, p) <= resolved_db)
        if key == "p05":
            keep &= nominal >= p05_from
        assert np.all(np.abs(diff[keep]) <= within_db), (key, np.round(diff * keep, 2))
        worst = max(worst, float(np.abs(diff[keep]).max()))
        compared[key] = keep
    return worst, compared


def test_band_energy_quantiles_match_a_monte_carlo_of_gaussian_roads(bus, gauss_mc):
    """The 5 and 95 % quantiles of each band energy (a gamma law with the mean and
    variance of the Gaussian quadratic form) against the quantiles of 64 Gaussian roads:
    ±1.5 dB, wherever 64 samples resolve the quantile to <= 0.6 dB (one standard
    deviation of the sample quantile, from the MC's own mean and variance), so that ±1.5 dB
    is >= 2.5 standard deviations. That admits the 95 % quantile from 2-3 Hz up (spread
    0.4-0.7 dB) and the 5 % one, whose lower tail a few samples decide, from ~10 Hz (at
    2 Hz a 64-sample 5 % quantile scatters by 1.5 dB). Measured: p95 <= 1.1 dB (2.5 Hz),
    p05 <= 0.9 dB."""
    _, compared = _check_band_quantiles(
        bus.stats, gauss_mc.bands, gauss_mc.nominal, within_db=1.5, resolved_db=0.6
    )
    # the check is not empty: most bands' p95 and the upper bands' p05
    assert compared["p95"].sum() >= 10
    assert compared["p05"].sum() >= 5


def _exact_band_moments(mean, weights, basis, rate, high):
    """Mean and variance of the band energies [m²/s] of y = m + Σ sqrt(w_l) ξ_l s_l for
    :func:`roadvib.reception.assessment.band_levels`'s estimator (the record padded to
    BAND_PADDED_DURATION, the class-1 gains on every bin), as the exact moments of the
    Gaussian quadratic form ||μ + R ξ||² : E = ||μ||² + tr RRᵀ, var = 2 ||RRᵀ||² + 4 ||Rμ||²."""
    n = mean.size
    duration = n / rate
    n_pad = max(n, round(BAND_PADDED_DURATION * rate))
    spectrum = scipy.fft.rfft(np.vstack([mean[None, :], basis]), n=n_pad, axis=-1)
    frequency = scipy.fft.rfftfreq(n_pad, 1.0 / rate)
    bin_weight = np.full(frequency.size, 2.0 / n_pad**2)
    bin_weight[0] = bin_weight[-1] = 1.0 / n_pad**2
    bin_weight *= n_pad / n * duration
    bands = metrics.third_octave_bands(np.zeros(n_pad), rate, low=1.0, high=high)
    moments = []
    for fm in bands.mid_frequency:
        lo, hi = np.searchsorted(frequency, [fm / 10.0, fm * 10.0])
        g = np.sqrt(metrics.band_filter_gain(frequency[lo:hi], fm) * bin_weight[lo:hi])
        part = spectrum[1:, lo:hi] * np.sqrt(weights)[:, None] * g
        r = np.concatenate([part.real, part.imag], axis=1)
        mu = spectrum[0, lo:hi] * g
        mu = np.concatenate([mu.real, mu.imag])
        gram = r @ r.T
        moments.append(
            (mu @ mu + np.trace(gram), 2.0 * np.sum(gram**2) + 4.0 * np.sum((r @ mu) ** 2))
        )
    return np.array(moments).T


@pytest.fixture(scope="module")
def exact_moments(bus):
    bases = harmonic_bases(bus.site, bus.loads, bus.taper, bus.vehicle, bus.psd)
    out = []
    for r, basis in enumerate(bases):
        weights, real = basis.real_basis("velocity")
        high = metrics.highest_complete_band(F_MAX)  # as expected_passage lowers it
        out.append(_exact_band_moments(bus.mean.velocity[r], weights, real, RATE, high))
    return out


def test_the_exact_band_moments_reproduce_the_expected_band_energies(bus, exact_moments):
    """The reference of the next test: its expectation is the library's (the same
    estimator; 1e-9, round-off), so only the variance can differ."""
    for r, (mean, _) in enumerate(exact_moments):
        np.testing.assert_allclose(mean, bus.stats.bands[r]["mean"], rtol=1e-9)


def test_band_energy_quantiles_come_from_the_exact_variance(bus, exact_moments):
    """p05 and p95 of the gamma law with the exact mean and variance of the band energy
    (:func:`_exact_band_moments`, every bin) against PassageStatistics.bands, 1-50 Hz:
    0.1 dB, the documented shortcuts (bins of gain < 1e-2, rows holding < 1e-4 of the
    band's random energy, every record bin only where a band is wide) moving them by
    <= 0.01 dB. Before the fix (every 5th padded bin in every band) p05 was 4.5, 0.8, 2.2
    and 2.5 dB off at 1, 1.25, 1.6 and 2 Hz."""
    for r, (mean, var) in enumerate(exact_moments):
        shape, scale = mean**2 / var, var / mean
        for key, p in (("p05", 0.05), ("p95", 0.95)):
            exact = stats.gamma.ppf(p, shape, scale=scale)
            diff = DB * np.log(bus.stats.bands[r][key] / exact)
            assert np.all(np.abs(diff) <= 0.1), (r, key, np.round(diff, 2))


@pytest.mark.slow
def test_expected_passage_against_512_realisations(bus):
    """512 realisations of each road shrink the Monte Carlo's spread by sqrt(8).

    iso8608 roads: band means within ±0.3 dB and within the family-wise 95 % interval of
    the 26 band-receiver pairs 2-31.5 Hz (Bonferroni: |z| <= 3.1). PPV mean, median and
    95 % quantile within 5 % (the law from Gaussian draws; 0.8-1.3 % sampling). Gaussian
    roads: band p95 within ±1 dB in every 2-31.5 Hz band (measured <= 0.77 dB), p05 within
    ±2 dB from 2.5 Hz (measured <= 1.7 dB: the gamma law's lower tail is 1.1-1.6 dB low
    at 2.5-5 Hz, where a band holds few road harmonics)."""
    n = 512
    iso = _monte_carlo(bus, _iso_road, range(n))
    z_max = _family_z(2 * int(_band_range(iso.nominal).sum()))
    _check_band_means(
        _spectral_bands(bus.stats), iso.bands, iso.nominal, within_db=0.3, z_max=z_max
    )
    ppv = iso.ppv
    for r, law in enumerate(bus.stats.ppv):
        for value, key in ((ppv[:, r].mean(), "mean"), (np.median(ppv[:, r]), "p50")):
            assert value == pytest.approx(law[key], rel=0.05)
        assert np.quantile(ppv[:, r], 0.95) == pytest.approx(law["p95"], rel=0.05)
    gauss = _monte_carlo(bus, _gaussian_road, range(1000, 1000 + n))
    samples, nominal = gauss.bands, gauss.nominal
    sel = _band_range(nominal)
    for key, p, within, start in (("p95", 0.95, 1.0, 2.0), ("p05", 0.05, 2.0, 2.5)):
        diff = DB * np.log(_spectral_bands(bus.stats, key) / np.quantile(samples, p, axis=0))
        keep = sel & (nominal >= start)
        assert np.all(np.abs(diff[:, keep]) <= within), (key, np.round(diff[:, keep], 2))


# -- (b) the harmonic basis is the deterministic path's response to one harmonic -----------
def _smoothstep(u):
    """0 for u <= 0, 1 for u >= 1, C-infinity between (exp(-1/u) blend)."""
    u = np.clip(u, 0.0, 1.0)
    with np.errstate(divide="ignore"):
        a = np.where(u > 0, np.exp(-1.0 / u), 0.0)
        b = np.where(u < 1, np.exp(-1.0 / (1.0 - u)), 0.0)
    return a / (a + b)


def test_a_cosine_road_on_the_basis_is_minus_half_the_real_part_of_its_harmonic():
    """z = A cos(κ_i x) with κ_i = basis.wavenumber[i] through the deterministic path
    (heavy vehicle at 10 m/s, propagated stretch [20, 60] m) gives the velocity
    -(A/2) Re h_i(t), and z = A sin(κ_i x) gives -(A/2) Im h_i(t) (φ = -π/2): the basis is
    the response to the complex harmonic, both parts, sign and Doppler included.

    The cosine rises over 20 m by a C∞ step starting 80 m before the stretch, so the
    vehicle's free vibration (slowest decay 1.44 /s, pitch 2.7 Hz) is gone from the
    forces (1e-6) by the time they are propagated; with an abrupt start at 0 m it still
    leaves 2-3e-3 at 3 Hz. Tolerance 1e-3 of the peak: what remains (measured 0.9-2.7e-4
    at 3-10 Hz, the same with the exact steady-state forces in place of the vehicle's) is
    the site's discretisation as the basis reads it: the taper taken where each contact
    point passes a path point rather than at every sample (halves with a 20 m ramp), and
    the linear shape function's transform sinc² in place of its sampled (Fejér) form."""
    vehicle = vehicles.heavy_vehicle()
    speed, amplitude = 10.0, 1e-3
    road = profiles.flat(140.0, 0.002, start=-60.0)
    full = vehicle.axle_loads(road, speed, sampling_rate=RATE)
    loads = window(full, 20.0, 60.0)
    receivers = np.array([[40.0, 4.0], [40.0, 8.0]])
    site = build_site(geometry_of_loads(HalfSpace(SOIL), loads, receivers, F_MAX))
    taper = _taper(full, 20.0, 60.0)
    mean = site.response(loads).velocity
    psd = RoughnessPSD.iso8608("C", 80.0, DX)
    bases = harmonic_bases(site, loads, taper, vehicle, psd)
    ramp = _smoothstep((road.x + 60.0) / 20.0)
    for target in (3.0, 5.0, 8.0, 10.0):  # excitation frequency κ v / 2π [Hz]
        i = int(np.argmin(np.abs(bases[0].wavenumber * speed / (2 * np.pi) - target)))
        kappa = bases[0].wavenumber[i]
        for shape, part in ((np.cos, np.real), (np.sin, np.imag)):
            profile = Profile(road.x, amplitude * shape(kappa * road.x) * ramp)
            passage = window(vehicle.axle_loads(profile, speed, sampling_rate=RATE), 20.0, 60.0)
            response = site.response(passage).velocity - mean
            for r, basis in enumerate(bases):
                (j,) = np.flatnonzero(basis.wavenumber == kappa)
                predicted = -0.5 * amplitude * part(basis.velocity[j])
                error = np.abs(response[r] - predicted).max() / np.abs(predicted).max()
                assert error < 1e-3, (target, shape.__name__, r, error)


# -- (c) smooth-road limit ------------------------------------------------------------------
@pytest.fixture(scope="module")
def smooth(bus):
    """The expected passage of the bus over a road of G_d(n0) = 1e-30 m³ (class C is
    2.56e-4): a random velocity of ~2e-17 m/s against a deterministic 6-8e-5 m/s."""
    psd = RoughnessPSD.iso8608(None, ROAD, DX, gd_n0=1e-30, contact_length=CONTACT)
    return expected_passage(
        bus.site,
        bus.loads,
        taper=bus.taper,
        vehicle=bus.vehicle,
        psd=psd,
        mean_motion=bus.mean,
        band_high=F_MAX,
    )


def test_a_smooth_road_gives_the_spectrum_and_bands_of_the_static_pass(bus, smooth):
    """As G_d -> 0 the expected ESD is |V(f)|² of the static-load pass and the band
    velocities, building band, Wm, VDV and FTA level are receiver_metrics' of that pass:
    1e-9 (the random part is 1e-26 of the energy; what is left is round-off). The ESD's
    normalisation, ∫ v² dt = 2 ∫ E|V|² df, holds to 1e-4: the record cropped out of the
    padded transform carries 1-3e-5 of its energy above the propagated band."""
    g = bus.site.geometry
    spectrum = np.fft.rfft(bus.mean.velocity, n=g.n_fft, axis=1)[:, : g.frequencies.size]
    np.testing.assert_allclose(smooth.velocity_esd, np.abs(spectrum / RATE) ** 2, rtol=1e-9)
    df = g.frequencies[1]
    esd = smooth.velocity_esd
    parseval = (2.0 * esd[:, 1:].sum(axis=1) + esd[:, 0]) * df
    np.testing.assert_allclose(parseval, np.sum(bus.mean.velocity**2, axis=1) / RATE, rtol=1e-4)
    expected = smooth.receiver_metrics()
    deterministic = assessment.receiver_metrics(bus.mean, F_MAX)
    for key in (
        "band_velocity_m_s",
        "building_band_velocity_m_s",
        "wm_event_maximum_m_s2",
        "vdv_wb_m_s175",
        "fta_level_vdb",
    ):
        np.testing.assert_allclose(expected[key], deterministic[key], rtol=1e-9, err_msg=key)


def test_a_smooth_road_gives_the_ppv_of_the_static_pass(bus, smooth):
    """As G_d -> 0 the PPV law collapses on the static pass's PPV (max |m(t)|): mean and
    quantiles to 1e-6 (the level grid tops at max|m| + 8σ). And for any roughness
    E max|m + X| >= max|m + E X| = max|m| (Jensen): checked on a road 4096 times smoother
    than class C (σ ~ 2.5 |ṁ| Δt), where the MC's mean PPV is 9.0e-5 m/s."""
    ppv = metrics.ppv(bus.mean)
    displacement = metrics.ppv(bus.mean, quantity="displacement")
    for r, law in enumerate(smooth.ppv):
        for key in ("mean", "p05", "p50", "p95"):
            assert law[key] == pytest.approx(ppv[r], rel=1e-6), key
    np.testing.assert_allclose(smooth.peak_displacement, displacement, rtol=1e-6)
    psd = RoughnessPSD.iso8608(
        None, ROAD, DX, gd_n0=ISO8608_CLASSES["C"] / 4096, contact_length=CONTACT
    )
    rough = expected_passage(
        bus.site,
        bus.loads,
        taper=bus.taper,
        vehicle=bus.vehicle,
        psd=psd,
        mean_motion=bus.mean,
        band_high=F_MAX,
    )
    assert np.all(rough.receiver_metrics()["ppv_m_s"] >= ppv)


# -- (d) wheelbase filtering ----------------------------------------------------------------
def test_identical_decoupled_axles_notch_the_spectrum_at_odd_multiples_of_v_over_2l():
    """Two identical axles a wheelbase L apart on a body that decouples them (a half car
    with J = M a b: each axle a quarter car) press F_2(t) = F_1(t - L/v) on the path
    x_2(t) = x_1(t - L/v): the rear axle's response is the front axle's delayed by L/v,
    whatever the ground, so E|V(f)|² = 4 cos²(π f L / v) E|V_1(f)|² -- notches at
    f = (2m + 1) v / (2L) (here every 2.22 Hz from 1.11 Hz) and 4 × between. V_1 is the
    expected passage of the front axle's rows alone (same site, taper and vehicle).

    Required over 2-45 Hz (below the site's band roll-off at 0.9 f_max): |R - 4 cos²| <=
    0.2 with R = ESD / ESD_1 (5 % of the peak value 4). What breaks the delay is the taper,
    applied to both axles at the same instants (measured 0.07 at 4 m, 0.11 at 8 m). The
    cross terms between the axles make the notches: without them R = 2 everywhere, off by
    2 at every notch and peak -- checked with the rear axle's rows alone."""
    speed, wheelbase = 10.0, 4.5  # L = 90 samples = 30 path spacings
    sprung = 6300.0  # [kg] per axle
    stiffness, damping = tuned_suspension(sprung, 1.2, 0.20)
    axle = Axle(0.0, 700.0, stiffness, damping, 1.8e6, 0.04)
    inertia = 2 * sprung * (wheelbase / 2) ** 2  # J = M a b, a = b = L / 2
    twin = HalfCar(2 * sprung, inertia, wheelbase, wheelbase / 2, axle, axle, track_width=0.0)
    f = np.linspace(0.5, 50.0, 100)
    transfer = twin.load_transfer(f, speed)
    # decoupled: the rear axle's transfer is the front one's, delayed (1e-12)
    np.testing.assert_allclose(
        transfer[1], transfer[0] * np.exp(-2j * np.pi * f * wheelbase / speed), rtol=1e-12
    )
    full = twin.axle_loads(profiles.flat(80.0, DX), speed, sampling_rate=RATE)
    loads = window(full, 10.0, 70.0, 10.0)
    receivers = np.array([[40.0, 4.0], [40.0, 8.0]])
    site = build_site(geometry_of_loads(HalfSpace(SOIL), loads, receivers, F_MAX))
    taper = _taper(full, 10.0, 70.0, 10.0)
    psd = RoughnessPSD.iso8608("C", 80.0, DX, contact_length=CONTACT)

    def expected_esd(rows):
        part = replace(
            loads,
            position=loads.position[rows],
            force=loads.force[rows],
            static_force=loads.static_force[rows],
            track_offset=loads.track_offset[rows],
            axle=loads.axle[rows],
        )
        mean = site.response(part)
        return expected_passage(
            site, part, taper=taper, vehicle=twin, psd=psd, mean_motion=mean, band_high=F_MAX
        ).velocity_esd

    both, front, rear = expected_esd([0, 1]), expected_esd([0]), expected_esd([1])
    frequency = site.geometry.frequencies
    sel = (frequency >= 2.0) & (frequency <= 0.9 * F_MAX)
    filter_ = 4.0 * np.cos(np.pi * frequency * wheelbase / speed) ** 2
    ratio = both / front
    assert np.all(np.abs(ratio - filter_)[:, sel] <= 0.2), np.abs(ratio - filter_)[:, sel].max()
    # the bins nearest the notches and the peaks, and the incoherent sum there
    phase = frequency * wheelbase / speed % 1.0
    notch = sel & (np.abs(phase - 0.5) < 0.5 * frequency[1] * wheelbase / speed)
    peak = sel & (np.minimum(phase, 1 - phase) < 0.5 * frequency[1] * wheelbase / speed)
    assert notch.sum() >= 18 and peak.sum() >= 18
    assert np.all(ratio[:, notch] < 0.2) and np.all(ratio[:, peak] > 3.6)
    incoherent = (front + rear) / front
    assert np.all(np.abs(incoherent - 2.0)[:, sel] < 0.1)
