"""The methods every result type shares: tables, datasets, files and figures.

A result type derives from :class:`Exportable`; what each type's tables hold is written once
in :mod:`roadvib.interop.frames` (and listed in ``docs/results.md``, "From Python"), its
drawing in :mod:`roadvib.interop.plotting`, its file format in :mod:`roadvib.interop.store`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Self

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr

    from roadvib.atomic import StrPath

__all__ = ["Exportable"]


class Exportable:
    """Mixin of the result types: ``to_dataframe``, ``to_xarray``, ``save``/``load``, ``plot``."""

    __slots__ = ()

    def to_dataframe(self, table: str | None = None) -> pd.DataFrame:
        """A tidy ``pandas.DataFrame``: one row per receiver and time sample (or receiver and
        band, load row and time sample, ...), coordinates first, the SI unit in each
        column's name (``time_s``, ``velocity_z_m_s``); ``DataFrame.attrs`` holds the
        metadata and ``units``. Needs pandas (``pip install 'roadvib[pandas]'``).

        Parameters
        ----------
        table : str, optional
            For a type with several tables (``PassageStatistics``: ``"bands"``,
            ``"receivers"``, ``"spectrum"``, ``"time"``, ``"ppv_distribution"``;
            ``TrafficExposure``: ``"bands"``, ``"receivers"``), which one; default the first.
        """
        from roadvib.interop import frames

        return frames.to_dataframe(self, table)

    def to_xarray(self) -> xr.Dataset:
        """An ``xarray.Dataset``: named dims (``receiver``, ``time``, ``band``,
        ``frequency``) and coordinates (receiver names, x and y [m], time [s], ...), the
        unit in each variable's ``units`` attribute (UDUNITS form, ``m/s^2``) and the
        metadata and processing history as JSON text in the Dataset's attributes, so
        ``to_netcdf`` writes it. Needs xarray (``pip install 'roadvib[xarray]'``)."""
        from roadvib.interop import frames

        return frames.to_xarray(self)

    def save(self, path: StrPath) -> Path:
        """Write this object to ``path`` (numpy ``.npz`` with a JSON header, added suffix
        ``.npz`` when missing), atomically; :meth:`load` reads it back with bit-identical
        arrays and equal metadata. Returns the path written."""
        from roadvib.interop import store

        return store.save_object(path, self)

    @classmethod
    def load(cls, path: StrPath) -> Self:
        """The object saved in ``path`` by :meth:`save` (a file of another type is refused,
        naming it)."""
        from roadvib.interop import store

        return store.load_object(path, cls)

    def plot(self, ax: Any = None, **options: Any) -> Any:
        """Draw it as the report does and return the matplotlib axes.

        Without ``ax``: a new figure, one panel per receiver (per load row); with an
        ``Axes``: every receiver on it, labelled by name; with a sequence of axes: one
        receiver on each. ``options`` are the type's (``quantity=``, ``kind=`` for a
        GroundMotion, ``kind=`` for a PassageStatistics) or matplotlib line properties.
        (``ax`` and the result are ``Axes``, a sequence or an array of them: ``Any`` to
        the type checker, as :func:`matplotlib.pyplot.subplots` gives them.)
        """
        from roadvib.interop import plotting

        return plotting.plot(self, ax, **options)
