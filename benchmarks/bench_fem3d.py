"""Benchmark of the 3-D FE model: explicit moving-load integration on a box mesh.

Prints nodes, dofs, time steps, seconds, peak memory, dof-updates per second and the
inner step's time against a plain scipy CSR mat-vec of the same operator and against its
memory-bandwidth bound (bytes of the CSR arrays and vectors / measured copy bandwidth).

Cases: the paper case study's cross-section (asphalt, base, subbase on alluvium) at a
scaled fmax, one truck pass; ``--fmax 30`` gives the issue's target size (~0.9 M nodes).
Run: ``python benchmarks/bench_fem3d.py [--fmax 10] [--steps N]``.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from roadvib.fem import FEM3D, hexcore
from roadvib.ground import Layer, Material


def case_study_ground():
    layers = [
        Layer(0.10, Material(5.0e9, 0.35, 2400.0, loss_factor=0.10, name="asphalt")),
        Layer(0.25, Material(3.0e8, 0.35, 2100.0, loss_factor=0.06, name="granular base")),
        Layer(0.30, Material(1.5e8, 0.35, 1950.0, loss_factor=0.06, name="subbase")),
    ]
    soil = Material(7.0e7, 0.40, 1800.0, loss_factor=0.05, name="alluvium")
    return layers, soil


def bandwidth() -> float:
    """Measured copy bandwidth [B/s] (read + write of a 200 MB array)."""
    a = np.ones(25_000_000)
    b = np.empty_like(a)
    np.copyto(b, a)
    t = time.perf_counter()
    for _ in range(3):
        np.copyto(b, a)
    return 3 * 2 * a.nbytes / (time.perf_counter() - t)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmax", type=float, default=10.0, help="mesh frequency [Hz]")
    parser.add_argument("--steps", type=int, default=200, help="time steps measured")
    parser.add_argument("--pass-duration", type=float, default=3.0, help="pass length [s]")
    args = parser.parse_args(argv)
    layers, soil = case_study_ground()
    model = FEM3D(layers, soil, args.fmax, progress=False)
    h = model.element_size
    t0 = time.perf_counter()
    mesh = model.build_mesh((21.8 - 12 - 2 * h, 21.8 + 12 + 2 * h), 24 + 2 * h)
    explicit = model.explicit_model(mesh)
    setup = time.perf_counter() - t0
    nz, ny, nx = mesh.shape
    dofs = int(explicit.free.sum())
    print(f"--- case-study cross-section, fmax {args.fmax:g} Hz")
    print(f"nodes {mesh.n_nodes} ({nx} x {ny} x {nz}), free dofs {dofs}")
    print(
        f"stencil classes {explicit.n_x_classes} x {explicit.n_yz_classes}, "
        f"{'one table (uniform beta)' if explicit.uniform_beta else 'two tables (K, beta K)'}"
    )
    print(
        f"set-up {setup:.1f} s; stable step {explicit.stable_time_step:.3g} s "
        f"(Irons bound would give {2 / explicit.omega_bound:.3g} s undamped)"
    )
    print(f"memory estimate {explicit.memory_estimate / 1e9:.2f} GB")
    u_old, u, u_new = explicit.state()
    explicit.step(u_new, u, u_old)  # compile / warm
    t = time.perf_counter()
    for _ in range(args.steps):
        explicit.step(u_new, u, u_old)
        u_old, u, u_new = u, u_new, u_old
    per_step = (time.perf_counter() - t) / args.steps
    print(
        f"{args.steps} steps: {per_step * 1e3:.1f} ms/step, "
        f"{3 * mesh.n_nodes / per_step / 1e6:.1f} M dof-updates/s"
    )
    # scipy CSR mat-vec of the same operator (only where it fits comfortably)
    if mesh.n_nodes <= 400_000:
        K = hexcore.stencil_to_csr(
            explicit.table.reshape(-1, explicit.n_yz_classes, 27, 3, 3),
            explicit.x_class,
            explicit.yz_class,
            mesh.shape,
        )
        x = np.random.default_rng(0).standard_normal(K.shape[0])
        K @ x
        t = time.perf_counter()
        for _ in range(20):
            K @ x
        spmv = (time.perf_counter() - t) / 20
        bytes_moved = K.data.nbytes + K.indices.nbytes + K.indptr.nbytes + 2 * x.nbytes
        bw = bandwidth()
        bound = bytes_moved / bw
        print(
            f"scipy CSR mat-vec: nnz {K.nnz}, {spmv * 1e3:.1f} ms; bandwidth {bw / 1e9:.1f} GB/s "
            f"-> bound {bound * 1e3:.1f} ms"
        )
        print(
            f"inner step / scipy mat-vec = {per_step / spmv:.2f}; "
            f"inner step / mat-vec bandwidth bound = {per_step / bound:.2f}"
        )
    else:
        print("scipy CSR comparison skipped (mesh > 400 000 nodes)")
    n_steps = args.pass_duration / explicit.time_step
    print(
        f"one {args.pass_duration:g} s pass: {n_steps:.0f} steps of {explicit.time_step:.3g} s "
        f"-> {n_steps * per_step / 60:.1f} min extrapolated at the measured step time"
    )
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    print(f"peak memory (max RSS) {rss:.2f} GB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
