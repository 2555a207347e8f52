"""Ground motion as an ObsPy ``Stream``: one ``Trace`` per receiver and quantity.

The SEED identifiers (SEED manual v2.4, Appendix A):

- network ``RV`` (roadvib);
- station: the receiver's name in capitals with everything but letters and digits removed
  (``"house 1"`` -> ``HOUSE1``) when that is 1-5 characters and unique, else ``R`` and the
  receiver's index (``R0007``), so that every stream can be written as MiniSEED; the name
  itself is in ``stats.roadvib.name``;
- location empty;
- channel: the band code of the sampling rate (short period: ``G`` >= 1000 Hz, ``D`` >= 250,
  ``E`` >= 80, ``S`` >= 10, ``M`` > 1, ``L``), the instrument code of the quantity (``H``
  velocity, as a seismometer or geophone records it; ``N`` acceleration, an accelerometer;
  ``X`` displacement, a derived channel) and ``Z`` (vertical, up positive): ``DHZ`` is the
  velocity of a 500 Hz motion.

``starttime`` is ``reference`` + the motion's first time [s]; the default reference is
ObsPy's epoch, 1970-01-01T00:00:00 UTC (a motion has no clock time of its own).
``stats.processing`` holds the motion's processing steps, oldest first, each written as
ObsPy writes its own (``"roadvib 0.1.0: moving_load_response(frequency_max=50.0, ...)"``).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from roadvib.interop.optional import require

__all__ = ["INSTRUMENT_CODES", "Motion", "band_code", "station_codes", "to_stream"]

#: SEED instrument code of each quantity, with the unit of its samples.
INSTRUMENT_CODES = {
    "velocity": ("H", "m/s"),
    "acceleration": ("N", "m/s^2"),
    "displacement": ("X", "m"),
}


class Motion(Protocol):
    """What :func:`to_stream` reads of a :class:`~roadvib.motion.GroundMotion` (a utility
    layer: the type is read by its attributes, not imported)."""

    @property
    def time(self) -> npt.NDArray[np.float64]: ...
    @property
    def receivers(self) -> npt.NDArray[np.float64]: ...
    @property
    def names(self) -> tuple[str, ...]: ...
    @property
    def processing(self) -> tuple[dict[str, Any], ...]: ...
    @property
    def sampling_rate(self) -> float: ...


def band_code(sampling_rate: float) -> str:
    """The SEED band code of a short-period channel sampled at ``sampling_rate`` [Hz]."""
    for low, code in ((1000.0, "G"), (250.0, "D"), (80.0, "E"), (10.0, "S")):
        if sampling_rate >= low:
            return code
    return "M" if sampling_rate > 1.0 else "L"


def station_codes(names: Iterable[object]) -> list[str]:
    """The SEED station code of each receiver name (module docstring): the name in capitals,
    letters and digits only, when 1-5 characters long and unique, else ``R`` + its index."""
    cleaned = [re.sub(r"[^A-Z0-9]", "", str(n).upper()) for n in names]
    width = max(4, len(str(len(cleaned) - 1)))
    out = []
    for k, code in enumerate(cleaned):
        ok = 1 <= len(code) <= 5 and cleaned.count(code) == 1
        out.append(code if ok else f"R{k:0{width}d}")
    return out


def _processing_text(step: dict[str, Any], version: str) -> str:
    options = ", ".join(f"{k}={v!r}" for k, v in step.items() if k != "step")
    return f"roadvib {version}: {step.get('step', 'step')}({options})"


def to_stream(
    motion: Motion, quantity: str | Sequence[str] = "velocity", reference: Any = None
) -> Any:
    """The ObsPy ``Stream`` of a :class:`~roadvib.motion.GroundMotion`.

    Parameters
    ----------
    motion : GroundMotion
        The motion.
    quantity : str or sequence of str
        ``"velocity"`` (default), ``"acceleration"``, ``"displacement"``, several of them,
        or ``"all"``: a Trace per receiver for each, receiver after receiver.
    reference : obspy.UTCDateTime or str, optional
        The clock time of the motion's t = 0 [UTC]; default 1970-01-01T00:00:00.

    Returns
    -------
    obspy.Stream
        One Trace per receiver and quantity, samples in SI units (``stats.roadvib.unit``).
        (``Any`` to the type checker, as ``reference``: ObsPy ships no type information.)
    """
    obspy = require("obspy", "GroundMotion.to_obspy()")
    from roadvib import __version__

    quantities = (
        list(INSTRUMENT_CODES)
        if quantity == "all"
        else ([quantity] if isinstance(quantity, str) else list(quantity))
    )
    unknown = [q for q in quantities if q not in INSTRUMENT_CODES]
    if unknown or not quantities:
        raise ValueError(
            f"quantity must be one or more of {sorted(INSTRUMENT_CODES)} or 'all', got {quantity!r}"
        )
    start = obspy.UTCDateTime(0) if reference is None else obspy.UTCDateTime(reference)
    start = start + float(motion.time[0])
    band = band_code(motion.sampling_rate)
    processing = [_processing_text(step, __version__) for step in motion.processing]
    traces = []
    for k, (name, station) in enumerate(
        zip(motion.names, station_codes(motion.names), strict=True)
    ):
        for q in quantities:
            code, unit = INSTRUMENT_CODES[q]
            header = {
                "network": "RV",
                "station": station,
                "location": "",
                "channel": f"{band}{code}Z",
                "sampling_rate": motion.sampling_rate,
                "starttime": start,
                "processing": list(processing),
                "roadvib": obspy.core.AttribDict(
                    name=name,
                    quantity=q,
                    unit=unit,
                    x_m=float(motion.receivers[k, 0]),
                    y_m=float(motion.receivers[k, 1]),
                ),
            }
            data = np.array(getattr(motion, q)[k], dtype=np.float64)  # a writable copy
            traces.append(obspy.Trace(data=data, header=header))
    return obspy.Stream(traces)
