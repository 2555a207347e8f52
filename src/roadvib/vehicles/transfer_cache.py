"""A vehicle's load transfer functions kept by content (:func:`load_transfer`).

:meth:`roadvib.vehicles.model.VehicleModel.load_transfer` solves the vehicle's equations
once per frequency; a designer's candidates cross the same vehicle at the same speed on
one frequency grid (the same road length), so its pass's frequency method asks for the
same transfers at every candidate. Units: SI (Hz, m/s, N/m).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from roadvib.vehicles.model import VehicleModel

__all__ = ["TRANSFERS_KEPT", "content_key", "load_transfer"]

#: The transfers computed, by content key (:func:`load_transfer`).
_TRANSFERS: OrderedDict[str, npt.NDArray[np.complex128]] = OrderedDict()
#: How many sets are kept (each 16 B × contacts × frequencies: 0.3 MB for the case
#: study's heavy vehicle).
TRANSFERS_KEPT = 8


def content_key(head: str, arrays: Iterable[npt.ArrayLike]) -> str:
    """A key by content: the SHA-256 of ``head`` and of each array's shape and float64
    bytes (arrays of other shapes or values give other keys)."""
    digest = hashlib.sha256(head.encode())
    for arr in arrays:
        a = np.ascontiguousarray(arr, dtype=float)
        digest.update(f"{a.shape}".encode())
        digest.update(a.tobytes())
    return digest.hexdigest()


def load_transfer(
    vehicle: VehicleModel,
    frequency: npt.NDArray[np.float64],
    speed: float,
    driven: Sequence[bool] | None = None,
) -> npt.NDArray[np.complex128]:
    """``vehicle.load_transfer(frequency, speed, driven)`` [N/m], (n_contacts, n_f),
    computed once per content -- the vehicle's mass, damping and stiffness matrices, its
    tyres' stiffness and loss factors, its axle positions [m], the frequencies [Hz], the
    speed [m/s] and the driven contacts -- then kept; each call gets its own copy (the
    same numbers), which it may write into."""
    tyres = [(a.tyre_stiffness, a.tyre_loss_factor) for a in vehicle.axles]
    key = content_key(
        f"{float(speed)!r} {driven!r}",
        (
            vehicle.mass_matrix,
            vehicle.damping_matrix,
            vehicle.stiffness_matrix,
            tyres,
            vehicle.axle_positions,
            frequency,
        ),
    )
    if key not in _TRANSFERS:
        _TRANSFERS[key] = vehicle.load_transfer(frequency, speed, driven)
        while len(_TRANSFERS) > TRANSFERS_KEPT:
            _TRANSFERS.popitem(last=False)
    _TRANSFERS.move_to_end(key)
    return _TRANSFERS[key].copy()
