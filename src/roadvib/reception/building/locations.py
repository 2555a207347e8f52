"""The reception numbers and verdicts at a building's foundation and floors for one pass.

:func:`building_results` takes a case's free field at the receivers and, for each receiver
that is a building, the motion at every location of the building
(:meth:`~roadvib.reception.building.Building.motion`), the numbers
:func:`~roadvib.reception.assessment.receiver_metrics` gives there, and the verdicts of the
standards that apply at each location (:data:`~roadvib.reception.assessment.LOCATION_STANDARDS`).
For a rough road by spectra the numbers are expectations over the road
(:attr:`roadvib.stochastic.PassageStatistics.derived`).
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

from roadvib.motion import GroundMotion
from roadvib.reception.assessment import assess_location, receiver_metrics
from roadvib.reception.building.model import Building, Location
from roadvib.reception.standards import Assessment

__all__ = ["BuildingResult", "building_results", "derived_motions", "rules_of"]


@dataclass(eq=False)
class BuildingResult:
    """One pass at one building.

    Attributes
    ----------
    receiver : int
        Index of the receiver (the façade's free field) in the case.
    building : Building
    motion : GroundMotion
        The vertical motion at :attr:`Building.locations` (the deterministic part for a
        spectral case).
    metrics : dict
        :func:`roadvib.reception.assessment.receiver_metrics` keys, arrays over the locations.
    assessments : list of list of Assessment
        Per location.
    statistics : PassageStatistics or None
        The expectations and quantiles of a spectral case at the locations.
    """

    receiver: int
    building: Building
    motion: GroundMotion
    metrics: dict[str, Any]
    assessments: list[list[Assessment]]
    statistics: Any = None  # a PassageStatistics (stochastic, a layer above: not imported)


def rules_of(building: Building, location: Location) -> str:
    """The :data:`~roadvib.reception.assessment.LOCATION_STANDARDS` entry a location is
    judged by: its kind, or ``"floor_on_grade"`` for a ground floor on grade (it moves with
    the foundation: no floor criterion)."""
    on_grade = location.level == 0 and building.ground_floor == "on_grade"
    return "floor_on_grade" if location.kind == "floor" and on_grade else location.kind


def derived_motions(
    buildings: Mapping[int, Building], free_field: GroundMotion
) -> list[tuple[int, Building, GroundMotion]]:
    """``(receiver, building, motion at its locations)`` for each building, in receiver
    order (the ``derived`` of :func:`roadvib.stochastic.expected_passage`)."""
    return [(k, b, b.motion(free_field, k)) for k, b in sorted(buildings.items())]


def building_results(
    buildings: Mapping[int, Building],
    free_field: GroundMotion,
    assessment: Mapping[str, Any],
    frequency_max: float,
    *,
    statistics: Any = None,
    skip: Collection[str] = (),
) -> list[BuildingResult]:
    """Every building's locations for one pass.

    Parameters
    ----------
    buildings : dict
        Receiver index -> :class:`Building` (``Scenario.buildings``).
    free_field : GroundMotion
        The pass at the receivers (the deterministic part for a spectral case).
    assessment : dict
        The scenario's resolved ``assessment`` section.
    frequency_max : float
        Highest frequency analysed [Hz].
    statistics : PassageStatistics, optional
        A spectral case's statistics, with one ``derived`` entry per building (in
        receiver order): the metrics are then its expectations.
    skip : collection of str
        Standards not judged per pass (:data:`roadvib.reception.assessment.PERIOD_STANDARDS` under
        ``[traffic]``).
    """
    out = []
    for n, (k, building, motion) in enumerate(derived_motions(buildings, free_field)):
        stats = None if statistics is None else statistics.derived[n]
        if stats is None:
            values = receiver_metrics(motion, frequency_max)
        else:
            values = stats.receiver_metrics()
        assessments = [
            assess_location(values, j, rules_of(building, loc), assessment, skip)
            for j, loc in enumerate(building.locations)
        ]
        out.append(BuildingResult(k, building, motion, values, assessments, stats))
    return out
