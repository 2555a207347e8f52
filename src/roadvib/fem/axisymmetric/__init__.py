"""Axisymmetric FE model of layered ground under a vertical point load (paper §2.2).

- :mod:`~roadvib.fem.axisymmetric.mesh` -- graded structured (r, z) mesh, zone depth per
  element;
- :mod:`~roadvib.fem.axisymmetric.assembly` -- scikit-fem forms: stiffness, lumped mass,
  Rayleigh damping on the free dofs;
- :mod:`~roadvib.fem.axisymmetric.propagator` -- :class:`AxisymmetricFEM`, the propagator.
"""

from roadvib.fem.axisymmetric.assembly import AxisymmetricSystem, assemble
from roadvib.fem.axisymmetric.mesh import AxisymmetricMesh, build_mesh, mesh_coordinates
from roadvib.fem.axisymmetric.propagator import (
    AxisymmetricFEM,
    available_memory,
    estimate_memory,
)

__all__ = [
    "AxisymmetricFEM",
    "AxisymmetricMesh",
    "AxisymmetricSystem",
    "assemble",
    "available_memory",
    "build_mesh",
    "estimate_memory",
    "mesh_coordinates",
]
