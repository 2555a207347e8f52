"""Short case labels for figure legends and narrow tables: ``"bus 40 km/h"``,
``"trapezoidal · heavy 29 km/h"``.

The full label (:func:`roadvib.results.case_labels`: scenario title, road, the vehicle's
whole name with its "(assumed values)" and the speed in m/s and km/h) repeats what the
report's Vehicles and Scenarios tables already say, and made the ``compare`` table over 300
columns wide. A short label keeps what tells the cases of one document apart: the scenario
(when there are several), the road variant (when it has a name), the vehicle's short name
and the speed in whole km/h. Where two cases would read alike, every label gets the next
level of detail (the speed to 3 digits, then the vehicle's whole name, then a number where a
case repeats), so the labels of a document stay distinct and alike in form.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import PurePath
from typing import Any

__all__ = [
    "SCENARIO_TAG_LENGTH",
    "SHORT_VEHICLE_NAMES",
    "short_case_labels",
    "short_case_parts",
    "short_speed",
    "short_vehicle_name",
]

#: Short names of the preset vehicles (``vehicles[].model``), by the name they report.
#: Any other vehicle's short name is its name less a closing parenthesis.
SHORT_VEHICLE_NAMES = {
    "heavy vehicle (paper Table 2)": "heavy",
    "city bus (assumed values)": "bus",
    "passenger car (assumed values)": "car",
    "three-axle truck (assumed values)": "truck",
    "half car of published examples": "half car",
}
#: Longest scenario title used as it is in a label [characters]; a longer one gives way to
#: its file's name, or to "scenario N".
SCENARIO_TAG_LENGTH = 24

_PARENTHESIS = re.compile(r"\s*\([^()]*\)\s*$")


def short_vehicle_name(name: str) -> str:
    """A vehicle's name as a legend shows it: ``"bus"`` for ``"city bus (assumed
    values)"`` (:data:`SHORT_VEHICLE_NAMES`), any other name less a closing
    ``"(...)"`` (the whole name where nothing else is left)."""
    if name in SHORT_VEHICLE_NAMES:
        return SHORT_VEHICLE_NAMES[name]
    return _PARENTHESIS.sub("", name) or name


def short_speed(speed: float, *, digits: int | None = 0) -> str:
    """A vehicle speed [m/s] in km/h as a legend shows it: ``"29 km/h"`` for 8 m/s;
    ``digits=None``: three significant digits (``"28.8 km/h"``)."""
    km_h = speed * 3.6
    shown = f"{km_h:.3g}" if digits is None or km_h >= 1000 else f"{km_h:.{digits}f}"
    return f"{shown} km/h"


def _scenario_tags(doc: dict[str, Any]) -> list[str]:
    """A short name per scenario: its title when short and unique, else its file's name,
    else ``"scenario N"`` (numbered from 1, in the document's order)."""
    scenarios = doc["scenarios"]
    titles = [sc["title"] for sc in scenarios]
    stems = [PurePath(sc["source"]).stem if sc.get("source") else "" for sc in scenarios]
    tags: list[str] = []
    for i, (title, stem) in enumerate(zip(titles, stems, strict=True)):
        if len(title) <= SCENARIO_TAG_LENGTH and titles.count(title) == 1:
            tags.append(title)
        elif stem and len(stem) <= SCENARIO_TAG_LENGTH and stems.count(stem) == 1:
            tags.append(stem)
        else:
            tags.append(f"scenario {i + 1}")
    return tags


def short_case_parts(doc: dict[str, Any]) -> list[tuple[str, str]]:
    """The two parts of each case's short label (:func:`short_case_labels`), in order:
    (``[scenario ·] [road]``, ``vehicle speed``); the first is ``""`` for a document of one
    scenario and one road. Figures colour by the first and style by the second."""
    scenarios = doc["scenarios"]
    tags = _scenario_tags(doc) if len(scenarios) > 1 else [""] * len(scenarios)
    cases = [(tag, case) for tag, sc in zip(tags, scenarios, strict=True) for case in sc["cases"]]

    def parts(vehicle_name: Callable[[str], str], digits: int | None) -> list[tuple[str, str]]:
        out: list[tuple[str, str]] = []
        for tag, case in cases:
            where = [tag] if tag else []
            if case["road"] != "road":
                where.append(case["road"])
            speed = short_speed(case["speed_m_s"], digits=digits)
            out.append((" · ".join(where), f"{vehicle_name(case['vehicle'])} {speed}"))
        return out

    for vehicle_name, digits in ((short_vehicle_name, 0), (short_vehicle_name, None), (str, None)):
        found = parts(vehicle_name, digits)
        if len(set(found)) == len(found):
            return found
    # the same road, vehicle and speed twice: the whole names, numbered where they repeat
    seen: dict[tuple[str, str], int] = {}
    out: list[tuple[str, str]] = []
    for where, run in found:
        seen[where, run] = seen.get((where, run), 0) + 1
        out.append((where, run if seen[where, run] == 1 else f"{run} ({seen[where, run]})"))
    return out


def short_case_labels(doc: dict[str, Any]) -> list[str]:
    """Short labels of the cases of a results document, in order (the order of
    :func:`roadvib.results.case_labels`): ``[scenario ·] [road ·] vehicle speed``.

    The scenario appears when the document holds several (its title, or its file's name
    where the title is longer than :data:`SCENARIO_TAG_LENGTH`), the road when it has a
    variant name (not ``road``), the vehicle by :func:`short_vehicle_name` and the speed in
    whole km/h. Where that leaves two cases alike, all labels take the speed to three
    digits, then the vehicle's whole name, then (a case repeated) a number: ``"bus 40 km/h
    (2)"``.
    """
    return [" · ".join(p for p in parts if p) for parts in short_case_parts(doc)]
