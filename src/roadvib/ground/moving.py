"""Moving axle loads by superposition of fixed point loads (any propagator with green_zz).

Each wheel line (y = ``loads.track_offset`` of its loads: one line, or the two wheel lines of
a vehicle) is divided into fixed points x_j spaced Δx apart, the same x_j on every line. At
each time step the force of each load is shared between the two points of its line on
either side of it by linear shape functions (weights 1-ξ and ξ), so the resultant force
and its position are exact at every instant and each point carries a force only while a
load is near it. Each point's force history is zero-padded, transformed (rfft),
multiplied by ``green_zz(distance, f)`` from the point to each receiver, summed over the
points and transformed back: exact in the frequency domain for the discretised load,
quasi-static part (the static axle load moving) included.

Spacing rule: Δx = m v Δt, a whole number m >= 1 of the distances v Δt the vehicle travels
per time step, on a grid aligned with the front axle's track, with m as large as allowed by
``Δx <= min(λ_min / points_per_wavelength, d_min / 10)`` (λ_min the shortest wavelength,
slowest wave velocity / ``frequency_max``; d_min the smallest receiver--path distance) and
by ``v / Δx >= f_max + 3 v / d_min``. Linear shape functions make the error O(Δx²)
(tested): near the closest approach the static bowl is off by about (Δx/d)²/8, 0.13 % for
Δx = d/10. The two other conditions keep the discretised path out of the band. A load
moving over fixed points is seen modulated at the point-passing frequency v/Δx, which
shifts copies of the quasi-static response (bandwidth ≈ 3 v/d_min) by multiples of v/Δx:
they must land above ``frequency_max``. And a spacing that is not commensurate with the
time step makes the shape-function weights beat against the sampling, a second modulation
inside the band: measured for a 90 kN load at 8 m/s, 3 m away, sampled at 500 Hz, a
spacing of 0.07 m left a spurious 60–80 Hz tone at 2e-2 of the spectral peak, 0.064 m
(m = 4) left 1e-3 (tested). When v Δt itself is too coarse a warning asks for a higher
sampling rate, since finer points cannot add information between samples.

No wrap-around: the record is padded by ``pad_time`` (default: twice the travel time of the
slowest wave over the largest distance, at least 0.5 s) and the pad is removed. Frequencies
above ``frequency_max`` are not propagated (a half-cosine roll-off over its last 10 %).
Green's functions are evaluated once per frequency on a distance grid (spacing at most
1/12 of the shortest wavelength and 1/12 of the distance) and interpolated by cubic
splines to the point--receiver distances (``exact_distances=True`` skips this and uses each
unique distance; receivers symmetric about the path share their distances).

Sign: :class:`GroundMotion` is **up positive**; ``green_zz`` is positive along the (downward)
force, so a downward load gives negative displacement (settlement).

Steps (pure functions, tested one by one in ``tests/validation/test_moving_steps.py``):
:func:`path_spacing_rule` and :func:`path_grid` (the fixed points), :func:`distribute_forces`
(sparse point-force histories), :func:`green_table` (Green's functions on the distance
grid), :func:`band_rolloff` (the low-pass weight), :func:`superpose` (FFT of the point
forces times the Green's functions, summed) and :func:`to_time_domain` (disp/vel/acc, up
positive). :func:`roadvib.ground.site.moving_load_response` checks the inputs, warns and
composes them through a site (:mod:`roadvib.ground.site`: the path grid, frequencies and
Green's table of a site, kept to answer other loads with the same kinematics).
"""

from __future__ import annotations

import itertools
import logging
import math
from collections.abc import Callable
from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from roadvib import _checks

__all__ = [
    "GreenFunction",
    "PathSpacing",
    "PointForces",
    "band_rolloff",
    "distance_grid",
    "distribute_forces",
    "frf_versus_distance",
    "green_in_blocks",
    "green_table",
    "path_grid",
    "path_spacing_rule",
    "superpose",
    "to_time_domain",
]

log = logging.getLogger(__name__)

# private shorthands of the array types below
_Real = npt.NDArray[np.float64]
_Complex = npt.NDArray[np.complex128]
#: ``progress(done, total)``.
_Progress = Callable[[int, int], object] | None


class GreenFunction(Protocol):
    """What the superposition asks of a ground model: ``green_zz(distance, frequency)``
    [m/N] (every :class:`~roadvib.ground.base.Propagator` has it)."""

    def green_zz(
        self, distance: npt.ArrayLike, frequency: npt.ArrayLike
    ) -> npt.NDArray[np.complex128]: ...


def _slowest_velocity(propagator: object) -> float | None:
    velocity: float | None = getattr(propagator, "slowest_wave_velocity", None)
    return velocity


def distance_grid(d_min: float, d_max: float, shortest_wavelength: float) -> _Real:
    """Grid on [d_min, d_max], step <= d/12 and <= λ_min/12 [m]."""
    step_far = shortest_wavelength / 12.0
    pts: list[float] = [d_min]
    d = d_min
    while d < d_max:
        d = d + min(d / 12.0, step_far)
        pts.append(d)
        if d / 12.0 >= step_far:
            break
    if pts[-1] < d_max:
        n = math.ceil((d_max - pts[-1]) / step_far)
        pts.extend(np.linspace(pts[-1], d_max, n + 1)[1:])
    return np.asarray(pts)


#: Frequency blocks of the Green's-function evaluation (progress reporting granularity).
GREEN_BLOCKS = 20


def green_in_blocks(
    propagator: GreenFunction, distances: _Real, frequencies: _Real, progress: _Progress
) -> _Complex:
    """green_zz on ``distances`` [m] × ``frequencies`` [Hz], shape (n_d, n_f) [m/N]: in
    frequency blocks when ``progress(done, total)`` is given, so that it can be shown."""
    if progress is None:
        return propagator.green_zz(distances[:, None], frequencies[None, :])
    edges = np.linspace(0, frequencies.size, min(GREEN_BLOCKS, frequencies.size) + 1).astype(int)
    out = np.empty((distances.size, frequencies.size), dtype=complex)
    for i, (a, b) in enumerate(itertools.pairwise(edges)):
        out[:, a:b] = propagator.green_zz(distances[:, None], frequencies[None, a:b])
        progress(i + 1, edges.size - 1)
    return out


class PathSpacing(NamedTuple):
    """Outcome of :func:`path_spacing_rule`."""

    dx: float  #: path spacing Δx = m v Δt [m]
    multiple: int  #: m, whole number >= 1 [-]
    limit: float  #: resolution limit min(λ_min / points_per_wavelength, d_min / 10) [m]
    step_too_coarse: bool  #: v Δt > limit: only a higher sampling rate resolves the path


def path_spacing_rule(
    speed: float,
    dt: float,
    slowest_velocity: float,
    frequency_max: float,
    d_min: float,
    points_per_wavelength: float = 10.0,
) -> PathSpacing:
    """Default path spacing Δx = m v Δt (module docstring: spacing rule).

    m is the largest whole number with ``Δx <= min(λ_min / points_per_wavelength,
    d_min / 10)`` and ``v / Δx >= frequency_max + 3 v / d_min`` (both to 1e-9 relative),
    at least 1; λ_min = ``slowest_velocity / frequency_max``. ``step_too_coarse`` flags
    v Δt above the resolution limit (m = 1 then, and the caller warns).
    """
    step = speed * dt  # travel per time step [m]
    limit = min(slowest_velocity / frequency_max / points_per_wavelength, d_min / 10.0)
    m_resolution = math.floor(limit / step * (1 + 1e-9))
    m_alias = math.floor((1.0 / dt) / (frequency_max + 3.0 * speed / d_min) * (1 + 1e-9))
    m = max(1, min(m_resolution, m_alias))
    return PathSpacing(step * m, m, limit, step > limit)


def path_grid(x_lo: float, x_hi: float, dx: float, front_start: float | None = None) -> _Real:
    """Path points x_0 + j Δx covering [x_lo, x_hi] with one spare point at each end [m].

    With ``front_start`` (the front axle's first position) the grid contains that
    position, so with Δx = m v Δt the front axle passes a point every m samples.
    """
    x0 = x_lo - dx
    if front_start is not None:
        x0 = front_start - dx * math.ceil((front_start - x0) / dx)
    n_points = math.ceil((x_hi - x0) / dx) + 2
    grid: _Real = x0 + dx * np.arange(n_points)
    return grid


class PointForces(NamedTuple):
    """Sparse (path points × time) force histories [N]: entries sorted by point."""

    rows: npt.NDArray[np.intp]  #: path-point index of each entry
    cols: npt.NDArray[np.intp]  #: time index of each entry
    vals: npt.NDArray[np.float64]  #: force [N] (entries of one point and time add up)
    n_points: int
    n_time: int

    def dense(self, start: int = 0, stop: int | None = None) -> npt.NDArray[np.float64]:
        """Force histories of path points ``start:stop``, shape (stop - start, n_time) [N]."""
        stop = self.n_points if stop is None else stop
        lo, hi = np.searchsorted(self.rows, [start, stop])
        q = np.zeros((stop - start, self.n_time))
        np.add.at(q, (self.rows[lo:hi] - start, self.cols[lo:hi]), self.vals[lo:hi])
        return q


def distribute_forces(
    position: _Real, force: _Real, x0: float, dx: float, n_points: int
) -> PointForces:
    """Share each axle force between its two neighbouring path points x0 + j Δx.

    Linear shape functions: weights 1 - ξ and ξ, ξ the axle's fractional position
    between the points, so the resultant and its position are exact at every instant.
    ``position`` and ``force`` have shape (n_rows, n_time) [m], [N] (one row per load).
    """
    xi = (position - x0) / dx
    j = np.floor(xi).astype(int)
    w = xi - j
    t_idx = np.broadcast_to(np.arange(position.shape[1]), j.shape)
    rows = np.concatenate([j.ravel(), (j + 1).ravel()])
    cols = np.concatenate([t_idx.ravel(), t_idx.ravel()])
    vals = np.concatenate([(force * (1 - w)).ravel(), (force * w).ravel()])
    if rows.size and (rows.min() < 0 or rows.max() >= n_points):
        raise ValueError(f"axle positions fall outside the {n_points} path points")
    order = np.argsort(rows, kind="stable")
    return PointForces(rows[order], cols[order], vals[order], n_points, position.shape[1])


def green_table(
    propagator: GreenFunction,
    distances: _Real,
    frequencies: _Real,
    *,
    shortest_wavelength: float | None = None,
    progress: _Progress = None,
) -> tuple[_Complex, npt.NDArray[np.intp]]:
    """green_zz at the unique ``distances`` (rounded to 1 nm) and ``frequencies``.

    Returns ``(table, inverse)``: table (n_unique, n_freq) [m/N] and, for each entry of
    ``distances``, its row in the table. With ``shortest_wavelength`` [m] the Green's
    functions are evaluated on :func:`distance_grid` and interpolated by cubic splines
    when that grid is the smaller; without, at every unique distance.
    """
    uniq, inverse = np.unique(np.round(distances, 9), return_inverse=True)
    inverse = inverse.reshape(np.shape(distances))
    if shortest_wavelength is not None:
        grid = distance_grid(float(uniq[0]), float(uniq[-1]), shortest_wavelength)
        if grid.size < uniq.size:
            g_grid = green_in_blocks(propagator, grid, frequencies, progress)
            table: _Complex = CubicSpline(grid, g_grid, axis=0)(uniq)
            return table, inverse
    return green_in_blocks(propagator, uniq, frequencies, progress), inverse


def band_rolloff(frequency: npt.ArrayLike, frequency_max: float) -> npt.NDArray[np.float64]:
    """Low-pass weight: 1 up to 0.9 ``frequency_max``, a half cosine to 0 at it, 0 above.

    Parameters
    ----------
    frequency : array_like
        Frequencies [Hz].
    frequency_max : float
        Highest frequency propagated [Hz], > 0.
    """
    f_max = _checks.positive("frequency_max", frequency_max, "Hz")
    f = np.asarray(frequency, dtype=float)
    roll = np.ones(f.shape)
    band = f > 0.9 * f_max
    roll[band] = 0.5 * (1 + np.cos(np.pi * (f[band] - 0.9 * f_max) / (0.1 * f_max)))
    roll[f >= f_max] = 0.0
    return roll


def superpose(
    point_forces: PointForces,
    green: _Complex,
    inverse: npt.NDArray[np.intp],
    n_fft: int,
    points_per_group: int = 256,
) -> npt.NDArray[np.complex128]:
    """Receiver spectra Σ_j rfft(F_j)(f) G(d_jr, f), shape (n_receivers, n_freq) [m·s].

    ``green`` (n_unique, n_freq) and ``inverse`` (n_points, n_receivers) as returned by
    :func:`green_table`; the point forces are transformed ``points_per_group`` at a time.
    """
    n_keep = green.shape[1]
    u_hat = np.zeros((inverse.shape[1], n_keep), dtype=complex)
    for g0 in range(0, point_forces.n_points, points_per_group):
        g1 = min(g0 + points_per_group, point_forces.n_points)
        q_hat = np.fft.rfft(point_forces.dense(g0, g1), n=n_fft, axis=1)[:, :n_keep]
        u_hat += np.einsum("pf,prf->rf", q_hat, green[inverse[g0:g1]])  # (n_rec, n_keep)
    return u_hat


def to_time_domain(
    u_hat: _Complex, frequencies: _Real, n_fft: int, n_time: int
) -> tuple[_Real, _Real, _Real]:
    """Displacement, velocity, acceleration (n_rec, n_time), **up positive**.

    ``u_hat`` holds the rfft bins ``frequencies`` (the lowest of n_fft // 2 + 1) of the
    displacement along the (downward) force; the bins above are zero.
    """
    omega = 2 * np.pi * frequencies
    full = np.zeros((u_hat.shape[0], n_fft // 2 + 1), dtype=complex)

    def back(spectrum: _Complex) -> _Real:
        full[:, : spectrum.shape[1]] = spectrum
        signal: _Real = -np.fft.irfft(full, n=n_fft, axis=1)[:, :n_time]  # up positive
        return signal

    return back(u_hat), back(1j * omega * u_hat), back(-(omega**2) * u_hat)


def frf_versus_distance(
    propagator: GreenFunction, distances: npt.ArrayLike, frequency: float
) -> npt.NDArray[np.float64]:
    """Modulus of the vertical velocity FRF |iω green_zz| against distance [m/s/N].

    The paper's Figure 2 view (12 Hz FRF of a point load against distance). Distance before
    frequency, as in ``green_zz(distance, frequency)``.

    Parameters
    ----------
    propagator : Propagator
        Any object with ``green_zz``.
    distances : array_like
        Distances from the load [m], > 0.
    frequency : float
        Frequency [Hz], > 0 (one value).
    """
    if np.ndim(frequency) != 0 and np.size(frequency) != 1:
        raise ValueError(
            f"frequency must be one value in Hz, got an array of shape {np.shape(frequency)}; "
            "the order is frf_versus_distance(propagator, distances, frequency), distance "
            "first as in green_zz(distance, frequency)"
        )
    d = _checks.positive_array("distances", distances, "m")
    f = _checks.positive("frequency", np.asarray(frequency).item(), "Hz")
    frf: npt.NDArray[np.float64] = 2 * np.pi * f * np.abs(propagator.green_zz(d, f))
    return frf
