"""What a vibration map (``outputs.map``) tells a reader: its isolines, the limit that
governs it and the distance from the road at which each isoline is reached.

The map's rows are at y = ±y_near ... ±y_far from the road axis (y = 0), a column per x
along the road (``results.json``: ``map.x_m``, ``map.y_m``, ``map.ppv_mm_s`` rows × columns).
The distance at which a PPV level is reached is read from the map's envelope: the largest
PPV over x and over both sides at each distance |y|, the level's crossing found from the
road outwards as the last row at or above it and interpolated linearly in log PPV to the
next row. The report's figures draw the isolines and its table lists these distances.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "ISOLINES_MM_S",
    "governing_ppv_limit",
    "isoline_distances",
    "map_envelope",
    "map_levels",
]

#: The PPV isolines of the maps and their distance table [mm/s] (with the governing limit).
ISOLINES_MM_S = (0.1, 0.3, 1.0, 3.0)
#: The bands of the map's colour scale [mm/s]: 1-3-10 steps, the isolines among them.
_BAND_STEPS = (1.0, 3.0)


def governing_ppv_limit(case: Mapping[str, Any]) -> tuple[float, str] | None:
    """The least PPV limit judged in ``case`` (a case entry of ``results.json``) [mm/s] and
    its standard's name, over its receivers and the locations of their buildings; ``None``
    when no standard judged a PPV with a limit. Drawn on the map as the level a reader
    compares with (on the map's free-field PPV it is conservative for a building: the
    foundation and floors see less)."""
    found: list[tuple[float, str]] = []
    for rec in case["receivers"]:
        places = [rec, *rec.get("building", {}).get("locations", [])]
        for place in places:
            for a in place.get("assessments", []):
                limit = a.get("limit")
                if a.get("unit") == "m/s" and limit and a.get("quantity", "").startswith("PPV"):
                    found.append((1e3 * float(limit), a["standard"]))
    return min(found) if found else None


def map_envelope(
    grid: Mapping[str, Any],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The map's distances from the road axis |y| [m], ascending and distinct, and the
    largest PPV at each over x and both sides [mm/s] (``grid``: a case's ``map`` entry)."""
    y = np.abs(np.asarray(grid["y_m"], dtype=float))
    ppv = np.asarray(grid["ppv_mm_s"], dtype=float)
    distances = np.unique(y)
    envelope = np.array([ppv[y == d].max() for d in distances])
    return distances, envelope


def isoline_distances(grid: Mapping[str, Any], levels: Iterable[float]) -> list[dict[str, Any]]:
    """The distance from the road axis at which each PPV level is reached (``grid``: a
    case's ``map`` entry; ``levels`` [mm/s]).

    Returns, per level: ``level_mm_s``; ``distance_m`` [m], the distance beyond which the
    map's PPV stays below the level (its envelope's last crossing from the road outwards,
    linear in log PPV between rows), ``None`` outside the map; ``bound``: ``""`` for a
    crossing inside the map, ``">"`` when the level is exceeded even on the farthest row
    (``distance_m`` None, the row's distance in ``edge_m``), ``"<"`` when the nearest row
    is already below it (``edge_m`` the nearest row's distance).
    """
    distances, envelope = map_envelope(grid)
    out: list[dict[str, Any]] = []
    for level in levels:
        entry = {"level_mm_s": float(level), "distance_m": None, "bound": "", "edge_m": None}
        above = np.flatnonzero(envelope >= level)
        if above.size == 0:
            entry.update(bound="<", edge_m=float(distances[0]))
        elif above[-1] == distances.size - 1:
            entry.update(bound=">", edge_m=float(distances[-1]))
        else:
            i = above[-1]
            a, b = math.log(envelope[i]), math.log(envelope[i + 1])
            fraction = (a - math.log(level)) / (a - b) if a > b else 0.0
            entry["distance_m"] = float(distances[i] + fraction * (distances[i + 1] - distances[i]))
        out.append(entry)
    return out


def map_levels(low: float, high: float) -> list[float]:
    """The band edges of a PPV colour scale covering [low, high] [mm/s]: 1-3-10 steps
    (0.1, 0.3, 1, 3, ...) from the step at or below ``low`` to the step at or above
    ``high``, at least two."""
    low, high = max(float(low), 1e-6), max(float(high), float(low), 1e-6)
    edges: list[float] = []
    decade = math.floor(math.log10(low)) - 1
    while True:
        for step in _BAND_STEPS:
            edge = step * 10.0**decade
            if edge <= low * (1 + 1e-9):
                edges = [edge]
            elif edges:
                edges.append(edge)
            if edges and edge >= high * (1 - 1e-9) and len(edges) >= 2:
                return [float(f"{e:.6g}") for e in edges]
        decade += 1
