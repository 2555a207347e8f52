"""A building beside the road: its foundation, its floors, and the motion at each.

The building is a linear filter of the free field at its façade: the foundation receives
the free field through :class:`~roadvib.reception.building.foundation.Foundation` (the
coupling loss, or the averaging of a wide foundation where it is larger), the supports of
the floor at level j move with the foundation less the floor-to-floor loss, and each
floor's mid-span moves with its supports through its first mode
(:class:`~roadvib.reception.building.floors.Floor`). So every location's vertical motion is
the free field times one transfer function, applied in the frequency domain
(:func:`apply_transfer`), and every reception number of the free field exists at the
foundation and on each floor.

Presets (``data/buildings/presets.toml``) state their assumptions; a scenario's
``receivers[].building`` overrides any of their values (:func:`building_from_spec`).
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import fft as sp_fft

from roadvib import _checks
from roadvib.motion import GroundMotion
from roadvib.reception.building.floors import (
    Floor,
    floor_to_floor_factor,
    natural_frequency_of_span,
)
from roadvib.reception.building.foundation import Foundation, building_response_table, coupling_row

__all__ = [
    "CONSTRUCTIONS",
    "GROUND_FLOORS",
    "MAX_STOREYS",
    "PRESETS",
    "Building",
    "Location",
    "apply_transfer",
    "building_from_spec",
]

CONSTRUCTIONS = ("masonry", "rc_frame", "timber")
#: on_grade: the ground floor rests on the soil and moves with the foundation;
#: suspended: it spans between the foundation walls (a crawl space) like any floor.
GROUND_FLOORS = ("on_grade", "suspended")
#: The most storeys the floor-to-floor loss of the FTA table covers.
MAX_STOREYS = 10


def _presets() -> dict[str, Any]:
    resource = resources.files("roadvib") / "data" / "buildings" / "presets.toml"
    return tomllib.loads(resource.read_text(encoding="utf-8"))


#: The building presets by name (``receivers[].building.preset``).
PRESETS = _presets()


@dataclass(frozen=True)
class Location:
    """Where in the building a motion is given.

    ``kind`` is "foundation" or "floor"; ``level`` the floor's level (0 ground floor,
    1 first floor, ...; -1 for the foundation); ``name`` as results show it.
    """

    name: str
    kind: str
    level: int


@dataclass(frozen=True)
class Building:
    """A building: the foundation, one floor type at every level, the loss between them.

    Parameters
    ----------
    foundation : Foundation
    floor : Floor
        The suspended floors' first mode (every level alike).
    storeys : int
        Number of storeys, 1 to 10: a floor at levels 0 to storeys - 1.
    ground_floor : {"on_grade", "suspended"}
    floor_to_floor_db : (float, float)
        Loss per floor for the first five floors and above [dB, negative].
    preset, description : str
    assumptions : tuple of str
        What the numbers assume (shown with the results).
    """

    foundation: Foundation
    floor: Floor
    storeys: int
    ground_floor: str = "on_grade"
    floor_to_floor_db: tuple[float, float] = (-2.0, -1.0)
    preset: str = ""
    description: str = ""
    assumptions: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if isinstance(self.storeys, bool) or not isinstance(self.storeys, int):
            raise ValueError(f"storeys must be an integer, got {self.storeys!r}")
        if not 1 <= self.storeys <= MAX_STOREYS:
            raise ValueError(f"storeys must be 1 to {MAX_STOREYS}, got {self.storeys!r}")
        if self.ground_floor not in GROUND_FLOORS:
            raise ValueError(f"ground_floor must be one of {GROUND_FLOORS}")

    @property
    def locations(self) -> tuple[Location, ...]:
        """The foundation, then the floors from the ground up."""
        floors = []
        for level in range(self.storeys):
            name = f"floor {level}"
            if level == 0:
                name += " (ground, on grade)" if self.ground_floor == "on_grade" else " (ground)"
            floors.append(Location(name, "floor", level))
        return (Location("foundation", "foundation", -1), *floors)

    def support_factor(self, level: int) -> float:
        """Motion of the supports of ``level`` per unit foundation motion [-]."""
        return floor_to_floor_factor(level, *self.floor_to_floor_db)

    def transfers(self, frequency: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Motion at each of :attr:`locations` per unit free field at the façade [-],
        complex, shape (n_locations, n_frequency)."""
        f = np.asarray(frequency, dtype=float)
        foundation = self.foundation.transfer(f)
        rows = [foundation]
        for loc in self.locations[1:]:
            on_grade = loc.level == 0 and self.ground_floor == "on_grade"
            mid_span = 1.0 if on_grade else self.floor.transfer(f)  # a slab on grade: none
            rows.append(foundation * self.support_factor(loc.level) * mid_span)
        return np.array(rows)

    @property
    def settling_time(self) -> float:
        """Time the floors' free ringing takes to fall to e⁻¹⁰ [s]: the zero padding that
        keeps a filtered record from wrapping round."""
        return 10.0 * self.floor.decay_time

    def motion(self, free_field: GroundMotion, k: int = 0) -> GroundMotion:
        """The vertical motion at every location for the free field of receiver ``k``
        (the façade), named ``"<receiver> · <location>"``, all at the receiver's position."""
        rate = free_field.sampling_rate
        out = {
            q: apply_transfer(getattr(free_field, q)[k], rate, self.transfers, self.settling_time)
            for q in ("displacement", "velocity", "acceleration")
        }
        n_loc = len(self.locations)
        receiver = free_field.names[k]
        return GroundMotion(
            free_field.time,
            np.repeat(free_field.receivers[k : k + 1], n_loc, axis=0),
            out["displacement"],
            out["velocity"],
            out["acceleration"],
            dict(free_field.metadata),
            tuple(f"{receiver} · {loc.name}" for loc in self.locations),
            (*free_field.processing, {"step": "building", "receiver": receiver}),
        )


def apply_transfer(
    record: npt.ArrayLike,
    sampling_rate: float,
    transfer: Callable[[npt.NDArray[Any]], npt.ArrayLike],
    settling_time: float = 0.0,
) -> npt.NDArray[Any]:
    """A record filtered by a transfer function, on the record's own time grid.

    Parameters
    ----------
    record : ndarray, shape (..., n_time), real or complex
    sampling_rate : float
        [Hz].
    transfer : callable
        f [Hz] (array, >= 0) -> H(f), shape (n_f,) or (n_out, n_f), of a real filter (so
        H(-f) is the conjugate of H(f)).
    settling_time : float
        Zero padding after the record [s], so the filter's ringing does not wrap round.

    Returns
    -------
    ndarray, shape (..., n_time) or (..., n_out, n_time)
        Real for a real record.
    """
    record = np.asarray(record)
    rate = _checks.positive("sampling_rate", sampling_rate, "Hz")
    n = record.shape[-1]
    n_fft = sp_fft.next_fast_len(n + int(np.ceil(settling_time * rate)))
    if np.iscomplexobj(record):
        f = np.fft.fftfreq(n_fft, 1.0 / rate)
        h = np.asarray(transfer(np.abs(f)))
        h = np.where(f < 0, np.conj(h), h)
        spectrum = sp_fft.fft(record, n_fft, axis=-1)
        if h.ndim == 2:
            spectrum = spectrum[..., None, :]
        filtered: npt.NDArray[Any] = sp_fft.ifft(spectrum * h, axis=-1)[..., :n]
        return filtered
    f = np.fft.rfftfreq(n_fft, 1.0 / rate)
    h = np.asarray(transfer(f))
    spectrum = sp_fft.rfft(record, n_fft, axis=-1)
    if h.ndim == 2:
        spectrum = spectrum[..., None, :]
    returned: npt.NDArray[Any] = sp_fft.irfft(spectrum * h, n_fft, axis=-1)[..., :n]
    return returned


def _floor_of(spec: Mapping[str, Any], preset_floor: Mapping[str, Any]) -> Floor:
    given = spec.get("floor") or {}
    by_properties = "bending_stiffness" in given or "mass_per_area" in given
    if by_properties:
        missing = [k for k in ("span", "bending_stiffness", "mass_per_area") if k not in given]
        if missing or "natural_frequency" in given:
            raise ValueError(
                "floor: give natural_frequency, or span, bending_stiffness and "
                f"mass_per_area (missing {missing}), not both"
            )
        frequency = natural_frequency_of_span(
            given["span"], given["bending_stiffness"], given["mass_per_area"]
        )
    elif "span" in given and "natural_frequency" not in given:
        raise ValueError(
            "floor.span alone does not set the floor's frequency: give natural_frequency "
            "[Hz] (measured or estimated), or bending_stiffness [N m²/m] and mass_per_area "
            "[kg/m²] with it"
        )
    else:
        frequency = given.get("natural_frequency", preset_floor["natural_frequency"])
    kwargs: dict[str, Any] = {}
    if "participation" in given or "participation" in preset_floor:
        kwargs["participation"] = given.get("participation", preset_floor.get("participation"))
    return Floor(
        natural_frequency=frequency,
        damping=given.get("damping", preset_floor["damping"]),
        span=given.get("span", preset_floor.get("span")),
        **kwargs,
    )


def building_from_spec(spec: Mapping[str, Any], soil_rayleigh_speed: float) -> Building:
    """The building a scenario's ``receivers[].building`` describes: its ``preset``
    (default ``masonry_timber_floors``) with every key the user gives in its place.

    Parameters
    ----------
    spec : dict
        The resolved table (keys ``preset``, ``construction``, ``foundation``,
        ``footing_width`` [m], ``depth`` [m], ``storeys``, ``ground_floor``, ``floor``,
        ``coupling``, ``coupling_loss_db`` [dB], ``rayleigh_speed`` [m/s]).
    soil_rayleigh_speed : float
        c_R of the ground under the building when the spec gives none [m/s].
    """
    name = spec.get("preset") or "masonry_timber_floors"
    if name not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}")
    preset = PRESETS[name]

    def value(key: str) -> Any:
        return spec[key] if spec.get(key) is not None else preset.get(key)

    construction, kind, storeys = value("construction"), value("foundation"), value("storeys")
    table = building_response_table()
    if spec.get("coupling_loss_db") is not None:
        loss, source = float(spec["coupling_loss_db"]), "user"
    else:
        row = spec.get("coupling") or coupling_row(construction, storeys, kind)
        label = table["coupling_labels"][row]
        loss, source = (
            float(table["coupling_loss_db"][row]),
            f"FTA 2006 Table 10-1 row {row}: {label}",
        )
    width = value("depth") if kind == "raft" else value("footing_width")
    foundation = Foundation(
        kind=kind,
        width=width,
        rayleigh_speed=spec.get("rayleigh_speed") or soil_rayleigh_speed,
        coupling_loss_db=loss,
        coupling_source=source,
    )
    floors = table["floor_to_floor_db"]
    floor = _floor_of(spec, preset["floor"])
    # what the building resolves to, so that a value the scenario overrides shows as used
    assumptions = [
        *preset.get("assumptions", []),
        f"{storeys} storeys, ground floor {value('ground_floor').replace('_', ' ')}; "
        f"{kind} foundation {width:g} m across the road (its averaging counts only where it "
        f"exceeds the coupling loss, to at most {-foundation.largest_loss_db:g} dB)",
        f"coupling loss {loss:g} dB ({source})",
        f"floors f_n = {floor.natural_frequency:.4g} Hz, damping {floor.damping:g}, "
        f"participation {floor.participation:.4g}",
    ]
    # what the scenario gives in place of the preset (an empty table gives nothing)
    user = sorted(k for k, v in spec.items() if v not in (None, {}) and k != "preset")
    if user:
        assumptions.append(f"given in the scenario, in place of the preset's: {', '.join(user)}")
    return Building(
        foundation=foundation,
        floor=floor,
        storeys=storeys,
        ground_floor=value("ground_floor"),
        floor_to_floor_db=(
            float(floors["first_five_floors_per_floor"]),
            float(floors["five_to_ten_floors_per_floor"]),
        ),
        preset=name,
        description=str(preset.get("description", "")),
        assumptions=tuple(assumptions),
    )
