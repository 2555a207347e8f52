"""A site folded onto its loads: one more ground for the price of its Green's functions.

A site's response (:meth:`roadvib.ground.site.Site.response`) is linear in its Green's
table, and the table is linear in the Green's functions on the distance grid (the cubic
spline of :func:`roadvib.ground.moving.green_table` is a linear map of its data):

    U(r, f) = Σ_p G(d_pr, f) Q_p(f) = Σ_j g_j(f) [Σ_p S(d_pr, j) Q_p(f)] = Σ_j g_j(f) W_rj(f)

with Q_p the spectrum of the forces on path point p, g_j the Green's functions on the grid
distances and S the spline's interpolation matrix. For fixed loads and geometry the folded
forces W do not depend on the ground, so :class:`ReducedSite` computes them once and
answers each further ground (:meth:`ReducedSite.response`) with its Green's functions on the
grid and one sum over the grid: what an uncertainty propagation's samples need
(:mod:`roadvib.sweep.uncertainty`). The result is the site's response to round-off (tested):
the same geometry, the same table, the sums taken in another order.

A geometry fits every ground whose slowest wave velocity is at least the one it was built
for (the spacing rule, the padding and the distance grid are then finer than that ground
needs): build it for the slowest ground of the set.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NoReturn

import numpy as np
import numpy.typing as npt
from scipy import fft as sp_fft
from scipy.interpolate import CubicSpline

from roadvib.ground.moving import (
    band_rolloff,
    distance_grid,
    to_time_domain,
)
from roadvib.ground.site import line_forces, propagator_key, require_fit
from roadvib.motion import GroundMotion

if TYPE_CHECKING:
    from roadvib.ground.base import Propagator
    from roadvib.ground.site import SiteGeometry
    from roadvib.loads import MovingLoads

__all__ = ["ReducedSite", "reference_geometry_propagator"]


class _Reference:
    """Stands for the slowest ground of a set when a geometry is laid out (only its
    slowest wave velocity is read)."""

    def __init__(self, slowest_wave_velocity: float) -> None:
        self.slowest_wave_velocity = float(slowest_wave_velocity)

    def __repr__(self) -> str:
        return f"slowest ground (c = {self.slowest_wave_velocity:.6g} m/s)"

    def green_zz(
        self, distance: npt.ArrayLike, frequency: npt.ArrayLike
    ) -> NoReturn:  # pragma: no cover (never evaluated)
        raise TypeError("the reference of a reduced site has no Green's functions")


def reference_geometry_propagator(slowest_wave_velocity: float) -> _Reference:
    """An object to lay out a geometry (:func:`roadvib.ground.site.geometry_of_loads`) for
    every ground whose slowest wave velocity is at least ``slowest_wave_velocity`` [m/s]."""
    if not slowest_wave_velocity > 0:
        raise ValueError(f"slowest_wave_velocity must be > 0 m/s, got {slowest_wave_velocity!r}")
    return _Reference(slowest_wave_velocity)


class ReducedSite:
    """The site of ``geometry`` folded onto ``loads`` (module docstring).

    Parameters
    ----------
    geometry : roadvib.ground.site.SiteGeometry
        The site's geometry (built for the slowest ground it will answer).
    loads : roadvib.loads.MovingLoads
        Loads that fit it.
    """

    def __init__(self, geometry: SiteGeometry, loads: MovingLoads) -> None:
        require_fit(geometry, loads, "site")
        g = geometry
        self.geometry = g
        self.time = loads.time
        self.n_time = loads.n_time
        forces = line_forces(loads, g.wheel_lines, g.path_x[0], g.path_spacing, g.path_x.size)
        q_hat = sp_fft.rfft(forces.dense(), n=g.n_fft, axis=1)[:, : g.frequencies.size]
        uniq, inverse = np.unique(np.round(g.distances, 9), return_inverse=True)
        inverse = inverse.reshape(g.distances.shape)
        rows = uniq
        spline = None
        if g.shortest_wavelength is not None:
            grid = distance_grid(float(uniq[0]), float(uniq[-1]), g.shortest_wavelength)
            if grid.size < uniq.size:
                rows = grid
                spline = CubicSpline(grid, np.eye(grid.size), axis=0)(uniq)  # (n_uniq, n_grid)
        self.rows = rows
        n_keep = q_hat.shape[1]
        folded = np.zeros((g.receivers.shape[0], rows.size, n_keep), dtype=complex)
        # the real and imaginary parts side by side: one real matrix product per receiver
        q_real = np.ascontiguousarray(q_hat).view(float)  # (n_points, 2 n_keep)
        for r in range(g.receivers.shape[0]):
            if spline is None:  # every unique distance a row: the forces summed onto it
                np.add.at(folded[r], inverse[:, r], q_hat)
            else:  # each point's force onto the grid rows through the spline's weights
                folded[r] = (spline.T[:, inverse[:, r]] @ q_real).view(complex)
        self.folded = folded

    @property
    def nbytes(self) -> int:
        """Memory of the folded forces [B]."""
        return int(self.folded.nbytes)

    def green(self, propagator: Propagator) -> npt.NDArray[np.complex128]:
        """The Green's functions of ``propagator`` on the grid rows, band-limited as the
        site's table, shape (n_rows, n_freq) [m/N] (sites of one geometry share them)."""
        g = self.geometry
        green = propagator.green_zz(self.rows[:, None], g.frequencies[None, :])
        limited: npt.NDArray[np.complex128] = (
            green * band_rolloff(g.frequencies, g.frequency_max)[None, :]
        )
        return limited

    def same_grid(self, other: ReducedSite) -> bool:
        """Whether ``other`` has this site's grid rows and frequencies (and so the same
        :meth:`green` for every ground)."""
        a, b = self.geometry, other.geometry
        return (
            self.rows.shape == other.rows.shape
            and np.array_equal(self.rows, other.rows)
            and np.array_equal(a.frequencies, b.frequencies)
            and a.frequency_max == b.frequency_max
        )

    def response(
        self, propagator: Propagator, green: npt.NDArray[np.complex128] | None = None
    ) -> GroundMotion:
        """The site's response to the loads on the ground ``propagator`` [m, m/s, m/s²], up
        positive, as :meth:`roadvib.ground.site.Site.response` of the site built for it;
        ``green``: :meth:`green` of ``propagator`` when already computed."""
        g = self.geometry
        green = self.green(propagator) if green is None else green
        u_hat = np.einsum("rjf,jf->rf", self.folded, green)
        disp, vel, acc = to_time_domain(u_hat, g.frequencies, g.n_fft, self.n_time)
        meta = {
            "propagator": propagator_key(propagator),
            "path_spacing": g.path_spacing,
            "frequency_max": g.frequency_max,
            "pad_time": g.pad_time,
            "n_path_points": int(g.path_x.size),
            "wheel_lines": g.wheel_lines.tolist(),
        }
        step = {"step": "moving_load_response", **meta}
        return GroundMotion(self.time, g.receivers, disp, vel, acc, meta, processing=(step,))
