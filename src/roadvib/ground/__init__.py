"""Propagation: from moving axle loads to ground motion at receivers.

Every propagator offers the same two calls (``DESIGN.md``):

- ``green_zz(distance, frequency)`` -- vertical surface displacement per unit vertical point
  force [m/N], convention e^{+iωt}, positive along the force;
- ``response(loads, receivers)`` -- :class:`GroundMotion` at receivers for
  :class:`roadvib.loads.MovingLoads`.
"""

from roadvib.ground.material import Layer, Material, rayleigh_velocity_ratio
from roadvib.ground.motion import GroundMotion

__all__ = ["GroundMotion", "Layer", "Material", "rayleigh_velocity_ratio"]
