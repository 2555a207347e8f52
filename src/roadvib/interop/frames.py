"""Each result type described once -- named fields with their dims and SI units -- and the two
renderings of that description: a tidy pandas ``DataFrame`` (one row per receiver and time
sample, or receiver and band; the unit in each column's name, ``velocity_z_m_s``) and an
xarray ``Dataset`` (named dims and coordinates, ``units`` and ``long_name`` in each
variable's attributes).

The types are read by their attributes (no roadvib type is imported here): the describers
are keyed by class name in :data:`DESCRIBERS`. The columns of each type are listed in
``docs/results.md`` ("From Python").
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from roadvib.interop.optional import require

if TYPE_CHECKING:
    import pandas
    import xarray

__all__ = [
    "DESCRIBERS",
    "Field",
    "Table",
    "describe",
    "to_dataframe",
    "to_xarray",
    "unit_suffix",
]

#: Column-name suffixes of the units roadvib uses (others: :func:`unit_suffix`'s rule).
_SUFFIXES = {
    "m/s²": "m_s2",
    "m/s^2": "m_s2",
    "m/s^1.75": "m_s175",
    "(m)²/Hz": "m2_hz",
    "(m/s)²/Hz": "m2_s2_hz",
    "(m/s²)²/Hz": "m2_s4_hz",
    "m²/s³": "m2_s3",
    "": "",
}


def unit_suffix(unit: str) -> str:
    """The column-name form of a unit: ``"m/s"`` -> ``"m_s"``, ``"m/s²"`` -> ``"m_s2"``,
    ``"(m/s)²/Hz"`` -> ``"m2_s2_hz"``, ``"N"`` -> ``"n"``, ``"Hz"`` -> ``"hz"``."""
    if unit in _SUFFIXES:
        return _SUFFIXES[unit]
    text = unit.replace("²", "2").replace("³", "3").replace("^", "").replace(".", "")
    return re.sub(r"[^0-9a-z]+", "_", text.lower()).strip("_")


def _ascii_unit(unit: str) -> str:
    """The unit as UDUNITS and pint read it (``m/s^2``), for the ``units`` attribute."""
    return unit.replace("²", "^2").replace("³", "^3")


@dataclass(frozen=True)
class Field:
    """One coordinate or variable of a description.

    Parameters
    ----------
    name : str
        Its name in the Dataset (``"velocity"``).
    dims : tuple of str
        Its dims, a subset of its table's, in the table's order.
    values : ndarray
        Its values, of the shape of ``dims``.
    unit : str
        Its SI unit (``"m/s"``), ``""`` for a label or a number without one.
    description : str
        The Dataset's ``long_name``.
    column : str, optional
        Its DataFrame column; default ``name`` and the unit's suffix (``velocity_m_s``).
    """

    name: str
    dims: tuple[str, ...]
    values: npt.ArrayLike
    unit: str = ""
    description: str = ""
    column: str | None = None

    @property
    def column_name(self) -> str:
        if self.column is not None:
            return self.column
        suffix = unit_suffix(self.unit)
        return f"{self.name}_{suffix}" if suffix else self.name


@dataclass(frozen=True)
class Table:
    """A block of a description: its dims (one DataFrame row per combination), the
    coordinates along them and the variables over all of them."""

    dims: tuple[str, ...]
    coords: tuple[Field, ...]
    variables: tuple[Field, ...]


def _ragged(rows: Sequence[Sequence[float]]) -> npt.NDArray[np.float64]:
    """Rows of different lengths as one 2-D float array, NaN past each row's end."""
    out = np.full((len(rows), max(len(r) for r in rows)), np.nan)
    for k, r in enumerate(rows):
        out[k, : len(r)] = r
    return out


def _receiver_coords(names: Sequence[str], receivers: npt.ArrayLike | None = None) -> list[Field]:
    out = [Field("receiver", ("receiver",), np.asarray(names, dtype=str), description="name")]
    if receivers is not None:
        r = np.asarray(receivers)
        out += [
            Field("x", ("receiver",), r[:, 0], "m", "receiver position along the road"),
            Field("y", ("receiver",), r[:, 1], "m", "receiver position across the road"),
        ]
    return out


def _channel_names(names: Sequence[str], n: int) -> list[str]:
    return list(names) if len(names) == n else [str(k) for k in range(n)]


def _two_dims(values: npt.ArrayLike, what: str) -> npt.NDArray[Any]:
    array = np.asarray(values)
    if array.ndim > 2:
        raise ValueError(
            f"{what} has shape {array.shape}: a table holds one or two dims (channels, "
            "frequencies); index it first"
        )
    return array


# -- the describers: type -> ({table name: Table}, attributes) --------------------------------
_QUANTITIES = (
    ("displacement", "m", "vertical displacement, up positive"),
    ("velocity", "m/s", "vertical velocity, up positive"),
    ("acceleration", "m/s²", "vertical acceleration, up positive"),
)


def _motion(m: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    coords = [*_receiver_coords(m.names, m.receivers)]
    coords.append(Field("time", ("time",), m.time, "s", "time"))
    variables = [
        Field(q, ("receiver", "time"), getattr(m, q), unit, text, f"{q}_z_{unit_suffix(unit)}")
        for q, unit, text in _QUANTITIES
    ]
    attrs = {
        "sampling_rate_hz": m.sampling_rate,
        "metadata": _json(m.metadata),
        "processing": _json(list(m.processing)),
    }
    return {"time": Table(("receiver", "time"), tuple(coords), tuple(variables))}, attrs


def _loads(loads: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    dims = ("load", "time")
    coords = (
        Field("load", ("load",), np.arange(loads.n_rows), description="row"),
        Field("label", ("load",), np.asarray(loads.row_labels, dtype=str), description="row"),
        Field("axle", ("load",), loads.axle, description="vehicle axle of the row"),
        Field("y", ("load",), loads.track_offset, "m", "wheel line of the row"),
        Field("static_force", ("load",), loads.static_force, "N", "static load, down positive"),
        Field("time", ("time",), loads.time, "s", "time"),
    )
    variables = (
        Field("position", dims, loads.position, "m", "position along the road x"),
        Field("force", dims, loads.force, "N", "contact force, static + dynamic, down positive"),
    )
    attrs = {"speed_m_s": loads.speed, "metadata": _json(loads.metadata)}
    return {"time": Table(dims, coords, variables)}, attrs


def _profile(p: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    coords = (Field("x", ("x",), p.x, "m", "position along the road"),)
    variables = (Field("z", ("x",), p.z, "m", "elevation, up positive"),)
    return {"profile": Table(("x",), coords, variables)}, {"dx_m": p.dx}


def _band_coords(nominal: npt.ArrayLike, mid: Any = None) -> list[Field]:
    out = [
        Field(
            "band",
            ("band",),
            np.asarray(nominal),
            "Hz",
            "nominal mid-band frequency",
            "band_nominal_hz",
        )
    ]
    if mid is not None:
        ratio = 10.0 ** (3.0 / 10.0)
        out += [
            Field("band_mid", ("band",), mid, "Hz", "exact mid-band frequency", "band_mid_hz"),
            Field(
                "band_lower",
                ("band",),
                mid * ratio ** (-1 / 6),
                "Hz",
                "lower band edge",
                "band_lower_hz",
            ),
            Field(
                "band_upper",
                ("band",),
                mid * ratio ** (1 / 6),
                "Hz",
                "upper band edge",
                "band_upper_hz",
            ),
        ]
    return out


def _bands(b: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    rms = _two_dims(b.rms, "ThirdOctaveBands.rms")
    dims = ("band",) if rms.ndim == 1 else ("receiver", "band")
    coords = _band_coords(b.nominal_frequency, b.mid_frequency)
    if rms.ndim == 2:
        coords = [*_receiver_coords(_channel_names(b.names, rms.shape[0])), *coords]
    variables = [Field("rms", dims, rms, b.unit, "RMS in the band over the record")]
    if b.unit == "m/s":
        with np.errstate(divide="ignore"):
            variables += [
                Field("level", dims, b.level_db, "dB", "band velocity level re 1e-9 m/s"),
                Field(
                    "level_vdb",
                    dims,
                    b.level_vdb,
                    "VdB",
                    "band velocity level re 2.54e-8 m/s",
                    "level_vdb",
                ),
            ]
    return {"bands": Table(dims, tuple(coords), tuple(variables))}, {"unit": b.unit}


def _spectrum(s: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    value = _two_dims(s.value, "SpectrumEstimate.value")
    dims = ("frequency",) if value.ndim == 1 else ("receiver", "frequency")
    coords = [Field("frequency", ("frequency",), s.frequency, "Hz", "frequency")]
    if value.ndim == 2:
        coords = [*_receiver_coords(_channel_names(s.names, value.shape[0])), *coords]
    density = s.unit.endswith("/Hz")
    name, text = ("psd", "power spectral density") if density else ("amplitude", "amplitude")
    variables = (Field(name, dims, value, s.unit, text),)
    return {"spectrum": Table(dims, tuple(coords), variables)}, {"unit": s.unit}


def _transfer(t: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    frf = _two_dims(t.frf, "TransferEstimate.frf")
    dims = ("frequency",) if frf.ndim == 1 else ("receiver", "frequency")
    coords = [Field("frequency", ("frequency",), t.frequency, "Hz", "frequency")]
    if frf.ndim == 2:
        coords = [*_receiver_coords(_channel_names((), frf.shape[0])), *coords]
    variables = (
        Field("frf", dims, frf, description="H1 estimate, response per N (complex)"),
        Field("coherence", dims, np.broadcast_to(t.coherence, frf.shape), "", "coherence"),
    )
    return {"transfer": Table(dims, tuple(coords), variables)}, {}


def _passage(p: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    m = p.mean
    receiver = _receiver_coords(m.names, m.receivers)
    rt, rf, rb = ("receiver", "time"), ("receiver", "frequency"), ("receiver", "band")
    duration = p.bands[0]["duration_s"]
    energy = {q: np.array([b[q] for b in p.bands]) for q in ("mean", "p05", "p95")}
    text = "band energy of one passage (mean square × duration)"
    bands = Table(
        rb,
        (*receiver, *_band_coords(p.bands[0]["band_nominal_hz"])),
        (
            Field("band_energy_mean", rb, energy["mean"], "m²/s", f"expected {text}"),
            Field("band_energy_p05", rb, energy["p05"], "m²/s", f"5 % quantile of the {text}"),
            Field("band_energy_p95", rb, energy["p95"], "m²/s", f"95 % quantile of the {text}"),
            Field(
                "band_velocity",
                rb,
                np.sqrt(energy["mean"] / duration),
                "m/s",
                "RMS velocity in the band of the expected energy over the record",
            ),
        ),
    )
    ppv = {q: np.array([v[q] for v in p.ppv]) for q in ("mean", "p05", "p50", "p95")}
    per_receiver = [
        Field(f"ppv_{q}", ("receiver",), v, "m/s", f"PPV of one passage: {q}")
        for q, v in ppv.items()
    ]
    for name, unit, text in (
        ("peak_displacement", "m", "expected peak displacement"),
        ("wm_event_maximum", "m/s²", "expected Wm event maximum (1 s running RMS)"),
        ("vdv_wb", "m/s^1.75", "expected VDV (Wb)"),
        ("evdv_wb", "m/s^1.75", "eVDV (Wb) of the expected power"),
        ("wb_energy", "m²/s³", "expected energy of the Wb-weighted acceleration"),
        ("event_duration", "s", "event duration of the eVDV"),
        ("fta_peak_rms", "m/s", "expected peak 1 s running RMS velocity"),
    ):
        value = getattr(p, name)
        if value is not None:
            per_receiver.append(Field(name, ("receiver",), np.asarray(value), unit, text))
    rl = ("receiver", "level")
    # each receiver's PPV law has its own number of levels: padded with NaN to one table
    levels, cdf = (_ragged([v[key] for v in p.ppv]) for key in ("levels", "cdf"))
    tables = {
        "bands": bands,
        "receivers": Table(("receiver",), tuple(receiver), tuple(per_receiver)),
        "spectrum": Table(
            rf,
            (*receiver, Field("frequency", ("frequency",), p.frequency, "Hz")),
            (
                Field(
                    "velocity_esd",
                    rf,
                    p.velocity_esd,
                    "m²",
                    "expected energy spectral density E|V(f)|²",
                ),
                Field("esd_p05", rf, p.esd_p05, "m²", "5 % quantile of |V(f)|²"),
                Field("esd_p95", rf, p.esd_p95, "m²", "95 % quantile of |V(f)|²"),
            ),
        ),
        "time": Table(
            rt,
            (*receiver, Field("time", ("time",), m.time, "s", "time")),
            (
                Field("mean_velocity", rt, m.velocity, "m/s", "deterministic pass (smooth road)"),
                Field(
                    "velocity_std",
                    rt,
                    p.velocity_std,
                    "m/s",
                    "standard deviation of the random velocity",
                ),
            ),
        ),
        "ppv_distribution": Table(
            rl,
            (*receiver, Field("level", ("level",), np.arange(levels.shape[1]))),
            (
                Field("ppv_level", rl, levels, "m/s", "PPV level (NaN past a receiver's last)"),
                Field("ppv_cdf", rl, cdf, "", "P(PPV <= level)"),
            ),
        ),
    }
    return tables, {"duration_s": duration}


def _traffic(t: Any) -> tuple[dict[str, Table], dict[str, Any]]:
    n = np.asarray(t.band_velocity_m_s).shape[0]
    receiver = _receiver_coords(_channel_names((), n))
    rb = ("receiver", "band")
    tables = {
        "bands": Table(
            rb,
            (*receiver, *_band_coords(t.band_nominal_hz)),
            (
                Field(
                    "band_velocity",
                    rb,
                    t.band_velocity_m_s,
                    "m/s",
                    "long-term RMS velocity in the band",
                ),
                Field(
                    "band_level",
                    rb,
                    t.band_level_db,
                    "dB",
                    "its level re 1e-9 m/s",
                    "band_level_db",
                ),
            ),
        ),
        "receivers": Table(
            ("receiver",),
            tuple(receiver),
            (
                Field(
                    "rms_velocity",
                    ("receiver",),
                    t.rms_velocity_m_s,
                    "m/s",
                    "long-term RMS velocity",
                ),
                Field(
                    "vdv", ("receiver",), t.vdv_m_s175, "m/s^1.75", "period VDV, overlaps included"
                ),
                Field(
                    "vdv_separate",
                    ("receiver",),
                    t.vdv_separate_m_s175,
                    "m/s^1.75",
                    "period VDV of passages that never overlap",
                ),
                Field(
                    "overlap", ("receiver",), t.overlap, "", "rate × effective duration of a pass"
                ),
            ),
        ),
    }
    return tables, {"period_s": t.period_s, "passages": t.passages}


#: The describer of each result type, by class name.
DESCRIBERS: dict[str, Callable[[Any], tuple[dict[str, Table], dict[str, Any]]]] = {
    "GroundMotion": _motion,
    "MovingLoads": _loads,
    "Profile": _profile,
    "ThirdOctaveBands": _bands,
    "SpectrumEstimate": _spectrum,
    "TransferEstimate": _transfer,
    "PassageStatistics": _passage,
    "TrafficExposure": _traffic,
}


def describe(obj: object) -> tuple[dict[str, Table], dict[str, Any]]:
    """``({table name: Table}, attributes)`` of a result object; the first table is the
    default of :func:`to_dataframe`."""
    for cls in type(obj).__mro__:
        if cls.__name__ in DESCRIBERS:
            return DESCRIBERS[cls.__name__](obj)
    raise TypeError(f"no table description for a {type(obj).__name__}")


def _json(value: object) -> str:
    """``value`` as JSON text for an attribute (netCDF holds strings, not dicts): arrays up
    to 1000 entries as lists, other objects by their type's name."""

    def default(o: object) -> object:
        if isinstance(o, np.ndarray) and o.size <= 1000:
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
        return f"<{type(o).__name__}>"

    return json.dumps(value, default=default)


def _column(field: Field, table: Table, index: npt.NDArray[np.intp]) -> npt.NDArray[Any]:
    values: npt.NDArray[Any] = np.asarray(field.values)
    if field.dims == table.dims:
        return values.reshape(-1)
    (dim,) = field.dims
    column: npt.NDArray[Any] = values[index[table.dims.index(dim)]]
    return column


def to_dataframe(obj: object, table: str | None = None) -> pandas.DataFrame:
    """The tidy DataFrame of ``obj``: one row per combination of a table's dims (receiver and
    time, receiver and band, ...), the coordinates first, the unit in each column's name.

    Parameters
    ----------
    table : str, optional
        Which table, for a type with several (``PassageStatistics``: ``"bands"``,
        ``"receivers"``, ``"spectrum"``, ``"time"``, ``"ppv_distribution"``); default the
        first.

    ``DataFrame.attrs`` holds the object's attributes (sampling rate, metadata, processing)
    and ``units``, the unit of each column.
    """
    pd = require("pandas", f"{type(obj).__name__}.to_dataframe()")
    tables, attrs = describe(obj)
    name = next(iter(tables)) if table is None else table
    if name not in tables:
        raise ValueError(f"table must be one of {sorted(tables)}, got {table!r}")
    t = tables[name]
    shape = tuple(next(np.size(c.values) for c in t.coords if c.dims == (d,)) for d in t.dims)
    index = np.indices(shape).reshape(len(shape), -1)
    fields = [*t.coords, *t.variables]
    frame = pd.DataFrame({f.column_name: _column(f, t, index) for f in fields})
    frame.attrs.update(attrs)
    frame.attrs["units"] = {f.column_name: f.unit for f in fields}
    return frame


def to_xarray(obj: object) -> xarray.Dataset:
    """The xarray Dataset of ``obj``: every table's variables over their named dims, the
    coordinates along them; ``units`` (UDUNITS form, ``m/s^2``) and ``long_name`` in each
    variable's attributes, the object's attributes in the Dataset's."""
    xr = require("xarray", f"{type(obj).__name__}.to_xarray()")
    tables, attrs = describe(obj)
    coords: dict[str, Field] = {}
    variables: dict[str, Field] = {}
    for t in tables.values():
        for f in t.coords:
            coords.setdefault(f.name, f)
        for f in t.variables:
            variables[f.name] = f

    def entry(f: Field) -> tuple[tuple[str, ...], npt.NDArray[Any], dict[str, str]]:
        meta = {"long_name": f.description} if f.description else {}
        if f.unit:
            meta["units"] = _ascii_unit(f.unit)
        return (f.dims, np.asarray(f.values), meta)

    dataset: xarray.Dataset = xr.Dataset(
        {k: entry(f) for k, f in variables.items()},
        coords={k: entry(f) for k, f in coords.items()},
        attrs=attrs,
    )
    return dataset
