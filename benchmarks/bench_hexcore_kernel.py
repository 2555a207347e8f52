"""Benchmark of the structure-of-arrays hexahedron kernels (Newmark predict + update).

For the paper case study's cross-section (as ``bench_fem3d.py``) at each requested frequency_max,
prints: nodes, x-runs (and the share of nodes in long runs), ms per predict + update step in
the one-table (uniform β) and two-table (K d + K_β v) modes, M dof-updates/s, K x alone
(``apply``), and the
ratio of each to a scipy CSR mat-vec of the same operator and to that mat-vec's memory
bandwidth bound (bytes of the CSR arrays and the two vectors / measured copy bandwidth).

The two-table mode uses the model's own table as a stand-in for β K (same sparsity, same
work); every node is explicit (``imp_index`` = -1). The scipy mat-vec itself is timed only
where the CSR matrix fits comfortably (<= 400 000 nodes); its bandwidth bound is computed
from the exact nonzero count at every size.
Run: ``python benchmarks/bench_hexcore_kernel.py [--fmax 10 30] [--steps N] [--threads N]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from bench_fem3d import bandwidth, case_study_ground
from roadvib.fem import FEM3D
from roadvib.fem.box3d import hexcore


def csr_nnz(table, x_class, yz_class) -> int:
    """Nonzeros of :func:`hexcore.stencil_to_csr` without building it: per offset, the
    nonzero 3x3 entries of each node's stencil where the neighbour lies inside the grid."""
    ny, nz = yz_class.shape
    nx = x_class.size
    count = np.count_nonzero(table, axis=-1)  # (n_xc, n_yc, 27), table (n_xc, n_yc, 27, 9)
    total = 0
    for o in range(27):
        di, dj, dk = o % 3 - 1, (o // 3) % 3 - 1, o // 9 - 1
        vx = (np.arange(nx) + di >= 0) & (np.arange(nx) + di < nx)
        vy = (np.arange(ny) + dj >= 0) & (np.arange(ny) + dj < ny)
        vz = (np.arange(nz) + dk >= 0) & (np.arange(nz) + dk < nz)
        c = count[x_class[vx]][:, yz_class[np.ix_(vy, vz)], o]  # (nx', ny', nz')
        total += int(c.sum())
    return total


def timed(fn, steps: int, reset=None) -> float:
    """Seconds per call of ``fn`` (after one warm-up call), best of three blocks; ``reset``
    (untimed) restores the state before each block."""
    fn()
    best = np.inf
    for _ in range(3):
        if reset is not None:
            reset()
        t = time.perf_counter()
        for _ in range(steps):
            fn()
        best = min(best, (time.perf_counter() - t) / steps)
    return best


def run_case(frequency_max: float, steps: int, bw: float) -> None:
    layers, soil = case_study_ground()
    # every cell explicit: the kernels are timed alone (bench_fem3d.py times the whole step)
    model = FEM3D(layers, soil, frequency_max, implicit_below=0.0, progress=False)
    h = model.element_size
    t0 = time.perf_counter()
    mesh = model.build_mesh((21.8 - 12 - 2 * h, 21.8 + 12 + 2 * h), 24 + 2 * h)
    ex = model.box_model(mesh)
    setup = time.perf_counter() - t0
    nz, ny, nx = mesh.shape
    n = mesh.n_nodes
    run_start, run_class = hexcore.x_runs(ex.x_class)
    lengths = np.diff(run_start)
    long_share = lengths[lengths >= 16].sum() / nx
    import numba

    print(
        f"--- case-study cross-section, frequency_max {frequency_max:g} Hz (set-up {setup:.1f} s), "
        f"{numba.get_num_threads()} numba threads"
    )
    print(
        f"nodes {n} ({nx} x {ny} x {nz}); stencil classes {ex.n_x_classes} x "
        f"{ex.n_yz_classes}; {run_class.size} x-runs, longest {lengths.max()}, "
        f"{100 * long_share:.0f} % of nodes in runs >= 16"
    )

    # the model's own kernel tables and runs (the graded zones' pass: hexcore.zone_table)
    table = ex.kernel_table
    run_start, run_class = ex.run_start, ex.run_class
    shape = (3, nz + 2, ny + 2, nx + 2)
    rng = np.random.default_rng(0)
    d, v, a = (np.zeros(shape) for _ in range(3))
    for f in (d, v, a):
        f[:, 1:-1, 1:-1, 1:-1] = 1e-9 * rng.standard_normal((3, nz, ny, nx))
    initial = [f.copy() for f in (d, v, a)]

    def reset():
        # the explicit predictor-corrector is not run at its own stable step here; restoring
        # the random state keeps every block on the same, normal-range numbers (a state that
        # grew to inf/NaN or decayed to subnormals would time the FPU's slow paths)
        for f, f0 in zip((d, v, a), initial, strict=True):
            np.copyto(f, f0)

    w, vb = np.zeros(shape), np.zeros(shape)
    dummy = np.zeros((3, 1, 1, 1))
    free = ex.free
    dt = 0.1 * ex.time_step  # small: the state barely changes over a timing block
    mass = np.where(ex.mass > 0, ex.mass, 1.0)
    inv_meff = np.where(free, 1.0 / (mass + 0.5 * dt * ex.damping)[None], 0.0)
    damp = np.ascontiguousarray(ex.damping)
    imp_index = np.full((nz, ny, nx), -1, dtype=np.int64)
    rhs = np.zeros(0)
    beta_u = ex.beta if ex.uniform_beta else 1e-4
    predict = hexcore.newmark_predict_kernel()
    update = hexcore.newmark_update_kernel()
    apply = hexcore.stiffness_apply_kernel()

    no_rows, no_table = np.zeros((0, 0), dtype=bool), np.zeros(0)  # no δ table
    no_class = np.full(ex.yz_class.shape, -1, dtype=np.int32)

    def step(two):
        tb = table if two else np.zeros(0)
        vbx = vb if two else dummy

        def go():
            predict(d, v, a, w, vbx, no_rows, dt, beta_u, two)
            update(
                d,
                v,
                a,
                w,
                vbx,
                table,
                tb,
                no_table,
                ex.n_yz_classes,
                1,
                run_start,
                run_class,
                ex.yz_class,
                no_class,
                inv_meff,
                damp,
                dt,
                rhs,
                imp_index,
                0,
                nz,
            )

        return go

    t = time.perf_counter()
    step(False)()  # compile or load numba's cache
    step(True)()
    first = time.perf_counter() - t
    reset()
    t_one = timed(step(False), steps, reset)
    t_two = timed(step(True), steps, reset)
    t_pred = timed(lambda: predict(d, v, a, w, dummy, no_rows, dt, beta_u, False), steps, reset)
    reset()
    w[:, 1:-1, 1:-1, 1:-1] = initial[0][:, 1:-1, 1:-1, 1:-1]
    out = np.empty((3, nz, ny, nx))
    t_apply = timed(
        lambda: apply(out, w, table, ex.n_yz_classes, run_start, run_class, ex.yz_class), steps
    )

    nnz = csr_nnz(ex.table.reshape(ex.n_x_classes, ex.n_yz_classes, 27, 9), ex.x_class, ex.yz_class)
    bytes_moved = nnz * (8 + 4) + (3 * n + 1) * 4 + 2 * 3 * n * 8
    bound = bytes_moved / bw
    spmv = None
    if n <= 400_000:
        K = hexcore.stencil_to_csr(
            ex.table.reshape(-1, ex.n_yz_classes, 27, 3, 3), ex.x_class, ex.yz_class, mesh.shape
        )
        assert K.nnz == nnz
        x = rng.standard_normal(K.shape[0])
        spmv = timed(lambda: K @ x, 10)
        del K
    print(f"first call (compile or cache load, both modes) {first:.2f} s")
    print(
        f"CSR K: nnz {nnz}, mat-vec bandwidth bound {bound * 1e3:.2f} ms at {bw / 1e9:.1f} GB/s"
        + (f"; scipy mat-vec {spmv * 1e3:.2f} ms" if spmv else "; scipy mat-vec not timed")
    )
    rows = [
        ("new predict+update, one table", t_one),
        ("new predict+update, two tables", t_two),
        ("  of which predict (one table)", t_pred),
        ("new apply (K x)", t_apply),
    ]
    for name, sec in rows:
        extra = f", / scipy mat-vec {sec / spmv:5.2f}" if spmv else ""
        print(
            f"{name:32s} {sec * 1e3:8.2f} ms  {3 * n / sec / 1e6:7.1f} M dof-updates/s  "
            f"/ bound {sec / bound:5.2f}{extra}"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmax", type=float, nargs="+", default=[10.0, 30.0], help="[Hz]")
    parser.add_argument("--steps", type=int, default=20, help="steps per timing block")
    parser.add_argument("--threads", type=int, default=0, help="numba threads (0: default)")
    args = parser.parse_args(argv)
    if args.threads:
        import numba

        numba.set_num_threads(args.threads)
    bw = bandwidth()
    for frequency_max in args.fmax:
        run_case(frequency_max, args.steps, bw)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
