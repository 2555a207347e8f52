"""Moving axle loads: the data type that flows from generation to propagation.

A :class:`MovingLoads` holds, for each contact load of one vehicle pass -- an axle on one
wheel line, or each wheel of an axle on its own wheel line -- its position along the road, its
lateral position and its total tyre--road contact force (static + dynamic, pressing down
positive) on a common uniform time grid. :func:`on_wheel_lines` shares each axle's force
between the two wheels of a vehicle of a given track width; :meth:`MovingLoads.per_axle`
adds the wheels of each axle back up. Vehicle models produce it
(:meth:`roadvib.vehicles.VehicleModel.axle_loads`); propagators consume it
(``propagator.response(loads, receivers)``).

:func:`hann_taper` is the paper's Hanning-window smoothing of the start and end of a load
history (D'Apuzzo et al., §2.3 and Fig. 3): a load that appears suddenly at the edge of a
finite model sends a spurious pulse to every receiver; ramping it in removes the pulse.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
import numpy.typing as npt

from roadvib import _checks
from roadvib.interop import Exportable
from roadvib.interop.selection import position_mask

#: Share of the peak dynamic force outside a window above which :func:`window` warns [-].
WINDOW_LOSS_WARNING = 0.1
#: Loaded road a propagated stretch keeps beyond the receivers and the dynamic loads on each
#: side, at least [m] (the scenario default of ``analysis.approach_length``).
APPROACH_LENGTH = 40.0
#: Dynamic force, as a share of its peak, that a propagated stretch keeps whole [-].
DYNAMIC_SHARE = 0.01
#: Work of propagating a whole pass, against its stretch, above which it warns [-].
COST_RATIO_WARNING = 3.0

__all__ = [
    "APPROACH_LENGTH",
    "COST_RATIO_WARNING",
    "MovingLoads",
    "crop",
    "default_approach",
    "hann_taper",
    "on_wheel_lines",
    "propagation_stretch",
    "unwindowed_cost",
    "warn_unwindowed",
    "window",
    "window_loss",
]


@dataclass(frozen=True, eq=False)
class MovingLoads(Exportable):
    """Positions and contact forces of the loads of one vehicle pass.

    Each row is one contact load: an axle (its whole force on one wheel line) or one wheel
    of an axle (on its own wheel line). :attr:`n_rows` counts the rows, as the propagators
    see them; :attr:`n_axles` counts the vehicle's axles, and :attr:`axle` says which axle
    each row belongs to (a two-axle bus on two wheel lines: 4 rows, 2 axles). Rows and
    axles are indexed from 0, as numpy does; :attr:`row_labels` name them as a driver does,
    the front axle "axle 1" (row j is "axle {axle[j] + 1} ...").

    It converts (:class:`roadvib.interop.Exportable`): ``to_dataframe()`` (one row per load
    row and time sample), ``to_xarray()``, ``save``/``load``, ``plot()`` (the dynamic force of
    each row against its position, as the report draws it); :meth:`select` keeps some rows.

    Parameters
    ----------
    time : ndarray, shape (n_time,)
        Uniform, increasing time grid [s].
    position : ndarray, shape (n_rows, n_time)
        Position of each load along the road axis x [m] (direction of travel).
    force : ndarray, shape (n_rows, n_time)
        Total contact force of each load on the road, static + dynamic [N], pressing down
        positive.
    static_force : ndarray, shape (n_rows,)
        Static load [N] (the force on a perfectly flat road).
    speed : float
        Vehicle speed [m/s].
    track_offset : float or array_like, shape (n_rows,)
        Lateral position y of each load's wheel line [m] (default 0: the x axis; y left
        positive); a scalar puts every load on one line. Stored as an array of one entry
        per row.
    axle : array_like of int, shape (n_rows,), optional
        Index (from 0, the front axle) of the vehicle axle each row belongs to (default:
        row j is axle j); the wheels of one axle share its index and its position.
    """

    time: npt.NDArray[np.float64]
    position: npt.NDArray[np.float64]
    force: npt.NDArray[np.float64]
    static_force: npt.NDArray[np.float64]
    speed: float
    # stored as arrays by __post_init__ (a float puts every row on one line; None numbers
    # the rows as axles); __init__ below gives the type checker the inputs it takes
    track_offset: npt.NDArray[np.float64] = 0.0  # type: ignore[assignment]
    metadata: dict[str, Any] = field(default_factory=dict)
    axle: npt.NDArray[np.int_] = None  # type: ignore[assignment]

    if TYPE_CHECKING:

        def __init__(
            self,
            time: npt.ArrayLike,
            position: npt.ArrayLike,
            force: npt.ArrayLike,
            static_force: npt.ArrayLike,
            speed: float,
            track_offset: npt.ArrayLike = 0.0,
            metadata: dict[str, Any] = ...,
            axle: npt.ArrayLike | None = None,
        ) -> None: ...

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=float)
        position = np.atleast_2d(np.asarray(self.position, dtype=float))
        force = np.atleast_2d(np.asarray(self.force, dtype=float))
        static = np.atleast_1d(np.asarray(self.static_force, dtype=float))
        _checks.finite("time", time, "s")
        _checks.finite("position", position, "m")
        _checks.finite("force", force, "N")
        _checks.finite("static_force", static, "N")
        _checks.positive("speed", self.speed, "m/s")
        if time.ndim != 1 or time.size < 2:
            raise ValueError(f"time must be a 1-D array of >= 2 samples, got shape {time.shape}")
        steps = np.diff(time)
        if np.any(steps <= 0):
            raise ValueError("time must be strictly increasing [s]")
        if not np.allclose(steps, steps[0], rtol=1e-6, atol=0):
            raise ValueError("time must be uniformly spaced [s]")
        n_rows = static.size
        expected = (n_rows, time.size)
        if position.shape != expected or force.shape != expected:
            raise ValueError(
                f"position and force must have shape (n_rows, n_time) = {expected}, "
                f"got {position.shape} and {force.shape}"
            )
        lateral = np.asarray(_checks.finite("track_offset", self.track_offset, "m"), dtype=float)
        if lateral.ndim == 0:
            lateral = np.full(n_rows, float(lateral))
        axle = np.arange(n_rows) if self.axle is None else np.asarray(self.axle)
        if lateral.shape != (n_rows,) or axle.shape != (n_rows,):
            raise ValueError(
                f"track_offset and axle must be scalars or have one entry per row ({n_rows}), "
                f"got shapes {lateral.shape} and {axle.shape}"
            )
        if not np.issubdtype(axle.dtype, np.integer) or axle.min(initial=0) < 0:
            raise ValueError(f"axle must hold indices >= 0 (int), got {axle!r}")
        axle = axle.astype(int)
        for name, arr in (
            ("time", time),
            ("position", position),
            ("force", force),
            ("static_force", static),
            ("track_offset", lateral),
            ("axle", axle),
        ):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "speed", float(self.speed))

    # -- derived quantities -------------------------------------------------------------
    @property
    def n_rows(self) -> int:
        """Number of rows: contact loads (an axle on one line, or each wheel of an axle)."""
        return int(self.static_force.size)

    @property
    def n_axles(self) -> int:
        """Number of the vehicle's axles (the distinct :attr:`axle` indices)."""
        return int(np.unique(self.axle).size)

    @property
    def wheel_lines(self) -> npt.NDArray[np.float64]:
        """The distinct lateral positions y of the wheel lines [m], ascending."""
        return np.unique(self.track_offset)

    @property
    def row_labels(self) -> list[str]:
        """A name for each row, axles counted from 1 at the front (row j: axle[j] + 1).

        'axle 2' for an axle's whole load; 'axle 2 left' and 'axle 2 right' for the two
        wheels of an axle (left: the larger y); 'axle 2, y = -1 m' where neither fits
        (one row per axle on wheel lines of their own, more than two wheels on an axle).
        The names of :attr:`roadvib.vehicles.VehicleModel.contact_names`.
        """
        several = self.wheel_lines.size > 1
        labels = []
        for a, y in zip(self.axle, self.track_offset, strict=True):
            wheels = self.track_offset[self.axle == a]
            if wheels.size == 2 and wheels[0] != wheels[1]:
                side = "left" if y == wheels.max() else "right"
                labels.append(f"axle {a + 1} {side}")
            elif several:
                labels.append(f"axle {a + 1}, y = {y:g} m")
            else:
                labels.append(f"axle {a + 1}")
        return labels

    def per_axle(self) -> MovingLoads:
        """The loads with the wheels of each axle added up: one row per axle, on the mean
        wheel line of its wheels [m] (the vehicle's centre line for a symmetric vehicle)."""
        axles, first = np.unique(self.axle, return_index=True)
        if axles.size == self.n_rows:
            return self
        members = self.axle[None, :] == axles[:, None]  # (n_axle, n_rows)
        sums = members.astype(float)
        return replace(
            self,
            position=self.position[first],
            force=sums @ self.force,
            static_force=sums @ self.static_force,
            track_offset=(sums @ self.track_offset) / sums.sum(axis=1),
            axle=axles,
        )

    @property
    def n_time(self) -> int:
        """Number of time samples."""
        return int(self.time.size)

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return float(self.time[1] - self.time[0])

    @property
    def sampling_rate(self) -> float:
        """Sampling rate [Hz]."""
        return 1.0 / self.dt

    @property
    def dynamic_force(self) -> npt.NDArray[np.float64]:
        """Dynamic part of the contact force, ``force - static_force`` [N]."""
        dynamic: npt.NDArray[np.float64] = self.force - self.static_force[:, None]
        return dynamic

    @property
    def peak_dynamic_force(self) -> npt.NDArray[np.float64]:
        """Largest absolute dynamic force of each row [N], shape (n_rows,)."""
        peak: npt.NDArray[np.float64] = np.max(np.abs(self.dynamic_force), axis=1)
        return peak

    # -- constructors -------------------------------------------------------------------
    @classmethod
    def constant(
        cls,
        static_force: npt.ArrayLike,
        speed: float,
        duration: float,
        sampling_rate: float,
        *,
        axle_offsets: npt.ArrayLike | None = None,
        start_position: float = 0.0,
        track_offset: float = 0.0,
    ) -> MovingLoads:
        """Constant axle loads moving at constant speed.

        Parameters
        ----------
        static_force : float or array_like, shape (n_axles,)
            Axle loads [N], pressing down positive.
        speed : float
            Vehicle speed [m/s].
        duration : float
            Length of the record [s].
        sampling_rate : float
            Sampling rate of the record [Hz].
        axle_offsets : array_like, shape (n_axles,), optional
            Distance of each axle behind the front axle [m] (front axle 0). Default: all 0.
        start_position : float
            Position of the front axle at t = 0 [m].
        track_offset : float
            Lateral position y of the wheel path [m].
        """
        static = np.atleast_1d(np.asarray(_checks.finite("static_force", static_force, "N")))
        speed = _checks.positive("speed", speed, "m/s")
        duration = _checks.positive("duration", duration, "s")
        sampling_rate = _checks.positive("sampling_rate", sampling_rate, "Hz")
        offsets = np.zeros(static.size) if axle_offsets is None else np.asarray(axle_offsets)
        offsets = np.asarray(_checks.finite("axle_offsets", offsets, "m"), dtype=float)
        if offsets.shape != static.shape:
            raise ValueError(
                f"axle_offsets must have one entry per axle ({static.size}), got {offsets.size}"
            )
        n_time = round(duration * sampling_rate) + 1
        time = np.arange(n_time) / sampling_rate
        position = start_position + speed * time[None, :] - offsets[:, None]
        force = np.repeat(static[:, None].astype(float), n_time, axis=1)
        return cls(time, position, force, static, speed, track_offset)

    def with_force(self, force: npt.ArrayLike) -> MovingLoads:
        """A copy with another force history of the same shape [N]."""
        return replace(self, force=np.asarray(force, dtype=float))

    def select(
        self,
        rows: int | slice | Sequence[int] | npt.NDArray[np.integer[Any] | np.bool_] | None = None,
        *,
        axle: int | Sequence[int] | None = None,
        y: float | tuple[float, float] | None = None,
    ) -> MovingLoads:
        """Some of the load rows, in their order.

        Parameters
        ----------
        rows : slice, int, sequence of int or bool mask, optional
            Rows to keep (default all).
        axle : int or sequence of int, optional
            The axles to keep, as :attr:`axle` numbers them (every wheel row of each).
        y : float or (float, float), optional
            Wheel line [m]: a number (within 1e-6 m) or a ``(low, high)`` range.

        Raises
        ------
        ValueError
            No row matches ``axle`` or ``y``.
        """
        index = np.atleast_1d(np.arange(self.n_rows)[slice(None) if rows is None else rows])
        keep = np.zeros(self.n_rows, dtype=bool)
        keep[index] = True
        if axle is not None:
            keep &= np.isin(self.axle, np.atleast_1d(axle))
        if y is not None:
            keep &= position_mask(self.track_offset, y, "y")
        if axle is not None or y is not None:
            index = np.flatnonzero(keep)
            if index.size == 0:
                raise ValueError(
                    f"no load row has axle={axle!r}, y={y!r} (axles {sorted(set(self.axle))}, "
                    f"wheel lines {self.wheel_lines.tolist()} m)"
                )
        return replace(
            self,
            position=self.position[index],
            force=self.force[index],
            static_force=self.static_force[index],
            track_offset=self.track_offset[index],
            axle=self.axle[index],
        )

    @overload
    def window(
        self,
        x_start: float,
        x_end: float,
        ramp_length: float | None = None,
        *,
        return_taper: Literal[False] = False,
    ) -> MovingLoads: ...

    @overload
    def window(
        self,
        x_start: float,
        x_end: float,
        ramp_length: float | None = None,
        *,
        return_taper: Literal[True],
    ) -> tuple[MovingLoads, npt.NDArray[np.float64]]: ...

    @overload
    def window(
        self,
        x_start: float,
        x_end: float,
        ramp_length: float | None = None,
        *,
        return_taper: bool,
    ) -> MovingLoads | tuple[MovingLoads, npt.NDArray[np.float64]]: ...

    def window(
        self,
        x_start: float,
        x_end: float,
        ramp_length: float | None = None,
        *,
        return_taper: bool = False,
    ) -> MovingLoads | tuple[MovingLoads, npt.NDArray[np.float64]]:
        """The stretch [x_start, x_end] [m] of the pass to propagate, ends Hann-ramped over
        ``ramp_length`` [m]; with ``return_taper`` also the ramp, sample by sample [-], as
        :func:`roadvib.stochastic.expected_passage` takes it (:func:`window`)."""
        return window(self, x_start, x_end, ramp_length, return_taper=return_taper)

    def __repr__(self) -> str:
        lines = self.wheel_lines
        on = (
            f"on wheel line y = {lines[0]:g} m"
            if lines.size == 1
            else (f"on {lines.size} wheel lines y = {', '.join(f'{v:g}' for v in lines)} m")
        )
        duration = float(self.time[-1] - self.time[0])
        return (
            f"MovingLoads: {self.n_axles} axle(s) in {self.n_rows} row(s) {on}, "
            f"{self.speed:g} m/s ({3.6 * self.speed:.3g} km/h), {duration:g} s at "
            f"{self.sampling_rate:g} Hz, x = {self.position.min():g} to "
            f"{self.position.max():g} m\n"
            f"  static {', '.join(f'{v / 1e3:.4g}' for v in self.static_force)} kN; "
            f"peak dynamic {', '.join(f'{v / 1e3:.4g}' for v in self.peak_dynamic_force)} kN"
        )


def on_wheel_lines(loads: MovingLoads, track_width: float) -> MovingLoads:
    """Share each load equally between two wheels ``track_width`` apart.

    A pitch-plane vehicle model (quarter car, half car, multi-axle) computes each axle's
    whole contact force; a real vehicle presses it into the road through two wheels, at
    ``y ± track_width / 2`` about the load's line ``y``. Each row becomes two rows with half
    the force (the vehicle's own symmetry: no roll), the one on the larger y first.

    Parameters
    ----------
    loads : MovingLoads
        One row per axle (each on the vehicle's centre line).
    track_width : float
        Lateral distance between the wheel lines [m]; 0 returns ``loads`` unchanged.
    """
    track_width = _checks.non_negative("track_width", track_width, "m")
    if track_width == 0.0:
        return loads
    if loads.n_axles != loads.n_rows:
        raise ValueError("on_wheel_lines needs one row per axle; these loads have wheels already")
    half = 0.5 * track_width
    offsets = loads.track_offset[:, None] + np.array([half, -half])[None, :]
    return replace(
        loads,
        position=np.repeat(loads.position, 2, axis=0),
        force=0.5 * np.repeat(loads.force, 2, axis=0),
        static_force=0.5 * np.repeat(loads.static_force, 2),
        track_offset=offsets.ravel(),
        axle=np.repeat(loads.axle, 2),
        metadata={**loads.metadata, "track_width": track_width},
    )


def hann_taper(loads: MovingLoads, ramp_time: float) -> MovingLoads:
    """Ramp the contact forces in and out with the halves of a Hann window.

    The paper's smoothing (§2.3, Fig. 3): the force history of each axle is multiplied by
    ``w(t) = sin²(π (t - t0) / (2 T))`` over the first ``T = ramp_time`` seconds, by 1 in the
    middle and by the mirror image over the last ``T`` seconds, so the load grows from zero
    instead of appearing as a step. The taper acts on the total force (static + dynamic),
    because it is the sudden appearance of the static load that causes the spurious pulse.

    Parameters
    ----------
    loads : MovingLoads
        The load history to smooth.
    ramp_time : float
        Duration of each ramp [s]; at most half the record length.

    Returns
    -------
    MovingLoads
        A new object with tapered ``force``; positions, speed and ``static_force``
        (the nominal axle loads) are unchanged.
    """
    ramp_time = _checks.positive("ramp_time", ramp_time, "s")
    duration = loads.time[-1] - loads.time[0]
    if 2 * ramp_time > duration * (1 + 1e-12):
        raise ValueError(
            f"ramp_time must be <= half the record length ({duration / 2:g} s), got {ramp_time:g}"
        )
    window = hann_ramp_window(loads.time - loads.time[0], duration, ramp_time)
    return replace(loads, force=loads.force * window[None, :])


def hann_ramp_window(
    t: npt.NDArray[np.float64], duration: float, ramp_time: float
) -> npt.NDArray[np.float64]:
    """Window that rises as half a Hann window over ``ramp_time``, stays 1, and falls again.

    ``t`` runs from 0 to ``duration`` [s]; the result is 0 at both ends and 1 in the middle.
    """
    rise = np.clip(t / ramp_time, 0.0, 1.0)
    fall = np.clip((duration - t) / ramp_time, 0.0, 1.0)
    ramp: npt.NDArray[np.float64] = np.sin(0.5 * np.pi * np.minimum(rise, fall)) ** 2
    return ramp


def crop(loads: MovingLoads, x_start: float, x_end: float) -> MovingLoads:
    """The part of a pass during which every axle is inside [x_start, x_end] [m].

    Propagation cost grows with the length of the loaded path, and a vehicle pass computed
    with full settling carries long stretches of nearly static load far from any receiver.
    Crop to the stretch that matters and ramp the ends in with :func:`hann_taper`, as the
    paper does for its finite model (§2.3): the load then appears smoothly, far away.

    Parameters
    ----------
    loads : MovingLoads
        The pass.
    x_start, x_end : float
        Stretch of road to keep [m], x_start < x_end.

    Raises
    ------
    ValueError
        If fewer than two samples have every axle inside the stretch.
    """
    x_start = float(_checks.finite("x_start", x_start, "m"))
    x_end = float(_checks.finite("x_end", x_end, "m"))
    if not x_end > x_start:
        raise ValueError(f"x_end must be > x_start = {x_start:g} m, got {x_end:g}")
    inside = np.all((loads.position >= x_start) & (loads.position <= x_end), axis=0)
    keep = np.flatnonzero(inside)
    if keep.size < 2:
        raise ValueError(
            f"no part of the pass has every axle in [{x_start:g}, {x_end:g}] m "
            f"(axles span [{loads.position.min():g}, {loads.position.max():g}] m)"
        )
    window = slice(int(keep[0]), int(keep[-1]) + 1)
    return replace(
        loads,
        time=loads.time[window] - loads.time[window.start],
        position=loads.position[:, window],
        force=loads.force[:, window],
    )


def window_loss(loads: MovingLoads, x_start: float, x_end: float) -> float:
    """The largest dynamic force |F - F_static| of the pass while an axle is outside
    [x_start, x_end] [m], as a share of the pass's peak dynamic force [-] (0 for a pass
    without dynamic force): what :func:`window` leaves out."""
    inside = np.all((loads.position >= x_start) & (loads.position <= x_end), axis=0)
    dynamic = np.abs(loads.dynamic_force)
    peak = float(dynamic.max(initial=0.0))
    if not peak > 0:
        return 0.0
    return float(np.max(dynamic[:, ~inside], initial=0.0)) / peak


@overload
def window(
    loads: MovingLoads,
    x_start: float,
    x_end: float,
    ramp_length: float | None = None,
    *,
    return_taper: Literal[False] = False,
) -> MovingLoads: ...


@overload
def window(
    loads: MovingLoads,
    x_start: float,
    x_end: float,
    ramp_length: float | None = None,
    *,
    return_taper: Literal[True],
) -> tuple[MovingLoads, npt.NDArray[np.float64]]: ...


@overload
def window(
    loads: MovingLoads,
    x_start: float,
    x_end: float,
    ramp_length: float | None = None,
    *,
    return_taper: bool,
) -> MovingLoads | tuple[MovingLoads, npt.NDArray[np.float64]]: ...


def window(
    loads: MovingLoads,
    x_start: float,
    x_end: float,
    ramp_length: float | None = None,
    *,
    return_taper: bool = False,
) -> MovingLoads | tuple[MovingLoads, npt.NDArray[np.float64]]:
    """The stretch of a pass to propagate: cropped to [x_start, x_end], ends Hann-ramped.

    A computed pass carries long flat lead-in and lead-out stretches (the vehicle's free
    vibration must settle); propagating them costs time and adds little, since the load is
    far from the receivers there. This keeps the part with every axle inside
    [x_start, x_end] (:func:`crop`) and ramps the loads in and out over ``ramp_length`` at
    each end (:func:`hann_taper`), so they appear and vanish smoothly far away.
    :func:`propagation_stretch` proposes a stretch.

    Parameters
    ----------
    loads : MovingLoads
        The pass.
    x_start, x_end : float
        Stretch of road to keep [m].
    ramp_length : float, optional
        Distance travelled during each ramp [m]; default a quarter of the stretch.
    return_taper : bool
        Also return the ramp that multiplies the forces, one value per sample of the
        windowed loads [-] (0 at both ends, 1 between the ramps): the ``taper`` of
        :func:`roadvib.stochastic.expected_passage`.

    Returns
    -------
    MovingLoads, or (MovingLoads, ndarray of shape (n_time,))
        The windowed loads (time from 0 s at the stretch's first sample); with
        ``return_taper`` the pair ``(windowed, taper)``.

    Warns
    -----
    AccuracyWarning
        When more than :data:`WINDOW_LOSS_WARNING` of the peak dynamic force falls outside
        the stretch (:func:`window_loss`).
    """
    cropped = crop(loads, x_start, x_end)
    lost = window_loss(loads, x_start, x_end)
    if lost > WINDOW_LOSS_WARNING:
        _checks.warn_user(
            f"{100 * lost:.0f} % of the peak dynamic axle load lies outside the propagated "
            f"stretch [{x_start:g}, {x_end:g}] m: widen it",
            _checks.AccuracyWarning,
        )
    if ramp_length is None:
        ramp_length = 0.25 * (x_end - x_start)
    ramp_length = _checks.positive("ramp_length", ramp_length, "m")
    duration = cropped.time[-1] - cropped.time[0]
    ramp_time = min(ramp_length / loads.speed, 0.5 * duration)
    windowed = hann_taper(cropped, ramp_time)
    if not return_taper:
        return windowed
    taper = hann_ramp_window(cropped.time - cropped.time[0], duration, ramp_time)
    taper.setflags(write=False)
    return windowed, taper


def _receiver_positions(receivers: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Receivers as a checked (n, 2) float array [m]."""
    rec = np.atleast_2d(np.asarray(_checks.finite("receivers", receivers, "m"), dtype=float))
    if rec.ndim != 2 or rec.shape[1] != 2 or rec.shape[0] == 0:
        raise ValueError(f"receivers must have shape (n, 2) [m], got {np.shape(receivers)}")
    return rec


def default_approach(loads: MovingLoads, receivers: npt.ArrayLike) -> float:
    """The road a stretch keeps beyond the receivers and the dynamic loads [m]: the larger of
    :data:`APPROACH_LENGTH` and the farthest receiver's distance from its nearest wheel line."""
    rec = _receiver_positions(receivers)
    across = np.abs(rec[:, 1][:, None] - loads.wheel_lines[None, :]).min(axis=1)
    return max(APPROACH_LENGTH, float(across.max()))


def propagation_stretch(
    loads: MovingLoads, receivers: npt.ArrayLike, approach_length: float | None = None
) -> tuple[float, float]:
    """The stretch of road worth propagating for ``receivers`` [m]: (x_start, x_end).

    It holds the receivers' x range and every sample where a row's dynamic force exceeds
    :data:`DYNAMIC_SHARE` of the pass's peak dynamic force, with ``approach_length`` more on
    each side -- the runner's rule (``analysis.approach_length``: the receivers' x ±
    approach), widened to the road's features. Beyond it the loads are static and far
    away: their motion at the receivers is the slow passing bowl of a distant load.

    Parameters
    ----------
    loads : MovingLoads
        The pass.
    receivers : array_like, shape (n, 2)
        Receiver positions (x, y) [m].
    approach_length : float, optional
        Road kept beyond the receivers and the dynamic loads on each side [m]; default the
        larger of :data:`APPROACH_LENGTH` (40 m) and the farthest receiver's distance from
        the nearest wheel line.

    Returns
    -------
    (float, float)
        x_start, x_end [m], clipped to the loads' own extent; pass them to
        :func:`window` with ``ramp_length = approach_length / 2`` (the runner's ramp).
    """
    rec = _receiver_positions(receivers)
    if approach_length is None:
        approach_length = default_approach(loads, rec)
    approach = _checks.non_negative("approach_length", approach_length, "m")
    lo, hi = float(rec[:, 0].min()), float(rec[:, 0].max())
    dynamic = np.abs(loads.dynamic_force)
    peak = float(dynamic.max(initial=0.0))
    if peak > 0:
        where = loads.position[dynamic > DYNAMIC_SHARE * peak]
        lo, hi = min(lo, float(where.min())), max(hi, float(where.max()))
    x_min, x_max = float(loads.position.min()), float(loads.position.max())
    return max(lo - approach, x_min), min(hi + approach, x_max)


def unwindowed_cost(
    loads: MovingLoads, receivers: npt.ArrayLike
) -> tuple[float, tuple[float, float]]:
    """About how many times the work of propagating :func:`propagation_stretch` the whole
    pass costs [-], and that stretch [m].

    The Green's table and the superposition grow with the loaded path length (path points)
    times the record length (frequencies): the ratio is (L T) of the pass over (L T) of the
    stretch, L the loaded length [m] and T the duration [s] (the stretch's with every axle
    inside it, as :func:`crop` keeps it); the padding, the same order for both, is left out.
    """
    x_start, x_end = propagation_stretch(loads, receivers)
    wheelbase = float(np.ptp(loads.position[:, 0]))
    length = float(np.ptp(loads.position))
    duration = float(loads.time[-1] - loads.time[0])
    inner = x_end - x_start
    inner_duration = (inner - wheelbase) / loads.speed
    if not inner_duration > 0:
        return 1.0, (x_start, x_end)
    return max(1.0, length * duration / (inner * inner_duration)), (x_start, x_end)


def warn_unwindowed(loads: MovingLoads, receivers: npt.ArrayLike, what: str = "response") -> None:
    """Warn (:class:`~roadvib.CostWarning`) when propagating the whole of ``loads`` costs
    more than :data:`COST_RATIO_WARNING` times the stretch within the receivers' reach
    (:func:`unwindowed_cost`), saying the cost and the window that avoids it.

    Results are not changed: the whole pass is what was asked, and windowing it changes
    the loads (their ends are ramped) and the record (it is shorter). Loads ramped by hand
    (:func:`hann_taper`) count their ramps as dynamic force, so are not warned about."""
    ratio, (x_start, x_end) = unwindowed_cost(loads, receivers)
    if ratio <= COST_RATIO_WARNING:
        return
    approach = default_approach(loads, receivers)
    _checks.warn_user(
        f"the loads cover x = {float(loads.position.min()):.4g} to "
        f"{float(loads.position.max()):.4g} m ({loads.time[-1] - loads.time[0]:.3g} s), far "
        f"beyond the receivers' reach: this {what} costs about {ratio:.2g} times the time "
        f"and memory of the stretch x = {x_start:.4g} to {x_end:.4g} m that holds the "
        f"receivers and the dynamic loads with {approach:.3g} m more on each side (the work "
        "grows with the loaded length times the record length); window the pass to it "
        f"first: loads.window({x_start:.4g}, {x_end:.4g}, ramp_length={approach / 2:.3g}) "
        "(roadvib.loads.window), or to the road's extent with an approach on each side",
        _checks.CostWarning,
    )
