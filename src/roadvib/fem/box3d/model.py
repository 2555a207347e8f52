"""The assembled 3-D box model and its implicit-explicit Newmark time step.

Why implicit-explicit. An explicit scheme's step is set by the stiffest, thinnest element:
in the paper's case study the 10 cm asphalt course (c_p = 1830 m/s) allows 1.3e-5 s where
the alluvium alone would allow 8.8e-4 s -- 69 times more steps for a course that carries a
few per cent of the nodes. So the mesh is split by elements (Hughes & Liu 1978, "Implicit-
explicit finite elements in transient analysis"): every cross-section cell (j, k) -- all
elements of that cell along x -- is either *explicit* or *implicit*, and every node takes
the same Newmark predictor-corrector step (β = 1/4, γ = 1/2):

    predictor   d~ = d + Δt v + Δt²/4 a,          v~ = v + Δt/2 a
    equation    (M + γΔt C_I + βΔt² K_I) a' = F' - K d~ - C v~
    corrector   d' = d~ + βΔt² a',                 v' = v~ + γΔt a'

K and C are the full operators, applied at the predictors by the stencil kernel over all
elements; K_I and C_I are the implicit elements' parts. A node that touches no implicit
element has a diagonal row (lumped mass plus mass-proportional damping): no solve. The
nodes of implicit elements form one sparse SPD system, numbered in nested-dissection order,
factorised once per step size (SuperLU, kept as L D Lᵀ) and solved once per step by a numba
kernel on two threads (:mod:`roadvib.fem.box3d.slab`).

Stability. Implicit elements (the trapezoidal rule) are unconditionally stable; the explicit
elements, evaluated at the predictors, follow exactly the central-difference recurrence and
are stable for Δt <= 2 / ω_E with ω_E² = λ_max(K_E, M), K_E the explicit elements' stiffness
and M the lumped mass of all nodes (the Hughes-Liu condition; sharp, tested). ω_E comes from
Lanczos on K - K_I through the kernel.

Damping. Mass-proportional damping (materials' Rayleigh α and the damping zone) is diagonal
and taken implicitly everywhere. Stiffness-proportional damping β K is taken at the
predictor velocity in explicit elements -- lagged by half a step, which shrinks their step
to 2/ω (sqrt(1+ξ²) - ξ), ξ = β ω / 2; where that would cost more than ``max_damping_xi``
allows, β is capped and the loss restored as α at the band's mid frequency (logged) -- and
implicitly, in full, in implicit elements (the thin stiff courses whose β caused the trouble).

Partition. A cell is implicit where its explicit element bound (Irons) is below
``implicit_below`` times the volume-weighted median bound of the physical domain's cells
(the bulk soil's): the thin or stiff pavement courses and the thin soil cells beside them;
``implicit_below = 0`` is the plain explicit scheme. The implicit cells form a thin slab
under the road; its factorisation is a 2-D sparse problem (~3.3 kB of factors per dof,
growing with log2 of the number of columns).
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from roadvib import _checks
from roadvib.fem.box3d import hexcore, zones
from roadvib.fem.box3d.assembly import (
    CellPartition,
    StencilClasses,
    cell_damping,
    cell_fields,
    cell_matrices,
    cell_nodes,
    cell_partition,
    delta_classes,
    estimate_memory,
    factor_bytes,
    factor_peak_bytes,
    free_dofs,
    kernel_beta,
    lumped_mass,
    node_numbering,
    stencil_classes,
)
from roadvib.fem.box3d.mesh import BoxMesh, surface_weights
from roadvib.fem.box3d.slab import SlabFactor, nested_dissection, solve_kernel

__all__ = ["BoxModel", "NewmarkState"]

logger = logging.getLogger(__name__)

BETA = 0.25  # Newmark β of every node (trapezoidal rule in implicit elements)
GAMMA = 0.5  # Newmark γ: no numerical damping


class NewmarkState:
    """Displacement d [m], velocity v [m/s], acceleration a [m/s²] of every node, padded
    structure-of-arrays fields of shape (3, nz+2, ny+2, nx+2) (component, z, y, x; ghost
    nodes stay zero), plus the kernel's scratch fields (w; vb, the copy of v~ that the
    second or the δ table reads, a dummy where none does) and the implicit right-hand
    side."""

    def __init__(self, shape, n_implicit_dofs: int, copy_v: bool):
        nz, ny, nx = shape
        padded = (3, nz + 2, ny + 2, nx + 2)
        self.d = np.zeros(padded)
        self.v = np.zeros(padded)
        self.a = np.zeros(padded)
        self.w = np.zeros(padded)
        self.vb = np.zeros(padded) if copy_v else np.zeros((3, 1, 1, 1))
        self.rhs = np.zeros(max(n_implicit_dofs, 1))


class BoxModel:
    """Assembled implicit-explicit model of one box mesh (see the module docstring).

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
        Cap on ξ_e = β ω_e / 2 of explicit element classes [-].
    band_omega : float
        Circular frequency [rad/s] at which capped β damping is restored as α damping.
    implicit_below : float
        Cells whose explicit element bound is below this fraction of the volume-weighted
        median bound of the physical domain's cells are integrated implicitly [-]; 0: all
        explicit.
    implicit_element : {"incompatible", "trilinear"}
        Element of the implicit cells: Wilson's incompatible modes (default: thin pavement
        courses bend without locking; the trilinear box is 5x too stiff in bending at
        aspect 3:1) or the trilinear box of the explicit cells.
    max_time_step : float, optional
        Accuracy limit on the step [s] (matters where few or no cells are explicit).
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
        implicit_below: float = 0.5,
        implicit_element: str = "incompatible",
        max_time_step: float | None = None,
    ):
        t0 = time.perf_counter()
        self.mesh = mesh
        self.courant = courant
        self.implicit_below = _checks.non_negative("implicit_below", implicit_below, "-")
        if implicit_element not in ("incompatible", "trilinear"):
            raise ValueError(
                f"implicit_element must be 'incompatible' or 'trilinear', got {implicit_element!r}"
            )
        self.implicit_element = implicit_element
        self.max_time_step = math.inf if max_time_step is None else max_time_step
        partition = cell_partition(mesh, self.implicit_below)
        self.implicit_cell = partition.implicit_cell
        self.bulk_element_step = partition.bulk_element_step
        self._explicit_cell = (mesh.element_material >= 0) & ~partition.implicit_cell
        self._setup_damping(partition, alpha_material, beta_material, max_damping_xi, band_omega)
        # the kernel's tables hold each cell's own element: Wilson's incompatible modes in
        # the implicit cells (their excess over the trilinear box folded in per x-class)
        incompatible = self.implicit_cell if implicit_element == "incompatible" else None
        delta = np.where(self._kernel.deviating_cell, self._kernel.delta, 0.0)
        classes = stencil_classes(cell_fields(mesh), self.beta_cell, incompatible, delta)
        deviating = delta_classes(classes.yz_elements)  # the δ table's classes and cells
        self._check_memory(classes, deviating[0].size, memory_limit)
        self._setup_tables(classes, deviating)
        self.mass, self.damping = lumped_mass(mesh, self.alpha_cell, alpha_zone_max)
        self.free = free_dofs(mesh, self.mass)
        self._setup_implicit_part()
        self._lu = None
        self.stable_time_step = self._stable_step(partition)
        self.time_step = None
        self.set_time_step(min(courant * self.stable_time_step, self.max_time_step))
        self.timings = {"setup": time.perf_counter() - t0}
        nz, ny, nx = mesh.shape
        logger.info(
            "3-D model: %d nodes (%d x %d x %d), %d implicit, %d x %d stencil classes, step "
            "%.3g s (explicit part stable below %.3g s), %.2f GB estimated, set up in %.2f s",
            mesh.n_nodes,
            nx,
            ny,
            nz,
            self.n_implicit_nodes,
            self.n_x_classes,
            self.n_yz_classes,
            self.time_step,
            self.stable_time_step,
            self.memory_estimate / 1e9,
            self.timings["setup"],
        )

    # -- set-up stages, in the order __init__ runs them ---------------------------------------
    def _setup_damping(self, partition, alpha_material, beta_material, max_damping_xi, band_omega):
        """Damping per cell (β capped in explicit cells) and the kernel's share of β."""
        self.alpha_cell, self.beta_cell = cell_damping(
            self.mesh, alpha_material, beta_material, partition, max_damping_xi, band_omega
        )
        solid = self.mesh.element_material >= 0
        self._kernel = kernel_beta(self.beta_cell, self._explicit_cell, solid)
        self.uniform_beta = self._kernel.uniform
        self.beta = self._kernel.bulk if self.uniform_beta else None

    def _check_memory(self, classes: StencilClasses, n_delta: int, memory_limit: float) -> None:
        """Implicit node count, and the memory estimate against the limit."""
        mesh = self.mesh
        implicit_node = cell_nodes(self.implicit_cell, mesh.shape)
        n_imp_nodes = int(implicit_node.sum())
        self.n_implicit_nodes = n_imp_nodes
        n_x, n_yz = classes.n_x_classes, classes.n_yz_classes
        n_tables = (1 if self.uniform_beta else 2) + n_delta / n_yz
        n_columns = int(implicit_node.any(axis=0).sum())
        need = estimate_memory(mesh, n_x, n_yz, n_tables, 3 * n_imp_nodes, n_columns)
        self.memory_estimate = need
        self.memory_limit = memory_limit
        self._planned_factor_bytes = factor_bytes(3 * n_imp_nodes, n_columns)
        if need > memory_limit:
            raise MemoryError(
                f"the 3-D model needs about {need / 1e9:.2f} GB ({mesh.n_nodes} nodes, "
                f"{n_imp_nodes} of them implicit, {n_x}x{n_yz} stencil classes),"
                f" more than memory_limit = {memory_limit / 1e9:.2f} GB: lower frequency_max"
                " or the "
                "domain, or raise memory_limit"
            )

    def _setup_tables(self, classes: StencilClasses, deviating) -> None:
        """The stencil tables of K (and of β K in two-table mode, or else of δ K on the
        deviating cells' rows) and the x-runs."""
        n_x, n_yz = classes.n_x_classes, classes.n_yz_classes
        weights, elems = classes.x_weights, classes.yz_elements
        x_class, size = classes.x_class, n_x * n_yz * 243
        # the kernels' flat tables, extended for the graded zones (zones.zone_table);
        # table and table_b are views of them
        table = hexcore.stencil_tables(weights, elems).reshape(n_x, n_yz, 243)
        self.kernel_table = zones.zone_table(table, weights, elems, x_class)
        self.table = self.kernel_table[:size].reshape(n_x, n_yz, 243)
        if self.uniform_beta:
            self.table_b = np.zeros((0, 1, 243))
            self.kernel_table_b = np.zeros(0)
        else:
            scaled = dict(elems)
            scaled["lam"] = elems["lam"] * elems["b"]
            scaled["mu"] = elems["mu"] * elems["b"]
            tb = hexcore.stencil_tables(weights, scaled).reshape(n_x, n_yz, 243)
            self.kernel_table_b = zones.zone_table(tb, weights, scaled, x_class)
            self.table_b = self.kernel_table_b[:size].reshape(n_x, n_yz, 243)
        self.x_class = x_class
        self.yz_class = classes.yz_class
        self.n_x_classes = n_x
        self.n_yz_classes = n_yz
        # x-runs with the zones' stretches marked (zones.zone_runs)
        self.run_start, self.run_class = zones.zone_runs(x_class, weights)
        self._setup_delta_table(classes, deviating)

    def _setup_delta_table(self, classes: StencilClasses, deviating) -> None:
        """The δ table: δ K of the yz-classes whose cells deviate from the kernel's β (one
        table mode), each node row's δ-class (-1: none), and the padded rows whose v~ their
        stencils read (the predictor copies v~ there, for the corrector to read while other
        threads overwrite v)."""
        nz, ny, _ = self.mesh.shape
        rows, cells = deviating  # assembly.delta_classes
        self.n_delta_classes = n_d = rows.size
        self.delta_class = np.full((ny, nz), -1, dtype=np.int32)
        self._copy_rows = np.zeros((0, 0), dtype=np.bool_)
        if n_d == 0:
            self.table_d = np.zeros((0, 1, 243))
            self.kernel_table_d = np.zeros(0)
            return
        td = hexcore.stencil_tables(classes.x_weights, cells).reshape(self.n_x_classes, n_d, 243)
        # extended for the graded zones as the main table (zones.zone_table)
        self.kernel_table_d = zones.zone_table(td, classes.x_weights, cells, classes.x_class)
        self.table_d = self.kernel_table_d[: td.size].reshape(td.shape)
        of_class = np.full(self.n_yz_classes, -1, dtype=np.int32)
        of_class[rows] = np.arange(n_d, dtype=np.int32)
        self.delta_class = np.ascontiguousarray(of_class[self.yz_class])
        jj, kk = np.nonzero(self.delta_class >= 0)
        copy = np.zeros((nz + 2, ny + 2), dtype=np.bool_)
        for dk in range(3):  # padded rows (k+1+dk-1, j+1+dj-1) of the 9 neighbour rows
            for dj in range(3):
                copy[kk + dk, jj + dj] = True
        self._copy_rows = copy

    def _setup_implicit_part(self) -> None:
        """Implicit node numbering (nested dissection), and the element stiffness K_I and
        damping C_I of the implicit cells (the slab's system matrix)."""
        mesh = self.mesh
        implicit_node = cell_nodes(self.implicit_cell, mesh.shape)
        imp_index, imp_flat, imp_inner = node_numbering(implicit_node)
        kk, jj, ii = np.nonzero(implicit_node)
        # renumbered in nested-dissection order of their columns: the factor's own order
        order, split = nested_dissection(ii, jj)
        new = np.empty_like(order)
        new[order] = np.arange(order.size)
        self.imp_index = imp_index
        if order.size:
            self.imp_index = np.where(imp_index >= 0, new[np.maximum(imp_index, 0)], -1)
        self._imp_flat = imp_flat.reshape(-1, 3)[order].ravel()
        self._imp_inner = imp_inner.reshape(-1, 3)[order].ravel()
        self._imp_split = (3 * split[0], 3 * split[1])
        kk, jj, ii = kk[order], jj[order], ii[order]
        self._imp_free = self.free[:, kk, jj, ii].T.ravel()
        self._imp_free_f = self._imp_free.astype(float)
        self._imp_mass = np.repeat(self.mass[kk, jj, ii], 3)
        self._imp_damp = np.repeat(self.damping[kk, jj, ii], 3)
        ones = np.ones(mesh.element_material.shape)
        scales = (ones, self.beta_cell)
        self.K_I, self.C_I = cell_matrices(
            mesh, self.implicit_cell, self.imp_index, scales, self._implicit_element
        )
        # the kernel's tables hold the implicit cells' own element (incompatible modes
        # folded in): K_I and C_I enter only the slab's system matrix

    def _stable_step(self, partition: CellPartition) -> float:
        """Stable step of the explicit part [s]: Lanczos ω_E, each explicit cell's bound
        scaled by it and shortened by its lagged β (inf where no cell is explicit)."""
        explicit_cell = self._explicit_cell
        if np.any(explicit_cell):
            w_exp = partition.omega_cell[explicit_cell]
            self.omega_bound = float(w_exp.max())
            self.omega_max = self._lanczos_omega_max()
            w = w_exp * (self.omega_max / self.omega_bound)
            xi = 0.5 * self.beta_cell[explicit_cell] * w
            dt_e = 2.0 / w * (np.sqrt(1.0 + xi * xi) - xi)
            return float(min(dt_e.min(), 2.0 / self.omega_max))
        self.omega_bound = self.omega_max = 0.0
        if not math.isfinite(self.max_time_step):
            raise ValueError(
                "every cell is implicit: give max_time_step [s] (an accuracy limit, e.g. "
                "1 / (20 frequency_max)), or lower implicit_below"
            )
        return math.inf

    # -- operators -------------------------------------------------------------------------
    @property
    def _implicit_element(self):
        if self.implicit_element == "incompatible":
            return hexcore.element_stiffness_incompatible
        return hexcore.element_stiffness

    def _apply_explicit_stiffness(self, x_full: np.ndarray) -> np.ndarray:
        """K_E x for a padded SoA field x [N]: all elements by the kernel, minus K_I."""
        nz, ny, nx = self.mesh.shape
        out = np.zeros((3, nz, ny, nx))
        hexcore.stiffness_apply_kernel()(
            out,
            x_full,
            self.kernel_table,
            self.n_yz_classes,
            self.run_start,
            self.run_class,
            self.yz_class,
        )
        if self.n_implicit_nodes:
            flat = out.reshape(-1)
            x_imp = x_full.reshape(-1)[self._imp_flat]
            flat[self._imp_inner] -= self.K_I @ x_imp  # the tables' own implicit elements
        return out

    def _lanczos_omega_max(self) -> float:
        """ω_E [rad/s]: largest ω of K_E φ = ω² M φ on the free dofs, by Lanczos (``eigsh``)
        with the kernel as the mat-vec; Irons' element bound as the fallback."""
        free = self.free
        mass = np.broadcast_to(self.mass, free.shape)[free]
        scale = 1.0 / np.sqrt(mass)
        nz, ny, nx = self.mesh.shape
        x_full = np.zeros((3, nz + 2, ny + 2, nx + 2))
        inner = x_full[:, 1:-1, 1:-1, 1:-1]

        def matvec(x):
            inner[free] = scale * np.ravel(x)
            return scale * self._apply_explicit_stiffness(x_full)[free]

        n = int(free.sum())
        op = spla.LinearOperator((n, n), matvec=matvec, dtype=float)
        try:
            lam = spla.eigsh(op, k=1, which="LA", tol=1e-3, return_eigenvectors=False, ncv=20)
            omega = math.sqrt(float(lam[0]))
        except spla.ArpackNoConvergence:  # pragma: no cover - Lanczos converges in practice
            _checks.warn_user(
                "Lanczos did not converge: using the element bound for ω_max (a smaller, "
                "safe time step)",
                _checks.AccuracyWarning,
            )
            return self.omega_bound
        return min(omega * (1 + 2e-3), self.omega_bound)

    # -- time step ---------------------------------------------------------------------------
    def set_time_step(self, dt: float) -> None:
        """Use the step ``dt`` [s]; refused above the explicit part's stable step. Factorises
        the implicit system for this step."""
        dt = _checks.positive("time_step", dt, "s")
        if dt > self.stable_time_step * (1 + 1e-12):
            raise ValueError(
                f"time_step must be <= the stable step {self.stable_time_step:.6g} s, got {dt!r} s"
            )
        if dt == self.time_step:
            return
        self.time_step = None  # set below, once the factorisation has succeeded
        m_eff = self.mass + GAMMA * dt * self.damping
        self.inv_meff = np.where(self.free, 1.0 / np.where(m_eff > 0, m_eff, 1.0), 0.0)
        self.inv_meff[:, self.imp_index >= 0] = 0.0  # implicit nodes: solved, not divided
        if self.n_implicit_nodes:
            t0 = time.perf_counter()
            diag = self._imp_mass + GAMMA * dt * self._imp_damp
            A = sp.diags(diag) + BETA * dt**2 * self.K_I + GAMMA * dt * self.C_I
            # constrained dofs: identity rows and columns (their acceleration stays 0)
            keep = sp.diags(self._imp_free.astype(float))
            A = keep @ A @ keep + sp.diags((~self._imp_free).astype(float))
            self._lu = None
            self._lu = SlabFactor(A, self._imp_split)
            self.factor_bytes = self._lu.superlu_bytes  # the set-up's peak: SuperLU's L + U
            total = self.memory_estimate + factor_peak_bytes(
                self.factor_bytes - self._planned_factor_bytes
            )
            if total > self.memory_limit:
                self._lu = None
                raise MemoryError(
                    f"the 3-D model needs about {total / 1e9:.2f} GB with the implicit part's "
                    f"factors ({self.factor_bytes / 1e9:.2f} GB for {A.shape[0]} dofs), more "
                    f"than memory_limit = {self.memory_limit / 1e9:.2f} GB: lower frequency_max"
                    " or the "
                    "domain, or raise memory_limit"
                )
            logger.info(
                "implicit part: %d dofs factorised in %.2f s, %.0f MB of factors",
                A.shape[0],
                time.perf_counter() - t0,
                self.factor_bytes / 1e6,
            )
        self.time_step = dt

    def state(self) -> NewmarkState:
        """A state at rest."""
        copy_v = not self.uniform_beta or self.n_delta_classes > 0
        return NewmarkState(self.mesh.shape, 3 * self.n_implicit_nodes, copy_v)

    def step(self, s: NewmarkState, load_index=None, load_force=None, profile=None) -> None:
        """Advance ``s`` by one step, with vertical nodal forces at the end of the step.

        Three compiled calls and no allocation in the big fields: the predictor (and the
        copy of v~ on the rows the δ table reads); the corrector over every plane (K at the
        predictors from the stencil table, the deviating cells' δ K v~ from the δ table on
        their rows only; explicit nodes advanced, the implicit ones' residual into
        ``s.rhs``); the slab's solve and corrector. Loads are a few numpy operations on the
        loaded nodes.

        Parameters
        ----------
        s : NewmarkState
            The state, updated in place.
        load_index : tuple of 3 int arrays, optional
            (k, j, i) of the loaded nodes (unpadded; repeats allowed).
        load_force : ndarray, optional
            Their vertical forces [N], z up.
        profile : dict, optional
            Per-phase wall time [s] accumulated into it (keys ``predict``, ``update``,
            ``load``, ``solve``; ``benchmarks/bench_fem3d_step.py``).
        """
        clock = time.perf_counter
        t = clock() if profile is not None else 0.0

        def lap(name):
            nonlocal t
            if profile is not None:
                now = clock()
                profile[name] = profile.get(name, 0.0) + now - t
                t = now

        dt = self.time_step
        h, g_dt = BETA * dt * dt, GAMMA * dt
        two = not self.uniform_beta
        hexcore.newmark_predict_kernel()(
            s.d, s.v, s.a, s.w, s.vb, self._copy_rows, dt, 0.0 if two else self.beta, two
        )
        lap("predict")
        hexcore.newmark_update_kernel()(
            s.d,
            s.v,
            s.a,
            s.w,
            s.vb,
            self.kernel_table,
            self.kernel_table_b,
            self.kernel_table_d,
            self.n_yz_classes,
            self.n_delta_classes,
            self.run_start,
            self.run_class,
            self.yz_class,
            self.delta_class,
            self.inv_meff,
            self.damping,
            dt,
            s.rhs,
            self.imp_index,
            0,
            self.mesh.shape[0],
        )
        lap("update")
        explicit_load = None
        if load_index is not None:
            k, j, i = load_index
            imp = self.imp_index[k, j, i]
            on_imp = imp >= 0
            if np.any(on_imp):
                np.add.at(s.rhs, 3 * imp[on_imp] + 2, load_force[on_imp])
            if not np.all(on_imp):
                ex = ~on_imp
                explicit_load = (k[ex], j[ex], i[ex], load_force[ex])
            lap("load")
        if self.n_implicit_nodes:
            solve_kernel()(
                s.rhs,
                self._imp_free_f,
                self._imp_flat,
                s.a.reshape(-1),
                s.d.reshape(-1),
                s.v.reshape(-1),
                h,
                g_dt,
                *self._lu.args,
            )
            lap("solve")
        if explicit_load is not None:
            k, j, i, f = explicit_load
            da = f * self.inv_meff[2, k, j, i]
            where = (k + 1, j + 1, i + 1)
            np.add.at(s.a[2], where, da)
            np.add.at(s.d[2], where, h * da)
            np.add.at(s.v[2], where, g_dt * da)
            lap("load")

    def set_initial_load(self, s: NewmarkState, load_index, load_force) -> None:
        """Initial acceleration a_0 = M⁻¹ F_0 of a state at rest under forces at t_0."""
        k, j, i = load_index
        m = np.where(self.free[2, k, j, i], self.mass[k, j, i], np.inf)
        np.add.at(s.a[2], (k + 1, j + 1, i + 1), load_force / m)

    def surface_weights(self, x, y):
        """Surface nodes (k, j, i) and bilinear weights of points (x, y) [m]: see
        :func:`roadvib.fem.box3d.mesh.surface_weights`."""
        return surface_weights(self.mesh, x, y)
