"""Stationary traffic: a Poisson stream of passages and its long-term vibration.

Vehicles of class c pass at the times of a Poisson process of rate λ_c [1/s], independently
of one another and of the road's roughness under each. The receiver's velocity is then a
sum of independent pulses (shot noise), and Campbell's theorem gives its mean and PSD from
one passage's expectations:

    S(f) = Σ_c λ_c E|V_c(f)|²     (two-sided PSD [m²/s² per Hz], ∫ S df = E v²),

so the long-term mean square in any band is Σ_c λ_c times the expected band energy of one
passage [m²/s] (:attr:`PassageStatistics.bands` or ``band_energy_m2_s`` of a deterministic
run), independent of the record lengths. The same shot noise gives the vibration dose
value of a period T from the cumulants κ_m = Σ_c λ_c E ∫ a_c^m dt of the weighted
acceleration (zero mean, so E a⁴ = κ_4 + 3 κ_2²):

    E VDV_T⁴ = T Σ_c λ_c E VDV_c⁴ + 3 T (Σ_c λ_c E_c)²,   E_c = E ∫ a_w,c² dt,

the passages alone (BS 6472-1's sum of fourth powers) plus the passages that overlap
(:func:`roadvib.reception.exposure.period_vdv`). With random pulses (a rough road) the
cumulants take the pulses' expectations, so the expected E_c is exact for passages that
are independent draws, as they are taken everywhere here.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from roadvib import _checks
from roadvib.interop import Exportable
from roadvib.reception import metrics
from roadvib.reception.exposure import overlap_of, period_vdv

__all__ = ["Flow", "TrafficExposure", "poisson_train", "traffic_exposure"]


@dataclass(frozen=True)
class Flow:
    """One class of the traffic: its passages' numbers and how often it passes.

    Parameters
    ----------
    label : str
        What passes (vehicle · speed).
    per_hour : float
        Mean number of passages per hour [1/h], >= 0.
    band_energy : ndarray, shape (n_receivers, n_bands)
        Expected band energy of one passage [m²/s] at each receiver.
    vdv_fourth : ndarray, shape (n_receivers,)
        Expected VDV⁴ of one passage [m⁴/s⁷] (Wb-weighted acceleration, BS 6472-1).
    weighted_energy : ndarray, shape (n_receivers,)
        Expected ∫ a_w² dt of one passage, the same weighting [m²/s³]
        (``wb_energy_m2_s3``): the overlap of the passages in the period's VDV.
    """

    label: str
    per_hour: float
    band_energy: np.ndarray
    vdv_fourth: np.ndarray
    weighted_energy: np.ndarray

    def __post_init__(self) -> None:
        _checks.non_negative("per_hour", self.per_hour, "1/h")

    @property
    def rate(self) -> float:
        """Passages per second λ [1/s]."""
        return self.per_hour / 3600.0


@dataclass(frozen=True)
class TrafficExposure(Exportable):
    """The long-term vibration of a stationary flow at each receiver (``to_dataframe(table)``:
    ``"bands"`` or ``"receivers"``, ``to_xarray()``, ``save``/``load``, ``plot()``).

    Attributes
    ----------
    band_nominal_hz : ndarray, shape (n_bands,)
    band_velocity_m_s : ndarray, shape (n_receivers, n_bands)
        Long-term RMS velocity in each 1/3-octave band [m/s] (Campbell).
    band_level_db : ndarray, shape (n_receivers, n_bands)
        Its level [dB re 1e-9 m/s]; NaN where no passage puts energy in the band.
    rms_velocity_m_s : ndarray, shape (n_receivers,)
        Long-term RMS velocity over the bands [m/s].
    period_s : float
        The period of the VDV [s].
    passages : float
        Expected number of passages in the period [-].
    vdv_m_s175 : ndarray, shape (n_receivers,)
        (E VDV_T⁴)^(1/4) over the period [m/s^1.75], overlapping passages included.
    vdv_separate_m_s175 : ndarray, shape (n_receivers,)
        The same for passages that never overlap, (T Σ_c λ_c E VDV_c⁴)^(1/4) [m/s^1.75].
    overlap : ndarray, shape (n_receivers,)
        (Σ_c λ_c E_c)² / Σ_c λ_c E VDV_c⁴ [-], the rate times a pass's effective duration
        (:func:`roadvib.reception.exposure.overlap_of`): VDV_T⁴ = (1 + 3 overlap) × the
        separate passages'.
    """

    band_nominal_hz: np.ndarray
    band_velocity_m_s: np.ndarray
    band_level_db: np.ndarray
    rms_velocity_m_s: np.ndarray
    period_s: float
    passages: float
    vdv_m_s175: np.ndarray
    vdv_separate_m_s175: np.ndarray
    overlap: np.ndarray


def traffic_exposure(
    flows: Iterable[Flow], band_nominal_hz: ArrayLike, period_s: float
) -> TrafficExposure:
    """The long-term band levels, RMS and period VDV of the ``flows`` (module docstring).

    Parameters
    ----------
    flows : sequence of Flow
        Every class of the traffic (at least one), on the same receivers and bands.
    band_nominal_hz : array_like, shape (n_bands,)
        The bands' nominal mid frequencies [Hz].
    period_s : float
        The assessment period [s] (BS 6472-1: day 16 h, night 8 h).
    """
    flows = list(flows)
    if not flows:
        raise ValueError("give at least one traffic flow")
    period_s = _checks.positive("period_s", period_s, "s")
    mean_square = sum(
        (f.rate * np.asarray(f.band_energy, dtype=float) for f in flows), np.zeros(())
    )
    counts = np.array([f.rate * period_s for f in flows])
    vdv = np.array([np.asarray(f.vdv_fourth, dtype=float) ** 0.25 for f in flows])
    energy = np.array([np.asarray(f.weighted_energy, dtype=float) for f in flows])
    band = np.sqrt(mean_square)
    # a band no passage reaches (or a period without passages) has no level: NaN
    level = np.full(band.shape, np.nan)
    level[band > 0] = metrics.velocity_level(band[band > 0])
    return TrafficExposure(
        band_nominal_hz=np.asarray(band_nominal_hz, dtype=float),
        band_velocity_m_s=band,
        band_level_db=level,
        rms_velocity_m_s=np.sqrt(mean_square.sum(axis=-1)),
        period_s=period_s,
        passages=sum(f.rate for f in flows) * period_s,
        vdv_m_s175=period_vdv(vdv, counts, energy, period_s),
        vdv_separate_m_s175=period_vdv(vdv, counts),
        overlap=overlap_of(vdv, counts, energy, period_s),
    )


def poisson_train(
    pulses: ArrayLike,
    rate: float,
    duration: float,
    sampling_rate: float,
    seed: int | np.random.Generator | None,
) -> np.ndarray:
    """A record of passages at Poisson times: each a pulse drawn from ``pulses``.

    The synthesis that Campbell's theorem predicts (tested against it): arrival times
    uniform on the record, their number Poisson with mean ``rate × duration``, each adding
    a random one of ``pulses`` (independent passages).

    Parameters
    ----------
    pulses : ndarray, shape (n_pulses, n_time)
        Passages sampled at ``sampling_rate`` [unit].
    rate : float
        Passages per second [1/s].
    duration : float
        Record length [s].
    sampling_rate : float
        [Hz].
    seed : int or numpy.random.Generator
        The same seed gives the same record.
    """
    pulses = np.atleast_2d(np.asarray(pulses, dtype=float))
    rate = _checks.positive("rate", rate, "1/s")
    duration = _checks.positive("duration", duration, "s")
    sampling_rate = _checks.positive("sampling_rate", sampling_rate, "Hz")
    rng = np.random.default_rng(seed)
    n = round(duration * sampling_rate)
    n_pulse = pulses.shape[1]
    record = np.zeros(n + n_pulse)
    count = rng.poisson(rate * duration)
    starts = rng.integers(0, n, size=count)
    which = rng.integers(0, pulses.shape[0], size=count)
    # a pulse that starts near the end wraps to the start: the record is one period of a
    # stationary process, with no start-up or run-out
    for start, k in zip(starts, which, strict=True):
        record[start : start + n_pulse] += pulses[k]
    record[:n_pulse] += record[n : n + n_pulse]
    return record[:n]
