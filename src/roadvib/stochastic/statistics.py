"""Statistics of one passage over a rough road: a deterministic part plus a Gaussian one.

The receiver's velocity is y(t) = m(t) + X(t): m the deterministic pass (the static loads
moving, any humps or steps on the road) and X the response to the roughness, a zero-mean
Gaussian process given by its harmonic basis (:class:`~roadvib.stochastic.passage.
HarmonicBasis`: X = Σ_l sqrt(w_l) ξ_l s_l(t), ξ_l independent standard normal). Then:

- **band energies** per passage are quadratic in y: their expectation is exact,
  E B = B[m] + Σ_l w_l B[s_l], with the estimator of
  :func:`roadvib.reception.metrics.third_octave_bands` (the same bins and filter gains),
  and their 5/95 % quantiles come from a gamma law with the exact mean and variance
  (Satterthwaite's approximation of a Gaussian quadratic form);
- **the peak** max|y|: its law is counted over Gaussian draws of y
  (:func:`sampled_peak_distribution`, what :func:`roadvib.stochastic.expected_passage`
  uses at every point). :func:`peak_distribution` gives it instead from Rice's
  up-crossing rate of a non-stationary Gaussian process with a mean (X and its
  derivative taken as uncorrelated at each instant, each crossing independent -- the
  Poisson assumption, which a passage's clumped crossings break: its 5 % quantile is
  6-9 % high in the free field, so ~12 % of roads fall below it):

      ν⁺(b, t) = (σ_a / σ_v) φ((b - m)/σ_v) ψ(ṁ / σ_a),   ψ(x) = φ(x) + x Φ(x),
      P(max |y| <= b) = min( exp(-∫ ν⁺(b, t) + ν⁻(-b, t) dt), min_t P(|y(t)| <= b) ),

  σ_v, σ_a the standard deviations of X and Ẋ, ν⁻(-b) the mirror image, the rate
  integrated exactly over each sample interval with the mean linear over it (a level the
  mean crosses between samples is counted however small σ_v); the bound by the marginal
  law at each instant makes the smooth-road limit exact (the mean's one sure crossing is
  not a Poisson event);
- **weighted measures**: E a_w(t)² = m_w² + σ_w² through the 1 s running average gives the
  expected Wm event maximum (the root of the largest expected running mean square), and
  E ∫ a_w⁴ = ∫ m_w⁴ + 6 m_w² σ_w² + 3 σ_w⁴ dt the expected fourth power of the VDV.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import scipy.fft
import scipy.signal
from numpy.typing import ArrayLike, NDArray
from scipy import special, stats

from roadvib.reception import metrics

__all__ = [
    "band_energy_statistics",
    "expected_running_maximum",
    "expected_vdv",
    "peak_distribution",
    "peak_levels",
    "sampled_peak_distribution",
    "sampled_running_maxima",
]

#: Probability levels of the reported quantiles [-].
QUANTILES = (0.05, 0.5, 0.95)
#: Filter gain from which a bin counts in a band's variance [-]; beyond it the bin adds
#: under 1 % of the band's energy.
VARIANCE_GAIN = 1e-2
#: Fraction of a band's random energy the harmonics left out of its variance may hold [-]
#: (the variance sets the quantiles only, to a few per cent).
VARIANCE_ROWS_TAIL = 1e-4


def _std_normal_pdf(x: NDArray[np.float64]) -> NDArray[np.float64]:
    pdf: NDArray[np.float64] = np.exp(-0.5 * x * x) / np.sqrt(2 * np.pi)
    return pdf


def _psi(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """E[max(Z + x, 0)] for Z standard normal: φ(x) + x Φ(x)."""
    psi: NDArray[np.float64] = _std_normal_pdf(x) + x * special.ndtr(x)
    return psi


def peak_levels(
    mean: NDArray[np.float64], variance: NDArray[np.float64], n_levels: int = 100
) -> np.ndarray:
    """A level grid [unit of y] for :func:`peak_distribution`: from a tenth of the largest
    standard deviation to the largest |mean| plus eight of them, log-spaced, and finely
    about the largest |mean| (± 6 standard deviations there, and just either side of it),
    where the law of a pass that the deterministic part dominates jumps."""
    sigma = float(np.sqrt(np.max(variance)))
    k = int(np.argmax(np.abs(mean)))
    peak, sigma_peak = float(np.abs(mean[k])), float(np.sqrt(variance[k]))
    top = peak + 8.0 * sigma
    low = max(0.1 * sigma, 1e-3 * top)
    near = peak + sigma_peak * np.linspace(-6.0, 6.0, 25)
    edges = peak * (1.0 + np.array([-1e-9, 1e-9]))
    levels = np.concatenate([np.geomspace(low, top, n_levels), near, edges])
    return np.unique(levels[levels > 0])


def peak_distribution(
    mean: ArrayLike,
    mean_rate: ArrayLike,
    variance: ArrayLike,
    rate_variance: ArrayLike,
    dt: float,
    levels: ArrayLike,
) -> NDArray[np.float64]:
    """P(max_t |y(t)| <= b) at each level b [-] (Rice, module docstring).

    Parameters
    ----------
    mean, mean_rate : ndarray, shape (n_time,)
        m(t) and its derivative ṁ(t) [unit, unit/s].
    variance, rate_variance : ndarray, shape (n_time,)
        σ_v²(t) of X and σ_a²(t) of Ẋ [unit², unit²/s²].
    dt : float
        Time step [s].
    levels : ndarray, shape (n_levels,)
        Levels b > 0 [unit].
    """
    floor = 1e-12 * max(float(np.max(variance)), 1e-300)
    var = np.maximum(np.asarray(variance, dtype=float), floor)
    rate_var = np.maximum(np.asarray(rate_variance, dtype=float), floor / dt**2)
    m, md = np.asarray(mean, dtype=float), np.asarray(mean_rate, dtype=float)
    # each sample interval at once, the mean linear over it and the rest at its midpoint:
    # the Gaussian kernel is integrated exactly over the interval, so a level that the mean
    # crosses between two samples is counted however narrow the random part (σ_v -> 0:
    # the crossings of the mean itself)
    sv = np.sqrt(0.5 * (var[1:] + var[:-1]))[None, :]
    sa = np.sqrt(0.5 * (rate_var[1:] + rate_var[:-1]))[None, :]
    slope = (0.5 * (md[1:] + md[:-1]))[None, :]
    m0, m1 = m[None, :-1], m[None, 1:]
    b = np.asarray(levels, dtype=float)[:, None]

    def time_at_level(level: NDArray[np.float64]) -> NDArray[np.float64]:
        # ∫ φ((level - m(t))/σ)/σ dt over each interval, m linear from m0 to m1
        jump = np.broadcast_to(m1 - m0, (level.shape[0], m0.shape[1]))
        u0, u1 = (level - m0) / sv, (level - m1) / sv
        steep = np.abs(jump) > 1e-6 * sv
        flat = dt * _std_normal_pdf(0.5 * (u0 + u1)) / sv
        with np.errstate(divide="ignore", invalid="ignore"):
            exact = dt * (special.ndtr(u0) - special.ndtr(u1)) / jump
        time: NDArray[np.float64] = np.where(steep, exact, flat)
        return time

    up = sa * _psi(slope / sa) * time_at_level(b)
    down = sa * _psi(-slope / sa) * time_at_level(-b)
    crossings = np.sum(up + down, axis=1)
    # no more likely than |y| <= b at any one instant (exact in the limit of a small
    # random part, where the Poisson count of the mean's one sure crossing would not be)
    sd = np.sqrt(var)[None, :]
    marginal = special.ndtr((b - m[None, :]) / sd) - special.ndtr((-b - m[None, :]) / sd)
    cdf: NDArray[np.float64] = np.clip(
        np.minimum(np.exp(-crossings), marginal.min(axis=1)), 0.0, 1.0
    )
    return cdf


#: Largest padded transform of a block of basis rows in :func:`band_energy_statistics` [B].
BAND_BLOCK_BYTES = 32e6

#: Gaussian draws of :func:`sampled_peak_distribution`: the expected peak to ~0.5 % (one
#: standard error, for a peak whose spread is 15 % of it), its 5 and 95 % quantiles to ~1 %.
PEAK_DRAWS = 1000
#: Samples (draws × time samples) of one matrix product of the draws [-] (memory: 4 B
#: each; 64 MB).
DRAW_SAMPLES_PER_PRODUCT = 16_000_000


def _drawn_passages(
    rng: np.random.Generator, mean: NDArray[np.float64], scaled: NDArray[np.float64], n_draws: int
) -> Iterator[NDArray[np.floating[Any]]]:
    """Gaussian draws m + ξ @ scaled of a passage, a block of them at a time [unit].

    The product in single precision (its round-off, ~1e-6 of the random part, is far
    below the draws' sampling error) and in as few blocks as the memory bound allows:
    one large product is several times faster than many small ones. The ξ are drawn in
    double precision in order, so the draws do not depend on the block size."""
    per_block = max(1, DRAW_SAMPLES_PER_PRODUCT // max(1, scaled.shape[1]))
    basis = scaled.astype(np.float32)
    for start in range(0, n_draws, per_block):
        xi = rng.standard_normal((min(per_block, n_draws - start), scaled.shape[0]))
        yield mean[None, :] + xi.astype(np.float32) @ basis


def sampled_peak_distribution(
    mean: ArrayLike,
    weights: ArrayLike,
    basis: ArrayLike,
    levels: ArrayLike,
    n_draws: int = PEAK_DRAWS,
    seed: int = 0,
) -> NDArray[np.float64]:
    """P(max_t |y(t)| <= b) at each level b, counted over Gaussian draws of y itself.

    y = m + Σ_l sqrt(w_l) ξ_l s_l is drawn ``n_draws`` times (ξ_l independent standard
    normal, a fixed ``seed``: the same case gives the same numbers). Exact but for the
    sampling error, where Rice's Poisson assumption is not: a passage's up-crossings come
    in clumps (:func:`peak_distribution` puts its 5 % quantile 6-9 % high in the free
    field, and overestimates a floor ringing at its resonance by up to ~25 %).

    Parameters
    ----------
    mean : ndarray, shape (n_time,)
        m(t) [unit].
    weights, basis : ndarray, shapes (n_basis,) and (n_basis, n_time)
        w_l [m²] and s_l(t) [unit per m] (``HarmonicBasis.real_basis``).
    levels : ndarray, shape (n_levels,)
        Levels b > 0 [unit].
    n_draws : int
    seed : int
    """
    rng = np.random.default_rng(seed)
    scaled = np.sqrt(np.asarray(weights, dtype=float))[:, None] * np.asarray(basis, dtype=float)
    mean = np.asarray(mean, dtype=float)
    blocks = [np.max(np.abs(y), axis=1) for y in _drawn_passages(rng, mean, scaled, n_draws)]
    peaks = np.sort(np.concatenate(blocks))
    return np.searchsorted(peaks, np.asarray(levels, dtype=float), side="right") / peaks.size


#: Gaussian draws of :func:`sampled_running_maxima`: their 95 % quantile to ~3 % (one
#: standard error), for the period's percentile of event maxima (UNI 9614).
EVENT_DRAWS = 200


def sampled_running_maxima(
    mean: ArrayLike,
    weights: ArrayLike,
    basis: ArrayLike,
    sampling_rate: float,
    n_draws: int = EVENT_DRAWS,
    seed: int = 1,
    time_constant: float = 1.0,
) -> NDArray[np.float64]:
    """Max over time of the 1 s running RMS of y = m + Σ_l sqrt(w_l) ξ_l s_l, per draw.

    The law of one passage's event maximum (UNI 9614's a_w,max for a Wm-weighted
    acceleration, FTA's level for the velocity) over the road, as Gaussian draws with a
    fixed ``seed``: a period's percentile of event maxima needs their spread, which an
    expectation leaves out.

    Parameters
    ----------
    mean : ndarray, shape (n_time,)
        m(t) [unit].
    weights, basis : ndarray, shapes (n_basis,) and (n_basis, n_time)
        w_l [m²] and s_l(t) [unit per m].
    sampling_rate : float
        [Hz].
    n_draws, seed : int
    time_constant : float
        Of the running RMS [s] (1 s: ISO 2631-2, UNI 9614, FTA).

    Returns
    -------
    ndarray, shape (n_draws,)
        The maxima, sorted [unit].
    """
    rng = np.random.default_rng(seed)
    scaled = np.sqrt(np.asarray(weights, dtype=float))[:, None] * np.asarray(basis, dtype=float)
    alpha = np.exp(-1.0 / (sampling_rate * time_constant))
    out: list[NDArray[np.float64]] = []
    for y in _drawn_passages(rng, np.asarray(mean, dtype=float), scaled, n_draws):
        y = y.astype(float)  # the running mean in double precision, as running_rms
        running = scipy.signal.lfilter([1.0 - alpha], [1.0, -alpha], y**2, axis=-1)
        out.append(np.sqrt(np.max(running, axis=1)))
    return np.sort(np.concatenate(out))


def peak_summary(levels: ArrayLike, cdf: ArrayLike) -> dict[str, float]:
    """Expected peak and its :data:`QUANTILES` from a CDF on ``levels`` [unit]."""
    levels = np.asarray(levels)
    cdf = np.maximum.accumulate(np.asarray(cdf))
    expected = levels[0] + np.trapezoid(1.0 - cdf, levels)
    out = {"mean": float(expected)}
    for q in QUANTILES:
        out[f"p{round(100 * q):02d}"] = float(np.interp(q, cdf, levels))
    return out


def expected_running_maximum(
    mean_square: ArrayLike, sampling_rate: float, time_constant: float = 1.0
) -> float:
    """sqrt of the largest expected running mean square (the 1 s exponential average of
    ``mean_square`` = E y(t)², as :func:`roadvib.reception.metrics.running_rms` averages y²)."""
    alpha = np.exp(-1.0 / (sampling_rate * time_constant))
    running = scipy.signal.lfilter([1.0 - alpha], [1.0, -alpha], mean_square)
    return float(np.sqrt(max(float(np.max(running)), 0.0)))


def expected_vdv(
    mean: NDArray[np.float64], variance: NDArray[np.float64], sampling_rate: float
) -> float:
    """(E ∫ y⁴ dt)^(1/4) for y = m + X, X Gaussian of ``variance`` [unit · s^0.25]."""
    fourth = mean**4 + 6 * mean**2 * variance + 3 * variance**2
    return float((np.sum(fourth) / sampling_rate) ** 0.25)


def _carrying(energy: NDArray[np.float64], tail: float = 1e-6) -> NDArray[np.intp]:
    """Indices of the largest entries of ``energy`` that hold all but ``tail`` of it."""
    order = np.argsort(energy)[::-1]
    total = np.cumsum(energy[order])
    if total[-1] <= 0:
        return order[:1]
    return order[: int(np.searchsorted(total, (1.0 - tail) * total[-1])) + 1]


def band_energy_statistics(
    mean: NDArray[np.float64],
    weights: NDArray[np.float64],
    basis: NDArray[np.float64],
    sampling_rate: float,
    high: float,
) -> dict[str, Any]:
    """Per-passage 1/3-octave band energies of y = m + Σ sqrt(w_l) ξ_l s_l [m²/s].

    The estimator of :func:`roadvib.reception.metrics.third_octave_bands` (record zero-padded
    to :func:`~roadvib.reception.metrics.band_padded_length`, class-1 filter gains), times the
    record's duration: the band mean square × T, which does not depend on T for a
    transient that has died out. Returns nominal frequencies, the exact expectation and
    the 5/95 % quantiles of a gamma law with the exact variance, shape (n_bands,) each.
    """
    n = mean.shape[-1]
    duration = n / sampling_rate
    # metrics.third_octave_bands' own padding, bin weights and class-1 gains (the one band
    # definition), times the duration: energy [m²/s]
    n_pad = metrics.band_padded_length(n, sampling_rate, 1.0)
    frequency = scipy.fft.rfftfreq(n_pad, 1.0 / sampling_rate)
    bin_weight = metrics.band_bin_weights(n_pad, n) * duration
    bands = metrics.third_octave_bands(np.zeros(n_pad), sampling_rate, low=1.0, high=high)
    slices = metrics.band_gain_slices(frequency, bands.mid_frequency)
    stride = max(1, round(n_pad / n))  # padded bins per bin of the record
    # the bins the bands reach, the signals a block of rows at a time (the padded
    # transform of every row at once is 16 B × rows × n_pad / 2)
    n_bins = max(bins.stop for bins, _ in slices)
    spectrum = np.empty((1 + basis.shape[0], n_bins), dtype=complex)
    spectrum[0] = scipy.fft.rfft(mean, n=n_pad)[:n_bins]
    step = max(1, int(BAND_BLOCK_BYTES // (16 * n_pad)))
    for a in range(0, basis.shape[0], step):
        block = scipy.fft.rfft(basis[a : a + step], n=n_pad, axis=-1, workers=-1)
        spectrum[1 + a : 1 + a + step] = block[:, :n_bins]
        del block
    frequency = frequency[:n_bins]
    power_all = spectrum.real**2 + spectrum.imag**2
    # every band's bin weights at once: one matrix product for all rows and bands
    gains = np.zeros((frequency.size, bands.mid_frequency.size))
    for b, (bins, gain) in enumerate(slices):
        gains[bins, b] = gain * bin_weight[bins]
    band_power = power_all @ gains  # (1 + n_rows, n_bands)
    expected_list: list[float] = []
    variance_list: list[float] = []
    for b, (bins, _) in enumerate(slices):
        lo, hi = bins.start, bins.stop
        gain = gains[lo:hi, b]
        row_energy = weights * band_power[1:, b]
        expected_list.append(band_power[0, b] + row_energy.sum())
        # variance of the quadratic form ||μ + R z||² (R rows: Re and Im of the bins),
        # on the rows that carry the band's random energy and the bins near the band
        rows = _carrying(row_energy, VARIANCE_ROWS_TAIL)
        near = np.flatnonzero(gain >= VARIANCE_GAIN * bin_weight[lo:hi])
        # the record's own resolution where the band is wide; every bin where it is a few
        # bins wide (the low bands), whose variance a coarser sampling gets wrong
        step = max(1, min(stride, near.size // 32))
        near = near[::step]
        g = np.sqrt(gain[near] * step)
        part = spectrum[np.ix_(1 + rows, lo + near)] * np.sqrt(weights[rows])[:, None] * g
        r = np.concatenate([part.real, part.imag], axis=1)  # (n_rows, 2 n_bins)
        mu = spectrum[0, lo + near] * g
        mu_r = np.concatenate([mu.real, mu.imag])
        small = r @ r.T if r.shape[0] < r.shape[1] else r.T @ r  # ||R R^T|| = ||R^T R||
        variance_list.append(2.0 * np.sum(small**2) + 4.0 * np.sum((r @ mu_r) ** 2))
    expected, variances = np.array(expected_list), np.array(variance_list)
    low, high_q = expected.copy(), expected.copy()
    spread = (variances > 0) & (expected > 0)
    shape = expected[spread] ** 2 / variances[spread]
    scale = variances[spread] / expected[spread]
    low[spread] = stats.gamma.ppf(QUANTILES[0], shape, scale=scale)
    high_q[spread] = stats.gamma.ppf(QUANTILES[-1], shape, scale=scale)
    return {
        "band_nominal_hz": bands.nominal_frequency,
        "mean": expected,
        "p05": low,
        "p95": high_q,
        "duration_s": duration,
    }
