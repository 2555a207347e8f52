"""Structured, graded (r, z) meshes for the axisymmetric ground model with a damping zone.

The physical domain is the box ``0 <= r <= radius``, ``-depth <= z <= 0`` (z up, surface at
z = 0). Around it, on the outer side and at the bottom, lies the *damping zone* of the paper's
§2.2 (D'Apuzzo 2000): the same material as the adjoining medium, mass-proportional Rayleigh
damping growing quadratically from zero at the zone's inner edge, elements growing
geometrically. Nodes lie on every layer interface.

Mesh rule (see ``docs/fem.md``): element size ``h = c_R / (n f_max)`` with ``n`` elements per
shortest (Rayleigh) wavelength, taken per layer in z and from the slowest material in r.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from roadvib import _checks
from roadvib.fem import grading
from roadvib.ground.material import Layer, Material

__all__ = ["AxisymmetricMesh", "build_mesh", "mesh_coordinates"]


@dataclass(frozen=True)
class AxisymmetricMesh:
    """Tensor-product (r, z) mesh of bilinear quadrilaterals.

    Attributes
    ----------
    r_nodes : ndarray
        Radial node coordinates [m], increasing from 0.
    z_nodes : ndarray
        Vertical node coordinates [m], increasing, last one 0 (the surface).
    radius : float
        Outer radius of the physical domain [m] (start of the side damping zone).
    depth : float
        Depth of the physical domain [m] (start of the bottom damping zone).
    zone_thickness : float
        Thickness of the damping zone [m]; 0 for a plain fixed boundary.
    materials : tuple of Material
        Distinct materials, indexed by ``element_material``.
    element_material : ndarray of int
        Material index of each element (order of ``skfem_mesh().t``).
    element_zone_depth : ndarray
        Normalised distance of each element centre into the damping zone, in [0, 1] [-].
    """

    r_nodes: NDArray[np.float64]
    z_nodes: NDArray[np.float64]
    radius: float
    depth: float
    zone_thickness: float
    materials: tuple[Material, ...]
    element_material: NDArray[np.intp]
    element_zone_depth: NDArray[np.float64]

    def skfem_mesh(self) -> Any:
        """The scikit-fem ``MeshQuad`` (x = r, y = z; ``Any`` to the type checker: scikit-fem
        ships no type information)."""
        from skfem import MeshQuad

        return MeshQuad.init_tensor(self.r_nodes, self.z_nodes)

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return self.r_nodes.size * self.z_nodes.size

    @property
    def n_elements(self) -> int:
        """Number of elements."""
        return (self.r_nodes.size - 1) * (self.z_nodes.size - 1)


def _layer_stack(
    layers: Sequence[Layer], halfspace: Material, depth: float
) -> tuple[list[float], list[Material]]:
    """Interfaces (z, top down) and materials of the stack cut at -depth."""
    tops = grading.layer_tops(layers)
    mats = [layer.material for layer in layers]
    if -tops[-1] >= depth:
        raise ValueError(
            f"depth must be > total layer thickness {-tops[-1]:g} m so that the deep layer "
            f"(halfspace) reaches the damping zone, got {depth!r} m"
        )
    mats.append(halfspace)
    tops.append(-depth)
    return tops, mats


def mesh_coordinates(
    layers: Sequence[Layer],
    halfspace: Material,
    *,
    frequency_max: float,
    radius: float,
    depth: float,
    elements_per_wavelength: float,
    zone_thickness: float,
    zone_growth: float = 1.08,
    zone_min_elements_per_wavelength: float = 4.0,
    min_elements_per_layer: int = 2,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Node coordinates (r, z) [m] of the mesh :func:`build_mesh` builds (same arguments).

    Cheap (two 1-D arrays): used to size the problem (nodes, dofs, memory) before anything
    large is allocated.
    """
    frequency_max = _checks.positive("frequency_max", frequency_max, "Hz")
    radius = _checks.positive("radius", radius, "m")
    depth = _checks.positive("depth", depth, "m")
    n = _checks.positive("elements_per_wavelength", elements_per_wavelength, "-")
    zone = _checks.non_negative("zone_thickness", zone_thickness, "m")
    _checks.in_range("zone_growth", zone_growth, 1.0, 2.0, "-")
    tops, mats = _layer_stack(layers, halfspace, depth)

    def size(mat: Material) -> float:
        return mat.rayleigh_velocity / (n * frequency_max)

    # r: uniform in the physical domain from the slowest material, graded in the zone
    h_r = min(size(m) for m in mats)
    r = grading.uniform_coordinates(0.0, radius, h_r)
    if zone > 0:
        h_cap = min(m.rayleigh_velocity for m in mats) / (
            zone_min_elements_per_wavelength * frequency_max
        )
        rz = grading.graded_coordinates(radius, zone, r[1] - r[0], zone_growth, max(h_cap, h_r))
        r = np.concatenate([r, rz[1:]])

    # z: each layer its own size, nodes on every interface, built from the bottom up
    z = grading.layered_coordinates(tops, [size(m) for m in mats], min_elements_per_layer)
    if zone > 0:
        h_deep = size(halfspace)
        h_cap = halfspace.rayleigh_velocity / (zone_min_elements_per_wavelength * frequency_max)
        z = grading.zone_below(z, zone, zone_growth, max(h_cap, h_deep))

    return r, z


def build_mesh(
    layers: Sequence[Layer],
    halfspace: Material,
    *,
    frequency_max: float,
    radius: float,
    depth: float,
    elements_per_wavelength: float,
    zone_thickness: float,
    zone_growth: float = 1.08,
    zone_min_elements_per_wavelength: float = 4.0,
    min_elements_per_layer: int = 2,
) -> AxisymmetricMesh:
    """Build the graded mesh of the layered ground and its damping zone.

    Parameters
    ----------
    layers : sequence of Layer
        Layers from the surface down (pavement, then soil); may be empty.
    halfspace : Material
        Deep layer, modelled down to ``depth`` and through the bottom zone.
    frequency_max : float
        Highest frequency to resolve [Hz].
    radius, depth : float
        Size of the physical domain [m].
    elements_per_wavelength : float
        Elements per Rayleigh wavelength c_R / frequency_max in the physical domain [-].
    zone_thickness : float
        Damping-zone thickness [m] on the outer side and at the bottom; 0 for none.
    zone_growth : float
        Ratio of consecutive element sizes in the zone [-].
    zone_min_elements_per_wavelength : float
        Cap on the zone's coarsening: elements per c_R / frequency_max never fewer than this [-].
    min_elements_per_layer : int
        Elements across each layer at least (thin pavement courses) [-].
    """
    r, z = mesh_coordinates(
        layers,
        halfspace,
        frequency_max=frequency_max,
        radius=radius,
        depth=depth,
        elements_per_wavelength=elements_per_wavelength,
        zone_thickness=zone_thickness,
        zone_growth=zone_growth,
        zone_min_elements_per_wavelength=zone_min_elements_per_wavelength,
        min_elements_per_layer=min_elements_per_layer,
    )
    tops, mats = _layer_stack(layers, halfspace, depth)
    zone = zone_thickness
    # element data, in scikit-fem's element order
    mesh = _skfem(r, z)
    centre = mesh.p[:, mesh.t].mean(axis=1)
    distinct = grading.distinct_materials(mats)
    index_of_layer = np.array([distinct.index(m) for m in mats])
    # layer k occupies tops[k+1] < z < tops[k]; the zone below -depth belongs to the halfspace
    layer_idx = grading.layer_index(tops[1:-1], centre[1])  # interior interfaces, decreasing
    element_material = index_of_layer[layer_idx]
    if zone > 0:
        dr = np.clip(centre[0] - radius, 0.0, None)
        dz = np.clip(-depth - centre[1], 0.0, None)
        zone_depth = np.clip(np.hypot(dr, dz) / zone, 0.0, 1.0)
    else:
        zone_depth = np.zeros(centre.shape[1])
    return AxisymmetricMesh(
        r_nodes=r,
        z_nodes=z,
        radius=radius,
        depth=depth,
        zone_thickness=zone,
        materials=tuple(distinct),
        element_material=element_material,
        element_zone_depth=zone_depth,
    )


def _skfem(r: NDArray[np.float64], z: NDArray[np.float64]) -> Any:
    from skfem import MeshQuad

    return MeshQuad.init_tensor(r, z)
