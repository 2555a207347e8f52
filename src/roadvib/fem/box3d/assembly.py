"""Set-up stages of the 3-D box model (:class:`~roadvib.fem.box3d.model.BoxModel`).

Each stage is a function of the mesh and of the previous stages' results, in the order
:class:`BoxModel` runs them:

1. :func:`cell_partition` -- explicit element bound of every cross-section cell, and the
   cells that go implicit (cheap: also used to plan a run before anything is allocated);
2. :func:`cell_damping` -- Rayleigh α, β per cell, β capped in explicit cells;
3. :func:`kernel_beta` -- the one β the stencil kernel applies, and the cells that deviate;
4. :func:`x_classes`, :func:`yz_classes` -- node-stencil classes (the stencil tables'
   indices, :func:`roadvib.fem.box3d.hexcore.stencil_tables`), and :func:`delta_classes`
   -- the classes whose cells deviate from the kernel's β, and their δ-scaled cells;
5. :func:`cell_nodes`, :func:`estimate_memory` -- implicit nodes and the memory check;
6. :func:`lumped_mass`, :func:`free_dofs` -- lumped mass, diagonal damping, constraints;
7. :func:`cell_matrices` -- sparse matrices of the implicit cells.

Arrays over cross-section cells have shape (ny-1, nz-1) (the mesh is invariant along x);
nodal fields (nz, ny, nx), dof fields (3, nz, ny, nx).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from roadvib import _checks
from roadvib.fem.box3d import hexcore
from roadvib.fem.box3d.mesh import BoxMesh

__all__ = [
    "CellFields",
    "CellPartition",
    "KernelBeta",
    "StencilClasses",
    "cell_damping",
    "cell_fields",
    "cell_matrices",
    "cell_nodes",
    "cell_partition",
    "delta_classes",
    "estimate_memory",
    "factor_bytes",
    "factor_peak_bytes",
    "free_dofs",
    "incompatible_excess",
    "kernel_beta",
    "lumped_mass",
    "node_numbering",
    "stencil_classes",
    "unique_ids",
    "x_classes",
    "yz_classes",
]

# padded SoA fields d, v, a, w (+ vb: v~ read by the second or the δ table): 3 x 8 B each;
# inv_meff 24 B; damping, mass, implicit index 24 B
_BYTES_PER_NODE = 5 * 3 * 8 + 3 * 8 + 3 * 8
# SuperLU factors of the implicit slab (a 2-D sparse problem: columns of b dofs on an
# (x, y) grid) in its nested-dissection order (roadvib.fem.box3d.slab): nnz(L + U) ~
# 3.9 b n log2(n_columns), measured 23.3 M at 42.6 k dofs (4 planes, 3552 columns; the
# minimum-degree order of SuperLU filled 43.7 M there); 12 B per entry. The set-up's peak
# holds SuperLU's L + U and one copy of U or L (_FACTOR_PEAK); the step keeps L alone.
_FACTOR_FILL = 3.9
_FACTOR_PEAK = 1.5
# each sparse matrix on the implicit dofs (K_I, C_I, and while the factor is made, the
# system matrix and its constrained copy): 81 entries per row at 12 B; while they are
# assembled, the COO lists (576 entries of int64 row, column and one value per matrix, per
# element, ~1/3 element per dof) and the CSR copies
_SPARSE_BYTES_PER_DOF = 81 * 12
_SPARSE_SETUP_BYTES_PER_DOF = 200 * 40


# -- helpers --------------------------------------------------------------------------------
def unique_ids(values, decimals=12) -> np.ndarray:
    """Index of each value among the distinct values, rounded to ``decimals`` [-]."""
    _, inverse = np.unique(np.round(np.asarray(values, dtype=float), decimals), return_inverse=True)
    return inverse.ravel()


def incompatible_excess(hx, hy, hz, lam, mu):
    """K_e(incompatible modes) - K_e(trilinear) of box elements [N/m], (n, 24, 24)."""
    return hexcore.element_stiffness_incompatible(hx, hy, hz, lam, mu) - hexcore.element_stiffness(
        hx, hy, hz, lam, mu
    )


def cell_nodes(cells: np.ndarray, shape) -> np.ndarray:
    """Nodes (nz, ny, nx) of the elements of cross-section cells ``cells`` (ny-1, nz-1),
    for every x."""
    nz, ny, _ = shape
    node_yz = np.zeros((ny, nz), dtype=bool)
    for sb in range(2):
        for sc in range(2):
            node_yz[sb : sb + ny - 1, sc : sc + nz - 1] |= cells
    return np.broadcast_to(node_yz.T[:, :, None], shape)


def node_numbering(nodes: np.ndarray):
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


@dataclass(frozen=True, eq=False)
class CellFields:
    """Element sizes along each axis [m], Lamé λ, μ [Pa] and density ρ [kg/m³] of each
    material, and the material of each cross-section cell (``emat``, -1: void; ``safe``:
    0 in voids, for indexing; ``solid``: not void)."""

    hx: np.ndarray
    hy: np.ndarray
    hz: np.ndarray
    lam: np.ndarray
    mu: np.ndarray
    rho: np.ndarray
    emat: np.ndarray
    solid: np.ndarray
    safe: np.ndarray


def cell_fields(mesh: BoxMesh) -> CellFields:
    """The :class:`CellFields` of ``mesh``."""
    mats = mesh.materials
    emat = mesh.element_material  # (ny-1, nz-1), -1: void
    solid = emat >= 0
    return CellFields(
        hx=np.diff(mesh.x_nodes),
        hy=np.diff(mesh.y_nodes),
        hz=np.diff(mesh.z_nodes),
        lam=np.array([m.lame_lambda for m in mats]),
        mu=np.array([m.shear_modulus for m in mats]),
        rho=np.array([m.density for m in mats]),
        emat=emat,
        solid=solid,
        safe=np.where(solid, emat, 0),
    )


# -- 1. partition ---------------------------------------------------------------------------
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
        implicit_node = cell_nodes(self.implicit_cell, shape)
        return int(implicit_node.sum()), int(implicit_node.any(axis=0).sum())


def cell_partition(mesh: BoxMesh, implicit_below: float) -> CellPartition:
    """The explicit element bound of every cell of ``mesh`` and the cells that go implicit
    (bound below ``implicit_below`` × the bulk's) -- cheap: one small eigenproblem per
    distinct element, so the run can be planned before anything large is allocated."""
    f = cell_fields(mesh)
    hx, hy, hz, emat, solid = f.hx, f.hy, f.hz, f.emat, f.solid

    # -- explicit element bound of every cell (Irons: ω_max <= max_e ω_e) ------------------
    hx_u = np.unique(hx)
    je, ke = np.nonzero(solid)
    ekey = np.column_stack([emat[je, ke], unique_ids(hy)[je], unique_ids(hz)[ke]])
    _, efirst, einv = np.unique(ekey, axis=0, return_index=True, return_inverse=True)
    cj, ck = je[efirst], ke[efirst]
    n_cls = cj.size
    tile = np.tile(np.arange(n_cls), hx_u.size)
    hx_all = np.repeat(hx_u, n_cls)
    kmat = hexcore.element_stiffness(
        hx_all, hy[cj][tile], hz[ck][tile], f.lam[emat[cj, ck]][tile], f.mu[emat[cj, ck]][tile]
    )
    lam_max = np.linalg.eigvalsh(kmat)[:, -1]
    node_mass = f.rho[emat[cj, ck]][tile] * hx_all * hy[cj][tile] * hz[ck][tile] / 8.0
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


# -- 2. damping per cell --------------------------------------------------------------------
def cell_damping(
    mesh: BoxMesh,
    alpha_material,
    beta_material,
    partition: CellPartition,
    max_damping_xi: float,
    band_omega: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Rayleigh α [1/s] and β [s] of every cross-section cell (0 in voids).

    In the explicit cells of a material whose β would give ξ_e = β ω_e / 2 above
    ``max_damping_xi``, β is capped and the loss restored as α at ``band_omega`` [rad/s]
    (an :class:`~roadvib.AssumptionWarning` says so); implicit cells keep their β.
    """
    f = cell_fields(mesh)
    explicit_cell = f.solid & ~partition.implicit_cell
    omega_cell = partition.omega_cell
    alpha_m = np.array(alpha_material, dtype=float)
    beta_m = np.array(beta_material, dtype=float)
    alpha_cell = np.where(f.solid, alpha_m[f.safe], 0.0)
    beta_cell = np.where(f.solid, beta_m[f.safe], 0.0)
    for k, material in enumerate(mesh.materials):
        sel = explicit_cell & (f.emat == k)
        if not np.any(sel) or beta_m[k] == 0:
            continue
        cap = 2.0 * max_damping_xi / float(omega_cell[sel].max())
        if beta_m[k] > cap:
            lost = beta_m[k] - cap
            _checks.warn_user(
                f"{material.name or f'material {k}'}: stiffness-proportional damping β = "
                f"{beta_m[k]:.3g} s capped at {cap:.3g} s in its explicit cells (explicit "
                "step); the loss is restored as mass-proportional damping α += "
                f"{lost * band_omega**2:.3g} 1/s matched at {band_omega / (2 * math.pi):.3g} Hz",
                _checks.AssumptionWarning,
            )
            alpha_cell[sel] += lost * band_omega**2
            beta_cell[sel] = cap
    return alpha_cell, beta_cell


# -- 3. the kernel's β ----------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class KernelBeta:
    """How the stiffness-proportional damping β K is applied.

    Attributes
    ----------
    uniform : bool
        One stencil table: the kernel applies ``bulk`` to every element (w = d~ + β v~);
        else a second table β K applied to v~.
    bulk : float
        The β of most explicit cells [s] (0 if none).
    kernel : ndarray, shape (ny-1, nz-1)
        β the kernel applies in each cell [s].
    delta : ndarray, shape (ny-1, nz-1)
        β the kernel does not apply (cell β - kernel β) [s].
    deviating_cell : ndarray of bool, shape (ny-1, nz-1)
        Cells with a non-zero ``delta`` (the kernel adds δ K v~ on their nodes' rows from a
        third table, :func:`delta_classes`).
    """

    uniform: bool
    bulk: float
    kernel: np.ndarray
    delta: np.ndarray
    deviating_cell: np.ndarray


def kernel_beta(beta_cell: np.ndarray, explicit_cell: np.ndarray, solid: np.ndarray) -> KernelBeta:
    """Split the cells' β between the kernel's bulk value and a per-cell correction.

    The kernel applies one β to every element (w = d~ + β v~, one stencil table): the β of
    most explicit cells (the bulk soil). Cells whose β differs -- pavement courses, the
    implicit cells' uncapped β -- get the difference δ = β_cell - β_bulk: the kernel adds
    δ K v~ on their nodes' rows only, from a small third table (:func:`delta_classes`),
    taken at v~ like the bulk's. Where such cells are more than a quarter of the explicit
    ones a second full table (β K, applied to v~ on every row) is used instead (the
    break-even between the two was not measured).
    """
    if np.any(explicit_cell):
        values, counts = np.unique(beta_cell[explicit_cell], return_counts=True)
        bulk_beta = float(values[np.argmax(counts)])
        odd = explicit_cell & ~np.isclose(beta_cell, bulk_beta, rtol=1e-12, atol=0.0)
        uniform = bool(odd.sum() <= 0.25 * explicit_cell.sum())
    else:
        bulk_beta, uniform = 0.0, True
    kernel = np.where(solid, bulk_beta, 0.0) if uniform else beta_cell
    delta = np.where(solid, beta_cell - kernel, 0.0)
    deviating = solid & (np.abs(delta) > 1e-12 * max(float(beta_cell.max()), 1e-30))
    return KernelBeta(uniform, bulk_beta, kernel, delta, deviating)


# -- 4. stencil classes ---------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class StencilClasses:
    """Node-stencil classes of a mesh (see :mod:`roadvib.fem.box3d.hexcore`).

    Attributes
    ----------
    x_class : ndarray of int32, shape (nx,)
        x-class of each node column i: its (h_x left, h_x right).
    x_weights : ndarray, shape (n_x_classes, 2, 3)
        Weights (1/h_x, 1, h_x) of each x-class's two sides.
    yz_class : ndarray of int32, shape (ny, nz)
        yz-class of each node (j, k): the four cells around it by kind and size.
    yz_elements : dict
        The four cells around each yz-class: ``present``, ``incompatible``, ``hy``, ``hz``,
        ``lam``, ``mu``, the cell's β ``b`` and the β the kernel does not apply ``delta``,
        each (n_yz_classes, 2, 2).
    """

    x_class: np.ndarray
    x_weights: np.ndarray
    yz_class: np.ndarray
    yz_elements: dict

    @property
    def n_x_classes(self) -> int:
        """Number of x-classes."""
        return self.x_weights.shape[0]

    @property
    def n_yz_classes(self) -> int:
        """Number of yz-classes."""
        return self.yz_elements["present"].shape[0]


def x_classes(hx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x-class of each node column (h_x left, h_x right; 0 where no element) and the
    weights (1/h_x, 1, h_x) of each class's sides: (x_class (nx,), weights (n, 2, 3))."""
    left = np.concatenate([[0.0], hx])
    right = np.concatenate([hx, [0.0]])
    key = np.column_stack([unique_ids(left), unique_ids(right)])
    _, first, x_class = np.unique(key, axis=0, return_index=True, return_inverse=True)
    x_class = x_class.ravel().astype(np.int32)
    weights = np.zeros((first.size, 2, 3))
    for s, h_side in enumerate((left[first], right[first])):
        ok = h_side > 0
        weights[ok, s, 0] = 1.0 / h_side[ok]
        weights[ok, s, 1] = 1.0
        weights[ok, s, 2] = h_side[ok]
    return x_class, weights


def yz_classes(
    f: CellFields,
    beta: np.ndarray,
    incompatible: np.ndarray | None = None,
    delta: np.ndarray | None = None,
) -> tuple[np.ndarray, dict]:
    """yz-class of each node (j, k): the four (je, ke) cells around it, by kind (material,
    the cell's β ``beta`` [s], so that the part ``delta`` [s] of it that the kernel does not
    apply is one value per class and cell, and element: Wilson's incompatible modes in the
    cells ``incompatible``, the trilinear box elsewhere) and size; and those cells' data per
    class (see :class:`StencilClasses`; ``delta`` None: zero)."""
    ny, nz = f.hy.size + 1, f.hz.size + 1
    emat = f.emat
    inc = np.zeros(emat.shape, dtype=bool) if incompatible is None else incompatible
    delta = np.zeros(emat.shape) if delta is None else delta
    kind_key = np.column_stack([f.safe.ravel(), np.round(beta.ravel(), 15), inc.ravel()])
    _, kind = np.unique(kind_key, axis=0, return_inverse=True)
    kind = np.where(f.solid, kind.reshape(emat.shape), -1)
    hy_id = np.concatenate([[-1], unique_ids(f.hy), [-1]])
    hz_id = np.concatenate([[-1], unique_ids(f.hz), [-1]])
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
    hy_pad = np.concatenate([[1.0], f.hy, [1.0]])
    hz_pad = np.concatenate([[1.0], f.hz, [1.0]])
    mat_pad = np.full((ny + 1, nz + 1), -1, dtype=int)
    mat_pad[1:-1, 1:-1] = emat
    kb_pad = np.zeros((ny + 1, nz + 1))
    kb_pad[1:-1, 1:-1] = beta
    dl_pad = np.zeros((ny + 1, nz + 1))
    dl_pad[1:-1, 1:-1] = delta
    names = ("hy", "hz", "lam", "mu", "b", "delta")
    elems = {name: np.zeros((first_yz.size, 2, 2)) for name in names}
    elems["present"] = np.zeros((first_yz.size, 2, 2), dtype=bool)
    elems["incompatible"] = np.zeros((first_yz.size, 2, 2), dtype=bool)
    inc_pad = np.zeros((ny + 1, nz + 1), dtype=bool)
    inc_pad[1:-1, 1:-1] = inc
    for sb in range(2):
        for sc in range(2):
            m = mat_pad[jr + sb, kr + sc]
            ok = m >= 0
            safe = np.where(ok, m, 0)
            elems["present"][:, sb, sc] = ok
            elems["incompatible"][:, sb, sc] = ok & inc_pad[jr + sb, kr + sc]
            elems["hy"][:, sb, sc] = hy_pad[jr + sb]
            elems["hz"][:, sb, sc] = hz_pad[kr + sc]
            elems["lam"][:, sb, sc] = np.where(ok, f.lam[safe], 0.0)
            elems["mu"][:, sb, sc] = np.where(ok, f.mu[safe], 0.0)
            elems["b"][:, sb, sc] = np.where(ok, kb_pad[jr + sb, kr + sc], 0.0)
            elems["delta"][:, sb, sc] = np.where(ok, dl_pad[jr + sb, kr + sc], 0.0)
    return yz_class, elems


def stencil_classes(
    f: CellFields,
    beta: np.ndarray,
    incompatible: np.ndarray | None = None,
    delta: np.ndarray | None = None,
) -> StencilClasses:
    """:func:`x_classes` and :func:`yz_classes` together."""
    x_class, weights = x_classes(f.hx)
    yz_class, elems = yz_classes(f, beta, incompatible, delta)
    return StencilClasses(x_class, weights, yz_class, elems)


def delta_classes(yz_elements: dict) -> tuple[np.ndarray, dict]:
    """The yz-classes with a cell whose β the kernel does not fully apply, and their cells
    with λ, μ scaled by that cell's δ = ``delta`` (cells with δ = 0 left out).

    Both elements are homogeneous of degree 1 in (λ, μ) -- the trilinear box is linear in
    them, and the incompatible-mode element's condensation K_uu - K_ua K_aa⁻¹ K_au scales
    by δ δ / δ -- so :func:`~roadvib.fem.box3d.hexcore.stencil_tables` of these cells is the
    δ K of each class exactly, the incompatible modes' excess folded in as in the main
    table (a cell with δ = 0 must be left out: its K_aa would be 0).

    Returns
    -------
    classes : ndarray of int, shape (n_delta,)
        The yz-classes with a non-zero δ (their rows of the δ table, in this order).
    elements : dict
        Their cells (``present``, ``incompatible``, ``hy``, ``hz``, ``lam``, ``mu``), as
        :func:`yz_classes` gives them, λ [Pa] and μ [Pa] times δ [s].
    """
    deviates = yz_elements["present"] & (yz_elements["delta"] != 0)
    classes = np.flatnonzero(deviates.any(axis=(1, 2)))
    sub = {name: yz_elements[name][classes] for name in ("hy", "hz")}
    delta = yz_elements["delta"][classes]
    keep = deviates[classes]
    sub["present"] = keep
    sub["incompatible"] = yz_elements["incompatible"][classes] & keep
    for name in ("lam", "mu"):
        sub[name] = np.where(keep, yz_elements[name][classes] * delta, 0.0)
    return classes, sub


# -- 5. memory ------------------------------------------------------------------------------
def estimate_memory(
    mesh: BoxMesh,
    n_x_classes: int,
    n_yz_classes: int,
    tables: float,
    implicit_dofs: int = 0,
    implicit_columns: int = 1,
) -> float:
    """Bytes the model of ``mesh`` needs [B]: state and coefficient arrays, stencil tables
    (``tables`` of n_x_classes x n_yz_classes stencils; a fraction for the δ table), element
    temporaries of the set-up, the sparse matrices of the implicit cells and the implicit
    factorisation (planning estimate, see ``_FACTOR_FILL``)."""
    nodes = mesh.n_nodes * _BYTES_PER_NODE
    table = tables * n_x_classes * n_yz_classes * 243 * 8
    setup = mesh.n_elements * 8 * 6
    sparse = 4 * implicit_dofs * _SPARSE_BYTES_PER_DOF
    # the COO lists live while the sparse matrices are assembled, the factorisation's peak
    # after they are gone: the larger of the two (measured after issue 29's round 4, idle:
    # 1.40 GB at 8 Hz with a 40 m approach, 1.29 GB at 30 Hz, the runs' peaks)
    coo = implicit_dofs * _SPARSE_SETUP_BYTES_PER_DOF
    factors = _FACTOR_PEAK * factor_bytes(implicit_dofs, implicit_columns)
    return float(nodes + table + setup + sparse + max(coo, factors))


def factor_bytes(dofs: int, columns: int) -> float:
    """Planning estimate of the implicit slab's SuperLU factors L + U [B] (also the bytes
    one solve streams: L twice)."""
    if dofs == 0:
        return 0.0
    per_column = dofs / max(columns, 1)
    return 12.0 * _FACTOR_FILL * dofs * per_column * math.log2(max(columns, 2))


def factor_peak_bytes(superlu_bytes: float) -> float:
    """Peak memory of the slab's factorisation [B] for SuperLU factors of ``superlu_bytes``."""
    return _FACTOR_PEAK * superlu_bytes


# -- 6. mass, damping, constraints ----------------------------------------------------------
def lumped_mass(
    mesh: BoxMesh, alpha_cell: np.ndarray, alpha_zone_max
) -> tuple[np.ndarray, np.ndarray]:
    """Lumped mass [kg] and diagonal mass-proportional damping [N s/m] of every node,
    (nz, ny, nx): element values summed onto their 8 nodes; the damping is the cells' α
    plus, in the zone, α_max min(d², 1) with d the distance into it over its thickness."""
    f = cell_fields(mesh)
    nz, ny, nx = mesh.shape
    rho_e = np.where(f.solid, f.rho[f.safe], 0.0)  # (ny-1, nz-1)
    vol = f.hz[:, None, None] * f.hy[None, :, None] * f.hx[None, None, :]  # (nz-1, ny-1, nx-1)
    mass_e = rho_e.T[:, :, None] * vol / 8.0
    alpha_max_e = np.asarray(alpha_zone_max)[f.safe].T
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
    return mass, damp


def free_dofs(mesh: BoxMesh, mass: np.ndarray) -> np.ndarray:
    """Free dofs (3, nz, ny, nx): not inside a void, not on the clamped outer faces (the
    zone's bottom, far side and far ends), the normal component on a symmetry plane fixed."""
    nz, ny, nx = mesh.shape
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
    return free


# -- 7. sparse matrices of selected cells ---------------------------------------------------
def cell_matrices(mesh: BoxMesh, cells, node_index, scales, element=None):
    """Σ over the elements of ``cells`` of scale[cell] K_e, one sparse matrix per scale
    array (shape (ny-1, nz-1)), on dofs 3 n + p with n = ``node_index`` of the node;
    K_e from ``element`` (default: the trilinear box)."""
    element = hexcore.element_stiffness if element is None else element
    f = cell_fields(mesh)
    hx, hy, hz, emat = f.hx, f.hy, f.hz, f.emat
    n = 3 * int(node_index.max(initial=-1) + 1)
    if n == 0:
        return tuple(sp.csr_matrix((0, 0)) for _ in scales)
    nx = mesh.shape[2]
    cj, ck = np.nonzero(cells)
    n_x = nx - 1
    # element stiffness per (cell, h_x class); elements of a cell along x share a class
    hx_ids = unique_ids(hx)
    hx_u = np.array([hx[hx_ids == u][0] for u in range(hx_ids.max() + 1)])
    m = emat[cj, ck]
    ke_cls = element(
        np.repeat(hx_u, cj.size),
        np.tile(hy[cj], hx_u.size),
        np.tile(hz[ck], hx_u.size),
        np.tile(f.lam[m], hx_u.size),
        np.tile(f.mu[m], hx_u.size),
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
