"""A road surface whose elevation may vary across the road: what each wheel line rolls on.

Most road features span the lane (a hump, a step, a pothole across the wheel path) and a
road is one :class:`~roadvib.profiles.Profile`. A speed cushion does not: it is narrower
than a bus's track, so buses and trucks straddle it while a car rides it with one or both
wheels. :class:`RoadSurface` holds the profile common to every wheel line and the
features that lie over a lateral extent only (:class:`Lateral`), and gives the profile
under a wheel line at any y (:meth:`RoadSurface.profile_at`).

:func:`wheel_line_profiles` decides what a vehicle follows: a model that rolls
(:class:`~roadvib.vehicles.FullCar`) gets the left and right profiles; a pitch-plane model
gets the mean of its two wheel lines. For a linear (bilateral) vehicle symmetric about its
centre line that gives each axle's total force exactly -- the input splits into a symmetric
part (the mean, under both wheels) and an antisymmetric one that only rolls the vehicle and
leaves the axle totals (tested on the full car) -- but it shares the total equally between
the wheels: a single wheel's loss of contact is not seen, and a unilateral contact on the
half-height mean understates it. The caller is told the roll was left out.

Wheels are points across the road (as along it, before the contact-length envelope): a
wide twin tyre that overlaps a cushion's side ramp is taken at its centre line.

Axes as everywhere: x along the road, y across it (left positive), z up [m].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from roadvib import _checks
from roadvib.profiles import Profile

if TYPE_CHECKING:
    from roadvib.vehicles.model import VehicleModel

__all__ = ["Lateral", "RoadSurface", "speed_cushion_lateral", "wheel_line_profiles"]


@dataclass(frozen=True)
class Lateral:
    """Where a feature lies across the road, and how it fades out at its sides.

    Parameters
    ----------
    centre : float
        Lateral position y of the feature's centre [m].
    width : float
        Width of its full-height top across the road [m], > 0.
    side_ramp : float
        Width of each side ramp, over which the height falls linearly to zero [m], >= 0.
    """

    centre: float
    width: float
    side_ramp: float = 0.0

    def __post_init__(self) -> None:
        _checks.finite("centre", self.centre, "m")
        _checks.positive("width", self.width, "m")
        _checks.non_negative("side_ramp", self.side_ramp, "m")

    def factor(self, y: float) -> float:
        """Share of the feature's height at lateral position ``y`` [m]: 1 on the top, linear
        to 0 across a side ramp, 0 beyond [-]."""
        outside = abs(float(y) - self.centre) - 0.5 * self.width
        if outside <= 0.0:
            return 1.0
        if self.side_ramp == 0.0:
            return 0.0
        return float(max(0.0, 1.0 - outside / self.side_ramp))


def speed_cushion_lateral(centre: float, width: float, height: float, side_slope: float) -> Lateral:
    """The :class:`Lateral` of a speed cushion of top ``width`` [m] centred on ``centre``
    [m], with side ramps of ``height`` [m] at ``side_slope`` (rise/run, e.g. 1/4) [-]."""
    side_slope = _checks.positive("side_slope", side_slope, "-")
    return Lateral(centre, width, _checks.positive("height", height, "m") / side_slope)


@dataclass(frozen=True, eq=False)
class RoadSurface:
    """A road: the profile common to every wheel line and features over lateral extents.

    Parameters
    ----------
    base : Profile
        Elevation along the road of every wheel line [m] (the base road and the features
        that span it).
    patches : sequence of (Profile, Lateral)
        Features over a lateral extent only: each adds ``lateral.factor(y)`` times its
        elevation [m] to the wheel lines at y.
    contact_length : float
        Tyre contact length of the envelope filter applied to each wheel line's profile
        [m] (0: point contact; :meth:`Profile.enveloped`).
    """

    base: Profile
    patches: tuple[tuple[Profile, Lateral], ...] = ()
    contact_length: float = 0.0
    _cache: dict[tuple[float, ...], Profile] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.base, Profile):
            raise TypeError(f"base must be a Profile, got {type(self.base).__name__}")
        patches = tuple(self.patches)
        for i, patch in enumerate(patches):
            if (
                len(patch) != 2
                or not isinstance(patch[0], Profile)
                or not isinstance(patch[1], Lateral)
            ):
                raise TypeError(f"patches[{i}] must be a (Profile, Lateral) pair")
            self.base + patch[0]  # raises when the feature lies outside the base road
        object.__setattr__(self, "patches", patches)
        _checks.non_negative("contact_length", self.contact_length, "m")

    @classmethod
    def uniform(cls, profile: Profile) -> RoadSurface:
        """A road with the same profile under every wheel line."""
        return cls(profile)

    @property
    def start(self) -> float:
        """First grid position of the road [m]."""
        return self.base.start

    @property
    def end(self) -> float:
        """Last grid position of the road [m]."""
        return self.base.end

    @property
    def dx(self) -> float:
        """Grid step of the road [m]."""
        return self.base.dx

    def samples(self) -> tuple[npt.NDArray[np.float64], ...]:
        """Every number that defines the surface, as arrays (for content hashes): the base
        grid and elevation, each patch's elevation on it and its lateral extent [m]."""
        out = [self.base.x, self.base.z, np.array([self.contact_length])]
        for shape, lateral in self.patches:
            out.append(shape.elevation(self.base.x))
            out.append(np.array([lateral.centre, lateral.width, lateral.side_ramp]))
        return tuple(out)

    @property
    def is_uniform(self) -> bool:
        """True when every wheel line rolls on the same profile."""
        return not self.patches

    def profile_at(self, y: float) -> Profile:
        """The profile under a wheel line at lateral position ``y`` [m] (cached)."""
        y = round(float(_checks.finite("y", y, "m")), 9)
        key = tuple(patch[1].factor(y) for patch in self.patches)
        if key not in self._cache:
            z = self.base.z.copy()
            for (shape, _), share in zip(self.patches, key, strict=True):
                if share > 0.0:
                    z = z + share * shape.elevation(self.base.x)
            profile = Profile(self.base.x, z)
            if self.contact_length > 0.0:
                profile = profile.enveloped(self.contact_length)
            self._cache[key] = profile
        return self._cache[key]


def wheel_line_profiles(
    surface: RoadSurface, vehicle: VehicleModel, lane_offset: float = 0.0
) -> tuple[Profile, Profile | None, bool]:
    """What a vehicle follows on ``surface``: (profile, right_profile, roll_ignored).

    ``profile`` and ``right_profile`` are the arguments of
    :meth:`roadvib.vehicles.VehicleModel.axle_loads` (``right_profile`` None when the two
    sides are alike). A pitch-plane model with a track width on a road whose two wheel
    lines differ follows their mean, exact for each axle's total force, and
    ``roll_ignored`` is True: its wheels share the force equally where a full car's would
    not.
    """
    if not isinstance(surface, RoadSurface):
        raise TypeError(f"surface must be a RoadSurface, got {type(surface).__name__}")
    lane_offset = float(_checks.finite("lane_offset", lane_offset, "m"))
    half = 0.5 * float(vehicle.track_width)
    left, right = surface.profile_at(lane_offset + half), surface.profile_at(lane_offset - half)
    if left is right:
        return left, None, False
    if vehicle.contact_lateral is not None:
        return left, right, False
    mean = Profile(left.x, 0.5 * (left.z + right.z))
    return mean, None, not np.allclose(left.z, right.z, rtol=0, atol=1e-12)
