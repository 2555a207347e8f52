"""Building a scenario's roads: the base profile, its features and variants, and the
roughness of the spectral path (:mod:`roadvib.scenario` calls :func:`build_roads`).

Every function adds the problems it finds to the draft under their key paths and leaves
out what did not build, as the rest of :mod:`roadvib.scenario` does.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from roadvib import profiles
from roadvib.road import Lateral, RoadSurface
from roadvib.scenario import checks

if TYPE_CHECKING:  # the loader imports this module
    from roadvib.scenario.loader import Draft
    from roadvib.stochastic import RoughnessPSD

__all__ = ["build", "build_roads", "iso8608_law", "iso8608_realisation", "items"]

_T = TypeVar("_T")


def items(value: Any) -> list[Any]:
    """The entries of a resolved array (empty when it was invalid or absent)."""
    return value if isinstance(value, list) else []


def build(
    path: str, errors: list[str], fn: Callable[..., _T], *args: Any, **kwargs: Any
) -> _T | None:
    """Call a library constructor; attach its ValueError to the key path."""
    try:
        return fn(*args, **kwargs)
    except (ValueError, TypeError) as exc:
        errors.append(f"{path}: {exc}")
        return None


def build_roads(d: Draft, base_dir: Path) -> dict[str, RoadSurface]:
    """Named road profiles: the base road with its features, once per variant. A road whose
    base or one of whose features is invalid is left out (its problems are reported), so
    that no later check looks at a road the file does not describe."""
    road = d.data.get("road")
    keys = ("road.length", "road.dx", "road.start", "road.base", "road.contact_length")
    if not isinstance(road, dict) or not d.ok(*keys):
        return {}
    too_fine = checks.road_samples_problem(road)
    if too_fine:
        d.problems.append(too_fine)
        return {}
    base = road["base"]
    if base["type"] == "iso8608" and base.get("seed") is None and not _spectral(d):
        d.problems += [
            "road.base.seed: required for a realisation of the rough road (any integer >= 0)",
            'analysis.roughness_method: "realisation" (the default) draws the rough road from '
            'road.base.seed; "spectral" needs no seed (the expected passage over its PSD)',
        ]
        return {}
    base_profile = _build_base(road, base_dir, d.problems)
    if base_profile is None:
        return {}
    if _spectral(d):
        base_profile = _spectral_base(d, road, base_profile)
        if base_profile is None:
            return {}
    base_features = [(f"road.features[{i}]", f) for i, f in enumerate(items(road.get("features")))]
    entries = items(road.get("variants"))
    variants: list[tuple[str | None, Any]] = [
        (f"road.variants[{k}]", v) for k, v in enumerate(entries)
    ]
    if not variants and d.ok("road.variants"):
        variants = [(None, {"name": "road", "features": []})]
    roads: dict[str, RoadSurface] = {}
    seen: set[Any] = set()
    for where, variant in variants:
        if not isinstance(variant, dict):
            continue
        own = items(variant.get("features"))
        features = base_features + [(f"{where}.features[{i}]", f) for i, f in enumerate(own)]
        name = variant.get("name")
        if name in seen and name is not None:
            d.problems.append(f"{where}.name: duplicate name {name!r}")
            continue
        seen.add(name)
        profile, patches, complete = _add_features(base_profile, features, road["dx"], d)
        surface = build(
            "road.contact_length",
            d.problems,
            RoadSurface,
            profile,
            patches,
            road["contact_length"],
        )
        if surface is not None and road["contact_length"] > 0:
            # the envelope is computed per wheel line; this one reports a bad contact length
            build("road.contact_length", d.problems, surface.profile_at, 0.0)
        whole = d.ok("road.features") and (where is None or d.ok(where)) and name is not None
        if surface is not None and complete and whole:
            roads[name] = surface  # type: ignore[index]  # `whole` holds name is not None
    return roads


def _spectral(d: Draft) -> bool:
    """Whether the scenario asks for the spectral roughness path."""
    analysis = d.data.get("analysis")
    return (
        isinstance(analysis, dict)
        and d.ok("analysis.roughness_method")
        and analysis.get("roughness_method") == "spectral"
    )


def _spectral_base(
    d: Draft, road: dict[str, Any], realised: profiles.Profile
) -> profiles.Profile | None:
    """The smooth base of a spectral scenario (its features are the deterministic part),
    with the roughness kept as a PSD in ``d.roughness``: the ISO 8608 law of the base (the
    band and tyre envelope a realisation would have), or the PSD of a measured profile."""
    from roadvib.stochastic import RoughnessPSD

    base = road["base"]
    if base["type"] == "flat":
        d.problems.append(
            'analysis.roughness_method: "spectral" needs a rough road.base (type = "iso8608" '
            'or "csv"), got type = "flat"; use "realisation" for a smooth road'
        )
        return None
    if base["type"] == "iso8608":
        d.roughness = build("road.base", d.problems, iso8608_law, road)
        start = road["start"]
    else:
        d.roughness = build(
            "road.base.path",
            d.problems,
            RoughnessPSD.from_profile,
            realised,
            contact_length=road["contact_length"],
        )
        start = realised.start
    if d.roughness is None:
        return None
    return build("road", d.problems, profiles.flat, realised.length, realised.dx, start)


def iso8608_law(road: dict[str, Any]) -> RoughnessPSD:
    """The ISO 8608 law (:class:`~roadvib.stochastic.RoughnessPSD`) of a scenario's ``road``
    table (its base of type ``iso8608``): the band a realisation of ``length`` [m] on the
    grid ``dx`` [m] holds and the tyre envelope over ``contact_length`` [m]."""
    from roadvib.stochastic import RoughnessPSD

    base = road["base"]
    return RoughnessPSD.iso8608(
        base.get("road_class"),
        road["length"],
        road["dx"],
        gd_n0=base.get("gd_n0"),
        waviness=base["waviness"],
        contact_length=road["contact_length"],
    )


def iso8608_realisation(road: dict[str, Any]) -> profiles.Profile:
    """The ISO 8608 realisation of a scenario's ``road`` table (its base of type
    ``iso8608``): ``length`` [m] from ``start`` [m] on the grid ``dx`` [m], seed 0 where the
    spectral path needs none (it uses the law, not the phases)."""
    base = road["base"]
    seed = 0 if base.get("seed") is None else base["seed"]
    return profiles.iso8608(
        base.get("road_class"),
        road["length"],
        road["dx"],
        seed,
        gd_n0=base.get("gd_n0"),
        waviness=base["waviness"],
        start=road["start"],
    )


def _build_base(road: dict[str, Any], base_dir: Path, errors: list[str]) -> profiles.Profile | None:
    base = road["base"]
    kind = base["type"]
    if kind == "flat":
        profile = build("road", errors, profiles.flat, road["length"], road["dx"], road["start"])
    elif kind == "iso8608":
        if ("road_class" in base) == ("gd_n0" in base):
            errors.append("road.base: give exactly one of road_class (A-H) and gd_n0 [m3]")
            return None
        profile = build("road.base", errors, iso8608_realisation, road)
    else:
        csv_path = Path(base["path"])
        if not csv_path.is_absolute():
            csv_path = base_dir / csv_path
        profile = build("road.base.path", errors, profiles.from_csv, csv_path)
        if profile is not None:
            profile = build("road.base.path", errors, _modelled_stretch, profile, road)
    return profile


def _modelled_stretch(measured: profiles.Profile, road: dict[str, Any]) -> profiles.Profile:
    """The measured profile on the modelled road: ``length`` [m] from ``start`` [m] on the
    grid ``dx`` [m], as a flat or ISO 8608 road is (a long survey keeps only that stretch).

    Raises ValueError when the file does not cover the stretch (within one of its steps).
    """
    start, length, dx = road["start"], road["length"], road["dx"]
    tolerance = measured.dx + dx
    if measured.x[0] > start + tolerance or measured.x[-1] < start + length - tolerance:
        raise ValueError(
            f"the profile covers x = [{measured.x[0]:g}, {measured.x[-1]:g}] m, not the "
            f"modelled road x = [{start:g}, {start + length:g}] m (road.start, road.length)"
        )
    n = max(2, int(np.floor(length / dx * (1 + 1e-12))) + 1)
    grid = start + dx * np.arange(n)
    return profiles.Profile(grid, measured.elevation(grid))


def _add_features(
    profile: profiles.Profile, features: list[tuple[str, Any]], dx: float, d: Draft
) -> tuple[profiles.Profile, list[tuple[profiles.Profile, Lateral]], bool]:
    """The profile with the valid features added, and whether every feature was added."""
    makers = {
        "trapezoidal_hump": lambda f: profiles.trapezoidal_hump(
            f["height"], f["length"], f["ramp_length"], f["position"], dx=dx
        ),
        "sinusoidal_hump": lambda f: profiles.sinusoidal_hump(
            f["height"], f["length"], f["position"], dx=dx
        ),
        "circular_hump": lambda f: profiles.circular_hump(
            f["height"], f["length"], f["position"], dx=dx
        ),
        "plateau": lambda f: profiles.plateau(
            f["height"],
            f["plateau_length"],
            f["ramp_length"],
            f["position"],
            ramp_shape=f["ramp_shape"],
            dx=dx,
        ),
        "step": lambda f: profiles.step(
            f["height"], f["position"], ramp_length=f["ramp_length"], dx=dx
        ),
        "depression": lambda f: profiles.depression(
            f["depth"],
            f["width"],
            f["position"],
            edge_length=f["edge_length"],
            edge_shape=f["edge_shape"],
            dx=dx,
        ),
    }
    complete = True
    patches = []
    for where, feature in features:
        if not (isinstance(feature, dict) and d.ok(where)):
            complete = False
            continue
        if feature["type"] == "speed_cushion":
            patch = build(where, d.problems, _cushion, feature, profile, dx)
            complete = complete and patch is not None
            patches += [patch] if patch is not None else []
            continue
        shape = build(where, d.problems, makers[feature["type"]], feature)
        combined = None if shape is None else build(where, d.problems, profile.__add__, shape)
        if combined is None:
            complete = False
        else:
            profile = combined
    return profile, patches, complete


def _cushion(
    feature: dict[str, Any], base: profiles.Profile, dx: float
) -> tuple[profiles.Profile, Lateral]:
    """A speed cushion: a plateau along the road over a lateral extent (profile, Lateral)."""
    shape = profiles.plateau(
        feature["height"],
        feature["plateau_length"],
        feature["ramp_length"],
        feature["position"],
        ramp_shape=feature["ramp_shape"],
        dx=dx,
    )
    base + shape  # raises when the cushion lies outside the road
    lateral = Lateral(feature["lateral_position"], feature["width"], feature["side_ramp_length"])
    return shape, lateral
