"""What ``roadvib design`` writes: design.json, the chosen profile, scenarios, report.

- ``design.json``: every evaluated candidate (family, parameters, geometry, legality,
  calming curve and margins, vibration per heavy-vehicle run and receiver), the Pareto
  set, the chosen design and the baselines (schema ``roadvib-design/1``);
- ``best_profile.csv`` (x, z every 0.01 m from the hump's start) and
  ``construction_table.csv`` (stations every ``construction.station_step``, 0.25 m, from
  the hump's start to its end inclusive, heights in whole mm, with the road position of
  station 0, the width across the road and the tolerance in its ``#`` header);
- ``best_scenario.toml`` and ``baseline-<k>.toml``: the base scenario with that hump on its
  road (``road-best.csv``, ``road-baseline-<k>.csv``: the whole road, written to 17
  significant digits so the scenario reads back the very profile), ready for
  ``roadvib run``, which reproduces the numbers in ``design.json``;
- ``report.html`` with its figures (:mod:`roadvib.design.report`).

The folder is written atomically: a failed design leaves nothing half-written.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from roadvib import __version__, atomic
from roadvib.design import shapes, summary
from roadvib.profiles import Profile

if TYPE_CHECKING:
    from roadvib.design.calming import CalmingCurve, CalmingResult
    from roadvib.design.frames import LegalFrame
    from roadvib.design.optimise import Candidate
    from roadvib.design.spec import Design

__all__ = [
    "DESIGN_SCHEMA_NAME",
    "candidate_entry",
    "construction_csv",
    "design_document",
    "write_design",
]

#: Version 2 adds the answer, the construction table, the site's receivers, the frame's
#: texts and the chosen and baseline profiles, so that the report is drawn from it alone.
DESIGN_SCHEMA_NAME = "roadvib-design/2"
#: Step of ``best_profile.csv`` [m].
PROFILE_STEP = 0.01
#: Relative resolution of the legal height band (:func:`_legal_height_band`) [-].
_BAND_RTOL = 1e-4


def _floats(values: npt.ArrayLike) -> list[float]:
    return [float(v) for v in np.ravel(values)]


def _calming(result: CalmingResult, curve: CalmingCurve) -> dict[str, Any]:
    """One calming result (and its curve) as design.json holds it [SI]."""
    lift = result.lift_off_speed
    return {
        "vehicle": curve.vehicle,
        "seat_position_m": curve.seat_position,
        "feasible": bool(result.feasible),
        "margin": float(result.margin),
        "fast_margin": float(result.fast_margin),
        "slow_margin": float(result.slow_margin),
        "rising_margin": float(result.rising_margin),
        "contact_margin": float(result.contact_margin),
        "min_margin": float(result.min_margin),
        "deficit": float(result.deficit),
        "comfortable_max": float(result.comfortable_max),
        "uncomfortable_min": float(result.uncomfortable_min),
        "measure": result.measure,
        "speeds_m_s": _floats(curve.speeds),
        "values": _floats(curve.measure(result.measure)),
        "least_contact": _floats(curve.contact),
        # CalmingCurve.__post_init__ replaces an airborne of None by zeros
        "airborne_s": _floats(curve.airborne),  # type: ignore[arg-type]
        "lift_off_speed_m_s": None if lift is None else float(lift),
    }


def candidate_entry(c: Candidate) -> dict[str, Any]:
    """One candidate as ``design.json`` holds it (SI units)."""
    entry = {
        "index": c.index,
        "family": c.family,
        "parameters": c.parameters,
        "geometry": {k: float(v) for k, v in c.geometry.items()},
        "legal": c.legal,
        "violations": list(c.violations),
        "excess": float(c.excess),
        "calming": {
            **_calming(c.calming, c.curve),
            "cars": [_calming(r, curve) for r, curve in zip(c.calmings, c.curves, strict=True)],
        },
        "feasible": c.feasible,
        "objective": None if not np.isfinite(c.objective) else float(c.objective),
    }
    if c.vibration is not None:
        entry["vibration"] = {
            "runs": list(c.vibration.runs),
            "ppv_m_s": c.vibration.ppv.tolist(),
            "building_band_velocity_m_s": c.vibration.building_band.tolist(),
            "limit_ratio": [
                [None if not np.isfinite(v) else float(v) for v in row]
                for row in c.vibration.limit_ratio
            ],
            "ratios": [[dict(cell) for cell in row] for row in c.vibration.ratios],
        }
    return entry


def _drawn_entry(c: Candidate, design: Design) -> dict[str, Any]:
    """A candidate's entry with its profile (x from its start, z [m]) and where it starts on
    the road [m]: the chosen design and the baselines, which the report draws."""
    entry = candidate_entry(c)
    entry["profile"] = {
        "x_m": _floats(c.profile.x - c.profile.start),
        "z_m": _floats(c.profile.z),
    }
    entry["road_start_m"] = float(design.site.start_of(c.profile))
    return entry


def _site(design: Design) -> dict[str, Any]:
    """The site as the report names it: the centre, the receivers with their distance to
    the nearest wheel line of the heavy vehicles [m], the wheel lines, the standards."""
    sc = design.site.scenario
    lines = sorted({float(y) for run in sc.runs for y in run.wheel_lines})
    receivers = [
        {
            "name": name,
            "x_m": float(x),
            "y_m": float(y),
            "distance_m": float(min(abs(y - line) for line in lines)),
        }
        for name, (x, y) in zip(sc.receiver_names, sc.receivers[:, :2], strict=True)
    ]
    return {
        "file": None if sc.source is None else str(sc.source),
        "centre_m": design.site.centre,
        "wheel_lines_m": lines,
        "receivers": receivers,
        "runs": [run.label for run in sc.runs],
        "standards": list(sc.data["assessment"]["standards"]),
    }


def _frame(frame: LegalFrame) -> dict[str, Any]:
    keys = (
        "name",
        "source",
        "notes",
        "width",
        "tolerance",
        "height_min",
        "height_max",
        "length_min",
        "length_max",
        "max_slope",
        "max_step",
        "design_speed_limit",
    )
    return {k: getattr(frame, k) for k in keys}


def _legal_height_band(profile: Profile, frame: LegalFrame) -> tuple[float, float]:
    """The heights [m] between which the hump, scaled in height only, stays legal in
    ``frame`` (:func:`~roadvib.design.shapes.frame_check`: height, slopes, faces and the
    kind's rules all move with the height), by bisection on each side of its own."""
    height = float(profile.z.max())

    def legal(k: float) -> bool:
        return not shapes.frame_check(Profile(profile.x, k * profile.z), frame)

    def edge(inside: float, outside: float) -> float:
        while abs(outside - inside) > _BAND_RTOL:
            middle = 0.5 * (inside + outside)
            inside, outside = (middle, outside) if legal(middle) else (inside, middle)
        return inside

    low = 0.0 if legal(1e-3) else edge(1.0, 1e-3)
    top = frame.height_max / height * 1.5
    high = top if legal(top) else edge(1.0, top)
    return low * height, high * height


def _width(design: Design) -> tuple[float | None, str]:
    """The hump's width across the road [m] (None: not stated) and where it comes from."""
    given = (design.data.get("construction") or {}).get("width")
    if given is not None:
        return float(given), f"{given:g} m across the road (construction.width of the design file)"
    frame = design.frame
    lines = sorted({float(y) for run in design.site.scenario.runs for y in run.wheel_lines})
    said = (
        f"the {frame.name!r} frame's text says {frame.width}"
        if frame.width
        else f"the {frame.name!r} frame's text sets none"
    )
    return None, (
        f"not stated: the site scenario gives no road width and {said}. The computation "
        "holds the hump uniform across the road: build it across the carriageway, over "
        f"every wheel line of the heavy vehicles (y = {', '.join(f'{y:g}' for y in lines)} m) "
        "and the tyres' width beside them, or state the width as construction.width [m]"
    )


def _tolerance(frame: LegalFrame) -> str:
    if frame.tolerance:
        return f"the {frame.name!r} frame's text: {frame.tolerance}"
    return (
        f"the {frame.name!r} frame's text ({frame.source}) states no construction "
        "tolerance: its limits hold for the hump as built"
    )


def _construction(
    design: Design, best: Candidate | None, calming_band: tuple[float, float] | None = None
) -> dict[str, Any] | None:
    """The construction table of the chosen hump and what it states beside the heights
    (``calming_band``: :func:`roadvib.design.optimise.calming_height_band` [m])."""
    if best is None:
        return None
    step = (design.data.get("construction") or {}).get("station_step", 0.25)
    datum = float(design.site.start_of(best.profile))
    hump = best.profile
    table = summary.construction_table(hump.x - hump.start, hump.z, datum=datum, step=step)
    width, width_source = _width(design)
    return {
        "datum_road_x_m": datum,
        "end_road_x_m": datum + float(hump.end - hump.start),
        "station_step_m": float(step),
        **table,
        "width_m": width,
        "width": width_source,
        "tolerance": _tolerance(design.frame),
        "legal_height_band_m": list(_legal_height_band(hump, design.frame)),
        "calming_height_band_m": None if calming_band is None else list(calming_band),
    }


def design_document(
    design: Design,
    *,
    candidates: Sequence[Candidate],
    baselines: Sequence[Candidate],
    front: Sequence[Candidate],
    best: Candidate | None,
    timing: dict[str, float] | None = None,
    calming_band: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """The ``design.json`` document (``timing``: set-up and candidates [s];
    ``calming_band``: the chosen hump's built heights that still calm [m]).

    Besides every candidate: ``answer`` (:func:`roadvib.design.summary.build_sentence`),
    ``construction`` (the chosen hump's table, datum, width and tolerance), ``site`` (its
    receivers and wheel lines), the frame's texts, the profiles of the chosen design and
    the baselines (``profile``), and the warnings of the design file.
    """
    calm = design.criterion
    entries = [candidate_entry(c) for c in candidates]
    if best is not None:
        entries[best.index] = _drawn_entry(best, design)
    doc = {
        "schema": DESIGN_SCHEMA_NAME,
        "roadvib_version": __version__,
        "title": design.title,
        "source": None if design.source is None else str(design.source),
        "search": design.data["search"],
        "calming": {
            **design.data["calming"],
            "reference_speed_m_s": calm.reference_speed,
            "explicit_thresholds": calm.comfortable_max is not None,
            "comfortable_max": None if best is None else best.calming.comfortable_max,
            "uncomfortable_min": None if best is None else best.calming.uncomfortable_min,
        },
        "frame": _frame(design.frame),
        "site": _site(design),
        "receivers": list(design.site.scenario.receiver_names),
        "candidates": entries,
        "baselines": [_drawn_entry(c, design) for c in baselines],
        "pareto": [c.index for c in front],
        "best": None if best is None else best.index,
        "best_per_family": _best_per_family(candidates),
        "construction": _construction(design, best, calming_band),
        "warnings": list(getattr(design, "warnings", ())),
        "timing": timing or {},
    }
    doc["answer"] = summary.build_sentence(doc)
    return doc


def construction_csv(doc: dict[str, Any]) -> str:
    """``construction_table.csv``: a ``#`` header (the hump, station 0's road position,
    the width, the tolerance), then station [m], road x [m], height [mm] (whole mm)."""
    table = doc["construction"]
    best = doc["candidates"][doc["best"]]
    header = [
        f"# {summary.family_words(best)}, {summary.shape_details(best)}",
        f"# station 0 (the hump's start) at road x = {table['datum_road_x_m']:.3f} m; "
        f"its end at x = {table['end_road_x_m']:.3f} m; heights above the road surface",
        f"# width across the road: {table['width']}",
        f"# tolerance: {table['tolerance']}",
        "station_m,road_x_m,height_mm",
    ]
    rows = [
        f"{s:.2f},{x:.3f},{h:d}"
        for s, x, h in zip(table["stations_m"], table["road_x_m"], table["heights_mm"], strict=True)
    ]
    return "\n".join(header + rows) + "\n"


def _best_per_family(candidates: Sequence[Candidate]) -> dict[str, int]:
    out: dict[str, Candidate] = {}
    for c in candidates:
        if c.feasible and (c.family not in out or c.objective < out[c.family].objective):
            out[c.family] = c
    return {family: c.index for family, c in out.items()}


def _profile_csv(profile: Profile, step: float) -> str:
    """x [m] from the hump's start every ``step``, and its end, with z [m] (6 digits)."""
    length = profile.end - profile.start
    x = np.arange(0.0, length + 0.5 * step, step)
    x = np.r_[x[x < length - 1e-9], length] + profile.start
    z = profile.elevation(x)
    rows = "\n".join(f"{xi - profile.start:.2f},{zi:.6g}" for xi, zi in zip(x, z, strict=True))
    return f"x_m,z_m\n{rows}\n"


def _road_csv(profile: Profile) -> str:
    rows = "\n".join(
        f"{float(x)!r},{float(z)!r}" for x, z in zip(profile.x, profile.z, strict=True)
    )
    return f"x_m,z_m\n{rows}\n"


def write_design(
    folder: str | os.PathLike[str] | atomic.Claim,
    design: Design,
    *,
    candidates: Sequence[Candidate],
    baselines: Sequence[Candidate],
    front: Sequence[Candidate],
    best: Candidate | None,
    report: Callable[[Path, dict[str, Any]], object] | None = None,
    timing: dict[str, float] | None = None,
    calming_band: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Write the design's files into ``folder`` (atomically); return the document.

    ``folder``: a path, or the :class:`roadvib.atomic.Claim` that :func:`run_design` took
    before its search (the files then replace the claimed folder only if it did not change).
    ``report(staging, doc)`` draws the report from the document
    (:func:`roadvib.design.report.write`).
    """
    import tomli_w

    doc = design_document(
        design,
        candidates=candidates,
        baselines=baselines,
        front=front,
        best=best,
        timing=timing,
        calming_band=calming_band,
    )
    if isinstance(folder, atomic.Claim):
        staged = folder.staging()
    else:
        staged = atomic.staged_directory(Path(folder))
    with staged as staging:
        (staging / "design.json").write_text(json.dumps(doc, indent=1))
        chosen = [("best", best)] if best is not None else []
        chosen += [(f"baseline-{k}", c) for k, c in enumerate(baselines)]
        for stem, c in chosen:
            road = design.site.road_with(c.profile)
            (staging / f"road-{stem}.csv").write_text(_road_csv(road))
            name = f"{stem}_scenario.toml" if stem == "best" else f"{stem}.toml"
            data = design.site.scenario_data(f"road-{stem}.csv", f"{design.title}: {c.family}")
            header = (
                f"# written by roadvib design {__version__}: the base scenario with the "
                f"hump {c.family} from x = {design.site.start_of(c.profile):g} m\n"
            )
            (staging / name).write_text(header + tomli_w.dumps(data))
        if best is not None:
            (staging / "best_profile.csv").write_text(_profile_csv(best.profile, PROFILE_STEP))
            (staging / "construction_table.csv").write_text(construction_csv(doc), encoding="utf-8")
        if report is not None:
            report(staging, doc)
    return doc
