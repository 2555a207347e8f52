"""Linear viscoelastic materials and layers of pavement and soil.

Damping is one of two kinds, chosen when the material is made and never mixed silently:

- hysteretic loss factor η: complex moduli ``G (1 + iη sgn ω)``, frequency independent;
- Kelvin--Voigt retardation time D [s]: complex moduli ``G (1 + iωD)``, loss factor ``ωD``
  (the form of the paper's Eq. 1, whose exp(-Dω²r/2c_R) factor is Kelvin--Voigt).

Both use the time convention e^{+iωt}. The same factor multiplies the shear modulus and the
Lamé constant λ, so the Poisson ratio is real and both body waves are damped alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roadvib import _checks

__all__ = ["ELASTIC_CONSTANTS", "Layer", "Material", "rayleigh_velocity_ratio"]

#: The elastic constants a material may be given by (:meth:`Material.from_any_two`), with
#: their units: any two of them, with the density, fix an isotropic elastic material.
ELASTIC_CONSTANTS = {
    "shear_wave_velocity": "m/s",
    "compression_wave_velocity": "m/s",
    "poisson_ratio": "-",
    "youngs_modulus": "Pa",
}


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
    retardation_time : float
        Kelvin--Voigt retardation time D [s] (complex modulus E(1 + iωD)); 0 for none.
        At most one of ``loss_factor`` and ``retardation_time`` may be non-zero.
    name : str
        Optional label used in reports.
    """

    youngs_modulus: float
    poisson_ratio: float
    density: float
    loss_factor: float = 0.0
    retardation_time: float = 0.0
    name: str = ""

    def __post_init__(self):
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

    @classmethod
    def from_velocities(
        cls,
        shear_wave_velocity: float,
        compression_wave_velocity: float,
        density: float,
        loss_factor: float = 0.0,
        retardation_time: float = 0.0,
        name: str = "",
    ) -> Material:
        """Material from its wave velocities.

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
            As for :class:`Material`.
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
        return cls(2.0 * shear * (1.0 + nu), nu, rho, loss_factor, retardation_time, name)

    @classmethod
    def from_any_two(
        cls,
        density: float,
        *,
        shear_wave_velocity: float | None = None,
        compression_wave_velocity: float | None = None,
        poisson_ratio: float | None = None,
        youngs_modulus: float | None = None,
        loss_factor: float = 0.0,
        retardation_time: float = 0.0,
        name: str = "",
    ) -> Material:
        """Material from its density and any two of the :data:`ELASTIC_CONSTANTS`.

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
            ρ [kg/m³].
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
        given = {
            "shear_wave_velocity": shear_wave_velocity,
            "compression_wave_velocity": compression_wave_velocity,
            "poisson_ratio": poisson_ratio,
            "youngs_modulus": youngs_modulus,
        }
        given = {k: v for k, v in given.items() if v is not None}
        if len(given) != 2:
            options = ", ".join(f"{k} [{u}]" for k, u in ELASTIC_CONSTANTS.items())
            got = ", ".join(given) if given else "none"
            raise ValueError(
                f"give exactly two of {options} (with density); got {len(given)}: {got}"
            )
        rho = _checks.positive("density", density, "kg/m3")
        damping = {"loss_factor": loss_factor, "retardation_time": retardation_time, "name": name}
        cs, cp = given.get("shear_wave_velocity"), given.get("compression_wave_velocity")
        nu, e = given.get("poisson_ratio"), given.get("youngs_modulus")
        if cs is not None and cp is not None:
            return cls.from_velocities(cs, cp, rho, **damping)
        if nu is not None:
            nu = _checks.in_range(
                "poisson_ratio", nu, -1.0, 0.5, "-", low_inclusive=False, high_inclusive=False
            )
            if e is not None:
                return cls(e, nu, rho, **damping)
            if cs is not None:
                shear = rho * _checks.positive("shear_wave_velocity", cs, "m/s") ** 2
            else:
                p_modulus = rho * _checks.positive("compression_wave_velocity", cp, "m/s") ** 2
                shear = p_modulus * (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu))
            return cls(2.0 * shear * (1.0 + nu), nu, rho, **damping)
        e = _checks.positive("youngs_modulus", e, "Pa")
        if cs is not None:
            shear = rho * _checks.positive("shear_wave_velocity", cs, "m/s") ** 2
            if not e < 3.0 * shear:
                raise ValueError(
                    f"youngs_modulus must be < 3 density shear_wave_velocity² = {3 * shear:.6g} "
                    f"Pa (Poisson ratio < 0.5) with shear_wave_velocity = {cs:g} m/s, got {e:g} "
                    f"Pa (ν = {e / (2 * shear) - 1:.4g})"
                )
            return cls(e, e / (2.0 * shear) - 1.0, rho, **damping)
        p_modulus = rho * _checks.positive("compression_wave_velocity", cp, "m/s") ** 2
        if not e <= p_modulus:
            raise ValueError(
                f"youngs_modulus must be <= density compression_wave_velocity² = "
                f"{p_modulus:.6g} Pa (the P-wave modulus bounds E for every Poisson ratio) "
                f"with compression_wave_velocity = {cp:g} m/s, got {e:g} Pa"
            )
        s = 1.0 - e / p_modulus
        return cls(e, (math.sqrt(s * (s + 8.0)) - s) / 4.0, rho, **damping)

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

    def loss_factor_at(self, frequency) -> np.ndarray:
        """Loss factor at the given frequencies [Hz]: η, or ω·D for Kelvin--Voigt [-]."""
        f = np.asarray(frequency, dtype=float)
        if self.retardation_time > 0:
            return 2.0 * np.pi * np.abs(f) * self.retardation_time
        return np.full_like(f, self.loss_factor)

    def complex_factor(self, frequency) -> np.ndarray:
        """Factor (1 + iη sgn ω) or (1 + iωD) multiplying the elastic moduli [-].

        Odd in ω in its imaginary part, so time signals stay real (e^{+iωt}).
        """
        f = np.asarray(frequency, dtype=float)
        if self.retardation_time > 0:
            return 1.0 + 1j * 2.0 * np.pi * f * self.retardation_time
        return 1.0 + 1j * self.loss_factor * np.sign(f)

    def complex_shear_modulus(self, frequency) -> np.ndarray:
        """Complex shear modulus G* [Pa] at the given frequencies [Hz]."""
        return self.shear_modulus * self.complex_factor(frequency)

    def complex_lame_lambda(self, frequency) -> np.ndarray:
        """Complex Lamé constant λ* [Pa] at the given frequencies [Hz]."""
        return self.lame_lambda * self.complex_factor(frequency)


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

    def __post_init__(self):
        _checks.positive("thickness", self.thickness, "m")
        if not isinstance(self.material, Material):
            raise TypeError(f"material must be a Material, got {type(self.material).__name__}")
        object.__setattr__(self, "thickness", float(self.thickness))
