"""Legal frames for a speed hump: the geometry a country's rules (or a guide) allow.

A :class:`LegalFrame` holds the limits a hump design must keep — height, length, ramp slope,
vertical face — with the text they come from. The hump designer searches inside a frame
(:meth:`roadvib.design.shapes.ShapeFamily.bounds`) and checks each candidate against it
(:func:`roadvib.design.shapes.violations`).

The values of :data:`FRAMES` come from the project's reference notes
``/work/shared/reference/hump_design.md`` (values read in public texts) and the texts
quoted in ``docs/design.md``. A text may say different things of different kinds of hump
(a sinusoid, a plateau, another round-top: :class:`ShapeRule`), tie a height to a length,
and give a ramp as a pair of lengths whose percentage it rounds; the frames keep the pairs.

- UK: Highways (Road Humps) Regulations 1999; TRL note 417 via a county design guide (bus
  routes); TRL186.
- Netherlands: CROW guidelines (heights); a secondary source (ramp lengths).
- Belgium: Royal Decree of 9 October 1998 (amended 3 May 2002), read in the Walloon
  road administration's summary (securotheque.wallonie.be) and a precaster's table of the
  decree's plateaus (prefer.be).
- Italy: DPR 495/92 (the Highway Code's implementing regulation), art. 179.

Some bounds are the designer's, not a rule's; each frame's ``notes`` says which.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from roadvib import _checks
from roadvib.profiles import MAX_FEATURE_HEIGHT

__all__ = ["FACE_WINDOW", "FRAMES", "KINDS", "LegalFrame", "ShapeRule", "custom_frame"]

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

#: The kinds of hump a text may treat apart (:func:`roadvib.design.shapes.hump_form` reads
#: a profile's): a sinusoid H sin²(πs/L) (within 1 % of H), a plateau (a flat top of at
#: least 0.10 m), any other round-top hump.
KINDS = ("sinusoid", "plateau", "round_top")

_MPH = 0.44704  # 1 mile per hour [m/s]


def _ramp_table(
    label: str, pairs: Iterable[tuple[float, float]]
) -> tuple[tuple[float, float], ...]:
    """((height [m], ramp length [m]), ...) checked: positive, heights increasing."""
    out = tuple((float(h), float(a)) for h, a in pairs)
    for i, (h, a) in enumerate(out):
        _checks.positive(f"{label}[{i}] height", h, "m")
        _checks.positive(f"{label}[{i}] ramp length", a, "m")
        if i and h <= out[i - 1][0]:
            raise ValueError(
                f"{label} heights must increase [m], got {h:g} after {out[i - 1][0]:g}"
            )
    return out


@dataclass(frozen=True)
class ShapeRule:
    """What a text says of one kind of hump (:data:`KINDS`), on top of its frame's limits.

    Parameters
    ----------
    kind : str
        'sinusoid', 'plateau' or 'round_top'.
    height_min, height_max : float or None
        Height range of this kind [m] (None: the frame's).
    length_min, length_max : float or None
        Footprint length range, ramps included [m].
    height_per_length : float or None
        Height tied to length: H <= this × L [-] (the Belgian sinusoid, 12 cm at 4.80 m
        "pro rata" down to 10 cm at 4.00 m: 0.025).
    top_length_min : float or None
        Shortest flat top of a plateau [m].
    linear_ramps : tuple of (float, float)
        The text's straight ramps ((height [m], ramp length [m]), ...), heights increasing:
        a hump no higher than a listed height has ramps no steeper than that height over
        that length (max slope; the text's own pair, so 10 cm over 0.70 m is 1/7, not a
        rounded 14 %).
    curved_ramps : tuple of (float, float)
        The text's curved (sinusoidal) ramps, likewise, by the mean slope of a ramp (its
        rise over its length) -- for ramps whose steepest slope exceeds 1.25 × the mean,
        which meet road and top tangentially. With one table only, it judges every ramp.
    clause : str
        The text's words (quoted in ``docs/design.md``).
    """

    kind: str
    height_min: float | None = None
    height_max: float | None = None
    length_min: float | None = None
    length_max: float | None = None
    height_per_length: float | None = None
    top_length_min: float | None = None
    linear_ramps: tuple[tuple[float, float], ...] = ()
    curved_ramps: tuple[tuple[float, float], ...] = ()
    clause: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")
        label = f"{self.kind} rule:"
        for key in (
            "height_min",
            "height_max",
            "length_min",
            "length_max",
            "height_per_length",
            "top_length_min",
        ):
            value = getattr(self, key)
            if value is not None:
                unit = "-" if key == "height_per_length" else "m"
                object.__setattr__(self, key, _checks.positive(f"{label} {key}", value, unit))
        for low, high in (("height_min", "height_max"), ("length_min", "length_max")):
            a, b = getattr(self, low), getattr(self, high)
            if a is not None and b is not None and a > b:
                raise ValueError(f"{label} {low} {a:g} m must be <= {high} {b:g} m")
        for key in ("linear_ramps", "curved_ramps"):
            object.__setattr__(self, key, _ramp_table(f"{label} {key}", getattr(self, key)))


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
    shapes : tuple of ShapeRule
        What the text says of each kind of hump; empty: every kind alike (the limits
        above). Given: only the kinds listed are legal.
    width : str
        What the text says of the hump's extent across the road, in its words; empty
        where it says nothing (the construction table says so).
    tolerance : str
        The construction tolerance the text allows, in its words; empty where it states
        none (its limits then hold as built).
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
    shapes: tuple[ShapeRule, ...] = ()
    width: str = ""
    tolerance: str = ""

    def __post_init__(self) -> None:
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
        rules = tuple(self.shapes)
        if not all(isinstance(r, ShapeRule) for r in rules):
            raise TypeError(f"{label} shapes must be ShapeRule objects")
        if len({r.kind for r in rules}) != len(rules):
            raise ValueError(f"{label} one ShapeRule per kind")
        object.__setattr__(self, "shapes", rules)

    def rule(self, kind: str) -> ShapeRule | None:
        """The text's rule for ``kind``; an empty rule where the frame treats every kind
        alike; None where the kind is not legal in the frame."""
        if not self.shapes:
            return ShapeRule(kind)
        return next((r for r in self.shapes if r.kind == kind), None)

    def allows(self, kind: str) -> bool:
        """Whether a hump of ``kind`` may be legal in the frame."""
        return self.rule(kind) is not None

    def height_range(self, kind: str | None = None) -> tuple[float, float]:
        """Heights the designer searches [m]: the frame's (and ``kind``'s rule), from 10 mm
        where it has no minimum."""
        low = (
            self.height_min if self.height_min > 0 else min(SEARCH_HEIGHT_MIN, self.height_max / 2)
        )
        high = self.height_max
        rule = self.rule(kind) if kind is not None else None
        if rule is not None:
            low = max(low, rule.height_min or 0.0)
            high = min(high, rule.height_max or high)
        return low, high

    def length_range(self, kind: str | None = None) -> tuple[float, float]:
        """Lengths the designer searches [m]: the frame's (and ``kind``'s rule), else 0.60 m
        and ``search_length_max``."""
        low = self.length_min if self.length_min is not None else SEARCH_LENGTH_MIN
        high = self.length_max if self.length_max is not None else self.search_length_max
        rule = self.rule(kind) if kind is not None else None
        if rule is not None:
            low = max(low, rule.length_min or 0.0)
            high = min(high, rule.length_max or high)
            if rule.height_per_length:  # the lowest hump allowed needs this length
                low = max(low, self.height_range(kind)[0] / rule.height_per_length)
        return low, high

    def steepest_slope(self, kind: str | None = None) -> float | None:
        """The steepest mean slope the frame lets a ramp of a hump (of ``kind``) have [-],
        or None.

        The least of ``max_slope``, the largest ``slope_by_height`` slope, the slope the
        vertical-face rule allows, ``max_step`` / 10 mm, and the steepest ramp of the
        kind's tables (of every kind's, without ``kind``, where each has one).
        """
        limits = [self.max_slope] if self.max_slope is not None else []
        if self.max_step is not None:
            limits.append(self.max_step / FACE_WINDOW)
        if self.slope_by_height:
            limits.append(max(s for _, s in self.slope_by_height))
        rules = [self.rule(kind)] if kind is not None else list(self.shapes)
        tables = [p for r in rules if r is not None for p in r.linear_ramps + r.curved_ramps]
        if tables and all(r is not None and (r.linear_ramps or r.curved_ramps) for r in rules):
            limits.append(max(h / a for h, a in tables))  # a ramp's mean slope is at most this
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
_BE_DECREE = "Royal Decree of 9 October 1998 (amended 3 May 2002), Belgium"
#: The UK regulations' words on a hump across the road (regulation 4 (a)): a direction,
#: no width (a speed cushion is a road hump too).
_UK_WIDTH = (
    '"each face of it across the carriageway ... is at right angles to an imaginary line '
    'along the centre of that carriageway"; no width is set'
)
#: The Belgian decree's one tolerance (the ralentisseur de trafic's length), in the Walloon
#: road administration's words.
_BE_TOLERANCE = (
    '"Longueur (L) : 4.80 m maximum (avec une tolérance de ± 5%)" (the sinusoidal '
    "ralentisseur de trafic's length; none is stated for the height or the plateaus)"
)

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
            width=_UK_WIDTH,
        ),
        LegalFrame(
            name="uk_bus_route",
            source=f"TRL note 417 as cited by a county design guide; {_UK_REGS}",
            height_min=0.025,
            height_max=0.075,
            max_slope=1 / 13,
            max_step=0.006,
            design_speed_limit=30 * _MPH,
            search_length_max=15.0,
            shapes=(
                ShapeRule("sinusoid", length_min=5.0, clause="5 m sinusoidal round-top"),
                ShapeRule("plateau", length_min=9.0, clause="tables >= 9 m long"),
            ),
            notes=(
                "Bus routes: a 5 m sinusoidal round-top, or a table >= 9 m long; ramps no "
                "steeper than 1:13, height <= 75 mm (applied to both); the 1999 regulations' "
                "25 mm minimum, 6 mm face and 30 mph apply. Other round-tops are not named: "
                "not legal here (build them with custom_frame). The 15 m search bound is ours."
            ),
            width=_UK_WIDTH,
        ),
        *(
            LegalFrame(
                name=name,
                source="CROW (Dutch road design guidelines); ramp lengths from a secondary source",
                height_min=0.08,
                height_max=0.12,
                design_speed_limit=kmh * _KMH,
                search_length_max=15.0,
                shapes=tuple(
                    ShapeRule(kind, curved_ramps=ramps, clause=f"{kmh} km/h ramp lengths")
                    for kind in KINDS
                ),
                notes=(
                    f"CROW gives heights of 8 or 12 cm (searched as 8-12 cm), sinusoidal shape "
                    f"preferred; ramp lengths at {kmh} km/h (secondary source): "
                    + ", ".join(f"{a:.2f} m ({100 * h:.0f} cm)" for h, a in ramps)
                    + ". Read as: a hump no higher than a listed height has ramps (toe to "
                    "crest) no steeper on average than that height over that length, for "
                    "every kind of hump. The 15 m search bound is ours."
                    + (
                        " The 12 cm hump has a 2.40 m plateau between its ramps."
                        if kmh == 50
                        else ""
                    )
                ),
            )
            for name, kmh, ramps in (
                ("nl", 30, ((0.08, 1.75), (0.12, 2.40))),
                ("nl_50", 50, ((0.08, 3.00), (0.12, 4.80))),
            )
        ),
        LegalFrame(
            name="be",
            source=_BE_DECREE,
            height_min=0.10,
            height_max=0.15,
            search_length_max=15.0,
            shapes=(
                ShapeRule(
                    "sinusoid",
                    height_min=0.10,
                    height_max=0.12,
                    length_min=4.00,
                    length_max=4.80 * 1.05,
                    height_per_length=0.12 / 4.80,
                    clause="ralentisseur de trafic: 4.80 m (+-5 %), 12 cm; 4.00-4.80 m pro rata",
                ),
                ShapeRule(
                    "plateau",
                    height_min=0.10,
                    height_max=0.15,
                    top_length_min=5.0,
                    linear_ramps=((0.10, 0.70), (0.12, 1.00), (0.15, 1.50)),
                    curved_ramps=((0.10, 0.85), (0.12, 1.20), (0.15, 1.90)),
                    clause="plateau >= 5 m; ramps 0.70/1.00/1.50 m (straight), "
                    "0.85/1.20/1.90 m (sinusoidal) for 10/12/15 cm",
                ),
            ),
            notes=(
                "Ralentisseur de trafic (sinusoidal only, the decree's tabulated profile): "
                "4.80 m long +-5 % (4.56-5.04 m) and 12 cm high; those built before the decree "
                "4.00-4.80 m with the height pro rata (10 cm at 4.00 m): H <= 0.025 L. "
                "Plateaus 10-15 cm, top >= 5 m, ramps 0.70/1.00/1.50 m straight (14/12/10 %) "
                "or 0.85/1.20/1.90 m sinusoidal for 10/12/15 cm, judged by the pairs of "
                "lengths, not the rounded percentages. No other shape. Bus routes: be_bus_route. "
                "The rise of vertical acceleration greatest near 30 km/h is a calming "
                "criterion, not geometry. The 15 m search bound is ours."
            ),
            tolerance=_BE_TOLERANCE,
        ),
        *(
            LegalFrame(
                name=name,
                source=_BE_DECREE,
                height_min=0.10,
                height_max=0.15,
                search_length_max=search,
                shapes=(
                    ShapeRule(
                        "plateau",
                        height_min=0.10,
                        height_max=0.15,
                        top_length_min=top,
                        linear_ramps=((0.10, 2.0), (0.12, 3.0)),
                        curved_ramps=((0.15, 3.8),),
                        clause=f"frequent buses and lorries: plateau >= {top:g} m; ramps "
                        "2.0 m (10 cm), 3.0 m (12 cm) straight, 3.8 m sinusoidal (15 cm)",
                    ),
                ),
                notes=(
                    f"Routes with frequent buses and lorries{label}: plateaus only (no "
                    f"ralentisseur de trafic on bus routes), top >= {top:g} m, ramps 2.0 m "
                    "(10 cm, 5 %) or 3.0 m (12 cm, 4 %) straight, 3.8 m sinusoidal (15 cm, "
                    f"4 %). The {search:g} m search bound is ours."
                ),
            )
            for name, top, search, label in (
                ("be_bus_route", 8.0, 20.0, ""),
                ("be_articulated_bus", 15.0, 25.0, " with articulated buses"),
            )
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
    shapes: tuple[ShapeRule, ...] = (),
    name: str = "custom",
    source: str = "user-defined limits",
    notes: str = "",
    width: str = "",
    tolerance: str = "",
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
    shapes : tuple of ShapeRule
        Rules by kind of hump (:class:`ShapeRule`); empty: every kind alike.
    name, source, notes : str
        Labels carried into violation messages and reports.
    width, tolerance : str
        What the rule says of the hump's width across the road and of the construction
        tolerance (:class:`LegalFrame`); empty: nothing.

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
        shapes=shapes,
        width=width,
        tolerance=tolerance,
    )
