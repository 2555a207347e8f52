"""What a design file says (``roadvib design DESIGN.toml``): its schema and loading.

A design file names a base scenario (``site``: the ground, its receivers, the analysis, the
heavy vehicles that must cross at their speeds, and the standards), the legal frame and
shape families to search, the budget and seed, and the calming test. Every problem is
reported with its key path before anything runs, as for scenarios. Its keys (``site``,
``[search]``, ``[calming]``) are not a scenario's nor a sweep's, so no command mistakes one
for the other.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from roadvib import scenario
from roadvib.design import calming, frames, shapes
from roadvib.design.vibration import OBJECTIVES, DesignSite
from roadvib.scenario import ScenarioError
from roadvib.schema import Field, Section, validate

__all__ = ["DESIGN_SCHEMA", "DESIGN_SCHEMA_VERSION", "Design", "DesignError", "load"]

DESIGN_SCHEMA_VERSION = 1
#: The families searched by default: every closed family and the free form.
DEFAULT_FAMILIES = ("sinusoidal", "circular", "parabolic", "sin_power", "table", "bspline")


class DesignError(ScenarioError):
    """Invalid design file: ``problems`` lists every error with its key path."""


DESIGN_SCHEMA = Section(
    {
        "schema_version": Field("int", help="design format version (1)"),
        "title": Field("str", default=""),
        "site": Field("str", help="scenario of the site and heavy vehicles, relative to this file"),
        "search": Section(
            {
                "frame": Field("str", default="uk", choices=tuple(frames.FRAMES)),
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
                "comfortable_max": Field(
                    "float",
                    "m/s2",
                    None,
                    minimum=0.0,
                    exclusive_minimum=True,
                    maximum=100.0,
                    help="explicit threshold: the measure at V_d and below at most this "
                    "(with uncomfortable_min; default the reference hump's at 30 km/h)",
                ),
                "uncomfortable_min": Field(
                    "float",
                    "m/s2",
                    None,
                    minimum=0.0,
                    exclusive_minimum=True,
                    maximum=100.0,
                    help="explicit threshold: the measure from V_d + 10 km/h at least this",
                ),
                "seat_position": Field(
                    "float",
                    "m",
                    calming.DEFAULT_SEAT_POSITION,
                    minimum=-3.0,
                    maximum=6.0,
                    help="driver's seat behind the car's front axle",
                ),
            }
        ),
    }
)


@dataclass(eq=False)
class Design:
    """A validated design: the site, the frame, the families, the calming test."""

    data: dict
    source: Path | None
    site: DesignSite
    frame: object
    families: list
    criterion: object

    @property
    def title(self) -> str:
        return self.data.get("title") or (self.source.stem if self.source else "design")


def _centre(sc, given) -> float:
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


def from_dict(data: dict, source: Path | None = None) -> Design:
    """Validate a design given as a mapping and build its objects.

    Raises
    ------
    DesignError
        Listing every problem with its key path (the base scenario's problems prefixed by
        ``site``).
    """
    label = str(source) if source else ""
    if data.get("schema_version") != DESIGN_SCHEMA_VERSION:
        version = data.get("schema_version")
        raise DesignError([f"schema_version: must be {DESIGN_SCHEMA_VERSION}, got {version!r}"])
    resolved, problems = validate(data, DESIGN_SCHEMA)
    if problems:
        raise DesignError(problems, label)
    base_dir = source.parent if source else Path.cwd()
    base_path = Path(resolved["site"])
    base_path = base_path if base_path.is_absolute() else base_dir / base_path
    try:
        sc = scenario.load(base_path)
    except ScenarioError as exc:
        raise DesignError([f"site ({base_path}): {p}" for p in exc.problems], label) from exc
    except OSError as exc:
        raise DesignError([f"site: cannot read {base_path}: {exc}"], label) from exc
    spec = resolved["search"]
    try:
        site = DesignSite(sc, _centre(sc, spec.get("centre")))
    except ValueError as exc:
        raise DesignError([f"site: {exc}"], label) from exc
    resolved["search"]["centre"] = site.centre
    calm = resolved["calming"]
    try:
        criterion = calming.CalmingCriterion(
            design_speed=calm["design_speed"],
            measure=calm["measure"],
            comfortable_max=calm.get("comfortable_max"),
            uncomfortable_min=calm.get("uncomfortable_min"),
        )
    except ValueError as exc:
        raise DesignError([f"calming: {exc}"], label) from exc
    families = [shapes.FAMILIES[name] for name in dict.fromkeys(spec["families"])]
    return Design(resolved, source, site, frames.FRAMES[spec["frame"]], families, criterion)


def load(path) -> Design:
    """Read and validate a design file (TOML)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise DesignError([f"cannot read {path}: {exc}"], str(path)) from exc
    return from_dict(data, path)
