"""Is a stretch of rough road long enough for the statistics of the loads it carries?

Over a stationary rough road (ISO 8608) the dynamic axle force of a vehicle at speed v is a
stationary random process along the road, of one-sided spatial PSD

    P(n) = G_d(n) |H(2π n v)|²                  [N² per cycle/m]

(G_d the road's displacement PSD, H the axle's load transfer, ``load_transfer``). One
realisation over a stretch of length L is one sample of it. Its mean square over the
stretch estimates the road's with the normalized random error (Bendat & Piersol, *Random
Data*, 4th ed. 2010, §8.2.2: ε[ψ̂²] = 1/√(B_s T) for a Gaussian process of statistical
bandwidth B_s recorded over a time T)

    ε² = 1 / N,     N = n_s L,     n_s = (∫ P dn)² / ∫ P² dn      [cycles/m]

N is the number of statistically independent samples of the load the stretch holds (n_s
is B_s / v: the statistical bandwidth in cycles per metre; for band-limited white noise of
width B it is B, for an exponential correlation of integral scale a it is 1/(2a)). The RMS,
the square root, has half the error: ε_rms = 1 / (2 √N). :func:`stretch_statistics` gives
N and ε_rms per contact point; the runner warns when the stretch of a realisation holds
too few (:data:`ROUGH_STRETCH_ERROR`; ``docs/roughness.md``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from roadvib.stochastic.psd import RoughnessPSD
    from roadvib.vehicles import VehicleModel

__all__ = ["ROUGH_STRETCH_ERROR", "StretchStatistics", "load_bandwidth", "stretch_statistics"]

#: The relative standard error of the RMS dynamic load over the propagated stretch above
#: which the runner says the stretch is too short for the statistics [-]: 15 % (N < 11.1
#: independent samples of the load).
ROUGH_STRETCH_ERROR = 0.15


def load_bandwidth(
    vehicle: VehicleModel, psd: RoughnessPSD, speed: float, n_points: int = 4000
) -> np.ndarray:
    """Statistical bandwidth n_s = (∫ P dn)² / ∫ P² dn of each contact point's dynamic force
    over the rough road ``psd`` at ``speed`` [m/s], in cycles/m (module docstring).

    P(n) = G_d(n) |H(n v)|² on the PSD's band (log-spaced trapezoid, as
    :func:`roadvib.stochastic.contact_force_std`); 0 for a contact point without dynamic
    force.
    """
    low, high = psd.band
    n = np.geomspace(low, min(high, 1e3), n_points)
    transfer = np.atleast_2d(vehicle.load_transfer(n * speed, speed))  # (n_contacts, n)
    power = psd(n)[None, :] * np.abs(transfer) ** 2
    area = np.trapezoid(power, n, axis=-1)
    square = np.trapezoid(power**2, n, axis=-1)
    return np.where(square > 0, area**2 / np.where(square > 0, square, 1.0), 0.0)


@dataclass(frozen=True)
class StretchStatistics:
    """The statistics of the dynamic loads over a stretch of stationary rough road.

    Attributes
    ----------
    length : float
        The stretch of rough road [m].
    bandwidth : ndarray
        Statistical bandwidth n_s of each contact point's dynamic force [cycles/m].
    samples : ndarray
        Independent samples N = n_s L the stretch holds, per contact point [-].
    rms_error : ndarray
        Relative standard error 1 / (2 √N) of the RMS dynamic force over the stretch [-]
        (inf where N = 0).
    """

    length: float
    bandwidth: np.ndarray
    samples: np.ndarray
    rms_error: np.ndarray

    @property
    def worst(self) -> int:
        """The contact point with the fewest independent samples."""
        return int(np.argmin(self.samples))

    def length_for(self, error: float = ROUGH_STRETCH_ERROR) -> float:
        """The stretch that gives every contact point an RMS error of at most ``error``
        [m]: N = 1 / (4 ε²)."""
        return 1.0 / (4.0 * error**2 * float(self.bandwidth[self.worst]))


def stretch_statistics(
    vehicle: VehicleModel, psd: RoughnessPSD, speed: float, length: float
) -> StretchStatistics:
    """:class:`StretchStatistics` of ``vehicle`` at ``speed`` [m/s] over ``length`` [m] of
    the rough road ``psd`` (a :class:`~roadvib.stochastic.RoughnessPSD`)."""
    bandwidth = load_bandwidth(vehicle, psd, speed)
    samples = bandwidth * max(float(length), 0.0)
    with np.errstate(divide="ignore"):
        error = np.where(samples > 0, 0.5 / np.sqrt(np.maximum(samples, 1e-300)), math.inf)
    return StretchStatistics(float(length), bandwidth, samples, error)
