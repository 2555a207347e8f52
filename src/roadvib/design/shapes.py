"""Speed-hump shape families: a hump's elevation as a function of a few parameters.

A :class:`ShapeFamily` turns a parameter vector into a hump :class:`~roadvib.profiles.Profile`
from x = 0 to its length, z >= 0 and zero at both ends. Every family's first parameter is its
height [m]. :meth:`ShapeFamily.bounds` gives the box the hump designer searches inside a
:class:`~roadvib.design.frames.LegalFrame`; :func:`geometry` measures a profile and
:func:`violations` lists the limits of a frame it breaks.

Families (:data:`FAMILIES`), s = x measured from the hump's start:

- ``sinusoidal`` (height H, length L): z = H sin²(πs/L) (:func:`roadvib.profiles.sinusoidal_hump`).
- ``circular`` (H, L): the Watts (UK round-top) arc of chord L and rise H, radius
  R = (L²/4 + H²)/(2H) (:func:`roadvib.profiles.circular_hump`).
- ``parabolic`` (H, L): z = 4H s(L - s)/L².
- ``sin_power`` (H, L, exponent p in [0.5, 4]): z = H sin^p(πs/L); p = 2 is ``sinusoidal``, p < 1
  meets the road with an infinite slope.
- ``table`` (H, plateau_length, ramp_length a, ramp_shape, fillet_radius), in the order of
  :func:`roadvib.profiles.plateau`: ramp up over a, flat top, ramp down over a.
  ``ramp_shape`` is a name of :data:`RAMP_SHAPES` (the profiles' names): "linear",
  "cosine" (sin²(πu/2)) or "smoothstep" (3u² - 2u³), u = s/a. The search moves it as a
  float in [-0.5, 2.5] whose nearest integer (halves up) is the name's index, so each shape
  takes an equal share of a uniform search; :meth:`ShapeFamily.named` (and every
  candidate's ``parameters``) gives the name back. ``fillet_radius`` [m] rounds the toe
  and crest corners of a linear ramp with circular arcs of that radius, tangent to the road,
  the straight part and the plateau, inside the ramp's length a (the straight part
  steepens); 0 is none; at most (a² + H²)/(4H), where the two arcs meet. Ignored for the
  cosine and smoothstep ramps, which already meet road and plateau with zero slope.
- ``asymmetric`` (H, on_ramp_length, off_ramp_length): a cosine ramp up, then one down.
- ``bspline`` (H, L, control_1..control_n, n = 10; :func:`bspline_family` for 8-12): a clamped
  cubic B-spline on n uniform interior knots whose coefficients are (0, 0, c_1..c_n, 0, 0), so
  zero height and zero slope at both ends (C¹ onto the road). The c_i in [0, 1] are relative
  heights, scaled so that the peak is H; by the convex hull property z stays in [0, H].
  Its ``curve(params)`` is the spline itself (analytic slope and z''), and
  ``derivative_maxima(params)`` the exact max |z'| and max |z''|, for slope/curvature bounds.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.interpolate import BSpline, PPoly

from roadvib import _checks
from roadvib.design.frames import FACE_WINDOW, LegalFrame, ShapeRule
from roadvib.profiles import DEFAULT_DX, MAX_FEATURE_HEIGHT, RAMP_SHAPES, Profile

#: A family's parameters: a vector in the order of its ``parameters``, or a mapping by name
#: (a table's ``ramp_shape`` a name or the search's coordinate for it).
Params = Mapping[str, Any] | Sequence[Any] | np.ndarray
FloatArray = npt.NDArray[np.float64]

__all__ = [
    "FAMILIES",
    "RAMP_SHAPES",
    "ShapeFamily",
    "bspline_family",
    "frame_check",
    "geometry",
    "hump_form",
    "ramp_shape_name",
    "violations",
]

# RAMP_SHAPES (from roadvib.profiles): the table's ramp shapes; the search's coordinate for
# ``ramp_shape`` rounds to an index into it.
#: Shortest ramp searched [m] where the frame's slope limits allow shorter (ours).
RAMP_LENGTH_MIN = 0.05
#: Largest fillet radius searched [m] (ours).
FILLET_RADIUS_MAX = 5.0

_HEIGHT = (0.0, MAX_FEATURE_HEIGHT, False)
_LENGTH = (0.0, math.inf, False)
_RTOL = 1e-9  # a limit is broken beyond round-off only
#: A hump is a sinusoid when it is within this share of its height of H sin²(πs/L) (ours:
#: the decree's profile table is given to 0.01 cm, 0.1 % of 12 cm).
SINUSOID_TOLERANCE = 0.01
#: A flat top at least this long makes a hump a plateau [m] (ours).
PLATEAU_TOP_MIN = 0.10
#: A ramp is curved (it meets road and top tangentially) when its steepest slope exceeds
#: its mean slope by this factor (a half-cosine ramp: π/2, smoothstep 1.5, straight 1).
CURVED_RAMP_RATIO = 1.25
#: Relative excess given to a hump of a kind its frame does not allow [-].
WRONG_KIND_EXCESS = 1.0


@dataclass(frozen=True)
class ShapeFamily:
    """A parametrised hump shape (the base of the families in :data:`FAMILIES`).

    Parameters
    ----------
    name : str
        Family key.
    parameters : tuple of str
        Parameter names, in the order of a parameter vector; the first is ``height``.
    units : tuple of str
        Unit of each parameter ("m", or "-" for a dimensionless one).
    domain : tuple of (float, float, bool)
        (low, high, low_inclusive) of each parameter: the values the family can build.
    kind : str
        The kind of hump it builds (:data:`~roadvib.design.frames.KINDS`; a table with a
        flat top is a plateau): the frame's rule for it sets the search box.
    """

    name: str
    parameters: tuple[str, ...]
    units: tuple[str, ...]
    domain: tuple[tuple[float, float, bool], ...]
    kind: str = "round_top"

    def as_vector(self, params: Params) -> np.ndarray:
        """The parameters as a float vector in the order of ``parameters``, validated.

        ``params`` is a sequence in that order, or a mapping by name. A table's
        ``ramp_shape`` is a name (``"smoothstep"``) or the search's coordinate for it (a
        float, :func:`ramp_shape_name`); the vector holds the coordinate.
        """
        if isinstance(params, Mapping):
            missing = set(self.parameters) ^ set(params)
            if missing:
                raise ValueError(
                    f"{self.name} parameters are {self.parameters}; wrong names: {sorted(missing)}"
                )
            params = [params[k] for k in self.parameters]
        if not isinstance(params, np.ndarray) and np.ndim(params) == 1:
            if len(params) == len(self.parameters):
                params = [_code(k, v) for k, v in zip(self.parameters, params, strict=True)]
        p = np.asarray(params, dtype=float)
        if p.shape != (len(self.parameters),):
            raise ValueError(
                f"{self.name} needs {len(self.parameters)} parameters {self.parameters}, "
                f"got shape {p.shape}"
            )
        for name, unit, value, (low, high, closed) in zip(
            self.parameters, self.units, p, self.domain, strict=True
        ):
            _checks.in_range(
                f"{self.name} {name}", float(value), low, high, unit, low_inclusive=closed
            )
        self._check(p)
        return p

    def named(self, params: Params) -> dict[str, Any]:
        """The parameters by name, in their units (:meth:`as_vector`, validated); a table's
        ``ramp_shape`` as its name (:data:`RAMP_SHAPES`), not the search's coordinate."""
        p = self.as_vector(params)
        return {
            k: ramp_shape_name(v) if k == "ramp_shape" else float(v)
            for k, v in zip(self.parameters, p, strict=True)
        }

    def length(self, params: Params) -> float:
        """Length of the hump along the road [m]."""
        return self._length(self.as_vector(params))

    def height(self, params: Params) -> float:
        """Peak height of the hump [m] (its first parameter)."""
        return float(self.as_vector(params)[0])

    def profile(self, params: Params, dx: float = DEFAULT_DX) -> Profile:
        """The hump from x = 0 to its length [m], z [m] >= 0, exactly 0 at both ends.

        Parameters
        ----------
        params : sequence or mapping
            The family's parameters (:meth:`as_vector`), in their units.
        dx : float
            Largest grid step [m]; the grid has both ends on it, so its step is
            length / ceil(length / dx).
        """
        p = self.as_vector(params)
        dx = _checks.positive("dx", dx, "m")
        length = self._length(p)
        s = np.linspace(0.0, length, max(2, math.ceil(length / dx - 1e-9) + 1))
        z = np.maximum(self._elevation(p, s), 0.0)  # round-off only: every family is >= 0
        z[[0, -1]] = 0.0
        return Profile(s, z)

    def bounds(self, frame: LegalFrame) -> tuple[np.ndarray, np.ndarray]:
        """The search box (low, high) of the parameters inside ``frame``, in their units.

        Heights are the frame's (:meth:`LegalFrame.height_range`), lengths the frame's
        (:meth:`LegalFrame.length_range`), ramps no shorter than the frame's slope limits
        allow at the lowest height (by the mean value theorem no ramp rising H over a is
        flatter than H/a). The box holds every legal design of the family (ramps >= 5 cm);
        not every point of it is legal (a table's total length, a steep ramp at full
        height): check candidates with :func:`violations`.
        """
        low, high = (np.array(v, dtype=float) for v in self._box(frame))
        for name, lo, hi in zip(self.parameters, low, high, strict=True):
            if lo > hi:
                raise ValueError(
                    f"frame {frame.name!r} leaves no {self.name} hump: {name} would need "
                    f">= {lo:g} and <= {hi:g}"
                )
        return low, high

    # -- what each family defines ---------------------------------------------------------
    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        raise NotImplementedError

    def _length(self, p: np.ndarray) -> float:
        return float(p[1])

    def _check(self, p: np.ndarray) -> None:
        """Constraints that couple parameters (raise ValueError)."""

    def _box(self, frame: LegalFrame) -> tuple[list[float], list[float]]:
        h_low, h_high, l_low, l_high, _ = _search(frame, self.kind)
        extra = self.domain[2:]
        return [h_low, l_low, *(d[0] for d in extra)], [h_high, l_high, *(d[1] for d in extra)]


def _code(name: str, value: object) -> object:
    """A ramp shape given by name, as the search's coordinate; any other value unchanged."""
    if name == "ramp_shape" and isinstance(value, str):
        return RAMP_SHAPES.index(ramp_shape_name(value))
    return value


def _search(frame: LegalFrame, kind: str) -> tuple[float, float, float, float, float]:
    """(H_low, H_high, L_low, L_high, a_low) [m]: heights, lengths and the shortest ramp of
    a hump of ``kind`` in ``frame``.

    A hump rising H over a run r has somewhere a slope >= H/r (mean value theorem): a ramp is
    no shorter than H_low / (steepest slope), a hump with a crest no shorter than twice that.
    """
    if not frame.allows(kind):
        raise ValueError(f"frame {frame.name!r} allows no {kind} hump ({frame.source})")
    h_low, h_high = frame.height_range(kind)
    l_low, l_high = frame.length_range(kind)
    slope = frame.steepest_slope(kind)
    a_low = RAMP_LENGTH_MIN if slope is None else max(RAMP_LENGTH_MIN, h_low / slope)
    if slope is not None:
        l_low = max(l_low, 2 * h_low / slope)
    return h_low, h_high, l_low, l_high, a_low


class _Sinusoidal(ShapeFamily):
    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        z: FloatArray = p[0] * np.sin(np.pi * s / p[1]) ** 2
        return z


class _Circular(ShapeFamily):
    def _check(self, p: np.ndarray) -> None:
        if p[0] >= p[1] / 2:
            raise ValueError(
                f"circular height must be < length/2 = {p[1] / 2:g} m (a circular segment), "
                f"got {p[0]:g} m"
            )

    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        height, length = p[0], p[1]
        radius = (length**2 / 4 + height**2) / (2 * height)
        u = s - length / 2
        z: FloatArray = np.sqrt(np.maximum(radius**2 - u**2, 0.0)) - (radius - height)
        return z


class _Parabolic(ShapeFamily):
    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        z: FloatArray = 4 * p[0] * s * (p[1] - s) / p[1] ** 2
        return z


class _SinPower(ShapeFamily):
    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        z: FloatArray = p[0] * np.clip(np.sin(np.pi * s / p[1]), 0.0, None) ** p[2]
        return z


def ramp_shape_name(value: str | float) -> str:
    """The name of a table's ramp shape (one of :data:`RAMP_SHAPES`).

    ``value`` is a name (checked) or the search's coordinate for it, a float in
    [-0.5, 2.5] whose nearest integer (halves up) is the name's index.
    """
    if isinstance(value, str):
        if value not in RAMP_SHAPES:
            raise ValueError(f"ramp_shape must be one of {RAMP_SHAPES}, got {value!r}")
        return value
    index = math.floor(float(value) + 0.5)
    return RAMP_SHAPES[min(max(index, 0), len(RAMP_SHAPES) - 1)]


def _max_fillet(ramp: float, height: float) -> float:
    """Largest fillet radius of a linear ramp [m]: the toe and crest arcs meet mid-ramp."""
    return (ramp**2 + height**2) / (4 * height)


def _ramp(s: FloatArray, ramp: float, height: float, shape: str, fillet: float) -> FloatArray:
    """Elevation [m] of a ramp of ``shape`` (:data:`RAMP_SHAPES`) rising from 0 at s = 0 to
    ``height`` at s = ``ramp`` [m]."""
    u = np.clip(s / ramp, 0.0, 1.0)
    if shape == "cosine":
        rise: FloatArray = height * np.sin(0.5 * np.pi * u) ** 2
        return rise
    if shape == "smoothstep":
        return height * u**2 * (3 - 2 * u)
    if fillet == 0:
        return height * u
    # toe arc (centre (0, R)), a straight part through the ramp's middle, crest arc (centre
    # (a, H - R)); tangency: (a/2) sin θ + (R - H/2) cos θ = R, θ the straight part's angle
    a_half, b = 0.5 * ramp, fillet - 0.5 * height
    theta = math.asin(min(1.0, fillet / math.hypot(a_half, b))) - math.atan2(b, a_half)
    s_toe = fillet * math.sin(theta)
    s = u * ramp
    z = 0.5 * height + math.tan(theta) * (s - a_half)
    toe, crest = s < s_toe, s > ramp - s_toe
    z[toe] = fillet - np.sqrt(fillet**2 - s[toe] ** 2)
    z[crest] = height - fillet + np.sqrt(fillet**2 - (ramp - s[crest]) ** 2)
    return z


class _Table(ShapeFamily):
    # p = (height, plateau_length, ramp_length, ramp_shape, fillet_radius)
    def _length(self, p: np.ndarray) -> float:
        return float(p[1] + 2 * p[2])

    def _check(self, p: np.ndarray) -> None:
        height, ramp, fillet = p[0], p[2], p[4]
        if ramp_shape_name(p[3]) == "linear" and fillet > _max_fillet(ramp, height):
            raise ValueError(
                f"table fillet_radius must be <= (ramp_length² + height²)/(4 height) = "
                f"{_max_fillet(ramp, height):.4g} m for a {ramp:g} m ramp {height:g} m high, "
                f"got {fillet:g} m"
            )

    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        height, _, ramp, code, fillet = p
        shape = ramp_shape_name(code)
        up = _ramp(s, ramp, height, shape, fillet)
        return np.minimum(up, _ramp(self._length(p) - s, ramp, height, shape, fillet))

    def _box(self, frame: LegalFrame) -> tuple[list[float], list[float]]:
        h_low, h_high, _, l_high, a_low = _search(frame, self.kind)
        # (_search refused a kind the frame does not allow: it has a rule)
        top = frame.rule(self.kind).top_length_min or 0.0  # type: ignore[union-attr]
        return (
            [h_low, top, a_low, -0.5, 0.0],
            [h_high, l_high - 2 * a_low, (l_high - top) / 2, 2.5, FILLET_RADIUS_MAX],
        )


class _Asymmetric(ShapeFamily):
    def _length(self, p: np.ndarray) -> float:
        return float(p[1] + p[2])

    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        up = _ramp(s, p[1], p[0], "cosine", 0.0)
        return np.minimum(up, _ramp(self._length(p) - s, p[2], p[0], "cosine", 0.0))

    def _box(self, frame: LegalFrame) -> tuple[list[float], list[float]]:
        h_low, h_high, _, l_high, a_low = _search(frame, self.kind)
        return [h_low, a_low, a_low], [h_high, l_high - a_low, l_high - a_low]


class _BSplineFamily(ShapeFamily):
    def _unit_spline(self, p: np.ndarray) -> BSpline:
        n, length = len(p) - 2, p[1]
        knots = np.r_[[0.0] * 3, np.linspace(0.0, length, n + 2), [length] * 3]
        return BSpline(knots, np.r_[0.0, 0.0, p[2:], 0.0, 0.0], 3)

    def _check(self, p: np.ndarray) -> None:
        if not np.any(p[2:] > 0):
            raise ValueError("bspline control heights must not all be 0 [-] (no hump)")

    def curve(self, params: Params) -> BSpline:
        """The hump z(x) [m] on [0, length] as a cubic :class:`scipy.interpolate.BSpline`.

        ``curve.derivative()`` is the slope dz/dx [-], ``curve.derivative(2)`` z'' [1/m];
        the curvature z''/(1 + z'²)^(3/2) [1/m] is at most |z''|.
        """
        p = self.as_vector(params)
        unit = self._unit_spline(p)
        extrema = PPoly.from_spline(unit.derivative()).roots(extrapolate=False)
        peak = float(np.max(unit(extrema[np.isfinite(extrema)]), initial=0.0))
        return BSpline(unit.t, unit.c * (p[0] / peak), 3)

    def derivative_maxima(self, params: Params) -> tuple[float, float]:
        """Exact (max |dz/dx| [-], max |d²z/dx²| [1/m]) of the hump, for slope bounds.

        z'' is piecewise linear, so its extremes lie on the knots; z' peaks where z'' = 0.
        max |z''| bounds the curvature from above.
        """
        curve = self.curve(params)
        knots = np.unique(curve.t)
        roots = PPoly.from_spline(curve.derivative(2)).roots(extrapolate=False)
        points = np.r_[knots, roots[np.isfinite(roots)]]
        slope = float(np.max(np.abs(curve.derivative()(points))))
        return slope, float(np.max(np.abs(curve.derivative(2)(knots))))

    def _elevation(self, p: FloatArray, s: FloatArray) -> FloatArray:
        z: FloatArray = self.curve(p)(s)
        return z


def bspline_family(n_controls: int = 10) -> ShapeFamily:
    """The free-form ``bspline`` family with ``n_controls`` (8-12) control heights [-]."""
    if isinstance(n_controls, bool) or int(n_controls) != n_controls or not 8 <= n_controls <= 12:
        raise ValueError(f"n_controls must be an integer in [8, 12], got {n_controls!r}")
    n = int(n_controls)
    return _BSplineFamily(
        "bspline",
        ("height", "length", *(f"control_{i + 1}" for i in range(n))),
        ("m", "m", *("-",) * n),
        (_HEIGHT, _LENGTH, *((0.0, 1.0, True),) * n),
    )


_H_L = (("height", "length"), ("m", "m"), (_HEIGHT, _LENGTH))

#: The shape families, by name.
FAMILIES: dict[str, ShapeFamily] = {
    f.name: f
    for f in (
        _Sinusoidal("sinusoidal", *_H_L, kind="sinusoid"),
        _Circular("circular", *_H_L),
        _Parabolic("parabolic", *_H_L),
        _SinPower(
            "sin_power",
            ("height", "length", "exponent"),
            ("m", "m", "-"),
            (_HEIGHT, _LENGTH, (0.5, 4.0, True)),
        ),
        _Table(
            "table",
            ("height", "plateau_length", "ramp_length", "ramp_shape", "fillet_radius"),
            ("m", "m", "m", "-", "m"),
            (_HEIGHT, (0.0, math.inf, True), _LENGTH, (-0.5, 2.5, True), (0.0, math.inf, True)),
            kind="plateau",
        ),
        _Asymmetric(
            "asymmetric",
            ("height", "on_ramp_length", "off_ramp_length"),
            ("m", "m", "m"),
            (_HEIGHT, _LENGTH, _LENGTH),
        ),
        bspline_family(10),
    )
}


def geometry(profile: Profile, *, threshold: float = 0.0) -> dict[str, float]:
    """Measure a hump profile (z [m] above the road at z = 0; the road continues flat).

    Parameters
    ----------
    profile : Profile
        The hump, or a road holding it; beyond its grid it continues at its end values.
    threshold : float
        The hump covers the grid points where z > ``threshold`` [m]. The default 0 measures
        a designed hump's exact footprint; a threshold (say 0.5 mm) suits a measured one, but
        shortens a smooth hump (a 3.7 m x 100 mm sinusoid by 0.17 m at 0.5 mm).

    Returns
    -------
    dict
        ``height`` max z [m]; ``length`` [m] from the last grid point at or below the
        threshold before the hump to the first one after it (the profile's ends where the
        hump reaches them); ``max_slope`` max |dz/dx| over grid segments [-];
        ``max_curvature`` max |z''|/(1 + z'²)^(3/2) at the grid points [1/m], second
        differences with the road continued flat (a corner, as at the toe of a circular
        hump, shows as its slope change / dx and grows as the grid is refined);
        ``max_step`` the largest rise or fall over any 10 mm of road, or over one grid step
        where the grid is coarser (a vertical face is resolved within one step) [m];
        ``volume`` ∫ z dx per metre of road width [m²] (trapezoidal rule).
    """
    threshold = _checks.non_negative("threshold", threshold, "m")
    x, z, dx = profile.x, profile.z, profile.dx
    above = np.flatnonzero(z > threshold)
    if above.size:
        start, end = x[max(above[0] - 1, 0)], x[min(above[-1] + 1, x.size - 1)]
    else:
        start = end = x[0]
    padded = np.r_[z[0], z, z[-1]]
    segment_slope = np.diff(padded) / dx
    nodal_slope = 0.5 * (segment_slope[1:] + segment_slope[:-1])
    curvature = np.abs(np.diff(segment_slope) / dx) / (1 + nodal_slope**2) ** 1.5
    window = max(FACE_WINDOW, dx)
    t = np.r_[x, x - window]  # the rise over a window is extreme at a grid point's end
    rise = profile.elevation(t + window) - profile.elevation(t)
    return {
        "height": float(z.max()),
        "length": float(end - start),
        "max_slope": float(np.max(np.abs(segment_slope))),
        "max_curvature": float(curvature.max()),
        "max_step": float(np.max(np.abs(rise))),
        "volume": float(np.trapezoid(z, x)),
    }


def hump_form(profile: Profile) -> dict[str, Any]:
    """The kind of a hump profile and its ramps, read from its shape (z [m] above z = 0).

    Returns
    -------
    dict
        ``kind``: 'plateau' with a flat top (z within 1e-6 H of the peak H) of at least
        :data:`PLATEAU_TOP_MIN`, else 'sinusoid' within :data:`SINUSOID_TOLERANCE` × H of
        H sin²(πs/L) over its footprint L, else 'round_top'; ``top_length`` [m]; ``ramps``:
        for the rise and the fall, (run from toe to top [m], mean slope H/run [-], steepest
        slope [-], curved: steepest > :data:`CURVED_RAMP_RATIO` × mean).
    """
    x, z = profile.x, profile.z
    height = float(z.max())
    if height <= 0:
        return {"kind": "round_top", "top_length": 0.0, "ramps": []}
    above = np.flatnonzero(z > 0)
    first, last = max(above[0] - 1, 0), min(above[-1] + 1, x.size - 1)
    top = np.flatnonzero(z >= height * (1 - 1e-6))
    top_length = float(x[top[-1]] - x[top[0]])
    slope = np.abs(np.diff(z) / np.diff(x))
    ramps = []
    for lo, hi in ((first, top[0]), (top[-1], last)):
        run = float(x[hi] - x[lo])
        steepest = float(slope[lo:hi].max()) if hi > lo else math.inf
        mean = height / run if run > 0 else math.inf
        ramps.append((run, mean, steepest, steepest > CURVED_RAMP_RATIO * mean))
    length = float(x[last] - x[first])
    sinusoid = height * np.sin(np.pi * np.clip((x - x[first]) / length, 0, 1)) ** 2
    if top_length >= PLATEAU_TOP_MIN:
        kind = "plateau"
    elif np.max(np.abs(z - sinusoid)) <= SINUSOID_TOLERANCE * height:
        kind = "sinusoid"
    else:
        kind = "round_top"
    return {"kind": kind, "top_length": top_length, "ramps": ramps}


def _excess(value: float, limit: float | None, sign: int) -> float:
    """Relative excess of ``value`` over an upper (sign 1) or lower (-1) ``limit`` [-]."""
    if limit is None or not sign * (value - limit) > _RTOL * abs(limit):
        return 0.0
    return abs(value - limit) / abs(limit)


def _ramp_checks(
    form: dict[str, Any], height: float, rule: ShapeRule, cite: str
) -> list[tuple[str, float]]:
    """Each ramp against the rule's tables: straight ramps by their steepest slope, curved
    ones by their mean slope, against the text's (height, length) pair for the lowest
    listed height at or above the hump's."""
    found = []
    for side, (run, mean, steepest, curved) in zip(("rise", "fall"), form["ramps"], strict=False):
        table = rule.curved_ramps if (curved or not rule.linear_ramps) else rule.linear_ramps
        if not table:
            table = rule.linear_ramps
        if not table:
            continue
        what, value = ("mean", mean) if table is rule.curved_ramps else ("steepest", steepest)
        pair = next(((h, a) for h, a in table if height <= h * (1 + _RTOL)), None)
        if pair is None:
            found.append(
                (
                    f"{side}: no {'curved' if table is rule.curved_ramps else 'straight'} ramp "
                    f"for a {height:.4g} m high hump (the highest listed is {table[-1][0]:g} m) "
                    f"{cite}",
                    _excess(height, table[-1][0], 1),
                )
            )
            continue
        limit = pair[0] / pair[1]
        excess = _excess(value, limit, 1)
        if excess:
            found.append(
                (
                    f"{side}: {what} ramp slope {value:.4g} m/m above {pair[0]:g} m over "
                    f"{pair[1]:g} m = {limit:.4g} m/m ({form['kind']}, {height:.4g} m high, run "
                    f"{run:.3g} m) {cite}",
                    excess,
                )
            )
    return found


def _rule_checks(
    g: dict[str, Any], form: dict[str, Any], frame: LegalFrame, cite: str
) -> list[tuple[str, float]]:
    """The frame's rule for the hump's kind (:class:`~roadvib.design.frames.ShapeRule`)."""
    kind = form["kind"]
    rule = frame.rule(kind)
    if rule is None:
        allowed = ", ".join(r.kind for r in frame.shapes)
        return [(f"a {kind} hump is not legal here (only: {allowed}) {cite}", WRONG_KIND_EXCESS)]
    height, length = g["height"], g["length"]
    found = []
    tied = None if rule.height_per_length is None else rule.height_per_length * length
    for quantity, value, limit, sign, unit in (
        ("height", height, rule.height_max, 1, "m"),
        ("height", height, rule.height_min, -1, "m"),
        ("height", height, tied, 1, "m"),
        ("length", length, rule.length_min, -1, "m"),
        ("length", length, rule.length_max, 1, "m"),
        ("flat top", form["top_length"], rule.top_length_min, -1, "m"),
    ):
        excess = _excess(value, limit, sign)
        if excess:
            side = "above" if sign > 0 else "below"
            why = (
                f" ({rule.height_per_length:g} x its length {length:.4g} m)"
                if (limit is tied)
                else ""
            )
            found.append(
                (
                    f"{quantity} {value:.4g} {unit} {side} the {kind}'s limit {limit:.4g} "
                    f"{unit}{why} {cite}",
                    excess,
                )
            )
    return found + _ramp_checks(form, height, rule, cite)


def frame_check(profile: Profile, frame: LegalFrame) -> list[tuple[str, float]]:
    """The limits of ``frame`` a hump profile breaks: (message, relative excess [-]) each.

    The relative excess is |value - limit| / |limit| (0.01: 1 % over); a kind the frame
    does not allow counts :data:`WRONG_KIND_EXCESS`. Their sum is the hump's legal
    violation for the search's ranking (Deb's rules). Checked: height and length ranges,
    slope (``max_slope``, ``slope_by_height``), vertical face (``max_step``) and the rule
    of the hump's kind (:func:`hump_form`): its height, length, height tied to length, flat
    top, ramps. ``design_speed_limit`` concerns the road and ``search_length_max`` is no
    legal limit: neither is checked.
    """
    g = geometry(profile)
    cite = f"({frame.name}: {frame.source})"
    found = []
    height = g["height"]
    for quantity, limit, sign in (
        ("height", frame.height_max, 1),
        ("height", frame.height_min or None, -1),  # 0: no minimum
        ("length", frame.length_min, -1),
        ("length", frame.length_max, 1),
    ):
        value = g[quantity]
        excess = _excess(value, limit, sign)
        if excess:
            side, bound = ("above", "maximum") if sign > 0 else ("below", "minimum")
            found.append(
                (f"{quantity} {value:.4g} m {side} the frame's {bound} {limit:g} m {cite}", excess)
            )
    slope, limit = g["max_slope"], frame.slope_limit(height)
    excess = _excess(slope, limit, 1)
    if excess and limit is not None:  # (an excess has a limit)
        found.append(
            (
                f"max slope {slope:.4g} m/m (1:{1 / slope:.3g}) above the frame's maximum "
                f"{limit:.4g} m/m (1:{1 / limit:.3g}) for a {height:.4g} m high hump {cite}",
                excess,
            )
        )
    excess = _excess(g["max_step"], frame.max_step, 1)
    if excess:
        found.append(
            (
                f"vertical face {g['max_step']:.4g} m (largest rise over {1000 * FACE_WINDOW:g} mm "
                f"of road) above the frame's maximum {frame.max_step:g} m {cite}",
                excess,
            )
        )
    if frame.shapes:
        found += _rule_checks(g, hump_form(profile), frame, cite)
    return found


def violations(profile: Profile, frame: LegalFrame) -> list[str]:
    """The limits of ``frame`` that a hump profile breaks, one message each; [] if none.

    Each message names the quantity, its value and unit, the limit and the frame's source
    (:func:`frame_check`, which gives each one's size too).
    """
    return [message for message, _ in frame_check(profile, frame)]
