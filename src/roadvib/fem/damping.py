"""Damping of the FE models: Rayleigh fits of material damping and the damping zone.

Both FE models (:mod:`roadvib.fem.axisymmetric`, :mod:`roadvib.fem.box3d`) surround the
physical domain with the paper's §2.2 *damping zone*: same material, mass-proportional
damping α = α_max d² growing quadratically with the normalised depth d into it, thickness
L = ``zone_wavelengths`` longest shear wavelengths c_s / frequency_min of the deep layer and
α_max = 3 c_s ln(1/A) / L for a round-trip amplitude ratio A (``docs/fem.md``). Material
damping is Rayleigh damping: Kelvin--Voigt maps exactly to β = retardation time, a
hysteretic loss factor η is matched (ζ = η/2) at the two frequencies of ``damping_band``.

:func:`zone_parameters` validates, once for both models, the parameters that set the mesh
density, the zone, the band and the Courant factor (:class:`ZoneParameters`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roadvib import _checks
from roadvib.ground.material import Material

__all__ = [
    "ZoneParameters",
    "check_frequency_band",
    "design_band",
    "material_rayleigh",
    "rayleigh_coefficients",
    "zone_alpha_max",
    "zone_parameters",
]


def rayleigh_coefficients(loss_factor: float, f1: float, f2: float) -> tuple[float, float]:
    """Rayleigh (α, β) giving damping ratio η/2 at f1 and f2 [Hz].

    ζ(ω) = α/(2ω) + βω/2 equals η/2 at ω1 = 2πf1 and ω2 = 2πf2, and is a little lower
    between them (by the factor 2 sqrt(ω1ω2)/(ω1+ω2) at their geometric mean).

    Returns
    -------
    alpha : float
        Mass-proportional coefficient [1/s].
    beta : float
        Stiffness-proportional coefficient [s].
    """
    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
    return loss_factor * w1 * w2 / (w1 + w2), loss_factor / (w1 + w2)


def material_rayleigh(
    materials: Sequence[Material], band: tuple[float, float]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rayleigh α [1/s] and β [s] of each material (no zone): Kelvin--Voigt β = D,
    hysteretic η fitted at the two frequencies of ``band`` [Hz], undamped 0."""
    alpha = np.zeros(len(materials))
    beta = np.zeros(len(materials))
    for k, mat in enumerate(materials):
        if mat.damping_kind == "kelvin_voigt":
            beta[k] = mat.retardation_time
        elif mat.damping_kind == "hysteretic":
            alpha[k], beta[k] = rayleigh_coefficients(mat.loss_factor, *band)
    return alpha, beta


@overload
def zone_alpha_max(shear_velocity: float, attenuation: float, thickness: float) -> float: ...
@overload
def zone_alpha_max(
    shear_velocity: NDArray[np.float64], attenuation: float, thickness: float
) -> NDArray[np.float64]: ...
def zone_alpha_max(
    shear_velocity: float | NDArray[np.float64], attenuation: float, thickness: float
) -> float | NDArray[np.float64]:
    """α_max = 3 c_s ln(1/A) / L [1/s] of the damping zone, for shear velocities c_s [m/s]
    (a number or an array), round-trip amplitude ratio A [-] and zone thickness L [m]."""
    return 3.0 * shear_velocity * math.log(1.0 / attenuation) / thickness


def design_band(
    frequency_max: float, frequency_min: float | None, elements_per_wavelength: float
) -> float:
    """The FE models' lowest design frequency [Hz]: ``frequency_min`` (default frequency_max/4), in
    (0, frequency_max]; an :class:`~roadvib.AccuracyWarning` when ``elements_per_wavelength``
    < 6 (Q1 dispersion at f_max)."""
    if elements_per_wavelength < 6:
        _checks.warn_user(
            f"elements_per_wavelength={elements_per_wavelength:g} < 6: Q1 elements with "
            "lumped mass then carry dispersion errors of tens of percent at frequency_max",
            _checks.AccuracyWarning,
        )
    fmin = frequency_max / 4 if frequency_min is None else frequency_min
    return _checks.in_range("frequency_min", fmin, 0.0, frequency_max, "Hz", low_inclusive=False)


def check_frequency_band(
    frequency: ArrayLike, frequency_max: float, frequency_min: float
) -> NDArray[np.float64]:
    """|frequency| [Hz] checked against a FE model's band; shared by the FE ``green_zz``.

    Raises above ``frequency_max`` (the mesh and pulse limit); warns below ``frequency_min``, where
    the damping zone is thinner than the wavelength.
    """
    fa: NDArray[np.float64] = np.abs(frequency)
    if np.any(fa > frequency_max * (1 + 1e-12)):
        raise ValueError(
            f"frequency must be <= frequency_max = {frequency_max:g} Hz (mesh and pulse limit), "
            f"got {float(fa.max()):g} Hz; build the model with a higher frequency_max"
        )
    if np.any((fa > 0) & (fa < frequency_min)):
        _checks.warn_user(
            f"frequencies below frequency_min = {frequency_min:g} Hz: the damping zone is "
            "thinner than their wavelength and reflections may bias the result",
            _checks.AccuracyWarning,
        )
    return fa


@dataclass(frozen=True)
class ZoneParameters:
    """Validated mesh-density, damping-zone, band and step parameters of a FE model.

    Attributes
    ----------
    frequency_max, frequency_min : float
        Highest frequency resolved and lowest design frequency [Hz].
    elements_per_wavelength : float
        Elements per Rayleigh wavelength c_R / frequency_max [-].
    zone_wavelengths : float
        Zone thickness in shear wavelengths of the deep layer at ``frequency_min`` [-].
    zone_attenuation : float
        Target round-trip amplitude ratio A of the zone, in (0, 1] [-].
    damping_band : (float, float)
        Frequencies [Hz] at which hysteretic damping is matched.
    courant : float
        Fraction of the explicit stable step used, in (0, 1] [-].
    """

    frequency_max: float
    frequency_min: float
    elements_per_wavelength: float
    zone_wavelengths: float
    zone_attenuation: float
    damping_band: tuple[float, float]
    courant: float

    def zone_thickness(self, halfspace: Material) -> float:
        """Zone thickness L = zone_wavelengths c_s / frequency_min of the deep layer [m]."""
        return self.zone_wavelengths * halfspace.shear_wave_velocity / self.frequency_min


def zone_parameters(
    frequency_max: float,
    *,
    elements_per_wavelength: float,
    frequency_min: float | None,
    zone_wavelengths: float,
    zone_attenuation: float,
    damping_band: tuple[float, float] | None,
    courant: float,
    thin_zone_warning: bool = False,
) -> ZoneParameters:
    """Validate the parameters both FE models share (see their class docstrings).

    ``frequency_max`` [Hz] is the model's, already checked. ``damping_band`` defaults to
    (frequency_min, frequency_max). With ``thin_zone_warning``, ``zone_wavelengths`` < 1
    warns (the axisymmetric study measured the reflections of a thinner zone). Warnings
    point at the model constructor's caller.

    Raises
    ------
    ValueError
        The first invalid parameter, in the order of the signature.
    """
    n = _checks.positive("elements_per_wavelength", elements_per_wavelength, "-")
    fmin = design_band(frequency_max, frequency_min, n)
    wavelengths = _checks.positive("zone_wavelengths", zone_wavelengths, "-")
    if thin_zone_warning and wavelengths < 1:
        _checks.warn_user(
            f"zone_wavelengths={zone_wavelengths:g} < 1: the damping zone is thinner than "
            "the longest wavelength and reflects (measured misfit 23 % at 0.5, 4.6 % at 1)",
            _checks.AccuracyWarning,
        )
    attenuation = _checks.in_range(
        "zone_attenuation", zone_attenuation, 0.0, 1.0, "-", low_inclusive=False
    )
    band = (fmin, frequency_max) if damping_band is None else damping_band
    band = (
        _checks.positive("damping_band[0]", band[0], "Hz"),
        _checks.positive("damping_band[1]", band[1], "Hz"),
    )
    courant = _checks.in_range("courant", courant, 0.0, 1.0, "-", low_inclusive=False)
    return ZoneParameters(frequency_max, fmin, n, wavelengths, attenuation, band, courant)
