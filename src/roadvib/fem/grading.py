"""Graded node coordinates and layer stacks shared by the axisymmetric and box meshes.

Mesh rule (``docs/fem.md``): element size ``h = c_R / (n f_max)`` with ``n`` elements per
Rayleigh wavelength, per layer vertically, from the slowest material horizontally; nodes on
every layer interface; in the damping zone sizes grow geometrically (``zone_growth``) up to a
cap of ``zone_min_elements_per_wavelength`` elements per wavelength.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from roadvib.ground.material import Layer

_T = TypeVar("_T")

__all__ = [
    "distinct_materials",
    "graded_axis",
    "graded_coordinates",
    "layer_index",
    "layer_tops",
    "layered_coordinates",
    "uniform_coordinates",
    "zone_below",
]


def uniform_coordinates(start: float, stop: float, max_size: float) -> NDArray[np.float64]:
    """Nodes from ``start`` to ``stop`` [m] at equal spacing no larger than ``max_size`` [m]."""
    n = max(1, math.ceil((stop - start) / max_size - 1e-9))
    return np.linspace(start, stop, n + 1)


def graded_coordinates(
    start: float,
    thickness: float,
    first_size: float,
    growth: float,
    max_size: float,
    group: int = 1,
) -> NDArray[np.float64]:
    """Nodes from ``start`` over ``thickness`` [m], sizes growing geometrically.

    The first element is ``first_size`` [m] times ``growth``; sizes grow by ``growth`` per
    element, capped at ``max_size`` [m]; with ``group`` > 1 they stay equal within groups of
    that many elements and grow by ``growth**group`` between groups (equal neighbours let the
    3-D kernel treat them as one run). The last node lands exactly on ``start + thickness``
    (sizes are scaled by the small factor needed).
    """
    sizes: list[float] = []
    total = 0.0
    k = 0
    while total < thickness * (1 - 1e-9):
        size = min(first_size * growth ** (group * (k // group) + 1), max_size)
        sizes.append(size)
        total += size
        k += 1
    scaled = np.asarray(sizes) * (thickness / total)
    out: NDArray[np.float64] = start + np.concatenate([[0.0], np.cumsum(scaled)])
    return out


def graded_axis(
    breaks: Sequence[float],
    h: float,
    zone_lo: bool,
    zone_hi: bool,
    zone: float,
    h_cap: float,
    growth: float,
    group: int = 1,
) -> NDArray[np.float64]:
    """Nodes through the sorted break points [m], uniform pieces <= ``h`` [m], and graded
    zones of thickness ``zone`` [m] beyond the last (``zone_hi``) and before the first
    (``zone_lo``) break, sizes capped at max(h_cap, h) [m] (see :func:`graded_coordinates`)."""
    parts = [np.array([breaks[0]])]
    for a, b in itertools.pairwise(breaks):
        if b - a > 1e-9:
            parts.append(uniform_coordinates(a, b, h)[1:])
    x = np.concatenate(parts)
    if zone > 0 and zone_hi:
        g = graded_coordinates(x[-1], zone, x[-1] - x[-2], growth, max(h_cap, h), group)
        x = np.concatenate([x, g[1:]])
    if zone > 0 and zone_lo:
        g = graded_coordinates(0.0, zone, x[1] - x[0], growth, max(h_cap, h), group)
        x = np.concatenate([x[0] - g[::-1], x[1:]])
    return x


def layer_tops(layers: Iterable[Layer]) -> list[float]:
    """z of the top of every layer and of the bottom of the last one [m] (z up, surface 0):
    ``[0, -t_1, -t_1 - t_2, ...]``; raises TypeError unless ``layers`` holds Layer objects."""
    tops = [0.0]
    for layer in layers:
        if not isinstance(layer, Layer):
            raise TypeError(f"layers must hold Layer objects, got {type(layer).__name__}")
        tops.append(tops[-1] - layer.thickness)
    return tops


def distinct_materials(materials: Iterable[_T]) -> list[_T]:
    """The distinct materials (by equality), in order of first appearance."""
    distinct: list[_T] = []
    for m in materials:
        if m not in distinct:
            distinct.append(m)
    return distinct


def layer_index(bottoms: ArrayLike, z: ArrayLike) -> NDArray[np.intp]:
    """Index of the layer holding each height ``z`` [m], given the layers' bottoms [m]
    (decreasing, the interfaces between layers): 0 above the first bottom, and so on."""
    index: NDArray[np.intp] = np.searchsorted(-np.asarray(bottoms), -np.asarray(z), side="right")
    return index


def layered_coordinates(
    bounds: Sequence[float], sizes: Sequence[float], min_elements: int
) -> NDArray[np.float64]:
    """Nodes of a stack of layers: layer k from ``bounds[k+1]`` up to ``bounds[k]`` [m]
    (decreasing bounds) divided evenly into elements no larger than ``sizes[k]`` [m], at least
    ``min_elements``; increasing, nodes on every bound."""
    parts = []
    for k, hk in enumerate(sizes):
        top, bottom = bounds[k], bounds[k + 1]
        n_el = max(min_elements, math.ceil((top - bottom) / hk - 1e-9))
        parts.append(np.linspace(bottom, top, n_el + 1))
    return np.unique(np.concatenate(parts))


def zone_below(
    z: NDArray[np.float64], zone: float, growth: float, max_size: float
) -> NDArray[np.float64]:
    """``z`` [m] (increasing) extended downwards by a graded zone of thickness ``zone`` [m]
    that starts from the first element's size and grows up to ``max_size`` [m]."""
    zz = graded_coordinates(0.0, zone, z[1] - z[0], growth, max_size)
    return np.concatenate([z[0] - zz[::-1], z[1:]])
