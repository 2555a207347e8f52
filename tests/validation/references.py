"""Closed-form references shared by the tests, written once.

Independent of the package (never imported by it, and importing nothing from it). Sources:
``shared/reference/facts.md``; textbook forms as cited per function.

- :func:`boussinesq` -- static surface displacement of a vertical point load on an elastic
  half-space, w = (1-ν) P / (2π G r), positive along the force (Boussinesq 1885).
- :func:`rayleigh_ratio`, :func:`rayleigh_speed` -- the root in (0, 1) of the Rayleigh
  cubic X³ - 8X² + (24 - 16q)X - 16(1 - q) = 0, X = (c_R/c_s)², q = (c_s/c_p)².

Tests import this module as ``from . import references`` (pytest runs with
``--import-mode=importlib``, where ``tests/validation`` is a package).
"""

from __future__ import annotations

import math

import numpy as np


def boussinesq(distance, shear_modulus, poisson_ratio, force=1.0):
    """Static vertical surface displacement (1-ν) P / (2π G r), positive along the force.

    Parameters
    ----------
    distance : array_like
        Surface distance r from the load [m], > 0.
    shear_modulus : float
        Elastic shear modulus G [Pa].
    poisson_ratio : float
        ν [-].
    force : float
        P [N]; the default 1 gives the flexibility per unit force [m/N].
    """
    r = np.asarray(distance, dtype=float)
    return (1.0 - poisson_ratio) * force / (2.0 * np.pi * shear_modulus * r)


def rayleigh_ratio(q):
    """c_R/c_s from the Rayleigh cubic, q = (c_s/c_p)² = (1 - 2ν) / (2(1 - ν)) [-]."""
    roots = np.roots([1.0, -8.0, 24.0 - 16.0 * q, -16.0 * (1.0 - q)])
    x = [z.real for z in roots if abs(z.imag) < 1e-9 and 0.0 < z.real < 1.0]
    if len(x) != 1:
        raise ValueError(f"expected one Rayleigh root in (0, 1) for q = {q}, got {x}")
    return math.sqrt(x[0])


def rayleigh_speed(shear_velocity, compression_velocity):
    """Rayleigh-wave velocity c_R [m/s] of a homogeneous elastic half-space."""
    return shear_velocity * rayleigh_ratio((shear_velocity / compression_velocity) ** 2)
