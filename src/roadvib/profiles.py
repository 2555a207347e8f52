"""Road profiles: the elevation z(x) that a vehicle's tyres follow.

A :class:`Profile` is an immutable road profile on a uniform grid, x [m] along the road in
the direction of travel and z [m] the elevation, up positive. Features (humps, steps,
depressions) are profiles too, covering only their own extent; ``base + feature`` adds a
feature onto a base profile. Outside its grid a profile is extended by its end values, so a
hump is zero beyond its ends and a step keeps its height (:meth:`Profile.elevation`).

Constructors
------------
:func:`flat`, :func:`trapezoidal_hump`, :func:`sinusoidal_hump`, :func:`circular_hump`,
:func:`plateau`, :func:`step`, :func:`depression`, :func:`iso8608`, :func:`from_csv`.

ISO 8608 roughness follows ISO 8608:2016: displacement PSD G_d(n) = G_d(n0) (n/n0)^-w,
n0 = 0.1 cycles/m, with class geometric means A 16e-6 ... H 262144e-6 m³, realised as a sum
of cosines with random phases, h(x) = Σ sqrt(2 G_d(n_i) Δn) cos(2π n_i x + φ_i).
"""

from __future__ import annotations

import io
import logging
import math
import os
import stat
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from scipy import ndimage, signal

from roadvib import _checks
from roadvib.interop import Exportable

__all__ = [
    "ISO8608_CLASSES",
    "ISO8608_N0",
    "RAMP_SHAPES",
    "Profile",
    "circular_hump",
    "depression",
    "flat",
    "from_csv",
    "iso8608",
    "plateau",
    "sinusoidal_hump",
    "step",
    "trapezoidal_hump",
]

logger = logging.getLogger(__name__)

#: Reference spatial frequency of ISO 8608 [cycles/m].
ISO8608_N0 = 0.1
#: Geometric-mean G_d(n0) of each ISO 8608 class [m³]; the class bounds are a factor 2
#: either side (facts.md; ISO 8608:2016 Table 1).
ISO8608_CLASSES = {letter: 16e-6 * 4**i for i, letter in enumerate("ABCDEFGH")}

#: Largest feature height or depth accepted [m]: anything taller is not a road feature.
MAX_FEATURE_HEIGHT = 0.5
#: Default sampling step of feature profiles [m].
DEFAULT_DX = 0.01

_UNIFORM_RTOL = 1e-6


@dataclass(frozen=True, eq=False)
class Profile(Exportable):
    """Road elevation on a uniform grid; ``plot()``, ``to_dataframe()`` (x_m, z_m),
    ``to_xarray()`` and ``save``/``load`` as every result type (:mod:`roadvib.interop`).

    Parameters
    ----------
    x : array_like, shape (n,)
        Positions along the road [m], uniformly spaced and increasing, n >= 2.
    z : array_like, shape (n,)
        Elevation [m], up positive.
    """

    x: npt.NDArray[np.float64]
    z: npt.NDArray[np.float64]

    def __post_init__(self) -> None:
        x = np.asarray(_checks.finite("x", self.x, "m"), dtype=float)
        z = np.asarray(_checks.finite("z", self.z, "m"), dtype=float)
        if x.ndim != 1 or x.size < 2:
            raise ValueError(f"x must be a 1-D array of >= 2 points [m], got shape {x.shape}")
        if z.shape != x.shape:
            raise ValueError(f"z must have the shape of x {x.shape}, got {z.shape}")
        steps = np.diff(x)
        if np.any(steps <= 0):
            i = int(np.flatnonzero(steps <= 0)[0])
            raise ValueError(
                f"x must be increasing [m]: x[{i + 1}] = {x[i + 1]} <= x[{i}] = {x[i]}"
            )
        if not np.allclose(steps, steps.mean(), rtol=_UNIFORM_RTOL, atol=0):
            raise ValueError(
                "x must be uniformly spaced [m] (use Profile.from_samples or from_csv to "
                "resample non-uniform data)"
            )
        x.setflags(write=False)
        z.setflags(write=False)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "z", z)

    # -- construction from arbitrary samples ----------------------------------------------
    @classmethod
    def from_samples(cls, x: npt.ArrayLike, z: npt.ArrayLike, dx: float | None = None) -> Profile:
        """Profile from increasing, possibly non-uniform samples, by linear interpolation.

        Parameters
        ----------
        x, z : array_like
            Positions [m] (strictly increasing) and elevations [m].
        dx : float, optional
            Grid step of the result [m]; default the median spacing of ``x``.
        """
        x = np.asarray(_checks.finite("x", x, "m"), dtype=float)
        z = np.asarray(_checks.finite("z", z, "m"), dtype=float)
        if x.ndim != 1 or x.size < 2 or z.shape != x.shape:
            raise ValueError("x and z must be 1-D arrays of equal length >= 2")
        if np.any(np.diff(x) <= 0):
            i = int(np.flatnonzero(np.diff(x) <= 0)[0])
            raise ValueError(
                f"x must be increasing [m]: x[{i + 1}] = {x[i + 1]} <= x[{i}] = {x[i]}"
            )
        dx = float(np.median(np.diff(x))) if dx is None else _checks.positive("dx", dx, "m")
        n = max(2, math.floor((x[-1] - x[0]) / dx * (1 + 1e-12)) + 1)
        grid = x[0] + dx * np.arange(n)
        return cls(grid, np.interp(grid, x, z))

    # -- grid --------------------------------------------------------------------------
    @property
    def dx(self) -> float:
        """Grid step [m]."""
        return float((self.x[-1] - self.x[0]) / (self.x.size - 1))

    @property
    def length(self) -> float:
        """Length covered by the grid, x[-1] - x[0] [m]."""
        return float(self.x[-1] - self.x[0])

    @property
    def start(self) -> float:
        """First grid position [m]."""
        return float(self.x[0])

    @property
    def end(self) -> float:
        """Last grid position [m]."""
        return float(self.x[-1])

    def elevation(self, x: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Elevation at arbitrary positions [m], linear between grid points.

        Beyond the grid the profile continues at its end values (a hump is zero beyond its
        ends, a step keeps its height).
        """
        z: npt.NDArray[np.float64] = np.interp(np.asarray(x, dtype=float), self.x, self.z)
        return z

    def slope(self) -> npt.NDArray[np.float64]:
        """Longitudinal slope dz/dx on the grid [-] (second-order central differences)."""
        slope: npt.NDArray[np.float64] = np.gradient(self.z, self.dx)
        return slope

    def resampled(self, dx: float) -> Profile:
        """The same profile on a grid of step ``dx`` [m], by linear interpolation.

        Down-sampling does not low-pass filter first: use :meth:`enveloped` to remove
        wavelengths shorter than a tyre contact patch before coarsening.
        """
        dx = _checks.positive("dx", dx, "m")
        n = max(2, math.floor(self.length / dx * (1 + 1e-12)) + 1)
        grid = self.x[0] + dx * np.arange(n)
        return Profile(grid, self.elevation(grid))

    def __add__(self, other: Profile) -> Profile:
        """Superpose ``other`` (a feature) on this base profile, on this profile's grid."""
        if not isinstance(other, Profile):
            return NotImplemented
        tol = 0.5 * self.dx
        if other.start < self.start - tol or other.end > self.end + tol:
            raise ValueError(
                f"feature spans x = [{other.start:g}, {other.end:g}] m, outside the base "
                f"profile [{self.start:g}, {self.end:g}] m: place it inside (its position) or "
                "lengthen the base"
            )
        return Profile(self.x, self.z + other.elevation(self.x))

    # -- analysis ------------------------------------------------------------------------
    def spatial_psd(
        self, segment_length: float | None = None
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """One-sided displacement PSD G_d(n) by Welch's method.

        Parameters
        ----------
        segment_length : float, optional
            Welch segment length [m]; default an eighth of the profile length (Hann window,
            50 % overlap, linear trend removed from each segment).

        Returns
        -------
        spatial_frequency : ndarray
            n [cycles/m].
        psd : ndarray
            G_d(n) [m³] (m² per cycle/m), normalised so that its integral over n is the
            variance of z.
        """
        if segment_length is None:
            segment_length = self.length / 8
        segment_length = _checks.positive("segment_length", segment_length, "m")
        nperseg = min(self.x.size, max(8, round(segment_length / self.dx)))
        n, psd = signal.welch(
            self.z, fs=1.0 / self.dx, window="hann", nperseg=nperseg, detrend="linear"
        )
        return n, psd

    def enveloped(self, contact_length: float) -> Profile:
        """The profile as a tyre of finite contact length feels it.

        A moving average over ``contact_length`` (the "flat-plate" tyre envelope): the
        elevation under the tyre centre is the mean elevation of the contact patch. It rounds
        ramp corners and removes wavelengths shorter than the patch, which the point-contact
        model (the paper's and the default) passes in full.

        Parameters
        ----------
        contact_length : float
            Tyre contact-patch length [m], typically 0.1–0.3 m for a truck tyre. Must be at
            least one grid step.
        """
        contact_length = _checks.positive("contact_length", contact_length, "m")
        width = round(contact_length / self.dx)
        if width < 1:
            raise ValueError(
                f"contact_length must be >= the grid step {self.dx:g} m, got {contact_length:g}"
            )
        if width % 2 == 0:  # an odd window stays centred on the tyre
            width += 1
        smooth = ndimage.uniform_filter1d(self.z, size=width, mode="nearest")
        return Profile(self.x, smooth)


# -- feature constructors ------------------------------------------------------------------
def _feature_grid(start: float, length: float, dx: float) -> npt.NDArray[np.float64]:
    """Uniform grid from ``start`` to ``start + length`` with both ends on it."""
    n = max(2, math.ceil(length / dx - 1e-9) + 1)
    return start + np.linspace(0.0, length, n)


#: The shapes of a ramp (a plateau's, a depression's edges, the hump designer's table), by
#: name, u in [0, 1] along the ramp: "linear" u, "cosine" sin²(πu/2) (half a cosine period:
#: zero slope at both ends), "smoothstep" 3u² - 2u³ (zero slope at both ends, steepest
#: slope 1.5 × the mean, against π/2 for the cosine).
RAMP_SHAPES = ("linear", "cosine", "smoothstep")


def _ramp(s: npt.NDArray[np.float64], shape: str) -> npt.NDArray[np.float64]:
    """Ramp from 0 to 1 on s in [0, 1], of one of the :data:`RAMP_SHAPES`."""
    u: npt.NDArray[np.float64] = np.clip(s, 0.0, 1.0)
    if shape == "linear":
        return u
    if shape == "cosine":
        cosine: npt.NDArray[np.float64] = np.sin(0.5 * np.pi * u) ** 2
        return cosine
    if shape == "smoothstep":
        smooth: npt.NDArray[np.float64] = u**2 * (3.0 - 2.0 * u)
        return smooth
    raise ValueError(f"ramp shape must be one of {RAMP_SHAPES}, got {shape!r}")


def _check_height(name: str, value: float) -> float:
    return _checks.in_range(name, value, 0.0, MAX_FEATURE_HEIGHT, "m", low_inclusive=False)


def _trapezoid(
    height: float, length: float, ramp_length: float, position: float, dx: float, shape: str
) -> Profile:
    s = _feature_grid(0.0, length, dx)
    x = position + s
    if ramp_length > 0:
        up = _ramp(s / ramp_length, shape)
        down = _ramp((length - s) / ramp_length, shape)
        z = height * np.minimum(up, down)
    else:
        z = np.full_like(s, height)
        z[[0, -1]] = 0.0  # vertical faces resolved within one grid step
    return Profile(x, z)


def flat(length: float, dx: float = DEFAULT_DX, start: float = 0.0) -> Profile:
    """A perfectly flat road (z = 0).

    Parameters
    ----------
    length : float
        Road length [m].
    dx : float
        Grid step [m].
    start : float
        Position of the first point [m].
    """
    length = _checks.positive("length", length, "m")
    dx = _checks.positive("dx", dx, "m")
    x = _feature_grid(_checks.finite("start", start, "m"), length, dx)
    return Profile(x, np.zeros_like(x))


def trapezoidal_hump(
    height: float,
    length: float,
    ramp_length: float,
    position: float,
    *,
    dx: float = DEFAULT_DX,
) -> Profile:
    """Trapezoidal hump: straight ramps up and down and a flat top.

    Parameters
    ----------
    height : float
        Height of the top [m], in (0, 0.5].
    length : float
        Total length along the road, ramps included [m].
    ramp_length : float
        Horizontal length of each ramp [m], in [0, length/2]. The paper (3.6 m × 7 cm
        trapezoid) does not state it, so it has no default.
    position : float
        Position of the hump's start [m].
    dx : float
        Grid step [m].
    """
    height = _check_height("height", height)
    length = _checks.positive("length", length, "m")
    ramp_length = _checks.in_range("ramp_length", ramp_length, 0.0, length / 2, "m")
    dx = _checks.positive("dx", dx, "m")
    return _trapezoid(
        height, length, ramp_length, _checks.finite("position", position, "m"), dx, "linear"
    )


def plateau(
    height: float,
    plateau_length: float,
    ramp_length: float,
    position: float,
    *,
    ramp_shape: str = "linear",
    dx: float = DEFAULT_DX,
) -> Profile:
    """Speed table (plateau hump): ramps up, a long flat top, ramps down.

    Parameters
    ----------
    height : float
        Height of the table [m], in (0, 0.5].
    plateau_length : float
        Length of the flat top [m].
    ramp_length : float
        Horizontal length of each ramp [m], > 0.
    position : float
        Position where the up-ramp starts [m].
    ramp_shape : {'linear', 'cosine', 'smoothstep'}
        Straight ramps, or curved ramps with zero slope at both ends (:data:`RAMP_SHAPES`).
    dx : float
        Grid step [m].
    """
    height = _check_height("height", height)
    plateau_length = _checks.positive("plateau_length", plateau_length, "m")
    ramp_length = _checks.positive("ramp_length", ramp_length, "m")
    dx = _checks.positive("dx", dx, "m")
    _ramp(np.zeros(1), ramp_shape)  # validates the name
    return _trapezoid(
        height,
        plateau_length + 2 * ramp_length,
        ramp_length,
        _checks.finite("position", position, "m"),
        dx,
        ramp_shape,
    )


def sinusoidal_hump(
    height: float, length: float, position: float, *, dx: float = DEFAULT_DX
) -> Profile:
    """Sinusoidal hump, z = h sin²(π s / L) for 0 <= s <= L (s = x - position).

    Parameters
    ----------
    height : float
        Peak height h [m], in (0, 0.5].
    length : float
        Length L along the road [m].
    position : float
        Position of the hump's start [m].
    dx : float
        Grid step [m].

    Examples
    --------
    A 3.6 m long, 7 cm high hump starting at x = 10 m, on a flat 30 m road:

    >>> from roadvib import profiles
    >>> hump = profiles.sinusoidal_hump(height=0.07, length=3.6, position=10.0)
    >>> float(hump.x[0]), float(hump.x[-1]), round(float(hump.z.max()), 6)
    (10.0, 13.6, 0.07)
    >>> road = profiles.flat(30.0) + hump
    >>> round(float(road.z[abs(road.x - 11.8).argmin()]), 6)  # the crest, mid-hump [m]
    0.07
    """
    height = _check_height("height", height)
    length = _checks.positive("length", length, "m")
    dx = _checks.positive("dx", dx, "m")
    x = _feature_grid(_checks.finite("position", position, "m"), length, dx)
    return Profile(x, height * np.sin(np.pi * (x - x[0]) / length) ** 2)


def circular_hump(
    height: float, length: float, position: float, *, dx: float = DEFAULT_DX
) -> Profile:
    """UK round-top hump: a circular arc of chord ``length`` and rise ``height``.

    The arc radius is R = (L²/4 + h²) / (2h); the classic UK hump is 3.7 m long and up to
    0.1 m high.

    Parameters
    ----------
    height : float
        Rise h [m], in (0, 0.5] and below length/2 (a circular segment).
    length : float
        Chord length L along the road [m].
    position : float
        Position of the hump's start [m].
    dx : float
        Grid step [m].
    """
    height = _check_height("height", height)
    length = _checks.positive("length", length, "m")
    if height >= length / 2:
        raise ValueError(
            f"height must be < length/2 = {length / 2:g} m for a circular segment, got {height}"
        )
    dx = _checks.positive("dx", dx, "m")
    x = _feature_grid(_checks.finite("position", position, "m"), length, dx)
    radius = (length**2 / 4 + height**2) / (2 * height)
    s = x - x[0] - length / 2
    z = np.sqrt(np.maximum(radius**2 - s**2, 0.0)) - (radius - height)
    return Profile(x, np.maximum(z, 0.0))


def step(
    height: float,
    position: float,
    *,
    ramp_length: float = 0.0,
    dx: float = DEFAULT_DX,
) -> Profile:
    """A step (joint, kerb, patch edge): the road rises (or falls) by ``height`` and stays.

    Parameters
    ----------
    height : float
        Change of elevation [m]; positive up, negative down, 0 < |height| <= 0.5.
    position : float
        Position where the step starts [m].
    ramp_length : float
        Length of a straight transition [m]; 0 (default) makes the step vertical within
        one grid step ``dx``.
    dx : float
        Grid step [m].
    """
    _checks.finite("height", height, "m")
    _check_height("|height|", abs(height))
    ramp_length = _checks.non_negative("ramp_length", ramp_length, "m")
    dx = _checks.positive("dx", dx, "m")
    span = max(ramp_length, dx)
    x = _feature_grid(_checks.finite("position", position, "m"), span, dx)
    return Profile(x, float(height) * (x - x[0]) / span)


def depression(
    depth: float,
    width: float,
    position: float,
    *,
    edge_length: float = 0.0,
    edge_shape: str = "linear",
    dx: float = DEFAULT_DX,
) -> Profile:
    """A depression: pothole or sunken manhole cover.

    Parameters
    ----------
    depth : float
        Depth below the surrounding road [m], in (0, 0.5].
    width : float
        Length along the road at the surface [m].
    position : float
        Position of the upstream edge [m].
    edge_length : float
        Horizontal length of each edge [m], in [0, width/2]; 0 gives sharp (vertical)
        edges, resolved within one grid step.
    edge_shape : {'linear', 'cosine', 'smoothstep'}
        Straight edges (a worn pothole) or rounded ones (zero slope at both ends;
        :data:`RAMP_SHAPES`).
    dx : float
        Grid step [m].
    """
    depth = _check_height("depth", depth)
    width = _checks.positive("width", width, "m")
    edge_length = _checks.in_range("edge_length", edge_length, 0.0, width / 2, "m")
    dx = _checks.positive("dx", dx, "m")
    _ramp(np.zeros(1), edge_shape)
    bump = _trapezoid(
        depth, width, edge_length, _checks.finite("position", position, "m"), dx, edge_shape
    )
    return Profile(bump.x, -bump.z)


# -- random roughness ------------------------------------------------------------------------
def iso8608(
    road_class: str | None,
    length: float,
    dx: float = DEFAULT_DX,
    seed: int | np.random.Generator | None = None,
    *,
    gd_n0: float | None = None,
    waviness: float = 2.0,
    spatial_frequency_range: tuple[float, float] | None = None,
    start: float = 0.0,
) -> Profile:
    """Random road roughness after ISO 8608.

    The realisation is a sum of cosines on the harmonics n_i = i/(N dx) of the grid,
    h(x) = Σ sqrt(2 G_d(n_i) Δn) cos(2π n_i x + φ_i), φ_i uniform on [0, 2π), evaluated
    exactly at the grid points with one inverse FFT.

    Parameters
    ----------
    road_class : str or None
        ISO 8608 class letter 'A'–'H' (G_d(n0) the class's geometric mean), or None when
        ``gd_n0`` is given.
    length : float
        Profile length [m].
    dx : float
        Grid step [m].
    seed : int or numpy.random.Generator
        Seed of the random phases: the same seed gives the same profile. Required.
    gd_n0 : float, optional
        Explicit G_d(n0) [m³] (displacement PSD at n0 = 0.1 cycles/m); overrides the class.
    waviness : float
        Exponent w of G_d(n) = G_d(n0) (n/n0)^-w [-]; ISO 8608 uses 2.
    spatial_frequency_range : (float, float), optional
        Band (n_min, n_max) [cycles/m] that receives roughness. Default
        (max(0.011, 1/length), 1/(4 dx)): from ISO 8608's lowest classified frequency to a
        quarter of the grid's sampling rate, so every component has >= 4 points per
        wavelength.
    start : float
        Position of the first point [m].
    """
    if seed is None:
        raise ValueError("seed is required: random profiles are reproducible by design")
    length = _checks.positive("length", length, "m")
    dx = _checks.positive("dx", dx, "m")
    waviness = _checks.in_range("waviness", waviness, 0.0, 5.0, "-")
    if gd_n0 is None:
        if road_class is None:
            raise ValueError("give road_class ('A'-'H') or gd_n0 [m³]")
        key = str(road_class).strip().upper()
        if key not in ISO8608_CLASSES:
            raise ValueError(f"road_class must be one of A-H (ISO 8608), got {road_class!r}")
        gd_n0 = ISO8608_CLASSES[key]
    else:
        gd_n0 = _checks.positive("gd_n0", gd_n0, "m3")
    n_points = math.ceil(length / dx - 1e-9) + 1
    if spatial_frequency_range is None:
        n_low, n_high = max(0.011, 1.0 / length), 1.0 / (4.0 * dx)
    else:
        n_low, n_high = (float(v) for v in spatial_frequency_range)
        _checks.positive("spatial_frequency_range[0]", n_low, "cycles/m")
        if not n_low < n_high <= 0.5 / dx:
            raise ValueError(
                "spatial_frequency_range must satisfy n_min < n_max <= 1/(2 dx) = "
                f"{0.5 / dx:g} cycles/m, got ({n_low:g}, {n_high:g})"
            )
    rng = np.random.default_rng(seed)
    n_fft = n_points
    delta_n = 1.0 / (n_fft * dx)
    n = np.arange(n_fft // 2 + 1) * delta_n
    band = (n >= n_low) & (n <= n_high)
    if band.sum() < 2:
        raise ValueError(
            f"the band [{n_low:g}, {n_high:g}] cycles/m holds fewer than 2 harmonics of a "
            f"{length:g} m profile: lengthen the profile or widen the band"
        )
    amplitude = np.zeros_like(n)
    amplitude[band] = np.sqrt(2.0 * gd_n0 * (n[band] / ISO8608_N0) ** (-waviness) * delta_n)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=n.size)
    # irfft(c)[k] = (1/N) Σ c_i e^{2πi ik/N} (+ conj): c_i = N A_i/2 e^{iφ_i} gives Σ A_i cos
    spectrum = 0.5 * n_fft * amplitude * np.exp(1j * phase)
    z = np.fft.irfft(spectrum, n=n_fft)
    x = _checks.finite("start", start, "m") + dx * np.arange(n_points)
    return Profile(x, z)


#: The largest profile file read [B]: a 10 M-line profilometer export is about 200 MB.
MAX_CSV_BYTES = 512 * 2**20


def _read_regular_file(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (never a device, a FIFO or a
    folder: ``/dev/zero`` would fill the memory and a FIFO would hang)."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise ValueError(f"cannot read profile file {path}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(
            f"{path} is not a regular file (a device, a pipe or a folder): give a CSV file"
        )
    if st.st_size > limit:
        raise ValueError(
            f"{path} is {st.st_size / 2**20:.0f} MB, more than the {limit / 2**20:.0f} MB a "
            "profile may have: keep the stretch of road the scenario needs"
        )
    try:
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise ValueError(f"cannot read profile file {path}: {exc.strerror}") from None
    if len(raw) > limit:  # grew while read
        raise ValueError(f"{path} is larger than {limit / 2**20:.0f} MB")
    return raw


def _profile_text(path: Path, raw: bytes) -> str:
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ValueError(
            f"{path}, line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x}): is it a CSV "
            "of x [m], z [m]? (save it as UTF-8)"
        ) from None
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise ValueError(f"{path}, line {line}: binary data, not a CSV of x [m], z [m]")
    return text


def _data_lines(text: str) -> Iterator[tuple[int, str]]:
    """(file line number, content without comment) of each non-empty line, lazily."""
    for no, line in enumerate(io.StringIO(text), 1):
        content = line.split("#", 1)[0].strip()
        if content:
            yield no, content


def _quoted(line: str) -> str:
    return repr(line) if len(line) <= 80 else repr(line[:75] + "...")


def _csv_problem(path: Path, text: str, delimiter: str | None, header: bool) -> str:
    """The first line that does not read as x, z (the error path: a line-by-line scan)."""
    for k, (no, line) in enumerate(_data_lines(text)):
        if k == 0 and header:
            continue
        fields = [f.strip() for f in (line.split(delimiter) if delimiter else line.split())]
        try:
            if len(fields) < 2:
                raise ValueError("fewer than 2 columns")
            float(fields[0]), float(fields[1])
        except ValueError as exc:
            return f"{path}, line {no}: cannot read x, z from {_quoted(line)} ({exc})"
    return f"{path}: cannot read x [m], z [m] columns"


def _line_of_row(text: str, row: int, header: bool) -> tuple[int, str]:
    for k, (no, line) in enumerate(_data_lines(text)):
        if k == row + header:
            return no, line
    return -1, ""


def from_csv(path: str | os.PathLike[str], *, delimiter: str | None = None) -> Profile:
    """Measured profile from a CSV file with columns x [m], z [m].

    A header line is allowed (any first line whose fields are not numbers); ``#`` starts a
    comment. Non-uniform spacing is resampled onto the median spacing with a warning. Only
    a regular UTF-8 text file of at most :data:`MAX_CSV_BYTES` is read, and it is parsed by
    numpy (a 10 M-line file in seconds); further columns are ignored.

    Raises
    ------
    ValueError
        Naming the file and line, for a file that is not a regular text file or is too
        large, a line that does not parse, a NaN, or a position that does not increase.
    """
    path = Path(path)
    text = _profile_text(path, _read_regular_file(path, MAX_CSV_BYTES))
    first = next(iter(_data_lines(text)), None)
    if first is None:
        raise ValueError(f"{path}: need at least 2 data lines of x [m], z [m], found 0")
    if delimiter is None:
        sample = first[1]
        delimiter = ";" if ";" in sample else ("," if "," in sample else None)
    fields = [f.strip() for f in (first[1].split(delimiter) if delimiter else first[1].split())]
    try:
        [float(f) for f in fields[:2]]
        header = len(fields) < 2
    except ValueError:
        header = True
    try:
        data = np.loadtxt(
            io.StringIO(text),
            delimiter=delimiter,
            comments="#",
            usecols=(0, 1),
            skiprows=first[0] if header else 0,
            ndmin=2,
            dtype=float,
        )
    except (ValueError, IndexError):
        raise ValueError(_csv_problem(path, text, delimiter, header)) from None
    if data.shape[0] < 2:
        raise ValueError(
            f"{path}: need at least 2 data lines of x [m], z [m], found {data.shape[0]}"
        )
    x, z = np.ascontiguousarray(data[:, 0]), np.ascontiguousarray(data[:, 1])
    bad = ~(np.isfinite(x) & np.isfinite(z))
    if bad.any():
        no, line = _line_of_row(text, int(np.argmax(bad)), header)
        raise ValueError(f"{path}, line {no}: x and z must be finite numbers, got {_quoted(line)}")
    steps = np.diff(x)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0)) + 1
        no, _ = _line_of_row(text, k, header)
        raise ValueError(f"{path}, line {no}: x must increase, got {x[k]:g} m after {x[k - 1]:g} m")
    if not np.allclose(steps, steps.mean(), rtol=_UNIFORM_RTOL, atol=0):
        dx = float(np.median(steps))
        _checks.warn_user(
            f"{path}: non-uniform spacing ({steps.min():g}–{steps.max():g} m); resampled "
            f"linearly onto a uniform {dx:g} m grid",
            _checks.InputWarning,
        )
        return Profile.from_samples(x, z, dx)
    return Profile(x, z)
