"""3-D box FE model of pavement and soil under moving axle loads (paper §2.3, §3).

- :mod:`~roadvib.fem.box3d.mesh` -- graded hexahedral box mesh: layers, shoulder, trench,
  zone distances;
- :mod:`~roadvib.fem.box3d.hexcore` -- closed-form box-element stiffness, node-stencil
  tables, the numba kernels;
- :mod:`~roadvib.fem.box3d.model` -- :class:`BoxModel`, the implicit-explicit operator and
  its Newmark step;
- :mod:`~roadvib.fem.box3d.propagator` -- :class:`FEM3D`, the propagator.
"""

from roadvib.fem.box3d.mesh import BoxMesh, Trench, build_box_mesh
from roadvib.fem.box3d.model import BoxModel
from roadvib.fem.box3d.propagator import FEM3D

__all__ = ["FEM3D", "BoxMesh", "BoxModel", "Trench", "build_box_mesh"]
