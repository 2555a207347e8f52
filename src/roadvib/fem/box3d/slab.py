"""The implicit slab of the 3-D box model: nested-dissection order, factor, fused solve.

The implicit cells of :class:`~roadvib.fem.box3d.model.BoxModel` form a thin slab under the
road (the pavement courses): a few node planes over an (x, y) grid of columns, so its
system (M + γΔt C_I + βΔt² K_I) a = r is a 2-D sparse problem with ~12 dofs per column.
The step solves it once per time step with the factor kept from the set-up, and that solve
was 1.7 x the explicit kernel's time (``docs/performance.md``). This module makes it cheap:

- :func:`nested_dissection` numbers the slab's nodes column by column in a nested-dissection
  order of the (i, j) grid of columns (a grid line of columns separates the two halves: the
  couplings reach the neighbouring columns only). SuperLU's own minimum-degree ordering
  (``MMD_AT_PLUS_A``) filled 1.9 x more on the case study's slab (43.7 M against 23.3 M
  entries of L + U at 42.6 k dofs), factorised 3 x slower and solved slower.
- :class:`SlabFactor` factorises with SuperLU in that order (no column permutation, diagonal
  pivots: the matrix is symmetric positive definite) and keeps only the strictly lower unit
  factor L (CSR) and the pivots D, A = L D Lᵀ (half of L + U), dropping SuperLU's object.
- :func:`slab_kernels` are the numba kernels of the step: ``gather`` (the incompatible
  modes' excess dK_I d~ + dKb_I v~ and the deviating β's excess dC v~, CSR rows over padded
  flat field indices, evaluated at the predictors before the corrector) and ``solve``
  (right-hand side, forward and backward substitution with the two halves of the top
  separator's split on two threads, and the corrector of the slab's nodes), in place and
  without allocation.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["SlabFactor", "nested_dissection", "slab_kernels"]


def nested_dissection(i, j, leaf: int = 8):
    """Nested-dissection order of nodes grouped in columns (i, j).

    Parameters
    ----------
    i, j : array_like of int, shape (n,)
        Grid indices of each node's column; nodes couple with their own and the eight
        neighbouring columns only.
    leaf : int
        Columns at most in a leaf of the dissection [-].

    Returns
    -------
    order : ndarray of int, shape (n,)
        The nodes in the new order (new position -> old index); the nodes of a column are
        consecutive, in their old order.
    split : (int, int)
        Nodes in the two halves of the top-level split: the first ``split[0]`` nodes and the
        next ``split[1]`` never couple (their separator follows them); (0, 0) if there was no
        split.
    """
    i = np.asarray(i, dtype=np.int64)
    j = np.asarray(j, dtype=np.int64)
    key = np.stack([i, j], axis=1)
    cols, col_of = np.unique(key, axis=0, return_inverse=True)
    col_of = col_of.ravel()
    ci, cj = cols[:, 0], cols[:, 1]

    def rec(sel):
        if sel.size <= leaf:
            return [sel], None
        spans = [np.ptp(ci[sel]), np.ptp(cj[sel])]
        coord = ci[sel] if spans[0] >= spans[1] else cj[sel]
        mid = (int(coord.min()) + int(coord.max())) // 2
        left, right, sep = sel[coord < mid], sel[coord > mid], sel[coord == mid]
        if left.size == 0 or right.size == 0:
            return [sel], None
        parts_l, _ = rec(left)
        parts_r, _ = rec(right)
        return [*parts_l, *parts_r, sep], (left, right)

    parts, top = rec(np.arange(cols.shape[0]))
    col_order = np.concatenate(parts)
    rank = np.empty(cols.shape[0], dtype=np.int64)
    rank[col_order] = np.arange(col_order.size)
    order = np.lexsort((np.arange(i.size), rank[col_of]))  # by column rank, then old index
    if top is None:
        return order, (0, 0)
    counts = np.bincount(col_of, minlength=cols.shape[0])
    return order, (int(counts[top[0]].sum()), int(counts[top[1]].sum()))


class SlabFactor:
    """A = L D Lᵀ of the slab's SPD matrix, factorised by SuperLU in the given order.

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
        Symmetric positive definite (constrained dofs as identity rows) [kg].
    split : (int, int)
        Dofs of the two independent halves that lead the order (see
        :func:`nested_dissection`); checked on the factor, (0, 0) solves on one thread.

    Attributes
    ----------
    nbytes : int
        Memory of the kept factor [B].
    superlu_bytes : float
        Memory of SuperLU's factors while they existed [B] (12 B an entry).
    """

    def __init__(self, A, split=(0, 0)):
        n = A.shape[0]
        lu = spla.splu(
            sp.csc_matrix(A),
            permc_spec="NATURAL",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        self.superlu_bytes = 12.0 * lu.nnz
        identity = np.arange(n)
        if not (np.array_equal(lu.perm_r, identity) and np.array_equal(lu.perm_c, identity)):
            raise RuntimeError("SuperLU permuted the slab's matrix: pivots were not diagonal")
        U = lu.U
        diag = U.diagonal()
        del U
        L = lu.L
        del lu
        L = sp.tril(L, k=-1, format="csr")
        L.sort_indices()
        self.indptr = L.indptr.astype(np.int64)
        self.indices = L.indices.astype(np.int32)
        self.data = L.data
        del L
        self.inv_diag = 1.0 / diag
        n_l, n_r = split
        bounds = np.array([0, n_l, n_l + n_r], dtype=np.int64)
        if n_l and n_r and not self._independent(bounds):
            bounds[:] = 0  # the halves couple: one thread
        self.bounds = bounds
        self.n = n
        self.nbytes = self.indptr.nbytes + self.indices.nbytes + self.data.nbytes + 8 * n

    def _independent(self, bounds) -> bool:
        """Whether L's rows of the second half have no column in the first (the halves
        then solve independently)."""
        lo, hi = int(self.indptr[bounds[1]]), int(self.indptr[bounds[2]])
        return bool(self.indices[lo:hi].min(initial=bounds[1]) >= bounds[1])

    def solve(self, b) -> np.ndarray:
        """A⁻¹ b (for checks; the step uses the fused kernel)."""
        x = np.array(b, dtype=float)
        _kernels()[2](x, self.indptr, self.indices, self.data, self.inv_diag, self.bounds)
        return x


def _make_kernels():
    import numba

    @numba.njit(parallel=True, cache=True)
    def gather(g, ip_d, ix_d, dat_d, ip_v, ix_v, dat_v, d_flat, v_flat):
        """g[r] = Σ G_d[r, c] d_flat[c] + Σ G_v[r, c] v_flat[c] (CSR over flat indices)."""
        for r in numba.prange(g.size):
            s = 0.0
            for p in range(ip_d[r], ip_d[r + 1]):
                s += dat_d[p] * d_flat[ix_d[p]]
            for p in range(ip_v[r], ip_v[r + 1]):
                s += dat_v[p] * v_flat[ix_v[p]]
            g[r] = s

    @numba.njit(parallel=True, cache=True)
    def ldl_solve(x, indptr, indices, data, inv_diag, bounds):
        """x <- (L D Lᵀ)⁻¹ x; the halves [b0, b1), [b1, b2) in parallel, the rest after."""
        n = x.size
        for part in numba.prange(2):
            for r in range(bounds[part], bounds[part + 1]):
                s = x[r]
                for p in range(indptr[r], indptr[r + 1]):
                    s -= data[p] * x[indices[p]]
                x[r] = s
        for r in range(bounds[2], n):
            s = x[r]
            for p in range(indptr[r], indptr[r + 1]):
                s -= data[p] * x[indices[p]]
            x[r] = s
        for r in range(n):
            x[r] *= inv_diag[r]
        for r in range(n - 1, bounds[2] - 1, -1):
            xr = x[r]
            for p in range(indptr[r], indptr[r + 1]):
                x[indices[p]] -= data[p] * xr
        for part in numba.prange(2):
            for r in range(bounds[part + 1] - 1, bounds[part] - 1, -1):
                xr = x[r]
                for p in range(indptr[r], indptr[r + 1]):
                    x[indices[p]] -= data[p] * xr

    @numba.njit(cache=True)
    def solve(rhs, g, free, indptr, indices, data, inv_diag, bounds, flat, a, d, v, h, gdt):
        """The slab's step: rhs <- (rhs - g) free, rhs <- A⁻¹ rhs (the acceleration), then
        a = rhs, d += h a, v += gdt a at the flat indices ``flat`` of the padded fields."""
        n = rhs.size
        for r in range(n):
            rhs[r] = (rhs[r] - g[r]) * free[r]
        ldl_solve(rhs, indptr, indices, data, inv_diag, bounds)
        for r in range(n):
            q = flat[r]
            x = rhs[r]
            a[q] = x
            d[q] += h * x
            v[q] += gdt * x

    return gather, solve, ldl_solve


_KERNELS = None


def _kernels():
    global _KERNELS
    if _KERNELS is None:
        _KERNELS = _make_kernels()
    return _KERNELS


def slab_kernels():
    """The compiled ``gather`` and ``solve`` kernels (numba; see the module docstring)."""
    gather, solve, _ = _kernels()
    return gather, solve
