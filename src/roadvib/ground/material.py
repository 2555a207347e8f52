"""Linear viscoelastic materials and layers of pavement and soil.

Damping is one of two kinds, chosen when the material is made and never mixed silently:

- hysteretic loss factor η: complex moduli ``G (1 + iη sgn ω)``, frequency independent;
- Kelvin--Voigt retardation time D [s]: complex moduli ``G (1 + iωD)``, loss factor ``ωD``
  (the form of the paper's Eq. 1, whose exp(-Dω²r/2c_R) factor is Kelvin--Voigt).

Both use the time convention e^{+iωt}. The same factor multiplies the shear modulus and the
Lamé constant λ, so the Poisson ratio is real and both body waves are damped alike.

Argument order, the same for every constructor: the two elastic constants the name says
(E, ν for :class:`Material`; c_s, c_p for :meth:`Material.from_velocities`), then the
density, positional as in the textbooks' (E, ν, ρ); everything else by keyword.
:meth:`Material.from_any_two`, whose pair is chosen by keyword, takes the density by keyword
too.

A material outside what soils, pavements and rock have -- a Young's modulus typed in MPa, a
density in g/cm³ -- is legal but warns (:class:`roadvib.InputWarning`): :func:`implausible`
holds the bounds (:data:`SHEAR_WAVE_VELOCITY_RANGE`, :data:`SATURATED_POISSON_RATIO`,
:data:`DENSITY_RANGE`), and a scenario's checks call it too.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
from collections.abc import Iterator, Sequence
from dataclasses import KW_ONLY, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib import _checks

__all__ = [
    "DENSITY_RANGE",
    "ELASTIC_CONSTANTS",
    "SATURATED_POISSON_RATIO",
    "SHEAR_WAVE_VELOCITY_RANGE",
    "Layer",
    "Material",
    "implausible",
    "rayleigh_velocity_ratio",
]

#: The elastic constants a material may be given by (:meth:`Material.from_any_two`), with
#: their units: any two of them, with the density, fix an isotropic elastic material.
ELASTIC_CONSTANTS = {
    "shear_wave_velocity": "m/s",
    "compression_wave_velocity": "m/s",
    "poisson_ratio": "-",
    "youngs_modulus": "Pa",
}

#: Shear-wave velocities of soils, pavements and rock [m/s]: peat and very soft clay from
#: ~50 m/s, concrete and sound rock to ~4000 m/s. Outside, a unit is probably wrong.
SHEAR_WAVE_VELOCITY_RANGE = (50.0, 4000.0)
#: Above this Poisson ratio [-] a soil is nearly incompressible: only a water-saturated soil
#: under undrained (fast) loading is; unsaturated soils and pavements have 0.2-0.45.
SATURATED_POISSON_RATIO = 0.49
#: Densities of soils, pavements and rock [kg/m³]: ~1000 (peat, organic soil) to ~3000.
DENSITY_RANGE = (1000.0, 3000.0)

# Set while a constructor builds a material whose check it makes itself (with the
# constants it was given, for the messages).
_CHECKED_BY_CALLER: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "_CHECKED_BY_CALLER", default=False
)


def rayleigh_velocity_ratio(poisson_ratio: float) -> float:
    """Exact ratio c_R / c_s of an elastic half-space.

    Root in (0, 1) of the Rayleigh equation in X = (c_R/c_s)²,
    ``X³ - 8X² + (24 - 16κ²)X - 16(1 - κ²) = 0`` with ``κ² = (1 - 2ν) / (2(1 - ν))``.

    Parameters
    ----------
    poisson_ratio : float
        Poisson ratio ν [-], in (-1, 0.5].
    """
    nu = _checks.in_range(
        "poisson_ratio", poisson_ratio, -1.0, 0.5, "-", low_inclusive=False, high_inclusive=True
    )
    kappa2 = (1 - 2 * nu) / (2 * (1 - nu))
    roots = np.roots([1.0, -8.0, 24.0 - 16.0 * kappa2, -16.0 * (1.0 - kappa2)])
    real = roots[(np.abs(roots.imag) < 1e-10) & (roots.real > 0) & (roots.real < 1)].real
    if real.size != 1:  # pragma: no cover - the Rayleigh equation has exactly one such root
        raise RuntimeError(f"no unique Rayleigh root for poisson_ratio={nu}")
    # polish the root by Newton steps on the cubic (np.roots is accurate to ~1e-15 anyway)
    x = float(real[0])
    for _ in range(3):
        f = x**3 - 8 * x**2 + (24 - 16 * kappa2) * x - 16 * (1 - kappa2)
        df = 3 * x**2 - 16 * x + (24 - 16 * kappa2)
        x -= f / df
    return math.sqrt(x)


def implausible(
    material: Material, given: Sequence[str] = ("youngs_modulus", "poisson_ratio")
) -> list[tuple[str, str]]:
    """What a material has outside the soils, pavements and rock it stands for.

    Legal (the physics holds) but probably a wrong unit: a Young's modulus typed in MPa
    (``Material(117.45, 0.45, 1800)`` has c_s = 0.15 m/s), a density in g/cm³. One place
    for these bounds: :class:`Material` warns with them and a scenario's checks
    (:mod:`roadvib.scenario.checks`) report them under their key paths.

    Parameters
    ----------
    material : Material
        The material to look at.
    given : sequence of str
        The two :data:`ELASTIC_CONSTANTS` it was made from, for the messages (a Young's
        modulus given and a shear-wave velocity below the range: is it in MPa?).

    Returns
    -------
    list of (str, str)
        (key, message) for each finding, [] for a plausible material: key "density" for a
        density outside :data:`DENSITY_RANGE` [kg/m³] (the message gives the value); ""
        for what the elastic pair implies, a shear-wave velocity outside
        :data:`SHEAR_WAVE_VELOCITY_RANGE` [m/s] or a Poisson ratio above
        :data:`SATURATED_POISSON_RATIO` or below 0 [-] (the message names the quantity).
    """
    given = tuple(given)
    pair = " and ".join(given)
    found = []
    lo, hi = SHEAR_WAVE_VELOCITY_RANGE
    cs, nu, rho = material.shear_wave_velocity, material.poisson_ratio, material.density
    if not lo <= cs <= hi:
        hint = ""
        if "youngs_modulus" in given and cs < lo:
            e = material.youngs_modulus
            hint = f" — is youngs_modulus in MPa? ({e:g} MPa = {e * 1e6:.3g} Pa)"
        found.append(
            (
                "",
                f"shear-wave velocity {cs:.4g} m/s (from {pair}) is outside the {lo:g}-{hi:g} "
                f"m/s of soils, pavements and rock{hint}",
            )
        )
    if nu > SATURATED_POISSON_RATIO:
        found.append(
            (
                "",
                f"Poisson ratio {nu:.4g} (from {pair}) is above {SATURATED_POISSON_RATIO:g}: "
                "only a water-saturated soil under undrained loading is that incompressible; "
                "unsaturated soils have 0.25-0.45",
            )
        )
    elif nu < 0:
        found.append(
            (
                "",
                f"Poisson ratio {nu:.4g} (from {pair}) is negative (c_p / c_s < sqrt(2)): no "
                "natural soil or pavement material is",
            )
        )
    if not DENSITY_RANGE[0] <= rho <= DENSITY_RANGE[1]:
        hint = f" — did you mean g/cm3? ({rho:g} g/cm3 = {rho * 1e3:g} kg/m3)" if rho < 10 else ""
        found.append(
            (
                "density",
                f"{rho:g} kg/m3 is outside the {DENSITY_RANGE[0]:g}-{DENSITY_RANGE[1]:g} kg/m3 "
                f"of soils, pavements and rock{hint}",
            )
        )
    return found


def _warn_implausible(material: Material, given: Sequence[str]) -> None:
    """Warn (:class:`roadvib.InputWarning`) of each finding of :func:`implausible`."""
    label = f"material {material.name!r}" if material.name else "material"
    for key, message in implausible(material, given):
        _checks.warn_user(f"{label}: {key + ' ' if key else ''}{message}", _checks.InputWarning)


@contextlib.contextmanager
def _checked_by_caller() -> Iterator[None]:
    token = _CHECKED_BY_CALLER.set(True)
    try:
        yield
    finally:
        _CHECKED_BY_CALLER.reset(token)


@dataclass(frozen=True)
class Material:
    """Homogeneous, isotropic, linear viscoelastic material.

    Parameters
    ----------
    youngs_modulus : float
        Young's modulus E [Pa] (the real, elastic part).
    poisson_ratio : float
        Poisson ratio ν [-], in (-1, 0.5).
    density : float
        Mass density ρ [kg/m³].
    loss_factor : float
        Hysteretic loss factor η [-] (complex modulus E(1 + iη)); 0 for no hysteretic damping.
        This and the following by keyword only.
    retardation_time : float
        Kelvin--Voigt retardation time D [s] (complex modulus E(1 + iωD)); 0 for none.
        At most one of ``loss_factor`` and ``retardation_time`` may be non-zero.
    name : str
        Optional label used in reports.

    Warns
    -----
    InputWarning
        For a material outside what soils, pavements and rock have (:func:`implausible`):
        ``Material(117.45, 0.45, 1800)``, a Young's modulus typed in MPa, warns that its
        shear-wave velocity is 0.15 m/s.
    """

    youngs_modulus: float
    poisson_ratio: float
    density: float
    _: KW_ONLY
    loss_factor: float = 0.0
    retardation_time: float = 0.0
    name: str = ""

    def __post_init__(self) -> None:
        _checks.positive("youngs_modulus", self.youngs_modulus, "Pa")
        _checks.in_range(
            "poisson_ratio",
            self.poisson_ratio,
            -1.0,
            0.5,
            "-",
            low_inclusive=False,
            high_inclusive=False,
        )
        _checks.positive("density", self.density, "kg/m3")
        _checks.in_range("loss_factor", self.loss_factor, 0.0, 2.0, "-")
        _checks.non_negative("retardation_time", self.retardation_time, "s")
        if self.loss_factor > 0 and self.retardation_time > 0:
            raise ValueError(
                "give either loss_factor (hysteretic) or retardation_time (Kelvin-Voigt), "
                f"not both: got loss_factor={self.loss_factor}, "
                f"retardation_time={self.retardation_time} s"
            )
        for name in ("youngs_modulus", "poisson_ratio", "density", "loss_factor"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "retardation_time", float(self.retardation_time))
        if not _CHECKED_BY_CALLER.get():
            _warn_implausible(self, ("youngs_modulus", "poisson_ratio"))

    @classmethod
    def _checked(cls, given: Sequence[str], *args: float, **kwargs: Any) -> Material:
        """``cls(*args, **kwargs)``, warned of as made from the constants ``given``."""
        with _checked_by_caller():
            material = cls(*args, **kwargs)
        _warn_implausible(material, given)
        return material

    @classmethod
    def from_velocities(
        cls,
        shear_wave_velocity: float,
        compression_wave_velocity: float,
        density: float,
        *,
        loss_factor: float = 0.0,
        retardation_time: float = 0.0,
        name: str = "",
    ) -> Material:
        """Material from its wave velocities (warns as :class:`Material` does).

        Parameters
        ----------
        shear_wave_velocity : float
            c_s [m/s].
        compression_wave_velocity : float
            c_p [m/s]; must exceed c_s·sqrt(4/3), which is the limit ν -> -1
            (c_p > c_s·sqrt(2) gives ν > 0, as for every soil).
        density : float
            ρ [kg/m³].
        loss_factor, retardation_time, name
            As for :class:`Material` (keyword only).
        """
        cs = _checks.positive("shear_wave_velocity", shear_wave_velocity, "m/s")
        cp = _checks.positive("compression_wave_velocity", compression_wave_velocity, "m/s")
        rho = _checks.positive("density", density, "kg/m3")
        ratio2 = (cp / cs) ** 2
        if ratio2 <= 4.0 / 3.0:
            raise ValueError(
                "compression_wave_velocity must be > sqrt(4/3) * shear_wave_velocity "
                f"({math.sqrt(4 / 3) * cs:.6g} m/s) for a Poisson ratio > -1, got {cp} m/s"
            )
        nu = (ratio2 - 2.0) / (2.0 * (ratio2 - 1.0))
        shear = rho * cs**2
        return cls._checked(
            ("shear_wave_velocity", "compression_wave_velocity"),
            2.0 * shear * (1.0 + nu),
            nu,
            rho,
            loss_factor=loss_factor,
            retardation_time=retardation_time,
            name=name,
        )

    @classmethod
    def from_any_two(
        cls,
        *,
        density: float,
        shear_wave_velocity: float | None = None,
        compression_wave_velocity: float | None = None,
        poisson_ratio: float | None = None,
        youngs_modulus: float | None = None,
        loss_factor: float = 0.0,
        retardation_time: float = 0.0,
        name: str = "",
    ) -> Material:
        """Material from its density and any two of the :data:`ELASTIC_CONSTANTS`, all by
        keyword (warns as :class:`Material` does).

        Site investigations quote a soil as shear-wave velocity c_s with a Poisson ratio ν
        (the usual pair), as both wave velocities (seismic survey), or as Young's modulus E
        with ν (laboratory). With G = ρ c_s², M = ρ c_p² (P-wave modulus):

        - c_s, ν: E = 2G(1 + ν);
        - c_p, ν: G = M (1 - 2ν) / (2(1 - ν)), E = 2G(1 + ν);
        - c_s, c_p: :meth:`from_velocities`, ν = (r² - 2) / (2(r² - 1)), r = c_p/c_s;
        - E, c_s: ν = E / (2G) - 1, which needs E < 3G (ν < 0.5);
        - E, c_p: ν solves E/M = (1 + ν)(1 - 2ν)/(1 - ν), real only for E <= M; of its two
          roots the one with ν >= 0 is taken (the other, ν < 0, is no natural soil);
        - E, ν: as given.

        Parameters
        ----------
        density : float
            ρ [kg/m³] (by keyword, as every argument here: ``from_any_two(density=1800.0,
            shear_wave_velocity=150.0, poisson_ratio=0.4)``).
        shear_wave_velocity, compression_wave_velocity : float, optional
            c_s, c_p [m/s].
        poisson_ratio : float, optional
            ν [-], in (-1, 0.5).
        youngs_modulus : float, optional
            E [Pa].
        loss_factor, retardation_time, name
            As for :class:`Material`.

        Raises
        ------
        ValueError
            Unless exactly two constants are given (the message lists those given), or when
            the pair has no elastic material (the physical limit it breaks, e.g. c_p > c_s
            sqrt(4/3)).
        """
        constants = {
            "shear_wave_velocity": shear_wave_velocity,
            "compression_wave_velocity": compression_wave_velocity,
            "poisson_ratio": poisson_ratio,
            "youngs_modulus": youngs_modulus,
        }
        given: dict[str, float] = {k: v for k, v in constants.items() if v is not None}
        if len(given) != 2:
            options = ", ".join(f"{k} [{u}]" for k, u in ELASTIC_CONSTANTS.items())
            got = ", ".join(given) if given else "none"
            raise ValueError(
                f"give exactly two of {options} (with density); got {len(given)}: {got}"
            )
        rho = _checks.positive("density", density, "kg/m3")
        damping: dict[str, Any] = {
            "loss_factor": loss_factor,
            "retardation_time": retardation_time,
            "name": name,
        }
        pair = tuple(given)
        cs, cp = given.get("shear_wave_velocity"), given.get("compression_wave_velocity")
        nu, e = given.get("poisson_ratio"), given.get("youngs_modulus")
        if cs is not None and cp is not None:
            return cls.from_velocities(cs, cp, rho, **damping)
        if nu is not None:
            nu = _checks.in_range(
                "poisson_ratio", nu, -1.0, 0.5, "-", low_inclusive=False, high_inclusive=False
            )
            if e is not None:
                return cls._checked(pair, e, nu, rho, **damping)
            if cs is not None:
                shear = rho * _checks.positive("shear_wave_velocity", cs, "m/s") ** 2
            else:  # the second constant is c_p
                cp = given["compression_wave_velocity"]
                p_modulus = rho * _checks.positive("compression_wave_velocity", cp, "m/s") ** 2
                shear = p_modulus * (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))
            return cls._checked(pair, 2.0 * shear * (1.0 + nu), nu, rho, **damping)
        # no ν, not both velocities: E and one velocity
        e = _checks.positive("youngs_modulus", given["youngs_modulus"], "Pa")
        if cs is not None:
            shear = rho * _checks.positive("shear_wave_velocity", cs, "m/s") ** 2
            if not e < 3.0 * shear:
                raise ValueError(
                    f"youngs_modulus must be < 3 density shear_wave_velocity² = {3 * shear:.6g} "
                    f"Pa (Poisson ratio < 0.5) with shear_wave_velocity = {cs:g} m/s, got {e:g} "
                    f"Pa (ν = {e / (2 * shear) - 1:.4g})"
                )
            return cls._checked(pair, e, e / (2.0 * shear) - 1.0, rho, **damping)
        cp = given["compression_wave_velocity"]
        p_modulus = rho * _checks.positive("compression_wave_velocity", cp, "m/s") ** 2
        if not e <= p_modulus:
            raise ValueError(
                f"youngs_modulus must be <= density compression_wave_velocity² = "
                f"{p_modulus:.6g} Pa (the P-wave modulus bounds E for every Poisson ratio) "
                f"with compression_wave_velocity = {cp:g} m/s, got {e:g} Pa"
            )
        s = 1.0 - e / p_modulus
        return cls._checked(pair, e, (math.sqrt(s * (s + 8.0)) - s) / 4.0, rho, **damping)

    # -- elastic properties -------------------------------------------------------------
    @property
    def shear_modulus(self) -> float:
        """Elastic shear modulus G [Pa]."""
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def lame_lambda(self) -> float:
        """Elastic Lamé constant λ [Pa]."""
        nu = self.poisson_ratio
        return self.youngs_modulus * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))

    @property
    def p_wave_modulus(self) -> float:
        """Elastic P-wave (constrained) modulus λ + 2G [Pa]."""
        return self.lame_lambda + 2.0 * self.shear_modulus

    @property
    def shear_wave_velocity(self) -> float:
        """Elastic shear-wave velocity c_s [m/s]."""
        return math.sqrt(self.shear_modulus / self.density)

    @property
    def compression_wave_velocity(self) -> float:
        """Elastic compression-wave velocity c_p [m/s]."""
        return math.sqrt(self.p_wave_modulus / self.density)

    @property
    def rayleigh_velocity(self) -> float:
        """Elastic Rayleigh-wave velocity c_R [m/s], exact root of the Rayleigh equation."""
        return rayleigh_velocity_ratio(self.poisson_ratio) * self.shear_wave_velocity

    # -- damping ------------------------------------------------------------------------
    @property
    def damping_kind(self) -> str:
        """``"hysteretic"``, ``"kelvin_voigt"`` or ``"none"``."""
        if self.loss_factor > 0:
            return "hysteretic"
        if self.retardation_time > 0:
            return "kelvin_voigt"
        return "none"

    def loss_factor_at(self, frequency: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Loss factor at the given frequencies [Hz]: η, or ω·D for Kelvin--Voigt [-]."""
        f: npt.NDArray[np.float64] = np.asarray(frequency, dtype=float)
        if self.retardation_time > 0:
            eta: npt.NDArray[np.float64] = 2.0 * np.pi * np.abs(f) * self.retardation_time
            return eta
        return np.full_like(f, self.loss_factor)

    def complex_factor(self, frequency: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Factor (1 + iη sgn ω) or (1 + iωD) multiplying the elastic moduli [-].

        Odd in ω in its imaginary part, so time signals stay real (e^{+iωt}).
        """
        f = np.asarray(frequency, dtype=float)
        if self.retardation_time > 0:
            kelvin_voigt: npt.NDArray[np.complex128] = (
                1.0 + 1j * 2.0 * np.pi * f * self.retardation_time
            )
            return kelvin_voigt
        hysteretic: npt.NDArray[np.complex128] = 1.0 + 1j * self.loss_factor * np.sign(f)
        return hysteretic

    def complex_shear_modulus(self, frequency: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Complex shear modulus G* [Pa] at the given frequencies [Hz]."""
        modulus: npt.NDArray[np.complex128] = self.shear_modulus * self.complex_factor(frequency)
        return modulus

    def complex_lame_lambda(self, frequency: npt.ArrayLike) -> npt.NDArray[np.complex128]:
        """Complex Lamé constant λ* [Pa] at the given frequencies [Hz]."""
        modulus: npt.NDArray[np.complex128] = self.lame_lambda * self.complex_factor(frequency)
        return modulus


@dataclass(frozen=True)
class Layer:
    """A horizontal layer of uniform material (pavement course or soil stratum).

    Parameters
    ----------
    thickness : float
        Layer thickness [m], > 0.
    material : Material
        The layer's material.
    """

    thickness: float
    material: Material

    def __post_init__(self) -> None:
        _checks.positive("thickness", self.thickness, "m")
        if not isinstance(self.material, Material):
            raise TypeError(f"material must be a Material, got {type(self.material).__name__}")
        object.__setattr__(self, "thickness", float(self.thickness))
