"""Input handling shared by the reception metrics: a GroundMotion or a plain array with its
sampling rate, time on the last axis, the quantity chosen by name."""

from __future__ import annotations

from typing import Literal, overload

import numpy as np
import numpy.typing as npt

from roadvib import _checks
from roadvib.motion import GroundMotion

__all__ = ["QUANTITIES", "QUANTITY_UNITS", "Signal", "as_signal", "names_of"]

#: The quantities a GroundMotion carries.
QUANTITIES = ("displacement", "velocity", "acceleration")
#: Their SI units.
QUANTITY_UNITS = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s²"}


#: What the metrics take: a GroundMotion, or samples with time on the last axis.
Signal = GroundMotion | npt.ArrayLike


@overload
def as_signal(
    data: Signal,
    sampling_rate: float | None,
    quantity: str,
    *,
    need_rate: Literal[True] = True,
) -> tuple[npt.NDArray[np.float64], float, str]: ...


@overload
def as_signal(
    data: Signal, sampling_rate: float | None, quantity: str, *, need_rate: bool
) -> tuple[npt.NDArray[np.float64], float | None, str]: ...


def as_signal(
    data: Signal, sampling_rate: float | None, quantity: str, *, need_rate: bool = True
) -> tuple[npt.NDArray[np.float64], float | None, str]:
    """Return (array with time on the last axis, sampling rate [Hz] or None, unit)."""
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity must be one of {QUANTITIES}, got {quantity!r}")
    unit = QUANTITY_UNITS[quantity]
    if isinstance(data, GroundMotion):
        if sampling_rate is not None:
            raise ValueError(
                "sampling_rate must be None for a GroundMotion (it is taken from its time "
                f"grid, {data.sampling_rate:g} Hz), got {sampling_rate!r}"
            )
        x = np.asarray(_checks.finite(quantity, getattr(data, quantity), unit), dtype=float)
        rate: float | None = data.sampling_rate
    else:
        x = np.asarray(_checks.finite(quantity, data, unit), dtype=float)
        if sampling_rate is None and need_rate:
            raise ValueError("sampling_rate [Hz] is required for an array input")
        rate = None
        if sampling_rate is not None:
            rate = _checks.positive("sampling_rate", sampling_rate, "Hz")
    if x.ndim == 0 or x.shape[-1] < 2:
        raise ValueError(
            f"{quantity} must have >= 2 samples along its last (time) axis, got shape {x.shape}"
        )
    return x, rate, unit


def names_of(data: Signal) -> tuple[str, ...]:
    """The receiver names of a GroundMotion (its rows), ``()`` for an array."""
    return tuple(data.names) if isinstance(data, GroundMotion) else ()
