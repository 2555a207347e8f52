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
positive); :func:`moving_load_response` checks the inputs, warns and composes them.
"""

from __future__ import annotations

import itertools
import logging
import math
from typing import NamedTuple

import numpy as np
from scipy import fft as sp_fft
from scipy.interpolate import CubicSpline

from roadvib import _checks
from roadvib._checks import warn_user
from roadvib.motion import GroundMotion

__all__ = [
    "PathSpacing",
    "PointForces",
    "band_rolloff",
    "distribute_forces",
    "frf_versus_distance",
    "green_table",
    "moving_load_response",
    "path_grid",
    "path_spacing_rule",
    "superpose",
    "to_time_domain",
]

log = logging.getLogger(__name__)


def _slowest_velocity(propagator):
    return getattr(propagator, "slowest_wave_velocity", None)


def _distance_grid(d_min, d_max, shortest_wavelength):
    """Grid on [d_min, d_max], step <= d/12 and <= λ_min/12 [m]."""
    step_far = shortest_wavelength / 12.0
    pts = [d_min]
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


def _green_in_blocks(propagator, distances, frequencies, progress):
    """green_zz on distances × frequencies, in frequency blocks so progress can be shown."""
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


def path_grid(x_lo: float, x_hi: float, dx: float, front_start: float | None = None):
    """Path points x_0 + j Δx covering [x_lo, x_hi] with one spare point at each end [m].

    With ``front_start`` (the front axle's first position) the grid contains that
    position, so with Δx = m v Δt the front axle passes a point every m samples.
    """
    x0 = x_lo - dx
    if front_start is not None:
        x0 = front_start - dx * math.ceil((front_start - x0) / dx)
    n_points = math.ceil((x_hi - x0) / dx) + 2
    return x0 + dx * np.arange(n_points)


class PointForces(NamedTuple):
    """Sparse (path points × time) force histories [N]: entries sorted by point."""

    rows: np.ndarray  #: path-point index of each entry
    cols: np.ndarray  #: time index of each entry
    vals: np.ndarray  #: force [N] (entries of one point and time add up)
    n_points: int
    n_time: int

    def dense(self, start: int = 0, stop: int | None = None) -> np.ndarray:
        """Force histories of path points ``start:stop``, shape (stop - start, n_time) [N]."""
        stop = self.n_points if stop is None else stop
        lo, hi = np.searchsorted(self.rows, [start, stop])
        q = np.zeros((stop - start, self.n_time))
        np.add.at(q, (self.rows[lo:hi] - start, self.cols[lo:hi]), self.vals[lo:hi])
        return q


def distribute_forces(position, force, x0: float, dx: float, n_points: int) -> PointForces:
    """Share each axle force between its two neighbouring path points x0 + j Δx.

    Linear shape functions: weights 1 - ξ and ξ, ξ the axle's fractional position
    between the points, so the resultant and its position are exact at every instant.
    ``position`` and ``force`` have shape (n_axles, n_time) [m], [N].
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


def green_table(propagator, distances, frequencies, *, shortest_wavelength=None, progress=None):
    """green_zz at the unique ``distances`` (rounded to 1 nm) and ``frequencies``.

    Returns ``(table, inverse)``: table (n_unique, n_freq) [m/N] and, for each entry of
    ``distances``, its row in the table. With ``shortest_wavelength`` [m] the Green's
    functions are evaluated on :func:`_distance_grid` and interpolated by cubic splines
    when that grid is the smaller; without, at every unique distance.
    """
    uniq, inverse = np.unique(np.round(distances, 9), return_inverse=True)
    inverse = inverse.reshape(np.shape(distances))
    if shortest_wavelength is not None:
        grid = _distance_grid(float(uniq[0]), float(uniq[-1]), shortest_wavelength)
        if grid.size < uniq.size:
            g_grid = _green_in_blocks(propagator, grid, frequencies, progress)
            return CubicSpline(grid, g_grid, axis=0)(uniq), inverse
    return _green_in_blocks(propagator, uniq, frequencies, progress), inverse


def band_rolloff(frequency, frequency_max: float) -> np.ndarray:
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


def superpose(point_forces: PointForces, green, inverse, n_fft: int, points_per_group=256):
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


def to_time_domain(u_hat, frequencies, n_fft: int, n_time: int):
    """Displacement, velocity, acceleration (n_rec, n_time), **up positive**.

    ``u_hat`` holds the rfft bins ``frequencies`` (the lowest of n_fft // 2 + 1) of the
    displacement along the (downward) force; the bins above are zero.
    """
    omega = 2 * np.pi * frequencies
    full = np.zeros((u_hat.shape[0], n_fft // 2 + 1), dtype=complex)

    def back(spectrum):
        full[:, : spectrum.shape[1]] = spectrum
        return -np.fft.irfft(full, n=n_fft, axis=1)[:, :n_time]  # up positive

    return back(u_hat), back(1j * omega * u_hat), back(-(omega**2) * u_hat)


def _checked_inputs(loads, receivers, frequency_max, taper_time):
    """Validated (loads, receivers (n, 2) [m], frequency_max [Hz]); the taper applied."""
    from roadvib.loads import MovingLoads, hann_taper

    if not isinstance(loads, MovingLoads):
        raise TypeError(f"loads must be a MovingLoads, got {type(loads).__name__}")
    rec = np.atleast_2d(np.asarray(_checks.finite("receivers", receivers, "m"), dtype=float))
    if rec.ndim != 2 or rec.shape[1] != 2:
        raise ValueError(f"receivers must have shape (n, 2) [m], got {np.shape(receivers)}")
    f_max = _checks.positive("frequency_max", frequency_max, "Hz")
    nyquist = 0.5 * loads.sampling_rate
    if f_max > nyquist * (1 + 1e-12):
        raise ValueError(
            f"frequency_max must be <= the Nyquist frequency of the loads ({nyquist:g} Hz), "
            f"got {f_max:g} Hz; sample the loads faster or lower frequency_max"
        )
    if taper_time is not None:
        loads = hann_taper(loads, taper_time)
    return loads, rec, f_max


def _path_offsets(loads, rec):
    """Receivers' lateral offsets from each wheel line, shape (n_lines, n_rec), and the
    smallest receiver--path distance [m]."""
    lateral = np.abs(rec[None, :, 1] - loads.wheel_lines[:, None])
    x_lo, x_hi = float(loads.position.min()), float(loads.position.max())
    dx_near = np.maximum(np.maximum(x_lo - rec[:, 0], rec[:, 0] - x_hi), 0.0)
    d_near = np.hypot(lateral, dx_near[None, :])
    if np.any(d_near < 1e-3):
        line, i = np.unravel_index(int(np.argmin(d_near)), d_near.shape)
        raise ValueError(
            f"receiver {i} at (x, y) = ({rec[i, 0]:g}, {rec[i, 1]:g}) m is on the load path "
            f"y = {loads.wheel_lines[line]:g} m (distance {d_near[line, i]:.3g} m < 0.001 m): "
            "the point-load Green's function is singular there; move it off the wheel path"
        )
    return lateral, float(d_near.min())


def _line_forces(loads, x0: float, dx: float, n_points: int) -> PointForces:
    """The loads distributed on the path points of every wheel line, line after line:
    point p of line l is row l * n_points + p (:func:`distribute_forces` per line)."""
    parts = []
    for line, y in enumerate(loads.wheel_lines):
        on_line = loads.track_offset == y
        part = distribute_forces(loads.position[on_line], loads.force[on_line], x0, dx, n_points)
        parts.append(part._replace(rows=part.rows + line * n_points))
    if len(parts) == 1:
        return parts[0]
    n_lines = len(parts)
    return PointForces(
        np.concatenate([p.rows for p in parts]),
        np.concatenate([p.cols for p in parts]),
        np.concatenate([p.vals for p in parts]),
        n_lines * n_points,
        loads.n_time,
    )


def _spacing(loads, c_slow, f_max, d_min, path_spacing, points_per_wavelength) -> float:
    """Path spacing Δx [m]: the rule by default, else the given one; warns when too coarse."""
    if c_slow is not None and loads.speed > 0.5 * c_slow:
        warn_user(
            f"vehicle speed {loads.speed:g} m/s is more than half the slowest wave velocity "
            f"({c_slow:g} m/s) of the ground: near-critical speed, expect Mach effects"
        )
    if path_spacing is None:
        if c_slow is None:
            raise ValueError(
                "path_spacing [m] must be given for a propagator without slowest_wave_velocity"
            )
        rule = path_spacing_rule(loads.speed, loads.dt, c_slow, f_max, d_min, points_per_wavelength)
        if rule.step_too_coarse:
            warn_user(
                f"the vehicle moves {loads.speed * loads.dt:.3g} m per time step, more than "
                f"the path resolution {rule.limit:.3g} m needs (shortest wavelength and "
                f"receiver distance): sample the loads at >= {loads.speed / rule.limit:.4g} Hz"
            )
        return rule.dx
    dx = _checks.positive("path_spacing", path_spacing, "m")
    if c_slow is not None and dx > c_slow / f_max / 4.0:
        warn_user(
            f"path_spacing {dx:g} m is more than a quarter of the shortest wavelength "
            f"({c_slow / f_max:g} m at {f_max:g} Hz): the moving load is not resolved; "
            f"use path_spacing <= {c_slow / f_max / 8.0:.3g} m or lower frequency_max"
        )
    if dx > d_min / 4.0:
        warn_user(
            f"path_spacing {dx:g} m is more than a quarter of the smallest receiver "
            f"distance ({d_min:g} m): the static bowl is off by ~(Δx/d)²/8; use "
            f"path_spacing <= {d_min / 10.0:.3g} m"
        )
    return dx


def _default_pad_time(path_x, rec, lateral, c_slow) -> float:
    """Twice the slowest wave's travel time over the largest distance, >= 0.5 s [s]."""
    if c_slow is None:
        return 1.0
    far_x = np.maximum(np.abs(path_x[0] - rec[:, 0]), np.abs(path_x[-1] - rec[:, 0]))
    d_far = float(np.max(np.hypot(lateral, far_x)))  # lateral: (n_lines, n_rec)
    return max(2.0 * d_far / c_slow, 0.5)


def _warn_force_above_band(force, n_fft, n_keep, f_max):
    """Warn when > 0.1 % of the padded contact-force energy lies above bin n_keep."""
    spec = np.abs(np.fft.rfft(force, n=n_fft, axis=1)) ** 2
    total = spec.sum()
    if total > 0:
        above = spec[:, n_keep:].sum() / total
        if above > 1e-3:
            warn_user(
                f"{100 * above:.2g} % of the contact-force energy lies above frequency_max "
                f"= {f_max:g} Hz and is not propagated; raise frequency_max, or use "
                "taper_time if the loads start or stop abruptly"
            )


def moving_load_response(
    propagator,
    loads,
    receivers,
    *,
    frequency_max: float = 100.0,
    path_spacing: float | None = None,
    points_per_wavelength: float = 10.0,
    pad_time: float | None = None,
    taper_time: float | None = None,
    exact_distances: bool = False,
    points_per_group: int = 256,
    progress=None,
) -> GroundMotion:
    """Vertical ground motion at receivers caused by moving axle loads.

    Parameters
    ----------
    propagator : Propagator
        Any object with ``green_zz(distance, frequency)`` [m/N].
    loads : roadvib.loads.MovingLoads
        Axle positions along x [m] and contact forces [N] (pressing down positive).
    receivers : array_like, shape (n, 2)
        Receiver positions (x, y) on the surface [m]; none on the wheel path.
    frequency_max : float
        Highest frequency propagated [Hz] (at most the Nyquist frequency of the loads).
    path_spacing : float, optional
        Spacing Δx of the fixed path points [m]. Default from the spacing rule (needs
        ``propagator.slowest_wave_velocity``).
    points_per_wavelength : float
        Path points per shortest wavelength in the default spacing rule [-].
    pad_time : float, optional
        Zero padding appended to the record against wrap-around [s].
    taper_time : float, optional
        If given, ramp the contact forces in and out with half Hann windows of this
        length [s] (:func:`roadvib.loads.hann_taper`).
    exact_distances : bool
        Evaluate ``green_zz`` at every unique point--receiver distance instead of
        interpolating from a distance grid.
    points_per_group : int
        Path points transformed at once (memory: points_per_group × n_fft floats).
    progress : callable, optional
        Called as ``progress(done, total)`` while the Green's functions are evaluated
        (frequency blocks; the expensive part), e.g. to drive a progress bar.

    Returns
    -------
    GroundMotion
        Displacement [m], velocity [m/s], acceleration [m/s²] of shape
        (n_receivers, n_time), **up positive** (a downward load gives negative
        displacement).
    """
    loads, rec, f_max = _checked_inputs(loads, receivers, frequency_max, taper_time)
    lateral, d_min = _path_offsets(loads, rec)
    c_slow = _slowest_velocity(propagator)
    dx = _spacing(loads, c_slow, f_max, d_min, path_spacing, points_per_wavelength)
    # path points covering every axle position; by default on the front axle's track
    front = float(loads.position[0, 0]) if path_spacing is None else None
    path_x = path_grid(float(loads.position.min()), float(loads.position.max()), dx, front)

    # time grid, padding against wrap-around, and the propagated band
    if pad_time is None:
        pad_time = _default_pad_time(path_x, rec, lateral, c_slow)
    pad_time = _checks.non_negative("pad_time", pad_time, "s")
    n_fft = sp_fft.next_fast_len(loads.n_time + math.ceil(pad_time / loads.dt), real=True)
    freq = np.fft.rfftfreq(n_fft, loads.dt)
    n_keep = int(np.searchsorted(freq, f_max, side="right"))
    f_keep = freq[:n_keep]
    _warn_force_above_band(loads.force, n_fft, n_keep, f_max)

    forces = _line_forces(loads, path_x[0], dx, path_x.size)
    # (n_lines * n_points, n_rec): every point of every wheel line to every receiver
    dist = np.hypot(path_x[None, :, None] - rec[None, None, :, 0], lateral[:, None, :])
    dist = dist.reshape(-1, rec.shape[0])
    wavelength = None if exact_distances or c_slow is None else c_slow / f_max
    green, inverse = green_table(
        propagator, dist, f_keep, shortest_wavelength=wavelength, progress=progress
    )
    green = green * band_rolloff(f_keep, f_max)[None, :]
    log.debug(
        "moving load: %d path points (dx = %.3g m), %d distances, %d frequencies",
        path_x.size,
        dx,
        green.shape[0],
        n_keep,
    )
    u_hat = superpose(forces, green, inverse, n_fft, points_per_group)
    disp, vel, acc = to_time_domain(u_hat, f_keep, n_fft, loads.n_time)
    meta = {
        "propagator": repr(propagator),
        "path_spacing": dx,
        "frequency_max": f_max,
        "pad_time": pad_time,
        "n_path_points": path_x.size,
        "wheel_lines": loads.wheel_lines.tolist(),
    }
    step = {"step": "moving_load_response", **meta}
    return GroundMotion(loads.time, rec, disp, vel, acc, meta, processing=(step,))


def frf_versus_distance(propagator, frequency, distances) -> np.ndarray:
    """Modulus of the vertical velocity FRF |iω green_zz| against distance [m/s/N].

    The paper's Figure 2 view (12 Hz FRF of a point load against distance).

    Parameters
    ----------
    propagator : Propagator
        Any object with ``green_zz``.
    frequency : float
        Frequency [Hz], > 0.
    distances : array_like
        Distances from the load [m], > 0.
    """
    f = _checks.positive("frequency", frequency, "Hz")
    d = _checks.positive_array("distances", distances, "m")
    return 2 * np.pi * f * np.abs(propagator.green_zz(d, f))
