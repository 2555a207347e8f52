"""Ground motion at receivers: the one data type that crosses from propagation to reception.

Every propagator's ``response`` returns a :class:`GroundMotion`; every metric and standard
takes one. It carries the samples, the receivers' positions and names, and its provenance:
a list of processing steps, each a plain dict, in the order they happened (ObsPy's
``Trace.stats.processing`` is the model), so a result says how it was made.

It converts (:class:`roadvib.interop.Exportable`): ``to_dataframe()``, ``to_xarray()``,
:meth:`GroundMotion.to_obspy`, ``save``/``load``, ``plot()``; :meth:`GroundMotion.select`
picks receivers by row, name, x or y.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.interop import Exportable
from roadvib.interop.selection import name_mask, position_mask

__all__ = ["GroundMotion"]


@dataclass(frozen=True, eq=False)
class GroundMotion(Exportable):
    """Vertical surface motion at fixed receivers, on a uniform time grid.

    Parameters
    ----------
    time : ndarray, shape (n_time,)
        Uniform time grid [s].
    receivers : ndarray, shape (n_receivers, 2)
        Receiver positions (x, y) on the surface [m].
    displacement, velocity, acceleration : ndarray, shape (n_receivers, n_time)
        Vertical motion, **up positive** (z axis up, as a geophone reads it) [m], [m/s],
        [m/s²].
    metadata : dict
        What made it (propagator, options), carried into results.
    names : tuple of str, optional
        Receiver names; default ``r0``, ``r1``, ...
    processing : tuple of dict
        Provenance: the processing steps, oldest first, each ``{"step": name, ...}``.
    """

    time: npt.NDArray[np.float64]
    receivers: npt.NDArray[np.float64]
    displacement: npt.NDArray[np.float64]
    velocity: npt.NDArray[np.float64]
    acceleration: npt.NDArray[np.float64]
    metadata: dict[str, Any] = field(default_factory=dict)
    names: tuple[str, ...] = ()
    processing: tuple[dict[str, Any], ...] = ()

    def __post_init__(self) -> None:
        time = np.asarray(self.time, dtype=float)
        receivers = np.atleast_2d(np.asarray(self.receivers, dtype=float))
        if receivers.shape[-1] != 2:
            raise ValueError(f"receivers must have shape (n, 2) [m], got {receivers.shape}")
        shape = (receivers.shape[0], time.size)
        arrays = {}
        for name in ("displacement", "velocity", "acceleration"):
            arr = np.atleast_2d(np.asarray(getattr(self, name), dtype=float))
            if arr.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
            arrays[name] = arr
        for name, arr in (("time", time), ("receivers", receivers), *arrays.items()):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        names = tuple(str(n) for n in self.names) or tuple(f"r{k}" for k in range(shape[0]))
        if len(names) != shape[0]:
            raise ValueError(f"names must name the {shape[0]} receivers, got {len(names)} names")
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "processing", tuple(dict(p) for p in self.processing))

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return float(self.time[1] - self.time[0])

    @property
    def sampling_rate(self) -> float:
        """Sampling rate [Hz]."""
        return 1.0 / self.dt

    @property
    def n_receivers(self) -> int:
        """Number of receivers."""
        return int(self.receivers.shape[0])

    @property
    def distance(self) -> npt.NDArray[np.float64]:
        """Lateral distance |y| of each receiver from the road axis [m]."""
        distance: npt.NDArray[np.float64] = np.abs(self.receivers[:, 1])
        return distance

    def select(
        self,
        rows: int | slice | Sequence[int] | npt.NDArray[np.integer[Any] | np.bool_] | None = None,
        *,
        names: str | Sequence[str] | None = None,
        x: float | tuple[float, float] | None = None,
        y: float | tuple[float, float] | None = None,
    ) -> GroundMotion:
        """The motion of some receivers, in their order.

        Parameters
        ----------
        rows : slice, int, sequence of int or bool mask, optional
            Rows to keep (default all).
        names : str or sequence of str, optional
            Receiver names, with shell wildcards (``"house*"``, as ObsPy's
            ``select(station=...)``); a name without wildcards must exist.
        x, y : float or (float, float), optional
            Receiver position along / across the road [m]: a number (within 1e-6 m) or a
            ``(low, high)`` range, ends included.

        The criteria combine (all must hold). The metadata and the processing history are
        kept; the selection is appended to it.

        Raises
        ------
        ValueError
            No receiver matches the names or positions asked for, or a name without
            wildcards is not a receiver's (rows alone may select none).
        """
        rows = slice(None) if rows is None else rows
        keep = np.zeros(self.n_receivers, dtype=bool)
        keep[np.arange(self.n_receivers)[rows]] = True
        if names is not None:
            keep &= name_mask(self.names, names)
        if x is not None:
            keep &= position_mask(self.receivers[:, 0], x, "x")
        if y is not None:
            keep &= position_mask(self.receivers[:, 1], y, "y")
        index = np.flatnonzero(keep)
        if names is None and x is None and y is None:
            # rows alone: in the order asked for, and maybe none (an empty distance line)
            index = np.atleast_1d(np.arange(self.n_receivers)[rows])
        elif index.size == 0:
            criteria = {"names": names, "x": x, "y": y}
            asked = ", ".join(f"{k}={v!r}" for k, v in criteria.items() if v is not None)
            raise ValueError(f"no receiver matches {asked} (receivers: {list(self.names)})")
        return GroundMotion(
            self.time,
            self.receivers[index],
            self.displacement[index],
            self.velocity[index],
            self.acceleration[index],
            dict(self.metadata),
            tuple(self.names[k] for k in index),
            (*self.processing, {"step": "select", "receivers": [self.names[k] for k in index]}),
        )

    def to_obspy(self, quantity: str | Sequence[str] = "velocity", *, reference: Any = None) -> Any:
        """The motion as an ObsPy ``Stream``: one ``Trace`` per receiver and quantity.

        Network ``RV``, station the receiver's name as a SEED code (``HOUSE1``, else
        ``R0007``), channel ``<band><H|N|X>Z`` (velocity, acceleration, displacement),
        ``stats.processing`` from :attr:`processing`, the name, quantity, unit and x, y [m]
        in ``stats.roadvib``; see :mod:`roadvib.interop.seismic`. Needs ObsPy
        (``pip install 'roadvib[obspy]'``).

        Parameters
        ----------
        quantity : str or sequence of str
            ``"velocity"`` (default), ``"acceleration"``, ``"displacement"``, several, or
            ``"all"``.
        reference : obspy.UTCDateTime or str, optional
            The clock time [UTC] of t = 0; default 1970-01-01T00:00:00 (ObsPy's epoch).

        Returns an ``obspy.Stream`` (``Any`` to the type checker: ObsPy ships no type
        information).
        """
        from roadvib.interop import seismic

        return seismic.to_stream(self, quantity, reference)

    def __repr__(self) -> str:
        n_time = self.time.size
        duration = float(self.time[-1] - self.time[0]) if n_time > 1 else 0.0
        rate = f"{self.sampling_rate:g} Hz" if n_time > 1 else "one sample"
        lines = [
            f"GroundMotion: {self.n_receivers} receiver(s), {duration:g} s at {rate} "
            f"({n_time} samples from t = {float(self.time[0]):g} s)"
        ]
        shown: list[int | None] = list(range(self.n_receivers))
        if len(shown) > 10:
            shown = [*shown[:5], None, *shown[-4:]]
        width = max((len(self.names[k]) for k in shown if k is not None), default=0)
        for k in shown:
            if k is None:
                lines.append(f"  ... {self.n_receivers - 9} more")
                continue
            x, y = self.receivers[k]
            lines.append(
                f"  {self.names[k]:<{width}}  x = {x:g} m, y = {y:g} m: "
                f"PPV {1e3 * np.max(np.abs(self.velocity[k])):.4g} mm/s, "
                f"peak |u| {1e6 * np.max(np.abs(self.displacement[k])):.4g} µm, "
                f"peak |a| {np.max(np.abs(self.acceleration[k])):.4g} m/s²"
            )
        if self.processing:
            steps = ", ".join(str(p.get("step", "?")) for p in self.processing)
            lines.append(f"  processing: {steps}")
        return "\n".join(lines)

    def with_names(self, names: Iterable[str]) -> GroundMotion:
        """The same motion with these receiver names."""
        return GroundMotion(
            self.time,
            self.receivers,
            self.displacement,
            self.velocity,
            self.acceleration,
            dict(self.metadata),
            tuple(names),
            self.processing,
        )
