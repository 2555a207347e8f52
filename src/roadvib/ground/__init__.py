"""Propagation: from moving axle loads to ground motion at receivers.

Every propagator offers the same two calls (``docs/architecture.md``):

- ``green_zz(distance, frequency)`` -- vertical surface displacement per unit vertical point
  force [m/N], convention e^{+iωt}, positive along the force;
- ``response(loads, receivers)`` -- :class:`GroundMotion` at receivers for
  :class:`roadvib.loads.MovingLoads` (up positive).

Models: :class:`FarField` (paper Eq. 1), :class:`HalfSpace` (exact Lamb solution),
:class:`LayeredHalfSpace` (layers over a half-space). See ``docs/propagation.md``.
"""

from roadvib.ground.base import Propagator
from roadvib.ground.halfspace import FarField, HalfSpace, rayleigh_pole_factor
from roadvib.ground.layered import LayeredHalfSpace
from roadvib.ground.material import Layer, Material, rayleigh_velocity_ratio
from roadvib.ground.moving import frf_versus_distance, moving_load_response
from roadvib.motion import GroundMotion

__all__ = [
    "FarField",
    "GroundMotion",
    "HalfSpace",
    "Layer",
    "LayeredHalfSpace",
    "Material",
    "Propagator",
    "frf_versus_distance",
    "moving_load_response",
    "rayleigh_pole_factor",
    "rayleigh_velocity_ratio",
]
