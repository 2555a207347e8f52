"""Finite-element propagation: axisymmetric model with a damping zone (paper §2.2).

- :class:`AxisymmetricFEM` -- layered ground, vertical point load on the axis, Green's
  function ``green_zz(distance, frequency)`` from one explicit time integration.
"""

from roadvib.fem.axisymmetric import AxisymmetricFEM, ImpulseResponse, rayleigh_coefficients

__all__ = ["AxisymmetricFEM", "ImpulseResponse", "rayleigh_coefficients"]
