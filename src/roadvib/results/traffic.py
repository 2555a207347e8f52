"""The ``traffic`` block of ``results.json``: a scenario's ``[traffic]`` over its periods,
per road, at each receiver's free field or each location of its building
(:mod:`roadvib.reception.exposure` holds the rules; ``docs/results.md`` the layout)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from roadvib import _checks
from roadvib.reception import standards
from roadvib.reception.assessment import FTA_LAND_USE, at_free_field
from roadvib.reception.exposure import (
    OVERLAP_WARNING,
    Period,
    expected_events_above,
    fta_event_class,
    law_of,
    occupancy_of,
    period_assessments,
    period_vdv,
    periods_of,
)
from roadvib.scenario.checks import traffic_runs
from roadvib.stochastic.traffic import Flow, traffic_exposure

if TYPE_CHECKING:
    from roadvib.scenario import Scenario

__all__ = ["FOUNDATION_NOTE", "place_note", "traffic_entry"]

#: Why a building's foundation has no verdict over a period (its ``note``).
FOUNDATION_NOTE = (
    "not judged over the period: the foundation's standards are structural, judged per "
    "pass (see the verdicts of each case); the period's numbers are given for reference"
)


def _rates(per_hour: npt.ArrayLike, n_periods: int, where: str) -> npt.NDArray[np.float64]:
    rates = np.atleast_1d(np.asarray(per_hour, dtype=float))
    if rates.size == 1:
        return np.full(n_periods, rates[0])
    if rates.size != n_periods:
        raise ValueError(f"{where}: give one rate or one per period ({n_periods})")
    return rates


def _places(sc: Scenario, flow_cases: Sequence[Any]) -> list[tuple[str, str, str, list[Any], int]]:
    """(receiver, location name, location kind, per-class metrics, row) of every place the
    traffic is judged at: the free field of a receiver, or each location of a building."""
    out: list[tuple[str, str, str, list[Any], int]] = []
    for k, name in enumerate(sc.receiver_names):
        if k not in sc.buildings:
            out.append((name, "free field", "free_field", [c.metrics for c in flow_cases], k))
            continue
        n = sorted(sc.buildings).index(k)
        for j, loc in enumerate(sc.buildings[k].locations):
            per_class = [c.buildings[n].metrics for c in flow_cases]
            out.append((name, loc.name, loc.kind, per_class, j))
    return out


def _place_entry(
    place: tuple[str, str, str, list[Any], int],
    rates: npt.NDArray[np.float64],
    period: Period,
    daily: float,
    settings: Mapping[str, Any],
    nominal: npt.ArrayLike,
    expected: bool,
) -> dict[str, Any]:
    receiver, location, kind, values, j = place
    counts = rates * period.hours
    flows = [
        Flow(
            f"class {c}",
            rates[c],
            v["band_energy_m2_s"][j : j + 1],
            np.asarray(v["vdv_wb_m_s175"][j : j + 1]) ** 4,
            np.asarray(v["wb_energy_m2_s3"][j : j + 1]),
        )
        for c, v in enumerate(values)
    ]
    exposure = traffic_exposure(flows, nominal, 3600.0 * period.hours)
    overlap = float(exposure.overlap[0])
    levels = np.array([v["fta_level_vdb"][j] for v in values])
    land_use = FTA_LAND_USE.get(settings["building_use"], "residential")
    limit = float(
        standards.fta(0.0, land_use=land_use, event_frequency=fta_event_class(daily)).limit
    )
    judged = kind != "foundation"  # the foundation's standards are per pass (structural)
    return {
        "receiver": receiver,
        "location": location,
        "passages": float(counts.sum()),
        "rms_velocity_m_s": float(exposure.rms_velocity_m_s[0]),
        "band_level_db_re_1e-9_m_s": [
            float(v) if np.isfinite(v) else None for v in exposure.band_level_db[0]
        ],
        "vdv_wb_period_m_s175": float(exposure.vdv_m_s175[0]),
        "vdv_wb_period_separate_m_s175": float(exposure.vdv_separate_m_s175[0]),
        "passage_overlap": overlap,
        "passage_occupancy": occupancy_of([v["event_duration_s"][j] for v in values], rates),
        "evdv_wb_period_m_s175": float(
            period_vdv([v["evdv_wb_m_s175"][j] for v in values], counts)
        ),
        "fta_level_vdb_max": float(levels[counts > 0].max()) if np.any(counts > 0) else None,
        "events_above_fta_limit": expected_events_above(
            [law_of(v, "fta_level_draws_vdb", "fta_level_vdb", j) for v in values], counts, limit
        ),
        "assessments": [
            _free_field(a, kind).as_dict()
            for a in period_assessments(
                values, j, counts, period, daily, settings, expected=expected
            )
        ]
        if judged
        else [],
        **({} if judged else {"note": FOUNDATION_NOTE}),
    }


def _free_field(a: standards.Assessment, kind: str) -> standards.Assessment:
    return at_free_field(a) if kind == "free_field" else a


def _overlap_warnings(road: str, periods: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """A ``passages_overlap`` warning for each period and place with more passages in
    progress at once than :data:`~roadvib.reception.exposure.OVERLAP_WARNING`, also issued
    as an :class:`~roadvib.AssumptionWarning`: its VDV counts the overlap, the per-passage
    numbers do not."""
    out: list[dict[str, Any]] = []
    for period in periods:
        for place in period["places"]:
            occupancy = place["passage_occupancy"]
            if not occupancy > OVERLAP_WARNING:
                continue
            where = f"{place['receiver']} · {place['location']}"
            raised = place["vdv_wb_period_m_s175"] / place["vdv_wb_period_separate_m_s175"] - 1
            message = (
                f"traffic on {road}, {period['name']} at {where}: the passages overlap "
                f"(rate × event duration {occupancy:.3g} > {OVERLAP_WARNING:g}); the period's "
                f"VDV counts it (+{100 * raised:.3g} % over separate passages), but UNI "
                "9614's event maxima, the eVDV and FTA's count take each passage alone"
            )
            _checks.warn_user(message, _checks.AssumptionWarning)
            out.append(
                {
                    "kind": "passages_overlap",
                    "category": "AssumptionWarning",
                    "period": period["name"],
                    "place": where,
                    "occupancy": occupancy,
                    "message": message,
                }
            )
    return out


def traffic_entry(sc: Scenario, cases: Sequence[Any]) -> dict[str, Any]:
    """The ``traffic`` block of a scenario with ``traffic.flows`` (``docs/results.md``):
    per road and period, at each receiver's free field or each location of its building,
    the period's VDV and eVDV, the passages, the FTA level and the events above its
    criterion, Campbell's long-term band levels, and the verdicts of the period's
    standards; {} without flows."""
    spec = sc.data.get("traffic") or {}
    matched = [(f, run) for f, run, problem in traffic_runs(sc.data, sc.runs) if not problem]
    if not matched or not cases:
        return {}
    periods = periods_of(spec)
    rates = np.array(
        [
            _rates(spec["flows"][f]["per_hour"], len(periods), f"traffic.flows[{f}].per_hour")
            for f, _ in matched
        ]
    )
    hours = np.array([p.hours for p in periods])
    daily = float((rates * hours).sum())
    settings = {**sc.data["assessment"], "defaulted": sc.defaulted("assessment")}
    nominal = cases[0].metrics["band_nominal_hz"]
    roads: list[dict[str, Any]] = []
    for road in dict.fromkeys(case.road for case in cases):
        flow_cases = [
            next(
                c
                for c in cases
                if c.road == road
                and c.vehicle_index == run.vehicle_index
                and abs(c.speed - run.speed) < 1e-9
            )
            for _, run in matched
        ]
        places = _places(sc, flow_cases)
        expected = any(getattr(c, "statistics", None) is not None for c in flow_cases)
        entries = [
            {
                "name": period.name,
                "places": [
                    _place_entry(place, rates[:, p], period, daily, settings, nominal, expected)
                    for place in places
                ],
            }
            for p, period in enumerate(periods)
        ]
        roads.append(
            {
                "road": road,
                "flows": [
                    {
                        "case": c.label,
                        "per_hour": rates[i].tolist(),
                        "warnings": list(dict.fromkeys(w["kind"] for w in c.warnings)),
                    }
                    for i, c in enumerate(flow_cases)
                ],
                "periods": entries,
                "warnings": _overlap_warnings(road, entries),
            }
        )
    return {
        "traffic": {
            "method": "every passage of a class gives its case's numbers (expectations for a "
            "rough road by spectra); VDV of a period from the passages' fourth powers plus "
            "the overlap of Poisson arrivals, 3 (Σ n_c E_c)² / T; UNI 9614 on mean + 1.8 σ "
            "of the period's event maxima; band levels by Campbell's theorem (Poisson "
            "arrivals)",
            "periods": [
                {
                    "name": p.name,
                    "start_hour": p.start_hour,
                    "end_hour": p.end_hour,
                    "hours": p.hours,
                }
                for p in periods
            ],
            "events_per_day": daily,
            "fta_event_class": fta_event_class(daily),
            "band_nominal_hz": [float(v) for v in nominal],
            "roads": roads,
        }
    }


def place_note(place: Mapping[str, Any]) -> str:
    """What a traffic place without verdicts means (its ``note``: a foundation is judged
    per pass), short for tables."""
    if place.get("note") or place.get("location") == "foundation":
        return "structural: judged per pass, not over the period"
    return "no standard of a period named"
