"""The Gaussian force pulse behind the FE models' ``green_zz``, and its deconvolution.

Both FE models get the point-load Green's function from one impulse response: a smooth
Gaussian force pulse p(t) = exp(-(t - 5σ)²/2σ²), σ chosen so that |P(f_max)| =
:data:`PULSE_LEVEL_AT_FMAX` |P(0)|, the surface vertical displacement recorded, Fourier
transformed exactly at the requested frequencies (e^{+iωt}) and divided by the pulse's
analytic transform (``docs/fem.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PULSE_LEVEL_AT_FMAX",
    "GaussianPulseSource",
    "ImpulseResponse",
    "deconvolved_spectra",
    "gaussian_pulse",
    "gaussian_pulse_spectrum",
    "pulse_width",
]

#: relative level of the Gaussian force pulse's spectrum at frequency_max (Green's functions)
PULSE_LEVEL_AT_FMAX = 1e-1


@dataclass(frozen=True)
class ImpulseResponse:
    """Surface vertical displacement caused by the force pulse on the axis.

    Attributes
    ----------
    time : ndarray, shape (nt,)
        Sample times [s].
    force : ndarray, shape (nt,)
        Vertical force on the axis, positive down [N].
    distance : ndarray, shape (nd,)
        Surface distances from the axis [m].
    displacement : ndarray, shape (nt, nd)
        Vertical displacement, positive down (along the force) [m].
    """

    time: NDArray[np.float64]
    force: NDArray[np.float64]
    distance: NDArray[np.float64]
    displacement: NDArray[np.float64]


class GaussianPulseSource:
    """The force pulse of an FE model's ``green_zz``, one definition for both models.

    A mixin for a propagator with a ``frequency_max`` [Hz]: the pulse's width, its time
    history and its spectrum.
    """

    frequency_max: float

    @property
    def pulse_width(self) -> float:
        """Standard deviation σ [s] of the Gaussian force pulse of ``green_zz``."""
        return pulse_width(self.frequency_max)

    def pulse(self, t: ArrayLike) -> NDArray[np.float64]:
        """Force pulse [N] at times ``t`` [s]: unit-peak Gaussian centred at 5σ."""
        return gaussian_pulse(t, self.pulse_width)

    def pulse_spectrum(self, frequency: ArrayLike) -> NDArray[np.complex128]:
        """Fourier transform of :meth:`pulse` [N s] at ``frequency`` [Hz] (e^{+iωt})."""
        return gaussian_pulse_spectrum(frequency, self.pulse_width)


def pulse_width(frequency_max: float) -> float:
    """Standard deviation σ [s] of the Gaussian force pulse whose spectrum has fallen to
    ``PULSE_LEVEL_AT_FMAX`` of its peak at ``frequency_max`` [Hz]."""
    return math.sqrt(2.0 * math.log(1.0 / PULSE_LEVEL_AT_FMAX)) / (2.0 * math.pi * frequency_max)


def gaussian_pulse(t: ArrayLike, sigma: float) -> NDArray[np.float64]:
    """Force pulse [N] at times ``t`` [s]: unit-peak Gaussian of width σ centred at 5σ."""
    p: NDArray[np.float64] = np.exp(-0.5 * ((np.asarray(t) - 5.0 * sigma) / sigma) ** 2)
    return p


def gaussian_pulse_spectrum(frequency: ArrayLike, sigma: float) -> NDArray[np.complex128]:
    """Fourier transform of :func:`gaussian_pulse` [N s] (e^{+iωt} convention)."""
    w = 2 * np.pi * np.asarray(frequency, dtype=float)
    s: NDArray[np.complex128] = (
        sigma * math.sqrt(2 * math.pi) * np.exp(-0.5 * (w * sigma) ** 2 - 1j * w * 5.0 * sigma)
    )
    return s


def deconvolved_spectra(
    cache: dict[float, NDArray[np.complex128]],
    frequencies: NDArray[np.float64] | Sequence[float],
    time: NDArray[np.float64],
    records: NDArray[np.float64],
    pulse_spectrum: Callable[[NDArray[np.float64]], NDArray[np.complex128]],
) -> NDArray[np.complex128]:
    """Transfer functions from recorded pulse responses, cached per frequency.

    ``G(f) = [Σ_n u(t_n) e^{-i2πf t_n} Δt] / P(f)``: the Fourier transform of each recorded
    response (convention e^{+iωt}), evaluated exactly at the requested frequencies rather
    than on an FFT grid, divided by the applied pulse's spectrum.

    Parameters
    ----------
    cache : dict
        Frequency [Hz] -> spectrum over the records; filled with the missing frequencies.
    frequencies : sequence of float
        Frequencies [Hz].
    time : ndarray, shape (n_time,)
        Uniform record times [s].
    records : ndarray, shape (n_time, n_records)
        Response per unit pulse amplitude [m/N].
    pulse_spectrum : callable
        Fourier transform of the applied force pulse [N s] at given frequencies [Hz].

    Returns
    -------
    ndarray, complex, shape (n_records, n_frequencies)
    """
    missing = [f for f in frequencies if f not in cache]
    if missing:
        dt = time[1] - time[0]
        f = np.asarray(missing)
        kernel = np.exp(-2j * np.pi * f[:, None] * time[None, :]) * dt
        spectra = (kernel @ records) / pulse_spectrum(f)[:, None]
        for k, fk in enumerate(missing):
            cache[fk] = spectra[k]
    return np.stack([cache[f] for f in frequencies], axis=1)
