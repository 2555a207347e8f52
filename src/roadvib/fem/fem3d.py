"""3-D finite-element propagator: moving axle loads on pavement and soil (paper §2.3, §3).

The paper's headline model: the axle loads of the vehicle model are *moved across* a 3-D
finite-element model of pavement and soil and the response is recorded at fixed points,
because the excitation of a singular irregularity is transient. Built on the findings of the
axisymmetric study (``docs/fem.md``): trilinear hexahedra with lumped mass, 12 elements per
Rayleigh wavelength at fmax, a damping zone (mass-proportional damping growing
quadratically, thickness one shear wavelength at ``frequency_min``, α_max = 3 c_s ln(1/A)/L),
explicit central differences at a stable step.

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
import sys
import time
import warnings

import numpy as np
from scipy.interpolate import CubicSpline

from roadvib import _checks
from roadvib.fem import hexcore, integrate
from roadvib.fem.axisymmetric import PULSE_LEVEL_AT_FMAX, rayleigh_coefficients
from roadvib.fem.box import BoxMesh, Trench, build_box_mesh
from roadvib.ground.base import Propagator
from roadvib.ground.material import Material
from roadvib.ground.motion import GroundMotion

__all__ = ["FEM3D", "ExplicitModel", "Trench", "estimate_memory"]

logger = logging.getLogger(__name__)

_BYTES_PER_NODE = 4 * 3 * 8 + 3 * 3 * 8 + 3 * 8  # u, u_old, u_new, scratch; a, b, c; misc


def estimate_memory(mesh: BoxMesh, n_x_classes: int, n_yz_classes: int, tables: int) -> float:
    """Bytes needed by the explicit model of ``mesh`` [B]: state and coefficient arrays,
    stencil tables, and the element temporaries of the set-up."""
    nodes = mesh.n_nodes * _BYTES_PER_NODE
    table = tables * n_x_classes * n_yz_classes * 243 * 8
    setup = mesh.n_elements * 8 * 6
    return float(nodes + table + setup)


def _unique_ids(values, decimals=12):
    _, inverse = np.unique(np.round(np.asarray(values, dtype=float), decimals), return_inverse=True)
    return inverse.ravel()


class ExplicitModel:
    """Assembled explicit central-difference model of one box mesh.

    Parameters
    ----------
    mesh : BoxMesh
        The mesh.
    alpha_material, beta_material : ndarray, shape (n_materials,)
        Rayleigh coefficients of each material: α [1/s], β [s].
    alpha_zone_max : ndarray, shape (n_materials,)
        α_max of the damping zone in each material [1/s].
    courant : float
        Fraction of the stable step used [-].
    memory_limit : float
        Refuse to allocate more than this [B].
    max_damping_xi : float
        Cap on ξ_e = β ω_e / 2 per element class [-] (see :class:`FEM3D`).
    band_omega : float
        Circular frequency [rad/s] at which capped β damping is restored as α damping.
    """

    def __init__(
        self,
        mesh: BoxMesh,
        alpha_material,
        beta_material,
        alpha_zone_max,
        *,
        courant: float,
        memory_limit: float,
        max_damping_xi: float = 1.0,
        band_omega: float = 2 * math.pi * 10.0,
    ):
        t0 = time.perf_counter()
        self.mesh = mesh
        nz, ny, nx = mesh.shape
        hx, hy, hz = np.diff(mesh.x_nodes), np.diff(mesh.y_nodes), np.diff(mesh.z_nodes)
        mats = mesh.materials
        lam_m = np.array([m.lame_lambda for m in mats])
        mu_m = np.array([m.shear_modulus for m in mats])
        rho_m = np.array([m.density for m in mats])
        beta_m = np.asarray(beta_material, dtype=float)
        emat = mesh.element_material  # (ny-1, nz-1)

        # x-classes: (h_x left, h_x right) of each node, 0 where no element
        left = np.concatenate([[0.0], hx])
        right = np.concatenate([hx, [0.0]])
        key = np.column_stack([_unique_ids(left), _unique_ids(right)])
        _, first, x_class = np.unique(key, axis=0, return_index=True, return_inverse=True)
        x_class = x_class.ravel().astype(np.int32)
        weights = np.zeros((first.size, 2, 3))
        for s, h_side in enumerate((left[first], right[first])):
            ok = h_side > 0
            weights[ok, s, 0] = 1.0 / h_side[ok]
            weights[ok, s, 1] = 1.0
            weights[ok, s, 2] = h_side[ok]

        # yz-classes: the four (je, ke) elements around node (j, k)
        hy_id = np.concatenate([[-1], _unique_ids(hy), [-1]])
        hz_id = np.concatenate([[-1], _unique_ids(hz), [-1]])
        mat_pad = np.full((ny + 1, nz + 1), -1, dtype=int)
        mat_pad[1:-1, 1:-1] = emat
        keys = []
        for sb in range(2):
            for sc in range(2):
                m = mat_pad[sb : sb + ny, sc : sc + nz]
                present = m >= 0
                keys += [
                    np.where(present, m, -1),
                    np.where(present, hy_id[sb : sb + ny][:, None], -1),
                    np.where(present, hz_id[sc : sc + nz][None, :], -1),
                ]
        keys = np.stack(keys, axis=-1).reshape(ny * nz, -1)
        _, first_yz, yz_class = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        yz_class = yz_class.reshape(ny, nz).astype(np.int32)
        jr, kr = np.unravel_index(first_yz, (ny, nz))
        hy_pad = np.concatenate([[1.0], hy, [1.0]])
        hz_pad = np.concatenate([[1.0], hz, [1.0]])
        elems = {
            name: np.zeros((first_yz.size, 2, 2)) for name in ("hy", "hz", "lam", "mu", "beta")
        }
        elems["present"] = np.zeros((first_yz.size, 2, 2), dtype=bool)
        for sb in range(2):
            for sc in range(2):
                m = mat_pad[jr + sb, kr + sc]
                ok = m >= 0
                elems["present"][:, sb, sc] = ok
                elems["hy"][:, sb, sc] = hy_pad[jr + sb]
                elems["hz"][:, sb, sc] = hz_pad[kr + sc]
                safe = np.where(ok, m, 0)
                elems["lam"][:, sb, sc] = np.where(ok, lam_m[safe], 0.0)
                elems["mu"][:, sb, sc] = np.where(ok, mu_m[safe], 0.0)
                elems["beta"][:, sb, sc] = np.where(ok, beta_m[safe], 0.0)

        # stable step: element eigenvalue bound (Irons), max over (h_x, yz-element) classes
        col_ok = emat >= 0
        je, ke = np.nonzero(col_ok)
        ekey = np.column_stack([emat[je, ke], _unique_ids(hy)[je], _unique_ids(hz)[ke]])
        _, efirst = np.unique(ekey, axis=0, return_index=True)
        je, ke = je[efirst], ke[efirst]
        em = emat[je, ke]
        hx_u = np.unique(hx)
        hx_all = np.repeat(hx_u, je.size)
        tile = np.tile(np.arange(je.size), hx_u.size)
        kmat = hexcore.element_stiffness(
            hx_all, hy[je][tile], hz[ke][tile], lam_m[em][tile], mu_m[em][tile]
        )
        lam_max = np.linalg.eigvalsh(kmat)[:, -1]
        node_mass = rho_m[em][tile] * hx_all * hy[je][tile] * hz[ke][tile] / 8.0
        omega_e = np.sqrt(lam_max / node_mass)
        self.omega_bound = float(omega_e.max())  # Irons' element bound (>= ω_max)
        # cap β per material at ξ_e = β ω_e / 2 <= max_damping_xi (thin stiff damped courses)
        alpha_m = np.array(alpha_material, dtype=float)
        beta_m = beta_m.copy()
        class_mat = em[tile]
        for k in range(len(mats)):
            sel = class_mat == k
            if not np.any(sel) or beta_m[k] == 0:
                continue
            cap = 2.0 * max_damping_xi / float(omega_e[sel].max())
            if beta_m[k] > cap:
                lost = beta_m[k] - cap
                logger.warning(
                    "%s: stiffness-proportional damping β = %.3g s capped at %.3g s (explicit "
                    "step); the loss is restored as mass-proportional damping α += %.3g 1/s "
                    "matched at %.3g Hz",
                    mats[k].name or f"material {k}",
                    beta_m[k],
                    cap,
                    lost * band_omega**2,
                    band_omega / (2 * math.pi),
                )
                alpha_m[k] += lost * band_omega**2
                beta_m[k] = cap
        self.alpha_material, self.beta_material = alpha_m, beta_m
        for sb in range(2):
            for sc in range(2):
                m = mat_pad[jr + sb, kr + sc]
                elems["beta"][:, sb, sc] = np.where(m >= 0, beta_m[np.where(m >= 0, m, 0)], 0.0)
        self._omega_e = omega_e
        self._beta_e = beta_m[class_mat]

        used = beta_m[np.unique(emat[col_ok])]
        self.uniform_beta = bool(np.ptp(used) <= 1e-12 * max(float(used.max()), 1e-30))
        self.beta = float(used.max()) if self.uniform_beta else None
        n_tables = 1 if self.uniform_beta else 2
        need = estimate_memory(mesh, first.size, first_yz.size, n_tables)
        self.memory_estimate = need
        if need > memory_limit:
            raise MemoryError(
                f"the 3-D model needs about {need / 1e9:.2f} GB ({mesh.n_nodes} nodes, "
                f"{first.size}x{first_yz.size} stencil classes), more than memory_limit = "
                f"{memory_limit / 1e9:.2f} GB: lower fmax or the domain, or raise memory_limit"
            )
        table = hexcore.stencil_tables(weights, elems)
        self.table = np.ascontiguousarray(table.reshape(first.size, first_yz.size, 243))
        if self.uniform_beta:
            self.table_b = np.zeros((0, 1, 243))
        else:
            scaled = dict(elems)
            scaled["lam"] = elems["lam"] * elems["beta"]
            scaled["mu"] = elems["mu"] * elems["beta"]
            tb = hexcore.stencil_tables(weights, scaled)
            self._table_b_unit = np.ascontiguousarray(tb.reshape(first.size, first_yz.size, 243))
            self.table_b = self._table_b_unit  # divided by the step in _set_coefficients
        self.x_class = x_class
        self.yz_class = yz_class
        self.n_x_classes = first.size
        self.n_yz_classes = first_yz.size

        # lumped mass and zone damping: element values summed onto their 8 nodes
        rho_e = np.where(col_ok, rho_m[np.where(col_ok, emat, 0)], 0.0)  # (ny-1, nz-1)
        vol = hz[:, None, None] * hy[None, :, None] * hx[None, None, :]  # (nz-1, ny-1, nx-1)
        mass_e = rho_e.T[:, :, None] * vol / 8.0
        alpha_mat_e = alpha_m[np.where(col_ok, emat, 0)].T
        alpha_max_e = np.asarray(alpha_zone_max)[np.where(col_ok, emat, 0)].T
        L = mesh.zone_thickness
        if L > 0:
            d2 = (
                mesh.zone_z[:, None, None] ** 2
                + mesh.zone_y[None, :, None] ** 2
                + mesh.zone_x[None, None, :] ** 2
            ) / L**2
            zone_alpha = alpha_max_e[:, :, None] * np.minimum(d2, 1.0)
        else:
            zone_alpha = 0.0
        damp_e = mass_e * (alpha_mat_e[:, :, None] + zone_alpha)
        mass = np.zeros((nz, ny, nx))
        damp = np.zeros((nz, ny, nx))
        for c in range(2):
            for b in range(2):
                for a in range(2):
                    mass[c : c + nz - 1, b : b + ny - 1, a : a + nx - 1] += mass_e
                    damp[c : c + nz - 1, b : b + ny - 1, a : a + nx - 1] += damp_e
        del mass_e, damp_e, vol, zone_alpha
        self.mass = mass
        self.damping = damp

        free = np.ones((nz, ny, nx, 3), dtype=bool)
        free[mass <= 0] = False  # nodes inside a void
        free[0] = False  # bottom of the zone
        free[:, -1] = False  # far side across the road
        free[:, :, -1] = False  # far end along the road
        if mesh.symmetric_y:
            free[:, 0, :, 1] = False
        else:
            free[:, 0] = False
        if mesh.symmetric_x:
            free[:, :, 0, 0] = False
        else:
            free[:, :, 0] = False
        self.free = free
        self.omega_max = self._lanczos_omega_max()
        # damped stable step per element class, ω_e scaled by the global ω_max / Irons ratio
        w = self._omega_e * (self.omega_max / self.omega_bound)
        xi = 0.5 * self._beta_e * w
        dt_e = 2.0 / w * (np.sqrt(1.0 + xi * xi) - xi)
        self.stable_time_step = float(min(dt_e.min(), 2.0 / self.omega_max))
        self._set_coefficients(courant * self.stable_time_step)
        self.timings = {"setup": time.perf_counter() - t0}
        logger.info(
            "3-D model: %d nodes (%d x %d x %d), %d x %d stencil classes, stable step %.3g s, "
            "%.2f GB estimated, set up in %.2f s",
            mesh.n_nodes,
            nx,
            ny,
            nz,
            self.n_x_classes,
            self.n_yz_classes,
            self.stable_time_step,
            need / 1e9,
            self.timings["setup"],
        )

    def _lanczos_omega_max(self) -> float:
        """Largest ω of K φ = ω² M φ on the free dofs [rad/s]: Lanczos (``eigsh``) with the
        stencil kernel as the mat-vec; Irons' element bound as the fallback."""
        import scipy.sparse.linalg as spla

        free = self.free
        mass = np.broadcast_to(self.mass[..., None], free.shape)[free]
        scale = 1.0 / np.sqrt(mass)
        zeros = np.zeros(free.shape)
        minus_one = np.where(free, -1.0, 0.0)
        _, u, u_new = self.state()
        table_b = self.table_b if self.uniform_beta else np.zeros((0, 1, 243))
        kernel = hexcore.step_kernel()

        def matvec(x):
            u[1:-1, 1:-1, 1:-1][free] = scale * np.ravel(x)
            kernel(
                u_new,
                u,
                u,
                self._scratch,
                self.table.ravel(),
                table_b.ravel(),
                self.n_yz_classes,
                self.x_class,
                self.yz_class,
                zeros,
                zeros,
                minus_one,
                0.0,
            )
            return scale * u_new[1:-1, 1:-1, 1:-1][free]

        n = int(free.sum())
        op = spla.LinearOperator((n, n), matvec=matvec, dtype=float)
        try:
            lam = spla.eigsh(op, k=1, which="LA", tol=1e-3, return_eigenvectors=False, ncv=20)
            omega = math.sqrt(float(lam[0]))
        except spla.ArpackNoConvergence:  # pragma: no cover - Lanczos converges in practice
            logger.warning("Lanczos did not converge: using the element bound for ω_max")
            return self.omega_bound
        return min(omega * (1 + 2e-3), self.omega_bound)

    def _set_coefficients(self, dt):
        m = np.where(self.mass > 0, self.mass, 1.0)[..., None]
        c = self.damping[..., None]
        lhs = m / dt**2 + c / (2 * dt)
        free = self.free
        self.c_coef = np.where(free, 1.0 / lhs, 0.0)
        self.a_coef = np.where(free, 2 * m / dt**2 / lhs, 0.0)
        self.b_coef = np.where(free, (m / dt**2 - c / (2 * dt)) / lhs, 0.0)
        self.time_step = dt
        if not self.uniform_beta:
            self.table_b = self._table_b_unit / dt

    def set_time_step(self, dt: float) -> None:
        """Use the step ``dt`` [s]; refused above the stable step."""
        dt = _checks.positive("time_step", dt, "s")
        if dt > self.stable_time_step * (1 + 1e-12):
            raise ValueError(
                f"time_step must be <= the stable step {self.stable_time_step:.6g} s, got {dt!r} s"
            )
        self._set_coefficients(dt)

    def state(self):
        """Zero displacement arrays (u_old, u, u_new), padded by one ghost node per side."""
        nz, ny, nx = self.mesh.shape
        self._scratch = np.zeros((nz + 2, ny + 2, nx + 2, 3))
        return tuple(np.zeros((nz + 2, ny + 2, nx + 2, 3)) for _ in range(3))

    def step(self, u_new, u, u_old) -> None:
        """One explicit step without external load: u_new from u and u_old (padded)."""
        cb = self.beta / self.time_step if self.uniform_beta else 0.0
        hexcore.step_kernel()(
            u_new,
            u,
            u_old,
            self._scratch,
            self.table.ravel(),
            self.table_b.ravel(),
            self.n_yz_classes,
            self.x_class,
            self.yz_class,
            self.a_coef,
            self.b_coef,
            self.c_coef,
            cb,
        )

    def surface_weights(self, x, y):
        """Surface nodes (k, j, i) and bilinear weights of points (x, y) [m].

        Returns
        -------
        index : ndarray of int, shape (n, 4, 3)
            Node indices (k, j, i) of the four corners of the surface element.
        weight : ndarray, shape (n, 4)
            Bilinear shape-function values (sum 1).
        """
        mesh = self.mesh
        x = np.atleast_1d(np.asarray(x, dtype=float))
        y = np.atleast_1d(np.asarray(y, dtype=float))
        xn, yn = mesh.x_nodes, mesh.y_nodes
        i = np.clip(np.searchsorted(xn, x, side="right") - 1, 0, xn.size - 2)
        j = np.clip(np.searchsorted(yn, y, side="right") - 1, 0, yn.size - 2)
        xi = (x - xn[i]) / (xn[i + 1] - xn[i])
        eta = (y - yn[j]) / (yn[j + 1] - yn[j])
        k = np.full_like(i, mesh.z_nodes.size - 1)
        index = np.stack(
            [
                np.stack([k, j, i], -1),
                np.stack([k, j, i + 1], -1),
                np.stack([k, j + 1, i], -1),
                np.stack([k, j + 1, i + 1], -1),
            ],
            axis=1,
        )
        weight = np.stack([(1 - xi) * (1 - eta), xi * (1 - eta), (1 - xi) * eta, xi * eta], axis=1)
        return index, weight


def _lowpass(x: np.ndarray, dt: float, f_max: float) -> np.ndarray:
    """Zero-phase low-pass along the last axis: 1 up to 0.9 f_max, half-cosine to 0 at
    f_max (the roll-off of the analytical moving-load superposition), zero-padded."""
    n = x.shape[-1]
    n_fft = 2 * n
    freq = np.fft.rfftfreq(n_fft, dt)
    gain = np.ones_like(freq)
    band = freq > 0.9 * f_max
    gain[band] = 0.5 * (
        1 + np.cos(np.pi * np.clip((freq[band] - 0.9 * f_max) / (0.1 * f_max), 0, 1))
    )
    return np.fft.irfft(np.fft.rfft(x, n=n_fft, axis=-1) * gain, n=n_fft, axis=-1)[..., :n]


def _progress(total, enabled):
    from tqdm.auto import tqdm

    disable = (not sys.stderr.isatty()) if enabled is None else not enabled
    return tqdm(total=total, unit="step", disable=disable, desc="fem3d", leave=False)


class FEM3D(Propagator):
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
    fmax : float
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
        Elements per Rayleigh wavelength at fmax [-] (default 12, ``docs/fem.md``).
    frequency_min : float, optional
        Lowest frequency of interest [Hz]; sets the damping zone thickness. Default fmax/4.
    zone_wavelengths, zone_attenuation : float
        Zone thickness in shear wavelengths at ``frequency_min`` [-], target round-trip
        amplitude ratio [-] (α_max = 3 c_s ln(1/A) / L).
    damping_band : (float, float), optional
        Frequencies [Hz] where a hysteretic loss factor is matched by Rayleigh damping;
        default (frequency_min, fmax). Kelvin--Voigt materials map exactly to β = D.
    max_damping_xi : float
        Cap on ξ = β ω_e / 2 per element [-]: where material stiffness-proportional damping
        would shrink the explicit step by more than (sqrt(1+ξ²)-ξ) (thin stiff damped
        pavement courses), β is capped and the damping lost is restored as mass-proportional
        damping matched at the band's geometric mean (logged).
    courant : float
        Fraction of the stable step used [-].
    min_elements_per_layer : int
        Elements across each layer at least.
    memory_limit : float
        Refuse runs estimated above this [B] (default 8 GB).
    progress : bool, optional
        Progress bar over the time steps; default: only when stderr is a terminal.
    """

    def __init__(
        self,
        layers,
        halfspace: Material,
        fmax: float,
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
        min_elements_per_layer: int = 2,
        memory_limit: float = 8e9,
        progress: bool | None = None,
    ):
        if not isinstance(halfspace, Material):
            raise TypeError(f"halfspace must be a Material, got {type(halfspace).__name__}")
        self.layers = tuple(layers)
        self.halfspace = halfspace
        self.fmax = _checks.positive("fmax", fmax, "Hz")
        self.pavement_layers = int(pavement_layers)
        self.pavement_half_width = pavement_half_width
        self.trench = trench
        self.x_range = x_range
        self.y_max = None if y_max is None else _checks.positive("y_max", y_max, "m")
        self._depth = None if depth is None else _checks.positive("depth", depth, "m")
        self.radius = _checks.positive("radius", radius, "m")
        self.symmetric = bool(symmetric)
        self.elements_per_wavelength = _checks.positive(
            "elements_per_wavelength", elements_per_wavelength, "-"
        )
        if self.elements_per_wavelength < 6:
            warnings.warn(
                f"elements_per_wavelength={elements_per_wavelength:g} < 6: Q1 elements with "
                "lumped mass then carry dispersion errors of tens of percent at fmax",
                stacklevel=2,
            )
        fmin = self.fmax / 4 if frequency_min is None else frequency_min
        self.frequency_min = _checks.in_range(
            "frequency_min", fmin, 0.0, self.fmax, "Hz", low_inclusive=False
        )
        self.zone_wavelengths = _checks.positive("zone_wavelengths", zone_wavelengths, "-")
        self.zone_attenuation = _checks.in_range(
            "zone_attenuation", zone_attenuation, 0.0, 1.0, "-", low_inclusive=False
        )
        band = (self.frequency_min, self.fmax) if damping_band is None else damping_band
        self.damping_band = (
            _checks.positive("damping_band[0]", band[0], "Hz"),
            _checks.positive("damping_band[1]", band[1], "Hz"),
        )
        self.max_damping_xi = _checks.positive("max_damping_xi", max_damping_xi, "-")
        self.courant = _checks.in_range("courant", courant, 0.0, 1.0, "-", low_inclusive=False)
        self.min_elements_per_layer = int(min_elements_per_layer)
        self.memory_limit = _checks.positive("memory_limit", memory_limit, "B")
        self.progress = progress
        self.zone_thickness = (
            self.zone_wavelengths * halfspace.shear_wave_velocity / self.frequency_min
        )
        self.timings: dict[str, float] = {}
        self._impulse = None
        self._spectra: dict[float, np.ndarray] = {}
        self._impulse_model: ExplicitModel | None = None

    def __repr__(self):
        return (
            f"FEM3D(layers={len(self.layers)}, halfspace={self.halfspace!r}, fmax={self.fmax:g}, "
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
        return self.slowest_wave_velocity / (self.elements_per_wavelength * self.fmax)

    def _depth_for(self, extent):
        total = sum(layer.thickness for layer in self.layers)
        if self._depth is not None:
            return self._depth
        deep = max(total + 2 * self.element_size, 0.5 * extent, 4.0)
        if self.trench is not None:
            deep = max(deep, self.trench.depth + 2 * self.element_size)
        return deep

    def build_mesh(self, x_range, y_max, *, symmetric_x=False, symmetric_y=True) -> BoxMesh:
        """The box mesh of this model for a physical domain [m]."""
        return build_box_mesh(
            self.layers,
            self.halfspace,
            fmax=self.fmax,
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
        n = len(mesh.materials)
        alpha = np.zeros(n)
        beta = np.zeros(n)
        for k, mat in enumerate(mesh.materials):
            if mat.damping_kind == "kelvin_voigt":
                beta[k] = mat.retardation_time
            elif mat.damping_kind == "hysteretic":
                alpha[k], beta[k] = rayleigh_coefficients(mat.loss_factor, *self.damping_band)
        cs = np.array([m.shear_wave_velocity for m in mesh.materials])
        zone_max = 3.0 * cs * math.log(1.0 / self.zone_attenuation) / self.zone_thickness
        return alpha, beta, zone_max

    def explicit_model(self, mesh: BoxMesh) -> ExplicitModel:
        """The assembled explicit model of ``mesh``."""
        alpha, beta, zone_max = self.material_damping(mesh)
        return ExplicitModel(
            mesh,
            alpha,
            beta,
            zone_max,
            courant=self.courant,
            memory_limit=self.memory_limit,
            max_damping_xi=self.max_damping_xi,
            band_omega=2 * math.pi * math.sqrt(self.damping_band[0] * self.damping_band[1]),
        )

    # -- impulse response and green_zz ----------------------------------------------------
    @property
    def pulse_width(self) -> float:
        """Standard deviation σ [s] of the Gaussian force pulse of ``green_zz``."""
        return math.sqrt(2.0 * math.log(1.0 / PULSE_LEVEL_AT_FMAX)) / (2.0 * math.pi * self.fmax)

    def pulse(self, t) -> np.ndarray:
        """Force pulse [N]: unit-peak Gaussian centred at 5σ."""
        s = self.pulse_width
        return np.exp(-0.5 * ((np.asarray(t) - 5.0 * s) / s) ** 2)

    def pulse_spectrum(self, frequency) -> np.ndarray:
        """Fourier transform of :meth:`pulse` [N s] (e^{+iωt})."""
        s = self.pulse_width
        w = 2 * np.pi * np.asarray(frequency, dtype=float)
        return s * math.sqrt(2 * math.pi) * np.exp(-0.5 * (w * s) ** 2 - 1j * w * 5.0 * s)

    @property
    def impulse_model(self) -> ExplicitModel:
        """Quarter model (symmetry planes x = 0, y = 0 through the load) of ``green_zz``."""
        if self._impulse_model is None:
            mesh = self.build_mesh(
                (0.0, self.radius), self.radius, symmetric_x=True, symmetric_y=True
            )
            self._impulse_model = self.explicit_model(mesh)
        return self._impulse_model

    def impulse_response(self):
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
            every = max(1, int(1.0 / (10.0 * self.fmax * dt)))
            force = self.pulse(np.arange(n_steps) * dt)
            u_old, u, u_new = model.state()
            top = mesh.z_nodes.size  # padded index of the surface
            c_load = model.c_coef[-1, 0, 0, 2]
            n_rec = (n_steps - 1) // every + 1
            line_y = np.empty((n_rec, mesh.y_nodes.size))
            line_x = np.empty((n_rec, mesh.x_nodes.size))
            t0 = time.perf_counter()
            with _progress(n_steps, self.progress) as bar:
                for n in range(n_steps):
                    if n % every == 0:
                        line_y[n // every] = u[top, 1:-1, 1, 2]
                        line_x[n // every] = u[top, 1, 1:-1, 2]
                    model.step(u_new, u, u_old)
                    # quarter model: the node on both symmetry planes carries P/4, down
                    u_new[top, 1, 1, 2] -= c_load * 0.25 * force[n]
                    u_old, u, u_new = u, u_new, u_old
                    if n % 200 == 199:
                        bar.update(200)
            if not np.all(np.isfinite(line_y[-1])):
                raise FloatingPointError("explicit integration diverged (unstable step)")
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
        t, _, uy, _, _ = self.impulse_response()  # cached after the first call
        return integrate.deconvolved_spectra(self._spectra, frequencies, t, uy, self.pulse_spectrum)

    def green_zz(self, distance, frequency) -> np.ndarray:
        """Vertical surface displacement per unit vertical point force on the road axis [m/N].

        Parameters
        ----------
        distance : array_like
            Distance across the road (along y) from the load [m], in (0, radius].
        frequency : array_like
            Frequency [Hz], |f| <= fmax; broadcast against ``distance``. Negative
            frequencies give the complex conjugate.

        Returns
        -------
        ndarray of complex
            G_zz, e^{+iωt}, positive along the force.
        """
        d, f = np.broadcast_arrays(
            np.asarray(_checks.finite("distance", distance, "m"), dtype=float),
            np.asarray(_checks.finite("frequency", frequency, "Hz"), dtype=float),
        )
        if np.any(d <= 0) or np.any(d > self.radius * (1 + 1e-12)):
            bad = d[(d <= 0) | (d > self.radius * (1 + 1e-12))].ravel()[0]
            raise ValueError(
                f"distance must be in (0, {self.radius:g}] m (the quarter model), got {bad!r}"
            )
        fa = integrate.check_frequency_band(f, self.fmax, self.frequency_min)
        out = np.empty(d.shape, dtype=complex)
        if d.size == 0:
            return out
        uf, inverse = np.unique(fa.ravel(), return_inverse=True)
        _, y_nodes, _, _, _ = self.impulse_response()
        inside = (y_nodes > 0) & (y_nodes <= self.radius * (1 + 1e-12))
        spec = self._spectrum(uf)[inside]
        spline = CubicSpline(y_nodes[inside], spec, axis=0)
        values = spline(d.ravel())  # (n, n_unique_f)
        flat = values[np.arange(d.size), inverse.ravel()]
        flat = np.where(f.ravel() < 0, np.conj(flat), flat)
        out[...] = flat.reshape(d.shape)
        return out

    # -- moving loads -----------------------------------------------------------------------
    def response(self, loads, receivers, **options) -> GroundMotion:
        """Vertical ground motion at receivers: the axle loads moved across the 3-D model.

        Parameters
        ----------
        loads : roadvib.loads.MovingLoads
            Axle positions [m] and total contact forces [N] (pressing down positive). Taper
            them (:func:`roadvib.loads.hann_taper`) so that they do not appear suddenly.
        receivers : array_like, shape (n, 2)
            Surface receiver positions (x, y) [m].
        **options
            ``max_frequency`` [Hz]: the output is band-limited to min(max_frequency, fmax)
            (the mesh resolves f <= fmax; same half-cosine roll-off over the last 10 % as
            the analytical superposition); ``taper_time`` [s] applies :func:`hann_taper`;
            ``progress`` (the runner's Green's-function callback) is ignored: this model
            shows its own bar over time steps.

        Returns
        -------
        GroundMotion
            Displacement [m], velocity [m/s], acceleration [m/s²] on ``loads.time``, **up
            positive**; velocity and acceleration by central differences of the
            integration step.
        """
        from roadvib.loads import MovingLoads, hann_taper

        if not isinstance(loads, MovingLoads):
            raise TypeError(f"loads must be a MovingLoads, got {type(loads).__name__}")
        unknown = set(options) - {"max_frequency", "taper_time", "progress"}
        if unknown:
            raise TypeError(f"unexpected options for FEM3D.response: {sorted(unknown)}")
        f_ask = options.get("max_frequency")
        if f_ask is not None and f_ask > self.fmax * (1 + 1e-9):
            logger.warning(
                "max_frequency %.3g Hz above the 3-D model's fmax %.3g Hz: content above "
                "fmax is not resolved by the mesh",
                f_ask,
                self.fmax,
            )
        if options.get("taper_time") is not None:
            loads = hann_taper(loads, options["taper_time"])
        rec = np.atleast_2d(np.asarray(_checks.finite("receivers", receivers, "m"), dtype=float))
        if rec.ndim != 2 or rec.shape[1] != 2:
            raise ValueError(f"receivers must have shape (n, 2) [m], got {np.shape(receivers)}")
        if self.symmetric and abs(loads.track_offset) > 1e-9:
            raise ValueError(
                f"loads.track_offset must be 0 m for the symmetric model (symmetry plane on "
                f"the road axis), got {loads.track_offset:g} m; use symmetric=False"
            )
        lateral = np.abs(rec[:, 1] - loads.track_offset)
        quasi_static = loads.speed / max(float(lateral.min()), 1e-3)  # 1 / time scale d/v
        if self.frequency_min > 2 * quasi_static:
            logger.warning(
                "frequency_min = %.3g Hz is above twice speed / distance (%.2g 1/s at the "
                "nearest receiver): the mass-proportional damping zone then resists the "
                "quasi-static bowl (measured at 9 m, 8 m/s: settlement -8 %% at "
                "frequency_min 1 Hz, -23 %% at 2 Hz); lower frequency_min",
                self.frequency_min,
                quasi_static,
            )
        h = self.element_size
        x_path = loads.position
        if self.x_range is None:
            x_lo = min(float(x_path.min()), float(rec[:, 0].min())) - 2 * h
            x_hi = max(float(x_path.max()), float(rec[:, 0].max())) + 2 * h
        else:
            x_lo, x_hi = self.x_range
        y_rec = np.abs(rec[:, 1]) if self.symmetric else rec[:, 1]
        y_max = self.y_max
        if y_max is None:
            y_max = float(np.abs(y_rec).max()) + 2 * h
            extra = [abs(loads.track_offset) + 2 * h]
            if self.pavement_half_width is not None:
                extra.append(self.pavement_half_width + 2 * h)
            if self.trench is not None:
                extra.append(self.trench.distance + self.trench.width + 2 * h)
            y_max = max(y_max, *extra)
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
        mesh = self.build_mesh((x_lo, x_hi), y_max, symmetric_y=self.symmetric)
        model = self.explicit_model(mesh)

        # time step: a whole number of steps per load sample
        dt_load = loads.dt
        m = max(1, math.ceil(dt_load / model.time_step - 1e-9))
        dt = dt_load / m
        model.set_time_step(dt)
        n_out = loads.n_time
        n_steps = (n_out - 1) * m + 1
        t_fine = np.arange(n_steps) * dt + loads.time[0]
        # axle positions and forces at every step (linear in time between load samples)
        pos = np.stack([np.interp(t_fine, loads.time, p) for p in loads.position])
        frc = np.stack([np.interp(t_fine, loads.time, p) for p in loads.force])
        y_track = np.full(pos.shape, loads.track_offset)
        idx, wts = model.surface_weights(pos.ravel(), y_track.ravel())
        share = 0.5 if self.symmetric else 1.0  # half model: the axis node carries P/2
        nodal = -share * wts * frc.ravel()[:, None]  # (n_axles * n_steps, 4), z up
        n_ax = loads.n_axles
        idx = idx.reshape(n_ax, n_steps, 4, 3).transpose(1, 0, 2, 3).reshape(n_steps, -1, 3)
        nodal = nodal.reshape(n_ax, n_steps, 4).transpose(1, 0, 2).reshape(n_steps, -1)
        ridx, rw = model.surface_weights(rec[:, 0], y_rec)
        r_k, r_j, r_i = (ridx[..., c] + 1 for c in range(3))  # padded
        pk, pj, pi = (idx[..., c] + 1 for c in range(3))
        cz = model.c_coef[..., 2]
        c_load = cz[idx[..., 0], idx[..., 1], idx[..., 2]]  # (n_steps, n_nodes_loaded)
        load_inc = nodal * c_load

        def receivers_uz(field):
            return np.sum(field[r_k, r_j, r_i, 2] * rw, axis=1)

        disp = np.empty((rec.shape[0], n_out))
        vel = np.empty_like(disp)
        acc = np.empty_like(disp)
        u_old, u, u_new = model.state()
        t0 = time.perf_counter()
        with _progress(n_steps, self.progress) as bar:
            for n in range(n_steps):
                model.step(u_new, u, u_old)
                np.add.at(u_new, (pk[n], pj[n], pi[n], 2), load_inc[n])
                if n % m == 0:  # an output sample: u_{n-1}, u_n, u_{n+1} at hand
                    prev, cur, nxt = receivers_uz(u_old), receivers_uz(u), receivers_uz(u_new)
                    col = n // m
                    disp[:, col] = cur
                    vel[:, col] = (nxt - prev) / (2 * dt)
                    acc[:, col] = (nxt - 2 * cur + prev) / dt**2
                u_old, u, u_new = u, u_new, u_old
                if n % 200 == 199:
                    bar.update(200)
        if not np.all(np.isfinite(disp)):
            raise FloatingPointError("explicit integration diverged (unstable step)")
        elapsed = time.perf_counter() - t0
        # the mesh carries f <= fmax only: band-limit the output like the analytical models
        band_limit = min(self.fmax, f_ask if f_ask is not None else self.fmax)
        if band_limit < 0.5 / dt_load:
            disp, vel, acc = (_lowpass(a, dt_load, band_limit) for a in (disp, vel, acc))
        self.timings.update(
            {
                "response": elapsed,
                "response_steps": n_steps,
                "response_nodes": mesh.n_nodes,
                "response_setup": model.timings["setup"],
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
