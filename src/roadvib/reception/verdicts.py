"""The verdict type: a value, or an array of values, against its guideline value.

:class:`Assessment` is what every function of :mod:`roadvib.reception.standards` returns;
:func:`format_table` tabulates assessments. A verdict function called with arrays returns
one :class:`Assessment` whose numbers and texts are read-only arrays of one shape
(:func:`assessment_of`); ``assessment[i]`` is the assessment of one element.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib import _checks

__all__ = [
    "ARRAY_FIELDS",
    "NO_LIMIT",
    "Assessment",
    "assessment_of",
    "checked_values",
    "format_table",
    "verdict_of",
]

#: The verdict of a standard that gives no limit for the case.
NO_LIMIT = "no limit"

_COLUMNS = ("standard", "quantity", "value", "limit", "ratio", "verdict", "explanation")


@dataclass(frozen=True)
class Assessment:
    """The result of comparing a value with a guideline value, or an array of values with
    their guideline values (a verdict function called with arrays).

    For arrays, ``value``, ``limit``, ``ratio``, ``verdict``, ``quantity`` and
    ``explanation`` are read-only arrays of one shape (:attr:`shape`); ``assessment[i]``
    is the assessment of one element and :meth:`split` lists them all.

    Parameters
    ----------
    standard : str
        Standard, e.g. "DIN 4150-3".
    quantity : str
        What was assessed, e.g. "PPV foundation, line 2".
    value : float
        Assessed value [unit].
    limit : float
        Guideline value it is compared with [unit]; NaN for a standard that gives none
        (ISO 2631-2:2003), with ``ratio`` NaN and ``verdict`` "no limit".
    unit : str
        Unit of ``value`` and ``limit`` ("m/s", "m/s²", "m/s^1.75", "VdB").
    ratio : float
        value / limit [-] (for VdB levels: the linear ratio of velocities,
        10^((value - limit)/20)).
    verdict : str
        "pass" or "exceeds", or the comment band for BS 6472-1.
    explanation : str
        One line: which table row, which interpolation, which caveat ("unverified table"
        when the table's ``status`` asks for verification).
    edition : str
        Edition and table of the standard the limit came from.
    key : str
        The scenario's name of the standard (``assessment.standards``, e.g. "din4150_3");
        empty outside a scenario (set by :func:`roadvib.reception.assessment.assess`).
    """

    standard: str
    quantity: str | npt.NDArray[np.str_]
    value: float | npt.NDArray[np.float64]
    limit: float | npt.NDArray[np.float64]
    unit: str
    ratio: float | npt.NDArray[np.float64]
    verdict: str | npt.NDArray[np.str_]
    explanation: str | npt.NDArray[np.str_]
    edition: str = ""
    key: str = ""

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of the assessed values: () for one value."""
        return np.shape(self.value)

    def __getitem__(self, index: int | slice | tuple[int, ...]) -> Assessment:
        """The assessment of the element(s) ``index`` of an array assessment."""
        if not self.shape:
            raise TypeError("a scalar Assessment cannot be indexed")
        picked = {name: np.asarray(getattr(self, name))[index] for name in ARRAY_FIELDS}
        return assessment_of(
            np.shape(picked["value"]),
            **picked,
            standard=self.standard,
            unit=self.unit,
            edition=self.edition,
            key=self.key,
        )

    def __iter__(self) -> Iterator[Assessment]:
        if not self.shape:
            raise TypeError("a scalar Assessment is not iterable")
        return (self[i] for i in range(self.shape[0]))

    def split(self) -> list[Assessment]:
        """The scalar assessment of each element, in C order ([self] for a scalar one)."""
        if not self.shape:
            return [self]
        return [self[index] for index in np.ndindex(self.shape)]

    def as_dict(self) -> dict[str, Any]:
        """The assessment as ``results.json`` writes it (NaN as None; arrays as lists)."""

        def finite(value: float | npt.NDArray[np.float64]) -> Any:
            if np.ndim(value):
                return [finite(v) for v in np.asarray(value).tolist()]
            value = float(value)
            return value if np.isfinite(value) else None

        def text(value: str | npt.NDArray[np.str_]) -> Any:
            return np.asarray(value).tolist() if np.ndim(value) else value

        return {
            "standard": self.standard,
            "key": self.key,
            "edition": self.edition,
            "quantity": text(self.quantity),
            "value": finite(self.value),
            "limit": finite(self.limit),
            "unit": self.unit,
            "ratio": finite(self.ratio),
            "verdict": text(self.verdict),
            "explanation": text(self.explanation),
        }

    def as_row(self) -> tuple[str, ...]:
        """The assessment as table cells (standard, quantity, value, limit, ratio, ...); an
        array assessment has one row per element (:meth:`split`)."""
        if self.shape:
            raise ValueError(
                f"an array assessment of shape {self.shape} has one row per element: "
                "[a.as_row() for a in assessment.split()], or format_table([assessment])"
            )
        limited = np.isfinite(self.limit)
        return (  # scalars here: the texts are str
            self.standard,
            str(self.quantity),
            f"{self.value:.4g} {self.unit}",
            f"{self.limit:.4g} {self.unit}" if limited else NO_LIMIT,
            f"{self.ratio:.3f}" if limited else "-",
            str(self.verdict),
            str(self.explanation),
        )

    def __str__(self) -> str:
        if self.shape:
            return format_table([self])
        return " | ".join(self.as_row())


ARRAY_FIELDS = ("quantity", "value", "limit", "ratio", "verdict", "explanation")


def assessment_of(shape: tuple[int, ...], **fields: Any) -> Assessment:
    """An :class:`Assessment` of scalars (``shape`` ()) or of read-only arrays of ``shape``;
    each of :data:`ARRAY_FIELDS` is broadcast to it (a text the same for every element may
    be one str)."""
    for name in ARRAY_FIELDS:
        number = name in ("value", "limit", "ratio")
        arr = np.asarray(fields[name], dtype=float if number else str)
        if not shape:
            fields[name] = float(arr) if number else str(arr.item())
            continue
        arr = np.broadcast_to(arr, shape).copy()
        arr.setflags(write=False)
        fields[name] = arr
    return Assessment(**fields)


def checked_values(
    name: str, value: npt.ArrayLike, unit: str, *, positive: bool = False
) -> npt.NDArray[np.float64]:
    """A finite float array (0-d for a scalar) >= 0 (> 0 with ``positive``); the error
    names the value, or the first bad element of an array, and the unit."""
    if np.ndim(value) == 0:
        check = _checks.positive if positive else _checks.non_negative
        return np.asarray(check(name, value, unit))
    arr = np.asarray(_checks.finite(name, value, unit), dtype=float)
    bad = arr <= 0 if positive else arr < 0
    if np.any(bad):
        k = int(np.flatnonzero(bad.ravel())[0])
        raise ValueError(
            f"{name} must be {'>' if positive else '>='} 0 {unit}; element {k} is "
            f"{arr.ravel()[k].item()!r}"
        )
    return arr


def format_table(assessments: Sequence[Assessment]) -> str:
    """Format assessments as an aligned plain-text table with a header row (an array
    assessment gives one row per element)."""
    rows = [_COLUMNS, *(e.as_row() for a in assessments for e in a.split())]
    widths = [max(len(row[i]) for row in rows) for i in range(len(_COLUMNS))]
    lines = [" | ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)) for row in rows]
    lines.insert(1, "-+-".join("-" * w for w in widths))
    return "\n".join(line.rstrip() for line in lines)


def verdict_of(value: npt.ArrayLike, limit: npt.ArrayLike) -> npt.NDArray[np.str_]:
    """The verdict "pass" where ``value`` <= ``limit``, else "exceeds" (arrays broadcast)."""
    return np.where(np.asarray(value) <= limit, "pass", "exceeds")
