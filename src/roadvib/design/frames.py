"""Legal frames for a speed hump: the geometry a country's rules (or a guide) allow.

A :class:`LegalFrame` holds the limits a hump design must keep — height, length, ramp slope,
vertical face — with the text they come from. The hump designer searches inside a frame
(:meth:`roadvib.design.shapes.ShapeFamily.bounds`) and checks each candidate against it
(:func:`roadvib.design.shapes.violations`).

The values of :data:`FRAMES` are copied from the project's reference notes
``/work/shared/reference/hump_design.md`` (values read in public texts), which cite:

- UK: Highways (Road Humps) Regulations 1999; TRL note 417 via a county design guide (bus
  routes); TRL186.
- Netherlands: CROW guidelines (heights); a secondary source (ramp lengths).
- Belgium: Royal Decree of 9 October 1998 (amended 2002).
- Italy: DPR 495/92 (the Highway Code's implementing regulation), art. 179.

Some bounds are the designer's, not a rule's; each frame's ``notes`` says which.
"""

from __future__ import annotations

from dataclasses import dataclass

from roadvib import _checks
from roadvib.profiles import MAX_FEATURE_HEIGHT

__all__ = ["FACE_WINDOW", "FRAMES", "LegalFrame", "custom_frame"]

#: Length of road over which a "vertical face" is measured [m]: a frame's ``max_step`` limits
#: the rise over any 10 mm of road (our reading of the UK rule "no vertical face over 6 mm").
FACE_WINDOW = 0.010
#: Lowest hump height searched where a frame sets no minimum [m] (ours).
SEARCH_HEIGHT_MIN = 0.010
#: Shortest hump searched where a frame sets no minimum [m]: the shortest legal hump in the
#: reference notes (Italy, speed limit <= 50 km/h, 0.60 m) (ours).
SEARCH_LENGTH_MIN = 0.60
#: Longest hump searched where a frame sets no maximum [m] (ours, not a regulation's).
SEARCH_LENGTH_MAX = 10.0

_MPH = 0.44704  # 1 mile per hour [m/s]
_KMH = 1 / 3.6  # 1 km/h [m/s]


@dataclass(frozen=True)
class LegalFrame:
    """The geometry a hump may have under one set of rules.

    Parameters
    ----------
    name : str
        Short key, e.g. ``"uk"``.
    source : str
        The rule or guide the limits come from.
    height_min, height_max : float
        Allowed hump height [m]; ``height_min = 0`` where the rule sets no minimum.
        ``height_max`` in (0, 0.5] m.
    length_min, length_max : float or None
        Allowed hump length along the road [m] (its footprint, ramps included); None where
        the rule sets none.
    max_slope : float or None
        Steepest longitudinal slope dz/dx anywhere on the hump [-] (1:13 is 1/13); None: none.
    max_step : float or None
        Largest vertical face [m]: the rise (or fall) over any :data:`FACE_WINDOW` = 10 mm of
        road; None: none.
    design_speed_limit : float or None
        Speed limit of the roads the frame covers [m/s]: its humps belong on roads limited
        to this speed or less; None where the source ties none.
    notes : str
        What the limits leave out, and which bounds are ours rather than the rule's.
    slope_by_height : tuple of (float, float)
        Height-dependent slope limits ((height [m], max slope [-]), ...), heights
        increasing: a hump no higher than a listed height may be no steeper than its slope
        (the Belgian plateaus: 10 cm at 14 %, 12 cm at 12 %, 15 cm at 10 %). Empty: none.
    search_length_max : float
        Longest hump the designer searches when ``length_max`` is None [m]. A design-space
        bound (ours), never reported as a violation.
    """

    name: str
    source: str
    height_min: float
    height_max: float
    length_min: float | None = None
    length_max: float | None = None
    max_slope: float | None = None
    max_step: float | None = None
    design_speed_limit: float | None = None
    notes: str = ""
    slope_by_height: tuple[tuple[float, float], ...] = ()
    search_length_max: float = SEARCH_LENGTH_MAX

    def __post_init__(self):
        label = f"frame {self.name!r}:"
        height_max = _checks.in_range(
            f"{label} height_max",
            self.height_max,
            0.0,
            MAX_FEATURE_HEIGHT,
            "m",
            low_inclusive=False,
        )
        height_min = _checks.non_negative(f"{label} height_min", self.height_min, "m")
        if height_min > height_max:
            raise ValueError(
                f"{label} height_min {height_min:g} m must be <= height_max {height_max:g} m"
            )
        for key in ("length_min", "length_max", "max_slope", "max_step", "design_speed_limit"):
            value = getattr(self, key)
            if value is not None:
                unit = {"max_slope": "-", "design_speed_limit": "m/s"}.get(key, "m")
                object.__setattr__(self, key, _checks.positive(f"{label} {key}", value, unit))
        if self.length_min is not None and self.length_max is not None:
            if self.length_min > self.length_max:
                raise ValueError(
                    f"{label} length_min {self.length_min:g} m must be <= length_max "
                    f"{self.length_max:g} m"
                )
        search = _checks.positive(f"{label} search_length_max", self.search_length_max, "m")
        if self.length_max is None and search < (self.length_min or SEARCH_LENGTH_MIN):
            raise ValueError(
                f"{label} search_length_max {search:g} m must be >= the shortest hump searched, "
                f"{self.length_min or SEARCH_LENGTH_MIN:g} m"
            )
        pairs = tuple((float(h), float(s)) for h, s in self.slope_by_height)
        for i, (h, s) in enumerate(pairs):
            _checks.positive(f"{label} slope_by_height[{i}] height", h, "m")
            _checks.positive(f"{label} slope_by_height[{i}] slope", s, "-")
            if i and h <= pairs[i - 1][0]:
                raise ValueError(
                    f"{label} slope_by_height heights must increase [m], got {h:g} after "
                    f"{pairs[i - 1][0]:g}"
                )
        object.__setattr__(self, "height_min", height_min)
        object.__setattr__(self, "height_max", height_max)
        object.__setattr__(self, "search_length_max", search)
        object.__setattr__(self, "slope_by_height", pairs)

    def height_range(self) -> tuple[float, float]:
        """Heights the designer searches [m]: the frame's, from 10 mm where it has no minimum."""
        low = (
            self.height_min if self.height_min > 0 else min(SEARCH_HEIGHT_MIN, self.height_max / 2)
        )
        return low, self.height_max

    def length_range(self) -> tuple[float, float]:
        """Lengths the designer searches [m]: the frame's, else 0.60 m and ``search_length_max``."""
        low = self.length_min if self.length_min is not None else SEARCH_LENGTH_MIN
        high = self.length_max if self.length_max is not None else self.search_length_max
        return low, high

    def steepest_slope(self) -> float | None:
        """The steepest slope the frame lets any part of a hump have [-], or None.

        The least of ``max_slope``, the largest ``slope_by_height`` slope and the slope the
        vertical-face rule allows, ``max_step`` / 10 mm.
        """
        limits = [self.max_slope] if self.max_slope is not None else []
        if self.max_step is not None:
            limits.append(self.max_step / FACE_WINDOW)
        if self.slope_by_height:
            limits.append(max(s for _, s in self.slope_by_height))
        return min(limits) if limits else None

    def slope_limit(self, height: float) -> float | None:
        """The slope limit [-] for a hump of ``height`` [m] (``max_slope`` and ``slope_by_height``).

        From ``slope_by_height`` a hump takes the slope of the lowest listed height at or
        above its own (so 11 cm in Belgium takes the 12 cm hump's 12 %).
        """
        limits = [self.max_slope] if self.max_slope is not None else []
        for h, s in self.slope_by_height:
            if height <= h * (1 + 1e-9):
                limits.append(s)
                break
        return min(limits) if limits else None


_UK_REGS = "Highways (Road Humps) Regulations 1999"

#: The frames of the reference notes, by name.
FRAMES: dict[str, LegalFrame] = {
    frame.name: frame
    for frame in (
        LegalFrame(
            name="uk",
            source=_UK_REGS,
            height_min=0.025,
            height_max=0.100,
            length_min=0.9,
            max_step=0.006,
            design_speed_limit=30 * _MPH,
            notes=(
                "Humps only on roads limited to 30 mph or less; no vertical face over 6 mm "
                "(read here as the rise over any 10 mm of road). TRL round-top hump: 3.7 m "
                "long, up to 100 mm. 75 mm humps with 1:10-1:15 ramps bring speeds below 20 mph "
                "(TRL186). The regulations set no maximum length: the 10 m search bound is ours."
            ),
        ),
        LegalFrame(
            name="uk_bus_route",
            source=f"TRL note 417 as cited by a county design guide; {_UK_REGS}",
            height_min=0.025,
            height_max=0.075,
            length_min=9.0,
            max_slope=1 / 13,
            max_step=0.006,
            design_speed_limit=30 * _MPH,
            search_length_max=15.0,
            notes=(
                "Tables >= 9 m long, ramps no steeper than 1:13, height <= 75 mm; the 1999 "
                "regulations' 25 mm minimum, 6 mm face and 30 mph apply. The 9 m table length "
                "is applied to every shape: the guide's other bus-route hump, a 5 m sinusoidal "
                "round-top, lies outside this frame (build it with custom_frame). The 15 m "
                "search bound is ours."
            ),
        ),
        LegalFrame(
            name="nl",
            source="CROW (Dutch road design guidelines); ramp lengths from a secondary source",
            height_min=0.08,
            height_max=0.12,
            length_min=3.5,
            search_length_max=15.0,
            notes=(
                "CROW gives heights of 8 or 12 cm, searched here as the range 8-12 cm; "
                "sinusoidal shape preferred. Ramp lengths (secondary source): 30 km/h 1.75 m "
                "(8 cm), 2.40 m (12 cm); 50 km/h 3.00 m (8 cm), 4.80 m ramps with a 2.40 m "
                "plateau (12 cm, trapezoidal). The 3.5 m minimum length (two 1.75 m ramps) is "
                "derived from them by us; the 15 m search bound (ours) holds the 12 m hump."
            ),
        ),
        LegalFrame(
            name="be",
            source="Royal Decree of 9 October 1998 (amended 2002), Belgium",
            height_min=0.10,
            height_max=0.15,
            length_min=4.0,
            max_slope=0.14,
            slope_by_height=((0.10, 0.14), (0.12, 0.12), (0.15, 0.10)),
            search_length_max=15.0,
            notes=(
                "Sinusoidal hump 4.80 m long, 12 cm high (older 4.00 m / 10 cm allowed); "
                "plateaus 10/12/15 cm with ramps of 14/12/10 % (slope_by_height). Expressed "
                "as bounds: heights 10-15 cm, length >= 4.00 m (the older sinusoid; applied "
                "to every shape, as the plateau length is not in our notes). The vertical "
                "acceleration must rise most for speeds near 30 km/h (a calming criterion, "
                "not geometry). Bus routes: plateau > 8 m, ramps of about 4-5 % (not encoded; "
                "the 15 m search bound, ours, holds them)."
            ),
        ),
        *(
            LegalFrame(
                name=f"it_{kmh}",
                source="DPR 495/92 (Italian Highway Code regulation), art. 179",
                height_min=0.0,
                height_max=height,
                length_min=length,
                design_speed_limit=kmh * _KMH,
                notes=(
                    f"Roads with a speed limit <= {kmh} km/h: length >= {length:.2f} m, "
                    f"height <= {100 * height:.0f} cm; spacing in series 20-100 m. No minimum "
                    "height (the 10 mm search bound is ours) and no maximum length (the 10 m "
                    "search bound is ours)."
                ),
            )
            for kmh, length, height in ((30, 1.20, 0.07), (40, 0.90, 0.05), (50, 0.60, 0.03))
        ),
    )
}


def custom_frame(
    *,
    height_max: float,
    height_min: float = 0.0,
    length_min: float | None = None,
    length_max: float | None = None,
    max_slope: float | None = None,
    max_step: float | None = None,
    design_speed_limit: float | None = None,
    slope_by_height: tuple[tuple[float, float], ...] = (),
    search_length_max: float = SEARCH_LENGTH_MAX,
    name: str = "custom",
    source: str = "user-defined limits",
    notes: str = "",
) -> LegalFrame:
    """A frame of your own limits, validated.

    Parameters
    ----------
    height_max : float
        Highest hump [m], in (0, 0.5].
    height_min : float
        Lowest hump [m], >= 0 and <= ``height_max``; 0: no minimum.
    length_min, length_max : float, optional
        Shortest and longest hump [m], > 0, ``length_min <= length_max``.
    max_slope : float, optional
        Steepest slope [-], > 0 (1:13 is 1/13).
    max_step : float, optional
        Largest rise over any 10 mm of road [m], > 0.
    design_speed_limit : float, optional
        Speed limit of the roads concerned [m/s], > 0.
    slope_by_height : tuple of (float, float)
        Height-dependent slope limits ((height [m], slope [-]), ...), heights increasing.
    search_length_max : float
        Longest hump searched when ``length_max`` is None [m].
    name, source, notes : str
        Labels carried into violation messages and reports.

    Raises
    ------
    ValueError
        Naming the limit, its value and unit, and the bound it breaks.
    """
    return LegalFrame(
        name=name,
        source=source,
        height_min=height_min,
        height_max=height_max,
        length_min=length_min,
        length_max=length_max,
        max_slope=max_slope,
        max_step=max_step,
        design_speed_limit=design_speed_limit,
        notes=notes,
        slope_by_height=slope_by_height,
        search_length_max=search_length_max,
    )
