"""Input validation shared by every stage.

Every error names the parameter, its unit and the limit broken, e.g.
``"speed must be > 0 m/s, got -3.0"``. Nothing is clipped or guessed.
"""

from __future__ import annotations

import contextlib
import os
import sys
import types
import warnings
from collections.abc import Iterator
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))

#: A value :func:`finite` returns as it came (a number, a sequence, an array).
_Value = TypeVar("_Value")


class RoadvibWarning(UserWarning):
    """The base of roadvib's warnings: a problem the user must act on or know of.

    Every warning roadvib issues is one of its subclasses (as scipy's ``IntegrationWarning``),
    so ``warnings.catch_warnings``, ``warnings.filterwarnings("error",
    category=roadvib.RoadvibWarning)`` and pytest (``pytest -W error::roadvib.RoadvibWarning``)
    see it; the runner stores each with its case in ``results.json``. (``python -W`` on the
    command line cannot name it: CPython reads that option before site-packages is on the
    path, and ignores a category of any installed package.) Progress and diagnostics go to
    ``logging`` instead.
    """


class AccuracyWarning(RoadvibWarning):
    """The answer is less accurate than the scenario asks: a propagated stretch that misses
    part of the load, a mesh too coarse for a frequency, bands above ``frequency_max``."""


class AssumptionWarning(RoadvibWarning):
    """A default or an assumption enters a result or a verdict: events per period taken from
    the template, an indoor standard judged in the free field, an unverified table."""


class InputWarning(RoadvibWarning):
    """An input is legal but suspicious: a speed that looks like km/h, a layer outside the
    usual ranges, a receiver very close to a wheel line."""


class CostWarning(RoadvibWarning):
    """A run is planned to take more memory than the machine has free, or hours of time."""


def _ours(frame: types.FrameType) -> bool:
    """A frame of roadvib's code, or of the ``__init__`` that :mod:`dataclasses` generated
    for one of its classes (its file is ``<string>``; a check in ``__post_init__`` warns
    through it)."""
    filename = frame.f_code.co_filename
    if os.path.abspath(filename).startswith(_PACKAGE_DIR):
        return True
    if filename.startswith("<") and frame.f_code.co_name == "__init__":
        return type(frame.f_locals.get("self")).__module__.startswith("roadvib.")
    return False


def warn_user(message: str, category: type[Warning] = RoadvibWarning) -> None:
    """Issue a roadvib warning attributed to the first caller outside roadvib.

    Parameters
    ----------
    message : str
        What is wrong, with the value, its unit and the remedy.
    category : type of Warning
        One of roadvib's categories (:class:`RoadvibWarning` and its subclasses).
    """
    level = 2
    frame: types.FrameType | None = sys._getframe(1)
    while frame is not None and _ours(frame):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)


#: The kind a collected warning gets from its category (a warning of the runner names its
#: own kind, e.g. ``"lift_off"``).
WARNING_KINDS = {
    "AccuracyWarning": "accuracy",
    "AssumptionWarning": "assumption",
    "InputWarning": "input",
    "CostWarning": "cost",
    "RoadvibWarning": "warning",
}


def category_of(entry: dict[str, Any]) -> type[Warning]:
    """The warning class of a stored warning (its ``category`` name): roadvib's, or
    ``UserWarning`` / ``RuntimeWarning``; :class:`RoadvibWarning` for a name unknown here."""
    known: dict[str, type[Warning]] = {
        c.__name__: c
        for c in (RoadvibWarning, AccuracyWarning, AssumptionWarning, InputWarning, CostWarning)
    }
    known.update(UserWarning=UserWarning, RuntimeWarning=RuntimeWarning)
    return known.get(entry.get("category", ""), RoadvibWarning)


def warning_entry(w: warnings.WarningMessage) -> dict[str, str]:
    """A caught warning as a case stores it: ``kind``, ``message`` and ``category`` (the
    class name, e.g. ``"AccuracyWarning"``)."""
    name = w.category.__name__
    kind = WARNING_KINDS.get(name, name.removesuffix("Warning").lower() or "warning")
    return {"kind": kind, "message": str(w.message), "category": name}


@contextlib.contextmanager
def collecting(into: list[dict[str, Any]]) -> Iterator[list[dict[str, Any]]]:
    """Inside, roadvib's warnings and every other ``UserWarning`` or ``RuntimeWarning`` are
    collected into ``into`` (:func:`warning_entry` dicts, each message once) instead of
    shown; warnings of other categories (deprecations, ...) are issued again after, to the
    filters outside.

    The runner computes each case inside it and stores the case's warnings with it.
    """
    seen = {(e["category"], e["message"]) for e in into}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield into
        finally:
            others = []
            for w in caught:
                if not issubclass(w.category, UserWarning | RuntimeWarning):
                    others.append(w)
                    continue
                entry = warning_entry(w)
                if (entry["category"], entry["message"]) not in seen:
                    seen.add((entry["category"], entry["message"]))
                    into.append(entry)
    for w in others:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


# The checks below take any value (``Any``): they are where a user's input of any type is
# checked at run time, and their errors name what was given.


def _fmt_unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def _in_unit(unit: str) -> str:
    return f" in {unit}" if unit else ""


def finite(name: str, value: _Value, unit: str = "") -> _Value:
    """Reject NaN and infinities in a scalar or array; return it unchanged."""
    arr = np.asarray(value)
    if not np.issubdtype(arr.dtype, np.number):
        raise ValueError(f"{name} must be a number{_in_unit(unit)}, got {value!r}")
    if not np.all(np.isfinite(arr)):
        if arr.ndim == 0:
            raise ValueError(f"{name} must be a finite value{_in_unit(unit)}, got {value!r}")
        bad = int(np.flatnonzero(~np.isfinite(arr.ravel()))[0])
        raise ValueError(
            f"{name} must be finite{_in_unit(unit)}; element {bad} is {arr.ravel()[bad].item()!r}"
        )
    return value


def positive(name: str, value: Any, unit: str = "") -> float:
    """A finite scalar > 0, returned as float."""
    finite(name, value, unit)
    v = float(value)
    if not v > 0:
        raise ValueError(f"{name} must be > 0{_fmt_unit(unit)}, got {value!r}")
    return v


def non_negative(name: str, value: Any, unit: str = "") -> float:
    """A finite scalar >= 0, returned as float."""
    finite(name, value, unit)
    v = float(value)
    if not v >= 0:
        raise ValueError(f"{name} must be >= 0{_fmt_unit(unit)}, got {value!r}")
    return v


def in_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    unit: str = "",
    *,
    low_inclusive: bool = True,
    high_inclusive: bool = True,
) -> float:
    """A finite scalar in [low, high] (bounds optionally open), returned as float."""
    finite(name, value, unit)
    v = float(value)
    ok_low = v >= low if low_inclusive else v > low
    ok_high = v <= high if high_inclusive else v < high
    if not (ok_low and ok_high):
        lb = "[" if low_inclusive else "("
        hb = "]" if high_inclusive else ")"
        raise ValueError(
            f"{name} must be in {lb}{low:g}, {high:g}{hb}{_fmt_unit(unit)}, got {value!r}"
        )
    return v


def positive_array(name: str, value: npt.ArrayLike, unit: str = "") -> npt.NDArray[np.float64]:
    """A finite float array with every element > 0."""
    arr = np.asarray(finite(name, value, unit), dtype=float)
    if np.any(arr <= 0):
        bad = int(np.flatnonzero(arr.ravel() <= 0)[0])
        raise ValueError(
            f"{name} must be > 0{_fmt_unit(unit)}; element {bad} is {arr.ravel()[bad].item()!r}"
        )
    return arr
