"""The per-axes drawing shared by the report's figures and the result types' ``.plot``.

One line on one matplotlib axes from plain arrays, with the report's scale, units, axis
labels and limits: :func:`profile_line` (a road profile), :func:`axle_force_line` (a load
row's dynamic force), :func:`time_history_line` (a receiver's displacement, velocity or
acceleration), :func:`fourier_spectrum_line` (the modulus of a transient's Fourier
transform), :func:`band_level_line` (1/3-octave band levels), :func:`expected_spectrum_line`
and :func:`ppv_distribution_line` (a rough road's passage statistics), :func:`spectrum_line`
(a spectrum estimate or a transfer function's modulus). A line style (colour, line style,
marker) is passed through as matplotlib keywords, any alias (``ms`` or ``markersize``).

``roadvib.report.figures`` lays out a report's figures around these lines (one panel per
receiver, one line per case, the legend below, the title), drawing from ``data.npz``;
:mod:`roadvib.interop.plotting` draws an object's ``.plot(ax=None)`` with them. So a report's
panel and the ``.plot`` of the same object are the same lines (``tests/test_figures_shared.py``).

A long line is drawn through :func:`decimate_for_drawing` where ``max_points`` is given (the
report: :data:`DRAWN_POINTS`; ``.plot``: every sample unless asked): the minimum and maximum
of each of ~1000 stretches, finer than a pixel of the axes, so the drawn line looks the same
and keeps its peaks. The arrays themselves are not touched.

matplotlib is not imported here: the functions use the axes they are given.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.lines import Line2D

__all__ = [
    "DRAWN_POINTS",
    "FLOOR_BAND",
    "LOAD_SPAN_MARGIN",
    "QUANTITY_SCALES",
    "active_span",
    "axle_force_line",
    "band_level_line",
    "decimate_for_drawing",
    "expected_spectrum_line",
    "floor_band",
    "fourier_spectrum",
    "fourier_spectrum_line",
    "label_bottom_only",
    "ppv_distribution_line",
    "profile_line",
    "spectrum_line",
    "time_history_line",
]

#: Most points drawn per line: 2 per stretch, ~1000 stretches across ~650 px of axes.
DRAWN_POINTS = 2000
#: Each quantity's scale, unit and symbol in the figures (the report's: mm/s, µm).
QUANTITY_SCALES: dict[str, tuple[float, str, str]] = {
    "velocity": (1e3, "mm/s", "v_z"),
    "displacement": (1e6, "µm", "u_z"),
    "acceleration": (1.0, "m/s²", "a_z"),
}
#: The band where floors resonate, shaded in the spectra [Hz].
FLOOR_BAND = (5.0, 30.0)
#: Room shown before and after the stretch where the loads change [m].
LOAD_SPAN_MARGIN = 5.0
#: The group id of the shaded floor band (drawn once per axes).
_FLOOR_BAND_GID = "roadvib-floor-band"


# -- decimation --------------------------------------------------------------------------------
def decimate_for_drawing(
    x: ArrayLike,
    y: ArrayLike,
    max_points: int = DRAWN_POINTS,
    *,
    shown: tuple[float, float] | None = None,
) -> tuple[NDArray[Any], NDArray[Any]]:
    """The points of the line (``x``, ``y``) to draw: at most ``max_points`` in view.

    A longer line is cut into ``(max_points - 2) // 2`` stretches of consecutive samples and
    each stretch keeps its minimum and maximum, in their order, plus the first and the last
    sample: the line keeps its extent, its peaks (the maximum and the minimum of ``y``
    exactly) and its look wherever a stretch is narrower than a pixel. For drawing only.

    Parameters
    ----------
    x, y : array_like
        The line's abscissae and values (1-D, same length; any unit).
    max_points : int
        Most points kept of the samples in view (at least 4).
    shown : (float, float), optional
        The range of ``x`` the axes show (default: all of it). The samples before and
        after it, out of view, keep their first and last sample, minimum and maximum only.

    Returns
    -------
    x, y : numpy.ndarray
        The kept points, in their order (the arrays themselves when there are few).
    """
    x, y = np.asarray(x), np.asarray(y)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"x and y must be 1-D of one length, got {x.shape} and {y.shape}")
    if max_points < 4:
        raise ValueError(f"max_points must be >= 4, got {max_points}")
    if shown is not None:
        inside = np.flatnonzero((x >= shown[0]) & (x <= shown[1]))
        if inside.size == 0:
            return _min_max(x, y, 4)
        pieces = [
            slice(0, inside[0]),
            slice(inside[0], inside[-1] + 1),
            slice(inside[-1] + 1, None),
        ]
        kept = [_min_max(x[p], y[p], max_points if p.start == inside[0] else 4) for p in pieces]
        return np.concatenate([k[0] for k in kept]), np.concatenate([k[1] for k in kept])
    return _min_max(x, y, max_points)


def _min_max(
    x: NDArray[Any], y: NDArray[Any], max_points: int
) -> tuple[NDArray[Any], NDArray[Any]]:
    """:func:`decimate_for_drawing` of a line seen whole."""
    n = y.size
    if n <= max_points:
        return x, y
    size = -(-n // ((max_points - 2) // 2))  # samples a stretch (ceil)
    stretches = -(-n // size)  # the last one is padded with the last value, to ``size``
    padded = np.concatenate([y, np.full(stretches * size - n, y[-1])]).reshape(stretches, size)
    start = np.arange(stretches) * size
    # argmin/argmax give the first occurrence, so a padded value is never chosen over y[-1]
    kept = np.concatenate(
        [[0, n - 1], start + padded.argmin(axis=1), start + padded.argmax(axis=1)]
    )
    kept = np.unique(kept)
    return x[kept], y[kept]


def _points(
    x: ArrayLike,
    y: ArrayLike,
    max_points: int | None,
    shown: tuple[float, float] | None = None,
) -> tuple[NDArray[Any], NDArray[Any]]:
    """The line's points as drawn: all of them, or decimated to ``max_points``."""
    x, y = np.asarray(x), np.asarray(y)
    return (x, y) if max_points is None else decimate_for_drawing(x, y, max_points, shown=shown)


# -- the axes' furniture ------------------------------------------------------------------------
def _style(defaults: dict[str, Any], style: dict[str, Any]) -> dict[str, Any]:
    """``defaults`` overridden by ``style``, aliases resolved (``ms`` and ``markersize``)."""
    from matplotlib import cbook
    from matplotlib.lines import Line2D

    return {**cbook.normalize_kwargs(defaults, Line2D), **cbook.normalize_kwargs(style, Line2D)}


def _label(ax: Axes, text: str, name: str | None, overlay: bool) -> None:
    """The y label ``text``, prefixed by the panel's ``name`` (``"3 m: v_z [mm/s]"``) unless
    several names share the axes (``overlay``: the legend names them)."""
    ax.set_ylabel(text if (name is None or overlay) else f"{name}: {text}")


def floor_band(ax: Axes) -> None:
    """Shade :data:`FLOOR_BAND` (5-30 Hz, where floors resonate) on ``ax``, once."""
    if not any(p.get_gid() == _FLOOR_BAND_GID for p in ax.patches):
        ax.axvspan(*FLOOR_BAND, color="0.9", zorder=0, gid=_FLOOR_BAND_GID)


def label_bottom_only(axes: Sequence[Axes]) -> None:
    """The x label on the last (bottom) of panels stacked on one x axis only."""
    for ax in list(axes)[:-1]:
        ax.set_xlabel("")


def active_span(
    position: ArrayLike, dynamic_force: ArrayLike, margin: float = LOAD_SPAN_MARGIN
) -> tuple[float, float] | None:
    """The stretch of road [m] where loads change, ``margin`` [m] added at each end.

    Where a row's dynamic force exceeds 1e-3 of the largest of all rows, its positions;
    ``None`` where no force changes (the lead-in and lead-out of a pass, where the vehicle
    settles, are left out of the view, not of the data).

    Parameters
    ----------
    position, dynamic_force : array_like, shape (n_rows, n_time)
        The rows' positions [m] and dynamic forces [N].
    margin : float
        Room before and after the stretch [m].
    """
    dynamic = np.abs(np.atleast_2d(np.asarray(dynamic_force, dtype=float)))
    active = dynamic > 1e-3 * dynamic.max(initial=0.0)
    if not active.any():
        return None
    where = np.atleast_2d(np.asarray(position, dtype=float))[active]
    return float(where.min()) - margin, float(where.max()) + margin


# -- lines --------------------------------------------------------------------------------------
def profile_line(
    ax: Axes, x: ArrayLike, z: ArrayLike, *, max_points: int | None = None, **style: Any
) -> Line2D:
    """The road profile: elevation z [m], drawn in mm, against x [m]; the axes end where
    the profile does."""
    px, pz = _points(x, z, max_points)
    (line,) = ax.plot(px, pz * 1e3, **style)
    ax.set_xlabel("position along the road x [m]")
    ax.set_ylabel("elevation z [mm]")
    ax.margins(x=0)
    return line


def axle_force_line(
    ax: Axes,
    position: ArrayLike,
    dynamic_force: ArrayLike,
    *,
    name: str | None = None,
    overlay: bool = False,
    max_points: int | None = None,
    shown: tuple[float, float] | None = None,
    **style: Any,
) -> Line2D:
    """A load row's dynamic force [N], drawn in kN, against its position x [m].

    ``shown``: the stretch of road [m] the axes show (:func:`active_span`); it sets no
    limit here, it tells the decimation what is in view.
    """
    x, force = _points(position, dynamic_force, max_points, shown)
    (line,) = ax.plot(x, force / 1e3, **style)
    ax.set_xlabel("axle position x [m]")
    _label(ax, "dynamic [kN]", name, overlay)
    return line


def time_history_line(
    ax: Axes,
    time: ArrayLike,
    values: ArrayLike,
    quantity: str = "velocity",
    *,
    name: str | None = None,
    overlay: bool = False,
    max_points: int | None = None,
    **style: Any,
) -> Line2D:
    """A receiver's ``quantity`` (``"velocity"`` [m/s], ``"displacement"`` [m],
    ``"acceleration"`` [m/s²]) against time [s], drawn in the report's unit (mm/s, µm,
    m/s²); the axes end where the time history does."""
    if quantity not in QUANTITY_SCALES:
        raise ValueError(f"quantity must be one of {sorted(QUANTITY_SCALES)}, got {quantity!r}")
    scale, unit, symbol = QUANTITY_SCALES[quantity]
    t, v = _points(time, np.asarray(values) * scale, max_points)
    (line,) = ax.plot(t, v, **_style({"lw": 0.9}, style))
    ax.set_xlabel("time t [s]")
    _label(ax, f"{symbol} [{unit}]", name, overlay)
    ax.margins(x=0)
    return line


def fourier_spectrum(
    time: ArrayLike, velocity: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(f [Hz], |V(f)| [m]): |V(f)| = |DFT| Δt, the modulus of the continuous Fourier
    transform of a transient velocity [m/s] sampled at ``time`` [s] (uniform), along the
    last axis."""
    t = np.asarray(time, dtype=float)
    v = np.asarray(velocity, dtype=float)
    step = float(t[1] - t[0])
    frequency = np.fft.rfftfreq(v.shape[-1], step).astype(np.float64)
    return frequency, np.abs(np.fft.rfft(v, axis=-1)) * step


def fourier_spectrum_line(
    ax: Axes,
    time: ArrayLike,
    velocity: ArrayLike,
    *,
    name: str | None = None,
    overlay: bool = False,
    **style: Any,
) -> Line2D:
    """|V(f)| [m] (:func:`fourier_spectrum`) of a transient velocity [m/s] against
    frequency [Hz] up to 100 Hz (or the Nyquist frequency), log axis, 5-30 Hz shaded (the
    report's "spectra" view)."""
    f, spectrum = fourier_spectrum(time, velocity)
    (line,) = ax.semilogy(f, spectrum, **_style({"lw": 0.9}, style))
    floor_band(ax)
    ax.set_xlabel("frequency f [Hz]  (shaded: 5–30 Hz, where floors resonate)")
    nyquist = 0.5 / float(np.diff(np.asarray(time, dtype=float)[:2])[0])
    ax.set_xlim(0, 100.0 if nyquist > 100.0 * (1 - 1e-9) else nyquist)  # a time step's round-off
    _label(ax, "|V(f)| [m]", name, overlay)
    return line


def band_level_line(
    ax: Axes,
    nominal: ArrayLike,
    level_db: ArrayLike,
    *,
    name: str | None = None,
    overlay: bool = False,
    unit: str = "dB re 1e-9 m/s",
    symbol: str = "L_v",
    **style: Any,
) -> Line2D:
    """1/3-octave band levels [dB re 1e-9 m/s] (or values in ``unit``) against the nominal
    mid frequency [Hz], log axis, markers at the bands."""
    (line,) = ax.semilogx(nominal, level_db, **_style({"marker": "o", "ms": 3}, style))
    ax.set_xlabel("1/3-octave band mid frequency [Hz]")
    _label(ax, f"{symbol} [{unit}]", name, overlay)
    ax.margins(x=0.02)
    return line


def expected_spectrum_line(
    ax: Axes,
    frequency: ArrayLike,
    esd: ArrayLike,
    p05: ArrayLike,
    p95: ArrayLike,
    *,
    name: str | None = None,
    overlay: bool = False,
    **style: Any,
) -> Line2D:
    """The root of the expected |V(f)|² [m] against frequency [Hz], log axis, with its
    5-95 % band shaded in the line's colour and 5-30 Hz shaded (the rough road's view)."""
    f = np.asarray(frequency)
    (line,) = ax.semilogy(f, np.sqrt(esd), **_style({"lw": 0.9}, style))
    ax.fill_between(f, np.sqrt(p05), np.sqrt(p95), color=line.get_color(), alpha=0.2, lw=0)
    floor_band(ax)
    ax.set_xlabel("frequency f [Hz]  (line: root of the expected |V|², band: 5-95 %)")
    _label(ax, "|V(f)| [m]", name, overlay)
    return line


def ppv_distribution_line(
    ax: Axes,
    levels: ArrayLike,
    cdf: ArrayLike,
    expected: float | None = None,
    *,
    name: str | None = None,
    overlay: bool = False,
    **style: Any,
) -> Line2D:
    """P(PPV <= v) against v [m/s], drawn in mm/s, from 0 to 1; the expected PPV [m/s]
    dotted in the line's colour."""
    (line,) = ax.plot(np.asarray(levels) * 1e3, cdf, **style)
    if expected is not None:
        ax.axvline(expected * 1e3, ls=":", color=line.get_color())
    ax.set_ylim(0, 1)
    ax.set_xlabel("PPV v [mm/s]  (dotted: the expected PPV)")
    _label(ax, "P(PPV <= v)", name, overlay)
    return line


def spectrum_line(
    ax: Axes,
    frequency: ArrayLike,
    value: ArrayLike,
    unit: str,
    *,
    symbol: str = "",
    name: str | None = None,
    overlay: bool = False,
    **style: Any,
) -> Line2D:
    """A spectrum (an amplitude [unit], a PSD [unit²/Hz], a transfer function's modulus
    ``|H|`` [-]) against frequency [Hz], log-log; the 0 Hz bin is left out. ``symbol``
    heads the y label (``"|H| [-]"``)."""
    f = np.asarray(frequency)
    keep = f > 0
    (line,) = ax.loglog(f[keep], np.asarray(value)[keep], **_style({"lw": 0.9}, style))
    ax.set_xlabel("frequency f [Hz]")
    _label(ax, f"{symbol} [{unit}]".strip(), name, overlay)
    return line
