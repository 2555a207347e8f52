"""The vehicle bodies: a quarter car, a rigid body on any number of axles, a half car, and
a full car that rolls.

Each defines its sprung body -- inertia, how each axle's suspension attaches to it and its
weight (:meth:`VehicleModel._body`) -- and inherits everything else from
:class:`roadvib.vehicles.model.VehicleModel`. The numbers of real vehicles are in
:mod:`roadvib.vehicles.presets`.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from roadvib import _checks
from roadvib.vehicles.model import GRAVITY, Axle, VehicleModel

__all__ = [
    "MAX_TRACK_WIDTH",
    "FullCar",
    "HalfCar",
    "QuarterCar",
    "RigidBodyVehicle",
    "at_position",
    "with_roll",
]

#: Widest wheel track accepted [m] (a truck's is 2.0-2.5 m within the 2.55 m width limit;
#: 4 m leaves room for a wide machine).
MAX_TRACK_WIDTH = 4.0


def _track(track_width: float) -> float:
    return _checks.in_range("track_width", track_width, 0.0, MAX_TRACK_WIDTH, "m")


class QuarterCar(VehicleModel):
    """Quarter car: a body share on one suspension over one unsprung mass on one tyre (2 DOF).

    The classic single-wheel model (default ``track_width = 0``: one load line); with a
    track width it is one axle of two wheels carrying ``sprung_mass`` between them.

    Parameters
    ----------
    sprung_mass : float
        Body mass carried [kg].
    unsprung_mass : float
        Wheel (or axle) mass [kg].
    suspension_stiffness : float
        [N/m].
    suspension_damping : float
        [N s/m].
    tyre_stiffness : float
        [N/m].
    tyre_loss_factor : float
        Hysteretic factor n of the tyre [-].
    name : str
        Label used in reports.
    track_width : float
        Distance between the two wheel lines [m]; 0 keeps one line.
    """

    def __init__(
        self,
        sprung_mass: float,
        unsprung_mass: float,
        suspension_stiffness: float,
        suspension_damping: float,
        tyre_stiffness: float,
        tyre_loss_factor: float = 0.0,
        name: str = "quarter car",
        *,
        track_width: float = 0.0,
    ):
        self.track_width = _track(track_width)
        self.sprung_mass = _checks.positive("sprung_mass", sprung_mass, "kg")
        self.axles = (
            Axle(
                0.0,
                unsprung_mass,
                suspension_stiffness,
                suspension_damping,
                tyre_stiffness,
                tyre_loss_factor,
            ),
        )
        self.name = name

    def _body(
        self,
    ) -> tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], tuple[str, ...]
    ]:
        return (
            np.array([self.sprung_mass]),
            np.ones((1, 1)),
            np.array([self.sprung_mass * GRAVITY]),
            ("body bounce",),
        )

    def __repr__(self) -> str:
        return (
            f"QuarterCar(sprung_mass={self.sprung_mass}, axle={self.axles[0]}, "
            f"track_width={self.track_width})"
        )


class RigidBodyVehicle(VehicleModel):
    """A rigid body in bounce and pitch on any number (>= 2) of axles.

    Parameters
    ----------
    body_mass : float
        Sprung mass M [kg].
    pitch_inertia : float
        Pitch moment of inertia J about the centre of gravity [kg m²].
    centre_of_gravity : float
        Distance of the body's centre of gravity behind the front axle [m].
    axles : sequence of Axle
        The axles, front first (``position`` = distance behind the front axle, the first 0).
    name : str
        Label used in reports.
    track_width : float
        Distance between the two wheel lines [m]; 0 keeps one load line.

    Notes
    -----
    With three or more axles the body is statically indeterminate: the axles share the
    weight according to their spring stiffnesses (:attr:`VehicleModel.static_loads`).
    """

    def __init__(
        self,
        body_mass: float,
        pitch_inertia: float,
        centre_of_gravity: float,
        axles: Iterable[Axle],
        name: str = "rigid-body vehicle",
        *,
        track_width: float = 0.0,
    ):
        self.track_width = _track(track_width)
        self.body_mass = _checks.positive("body_mass", body_mass, "kg")
        self.pitch_inertia = _checks.positive("pitch_inertia", pitch_inertia, "kg m2")
        axles = tuple(axles)
        if len(axles) < 2:
            raise ValueError(f"a rigid-body vehicle needs >= 2 axles, got {len(axles)}")
        if any(not isinstance(a, Axle) for a in axles):
            raise TypeError("axles must be Axle objects")
        positions = [a.position for a in axles]
        if positions[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(positions)):
            raise ValueError(
                "axle positions [m] must start at 0 (front axle) and increase rearwards, "
                f"got {positions}"
            )
        self.centre_of_gravity = _checks.in_range(
            "centre_of_gravity", centre_of_gravity, 0.0, positions[-1], "m"
        )
        self.axles = axles
        self.name = name

    @property
    def wheelbase(self) -> float:
        """Distance from the front to the last axle [m]."""
        return self.axles[-1].position

    def _body(
        self,
    ) -> tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], tuple[str, ...]
    ]:
        lever = self.centre_of_gravity - self.axle_positions  # ahead of the CG, positive
        attach = np.column_stack([np.ones(self.n_contacts), lever])
        return (
            np.array([self.body_mass, self.pitch_inertia]),
            attach,
            np.array([self.body_mass * GRAVITY, 0.0]),
            ("body bounce", "body pitch"),
        )

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(body_mass={self.body_mass}, "
            f"pitch_inertia={self.pitch_inertia}, centre_of_gravity={self.centre_of_gravity}, "
            f"axles={self.axles!r}, name={self.name!r}, track_width={self.track_width})"
        )


class HalfCar(RigidBodyVehicle):
    """Half car (4 DOF: bounce, pitch, front and rear axle hop) — the paper's Fig. 1b.

    Parameters
    ----------
    body_mass : float
        Sprung mass M [kg].
    pitch_inertia : float
        Pitch inertia J about the centre of gravity [kg m²].
    wheelbase : float
        Distance between the axles [m].
    centre_of_gravity : float
        Distance of the centre of gravity behind the front axle [m].
    front, rear : Axle
        The two axles; their ``position`` is set from ``wheelbase`` (0 and wheelbase).
    name : str
        Label used in reports.
    track_width : float
        Distance between the two wheel lines [m]; 0 keeps one load line.

    Notes
    -----
    With ``J = M a b`` (a, b the distances from the CG to the front and rear axle) the body
    acts as two independent point masses M b/L and M a/L over the axles, and each axle behaves
    as a quarter car (tested in ``tests/validation``).
    """

    def __init__(
        self,
        body_mass: float,
        pitch_inertia: float,
        wheelbase: float,
        centre_of_gravity: float,
        front: Axle,
        rear: Axle,
        name: str = "half car",
        *,
        track_width: float = 0.0,
    ):
        wheelbase = _checks.positive("wheelbase", wheelbase, "m")
        axles = (at_position(front, 0.0), at_position(rear, wheelbase))
        super().__init__(
            body_mass, pitch_inertia, centre_of_gravity, axles, name, track_width=track_width
        )


class FullCar(VehicleModel):
    """A rigid body in bounce, pitch and roll on axles of two independently sprung wheels.

    Each axle of ``axles`` (its parameters those of the whole axle, as for the pitch-plane
    models) becomes two corners, left (y = +track_width/2) and right (-track_width/2), each
    with half the axle's unsprung mass, springs, dashpots and tyre stiffness, and its spring
    above its wheel (independent suspension). A beam axle, whose springs sit about 1.0-1.3 m
    apart on buses and trucks, rolls more softly than that: its roll stiffness is
    overestimated by (track / spring track)², and anti-roll bars can only add to it. The left and
    right wheels can follow different profiles (``axle_loads(..., right_profile=...)``): a
    speed cushion between the wheels, or under one of them. On one profile under both sides
    the roll is not excited and the model is the pitch-plane :class:`RigidBodyVehicle` of
    the same axles with its forces shared between the two wheels (tested).

    Degrees of freedom: body bounce, pitch (nose up), roll (left side up), then the hop of
    each corner, axle by axle, left first. A body point at ``a`` ahead of the centre of
    gravity and ``y`` left of the centre line moves by ``z_b + a θ + y φ``.

    Parameters
    ----------
    body_mass : float
        Sprung mass M [kg].
    pitch_inertia : float
        Pitch moment of inertia about the centre of gravity [kg m²].
    roll_inertia : float
        Roll moment of inertia about the longitudinal axis through the centre of gravity
        [kg m²].
    centre_of_gravity : float
        Distance of the centre of gravity behind the front axle [m] (on the centre line).
    axles : sequence of Axle
        The whole axles, front first (``position`` behind the front axle, the first 0).
    track_width : float
        Distance between the left and right wheels [m], > 0.
    anti_roll_stiffness : sequence of float, optional
        Roll stiffness of each axle's anti-roll bar [N m/rad] (default none), acting on
        the roll of the body relative to the axle, ``φ - (z_left - z_right) / track_width``.
    name : str
        Label used in reports.
    """

    #: A full car rolls: the lateral position of each wheel [m] (set in ``__init__``).
    contact_lateral: tuple[float, ...]

    def __init__(
        self,
        body_mass: float,
        pitch_inertia: float,
        roll_inertia: float,
        centre_of_gravity: float,
        axles: Iterable[Axle],
        track_width: float,
        *,
        anti_roll_stiffness: npt.ArrayLike | None = None,
        name: str = "full car",
    ):
        pitch_plane = RigidBodyVehicle(body_mass, pitch_inertia, centre_of_gravity, axles)
        self.body_mass = pitch_plane.body_mass
        self.pitch_inertia = pitch_plane.pitch_inertia
        self.centre_of_gravity = pitch_plane.centre_of_gravity
        self.roll_inertia = _checks.positive("roll_inertia", roll_inertia, "kg m2")
        self.track_width = _track(track_width)
        if self.track_width == 0.0:
            raise ValueError("a full car needs track_width > 0 m (its wheels' spacing)")
        self.whole_axles = pitch_plane.axles
        n = len(self.whole_axles)
        bars = np.zeros(n) if anti_roll_stiffness is None else anti_roll_stiffness
        bars = np.asarray(_checks.finite("anti_roll_stiffness", bars, "N m/rad"), dtype=float)
        if bars.shape != (n,) or np.any(bars < 0):
            raise ValueError(
                f"anti_roll_stiffness must be one value >= 0 N m/rad per axle ({n}), got "
                f"{bars.tolist()}"
            )
        self.anti_roll_stiffness = bars
        self.axles = tuple(
            Axle(
                a.position,
                0.5 * a.mass,
                0.5 * a.suspension_stiffness,
                0.5 * a.suspension_damping,
                0.5 * a.tyre_stiffness,
                a.tyre_loss_factor,
            )
            for a in self.whole_axles
            for _ in ("left", "right")
        )
        half = 0.5 * self.track_width
        self.contact_lateral = tuple(y for _ in self.whole_axles for y in (half, -half))
        self.name = name

    @property
    def contact_axle(self) -> npt.NDArray[np.intp]:
        return np.repeat(np.arange(len(self.whole_axles)), 2)

    @property
    def contact_names(self) -> tuple[str, ...]:
        return tuple(
            f"axle {j + 1} {side}"
            for j in range(len(self.whole_axles))
            for side in ("left", "right")
        )

    def _body(
        self,
    ) -> tuple[
        npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], tuple[str, ...]
    ]:
        lever = self.centre_of_gravity - self.axle_positions  # ahead of the CG, positive
        attach = np.column_stack([np.ones(self.n_contacts), lever, self.contact_lateral])
        return (
            np.array([self.body_mass, self.pitch_inertia, self.roll_inertia]),
            attach,
            np.array([self.body_mass * GRAVITY, 0.0, 0.0]),
            ("body bounce", "body pitch", "body roll"),
        )

    def _extra_stiffness(self, n_dof: int) -> npt.NDArray[np.float64] | None:
        if not np.any(self.anti_roll_stiffness):
            return None
        K = np.zeros((n_dof, n_dof))
        for j, k_bar in enumerate(self.anti_roll_stiffness):
            # twist of the bar: body roll minus the axle's roll (z_left - z_right) / b
            g = np.zeros(n_dof)
            g[2] = 1.0
            g[3 + 2 * j] = -1.0 / self.track_width
            g[4 + 2 * j] = 1.0 / self.track_width
            K += k_bar * np.outer(g, g)
        return K

    def __repr__(self) -> str:
        return (
            f"FullCar(body_mass={self.body_mass}, pitch_inertia={self.pitch_inertia}, "
            f"roll_inertia={self.roll_inertia}, centre_of_gravity={self.centre_of_gravity}, "
            f"axles={self.whole_axles!r}, track_width={self.track_width}, "
            f"anti_roll_stiffness={self.anti_roll_stiffness.tolist()}, name={self.name!r})"
        )


def with_roll(
    vehicle: VehicleModel,
    roll_inertia: float,
    anti_roll_stiffness: npt.ArrayLike | None = None,
) -> FullCar:
    """The full car of a pitch-plane rigid-body vehicle: the same body, axles and track
    width, plus the body's ``roll_inertia`` [kg m²] (and each axle's anti-roll bar
    [N m/rad]); name and stated assumptions are kept, the roll inertia added to them."""
    if not isinstance(vehicle, RigidBodyVehicle):
        raise TypeError(
            f"only a rigid-body vehicle (half car, multi-axle, presets) can roll, got "
            f"{type(vehicle).__name__}"
        )
    full = FullCar(
        vehicle.body_mass,
        vehicle.pitch_inertia,
        roll_inertia,
        vehicle.centre_of_gravity,
        vehicle.axles,
        vehicle.track_width,
        anti_roll_stiffness=anti_roll_stiffness,
        name=vehicle.name,
    )
    full.assumptions = (
        *vehicle.assumptions,
        f"Rolls: roll inertia {full.roll_inertia:g} kg m2, anti-roll bars "
        f"{', '.join(f'{k:g}' for k in full.anti_roll_stiffness)} N m/rad (given); springs "
        "above the wheels (independent suspension: a beam axle's roll is softer).",
    )
    return full


def at_position(axle: Axle, position: float) -> Axle:
    """A copy of ``axle`` at ``position`` behind the front axle [m]."""
    if not isinstance(axle, Axle):
        raise TypeError(f"expected an Axle, got {type(axle).__name__}")
    return Axle(
        position,
        axle.mass,
        axle.suspension_stiffness,
        axle.suspension_damping,
        axle.tyre_stiffness,
        axle.tyre_loss_factor,
    )
