"""Finite-element propagation: axisymmetric and 3-D models with a damping zone (paper §2.2-3).

- :class:`AxisymmetricFEM` -- layered ground, vertical point load on the axis, Green's
  function ``green_zz(distance, frequency)`` from one explicit time integration.
- :class:`FEM3D` -- 3-D box of pavement (finite width) and soil, optional :class:`Trench`;
  ``response`` moves the axle loads across it in the time domain.
"""

from roadvib.fem.axisymmetric import AxisymmetricFEM, ImpulseResponse, rayleigh_coefficients
from roadvib.fem.box import Trench
from roadvib.fem.fem3d import FEM3D

__all__ = ["FEM3D", "AxisymmetricFEM", "ImpulseResponse", "Trench", "rayleigh_coefficients"]
