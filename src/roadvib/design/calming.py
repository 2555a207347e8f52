"""Calming: how uncomfortable a speed hump is for a car's driver, and whether it calms.

A hump calms when a car crossing faster than the design speed V_d is uncomfortable and one
at or below V_d is not. The measure is the vertical acceleration at the driver's seat, the
seat rigid on the body of a pitch-plane vehicle (:mod:`roadvib.vehicles`):
a_seat = z_b'' + (c - s) θ'', z_b the bounce at the centre of gravity (up), θ the pitch
(nose up), c and s the centre of gravity's and the seat's distances behind the front axle
[m]. It is solved in the frequency domain from the vehicle's ``mass_matrix``,
``damping_matrix`` and ``stiffness_matrix``, tyres hysteretic k (1 + i n sgn ω) and the road
under axle j delayed by L_j / v, as :meth:`VehicleModel.load_transfer` does (e^{+iωt}).
Where the linear tyre would have to pull the road (a wheel leaving it) the crossing is
solved again in time with unilateral contact (each tyre's force max(0, static + dynamic),
tyre hysteresis as the equivalent viscous dashpot of the time method of
:meth:`VehicleModel.axle_loads`), and :attr:`CalmingCurve.airborne` says for how long.

The default criterion is calibrated on the Belgian sinusoidal hump (Royal Decree of
9 October 1998: 4.80 m long, 0.12 m high), whose rise of vertical acceleration is greatest
near 30 km/h, with an 85th-percentile speed of 30 km/h at a vertical acceleration close to
the 0.5 g discomfort limit (Belgian Road Research Centre). A candidate for V_d must (i) be
at least as uncomfortable from V_d + 10 km/h up as the reference at its design speed +
10 km/h, (ii) be no more uncomfortable at V_d and below than the reference at its design
speed, (iii) not get gentler with speed over [V_d - 10, V_d + 30] km/h (humps shorter than
about 2 m do: the wrong way round), (iv) keep the car's wheels on the road at V_d and
below. For the default car and seat the reference's levels are 3.29 m/s² (0.335 g) at
30 km/h and 4.15 m/s² (0.423 g) at 40 km/h, where its rear wheel leaves the road for
0.11 s: below the CRR's "close to 0.5 g", which the car model does not reach.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import fft

from roadvib import _checks
from roadvib.design.unilateral import unilateral_model
from roadvib.profiles import Profile, sinusoidal_hump
from roadvib.reception.weighting import apply_weighting
from roadvib.vehicles import VehicleModel, passenger_car
from roadvib.vehicles.model import CONTACT_TOLERANCE
from roadvib.vehicles.presets import literature_half_car

__all__ = [
    "CARS",
    "DEFAULT_CARS",
    "DEFAULT_DESIGN_SPEED",
    "DEFAULT_MIN_MARGIN",
    "DEFAULT_SAMPLING_RATE",
    "DEFAULT_SEAT_POSITION",
    "MEASURES",
    "UNITS",
    "CalmingCriterion",
    "CalmingCurve",
    "CalmingResult",
    "belgian_hump",
    "calming_curve",
    "seat_acceleration",
]

KMH = 1.0 / 3.6  # one km/h [m/s]
#: Design speed of the Belgian reference hump, 30 km/h [m/s].
DEFAULT_DESIGN_SPEED = 30.0 * KMH
#: Driver's seat behind the front axle of the default car [m]: a compact car's driver sits
#: about 45 % of a 2.6 m wheelbase behind the front axle (assumed; 0.12 m behind the
#: default car's centre of gravity, at 1.08 m).
DEFAULT_SEAT_POSITION = 1.2
#: The passenger cars a calming test may use, by preset name: (model, its driver's seat
#: behind the front axle [m]). The second car's seat is assumed as the first's: about 45 %
#: of the wheelbase (1.25 m of 2.8 m).
CARS = {
    "passenger_car": (passenger_car, DEFAULT_SEAT_POSITION),
    "literature_half_car": (literature_half_car, 1.25),
}
#: A design calms when it calms both cars (docs/design.md).
DEFAULT_CARS = ("passenger_car", "literature_half_car")
#: The margin a design file asks of each calming condition by default [-]: 5 % (with
#: contact kept the seat acceleration is proportional to the hump's height, so the design
#: may be built 5 % lower, or higher, and still calm; docs/design.md).
DEFAULT_MIN_MARGIN = 0.05
#: Sampling rate [Hz]: the sampled peak of a 15 Hz motion is low by <= 1 - cos(π 15/500).
DEFAULT_SAMPLING_RATE = 500.0
#: The measures of a calming curve and their units: peak |a_seat|, peak |Wk-weighted
#: a_seat|, VDV of the Wk-weighted a_seat.
UNITS = {"peak": "m/s²", "wk_peak": "m/s²", "vdv": "m/s^1.75"}
MEASURES = tuple(UNITS)
#: From V_d + UNCOMFORTABLE_OFFSET up a crossing must be uncomfortable [m/s] (10 km/h).
UNCOMFORTABLE_OFFSET = 10.0 * KMH
#: Speeds about V_d over which the measure must not fall [m/s] (-10, +30 km/h).
RISING_RANGE = (-10.0 * KMH, 30.0 * KMH)
#: Step of a criterion's speed grid [m/s] (2 km/h: 21 speeds), its least speed (5 km/h)
#: and the least design speed (10 km/h) [m/s].
SPEED_STEP, MIN_SPEED, MIN_DESIGN_SPEED = 2.0 * KMH, 5.0 * KMH, 10.0 * KMH
#: How far the seat may be ahead of the front axle or behind the last one [m] (a bus
#: driver sits ahead of the front axle, over an overhang of up to about 3 m).
MAX_SEAT_OVERHANG = 3.0
_SPEED_ATOL = 1e-9  # [m/s]: speeds this close are the same grid point


def belgian_hump(position: float = 0.0, *, dx: float = 0.01) -> Profile:
    """The Belgian sinusoidal hump (Royal Decree of 9 October 1998): 4.80 m long, 0.12 m
    high, starting at ``position`` [m], on a grid of step ``dx`` [m]."""
    return sinusoidal_hump(0.12, 4.80, position, dx=dx)


def _inputs(
    vehicle: object,
    profile: object,
    speed: npt.ArrayLike,
    seat_position: float | None,
    sampling_rate: float,
) -> tuple[VehicleModel, Profile, np.ndarray, np.ndarray, float]:
    """The checked arguments of :func:`_crossings`: vehicle, profile, speeds [m/s], seat
    row, sampling rate [Hz]."""
    if not isinstance(vehicle, VehicleModel):
        raise TypeError(f"vehicle must be a VehicleModel, got {type(vehicle).__name__}")
    if not isinstance(profile, Profile):
        raise TypeError(f"profile must be a Profile, got {type(profile).__name__}")
    v = np.atleast_1d(np.asarray(_checks.finite("speed", speed, "m/s"), dtype=float))
    if v.ndim != 1 or v.size == 0:
        raise ValueError(f"speed must be a scalar or a 1-D array [m/s], got shape {v.shape}")
    v = _checks.positive_array("speed", v, "m/s")
    rate = _checks.positive("sampling_rate", sampling_rate, "Hz")
    return vehicle, profile, v, _seat_row(vehicle, seat_position), rate


def _contact(contact: str) -> str:
    if contact not in ("unilateral", "bilateral"):
        raise ValueError(f"contact must be 'unilateral' or 'bilateral', got {contact!r}")
    return contact


def _seat_row(vehicle: VehicleModel, seat_position: float | None) -> np.ndarray:
    """Weights of the DOFs in the seat's vertical displacement [m/m, m/rad]."""
    names = vehicle.dof_names
    row = np.zeros(len(names))
    row[names.index("body bounce")] = 1.0
    if seat_position is None:
        return row
    front, rear = -MAX_SEAT_OVERHANG, float(vehicle.axle_positions.max()) + MAX_SEAT_OVERHANG
    seat = _checks.in_range("seat_position", seat_position, front, rear, "m")
    if "body pitch" in names:  # a quarter car only heaves
        # a vehicle that pitches (RigidBodyVehicle, FullCar) has a centre of gravity
        cg = vehicle.centre_of_gravity  # type: ignore[attr-defined]
        row[names.index("body pitch")] = float(cg) - seat
    return row


def _transfers(
    vehicle: VehicleModel, row: np.ndarray, frequency: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per unit road elevation under each contact point i, without the wheelbase delay:
    seat displacement (n_f, n_c) [m/m], hop displacements (n_f, n_c(j), n_c(i)) [m/m] and
    the complex tyre stiffnesses (n_f, n_c) [N/m]."""
    M, C, K = vehicle.mass_matrix, vehicle.damping_matrix, vehicle.stiffness_matrix
    n_dof, n_contacts = M.shape[0], vehicle.n_contacts
    hop = n_dof - n_contacts + np.arange(n_contacts)  # the hop DOFs come last
    kt = np.array([a.tyre_stiffness for a in vehicle.axles])
    loss = np.array([a.tyre_loss_factor for a in vehicle.axles])
    omega = 2 * np.pi * frequency
    tyre = kt[None, :] * (1.0 + 1j * loss[None, :] * np.sign(omega)[:, None])
    D = (K - omega[:, None, None] ** 2 * M + 1j * omega[:, None, None] * C).astype(complex)
    D[:, hop, hop] += tyre - kt[None, :]
    rhs = np.zeros((frequency.size, n_dof, n_contacts), dtype=complex)
    rhs[:, hop, np.arange(n_contacts)] = tyre
    q = np.linalg.solve(D, rhs)
    return np.einsum("d,fdc->fc", row, q), q[:, hop, :], tyre


#: The crossings' frequency-domain factors that do not depend on the road (the vehicle's
#: transfer functions and the wheelbase delays on one FFT grid), by content: a design's
#: candidates share a few FFT lengths, so each is solved once (:func:`_road_free_factors`).
_FACTORS: OrderedDict[str, tuple[np.ndarray, np.ndarray]] = OrderedDict()
#: How many sets of factors are kept (each 16 B × speeds × (1 + contacts) × frequencies).
FACTORS_KEPT = 16


def _road_free_factors(
    vehicle: VehicleModel, row: np.ndarray, speeds: np.ndarray, n_total: int, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """What multiplies the front axle's road spectrum Z(ω) [m s] in a crossing, on the rfft
    grid of ``n_total`` samples of ``dt`` [s]: the seat acceleration's factor
    -ω² Σ_c S_c(ω) e^{-iω a_c / v} (n_speeds, n_f) [1/s²] and each tyre's dynamic force's
    k_j(ω) (e^{-iω a_j / v} - Σ_i H_ji(ω) e^{-iω a_i / v}) (n_speeds, n_contacts, n_f)
    [N/m], S and H the seat and hop transfers (:func:`_transfers`), a_c the contact points
    behind the front axle [m], v the speed [m/s]. Computed once per vehicle (its matrices
    and tyres), seat, speeds and grid, then kept (:data:`_FACTORS`; the same numbers each
    time): a crossing is then one product per output."""
    positions = vehicle.axle_positions
    digest = hashlib.sha256(f"{n_total} {dt!r}".encode())
    tyres = [(a.tyre_stiffness, a.tyre_loss_factor) for a in vehicle.axles]
    for arr in (
        vehicle.mass_matrix,
        vehicle.damping_matrix,
        vehicle.stiffness_matrix,
        np.asarray(tyres, dtype=float),
        row,
        speeds,
        positions,
    ):
        digest.update(np.ascontiguousarray(arr, dtype=float).tobytes())
    key = digest.hexdigest()
    if key in _FACTORS:
        _FACTORS.move_to_end(key)
        return _FACTORS[key]
    frequency = fft.rfftfreq(n_total, dt)
    omega = 2 * np.pi * frequency
    seat, hop, tyre = _transfers(vehicle, row, frequency)
    # the road under contact point c, per unit front-axle road: its delay (n_s, n_c, n_f)
    delay = np.exp(-1j * omega * positions[None, :, None] / speeds[:, None, None])
    accel = -(omega**2) * np.einsum("fc,scf->sf", seat, delay)
    force = tyre.T * (delay - np.einsum("fji,sif->sjf", hop, delay))
    _FACTORS[key] = (accel, force)
    while len(_FACTORS) > FACTORS_KEPT:
        _FACTORS.popitem(last=False)
    return _FACTORS[key]


def _crossings(
    vehicle: VehicleModel,
    profile: Profile,
    speeds: np.ndarray,
    row: np.ndarray,
    sampling_rate: float,
    contact: str = "unilateral",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Time [s], seat acceleration (n_speeds, n_time) [m/s²] on a common time grid, the
    least contact force / static load of each crossing by the linear model [-] and the time
    a tyre is off the road [s] (0 for ``contact='bilateral'``, which warns instead)."""
    dt = 1.0 / sampling_rate
    settle = vehicle.settling_time()  # the same flat lead-in and run-out time at every speed
    positions = vehicle.axle_positions
    wheelbase = float(positions.max())
    slowest = float(speeds.min())
    # t = 0: the front axle a settling time before the profile; the record ends when the
    # last axle is a settling time past the profile's end at the slowest speed
    n_out = math.floor((2 * settle + (profile.length + wheelbase) / slowest) / dt + 1e-9) + 1
    # FFT period: [lead] [record] [cosine return to z0 over a settling time] [flat z0]; the
    # lead makes the last axle meet a settling time of flat road after the wrap-around
    n_lead = math.ceil((settle + wheelbase / slowest) / dt)
    n_ramp = math.ceil(settle / dt)
    n_total = fft.next_fast_len(n_lead + n_out + n_ramp + 1, real=True)
    t = dt * (np.arange(n_total) - n_lead)
    z0, z1 = float(profile.z[0]), float(profile.z[-1])
    z = profile.elevation(profile.start + speeds[:, None] * (t[None, :] - settle))
    s = np.clip((t - dt * (n_out - 1)) / (n_ramp * dt), 0.0, 1.0)
    z = np.where(s > 0, z1 + (z0 - z1) * np.sin(0.5 * np.pi * s) ** 2, z)
    accel_factor, force_factor = _road_free_factors(vehicle, row, speeds, n_total, dt)
    # the front axle's road spectrum (n_speeds, n_f); the others' are its delays (factors)
    road = fft.rfft(z - z0, axis=-1)
    accel = accel_factor * road
    force = force_factor * road[:, None, :]
    if n_total % 2 == 0:  # the Nyquist bin of a real signal is real
        accel[..., -1], force[..., -1] = accel[..., -1].real, force[..., -1].real
    window = slice(n_lead, n_lead + n_out)
    a = fft.irfft(accel, n=n_total, axis=-1)[:, window]
    static = vehicle.static_loads[None, :, None]
    dynamic = fft.irfft(force, n=n_total, axis=-1)[..., window]
    least = np.min((static + dynamic) / static, axis=(1, 2))
    pulling = least < -CONTACT_TOLERANCE
    airborne = np.zeros(speeds.size)
    time = dt * np.arange(n_out)
    if np.any(pulling) and contact == "unilateral":
        # the linear model is invalid there: the same crossings with tyres that can leave
        # the road (the time a tyre is off is the lift-off reported on the curve)
        v = speeds[pulling]
        under = profile.start + v[:, None, None] * (time[None, None, :] - settle)
        under = under - positions[None, :, None]
        inside = (under >= profile.start) & (under <= profile.end)
        slope = np.where(inside, np.interp(under, profile.x, profile.slope()), 0.0)
        a[pulling], airborne[pulling] = unilateral_model(vehicle, dt).run(
            profile.elevation(under) - z0, v[:, None, None] * slope, row
        )
    elif np.any(pulling):
        _checks.warn_user(
            f"{vehicle.name} over the profile at "
            f"{', '.join(f'{v / KMH:.3g}' for v in speeds[pulling])} km/h: "
            f"a tyre would pull the road (least contact force {least.min():.2g} x the "
            "static load); the linear model is invalid there (the wheel leaves the road): "
            "use contact='unilateral'",
            _checks.AccuracyWarning,
        )
    return time, a, least, airborne


def seat_acceleration(
    vehicle: VehicleModel,
    profile: Profile,
    speed: npt.ArrayLike,
    *,
    seat_position: float | None,
    sampling_rate: float = DEFAULT_SAMPLING_RATE,
    contact: str = "unilateral",
) -> tuple[np.ndarray, np.ndarray]:
    """Vertical acceleration at the driver's seat for crossings of ``profile``.

    Parameters
    ----------
    vehicle : VehicleModel
        A :class:`~roadvib.vehicles.HalfCar` (any ``RigidBodyVehicle``) or a
        ``QuarterCar`` (heave only); a ``FullCar`` on one profile does not roll, its seat is
        on the centre line.
    profile : Profile
        Road elevation [m]; beyond its ends the road continues flat at the end values.
    speed : float or array_like, shape (n_speeds,)
        Constant vehicle speed(s) [m/s], > 0.
    seat_position : float or None
        Distance of the driver's seat behind the front axle [m] (negative: ahead of it), at
        most 3 m beyond either end axle; it moves by z_b + (c - s) θ, c the centre of
        gravity's distance behind the front axle, θ the pitch (nose up), so a seat ahead of
        the centre of gravity rises with the nose. None: at the centre of gravity (heave).
        A quarter car has no pitch: any seat gets its heave.
    sampling_rate : float
        Sampling rate of the result [Hz] (the road under the front axle is sampled every
        speed / sampling_rate metres).
    contact : {'unilateral', 'bilateral'}
        'unilateral' (default): a crossing in which the linear tyre would pull the road is
        solved again with tyres that leave it (the force max(0, static + dynamic); tyre
        hysteresis then the equivalent viscous dashpot of
        :meth:`VehicleModel.axle_loads`' time method). 'bilateral': the linear model
        throughout, with a warning where it is invalid.

    Returns
    -------
    time : ndarray, shape (n_time,)
        Time [s]; t = 0 with the front axle speed × ``vehicle.settling_time()`` before the
        profile's start; it ends with the last axle that far past its end at the slowest
        speed: at rest before, settled after (free vibration down to 1e-6).
    a_seat : ndarray, shape (n_time,) or (n_speeds, n_time)
        Vertical seat acceleration [m/s²], up positive; one row per speed for an array.
    """
    inputs = _inputs(vehicle, profile, speed, seat_position, sampling_rate)
    time, a, _, _ = _crossings(*inputs, _contact(contact))
    return time, (a[0] if np.ndim(speed) == 0 else a)


@dataclass(frozen=True, eq=False)
class CalmingCurve:
    """How uncomfortable the crossings of one hump are, speed by speed.

    Attributes
    ----------
    speeds : ndarray, shape (n_speeds,)
        Vehicle speeds [m/s], increasing.
    peak : ndarray
        Peak |seat acceleration| of each crossing [m/s²].
    wk_peak : ndarray
        Peak |ISO 2631-1 Wk-weighted seat acceleration| [m/s²].
    vdv : ndarray
        Vibration dose value of the Wk-weighted seat acceleration [m/s^1.75].
    seat_position : float or None
        The seat's distance behind the front axle [m] (None: the centre of gravity).
    vehicle : str
        The vehicle's name.
    contact : ndarray
        Least tyre contact force of each crossing over its static load by the linear
        model [-]; below 0 a wheel leaves the road (the linear tyre would pull it), and the
        crossing was solved with unilateral contact (or warned, with 'bilateral').
    airborne : ndarray
        Time during which a tyre is off the road in each crossing [s] (unilateral contact;
        0 where the wheels keep the road, or for 'bilateral').
    """

    speeds: np.ndarray
    peak: np.ndarray
    wk_peak: np.ndarray
    vdv: np.ndarray
    seat_position: float | None
    vehicle: str
    contact: np.ndarray
    airborne: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.airborne is None:
            object.__setattr__(self, "airborne", np.zeros_like(np.asarray(self.speeds, float)))

    def lift_off_speed(self) -> float | None:
        """The least speed of the curve at which a wheel leaves the road [m/s], or None."""
        off = np.flatnonzero(np.asarray(self.contact) < -CONTACT_TOLERANCE)
        return float(self.speeds[off[0]]) if off.size else None

    def measure(self, name: str) -> np.ndarray:
        """The curve of one measure: 'peak', 'wk_peak' [m/s²] or 'vdv' [m/s^1.75]."""
        if name not in MEASURES:
            raise ValueError(f"measure must be one of {MEASURES}, got {name!r}")
        values: np.ndarray = getattr(self, name)
        return values


def calming_curve(
    vehicle: VehicleModel,
    profile: Profile,
    speeds: npt.ArrayLike,
    *,
    seat_position: float | None,
    sampling_rate: float = DEFAULT_SAMPLING_RATE,
    contact: str = "unilateral",
) -> CalmingCurve:
    """Peak, Wk-weighted peak and VDV of the seat acceleration over a range of speeds.

    Parameters
    ----------
    vehicle, profile, seat_position, sampling_rate, contact
        As for :func:`seat_acceleration` (seat [m], sampling rate [Hz]; by default a
        wheel may leave the road).
    speeds : array_like, shape (n_speeds,)
        Vehicle speeds [m/s], > 0 and strictly increasing.

    Returns
    -------
    CalmingCurve
        Wk (ISO 2631-1, vertical whole-body, :func:`roadvib.reception.weighting.apply_weighting`)
        weights each whole crossing; the VDV integrates that weighted signal.
    """
    inputs = _inputs(vehicle, profile, speeds, seat_position, sampling_rate)
    v, rate = inputs[2], inputs[4]
    if np.ndim(speeds) == 0 or np.any(np.diff(v) <= 0):
        raise ValueError(f"speeds must be a strictly increasing 1-D array [m/s], got {speeds!r}")
    _, a, least, airborne = _crossings(*inputs, _contact(contact))
    weighted = apply_weighting(a, rate, weighting="Wk")
    return CalmingCurve(
        speeds=v,
        peak=np.max(np.abs(a), axis=-1),
        wk_peak=np.max(np.abs(weighted), axis=-1),
        vdv=_vdv(weighted, rate),
        seat_position=None if seat_position is None else float(seat_position),
        vehicle=vehicle.name,
        contact=least,
        airborne=airborne,
    )


def _vdv(weighted: np.ndarray, rate: float) -> np.ndarray:
    """:func:`roadvib.reception.weighting.vdv` of weighted records (..., n_time) sampled at
    ``rate`` [Hz]: (Σ a⁴ / rate)^(1/4) [m/s^1.75], a⁴ as (a²)² (a float power is 2 × the
    time; the same to 1 ulp a term)."""
    square = weighted * weighted
    dose: np.ndarray = (np.sum(square * square, axis=-1) / rate) ** 0.25
    return dose


@dataclass(frozen=True)
class CalmingResult:
    """The calming conditions of one candidate, as relative margins (positive: satisfied).

    Attributes
    ----------
    fast_margin : float
        (i) min over speeds >= V_d + 10 km/h of a / uncomfortable_min - 1 [-].
    slow_margin : float
        (ii) min over speeds <= V_d of 1 - a / comfortable_max [-].
    rising_margin : float
        (iii) least slope da/dv over [V_d - 10, V_d + 30] km/h times 10 km/h, over
        comfortable_max [-]: the smallest rise per 10 km/h as a share of the comfort level.
    margin : float
        The smallest of the three [-].
    feasible : bool
        Whether each of the three is >= ``min_margin`` and ``contact_margin`` >= 0.
    comfortable_max, uncomfortable_min, measure : float, float, str
        The thresholds used, in the measure's unit (:data:`UNITS`), and the measure.
    contact_margin : float
        (iv) least tyre contact force over the static load at V_d and below, by the
        linear model [-]: >= 0, a car at the design speed keeps its wheels on the road.
    min_margin : float
        The margin each of (i)-(iii) must reach [-].
    deficit : float
        How far from feasible: the sum of max(0, min_margin - margin) over (i)-(iii) and
        max(0, -contact_margin) [-] (0 when feasible).
    lift_off_speed : float or None
        The least speed of the curve at which a wheel leaves the road [m/s] (None: none).
    """

    fast_margin: float
    slow_margin: float
    rising_margin: float
    margin: float
    feasible: bool
    comfortable_max: float
    uncomfortable_min: float
    measure: str
    contact_margin: float = 1.0
    min_margin: float = 0.0
    deficit: float = 0.0
    lift_off_speed: float | None = None


def _span(design_speed: float) -> tuple[float, float]:
    """The speeds [m/s] over which the measure must rise: V_d - 10 (>= 5) to V_d + 30 km/h."""
    return max(design_speed + RISING_RANGE[0], MIN_SPEED), design_speed + RISING_RANGE[1]


def _at(curve: CalmingCurve, values: np.ndarray, speeds: Any, what: str) -> list[float]:
    """The curve's values at ``speeds`` [m/s]: its grid point there, else linear between."""
    v, out = curve.speeds, []
    for speed in speeds:
        if speed < v[0] - _SPEED_ATOL or speed > v[-1] + _SPEED_ATOL:
            raise ValueError(
                f"{what} must cover {speed:.4g} m/s ({speed / KMH:.3g} km/h), "
                f"got speeds [{v[0]:.4g}, {v[-1]:.4g}] m/s"
            )
        hit = np.flatnonzero(np.abs(v - speed) <= _SPEED_ATOL)
        out.append(float(values[hit[0]]) if hit.size else float(np.interp(speed, v, values)))
    return out


@dataclass(frozen=True)
class CalmingCriterion:
    """When a hump calms: comfortable at and below V_d, uncomfortable from V_d + 10 km/h.

    Parameters
    ----------
    design_speed : float
        The candidate's design speed V_d [m/s] (default 30 km/h).
    reference : Profile or None
        The hump whose documented effect sets the comfort levels (default the Belgian
        4.80 m x 0.12 m sinusoid, :func:`belgian_hump`).
    reference_speed : float
        The reference's design speed [m/s] (default 30 km/h): ``comfortable_max`` is its
        measure there, ``uncomfortable_min`` its measure 10 km/h faster.
    measure : {'peak', 'wk_peak', 'vdv'}
        The measure compared (default 'peak': the TRL trials speak of peak vertical
        acceleration; the Belgian CRR of about 0.5 g at 30 km/h, where the default car
        and seat give 3.29 m/s² = 0.335 g, and 4.15 m/s² = 0.423 g at 40 km/h, its rear
        wheel off the road for 0.11 s).
    comfortable_max, uncomfortable_min : float or None
        Explicit thresholds, in the measure's unit [m/s² or m/s^1.75], given together
        (uncomfortable_min > comfortable_max > 0); they replace the reference's levels.
    min_margin : float
        The relative margin [-] each condition must reach, in [0, 0.5] (default 0: the
        reference meets its own criterion, with (i) and (ii) at 0). A design file asks for
        5 % (``calming.min_margin``): see ``docs/design.md``.
    """

    design_speed: float = DEFAULT_DESIGN_SPEED
    reference: Profile | None = field(default_factory=belgian_hump)
    reference_speed: float = DEFAULT_DESIGN_SPEED
    measure: str = "peak"
    comfortable_max: float | None = None
    uncomfortable_min: float | None = None
    min_margin: float = 0.0

    def __post_init__(self) -> None:
        _checks.in_range("min_margin", self.min_margin, 0.0, 0.5, "-")
        for name in ("design_speed", "reference_speed"):
            if not _checks.positive(name, getattr(self, name), "m/s") >= MIN_DESIGN_SPEED:
                raise ValueError(
                    f"{name} must be >= {MIN_DESIGN_SPEED:.4g} m/s (10 km/h), "
                    f"got {getattr(self, name)!r}"
                )
        if self.measure not in MEASURES:
            raise ValueError(f"measure must be one of {MEASURES}, got {self.measure!r}")
        given = (self.comfortable_max is not None, self.uncomfortable_min is not None)
        if any(given) and not all(given):
            raise ValueError("comfortable_max and uncomfortable_min must be given together")
        if all(given):
            unit = UNITS[self.measure]
            low = _checks.positive("comfortable_max", self.comfortable_max, unit)
            high = _checks.positive("uncomfortable_min", self.uncomfortable_min, unit)
            if high <= low:
                raise ValueError(
                    f"uncomfortable_min must be > comfortable_max = {low:g} {unit}, got {high!r}"
                )
        elif not isinstance(self.reference, Profile):
            raise ValueError(
                "a reference Profile or explicit thresholds (comfortable_max, "
                f"uncomfortable_min) are needed, got reference={self.reference!r}"
            )

    def speeds(self, step: float = SPEED_STEP, *, for_reference: bool = False) -> np.ndarray:
        """The speed grid the criterion needs [m/s]: V_d - 10 km/h (at least 5 km/h) to
        V_d + 30 km/h every ``step`` [m/s] from V_d, with V_d, V_d + 10 km/h and both ends
        on it; about the reference's design speed with ``for_reference``."""
        step = _checks.positive("step", step, "m/s")
        centre = self.reference_speed if for_reference else self.design_speed
        low, high = _span(centre)
        k = np.arange(math.floor((low - centre) / step - 1e-9), 1 + (high - centre) / step)
        grid = centre + step * k
        grid = np.concatenate([grid[(grid > low) & (grid < high)], [low, high]])
        grid = np.sort(np.concatenate([grid, [centre + UNCOMFORTABLE_OFFSET]]))
        kept: np.ndarray = grid[np.concatenate([[True], np.diff(grid) > 1e-6 * step])]
        return kept

    def reference_curve(
        self,
        vehicle: VehicleModel | None = None,
        *,
        seat_position: float | None = DEFAULT_SEAT_POSITION,
        sampling_rate: float = DEFAULT_SAMPLING_RATE,
    ) -> CalmingCurve:
        """The reference hump's curve over :meth:`speeds` (``for_reference``), for the
        ``vehicle`` (default :func:`roadvib.vehicles.passenger_car`) and seat [m]."""
        if self.comfortable_max is not None:
            raise ValueError("this criterion has explicit thresholds: it uses no reference")
        # without thresholds the reference is a Profile (__post_init__)
        return calming_curve(
            passenger_car() if vehicle is None else vehicle,
            self.reference,  # type: ignore[arg-type]
            self.speeds(for_reference=True),
            seat_position=seat_position,
            sampling_rate=sampling_rate,
        )

    def thresholds(self, reference_curve: CalmingCurve | None = None) -> tuple[float, float]:
        """(comfortable_max, uncomfortable_min) in the measure's unit (:data:`UNITS`)."""
        if self.comfortable_max is not None:
            # (__post_init__: the two are given together)
            return float(self.comfortable_max), float(self.uncomfortable_min)  # type: ignore[arg-type]
        if not isinstance(reference_curve, CalmingCurve):
            raise TypeError(
                "reference_curve must be the reference hump's CalmingCurve "
                f"(CalmingCriterion.reference_curve), got {type(reference_curve).__name__}"
            )
        speeds = (self.reference_speed, self.reference_speed + UNCOMFORTABLE_OFFSET)
        comfortable, uncomfortable = _at(
            reference_curve, reference_curve.measure(self.measure), speeds, "reference_curve"
        )
        return comfortable, uncomfortable

    def evaluate(
        self, curve: CalmingCurve, reference_curve: CalmingCurve | None = None
    ) -> CalmingResult:
        """The three calming conditions of a candidate's ``curve``.

        Parameters
        ----------
        curve : CalmingCurve
            The candidate's curve; its speeds must span [V_d - 10, V_d + 30] km/h (or from
            5 km/h) [m/s], as :meth:`speeds` does.
        reference_curve : CalmingCurve, optional
            The reference hump's curve for the same vehicle and seat, covering the
            reference's design speed and 10 km/h more (:meth:`reference_curve`); not used
            with explicit thresholds.
        """
        if not isinstance(curve, CalmingCurve):
            raise TypeError(f"curve must be a CalmingCurve, got {type(curve).__name__}")
        if self.comfortable_max is None and isinstance(reference_curve, CalmingCurve):
            same = (curve.vehicle, curve.seat_position)
            other = (reference_curve.vehicle, reference_curve.seat_position)
            if same != other:
                raise ValueError(
                    "curve and reference_curve must be for the same vehicle and seat "
                    f"position [m], got {same} and {other}"
                )
        comfortable, uncomfortable = self.thresholds(reference_curve)
        values, v = curve.measure(self.measure), curve.speeds
        low, high = _span(self.design_speed)
        _at(curve, values, (low, high), "curve")  # it covers the speeds needed
        fast = v >= self.design_speed + UNCOMFORTABLE_OFFSET - _SPEED_ATOL
        slow = v <= self.design_speed + _SPEED_ATOL
        span = (v >= low - _SPEED_ATOL) & (v <= high + _SPEED_ATOL)
        fast_margin = float(np.min(values[fast & span])) / uncomfortable - 1.0
        slow_margin = 1.0 - float(np.max(values[slow & span])) / comfortable
        slope = np.diff(values[span]) / np.diff(v[span])
        rising_margin = float(np.min(slope)) * UNCOMFORTABLE_OFFSET / comfortable
        margin = min(fast_margin, slow_margin, rising_margin)
        contact_margin = float(np.min(np.asarray(curve.contact)[slow & span]))
        deficit = sum(
            max(0.0, self.min_margin - m) for m in (fast_margin, slow_margin, rising_margin)
        )
        deficit += max(0.0, -contact_margin)
        return CalmingResult(
            fast_margin=fast_margin,
            slow_margin=slow_margin,
            rising_margin=rising_margin,
            margin=margin,
            feasible=deficit == 0.0,
            comfortable_max=comfortable,
            uncomfortable_min=uncomfortable,
            measure=self.measure,
            contact_margin=contact_margin,
            min_margin=float(self.min_margin),
            deficit=float(deficit),
            lift_off_speed=curve.lift_off_speed(),
        )
