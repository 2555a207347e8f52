"""Assessments of reception metrics against published vibration guideline values.

Each standard is **data** -- a table of guideline values with its edition and citation, stored
as TOML in ``roadvib/data/standards/`` -- plus one function that applies it and returns an
:class:`Assessment`. Every function takes ``table=``: a mapping with the same layout or a path
to a TOML file, so a user can supply a table checked against the standard's text.

The shipped tables were compiled from memory and then checked value by value against
public secondary sources (``[[sources]]`` and ``[[checks]]`` in each file,
``docs/standards_sources.md``): a verdict's explanation says "checked against secondary
sources" where two independent sources confirm the limit it used, and "unverified value"
where they do not. Verify against the standards' texts before relying on a verdict.

Values at the API are SI (m/s, m/s², m/s^1.75); the FTA criteria are levels in VdB. Tables
store the unit in the key name (``ppv_mm_s``, ``limits_mm_s2``).

The verdict functions take arrays as well as scalars: :func:`din4150_3`, :func:`uni9916`,
:func:`bs7385_2`, :func:`iso2631_2`, :func:`bs6472_1` and :func:`fta` broadcast their numbers
(a PPV per receiver against a dominant frequency per receiver, as numpy broadcasts) and return
one :class:`Assessment` whose numbers and texts are arrays of the broadcast shape (its
elements, ``assessment[i]``, are what the scalar call gives); the categories (building line,
period, land use) are one value per call. :func:`uni9614` judges the events of one period:
its array is those events, and it returns one verdict.

Standards: DIN 4150-3 and UNI 9916 (structural damage, short-term), BS 7385-2 (cosmetic
damage, transient), UNI 9614:2017 (human response in buildings, on the ISO 2631-2:2003
measurand; ISO 2631-2:2003 itself gives no limits and is reported as "no limit"),
BS 6472-1:2008 (VDV), FTA (ground-borne vibration impact).
"""

from __future__ import annotations

import copy
import functools
import logging
import os
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib import _checks
from roadvib.motion import GroundMotion
from roadvib.reception import metrics
from roadvib.reception.signals import Signal
from roadvib.reception.verdicts import (
    NO_LIMIT,
    Assessment,
    assessment_of,
    checked_values,
    format_table,
    verdict_of,
)

__all__ = [
    "NO_LIMIT",
    "Assessment",
    "bs6472_1",
    "bs7385_2",
    "din4150_3",
    "format_table",
    "fta",
    "fta_velocity_level",
    "iso2631_2",
    "load_table",
    "uni9614",
    "uni9614_event_maximum",
    "uni9916",
]

logger = logging.getLogger(__name__)

#: A guideline table: a shipped name, a TOML file or a parsed mapping.
TableSource = str | os.PathLike[str] | Mapping[str, Any]

_SHIPPED = {
    "din4150_3": "din4150_3.toml",
    "uni9916": "uni9916.toml",
    "bs7385_2": "bs7385_2.toml",
    "uni9614": "uni9614.toml",
    "iso2631_2": "iso2631_2.toml",
    "bs6472_1": "bs6472_1.toml",
    "fta": "fta.toml",
}


def _first_below(name: str, value: npt.NDArray[np.float64], low: float) -> str:
    """' , got 0.5 Hz' (scalar) or '; element 3 is 0.5 Hz' (array) for a value below low."""
    if value.ndim == 0:
        return f", got {float(value):.3g} Hz"
    k = int(np.flatnonzero((value < low).ravel())[0])
    return f"; {name} element {k} is {value.ravel()[k]:.3g} Hz"


# --------------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------------


@functools.cache
def _shipped_table(name: str) -> dict[str, Any]:
    """A shipped table, parsed once per process (a verdict was 5 ms of TOML parsing)."""
    resource = resources.files("roadvib") / "data" / "standards" / _SHIPPED[name]
    table: dict[str, Any] = tomllib.loads(resource.read_text(encoding="utf-8"))
    return table


def load_table(source: TableSource) -> dict[str, Any]:
    """Load a guideline table.

    Parameters
    ----------
    source : str, Path or Mapping
        A shipped table name ("din4150_3", "uni9916", "bs7385_2", "uni9614", "iso2631_2",
        "bs6472_1", "fta"), a path to a TOML file with the same layout, or an already-parsed
        mapping.

    Returns
    -------
    dict
        The table. It must carry ``standard`` and ``citation`` keys.
    """
    if isinstance(source, Mapping):
        table = dict(source)
    elif isinstance(source, str) and source in _SHIPPED:
        table = copy.deepcopy(_shipped_table(source))  # the caller's own copy
    else:
        path = Path(source)
        if not path.is_file():
            raise ValueError(
                f"table must be a shipped name {sorted(_SHIPPED)}, a TOML file or a mapping, "
                f"got {source!r}"
            )
        with path.open("rb") as handle:
            table = tomllib.load(handle)
    for key in ("standard", "citation"):
        if key not in table:
            raise ValueError(f"table {source!r} lacks the required key '{key}'")
    if "verify" in str(table.get("status", "")):
        logger.info("%s table: %s", table["standard"], table["status"])
    return table


def _key(table: Mapping[str, Any], *path: str) -> Any:
    node: Any = table
    for depth, key in enumerate(path):
        if not isinstance(node, Mapping) or key not in node:
            where = ".".join(path[: depth + 1])
            options = sorted(node) if isinstance(node, Mapping) else []
            raise ValueError(
                f"{table.get('standard', 'table')}: no entry '{where}'"
                + (f" (available: {options})" if options else "")
            )
        node = node[key]
    return node


def _choice(name: str, value: object, options: Mapping[str, Any], what: str) -> str:
    key = str(value)
    if key not in options:
        raise ValueError(f"{name} must be one of {sorted(options)} ({what}), got {value!r}")
    return key


#: The status of a value that two independent public sources confirm (``[[checks]]``).
CHECKED = "checked against secondary sources"


def _confirmed(table: Mapping[str, Any], path: str) -> bool:
    """Whether a ``[[checks]]`` entry of the table confirms the value at ``path`` (dotted
    key path; an entry naming an array or a table covers what lies inside it)."""
    for check in table.get("checks", []):
        for covered in check.get("values", []):
            if path == covered or path.startswith(covered + "."):
                returned: bool = check.get("status") == CHECKED
                return returned
    return False


def _caveat(table: Mapping[str, Any], *paths: str) -> str:
    """What the explanation says of the limit's source. A table whose ``status`` does not
    ask to verify stands by it as a whole (the shipped DIN 4150-3: "checked against
    secondary sources"; a user's corrected table: its own words). Otherwise the values at
    ``paths`` are "checked against secondary sources" or an "unverified value" by the
    table's ``[[checks]]`` (``docs/standards_sources.md``), or the table without checks is
    an "unverified table"."""
    status = str(table.get("status", ""))
    if "verify" not in status:
        return f"; {status}" if status else ""
    if "checks" not in table:
        return "; unverified table"
    if paths and all(_confirmed(table, p) for p in paths):
        return f"; {CHECKED}"
    return "; unverified value"


def _corner_value(
    frequency: npt.ArrayLike,
    corners_hz: npt.ArrayLike,
    values: npt.ArrayLike,
    table: Mapping[str, Any],
    where: str,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.object_]]:
    """Linear interpolation between corner points; hold above the last (the caller refuses
    what lies below the first). ``frequency`` [Hz] is a scalar or an array; returns the
    values and the texts saying how each was found, arrays of its shape."""
    corners = np.asarray(corners_hz, dtype=float)
    values = np.asarray(values, dtype=float)
    if corners.shape != values.shape or corners.ndim != 1 or np.any(np.diff(corners) <= 0):
        raise ValueError(
            f"{table['standard']}: {where} needs increasing corner frequencies [Hz] and as "
            f"many values, got {corners.tolist()} and {values.tolist()}"
        )
    f = np.asarray(frequency, dtype=float)
    n = corners.size
    hits = np.isclose(f[..., None], corners, rtol=1e-12, atol=0.0)
    hit, k = hits.any(axis=-1), hits.argmax(axis=-1)
    above = f > corners[-1]
    upper = np.clip(np.searchsorted(corners, f), 1, n - 1)
    limit = np.where(hit & ~above, values[k], np.interp(f, corners, values))
    texts = [f"table value at {c:g} Hz" for c in corners]  # index k
    texts += [""] + [  # index n + upper
        f"linear between {corners[u - 1]:g} Hz ({values[u - 1]:g}) and {corners[u]:g} Hz "
        f"({values[u]:g})"
        for u in range(1, n)
    ]
    texts.append(f"above {corners[-1]:g} Hz the {corners[-1]:g} Hz value holds")  # index 2n
    which = np.where(above, 2 * n, np.where(hit, k, n + upper))
    return limit, np.asarray(np.asarray(texts, dtype=object)[which], dtype=object)


# --------------------------------------------------------------------------------------------
# DIN 4150-3 and UNI 9916
# --------------------------------------------------------------------------------------------

_DIN_LOCATIONS = ("foundation", "top_floor_horizontal", "floor_vertical")


def _structural(
    source: TableSource | None,
    default: str,
    ppv: npt.ArrayLike,
    frequency: npt.ArrayLike | None,
    line: str | int,
    location: str,
) -> Assessment:
    table = load_table(default if source is None else source)
    value = checked_values("ppv", ppv, "m/s")
    lines = _key(table, "lines")
    line_key = _choice("line", line, lines, f"building line of {table['standard']}")
    if location not in _DIN_LOCATIONS:
        raise ValueError(f"location must be one of {_DIN_LOCATIONS}, got {location!r}")
    quantity: str | npt.NDArray[np.object_]
    if location == "foundation":
        if frequency is None:
            raise ValueError("frequency [Hz] is required for location='foundation'")
        f = checked_values("frequency", frequency, "Hz", positive=True)
        corners = _key(table, "lines", line_key, "foundation_frequency_hz")
        if np.any(f < corners[0]):
            raise ValueError(
                f"frequency must be >= {corners[0]:g} Hz for {table['standard']} "
                f"(the table starts there){_first_below('frequency', f, corners[0])}"
            )
        value, f = np.broadcast_arrays(value, f)
        limit_mm_s, how = _corner_value(
            f, corners, _key(table, "lines", line_key, "foundation_ppv_mm_s"), table, "foundation"
        )
        quantity = _texts(f"PPV foundation at {{:.3g}} Hz, line {line_key}", f)
        paths = [
            f"lines.{line_key}.foundation_frequency_hz",
            f"lines.{line_key}.foundation_ppv_mm_s",
        ]
    else:
        limit_mm_s = np.full(
            value.shape, float(_key(table, "lines", line_key, f"{location}_ppv_mm_s"))
        )
        how = np.full(value.shape, "frequency independent", dtype=object)
        quantity = f"PPV {location.replace('_', ' ')}, line {line_key}"
        paths = [f"lines.{line_key}.{location}_ppv_mm_s"]
    limit = limit_mm_s / 1000.0
    caveat = _caveat(table, *paths)
    explanation = [
        f"{m:g} mm/s ({h}){caveat}" for m, h in zip(limit_mm_s.ravel(), how.ravel(), strict=True)
    ]
    return assessment_of(
        value.shape,
        standard=str(table["standard"]),
        edition=str(table.get("edition", "")),
        quantity=quantity,
        value=value,
        limit=limit,
        unit="m/s",
        ratio=value / limit,
        verdict=verdict_of(value, limit),
        explanation=np.reshape(np.asarray(explanation, dtype=object), value.shape),
    )


def _texts(template: str, numbers: npt.ArrayLike) -> npt.NDArray[np.object_]:
    """``template.format(x)`` for each element of ``numbers``, an array of their shape."""
    out = [template.format(float(x)) for x in np.ravel(numbers)]
    return np.reshape(np.asarray(out, dtype=object), np.shape(numbers))


def din4150_3(
    ppv: float,
    *,
    line: str | int,
    location: str = "foundation",
    frequency: float | None = None,
    table: TableSource | None = None,
) -> Assessment:
    """Assess a PPV against DIN 4150-3 short-term guideline values (structural damage).

    Parameters
    ----------
    ppv : float or array_like
        Peak particle velocity of the assessed component [m/s]; an array (one per receiver)
        broadcast against ``frequency`` gives an array :class:`Assessment`.
    line : int or str
        Building line 1 (commercial, industrial), 2 (dwellings) or 3 (sensitive), one for
        the call.
    location : {"foundation", "top_floor_horizontal", "floor_vertical"}
        "foundation" (any component, frequency dependent), "top_floor_horizontal" (highest
        floor, horizontal), "floor_vertical" (floor slabs, vertical).
    frequency : float or array_like, optional
        Dominant frequency at the peak [Hz] (:func:`roadvib.reception.metrics.dominant_frequency`);
        required at the foundation; broadcast against ``ppv``. Between corner points (1, 10,
        50, 100 Hz) the value is interpolated linearly; above 100 Hz the 100 Hz value holds;
        below 1 Hz -> ValueError.
    table : str, Path or Mapping, optional
        Replacement table with the layout of ``data/standards/din4150_3.toml``.

    Examples
    --------
    A dwelling (line 2) at 20 Hz: 7.5 mm/s, between the corner points 5 mm/s at 10 Hz and
    15 mm/s at 50 Hz; two receivers at once:

    >>> import numpy as np
    >>> from roadvib.reception import standards
    >>> a = standards.din4150_3(1e-3, line=2, frequency=20.0)
    >>> a.verdict, round(a.limit, 6), round(a.ratio, 3)
    ('pass', 0.0075, 0.133)
    >>> ppv, f = np.array([1e-3, 12e-3]), np.array([20.0, 30.0])  # [m/s], [Hz]
    >>> both = standards.din4150_3(ppv, line=2, frequency=f)
    >>> both.verdict.tolist(), np.round(both.limit, 6).tolist()
    (['pass', 'exceeds'], [0.0075, 0.01])
    """
    return _structural(table, "din4150_3", ppv, frequency, line, location)


def uni9916(
    ppv: float,
    *,
    line: str | int,
    location: str = "foundation",
    frequency: float | None = None,
    table: TableSource | None = None,
) -> Assessment:
    """Assess a PPV against UNI 9916 guideline values (same procedure as :func:`din4150_3`).

    Parameters are those of :func:`din4150_3`; the table is ``data/standards/uni9916.toml``.
    """
    return _structural(table, "uni9916", ppv, frequency, line, location)


# --------------------------------------------------------------------------------------------
# BS 7385-2
# --------------------------------------------------------------------------------------------


def bs7385_2(
    ppv: float, *, frequency: float, building: str, table: TableSource | None = None
) -> Assessment:
    """Assess a transient PPV against BS 7385-2 cosmetic-damage guide values.

    Parameters
    ----------
    ppv : float or array_like
        Peak component particle velocity at the base of the building [m/s].
    frequency : float or array_like
        Dominant frequency at the peak [Hz], broadcast against ``ppv`` (arrays give an array
        :class:`Assessment`).
    building : {"reinforced_framed", "unreinforced_light"}
        Building type (Table 1 line 1 or 2), one for the call.
    table : str, Path or Mapping, optional
        Replacement table with the layout of ``data/standards/bs7385_2.toml``.

    Notes
    -----
    Between corner points the guide value is interpolated linearly in frequency. Below
    ``displacement_below_hz`` (4 Hz) the displacement limit (0.6 mm zero-to-peak) applies,
    converted to a velocity limit 2π f d for a sinusoid at ``frequency``.
    """
    table = load_table("bs7385_2" if table is None else table)
    value, f = np.broadcast_arrays(
        checked_values("ppv", ppv, "m/s"),
        checked_values("frequency", frequency, "Hz", positive=True),
    )
    types = _key(table, "building_types")
    kind = _choice("building", building, types, f"building type of {table['standard']}")
    row = types[kind]
    below = row.get("displacement_below_hz")
    corners = _key(table, "building_types", kind, "frequency_hz")
    values = _key(table, "building_types", kind, "ppv_mm_s")
    limit_mm_s, how = _corner_value(f, corners, values, table, kind)
    held = f < corners[0]
    limit_mm_s = np.where(held, float(values[0]), limit_mm_s)
    how = np.where(held, f"below {corners[0]:g} Hz: value held (verify)", how)
    caveat = np.full(
        f.shape,
        _caveat(table, *(f"building_types.{kind}.{k}" for k in ("frequency_hz", "ppv_mm_s"))),
        dtype=object,
    )
    if below is not None and np.any(f < below):
        displaced = f < below
        displacement_mm = float(_key(table, "building_types", kind, "displacement_mm"))
        limit_mm_s = np.where(displaced, 2 * np.pi * f * displacement_mm, limit_mm_s)
        how = np.where(
            displaced, f"{displacement_mm:g} mm displacement below {below:g} Hz, as 2π f d", how
        )
        paths = [f"building_types.{kind}.{k}" for k in ("displacement_mm", "displacement_below_hz")]
        caveat = np.where(displaced, _caveat(table, *paths), caveat)
    limit = limit_mm_s / 1000.0
    explanation = [
        f"{m:.4g} mm/s ({h}){c}"
        for m, h, c in zip(limit_mm_s.ravel(), how.ravel(), caveat.ravel(), strict=True)
    ]
    return assessment_of(
        f.shape,
        standard=str(table["standard"]),
        edition=str(table.get("edition", "")),
        quantity=_texts(f"PPV at {{:.3g}} Hz, {kind.replace('_', ' ')}", f),
        value=value,
        limit=limit,
        unit="m/s",
        ratio=value / limit,
        verdict=verdict_of(value, limit),
        explanation=np.reshape(np.asarray(explanation, dtype=object), f.shape),
    )


# --------------------------------------------------------------------------------------------
# UNI 9614:2017 / ISO 2631-2:2003
# --------------------------------------------------------------------------------------------


def uni9614_event_maximum(
    data: Signal, sampling_rate: float | None = None
) -> npt.NDArray[np.float64]:
    """Per-event measurand of ISO 2631-2 / UNI 9614: max of the Wm-weighted 1 s running RMS.

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Unweighted acceleration of one event per channel [m/s²].
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).

    Returns
    -------
    ndarray
        a_w,max per channel [m/s²].
    """
    weighted = metrics.apply_weighting(data, sampling_rate, weighting="Wm")
    # a GroundMotion's own rate (apply_weighting refused a rate given with it)
    rate = data.sampling_rate if isinstance(data, GroundMotion) else sampling_rate
    return metrics.mtvv(weighted, rate, time_constant=1.0)


def uni9614(
    event_maxima: npt.ArrayLike,
    *,
    building_use: str,
    period: str = "day",
    residual: float = 0.0,
    statistic: str = "normal",
    table: TableSource | None = None,
) -> Assessment:
    """Assess vibration in a building against UNI 9614:2017 (method of ISO 2631-2:2003).

    Each event j gives a_w,max,j, the maximum of its Wm-weighted 1 s running RMS
    acceleration (:func:`uni9614_event_maximum`). Over the N events (the standard asks for
    at least 15) the immission value is UNI 9614:2017's maximum statistical value

        V_imm = a_w,95 = mean(a_w,max) + 1.8 σ,   σ = sqrt(Σ_j (a_w,max,j - mean)² / (N - 1)),

    (the table's ``statistic_sigma_factor``; from memory, see ``docs/standards_sources.md``),
    and the source value is V_sor = sqrt(V_imm² - V_res²) with the residual (background)
    value V_res. It is a parametric statistic (for a normal law of the maxima the
    96.4th percentile; the 95th is mean + 1.645 σ), not the empirical 95th percentile:
    over a mixed period (432 cars at 0.5 mm/s², 48 trucks at 5 mm/s²) it gives
    3.38 mm/s² where the empirical 95th percentile gives 5.

    Parameters
    ----------
    event_maxima : array_like
        a_w,max of each event [m/s²] (one value per vehicle pass): the events of one
        period at one receiver, judged together (one verdict per call; for several
        receivers, call it once per receiver).
    building_use : str
        Key of the table's ``uses`` ("dwellings", "workplaces", "hospitals",
        "nurseries_and_rest_homes", "schools").
    period : str
        "day", "night", "holiday_day"; a use without periods has an "any" entry.
    residual : float
        Residual vibration V_res [m/s²] (default 0: no background subtracted).
    statistic : {"normal", "percentile"}
        "normal": mean + 1.8 σ of the event maxima, the standard's (default);
        "percentile": the empirical 95th percentile (:func:`numpy.percentile`, linear),
        which the standard does not use (kept to compare).
    table : str, Path or Mapping, optional
        Replacement table with the layout of ``data/standards/uni9614.toml``.
    """
    table = load_table("uni9614" if table is None else table)
    events = np.atleast_1d(
        np.asarray(_checks.finite("event_maxima", event_maxima, "m/s²"), dtype=float)
    )
    if events.ndim != 1 or events.size == 0 or np.any(events < 0):
        raise ValueError(
            f"event_maxima must be a non-empty 1-D array of values >= 0 m/s², got {events!r}"
        )
    background = _checks.non_negative("residual", residual, "m/s²")
    uses = _key(table, "uses")
    use = _choice("building_use", building_use, uses, f"building use of {table['standard']}")
    limits = _key(table, "uses", use, "limits_mm_s2")
    key = period if period in limits else "any" if "any" in limits else None
    if key is None:
        raise ValueError(
            f"period must be one of {sorted(limits)} for building_use={use!r}, got {period!r}"
        )
    minimum = int(table.get("minimum_events", 1))
    few = ""
    if events.size < minimum:
        _checks.warn_user(
            f"{table['standard']} asks for at least {minimum} events, got {events.size}: the "
            "statistic of the event maxima is less certain than the standard intends",
            _checks.AccuracyWarning,
        )
        few = f" (fewer than the {minimum} events {table['standard']} asks for)"
    if statistic == "normal":
        factor = float(table.get("statistic_sigma_factor", 1.8))
        spread = np.std(events, ddof=1) if events.size > 1 else 0.0
        immission = float(np.mean(events) + factor * spread)
        how = f"V_imm = mean + {factor:g} σ of {events.size} event maxima{few}"
        clause = str(table.get("statistic", ""))
        # the verdict is as sure as the limit and the factor
        checked = ("statistic_sigma_factor",) if "statistic_sigma_factor" in table else ()
    elif statistic == "percentile":
        immission = float(np.percentile(events, 95.0))
        how = f"empirical 95th percentile of {events.size} event maxima{few}"
        clause = f"not {table['standard']}'s statistic"
        checked = ()
    else:
        raise ValueError(f"statistic must be 'normal' or 'percentile', got {statistic!r}")
    if background > immission:
        raise ValueError(
            f"residual must be <= the immission value {immission:g} m/s², got {residual!r}"
        )
    source = float(np.sqrt(immission**2 - background**2))
    limit_mm_s2 = float(limits[key])
    limit = limit_mm_s2 / 1000.0
    return Assessment(
        standard=str(table["standard"]),
        edition=str(table.get("edition", "")),
        quantity=f"V_sor, {use}, {key}",
        value=source,
        limit=limit,
        unit="m/s²",
        ratio=source / limit,
        verdict=str(verdict_of(source, limit)),
        explanation=(
            f"{limit_mm_s2:g} mm/s²; {how}{f' ({clause})' if clause else ''}"
            f"{', residual removed' if background else ''}"
            f"{_caveat(table, f'uses.{use}.limits_mm_s2.{key}', *checked)}"
        ),
    )


def iso2631_2(event_maximum: float, *, table: TableSource | None = None) -> Assessment:
    """The ISO 2631-2:2003 measurand of one event, without a verdict.

    ISO 2631-2:2003 defines the measurand (Wm-weighted acceleration, 1 s running RMS,
    maximum per event: :func:`uni9614_event_maximum`) and gives no limits, so the
    assessment carries the value, a NaN ``limit`` and ``ratio`` and the verdict
    "no limit"; :func:`uni9614` judges the same measurand against UNI 9614:2017's limits.

    Parameters
    ----------
    event_maximum : float or array_like
        a_w,max of the event [m/s²] (an array: one assessment per element).
    table : str, Path or Mapping, optional
        Replacement table with the layout of ``data/standards/iso2631_2.toml``.
    """
    table = load_table("iso2631_2" if table is None else table)
    value = checked_values("event_maximum", event_maximum, "m/s²")
    return assessment_of(
        value.shape,
        standard=str(table["standard"]),
        edition=str(table.get("edition", "")),
        quantity="a_w,max (Wm, 1 s running RMS), one pass",
        value=value,
        limit=float("nan"),
        unit="m/s²",
        ratio=float("nan"),
        verdict=NO_LIMIT,
        explanation=(
            f"{table.get('edition') or table['standard']} gives no limit; name uni9614 to "
            "judge this measurand against the UNI 9614:2017 limits"
        ),
    )


# --------------------------------------------------------------------------------------------
# BS 6472-1
# --------------------------------------------------------------------------------------------


def bs6472_1(vdv: float, *, period: str, table: TableSource | None = None) -> Assessment:
    """Place a VDV in the BS 6472-1:2008 bands of probability of adverse comment.

    Parameters
    ----------
    vdv : float or array_like
        Vibration dose value over the period, Wb (vertical) or Wd (horizontal) weighted
        [m/s^1.75] (:func:`roadvib.reception.metrics.vdv`); an array gives an array
        :class:`Assessment`.
    period : {"day", "night"}
        16 h day or 8 h night, one for the call.
    table : str, Path or Mapping, optional
        Replacement table with the layout of ``data/standards/bs6472_1.toml``.

    Returns
    -------
    Assessment
        ``verdict`` is the comment band; ``limit`` is the lower edge of "adverse comment
        possible" (0.4 day, 0.2 night) so ``ratio`` > 1 means comment is possible or worse.
        A value on an edge belongs to the lower band.
    """
    table = load_table("bs6472_1" if table is None else table)
    value = checked_values("vdv", vdv, "m/s^1.75")
    periods = _key(table, "periods")
    key = _choice("period", period, periods, f"assessment period of {table['standard']}")
    edges = np.asarray(_key(table, "periods", key, "band_edges_m_s1_75"), dtype=float)
    names = list(_key(table, "band_names"))
    if edges.size < 2 or len(names) != edges.size + 1 or np.any(np.diff(edges) <= 0):
        raise ValueError(
            f"{table['standard']}: band_names needs one more entry than the increasing "
            f"band_edges_m_s1_75 of periods.{key}"
        )
    band = np.searchsorted(edges, value, side="left")
    limit = float(edges[1])
    return assessment_of(
        value.shape,
        standard=str(table["standard"]),
        edition=str(table.get("edition", "")),
        quantity=f"VDV, {key}",
        value=value,
        limit=limit,
        unit="m/s^1.75",
        ratio=value / limit,
        verdict=np.asarray(names, dtype=object)[band],
        explanation=(
            f"band edges {', '.join(f'{e:g}' for e in edges)} m/s^1.75"
            f"{_caveat(table, f'periods.{key}.band_edges_m_s1_75')}"
        ),
    )


# --------------------------------------------------------------------------------------------
# FTA
# --------------------------------------------------------------------------------------------


def fta_velocity_level(data: Signal, sampling_rate: float | None = None) -> npt.NDArray[np.float64]:
    """Vibration velocity level for FTA: max of the 1 s running RMS velocity [VdB re 1 µin/s].

    Parameters
    ----------
    data : GroundMotion or array_like, shape (..., n_time)
        Particle velocity [m/s].
    sampling_rate : float, optional
        Sampling rate [Hz] (array input only).
    """
    peak_rms = metrics.mtvv(data, sampling_rate, time_constant=1.0)
    return metrics.velocity_level(peak_rms, reference=metrics.VELOCITY_REFERENCE_VDB)


def fta(
    level_vdb: float, *, land_use: str, event_frequency: str, table: TableSource | None = None
) -> Assessment:
    """Assess a ground-borne vibration level against the FTA impact criteria.

    Parameters
    ----------
    level_vdb : float or array_like
        Vibration velocity level [VdB re 1 µin/s] (:func:`fta_velocity_level`); an array
        gives an array :class:`Assessment`.
    land_use : {"vibration_sensitive", "residential", "institutional"}
        FTA land-use category 1, 2 or 3 (one for the call, as ``event_frequency``).
    event_frequency : {"frequent", "occasional", "infrequent"}
        Frequent: more than 70 events per day; occasional: 30 to 70 (the 2018 manual's
        class, unverified in the shipped table); infrequent: fewer than 30 (fewer than 70 in
        the 2006 manual, which has no occasional class).
        :func:`roadvib.reception.exposure.fta_event_class` gives the class of a count.
    table : str, Path or Mapping, optional
        Replacement table with the layout of ``data/standards/fta.toml``.
    """
    table = load_table("fta" if table is None else table)
    value = np.asarray(_checks.finite("level_vdb", level_vdb, "VdB"), dtype=float)
    uses = _key(table, "land_uses")
    use = _choice("land_use", land_use, uses, f"land-use category of {table['standard']}")
    limits = _key(table, "land_uses", use, "limits_vdb")
    key = _choice("event_frequency", event_frequency, limits, "events per day class")
    limit = float(limits[key])
    return assessment_of(
        value.shape,
        standard=str(table["standard"]),
        edition=str(table.get("edition", "")),
        quantity=f"Lv, {use.replace('_', ' ')}, {key} events",
        value=value,
        limit=limit,
        unit="VdB",
        ratio=10.0 ** ((value - limit) / 20.0),
        verdict=verdict_of(value, limit),
        explanation=(
            f"{limit:g} VdB re 1 µin/s{_caveat(table, f'land_uses.{use}.limits_vdb.{key}')}"
        ),
    )
