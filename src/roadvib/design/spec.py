"""What a design file says (``roadvib design DESIGN.toml``): its schema and loading.

A design file names a base scenario (``site``: the ground, its receivers, the analysis, the
heavy vehicles that must cross at their speeds, and the standards), the legal frame and
shape families to search, the budget and seed, and the calming test. Every problem is
reported with its key path before anything runs, as for scenarios. Its keys (``site``,
``[search]``, ``[calming]``) are not a scenario's nor a sweep's, so no command mistakes one
for the other.
"""

from __future__ import annotations

import copy
import os
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from roadvib import _checks, scenario
from roadvib.design import calming, frames, shapes
from roadvib.design.vibration import OBJECTIVES, DesignSite
from roadvib.scenario import Scenario, ScenarioError
from roadvib.scenario.validator import ArrayOf, Field, Section, read_text_file, validate

__all__ = [
    "DESIGN_SCHEMA",
    "DESIGN_SCHEMA_VERSION",
    "SITE_OBJECT",
    "Design",
    "DesignError",
    "from_dict",
    "is_design_file",
    "load",
]

DESIGN_SCHEMA_VERSION = 1
#: The families searched by default: every closed family and the free form.
DEFAULT_FAMILIES = ("sinusoidal", "circular", "parabolic", "sin_power", "table", "bspline")
#: Above this design speed [m/s] (60 km/h) the number reads like km/h: humps calm roads
#: limited to 20-50 km/h (the frames' texts), none is designed for 60 km/h or more.
DESIGN_SPEED_WARNING = 60.0 / 3.6
#: Step of the construction table's stations by default [m].
DEFAULT_STATION_STEP = 0.25


class DesignError(ScenarioError):
    """Invalid design file: ``problems`` lists every error with its key path."""


def _threshold(help_text: str) -> Field:
    """An optional explicit calming threshold [m/s², or m/s^1.75 for the VDV]."""
    return Field(
        "float",
        "m/s2",
        None,
        minimum=0.0,
        exclusive_minimum=True,
        maximum=100.0,
        help=f"explicit threshold: {help_text}",
    )


DESIGN_SCHEMA = Section(
    {
        "schema_version": Field("int", help="design format version (1)"),
        "title": Field("str", default=""),
        "site": Field("str", help="scenario of the site and heavy vehicles, relative to this file"),
        "search": Section(
            {
                "frame": Field("str", default="uk", choices=(*frames.FRAMES, "custom")),
                "custom_frame": Section(
                    {
                        "height_min": Field("float", "m", 0.0, minimum=0.0, maximum=0.5),
                        "height_max": Field("float", "m", None, minimum=0.0, maximum=0.5),
                        "length_min": Field("float", "m", None, minimum=0.0, maximum=100.0),
                        "length_max": Field("float", "m", None, minimum=0.0, maximum=100.0),
                        "max_slope": Field("float", "", None, minimum=0.0, maximum=10.0),
                        "max_step": Field("float", "m", None, minimum=0.0, maximum=0.5),
                    },
                    help='the limits of frame = "custom" (a local rule, a bus route)',
                ),
                "crossings": ArrayOf(
                    Section(
                        {
                            "vehicle": Field(
                                "int", minimum=0, maximum=10**4, help="index in the site's vehicles"
                            ),
                            "below_design_speed": Field(
                                "float",
                                "m/s",
                                minimum=0.0,
                                maximum=40.0,
                                help="the vehicle crosses at V_d minus this (buses ~15 km/h "
                                "= 4.17 m/s slower)",
                            ),
                        }
                    ),
                    help="heavy vehicles' crossing speeds set from V_d (default: the site's)",
                ),
                "families": Field(
                    "strs", default=list(DEFAULT_FAMILIES), choices=tuple(shapes.FAMILIES)
                ),
                "candidates": Field(
                    "int", default=300, minimum=10, maximum=10**6, help="evaluation budget"
                ),
                "seed": Field("int", default=0, minimum=0, maximum=2**63 - 1),
                "centre": Field(
                    "float",
                    "m",
                    None,
                    minimum=-1e5,
                    maximum=1e5,
                    help="where the hump's middle lies on the base road (default: the middle "
                    "of the base scenario's first feature)",
                ),
                "objective": Field("str", default="ppv", choices=OBJECTIVES),
            }
        ),
        "calming": Section(
            {
                "design_speed": Field(
                    "float", "m/s", calming.DEFAULT_DESIGN_SPEED, minimum=2.7, maximum=40.0
                ),
                "measure": Field("str", default="peak", choices=calming.MEASURES),
                "reference": Section(
                    {
                        "family": Field(
                            "str", default="sinusoidal", choices=tuple(shapes.FAMILIES)
                        ),
                        "parameters": Field(
                            "floats",
                            "",
                            None,
                            minimum=-10.0,
                            maximum=100.0,
                            help="the family's parameters in its order (SI; default the Belgian "
                            "4.80 m x 0.12 m sinusoid)",
                        ),
                        "design_speed": Field(
                            "float", "m/s", calming.DEFAULT_DESIGN_SPEED, minimum=2.7, maximum=40.0
                        ),
                    },
                    help="the hump whose documented effect sets the comfort levels",
                ),
                "comfortable_max": _threshold(
                    "the measure at V_d and below at most this (with uncomfortable_min; "
                    "default the reference hump's at its design speed)"
                ),
                "uncomfortable_min": _threshold("the measure from V_d + 10 km/h at least this"),
                "min_margin": Field(
                    "float",
                    "",
                    calming.DEFAULT_MIN_MARGIN,
                    minimum=0.0,
                    maximum=0.5,
                    help="relative margin each calming condition must reach, for every car",
                ),
                "cars": ArrayOf(
                    Section(
                        {
                            "model": Field("str", choices=tuple(calming.CARS)),
                            "seat_position": Field(
                                "float",
                                "m",
                                None,
                                minimum=-3.0,
                                maximum=6.0,
                                help="driver's seat behind the car's front axle (default "
                                "the model's)",
                            ),
                        }
                    ),
                    min_items=0,
                    default=[{"model": name} for name in calming.DEFAULT_CARS],
                    help="the passenger cars that must all be calmed",
                ),
            }
        ),
        "construction": Section(
            {
                "width": Field(
                    "float",
                    "m",
                    None,
                    minimum=0.0,
                    exclusive_minimum=True,
                    maximum=50.0,
                    help="the hump's extent across the road, e.g. kerb to kerb (default: not "
                    "stated; the report says the hump must span the wheel lines)",
                ),
                "station_step": Field(
                    "float",
                    "m",
                    DEFAULT_STATION_STEP,
                    minimum=0.01,
                    maximum=2.0,
                    help="step of the construction table's stations along the road",
                ),
            },
            help="what the construction table states besides the profile",
        ),
    }
)


@dataclass(eq=False)
class Design:
    """A validated design: the site, the frame, the families, the calming test.

    ``warnings``: what :func:`from_dict` warned of (legal values that look like a mistake,
    each also issued as an :class:`~roadvib.InputWarning`), ``<key path>: <message>``.
    """

    data: dict[str, Any]
    source: Path | None
    site: DesignSite
    frame: frames.LegalFrame
    families: list[shapes.ShapeFamily]
    criterion: calming.CalmingCriterion
    warnings: tuple[str, ...] = ()

    @property
    def title(self) -> str:
        return str(self.data.get("title") or (self.source.stem if self.source else "design"))


def _centre(sc: Scenario, given: float | None) -> float:
    if given is not None:
        return float(given)
    road = sc.data["road"]
    features = list(road.get("features") or [])
    for variant in road.get("variants") or []:
        features += variant.get("features") or []
    for f in features:
        length = f.get("length") or f.get("width")
        if length is None and "plateau_length" in f:
            length = f["plateau_length"] + 2 * f["ramp_length"]
        if length is not None:
            return float(f["position"]) + 0.5 * float(length)
    raise ValueError(
        "search.centre: give where the hump's middle lies [m] (the base scenario's road has "
        "no feature to take it from)"
    )


#: What a design built from objects records as its ``site`` (design.json's ``search`` keeps
#: the data; the site's own file, if any, is in ``site.file``).
SITE_OBJECT = "<scenario object>"


def from_dict(
    data: Mapping[str, Any],
    source: Path | None = None,
    *,
    site: Scenario | Mapping[str, Any] | str | os.PathLike[str] | None = None,
) -> Design:
    """Validate a design given as a mapping and build its objects.

    Parameters
    ----------
    data : mapping
        The design's keys as a design file holds them (``docs/design.md``); ``site`` may be
        left out when the ``site`` argument gives it.
    source : Path, optional
        The file ``data`` came from: a relative ``site`` path resolves against its folder
        (else the working directory).
    site : Scenario, mapping or path, optional
        Keyword-only. The base scenario without a file: a
        :class:`roadvib.scenario.Scenario` (``roadvib.load_scenario``,
        ``roadvib.scenario.from_dict``), a scenario's data (checked as a file is), or a
        path; instead of the design's ``site`` key.

    Raises
    ------
    DesignError
        Listing every problem with its key path (the base scenario's problems prefixed by
        ``site``), also when ``site`` is given both ways or neither.
    """
    label = str(source) if source else ""
    if data.get("schema_version") != DESIGN_SCHEMA_VERSION:
        version = data.get("schema_version")
        raise DesignError([f"schema_version: must be {DESIGN_SCHEMA_VERSION}, got {version!r}"])
    if site is not None:
        if "site" in data:
            raise DesignError(
                [f"site: given twice, in the design ({data['site']!r}) and as site=: keep one"],
                label,
            )
        data = {**data, "site": site if isinstance(site, str | os.PathLike) else SITE_OBJECT}
        if isinstance(site, os.PathLike):
            data["site"] = os.fspath(site)
    resolved, problems = validate(dict(data), DESIGN_SCHEMA)
    if problems:
        raise DesignError(problems, label)
    base_dir = source.parent if source else Path.cwd()
    base: Scenario | Mapping[str, Any] | Path
    if site is not None and resolved["site"] == SITE_OBJECT:
        base = site  # type: ignore[assignment]
        where = f"{label} (site = {getattr(site, 'title', None) or 'the given scenario'})"
    else:
        base = Path(resolved["site"])
        base = base if base.is_absolute() else base_dir / base
        where = f"{label} (site = {base})"
    try:
        sc = _site_scenario(base, resolved)
    except ScenarioError as exc:
        raise DesignError(
            [site_problem(p) for p in exc.problems],
            where,
            [site_problem(w) for w in exc.warnings],
        ) from exc
    except OSError as exc:
        raise DesignError([f"site: cannot read {base}: {exc}"], label) from exc
    spec = resolved["search"]
    try:
        design_site = DesignSite(sc, _centre(sc, spec.get("centre")))
    except ValueError as exc:
        raise DesignError([f"site: {exc}"], label) from exc
    resolved["search"]["centre"] = design_site.centre
    calm = resolved["calming"]
    problems = []
    cars = [dict(c) for c in calm["cars"]]
    if not cars:
        problems.append("calming.cars: give at least one car (default: both presets)")
    for c in cars:
        if c.get("seat_position") is None and c.get("model") in calming.CARS:
            c["seat_position"] = calming.CARS[c["model"]][1]
    calm["cars"] = cars
    criterion = _criterion(calm, problems, design_site.base_profile.dx)
    frame = _frame(spec, problems)
    families: list[shapes.ShapeFamily] = []
    if frame is not None:
        explicit = "families" in (data.get("search") or {})
        for name in dict.fromkeys(spec["families"]):
            family = shapes.FAMILIES[name]
            if frame.allows(family.kind):
                families.append(family)
            elif explicit:
                problems.append(
                    f"search.families: frame {frame.name!r} allows no {family.kind} hump, so no "
                    f"{name!r} ({frame.source}); allowed kinds: "
                    f"{', '.join(r.kind for r in frame.shapes)}"
                )
        spec["families"] = [f.name for f in families]
        if not families and not problems:
            problems.append(f"search.families: none is legal in frame {frame.name!r}")
    if problems or frame is None or criterion is None:  # (None: a problem said why)
        raise DesignError(problems, label)
    warned = tuple(_speed_warnings(calm, frame))
    for message in warned:
        _checks.warn_user(message, _checks.InputWarning)
    return Design(resolved, source, design_site, frame, families, criterion, warned)


def site_problem(problem: str) -> str:
    """A problem or warning of the site scenario under the design's key ``site``:
    ``road.length: ...`` becomes ``site.road.length: ...``, a problem without a key path
    ``site: ...``."""
    if re.match(r"[A-Za-z_][\w.\[\]]*: ", problem):
        return f"site.{problem}"
    return f"site: {problem}"


def _speed_warnings(calm: dict[str, Any], frame: frames.LegalFrame) -> list[str]:
    """Design speeds that read like km/h, or lie above the roads the frame's humps are for."""
    found = []
    limit = getattr(frame, "design_speed_limit", None)
    for where, speed in (
        ("calming.design_speed", calm["design_speed"]),
        ("calming.reference.design_speed", calm["reference"]["design_speed"]),
    ):
        km_h = 3.6 * speed
        if speed > DESIGN_SPEED_WARNING:
            found.append(
                f"{where}: {speed:g} m/s is {km_h:.0f} km/h, and humps calm roads of 20-50 "
                f"km/h: did you mean {speed:g}/3.6 = {speed / 3.6:.4g} m/s ({speed:g} km/h)?"
            )
        elif where == "calming.design_speed" and limit is not None and speed > limit * 1.001:
            found.append(
                f"{where}: {speed:g} m/s ({km_h:.0f} km/h) is above the {limit:.4g} m/s "
                f"({3.6 * limit:.0f} km/h) of the roads the {frame.name!r} frame's humps are "
                f"for ({frame.source})"
            )
    return found


def is_design_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` reads as a design file (a ``site`` key, no ``road``), not a
    scenario or a sweep; False for a file that is not TOML (its loader reports it)."""
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data.get("site"), str) and "road" not in data


def _site_scenario(base: Scenario | Mapping[str, Any] | Path, resolved: dict[str, Any]) -> Scenario:
    """The site scenario (from a file, a scenario's data or a Scenario object), with the
    heavy vehicles' speeds set from V_d where ``search.crossings`` says so."""
    crossings = resolved["search"].get("crossings") or []
    if isinstance(base, scenario.Scenario):
        if not crossings:
            return base
        data, path = copy.deepcopy(base.data), base.source
    elif isinstance(base, Mapping):
        data, path = copy.deepcopy(dict(base)), None
        if not crossings:
            return scenario.from_dict(data)
    else:
        if not crossings:
            return scenario.load(base)
        data, path = scenario.read(base), base
    vehicles = data.get("vehicles") or []
    v_d = resolved["calming"]["design_speed"]
    problems = []
    for k, c in enumerate(crossings):
        if c["vehicle"] >= len(vehicles):
            problems.append(f"search.crossings[{k}].vehicle: no vehicle {c['vehicle']} in the site")
            continue
        speed = v_d - c["below_design_speed"]
        if speed <= 0:
            problems.append(
                f"search.crossings[{k}].below_design_speed: must be < V_d = {v_d:g} m/s, got "
                f"{c['below_design_speed']:g} m/s"
            )
            continue
        vehicles[c["vehicle"]]["speed"] = speed
    if problems:
        raise DesignError(problems)
    return scenario.from_dict(data, path)


def _criterion(
    calm: dict[str, Any], problems: list[str], dx: float
) -> calming.CalmingCriterion | None:
    """The calming criterion; its reference hump on the candidates' grid (step ``dx`` [m]),
    so that the reference judged as a candidate is the very profile it was measured on."""
    ref = calm["reference"]
    try:
        reference = calming.belgian_hump(dx=dx)
        if ref.get("parameters") is not None:
            reference = shapes.FAMILIES[ref["family"]].profile(ref["parameters"], dx=dx)
        return calming.CalmingCriterion(
            design_speed=calm["design_speed"],
            reference=reference,
            reference_speed=ref["design_speed"],
            measure=calm["measure"],
            comfortable_max=calm.get("comfortable_max"),
            uncomfortable_min=calm.get("uncomfortable_min"),
            min_margin=calm["min_margin"],
        )
    except (ValueError, TypeError) as exc:
        problems.append(f"calming: {exc}")
        return None


def _frame(spec: dict[str, Any], problems: list[str]) -> frames.LegalFrame | None:
    if spec["frame"] != "custom":
        return frames.FRAMES[spec["frame"]]
    limits = {k: v for k, v in spec["custom_frame"].items() if v is not None}
    if "height_max" not in limits:
        problems.append('search.custom_frame.height_max: required with frame = "custom" [m]')
        return None
    try:
        return frames.custom_frame(**limits)
    except (ValueError, TypeError) as exc:
        problems.append(f"search.custom_frame: {exc}")
        return None


def load(path: str | os.PathLike[str]) -> Design:
    """Read and validate a design file (TOML)."""
    path = Path(path)
    try:
        data = tomllib.loads(read_text_file(path, "design file"))
    except tomllib.TOMLDecodeError as exc:
        raise DesignError([f"not valid TOML: {exc}"], str(path)) from None
    except ValueError as exc:  # unreadable or not UTF-8 text
        raise DesignError([str(exc)], str(path)) from None
    return from_dict(data, path)
