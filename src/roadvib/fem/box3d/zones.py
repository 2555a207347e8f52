"""The graded zones' pass of the 3-D kernels: per-node x-weights on yz-stencil factors.

The x axis of the box mesh has a long uniform run in the middle and graded damping zones at
both ends in groups of 4 equal elements, so a row's x-runs (:func:`hexcore.x_runs`) there
are 1, 3, 1, 3, ... nodes long, and the per-run loop of
:mod:`roadvib.fem.box3d.hexcore`'s kernels pays its set-up, its scalar remainder and 27
coefficient loads per run: a zone node cost ~6x a node of the long run. The element
stiffness is A/h_x + B + h_x C with A, B, C depending on the yz-element only
(:func:`hexcore.element_abc`), so a node's stencil is 12 factors per neighbour row, the
same for the whole row, times 6 weights of the node's own two element sizes
(:func:`zone_table`): the kernels apply a whole row in one vectorised loop over its nodes,
whatever their x-classes, where :func:`zone_runs` marks the row's runs. The cost and its
measurement: :mod:`roadvib.fem.box3d.hexcore`'s docstring.
"""

from __future__ import annotations

import numpy as np

from roadvib.fem.box3d.hexcore import x_runs, yz_stencil_parts

__all__ = ["zone_runs", "zone_table"]

# hexcore's stencil_row and zone_pass read these numbers as literals: keep them in step
_ZONE_BASE = 256  # marker run class -1 - (P * _ZONE_BASE + m): pseudo-class P, m runs
# per dd, 16 factors: a (diagonal p = q), c at (0,0) (1,1) (1,2) (2,1) (2,2), b and b0 at
# (0,1) (0,2) (1,0) (2,0); slot 144 of a yz-class's 243 holds its flag (1: separable)
_C_PQ = ((0, 0), (1, 1), (1, 2), (2, 1), (2, 2))
_B_PQ = ((0, 1), (0, 2), (1, 0), (2, 0))
_N_F = 16
_FLAG = 9 * _N_F
_N_W = 7  # per-node weights


def zone_runs(x_class, x_weights, min_run: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """x-runs (:func:`hexcore.x_runs`) with stretches for the per-node-weight pass marked.

    A stretch is a maximal sequence of consecutive runs (at most 255), each shorter than
    ``min_run`` nodes and of an x-class with an element on both sides, or the row's first
    (last) node with an element on its right (left), of at least 2 nodes: by default the
    whole row, one stretch. Before each stretch an empty run (``run_start[r] ==
    run_start[r + 1]``) is inserted with class -1 - (n_xc * 256 + m), m the number of runs of
    the stretch: with a table extended by :func:`zone_table` the kernels apply the stretch in
    one vectorised pass (per-node x-weights, one yz-stencil per row); with a plain table, or
    for a yz-class whose stencil is not separable in h_x, they ignore the marker and apply
    its runs one by one.

    Parameters
    ----------
    x_class : array_like of int, shape (nx,)
    x_weights : ndarray, shape (n_xc, 2, 3)
        As for :func:`hexcore.stencil_tables` (a class's side is present where its weight 1 is 1).
    min_run : int or None
        Runs of at least this many nodes stay on their own (None: no limit). The
        27-coefficient loop of a long run costs fewer operations per node than the pass's
        33, but measured on the case study (8 Hz, one thread, the row's end nodes still
        apart) one pass over the row (10.3 ms a step) beat long runs on their own
        (min_run 16: 12.4 ms; 50: 13.1 ms): a pass's set-up per neighbour row is paid once.

    Returns
    -------
    run_start, run_class : ndarray of int32, shapes (n_runs + 1,), (n_runs,)
        As :func:`hexcore.x_runs`, the markers included.
    """
    run_start, run_class = x_runs(x_class)
    present = np.asarray(x_weights)[:, :, 1] == 1.0
    n_xc = present.shape[0]
    short = np.all(present, axis=1)[run_class]
    # the row's end nodes: their one missing side faces a ghost (zero), and the pass
    # corrects their one-sided mixed terms (zone_table's b0)
    short[0] |= run_start[1] == 1 and bool(present[run_class[0], 1])
    short[-1] |= run_start[-1] - run_start[-2] == 1 and bool(present[run_class[-1], 0])
    if min_run is not None:
        short &= np.diff(run_start) < min_run
    starts, classes = [], []
    r, n_runs = 0, run_class.size
    while r < n_runs:
        e = r
        while e < n_runs and short[e] and e - r < _ZONE_BASE - 1:
            e += 1
        if e > r and run_start[e] - run_start[r] >= 2:
            starts.append(run_start[r])
            classes.append(-1 - (n_xc * _ZONE_BASE + (e - r)))
        else:
            e = max(e, r + 1)
        starts.extend(run_start[r:e])
        classes.extend(run_class[r:e])
        r = e
    starts.append(run_start[-1])
    return np.asarray(starts, dtype=np.int32), np.asarray(classes, dtype=np.int32)


def zone_table(table, x_weights, yz_elements, x_class, rtol: float = 1e-12) -> np.ndarray:
    """The flat stencil table extended for :func:`zone_runs`' stretches [N/m].

    Within a stretch, the stencil of node i in a row of yz-class yc is, per neighbour row dd,

        f += diag(a) (w_a0 u_0 + w_al u_- + w_ar u_+) + c (w_c0 u_0 + w_cl u_- + w_cr u_+)
             + b (u_- - u_+) [+ w_b0 b0 u_0 at a row's two end nodes],

    with u_-, u_0, u_+ the neighbour row's displacements at i-1, i, i+1, the node's
    x-weights w_a0 = 1/h_l + 1/h_r, w_al = -1/h_l, w_ar = -1/h_r, w_c0 = h_l + h_r,
    w_cl = h_l / 2, w_cr = h_r / 2 (h_l, h_r its left and right element sizes; 1/h and h
    are 0 on a side without an element) and w_b0 = 1 (no element on the left), -1 (none on
    the right), else 0; and the yz-class's 3x3 factors a (the ∂x∂x term, diagonal), c (the
    h_x term: 5 entries), b (the mixed terms: 4 entries) and b0 (the mixed terms' one-sided
    part at the node itself, which cancels between two sides): the element stiffness
    A/h_x + B + h_x C (:func:`hexcore.element_abc`) with the 1-D x-matrices k, m, g written out.
    12 factors and 6 weights in place of 27 coefficients of the node's own x-class: the same
    numbers, summed in another order.

    Layout: ``table.ravel()`` (n_xc * n_yc * 243), then pseudo-class n_xc (the factors: per
    yc 243 slots, 16 per dd, slot 144 the flag), then the weights (7, nx) padded to whole
    pseudo-classes. A yz-class's flag is 1 only where its factors rebuild the table's
    stencil of every x-class to ``rtol`` of its largest entry (coefficients that face a
    missing element, i.e. a ghost, excepted): not so for the rows of elements with
    incompatible modes, whose excess is not separable in h_x; those rows keep the per-run
    loop.

    Parameters
    ----------
    table : ndarray, shape (n_xc, n_yc, 243)
        The stencil table of these x_weights and yz_elements (:func:`hexcore.stencil_tables`).
    x_weights, yz_elements : as for :func:`hexcore.stencil_tables`
    x_class : array_like of int, shape (nx,)
    rtol : float
        Tolerance of the check [-].
    """
    n_xc, n_yc = table.shape[:2]
    x_weights = np.asarray(x_weights, dtype=float)
    x_class = np.asarray(x_class)
    nx = x_class.size
    block = n_yc * 243
    S = yz_stencil_parts(yz_elements)  # (n_yc, 2, 3, 27, 3, 3)
    dd = np.arange(9)
    mid, left = 1 + 3 * dd, 3 * dd  # o of di = 0 and di = -1 in each neighbour row
    a = np.diagonal(S[:, 1, 0, mid], axis1=-2, axis2=-1)  # (n_yc, 9, 3)
    c_full = S[:, 1, 2, mid]  # (n_yc, 9, 3, 3)
    b_full = S[:, 0, 1, left]
    b0_full = S[:, 1, 1, mid]
    c = np.stack([c_full[..., p, q] for p, q in _C_PQ], axis=-1)
    b = np.stack([b_full[..., p, q] for p, q in _B_PQ], axis=-1)
    b0 = np.stack([b0_full[..., p, q] for p, q in _B_PQ], axis=-1)
    factors = np.zeros((n_yc, 243))
    factors[:, :_FLAG] = np.concatenate([a, c, b, b0], axis=-1).reshape(n_yc, _FLAG)
    # the check: rebuild every x-class's stencil from the factors
    weights_c = _zone_weights(x_weights)  # (7, n_xc)
    a_m = np.zeros((n_yc, 9, 3, 3))
    a_m[..., [0, 1, 2], [0, 1, 2]] = a
    c_m, b_m, b0_m = np.zeros_like(a_m), np.zeros_like(a_m), np.zeros_like(a_m)
    for e, (p, q) in enumerate(_C_PQ):
        c_m[..., p, q] = c[..., e]
    for e, (p, q) in enumerate(_B_PQ):
        b_m[..., p, q] = b[..., e]
        b0_m[..., p, q] = b0[..., e]
    w = weights_c[:, :, None, None, None, None]
    rebuilt = np.empty((n_xc, n_yc, 9, 3, 3, 3))  # [xc, yc, dd, di, p, q]
    rebuilt[:, :, :, 0] = w[1] * a_m + w[4] * c_m + b_m
    rebuilt[:, :, :, 1] = w[0] * a_m + w[3] * c_m + w[6] * b0_m
    rebuilt[:, :, :, 2] = w[2] * a_m + w[5] * c_m - b_m
    present = x_weights[:, :, 1] == 1.0
    rebuilt[~present[:, 0], :, :, 0] = 0.0  # these face a ghost in the kernels
    rebuilt[~present[:, 1], :, :, 2] = 0.0
    actual = table.reshape(n_xc, n_yc, 9, 3, 3, 3)
    scale = np.max(np.abs(table.reshape(n_xc, n_yc, 243)), axis=(0, 2))
    err = np.max(np.abs(rebuilt - actual), axis=(0, 2, 3, 4, 5))
    factors[:, _FLAG] = err <= rtol * np.maximum(scale, np.finfo(float).tiny)
    n_w = -(-_N_W * nx // block) * block
    out = np.zeros((n_xc + 1) * block + n_w)
    out[: n_xc * block] = table.ravel()
    out[n_xc * block : (n_xc + 1) * block] = factors.ravel()
    out[(n_xc + 1) * block : (n_xc + 1) * block + _N_W * nx] = weights_c[:, x_class].ravel()
    return out


def _zone_weights(x_weights) -> np.ndarray:
    """(w_a0, w_al, w_ar, w_c0, w_cl, w_cr, w_b0) of each x-class, shape (7, n_xc)."""
    inv_l, inv_r = x_weights[:, 0, 0], x_weights[:, 1, 0]
    hl, hr = x_weights[:, 0, 2], x_weights[:, 1, 2]
    pl, pr = x_weights[:, 0, 1], x_weights[:, 1, 1]
    return np.stack(
        [inv_l + inv_r, -inv_l, -inv_r, hl + hr, hl / 2, hr / 2, pr * (1 - pl) - pl * (1 - pr)]
    )
