"""The result types' ``.plot(ax=None)``: each object drawn as the report draws it.

The lines come from :mod:`roadvib.interop.drawing`, the per-axes drawing that the report's
figures (``roadvib.report.figures``) call as well: a figure of the report is these lines,
one per case, with the report's legend and layout, drawn from ``data.npz``; ``.plot`` draws
the same lines from the object. :func:`plot` is an object's ``.plot(ax=None)``. Without
``ax`` it makes a figure with one panel per receiver (per load row), as the report stacks
them, and returns the axes (one ``Axes``, or an array of them as ``plt.subplots`` does);
with an ``Axes`` it draws every receiver on it, labelled by name; with a sequence of axes,
one receiver on each.

Every sample is drawn unless ``max_points`` is given (the report draws
:data:`~roadvib.interop.drawing.DRAWN_POINTS`, its peaks kept: pass that to get the
report's lines exactly).

matplotlib is imported when a figure is made: with ``ax`` given, only the axes are used.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roadvib.interop.drawing import (
    FLOOR_BAND,
    QUANTITY_SCALES,
    active_span,
    axle_force_line,
    band_level_line,
    expected_spectrum_line,
    fourier_spectrum_line,
    label_bottom_only,
    ppv_distribution_line,
    profile_line,
    spectrum_line,
    time_history_line,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "FLOOR_BAND",
    "MAX_PANELS",
    "axle_force_line",
    "band_level_line",
    "expected_spectrum_line",
    "fourier_spectrum_line",
    "plot",
    "ppv_distribution_line",
    "profile_line",
    "spectrum_line",
    "time_history_line",
]

#: Most panels :func:`plot` makes by itself (more receivers: ``select`` some, or pass ``ax``).
MAX_PANELS = 12


# -- objects ---------------------------------------------------------------------------------
def _axes(
    ax: Any, n: int, what: str, height: float = 2.6
) -> tuple[list[Axes], Any, bool, Figure | None]:
    """(list of n axes to draw on, what to return, whether they are one overlay, the
    figure made here or None). ``ax``: None, one Axes, or a sequence (array) of n."""
    if ax is None:
        if n > MAX_PANELS:
            raise ValueError(
                f"{n} {what}s would make {n} panels (at most {MAX_PANELS}): select some "
                "(.select(...)) or pass ax= to draw them on one axes"
            )
        import matplotlib.pyplot as plt

        fig, grid = plt.subplots(n, 1, figsize=(7, height * n), sharex=True, squeeze=False)
        column = grid[:, 0]
        return list(column), (column[0] if n == 1 else column), False, fig
    if hasattr(ax, "plot"):
        return [ax] * n, ax, n > 1, None
    axes = list(np.ravel(np.asarray(ax, dtype=object)))
    if len(axes) != n:
        raise ValueError(f"ax must be one Axes or {n} of them (one per {what}), got {len(axes)}")
    return axes, ax, False, None


def _finish(axes: Sequence[Axes], overlay: bool, made: Figure | None) -> None:
    """A legend on an overlay; on a figure made here (``made``), the x label on the bottom
    panel only (the panels share the axis) and the report's tight layout."""
    if overlay:
        axes[0].legend(fontsize=8)
    if made is not None:
        label_bottom_only(axes)
        made.tight_layout()


def _rows(values: ArrayLike) -> NDArray[Any]:
    return np.atleast_2d(np.asarray(values))


def _plot_profile(p: Any, ax: Any = None, *, max_points: int | None = None, **style: Any) -> Any:
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7, 3))
    profile_line(ax, p.x, p.z, max_points=max_points, **style)
    return ax


def _plot_loads(loads: Any, ax: Any = None, *, max_points: int | None = None, **style: Any) -> Any:
    axes, out, overlay, made = _axes(ax, loads.n_rows, "load row")
    dynamic = loads.dynamic_force
    shown = active_span(loads.position, dynamic)  # the report's view: where loads change
    for j, a in enumerate(axes):
        label = loads.row_labels[j]
        axle_force_line(
            a,
            loads.position[j],
            dynamic[j],
            name=label,
            overlay=overlay,
            max_points=max_points,
            shown=shown,
            label=label,
            **style,
        )
    if made is not None and shown is not None:
        axes[-1].set_xlim(*shown)
    _finish(axes, overlay, made)
    return out


def _plot_motion(
    m: Any,
    ax: Any = None,
    *,
    quantity: str = "velocity",
    kind: str = "time",
    max_points: int | None = None,
    **style: Any,
) -> Any:
    if quantity not in QUANTITY_SCALES:
        raise ValueError(f"quantity must be one of {sorted(QUANTITY_SCALES)}, got {quantity!r}")
    if kind not in ("time", "spectrum"):
        raise ValueError(f"kind must be 'time' or 'spectrum', got {kind!r}")
    axes, out, overlay, made = _axes(ax, m.n_receivers, "receiver")
    for k, a in enumerate(axes):
        options = {"name": m.names[k], "overlay": overlay, "label": m.names[k], **style}
        if kind == "time":
            values = getattr(m, quantity)[k]
            time_history_line(a, m.time, values, quantity, max_points=max_points, **options)
        else:
            fourier_spectrum_line(a, m.time, m.velocity[k], **options)
    _finish(axes, overlay, made)
    return out


def _channel_names(obj: Any, n: int) -> list[str]:
    names = list(getattr(obj, "names", ()) or ())
    return names if len(names) == n else [str(k) for k in range(n)]


def _plot_bands(b: Any, ax: Any = None, **style: Any) -> Any:
    velocity = b.unit == "m/s"
    with np.errstate(divide="ignore"):
        values = _rows(b.level_db if velocity else b.rms)
    names = _channel_names(b, values.shape[0])
    axes, out, overlay, made = _axes(ax, values.shape[0], "receiver")
    unit, symbol = ("dB re 1e-9 m/s", "L_v") if velocity else (b.unit, "RMS")
    for k, a in enumerate(axes):
        band_level_line(
            a,
            b.nominal_frequency,
            values[k],
            name=names[k],
            overlay=overlay,
            unit=unit,
            symbol=symbol,
            label=names[k],
            **style,
        )
    _finish(axes, overlay, made)
    return out


def _spectra(
    values: NDArray[Any],
    frequency: ArrayLike,
    unit: str,
    symbol: str,
    names: list[str],
    ax: Any,
    what: str,
    style: dict[str, Any],
) -> Any:
    """One spectrum line per row of ``values`` (a panel, or one overlay, each)."""
    axes, out, overlay, made = _axes(ax, values.shape[0], what)
    for k, a in enumerate(axes):
        spectrum_line(
            a,
            frequency,
            values[k],
            unit,
            symbol=symbol,
            name=names[k],
            overlay=overlay,
            label=names[k],
            **style,
        )
    _finish(axes, overlay, made)
    return out


def _plot_spectrum(s: Any, ax: Any = None, **style: Any) -> Any:
    values = _rows(s.value)
    names = _channel_names(s, values.shape[0])
    return _spectra(values, s.frequency, s.unit, "", names, ax, "receiver", style)


def _plot_transfer(t: Any, ax: Any = None, **style: Any) -> Any:
    values = _rows(np.abs(t.frf))
    names = _channel_names(t, values.shape[0])
    return _spectra(values, t.frequency, "response/N", "|H|", names, ax, "channel", style)


def _plot_passage(p: Any, ax: Any = None, *, kind: str = "spectrum", **style: Any) -> Any:
    if kind not in ("spectrum", "ppv"):
        raise ValueError(f"kind must be 'spectrum' or 'ppv', got {kind!r}")
    names = list(p.mean.names)
    axes, out, overlay, made = _axes(ax, len(names), "receiver")
    for k, a in enumerate(axes):
        options = {"name": names[k], "overlay": overlay, "label": names[k], **style}
        if kind == "spectrum":
            expected_spectrum_line(
                a, p.frequency, p.velocity_esd[k], p.esd_p05[k], p.esd_p95[k], **options
            )
        else:
            ppv = p.ppv[k]
            ppv_distribution_line(a, ppv["levels"], ppv["cdf"], ppv["mean"], **options)
    _finish(axes, overlay, made)
    return out


def _plot_traffic(t: Any, ax: Any = None, **style: Any) -> Any:
    levels = _rows(t.band_level_db)
    axes, out, overlay, made = _axes(ax, levels.shape[0], "receiver")
    for k, a in enumerate(axes):
        band_level_line(
            a,
            t.band_nominal_hz,
            levels[k],
            name=str(k),
            overlay=overlay,
            label=f"receiver {k}",
            **style,
        )
    _finish(axes, overlay, made)
    return out


_PLOTS: dict[str, Callable[..., Any]] = {
    "Profile": _plot_profile,
    "MovingLoads": _plot_loads,
    "GroundMotion": _plot_motion,
    "ThirdOctaveBands": _plot_bands,
    "SpectrumEstimate": _plot_spectrum,
    "TransferEstimate": _plot_transfer,
    "PassageStatistics": _plot_passage,
    "TrafficExposure": _plot_traffic,
}


def plot(obj: Any, ax: Any = None, **options: Any) -> Any:
    """Draw a result object (module docstring); return the axes drawn on.

    Parameters
    ----------
    obj : Profile, MovingLoads, GroundMotion, ThirdOctaveBands, SpectrumEstimate,
        TransferEstimate, PassageStatistics or TrafficExposure
        What to draw.
    ax : matplotlib Axes, sequence of Axes, or None
        Where: None makes a figure (one panel per receiver or load row), one Axes takes
        them all (labelled, with a legend), a sequence one each.
    **options
        ``quantity`` (``"velocity"``, ``"displacement"``, ``"acceleration"``) and ``kind``
        (``"time"``, ``"spectrum"``) for a GroundMotion; ``kind`` (``"spectrum"``,
        ``"ppv"``) for a PassageStatistics; ``max_points`` (int: the most points drawn a
        line, peaks kept, as the report draws; default every sample) for a Profile,
        MovingLoads or a GroundMotion's time histories; any other is a matplotlib line
        property (``color="k"``).

    Returns
    -------
    matplotlib Axes or numpy.ndarray of Axes
        One Axes, or an array of them as ``plt.subplots`` returns, or the ``ax`` given.
    """
    for cls in type(obj).__mro__:
        if cls.__name__ in _PLOTS:
            return _PLOTS[cls.__name__](obj, ax, **options)
    raise TypeError(f"no drawing for a {type(obj).__name__}")
