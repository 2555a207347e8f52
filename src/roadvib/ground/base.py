"""The propagator interface: one point-load Green's function, moving loads for free.

Every ground model implements :meth:`Propagator.green_zz`; :meth:`Propagator.response`
turns it into time histories at receivers for moving axle loads by superposition of fixed
point loads (:func:`roadvib.ground.moving.moving_load_response`). So a finite element model
that can give the point-load FRF gets moving loads without any further code.
"""

from __future__ import annotations

import abc
import os
import sys
import warnings

import numpy as np

__all__ = ["Propagator"]

_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def warn_user(message: str) -> None:
    """Issue a UserWarning attributed to the first caller outside roadvib."""
    level, frame = 2, sys._getframe(1)
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE_DIR):
        frame = frame.f_back
        level += 1
    warnings.warn(message, UserWarning, stacklevel=level)


class Propagator(abc.ABC):
    """Base class of the ground models (far field, half-space, layered, FEM)."""

    @abc.abstractmethod
    def green_zz(self, distance, frequency) -> np.ndarray:
        """Vertical surface displacement per unit vertical surface point force [m/N].

        Parameters
        ----------
        distance : array_like
            Horizontal distance from the load [m], > 0.
        frequency : array_like
            Frequency [Hz]; broadcast against ``distance`` with numpy rules.

        Returns
        -------
        ndarray of complex
            Complex FRF, time convention e^{+iωt}, positive in the direction of the force.
        """

    @property
    def slowest_wave_velocity(self) -> float | None:
        """Slowest significant wave velocity [m/s], used for spacing and padding rules.

        ``None`` when unknown; then ``response`` needs ``path_spacing`` and ``pad_time``.
        """
        return None

    def response(self, loads, receivers, **options):
        """Vertical ground motion at receivers caused by moving axle loads.

        Parameters
        ----------
        loads : roadvib.loads.MovingLoads
            Axle positions [m] and contact forces [N] (pressing down positive).
        receivers : array_like, shape (n, 2)
            Surface receiver positions (x, y) [m].
        **options
            Passed on to :func:`roadvib.ground.moving.moving_load_response`.

        Returns
        -------
        GroundMotion
            Displacement [m], velocity [m/s], acceleration [m/s²], **up positive**: a
            downward load pushes the ground down, so its static settlement is negative.
        """
        from roadvib.ground.moving import moving_load_response

        return moving_load_response(self, loads, receivers, **options)
