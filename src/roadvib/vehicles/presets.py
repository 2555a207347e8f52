"""Preset vehicles: whole vehicles with their stated assumptions.

Every preset is the whole vehicle in the pitch plane -- each axle with both its wheels, its
springs and tyres together -- so its static axle loads sum to the vehicle's weight (tested),
and carries a ``track_width`` [m] that puts each axle's force on two wheel lines. The
numbers are typical values, not type tests; each preset lists them in ``vehicle.assumptions``
(shown by ``roadvib check`` and in the report), and :data:`PRESETS` names them for scenario
files (``vehicles[].model``).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from importlib import resources
from typing import Any

import numpy as np

from roadvib.vehicles.bodies import HalfCar, RigidBodyVehicle
from roadvib.vehicles.model import GRAVITY, Axle, VehicleModel

__all__ = [
    "PRESETS",
    "city_bus",
    "heavy_vehicle",
    "literature_half_car",
    "passenger_car",
    "three_axle_truck",
    "tuned_suspension",
]

#: Wheel-line spacing assumed for heavy vehicles [m]: the track of trucks and buses is
#: 1.9-2.1 m (front axles ~2.05 m; rear twin tyres ~1.8-1.85 m between the twin centres)
#: within the 2.55 m width limit of EU Directive 96/53/EC.
HEAVY_TRACK_WIDTH = 2.0
#: Wheel-line spacing assumed for passenger cars [m] (typical track 1.45-1.6 m).
CAR_TRACK_WIDTH = 1.5


def tuned_suspension(mass: float, frequency: float, damping_ratio: float) -> tuple[float, float]:
    """Spring [N/m] and dashpot [N s/m] giving a sprung ``mass`` [kg] the body-bounce
    ``frequency`` [Hz] and ``damping_ratio`` [-] (on a rigid tyre)."""
    stiffness = mass * (2 * np.pi * frequency) ** 2
    return stiffness, 2 * damping_ratio * math.sqrt(stiffness * mass)


def _load_table(name: str) -> dict[str, Any]:
    with resources.files("roadvib.data").joinpath(name).open("rb") as fh:
        return tomllib.load(fh)


def heavy_vehicle(
    centre_of_gravity: float = 4.0, track_width: float = HEAVY_TRACK_WIDTH
) -> HalfCar:
    """The paper's heavy vehicle: a 13.75 t two-axle truck (Table 2).

    Table 2 gives the pitch-plane model of the whole truck: 12 t body, axles of 600 kg and
    1150 kg. The paper gives no centre of gravity; the default, 4.0 m behind the front axle
    (wheelbase 6 m), makes the rear static load about twice the front one (89.7 kN vs
    45.1 kN), as the rear tyre stiffness, twice the front one, suggests (tyre stiffness
    scales with the number of tyres and so with the design load). Data:
    ``roadvib/data/paper_table2_heavy_vehicle.toml``.

    Parameters
    ----------
    centre_of_gravity : float
        Distance of the centre of gravity behind the front axle [m].
    track_width : float
        Distance between the two wheel lines [m] (assumed; the paper loads one line: use 0
        to reproduce it).

    Examples
    --------
    The static axle loads [kN], and a pass over a flat road: one load row per wheel (two
    axles on two wheel lines), each wheel half its axle's load:

    >>> import numpy as np
    >>> from roadvib import profiles
    >>> from roadvib.vehicles import heavy_vehicle
    >>> truck = heavy_vehicle()
    >>> np.round(truck.static_loads / 1e3, 1).tolist()
    [45.1, 89.7]
    >>> loads = truck.axle_loads(profiles.flat(20.0), speed=8.0, sampling_rate=200.0)
    >>> loads.wheel_lines.tolist(), np.round(loads.static_force / 1e3, 1).tolist()
    ([-1.0, 1.0], [22.6, 22.6, 44.9, 44.9])
    """
    table = _load_table("paper_table2_heavy_vehicle.toml")
    loss = table["tyre_loss_factor"]
    front = Axle(
        0.0,
        table["front_axle_mass"],
        table["front_suspension_stiffness"],
        table["front_suspension_damping"],
        table["front_tyre_stiffness"],
        loss,
    )
    rear = Axle(
        0.0,
        table["rear_axle_mass"],
        table["rear_suspension_stiffness"],
        table["rear_suspension_damping"],
        table["rear_tyre_stiffness"],
        loss,
    )
    vehicle = HalfCar(
        table["body_mass"],
        table["pitch_inertia"],
        table["wheelbase"],
        centre_of_gravity,
        front,
        rear,
        name="heavy vehicle (paper Table 2)",
        track_width=track_width,
    )
    vehicle.assumptions = (
        "Paper Table 2: the pitch-plane model of a whole two-axle truck, 13.75 t (12 t "
        "body, 0.6 t and 1.15 t axles), wheelbase 6 m, tyre loss factor 0.04.",
        f"Centre of gravity {centre_of_gravity:g} m behind the front axle (the paper gives "
        "none): the rear tyres are twice as stiff as the front ones, so the rear axle "
        "carries about twice the load.",
        f"Track width {track_width:g} m (assumed, typical of trucks; the paper loads one "
        "line, track width 0).",
    )
    return vehicle


def city_bus(track_width: float = HEAVY_TRACK_WIDTH) -> HalfCar:
    """A laden two-axle 12 m city bus, 18.5 t (stated assumptions, not a type test).

    Assumed: 18.5 t gross, 7.0 t on the front and 11.5 t on the rear axle (the EU limit
    for a driven axle); wheelbase 5.9 m; unsprung masses 700 kg (front) and 1300 kg (rear,
    driven, twin tyres); air suspension tuned to 1.2 Hz body bounce with 20 % damping;
    tyres 0.9 MN/m each (2 on the front, 4 on the rear axle); tyre loss factor 0.04 (as
    the paper's truck); pitch radius of gyration 2.5 m; centre of gravity from the axle
    loads.

    Parameters
    ----------
    track_width : float
        Distance between the two wheel lines [m].
    """
    body_front, body_rear = 7000.0 - 700.0, 11500.0 - 1300.0  # sprung share per axle [kg]
    body = body_front + body_rear
    wheelbase = 5.9
    kf, cf = tuned_suspension(body_front, 1.2, 0.20)
    kr, cr = tuned_suspension(body_rear, 1.2, 0.20)
    vehicle = HalfCar(
        body,
        body * 2.5**2,
        wheelbase,
        wheelbase * body_rear / body,
        Axle(0.0, 700.0, kf, cf, 2 * 0.9e6, 0.04),
        Axle(0.0, 1300.0, kr, cr, 4 * 0.9e6, 0.04),
        name="city bus (assumed values)",
        track_width=track_width,
    )
    vehicle.assumptions = (
        "A laden 12 m city bus, 18.5 t: 7.0 t front and 11.5 t rear axle (EU limit for a "
        "driven axle), wheelbase 5.9 m.",
        "Unsprung 700 kg (front) and 1300 kg (rear, twin tyres); tyres 0.9 MN/m each, 2 "
        "front and 4 rear, loss factor 0.04.",
        "Air suspension: 1.2 Hz body bounce, 20 % damping; pitch radius of gyration 2.5 m.",
        f"Track width {track_width:g} m (assumed, typical of buses).",
    )
    return vehicle


def passenger_car(track_width: float = CAR_TRACK_WIDTH) -> HalfCar:
    """A 1.3 t passenger car (stated assumptions, typical values).

    Assumed: 1300 kg, 58 % on the front axle; unsprung 70 kg (front) and 60 kg (rear) per
    axle; wheelbase 2.6 m; body bounce 1.3 Hz front and 1.5 Hz rear with 30 % damping; tyres
    200 kN/m each with loss factor 0.04; pitch radius of gyration 1.2 m.

    Parameters
    ----------
    track_width : float
        Distance between the two wheel lines [m].
    """
    wheelbase = 2.6
    front_share, rear_share = 0.58 * 1300.0 - 70.0, 0.42 * 1300.0 - 60.0
    body = front_share + rear_share
    kf, cf = tuned_suspension(front_share, 1.3, 0.30)
    kr, cr = tuned_suspension(rear_share, 1.5, 0.30)
    vehicle = HalfCar(
        body,
        body * 1.2**2,
        wheelbase,
        wheelbase * rear_share / body,
        Axle(0.0, 70.0, kf, cf, 2 * 200e3, 0.04),
        Axle(0.0, 60.0, kr, cr, 2 * 200e3, 0.04),
        name="passenger car (assumed values)",
        track_width=track_width,
    )
    vehicle.assumptions = (
        "A 1.3 t passenger car, 58 % on the front axle, wheelbase 2.6 m.",
        "Unsprung 70 kg (front) and 60 kg (rear) per axle; tyres 200 kN/m each, loss factor 0.04.",
        "Body bounce 1.3 Hz front, 1.5 Hz rear, 30 % damping; pitch radius of gyration 1.2 m.",
        f"Track width {track_width:g} m (assumed, typical of cars).",
    )
    return vehicle


def literature_half_car(track_width: float = CAR_TRACK_WIDTH) -> HalfCar:
    """The passenger half car of published examples (the project's reference notes,
    ``reference/hump_design.md``: "typical passenger-car parameters used in published
    examples", one side of the car).

    One side: body 900 kg, pitch inertia 1222 kg m², unsprung 75 kg front and rear, tyres
    200 kN/m, suspensions 27 kN/m and 2000 N s/m, centre of gravity 1.3 m behind the front
    axle, wheelbase 2.8 m; no tyre damping is given (loss factor 0). As a roadvib preset is
    the whole vehicle (each axle both wheels), every mass, inertia, stiffness and damping is
    doubled: 2.1 t. The motion and the contact force over the static load are those of the
    one-side model (scaling every mass and spring alike changes neither). Body bounce
    about 1.2 Hz front, 1.3 Hz rear with 28 % damping, wheel hop 8.7 Hz: softer and longer
    than :func:`passenger_car`.

    Parameters
    ----------
    track_width : float
        Distance between the two wheel lines [m].
    """
    vehicle = HalfCar(
        2 * 900.0,
        2 * 1222.0,
        2.8,
        1.3,
        Axle(0.0, 2 * 75.0, 2 * 27e3, 2 * 2000.0, 2 * 200e3, 0.0),
        Axle(0.0, 2 * 75.0, 2 * 27e3, 2 * 2000.0, 2 * 200e3, 0.0),
        name="half car of published examples",
        track_width=track_width,
    )
    vehicle.assumptions = (
        "Published half-car (one side): body 900 kg, pitch inertia 1222 kg m2, unsprung "
        "75 + 75 kg, tyres 200 kN/m, suspensions 27 kN/m and 2000 N s/m, centre of gravity "
        "1.3 m behind the front axle, wheelbase 2.8 m; doubled for the whole car (2.1 t).",
        "No tyre damping given: tyre loss factor 0.",
        f"Track width {track_width:g} m (assumed, typical of cars).",
    )
    return vehicle


def three_axle_truck(track_width: float = HEAVY_TRACK_WIDTH) -> RigidBodyVehicle:
    """A laden three-axle rigid truck, 26 t: a steered front axle and a rear tandem.

    Assumed: 26 t gross (the EU limit for a three-axle rigid vehicle with a driven tandem
    on air suspension), 7.5 t on the front axle and 9.25 t on each tandem axle; axles at
    0, 3.9 and 5.25 m (tandem spacing 1.35 m); unsprung 700 kg (front) and 1100 kg (each
    tandem axle, twin tyres); tyres 0.9 MN/m each (2 front, 4 per tandem axle), loss factor
    0.04; every axle's suspension tuned so that it and its tyres settle alike under the
    static load (by 0.11 m, the static deflection of a 1.5 Hz bounce), with 20 % damping:
    the body then settles without pitch and the axles carry the stated loads (a body on
    three axles is statically indeterminate); pitch radius of gyration 2.5 m.

    Parameters
    ----------
    track_width : float
        Distance between the two wheel lines [m].
    """
    positions = (0.0, 3.9, 5.25)
    axle_load = np.array([7500.0, 9250.0, 9250.0])  # [kg]
    unsprung = np.array([700.0, 1100.0, 1100.0])  # [kg]
    tyres = np.array([2, 4, 4]) * 0.9e6  # [N/m]
    sprung = axle_load - unsprung
    body = float(sprung.sum())
    # every support (suspension, then tyres under the axle's whole weight) settles by the
    # static deflection of a 1.5 Hz bounce, g / (2π 1.5 Hz)² = 0.11 m: the body then sinks
    # without pitching, and each axle carries its stated load
    settle = GRAVITY / (2 * np.pi * 1.5) ** 2
    axles = []
    for x, m_s, m_u, k_t in zip(positions, sprung, unsprung, tyres, strict=True):
        k_s = m_s * GRAVITY / (settle - (m_s + m_u) * GRAVITY / k_t)
        c_s = 2 * 0.20 * math.sqrt(k_s * m_s)
        axles.append(Axle(x, float(m_u), float(k_s), c_s, float(k_t), 0.04))
    vehicle = RigidBodyVehicle(
        body,
        body * 2.5**2,
        float(np.dot(sprung, positions) / body),
        axles,
        name="three-axle truck (assumed values)",
        track_width=track_width,
    )
    vehicle.assumptions = (
        "A laden three-axle rigid truck, 26 t (EU limit with a driven tandem on air "
        "suspension): 7.5 t front, 9.25 t on each tandem axle; axles at 0, 3.9 and 5.25 m.",
        "Unsprung 700 kg (front) and 1100 kg (each tandem axle); tyres 0.9 MN/m each, 2 "
        "front and 4 per tandem axle, loss factor 0.04.",
        "Suspensions tuned so every axle settles alike under its load (0.11 m, about a "
        "1.5 Hz body bounce), 20 % damping, so the axles carry the stated loads; pitch "
        "radius of gyration 2.5 m.",
        f"Track width {track_width:g} m (assumed, typical of trucks).",
    )
    return vehicle


#: The presets by scenario name (``vehicles[].model``).
PRESETS: dict[str, Callable[..., VehicleModel]] = {
    "heavy_vehicle": heavy_vehicle,
    "city_bus": city_bus,
    "passenger_car": passenger_car,
    "literature_half_car": literature_half_car,
    "three_axle_truck": three_axle_truck,
}
