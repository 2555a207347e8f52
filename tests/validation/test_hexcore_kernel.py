"""Validation of the structure-of-arrays hexahedron kernels (Newmark predictor-corrector and
K x) against an independent reference: the scipy CSR matrix of the same stencil table
(:func:`hexcore.stencil_to_csr`, a separate gather written with numpy) and the Newmark
formulas written out with numpy on the CSR's dof vector (dof 3 n + p).

The model is a small real quarter model with two materials of different retardation times,
so that its table of β K differs from a multiple of K: a genuine two-table case. Besides the
mesh's own x-classes (short runs: graded along x up to the radius), a synthetic x-class
sequence with long runs exercises the kernels' vectorised loop bodies (the stencil algebra
does not care whether the class sequence is physical).
"""

from __future__ import annotations

import numpy as np
import pytest

from roadvib.fem import FEM3D
from roadvib.fem.box3d import hexcore, zones
from roadvib.ground import Layer, Material

# round-off: the kernel sums 243 products per component in another order (and with fused
# multiply-adds) than scipy's CSR product; relative to the largest entry, 1e-12 leaves a
# margin of ~1e3 over the observed ~1e-16 and is far below any indexing or sign error (O(1))
RTOL = 1e-12


@pytest.fixture(scope="module")
def model():
    soil = Material(7.0e7, 0.40, 1800.0, retardation_time=5e-4)
    layer = Layer(0.5, Material(3e8, 0.35, 2100.0, retardation_time=2e-4))
    m = FEM3D([layer], soil, frequency_max=6.0, radius=6.0, frequency_min=2.0, progress=False)
    return m.impulse_model


def _second_table(model):
    """A second stencil table for the two-table mode: the model's K scaled by a different
    random factor per (x-class, yz-class) pair, so that reading the wrong class of the second
    table, or the first table in its place, is caught."""
    rng = np.random.default_rng(2)
    scale = rng.uniform(0.5, 2.0, size=(model.n_x_classes, model.n_yz_classes, 1))
    return np.ascontiguousarray((model.table * scale).ravel())


def _long_run_classes(n_xc: int, nx: int) -> np.ndarray:
    """Synthetic x-classes: a few graded columns at both ends around two long uniform runs
    (37 and 29 nodes: longer than any vector body plus its remainder)."""
    mid = np.concatenate([np.full(37, n_xc - 2), np.full(29, n_xc - 3)])
    ends = nx - mid.size
    left = np.arange(ends // 2) % n_xc
    right = (np.arange(ends - ends // 2) + 5) % n_xc
    return np.concatenate([left, mid, right]).astype(np.int32)


def _cases(ex):
    """(x_class, yz_class, shape) of the model's mesh and of a longer synthetic one."""
    nz, ny, nx = ex.mesh.shape
    yield ex.x_class, ex.yz_class, (nz, ny, nx)
    rng = np.random.default_rng(7)
    nx_long = 80
    nz_s, ny_s = 5, 6
    yz = rng.integers(0, ex.n_yz_classes, size=(ny_s, nz_s)).astype(np.int32)
    yield _long_run_classes(ex.n_x_classes, nx_long), yz, (nz_s, ny_s, nx_long)


def _csr(table, x_class, yz_class, shape, n_yc):
    return hexcore.stencil_to_csr(table.reshape(-1, n_yc, 27, 3, 3), x_class, yz_class, shape)


def _padded(rng, shape):
    """Random SoA field (3, nz+2, ny+2, nx+2) with zero ghosts."""
    nz, ny, nx = shape
    f = np.zeros((3, nz + 2, ny + 2, nx + 2))
    f[:, 1:-1, 1:-1, 1:-1] = rng.standard_normal((3, nz, ny, nx))
    return f


def _to_dof(field):
    """Padded SoA (3, nz+2, ny+2, nx+2) -> CSR dof vector (3 n + p, n = i + nx (j + ny k))."""
    return np.moveaxis(field[:, 1:-1, 1:-1, 1:-1], 0, -1).ravel()


def _from_dof(vec, shape):
    """CSR dof vector -> unpadded SoA (3, nz, ny, nx)."""
    return np.moveaxis(vec.reshape(*shape, 3), -1, 0)


def _ghosts_zero(field) -> bool:
    inner = np.zeros(field.shape, dtype=bool)
    inner[:, 1:-1, 1:-1, 1:-1] = True
    return not np.any(field[~inner])


def test_x_runs():
    """Runs reproduce the class sequence exactly (integer bookkeeping, no tolerance)."""
    x_class = np.array([0, 1, 1, 1, 2, 5, 5, 3], dtype=np.int32)
    start, cls = hexcore.x_runs(x_class)
    assert start.dtype == np.int32 and cls.dtype == np.int32
    assert start.tolist() == [0, 1, 4, 5, 7, 8]
    assert cls.tolist() == [0, 1, 2, 5, 3]
    assert hexcore.x_runs([4])[0].tolist() == [0, 1]
    with pytest.raises(ValueError):
        hexcore.x_runs(np.zeros((2, 2), dtype=int))


def test_x_runs_of_mesh(model):
    """The model's x-classes: runs cover 0..nx and expand back to x_class exactly."""
    start, cls = hexcore.x_runs(model.x_class)
    assert start[0] == 0 and start[-1] == model.x_class.size
    assert np.all(np.diff(start) > 0) and np.all(cls[1:] != cls[:-1])
    assert np.array_equal(np.repeat(cls, np.diff(start)), model.x_class)


@pytest.mark.parametrize("which", ["K", "beta K"])
def test_apply_matches_csr(model, which):
    """apply(src) = K x with K the CSR matrix of the same table, for a random x, on the
    model's mesh (short runs) and on the long-run class sequence; tolerance: round-off
    (RTOL relative to the largest entry of K x)."""
    table = model.table if which == "K" else _second_table(model)
    apply = hexcore.stiffness_apply_kernel()
    rng = np.random.default_rng(3)
    for x_class, yz_class, shape in _cases(model):
        K = _csr(table, x_class, yz_class, shape, model.n_yz_classes)
        start, cls = hexcore.x_runs(x_class)
        src = _padded(rng, shape)
        out = np.full((3, *shape), np.nan)  # every entry must be written
        apply(out, src, table.ravel(), model.n_yz_classes, start, cls, yz_class)
        expect = _from_dof(K @ _to_dof(src), shape)
        assert np.max(np.abs(out - expect)) < RTOL * np.max(np.abs(expect))


def _reference_step(K, Kb, d, v, a, damp, inv_meff, imp_index, dt, beta_u, Kd=None):
    """Newmark (β = 1/4, γ = 1/2) predictor-corrector on dof vectors, written with numpy;
    ``Kd``: the δ table's operator on v~ (zero rows outside the δ-rows)."""
    d_p = d + dt * v + 0.25 * dt * dt * a
    v_p = v + 0.5 * dt * a
    f = K @ (d_p + beta_u * v_p) if Kb is None else K @ d_p + Kb @ v_p
    if Kd is not None:
        f = f + Kd @ v_p
    r = -f - np.repeat(damp.ravel(), 3) * v_p
    node_imp = imp_index.ravel()
    explicit = np.repeat(node_imp < 0, 3)
    acc = r * _to_dof(np.pad(inv_meff, ((0, 0), (1, 1), (1, 1), (1, 1))))
    a_new = np.where(explicit, acc, a)
    d_new = np.where(explicit, d_p + 0.25 * dt * dt * acc, d_p)
    v_new = np.where(explicit, v_p + 0.5 * dt * acc, v_p)
    n_imp = int(np.sum(node_imp >= 0))
    rhs = np.zeros(3 * n_imp)
    imp_nodes = np.flatnonzero(node_imp >= 0)
    for p in range(3):
        rhs[3 * node_imp[imp_nodes] + p] = r[3 * imp_nodes + p]
    return d_new, v_new, a_new, rhs


def _delta_table(model, rng, shape):
    """A synthetic δ table (3 classes: the model's K of 3 yz-classes, randomly scaled per
    (x-class, δ-class)), a random δ-class per node row (about half -1: none), the padded
    rows its stencils read (``copy_rows``), and the table with a zero class appended for
    the rows -1 (the reference's CSR)."""
    nz, ny, _ = shape
    n_dc = 3
    scale = rng.uniform(0.5, 2.0, size=(model.n_x_classes, n_dc, 1))
    table_d = np.ascontiguousarray(model.table[:, [0, -1, model.n_yz_classes // 2]] * scale)
    delta_class = rng.integers(-3, n_dc, size=(ny, nz)).clip(-1).astype(np.int32)
    copy_rows = np.zeros((nz + 2, ny + 2), dtype=bool)
    jj, kk = np.nonzero(delta_class >= 0)
    for dk in range(3):
        for dj in range(3):
            copy_rows[kk + dk, jj + dj] = True
    zero = np.zeros((model.n_x_classes, 1, 243))
    full = np.concatenate([table_d, zero], axis=1)
    return table_d, delta_class, copy_rows, full, np.where(delta_class < 0, n_dc, delta_class)


@pytest.mark.parametrize(
    "mode", ["one", "two", "delta"], ids=["one table", "two tables", "delta table"]
)
def test_newmark_step_matches_reference(model, mode):
    """predict + update from a random state (random damping, inverse masses and a random
    ~20 % of implicit nodes in shuffled order) equal the numpy/CSR reference of the same
    Newmark step, for the one-table (w = d + β v), two-table (K d + K_β v) and one-table
    with a δ table on random rows (K (d + β v) + K_δ v) modes, on the model's mesh and on
    the long-run class sequence. Tolerance: round-off, RTOL relative to the largest entry of
    each array; the implicit nodes' accelerations must be bit-for-bit untouched. Ghost
    nodes of every field stay exactly zero. In the δ mode the copy of v~ starts as NaN:
    a stencil reading a row the predictor did not copy would poison the result."""
    predict = hexcore.newmark_predict_kernel()
    update = hexcore.newmark_update_kernel()
    two = mode == "two"
    rng = np.random.default_rng(11 + two + 2 * (mode == "delta"))
    dt = 0.7 * model.time_step
    beta_u = 0.0 if two else 3e-4
    table_b = _second_table(model) if two else np.zeros(0)
    for x_class, yz_class, shape in _cases(model):
        nz, ny, nx = shape
        n = nz * ny * nx
        K = _csr(model.table, x_class, yz_class, shape, model.n_yz_classes)
        Kb = _csr(table_b, x_class, yz_class, shape, model.n_yz_classes) if two else None
        table_d, delta_class = np.zeros(0), np.full((ny, nz), -1, dtype=np.int32)
        copy_rows, Kd = np.zeros((0, 0), dtype=bool), None
        if mode == "delta":
            table_d, delta_class, copy_rows, full, classes = _delta_table(model, rng, shape)
            Kd = _csr(full, x_class, classes, shape, full.shape[1])
        n_dc = max(table_d.size // (243 * model.n_x_classes), 1)
        start, cls = hexcore.x_runs(x_class)
        # scales: K ~ 1e8 N/m and random unit fields, so r ~ 1e9 N; inverse masses ~ 1e-9
        # make the corrections O(1) like the state (neither term swamps the other)
        d, v, a = (_padded(rng, shape) for _ in range(3))
        damp = rng.uniform(0.0, 5e6, size=shape)
        inv_meff = rng.uniform(0.5e-9, 2e-9, size=(3, *shape))
        inv_meff[:, rng.random(shape) < 0.05] = 0.0  # a few fixed dofs
        imp_index = np.full(n, -1, dtype=np.int64)
        imp_nodes = np.flatnonzero(rng.random(n) < 0.2)
        imp_index[imp_nodes] = rng.permutation(imp_nodes.size)
        imp_index = imp_index.reshape(shape)
        expect = _reference_step(
            K, Kb, _to_dof(d), _to_dof(v), _to_dof(a), damp, inv_meff, imp_index, dt, beta_u, Kd
        )
        a_in = a.copy()
        w = np.full(d.shape, np.nan)  # fully overwritten by predict, ghosts included
        vb = np.full(d.shape, np.nan) if mode != "one" else np.zeros((3, 1, 1, 1))
        rhs = np.full(3 * imp_nodes.size, np.nan)
        predict(d, v, a, w, vb, copy_rows, dt, beta_u, two)
        update(
            d,
            v,
            a,
            w,
            vb,
            model.table.ravel(),
            table_b.ravel(),
            table_d.ravel(),
            model.n_yz_classes,
            n_dc,
            start,
            cls,
            yz_class,
            delta_class,
            inv_meff,
            damp,
            dt,
            rhs,
            imp_index,
            0,
            nz,
        )
        for got, ref in zip((_to_dof(d), _to_dof(v), _to_dof(a), rhs), expect, strict=True):
            assert np.max(np.abs(got - ref)) < RTOL * np.max(np.abs(ref))
        implicit = np.broadcast_to(imp_index >= 0, (3, *shape))
        assert np.array_equal(a[:, 1:-1, 1:-1, 1:-1][implicit], a_in[:, 1:-1, 1:-1, 1:-1][implicit])
        for field in (d, v, a, w) + ((vb,) if two else ()):
            assert _ghosts_zero(field)


def test_predict_formulas(model):
    """predict alone: d, v, w (and vb) follow the predictor formulas entry by entry, ghosts
    included; tolerance: round-off (RTOL, a few operations per entry)."""
    predict = hexcore.newmark_predict_kernel()
    rng = np.random.default_rng(5)
    shape = model.mesh.shape
    dt, beta_u = 1e-3, 2e-4
    for two in (False, True):
        d, v, a = (_padded(rng, shape) for _ in range(3))
        d_p = d + dt * v + 0.25 * dt * dt * a
        v_p = v + 0.5 * dt * a
        w = np.empty_like(d)
        vb = np.empty_like(d) if two else np.zeros((3, 1, 1, 1))
        predict(d, v, a, w, vb, np.zeros((0, 0), dtype=bool), dt, beta_u, two)
        assert np.max(np.abs(d - d_p)) < RTOL * np.max(np.abs(d_p))
        assert np.max(np.abs(v - v_p)) < RTOL * np.max(np.abs(v_p))
        w_ref = d_p if two else d_p + beta_u * v_p
        assert np.max(np.abs(w - w_ref)) < RTOL * np.max(np.abs(w_ref))
        if two:
            assert np.array_equal(vb, v)
        for field in (d, v, w):
            assert _ghosts_zero(field)


# -- the graded zones' pass (zones.zone_runs, zones.zone_table) --------------------------
def _classes(model):
    """The model's stencil classes, rebuilt as BoxModel builds them."""
    from roadvib.fem.box3d.assembly import cell_fields, stencil_classes

    inc = model.implicit_cell if model.implicit_element == "incompatible" else None
    delta = np.where(model._kernel.deviating_cell, model._kernel.delta, 0.0)
    return stencil_classes(cell_fields(model.mesh), model.beta_cell, inc, delta)


def test_zone_runs():
    """Markers: an empty run before each stretch, class -1 - (n_xc 256 + m), m its runs; a
    one-sided class (an end node's) joins a stretch only at the row's end, runs >= min_run
    split stretches, a stretch needs 2 nodes; the runs expand back to x_class exactly
    (integer bookkeeping, no tolerance)."""
    xw = np.ones((6, 2, 3))
    xw[0, 0] = 0.0  # class 0: no element on the left (first node), class 5: none right
    xw[5, 1] = 0.0
    x_class = np.array([0, 1, 2, 2, 2, 1, 3, 3, 3, 3, 3, 4, 5], dtype=np.int32)

    def marker(m):
        return -1 - (6 * 256 + m)

    start, cls = zones.zone_runs(x_class, xw)  # the whole row
    assert start.tolist() == [0, 0, 1, 2, 5, 6, 11, 12, 13]
    assert cls.tolist() == [marker(7), 0, 1, 2, 1, 3, 4, 5]
    assert np.array_equal(np.repeat(cls, np.diff(start)), x_class)
    start, cls = zones.zone_runs(x_class, xw, min_run=4)  # the run of 5 stays alone
    assert start.tolist() == [0, 0, 1, 2, 5, 6, 11, 11, 12, 13]
    assert cls.tolist() == [marker(4), 0, 1, 2, 1, 3, marker(2), 4, 5]
    start, cls = zones.zone_runs(np.array([1, 0, 1, 1]), xw)  # class 0 inside: a split
    assert start.tolist() == [0, 1, 2, 2, 4] and cls.tolist() == [1, 0, marker(1), 1]
    start, cls = zones.zone_runs(np.array([0, 5]), xw, min_run=1)  # nothing short
    assert start.tolist() == [0, 1, 2] and cls.tolist() == [0, 5]


def test_zone_table_factors(model):
    """zone_table of the model's classes is the model's kernel table; its flags: separable
    exactly for the yz-classes without incompatible-mode elements (their excess over the
    trilinear box is not of the form A/h_x + B + h_x C), whose stencils the 12 factors and 6
    weights rebuild to round-off (checked inside zone_table at 1e-12; here: that the flags
    are those expected, which fails if the factors' extraction is wrong)."""
    classes = _classes(model)
    ext = zones.zone_table(model.table, classes.x_weights, classes.yz_elements, model.x_class)
    assert np.array_equal(ext, model.kernel_table)
    n_xc, n_yc = model.n_x_classes, model.n_yz_classes
    flags = ext[n_xc * n_yc * 243 :][144 : n_yc * 243 : 243]
    inc = classes.yz_elements["incompatible"].any(axis=(1, 2))
    assert np.array_equal(flags == 1.0, ~inc) and np.any(inc) and not np.all(inc)
    # a wrong factor (a sign error in b) makes every yz-class with mixed terms fail
    yz = dict(classes.yz_elements)
    yz["incompatible"] = np.zeros_like(yz["incompatible"])
    trilinear = hexcore.stencil_tables(classes.x_weights, yz).reshape(n_xc, n_yc, 243)
    flags = zones.zone_table(trilinear, classes.x_weights, yz, model.x_class)
    assert np.all(flags[n_xc * n_yc * 243 :][144 : n_yc * 243 : 243] == 1.0)
    tampered = trilinear.copy()
    tampered[..., 27 * 4 + 9] *= 1.0 + 1e-9  # every stencil's diagonal (0, 0), 1e-9 off
    ext = zones.zone_table(tampered, classes.x_weights, yz, model.x_class)
    assert not np.any(ext[n_xc * n_yc * 243 :][144 : n_yc * 243 : 243] == 1.0)


def _zone_cases(model):
    """(tables, run_start, run_class, x_class, yz_class, shape), tables the plain and the
    zone-extended tables of K and of β K (a random β per element around each yz-class, as
    BoxModel builds its two-table mode from a per-element β: invariant along x), on the
    model's mesh (its own kernel table and runs) and on the synthetic long-run class sequence
    (several stretches, split by the end classes that occur inside it)."""
    classes = _classes(model)
    scaled = dict(classes.yz_elements)
    b = np.random.default_rng(19).uniform(1e-4, 5e-4, size=scaled["lam"].shape)  # β [s]
    scaled["lam"] = scaled["lam"] * b
    scaled["mu"] = scaled["mu"] * b
    shape3 = (model.n_x_classes, model.n_yz_classes, 243)
    table_b = hexcore.stencil_tables(classes.x_weights, scaled).reshape(shape3)
    assert not np.allclose(table_b / np.max(table_b), model.table / np.max(model.table))
    for x_class, yz_class, shape in _cases(model):
        ext = zones.zone_table(model.table, classes.x_weights, classes.yz_elements, x_class)
        ext_b = zones.zone_table(table_b, classes.x_weights, scaled, x_class)
        start, cls = zones.zone_runs(x_class, classes.x_weights)
        if x_class is model.x_class:
            assert np.array_equal(ext, model.kernel_table)
            assert np.array_equal(start, model.run_start)
            assert np.array_equal(cls, model.run_class)
        else:
            assert np.sum(cls < 0) >= 2
        tables = ((model.table, ext), (table_b, ext_b))
        yield tables, start, cls, x_class, yz_class, shape


def test_zone_pass_matches_csr(model):
    """apply with the zone-extended tables and marked runs = the CSR product of the plain
    table (K and β K), to round-off (RTOL); and the pass is really taken: with the factors
    zeroed the product changes."""
    apply = hexcore.stiffness_apply_kernel()
    rng = np.random.default_rng(13)
    n_xc, n_yc = model.n_x_classes, model.n_yz_classes
    for tables, start, cls, x_class, yz_class, shape in _zone_cases(model):
        src = _padded(rng, shape)
        for plain, table in tables:
            expect = _from_dof(_csr(plain, x_class, yz_class, shape, n_yc) @ _to_dof(src), shape)
            out = np.full((3, *shape), np.nan)
            apply(out, src, table, n_yc, start, cls, yz_class)
            assert np.max(np.abs(out - expect)) < RTOL * np.max(np.abs(expect))
            blank = table.copy()
            base = n_xc * n_yc * 243
            for dd in range(9):
                for e in range(16):
                    blank[base + 16 * dd + e : base + n_yc * 243 : 243] = 0.0
            apply(out, src, blank, n_yc, start, cls, yz_class)
            assert np.max(np.abs(out - expect)) > 0.1 * np.max(np.abs(expect))
        # a plain table with marked runs: the markers are ignored (no read past the table)
        out = np.full((3, *shape), np.nan)
        apply(out, src, model.table.ravel(), n_yc, start, cls, yz_class)
        expect = _from_dof(_csr(model.table, x_class, yz_class, shape, n_yc) @ _to_dof(src), shape)
        assert np.max(np.abs(out - expect)) < RTOL * np.max(np.abs(expect))


def test_zone_newmark_step_matches_reference(model):
    """predict + update (two tables: the model's K and β K) with the zone-extended tables
    equal the numpy/CSR Newmark step of the plain tables, to round-off (RTOL)."""
    predict = hexcore.newmark_predict_kernel()
    update = hexcore.newmark_update_kernel()
    rng = np.random.default_rng(17)
    dt = 0.7 * model.time_step
    n_yc = model.n_yz_classes
    for ((plain, ext), (plain_b, ext_b)), start, cls, x_class, yz_class, shape in _zone_cases(
        model
    ):
        nz = shape[0]
        K = _csr(plain, x_class, yz_class, shape, n_yc)
        Kb = _csr(plain_b, x_class, yz_class, shape, n_yc)
        d, v, a = (_padded(rng, shape) for _ in range(3))
        damp = rng.uniform(0.0, 5e6, size=shape)
        inv_meff = rng.uniform(0.5e-9, 2e-9, size=(3, *shape))
        imp_index = np.full(shape, -1, dtype=np.int64)
        expect = _reference_step(
            K, Kb, _to_dof(d), _to_dof(v), _to_dof(a), damp, inv_meff, imp_index, dt, 0.0
        )
        w, vb = np.empty_like(d), np.empty_like(d)
        predict(d, v, a, w, vb, np.zeros((0, 0), dtype=bool), dt, 0.0, True)
        no_class = np.full(yz_class.shape, -1, dtype=np.int32)
        update(
            d, v, a, w, vb, ext, ext_b, np.zeros(0), n_yc, 1, start, cls, yz_class, no_class,
            inv_meff, damp, dt, np.zeros(0), imp_index, 0, nz,
        )  # fmt: skip
        for got, ref in zip((_to_dof(d), _to_dof(v), _to_dof(a)), expect[:3], strict=True):
            assert np.max(np.abs(got - ref)) < RTOL * np.max(np.abs(ref))


def test_predict_copies_v_on_the_rows_asked():
    """One table with ``copy_rows``: vb = the predicted v exactly on the padded (k, j) rows
    asked (all three components, ghosts included), every other entry of vb untouched (NaN
    stays NaN); d, v, w as without the copy (to 4 ulp of each field's largest entry: the two
    loops are compiled apart with fastmath, and a CPU may contract them into FMAs
    differently)."""
    predict = hexcore.newmark_predict_kernel()
    rng = np.random.default_rng(8)
    nz, ny, _ = model_shape = (5, 7, 30)
    dt, beta_u = 1e-3, 2e-4
    d, v, a = (_padded(rng, model_shape) for _ in range(3))
    ref = [f.copy() for f in (d, v, a)]
    w_ref = np.empty_like(d)
    predict(*ref, w_ref, np.zeros((3, 1, 1, 1)), np.zeros((0, 0), dtype=bool), dt, beta_u, False)
    copy_rows = rng.random((nz + 2, ny + 2)) < 0.3
    w, vb = np.empty_like(d), np.full(d.shape, np.nan)
    predict(d, v, a, w, vb, copy_rows, dt, beta_u, False)
    for got, want in zip((d, v, a, w), (*ref, w_ref), strict=True):
        scale = np.max(np.abs(want))
        assert np.max(np.abs(got - want)) <= 4 * np.finfo(float).eps * scale
    assert np.array_equal(vb[:, copy_rows], v[:, copy_rows])
    assert np.all(np.isnan(vb[:, ~copy_rows]))
