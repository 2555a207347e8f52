"""Reception metrics: what a vibration standard measures from a receiver's motion.

Every function works on a :class:`roadvib.motion.GroundMotion` (the sampling rate is taken
from its time grid and the quantity -- displacement, velocity or acceleration -- is chosen by
name) or on a plain array with a ``sampling_rate`` [Hz]. Time is always the **last axis**, so
``(n_channels, n_time)`` arrays are processed in one vectorised call.

Contents (methods and references are stated in each docstring and in ``docs/reception.md``):

- peaks and averages: :func:`ppv`, :func:`peak_vector_sum`, :func:`rms`, :func:`running_rms`
  (ISO 2631-1:1997 eq. 3 exponential averaging, 1 s "slow"), :func:`mtvv`;
- spectra: :func:`amplitude_spectrum`, :func:`psd` (Welch), :func:`transfer_function` (H1
  estimator with coherence);
- 1/3-octave bands (IEC 61260-1 base-10 class-1 filters on the zero-padded record): the
  one band definition, :func:`third_octave_bands`, and its parts;
- frequency weightings (ISO 8041 / ISO 2631-1 Annex A / ISO 2631-2 / BS 6472-1):
  :func:`weighting_response`, :func:`apply_weighting`, :func:`vdv`, :func:`estimated_vdv`
  (defined in :mod:`roadvib.reception.weighting`, re-exported here);
- :func:`dominant_frequency` at the peak (DIN 4150-3 needs it to pick its limit).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import scipy.fft
import scipy.signal

from roadvib import _checks
from roadvib.interop import Exportable
from roadvib.reception.signals import Signal, as_signal, names_of
from roadvib.reception.weighting import (
    WEIGHTINGS,
    WeightingParameters,
    apply_weighting,
    estimated_vdv,
    event_estimated_vdv,
    vdv,
    weighting_response,
)

__all__ = [
    "BAND_COMPLETE_FRACTION",
    "BAND_LEAKAGE_GAIN",
    "BAND_PADDED_DURATION",
    "BAND_RATIO",
    "VELOCITY_REFERENCE_DB",
    "VELOCITY_REFERENCE_VDB",
    "WEIGHTINGS",
    "SpectrumEstimate",
    "ThirdOctaveBands",
    "TransferEstimate",
    "WeightingParameters",
    "amplitude_spectrum",
    "apply_weighting",
    "band_bin_weights",
    "band_filter_gain",
    "band_gain_slices",
    "band_padded_length",
    "dominant_frequency",
    "estimated_vdv",
    "event_estimated_vdv",
    "highest_complete_band",
    "mtvv",
    "peak_vector_sum",
    "ppv",
    "psd",
    "rms",
    "running_rms",
    "third_octave_bands",
    "transfer_function",
    "vdv",
    "velocity_level",
    "weighting_response",
]

#: IEC 61260-1 base-10 octave ratio G = 10^(3/10).
BAND_RATIO = 10.0 ** (3.0 / 10.0)
#: Reference velocity for velocity levels in dB (ISO 1683) [m/s].
VELOCITY_REFERENCE_DB = 1e-9
#: Reference velocity for VdB (FTA, 1 micro-inch/s) [m/s].
VELOCITY_REFERENCE_VDB = 2.54e-8

# Nominal 1/3-octave labels in one decade (IEC 61260-1 Annex E), for n mod 10 = 0 .. 9.
_NOMINAL_DECADE = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


# --------------------------------------------------------------------------------------------
# peaks and averages
# --------------------------------------------------------------------------------------------


def ppv(data: Signal, *, quantity: str = "velocity") -> npt.NDArray[np.float64]:
    """Peak particle velocity (peak of the absolute value) of each channel.

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Particle velocity [m/s] (or the ``quantity`` of a GroundMotion).
    quantity : {"velocity", "acceleration", "displacement"}
        Which field of a GroundMotion to use (default velocity).

    Returns
    -------
    ndarray, shape (...)
        max |x(t)| per channel [m/s].

    Examples
    --------
    >>> import numpy as np
    >>> from roadvib.reception import metrics
    >>> velocity = np.array([[0.0, -2e-3, 1e-3], [1e-3, 1e-3, 0.0]])  # [m/s], two channels
    >>> metrics.ppv(velocity).tolist()
    [0.002, 0.001]
    """
    x, _, _ = as_signal(data, None, quantity, need_rate=False)
    returned: npt.NDArray[np.float64] = np.max(np.abs(x), axis=-1)
    return returned


def peak_vector_sum(
    components: npt.ArrayLike, *, component_axis: int = 0
) -> npt.NDArray[np.float64]:
    """Peak of the vector sum of orthogonal components, max_t sqrt(Σ_i v_i(t)²).

    Parameters
    ----------
    components : array_like, shape (..., n_time)
        Stacked velocity components [m/s] (e.g. (3, n_channels, n_time) for x, y, z);
        time is the last axis.
    component_axis : int
        Axis that holds the components (default 0). Must not be the time axis.

    Returns
    -------
    ndarray
        Peak vector sum per channel [m/s] (the component axis removed).
    """
    x = np.asarray(_checks.finite("components", components, "m/s"), dtype=float)
    if x.ndim < 2:
        raise ValueError(
            f"components must have a component axis and a time axis, got shape {x.shape}"
        )
    axis = component_axis % x.ndim
    if axis == x.ndim - 1:
        raise ValueError("component_axis must not be the last (time) axis")
    magnitude = np.sqrt(np.sum(x**2, axis=axis))
    returned: npt.NDArray[np.float64] = np.max(magnitude, axis=-1)
    return returned


def rms(data: Signal, *, quantity: str = "velocity") -> npt.NDArray[np.float64]:
    """Root mean square over the whole record of each channel [unit of the input].

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Signal [m/s] (or [m/s²], [m] as ``quantity`` says for a GroundMotion).
    quantity : {"velocity", "acceleration", "displacement"}
        Which field of a GroundMotion to use (default velocity).
    """
    x, _, _ = as_signal(data, None, quantity, need_rate=False)
    returned: npt.NDArray[np.float64] = np.sqrt(np.mean(x**2, axis=-1))
    return returned


def running_rms(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    time_constant: float = 1.0,
    quantity: str = "velocity",
) -> npt.NDArray[np.float64]:
    """Exponentially averaged running RMS (ISO 2631-1:1997 eq. 3, "slow" for τ = 1 s).

    a(t0) = [ (1/τ) ∫_{-∞}^{t0} a²(t) exp((t - t0)/τ) dt ]^(1/2), the time constant used by
    ISO 2631-2:2003 and UNI 9614:2017 for buildings (τ = 1 s).

    Implemented as a one-pole IIR on the squared signal with :func:`scipy.signal.lfilter`:
    y[n] = α y[n-1] + (1 - α) x[n]², α = exp(-Δt/τ) (the exact response of the averager to
    a sample-and-hold input; unit gain at DC). The average starts from zero at the first
    sample, so the first few τ are a build-up, as in a sound level meter switched on.

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Signal (usually weighted acceleration [m/s²]).
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    time_constant : float
        Averaging time constant τ [s] (default 1 s, "slow").
    quantity : {"velocity", "acceleration", "displacement"}
        Which field of a GroundMotion to use (default velocity).

    Returns
    -------
    ndarray, shape (..., n_time)
        Running RMS [unit of the input].
    """
    x, rate, _ = as_signal(data, sampling_rate, quantity)
    tau = _checks.positive("time_constant", time_constant, "s")
    alpha = np.exp(-1.0 / (rate * tau))
    mean_square = scipy.signal.lfilter([1.0 - alpha], [1.0, -alpha], x**2, axis=-1)
    returned: npt.NDArray[np.float64] = np.sqrt(np.maximum(mean_square, 0.0))
    return returned


def mtvv(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    time_constant: float = 1.0,
    quantity: str = "velocity",
) -> npt.NDArray[np.float64]:
    """Maximum transient vibration value: the maximum over time of :func:`running_rms`.

    Parameters are those of :func:`running_rms`. Returns one value per channel [unit of
    the input].
    """
    returned: npt.NDArray[np.float64] = np.max(
        running_rms(data, sampling_rate, time_constant=time_constant, quantity=quantity),
        axis=-1,
    )
    return returned


def velocity_level(
    velocity: npt.ArrayLike, *, reference: float = VELOCITY_REFERENCE_DB
) -> npt.NDArray[np.float64]:
    """Velocity level 20 log10(v / v_ref) [dB].

    Parameters
    ----------
    velocity : array_like
        RMS velocity [m/s], > 0.
    reference : float
        Reference velocity [m/s]: 1e-9 m/s (ISO 1683, default) or
        :data:`VELOCITY_REFERENCE_VDB` = 2.54e-8 m/s for VdB (FTA).
    """
    v = _checks.positive_array("velocity", velocity, "m/s")
    ref = _checks.positive("reference", reference, "m/s")
    return 20.0 * np.log10(v / ref)


# --------------------------------------------------------------------------------------------
# spectra
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SpectrumEstimate(Exportable):
    """A one-sided spectrum; it unpacks as scipy's ``welch`` returns:
    ``f, P = psd(motion)``.

    Parameters
    ----------
    frequency : ndarray, shape (n_frequency,)
        Frequencies [Hz].
    value : ndarray, shape (..., n_frequency)
        Amplitude [unit] (:func:`amplitude_spectrum`) or power spectral density [unit²/Hz]
        (:func:`psd`).
    unit : str
        Unit of ``value``.
    names : tuple of str
        The receiver of each row (from a GroundMotion), or ``()``.
    """

    frequency: npt.NDArray[np.float64]
    value: npt.NDArray[np.float64]
    unit: str
    names: tuple[str, ...] = ()

    def __iter__(self) -> Iterator[npt.NDArray[Any]]:
        return iter((self.frequency, self.value))


def amplitude_spectrum(
    data: Signal, sampling_rate: float | None = None, *, quantity: str = "velocity"
) -> SpectrumEstimate:
    """One-sided amplitude spectrum of the whole record (rectangular window).

    A sine of amplitude A on a frequency bin gives A at that bin. The amplitudes are
    a_0 = |X_0|/N, a_k = 2|X_k|/N for 0 < k < N/2 and a_{N/2} = |X_{N/2}|/N (even N), with
    X = rfft(x), so Parseval reads mean(x²) = a_0² + Σ a_k²/2 + a_{N/2}².

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Signal [m/s] (or as ``quantity`` says).
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    quantity : {"velocity", "acceleration", "displacement"}
        Which field of a GroundMotion to use (default velocity).
    """
    x, rate, unit = as_signal(data, sampling_rate, quantity)
    n = x.shape[-1]
    spectrum = np.abs(scipy.fft.rfft(x, axis=-1)) / n
    spectrum[..., 1 : (n + 1) // 2] *= 2.0
    return SpectrumEstimate(scipy.fft.rfftfreq(n, 1.0 / rate), spectrum, unit, names_of(data))


def psd(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    segment_length: float | None = None,
    window: str = "hann",
    quantity: str = "velocity",
) -> SpectrumEstimate:
    """Power spectral density by Welch's method (:func:`scipy.signal.welch`).

    One-sided density, 50 % overlap, no detrending, so ∫ PSD df equals the mean square of the
    signal (exactly for ``window="boxcar"`` and one segment; on average otherwise).

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Signal [m/s] (or as ``quantity`` says).
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    segment_length : float, optional
        Welch segment duration [s]; default the whole record (one segment).
    window : str
        Window name for :func:`scipy.signal.get_window` (default "hann").
    quantity : {"velocity", "acceleration", "displacement"}
        Which field of a GroundMotion to use (default velocity).
    """
    x, rate, unit = as_signal(data, sampling_rate, quantity)
    nperseg = _segment_samples(segment_length, rate, x.shape[-1])
    frequency, density = scipy.signal.welch(
        x, fs=rate, window=window, nperseg=nperseg, detrend=False, scaling="density", axis=-1
    )
    return SpectrumEstimate(frequency, density, f"({unit})²/Hz", names_of(data))


def _segment_samples(segment_length: float | None, rate: float, n_time: int) -> int:
    if segment_length is None:
        return n_time
    duration = _checks.positive("segment_length", segment_length, "s")
    nperseg = round(duration * rate)
    if not 2 <= nperseg <= n_time:
        raise ValueError(
            f"segment_length must be between 2 samples and the record length "
            f"({n_time / rate:g} s), got {segment_length!r} s"
        )
    return nperseg


@dataclass(frozen=True, eq=False)
class TransferEstimate(Exportable):
    """An estimated frequency response function between a force and a response; it unpacks:
    ``f, H, coherence = transfer_function(...)``.

    Parameters
    ----------
    frequency : ndarray, shape (n_frequency,)
        Frequencies [Hz].
    frf : ndarray, complex, shape (..., n_frequency)
        H1 estimate S_fy / S_ff [unit of response / N].
    coherence : ndarray, shape (..., n_frequency)
        Ordinary coherence |S_fy|² / (S_ff S_yy), in [0, 1].
    """

    frequency: npt.NDArray[np.float64]
    frf: npt.NDArray[np.complex128]
    coherence: npt.NDArray[np.float64]

    def __iter__(self) -> Iterator[npt.NDArray[Any]]:
        return iter((self.frequency, self.frf, self.coherence))


def transfer_function(
    force: npt.ArrayLike,
    response: npt.ArrayLike,
    sampling_rate: float,
    *,
    segment_length: float,
    window: str = "hann",
) -> TransferEstimate:
    """H1 estimate of the FRF from a force to a response, with coherence.

    H1(f) = S_fy(f) / S_ff(f), where S_fy = E[F* Y] is the cross spectral density
    (:func:`scipy.signal.csd`) and S_ff the force auto spectrum (:func:`scipy.signal.welch`),
    both by Welch averaging with 50 % overlap. H1 is unbiased for noise on the response.
    The convention is e^{+iωt} (numpy's), as everywhere in roadvib.

    Parameters
    ----------
    force : array_like, shape (..., n_time)
        Input force [N].
    response : array_like, shape (..., n_time)
        Response (displacement [m], velocity [m/s] or acceleration [m/s²]); broadcast with
        ``force``.
    sampling_rate : float
        Sampling rate [Hz].
    segment_length : float
        Welch segment duration [s]; several segments are needed for a meaningful coherence.
    window : str
        Window name (default "hann").
    """
    rate = _checks.positive("sampling_rate", sampling_rate, "Hz")
    f = np.asarray(_checks.finite("force", force, "N"), dtype=float)
    y = np.asarray(_checks.finite("response", response), dtype=float)
    if f.ndim == 0 or y.ndim == 0 or f.shape[-1] != y.shape[-1]:
        raise ValueError(
            f"force and response must share the time axis length, got shapes {f.shape} and "
            f"{y.shape}"
        )
    nperseg = _segment_samples(segment_length, rate, f.shape[-1])
    options = {"fs": rate, "window": window, "nperseg": nperseg, "detrend": False, "axis": -1}
    frequency, s_ff = scipy.signal.welch(f, **options)
    _, s_yy = scipy.signal.welch(y, **options)
    _, s_fy = scipy.signal.csd(f, y, **options)
    with np.errstate(divide="ignore", invalid="ignore"):
        frf = s_fy / s_ff
        coherence = np.abs(s_fy) ** 2 / (s_ff * s_yy)
    return TransferEstimate(frequency, frf, np.clip(np.nan_to_num(coherence), 0.0, 1.0))


# --------------------------------------------------------------------------------------------
# 1/3-octave bands
# --------------------------------------------------------------------------------------------


def _band_numbers(low: float, high: float) -> npt.NDArray[np.int_]:
    low = _checks.positive("low", low, "Hz")
    high = _checks.positive("high", high, "Hz")
    n_low = int(np.round(10.0 * np.log10(low)))
    n_high = int(np.round(10.0 * np.log10(high)))
    if n_high < n_low:
        raise ValueError(f"high must be >= low [Hz], got low={low!r}, high={high!r}")
    return np.arange(n_low, n_high + 1)


def _nominal(numbers: npt.NDArray[np.int_]) -> npt.NDArray[np.float64]:
    decade, index = np.divmod(numbers, 10)
    returned: npt.NDArray[np.float64] = np.array([_NOMINAL_DECADE[i] for i in index]) * 10.0**decade
    return returned


def band_filter_gain(
    frequency: npt.ArrayLike, mid_frequency: npt.ArrayLike, *, order: int = 3
) -> npt.NDArray[np.float64]:
    """Power gain |H(f)|² of the 1/3-octave band filter centred on ``mid_frequency``.

    The magnitude of an analogue Butterworth band-pass of the given order (IEC 61260-1
    Annex: the reference design for class 1), evaluated in the frequency domain:

        |H(f)|² = 1 / (1 + [Q_r (f/f_m - f_m/f)]^(2·order)),  Q_r = 1 / (G^(1/6) - G^(-1/6)),

    which is -3 dB at the band edges f_m G^(±1/6), G = 10^(3/10).

    Parameters
    ----------
    frequency : array_like
        Frequencies [Hz], >= 0 (the gain at 0 Hz is 0).
    mid_frequency : array_like
        Exact mid-band frequencies [Hz], broadcast with ``frequency``.
    order : int
        Butterworth order (default 3).
    """
    f = np.asarray(_checks.finite("frequency", frequency, "Hz"), dtype=float)
    fm = _checks.positive_array("mid_frequency", mid_frequency, "Hz")
    qr = 1.0 / (BAND_RATIO ** (1 / 6) - BAND_RATIO ** (-1 / 6))
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        x = qr * (f / fm - fm / f)
        gain = 1.0 / (1.0 + x ** (2 * order))
    return np.where(f > 0, gain, 0.0)


@dataclass(frozen=True, eq=False)
class ThirdOctaveBands(Exportable):
    """RMS values in IEC 61260-1 base-10 1/3-octave bands (``to_dataframe()``: one row per
    receiver and band).

    Parameters
    ----------
    nominal_frequency : ndarray, shape (n_bands,)
        Nominal mid-band labels (1, 1.25, 1.6, 2, ...) [Hz].
    mid_frequency : ndarray, shape (n_bands,)
        Exact mid-band frequencies 10^(n/10) [Hz].
    rms : ndarray, shape (..., n_bands)
        RMS of the signal in each band over the record [unit].
    unit : str
        Unit of ``rms`` ("m/s" for velocity).
    names : tuple of str
        The receiver of each row (from a GroundMotion), or ``()``.
    """

    nominal_frequency: npt.NDArray[np.float64]
    mid_frequency: npt.NDArray[np.float64]
    rms: npt.NDArray[np.float64]
    unit: str
    names: tuple[str, ...] = ()

    @property
    def lower_edge(self) -> npt.NDArray[np.float64]:
        """Lower band edges f_m G^(-1/6) [Hz]."""
        returned: npt.NDArray[np.float64] = self.mid_frequency * BAND_RATIO ** (-1 / 6)
        return returned

    @property
    def upper_edge(self) -> npt.NDArray[np.float64]:
        """Upper band edges f_m G^(1/6) [Hz]."""
        returned: npt.NDArray[np.float64] = self.mid_frequency * BAND_RATIO ** (1 / 6)
        return returned

    def _require_velocity(self) -> None:
        if self.unit != "m/s":
            raise ValueError(f"velocity levels need band velocities in m/s, got {self.unit}")

    @property
    def level_db(self) -> npt.NDArray[np.float64]:
        """Band velocity level [dB re 1e-9 m/s] (ISO 1683); -inf for an empty band."""
        self._require_velocity()
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(self.rms / VELOCITY_REFERENCE_DB)

    @property
    def level_vdb(self) -> npt.NDArray[np.float64]:
        """Band velocity level [VdB re 1 µin/s = 2.54e-8 m/s] (FTA); -inf for an empty band."""
        self._require_velocity()
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(self.rms / VELOCITY_REFERENCE_VDB)


#: Zero padding of the band analysis [s]: the record is analysed as a transient that is
#: zero outside it, its spectrum sampled finely enough for the 1 Hz band (a resolution
#: below a quarter of its 0.23 Hz width); longer for a lower band (:func:`band_padded_length`).
BAND_PADDED_DURATION = 20.0
#: Fraction of a motion's ``frequency_max`` below which its propagated band is complete [-]:
#: the site superposition and the 3-D model's band limit roll off from 0.9 frequency_max to
#: 0 at it (``roadvib.ground.moving.band_rolloff``; a test holds the two equal).
BAND_COMPLETE_FRACTION = 0.9
#: Largest class-1 power gain [-] a reported band may have where the propagation starts to
#: roll off (-25 dB): what the model leaves out above there then moves the band by < 0.1 dB
#: even where the spectrum is 10 dB higher above it than in the band. A band whose -3 dB
#: edge merely lies below it is not enough: the bus example's 40 Hz band sits in the tyre
#: envelope's notch at 38 Hz and reads 0.5-0.6 dB low with frequency_max = 50 Hz (its
#: skirt misses the envelope's side lobe at 57 Hz), the 50 Hz band 5-6 dB.
BAND_LEAKAGE_GAIN = 10.0 ** (-2.5)


def highest_complete_band(frequency_max: float) -> float:
    """Nominal mid frequency [Hz] of the highest 1/3-octave band that a motion propagated
    up to ``frequency_max`` [Hz] holds in full: the highest whose class-1 gain at
    :data:`BAND_COMPLETE_FRACTION` × frequency_max is at most :data:`BAND_LEAKAGE_GAIN`
    (31.5 Hz for frequency_max = 50 Hz, 40 Hz for 64 Hz, 50 Hz for 80 Hz, 63 Hz for
    100 Hz). Bands above it depend on frequency_max, not only on the motion."""
    f_max = _checks.positive("frequency_max", frequency_max, "Hz")
    onset = BAND_COMPLETE_FRACTION * f_max
    # band numbers from one at the roll-off's onset down to the first that passes
    number = int(np.floor(10.0 * np.log10(onset)))
    while number > -30 and band_filter_gain(onset, 10.0 ** (number / 10.0)) > BAND_LEAKAGE_GAIN:
        number -= 1
    return float(_nominal(np.array([number]))[0])


def band_padded_length(n_time: int, sampling_rate: float, low: float = 1.0) -> int:
    """Samples of the zero-padded record of the band analysis [-]: the record itself or
    :data:`BAND_PADDED_DURATION` s, and at least 4 / (width of the ``low`` [Hz] band) s, so
    that its spectrum has >= 4 bins across the lowest band."""
    number = int(np.round(10.0 * np.log10(_checks.positive("low", low, "Hz"))))
    mid = 10.0 ** (number / 10.0)
    width = mid * (BAND_RATIO ** (1 / 6) - BAND_RATIO ** (-1 / 6))
    duration = max(BAND_PADDED_DURATION, 4.0 / width)
    return max(int(n_time), round(duration * sampling_rate))


def band_bin_weights(n_padded: int, n_time: int) -> npt.NDArray[np.float64]:
    """Weight of each rfft bin of a record of ``n_time`` samples zero-padded to
    ``n_padded`` [-]: Σ_k w_k |X_k|² is the record's mean square over its own duration
    (one-sided: the bins but 0 and Nyquist count twice; Parseval, rescaled by
    n_padded / n_time)."""
    n_bins = n_padded // 2 + 1
    weight = np.full(n_bins, 2.0 / n_padded**2)
    weight[0] = 1.0 / n_padded**2
    if n_padded % 2 == 0:
        weight[-1] = 1.0 / n_padded**2
    returned: npt.NDArray[np.float64] = weight * (n_padded / n_time)
    return returned


def band_gain_slices(
    frequency: npt.ArrayLike, mid_frequency: npt.ArrayLike
) -> list[tuple[slice, npt.NDArray[np.float64]]]:
    """Per band, (bins, gains): the rfft bins within a factor 10 of its mid frequency
    [Hz] (a slice of ``frequency``) and its class-1 power gain there
    (:func:`band_filter_gain`). Outside them the gain is below 1e-10 (-98 dB): the energy
    left out is negligible."""
    f = np.asarray(frequency, dtype=float)
    out = []
    for fm in np.atleast_1d(mid_frequency):
        lo, hi = np.searchsorted(f, [fm / 10.0, fm * 10.0])
        out.append((slice(int(lo), int(hi)), band_filter_gain(f[lo:hi], fm)))
    return out


def third_octave_bands(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    low: float = 1.0,
    high: float | None = None,
    frequency_max: float | None = None,
    quantity: str = "velocity",
) -> ThirdOctaveBands:
    """RMS in each 1/3-octave band (IEC 61260-1, base 10) from ``low`` to ``high``.

    The one definition of a band level in roadvib (``results.json``'s band levels through
    :func:`roadvib.reception.assessment.band_levels`, and the spectral path's expected
    band energies through :mod:`roadvib.stochastic.statistics`, use it): the energy of the
    record -- taken as zero outside it, as a pass-by that has died out at both ends is --
    through each band's IEC 61260-1 class-1 reference filter (the magnitude of an analogue
    order-3 Butterworth band-pass, :func:`band_filter_gain`), divided by the record's
    duration T:

        rms_b² = (1/T) ∫ |X(f)|² |H_b(f)|² df (both signs of f),

    evaluated as Σ_k w_k |X_k|² |H_b(f_k)|² on the rfft of the record zero-padded to
    :func:`band_padded_length` (>= 20 s and >= 4 bins across the lowest band;
    :func:`band_bin_weights`). It is what a bank of analogue class-1 filters reads,
    integrated over the whole event, without start-up transients or warping. A record of
    20 s or more is not padded: a sine on one of its bins reads A/√2 in its band and is
    attenuated by ≈ 18 dB in the neighbours.

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Signal, usually velocity [m/s].
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    low, high : float
        Lowest and highest nominal mid-band frequencies [Hz]. ``high`` defaults to
        100 Hz, or to the highest band the motion holds in full
        (:func:`highest_complete_band`) where that is lower. The highest band's upper edge
        must lie below the Nyquist frequency.
    frequency_max : float, optional
        The highest frequency the motion was propagated to [Hz] (a scenario's
        ``analysis.frequency_max``); default a GroundMotion's
        ``metadata["frequency_max"]`` (a site's response carries it), else unknown.
        Bands above :func:`highest_complete_band` are refused: they read the propagation's
        roll-off and filter leakage, not the motion (the 50 Hz band of a motion propagated
        to 50 Hz reads 5-6 dB low, a 63 Hz band ~30 dB).
    quantity : {"velocity", "acceleration", "displacement"}
        Which field of a GroundMotion to use (default velocity).

    Raises
    ------
    ValueError
        For a ``high`` above the highest complete band of a known ``frequency_max``, or
        above the Nyquist frequency.
    """
    if frequency_max is None:
        frequency_max = getattr(data, "metadata", {}).get("frequency_max")
    x, rate, unit = as_signal(data, sampling_rate, quantity)
    complete = None if frequency_max is None else highest_complete_band(frequency_max)
    if high is None:
        high = 100.0 if complete is None else min(100.0, complete)
    elif complete is not None and high > complete and _band_numbers(complete, high).size > 1:
        raise ValueError(
            f"high = {high:g} Hz: a motion propagated up to frequency_max = "
            f"{frequency_max:g} Hz holds its 1/3-octave bands in full up to {complete:g} Hz "
            f"(the bands above leak what lies past {BAND_COMPLETE_FRACTION:g} frequency_max, "
            "where the propagation rolls off); use high <= that, or propagate to a higher "
            "frequency_max"
        )
    numbers = _band_numbers(low, high)
    mid = 10.0 ** (numbers / 10.0)
    nyquist = rate / 2.0
    if mid[-1] * BAND_RATIO ** (1 / 6) >= nyquist:
        raise ValueError(
            f"high must have its band's upper edge below the Nyquist frequency "
            f"{nyquist:g} Hz, got high={high!r} Hz (edge {mid[-1] * BAND_RATIO ** (1 / 6):g} Hz)"
        )
    n = x.shape[-1]
    n_padded = band_padded_length(n, rate, low)
    spectrum = scipy.fft.rfft(x, n=n_padded, axis=-1)
    power = (spectrum.real**2 + spectrum.imag**2) * band_bin_weights(n_padded, n)
    frequency = scipy.fft.rfftfreq(n_padded, 1.0 / rate)
    band_ms = np.empty((*x.shape[:-1], mid.size))
    # a loop over bands; each band is one vectorised dot over its bins
    for index, (bins, gain) in enumerate(band_gain_slices(frequency, mid)):
        band_ms[..., index] = power[..., bins] @ gain
    return ThirdOctaveBands(_nominal(numbers), mid, np.sqrt(band_ms), unit, names_of(data))


# --------------------------------------------------------------------------------------------
# dominant frequency
# --------------------------------------------------------------------------------------------


def dominant_frequency(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    method: str = "zero_crossing",
    quantity: str = "velocity",
) -> npt.NDArray[np.float64]:
    """Frequency of the motion at its peak, per channel [Hz] (DIN 4150-3 picks its limit by it).

    Methods
    -------
    ``"zero_crossing"`` (default, DIN 4150-3 practice): the half-cycle that contains the
    absolute peak is bounded by the zero crossings before and after it (located by linear
    interpolation between samples); f = 1 / (2 · half-cycle duration).

    ``"spectral"``: the frequency of the largest amplitude-spectrum bin above 0 Hz (whole
    record, rectangular window; resolution 1/T).

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Velocity [m/s] (or as ``quantity`` says).
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    method : {"zero_crossing", "spectral"}
    quantity : str
        Which field of a GroundMotion to use (default velocity).

    Raises
    ------
    ValueError
        If the peak half-cycle is not bounded by zero crossings within the record.
    """
    x, rate, _ = as_signal(data, sampling_rate, quantity)
    if method == "spectral":
        spectrum = amplitude_spectrum(x, rate)
        index = 1 + np.argmax(spectrum.value[..., 1:], axis=-1)
        returned: npt.NDArray[np.float64] = spectrum.frequency[index]
        return returned
    if method != "zero_crossing":
        raise ValueError(f"method must be 'zero_crossing' or 'spectral', got {method!r}")
    shape = x.shape[:-1]
    flat = x.reshape(-1, x.shape[-1])
    result = np.empty(flat.shape[0])
    for channel, trace in enumerate(flat):  # a loop over channels; each is vectorised
        result[channel] = _zero_crossing_frequency(trace, rate, channel)
    return result.reshape(shape)


def _zero_crossing_frequency(trace: npt.NDArray[np.float64], rate: float, channel: int) -> float:
    peak = int(np.argmax(np.abs(trace)))
    sign = np.sign(trace[peak])
    if sign == 0:
        raise ValueError(f"channel {channel} is identically zero: no dominant frequency")
    same = sign * trace > 0
    before = np.flatnonzero(~same[:peak])
    after = np.flatnonzero(~same[peak:])
    if before.size == 0 or after.size == 0:
        raise ValueError(
            f"channel {channel}: the peak half-cycle at t = {peak / rate:g} s is not bounded "
            "by zero crossings inside the record; use method='spectral'"
        )
    i0 = before[-1]  # last sample at or across zero before the peak
    i1 = peak + after[0]  # first sample at or across zero after the peak
    t0 = (i0 + trace[i0] / (trace[i0] - trace[i0 + 1])) / rate
    t1 = (i1 - 1 + trace[i1 - 1] / (trace[i1 - 1] - trace[i1])) / rate
    returned: float = 1.0 / (2.0 * (t1 - t0))
    return returned
