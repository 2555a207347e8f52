"""Spatial PSD of road roughness, as the wheels of a realisation feel it.

A :class:`RoughnessPSD` is the one-sided displacement PSD G_d(n) [m³] of ISO 8608 (or a
table, or one estimated from a measured profile) restricted to the band of spatial
frequencies a realisation holds, times the power transfer of what stands between the
profile and the tyre in :mod:`roadvib.profiles` and :mod:`roadvib.vehicles`:

- the tyre envelope (:meth:`roadvib.profiles.Profile.enveloped`, a moving average over an
  odd number W of grid steps): |sin(W κ Δx/2) / (W sin(κ Δx/2))|²;
- the linear interpolation of the profile grid at the wheel's positions (a triangle of
  one grid step Δx): sinc⁴(κ Δx / 2), κ = 2π n.

With them the spectral path's expectations are those of realisations of the same scenario
(:func:`roadvib.profiles.iso8608` draws its phases on the same band). Its quantiles are
those of a Gaussian road: a realisation's harmonics have fixed amplitudes and random phases
only, so its band energies spread less in the lowest bands, where a band holds few
harmonics (tested against both in ``tests/validation/test_stochastic.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roadvib import _checks
from roadvib.profiles import ISO8608_CLASSES, ISO8608_N0, Profile

__all__ = ["RoughnessPSD"]


@dataclass(frozen=True)
class RoughnessPSD:
    """One-sided spatial PSD of road elevation, as the tyres feel it.

    Parameters
    ----------
    gd_n0 : float
        G_d(n0) [m³] at n0 = 0.1 cycles/m (ISO 8608), for the power law; ignored with a
        ``table``.
    waviness : float
        Exponent w of G_d(n) = G_d(n0) (n / n0)^-w [-].
    band : (float, float)
        Spatial frequencies (n_min, n_max) [cycles/m] that carry roughness; outside, 0.
    dx : float or None
        Grid step of the realised profile [m] (its interpolation and envelope); None: a
        continuous profile felt at a point.
    envelope_points : int
        Width W of the tyre envelope in grid steps (1: point contact).
    table : (ndarray, ndarray) or None
        (n [cycles/m], G_d [m³]) interpolated log-log instead of the power law.
    """

    gd_n0: float
    waviness: float = 2.0
    band: tuple[float, float] = (0.011, np.inf)
    dx: float | None = None
    envelope_points: int = 1
    table: tuple[ArrayLike, ArrayLike] | None = None

    def __post_init__(self) -> None:
        if self.table is None:
            _checks.positive("gd_n0", self.gd_n0, "m3")
        _checks.in_range("waviness", self.waviness, 0.0, 5.0, "-")
        low, high = (float(v) for v in self.band)
        if not 0 < low < high:
            raise ValueError(f"band must satisfy 0 < n_min < n_max [cycles/m], got {self.band}")
        if self.dx is not None:
            _checks.positive("dx", self.dx, "m")
        if int(self.envelope_points) < 1 or int(self.envelope_points) % 2 == 0:
            raise ValueError(f"envelope_points must be odd and >= 1, got {self.envelope_points}")

    # -- constructors ----------------------------------------------------------------------
    @classmethod
    def iso8608(
        cls,
        road_class: str | None,
        length: float,
        dx: float,
        *,
        gd_n0: float | None = None,
        waviness: float = 2.0,
        contact_length: float = 0.0,
        spatial_frequency_range: tuple[float, float] | None = None,
    ) -> RoughnessPSD:
        """The PSD of :func:`roadvib.profiles.iso8608` with the same arguments: the class
        (or ``gd_n0`` [m³]), the band it fills (default max(0.011, 1/length) to 1/(4 dx)
        cycles/m) and, with ``contact_length`` [m] > 0, the tyre envelope over it."""
        if gd_n0 is None:
            key = str(road_class).strip().upper()
            if key not in ISO8608_CLASSES:
                raise ValueError(f"road_class must be one of A-H (ISO 8608), got {road_class!r}")
            gd_n0 = ISO8608_CLASSES[key]
        length = _checks.positive("length", length, "m")
        dx = _checks.positive("dx", dx, "m")
        band = spatial_frequency_range or (max(0.011, 1.0 / length), 1.0 / (4.0 * dx))
        low, high = band
        return cls(
            gd_n0, waviness, (float(low), float(high)), dx, _envelope_width(contact_length, dx)
        )

    @classmethod
    def from_profile(
        cls, profile: Profile, segment_length: float | None = None, *, contact_length: float = 0.0
    ) -> RoughnessPSD:
        """The PSD of a measured profile (:meth:`Profile.spatial_psd`, Welch) as a table,
        over the spatial frequencies it resolves (segment length to 1/(4 dx))."""
        n, gd = profile.spatial_psd(segment_length)
        keep = (n > 0) & (n <= 0.25 / profile.dx) & (gd > 0)
        if keep.sum() < 2:
            raise ValueError("the profile's PSD has fewer than 2 positive bins: lengthen it")
        n, gd = n[keep], gd[keep]
        width = _envelope_width(contact_length, profile.dx)
        return cls(
            float(np.interp(ISO8608_N0, n, gd)),
            2.0,
            (float(n[0]), float(n[-1])),
            profile.dx,
            width,
            (n, gd),
        )

    # -- evaluation ------------------------------------------------------------------------
    def raw(self, n: ArrayLike) -> NDArray[np.float64]:
        """G_d(n) [m³] on the band, without the tyre's filters; 0 outside."""
        n = np.abs(np.asarray(n, dtype=float))
        low, high = self.band
        inside = (n >= low) & (n <= high)
        out = np.zeros(n.shape)
        if self.table is None:
            out[inside] = self.gd_n0 * (n[inside] / ISO8608_N0) ** (-self.waviness)
        else:
            tn, tg = (np.asarray(a, dtype=float) for a in self.table)
            out[inside] = np.exp(np.interp(np.log(n[inside]), np.log(tn), np.log(tg)))
        return out

    def felt(self, n: ArrayLike) -> NDArray[np.float64]:
        """Power transfer from the profile to the tyre at n [cycles/m] [-]: the envelope
        and the grid's linear interpolation (module docstring)."""
        n = np.abs(np.asarray(n, dtype=float))
        if self.dx is None:
            return np.ones(n.shape)
        half = np.pi * n * self.dx  # κ Δx / 2
        width = int(self.envelope_points)
        with np.errstate(invalid="ignore", divide="ignore"):
            envelope = np.where(half > 0, np.sin(width * half) / (width * np.sin(half)), 1.0)
        felt: NDArray[np.float64] = envelope**2 * np.sinc(n * self.dx) ** 4
        return felt

    def __call__(self, n: ArrayLike) -> NDArray[np.float64]:
        """G_d(n) as the tyre feels it [m³] (one-sided, n [cycles/m], either sign)."""
        return self.raw(n) * self.felt(n)

    def variance(self) -> float:
        """Variance of the elevation on the band [m²] (without the tyre's filters)."""
        low, high = self.band
        high = min(high, 1e3)
        n = np.geomspace(low, high, 4001)
        return float(np.trapezoid(self.raw(n), n))


def _envelope_width(contact_length: float, dx: float) -> int:
    """Grid steps of the tyre envelope, as :meth:`Profile.enveloped` rounds them (odd)."""
    contact_length = _checks.non_negative("contact_length", contact_length, "m")
    if contact_length == 0:
        return 1
    width = max(1, round(contact_length / dx))
    return width + 1 if width % 2 == 0 else width
