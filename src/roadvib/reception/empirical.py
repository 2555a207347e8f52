"""Empirical prediction of traffic vibration: the TRL (Watts 1990) formula.

Watts, G. R. (1990), *Traffic induced vibrations in buildings*, TRRL Research Report 246,
Transport and Road Research Laboratory, Crowthorne. In its own units:

    PPV = 0.028 · a · (v/48) · t · p · (r/6)^x      [mm/s]

with a the height (or depth) of a single road irregularity [mm], v the vehicle speed [km/h],
r the distance from the irregularity [m], t an irregularity-type factor, p a soil factor and
x a soil-dependent (negative) distance exponent. At v = 48 km/h and r = 6 m it reduces to
0.028 · a · t · p.

This module takes SI at the API (a [m], v [m/s], r [m], PPV [m/s]). **The (t, p, x) tables of
the report are not shipped**: we did not have them. The user supplies them, as keyword
arguments or in a small TOML file read by :func:`load_trl_coefficients`; nothing here has a
default soil or irregularity coefficient.

Validity (from memory of the report, verify): measurements of heavy goods vehicles crossing
single irregularities (humps, trenches, potholes) on soft and stiff soils, at distances of a
few metres to a few tens of metres from the irregularity. The formula does not describe light
vehicles, continuous roughness or large distances, and gives a peak component velocity at
the ground or foundation, not inside a building.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib import _checks

__all__ = ["TRLCoefficients", "load_trl_coefficients", "trl_ppv"]

# Distance range of the measurements behind the formula [m] (from memory, verify). Outside it
# the formula is an extrapolation; a warning is logged, nothing is clipped.
_MEASURED_DISTANCE_RANGE = (2.0, 40.0)
_KM_H_PER_M_S = 3.6
_MM_PER_M = 1000.0


def trl_ppv(
    irregularity_height: npt.ArrayLike,
    speed: npt.ArrayLike,
    distance: npt.ArrayLike,
    *,
    type_factor: float,
    soil_factor: float,
    distance_exponent: float,
) -> float | npt.NDArray[np.float64]:
    """Peak particle velocity from the TRL (Watts 1990) formula [m/s].

    PPV = 0.028 · a · (v/48) · t · p · (r/6)^x in the report's units (a in mm, v in km/h,
    PPV in mm/s), evaluated here from SI inputs. Arrays broadcast.

    Parameters
    ----------
    irregularity_height : float or array_like
        Height of a bump or depth of a pothole/trench, a [m], > 0.
    speed : float or array_like
        Vehicle speed v [m/s], > 0.
    distance : float or array_like
        Distance r from the irregularity to the receiver [m], > 0.
    type_factor : float
        Irregularity-type factor t [-], > 0 (from the report's table; no default).
    soil_factor : float
        Soil factor p [-], > 0 (from the report's table; no default).
    distance_exponent : float
        Soil-dependent distance exponent x [-], < 0 (from the report's table; no default).

    Returns
    -------
    float or ndarray
        PPV [m/s].
    """
    height = _checks.positive_array("irregularity_height", irregularity_height, "m")
    speed_m_s = _checks.positive_array("speed", speed, "m/s")
    r = _checks.positive_array("distance", distance, "m")
    t = _checks.positive("type_factor", type_factor)
    p = _checks.positive("soil_factor", soil_factor)
    x = float(_checks.finite("distance_exponent", distance_exponent))
    if not x < 0:
        raise ValueError(
            f"distance_exponent must be < 0 (vibration decays with distance), got {x!r}"
        )
    low, high = _MEASURED_DISTANCE_RANGE
    if np.any(r < low) or np.any(r > high):
        _checks.warn_user(
            f"TRL formula used at distances {float(np.min(r)):.3g}-{float(np.max(r)):.3g} m, "
            f"outside the ~{low:g}-{high:g} m of its measurements: extrapolation",
            _checks.AccuracyWarning,
        )
    ppv_mm_s = (
        0.028 * (height * _MM_PER_M) * (speed_m_s * _KM_H_PER_M_S / 48.0) * t * p * (r / 6.0) ** x
    )
    result: npt.NDArray[np.float64] = ppv_mm_s / _MM_PER_M
    return float(result) if result.ndim == 0 else result


@dataclass(frozen=True)
class TRLCoefficients:
    """One set of TRL coefficients with its source.

    Parameters
    ----------
    type_factor : float
        Irregularity-type factor t [-].
    soil_factor : float
        Soil factor p [-].
    distance_exponent : float
        Distance exponent x [-] (< 0).
    source : str
        Where the numbers come from (report table, page).
    """

    type_factor: float
    soil_factor: float
    distance_exponent: float
    source: str

    def ppv(
        self, irregularity_height: npt.ArrayLike, speed: npt.ArrayLike, distance: npt.ArrayLike
    ) -> float | npt.NDArray[np.float64]:
        """:func:`trl_ppv` with these coefficients ([m], [m/s], [m] -> [m/s])."""
        return trl_ppv(
            irregularity_height,
            speed,
            distance,
            type_factor=self.type_factor,
            soil_factor=self.soil_factor,
            distance_exponent=self.distance_exponent,
        )


def load_trl_coefficients(
    source: str | os.PathLike[str] | Mapping[str, Any],
) -> dict[str, TRLCoefficients]:
    """Read named TRL coefficient sets from a TOML file or a mapping.

    Layout (one table per named case; every key required)::

        [hump_on_soft_clay]
        type_factor = ...
        soil_factor = ...
        distance_exponent = ...
        source = "Watts (1990) RR246, Table ..."

    Parameters
    ----------
    source : str, Path or Mapping
        Path to the TOML file, or the parsed mapping.

    Returns
    -------
    dict of str to TRLCoefficients
    """
    data: Mapping[str, Any]
    if isinstance(source, Mapping):  # any mapping, as documented (not only a dict)
        data = source
    else:
        path = Path(source)
        if not path.is_file():
            raise ValueError(f"TRL coefficient file not found: {source!r}")
        with path.open("rb") as handle:
            data = tomllib.load(handle)
    sets: dict[str, TRLCoefficients] = {}
    for name, entry in data.items():
        if not isinstance(entry, dict):
            raise ValueError(f"TRL coefficients: '{name}' must be a table, got {entry!r}")
        missing = [
            key
            for key in ("type_factor", "soil_factor", "distance_exponent", "source")
            if key not in entry
        ]
        if missing:
            raise ValueError(f"TRL coefficients: '{name}' lacks {missing}")
        coefficients = TRLCoefficients(
            type_factor=_checks.positive(f"{name}.type_factor", entry["type_factor"]),
            soil_factor=_checks.positive(f"{name}.soil_factor", entry["soil_factor"]),
            distance_exponent=float(
                _checks.finite(f"{name}.distance_exponent", entry["distance_exponent"])
            ),
            source=str(entry["source"]),
        )
        if not coefficients.distance_exponent < 0:
            raise ValueError(
                f"{name}.distance_exponent must be < 0, got {coefficients.distance_exponent!r}"
            )
        sets[name] = coefficients
    if not sets:
        raise ValueError(f"TRL coefficients: no coefficient sets in {source!r}")
    return sets
