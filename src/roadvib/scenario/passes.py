"""A scenario's vehicle passes and what the user must know of each.

:func:`whole_pass` is the pass of one vehicle run over one road as the runner computes it
(each wheel on its wheel line); the other functions are the case warnings the runner stores
with a case beside the library's own (:attr:`roadvib.runner.CaseResult.warnings`) and that
:mod:`roadvib.preflight` reports under key paths before a run:

- :func:`lift_off_warning`, :func:`spectral_lift_off_warning`: a wheel that would leave the
  road;
- :func:`roll_warning`: a pitch-plane vehicle whose wheel lines meet different roads;
- :func:`stretch_warning`: dynamic load outside the propagated stretch (on a stationary
  rough road, the road features' only);
- :func:`rough_road_warning`: a stretch of ISO 8608 road too short for the statistics of the
  loads (:mod:`roadvib.stochastic.stretch`);
- :func:`check_warnings`: the scenario's check warnings, which no case computes again.

Each is a dict with ``kind``, ``category`` (a warning class's name) and ``message``.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from roadvib import profiles
from roadvib._checks import AccuracyWarning
from roadvib.loads import WINDOW_LOSS_WARNING, MovingLoads, window_loss
from roadvib.road import RoadSurface, wheel_line_profiles
from roadvib.scenario.roads import iso8608_law, iso8608_realisation

if TYPE_CHECKING:
    from roadvib.scenario.loader import Scenario, VehicleRun
    from roadvib.stochastic import RoughnessPSD

__all__ = [
    "SPECTRAL_LIFT_OFF_RATIO",
    "check_warnings",
    "lift_off_warning",
    "propagated_stretch",
    "roll_warning",
    "rough_road_warning",
    "spectral_lift_off_warning",
    "stationary_roughness",
    "stretch_warning",
    "whole_pass",
]


def whole_pass(sc: Scenario, road: RoadSurface | profiles.Profile, run: VehicleRun) -> MovingLoads:
    """The whole pass of ``run`` (a :class:`~roadvib.scenario.VehicleRun`) over ``road`` (a
    :class:`~roadvib.road.RoadSurface`, or one Profile under every wheel), as
    :func:`roadvib.runner.pass_loads` computes it before cutting out the propagated stretch;
    ``loads.metadata`` holds the profile followed and ``roll_ignored``."""
    analysis = sc.data["analysis"]
    surface = road if isinstance(road, RoadSurface) else RoadSurface.uniform(road)
    profile, right, roll_ignored = wheel_line_profiles(surface, run.vehicle, run.lane_offset)
    method = "time" if run.contact == "unilateral" else analysis["vehicle_method"]
    with warnings.catch_warnings():
        # a loss of contact is a case warning (lift_off_warning)
        warnings.filterwarnings("ignore", ".*contact force goes negative", AccuracyWarning)
        loads = run.vehicle.axle_loads(
            profile,
            run.speed,
            method=method,
            sampling_rate=analysis["sampling_rate"],
            contact=run.contact,
            lane_offset=run.lane_offset,
            right_profile=right,
        )
    loads.metadata.update(profile=profile, roll_ignored=roll_ignored)
    return loads


def propagated_stretch(sc: Scenario) -> tuple[float, float, float]:
    """The propagated stretch (x_lo, x_hi) [m] and ``analysis.approach_length`` [m]."""
    approach = sc.data["analysis"]["approach_length"]
    x = sc.receivers[:, 0]
    return float(x.min()) - approach, float(x.max()) + approach, approach


def stationary_roughness(sc: Scenario) -> RoughnessPSD | None:
    """The PSD of the scenario's road when it is one realisation of ISO 8608 roughness (a
    stationary rough road), else None (a smooth or measured base; the spectral path)."""
    road = sc.data["road"]
    if sc.roughness is not None or road["base"]["type"] != "iso8608":
        return None
    return iso8608_law(road)


def _features_only(sc: Scenario, surface: RoadSurface) -> RoadSurface | None:
    """``surface`` without the ISO 8608 realisation of its base: the road features alone
    on a smooth road (None without features)."""
    realised = iso8608_realisation(sc.data["road"])
    if realised.z.shape != surface.base.z.shape:
        return None
    z = surface.base.z - realised.z
    if not surface.patches and not np.any(np.abs(z) > 1e-12):
        return None
    smooth = profiles.Profile(surface.base.x, z)
    return RoadSurface(smooth, surface.patches, surface.contact_length)


def stretch_warning(
    sc: Scenario, road: RoadSurface, run: VehicleRun, loads: MovingLoads
) -> dict[str, Any] | None:
    """The case warning for a pass more than :data:`~roadvib.loads.WINDOW_LOSS_WARNING` of
    whose peak dynamic axle load lies outside the propagated stretch, with the
    ``analysis.approach_length`` that takes it in; or None.

    On a stationary rough road (an ISO 8608 realisation) the roughness loads the road
    everywhere alike, and what lies outside the stretch says nothing: there only the load of
    the road features is checked (the pass over them alone), and the roughness has
    :func:`rough_road_warning`.
    """
    x_lo, x_hi, approach = propagated_stretch(sc)
    surface = road if isinstance(road, RoadSurface) else RoadSurface.uniform(road)
    rough = stationary_roughness(sc) is not None
    if rough:
        features = _features_only(sc, surface)
        if features is None:
            return None
        loads = whole_pass(sc, features, run)
    share = window_loss(loads, x_lo, x_hi)
    if share <= WINDOW_LOSS_WARNING:
        return None
    dynamic = np.abs(loads.dynamic_force)
    significant = np.any(dynamic > WINDOW_LOSS_WARNING * dynamic.max(), axis=0)
    x = sc.receivers[:, 0]
    reach = loads.position[:, significant]
    need = max(float(x.min()) - float(reach.min()), float(reach.max()) - float(x.max()), approach)
    of = "the road features' peak dynamic axle load" if rough else "the peak dynamic axle load"
    return {
        "kind": "load_outside_stretch",
        "category": "AccuracyWarning",
        "vehicle": run.vehicle.name,
        "speed": run.speed,
        "share": share,
        "approach_length_needed_m": float(np.ceil(need)),
        "message": (
            f"{100 * share:.0f} % of {of} lies outside the propagated stretch "
            f"[{x_lo:g}, {x_hi:g}] m (receivers' x ± analysis.approach_length = "
            f"{approach:g} m; the road runs from {surface.start:g} m (road.start) to "
            f"{surface.end:g} m (road.start + road.length)), and the run leaves it out; raise "
            f"analysis.approach_length to >= {np.ceil(need):g} m"
        ),
    }


def rough_road_warning(sc: Scenario, road: RoadSurface, run: VehicleRun) -> dict[str, Any] | None:
    """The case warning for a realisation of a stationary rough road whose propagated
    stretch is too short for the statistics of the dynamic load, or None.

    The stretch holds N = n_s L statistically independent samples of each contact point's
    dynamic force (:func:`roadvib.stochastic.stretch_statistics`, L the rough road in the
    stretch); their RMS over it is uncertain by 1 / (2 √N). Above
    :data:`~roadvib.stochastic.ROUGH_STRETCH_ERROR` the case says so (``docs/roughness.md``).
    The spectral path has no such error: its values are expectations over every road.
    """
    from roadvib.stochastic import ROUGH_STRETCH_ERROR, stretch_statistics

    psd = stationary_roughness(sc)
    if psd is None:
        return None
    x_lo, x_hi, _ = propagated_stretch(sc)
    surface = road if isinstance(road, RoadSurface) else RoadSurface.uniform(road)
    lo, hi = max(x_lo, surface.start), min(x_hi, surface.end)
    stats = stretch_statistics(run.vehicle, psd, run.speed, max(hi - lo, 0.0))
    k = stats.worst
    if not stats.rms_error[k] > ROUGH_STRETCH_ERROR:
        return None
    whole = lo <= x_lo and hi >= x_hi
    covered = "all" if whole else f"[{lo:g}, {hi:g}] m"
    return {
        "kind": "rough_road_stretch",
        "category": "AccuracyWarning",
        "vehicle": run.vehicle.name,
        "speed": run.speed,
        "rough_length_m": stats.length,
        "covers_stretch": whole,
        "independent_samples": float(stats.samples[k]),
        "rms_error": float(stats.rms_error[k]),
        "length_needed_m": float(np.ceil(stats.length_for())),
        "message": (
            f"the propagated stretch [{x_lo:g}, {x_hi:g}] m holds {stats.length:.3g} m of the "
            f"ISO 8608 rough road ({covered} of it), "
            f"{stats.samples[k]:.3g} statistically independent samples of the dynamic force "
            f"of {run.vehicle.contact_names[k]} (statistical bandwidth "
            f"{stats.bandwidth[k]:.3g} cycles/m at this speed): its RMS over the stretch is "
            f"uncertain by ±{100 * stats.rms_error[k]:.0f} % (one standard error), so this "
            f"realisation is one draw of a wide spread; ±{100 * ROUGH_STRETCH_ERROR:.0f} % "
            f"needs {np.ceil(stats.length_for()):g} m of rough road in the stretch "
            "(road.length, analysis.approach_length), or use analysis.roughness_method = "
            '"spectral" for the expected values'
        ),
    }


def roll_warning(run: VehicleRun, loads: MovingLoads) -> dict[str, Any] | None:
    """The case warning for a pitch-plane vehicle whose wheel lines meet different roads
    (a speed cushion under one wheel), or None."""
    if not loads.metadata.get("roll_ignored"):
        return None
    return {
        "kind": "roll_ignored",
        "category": "AssumptionWarning",
        "vehicle": run.vehicle.name,
        "speed": run.speed,
        "message": (
            f"{run.vehicle.name}: its two wheel lines meet different profiles (a feature "
            "under one side); the pitch-plane model followed their mean, which gives each "
            "axle's total force of a linear, laterally symmetric vehicle exactly but shares "
            "it equally between the wheels, so a single wheel's loss of contact is not seen; "
            "give the vehicle roll_inertia to model its roll"
        ),
    }


#: Ratio of static load to the dynamic force's standard deviation below which the spectral
#: path warns that the linear contact is doubtful (3: the force dips below zero 0.13 % of
#: the time).
SPECTRAL_LIFT_OFF_RATIO = 3.0


def spectral_lift_off_warning(sc: Scenario, run: VehicleRun) -> dict[str, Any] | None:
    """The case warning for a rough road (spectral path) on which a wheel's linear contact
    force would go negative too often for the linear model to hold, or None."""
    from scipy import stats

    from roadvib.stochastic import contact_force_std

    # called on the spectral path only, where sc.roughness is the road's PSD (runner)
    sigma = contact_force_std(run.vehicle, sc.roughness, run.speed)  # type: ignore[arg-type]
    static = np.asarray(run.vehicle.static_loads, dtype=float)
    ratio = static / np.maximum(sigma, 1e-300)
    worst = int(np.argmin(ratio))
    if ratio[worst] >= SPECTRAL_LIFT_OFF_RATIO:
        return None
    share = 100 * stats.norm.cdf(-ratio[worst])
    return {
        "kind": "lift_off",
        "category": "AccuracyWarning",
        "vehicle": run.vehicle.name,
        "speed": run.speed,
        "axle": worst,
        "force": float(sigma[worst]),
        "contact": "bilateral",
        "message": (
            f"{run.vehicle.name} at {run.speed:.3g} m/s: on this rough road contact point "
            f"{worst}'s dynamic force has a standard deviation of {sigma[worst] / 1e3:.3g} kN, "
            f"{100 / ratio[worst]:.0f} % of its static load: the linear contact force goes "
            f"negative {share:.2g} % of the time, where a tyre would lift off; the spectral "
            'path is linear: check with roughness_method = "realisation" and contact = '
            '"unilateral"'
        ),
    }


def lift_off_warning(run: VehicleRun, loads: MovingLoads) -> dict[str, Any] | None:
    """The case warning for a wheel that loses contact during the pass, or None.

    The linear (bilateral) model's result is kept and flagged, since the linear contact
    force overestimates the load where it goes negative and the case should be rerun with
    ``contact = "unilateral"``; a unilateral run is flagged for information.
    """
    loss = loads.metadata.get("lift_off")
    if loss is None:
        return None
    speed = f"{run.speed:.3g} m/s ({3.6 * run.speed:.3g} km/h)"
    if loss.contact == "unilateral":
        advice = "the tyre force stays >= 0 (for information)"
    else:
        advice = (
            "the linear contact model is invalid there (a tyre cannot pull the road); the "
            'result is kept and flagged: rerun this vehicle with contact = "unilateral"'
        )
    return {
        "kind": "lift_off",
        # the linear model's result is doubtful; a unilateral run's is for information
        "category": "AccuracyWarning" if loss.contact == "bilateral" else "RoadvibWarning",
        "vehicle": run.vehicle.name,
        "speed": run.speed,
        "axle": loss.axle,
        "time": loss.time,
        "position": loss.position,
        "lateral": loss.lateral,
        "force": loss.force,
        "airborne": loss.airborne,
        "contact": loss.contact,
        "message": f"{run.vehicle.name} at {speed}: {loss.describe()}; {advice}",
    }


def check_warnings(sc: Scenario) -> list[dict[str, Any]]:
    """The scenario's check warnings that no case computes again (``sc.warnings`` less
    ``sc.pass_warnings``), as case warnings of kind 'check': the plausibility of the
    inputs (an :class:`~roadvib.InputWarning`'s), the planned memory (a
    :class:`~roadvib.CostWarning`'s)."""
    passes = set(getattr(sc, "pass_warnings", ()))
    return [
        {
            "kind": "check",
            "message": text,
            "category": "CostWarning" if "the run needs" in text else "InputWarning",
        }
        for text in sc.warnings
        if text not in passes
    ]
