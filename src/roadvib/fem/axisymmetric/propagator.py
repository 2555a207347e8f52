"""Axisymmetric finite-element propagator: vertical point load on layered ground.

The paper's §2.2 propagation sub-model: a finite-element model with no special boundary
conditions, the outgoing waves dying out in a damping zone around the physical domain (same
material, damping growing quadratically away from the source, coarser mesh), response by
direct integration in time. The point-load Green's function ``green_zz`` comes from one
impulse response: a smooth Gaussian force pulse on the axis, the surface vertical displacement
recorded, Fourier transformed (e^{+iωt}) and divided by the pulse's transform.

See ``docs/fem.md`` for the formulation, mesh and damping-zone rules and the validation.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Callable, Sequence

import numpy as np
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from roadvib import _checks
from roadvib.fem import damping, integrate, pulse
from roadvib.fem.axisymmetric.assembly import AxisymmetricSystem, assemble
from roadvib.fem.axisymmetric.mesh import AxisymmetricMesh, build_mesh, mesh_coordinates
from roadvib.fem.pulse import GaussianPulseSource, ImpulseResponse
from roadvib.ground.base import Propagator
from roadvib.ground.material import Layer, Material
from roadvib.progress import bar as progress_bar

__all__ = [
    "AxisymmetricFEM",
    "available_memory",
    "estimate_memory",
]

logger = logging.getLogger(__name__)

#: Newmark time steps per period of frequency_max (accuracy-limited, see ``time_step``)
NEWMARK_STEPS_PER_PERIOD_FMAX = 80.0
#: measured cost of one Newmark step (sparse LU solve) over one explicit step (mat-vec)
NEWMARK_COST_RATIO = 10.0
#: peak memory of mesh, basis and assembly per node [B]: tracemalloc measured 6.3-6.6 kB per
#: node (6 000 - 34 000 nodes, docs/fem.md); 8 kB leaves a margin
ASSEMBLY_BYTES_PER_NODE = 8.0e3
#: default share of the available memory a model may plan to use [-]
MEMORY_FRACTION = 0.75
# Run-time planning on the 2-core CI machine class: the explicit step (one mat-vec) 3e7
# dof-steps/s and set-up (mesh, assembly, Lanczos) 0.12 ms per node, from the FRF benchmark
# of docs/fem.md (91 k nodes, 181 k dofs x 5180 steps: 34.4 s integration, 10.2 s set-up)
# and benchmarks/bench_plan.py (the bus scenario at 25 and 40 Hz, 11.5 k and 21.2 k nodes:
# 1.2 and 4.1 s of CPU against 3.2 and 6.6 s planned: the element bound's step count errs
# high); the earlier 5e6 dof-steps/s and 0.4 ms per node (before the one-mat-vec step) made
# these runs 4-8x too long. A Newmark step costs 12 ms plus the LU factors' entries
# (``estimate_memory``'s profile bound) at 3e8/s: measured 19-21 ms at 3-4 k nodes, 76 ms at
# 24 k nodes (the case study at 30 Hz: 3713 steps in 283 s).
EXPLICIT_DOFS_PER_SECOND = 3.0e7
NEWMARK_STEP_OVERHEAD = 0.012
NEWMARK_LU_ENTRIES_PER_SECOND = 3.0e8
SETUP_SECONDS_PER_NODE = 1.2e-4


def available_memory() -> float:
    """Physical memory currently available [B] (``os.sysconf``; total if unknown)."""
    page = os.sysconf("SC_PAGE_SIZE")
    try:
        pages = os.sysconf("SC_AVPHYS_PAGES")
    except (ValueError, OSError):  # pragma: no cover - not on Linux
        pages = os.sysconf("SC_PHYS_PAGES")
    return float(page * pages)


def estimate_memory(
    n_r: int, n_z: int, n_records: int, *, newmark: bool = False
) -> dict[str, float]:
    """Planned peak memory [B] of an axisymmetric run, from the mesh size alone.

    Parameters
    ----------
    n_r, n_z : int
        Nodes along r and z [-].
    n_records : int
        Stored time samples [-].
    newmark : bool
        Include the sparse LU factors of the Newmark scheme.

    Returns
    -------
    dict
        ``nodes``, ``dofs`` [-] and the bytes of ``assembly`` (mesh, basis, COO triplets,
        K, βK, M), ``vectors`` (state vectors of the time loop), ``records`` (surface
        history and its copy), ``lu`` (banded-profile upper bound of the L and U factors:
        bandwidth 2 min(n_r, n_z) dofs, 12 B per stored entry) and ``total``.
    """
    nodes = n_r * n_z
    dofs = 2 * nodes
    out = {
        "nodes": float(nodes),
        "dofs": float(dofs),
        "assembly": ASSEMBLY_BYTES_PER_NODE * nodes,
        "vectors": 12 * 8.0 * dofs,
        "records": 2 * 8.0 * n_records * n_r,
        "lu": 2 * 12.0 * dofs * 2 * min(n_r, n_z) if newmark else 0.0,
    }
    out["total"] = out["assembly"] + out["vectors"] + out["records"] + out["lu"]
    return out


class AxisymmetricFEM(GaussianPulseSource, Propagator):
    """Axisymmetric FE model of layered ground under a vertical point load on the axis.

    A :class:`roadvib.ground.Propagator`: ``response(loads, receivers)`` superposes this
    model's ``green_zz`` along the wheel path (valid for horizontally layered ground), so
    every receiver--path distance must lie within ``radius``.

    Parameters
    ----------
    layers : sequence of Layer
        Horizontal layers from the surface down (pavement courses, soil strata); may be empty.
    halfspace : Material
        The deep layer, modelled as a thick layer down to the bottom damping zone.
    frequency_max : float
        Highest frequency asked [Hz]; sets the element size and the pulse.
    radius : float
        Radius of the physical (undamped) domain [m]; ``green_zz`` answers up to it.
    depth : float, optional
        Depth of the physical domain [m]; default max(total layer thickness + 1 element,
        radius / 2).
    elements_per_wavelength : float
        Elements per shortest Rayleigh wavelength c_R/frequency_max [-]. Default 12 (convergence
        study in ``docs/fem.md``: λ/4 gives errors of tens of percent, λ/8 a few percent).
    frequency_min : float, optional
        Lowest frequency of interest [Hz]; sets the damping zone's thickness. Default f_max/4.
    damping_zone : bool
        True: damping zone on the outer side and bottom. False: plain fixed boundary at the
        edge of the physical domain (for comparison only; an :class:`~roadvib.AccuracyWarning`
        says so when the model is built).
    zone_wavelengths : float
        Zone thickness L in longest shear wavelengths c_s/frequency_min of the deep layer [-].
        Rule: L = 2 wavelengths (default) keeps the energy reflected by the zone below 1 % of
        the direct wave (measured 0.7 %, against a domain twice as large; 1 wavelength: 4.6 %,
        plain fixed boundary: > 100 %; ``docs/fem.md``).
    zone_attenuation : float
        Target amplitude ratio of a shear wave crossing the zone and back [-]; sets the
        maximum mass-proportional coefficient α_max = 3 c_s ln(1/A) / L.
    damping_band : (float, float), optional
        Frequencies [Hz] at which a hysteretic loss factor η is matched by Rayleigh damping
        (ζ = η/2); default (frequency_min, frequency_max). Kelvin--Voigt materials map exactly to
        β = retardation_time.
    integrator : {"auto", "central_difference", "newmark"}
        Time integration scheme (see :mod:`roadvib.fem.integrate`). ``"auto"`` takes the
        explicit scheme unless its stable step is so small (thin stiff damped pavement
        courses) that Newmark's fewer, ~10x dearer steps cost less.
    courant : float
        Fraction of the stable step used by the explicit scheme [-], in (0, 1].
    time_step : float, optional
        Imposed step [s]; refused above the stable step of the explicit scheme.
    duration : float, optional
        Simulated time [s]; default: pulse + twice the Rayleigh travel time to the edge.
    memory_limit : float, optional
        Largest planned peak memory [B]; default 75 % of the memory available now
        (``os.sysconf``). The need is estimated from the mesh size before anything large is
        allocated (:func:`estimate_memory`, attribute ``memory_estimate``); a request above
        the limit raises ValueError naming both.
    progress : bool, optional
        Progress bar with the remaining time over the time steps; default: only when
        stderr is a terminal.

    Raises
    ------
    ValueError
        Invalid parameters, or a planned memory above ``memory_limit``.
    """

    def __init__(
        self,
        layers: Sequence[Layer],
        halfspace: Material,
        frequency_max: float,
        *,
        radius: float = 30.0,
        depth: float | None = None,
        elements_per_wavelength: float = 12.0,
        frequency_min: float | None = None,
        damping_zone: bool = True,
        zone_wavelengths: float = 2.0,
        zone_attenuation: float = 1e-2,
        damping_band: tuple[float, float] | None = None,
        integrator: str = "auto",
        courant: float = 0.9,
        time_step: float | None = None,
        duration: float | None = None,
        memory_limit: float | None = None,
        progress: bool | None = None,
    ) -> None:
        if not isinstance(halfspace, Material):
            raise TypeError(f"halfspace must be a Material, got {type(halfspace).__name__}")
        self.layers = tuple(layers)
        self.halfspace = halfspace
        self.progress = progress
        self.frequency_max = _checks.positive("frequency_max", frequency_max, "Hz")
        self.radius = _checks.positive("radius", radius, "m")
        self.damping_zone = bool(damping_zone)
        zone = damping.zone_parameters(
            self.frequency_max,
            elements_per_wavelength=elements_per_wavelength,
            frequency_min=frequency_min,
            zone_wavelengths=zone_wavelengths,
            zone_attenuation=zone_attenuation,
            damping_band=damping_band,
            courant=courant,
            thin_zone_warning=self.damping_zone,
        )
        self.elements_per_wavelength = zone.elements_per_wavelength
        self.frequency_min = zone.frequency_min
        self.zone_wavelengths = zone.zone_wavelengths
        self.zone_attenuation = zone.zone_attenuation
        self.damping_band = zone.damping_band
        self.courant = zone.courant
        total = sum(layer.thickness for layer in self.layers)
        slowest = min(m.rayleigh_velocity for m in [halfspace, *(x.material for x in self.layers)])
        h = slowest / (self.elements_per_wavelength * self.frequency_max)
        self.depth = max(total + h, 0.5 * self.radius) if depth is None else depth
        self.depth = _checks.positive("depth", self.depth, "m")
        if integrator not in ("auto", "central_difference", "newmark"):
            raise ValueError(
                f"integrator must be 'auto', 'central_difference' or 'newmark', got {integrator!r}"
            )
        self._integrator = integrator
        self._auto_choice: str | None = None
        self._time_step = (
            None if time_step is None else _checks.positive("time_step", time_step, "s")
        )
        self._duration = None if duration is None else _checks.positive("duration", duration, "s")
        self.zone_thickness = zone.zone_thickness(halfspace) if self.damping_zone else 0.0
        if not self.damping_zone:  # said once, for the model, not at every green_zz call
            _checks.warn_user(
                "fixed boundary without damping zone: green_zz includes boundary reflections",
                _checks.AccuracyWarning,
            )
        self.memory_limit = (
            MEMORY_FRACTION * available_memory()
            if memory_limit is None
            else _checks.positive("memory_limit", memory_limit, "B")
        )
        self._coordinates = mesh_coordinates(
            self.layers,
            halfspace,
            frequency_max=self.frequency_max,
            radius=self.radius,
            depth=self.depth,
            elements_per_wavelength=self.elements_per_wavelength,
            zone_thickness=self.zone_thickness,
        )
        self.memory_estimate = self._check_memory(newmark=integrator == "newmark")
        self.mesh: AxisymmetricMesh = build_mesh(
            self.layers,
            halfspace,
            frequency_max=self.frequency_max,
            radius=self.radius,
            depth=self.depth,
            elements_per_wavelength=self.elements_per_wavelength,
            zone_thickness=self.zone_thickness,
        )
        self.timings: dict[str, float] = {}
        self._system: AxisymmetricSystem | None = None
        self._run: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = (
            None
        )
        self._spectra: dict[float, NDArray[np.complex128]] = {}
        self._omega_max: float | None = None

    def _check_memory(self, *, newmark: bool) -> dict[str, float]:
        r, z = self._coordinates
        n_records = math.ceil(self.duration * 10.0 * self.frequency_max) + 2
        est = estimate_memory(r.size, z.size, n_records, newmark=newmark)
        if est["total"] > self.memory_limit:
            raise ValueError(
                f"planned memory {est['total'] / 2**30:.3g} GiB ({est['dofs']:.0f} dofs, "
                f"{r.size} x {z.size} nodes{', Newmark LU' if newmark else ''}) exceeds "
                f"memory_limit = {self.memory_limit / 2**30:.3g} GiB: lower frequency_max, "
                "radius or "
                "elements_per_wavelength, or raise memory_limit"
            )
        return est

    def _element_step_bound(self) -> float:
        """Explicit stable step by the element bound [s], from the mesh alone: each element
        (hr, hz, c_p) of a lumped-mass Q1 mesh has ω_e <= 2 c_p sqrt(1/hr² + 1/hz²), and
        ω_max <= max ω_e (Irons); the stiffness-proportional damping shortens it."""
        r, z = self.mesh.r_nodes, self.mesh.z_nodes
        hr_min = float(np.diff(r).min())
        z_mid = 0.5 * (z[1:] + z[:-1])
        hz = np.diff(z)
        stack = [(layer.thickness, layer.material) for layer in self.layers]
        top, omega = 0.0, 0.0
        for thickness, material in [*stack, (math.inf, self.halfspace)]:
            inside = (z_mid <= top) & (z_mid > top - thickness)
            if np.any(inside):
                h_z = float(hz[inside].min())
                c_p = material.compression_wave_velocity
                omega = max(omega, 2.0 * c_p * math.sqrt(1.0 / hr_min**2 + 1.0 / h_z**2))
            top -= thickness
        _, beta = damping.material_rayleigh(self.mesh.materials, self.damping_band)
        return integrate.stable_time_step(omega, float(beta.max()))

    def estimate(self) -> integrate.RunEstimate:
        """Size, memory and run time of the impulse response behind ``green_zz``, planned
        from the mesh alone (no assembly): the explicit step by the element bound (the
        Lanczos step is longer, so the step count errs high) and the scheme that ``"auto"``
        would pick with it; run time from the throughput measured in
        ``benchmarks/bench_fem_axisymmetric.py`` (rough: ±50 %)."""
        explicit = self.courant * self._element_step_bound()
        newmark_step = 1.0 / (NEWMARK_STEPS_PER_PERIOD_FMAX * self.frequency_max)
        if self._integrator == "auto":
            newmark = explicit * NEWMARK_COST_RATIO < newmark_step
        else:
            newmark = self._integrator == "newmark"
        dt = self._time_step or (newmark_step if newmark else explicit)
        steps = math.ceil(self.duration / dt) + 1
        r, z = self._coordinates
        memory = self._check_memory(newmark=newmark)
        dofs = int(memory["dofs"])
        if newmark:
            per_step = NEWMARK_STEP_OVERHEAD + memory["lu"] / 12.0 / NEWMARK_LU_ENTRIES_PER_SECOND
        else:
            per_step = dofs / EXPLICIT_DOFS_PER_SECOND
        seconds = SETUP_SECONDS_PER_NODE * r.size * z.size + steps * per_step
        scheme = "Newmark" if newmark else "central difference"
        return integrate.RunEstimate(
            f"axisymmetric impulse response ({scheme})",
            r.size * z.size,
            dofs,
            steps,
            dt,
            memory["total"],
            seconds,
        )

    @property
    def slowest_wave_velocity(self) -> float:
        """Slowest Rayleigh velocity of the model's materials [m/s] (spacing and padding)."""
        materials = [self.halfspace, *(layer.material for layer in self.layers)]
        return min(m.rayleigh_velocity for m in materials)

    @property
    def integrator(self) -> str:
        """The scheme used: ``"central_difference"`` or ``"newmark"``."""
        if self._integrator != "auto":
            return self._integrator
        if self._auto_choice is None:  # decided (and logged) once
            explicit = self.courant * self.stable_time_step
            implicit = 1.0 / (NEWMARK_STEPS_PER_PERIOD_FMAX * self.frequency_max)
            self._auto_choice = "central_difference"
            if explicit * NEWMARK_COST_RATIO < implicit:
                logger.info(
                    "explicit step %.3g s is %.0fx below Newmark's %.3g s: using Newmark",
                    explicit,
                    implicit / explicit,
                    implicit,
                )
                self._auto_choice = "newmark"
        return self._auto_choice

    # -- damping ------------------------------------------------------------------------
    def element_damping(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Rayleigh coefficients per element: α [1/s] and β [s].

        Material damping everywhere (Kelvin--Voigt: β = D; hysteretic η: Rayleigh fit over
        ``damping_band``) plus, in the zone, α_max d² with d the normalised depth into it.
        """
        mesh = self.mesh
        mat_alpha, mat_beta = damping.material_rayleigh(mesh.materials, self.damping_band)
        alpha = mat_alpha[mesh.element_material]
        beta = mat_beta[mesh.element_material]
        if self.damping_zone:
            cs = np.array([m.shear_wave_velocity for m in mesh.materials])[mesh.element_material]
            alpha_max = damping.zone_alpha_max(cs, self.zone_attenuation, self.zone_thickness)
            alpha = alpha + alpha_max * mesh.element_zone_depth**2
        return alpha, beta

    # -- system -------------------------------------------------------------------------
    @property
    def system(self) -> AxisymmetricSystem:
        """Assembled matrices (built on first use)."""
        if self._system is None:
            t0 = time.perf_counter()
            alpha, beta = self.element_damping()
            self._system = assemble(self.mesh, alpha, beta)
            self._beta_max = float(beta.max())
            self._beta_uniform = float(beta[0]) if np.all(beta == beta[0]) else None
            self.timings["assembly"] = time.perf_counter() - t0
            logger.info(
                "assembled %d nodes, %d elements, %d free dofs in %.2f s",
                self.mesh.n_nodes,
                self.mesh.n_elements,
                self._system.free.size,
                self.timings["assembly"],
            )
        return self._system

    @property
    def stable_time_step(self) -> float:
        """Stable step of the explicit scheme [s] (Lanczos estimate of ω_max)."""
        if self._omega_max is None:
            t0 = time.perf_counter()
            self._omega_max = integrate.highest_angular_frequency(
                self.system.stiffness, self.system.mass
            )
            self.timings["stable_step"] = time.perf_counter() - t0
        return integrate.stable_time_step(self._omega_max, self._beta_max)

    @property
    def time_step(self) -> float:
        """Step used [s]: imposed, or ``courant`` x stable (explicit), or 1/(20 frequency_max)
        (Newmark: 1/(80 f_max), accuracy-limited: period error (ωΔt)²/12 = 0.05 % at f_max,
        a phase error of 0.03 rad per 10 wavelengths travelled)."""
        if self._time_step is not None:
            if self.integrator == "central_difference" and self._time_step > self.stable_time_step:
                raise ValueError(
                    f"time_step must be <= the stable step {self.stable_time_step:.6g} s of "
                    f"the explicit scheme, got {self._time_step!r} s"
                )
            return self._time_step
        if self.integrator == "central_difference":
            return self.courant * self.stable_time_step
        return 1.0 / (NEWMARK_STEPS_PER_PERIOD_FMAX * self.frequency_max)

    @property
    def duration(self) -> float:
        """Simulated time [s]."""
        if self._duration is not None:
            return self._duration
        slowest = self.slowest_wave_velocity
        return 10.0 * self.pulse_width + 2.0 * (self.radius + self.zone_thickness) / slowest

    # -- time integration (cached) ------------------------------------------------------
    def _load_vector(self) -> NDArray[np.float64]:
        system = self.system
        f = np.zeros(system.free.size)
        axis_node = system.surface_uz[0]
        if system.surface_r[0] != 0.0:  # pragma: no cover - the mesh always starts at r = 0
            raise RuntimeError("no surface node on the axis")
        f[axis_node] = -1.0  # force P down (z up) at the axis node: total force, 2π included
        return f

    def _integrate(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        if self._run is None:
            system = self.system
            dt = self.time_step
            n_steps = math.ceil(self.duration / dt) + 1
            t = np.arange(n_steps, dtype=np.float64) * dt
            force = self.pulse(t)
            if self.integrator == "newmark":
                # "auto" may only now have chosen Newmark: check its LU factors fit
                self.memory_estimate = self._check_memory(newmark=True)
            step: Callable[..., NDArray[np.float64]] = (
                integrate.central_difference
                if self.integrator == "central_difference"
                else integrate.newmark
            )
            # the recorded signal needs only f <= ~2 frequency_max (pulse level 1e-4 there): keep
            # samples at most 1/(10 frequency_max) apart
            every = max(1, int(1.0 / (10.0 * self.frequency_max * dt)))
            # lumped mass for both schemes: measured more accurate than the consistent or
            # the averaged mass for Rayleigh waves on Q1 (docs/fem.md)
            mass = system.mass
            extra: dict[str, float] = {}
            if self.integrator == "central_difference" and self._beta_uniform is not None:
                extra["beta_uniform"] = self._beta_uniform
            t0 = time.perf_counter()
            with progress_bar(
                total=n_steps, description="axisymmetric FEM", unit="step", enabled=self.progress
            ) as bar:
                uz = step(
                    system.stiffness,
                    mass,
                    system.damping_mass,
                    system.damping_stiffness,
                    self._load_vector(),
                    force,
                    dt,
                    n_steps,
                    system.surface_uz,
                    every,
                    progress=bar.update,
                    **extra,
                )
            t = t[::every]
            force = force[::every]
            self.timings["integration"] = time.perf_counter() - t0
            self.timings["n_steps"] = n_steps
            logger.info(
                "%s: %d steps of %.3g s in %.2f s",
                self.integrator,
                n_steps,
                dt,
                self.timings["integration"],
            )
            self._run = (t, force, -uz)  # positive down, along the force
        return self._run

    def impulse_response(self, distances: ArrayLike) -> ImpulseResponse:
        """Time histories of the surface vertical displacement caused by the pulse.

        Parameters
        ----------
        distances : array_like
            Surface distances from the load [m], in [0, radius].

        Returns
        -------
        ImpulseResponse
            Displacement positive along the force, interpolated between surface nodes by
            cubic splines in r.
        """
        d = np.atleast_1d(np.asarray(_checks.finite("distances", distances, "m"), dtype=float))
        self._check_distance(d)
        t, force, uz = self._integrate()
        r, inside = self._spline_nodes(d)
        spline = CubicSpline(r[inside], uz[:, inside], axis=1)
        return ImpulseResponse(time=t, force=force, distance=d, displacement=spline(d))

    def _spline_nodes(
        self, d: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Surface node radii and the mask of those used for interpolation in r.

        The axis node carries the point load (its value is mesh-dependent, the exact field
        is singular there), so splines run over the nodes 0 < r <= radius only.
        """
        r = self.system.surface_r
        inside = (r > 0) & (r <= self.radius * (1 + 1e-12))
        h = r[1]
        if np.any(np.asarray(d) < 2 * h):
            _checks.warn_user(
                f"distances below 2 elements ({2 * h:.3g} m) from the load: the point-load "
                "near field is not resolved there",
                _checks.AccuracyWarning,
            )
        return r, inside

    @property
    def distance_range(self) -> tuple[float, float]:
        """Distances ``green_zz`` answers [m]: (0, radius], the physical domain."""
        return (0.0, self.radius)

    @property
    def frequency_range(self) -> tuple[float, float]:
        """Frequencies ``green_zz`` answers [Hz]: [0, frequency_max] (mesh and pulse limit;
        below ``frequency_min`` the damping zone is thin and a warning says so)."""
        return (0.0, self.frequency_max)

    def distance_remedy(self, distance: float) -> str:
        return f"build the model with radius >= {distance:.4g} m"

    def frequency_remedy(self, frequency: float) -> str:
        return f"build the model with frequency_max >= {frequency:.4g} Hz"

    def _check_distance(self, d: NDArray[np.float64]) -> None:
        limit = self.radius * (1 + 1e-12)
        if np.any(d < 0) or np.any(d > limit):
            bad = float(d[(d < 0) | (d > limit)].ravel()[0])
            remedy = "" if bad < 0 else f"; {self.distance_remedy(bad)}"
            raise ValueError(
                f"distance must be in [0, {self.radius:g}] m (the physical domain), "
                f"got {bad:.4g} m{remedy}"
            )

    # -- frequency domain ---------------------------------------------------------------
    def _spectrum(self, frequencies: NDArray[np.float64]) -> NDArray[np.complex128]:
        """Surface Green's function at the surface nodes, shape (n_surface, nf) [m/N]."""
        t, _, uz = self._integrate()  # cached after the first call
        return pulse.deconvolved_spectra(self._spectra, frequencies, t, uz, self.pulse_spectrum)

    def green_zz(self, distance: ArrayLike, frequency: ArrayLike) -> NDArray[np.complex128]:
        """Vertical surface displacement per unit vertical point force [m/N].

        Parameters
        ----------
        distance : array_like
            Surface distance from the load [m], in (0, radius].
        frequency : array_like
            Frequency [Hz], |f| <= f_max; broadcast against ``distance``. Negative frequencies
            give the complex conjugate (real time signals).

        Returns
        -------
        ndarray of complex
            G_zz, convention e^{+iωt}, positive along the force.
        """
        d, f = self.check_green_inputs(distance, frequency)
        fa = damping.check_frequency_band(f, self.frequency_max, self.frequency_min)
        out = np.empty(d.shape, dtype=complex)
        if d.size == 0:
            return out
        uf, inverse = np.unique(fa.ravel(), return_inverse=True)
        r, inside = self._spline_nodes(d)
        spec = self._spectrum(uf)[inside]
        spline = CubicSpline(r[inside], spec, axis=0)
        # evaluate piece k of the spline of column j at every (distance, frequency) pair at
        # once: O(pairs) work and memory, whatever the number of distinct frequencies
        flat_d = d.ravel()
        knots = spline.x
        piece = np.clip(np.searchsorted(knots, flat_d, side="right") - 1, 0, knots.size - 2)
        dx = flat_d - knots[piece]
        c = spline.c  # (4, n_pieces, n_frequencies), highest power first
        flat = c[0, piece, inverse]
        for order in (1, 2, 3):
            flat = flat * dx + c[order, piece, inverse]
        flat = np.where(f.ravel() < 0, np.conj(flat), flat)
        out[...] = flat.reshape(d.shape)
        return out

    def static_green_zz(self, distance: ArrayLike) -> NDArray[np.float64]:
        """Static vertical surface displacement per unit force [m/N] (sparse direct solve
        of K u = f on the whole mesh, clamped at its outer edge)."""
        d = np.asarray(_checks.finite("distance", distance, "m"), dtype=float)
        self._check_distance(d)
        system = self.system
        u = spla.spsolve(system.stiffness.tocsc(), self._load_vector())
        r, inside = self._spline_nodes(d)
        spline = CubicSpline(r[inside], -u[system.surface_uz][inside])
        static: NDArray[np.float64] = spline(d)
        return static
