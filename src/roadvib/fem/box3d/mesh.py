"""Structured, graded hexahedral box meshes of pavement and soil with a damping zone.

x runs along the road, y across it, z up (surface z = 0). The physical domain is
``x_lo <= x <= x_hi``, ``0 <= y <= y_max`` (symmetry plane y = 0, the road axis) or
``-y_max <= y <= y_max``, ``-depth <= z <= 0``. The damping zone of the axisymmetric study
(``docs/fem.md``) lies beyond it on every face but the free surface and the symmetry planes:
same material, mass-proportional damping growing quadratically with the distance into the
zone, elements growing geometrically from the physical size to c_R / (4 frequency_max).

The cross-section (y, z) carries the geometry, the same for every x: horizontal layers,
pavement courses that end at ``pavement_half_width`` (the shoulder; beyond it their depth
range is filled with the material below them), and an optional trench parallel to the road
(open: void elements; filled: another material). Nodes lie on every interface.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from roadvib import _checks
from roadvib.fem.axisymmetric.mesh import graded_coordinates, uniform_coordinates
from roadvib.ground.material import Layer, Material

__all__ = ["BoxMesh", "Trench", "build_box_mesh"]


@dataclass(frozen=True)
class Trench:
    """A trench parallel to the road.

    Parameters
    ----------
    distance : float
        Distance of the trench's near face from the road axis y = 0 [m].
    width : float
        Width of the trench across the road [m].
    depth : float
        Depth of the trench below the surface [m].
    fill : Material or None
        Filling material; None for an open (empty) trench.
    """

    distance: float
    width: float
    depth: float
    fill: Material | None = None

    def __post_init__(self):
        _checks.positive("trench.distance", self.distance, "m")
        _checks.positive("trench.width", self.width, "m")
        _checks.positive("trench.depth", self.depth, "m")
        if self.fill is not None and not isinstance(self.fill, Material):
            raise TypeError(f"trench.fill must be a Material or None, got {type(self.fill)}")


@dataclass(frozen=True, eq=False)
class BoxMesh:
    """Tensor-product hexahedral mesh (see module docstring).

    Attributes
    ----------
    x_nodes, y_nodes, z_nodes : ndarray
        Node coordinates [m], increasing (z_nodes ends at the surface, 0).
    materials : tuple of Material
        Distinct materials, indexed by ``element_material``.
    element_material : ndarray of int, shape (ny - 1, nz - 1)
        Material of the elements of column (je, ke), the same for every x; -1 for void.
    zone_x, zone_y, zone_z : ndarray
        Distance of each element centre into the damping zone along x, y, z [m] (0 inside
        the physical domain), per element index along that axis.
    zone_thickness : float
        Thickness L of the damping zone [m].
    physical : tuple
        (x_lo, x_hi, y_max, depth) of the physical domain [m].
    symmetric_x, symmetric_y : bool
        Symmetry plane at x = x_lo (u_x = 0) and at y = 0 (u_y = 0).
    """

    x_nodes: np.ndarray
    y_nodes: np.ndarray
    z_nodes: np.ndarray
    materials: tuple
    element_material: np.ndarray
    zone_x: np.ndarray
    zone_y: np.ndarray
    zone_z: np.ndarray
    zone_thickness: float
    physical: tuple
    symmetric_x: bool
    symmetric_y: bool

    @property
    def shape(self) -> tuple[int, int, int]:
        """Node counts (nz, ny, nx), the array order of nodal fields."""
        return self.z_nodes.size, self.y_nodes.size, self.x_nodes.size

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return self.x_nodes.size * self.y_nodes.size * self.z_nodes.size

    @property
    def n_elements(self) -> int:
        """Number of elements (void ones included)."""
        return (self.x_nodes.size - 1) * (self.y_nodes.size - 1) * (self.z_nodes.size - 1)


def _axis(breaks, h, zone_lo, zone_hi, zone, h_cap, growth, group=1):
    """Nodes through the sorted break points, uniform pieces <= h, graded zones at the ends."""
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


def build_box_mesh(
    layers,
    halfspace: Material,
    *,
    frequency_max: float,
    x_range: tuple[float, float],
    y_max: float,
    depth: float,
    elements_per_wavelength: float,
    zone_thickness: float,
    pavement_layers: int = 0,
    pavement_half_width: float | None = None,
    trench: Trench | None = None,
    symmetric_x: bool = False,
    symmetric_y: bool = True,
    zone_growth: float = 1.08,
    zone_min_elements_per_wavelength: float = 4.0,
    min_elements_per_layer: int = 2,
) -> BoxMesh:
    """Build the graded box mesh of pavement, soil and damping zone.

    Parameters
    ----------
    layers : sequence of Layer
        Layers from the surface down; the first ``pavement_layers`` are pavement courses.
    halfspace : Material
        Deep layer, down to ``depth`` and through the bottom zone.
    frequency_max : float
        Highest frequency to resolve [Hz].
    x_range : (float, float)
        Physical extent along the road [m].
    y_max : float
        Physical extent across the road from the axis [m].
    depth : float
        Depth of the physical domain [m].
    elements_per_wavelength : float
        Elements per Rayleigh wavelength c_R / frequency_max [-] (horizontally from the slowest
        material, vertically per layer).
    zone_thickness : float
        Damping-zone thickness [m]; 0 for fixed faces at the physical domain's edge.
    pavement_layers : int
        How many of the top layers are pavement courses of finite width.
    pavement_half_width : float, optional
        Half-width of the pavement [m] (road axis to shoulder); None: laterally infinite.
    trench : Trench, optional
        A trench parallel to the road on the side y > 0.
    symmetric_x, symmetric_y : bool
        Symmetry plane at x = x_lo, and at y = 0 (else the mesh spans -y_max..y_max).
    zone_growth, zone_min_elements_per_wavelength, min_elements_per_layer
        As in :func:`roadvib.fem.mesh.build_mesh`.
    """
    frequency_max = _checks.positive("frequency_max", frequency_max, "Hz")
    x_lo, x_hi = (float(v) for v in x_range)
    if not x_hi > x_lo:
        raise ValueError(f"x_range must be increasing [m], got {x_range!r}")
    y_max = _checks.positive("y_max", y_max, "m")
    depth = _checks.positive("depth", depth, "m")
    n = _checks.positive("elements_per_wavelength", elements_per_wavelength, "-")
    zone = _checks.non_negative("zone_thickness", zone_thickness, "m")
    for layer in layers:
        if not isinstance(layer, Layer):
            raise TypeError(f"layers must hold Layer objects, got {type(layer).__name__}")
    layers = list(layers)
    if not 0 <= pavement_layers <= len(layers):
        raise ValueError(
            f"pavement_layers must be in [0, {len(layers)}] (the number of layers), "
            f"got {pavement_layers!r}"
        )
    tops = [0.0]
    for layer in layers:
        tops.append(tops[-1] - layer.thickness)
    if -tops[-1] >= depth:
        raise ValueError(f"depth must be > total layer thickness {-tops[-1]:g} m, got {depth!r} m")
    mats_stack = [layer.material for layer in layers] + [halfspace]
    all_mats = list(mats_stack)
    if trench is not None:
        if trench.distance + trench.width >= y_max:
            raise ValueError(
                f"trench must end inside the physical domain: distance + width = "
                f"{trench.distance + trench.width:g} m must be < y_max = {y_max:g} m"
            )
        if trench.depth >= depth:
            raise ValueError(f"trench.depth must be < depth = {depth:g} m, got {trench.depth:g} m")
        if trench.fill is not None:
            all_mats.append(trench.fill)
    c_slow = min(m.rayleigh_velocity for m in all_mats)
    h = c_slow / (n * frequency_max)
    h_cap_slow = c_slow / (zone_min_elements_per_wavelength * frequency_max)

    # x: uniform over the physical range; the zones (x and y alike, so that a quarter model
    # is symmetric) grow in groups of 4 equal elements
    # (x-runs of equal stencils for the kernel; ratio 1.08^4 = 1.36 between groups)
    x = _axis([x_lo, x_hi], h, not symmetric_x, True, zone, h_cap_slow, zone_growth, group=4)
    # y: break points at the shoulder and the trench faces
    y_breaks = {0.0, y_max}
    if pavement_half_width is not None and pavement_layers > 0:
        w = _checks.positive("pavement_half_width", pavement_half_width, "m")
        if w >= y_max:
            raise ValueError(f"pavement_half_width must be < y_max = {y_max:g} m, got {w:g} m")
        y_breaks.add(w)
    if trench is not None:
        y_breaks |= {trench.distance, trench.distance + trench.width}
    yb = sorted(y_breaks)
    y = _axis(yb, h, False, True, zone, h_cap_slow, zone_growth, group=4)
    if not symmetric_y:
        y = np.concatenate([-y[:0:-1], y])
    # z: per layer its own size, nodes on interfaces and at the trench bottom
    z_parts = []
    bounds = [*tops, -depth]
    for k in range(len(mats_stack)):
        top, bottom = bounds[k], bounds[k + 1]
        hk = min(mats_stack[k].rayleigh_velocity / (n * frequency_max), h * 4)
        if trench is not None and trench.fill is not None:
            hk = min(hk, trench.fill.rayleigh_velocity / (n * frequency_max))
        n_el = max(min_elements_per_layer, math.ceil((top - bottom) / hk - 1e-9))
        z_parts.append(np.linspace(bottom, top, n_el + 1))
    z = np.unique(np.concatenate(z_parts))
    if trench is not None:
        zt = -trench.depth
        if np.min(np.abs(z - zt)) > 1e-9:
            z = np.sort(np.append(z, zt))
    if zone > 0:
        h_cap = halfspace.rayleigh_velocity / (zone_min_elements_per_wavelength * frequency_max)
        zz = graded_coordinates(0.0, zone, z[1] - z[0], zone_growth, max(h_cap, z[1] - z[0]))
        z = np.concatenate([-depth - zz[::-1], z[1:]])

    # materials of the (je, ke) columns
    distinct: list[Material] = []
    for m in all_mats:
        if m not in distinct:
            distinct.append(m)
    yc = 0.5 * (y[1:] + y[:-1])
    zc = 0.5 * (z[1:] + z[:-1])
    interior = np.asarray(tops[1:])  # bottoms of the layers, decreasing
    layer_idx = np.searchsorted(-interior, -zc, side="right")  # 0..len(layers)
    stack_ids = np.array([distinct.index(m) for m in mats_stack])
    mat = np.repeat(stack_ids[layer_idx][None, :], yc.size, axis=0)
    if pavement_half_width is not None and 0 < pavement_layers < len(mats_stack):
        beyond = np.abs(yc) > pavement_half_width
        in_pave = layer_idx < pavement_layers
        mat[np.ix_(beyond, in_pave)] = stack_ids[pavement_layers]
    if trench is not None:
        in_y = (yc > trench.distance) & (yc < trench.distance + trench.width)
        in_z = zc > -trench.depth
        fill = -1 if trench.fill is None else distinct.index(trench.fill)
        mat[np.ix_(in_y, in_z)] = fill

    xc = 0.5 * (x[1:] + x[:-1])
    zone_x = np.clip(np.maximum(x_lo - xc, xc - x_hi), 0.0, None)
    if symmetric_x:
        zone_x = np.clip(xc - x_hi, 0.0, None)
    zone_y = np.clip(np.abs(yc) - y_max, 0.0, None)
    zone_z = np.clip(-depth - zc, 0.0, None)
    return BoxMesh(
        x_nodes=x,
        y_nodes=y,
        z_nodes=z,
        materials=tuple(distinct),
        element_material=mat,
        zone_x=zone_x,
        zone_y=zone_y,
        zone_z=zone_z,
        zone_thickness=zone,
        physical=(x_lo, x_hi, y_max, depth),
        symmetric_x=symmetric_x,
        symmetric_y=symmetric_y,
    )
