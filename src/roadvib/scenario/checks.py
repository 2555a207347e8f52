"""Checks of a built scenario: what ``roadvib run`` would meet, found without computing.

:func:`check_site` looks at a :class:`roadvib.scenario.Draft` (the objects its valid parts
built) and adds, each under its scenario key path and with the remedy in scenario terms:

problems (``run`` would stop on them, most of them after computing the vehicle pass)

- ``analysis.frequency_max`` above the Nyquist frequency ``analysis.sampling_rate / 2`` of
  the loads, or above the frequencies the ground model answers;
- a receiver or a point of the distance line on a wheel line (the point-load Green's
  function is singular there: the library refuses distances below 1 mm);
- a receiver--load distance beyond the ground model's ``distance_range``;
- a 3-D model (symmetric about y = 0) with a vehicle off the road's reference line;
- settings the reception metrics and standards refuse (tried on a synthetic record).

warnings (legal, but probably a mistake; each rule gives its reason beside it)

- a speed that reads like km/h, over a hump or anywhere;
- a speed near the ground's slowest wave velocity (Mach effects; the run warns too);
- a receiver within 1 m of a wheel line;
- a receiver farther than ``analysis.approach_length`` beyond the ends of the modelled road;
- a soil shear-wave velocity, Poisson ratio or density outside what soils and pavements have;
- an indoor standard (ISO 2631-2, UNI 9614, BS 6472-1, FTA) judged at a receiver with no
  building: the free field, with no building transfer.

The checks that need the vehicle pass (the loaded stretch, lift-off) are in
:mod:`roadvib.preflight`. This module holds no physics: the thresholds are plausibility
limits, and the physical checks are the library's, called on the built objects.
"""

from __future__ import annotations

import functools
import json
import math
import sys
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, TypeGuard

import numpy as np
from numpy.typing import ArrayLike

from roadvib.ground.material import implausible
from roadvib.scenario.schema import ELASTIC_KEYS, MAX_SAMPLES

if TYPE_CHECKING:  # the loader imports this module
    from roadvib.fem import FEM3D
    from roadvib.scenario.loader import Draft, VehicleRun

__all__ = [
    "HUMP_FEATURES",
    "HUMP_SPEED_WARNING",
    "NEAR_WHEEL_LINE",
    "ON_WHEEL_LINE",
    "SPEED_WARNING",
    "check_site",
    "lateral_distance",
    "road_samples_problem",
    "traffic_flows",
    "traffic_runs",
]

#: The point-load Green's function is singular on the load path: the library refuses
#: receiver--path distances below this [m] (``ground.moving``), so a scenario does too.
ON_WHEEL_LINE = 1e-3
#: Closer than this to a wheel line [m], the tyre's contact patch (0.2-0.3 m long) and the
#: pavement's own bending, which a point load on layered ground ignores, govern the motion:
#: warn that the prediction is not reliable there.
NEAR_WHEEL_LINE = 1.0
#: Above this speed [m/s] (90 km/h) over a hump, the number reads like km/h: humps and
#: cushions are built for 20-50 km/h, and a heavy vehicle does not cross one at 90 km/h.
HUMP_SPEED_WARNING = 25.0
#: Above this speed [m/s] (144 km/h) anywhere, the number reads like km/h: heavy vehicles
#: are limited to 80-100 km/h on every road.
SPEED_WARNING = 40.0
#: Feature types that are traffic-calming humps (crossed slowly).
HUMP_FEATURES = ("trapezoidal_hump", "sinusoidal_hump", "circular_hump", "plateau")
#: Near-critical speed: the library warns when the speed passes this share of the slowest
#: wave velocity of the ground (``ground.moving``: Mach effects of a moving load).
CRITICAL_SPEED_SHARE = 0.5


def lateral_distance(y: float, lines: ArrayLike) -> tuple[float, float]:
    """Distance [m] from a point at ``y`` [m] to the nearest wheel line, and that line's y."""
    lines = np.asarray(lines, dtype=float)
    k = int(np.argmin(np.abs(lines - y)))
    return float(abs(lines[k] - y)), float(lines[k])


def road_samples_problem(road: dict[str, Any]) -> str | None:
    """The problem of a road grid too fine for memory (``road.length / road.dx`` samples
    beyond :data:`MAX_SAMPLES`), or None."""
    n = road["length"] / road["dx"] + 1
    if n <= MAX_SAMPLES:
        return None
    return (
        f"road.dx: road.length / road.dx = {road['length']:g} m / {road['dx']:g} m gives "
        f"{n:.3g} profile samples, more than {MAX_SAMPLES:.0e}; raise road.dx to >= "
        f"{road['length'] / MAX_SAMPLES:.3g} m (0.01 m resolves every road feature)"
    )


def check_site(d: Draft) -> None:
    """Add the problems and warnings of the built site to the draft ``d``
    (:class:`roadvib.scenario.Draft`), each under its key path."""
    _check_frequencies(d)
    _check_wheel_lines(d)
    _check_beside_road(d)
    _check_distance_range(d)
    _check_3d_symmetry(d)
    _check_spectral(d)
    _check_traffic(d)
    _check_speeds(d)
    _check_materials(d)
    _check_reception(d)
    _check_indoor_at_free_field(d)


# -- problems ------------------------------------------------------------------------------
def _check_frequencies(d: Draft) -> None:
    if not d.ok("analysis.frequency_max", "analysis.sampling_rate"):
        return
    analysis = d.data["analysis"]
    f_max, rate = analysis["frequency_max"], analysis["sampling_rate"]
    if f_max > 0.5 * rate * (1 + 1e-12):
        d.problems.append(
            f"analysis.frequency_max: must be <= analysis.sampling_rate / 2 = {0.5 * rate:g} Hz "
            f"(the Nyquist frequency of the loads), got {f_max:g} Hz; lower "
            f"analysis.frequency_max or raise analysis.sampling_rate to >= {2 * f_max:g} Hz"
        )
    if d.propagator is None:
        return
    f_hi = d.propagator.frequency_range[1]
    if f_max > f_hi * (1 + 1e-9):
        d.problems.append(
            f"analysis.frequency_max: must be <= {f_hi:g} Hz, the highest frequency that "
            f"ground.method = {d.data['ground']['method']!r} answers, got {f_max:g} Hz; "
            "lower analysis.frequency_max or choose another ground.method"
        )


def _vehicle_lines(d: Draft) -> dict[int, tuple[float, ...]]:
    """vehicle index -> its wheel lines' y [m], for the vehicles that built."""
    lines: dict[int, tuple[float, ...]] = {}
    for run, i in zip(d.runs, d.run_vehicles, strict=True):
        lines.setdefault(i, run.wheel_lines)
    return lines


def _points(d: Draft) -> list[tuple[str, float, float]]:
    """(key path of y, x, y) [m] of the receivers and the distance line's points."""
    points = [
        (f"receivers[{i}].y", float(x), float(y))
        for i, (x, y) in zip(d.receiver_rows, d.receivers, strict=True)
    ]
    if d.ok("analysis.distance_line") and 0 in d.receiver_rows and "analysis" in d.data:
        x0 = float(d.receivers[d.receiver_rows.index(0), 0])  # the line stands at receiver 0
        for k, y in enumerate(d.data["analysis"]["distance_line"]):
            points.append((f"analysis.distance_line[{k}]", x0, float(y)))
    return points


def _check_wheel_lines(d: Draft) -> None:
    lines = _vehicle_lines(d)
    for where, _, y in _points(d):
        for i, vehicle_lines in lines.items():
            gap, line = lateral_distance(y, vehicle_lines)
            geometry = (
                f"the wheel line of vehicles[{i}] at y = {line:g} m (lane_offset ± track_width/2)"
            )
            if gap < ON_WHEEL_LINE:
                d.problems.append(
                    f"{where}: {y:g} m lies on {geometry}: the point-load Green's function is "
                    f"singular there (distance < {ON_WHEEL_LINE:g} m) and the run would stop; "
                    f"move the point off the wheel line (or change vehicles[{i}].lane_offset)"
                )
            elif gap < NEAR_WHEEL_LINE:
                d.warnings.append(
                    f"{where}: {y:g} m is {gap:.3g} m from {geometry}: closer than "
                    f"{NEAR_WHEEL_LINE:g} m the tyre patch and the pavement, which a point load "
                    "ignores, govern the motion; the prediction is not reliable there"
                )


def _check_beside_road(d: Draft) -> None:
    """A receiver beyond the road's ends by more than the approach length: the dynamic
    loads act on the road, so none of them comes near it (the run warns "widen it" at
    best); almost always a coordinate from another origin than the road's."""
    if not (d.roads and d.ok("analysis.approach_length")):
        return
    start = min(p.start for p in d.roads.values())
    end = max(p.end for p in d.roads.values())
    approach = d.data["analysis"]["approach_length"]
    for i, (x, _) in zip(d.receiver_rows, d.receivers, strict=True):
        gap = max(start - x, x - end)
        if gap > approach:
            d.warnings.append(
                f"receivers[{i}].x: {x:g} m is {gap:.4g} m beyond the modelled road, which runs "
                f"from {start:g} m (road.start) to {end:g} m (road.start + road.length): "
                f"farther than analysis.approach_length = {approach:g} m, so no dynamic load "
                "of the pass comes near it; give x in the road's frame, or lengthen road.length"
            )


def _check_distance_range(d: Draft) -> None:
    """The farthest receiver--load distance against the model's range (superposition
    models only: the 3-D model sizes its box to the loads and receivers of each run)."""
    needed = ("analysis.approach_length", "analysis.distance_line")
    if d.propagator is None or _is_fem3d(d.propagator):
        return
    if not (d.receivers_complete and d.vehicles_complete and d.ok(*needed)):
        return
    d_hi = d.propagator.distance_range[1]
    if not math.isfinite(d_hi):
        return
    approach = d.data["analysis"]["approach_length"]
    x = d.receivers[:, 0]
    x_lo, x_hi = x.min() - approach, x.max() + approach
    lines = [y for vehicle_lines in _vehicle_lines(d).values() for y in vehicle_lines]
    farthest, where = 0.0, ""
    for path, px, py in _points(d):
        across = max(abs(py - line) for line in lines)
        r = math.hypot(max(px - x_lo, x_hi - px), across)
        if r > farthest:
            farthest, where = r, path
    if farthest > d_hi * (1 + 1e-12):
        d.problems.append(
            f"{where}: the farthest load point is {farthest:.4g} m away (along the loaded "
            f"stretch, receivers' x ± analysis.approach_length = {approach:g} m), beyond the "
            f"{d_hi:g} m that ground.method = {d.data['ground']['method']!r} answers; move "
            "the point closer or shorten analysis.approach_length"
        )


def _is_fem3d(propagator: object) -> TypeGuard[FEM3D]:
    """Whether ``propagator`` is the 3-D model (without importing the FE package, ~1 s,
    for a scenario that does not use it)."""
    fem = sys.modules.get("roadvib.fem")
    return fem is not None and isinstance(propagator, fem.FEM3D)


def _check_3d_symmetry(d: Draft) -> None:
    if not _is_fem3d(d.propagator) or not d.propagator.symmetric:
        return
    for run, i in zip(d.runs, d.run_vehicles, strict=True):
        if abs(run.lane_offset) > 1e-9:
            d.problems.append(
                f"vehicles[{i}].lane_offset: must be 0 m with ground.method = 'fem_3d' (the "
                f"3-D model is symmetric about the road's reference line y = 0), got "
                f"{run.lane_offset:g} m; centre the vehicle and give the receivers' y "
                "relative to its centre line"
            )


def _check_spectral(d: Draft) -> None:
    """The spectral roughness path is linear and superposes point loads: no unilateral
    contact, no 3-D finite elements."""
    if getattr(d, "roughness", None) is None:
        return
    if _is_fem3d(d.propagator):
        d.problems.append(
            'analysis.roughness_method: "spectral" needs a superposing ground model (the '
            "Green's functions along the wheel path); ground.method = 'fem_3d' marches in "
            'time: use "realisation" with it'
        )
    for run, i in zip(d.runs, d.run_vehicles, strict=True):
        if run.contact == "unilateral":
            d.problems.append(
                f'vehicles[{i}].contact: "unilateral" is nonlinear, and the spectral path of '
                'analysis.roughness_method = "spectral" is linear; use contact = "bilateral" '
                'or roughness_method = "realisation"'
            )


def traffic_flows(data: dict[str, Any]) -> list[Any]:
    """The ``traffic.flows`` of a resolved scenario ([] without any)."""
    return (data.get("traffic") or {}).get("flows") or []


def traffic_runs(data: dict[str, Any], runs: list[VehicleRun]) -> list[tuple[int, Any, str | None]]:
    """(flow index, the run it names or None, what is wrong or None) for each
    ``traffic.flows`` entry: a flow names a vehicle by index and, for a vehicle with
    several speeds, one of them."""
    out: list[tuple[int, Any, str | None]] = []
    for f, flow in enumerate(traffic_flows(data)):
        mine = [run for run in runs if run.vehicle_index == flow.get("vehicle")]
        if not mine:
            out.append((f, None, f"vehicle: no vehicle {flow.get('vehicle')} in [[vehicles]]"))
            continue
        speed = flow.get("speed")
        index = flow.get("vehicle")
        speeds = ", ".join(f"{run.speed:g}" for run in mine)
        if speed is None and len(mine) > 1:
            out.append(
                (
                    f,
                    None,
                    f": vehicle {index} runs at several speeds (vehicles[{index}].speed: "
                    f"{speeds} m/s): give speed, one of them",
                )
            )
            continue
        match = [run for run in mine if speed is None or abs(run.speed - speed) < 1e-9]
        if not match:
            out.append(
                (
                    f,
                    None,
                    f"speed: must be one of vehicles[{index}].speed ({speeds} m/s), got "
                    f"{speed:g} m/s",
                )
            )
            continue
        out.append((f, match[0], None))
    return out


def _check_period_cover(d: Draft, periods: list[dict[str, Any]]) -> None:
    """Warn where the periods do not cover the day once: FTA's class counts the events
    per day over the periods given."""
    minutes = np.zeros(24 * 60, dtype=int)
    for p in periods:
        start, end = round(60 * p["start_hour"]), round(60 * p["end_hour"])
        length = (end - start) % (24 * 60) or 24 * 60
        minutes[(start + np.arange(length)) % (24 * 60)] += 1
    uncovered, overlap = np.sum(minutes == 0) / 60, np.sum(minutes > 1) / 60
    if uncovered or overlap:
        d.warnings.append(
            f"traffic.periods: they leave {uncovered:g} h of the day uncovered and overlap "
            f"for {overlap:g} h: FTA's event class counts the passages of the periods as "
            "given (events per day), so cover the 24 h once for a daily count"
        )


def _check_traffic(d: Draft) -> None:
    if not d.ok("traffic"):
        return
    periods = d.data["traffic"]["periods"]
    names = [p["name"] for p in periods]
    for i, name in enumerate(names):
        if name in names[:i]:
            d.problems.append(f"traffic.periods[{i}].name: duplicate period name {name!r}")
    if periods:
        _check_period_cover(d, periods)
    n_periods = len(periods) or 2  # default: day and night
    for f, flow in enumerate(traffic_flows(d.data)):
        rates = flow["per_hour"]
        if isinstance(rates, list) and len(rates) not in (1, n_periods):
            d.problems.append(
                f"traffic.flows[{f}].per_hour: give one rate [1/h] for every period or one "
                f"per period ({n_periods}: {', '.join(names) or 'day, night'}), got "
                f"{len(rates)}"
            )
    if not d.vehicles_complete:
        return
    for f, _, problem in traffic_runs(d.data, d.runs):
        if problem:
            # a problem of the whole flow starts with ':' (its path is the flow's table)
            joint = "" if problem.startswith(":") else "."
            d.problems.append(f"traffic.flows[{f}]{joint}{problem}")


def _check_reception(d: Draft) -> None:
    """The metrics and standards of a run, tried on a synthetic record with the scenario's
    sampling rate: what they refuse (bands past the Nyquist frequency, a frequency_max
    below the first band, a standard's setting), the run would refuse after computing."""
    keys = ("analysis.frequency_max", "analysis.sampling_rate", "assessment")
    if not d.ok(*keys) or any(p.startswith("analysis.frequency_max:") for p in d.problems):
        return
    analysis = d.data["analysis"]
    settings = json.dumps(d.data["assessment"], sort_keys=True)
    problem = _reception_problem(analysis["sampling_rate"], analysis["frequency_max"], settings)
    if problem:
        d.problems.append(problem)


@functools.lru_cache(maxsize=256)
def _reception_problem(rate: float, f_max: float, settings: str) -> str | None:
    """What the reception refuses at ``rate`` [Hz], ``f_max`` [Hz] and the assessment
    ``settings`` (JSON), or None. Cached: it depends on nothing else (a fixed 4 s record),
    and a sweep or ``check`` of many files asks the same again."""
    from roadvib.motion import GroundMotion
    from roadvib.reception.assessment import assess, receiver_metrics

    n = max(64, round(4.0 * rate))  # a 4 s record (64 samples at least)
    t = np.arange(n) / rate
    f0 = min(10.0, 0.2 * f_max)  # a tone well inside the band analysed
    envelope = np.sin(np.pi * t / t[-1]) ** 2
    v = 1e-4 * envelope * np.sin(2 * np.pi * f0 * t)  # [m/s]
    u = np.cumsum(v) / rate
    a = np.gradient(v, t)
    motion = GroundMotion(t, np.array([[0.0, 1.0]]), u[None], v[None], a[None])
    try:
        values = receiver_metrics(motion, f_max)
    except ValueError as exc:
        return (
            f"analysis.frequency_max: the reception metrics refuse frequency_max = {f_max:g} "
            f"Hz with analysis.sampling_rate = {rate:g} Hz: {exc}. The 1/3-octave bands run "
            "from 1 Hz up to the highest band frequency_max holds in full (at most 100 Hz), "
            "and the top band's upper edge "
            "(1.12 x its mid frequency) must lie below sampling_rate / 2: raise "
            "analysis.sampling_rate, or change analysis.frequency_max"
        )
    try:
        assess(values, 0, json.loads(settings))
    except (ValueError, KeyError) as exc:
        return f"assessment: the standards refuse these settings: {exc}"
    return None


# -- warnings ------------------------------------------------------------------------------
def _speed_paths(d: Draft) -> Iterator[tuple[str, Any, int]]:
    """(key path, speed [m/s], vehicle index) of every speed of the vehicles that built."""
    for i in dict.fromkeys(d.run_vehicles):
        speed = d.data["vehicles"][i]["speed"]
        if isinstance(speed, list):
            yield from ((f"vehicles[{i}].speed[{k}]", s, i) for k, s in enumerate(speed))
        else:
            yield f"vehicles[{i}].speed", speed, i


def _humps(d: Draft) -> list[str]:
    """Key paths of the hump features of the road and its variants."""
    road = d.data.get("road")
    if not isinstance(road, dict):
        return []
    found = []
    tables = [("road", road)] + [
        (f"road.variants[{k}]", v) for k, v in enumerate(road.get("variants") or [])
    ]
    for where, table in tables:
        features = table.get("features") if isinstance(table, dict) else None
        for j, f in enumerate(features if isinstance(features, list) else []):
            if isinstance(f, dict) and f.get("type") in HUMP_FEATURES:
                found.append(f"{where}.features[{j}]")
    return found


def _check_speeds(d: Draft) -> None:
    humps = _humps(d)
    c_slow = getattr(d.propagator, "slowest_wave_velocity", None)
    for where, speed, _ in _speed_paths(d):
        km_h = 3.6 * speed
        meant = f"did you mean km/h? ({speed:g} km/h = {speed / 3.6:.3g} m/s)"
        if humps and speed > HUMP_SPEED_WARNING:
            d.warnings.append(
                f"{where}: {speed:g} m/s is {km_h:.0f} km/h over a speed hump ({humps[0]}) — "
                f"{meant}"
            )
        elif speed > SPEED_WARNING:
            d.warnings.append(f"{where}: {speed:g} m/s is {km_h:.0f} km/h — {meant}")
        if c_slow is not None and speed > CRITICAL_SPEED_SHARE * c_slow:
            d.warnings.append(
                f"{where}: {speed:g} m/s is more than half the slowest wave velocity of the "
                f"ground ({c_slow:.4g} m/s): near-critical speed, expect Mach effects (the run "
                "warns too)"
            )


def _check_materials(d: Draft) -> None:
    """The library's plausibility bounds (:func:`roadvib.ground.material.implausible`),
    each finding under the material's key path."""
    for where, m in d.materials.items():
        spec = _material_spec(d, where)
        given = tuple(k for k in ELASTIC_KEYS if k in spec)
        for key, message in implausible(m, given):
            d.warnings.append(f"{where}{'.' + key if key else ''}: {message}")


def _check_indoor_at_free_field(d: Draft) -> None:
    """An indoor standard (people in a building: ISO 2631-2, UNI 9614, BS 6472-1, FTA)
    judged at a receiver with no building sees the ground's motion, without the building's
    coupling loss and its floors' resonance (which can amplify it several times): the
    verdict is not the occupants'."""
    from roadvib.reception.assessment import INDOOR
    from roadvib.reception.standards import load_table

    if not d.ok("assessment.standards") or "assessment" not in d.data:
        return
    indoor = [n for n in dict.fromkeys(d.data["assessment"]["standards"]) if n in INDOOR]
    bare = [
        (i, d.data["receivers"][i]["name"])
        for i in d.receiver_rows
        if d.data["receivers"][i].get("building") is None
    ]
    if not (indoor and bare):
        return
    names = ", ".join(load_table(n)["standard"] for n in indoor)
    where = ", ".join(f"receivers[{i}] ({name!r})" for i, name in bare)
    has, it = ("has", "it is") if len(bare) == 1 else ("have", "they are")
    d.warnings.append(
        f"assessment.standards: {names} judge people inside a building, but {where} "
        f"{has} no building: {it} judged on the free-field motion, with no coupling loss "
        "and no floor resonance (a floor can amplify it several times near its natural "
        f"frequency); give receivers[{bare[0][0]}].building (a preset) to judge the floors, "
        "or leave the indoor standards out for a point on the ground"
    )


def _material_spec(d: Draft, where: str) -> Any:
    ground = d.data["ground"]
    if where == "ground.halfspace":
        return ground["halfspace"]
    return ground["layers"][int(where[len("ground.layers[") : -1])]
