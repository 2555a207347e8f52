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
nodes of implicit elements form one sparse SPD system, factorised once per step size
(SuperLU) and solved once per step.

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
under the road; its factorisation is a 2-D sparse problem (~7 kB of factors per dof,
growing with log2 of the number of columns).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from roadvib import _checks
from roadvib.fem.box3d import hexcore
from roadvib.fem.box3d.mesh import BoxMesh

__all__ = ["BoxModel", "NewmarkState", "estimate_memory"]

logger = logging.getLogger(__name__)

BETA = 0.25  # Newmark β of every node (trapezoidal rule in implicit elements)
GAMMA = 0.5  # Newmark γ: no numerical damping
# padded SoA fields d, v, a, w (+ vb in two-table mode): 3 x 8 B each; inv_meff 24 B;
# damping, mass, implicit index 24 B
_BYTES_PER_NODE = 5 * 3 * 8 + 3 * 8 + 3 * 8
# SuperLU factors of the implicit slab (a 2-D sparse problem: columns of b dofs on an
# (x, y) grid): nnz(L + U) ~ 7.5 b n log2(n_columns), fitted to 43 M (2 planes, 13.7 k
# columns) and 49 M (4 planes, 4 k columns) measured; 12 B per entry
_FACTOR_FILL = 7.5
# each sparse matrix on the implicit or deviating dofs (K_I, C_I, dK_I, dKb_I, dC): 81
# entries per row at 12 B; while they are assembled, the COO lists (576 entries of int64 row,
# column and one value per matrix, per element, ~1/3 element per dof) and the CSR copies
_SPARSE_BYTES_PER_DOF = 81 * 12
_SPARSE_SETUP_BYTES_PER_DOF = 200 * 40


def estimate_memory(
    mesh: BoxMesh,
    n_x_classes: int,
    n_yz_classes: int,
    tables: int,
    implicit_dofs: int = 0,
    implicit_columns: int = 1,
    deviating_dofs: int = 0,
) -> float:
    """Bytes the model of ``mesh`` needs [B]: state and coefficient arrays, stencil tables,
    element temporaries of the set-up, the sparse matrices of the implicit and deviating
    cells and the implicit factorisation (planning estimate, see ``_FACTOR_FILL``)."""
    nodes = mesh.n_nodes * _BYTES_PER_NODE
    table = tables * n_x_classes * n_yz_classes * 243 * 8
    setup = mesh.n_elements * 8 * 6
    sparse = (4 * implicit_dofs + deviating_dofs) * _SPARSE_BYTES_PER_DOF
    sparse += max(implicit_dofs, deviating_dofs) * _SPARSE_SETUP_BYTES_PER_DOF  # one at a time
    return float(nodes + table + setup + sparse + _factor_bytes(implicit_dofs, implicit_columns))


def _factor_bytes(dofs: int, columns: int) -> float:
    """Planning estimate of the implicit slab's SuperLU factors [B]."""
    if dofs == 0:
        return 0.0
    per_column = dofs / max(columns, 1)
    return 12.0 * _FACTOR_FILL * dofs * per_column * math.log2(max(columns, 2))


def _unique_ids(values, decimals=12):
    _, inverse = np.unique(np.round(np.asarray(values, dtype=float), decimals), return_inverse=True)
    return inverse.ravel()


def _incompatible_excess(hx, hy, hz, lam, mu):
    """K_e(incompatible modes) - K_e(trilinear) of box elements [N/m], (n, 24, 24)."""
    return hexcore.element_stiffness_incompatible(hx, hy, hz, lam, mu) - hexcore.element_stiffness(
        hx, hy, hz, lam, mu
    )


def _cell_nodes(cells: np.ndarray, shape) -> np.ndarray:
    """Nodes (nz, ny, nx) of the elements of cross-section cells ``cells`` (ny-1, nz-1),
    for every x."""
    nz, ny, _ = shape
    node_yz = np.zeros((ny, nz), dtype=bool)
    for sb in range(2):
        for sc in range(2):
            node_yz[sb : sb + ny - 1, sc : sc + nz - 1] |= cells
    return np.broadcast_to(node_yz.T[:, :, None], shape)


def _node_numbering(nodes: np.ndarray):
    """Index of the selected nodes (-1 elsewhere; C order over (k, j, i)) and the flat
    indices of their dofs 3 n + p in padded (3, nz+2, ny+2, nx+2) and unpadded SoA fields."""
    nz, ny, nx = nodes.shape
    n = int(nodes.sum())
    index = np.full(nodes.shape, -1, dtype=np.int64)
    index[nodes] = np.arange(n)
    kk, jj, ii = np.nonzero(nodes)
    comp = np.broadcast_to(np.arange(3)[None, :], (n, 3))
    padded = np.ravel_multi_index(
        (comp, kk[:, None] + 1, jj[:, None] + 1, ii[:, None] + 1), (3, nz + 2, ny + 2, nx + 2)
    ).ravel()
    inner = np.ravel_multi_index(
        (comp, kk[:, None], jj[:, None], ii[:, None]), (3, nz, ny, nx)
    ).ravel()
    return index, padded, inner


class NewmarkState:
    """Displacement d [m], velocity v [m/s], acceleration a [m/s²] of every node, padded
    structure-of-arrays fields of shape (3, nz+2, ny+2, nx+2) (component, z, y, x; ghost
    nodes stay zero), plus the kernel's scratch fields and the implicit right-hand side."""

    def __init__(self, shape, n_implicit_dofs: int, two_tables: bool):
        nz, ny, nx = shape
        padded = (3, nz + 2, ny + 2, nx + 2)
        self.d = np.zeros(padded)
        self.v = np.zeros(padded)
        self.a = np.zeros(padded)
        self.w = np.zeros(padded)
        self.vb = np.zeros(padded) if two_tables else np.zeros((3, 1, 1, 1))
        self.rhs = np.zeros(max(n_implicit_dofs, 1))


@dataclass(frozen=True)
class CellPartition:
    """Explicit element bound of every cross-section cell and the implicit-explicit split.

    Attributes
    ----------
    omega_cell : ndarray, shape (ny-1, nz-1)
        Largest element eigenfrequency of each cell over its x sizes [rad/s] (Irons:
        ω_max <= max_e ω_e); 0 for void cells.
    implicit_cell : ndarray of bool, shape (ny-1, nz-1)
        Cells integrated implicitly.
    bulk_element_step : float
        Volume-weighted median of the cells' explicit bounds 2/ω_e [s].
    n_x_classes, n_yz_classes : int
        Distinct element sizes along x, and distinct (material, hy, hz) cells [-].
    """

    omega_cell: np.ndarray
    implicit_cell: np.ndarray
    bulk_element_step: float
    n_x_classes: int
    n_yz_classes: int

    def explicit_step_bound(self) -> float:
        """Stable step of the explicit cells by the element bound, 2 / max ω_e [s] (at
        most the true stable step: Lanczos on the assembled operator finds a lower ω)."""
        explicit = (self.omega_cell > 0) & ~self.implicit_cell
        return 2.0 / float(self.omega_cell[explicit].max()) if np.any(explicit) else math.inf

    def implicit_size(self, shape) -> tuple[int, int]:
        """Nodes of the implicit cells and their (x, y) columns [-] in a mesh of node
        counts ``shape`` (nz, ny, nx)."""
        implicit_node = _cell_nodes(self.implicit_cell, shape)
        return int(implicit_node.sum()), int(implicit_node.any(axis=0).sum())


def cell_partition(mesh: BoxMesh, implicit_below: float) -> CellPartition:
    """The explicit element bound of every cell of ``mesh`` and the cells that go implicit
    (bound below ``implicit_below`` × the bulk's) -- cheap: one small eigenproblem per
    distinct element, so the run can be planned before anything large is allocated."""
    hx, hy, hz = np.diff(mesh.x_nodes), np.diff(mesh.y_nodes), np.diff(mesh.z_nodes)
    mats = mesh.materials
    lam_m = np.array([m.lame_lambda for m in mats])
    mu_m = np.array([m.shear_modulus for m in mats])
    rho_m = np.array([m.density for m in mats])
    emat = mesh.element_material  # (ny-1, nz-1), -1: void
    solid = emat >= 0

    # -- explicit element bound of every cell (Irons: ω_max <= max_e ω_e) ------------------
    hx_u = np.unique(hx)
    je, ke = np.nonzero(solid)
    ekey = np.column_stack([emat[je, ke], _unique_ids(hy)[je], _unique_ids(hz)[ke]])
    _, efirst, einv = np.unique(ekey, axis=0, return_index=True, return_inverse=True)
    cj, ck = je[efirst], ke[efirst]
    n_cls = cj.size
    tile = np.tile(np.arange(n_cls), hx_u.size)
    hx_all = np.repeat(hx_u, n_cls)
    kmat = hexcore.element_stiffness(
        hx_all, hy[cj][tile], hz[ck][tile], lam_m[emat[cj, ck]][tile], mu_m[emat[cj, ck]][tile]
    )
    lam_max = np.linalg.eigvalsh(kmat)[:, -1]
    node_mass = rho_m[emat[cj, ck]][tile] * hx_all * hy[cj][tile] * hz[ck][tile] / 8.0
    omega_cls = np.sqrt(lam_max / node_mass).reshape(hx_u.size, n_cls).max(axis=0)
    omega_cell = np.zeros(emat.shape)
    omega_cell[je, ke] = omega_cls[einv.ravel()]

    # -- partition: implicit where the cell's bound is far below the bulk's -----------------
    # the bulk's bound: the volume-weighted median over the physical domain's cells (by
    # count, the many thin pavement cells would outvote the soil)
    physical_cell = solid & (mesh.zone_y[:, None] == 0) & (mesh.zone_z[None, :] == 0)
    dt_cell = np.where(solid, 2.0 / np.where(solid, omega_cell, 1.0), np.inf)
    area = (hy[:, None] * hz[None, :])[physical_cell]
    order = np.argsort(dt_cell[physical_cell])
    half = np.searchsorted(np.cumsum(area[order]), 0.5 * area.sum())
    median_dt = float(dt_cell[physical_cell][order][half])
    implicit_cell = solid & (dt_cell < implicit_below * median_dt)
    return CellPartition(omega_cell, implicit_cell, median_dt, hx_u.size, n_cls)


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
        nz, ny, nx = mesh.shape
        hx, hy, hz = np.diff(mesh.x_nodes), np.diff(mesh.y_nodes), np.diff(mesh.z_nodes)
        mats = mesh.materials
        lam_m = np.array([m.lame_lambda for m in mats])
        mu_m = np.array([m.shear_modulus for m in mats])
        rho_m = np.array([m.density for m in mats])
        emat = mesh.element_material  # (ny-1, nz-1), -1: void
        solid = emat >= 0
        safe_mat = np.where(solid, emat, 0)

        partition = cell_partition(mesh, self.implicit_below)
        omega_cell = partition.omega_cell
        implicit_cell = partition.implicit_cell
        explicit_cell = solid & ~implicit_cell
        self.implicit_cell = implicit_cell
        self.bulk_element_step = partition.bulk_element_step

        # -- damping per cell: β capped in explicit cells only ------------------------------
        alpha_m = np.array(alpha_material, dtype=float)
        beta_m = np.array(beta_material, dtype=float)
        alpha_cell = np.where(solid, alpha_m[safe_mat], 0.0)
        beta_cell = np.where(solid, beta_m[safe_mat], 0.0)
        for k in range(len(mats)):
            sel = explicit_cell & (emat == k)
            if not np.any(sel) or beta_m[k] == 0:
                continue
            cap = 2.0 * max_damping_xi / float(omega_cell[sel].max())
            if beta_m[k] > cap:
                lost = beta_m[k] - cap
                logger.warning(
                    "%s: stiffness-proportional damping β = %.3g s capped at %.3g s in its "
                    "explicit cells (explicit step); the loss is restored as mass-proportional "
                    "damping α += %.3g 1/s matched at %.3g Hz",
                    mats[k].name or f"material {k}",
                    beta_m[k],
                    cap,
                    lost * band_omega**2,
                    band_omega / (2 * math.pi),
                )
                alpha_cell[sel] += lost * band_omega**2
                beta_cell[sel] = cap
        self.alpha_cell, self.beta_cell = alpha_cell, beta_cell
        # The kernel applies one β to every element (w = d~ + β v~, one stencil table): the
        # β of most explicit cells (the bulk soil). Cells whose β differs -- pavement courses,
        # the implicit cells' uncapped β -- get the difference as a sparse term on their
        # nodes, taken at v~ like the kernel's. Where such cells are more than a quarter of
        # the explicit ones a second table (β K, applied to v~ by the kernel) is used instead
        # (the break-even between the two was not measured).
        if np.any(explicit_cell):
            values, counts = np.unique(beta_cell[explicit_cell], return_counts=True)
            bulk_beta = float(values[np.argmax(counts)])
            odd = explicit_cell & ~np.isclose(beta_cell, bulk_beta, rtol=1e-12, atol=0.0)
            self.uniform_beta = bool(odd.sum() <= 0.25 * explicit_cell.sum())
        else:
            bulk_beta, self.uniform_beta = 0.0, True
        self.beta = bulk_beta if self.uniform_beta else None
        kernel_beta = np.where(solid, bulk_beta, 0.0) if self.uniform_beta else beta_cell
        delta_beta = np.where(solid, beta_cell - kernel_beta, 0.0)
        deviating_cell = solid & (np.abs(delta_beta) > 1e-12 * max(float(beta_cell.max()), 1e-30))

        # -- x-classes: (h_x left, h_x right) of each node, 0 where no element ---------------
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

        # -- yz-classes: the four (je, ke) cells around node (j, k), by kind and size --------
        kind_key = np.column_stack([safe_mat.ravel(), np.round(kernel_beta.ravel(), 15)])
        _, kind = np.unique(kind_key, axis=0, return_inverse=True)
        kind = np.where(solid, kind.reshape(emat.shape), -1)
        hy_id = np.concatenate([[-1], _unique_ids(hy), [-1]])
        hz_id = np.concatenate([[-1], _unique_ids(hz), [-1]])
        kind_pad = np.full((ny + 1, nz + 1), -1, dtype=int)
        kind_pad[1:-1, 1:-1] = kind
        keys = []
        for sb in range(2):
            for sc in range(2):
                m = kind_pad[sb : sb + ny, sc : sc + nz]
                present = m >= 0
                keys += [
                    m,
                    np.where(present, hy_id[sb : sb + ny][:, None], -1),
                    np.where(present, hz_id[sc : sc + nz][None, :], -1),
                ]
        keys = np.stack(keys, axis=-1).reshape(ny * nz, -1)
        _, first_yz, yz_class = np.unique(keys, axis=0, return_index=True, return_inverse=True)
        yz_class = yz_class.reshape(ny, nz).astype(np.int32)
        jr, kr = np.unravel_index(first_yz, (ny, nz))
        hy_pad = np.concatenate([[1.0], hy, [1.0]])
        hz_pad = np.concatenate([[1.0], hz, [1.0]])
        mat_pad = np.full((ny + 1, nz + 1), -1, dtype=int)
        mat_pad[1:-1, 1:-1] = emat
        kb_pad = np.zeros((ny + 1, nz + 1))
        kb_pad[1:-1, 1:-1] = kernel_beta
        elems = {name: np.zeros((first_yz.size, 2, 2)) for name in ("hy", "hz", "lam", "mu", "b")}
        elems["present"] = np.zeros((first_yz.size, 2, 2), dtype=bool)
        for sb in range(2):
            for sc in range(2):
                m = mat_pad[jr + sb, kr + sc]
                ok = m >= 0
                safe = np.where(ok, m, 0)
                elems["present"][:, sb, sc] = ok
                elems["hy"][:, sb, sc] = hy_pad[jr + sb]
                elems["hz"][:, sb, sc] = hz_pad[kr + sc]
                elems["lam"][:, sb, sc] = np.where(ok, lam_m[safe], 0.0)
                elems["mu"][:, sb, sc] = np.where(ok, mu_m[safe], 0.0)
                elems["b"][:, sb, sc] = np.where(ok, kb_pad[jr + sb, kr + sc], 0.0)

        # -- implicit nodes: every node of an implicit cell, for all x ----------------------
        implicit_node = _cell_nodes(implicit_cell, (nz, ny, nx))
        n_imp_nodes = int(implicit_node.sum())
        self.n_implicit_nodes = n_imp_nodes
        n_tables = 1 if self.uniform_beta else 2
        n_columns = int(implicit_node.any(axis=0).sum())
        n_dev_nodes = int(_cell_nodes(deviating_cell, (nz, ny, nx)).sum())
        need = estimate_memory(
            mesh,
            first.size,
            first_yz.size,
            n_tables,
            3 * n_imp_nodes,
            n_columns,
            3 * n_dev_nodes,
        )
        self.memory_estimate = need
        self.memory_limit = memory_limit
        self._planned_factor_bytes = _factor_bytes(3 * n_imp_nodes, n_columns)
        if need > memory_limit:
            raise MemoryError(
                f"the 3-D model needs about {need / 1e9:.2f} GB ({mesh.n_nodes} nodes, "
                f"{n_imp_nodes} of them implicit, {first.size}x{first_yz.size} stencil classes),"
                f" more than memory_limit = {memory_limit / 1e9:.2f} GB: lower frequency_max"
                " or the "
                "domain, or raise memory_limit"
            )

        table = hexcore.stencil_tables(weights, elems)
        self.table = np.ascontiguousarray(table.reshape(first.size, first_yz.size, 243))
        if self.uniform_beta:
            self.table_b = np.zeros((0, 1, 243))
        else:
            scaled = dict(elems)
            scaled["lam"] = elems["lam"] * elems["b"]
            scaled["mu"] = elems["mu"] * elems["b"]
            tb = hexcore.stencil_tables(weights, scaled)
            self.table_b = np.ascontiguousarray(tb.reshape(first.size, first_yz.size, 243))
        self.x_class = x_class
        self.yz_class = yz_class
        self.n_x_classes = first.size
        self.n_yz_classes = first_yz.size
        self.run_start, self.run_class = hexcore.x_runs(x_class)

        # -- lumped mass and diagonal damping: element values summed onto their 8 nodes -------
        rho_e = np.where(solid, rho_m[safe_mat], 0.0)  # (ny-1, nz-1)
        vol = hz[:, None, None] * hy[None, :, None] * hx[None, None, :]  # (nz-1, ny-1, nx-1)
        mass_e = rho_e.T[:, :, None] * vol / 8.0
        alpha_max_e = np.asarray(alpha_zone_max)[safe_mat].T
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
        damp_e = mass_e * (alpha_cell.T[:, :, None] + zone_alpha)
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

        free = np.ones((3, nz, ny, nx), dtype=bool)
        free[:, mass <= 0] = False  # nodes inside a void
        free[:, 0] = False  # bottom of the zone
        free[:, :, -1] = False  # far side across the road
        free[:, :, :, -1] = False  # far end along the road
        if mesh.symmetric_y:
            free[1, :, 0, :] = False
        else:
            free[:, :, 0] = False
        if mesh.symmetric_x:
            free[0, :, :, 0] = False
        else:
            free[:, :, :, 0] = False
        self.free = free

        # -- implicit part: index, element stiffness K_I and damping C_I --------------------
        self.imp_index, self._imp_flat, self._imp_inner = _node_numbering(implicit_node)
        kk, jj, ii = np.nonzero(implicit_node)
        self._imp_free = free[:, kk, jj, ii].T.ravel()
        self._imp_mass = np.repeat(mass[kk, jj, ii], 3)
        self._imp_damp = np.repeat(damp[kk, jj, ii], 3)
        geometry = (hx, hy, hz, lam_m, mu_m, emat)
        ones = np.ones(emat.shape)
        self.K_I, self.C_I = self._cell_matrices(
            geometry, implicit_cell, self.imp_index, (ones, beta_cell), self._implicit_element
        )
        # the kernel's tables hold trilinear elements everywhere: in implicit cells with
        # incompatible modes the difference K_e - K_e(Q1) is applied here (at d~, and β
        # times it at v~)
        if self.implicit_element == "incompatible":
            self.dK_I, self.dKb_I = self._cell_matrices(
                geometry, implicit_cell, self.imp_index, (ones, beta_cell), _incompatible_excess
            )
        else:
            self.dK_I = self.dKb_I = sp.csr_matrix((3 * n_imp_nodes, 3 * n_imp_nodes))
        # -- the β the kernel does not apply: sparse, on the deviating cells' nodes ----------
        deviating_node = _cell_nodes(deviating_cell, (nz, ny, nx))
        dev_index, self._dev_flat, self._dev_inner = _node_numbering(deviating_node)
        (self.dC,) = self._cell_matrices(geometry, deviating_cell, dev_index, (delta_beta,))
        dev_imp = self.imp_index[deviating_node]  # -1: an explicit node
        self._dev_imp = np.repeat(3 * dev_imp, 3) + np.tile(np.arange(3), dev_imp.size)
        self._dev_on_imp = np.repeat(dev_imp >= 0, 3)
        self._lu = None
        self._pool = None
        planes = np.flatnonzero(implicit_node.any(axis=(1, 2)))
        self._implicit_planes = (int(planes[0]), int(planes[-1]) + 1) if planes.size else (0, 0)

        # -- stable step of the explicit part -----------------------------------------------
        if np.any(explicit_cell):
            w_exp = omega_cell[explicit_cell]
            self.omega_bound = float(w_exp.max())
            self.omega_max = self._lanczos_omega_max()
            w = w_exp * (self.omega_max / self.omega_bound)
            xi = 0.5 * beta_cell[explicit_cell] * w
            dt_e = 2.0 / w * (np.sqrt(1.0 + xi * xi) - xi)
            stable = float(min(dt_e.min(), 2.0 / self.omega_max))
        else:
            self.omega_bound = self.omega_max = 0.0
            stable = math.inf
            if not math.isfinite(self.max_time_step):
                raise ValueError(
                    "every cell is implicit: give max_time_step [s] (an accuracy limit, e.g. "
                    "1 / (20 frequency_max)), or lower implicit_below"
                )
        self.stable_time_step = stable
        self.time_step = None
        self.set_time_step(min(courant * stable, self.max_time_step))
        self.timings = {"setup": time.perf_counter() - t0}
        logger.info(
            "3-D model: %d nodes (%d x %d x %d), %d implicit, %d x %d stencil classes, step "
            "%.3g s (explicit part stable below %.3g s), %.2f GB estimated, set up in %.2f s",
            mesh.n_nodes,
            nx,
            ny,
            nz,
            n_imp_nodes,
            self.n_x_classes,
            self.n_yz_classes,
            self.time_step,
            stable,
            need / 1e9,
            self.timings["setup"],
        )

    # -- set-up helpers ------------------------------------------------------------------------
    @property
    def _implicit_element(self):
        if self.implicit_element == "incompatible":
            return hexcore.element_stiffness_incompatible
        return hexcore.element_stiffness

    def _cell_matrices(self, geometry, cells, node_index, scales, element=None):
        """Σ over the elements of ``cells`` of scale[cell] K_e, one sparse matrix per scale
        array (shape (ny-1, nz-1)), on dofs 3 n + p with n = ``node_index`` of the node;
        K_e from ``element`` (default: the trilinear box)."""
        element = hexcore.element_stiffness if element is None else element
        hx, hy, hz, lam_m, mu_m, emat = geometry
        n = 3 * int(node_index.max(initial=-1) + 1)
        if n == 0:
            return tuple(sp.csr_matrix((0, 0)) for _ in scales)
        nx = self.mesh.shape[2]
        cj, ck = np.nonzero(cells)
        n_x = nx - 1
        # element stiffness per (cell, h_x class); elements of a cell along x share a class
        hx_ids = _unique_ids(hx)
        hx_u = np.array([hx[hx_ids == u][0] for u in range(hx_ids.max() + 1)])
        m = emat[cj, ck]
        ke_cls = element(
            np.repeat(hx_u, cj.size),
            np.tile(hy[cj], hx_u.size),
            np.tile(hz[ck], hx_u.size),
            np.tile(lam_m[m], hx_u.size),
            np.tile(mu_m[m], hx_u.size),
        ).reshape(hx_u.size, cj.size, 24, 24)
        rows, cols, values = [], [], [[] for _ in scales]
        local = [(a, b, c) for c in range(2) for b in range(2) for a in range(2)]
        ie = np.arange(n_x)
        for e in range(cj.size):  # a loop over cross-section cells, vectorised along x
            nodes = np.stack(
                [node_index[ck[e] + c, cj[e] + b, ie + a] for a, b, c in local], axis=1
            )  # (n_x, 8), local node order a + 2b + 4c
            dofs = (3 * nodes[:, :, None] + np.arange(3)).reshape(n_x, 24)
            block = ke_cls[hx_ids, e].ravel()  # (n_x, 24, 24)
            rows.append(np.repeat(dofs, 24, axis=1).ravel())
            cols.append(np.tile(dofs, (1, 24)).ravel())
            for out, scale in zip(values, scales, strict=True):
                out.append(scale[cj[e], ck[e]] * block)
        r, c = np.concatenate(rows), np.concatenate(cols)
        return tuple(sp.csr_matrix((np.concatenate(v), (r, c)), shape=(n, n)) for v in values)

    def _apply_explicit_stiffness(self, x_full: np.ndarray) -> np.ndarray:
        """K_E x for a padded SoA field x [N]: all elements by the kernel, minus K_I."""
        nz, ny, nx = self.mesh.shape
        out = np.zeros((3, nz, ny, nx))
        hexcore.stiffness_apply_kernel()(
            out,
            x_full,
            self.table.ravel(),
            self.n_yz_classes,
            self.run_start,
            self.run_class,
            self.yz_class,
        )
        if self.n_implicit_nodes:
            flat = out.reshape(-1)
            x_imp = x_full.reshape(-1)[self._imp_flat]
            flat[self._imp_inner] -= self.K_I @ x_imp - self.dK_I @ x_imp  # trilinear K_I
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
            logger.warning("Lanczos did not converge: using the element bound for ω_max")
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
            self._lu = spla.splu(
                A.tocsc(),
                permc_spec="MMD_AT_PLUS_A",
                diag_pivot_thresh=0.0,
                options={"SymmetricMode": True},
            )
            self.factor_bytes = 12.0 * self._lu.nnz  # L + U, values and row indices
            total = self.memory_estimate - self._planned_factor_bytes + self.factor_bytes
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
        return NewmarkState(self.mesh.shape, 3 * self.n_implicit_nodes, not self.uniform_beta)

    def step(self, s: NewmarkState, load_index=None, load_force=None) -> None:
        """Advance ``s`` by one step, with vertical nodal forces at the end of the step.

        Parameters
        ----------
        s : NewmarkState
            The state, updated in place.
        load_index : tuple of 3 int arrays, optional
            (k, j, i) of the loaded nodes (unpadded; repeats allowed).
        load_force : ndarray, optional
            Their vertical forces [N], z up.
        """
        dt = self.time_step
        two = not self.uniform_beta
        hexcore.newmark_predict_kernel()(
            s.d, s.v, s.a, s.w, s.vb, dt, 0.0 if two else self.beta, two
        )
        if self.dC.nnz:  # the β the kernel does not apply, at v~ (before the corrector)
            excess = self.dC @ s.v.reshape(-1)[self._dev_flat]
        update = hexcore.newmark_update_kernel()
        args = (
            s.d,
            s.v,
            s.a,
            s.w,
            s.vb,
            self.table.ravel(),
            self.table_b.ravel(),
            self.n_yz_classes,
            self.run_start,
            self.run_class,
            self.yz_class,
            self.inv_meff,
            self.damping,
            dt,
            s.rhs,
            self.imp_index,
        )
        nz = self.mesh.shape[0]
        k_lo, k_hi = self._implicit_planes
        # the planes that hold implicit nodes first: their right-hand side is then complete
        # and its solve (one thread, SuperLU releases the GIL) overlaps the other planes
        update(*args, k_lo, k_hi)
        if self.dC.nnz:
            on_imp = self._dev_on_imp
            s.rhs[self._dev_imp[on_imp]] -= excess[on_imp]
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
        solving = None
        if self.n_implicit_nodes:
            rhs = s.rhs
            if self.dK_I.nnz:  # incompatible modes: the part the kernel's tables lack
                rhs -= self.dK_I @ s.d.reshape(-1)[self._imp_flat]
                rhs -= self.dKb_I @ s.v.reshape(-1)[self._imp_flat]
            rhs *= self._imp_free
            solving = self._solver().submit(self._lu.solve, rhs)
        update(*args, 0, k_lo)
        update(*args, k_hi, nz)
        if self.dC.nnz:
            ex = ~self._dev_on_imp
            da = -excess[ex] * self.inv_meff.reshape(-1)[self._dev_inner[ex]]
            flat = self._dev_flat[ex]
            s.a.reshape(-1)[flat] += da
            s.d.reshape(-1)[flat] += BETA * dt * dt * da
            s.v.reshape(-1)[flat] += GAMMA * dt * da
        if explicit_load is not None:
            k, j, i, f = explicit_load
            da = f * self.inv_meff[2, k, j, i]
            where = (k + 1, j + 1, i + 1)
            np.add.at(s.a[2], where, da)
            np.add.at(s.d[2], where, BETA * dt * dt * da)
            np.add.at(s.v[2], where, GAMMA * dt * da)
        if solving is not None:
            acc = solving.result()
            flat = self._imp_flat
            s.a.reshape(-1)[flat] = acc
            s.d.reshape(-1)[flat] += BETA * dt * dt * acc
            s.v.reshape(-1)[flat] += GAMMA * dt * acc

    def _solver(self):
        """One worker thread for the implicit solve."""
        if self._pool is None:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="roadvib-solve")
        return self._pool

    def set_initial_load(self, s: NewmarkState, load_index, load_force) -> None:
        """Initial acceleration a_0 = M⁻¹ F_0 of a state at rest under forces at t_0."""
        k, j, i = load_index
        m = np.where(self.free[2, k, j, i], self.mass[k, j, i], np.inf)
        np.add.at(s.a[2], (k + 1, j + 1, i + 1), load_force / m)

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
