"""The ``inputs`` block of ``results.json``: what a scenario's results were computed for.

One block per scenario (``docs/results.md``), assembled from the resolved scenario and the
library objects it built, so that a report states its inputs without the scenario file:
the ground as a table of layers (each material's given constants and the ones
:class:`~roadvib.ground.material.Material` derives, its damping as given and as derived),
the road (its base, its features and variants with their dimensions, the ISO 8608 class and
seed, the CSV file), each vehicle (its source, masses, stiffnesses and stated assumptions),
the receivers with their lateral distances to each wheel line, the buildings, the traffic
flows by class, speed and period, the analysis and assessment settings (the defaults
marked), the roadvib version and the scenario's SHA-256 (:func:`scenario_sha256`).

Nothing here computes physics: every derived number is the library objects' own.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from roadvib import __version__
from roadvib._checks import InputWarning
from roadvib.ground.material import Material
from roadvib.profiles import ISO8608_N0
from roadvib.reception.exposure import periods_of
from roadvib.results.building import building_parameters
from roadvib.scenario.checks import traffic_runs
from roadvib.scenario.schema import ANALYSIS, ASSESSMENT, ELASTIC_KEYS, FEATURES, ROAD, VEHICLE
from roadvib.scenario.validator import Field, Section, Variant
from roadvib.stochastic import RoughnessPSD
from roadvib.vehicles import PRESETS

if TYPE_CHECKING:
    from roadvib.scenario import Scenario, VehicleRun

__all__ = ["inputs_entry", "parameters_text", "scenario_sha256"]

#: The frequency at which a Kelvin--Voigt material's loss factor ωD is stated besides the
#: highest frequency analysed [Hz] (the middle of the 5-30 Hz building band).
DAMPING_FREQUENCY = 10.0


def scenario_sha256(data: Mapping[str, Any]) -> str:
    """The SHA-256 of a resolved scenario (``Scenario.data``), hex: its JSON with sorted
    keys and no spaces, so the same inputs give the same hash in every run and any change
    of a value (a default filled in included) changes it."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _number(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def parameters_text(
    values: Mapping[str, Any], spec: Section | Variant, skip: Iterable[str] = ()
) -> str:
    """``"depth 0.03 m, width 0.8 m, position 30 m"``: the entries of a resolved table with
    the units of the scenario schema (``spec``: its :class:`Section` or :class:`Variant`),
    ``None`` values and the keys of ``skip`` left out."""
    if isinstance(spec, Variant):
        spec = spec.variants[values[spec.key]]
        skip = (*skip, "type", "model", "preset")
    parts: list[str] = []
    for key, value in values.items():
        if key in skip or value is None or isinstance(value, dict | list):
            continue
        field = spec.fields.get(key) if isinstance(spec, Section) else None
        unit = field.unit if isinstance(field, Field) and field.unit else ""
        text = value.replace("_", " ") if isinstance(value, str) else _number(value)
        parts.append(f"{key.replace('_', ' ')} {text}{' ' + unit if unit else ''}")
    return ", ".join(parts)


# -- the ground ---------------------------------------------------------------------------------
def _damping(m: Material, frequency_max: float) -> dict[str, Any]:
    if m.damping_kind == "hysteretic":
        given = f"hysteretic loss factor η = {m.loss_factor:g}"
        derived = (
            f"damping ratio ζ = η/2 = {m.loss_factor / 2:.3g}, the same at every frequency "
            "(complex modulus E(1 + iη))"
        )
    elif m.damping_kind == "kelvin_voigt":
        at = [DAMPING_FREQUENCY, frequency_max]
        etas = m.loss_factor_at(np.array(at))
        given = f"Kelvin-Voigt retardation time D = {m.retardation_time:.4g} s"
        derived = "loss factor η = 2πfD: " + ", ".join(
            f"{eta:.3g} at {f:g} Hz" for f, eta in zip(at, etas, strict=True)
        )
    else:
        given, derived = "none", "undamped"
    return {
        "kind": m.damping_kind,
        "loss_factor": float(m.loss_factor),
        "retardation_time_s": float(m.retardation_time),
        "given": given,
        "derived": derived,
    }


def _material_entry(
    spec: dict[str, Any], kind: str, top: float, frequency_max: float
) -> dict[str, Any]:
    given = {k: spec[k] for k in ELASTIC_KEYS if spec.get(k) is not None}
    with warnings.catch_warnings():  # the scenario's checks report an implausible soil
        warnings.simplefilter("ignore", InputWarning)
        m = Material.from_any_two(
            density=spec["density"],
            **given,
            loss_factor=spec["loss_factor"],
            retardation_time=spec["retardation_time"],
            name=spec.get("name") or "",
        )
    return {
        "name": spec.get("name") or ("half-space" if kind == "half-space" else "layer"),
        "kind": kind,
        "top_depth_m": top,
        "thickness_m": spec.get("thickness"),
        "density_kg_m3": float(m.density),
        "shear_wave_velocity_m_s": m.shear_wave_velocity,
        "compression_wave_velocity_m_s": m.compression_wave_velocity,
        "rayleigh_velocity_m_s": m.rayleigh_velocity,
        "poisson_ratio": float(m.poisson_ratio),
        "youngs_modulus_pa": float(m.youngs_modulus),
        "shear_modulus_pa": m.shear_modulus,
        "given": ["density", *given],
        "damping": _damping(m, frequency_max),
    }


def _ground(sc: Scenario) -> dict[str, Any]:
    ground = sc.data["ground"]
    f_max = sc.data["analysis"]["frequency_max"]
    layers, top = [], 0.0
    for spec in ground["layers"]:
        layers.append(_material_entry(spec, "layer", top, f_max))
        top += spec["thickness"]
    layers.append(_material_entry(ground["halfspace"], "half-space", top, f_max))
    return {
        "method": ground["method"],
        "model": type(sc.propagator).__name__ if sc.propagator is not None else None,
        "layers": layers,
    }


# -- the road -----------------------------------------------------------------------------------
def _feature(spec: dict[str, Any]) -> dict[str, Any]:
    return {"type": spec["type"], **spec, "text": parameters_text(spec, FEATURES)}


def _file_sha256(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _base(sc: Scenario) -> dict[str, Any]:
    road = sc.data["road"]
    base = dict(road["base"])
    spectral = sc.data["analysis"]["roughness_method"] == "spectral"
    entry = {**base, "text": parameters_text(base, ROAD.fields["base"]) or "flat"}
    if base["type"] == "iso8608":
        psd = sc.roughness
        if psd is None:  # a realisation: the PSD it is drawn from
            psd = RoughnessPSD.iso8608(
                base.get("road_class"),
                road["length"],
                road["dx"],
                gd_n0=base.get("gd_n0"),
                waviness=base["waviness"],
            )
        entry["psd"] = {
            "gd_n0_m3": float(psd.gd_n0),
            "n0_cycles_per_m": ISO8608_N0,
            "waviness": float(psd.waviness),
            "band_cycles_per_m": [float(v) for v in psd.band],
            "rms_elevation_m": float(np.sqrt(psd.variance())),
        }
        entry["used_as"] = (
            "its PSD (spectral path: the expected passage; no seed is drawn)"
            if spectral
            else f"one realisation drawn with seed {base.get('seed')}"
        )
    elif base["type"] == "csv":
        folder = sc.source.parent if sc.source else Path.cwd()
        entry["file_sha256"] = _file_sha256(folder / base["path"])
        entry["used_as"] = "its PSD (spectral path)" if spectral else "the measured profile"
    return entry


def _road(sc: Scenario) -> dict[str, Any]:
    road = sc.data["road"]
    return {
        "length_m": road["length"],
        "dx_m": road["dx"],
        "start_m": road["start"],
        "contact_length_m": road["contact_length"],
        "base": _base(sc),
        "features": [_feature(f) for f in road.get("features", [])],
        "variants": [
            {"name": v["name"], "features": [_feature(f) for f in v.get("features", [])]}
            for v in road.get("variants", [])
        ],
    }


# -- vehicles, receivers, buildings ---------------------------------------------------------
def _vehicle(sc: Scenario, index: int, runs: list[VehicleRun]) -> dict[str, Any]:
    spec = sc.data["vehicles"][index]
    v = runs[0].vehicle
    preset = spec["model"] in PRESETS
    unsprung = sum(a.mass for a in v.axles)
    try:
        frequencies: list[float] = [float(f) for f in v.modes().frequency]
    except (ValueError, np.linalg.LinAlgError):  # pragma: no cover - a built vehicle has modes
        frequencies = []
    return {
        "index": index,
        "name": v.name,
        "model": spec["model"],
        "source": f"preset {spec['model']} (assumed values, stated below)"
        if preset
        else "explicit parameters in the scenario",
        "parameters": parameters_text(spec, VEHICLE, skip=("speed", "name")),
        "total_mass_kg": float(v.total_mass),
        "sprung_mass_kg": float(v.total_mass - unsprung),
        "pitch_inertia_kg_m2": _optional(getattr(v, "pitch_inertia", None)),
        "axles": [
            {
                "name": name,
                "position_m": float(a.position),
                "lateral_m": None if v.contact_lateral is None else float(v.contact_lateral[j]),
                "static_load_n": float(static),
                "unsprung_mass_kg": float(a.mass),
                "suspension_stiffness_n_m": float(a.suspension_stiffness),
                "suspension_damping_n_s_m": float(a.suspension_damping),
                "tyre_stiffness_n_m": float(a.tyre_stiffness),
                "tyre_loss_factor": float(a.tyre_loss_factor),
            }
            for j, (a, name, static) in enumerate(
                zip(v.axles, v.contact_names, v.static_loads, strict=True)
            )
        ],
        "axle_stations_m": [float(x) for x in v.axle_stations],
        "static_axle_load_n": [float(f) for f in v.static_axle_loads],
        "natural_frequencies_hz": frequencies,
        "track_width_m": float(v.track_width),
        "lane_offset_m": float(runs[0].lane_offset),
        "wheel_lines_m": [float(y) for y in runs[0].wheel_lines],
        "rolls": v.contact_lateral is not None,
        "contact": runs[0].contact,
        "speeds_m_s": [float(r.speed) for r in runs],
        "assumptions": [str(a) for a in v.assumptions],
    }


def _optional(value: float | None) -> float | None:
    return None if value is None else float(value)


def _receivers(sc: Scenario, vehicles: list[dict[str, Any]]) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for k, (name, (x, y)) in enumerate(zip(sc.receiver_names, sc.receivers, strict=True)):
        out.append(
            {
                "name": name,
                "x_m": float(x),
                "y_m": float(y),
                "building": sc.buildings[k].preset if k in sc.buildings else None,
                "wheel_line_distances": [
                    {
                        "vehicle": v["name"],
                        "line_y_m": line,
                        "distance_m": abs(float(y) - line),
                    }
                    for v in vehicles
                    for line in v["wheel_lines_m"]
                ],
            }
        )
    return out


def _buildings(sc: Scenario) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for k, b in sorted(sc.buildings.items()):
        spec = sc.data["receivers"][k].get("building") or {}
        out.append(
            {
                "receiver": sc.receiver_names[k],
                "given": sorted(key for key, value in spec.items() if value is not None),
                **building_parameters(b),
            }
        )
    return out


# -- traffic and settings -------------------------------------------------------------------
def _traffic(sc: Scenario) -> dict[str, Any] | None:
    spec = sc.data.get("traffic") or {}
    if not spec.get("flows"):
        return None
    periods = periods_of(spec)
    flows: list[dict[str, Any]] = []
    for f, run, problem in traffic_runs(sc.data, sc.runs):
        if problem:
            continue
        per_hour = np.atleast_1d(np.asarray(spec["flows"][f]["per_hour"], dtype=float))
        per_hour = np.broadcast_to(per_hour, (len(periods),)) if per_hour.size == 1 else per_hour
        counts = [float(r * p.hours) for r, p in zip(per_hour, periods, strict=True)]
        flows.append(
            {
                "flow": f,
                "vehicle": run.vehicle.name,
                "vehicle_index": run.vehicle_index,
                "speed_m_s": float(run.speed),
                "per_hour": [float(r) for r in per_hour],
                "passages": counts,
                "passages_per_day": float(sum(counts)),
            }
        )
    return {
        "periods": [
            {"name": p.name, "start_hour": p.start_hour, "end_hour": p.end_hour, "hours": p.hours}
            for p in periods
        ],
        "periods_default": "traffic.periods" in sc.defaults or not spec.get("periods"),
        "flows": flows,
    }


def _settings(sc: Scenario, section: str, spec: Section) -> list[dict[str, Any]]:
    defaulted = sc.defaulted(section)
    out: list[dict[str, Any]] = []
    for key, value in sc.data[section].items():
        field = spec.fields.get(key)
        if isinstance(field, Section) or isinstance(value, dict):
            continue
        unit = field.unit if isinstance(field, Field) else ""
        out.append({"key": key, "value": value, "unit": unit, "default": key in defaulted})
    return out


def inputs_entry(sc: Scenario) -> dict[str, Any]:
    """The ``inputs`` block of a scenario (:class:`roadvib.scenario.Scenario`): every
    input its results depend on, SI, with the derived quantities of the library objects
    (module docstring; ``docs/results.md`` lists the keys)."""
    vehicles = [
        _vehicle(sc, index, [r for r in sc.runs if r.vehicle_index == index])
        for index in dict.fromkeys(r.vehicle_index for r in sc.runs)
    ]
    return {
        "roadvib_version": __version__,
        "scenario_sha256": scenario_sha256(sc.data),
        "source": str(sc.source) if sc.source else None,
        "ground": _ground(sc),
        "road": _road(sc),
        "vehicles": vehicles,
        "receivers": _receivers(sc, vehicles),
        "buildings": _buildings(sc),
        "traffic": _traffic(sc),
        "analysis": _settings(sc, "analysis", ANALYSIS),
        "assessment": _settings(sc, "assessment", ASSESSMENT),
    }
