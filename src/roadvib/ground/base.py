"""The propagator contract: one point-load Green's function, moving loads for free.

Every ground model -- far field, exact half-space, layered, axisymmetric and 3-D finite
elements -- keeps the same contract, tested for all five in ``tests/test_propagators.py``:

- :meth:`Propagator.green_zz` (distance [m], frequency [Hz]) -> complex vertical surface
  displacement per unit vertical point force [m/N], e^{+iωt}, positive along the force,
  conjugate at negative frequencies;
- :attr:`Propagator.distance_range` and :attr:`Propagator.frequency_range`: what
  ``green_zz`` answers; outside them it raises ``ValueError`` naming the value, the limit
  and the remedy (:meth:`Propagator.check_green_inputs`);
- :meth:`Propagator.response` (loads, receivers, ``frequency_max``, ``taper_time``,
  ``progress``) -> :class:`GroundMotion`, up positive. The superposition models (all but
  the 3-D FEM, which moves the loads through its mesh in time) also take the
  :data:`SUPERPOSITION_OPTIONS` of :func:`roadvib.ground.site.moving_load_response`. An
  unknown option is a ``TypeError`` that names it, for every model.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import numpy.typing as npt

from roadvib import _checks

if TYPE_CHECKING:
    from roadvib.ground.site import Site
    from roadvib.loads import MovingLoads
    from roadvib.motion import GroundMotion

__all__ = [
    "RESPONSE_OPTIONS",
    "SITE_OPTIONS",
    "SUPERPOSITION_OPTIONS",
    "DispersionCurve",
    "Propagator",
    "check_response_options",
    "dispersion_mode",
]

#: Keyword options of ``response`` that every propagator takes.
RESPONSE_OPTIONS = ("frequency_max", "taper_time", "progress")
#: Further options of the superposition of fixed point loads (not the 3-D FEM).
SUPERPOSITION_OPTIONS = (
    "path_spacing",
    "points_per_wavelength",
    "pad_time",
    "exact_distances",
    "points_per_group",
)

#: Options of ``site`` (the superposition options that shape the Green's table).
SITE_OPTIONS = ("path_spacing", "points_per_wavelength", "pad_time", "exact_distances")

#: Default highest frequency of ``response`` [Hz], capped by the model's frequency range.
DEFAULT_FREQUENCY_MAX = 100.0


def check_response_options(
    propagator: object, options: Iterable[str], allowed: Iterable[str]
) -> None:
    """Raise TypeError naming the options of ``response`` that ``propagator`` does not take."""
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        known = ", ".join(sorted({*RESPONSE_OPTIONS, *allowed}))
        raise TypeError(
            f"{type(propagator).__name__}.response got unknown option(s) "
            f"{', '.join(map(repr, unknown))}; it takes: {known}"
        )


class DispersionCurve(NamedTuple):
    """A dispersion curve, named as disba's (``DispersionCurve(period, velocity, mode, wave,
    type)``), by frequency: ``f, c, mode, wave = ground.dispersion(f)``.

    Attributes
    ----------
    frequency : ndarray
        Frequencies [Hz].
    phase_velocity : ndarray
        Phase velocity of the mode at each frequency [m/s]; NaN where it does not exist.
    mode : int
        Mode number, 0 the fundamental.
    wave : str
        ``"rayleigh"``.
    """

    frequency: npt.NDArray[np.float64]
    phase_velocity: npt.NDArray[np.float64]
    mode: int
    wave: str

    @property
    def period(self) -> npt.NDArray[np.float64]:
        """1 / frequency [s] (disba's abscissa)."""
        period: npt.NDArray[np.float64] = 1.0 / np.asarray(self.frequency)
        return period


def dispersion_mode(mode: int, wave: str) -> None:
    """Refuse a mode or wave that roadvib does not compute (the fundamental Rayleigh mode
    only), naming disba for the others."""
    if mode != 0 or wave != "rayleigh":
        raise ValueError(
            f"only the fundamental Rayleigh mode (mode=0, wave='rayleigh') is computed, got "
            f"mode={mode!r}, wave={wave!r}: disba gives higher modes and Love waves"
        )


class Propagator(abc.ABC):
    """Base class of the ground models (far field, half-space, layered, FEM)."""

    @abc.abstractmethod
    def green_zz(
        self, distance: npt.ArrayLike, frequency: npt.ArrayLike
    ) -> npt.NDArray[np.complex128]:
        """Vertical surface displacement per unit vertical surface point force [m/N].

        Parameters
        ----------
        distance : array_like
            Horizontal distance from the load [m], inside :attr:`distance_range`.
        frequency : array_like
            Frequency [Hz], |f| inside :attr:`frequency_range`; broadcast against
            ``distance`` with numpy rules. Negative frequencies give the complex conjugate.

        Returns
        -------
        ndarray of complex
            Complex FRF, time convention e^{+iωt}, positive in the direction of the force.
        """

    @property
    def distance_range(self) -> tuple[float, float]:
        """Distances that ``green_zz`` answers [m]: (lower, exclusive; upper, inclusive)."""
        return (0.0, math.inf)

    @property
    def frequency_range(self) -> tuple[float, float]:
        """Frequencies |f| that ``green_zz`` answers [Hz], both ends inclusive."""
        return (0.0, math.inf)

    def distance_remedy(self, distance: float) -> str:
        """What to do about a distance [m] beyond :attr:`distance_range` (message text)."""
        return "move the receivers closer"

    def frequency_remedy(self, frequency: float) -> str:
        """What to do about a frequency [Hz] above :attr:`frequency_range` (message text)."""
        return "lower the frequencies asked"

    def check_green_inputs(
        self, distance: npt.ArrayLike, frequency: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Broadcast ``green_zz``'s inputs and check them against the ranges.

        Returns
        -------
        distance, frequency : ndarray
            Broadcast float arrays [m], [Hz].

        Raises
        ------
        ValueError
            A value that is not finite or lies outside :attr:`distance_range` /
            :attr:`frequency_range`, with the limit and the remedy.
        """
        d = np.asarray(_checks.finite("distance", distance, "m"), dtype=float)
        f = np.asarray(_checks.finite("frequency", frequency, "Hz"), dtype=float)
        d, f = np.broadcast_arrays(d, f)
        d_lo, d_hi = self.distance_range
        if np.any(d <= d_lo):
            bad = float(d[d <= d_lo].ravel()[0])
            raise ValueError(
                f"distance must be > {d_lo:g} m (a receiver on the load point is singular), "
                f"got {bad:g} m; move the receiver off the load path"
            )
        tol = 1 + 1e-12
        if np.any(d > d_hi * tol):
            bad = float(d.max())
            raise ValueError(
                f"distance must be <= {d_hi:g} m ({type(self).__name__}'s range), got "
                f"{bad:.4g} m; {self.distance_remedy(bad)}"
            )
        f_lo, f_hi = self.frequency_range
        fa = np.abs(f)
        if np.any(fa > f_hi * tol) or np.any(fa < f_lo / tol):
            bad = float(fa.max()) if np.any(fa > f_hi * tol) else float(fa.min())
            raise ValueError(
                f"|frequency| must be in [{f_lo:g}, {f_hi:g}] Hz ({type(self).__name__}'s "
                f"range), got {bad:g} Hz; {self.frequency_remedy(bad)}"
            )
        return d, f

    @property
    def slowest_wave_velocity(self) -> float | None:
        """Slowest significant wave velocity [m/s], used for spacing and padding rules.

        ``None`` when unknown; then ``response`` needs ``path_spacing`` and ``pad_time``.
        """
        return None

    def _response_frequency_max(self, frequency_max: float | None) -> float:
        """The band limit of ``response`` [Hz]: as asked (within the model's range), or
        the default 100 Hz capped by the model's range."""
        f_hi = self.frequency_range[1]
        if frequency_max is None:
            return min(DEFAULT_FREQUENCY_MAX, f_hi)
        f = _checks.positive("frequency_max", frequency_max, "Hz")
        if f > f_hi * (1 + 1e-9):
            raise ValueError(
                f"frequency_max must be <= {f_hi:g} Hz ({type(self).__name__}'s range), got "
                f"{f:g} Hz; {self.frequency_remedy(f)}"
            )
        return f

    def site(
        self,
        loads: MovingLoads | npt.ArrayLike | None = None,
        receivers: npt.ArrayLike | None = None,
        *,
        speed: float | None = None,
        sampling_rate: float | None = None,
        duration: float | None = None,
        x_range: tuple[float, float] | None = None,
        wheel_lines: Sequence[float] | None = None,
        front_start: float | None = None,
        frequency_max: float | None = None,
        progress: Callable[[int, int], object] | None = None,
        **options: Any,
    ) -> Site:
        """The site operator: the Green's table of these receivers, wheel lines and
        kinematics, computed once; ``site.response(loads)`` then answers any loads that
        fit it (:class:`roadvib.ground.site.Site`).

        Two forms:

        - ``site(loads, receivers)``: the geometry from a :class:`~roadvib.loads.MovingLoads`
          -- its speed, sampling rate, duration, x range, wheel lines and front-axle start --
          as :meth:`response` takes it, so ``site(loads, receivers).response(loads)`` equals
          ``response(loads, receivers)`` to round-off. ``duration``, ``x_range`` and
          ``wheel_lines`` may widen the site for longer loads of the same kinematics;
          ``speed`` and ``sampling_rate`` are the loads' own (giving them is a TypeError).
        - ``site(receivers, speed=..., sampling_rate=..., duration=..., x_range=...)``: the
          geometry given value by value (keyword-only), without loads.

        Parameters
        ----------
        loads : roadvib.loads.MovingLoads, optional
            The loads whose geometry the site takes (first form). In the second form the
            first argument is ``receivers``.
        receivers : array_like, shape (n, 2)
            Surface receiver positions (x, y) [m].
        speed : float
            Vehicle speed [m/s] (second form only).
        sampling_rate : float
            Sampling rate of the loads [Hz] (second form only).
        duration : float
            Longest load record to answer [s]; default the loads' (first form).
        x_range : (float, float)
            Smallest and largest load position [m]; default the loads' (first form).
        wheel_lines : sequence of float
            Lateral positions of the load lines [m]; default the loads'
            (:attr:`~roadvib.loads.MovingLoads.wheel_lines`), or (0,) in the second form.
        front_start : float, optional
            The front axle's first position [m] (aligns the path grid with it, as
            :meth:`response` does for its loads); default the loads' (first form).
        frequency_max : float, optional
            Highest frequency propagated [Hz] (as for :meth:`response`).
        progress : callable, optional
            ``progress(done, total)`` while the Green's functions are evaluated.
        **options
            The :data:`SUPERPOSITION_OPTIONS` but ``points_per_group`` (a response option).

        Warns
        -----
        CostWarning
            Loads that run far beyond the receivers' reach, as :meth:`response`
            (:func:`roadvib.loads.warn_unwindowed`).

        Notes
        -----
        Memory: ``site.nbytes``, known beforehand from
        :func:`roadvib.ground.site.site_geometry` (``table_bytes``).
        """
        from roadvib.ground.site import build_site, geometry_of_loads, site_geometry
        from roadvib.loads import MovingLoads, warn_unwindowed

        check_response_options(self, options, SITE_OPTIONS)
        f_max = self._response_frequency_max(frequency_max)
        if isinstance(loads, MovingLoads):
            if receivers is None:
                raise TypeError("site(loads, receivers) needs the receivers (n, 2) [m]")
            given = [
                n for n, v in (("speed", speed), ("sampling_rate", sampling_rate)) if v is not None
            ]
            if given:
                raise TypeError(
                    f"site(loads, receivers) takes {' and '.join(given)} from the loads "
                    f"({loads.speed:g} m/s, {loads.sampling_rate:g} Hz): leave "
                    f"{'them' if len(given) > 1 else 'it'} out, or call site(receivers, "
                    "speed=..., sampling_rate=..., ...) without loads"
                )
            warn_unwindowed(loads, receivers, "site")
            geometry = geometry_of_loads(
                self,
                loads,
                receivers,
                f_max,
                duration=duration,
                x_range=x_range,
                wheel_lines=wheel_lines,
                front_start=front_start,
                **options,
            )
            return build_site(geometry, progress=progress)
        if loads is not None and receivers is not None:
            raise TypeError(
                "site(loads, receivers) needs a MovingLoads first, got "
                f"{type(loads).__name__}; without loads call site(receivers, speed=..., "
                "sampling_rate=..., duration=..., x_range=...)"
            )
        receivers = loads if receivers is None else receivers
        needed = (
            ("receivers", receivers),
            ("speed", speed),
            ("sampling_rate", sampling_rate),
            ("duration", duration),
            ("x_range", x_range),
        )
        missing = [n for n, v in needed if v is None]
        if (
            missing
            or receivers is None
            or speed is None
            or sampling_rate is None
            or duration is None
            or x_range is None
        ):
            raise TypeError(
                "site() takes loads and receivers, site(loads, receivers), or receivers and "
                "the geometry, site(receivers, speed=[m/s], sampling_rate=[Hz], "
                f"duration=[s], x_range=([m], [m])); missing: {', '.join(missing)}"
            )
        geometry = site_geometry(
            self,
            receivers,
            speed=speed,
            sampling_rate=sampling_rate,
            duration=duration,
            x_range=x_range,
            wheel_lines=(0.0,) if wheel_lines is None else wheel_lines,
            front_start=front_start,
            frequency_max=f_max,
            **options,
        )
        return build_site(geometry, progress=progress)

    def response(
        self,
        loads: MovingLoads,
        receivers: npt.ArrayLike,
        *,
        frequency_max: float | None = None,
        taper_time: float | None = None,
        progress: Callable[[int, int], object] | None = None,
        **options: Any,
    ) -> GroundMotion:
        """Vertical ground motion at receivers caused by moving axle loads.

        Parameters
        ----------
        loads : roadvib.loads.MovingLoads
            Axle positions [m] and contact forces [N] (pressing down positive).
        receivers : array_like, shape (n, 2)
            Surface receiver positions (x, y) [m].
        frequency_max : float, optional
            Highest frequency propagated [Hz], at most the model's
            ``frequency_range[1]`` and the Nyquist frequency of the loads; default 100 Hz
            (capped by the model's range).
        taper_time : float, optional
            Ramp the contact forces in and out with half Hann windows of this length [s].
        progress : callable, optional
            Called as ``progress(done, total)`` while the expensive part runs.
        **options
            The :data:`SUPERPOSITION_OPTIONS` of
            :func:`roadvib.ground.site.moving_load_response`; anything else is an error.

        Returns
        -------
        GroundMotion
            Displacement [m], velocity [m/s], acceleration [m/s²], **up positive**: a
            downward load pushes the ground down, so its static settlement is negative.

        Warns
        -----
        CostWarning
            Loads that run far beyond the receivers' reach -- a whole pass from
            ``axle_loads``, with its settling distances either side of the road -- cost
            several times the stretch that matters: the warning says how many and the
            ``loads.window(x_start, x_end, ramp_length=...)`` that avoids it
            (:func:`roadvib.loads.warn_unwindowed`). The loads are propagated as given.
        """
        from roadvib.ground.site import moving_load_response

        check_response_options(self, options, SUPERPOSITION_OPTIONS)
        return moving_load_response(
            self,
            loads,
            receivers,
            frequency_max=self._response_frequency_max(frequency_max),
            taper_time=taper_time,
            progress=progress,
            **options,
        )
