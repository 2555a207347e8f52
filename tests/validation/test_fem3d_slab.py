"""The 3-D model's implicit slab (roadvib.fem.box3d.slab): nested-dissection order and the
L D Lᵀ solve, against scipy's direct solve and the order's defining property."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from roadvib.fem.box3d.slab import SlabFactor, nested_dissection


def _grid(nx=13, ny=9, per_column=2):
    """Nodes in columns on an nx x ny grid (per_column nodes each, old order k, j, i)."""
    k, j, i = np.meshgrid(np.arange(per_column), np.arange(ny), np.arange(nx), indexing="ij")
    return i.ravel(), j.ravel(), k.ravel()


def _spd(i, j, k, rng):
    """Mass plus a random positive-weight Laplacian over the 9-point column neighbourhood
    (and within columns): symmetric positive definite, the slab's sparsity."""
    n = i.size
    near = (np.abs(i[:, None] - i[None]) <= 1) & (np.abs(j[:, None] - j[None]) <= 1)
    rows, cols = np.nonzero(np.triu(near, 1))
    w = rng.uniform(0.5, 2.0, rows.size) * 1e3
    L = sp.coo_matrix((w, (rows, cols)), shape=(n, n))
    L = L + L.T
    return (sp.diags(np.asarray(L.sum(axis=1)).ravel() + rng.uniform(1, 2, n)) - L).tocsc()


def test_nested_dissection_order_separates_halves():
    """The order is a permutation, keeps each column's nodes together, and its two leading
    halves have no pair of nodes in neighbouring columns (the solve's independence)."""
    i, j, _ = _grid()
    order, (n_l, n_r) = nested_dissection(i, j)
    assert np.array_equal(np.sort(order), np.arange(i.size))
    col = (i * 100 + j)[order]
    starts = np.flatnonzero(np.diff(col)) + 1
    assert np.unique(col).size == starts.size + 1  # every column one run
    assert n_l > 0 and n_r > 0 and n_l + n_r < i.size
    left, right = order[:n_l], order[n_l : n_l + n_r]
    di = np.abs(i[left][:, None] - i[right][None])
    dj = np.abs(j[left][:, None] - j[right][None])
    assert not np.any((di <= 1) & (dj <= 1))


def test_slab_factor_solves_like_scipy():
    """L D Lᵀ in the nested-dissection order solves A x = b as scipy's spsolve does (to
    1e-12 relative: round-off of two direct solves), on two threads; a matrix whose halves
    couple falls back to one thread and stays exact."""
    rng = np.random.default_rng(1)
    i, j, k = _grid()
    order, split = nested_dissection(i, j)
    A = _spd(i[order], j[order], k[order], rng)
    b = rng.standard_normal(A.shape[0])
    want = spla.spsolve(A, b)
    factor = SlabFactor(A, split)
    assert factor.bounds[1] == split[0] and factor.bounds[2] == sum(split)
    got = factor.solve(b)
    assert np.max(np.abs(got - want)) < 1e-12 * np.max(np.abs(want))
    coupled = A.tolil()
    a, c = 0, split[0]  # a node of each half
    coupled[a, c] = coupled[c, a] = -1.0
    coupled[a, a] += 2.0
    coupled[c, c] += 2.0
    coupled = coupled.tocsc()
    factor = SlabFactor(coupled, split)
    assert not np.any(factor.bounds)
    want = spla.spsolve(coupled, b)
    assert np.max(np.abs(factor.solve(b) - want)) < 1e-12 * np.max(np.abs(want))


def test_supernodes_hold_the_factor_exactly():
    """The supernodal blocks rebuild SuperLU's L entry for entry (the blocks only regroup
    it), hold at most ZERO_BUDGET explicit zeros, and carry far fewer row indices than L
    has entries (one per block row instead of one per entry)."""
    from roadvib.fem.box3d.slab import ZERO_BUDGET

    rng = np.random.default_rng(2)
    i, j, k = _grid(per_column=6)
    order, split = nested_dissection(i, j)
    A = _spd(i[order], j[order], k[order], rng)
    factor = SlabFactor(A, split)
    lu = spla.splu(A, permc_spec="NATURAL", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    want = sp.tril(lu.L, k=-1).toarray()
    start, rptr, vptr, rows, vals = factor.args[:5]
    got = np.zeros_like(want)
    for s in range(start.size - 1):
        c0, c1 = start[s], start[s + 1]
        w, r = c1 - c0, rows[rptr[s] : rptr[s + 1]]
        block = vals[vptr[s] : vptr[s + 1]].reshape(w + r.size, w)
        got[c0:c1, c0:c1] = np.tril(block[:w], k=-1)
        got[r, c0:c1] = block[w:]
    assert np.array_equal(got, want)
    assert factor.nnz == np.count_nonzero(want)
    assert factor.nnz <= factor.stored <= factor.nnz / (1 - ZERO_BUDGET)
    assert rows.size < factor.nnz / 3


def test_planned_factor_and_run_time_follow_the_cost_formula():
    """The memory plan's factor size (3.9 b n log2(columns) entries of 12 B, fitted at the
    case study's 42.6 k dofs: 282 MB planned, 274 MB measured) holds for a small paved box
    within ±30 % (measured: 0.80 x the plan at 2340 implicit nodes); and the planned run time
    is the cost formula of ``docs/performance.md``: set-up per node and per byte of the
    planned factor, plus steps times (overhead + the kernel's dofs + the factor's bytes),
    linear in the steps."""
    from roadvib.fem import FEM3D
    from roadvib.fem.box3d import propagator
    from roadvib.fem.box3d.assembly import cell_nodes, cell_partition, factor_bytes
    from roadvib.ground.material import Layer, Material

    soil = Material(7.0e7, 0.40, 1800.0, retardation_time=5e-4, name="soil")
    asphalt = Material(5.0e9, 0.35, 2400.0, retardation_time=2e-4, name="asphalt")
    base = Material(3.0e8, 0.35, 2100.0, retardation_time=3e-4, name="base")
    fem = FEM3D(
        [Layer(0.10, asphalt), Layer(0.25, base)],
        soil,
        frequency_max=4.0,
        frequency_min=2.0,
        progress=False,
    )
    mesh = fem.build_mesh((-4.0, 4.0), 4.0)
    model = fem.box_model(mesh)
    columns = int(cell_nodes(model.implicit_cell, mesh.shape).any(axis=0).sum())
    planned = factor_bytes(3 * model.n_implicit_nodes, columns)
    assert 0.7 <= model.factor_bytes / planned <= 1.3, (model.factor_bytes, planned)
    assert np.all(np.diff(model._lu.bounds) > 0)  # the two halves solve on two threads

    rec = np.array([[0.0, 3.0]])
    x_lo, x_hi, y_max = fem.physical_domain((-3.0, 3.0), rec)
    run_mesh = fem.build_mesh((x_lo, x_hi), y_max)
    n_imp, n_col = cell_partition(run_mesh, fem.implicit_below).implicit_size(run_mesh.shape)
    est = fem.estimate_response((-3.0, 3.0), rec, duration=1.0, sampling_rate=100.0)
    assert est.nodes == run_mesh.n_nodes and n_imp > 0
    per_step = (
        propagator.STEP_OVERHEAD
        + 3 * est.nodes / propagator.DOF_UPDATES_PER_SECOND
        + propagator.FACTOR_STREAM_RATIO
        * factor_bytes(3 * n_imp, n_col)
        / propagator.SLAB_BYTES_PER_SECOND
    )
    setup = (
        propagator.SETUP_SECONDS_PER_NODE * est.nodes
        + propagator.SETUP_SECONDS_PER_FACTOR_BYTE * factor_bytes(3 * n_imp, n_col)
    )
    assert est.setup_seconds == pytest.approx(setup, rel=1e-12)
    want = setup + est.steps * per_step
    assert est.seconds == pytest.approx(want, rel=1e-12)
    twice = propagator.planned_seconds(est.nodes, 2 * est.steps, 3 * n_imp, n_col)
    assert twice - est.seconds == pytest.approx(est.steps * per_step, rel=1e-12)


def test_second_pass_on_the_same_mesh_reuses_the_model():
    """Responses whose loads span the same box (the two passes of one case) build the model
    once, and a pass run again on the kept model gives the first run's result bitwise (the
    model keeps no state between runs); a box of another extent is another mesh."""
    from roadvib.fem import FEM3D
    from roadvib.fem.box3d.mesh import same_mesh
    from roadvib.ground.material import Material
    from roadvib.loads import MovingLoads

    soil = Material(7.0e7, 0.40, 1800.0, retardation_time=5e-4, name="soil")
    fem = FEM3D([], soil, frequency_max=4.0, frequency_min=2.0, progress=False)
    rec = np.array([[0.0, 3.0]])
    first = MovingLoads.constant(50e3, 8.0, 0.3, 40.0, start_position=-1.2)
    second = MovingLoads.constant(40e3, 8.0, 0.3, 40.0, start_position=-1.2)
    reference = fem.response(second, rec).displacement
    assert fem.timings["response_setup_reused"] == 0.0 and fem.timings["response_setup"] > 0
    built = fem._response_cache[1]
    fem.response(first, rec)
    again = fem.response(second, rec).displacement
    assert fem.timings["response_setup_reused"] == 1.0 and fem.timings["response_setup"] == 0
    assert fem._response_cache[1] is built
    np.testing.assert_array_equal(again, reference)
    longer = MovingLoads.constant(40e3, 8.0, 0.6, 40.0, start_position=-2.4)
    assert same_mesh(built.mesh, fem.build_mesh(*_box(fem, first, rec)))
    assert not same_mesh(built.mesh, fem.build_mesh(*_box(fem, longer, rec)))


def _box(fem, loads, rec):
    """The (x range, y_max) [m] of ``fem``'s mesh for ``loads`` and receivers ``rec``."""
    x_lo, x_hi, y_max, _ = fem._response_domain(loads, rec)
    return (x_lo, x_hi), y_max
