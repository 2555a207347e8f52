"""Trilinear hexahedra on a structured, graded box mesh: node stencils and the explicit step.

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
per (x-class, yz-class) pair, so memory grows with the number of distinct classes, not nodes.
The explicit step (:func:`step_kernel`, numba, parallel over z-planes) gathers the 27
neighbours of each node, applies its stencil and updates the node: one sweep, no global
sparse matrix, no Python loop over elements.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "element_abc",
    "element_stiffness",
    "stencil_tables",
    "stencil_to_csr",
    "step_kernel",
]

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
    present = yz_elements["present"]
    n_yc = present.shape[0]
    # S[yc, s, term, o, p, q]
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
    return np.einsum("xsw,yswopq->xyopq", x_weights, S, optimize=True)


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


def _make_kernel():
    import numba

    @numba.njit(parallel=True, cache=True)
    def kernel(
        u_new, u, u_old, w, table, table_b, n_yc, x_class, yz_class, a_coef, b_coef, c_coef, cb
    ):
        """One explicit step on padded arrays of shape (nz+2, ny+2, nx+2, 3).

        ``table`` (and ``table_b``) are flat views of (n_xc, n_yc, 27, 3, 3); ``w`` is
        scratch of the same shape as ``u``. u_new = a u - b u_old - c (K w + Kb d) with
        d = u - u_old and, for a uniform β (``table_b`` empty), w = u + cb d, Kb = 0;
        otherwise w = u and Kb = ``table_b`` (per-element β / Δt) applied to d.
        """
        nz = u.shape[0] - 2
        ny = u.shape[1] - 2
        nx = u.shape[2] - 2
        two = table_b.shape[0] > 0
        for k in numba.prange(u.shape[0]):
            for j in range(u.shape[1]):
                for i in range(u.shape[2]):
                    for c in range(3):
                        d = u[k, j, i, c] - u_old[k, j, i, c]
                        w[k, j, i, c] = d if two else u[k, j, i, c] + cb * d
        for k in numba.prange(1, nz + 1):
            for j in range(1, ny + 1):
                for i in range(1, nx + 1):
                    base = (x_class[i - 1] * n_yc + yz_class[j - 1, k - 1]) * 243
                    f0 = 0.0
                    f1 = 0.0
                    f2 = 0.0
                    o = base
                    for kk in range(k - 1, k + 2):
                        for jj in range(j - 1, j + 2):
                            for ii in range(i - 1, i + 2):
                                w0 = w[kk, jj, ii, 0]
                                w1 = w[kk, jj, ii, 1]
                                w2 = w[kk, jj, ii, 2]
                                if two:
                                    d0, d1, d2 = w0, w1, w2
                                    f0 += (
                                        table_b[o] * d0 + table_b[o + 1] * d1 + table_b[o + 2] * d2
                                    )
                                    f1 += (
                                        table_b[o + 3] * d0
                                        + table_b[o + 4] * d1
                                        + table_b[o + 5] * d2
                                    )
                                    f2 += (
                                        table_b[o + 6] * d0
                                        + table_b[o + 7] * d1
                                        + table_b[o + 8] * d2
                                    )
                                    w0 = u[kk, jj, ii, 0]
                                    w1 = u[kk, jj, ii, 1]
                                    w2 = u[kk, jj, ii, 2]
                                f0 += table[o] * w0 + table[o + 1] * w1 + table[o + 2] * w2
                                f1 += table[o + 3] * w0 + table[o + 4] * w1 + table[o + 5] * w2
                                f2 += table[o + 6] * w0 + table[o + 7] * w1 + table[o + 8] * w2
                                o += 9
                    kn, jn, i_n = k - 1, j - 1, i - 1
                    u_new[k, j, i, 0] = (
                        a_coef[kn, jn, i_n, 0] * u[k, j, i, 0]
                        - b_coef[kn, jn, i_n, 0] * u_old[k, j, i, 0]
                        - c_coef[kn, jn, i_n, 0] * f0
                    )
                    u_new[k, j, i, 1] = (
                        a_coef[kn, jn, i_n, 1] * u[k, j, i, 1]
                        - b_coef[kn, jn, i_n, 1] * u_old[k, j, i, 1]
                        - c_coef[kn, jn, i_n, 1] * f1
                    )
                    u_new[k, j, i, 2] = (
                        a_coef[kn, jn, i_n, 2] * u[k, j, i, 2]
                        - b_coef[kn, jn, i_n, 2] * u_old[k, j, i, 2]
                        - c_coef[kn, jn, i_n, 2] * f2
                    )

    return kernel


_KERNEL = None


def step_kernel():
    """The compiled explicit-step kernel (numba, compiled and cached on first use)."""
    global _KERNEL
    if _KERNEL is None:
        _KERNEL = _make_kernel()
    return _KERNEL
