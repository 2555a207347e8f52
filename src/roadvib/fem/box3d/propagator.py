"""3-D finite-element propagator: moving axle loads on pavement and soil (paper §2.3, §3).

The paper's headline model: the axle loads of the vehicle model are *moved across* a 3-D
finite-element model of pavement and soil and the response is recorded at fixed points,
because the excitation of a singular irregularity is transient. Built on the findings of the
axisymmetric study (``docs/fem.md``): trilinear hexahedra with lumped mass, 12 elements per
Rayleigh wavelength at frequency_max, a damping zone (mass-proportional damping growing
quadratically, thickness one shear wavelength at ``frequency_min``, α_max = 3 c_s ln(1/A)/L),
explicit time steps at the soil's stable step -- with the thin stiff pavement courses, which
would shrink that step ~70-fold, integrated implicitly in the same Newmark step
(implicit-explicit partition, :mod:`roadvib.fem.box3d.model`).

- :meth:`FEM3D.response` integrates the moving-load problem in time: each axle's contact
  force is shared between the nodes of the loaded surface element with the bilinear shape
  functions at its current position (the resultant and its point of application are exact at
  every step), the vertical motion at receivers is interpolated the same way.
- :meth:`FEM3D.green_zz` is the point-load FRF from one impulse response on a quarter model
  (symmetry planes x = 0 and y = 0 through the load), as in the axisymmetric model.

See ``docs/fem3d.md``.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np
import numpy.typing as npt
from scipy.interpolate import CubicSpline

from roadvib import _checks
from roadvib.fem import damping, integrate, pulse
from roadvib.fem.box3d.assembly import cell_partition, estimate_memory, factor_bytes
from roadvib.fem.box3d.mesh import BoxMesh, Trench, build_box_mesh, same_mesh
from roadvib.fem.box3d.model import BoxModel
from roadvib.fem.box3d.moving import (
    axle_nodal_forces,
    lowpass,
    march_moving_loads,
    symmetric_half,
)
from roadvib.fem.pulse import GaussianPulseSource, ImpulseResponse
from roadvib.ground.base import SUPERPOSITION_OPTIONS, Propagator, check_response_options
from roadvib.ground.material import Layer, Material
from roadvib.motion import GroundMotion
from roadvib.progress import bar as progress_bar

if TYPE_CHECKING:
    from roadvib.loads import MovingLoads

__all__ = ["FEM3D"]

logger = logging.getLogger(__name__)

# Run-time planning on an idle 2-core machine (planned_seconds): per step an overhead, the
# explicit kernel's dofs and the slab factor's streamed bytes; the set-up per node and per
# byte of factor. Fitted on the idle machine to benchmarks/bench_fem3d_step.py on the case
# study at 8 Hz (40 m approach) and 30 Hz after issue 29's round 4 (docs/performance.md):
# the corrector and predictor ran at 105-125 M dof-updates/s, the solve streamed L at
# 19-21 GB/s of planned factor bytes, the march's own work beside them 1.0-1.8 ms a step,
# the set-up 15.0 s (224 k nodes, 488 MB of factors) and 30.9 s (894 k nodes, 353 MB).
STEP_OVERHEAD = 1.4e-3
DOF_UPDATES_PER_SECOND = 1.15e8
SLAB_BYTES_PER_SECOND = 2.0e10
#: Bytes a solve streams per byte of ``factor_bytes`` (SuperLU's L + U, 12 B an entry): L
#: in relaxed supernodes, twice a solve, 8.2 B an entry (8 Hz case study), ``fem/box3d/slab.py``.
FACTOR_STREAM_RATIO = 8.2 / 12.0
#: Set-up (mesh, tables, sparse matrices, Lanczos) per node [s] and the factorisation per
#: byte of ``factor_bytes`` [s/B].
SETUP_SECONDS_PER_NODE = 2.7e-5
SETUP_SECONDS_PER_FACTOR_BYTE = 1.8e-8


def planned_setup_seconds(nodes: int, implicit_dofs: int, implicit_columns: int) -> float:
    """Planned set-up of a model [s]: per node, and per byte of the slab's planned factor
    (:func:`~roadvib.fem.box3d.assembly.factor_bytes`)."""
    factor = factor_bytes(implicit_dofs, implicit_columns)
    return SETUP_SECONDS_PER_NODE * nodes + SETUP_SECONDS_PER_FACTOR_BYTE * factor


def planned_seconds(nodes: int, steps: int, implicit_dofs: int, implicit_columns: int) -> float:
    """Planned wall time of a moving-load run [s]: the set-up
    (:func:`planned_setup_seconds`), and per step the overhead, the explicit kernel over 3
    ``nodes`` dofs and the slab factor's bytes streamed
    (:func:`~roadvib.fem.box3d.assembly.factor_bytes` times ``FACTOR_STREAM_RATIO``)."""
    slab = FACTOR_STREAM_RATIO * factor_bytes(implicit_dofs, implicit_columns)
    step = STEP_OVERHEAD + 3 * nodes / DOF_UPDATES_PER_SECOND + slab / SLAB_BYTES_PER_SECOND
    return planned_setup_seconds(nodes, implicit_dofs, implicit_columns) + steps * step


class FEM3D(GaussianPulseSource, Propagator):
    """3-D FE model of pavement and soil under moving axle loads (paper §2.3, §3).

    A :class:`roadvib.ground.Propagator`. ``response(loads, receivers)`` moves the axle
    loads across a box model in the time domain (symmetry plane on the road axis y = 0 by
    default: the wheel track must then lie on the axis); ``green_zz(distance, frequency)``
    is the FRF of a vertical point load on the road axis at distance ``distance`` across
    the road, from an impulse response on a quarter model.

    Parameters
    ----------
    layers : sequence of Layer
        Layers from the surface down (pavement courses first, then soil strata).
    halfspace : Material
        The deep layer, modelled down to the bottom damping zone.
    frequency_max : float
        Highest frequency [Hz]; sets the element size.
    pavement_layers : int
        How many of the top layers are pavement courses ending at ``pavement_half_width``.
    pavement_half_width : float, optional
        Road axis to shoulder [m]; None: laterally uniform layers.
    trench : Trench, optional
        Trench parallel to the road (open or filled), on the side y > 0.
    x_range : (float, float), optional
        Physical extent along the road [m] for ``response``; default: the loaded path and
        the receivers plus two elements.
    y_max : float, optional
        Physical extent across the road [m] for ``response``; default: the farthest
        receiver (and trench, shoulder) plus two elements.
    depth : float, optional
        Physical depth [m]; default max(layers + 2 elements, y_max / 2, 4 m).
    radius : float
        Physical extent of the quarter model of ``green_zz`` [m]; it answers up to it.
    symmetric : bool
        Use the symmetry plane y = 0 in ``response`` (halves the cost).
    elements_per_wavelength : float
        Elements per Rayleigh wavelength at frequency_max [-] (default 12, ``docs/fem.md``).
    frequency_min : float, optional
        Lowest frequency of interest [Hz]; sets the damping zone thickness. Default frequency_max/4.
    zone_wavelengths, zone_attenuation : float
        Zone thickness in shear wavelengths at ``frequency_min`` [-], target round-trip
        amplitude ratio [-] (α_max = 3 c_s ln(1/A) / L).
    damping_band : (float, float), optional
        Frequencies [Hz] where a hysteretic loss factor is matched by Rayleigh damping;
        default (frequency_min, frequency_max). Kelvin--Voigt materials map exactly to β = D.
    max_damping_xi : float
        Cap on ξ = β ω_e / 2 per explicit element class [-]: where material stiffness-
        proportional damping would shrink the explicit step by more than (sqrt(1+ξ²)-ξ),
        β is capped there and the damping lost is restored as mass-proportional damping
        matched at the band's geometric mean (logged). Implicit cells keep their β.
    courant : float
        Fraction of the explicit part's stable step used [-].
    implicit_below : float
        Cross-section cells whose explicit step bound is below this fraction of the bulk
        soil's (volume-weighted median) are integrated implicitly (thin stiff courses; see
        :mod:`roadvib.fem.box3d.model`) [-]; 0 integrates every element explicitly.
    implicit_element : {"incompatible", "trilinear"}
        Element of the implicit cells: Wilson's incompatible-mode box (default; a pavement
        course one element thick bends without locking) or the trilinear box.
    min_elements_per_layer : int
        Elements across each layer at least (default 1: thin pavement courses are one
        element thick, which keeps the implicit slab small; against the layered solution,
        one and two elements per course differ by < 1 % of G_zz, ``docs/fem3d.md``).
    memory_limit : float
        Refuse runs estimated above this [B] (default 8 GB).
    progress : bool, optional
        Progress bar over the time steps; default: only when stderr is a terminal.
    """

    def __init__(
        self,
        layers: Sequence[Layer],
        halfspace: Material,
        frequency_max: float,
        *,
        pavement_layers: int = 0,
        pavement_half_width: float | None = None,
        trench: Trench | None = None,
        x_range: tuple[float, float] | None = None,
        y_max: float | None = None,
        depth: float | None = None,
        radius: float = 15.0,
        symmetric: bool = True,
        elements_per_wavelength: float = 12.0,
        frequency_min: float | None = None,
        zone_wavelengths: float = 1.0,
        zone_attenuation: float = 1e-2,
        damping_band: tuple[float, float] | None = None,
        max_damping_xi: float = 1.0,
        courant: float = 0.9,
        implicit_below: float = 0.5,
        implicit_element: str = "incompatible",
        min_elements_per_layer: int = 1,
        memory_limit: float = 8e9,
        progress: bool | None = None,
    ):
        if not isinstance(halfspace, Material):
            raise TypeError(f"halfspace must be a Material, got {type(halfspace).__name__}")
        self.layers = tuple(layers)
        self.halfspace = halfspace
        self.frequency_max = _checks.positive("frequency_max", frequency_max, "Hz")
        self.pavement_layers = int(pavement_layers)
        self.pavement_half_width = pavement_half_width
        self.trench = trench
        self.x_range = x_range
        self.y_max = None if y_max is None else _checks.positive("y_max", y_max, "m")
        self._depth = None if depth is None else _checks.positive("depth", depth, "m")
        self.radius = _checks.positive("radius", radius, "m")
        self.symmetric = bool(symmetric)
        zone = damping.zone_parameters(
            self.frequency_max,
            elements_per_wavelength=elements_per_wavelength,
            frequency_min=frequency_min,
            zone_wavelengths=zone_wavelengths,
            zone_attenuation=zone_attenuation,
            damping_band=damping_band,
            courant=courant,
        )
        self.elements_per_wavelength = zone.elements_per_wavelength
        self.frequency_min = zone.frequency_min
        self.zone_wavelengths = zone.zone_wavelengths
        self.zone_attenuation = zone.zone_attenuation
        self.damping_band = zone.damping_band
        self.courant = zone.courant
        self.max_damping_xi = _checks.positive("max_damping_xi", max_damping_xi, "-")
        self.implicit_below = _checks.in_range("implicit_below", implicit_below, 0.0, 1.0, "-")
        if implicit_element not in ("incompatible", "trilinear"):
            raise ValueError(
                f"implicit_element must be 'incompatible' or 'trilinear', got {implicit_element!r}"
            )
        self.implicit_element = implicit_element
        self.min_elements_per_layer = int(min_elements_per_layer)
        self.memory_limit = _checks.positive("memory_limit", memory_limit, "B")
        self.progress = progress
        self.zone_thickness = zone.zone_thickness(halfspace)
        self.timings: dict[str, float] = {}
        self._impulse = None
        self._spectra: dict[float, np.ndarray] = {}
        self._impulse_model: BoxModel | None = None
        self._response_cache: tuple[tuple, BoxModel] | None = None

    def __repr__(self):
        return (
            f"FEM3D(layers={len(self.layers)}, halfspace={self.halfspace!r}, "
            f"frequency_max={self.frequency_max:g}, "
            f"pavement_half_width={self.pavement_half_width!r}, trench={self.trench!r})"
        )

    # -- geometry and damping -----------------------------------------------------------
    @property
    def _materials(self):
        mats = [self.halfspace, *(layer.material for layer in self.layers)]
        if self.trench is not None and self.trench.fill is not None:
            mats.append(self.trench.fill)
        return mats

    @property
    def slowest_wave_velocity(self) -> float:
        """Slowest Rayleigh velocity of the model's materials [m/s]."""
        return min(m.rayleigh_velocity for m in self._materials)

    @property
    def element_size(self) -> float:
        """Horizontal element size in the physical domain [m]."""
        return self.slowest_wave_velocity / (self.elements_per_wavelength * self.frequency_max)

    def _depth_for(self, extent):
        total = sum(layer.thickness for layer in self.layers)
        if self._depth is not None:
            return self._depth
        deep = max(total + 2 * self.element_size, 0.5 * extent, 4.0)
        if self.trench is not None:
            deep = max(deep, self.trench.depth + 2 * self.element_size)
        return deep

    def build_mesh(
        self,
        x_range: tuple[float, float],
        y_max: float,
        *,
        symmetric_x: bool = False,
        symmetric_y: bool = True,
    ) -> BoxMesh:
        """The box mesh of this model for a physical domain [m]."""
        return build_box_mesh(
            self.layers,
            self.halfspace,
            frequency_max=self.frequency_max,
            x_range=x_range,
            y_max=y_max,
            depth=self._depth_for(max(y_max, x_range[1] - x_range[0]) if symmetric_x else y_max),
            elements_per_wavelength=self.elements_per_wavelength,
            zone_thickness=self.zone_thickness,
            pavement_layers=self.pavement_layers,
            pavement_half_width=self.pavement_half_width,
            trench=self.trench,
            symmetric_x=symmetric_x,
            symmetric_y=symmetric_y,
            min_elements_per_layer=self.min_elements_per_layer,
        )

    def material_damping(self, mesh: BoxMesh):
        """Rayleigh α [1/s], β [s] and zone α_max [1/s] of each material of ``mesh``."""
        alpha, beta = damping.material_rayleigh(mesh.materials, self.damping_band)
        cs = np.array([m.shear_wave_velocity for m in mesh.materials])
        zone_max = damping.zone_alpha_max(cs, self.zone_attenuation, self.zone_thickness)
        return alpha, beta, zone_max

    def box_model(self, mesh: BoxMesh) -> BoxModel:
        """The assembled implicit-explicit model of ``mesh``."""
        alpha, beta, zone_max = self.material_damping(mesh)
        return BoxModel(
            mesh,
            alpha,
            beta,
            zone_max,
            courant=self.courant,
            memory_limit=self.memory_limit,
            max_damping_xi=self.max_damping_xi,
            band_omega=2 * math.pi * math.sqrt(self.damping_band[0] * self.damping_band[1]),
            implicit_below=self.implicit_below,
            implicit_element=self.implicit_element,
            max_time_step=1.0 / (20.0 * self.frequency_max),
        )

    # -- impulse response and green_zz ----------------------------------------------------
    @property
    def impulse_model(self) -> BoxModel:
        """Quarter model (symmetry planes x = 0, y = 0 through the load) of ``green_zz``."""
        if self._impulse_model is None:
            mesh = self.build_mesh(
                (0.0, self.radius), self.radius, symmetric_x=True, symmetric_y=True
            )
            self._impulse_model = self.box_model(mesh)
        return self._impulse_model

    def impulse_response(self, distances: npt.ArrayLike) -> ImpulseResponse:
        """Surface vertical displacement across the road caused by the force pulse on the
        road axis (the type the axisymmetric model returns too).

        Parameters
        ----------
        distances : array_like
            Distances across the road (along y) from the load [m], in [0, radius].

        Returns
        -------
        ImpulseResponse
            Displacement positive along the force, interpolated between surface nodes by
            cubic splines in y.
        """
        d = np.atleast_1d(np.asarray(_checks.finite("distances", distances, "m"), dtype=float))
        if np.any(d < 0) or np.any(d > self.radius * (1 + 1e-12)):
            bad = float(d[(d < 0) | (d > self.radius * (1 + 1e-12))][0])
            raise ValueError(
                f"distances must be in [0, {self.radius:g}] m (the quarter model), got "
                f"{bad:.4g} m; build the model with radius >= {bad:.4g} m"
            )
        t, y, uy, _, _ = self.impulse_lines()
        spline = CubicSpline(y, uy, axis=1)
        force = self.pulse(t)
        return ImpulseResponse(time=t, force=force, distance=d, displacement=spline(d))

    def impulse_lines(self):
        """Surface vertical displacement along y (across) and x (along the road) caused by
        the force pulse on the axis: (time [s], y nodes [m], u_y-line, x nodes [m],
        u_x-line), displacement positive along the (downward) force [m]."""
        if self._impulse is None:
            model = self.impulse_model
            mesh = model.mesh
            dt = model.time_step
            duration = (
                10.0 * self.pulse_width
                + 2.0 * (self.radius + self.zone_thickness) / self.slowest_wave_velocity
            )
            n_steps = math.ceil(duration / dt) + 1
            every = max(1, int(1.0 / (10.0 * self.frequency_max * dt)))
            force = self.pulse(np.arange(n_steps) * dt)
            state = model.state()
            top = mesh.z_nodes.size  # padded index of the surface
            # quarter model: the node on both symmetry planes carries P/4, down
            corner = (np.array([top - 1]), np.array([0]), np.array([0]))
            n_rec = (n_steps - 1) // every + 1
            line_y = np.empty((n_rec, mesh.y_nodes.size))
            line_x = np.empty((n_rec, mesh.x_nodes.size))
            t0 = time.perf_counter()
            with progress_bar(
                total=n_steps, description="fem3d", unit="step", enabled=self.progress
            ) as bar:
                model.set_initial_load(state, corner, np.array([-0.25 * force[0]]))
                for n in range(n_steps):
                    if n % every == 0:
                        line_y[n // every] = state.d[2, top, 1:-1, 1]
                        line_x[n // every] = state.d[2, top, 1, 1:-1]
                    if n + 1 < n_steps:
                        model.step(state, corner, np.array([-0.25 * force[n + 1]]))
                    if n % 200 == 199:
                        bar.update(200)
            if not np.all(np.isfinite(line_y[-1])):
                raise FloatingPointError("time integration diverged (unstable step)")
            self.timings["impulse"] = time.perf_counter() - t0
            self.timings["impulse_steps"] = n_steps
            logger.info(
                "impulse response: %d steps of %.3g s on %d nodes in %.2f s",
                n_steps,
                dt,
                mesh.n_nodes,
                self.timings["impulse"],
            )
            t = np.arange(n_rec) * every * dt
            self._impulse = (t, mesh.y_nodes, -line_y, mesh.x_nodes, -line_x)
        return self._impulse

    def _spectrum(self, frequencies):
        t, _, uy, _, _ = self.impulse_lines()  # cached after the first call
        return pulse.deconvolved_spectra(self._spectra, frequencies, t, uy, self.pulse_spectrum)

    @property
    def distance_range(self) -> tuple[float, float]:
        """Distances across the road that ``green_zz`` answers [m]: (0, radius]."""
        return (0.0, self.radius)

    @property
    def frequency_range(self) -> tuple[float, float]:
        """Frequencies the mesh resolves [Hz]: [0, frequency_max]."""
        return (0.0, self.frequency_max)

    def distance_remedy(self, distance: float) -> str:
        return f"build the model with radius >= {distance:.4g} m"

    def frequency_remedy(self, frequency: float) -> str:
        return f"build the model with frequency_max >= {frequency:.4g} Hz"

    def green_zz(
        self, distance: npt.ArrayLike, frequency: npt.ArrayLike
    ) -> npt.NDArray[np.complex128]:
        """Vertical surface displacement across the road per unit vertical point force on
        the road axis [m/N].

        The load stands on the road axis (y = 0) and ``distance`` runs across the road
        (along y): for laterally uniform layers this is the point-load Green's function of
        the layered ground. A finite-width pavement or a trench makes the field depend on
        direction, not on distance alone, so the model refuses ``green_zz`` then (use
        :meth:`response`).

        Parameters
        ----------
        distance : array_like
            Distance across the road (along y) from the load [m], in (0, radius].
        frequency : array_like
            Frequency [Hz], |f| <= frequency_max; broadcast against ``distance``. Negative
            frequencies give the complex conjugate.

        Returns
        -------
        ndarray of complex
            G_zz, e^{+iωt}, positive along the force.

        Raises
        ------
        ValueError
            With a finite-width pavement or a trench (not radially symmetric), or inputs
            outside :attr:`distance_range` / :attr:`frequency_range`.
        """
        if self.pavement_half_width is not None or self.trench is not None:
            what = "a finite-width pavement" if self.trench is None else "a trench"
            raise ValueError(
                f"green_zz is the response across the road to a load on the road axis, a "
                f"point-load Green's function of distance only for laterally uniform layers; "
                f"with {what} the field is not radially symmetric: use response(loads, "
                "receivers), or frf_across_road for the line across the road"
            )
        return self.frf_across_road(distance, frequency)

    def frf_across_road(
        self, distance: npt.ArrayLike, frequency: npt.ArrayLike
    ) -> npt.NDArray[np.complex128]:
        """Vertical surface displacement at ``distance`` across the road (along y) per unit
        vertical point force on the road axis [m/N], for any cross-section (pavement width,
        trench): the quarter model's impulse response along y, deconvolved.

        Same inputs, output and checks as :meth:`green_zz`, which it equals for laterally
        uniform layers; with a trench it is the response behind (y > 0) the trench.
        """
        d, f = self.check_green_inputs(distance, frequency)
        fa = damping.check_frequency_band(f, self.frequency_max, self.frequency_min)
        out = np.empty(d.shape, dtype=complex)
        if d.size == 0:
            return out
        uf, inverse = np.unique(fa.ravel(), return_inverse=True)
        _, y_nodes, _, _, _ = self.impulse_lines()
        inside = (y_nodes > 0) & (y_nodes <= self.radius * (1 + 1e-12))
        spec = self._spectrum(uf)[inside]
        spline = CubicSpline(y_nodes[inside], spec, axis=0)
        values = spline(d.ravel())  # (n, n_unique_f)
        flat = values[np.arange(d.size), inverse.ravel()]
        flat = np.where(f.ravel() < 0, np.conj(flat), flat)
        out[...] = flat.reshape(d.shape)
        return out

    # -- moving loads -----------------------------------------------------------------------
    def physical_domain(self, path_extent, receivers, track_offset=0.0):
        """Physical box of a moving-load run [m]: (x_lo, x_hi, y_max).

        The given ``x_range`` / ``y_max``, or by default the loaded path ``path_extent``
        (x_min, x_max) [m] and the receivers (n, 2) [m] plus two elements, across the road
        also the wheel lines ``track_offset`` (scalar or array [m]), shoulder and trench.
        """
        rec = np.atleast_2d(np.asarray(receivers, dtype=float))
        h = self.element_size
        if self.x_range is None:
            x_lo = min(path_extent[0], float(rec[:, 0].min())) - 2 * h
            x_hi = max(path_extent[1], float(rec[:, 0].max())) + 2 * h
        else:
            x_lo, x_hi = self.x_range
        y_max = self.y_max
        if y_max is None:
            y_rec = np.abs(rec[:, 1]) if self.symmetric else rec[:, 1]
            wheels = float(np.max(np.abs(track_offset)))
            extra = [float(np.abs(y_rec).max()) + 2 * h, wheels + 2 * h]
            if self.pavement_half_width is not None:
                extra.append(self.pavement_half_width + 2 * h)
            if self.trench is not None:
                extra.append(self.trench.distance + self.trench.width + 2 * h)
            y_max = max(extra)
        return float(x_lo), float(x_hi), float(y_max)

    def estimate_response(
        self,
        path_extent: tuple[float, float],
        receivers: npt.ArrayLike,
        duration: float,
        sampling_rate: float,
        track_offset: float | npt.ArrayLike = 0.0,
    ) -> integrate.RunEstimate:
        """Size, memory and run time of :meth:`response`, planned before anything large is
        allocated (the mesh and its element bounds only).

        Parameters
        ----------
        path_extent : (float, float)
            Smallest and largest axle position of the loads [m].
        receivers : array_like, shape (n, 2)
            Receiver positions [m].
        duration : float
            Length of the load record [s].
        sampling_rate : float
            Sampling rate of the loads [Hz].
        track_offset : float or array_like
            Lateral positions of the wheel lines [m] (``loads.track_offset``).

        Returns
        -------
        RunEstimate
            The time step is the element bound's (at most the model's, so the step count
            errs high); the run time is :func:`planned_seconds`, with the throughputs
            measured by ``benchmarks/bench_fem3d_step.py`` (rough: ±50 %).
        """
        x_lo, x_hi, y_max = self.physical_domain(path_extent, receivers, track_offset)
        mesh = self.build_mesh((x_lo, x_hi), y_max, symmetric_y=self.symmetric)
        part = cell_partition(mesh, self.implicit_below)
        dt_model = min(self.courant * part.explicit_step_bound(), 1.0 / (20.0 * self.frequency_max))
        dt_load = 1.0 / _checks.positive("sampling_rate", sampling_rate, "Hz")
        m = max(1, math.ceil(dt_load / dt_model - 1e-9))
        n_out = math.floor(_checks.non_negative("duration", duration, "s") * sampling_rate) + 1
        n_steps = (n_out - 1) * m + 1
        implicit_nodes, implicit_columns = part.implicit_size(mesh.shape)
        memory = estimate_memory(
            mesh,
            part.n_x_classes,
            part.n_yz_classes,
            1,
            3 * implicit_nodes,
            implicit_columns,
        )
        dofs = 3 * mesh.n_nodes
        seconds = planned_seconds(mesh.n_nodes, n_steps, 3 * implicit_nodes, implicit_columns)
        return integrate.RunEstimate(
            "3-D moving loads",
            mesh.n_nodes,
            dofs,
            n_steps,
            dt_load / m,
            memory,
            seconds,
            setup_seconds=planned_setup_seconds(mesh.n_nodes, 3 * implicit_nodes, implicit_columns),
        )

    def site(self, *args: Any, **kwargs: Any) -> NoReturn:
        """Not available: the 3-D model moves the loads through its mesh in time, so no
        Green's table of fixed path points exists to share between loads; each pass is its
        own time march (:meth:`response`). :meth:`frf_across_road` and :meth:`green_zz`
        give the model's Green's functions for the superposing propagators' use."""
        raise NotImplementedError(
            "FEM3D has no site operator: it moves the loads through its mesh in time, and "
            "that time stepping cannot be shared between loads; call response(loads, "
            "receivers) for each pass, or use a superposing model (layered, half_space, "
            "fem_axisymmetric) for many roads on one site"
        )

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
        """Vertical ground motion at receivers: the axle loads moved across the 3-D model.

        Parameters
        ----------
        loads : roadvib.loads.MovingLoads
            Axle positions [m] and total contact forces [N] (pressing down positive). Taper
            them (:func:`roadvib.loads.hann_taper`) so that they do not appear suddenly.
        receivers : array_like, shape (n, 2)
            Surface receiver positions (x, y) [m].
        frequency_max : float, optional
            The output is band-limited to it [Hz], at most the model's ``frequency_max``
            (the mesh resolves no more; same half-cosine roll-off over the last 10 % as the
            analytical superposition); default the model's.
        taper_time : float, optional
            Applies :func:`roadvib.loads.hann_taper` with this ramp [s].
        progress : callable, optional
            Called as ``progress(done, total)`` over the time steps (the model also shows
            its own bar on a terminal).
        **options
            None: the superposition options of the other models (``path_spacing``, ...)
            do not apply to a model that moves the loads through its mesh, and are an error.

        Returns
        -------
        GroundMotion
            Displacement [m], velocity [m/s], acceleration [m/s²] on ``loads.time``, **up
            positive**; velocity and acceleration are the Newmark step's own.
        """
        loads, rec, f_ask = self._response_inputs(
            loads, receivers, frequency_max, taper_time, options
        )
        x_lo, x_hi, y_max, y_rec = self._response_domain(loads, rec)
        mesh = self.build_mesh((x_lo, x_hi), y_max, symmetric_y=self.symmetric)
        model, reused = self._response_model(mesh)
        # time step: a whole number of steps per load sample
        dt_load = loads.dt
        m = max(1, math.ceil(dt_load / model.time_step - 1e-9))
        dt = dt_load / m
        model.set_time_step(dt)
        n_steps = (loads.n_time - 1) * m + 1
        t_fine = np.arange(n_steps) * dt + loads.time[0]
        # half model: a load on the symmetry plane carries half its force, and a wheel off
        # it all of its force (its mirror image is the symmetric wheel)
        loads, share = symmetric_half(loads) if self.symmetric else (loads, 1.0)
        index, force = axle_nodal_forces(mesh, loads, t_fine, share)
        r_index, r_weight = model.surface_weights(rec[:, 0], y_rec)
        t0 = time.perf_counter()
        with progress_bar(
            total=n_steps, description="fem3d", unit="step", enabled=self.progress
        ) as bar:
            disp, vel, acc = march_moving_loads(
                model, index, force, r_index, r_weight, m, bar.update, progress
            )
        elapsed = time.perf_counter() - t0
        # the mesh carries f <= frequency_max only: band-limit the output like the analytical models
        if f_ask < 0.5 / dt_load:
            disp, vel, acc = (lowpass(a, dt_load, f_ask) for a in (disp, vel, acc))
        self.timings.update(
            {
                "response": elapsed,
                "response_steps": n_steps,
                "response_nodes": mesh.n_nodes,
                "response_setup": 0.0 if reused else model.timings["setup"],
                "response_setup_reused": float(reused),
                "memory_estimate": model.memory_estimate,
            }
        )
        logger.info(
            "3-D moving loads: %d steps of %.3g s on %d nodes in %.1f s",
            n_steps,
            dt,
            mesh.n_nodes,
            elapsed,
        )
        meta = {
            "propagator": repr(self),
            "nodes": mesh.n_nodes,
            "time_step": dt,
            "n_steps": n_steps,
            "x_range": (x_lo, x_hi),
            "y_max": y_max,
        }
        return GroundMotion(loads.time, rec, disp, vel, acc, meta)

    # -- stages of response -----------------------------------------------------------------
    def _response_model(self, mesh: BoxMesh) -> tuple[BoxModel, bool]:
        """The model of ``mesh``, and whether it is the previous response's: kept when the
        mesh (nodes, materials, zone) and the model's settings are the same, as for the
        two passes of one case (the set-up -- tables, Lanczos, factorisation -- is then
        paid once; a changed time step refactorises in ``set_time_step``). Otherwise the
        old one is dropped before the new one is built (the peak memory stays one model's)."""
        key = self._model_key()
        kept = self._response_cache
        if kept is not None and kept[0] == key and same_mesh(kept[1].mesh, mesh):
            return kept[1], True
        self._response_cache = None
        model = self.box_model(mesh)
        self._response_cache = (key, model)
        return model, False

    def _model_key(self) -> tuple:
        """The settings :meth:`box_model` reads besides the mesh."""
        return (
            self.courant,
            self.memory_limit,
            self.max_damping_xi,
            tuple(self.damping_band),
            self.zone_attenuation,
            self.zone_thickness,
            self.implicit_below,
            self.implicit_element,
            self.frequency_max,
        )

    def _response_inputs(self, loads, receivers, frequency_max, taper_time, options):
        """Checked loads (tapered if asked), receivers (n, 2) [m] and output band [Hz]."""
        from roadvib.loads import MovingLoads, hann_taper, warn_unwindowed

        if not isinstance(loads, MovingLoads):
            raise TypeError(f"loads must be a MovingLoads, got {type(loads).__name__}")
        inapplicable = sorted(set(options) & set(SUPERPOSITION_OPTIONS))
        if inapplicable:
            raise TypeError(
                f"FEM3D.response does not take {', '.join(map(repr, inapplicable))}: those "
                "options tune the superposition of fixed point loads, and this model moves the "
                "loads through its mesh in time"
            )
        check_response_options(self, options, ())
        f_ask = (
            self.frequency_max
            if frequency_max is None
            else self._response_frequency_max(frequency_max)
        )
        rec = np.atleast_2d(np.asarray(_checks.finite("receivers", receivers, "m"), dtype=float))
        if rec.ndim != 2 or rec.shape[1] != 2:
            raise ValueError(f"receivers must have shape (n, 2) [m], got {np.shape(receivers)}")
        warn_unwindowed(loads, rec)  # the box grows with the loads' extent
        if taper_time is not None:
            loads = hann_taper(loads, taper_time)
        if self.symmetric:
            symmetric_half(loads)  # raises unless the loads are symmetric about y = 0
        return loads, rec, f_ask

    def _response_domain(self, loads, rec):
        """Physical box (x_lo, x_hi, y_max) [m] of a run and the receivers' y in the model
        (|y| on the symmetric model) [m]; checks that loads and receivers lie inside it and
        warns when the zone's damping would resist the quasi-static bowl."""
        lateral = np.abs(rec[:, None, 1] - loads.wheel_lines[None, :]).min(axis=1)
        quasi_static = loads.speed / max(float(lateral.min()), 1e-3)  # 1 / time scale d/v
        if self.frequency_min > 2 * quasi_static:
            _checks.warn_user(
                f"frequency_min = {self.frequency_min:.3g} Hz is above twice speed / distance "
                f"({quasi_static:.2g} 1/s at the nearest receiver): the mass-proportional "
                "damping zone then resists the quasi-static bowl (measured at 9 m, 8 m/s: "
                "settlement -8 % at frequency_min 1 Hz, -23 % at 2 Hz); lower frequency_min",
                _checks.AccuracyWarning,
            )
        x_path = loads.position
        y_rec = np.abs(rec[:, 1]) if self.symmetric else rec[:, 1]
        x_lo, x_hi, y_max = self.physical_domain(
            (float(x_path.min()), float(x_path.max())), rec, loads.track_offset
        )
        if np.any(x_path < x_lo - 1e-9) or np.any(x_path > x_hi + 1e-9):
            raise ValueError(
                f"loads.position must stay in the physical domain x in [{x_lo:g}, {x_hi:g}] m, "
                f"got [{x_path.min():g}, {x_path.max():g}] m"
            )
        out_rec = (rec[:, 0] < x_lo) | (rec[:, 0] > x_hi) | (np.abs(y_rec) > y_max)
        if np.any(out_rec):
            i = int(np.flatnonzero(out_rec)[0])
            raise ValueError(
                f"receiver {i} at ({rec[i, 0]:g}, {rec[i, 1]:g}) m lies outside the physical "
                f"domain x in [{x_lo:g}, {x_hi:g}] m, |y| <= {y_max:g} m"
            )
        return x_lo, x_hi, y_max, y_rec
