"""Preflight: every problem of a scenario that ``roadvib run`` would meet, found before it
propagates anything, each under its scenario key path with the remedy in scenario terms.

:func:`check` is what ``roadvib check``, ``run`` and ``compare`` load a scenario with:

1. :func:`roadvib.scenario.draft`: the schema, the library constructors (from the valid
   parts) and the checks of the built site (:mod:`roadvib.scenario.checks`);
2. the vehicle passes, as the run computes them first (:func:`roadvib.runner.pass_loads`
   for every road × vehicle run, tens of milliseconds each): the library's warnings while
   they are computed are caught and, with the case warnings the run will store
   (:mod:`roadvib.scenario.passes`), reported under key paths instead of the library's
   terms -- the loaded stretch that misses the pass (the run stops), or leaves out part of
   the dynamic load (which ``analysis.approach_length`` would take it in), a stretch of
   rough road too short for the statistics, a wheel that lifts off (set
   ``vehicles[i].contact``);
3. the finite-element plan (:func:`roadvib.runner.plan`): a model the library refuses to
   build (memory) is a problem here, not after minutes of set-up;
4. the cost (:mod:`roadvib.cost`): the planned peak memory and run time, a warning when
   they exceed the memory available or an hour, and, for a refusal or a warning, the
   remedies with their effect planned again (:func:`planned_cost` gives the plan).

Problems raise :class:`roadvib.scenario.ScenarioError` listing all of them (and the
warnings); warnings alone come back as ``Scenario.warnings`` (those of the passes also as
``Scenario.pass_warnings``: the run states them with its cases). Nothing is propagated.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import weakref
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from roadvib import _checks, cost, machine, runner, scenario
from roadvib.scenario import passes
from roadvib.scenario.schema import MAX_SAMPLES

if TYPE_CHECKING:
    from roadvib.cost import Estimate
    from roadvib.fem.integrate import RunEstimate
    from roadvib.loads import MovingLoads
    from roadvib.road import RoadSurface

    #: The finite-element plan of a scenario: (label, estimate) per FE run.
    Plan = list[tuple[str, RunEstimate]]

__all__ = ["PASS_CACHE_SIZE", "check", "check_dict", "check_passes", "plan", "planned_cost"]


def check(path: str | os.PathLike[str]) -> scenario.Scenario:
    """Read a scenario file and check everything a run would meet (module docstring).

    Returns
    -------
    Scenario
        With ``warnings`` (key path and message each): legal values that look wrong, and
        what the run will warn about.

    Raises
    ------
    ScenarioError
        Listing every problem with its key path (and the warnings found with them).
    """
    path = Path(path)
    return check_dict(scenario.read(path), path)


def check_dict(data: Mapping[str, Any], source: Path | None = None) -> scenario.Scenario:
    """:func:`check` for a scenario given as a mapping (``source``: the file it came from)."""
    d = scenario.draft(data, source)
    estimates = check_passes(d)
    if d.problems:
        raise d.error()
    spent = _cost_check(d, estimates)
    sc = d.scenario()
    if estimates is not None:
        _PLANS[sc] = estimates
    if spent is not None:
        _COSTS[sc] = spent
    return sc


def check_passes(d: scenario.Draft) -> Plan | None:
    """Compute every vehicle pass of the draft ``d`` as the run would and add what it meets
    to ``d.problems`` / ``d.warnings``; then the finite-element plan, which is returned
    (None when it could not be made)."""
    needed = ("analysis.sampling_rate", "analysis.vehicle_method", "analysis.approach_length")
    if not (d.roads and d.runs and d.receivers_complete and d.ok(*needed, "analysis")):
        return None
    sc = d.scenario()
    failed = False
    for road_name, profile in d.roads.items():
        for run, v in zip(d.runs, d.run_vehicles, strict=True):
            key = _pass_key(d, road_name, profile, run, v)
            if key not in _PASSES:
                _PASSES[key] = _pass_findings(d, sc, road_name, profile, run, v)
                while len(_PASSES) > PASS_CACHE_SIZE:
                    _PASSES.pop(next(iter(_PASSES)))
            problems, found = _PASSES[key]
            d.problems += problems
            d.warnings += found
            d.pass_warnings += found
            failed = failed or bool(problems)
    return None if failed else _check_plan(d, sc)


#: How many passes' findings :func:`check_passes` remembers (a few kB each).
PASS_CACHE_SIZE = 256
#: pass key -> (problems, warnings): checking files that differ elsewhere (a sweep's cases, a
#: check after an edit of the ground) does not compute the same pass again.
_PASSES: dict[str, tuple[list[str], list[str]]] = {}
#: the plan of each scenario that check() returned (``roadvib check`` prints it)
_PLANS: weakref.WeakKeyDictionary[scenario.Scenario, Plan] = weakref.WeakKeyDictionary()
#: the planned cost of each scenario that check() returned
_COSTS: weakref.WeakKeyDictionary[scenario.Scenario, Estimate] = weakref.WeakKeyDictionary()


def _pass_key(
    d: scenario.Draft, road_name: str, profile: RoadSurface, run: scenario.VehicleRun, v: int
) -> str:
    """Everything a pass's findings depend on: the vehicle's table, the speed, the road's
    samples, the analysis settings and the receivers (their findings quote them)."""
    rows = [d.data["receivers"][i] for i in d.receiver_rows]
    spec = [d.data["vehicles"][v], v, run.speed, road_name, len(d.roads), d.data["analysis"], rows]
    digest = hashlib.sha1(json.dumps(spec, sort_keys=True, default=str).encode())
    for samples in profile.samples():
        digest.update(np.ascontiguousarray(samples).tobytes())
    return digest.hexdigest()


def _pass_findings(
    d: scenario.Draft,
    sc: scenario.Scenario,
    road_name: str,
    profile: RoadSurface,
    run: scenario.VehicleRun,
    v: int,
) -> tuple[list[str], list[str]]:
    """The problems and warnings of one pass of ``run`` over ``profile``."""
    where = _speed_path(d, v, run.speed)
    case = f"vehicles[{v}] ({run.label})" + (f" on road {road_name!r}" if len(d.roads) > 1 else "")
    too_long = _samples_problem(d, where, run, profile)
    if too_long:
        return [too_long], []
    with _caught() as caught:
        try:
            loads, propagated = runner.pass_loads(sc, profile, run)
        except ValueError as exc:
            return [_pass_problem(d, v, run, profile, exc)], []
        asymmetric = _symmetry_problem(sc, v, case, run, propagated)
        if asymmetric:
            return [asymmetric], []
        flags = (
            passes.lift_off_warning(run, loads),
            passes.roll_warning(run, loads),
            passes.stretch_warning(sc, profile, run, loads),
            passes.rough_road_warning(sc, profile, run),
        )
    found = [f"{where}: {case}: {w['message']}" for w in caught]
    for flag in flags:
        if flag is not None:
            found.append(_case_flag(d, profile, where, v, case, flag))
    return [], found


def plan(sc: scenario.Scenario) -> Plan:
    """:func:`roadvib.runner.plan` of a scenario: the one :func:`check` made when it
    returned ``sc``, else made now with the pass warnings it meets on the way silenced
    (the 3-D plan computes a pass; :func:`check` reports its warnings)."""
    if sc in _PLANS:
        return _PLANS[sc]
    with _caught():
        made: Plan = runner.plan(sc)
    return made


def planned_cost(sc: scenario.Scenario) -> Estimate | None:
    """The planned cost of a run of ``sc`` (:func:`roadvib.cost.estimate`): the one
    :func:`check` made when it returned ``sc``, else made now (None when the plan cannot
    be made)."""
    if sc in _COSTS:
        return _COSTS[sc]
    try:
        with _caught():
            return cost.estimate(sc, plan(sc))
    except (ValueError, MemoryError):
        return None


def _cost_check(d: scenario.Draft, estimates: Plan | None) -> Estimate | None:
    """The planned cost of the checked draft ``d`` (None when its plan could not be made);
    its warnings (:func:`roadvib.cost.cost_warnings`) go to ``d.warnings``."""
    if estimates is None:
        return None
    sc = d.scenario()
    try:
        with _caught():
            spent = cost.estimate(sc, estimates)
            d.warnings += cost.cost_warnings(sc, spent)
    except (ValueError, MemoryError):
        return None
    return spent


def _refusal_remedies(d: scenario.Draft) -> str:
    """For a run refused for its memory: the settings that bring it within the limit, each
    with its cost planned again ("; planned again: analysis.frequency_max = 30 Hz: about
    3 GB and 40 min"), or nothing."""
    limit = machine.memory_limit()
    found = cost.remedies(d.data, d.source, lambda e: e.memory <= limit)
    return f"; planned again: {'; '.join(found)}" if found else ""


# -- catching the library's warnings ---------------------------------------------------------
@contextlib.contextmanager
def _caught() -> Iterator[list[dict[str, Any]]]:
    """Inside: roadvib's warnings (and other UserWarning, RuntimeWarning) are collected
    (:func:`roadvib._checks.collecting`: dicts with ``message``) instead of shown; other
    warnings are shown after."""
    caught: list[dict[str, Any]] = []
    with _checks.collecting(caught):
        yield caught


# -- translating to key paths ----------------------------------------------------------------
def _speed_path(d: scenario.Draft, v: int, speed: float) -> str:
    given = d.data["vehicles"][v]["speed"]
    if isinstance(given, list):
        return f"vehicles[{v}].speed[{given.index(speed)}]"
    return f"vehicles[{v}].speed"


def _road_span(d: scenario.Draft, profile: RoadSurface) -> str:
    return (
        f"the road runs from {profile.start:g} m (road.start) to {profile.end:g} m "
        f"(road.start + road.length)"
    )


def _samples_problem(
    d: scenario.Draft, where: str, run: scenario.VehicleRun, profile: RoadSurface
) -> str | None:
    """A pass too long to hold (:data:`MAX_SAMPLES` samples), before computing it."""
    try:
        settle = run.vehicle.settling_time()
    except ValueError as exc:
        return f"{where.split('.speed')[0]}: {exc}"
    wheelbase = float(np.max(run.vehicle.axle_positions))
    duration = (profile.end - profile.start + wheelbase) / run.speed + 2 * settle
    rate = d.data["analysis"]["sampling_rate"]
    n = duration * rate
    if n <= MAX_SAMPLES:
        return None
    return (
        f"{where}: the pass at {run.speed:g} m/s lasts {duration:.4g} s ({_road_span(d, profile)}"
        f", plus the vehicle's settling), {n:.3g} samples at analysis.sampling_rate = "
        f"{rate:g} Hz, more than {MAX_SAMPLES:.0e}; raise the speed, shorten road.length or "
        "lower analysis.sampling_rate"
    )


def _stretch(d: scenario.Draft) -> tuple[float, float, float]:
    approach = d.data["analysis"]["approach_length"]
    x = d.receivers[:, 0]
    return float(x.min()) - approach, float(x.max()) + approach, approach


def _off_road(d: scenario.Draft, profile: RoadSurface) -> list[str]:
    """Key paths of the receivers whose own x ± approach_length misses the road."""
    approach = d.data["analysis"]["approach_length"]
    out: list[str] = []
    for i, (x, _) in zip(d.receiver_rows, d.receivers, strict=True):
        if x + approach < profile.start or x - approach > profile.end:
            out.append(f"receivers[{i}].x")
    return out


def _pass_problem(
    d: scenario.Draft, v: int, run: scenario.VehicleRun, profile: RoadSurface, exc: Exception
) -> str:
    """The run's failure to cut the propagated stretch out of the pass, in scenario terms."""
    if "no part of the pass" not in str(exc):
        return f"vehicles[{v}]: {exc}"
    x_lo, x_hi, approach = _stretch(d)
    stretch = (
        f"the loaded stretch, receivers' x ± analysis.approach_length = [{x_lo:g}, {x_hi:g}] m"
    )
    off = _off_road(d, profile)
    if len(off) == len(d.receiver_rows):  # every receiver's stretch misses the road
        return (
            f"{off[0]}: {stretch}, misses the pass of vehicles[{v}] ({_road_span(d, profile)}), "
            "so the run would stop; put the receivers beside the modelled road, or lengthen "
            "road.length or analysis.approach_length"
            + (f" (also {', '.join(off[1:])})" if len(off) > 1 else "")
        )
    # the stretch overlaps the road, which the pass covers: it is too short for the vehicle
    wheelbase = float(np.max(run.vehicle.axle_positions))
    spread = float(np.ptp(d.receivers[:, 0]))
    need = np.ceil(0.5 * (wheelbase - spread) + 1.0)
    return (
        f"analysis.approach_length: {approach:g} m gives {stretch}, too short for the "
        f"{wheelbase:g} m wheelbase of vehicles[{v}]: no two samples have every axle on it and "
        f"the run would stop; raise analysis.approach_length to >= {need:g} m"
    )


def _symmetry_problem(
    sc: scenario.Scenario, v: int, case: str, run: scenario.VehicleRun, propagated: MovingLoads
) -> str | None:
    """The 3-D model's symmetry plane needs loads symmetric about y = 0: a rolling vehicle
    over a one-sided feature has unequal wheels even when centred."""
    from roadvib.fem import FEM3D
    from roadvib.fem.box3d.moving import symmetric_half

    if not (isinstance(sc.propagator, FEM3D) and sc.propagator.symmetric):
        return None
    if abs(run.lane_offset) > 1e-9:
        return None  # reported under vehicles[i].lane_offset (scenario.checks)
    try:
        symmetric_half(propagated)
    except ValueError:
        return (
            f"vehicles[{v}]: {case}: the fem_3d model has a symmetry plane on y = 0 and needs "
            "wheels symmetric about it, but this pass loads its left and right wheels "
            "differently (lane_offset, or a rolling vehicle over a feature under one side); "
            "centre the vehicle and the feature, or remove roll_inertia"
        )
    return None


def _case_flag(
    d: scenario.Draft, profile: RoadSurface, where: str, v: int, case: str, flag: dict[str, Any]
) -> str:
    """A case warning of the runner (:data:`roadvib.runner.CaseResult.warnings`) in
    scenario terms."""
    if flag["kind"] == "load_outside_stretch":
        off = _off_road(d, profile)
        key = off[0] if off else "analysis.approach_length"
        beside = ", or put the receivers beside the road features" if off else ""
        return f"{key}: {case}: {flag['message']}{beside}"
    if flag["kind"] == "rough_road_stretch":
        key = "analysis.approach_length" if flag["covers_stretch"] else "road.length"
        return f"{key}: {case}: {flag['message']}"
    if flag["kind"] == "lift_off" and flag["contact"] == "bilateral":
        return (
            f"{where}: axle {flag['axle']} of {case} lifts off (contact force "
            f"{flag['force'] / 1e3:.3g} kN at x = {flag['position']:.1f} m): the linear vehicle "
            f"model is invalid there and run keeps the result flagged; set "
            f"vehicles[{v}].contact = 'unilateral' (the runner then uses the time-domain "
            "vehicle method for it), or lower the speed"
        )
    if flag["kind"] == "lift_off":
        return (
            f"{where}: axle {flag['axle']} of {case} lifts off the road for "
            f"{1e3 * flag['airborne']:.0f} ms at x = {flag['position']:.1f} m; the "
            "unilateral contact lets it (for information)"
        )
    if flag["kind"] == "roll_ignored":
        return (
            f"{where}: {case}: the two wheel lines meet different profiles and the "
            f"pitch-plane model follows their mean (each axle's total force, shared equally: "
            f"a single wheel's lift-off is not seen); give vehicles[{v}].roll_inertia [kg m2] "
            "to model the roll"
        )
    return f"{where}: {case}: {flag['message']}"


def _memory_check(d: scenario.Draft, sc: scenario.Scenario) -> tuple[str | None, str | None]:
    """The run's planned memory against the limit (:func:`roadvib.runner.memory_problem`),
    once the scenario has no other problem (a site that cannot be built is reported by its
    own checks); the passes it computes again warn nothing new."""
    if d.problems:
        return None, None
    try:
        with _caught():
            return runner.memory_problem(sc)
    except ValueError:
        return None, None


def _check_plan(d: scenario.Draft, sc: scenario.Scenario) -> Plan | None:
    """The finite-element runs' plan (returned); what the library refuses to build is a
    problem."""
    if d.propagator is None:
        return None
    try:
        with _caught() as caught:
            estimates: Plan = runner.plan(sc)
    except (ValueError, MemoryError) as exc:
        memory = isinstance(exc, MemoryError) or "memory" in str(exc)
        d.problems.append(
            f"ground.method: the finite-element model of {d.data['ground']['method']!r} is "
            f"refused: {exc}" + (_refusal_remedies(d) if memory else "")
        )
        return None
    problem, warning = _memory_check(d, sc)
    if problem is not None:
        d.problems.append(problem + _refusal_remedies(d))
        return None
    if warning is not None:
        d.warnings.append(warning)
    # the plan of the 3-D model computes a pass again: its warnings are reported above
    said = ("outside the propagated stretch", "contact force goes negative")
    for message in [w["message"] for w in caught]:
        if not any(s in message for s in said):
            d.warnings.append(f"ground.method: {message}")
    return estimates
