"""From the free field to the foundation: the coupling loss, and the averaging of a wide one.

**Coupling loss.** Measured foundation motion is smaller than the free field beside the
building by a loss that depends on the building type (soil-structure interaction, the
building's mass and embedment, and the averaging of the wave field under the footings).
roadvib takes it from the FTA manual's adjustments by building type (FTA 2006, Table 10-1,
"Coupling to building foundation"; ``data/buildings/fta_building_response.toml``): one
level in dB for all frequencies. These are measured foundation/free-field ratios, so they
already hold the kinematic averaging of the buildings they were measured on.

**Averaging of a wide foundation.** A foundation stiff compared with the soil moves as the
average of the free field under it. Over a rigid strip of width B crossed by a Rayleigh
wave at normal incidence the average is

    A(f) = e^{-ikB/2} sinc(kB/2),    k = 2πf / c_R,    sinc(x) = sin(x) / x,

(:func:`rigid_strip_average`), with exact zeros where B is a whole number of wavelengths.
Real foundations show no such nulls: the field under a building arrives from many
directions and a footing is not rigid. roadvib therefore does not apply A(f). It takes the
rigid strip's power average over incidence azimuths θ uniform in [0, π/2) (the component
of the wavenumber across the strip is k cos θ),

    |A_ri|² = (2/π) ∫_0^{π/2} sinc²(kB cos θ / 2) dθ = (2/x) (∫_0^x J0(u) du - J1(x)),  x = kB,

(:func:`random_incidence_average`; the second form from sinc²(y) = 2∫_0^1 (1-t) cos(2yt) dt
and (2/π)∫_0^{π/2} cos(z cos θ) dθ = J0(z)), which has no zeros and falls as 1/sqrt(kB/2).
The foundation's level is the FTA loss or, where larger, this averaging loss (one or the
other, never both: the measured loss holds the averaging of ordinary footings), and never
more than :data:`LARGEST_MEASURED_LOSS_DB`, the largest loss of the manual's table, unless
the building's own coupling loss is larger. A strip footing of 0.6 m is narrow against a
Rayleigh wavelength in the band where floors respond (on c_R = 100 m/s its averaging loss
is 0.2 dB at 30 Hz and 2.4 dB at 100 Hz, below every coupling loss but rock's); a raft of
10 m is not. The phase is
the delay to the foundation's centre, e^{-ikB/2}, the phase of a rigid average.

A foundation whose rigid average would have a null in 5-30 Hz (c_R / B <= 30 Hz) is
warned about (:func:`averaging_null_warning`): there the result rests on the FTA loss and
the cap, not on a model of that foundation.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy import special

from roadvib import _checks

__all__ = [
    "FOUNDATION_KINDS",
    "LARGEST_MEASURED_LOSS_DB",
    "NULL_WARNING_BAND_HZ",
    "Foundation",
    "averaging_null_warning",
    "building_response_table",
    "coupling_row",
    "random_incidence_average",
    "rigid_strip_average",
]

#: strip: footings under the walls (averaging over the footing width); raft: one slab under
#: the whole building (averaging over its depth); piles: the pile caps' width, with the
#: FTA rows for buildings on piles.
FOUNDATION_KINDS = ("strip", "raft", "piles")

#: The band where floors respond and a null of the rigid average is warned about [Hz].
NULL_WARNING_BAND_HZ = (5.0, 30.0)


def building_response_table() -> dict[str, Any]:
    """The shipped ground-to-building adjustments (coupling loss, floor-to-floor loss)."""
    resource = resources.files("roadvib") / "data" / "buildings" / "fta_building_response.toml"
    return tomllib.loads(resource.read_text(encoding="utf-8"))


#: The largest coupling loss of the FTA table [dB] (large masonry on spread footings,
#: -13 dB): the averaging of a wide foundation takes its level no lower than this.
LARGEST_MEASURED_LOSS_DB = float(min(building_response_table()["coupling_loss_db"].values()))


def rigid_strip_average(
    frequency: npt.ArrayLike, width: float, rayleigh_speed: float
) -> npt.NDArray[np.complex128]:
    """Vertical translation of a rigid strip per unit free-field Rayleigh wave at its
    front edge, at normal incidence (module docstring) [-], complex, the convention
    e^{+i2πft}. Its zeros are why :class:`Foundation` does not apply it.

    Parameters
    ----------
    frequency : array_like
        [Hz].
    width : float
        B, the strip's width in the direction the wave travels [m], >= 0.
    rayleigh_speed : float
        c_R of the soil under the building [m/s].
    """
    width = _checks.non_negative("width", width, "m")
    speed = _checks.positive("rayleigh_speed", rayleigh_speed, "m/s")
    half = np.pi * np.asarray(frequency, dtype=float) * width / speed  # kB/2
    returned: npt.NDArray[np.complex128] = np.exp(-1j * half) * np.sinc(half / np.pi)
    return returned


def random_incidence_average(
    frequency: npt.ArrayLike, width: float, rayleigh_speed: float
) -> npt.NDArray[np.float64]:
    """RMS over incidence azimuths of a rigid strip's average, |A_ri| (module docstring) [-],
    real, in (0, 1], 1 at f = 0; no zeros.

    Parameters
    ----------
    frequency : array_like
        [Hz], >= 0.
    width : float
        B, the strip's width across the road [m], >= 0.
    rayleigh_speed : float
        c_R of the soil under the building [m/s].
    """
    width = _checks.non_negative("width", width, "m")
    speed = _checks.positive("rayleigh_speed", rayleigh_speed, "m/s")
    x = 2.0 * np.pi * np.abs(np.asarray(frequency, dtype=float)) * width / speed  # kB
    safe = np.where(x > 0.0, x, 1.0)
    integral_j0, _ = special.itj0y0(safe)
    power = 2.0 / safe * (integral_j0 - special.j1(safe))
    # below x = 1e-4 the series 1 - x²/24 is exact to round-off and avoids 0/0
    returned: npt.NDArray[np.float64] = np.sqrt(np.where(x < 1e-4, 1.0 - x**2 / 24.0, power))
    return returned


def averaging_null_warning(width: float, rayleigh_speed: float, kind: str = "strip") -> None:
    """Warn when a rigid average over ``width`` [m] on ``rayleigh_speed`` [m/s] would have a
    null in :data:`NULL_WARNING_BAND_HZ`: its nulls are at multiples of c_R / B, so one
    falls in 5-30 Hz exactly when c_R / B <= 30 Hz."""
    if width <= 0.0:
        return
    first_null = rayleigh_speed / width
    low, high = NULL_WARNING_BAND_HZ
    if first_null <= high:
        _checks.warn_user(
            f"{kind} foundation {width:g} m wide on soil with c_R = {rayleigh_speed:g} m/s: a "
            f"rigid average over it has nulls at multiples of {first_null:.3g} Hz, within "
            f"{low:g}-{high:g} Hz where floors respond. Measured foundations show no such "
            "nulls, so roadvib does not apply it: the foundation takes the FTA coupling loss "
            f"or, where larger, the average over incidence angles, at most "
            f"{-LARGEST_MEASURED_LOSS_DB:g} dB below the free field. Give coupling_loss_db "
            "[dB] from a measurement where the result matters.",
            _checks.AssumptionWarning,
        )


def coupling_row(construction: str, storeys: int, foundation: str) -> str:
    """The FTA (2006) Table 10-1 coupling row a building takes (an assumption of roadvib,
    stated in each preset; the rows are the manual's own labels,
    ``building_response_table()["coupling_labels"]``).

    - timber: "Wood Frame Houses";
    - on piles: "Large Masonry on Piles";
    - masonry of 2-4 storeys, and reinforced-concrete frames of 3-4: "2-4 Story Masonry";
    - masonry of 1 storey and frames of 1-2: "1-2 Story Commercial" (the manual has no row
      for a one-storey masonry house nor for frames; this is the row of the smaller loss);
    - 5 storeys and more: "Large Masonry on Spread Footings".

    "Foundation in Rock" (0 dB) is never chosen: name it (``coupling``) for a building on
    rock.
    """
    if construction == "timber":
        return "wood_frame_houses"
    if foundation == "piles":
        return "large_masonry_on_piles"
    if storeys > 4:
        return "large_masonry_on_spread_footings"
    if construction == "masonry" and storeys >= 2:
        return "two_to_four_storey_masonry"
    if construction == "rc_frame" and storeys >= 3:
        return "two_to_four_storey_masonry"
    return "one_to_two_storey_commercial"


@dataclass(frozen=True)
class Foundation:
    """How the foundation receives the free field.

    Parameters
    ----------
    kind : {"strip", "raft", "piles"}
    width : float
        Averaging width across the road [m]: the footing's (strip, piles) or the
        building's depth (raft). Warns when a rigid average over it would have a null in
        5-30 Hz (:func:`averaging_null_warning`).
    rayleigh_speed : float
        c_R of the soil under it [m/s].
    coupling_loss_db : float
        Level of the foundation re the free field [dB], <= 0.
    coupling_source : str
        Where the loss came from (the table row, or "user").
    """

    kind: str
    width: float
    rayleigh_speed: float
    coupling_loss_db: float
    coupling_source: str = "user"

    def __post_init__(self) -> None:
        if self.kind not in FOUNDATION_KINDS:
            raise ValueError(f"kind must be one of {FOUNDATION_KINDS}, got {self.kind!r}")
        _checks.in_range("width", self.width, 0.0, 500.0, "m")
        _checks.positive("rayleigh_speed", self.rayleigh_speed, "m/s")
        _checks.in_range("coupling_loss_db", self.coupling_loss_db, -60.0, 0.0, "dB")
        averaging_null_warning(self.width, self.rayleigh_speed, self.kind)

    @property
    def largest_loss_db(self) -> float:
        """The lowest level the foundation takes re the free field [dB]: the table's largest
        loss, or the building's own coupling loss where that is larger."""
        return min(LARGEST_MEASURED_LOSS_DB, self.coupling_loss_db)

    def level(self, frequency: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """|transfer| [-]: the coupling gain or, where smaller, the random-incidence
        average, no smaller than the gain of :attr:`largest_loss_db`."""
        gain = 10.0 ** (self.coupling_loss_db / 20.0)
        floor = 10.0 ** (self.largest_loss_db / 20.0)
        averaging = random_incidence_average(frequency, self.width, self.rayleigh_speed)
        returned: npt.NDArray[np.float64] = np.maximum(floor, np.minimum(gain, averaging))
        return returned

    def transfer(self, frequency: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Foundation motion per unit free-field motion at the façade [-], complex: its
        :meth:`level` delayed to the foundation's centre, e^{-ikB/2}."""
        f = np.asarray(frequency, dtype=float)
        half = np.pi * f * self.width / self.rayleigh_speed  # kB/2
        returned: npt.NDArray[np.complex128] = self.level(f) * np.exp(-1j * half)
        return returned
