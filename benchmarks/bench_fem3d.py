"""Benchmark of the 3-D FE model: the paper case study's pass on its box mesh.

The mesh is the one ``roadvib run examples/paper_case_study_fem3d.toml`` builds: the case
study's cross-section (asphalt, granular base, subbase on alluvium), the loaded stretch
21.8 ± 12 m along the road, 24 m across (the report's PPV-against-distance line), damping
zone on five faces. ``--fmax 30`` is the issue's target size (~0.9 M nodes).

Prints nodes, dofs, the implicit part (nodes, factor size, factorisation time), the stable
and the used step, the time per step split into the stencil kernel and the implicit solve,
dof-updates per second, the kernel against a scipy CSR mat-vec of the same operator and
against that mat-vec's memory-bandwidth bound (CSR bytes / measured copy bandwidth), and the
minutes of one pass. ``--full-pass`` then runs the trapezoidal-hump pass itself through
``FEM3D.response`` (the heavy vehicle's cropped, Hann-ramped axle loads; the two receivers
and the distance line as in the runner) and prints its wall time and peak memory.

Run: ``python benchmarks/bench_fem3d.py [--fmax 10] [--steps 100] [--full-pass]``.
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

import numpy as np

from roadvib import scenario
from roadvib.fem import FEM3D
from roadvib.fem.box3d import hexcore
from roadvib.runner import pass_loads
from roadvib.scenario import DISTANCE_LINE

CASE = Path(__file__).resolve().parents[1] / "examples" / "paper_case_study_fem3d.toml"


def case_study_ground():
    """(layers, half-space) of the case study: asphalt, granular base, subbase on alluvium."""
    fem = scenario.load(CASE).propagator
    return list(fem.layers), fem.halfspace


def bandwidth() -> float:
    """Measured copy bandwidth [B/s] (read + write of a 200 MB array)."""
    a = np.ones(25_000_000)
    b = np.empty_like(a)
    np.copyto(b, a)
    t = time.perf_counter()
    for _ in range(3):
        np.copyto(b, a)
    return 3 * 2 * a.nbytes / (time.perf_counter() - t)


def csr_bytes(model) -> tuple[int, float]:
    """Non-zeros of the operator's CSR matrix and the bytes one mat-vec moves (values 8 B,
    column indices 4 B, row pointers 4 B, x and y 8 B per dof), counted from the stencil
    table without building the matrix."""
    nz, ny, nx = model.mesh.shape
    per_class = np.count_nonzero(model.table.reshape(model.n_x_classes, model.n_yz_classes, -1), -1)
    nodes_x = np.bincount(model.x_class, minlength=model.n_x_classes)
    nodes_yz = np.bincount(model.yz_class.ravel(), minlength=model.n_yz_classes)
    nnz = int(nodes_x @ per_class @ nodes_yz)
    n = 3 * nx * ny * nz
    return nnz, nnz * 12.0 + n * 4.0 + 2 * n * 8.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmax", type=float, default=10.0, help="mesh frequency [Hz]")
    parser.add_argument("--steps", type=int, default=100, help="time steps timed")
    parser.add_argument("--min-elements-per-layer", type=int, default=1)
    parser.add_argument("--implicit-below", type=float, default=0.5)
    parser.add_argument("--full-pass", action="store_true", help="run the whole pass")
    args = parser.parse_args(argv)

    sc = scenario.load(CASE)
    fem = FEM3D(
        sc.propagator.layers,
        sc.propagator.halfspace,
        args.fmax,
        min_elements_per_layer=args.min_elements_per_layer,
        implicit_below=args.implicit_below,
        progress=False,
    )
    run = sc.runs[0]
    _, loads = pass_loads(sc, sc.roads["trapezoidal"], run)
    h = fem.element_size
    x_lo = float(loads.position.min()) - 2 * h
    x_hi = float(loads.position.max()) + 2 * h
    t0 = time.perf_counter()
    mesh = fem.build_mesh((x_lo, x_hi), max(DISTANCE_LINE) + 2 * h)
    model = fem.box_model(mesh)
    setup = time.perf_counter() - t0
    nz, ny, nx = mesh.shape
    dofs = int(model.free.sum())
    print(f"--- paper case study, 3-D FEM, frequency_max {args.fmax:g} Hz")
    print(f"nodes {mesh.n_nodes} ({nx} x {ny} x {nz}), free dofs {dofs}")
    print(
        f"implicit nodes {model.n_implicit_nodes} ({3 * model.n_implicit_nodes} dofs), "
        f"factors {getattr(model, 'factor_bytes', 0) / 1e6:.0f} MB"
    )
    print(
        f"stencil classes {model.n_x_classes} x {model.n_yz_classes}, "
        f"{'one table (uniform explicit beta)' if model.uniform_beta else 'two tables'}"
    )
    print(
        f"set-up {setup:.1f} s; explicit part stable below {model.stable_time_step:.3g} s, "
        f"step {model.time_step:.3g} s; memory estimate {model.memory_estimate / 1e9:.2f} GB"
    )

    # -- time per step; the kernel and the implicit solve each alone ------------------------
    state = model.state()
    model.step(state)  # compile / warm
    t = time.perf_counter()
    for _ in range(args.steps):
        model.step(state)
    per_step = (time.perf_counter() - t) / args.steps
    predict, update = hexcore.newmark_predict_kernel(), hexcore.newmark_update_kernel()
    two = not model.uniform_beta
    kernel_args = (
        state.d, state.v, state.a, state.w, state.vb, model.kernel_table, model.kernel_table_b,
        model.kernel_table_d, model.n_yz_classes, model.n_delta_classes, model.run_start,
        model.run_class, model.yz_class, model.delta_class, model.inv_meff,
        model.damping, model.time_step, state.rhs, model.imp_index, 0, nz,
    )  # fmt: skip
    t = time.perf_counter()
    for _ in range(args.steps):
        predict(
            state.d, state.v, state.a, state.w, state.vb, model._copy_rows, model.time_step,
            model.beta or 0.0, two,
        )  # fmt: skip
        update(*kernel_args)
    t_kernel = (time.perf_counter() - t) / args.steps
    t_solve = 0.0
    if model.n_implicit_nodes:
        rhs = np.random.default_rng(0).standard_normal(3 * model.n_implicit_nodes)
        t = time.perf_counter()
        for _ in range(max(5, args.steps // 3)):
            model._lu.solve(rhs)
        t_solve = (time.perf_counter() - t) / max(5, args.steps // 3)
    print(
        f"{args.steps} steps: {per_step * 1e3:.1f} ms/step, {dofs / per_step / 1e6:.1f} M "
        f"dof-updates/s; alone: kernel (predict + update) {t_kernel * 1e3:.1f} ms, implicit "
        f"solve {t_solve * 1e3:.1f} ms (after the kernel in the step)"
    )
    nnz, nbytes = csr_bytes(model)
    bw = bandwidth()
    bound = nbytes / bw
    print(
        f"CSR of the same operator: nnz {nnz}, {nbytes / 1e9:.2f} GB per mat-vec; copy "
        f"bandwidth {bw / 1e9:.1f} GB/s -> mat-vec bound {bound * 1e3:.1f} ms; "
        f"kernel step / bound = {t_kernel / bound:.2f}"
    )
    if mesh.n_nodes <= 400_000:
        x_class = np.repeat(model.run_class, np.diff(model.run_start))
        K = hexcore.stencil_to_csr(
            model.table.reshape(-1, model.n_yz_classes, 27, 3, 3),
            x_class,
            model.yz_class,
            mesh.shape,
        )
        x = np.random.default_rng(0).standard_normal(K.shape[0])
        K @ x
        t = time.perf_counter()
        for _ in range(10):
            K @ x
        spmv = (time.perf_counter() - t) / 10
        print(f"scipy CSR mat-vec {spmv * 1e3:.1f} ms: kernel step / scipy = {t_kernel / spmv:.2f}")
    n_steps = (loads.n_time - 1) * max(1, int(np.ceil(loads.dt / model.time_step - 1e-9))) + 1
    print(
        f"one pass: {loads.time[-1] - loads.time[0]:.2f} s of loads -> {n_steps} steps -> "
        f"{n_steps * per_step / 60:.1f} min at the measured step time"
    )
    if args.full_pass:
        line = np.column_stack([np.full(len(DISTANCE_LINE), sc.receivers[0, 0]), DISTANCE_LINE])
        points = np.vstack([sc.receivers, line])
        del state, model
        t = time.perf_counter()
        motion = fem.response(loads, points, frequency_max=args.fmax)
        wall = time.perf_counter() - t
        steps = motion.metadata["n_steps"]
        print(
            f"full pass: {motion.metadata['nodes']} nodes, {steps} steps of "
            f"{motion.metadata['time_step']:.3g} s in {wall:.0f} s ({wall / 60:.1f} min), "
            f"{steps * dofs / fem.timings['response'] / 1e6:.1f} M dof-updates/s"
        )
        ppv = np.max(np.abs(motion.velocity[:2]), axis=1) * 1e3
        print(f"PPV at {', '.join(sc.receiver_names)}: {', '.join(f'{p:.3f}' for p in ppv)} mm/s")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    print(f"peak memory (max RSS) {rss:.2f} GB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
