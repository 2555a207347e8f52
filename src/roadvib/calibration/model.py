"""The ground a calibration fits: its free parameters, their bounds, and the forward models
(the fundamental Rayleigh dispersion and the transfer mobility of roadvib's layered model).

A profile is layers (top first) over a half-space; each material has a thickness [m]
(layers only), a shear-wave velocity c_s [m/s], a Poisson ratio ν [-] (or a compression-wave
velocity c_p [m/s]), a density ρ [kg/m³] and a hysteretic loss factor η [-]. Each of them is
fixed or free between bounds. The search runs on the logarithm of every free parameter
(they are all positive and their errors are relative), so a unit step is the same relative
change everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from roadvib.ground.layered import LayeredHalfSpace
from roadvib.ground.layered_kernel import surface_stiffness
from roadvib.ground.material import Layer, Material

__all__ = [
    "PARAMETERS",
    "Parameter",
    "Profile",
    "build_ground",
    "fast_dispersion",
    "mobility",
]

#: The keys of one material in a calibration file, with their units (``thickness`` for
#: layers only; one of ``poisson_ratio`` and ``compression_wave_velocity``).
PARAMETERS = {
    "thickness": "m",
    "shear_wave_velocity": "m/s",
    "poisson_ratio": "-",
    "compression_wave_velocity": "m/s",
    "density": "kg/m3",
    "loss_factor": "-",
}
#: Short symbols for tables and figures.
SYMBOLS = {
    "thickness": "h",
    "shear_wave_velocity": "c_s",
    "poisson_ratio": "ν",
    "compression_wave_velocity": "c_p",
    "density": "ρ",
    "loss_factor": "η",
}


@dataclass(frozen=True)
class Parameter:
    """One free parameter: material ``index`` (0 the top layer, ``n_layers`` the half-space),
    its ``key`` (one of :data:`PARAMETERS`) and its bounds ``lower`` < ``upper`` (in the key's
    unit)."""

    index: int
    key: str
    lower: float
    upper: float
    label: str

    @property
    def unit(self) -> str:
        """The parameter's unit."""
        return PARAMETERS[self.key]


@dataclass(frozen=True)
class Profile:
    """The ground to fit: one dict per material (layers top first, then the half-space),
    each key a fixed number or a ``(lower, upper)`` pair; and the names of the materials."""

    materials: tuple[dict[str, float | tuple[float, float]], ...]
    names: tuple[str, ...]

    @property
    def n_layers(self) -> int:
        """The number of layers above the half-space [-]."""
        return len(self.materials) - 1

    def free(self) -> list[Parameter]:
        """The free parameters, material by material, in the order of :data:`PARAMETERS`."""
        out = []
        for i, material in enumerate(self.materials):
            for key in PARAMETERS:
                value = material.get(key)
                if isinstance(value, tuple):
                    label = f"{SYMBOLS[key]} {self.names[i]}"
                    out.append(Parameter(i, key, float(value[0]), float(value[1]), label))
        return out

    def log_bounds(self) -> list[tuple[float, float]]:
        """The bounds of the search variables: the logarithms of the free parameters."""
        return [(math.log(p.lower), math.log(p.upper)) for p in self.free()]

    def values(self, x: Sequence[float] | np.ndarray) -> list[dict[str, float]]:
        """Every material's parameters for the search vector ``x`` (logarithms of the free
        parameters), with ν always given (converted from c_p when that is the one set)."""
        out = [{k: v for k, v in m.items() if not isinstance(v, tuple)} for m in self.materials]
        for p, xi in zip(self.free(), x, strict=True):
            out[p.index][p.key] = float(math.exp(xi))
        for m in out:
            if "compression_wave_velocity" in m:
                r2 = (m.pop("compression_wave_velocity") / m["shear_wave_velocity"]) ** 2
                m["poisson_ratio"] = (r2 - 2.0) / (2.0 * (r2 - 1.0))
        return out

    def vector(self, values: Sequence[dict[str, float]]) -> np.ndarray:
        """The search vector of a profile given as :meth:`values` gives it (c_p rebuilt
        from ν where c_p is the free one)."""
        out = []
        for p in self.free():
            m = values[p.index]
            if p.key == "compression_wave_velocity":
                nu = m["poisson_ratio"]
                v = m["shear_wave_velocity"] * math.sqrt((2 - 2 * nu) / (1 - 2 * nu))
            else:
                v = m[p.key]
            out.append(math.log(v))
        return np.array(out)


def _material(values: dict[str, float], name: str) -> Material:
    return Material.from_any_two(
        density=values["density"],
        shear_wave_velocity=values["shear_wave_velocity"],
        poisson_ratio=values["poisson_ratio"],
        loss_factor=values["loss_factor"],
        name=name,
    )


def build_ground(values: Sequence[dict[str, float]], names: Sequence[str]) -> LayeredHalfSpace:
    """roadvib's layered model of the profile ``values`` (layers top first, then the
    half-space; the keys of :meth:`Profile.values`)."""
    layers = [Layer(v["thickness"], _material(v, names[i])) for i, v in enumerate(values[:-1])]
    return LayeredHalfSpace(layers, _material(values[-1], names[-1]))


def _det(ground: LayeredHalfSpace, omega: np.ndarray, k: np.ndarray) -> np.ndarray:
    ones = [np.ones_like(omega, dtype=complex) for _ in ground.materials]
    K = surface_stiffness(ground.layers, ground.halfspace, omega, ones, k)
    return (K[0] * K[3] - K[1] * K[2]).real


def fast_dispersion(
    ground: LayeredHalfSpace, frequency: np.ndarray, *, n_grid: int = 100, n_sub: int = 16
) -> np.ndarray:
    """Fundamental Rayleigh phase velocity of the elastic profile [m/s]: the slowest root of
    the undamped surface stiffness's determinant, as
    :meth:`LayeredHalfSpace.rayleigh_dispersion` finds it (a scan over ``n_grid`` velocities
    from 0.8 min c_R to the half-space c_s, vectorised over frequency; sign changes that are
    poles skipped), with the bisection replaced by three vectorised sub-scans of ``n_sub``
    points and a linear interpolation in the last bracket (5 determinant calls instead of
    60: a bracket of 1/100 of the scan shrunk 16³ times, then interpolated; agrees with
    ``rayleigh_dispersion`` to ~1e-9, tested): the calibration calls it for every trial
    profile. NaN where no root lies below the half-space c_s.

    Parameters
    ----------
    frequency : ndarray
        Frequencies [Hz], > 0.
    """
    omega = 2 * np.pi * np.asarray(frequency, dtype=float).ravel()
    c_lo = 0.8 * min(m.rayleigh_velocity for m in ground.materials)
    c_hi = ground.halfspace.shear_wave_velocity * (1 - 1e-9)
    c = np.linspace(c_lo, c_hi, n_grid)
    with np.errstate(divide="ignore", invalid="ignore"):
        det = _det(ground, omega[:, None], omega[:, None] / c[None, :])
    change = np.signbit(det[:, 1:]) != np.signbit(det[:, :-1])
    out = np.full(omega.size, np.nan)
    todo = np.flatnonzero(change.any(axis=1))
    nth = np.zeros(omega.size, dtype=int)
    t = np.linspace(0.0, 1.0, n_sub + 1)
    while todo.size:
        first = np.array([np.flatnonzero(change[i])[nth[i]] for i in todo])
        a, b = c[first], c[first + 1]
        da, db = det[todo, first], det[todo, first + 1]
        w = omega[todo]
        rows = np.arange(todo.size)
        for _ in range(3):
            cc = a[:, None] + (b - a)[:, None] * t[None, :]
            with np.errstate(divide="ignore", invalid="ignore"):
                dd = _det(ground, w[:, None], w[:, None] / cc)
            dd[:, 0], dd[:, -1] = da, db
            flips = np.signbit(dd[:, 1:]) != np.signbit(dd[:, :-1])
            j = np.argmax(flips, axis=1)
            a, b = cc[rows, j], cc[rows, j + 1]
            da, db = dd[rows, j], dd[rows, j + 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            root = _secant(a, b, da, db)
            end = np.minimum(np.abs(det[todo, first]), np.abs(det[todo, first + 1]))
            ok = np.abs(_det(ground, w, w / root)) < end
        out[todo[ok]] = root[ok]
        nth[todo] += 1
        left = todo[~ok]
        todo = left[nth[left] < change[left].sum(axis=1)]
    return out.reshape(np.shape(frequency))


def _secant(a: np.ndarray, b: np.ndarray, da: np.ndarray, db: np.ndarray) -> np.ndarray:
    """The secant root of each row's bracket [a, b] of determinants (da, db), inside it;
    a row whose secant is not finite (an infinite or NaN determinant) gets the midpoint
    of its own bracket."""
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.where(da != db, a - da * (b - a) / (db - da), 0.5 * (a + b))
    root = np.where(np.isfinite(root), root, 0.5 * (a + b))
    clipped: np.ndarray = np.clip(root, a, b)
    return clipped


def mobility(ground: LayeredHalfSpace, distance: np.ndarray, frequency: np.ndarray) -> np.ndarray:
    """Vertical transfer mobility of a surface point force, iω green_zz [m/s/N], for
    each (distance [m], frequency [Hz]) pair (arrays of one shape): the layered model
    computes each distinct distance and frequency once (its own table)."""
    g = ground.green_zz(distance, frequency)
    y: np.ndarray = 2j * np.pi * np.asarray(frequency) * g
    return y
