"""Floors as modal oscillators driven by their supports, and the loss from floor to floor.

A floor spans between walls (or beams) that move with the building's vertical motion at
its level, u_s(t). Its first bending mode φ(x), natural frequency f_n and damping ratio ζ
carry the relative motion q(t) of the floor: q̈ + 2ζω_n q̇ + ω_n² q = -Γ ü_s with the
mode's participation factor Γ = ∫ m φ dx / ∫ m φ² dx. The absolute vertical motion at
mid-span, u = u_s + φ(mid) q, is then u_s times

    H(f) = 1 + Γ φ(mid) r² / (1 - r² + 2iζ r),     r = f / f_n.

For Γ φ(mid) = 1 (a mass on a spring and dashpot) it is the base-excitation
transmissibility (1 + 2iζr) / (1 - r² + 2iζr), whose peak at r = 1 is
sqrt(1 + (2ζ)²) / (2ζ). A uniform simply supported span has φ = sin(πx/L), φ(mid) = 1 and
Γ = 4/π. The higher modes (a simply supported span's next symmetric mode is at 9 f_n) are
left quasi-static: they follow the supports, so H holds for f well below 9 f_n.

Up the building the motion of the supports falls from floor to floor: the FTA manual's
-2 dB per floor for the first five floors above grade and -1 dB per floor from the fifth
to the tenth (``data/buildings/fta_building_response.toml``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from roadvib import _checks

__all__ = [
    "SIMPLY_SUPPORTED_PARTICIPATION",
    "Floor",
    "floor_to_floor_factor",
    "floor_transfer",
    "natural_frequency_of_span",
]

#: Γ φ(mid) of the first mode of a uniform simply supported span: 4/π [-].
SIMPLY_SUPPORTED_PARTICIPATION = 4.0 / math.pi


def floor_transfer(
    frequency: npt.ArrayLike, natural_frequency: float, damping: float, participation: float
) -> npt.NDArray[np.complex128]:
    """Vertical motion at mid-span per unit motion of the supports (module docstring).

    Parameters
    ----------
    frequency : array_like
        [Hz], >= 0.
    natural_frequency : float
        First natural frequency f_n of the floor [Hz].
    damping : float
        Its damping ratio ζ [-], in (0, 1).
    participation : float
        Γ φ(mid) of the first mode [-] (1: a single oscillator; 4/π: simply supported).

    Returns
    -------
    ndarray, complex
        H(f) [-], the convention e^{+i2πft}.
    """
    r = np.asarray(frequency, dtype=float) / natural_frequency
    returned: npt.NDArray[np.complex128] = 1.0 + participation * r**2 / (
        1.0 - r**2 + 2j * damping * r
    )
    return returned


def natural_frequency_of_span(span: float, bending_stiffness: float, mass_per_area: float) -> float:
    """First natural frequency of a uniform simply supported one-way span [Hz]:
    f_1 = (π / (2 L²)) sqrt(EI / m).

    Parameters
    ----------
    span : float
        L [m].
    bending_stiffness : float
        EI per metre width [N m²/m].
    mass_per_area : float
        m, the floor's mass with its finishes and furniture [kg/m²].
    """
    span = _checks.positive("span", span, "m")
    stiffness = _checks.positive("bending_stiffness", bending_stiffness, "N m²/m")
    mass = _checks.positive("mass_per_area", mass_per_area, "kg/m²")
    return math.pi / (2.0 * span**2) * math.sqrt(stiffness / mass)


@dataclass(frozen=True)
class Floor:
    """One floor's first mode.

    Parameters
    ----------
    natural_frequency : float
        f_n [Hz], in (0, 200].
    damping : float
        ζ [-], in (0, 0.5].
    participation : float
        Γ φ(mid) [-], default 4/π (uniform simply supported span), in (0, 2].
    span : float, optional
        [m], for the record (the frequency already holds it).
    """

    natural_frequency: float
    damping: float
    participation: float = SIMPLY_SUPPORTED_PARTICIPATION
    span: float | None = None

    def __post_init__(self) -> None:
        _checks.in_range(
            "natural_frequency", self.natural_frequency, 0.0, 200.0, "Hz", low_inclusive=False
        )
        _checks.in_range("damping", self.damping, 0.0, 0.5, low_inclusive=False)
        _checks.in_range("participation", self.participation, 0.0, 2.0, low_inclusive=False)
        if self.span is not None:
            _checks.positive("span", self.span, "m")

    def transfer(self, frequency: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """H(f) at mid-span per unit support motion [-] (:func:`floor_transfer`)."""
        return floor_transfer(frequency, self.natural_frequency, self.damping, self.participation)

    @property
    def decay_time(self) -> float:
        """1 / (ζ ω_n): the time in which its free ringing falls by e [s]."""
        return 1.0 / (self.damping * 2.0 * math.pi * self.natural_frequency)


def floor_to_floor_factor(level: int, first_five_db: float, beyond_db: float) -> float:
    """Amplitude of the supports of ``level`` (0 ground, 1 first floor, ...) per unit
    foundation motion [-]: ``first_five_db`` per floor up to the fifth, ``beyond_db`` per
    floor above it [dB each, negative a loss]."""
    if level < 0:
        raise ValueError(f"level must be >= 0, got {level!r}")
    loss_db = first_five_db * min(level, 5) + beyond_db * max(level - 5, 0)
    returned: float = 10.0 ** (loss_db / 20.0)
    return returned
