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
- :func:`solve_kernel` is the numba kernel of the step's ``solve`` (constraints on the
  right-hand side, forward and backward substitution with the two halves of the top
  separator's split on two threads, and the corrector of the slab's nodes), in place and
  without allocation. The right-hand side is the stencil kernel's residual, complete: the
  incompatible modes and the deviating β are in its tables.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["SlabFactor", "nested_dissection", "solve_kernel"]

#: Explicit zeros a relaxed supernode may hold, a fraction of its entries [-].
ZERO_BUDGET = 0.05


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
    """A = L D Lᵀ of the slab's SPD matrix, factorised by SuperLU in the given order, kept
    as column supernodes.

    A supernode is a run of consecutive columns of L whose rows below the run are the same
    (the nodes of a grid column, a separator's columns): it is kept as a dense block, its
    unit lower triangle (w x w) and its rectangle (m x w, row-major) below, with the m row
    indices once for the block instead of one index per entry (a solve streams L twice: 8 B
    an entry instead of CSR's 12 B, and dense inner loops).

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
    nnz : int
        Entries of the strictly lower L.
    args : tuple
        The arrays the ``solve`` kernel takes after its own (see :func:`solve_kernel`).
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
        L = sp.tril(L, k=-1, format="csc")
        L.sort_indices()
        self.nnz = int(L.nnz)
        self.inv_diag = 1.0 / diag
        n_l, n_r = split
        bounds = np.array([0, n_l, n_l + n_r], dtype=np.int64)
        if n_l and n_r and not _independent(L, bounds):
            bounds[:] = 0  # the halves couple: one thread
        self.bounds = bounds
        self.n = n
        self._supernodes(L)
        self.nbytes = sum(a.nbytes for a in self.args[:5]) + 8 * n

    def _supernodes(self, L) -> None:
        """Split L (CSC, strictly lower, sorted) into supernodes, breaking at the bounds."""
        n = self.n
        ptr, ind, dat = L.indptr.astype(np.int64), L.indices, L.data
        start = _relaxed_supernodes(ptr, ind, self.bounds, ZERO_BUDGET)
        width = np.diff(start)
        rows_of = []
        for s in range(width.size):  # rows under each block: those of its last column(s)
            c0, c1 = int(start[s]), int(start[s + 1])
            r = ind[ptr[c0] : ptr[c1]]
            rows_of.append(np.unique(r[r >= c1]))
        below = np.array([r.size for r in rows_of], dtype=np.int64)
        rptr = np.concatenate([[0], np.cumsum(below)]).astype(np.int64)
        vptr = np.concatenate([[0], np.cumsum(width * (width + below))]).astype(np.int64)
        rows = np.concatenate([np.zeros(0, np.int32), *rows_of]).astype(np.int32)
        vals = np.zeros(int(vptr[-1]))
        for s in range(width.size):
            c0, w, m = int(start[s]), int(width[s]), int(below[s])
            tri = vals[vptr[s] : vptr[s] + w * w].reshape(w, w)
            rect = vals[vptr[s] + w * w : vptr[s + 1]].reshape(m, w)
            r_s = rows_of[s]
            for j in range(w):
                p0, p1 = ptr[c0 + j], ptr[c0 + j + 1]
                if p0 == p1:
                    continue
                r, x = ind[p0:p1], dat[p0:p1]
                t = r < c0 + w
                tri[r[t] - c0, j] = x[t]
                pos = np.searchsorted(r_s, r[~t])
                rect[pos, j] = x[~t]
        self.stored = int(vals.size - (width * (width + 1) // 2).sum())
        self.n_supernodes = int(width.size)
        sn_bounds = np.searchsorted(start, self.bounds).astype(np.int64)
        tail = np.zeros((2, n - int(self.bounds[2])))
        work = np.zeros((2, int(width.max(initial=1))))
        self.args = (start, rptr, vptr, rows, vals, self.inv_diag, sn_bounds, tail, work)

    def solve(self, b) -> np.ndarray:
        """A⁻¹ b (for checks; the step uses the fused kernel)."""
        x = np.array(b, dtype=float)
        _kernels()[1](x, *self.args)
        return x


def _relaxed_supernodes(ptr, ind, bounds, budget: float) -> np.ndarray:
    """Starts of L's supernodes (CSC, strictly lower, sorted), plus n at the end.

    A block of columns [c0, c1) is a supernode when every column but the last has its
    parent (first row below the diagonal) inside the block, empty columns (constrained dofs)
    aside: its rows then lie in the block or in the last non-empty column's (the elimination
    tree's property). A block grows while its explicit zeros stay within ``budget``
    of its entries, and never across ``bounds``.
    """
    n = ptr.size - 1
    nnz = np.diff(ptr)
    parent = np.where(nnz > 0, ind[np.minimum(ptr[:-1], max(ind.size - 1, 0))], -1)
    cut = np.zeros(n + 1, dtype=bool)
    cut[bounds] = True
    starts = [0]
    c0, real, maxpar, m = 0, 0, -1, 0  # the block's entries, parents, last column's rows
    for c in range(n):
        k = int(nnz[c])
        w = c + 1 - c0
        entries = w * (w - 1) // 2 + (k if k else m) * w
        if c > 0 and (cut[c] or maxpar > c or entries - real - k > budget * entries):
            starts.append(c)
            c0, real, maxpar, m = c, 0, -1, 0
        real += k
        if k:
            maxpar, m = max(maxpar, int(parent[c])), k
    starts.append(n)
    return np.asarray(starts, dtype=np.int64)


def _independent(L, bounds) -> bool:
    """Whether L's columns of the first half have no row in the second (the halves then
    solve independently)."""
    lo, hi = int(L.indptr[0]), int(L.indptr[bounds[1]])
    r = L.indices[lo:hi]
    return not bool(np.any((r >= bounds[1]) & (r < bounds[2])))


def _make_kernels():
    import numba

    # The substitutions index with unsigned integers and sum with ``fastmath``: numba's
    # negative-index wrap-around select on a signed index read from memory blocks LLVM's
    # vectorisation, and a strict-order dot product is bound by its adds' latency (one
    # accumulator); together 1.6-2.4 x faster on one thread (``docs/performance.md``). Inlined,
    # the passes take ``ldl_solve``'s flags: its ``fastmath`` is the one that counts.
    @numba.njit(fastmath=True, cache=True, inline="always")
    def forward(x, s0, s1, start, rptr, vptr, rows, vals, tail, part, b2):
        """x <- L⁻¹ x over supernodes [s0, s1); rows >= b2 into tail[part] if part >= 0."""
        one = np.uint64(1)
        for s in range(s0, s1):
            c0 = np.uint64(start[s])
            w = np.uint64(start[s + 1]) - c0
            v0 = np.uint64(vptr[s])
            for i in range(one, w):
                t = x[c0 + i]
                o = v0 + i * w
                for j in range(i):
                    t -= vals[o + j] * x[c0 + j]
                x[c0 + i] = t
            o = v0 + w * w
            for k in range(rptr[s], rptr[s + 1]):
                t = 0.0
                for j in range(w):
                    t += vals[o + j] * x[c0 + j]
                o += w
                r = rows[k]
                if part >= 0 and r >= b2:
                    tail[part, r - b2] += t
                else:
                    x[r] -= t

    @numba.njit(fastmath=True, cache=True, inline="always")
    def backward(x, s0, s1, start, rptr, vptr, rows, vals, acc):
        """x <- L⁻ᵀ x over supernodes [s0, s1), from the last."""
        one = np.uint64(1)
        for s in range(s1 - 1, s0 - 1, -1):
            c0 = np.uint64(start[s])
            w = np.uint64(start[s + 1]) - c0
            v0 = np.uint64(vptr[s])
            for j in range(w):
                acc[j] = x[c0 + j]
            o = v0 + w * w
            for k in range(rptr[s], rptr[s + 1]):
                xr = x[rows[k]]
                for j in range(w):
                    acc[j] -= vals[o + j] * xr
                o += w
            for q in range(w):
                i = w - one - q
                xi = acc[i]
                x[c0 + i] = xi
                o = v0 + i * w
                for j in range(i):
                    acc[j] -= vals[o + j] * xi

    @numba.njit(parallel=True, fastmath=True, cache=True)  # the inlined passes take its flags
    def ldl_solve(x, start, rptr, vptr, rows, vals, inv_diag, sn_bounds, tail, work):
        """x <- (L D Lᵀ)⁻¹ x; the halves' supernodes [sb0, sb1), [sb1, sb2) in parallel
        (their updates of the separator's rows summed in ``tail``), the rest after."""
        n = x.size
        b2 = start[sn_bounds[2]]
        tail[:, :] = 0.0
        for part in numba.prange(2):
            forward(
                x, sn_bounds[part], sn_bounds[part + 1], start, rptr, vptr, rows, vals,
                tail, part, b2,
            )  # fmt: skip
        for q in range(n - b2):
            x[b2 + q] -= tail[0, q] + tail[1, q]
        forward(x, sn_bounds[2], start.size - 1, start, rptr, vptr, rows, vals, tail, -1, b2)
        for r in range(n):
            x[r] *= inv_diag[r]
        backward(x, sn_bounds[2], start.size - 1, start, rptr, vptr, rows, vals, work[0])
        for part in numba.prange(2):
            backward(
                x, sn_bounds[part], sn_bounds[part + 1], start, rptr, vptr, rows, vals,
                work[part],
            )  # fmt: skip

    @numba.njit(cache=True)
    def solve(rhs, free, flat, a, d, v, h, gdt, start, rptr, vptr, rows, vals, inv_diag,
              sn_bounds, tail, work):  # fmt: skip
        """The slab's step: rhs <- rhs free, rhs <- A⁻¹ rhs (the acceleration), then
        a = rhs, d += h a, v += gdt a at the flat indices ``flat`` of the padded fields; the
        factor's arrays last (``SlabFactor.args``)."""
        n = rhs.size
        for r in range(n):
            rhs[r] *= free[r]
        ldl_solve(rhs, start, rptr, vptr, rows, vals, inv_diag, sn_bounds, tail, work)
        for r in range(n):
            q = flat[r]
            x = rhs[r]
            a[q] = x
            d[q] += h * x
            v[q] += gdt * x

    return solve, ldl_solve


_KERNELS = None


def _kernels():
    global _KERNELS
    if _KERNELS is None:
        _KERNELS = _make_kernels()
    return _KERNELS


def solve_kernel():
    """The compiled ``solve(rhs, free, flat, a, d, v, h, gdt, *SlabFactor.args)`` kernel
    (numba; see the module docstring)."""
    return _kernels()[0]
