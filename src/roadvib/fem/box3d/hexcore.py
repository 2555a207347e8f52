"""Trilinear hexahedra on a structured, graded box mesh: node stencils and the time-step kernels.

The 3-D mesh is a tensor product of graded node coordinates x_i, y_j, z_k (x along the road,
y across, z up) and the ground is invariant along x: the material of element (ie, je, ke)
depends on (je, ke) only. Every element is an axis-aligned box, so its 24x24 stiffness is
exact in closed form as a sum of Kronecker products of the 1-D matrices

    k = [[1, -1], [-1, 1]] / h,   m = h [[1/3, 1/6], [1/6, 1/3]],   g = [[-1/2, -1/2], [1/2, 1/2]]

(g[a, b] = ∫ N_a' N_b), with K[(i,p),(j,q)] = λ D_pq + μ D_qp + μ δ_pq Σ_r D_rr and
D_pq[i,j] = ∫ ∂_p N_i ∂_q N_j dV. It splits as K_e = A/h_x + B + h_x C with A, B, C
depending on the element's (h_y, h_z, λ, μ) only.

Assembled once, the operator is stored as **node stencils**: the 27 neighbour blocks of 3x3
coefficients of a node's row (243 numbers). A node's stencil depends only on the sizes of
the 8 elements around it and their materials, i.e. on an x-class (h_x left, h_x right) and a
yz-class (h_y, h_z and the four materials around (j, k)); the stencil table holds one stencil
per (x-class, yz-class) pair, so memory grows with the number of distinct classes, not nodes:
no global sparse matrix, no Python loop over elements.

The structure-of-arrays kernels (:func:`newmark_predict_kernel`, :func:`newmark_update_kernel`,
:func:`stiffness_apply_kernel`) work on padded fields of shape (3, nz+2, ny+2, nx+2), row by
row (k, j) along x. They are the Newmark predictor-corrector step of
:class:`roadvib.fem.box3d.model.BoxModel`. Two loops apply a row's stencils:

- runs of constant x-class (:func:`x_runs`): a run's 243 coefficients are loaded once and
  applied in unit-stride, vectorised loops over its nodes;
- the zone pass (:mod:`roadvib.fem.box3d.zones`): the Kronecker structure per node, 12
  yz-factors per neighbour row for the whole row and 6 x-weights per node, one vectorised
  loop over all the row's nodes whatever their x-classes (the two end nodes' one-sided
  mixed term added after it).

Cost (the paper case study, 40 m approach; the kernel alone, predict + update): the graded
damping zones at both ends of x (groups of 4 equal elements: runs of 1, 3, 1, 3, ... nodes)
made a zone node ~6x as dear as one of the long uniform run, 2/3 of the kernel at 8 Hz. The
zone pass costs 33 operations per node and neighbour row against a long run's 27, but no
per-run set-up, no scalar remainders and no 27 coefficient loads per run of 1-3 nodes.
``benchmarks/bench_fem3d_step.py``, 2 threads, shared machine (load 1-3): 11.8 -> 6.5 ms at
8 Hz (224 k nodes), 69 -> 45 ms at 30 Hz (2.14 M). One thread, CPU time, in one process:
22.0 -> 9.8 ms at 8 Hz, against 8.3 ms for the same rows forced to one run (wrong
coefficients, the same flops). One pass over the whole row measured faster than long runs
on their own beside zone stretches. The rows of elements with incompatible modes (the
pavement: 10 % of the rows at 8 Hz) are not separable in h_x and keep the per-run loop:
most of what is left between 9.8 and 8.3 ms.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "element_abc",
    "element_stiffness",
    "element_stiffness_incompatible",
    "newmark_predict_kernel",
    "newmark_update_kernel",
    "stencil_tables",
    "stencil_to_csr",
    "stiffness_apply_kernel",
    "x_runs",
    "yz_stencil_parts",
]  # the graded zones' pass: its tables in roadvib.fem.box3d.zones

_K1 = np.array([[1.0, -1.0], [-1.0, 1.0]])
_M1 = np.array([[1.0 / 3.0, 1.0 / 6.0], [1.0 / 6.0, 1.0 / 3.0]])
_G1 = np.array([[-0.5, -0.5], [0.5, 0.5]])


def _d_hat(p: int, q: int) -> np.ndarray:
    """Reference ∫ ∂_p N_i ∂_q N_j over the unit cube, local node i = a + 2b + 4c."""
    factors = []
    for r in range(3):
        if r == p == q:
            factors.append(_K1)
        elif r == p:
            factors.append(_G1)
        elif r == q:
            factors.append(_G1.T)
        else:
            factors.append(_M1)
    return np.kron(factors[2], np.kron(factors[1], factors[0]))


_D_HAT = np.array([[_d_hat(p, q) for q in range(3)] for p in range(3)])  # (3, 3, 8, 8)


def _scales(p: int, q: int, hy, hz):
    """(power of h_x, y-z factor) of D_pq = V/(h_p h_q) D̂_pq."""
    h = {1: hy, 2: hz}
    power = 0
    factor = np.ones_like(hy)
    for r in range(3):
        exponent = (r != p) + (r != q) - 1  # -1 if r == p == q, 0 if one of them, +1 else
        if r == 0:
            power += exponent
        else:
            factor = factor * h[r] ** exponent
    return power, factor


def element_abc(hy, hz, lam, mu) -> np.ndarray:
    """Stiffness parts A, B, C with K_e = A / h_x + B + h_x C.

    Parameters
    ----------
    hy, hz : ndarray, shape (n,)
        Element sizes across and vertically [m].
    lam, mu : ndarray, shape (n,)
        Lamé constants λ and shear modulus μ [Pa].

    Returns
    -------
    ndarray, shape (3, n, 8, 3, 8, 3)
        [power + 1, element, i, p, j, q] for powers -1, 0, +1 of h_x [N/m·m^-power].
    """
    hy, hz, lam, mu = (np.asarray(v, dtype=float) for v in (hy, hz, lam, mu))
    out = np.zeros((3, hy.size, 8, 3, 8, 3))
    for p in range(3):
        for q in range(3):
            power, s_pq = _scales(p, q, hy, hz)
            _, s_qp = _scales(q, p, hy, hz)
            out[power + 1, :, :, p, :, q] += (lam * s_pq)[:, None, None] * _D_HAT[p, q]
            out[power + 1, :, :, p, :, q] += (mu * s_qp)[:, None, None] * _D_HAT[q, p]
    for r in range(3):
        power, s_rr = _scales(r, r, hy, hz)
        for p in range(3):
            out[power + 1, :, :, p, :, p] += (mu * s_rr)[:, None, None] * _D_HAT[r, r]
    return out


def element_stiffness(hx, hy, hz, lam, mu) -> np.ndarray:
    """Full 24x24 stiffness of box elements [N/m], dof order 3 i + p, shape (n, 24, 24)."""
    hx = np.asarray(hx, dtype=float)
    abc = element_abc(hy, hz, lam, mu)
    k = abc[0] / hx[:, None, None, None, None] + abc[1] + abc[2] * hx[:, None, None, None, None]
    return k.reshape(-1, 24, 24)


def element_stiffness_incompatible(hx, hy, hz, lam, mu) -> np.ndarray:
    """24x24 stiffness of box elements with Wilson's incompatible modes [N/m].

    The trilinear element locks in bending: a thin element (a pavement course one element
    thick, aspect 3:1 and more) cannot bend without parasitic shear and is far too stiff.
    Wilson's element adds, per displacement component, the internal modes 1 - ξ², 1 - η²,
    1 - ζ² (ξ, η, ζ in [-1, 1]) and condenses them out: K = K_uu - K_ua K_aa⁻¹ K_au. For
    boxes it represents pure bending exactly and passes the patch test (the internal modes
    have zero mean strain), so constant-strain states and rigid motions are those of the
    trilinear element. Integrated with 2x2x2 Gauss points (exact here).

    Parameters and dof order as :func:`element_stiffness`; returns shape (n, 24, 24).
    """
    hx, hy, hz, lam, mu = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(v, dtype=float)) for v in (hx, hy, hz, lam, mu))
    )
    g = 1.0 / np.sqrt(3.0)
    pts = np.array([[a, b, c] for c in (-g, g) for b in (-g, g) for a in (-g, g)])  # (8, 3)
    corner = np.array(
        [[2 * a - 1, 2 * b - 1, 2 * c - 1] for c in (0, 1) for b in (0, 1) for a in (0, 1)]
    )
    # reference gradients: trilinear N_i = Π (1 + s_r x_r)/2, internal P_r = 1 - x_r²
    dN = np.empty((8, 8, 3))  # (gauss point, node, d/dξ_r)
    for r in range(3):
        others = [s for s in range(3) if s != r]
        dN[:, :, r] = (
            corner[None, :, r]
            / 2
            * np.prod((1 + corner[None, :, others] * pts[:, None, others]) / 2, axis=-1)
        )
    dP = np.zeros((8, 3, 3))  # (gauss point, mode r, d/dξ_s): only s = r, -2 x_r
    for r in range(3):
        dP[:, r, r] = -2 * pts[:, r]
    n = hx.size
    scale = np.stack([2 / hx, 2 / hy, 2 / hz], axis=-1)  # d/dx_r = (2 / h_r) d/dξ_r
    # shape-function gradients of the 8 + 3 functions in physical coordinates (n, 8, 11, 3)
    grads = np.concatenate([dN, dP], axis=1)[None] * scale[:, None, None, :]
    # B: strain (xx, yy, zz, yz, xz, xy) per dof (function f, component p) -> (n, 8, 6, 11, 3)
    B = np.zeros((n, 8, 6, 11, 3))
    for p in range(3):
        B[:, :, p, :, p] = grads[..., p]
    for row, (p, q) in zip((3, 4, 5), ((1, 2), (0, 2), (0, 1)), strict=True):
        B[:, :, row, :, p] = grads[..., q]
        B[:, :, row, :, q] = grads[..., p]
    B = B.reshape(n, 8, 6, 33)
    D = np.zeros((n, 6, 6))
    D[:, :3, :3] = lam[:, None, None]
    D[:, [0, 1, 2], [0, 1, 2]] += 2 * mu[:, None]
    D[:, [3, 4, 5], [3, 4, 5]] = mu[:, None]
    weight = hx * hy * hz / 8.0  # Gauss weights 1 times the Jacobian
    K = np.einsum("ngia,nij,ngjb->nab", B, D, B, optimize=True) * weight[:, None, None]
    # dof order: compatible 3 i + p first (24), then the 9 internal ones; condense those
    Kuu, Kua, Kaa = K[:, :24, :24], K[:, :24, 24:], K[:, 24:, 24:]
    return Kuu - Kua @ np.linalg.solve(Kaa, np.swapaxes(Kua, 1, 2))


# local node (a, b, c) -> index a + 2b + 4c; neighbour offsets o = (di+1) + 3(dj+1) + 9(dk+1)
def stencil_tables(x_weights: np.ndarray, yz_elements: dict) -> np.ndarray:
    """Stencil table T[x-class, yz-class, offset(27), p, q] [N/m].

    Parameters
    ----------
    x_weights : ndarray, shape (n_xc, 2, 3)
        For each x-class and side s (0: the element at x-index i-1, where the node is local
        a = 1; 1: the element at i, local a = 0), the weights (1/h_x, 1, h_x) of A, B, C, or
        zeros if there is no element on that side.
    yz_elements : dict
        ``present`` (n_yc, 2, 2) bool, and ``hy``, ``hz``, ``lam``, ``mu`` (n_yc, 2, 2), the
        four (j, k)-elements around each yz-class node: [.., sb, sc] with sb = 0 the element
        at j-1 (node local b = 1), sc likewise in z.
    """
    S = yz_stencil_parts(yz_elements)
    table = np.einsum("xsw,yswopq->xyopq", x_weights, S, optimize=True)
    if "incompatible" in yz_elements:
        _add_incompatible_excess(table, x_weights, yz_elements)
    return table


def yz_stencil_parts(yz_elements: dict) -> np.ndarray:
    """S[yc, s, term, o, p, q]: the yz-stencil of the A, B, C terms (weights 1/h_x, 1, h_x)
    of the element on x-side s, for :func:`stencil_tables` and :func:`zones.zone_table`."""
    present = yz_elements["present"]
    n_yc = present.shape[0]
    S = np.zeros((n_yc, 2, 3, 27, 3, 3))
    for sb in range(2):
        for sc in range(2):
            sel = present[:, sb, sc]
            if not np.any(sel):
                continue
            abc = element_abc(
                yz_elements["hy"][sel, sb, sc],
                yz_elements["hz"][sel, sb, sc],
                yz_elements["lam"][sel, sb, sc],
                yz_elements["mu"][sel, sb, sc],
            )  # (3, n_sel, 8, 3, 8, 3)
            for sa in range(2):
                la, lb, lc = 1 - sa, 1 - sb, 1 - sc
                i_loc = la + 2 * lb + 4 * lc
                for na in range(2):
                    for nb in range(2):
                        for nc in range(2):
                            j_loc = na + 2 * nb + 4 * nc
                            o = (na - la + 1) + 3 * (nb - lb + 1) + 9 * (nc - lc + 1)
                            block = abc[:, :, i_loc, :, j_loc, :]  # (3, n_sel, 3, 3)
                            S[sel, sa, :, o] += np.moveaxis(block, 0, 1)
    return S


def _add_incompatible_excess(table, x_weights, yz_elements) -> None:
    """Add K_e(incompatible modes) - K_e(trilinear) of the elements flagged
    ``incompatible`` to ``table`` (in place): not separable in h_x, so per x-class side."""
    inc = yz_elements["incompatible"]
    for sb in range(2):
        for sc in range(2):
            yc = np.flatnonzero(inc[:, sb, sc])
            if yc.size == 0:
                continue
            for sa in range(2):
                hx_side = x_weights[:, sa, 2]  # h_x of the element on side sa, 0: none
                xc = np.flatnonzero(hx_side > 0)
                if xc.size == 0:
                    continue
                args = [yz_elements[k][yc, sb, sc] for k in ("hy", "hz", "lam", "mu")]
                hx = np.repeat(hx_side[xc], yc.size)
                hy, hz, lam, mu = (np.tile(a, xc.size) for a in args)
                excess = element_stiffness_incompatible(hx, hy, hz, lam, mu)
                excess -= element_stiffness(hx, hy, hz, lam, mu)
                excess = excess.reshape(xc.size, yc.size, 8, 3, 8, 3)
                la, lb, lc = 1 - sa, 1 - sb, 1 - sc
                i_loc = la + 2 * lb + 4 * lc
                for na in range(2):
                    for nb in range(2):
                        for nc in range(2):
                            j_loc = na + 2 * nb + 4 * nc
                            o = (na - la + 1) + 3 * (nb - lb + 1) + 9 * (nc - lc + 1)
                            table[np.ix_(xc, yc, [o])] += excess[:, :, i_loc, :, j_loc, :][
                                :, :, None
                            ]


def stencil_to_csr(table, x_class, yz_class, shape):
    """The global stiffness of a stencil table as a scipy CSR matrix (dof 3 n + p).

    For checks and for the benchmark's mat-vec comparison; ``shape`` = (nz, ny, nx);
    node n = i + nx (j + ny k). Neighbours outside the grid have zero coefficients.
    """
    import scipy.sparse as sp

    nz, ny, nx = shape
    k, j, i = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    node = (i + nx * (j + ny * k)).ravel()
    stencils = table[x_class[i.ravel()], yz_class[j.ravel(), k.ravel()]]  # (n, 27, 3, 3)
    rows, cols, vals = [], [], []
    for o in range(27):
        di, dj, dk = o % 3 - 1, (o // 3) % 3 - 1, o // 9 - 1
        ii, jj, kk = i.ravel() + di, j.ravel() + dj, k.ravel() + dk
        ok = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny) & (kk >= 0) & (kk < nz)
        nb = ii + nx * (jj + ny * kk)
        for p in range(3):
            for q in range(3):
                v = stencils[:, o, p, q]
                keep = ok & (v != 0)
                rows.append(3 * node[keep] + p)
                cols.append(3 * nb[keep] + q)
                vals.append(v[keep])
    n = 3 * nx * ny * nz
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )


# -- structure-of-arrays kernels: Newmark predictor-corrector and K x ----------------------
def x_runs(x_class) -> tuple[np.ndarray, np.ndarray]:
    """Runs of constant x-class along x.

    Parameters
    ----------
    x_class : array_like of int, shape (nx,)
        x-class of each node column i.

    Returns
    -------
    run_start : ndarray of int32, shape (n_runs + 1,)
        Run r covers i in [run_start[r], run_start[r + 1]); run_start[0] = 0 and
        run_start[-1] = nx.
    run_class : ndarray of int32, shape (n_runs,)
        The x-class of run r.
    """
    x_class = np.asarray(x_class)
    if x_class.ndim != 1 or x_class.size == 0:
        raise ValueError(f"x_class must be a non-empty 1-D array, got shape {x_class.shape}")
    change = np.flatnonzero(x_class[1:] != x_class[:-1]) + 1
    run_start = np.concatenate([[0], change, [x_class.size]]).astype(np.int32)
    run_class = x_class[run_start[:-1]].astype(np.int32)
    return run_start, run_class


# The one function of roadvib.fem over 120 lines, on purpose: the four kernels are numba
# closures compiled together (``stencil_row`` is shared by ``apply`` and ``update`` through
# the module global set at the end), and their bodies are unrolled 3x3 stencil arithmetic
# that reads best written out; splitting the factory would only scatter that one unit.
def _make_soa_kernels():
    """Compile (or load from numba's cache) the structure-of-arrays kernels.

    Layout: fields of shape (3, nz+2, ny+2, nx+2), component first, so that a (component, k,
    j) row is contiguous along x and the stencil of a run of nodes of one x-class is applied
    with the same 243 coefficients to consecutive entries: the inner loops over i are plain
    unit-stride loops that LLVM vectorises (an earlier node-by-node AoS kernel, selecting a
    table row per node with interleaved components, stayed scalar: 2.6-3.6x slower).

    Cost: see the module docstring (the zone pass, the per-run loop and their measured
    times).
    """
    import numba

    global _stencil_row, _zone_pass

    # ``stencil_row`` is published as a module global, not captured in the kernels' closures:
    # numba's cache key hashes closure variables, and a dispatcher pickles differently in
    # every process, so a captured one would make every process recompile (~3 s).
    @numba.njit(fastmath=True, cache=True)
    def stencil_row(f0, f1, f2, src, table, n_yc, yc, run_start, run_class, k, j):
        """f_p[i] += sum_{o, q} T[o, p, q] src[q, k+dk, j+dj, i+1+di] for one (k, j) row.

        ``f0, f1, f2`` (nx,) accumulate components 0, 1, 2; ``src`` is padded (3, nz+2,
        ny+2, nx+2) and ``k, j`` are *padded* row indices; ``table`` is flat (n_xc*n_yc*243),
        or extended by :func:`zones.zone_table`. Loop order: the 9 (dj, dk) neighbour rows outer,
        the x-runs inside, and for each run its 27 coefficients (the three di of that
        neighbour row, 3x3 each) are loaded once and the loop over the run's nodes is
        unit-stride in f and src (vectorised). A zone marker (:func:`zones.zone_runs`) with an
        extended table and a separable yz-class hands its stretch to ``zone_pass``, else
        it is an empty run and the stretch's runs follow one by one.
        """
        n_runs = run_class.shape[0]
        nx = f0.shape[0]
        block = n_yc * 243
        one = np.uint64(1)  # uint64 + int64 would promote to float64 in numba
        two = np.uint64(2)
        for dd in range(9):  # dd = (dj+1) + 3 (dk+1): table block 27 dd + 9 (di+1) + 3 p + q
            kk = k + dd // 3 - 1
            jj = j + dd % 3 - 1
            s0 = src[0, kk, jj]
            s1 = src[1, kk, jj]
            s2 = src[2, kk, jj]
            r = 0
            while r < n_runs:
                cls = run_class[r]
                if cls < 0:  # a zone stretch's marker (zone_runs): an empty run
                    code = -1 - cls
                    m = code % 256
                    fb = (code // 256) * block  # the factors' pseudo-class
                    wb = fb + block  # the per-node weights
                    if table.shape[0] >= wb + 7 * nx and table[fb + yc * 243 + 144] == 1.0:
                        _zone_pass(
                            f0, f1, f2, s0, s1, s2, table, fb + yc * 243 + 16 * dd, wb, nx,
                            run_start[r], run_start[r + m + 1],
                        )  # fmt: skip
                        r += m + 1
                    else:
                        r += 1  # apply the stretch's runs one by one
                    continue
                # unsigned indices: numba then emits no negative-index wrap-around select, which
                # LLVM cannot fold for a start read from memory and which blocks vectorisation
                start = np.uint64(run_start[r])
                stop = np.uint64(run_start[r + 1])
                b = (cls * n_yc + yc) * 243 + 27 * dd
                # a: di = -1 (padded i), m: di = 0 (i+1), p: di = +1 (i+2); [row p][column q]
                a00, a01, a02 = table[b], table[b + 1], table[b + 2]
                a10, a11, a12 = table[b + 3], table[b + 4], table[b + 5]
                a20, a21, a22 = table[b + 6], table[b + 7], table[b + 8]
                m00, m01, m02 = table[b + 9], table[b + 10], table[b + 11]
                m10, m11, m12 = table[b + 12], table[b + 13], table[b + 14]
                m20, m21, m22 = table[b + 15], table[b + 16], table[b + 17]
                p00, p01, p02 = table[b + 18], table[b + 19], table[b + 20]
                p10, p11, p12 = table[b + 21], table[b + 22], table[b + 23]
                p20, p21, p22 = table[b + 24], table[b + 25], table[b + 26]
                for i in range(start, stop):
                    xa, ya, za = s0[i], s1[i], s2[i]
                    xm, ym, zm = s0[i + one], s1[i + one], s2[i + one]
                    xp, yp, zp = s0[i + two], s1[i + two], s2[i + two]
                    f0[i] += (
                        a00 * xa + a01 * ya + a02 * za
                        + m00 * xm + m01 * ym + m02 * zm
                        + p00 * xp + p01 * yp + p02 * zp
                    )  # fmt: skip
                    f1[i] += (
                        a10 * xa + a11 * ya + a12 * za
                        + m10 * xm + m11 * ym + m12 * zm
                        + p10 * xp + p11 * yp + p12 * zp
                    )  # fmt: skip
                    f2[i] += (
                        a20 * xa + a21 * ya + a22 * za
                        + m20 * xm + m21 * ym + m22 * zm
                        + p20 * xp + p21 * yp + p22 * zp
                    )  # fmt: skip
                r += 1

    @numba.njit(fastmath=True, cache=True)
    def zone_pass(f0, f1, f2, s0, s1, s2, table, e, wb, nx, start, stop):
        """One neighbour row's contribution to a zone stretch's nodes start <= i < stop
        (:func:`zones.zone_table`): the 16 factors of this (yz-class, dd) at table[e:e+16], the
        nodes' 7 x-weights at table[wb + w nx + i]; s0, s1, s2 the neighbour row (padded).
        The one-sided term w_b0 b0 u_0 is non-zero at a row's end nodes only, which can
        only be a stretch's first or last node: added there alone, after the loop."""
        a0, a1, a2 = table[e], table[e + 1], table[e + 2]
        c00, c11, c12 = table[e + 3], table[e + 4], table[e + 5]
        c21, c22 = table[e + 6], table[e + 7]
        b01, b02, b10, b20 = table[e + 8], table[e + 9], table[e + 10], table[e + 11]
        wa0 = table[wb : wb + nx]
        wal = table[wb + nx : wb + 2 * nx]
        war = table[wb + 2 * nx : wb + 3 * nx]
        wc0 = table[wb + 3 * nx : wb + 4 * nx]
        wcl = table[wb + 4 * nx : wb + 5 * nx]
        wcr = table[wb + 5 * nx : wb + 6 * nx]
        one = np.uint64(1)
        two = np.uint64(2)
        for i in range(np.uint64(start), np.uint64(stop)):
            xl, yl, zl = s0[i], s1[i], s2[i]
            x0, y0, z0 = s0[i + one], s1[i + one], s2[i + one]
            xr, yr, zr = s0[i + two], s1[i + two], s2[i + two]
            ua, ul, ur = wa0[i], wal[i], war[i]
            uc, vl, vr = wc0[i], wcl[i], wcr[i]
            qax = ua * x0 + ul * xl + ur * xr
            qay = ua * y0 + ul * yl + ur * yr
            qaz = ua * z0 + ul * zl + ur * zr
            qcx = uc * x0 + vl * xl + vr * xr
            qcy = uc * y0 + vl * yl + vr * yr
            qcz = uc * z0 + vl * zl + vr * zr
            f0[i] += a0 * qax + c00 * qcx + b01 * (yl - yr) + b02 * (zl - zr)
            f1[i] += a1 * qay + c11 * qcy + c12 * qcz + b10 * (xl - xr)
            f2[i] += a2 * qaz + c21 * qcy + c22 * qcz + b20 * (xl - xr)
        e0 = e + 12
        for i in (np.uint64(start), np.uint64(stop) - one):
            sign = table[wb + 6 * nx + i]
            if sign != 0.0:
                x0, y0, z0 = s0[i + one], s1[i + one], s2[i + one]
                f0[i] += sign * (table[e0] * y0 + table[e0 + 1] * z0)
                f1[i] += sign * table[e0 + 2] * x0
                f2[i] += sign * table[e0 + 3] * x0

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def apply(out, src, table, n_yc, run_start, run_class, yz_class):
        """out (3, nz, ny, nx) = K src, src padded (3, nz+2, ny+2, nx+2) with zero ghosts."""
        nx = out.shape[3]
        for k in numba.prange(out.shape[1]):
            for j in range(out.shape[2]):
                o0 = out[0, k, j]
                o1 = out[1, k, j]
                o2 = out[2, k, j]
                for i in range(nx):
                    o0[i] = 0.0
                    o1[i] = 0.0
                    o2[i] = 0.0
                _stencil_row(
                    o0, o1, o2, src, table, n_yc, yz_class[j, k], run_start, run_class, k + 1, j + 1
                )

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def predict(d, v, a, w, vb, copy_rows, dt, beta_u, two):
        """Newmark predictor (β = 1/4, γ = 1/2) on padded SoA fields, ghosts included.

        d += Δt v + Δt²/4 a; v += Δt/2 a; then w = d + beta_u v (one table) and vb = v on
        the padded rows (k, j) where copy_rows[k, j], or w = d and vb = v (two tables).
        Ghosts are zero in d, v, a, so they stay zero everywhere.
        """
        h = 0.25 * dt * dt
        g = 0.5 * dt
        n = d.shape[3]
        plane = d.shape[1] * d.shape[2]
        rows = d.shape[0] * plane
        d2 = d.reshape((rows, n))
        v2 = v.reshape((rows, n))
        a2 = a.reshape((rows, n))
        w2 = w.reshape((rows, n))
        vb2 = vb.reshape((vb.shape[0] * vb.shape[1] * vb.shape[2], vb.shape[3]))
        copy = copy_rows.reshape(copy_rows.size)
        n_copy = copy.size
        if two:
            for r in numba.prange(rows):
                dr, vr, ar, wr, br = d2[r], v2[r], a2[r], w2[r], vb2[r]
                for i in range(n):
                    di = dr[i] + dt * vr[i] + h * ar[i]
                    vi = vr[i] + g * ar[i]
                    dr[i] = di
                    vr[i] = vi
                    wr[i] = di
                    br[i] = vi
        else:
            for r in numba.prange(rows):
                dr, vr, ar, wr = d2[r], v2[r], a2[r], w2[r]
                for i in range(n):
                    di = dr[i] + dt * vr[i] + h * ar[i]
                    vi = vr[i] + g * ar[i]
                    dr[i] = di
                    vr[i] = vi
                    wr[i] = di + beta_u * vi
                if n_copy > 0 and copy[r % plane]:  # a row a δ-row's stencil reads
                    br = vb2[r]
                    for i in range(n):
                        br[i] = vr[i]

    @numba.njit(parallel=True, fastmath=True, cache=True)
    def update(
        d,
        v,
        a,
        w,
        vb,
        table,
        table_b,
        table_d,
        n_yc,
        n_dc,
        run_start,
        run_class,
        yz_class,
        delta_class,
        inv_meff,
        damp,
        dt,
        rhs,
        imp_index,
        k_lo,
        k_hi,
    ):
        """Newmark corrector: internal force from the predicted w (and vb: on every row by
        table_b, or on the δ-rows by table_d), then the explicit nodes' acceleration and
        correction, the implicit nodes' residual into ``rhs``; for the z-planes
        k_lo <= k < k_hi (the step sweeps all of them; a part of the planes serves checks
        and a future overlap of the slab's solve with the other planes)."""
        _, ny, nx = damp.shape
        two = table_b.shape[0] > 0
        dev = table_d.shape[0] > 0
        h = 0.25 * dt * dt
        g = 0.5 * dt
        n_k = k_hi - k_lo
        half = (n_k + 1) // 2
        for kk in numba.prange(n_k):
            # even planes first, then odd: a static split over two threads gives each half of
            # any block of consecutive planes (the δ-rows and the implicit rows lie in the top
            # planes; contiguous halves put them all on one thread)
            k = k_lo + (2 * kk if kk < half else 2 * (kk - half) + 1)
            f = np.empty((3, nx))  # thread-local row buffers, contiguous along x
            f0 = f[0]
            f1 = f[1]
            f2 = f[2]
            kp = k + 1
            for j in range(ny):
                jp = j + 1
                yc = yz_class[j, k]
                for i in range(nx):
                    f0[i] = 0.0
                    f1[i] = 0.0
                    f2[i] = 0.0
                _stencil_row(f0, f1, f2, w, table, n_yc, yc, run_start, run_class, kp, jp)
                if two:
                    _stencil_row(f0, f1, f2, vb, table_b, n_yc, yc, run_start, run_class, kp, jp)
                if dev:
                    dc = delta_class[j, k]
                    if dc >= 0:  # the deviating cells' δ K v~, on their rows only
                        _stencil_row(
                            f0, f1, f2, vb, table_d, n_dc, dc, run_start, run_class, kp, jp
                        )
                d0, d1, d2 = d[0, kp, jp], d[1, kp, jp], d[2, kp, jp]
                v0, v1, v2 = v[0, kp, jp], v[1, kp, jp], v[2, kp, jp]
                a0, a1, a2 = a[0, kp, jp], a[1, kp, jp], a[2, kp, jp]
                m0, m1, m2 = inv_meff[0, k, j], inv_meff[1, k, j], inv_meff[2, k, j]
                c = damp[k, j]
                imp = imp_index[k, j]
                n_imp = 0
                # branch-free corrector (selects), so that it vectorises; f keeps the residual
                # r = -f - c v for the implicit nodes' scatter below
                for i in range(nx):
                    ip = i + 1
                    expl = imp[i] < 0
                    n_imp += 0 if expl else 1
                    r0 = -f0[i] - c[i] * v0[ip]
                    r1 = -f1[i] - c[i] * v1[ip]
                    r2 = -f2[i] - c[i] * v2[ip]
                    f0[i] = r0
                    f1[i] = r1
                    f2[i] = r2
                    x0 = r0 * m0[i]
                    x1 = r1 * m1[i]
                    x2 = r2 * m2[i]
                    a0[ip] = x0 if expl else a0[ip]
                    a1[ip] = x1 if expl else a1[ip]
                    a2[ip] = x2 if expl else a2[ip]
                    d0[ip] = d0[ip] + h * x0 if expl else d0[ip]
                    d1[ip] = d1[ip] + h * x1 if expl else d1[ip]
                    d2[ip] = d2[ip] + h * x2 if expl else d2[ip]
                    v0[ip] = v0[ip] + g * x0 if expl else v0[ip]
                    v1[ip] = v1[ip] + g * x1 if expl else v1[ip]
                    v2[ip] = v2[ip] + g * x2 if expl else v2[ip]
                if n_imp > 0:
                    for i in range(nx):
                        n_i = imp[i]
                        if n_i >= 0:
                            rhs[3 * n_i] = f0[i]
                            rhs[3 * n_i + 1] = f1[i]
                            rhs[3 * n_i + 2] = f2[i]

    _zone_pass = zone_pass
    _stencil_row = stencil_row  # before the first call of apply/update compiles them
    return predict, update, apply


_stencil_row = None  # set by _make_soa_kernels
_zone_pass = None
_SOA_KERNELS = None


def _soa_kernels():
    global _SOA_KERNELS
    if _SOA_KERNELS is None:
        _SOA_KERNELS = _make_soa_kernels()
    return _SOA_KERNELS


def newmark_predict_kernel():
    """Compiled Newmark predictor ``predict(d, v, a, w, vb, copy_rows, dt, beta_u, two)``
    (numba).

    Parameters of the returned function
    -----------------------------------
    d, v, a : ndarray, shape (3, nz+2, ny+2, nx+2), float64, C-contiguous
        Padded displacement [m], velocity [m/s], acceleration [m/s²] (zero ghosts), updated
        in place: d += Δt v + Δt²/4 a, v += Δt/2 a (β = 1/4, γ = 1/2).
    w : ndarray, same shape
        Output: the field K is applied to, d + beta_u v (one table) or d (two tables) [m].
    vb : ndarray, same shape, or a dummy of shape (3, 1, 1, 1) when ``two`` is False and
        ``copy_rows`` is empty
        Output: a copy of the predicted v [m/s], for the corrector to read while it
        overwrites v: everywhere (two tables) or on the rows ``copy_rows`` (one table).
    copy_rows : ndarray of bool, shape (nz+2, ny+2), or size 0
        One table: the padded (k, j) rows of vb written (those the δ table's stencils
        read); ignored with two tables.
    dt : float
        Time step Δt [s].
    beta_u : float
        Uniform stiffness-proportional damping β [s] (ignored when ``two``).
    two : bool
        Two-table mode (per-element β, the update then applies ``table_b`` to vb).

    Every entry is processed, ghosts included (they stay zero); parallel over rows.
    """
    return _soa_kernels()[0]


def newmark_update_kernel():
    """Compiled Newmark corrector ``update(d, v, a, w, vb, table, table_b, table_d, n_yc,
    n_dc, run_start, run_class, yz_class, delta_class, inv_meff, damp, dt, rhs, imp_index,
    k_lo, k_hi)`` (numba).

    For every node (k, j, i) with k_lo <= k < k_hi (padded (k+1, j+1, i+1)) and component p:
    f_p = Σ_{o,q} T[o,p,q] w[q, nbr] (+ Σ T_b[o,p,q] vb[q, nbr] in two-table mode; + Σ
    T_d[o,p,q] vb[q, nbr] with the δ-class of the row where ``delta_class[j, k] >= 0``),
    r_p = -f_p - damp v_p; implicit node (``imp_index >= 0``): rhs[3 imp_index + p] = r_p,
    its d, v, a untouched; explicit node: a_p = r_p inv_meff_p, d_p += Δt²/4 a_p,
    v_p += Δt/2 a_p.

    Parameters of the returned function
    -----------------------------------
    d, v, a, w, vb : ndarray, shape (3, nz+2, ny+2, nx+2), float64, C-contiguous
        As for :func:`newmark_predict_kernel`; w and vb are read only (neighbours), d, v, a
        written at the node itself only, so the sweep is race-free.
    table : ndarray, shape (n_xc*n_yc*243,)
        Flat stencil table of K [N/m], or extended by :func:`zones.zone_table`.
    table_b : ndarray, same shape, or size 0
        Flat table applied to vb [N s/m] (per-element β K), extended as ``table``; empty:
        one-table mode.
    table_d : ndarray, shape (n_xc*n_dc*243,), or size 0
        Flat table of δ K [N s/m] (the β the kernel's w does not hold) for the δ-classes,
        applied to vb on the rows ``delta_class >= 0``; empty: none.
    n_yc, n_dc : int
        Number of yz-classes and of δ-classes.
    run_start, run_class : ndarray of int32, shapes (n_runs+1,), (n_runs,)
        x-runs, see :func:`x_runs`, or with zone markers, :func:`zones.zone_runs`.
    yz_class, delta_class : ndarray of int32, shape (ny, nz)
        The yz-class and the δ-class (-1: none) of each node row.
    inv_meff : ndarray, shape (3, nz, ny, nx)
        Inverse effective mass of the explicit dofs [1/kg] (0 on fixed dofs).
    damp : ndarray, shape (nz, ny, nx)
        Mass-proportional damping coefficient of the node [N s/m].
    dt : float
        Time step [s].
    rhs : ndarray, shape (3 n_implicit,)
        Output: residual of the implicit nodes [N].
    imp_index : ndarray of int64, shape (nz, ny, nx)
        -1 for explicit nodes, else the node's position in the implicit vector.

    Parallel over z-planes, even planes first and then odd (so that the two threads of a
    static split share the top planes' δ-rows and implicit rows); for each (k, j) row and
    x-run the run's coefficients are loaded once and the loops over i are unit-stride
    (vectorised) into thread-local row buffers;
    with tables extended by :func:`zones.zone_table` and runs by :func:`zones.zone_runs`, a row's
    interior is one vectorised pass (the module docstring).
    k_lo, k_hi : int
        The z-planes swept, k_lo <= k < k_hi (0, nz: all).
    """
    return _soa_kernels()[1]


def stiffness_apply_kernel():
    """Compiled ``apply(out, src, table, n_yc, run_start, run_class, yz_class)`` (numba):
    out (3, nz, ny, nx) = K src [N] for a padded src (3, nz+2, ny+2, nx+2) with zero ghosts;
    other arguments as for :func:`newmark_update_kernel`. For Lanczos eigenvalue estimates."""
    return _soa_kernels()[2]
