"""Frequency weightings of ISO 8041 / ISO 2631-1 Annex A / ISO 2631-2 / BS 6472-1 and the
vibration dose value (VDV) built on them.

Every function takes a :class:`roadvib.motion.GroundMotion` or a plain array with a
``sampling_rate`` [Hz], time on the last axis (see :mod:`roadvib.reception.metrics`, which
re-exports these names). Methods and references: each docstring and ``docs/reception.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.signal

from roadvib import _checks
from roadvib.reception.signals import Signal, as_signal

__all__ = [
    "EVENT_WINDOW",
    "EVENT_WITHIN_DB",
    "WEIGHTINGS",
    "WeightingParameters",
    "apply_weighting",
    "estimated_vdv",
    "event_estimated_vdv",
    "vdv",
    "weighting_response",
]


@dataclass(frozen=True)
class WeightingParameters:
    """Parameters of an ISO 8041 / ISO 2631-1 Annex A frequency weighting.

    H(s) = K · Hh(s) · Hl(s) · Ht(s) · Hs(s), s = i 2π f, with

    - band limiting, 2nd-order Butterworth (Q = 1/√2):
      Hh = s² / (s² + ω1 s/Q + ω1²), Hl = ω2² / (s² + ω2 s/Q + ω2²);
    - acceleration-velocity transition: Ht = (1 + s/ω3) / (1 + s/(Q4 ω4) + s²/ω4²);
    - upward step (optional): Hs = (ω5/ω6)² (1 + s/(Q5 ω5) + s²/ω5²) / (1 + s/(Q6 ω6) + s²/ω6²),
      which rises from (f5/f6)² at low frequency to 1 at high frequency.

    Parameters
    ----------
    name : str
        Weighting name ("Wm", ...).
    f1, f2 : float
        High-pass and low-pass corner frequencies [Hz].
    f3, f4 : float
        Transition frequencies [Hz].
    q4 : float
        Transition quality factor [-].
    f5, f6 : float or None
        Upward-step frequencies [Hz] (None: no step).
    q5, q6 : float or None
        Upward-step quality factors [-].
    gain : float
        Overall gain K [-].
    source : str
        Citation.
    """

    name: str
    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float | None = None
    q5: float | None = None
    f6: float | None = None
    q6: float | None = None
    gain: float = 1.0
    source: str = ""


#: Weightings by name. Parameters of ISO 8041 / ISO 2631-1:1997 Table A.2 / ISO 2631-2:2003;
#: cross-checked against a vendor's reproduction of the ISO 8041 table and against tabulated
#: magnitudes (tests/validation/test_weightings.py, docs/reception.md).
WEIGHTINGS: dict[str, WeightingParameters] = {
    "Wk": WeightingParameters(
        name="Wk", f1=0.4, f2=100.0, f3=12.5, f4=12.5, q4=0.63,
        f5=2.37, q5=0.91, f6=3.35, q6=0.91, gain=1.0,
        source="ISO 2631-1:1997 Table A.2 / ISO 8041 (vertical, whole body)",
    ),
    "Wd": WeightingParameters(
        name="Wd", f1=0.4, f2=100.0, f3=2.0, f4=2.0, q4=0.63,
        source="ISO 2631-1:1997 Table A.2 / BS 6472-1:2008 (horizontal, whole body)",
    ),
    "Wm": WeightingParameters(
        name="Wm", f1=0.7943, f2=100.0, f3=5.684, f4=5.684, q4=0.5,
        source="ISO 2631-2:2003 / ISO 8041 (buildings, any direction)",
    ),
    "Wb": WeightingParameters(
        name="Wb", f1=0.4, f2=100.0, f3=16.0, f4=16.0, q4=0.55,
        f5=2.5, q5=0.9, f6=4.0, q6=0.95, gain=1.024,
        source="BS 6841:1987 / BS 6472-1:2008 / ISO 8041 (vertical, buildings)",
    ),
}  # fmt: skip


def _weighting(weighting: str | WeightingParameters) -> WeightingParameters:
    if isinstance(weighting, WeightingParameters):
        return weighting
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be one of {sorted(WEIGHTINGS)}, got {weighting!r}")
    return WEIGHTINGS[weighting]


def weighting_response(
    weighting: str | WeightingParameters, frequency: npt.ArrayLike
) -> npt.NDArray[np.complex128]:
    """Complex frequency response H(i 2π f) of a frequency weighting.

    Parameters
    ----------
    weighting : str or WeightingParameters
        "Wb", "Wd", "Wk", "Wm" or custom parameters.
    frequency : array_like
        Frequencies [Hz] (>= 0).

    Returns
    -------
    ndarray, complex
        H at each frequency [-] (applied to acceleration [m/s²] it gives weighted
        acceleration [m/s²]); convention e^{+iωt}.
    """
    p = _weighting(weighting)
    f = np.asarray(_checks.finite("frequency", frequency, "Hz"), dtype=float)
    s = 2j * np.pi * f
    w1, w2, w3, w4 = (2 * np.pi * p.f1, 2 * np.pi * p.f2, 2 * np.pi * p.f3, 2 * np.pi * p.f4)
    q = 1.0 / np.sqrt(2.0)
    h = s**2 / (s**2 + w1 * s / q + w1**2)
    h = h * w2**2 / (s**2 + w2 * s / q + w2**2)
    h = h * (1.0 + s / w3) / (1.0 + s / (p.q4 * w4) + (s / w4) ** 2)
    if p.f5 is not None:
        if p.f6 is None or p.q5 is None or p.q6 is None:
            raise ValueError(
                f"weighting {p.name!r}: f5 [Hz], q5 [-], f6 [Hz] and q6 [-] (the upward step) "
                f"go together, got f5={p.f5!r}, q5={p.q5!r}, f6={p.f6!r}, q6={p.q6!r}"
            )
        w5, w6 = 2 * np.pi * p.f5, 2 * np.pi * p.f6
        h = h * (w5 / w6) ** 2 * (1.0 + s / (p.q5 * w5) + (s / w5) ** 2)
        h = h / (1.0 + s / (p.q6 * w6) + (s / w6) ** 2)
    response: npt.NDArray[np.complex128] = p.gain * h
    return response


def apply_weighting(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    weighting: str | WeightingParameters = "Wm",
    quantity: str = "acceleration",
) -> npt.NDArray[np.float64]:
    """Frequency-weighted time signal.

    Method: FFT-domain multiplication by the exact analogue response
    :func:`weighting_response` on the DFT grid, after zero-padding the record by ten decay
    times of the slowest pole (so the circular convolution does not wrap the filter's tail
    onto the start). The magnitude and phase are exact at every bin up to Nyquist: there is
    no bilinear frequency warping (a bilinear IIR maps f to (fs/π) tan(π f/fs), which moves
    the 100 Hz corner by 3 % at 1 kHz and much more near Nyquist). The result is the
    response of the analogue weighting filter, starting at rest before the first sample,
    band-limited to Nyquist: because H(fs/2) is not zero, an abrupt event (an impulse, the
    record's end) gets a small precursor decaying as 1/n samples (for Wb at 1 kHz, 2e-3 of
    the peak one sample before it, 5e-5 a hundred samples before).

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Acceleration [m/s²] (or the ``quantity`` of a GroundMotion).
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    weighting : str or WeightingParameters
        "Wm" (default, ISO 2631-2 buildings), "Wb", "Wd", "Wk", or custom parameters.
    quantity : {"acceleration", "velocity", "displacement"}
        Which field of a GroundMotion to use (default acceleration).

    Returns
    -------
    ndarray, shape (..., n_time)
        Weighted signal [unit of the input].
    """
    p = _weighting(weighting)
    x, rate, _ = as_signal(data, sampling_rate, quantity)
    n = x.shape[-1]
    slowest = min(p.f1, p.f3, p.f4, *(f for f in (p.f5, p.f6) if f is not None))
    pad = int(np.ceil(10.0 * rate / (2 * np.pi * slowest * 0.5)))
    n_fft = scipy.fft.next_fast_len(n + pad, real=True)
    spectrum = scipy.fft.rfft(x, n=n_fft, axis=-1)
    spectrum *= weighting_response(p, scipy.fft.rfftfreq(n_fft, 1.0 / rate))
    weighted: npt.NDArray[np.float64] = scipy.fft.irfft(spectrum, n=n_fft, axis=-1)[..., :n]
    return weighted


def vdv(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    weighting: str | WeightingParameters | None = None,
    quantity: str = "acceleration",
) -> npt.NDArray[np.float64]:
    """Vibration dose value VDV = (∫ a_w(t)⁴ dt)^(1/4) [m/s^1.75] (BS 6472-1, ISO 2631-1).

    The integral is the rectangle rule Σ a⁴ Δt over the record.

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Acceleration [m/s²]; already weighted unless ``weighting`` is given.
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    weighting : str, WeightingParameters or None
        Weighting to apply first (e.g. "Wb" for BS 6472-1 vertical); None: use as given.
    quantity : str
        Which field of a GroundMotion to use (default acceleration).
    """
    x, rate, _ = _weighted(data, sampling_rate, weighting, quantity)
    dose: npt.NDArray[np.float64] = (np.sum(x**4, axis=-1) / rate) ** 0.25
    return dose


def estimated_vdv(
    data: Signal,
    sampling_rate: float | None = None,
    *,
    weighting: str | WeightingParameters | None = None,
    quantity: str = "acceleration",
) -> npt.NDArray[np.float64]:
    """Estimated VDV, eVDV = 1.4 · a_rms · T^(1/4) [m/s^1.75] (BS 6472-1), T the record [s].

    Parameters are those of :func:`vdv`. The estimate suits steady signals of low crest
    factor (BS 6472-1 states the condition); for shocks and transients use :func:`vdv`.
    """
    x, rate, _ = _weighted(data, sampling_rate, weighting, quantity)
    duration = x.shape[-1] / rate
    estimate: npt.NDArray[np.float64] = 1.4 * np.sqrt(np.mean(x**2, axis=-1)) * duration**0.25
    return estimate


#: An event lasts while its running mean square is within this of its maximum [dB] ...
EVENT_WITHIN_DB = 10.0
#: ... over this window [s]: short ("fast", 0.125 s) so that it finds the edges of a
#: passage of a second or two (each edge moves out by 0.9 of the window: a 1 s window
#: lengthened a 1 s event by 1.8 s and lowered its eVDV by 23 %; this one by 5 %).
EVENT_WINDOW = 0.125


def event_estimated_vdv(
    power: npt.ArrayLike, sampling_rate: float, within_db: float = EVENT_WITHIN_DB
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """eVDV = 1.4 · a_rms · t^(1/4) of one event, over the event's own duration t.

    BS 6472-1 takes a_rms over "the duration of the event"; roadvib's reading: the time
    from the first to the last instant at which the running mean square of the weighted
    acceleration over :data:`EVENT_WINDOW` (0.125 s) is within ``within_db`` of its
    maximum, a_rms² = ∫ a² dt / t over it. So the estimate does not depend on how much
    quiet the record holds around the event; each edge moves out by 0.9 of the window.

    Parameters
    ----------
    power : ndarray, shape (..., n_time)
        The weighted acceleration's square a_w(t)² [m²/s⁴] (or its expectation for a
        random passage).
    sampling_rate : float
        [Hz].
    within_db : float
        [dB] below the maximum running mean square.

    Returns
    -------
    (ndarray, ndarray)
        eVDV [m/s^1.75] and the event's duration t [s], shape (...).
    """
    power = np.atleast_2d(np.asarray(power, dtype=float))
    n = int(power.shape[-1])
    window = max(1, min(n, round(EVENT_WINDOW * sampling_rate)))
    cumulative = np.concatenate(
        [np.zeros((*power.shape[:-1], 1)), np.cumsum(power, axis=-1)], axis=-1
    )
    running = (cumulative[..., window:] - cumulative[..., :-window]) / window
    threshold = running.max(axis=-1, keepdims=True) * 10.0 ** (-within_db / 10.0)
    inside = running >= threshold
    first = np.argmax(inside, axis=-1)
    last = running.shape[-1] - 1 - np.argmax(inside[..., ::-1], axis=-1)
    # the windows from first to last cover samples first .. last + window - 1
    start, stop = first, last + window
    index = np.arange(n)
    mask = (index >= start[..., None]) & (index < stop[..., None])
    duration = (stop - start) / sampling_rate
    mean_square = np.sum(power * mask, axis=-1) / sampling_rate / duration
    return 1.4 * np.sqrt(mean_square) * duration**0.25, duration


def _weighted(
    data: Signal,
    sampling_rate: float | None,
    weighting: str | WeightingParameters | None,
    quantity: str,
) -> tuple[npt.NDArray[np.float64], float, str]:
    x, rate, unit = as_signal(data, sampling_rate, quantity)
    if weighting is not None:
        x = apply_weighting(x, rate, weighting=weighting, quantity=quantity)
    return x, rate, unit
