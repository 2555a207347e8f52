"""Picking receivers and load rows by name and by position (``select(names=, x=, y=)``)."""

from __future__ import annotations

import fnmatch
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

__all__ = ["POSITION_TOLERANCE", "name_mask", "position_mask"]

#: Tolerance of a position given as one number [m].
POSITION_TOLERANCE = 1e-6


def position_mask(values: npt.ArrayLike, wanted: npt.ArrayLike, name: str) -> npt.NDArray[np.bool_]:
    """Which ``values`` [m] match ``wanted``: a number (within :data:`POSITION_TOLERANCE`)
    or a ``(low, high)`` range, ends included."""
    array = np.asarray(values, dtype=float)
    if np.ndim(wanted) == 0:
        near: npt.NDArray[np.bool_] = (
            np.abs(array - float(np.asarray(wanted))) <= POSITION_TOLERANCE
        )
        return near
    low, high = (float(v) for v in np.asarray(wanted))
    if not low <= high:
        raise ValueError(f"{name} must be a number or a (low, high) range [m], got {wanted!r}")
    inside: npt.NDArray[np.bool_] = (array >= low) & (array <= high)
    return inside


def name_mask(names: Sequence[str], wanted: str | Sequence[str]) -> npt.NDArray[np.bool_]:
    """Which ``names`` match ``wanted``: a name or names, with shell wildcards (``"house*"``);
    a name without wildcards must be one of them (``ValueError`` otherwise)."""
    patterns = [wanted] if isinstance(wanted, str) else list(wanted)
    exact = [p for p in patterns if not any(c in p for c in "*?[")]
    missing = [p for p in exact if p not in names]
    if missing:
        raise ValueError(f"no receiver named {missing} (receivers: {list(names)})")
    return np.array([any(fnmatch.fnmatchcase(n, p) for p in patterns) for n in names], dtype=bool)
