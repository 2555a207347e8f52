"""Where one step of the 3-D FE model's moving-load march goes: the per-phase profile.

The mesh is the paper case study's (as ``bench_fem3d.py``: the cross-section of
``examples/paper_case_study_fem3d.toml``, the trapezoidal hump's loaded stretch, 24 m
across) at each requested ``frequency_max``. The model is built once; then, back to back in
one process and repeated ``--repeat`` times (median reported; the machine is shared):

- the production march (:func:`roadvib.fem.box3d.moving.march_moving_loads` over the first
  ``--steps`` steps of the real pass: loads, steps and receiver recording) -> total ms/step;
- the same steps through ``BoxModel.step(..., profile=...)``, which times every phase
  alone (the implicit solve then runs after the kernel instead of overlapping it), and the
  recording -> per-phase ms/step; "Python" is the profiled total minus its phases;
- the explicit kernel alone (predict + update over every z-plane, as
  ``bench_hexcore_kernel.py`` times it) -> the ratio step / kernel.

The set-up of a second pass on the same box (the case's other hump) is timed too: the
model is kept (``FEM3D`` reuses it), so it is the mesh's build and the check. CPU times
(``time.process_time``, all threads) count the spin-wait of idle OpenMP threads (libgomp's
default); ``--passive-wait`` sets ``OMP_WAIT_POLICY=PASSIVE`` so that they count the work.

``--float32`` also times the kernel alone on float32 copies of its arrays (the question of a
float32 explicit path, ``docs/performance.md``).

Run: ``python benchmarks/bench_fem3d_step.py [--fmax 8 30] [--steps 40] [--repeat 3]
[--float32] [--passive-wait]``.
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import statistics
import time
from pathlib import Path

import numpy as np

from roadvib import scenario
from roadvib.fem import FEM3D
from roadvib.fem.box3d import hexcore
from roadvib.fem.box3d.moving import axle_nodal_forces, march_moving_loads, symmetric_half
from roadvib.runner import pass_loads
from roadvib.scenario import DISTANCE_LINE

CASE = Path(__file__).resolve().parents[1] / "examples" / "paper_case_study_fem3d.toml"
# explicit kernel: predict, update (since round 4 with the deviating beta's delta K v~ on
# its rows: the gather and the damping phase of rounds 1-3 are gone); implicit part: solve
# (since the slab kernel: right-hand side, solve and its nodes' corrector); load
# application; receiver recording; python: what the phases leave of the step
PHASES = (
    "predict",
    "update",
    "solve",
    "load",
    "recording",
    "python",
)


def build(frequency_max: float, approach: float | None):
    """The case study's model, its time step set as ``response`` sets it, the nodal loads
    of the trapezoidal pass and the receivers' surface weights."""
    sc = scenario.load(CASE)
    if approach is not None:
        sc.data["analysis"]["approach_length"] = approach
    fem = FEM3D(sc.propagator.layers, sc.propagator.halfspace, frequency_max, progress=False)
    _, loads = pass_loads(sc, sc.roads["trapezoidal"], sc.runs[0])
    line = np.column_stack([np.full(len(DISTANCE_LINE), sc.receivers[0, 0]), DISTANCE_LINE])
    rec = np.vstack([sc.receivers, line])
    t0 = time.perf_counter()
    x_lo, x_hi, y_max, y_rec = fem._response_domain(loads, rec)
    mesh = fem.build_mesh((x_lo, x_hi), y_max, symmetric_y=True)
    model, _ = fem._response_model(mesh)
    m = max(1, math.ceil(loads.dt / model.time_step - 1e-9))
    model.set_time_step(loads.dt / m)
    setup = time.perf_counter() - t0
    # the second pass of the case (the other hump, the same box): the model is kept
    t0 = time.perf_counter()
    again, reused = fem._response_model(fem.build_mesh((x_lo, x_hi), y_max, symmetric_y=True))
    again.set_time_step(loads.dt / m)
    second_setup.append((time.perf_counter() - t0, reused and again is model))
    n_steps = (loads.n_time - 1) * m + 1
    t_fine = np.arange(n_steps) * model.time_step + loads.time[0]
    half, share = symmetric_half(loads)
    index, force = axle_nodal_forces(mesh, half, t_fine, share)
    r_index, r_weight = model.surface_weights(rec[:, 0], y_rec)
    return model, index, force, r_index, r_weight, m, setup, n_steps


def kernel_alone(model, state, steps: int, dtype=np.float64) -> float:
    """Seconds per explicit predict + update over every plane (one table and no δ table,
    as ``bench_hexcore_kernel.py``), on a copy of the march's state; ``dtype`` float32: the
    same kernels on float32 fields, tables and coefficients (numba compiles them for it)."""
    nz = model.mesh.shape[0]
    f = np.dtype(dtype).type
    d, v, a = (x.astype(dtype) for x in (state.d, state.v, state.a))
    w, vb = np.zeros_like(d), state.vb.astype(dtype)
    rhs = np.zeros_like(state.rhs, dtype=dtype)
    predict, update = hexcore.newmark_predict_kernel(), hexcore.newmark_update_kernel()
    two = not model.uniform_beta
    beta = f(0.0 if two else model.beta)
    dt = f(model.time_step)
    no_rows = np.zeros((0, 0), dtype=bool)
    no_class = np.full(model.yz_class.shape, -1, dtype=np.int32)
    args = (
        d, v, a, w, vb, model.kernel_table.astype(dtype), model.kernel_table_b.astype(dtype),
        np.zeros(0, dtype), model.n_yz_classes, 1, model.run_start, model.run_class,
        model.yz_class, no_class, model.inv_meff.astype(dtype), model.damping.astype(dtype), dt,
        rhs, model.imp_index, 0, nz,
    )  # fmt: skip
    predict(d, v, a, w, vb, no_rows, dt, beta, two)
    update(*args)
    t, c = time.perf_counter(), time.process_time()
    for _ in range(steps):
        predict(d, v, a, w, vb, no_rows, dt, beta, two)
        update(*args)
    cpu_seconds.append((time.process_time() - c) / steps)
    return (time.perf_counter() - t) / steps


second_setup: list[tuple[float, bool]] = []  # set-up [s] of a second pass, model reused
cpu_seconds: list[float] = []  # CPU time [s/step] of the last kernel_alone or march block


def profiled(model, index, force, r_index, r_weight, start: int, steps: int, state):
    """Per-phase seconds per step of ``steps`` steps from step ``start`` on ``state``."""
    r_k, r_j, r_i = (r_index[..., c] + 1 for c in range(3))
    prof: dict[str, float] = {}
    rec = np.empty((3, r_index.shape[0]))
    t_all = time.perf_counter()
    for n in range(start, start + steps):
        t = time.perf_counter()
        for c, field in enumerate((state.d, state.v, state.a)):
            rec[c] = np.sum(field[2, r_k, r_j, r_i] * r_weight, axis=1)
        prof["recording"] = prof.get("recording", 0.0) + time.perf_counter() - t
        k, j, i = index[n + 1, :, 0], index[n + 1, :, 1], index[n + 1, :, 2]
        model.step(state, (k, j, i), force[n + 1], profile=prof)
    total = time.perf_counter() - t_all
    prof["python"] = total - sum(prof.values())
    return {p: prof.get(p, 0.0) / steps for p in PHASES}, total / steps


def run_case(
    frequency_max: float, steps: int, repeat: int, approach: float | None, float32: bool
) -> None:
    model, index, force, r_index, r_weight, m, setup, n_steps = build(frequency_max, approach)
    mesh = model.mesh
    nz, ny, nx = mesh.shape
    print(
        f"--- case study, frequency_max {frequency_max:g} Hz"
        + (f", approach {approach:g} m" if approach is not None else "")
        + f": {mesh.n_nodes} nodes ({nx} x {ny} x {nz}), {model.n_implicit_nodes} implicit "
        f"({3 * model.n_implicit_nodes} dofs, factors {getattr(model, 'factor_bytes', 0) / 1e6:.0f}"
        f" MB), step {model.time_step * 1e3:.3g} ms, {n_steps} steps a pass; set-up {setup:.1f} s"
    )
    t2, reused = second_setup[-1]
    print(f"second pass on the same box: set-up {t2:.2f} s (model reused: {reused})")
    steps = min(steps, n_steps - 2)
    totals, kernels, kernels32, phase_runs, prof_totals = [], [], [], [], []
    cpu_total, cpu_kernel = [], []
    for _ in range(repeat):
        # the production march over the first steps of the pass
        t, c = time.perf_counter(), time.process_time()
        march_moving_loads(model, index[: steps + 1], force[: steps + 1], r_index, r_weight, m)
        totals.append((time.perf_counter() - t) / steps)
        cpu_total.append((time.process_time() - c) / steps)
        # the same steps, profiled
        state = model.state()
        k, j, i = index[0, :, 0], index[0, :, 1], index[0, :, 2]
        model.set_initial_load(state, (k, j, i), force[0])
        phases, prof_total = profiled(model, index, force, r_index, r_weight, 0, steps, state)
        phase_runs.append(phases)
        prof_totals.append(prof_total)
        kernels.append(kernel_alone(model, state, steps))
        cpu_kernel.append(cpu_seconds[-1])
        if float32:
            kernels32.append(kernel_alone(model, state, steps, np.float32))
    total = statistics.median(totals)
    kernel = statistics.median(kernels)
    print(f"{'phase':28s} {'ms/step':>9s} {'/ kernel':>9s}")
    for p in PHASES:
        ms = statistics.median(r[p] for r in phase_runs)
        print(f"{p:28s} {ms * 1e3:9.2f} {ms / kernel:9.2f}")
    prof = statistics.median(prof_totals)
    print(f"{'profiled step (serial)':28s} {prof * 1e3:9.2f} {prof / kernel:9.2f}")
    print(f"{'production step (march)':28s} {total * 1e3:9.2f} {total / kernel:9.2f}")
    print(
        f"{'explicit kernel alone':28s} {kernel * 1e3:9.2f} {1:9.2f}  "
        f"({3 * mesh.n_nodes / kernel / 1e6:.1f} M dof-updates/s)"
    )
    ct, ck = statistics.median(cpu_total), statistics.median(cpu_kernel)
    print(
        f"CPU time (all threads): step {ct * 1e3:.2f} ms, kernel {ck * 1e3:.2f} ms, "
        f"ratio {ct / ck:.2f} (the work, less sensitive to other jobs than the wall time)"
    )
    if float32:
        k32 = statistics.median(kernels32)
        print(
            f"{'kernel alone in float32':28s} {k32 * 1e3:9.2f} {k32 / kernel:9.2f}  "
            f"(gain {kernel / k32:.2f} x)"
        )
    print(
        f"ratio step / kernel {total / kernel:.2f} (median of {repeat}: "
        f"{', '.join(f'{a / b:.2f}' for a, b in zip(totals, kernels, strict=True))}); "
        f"one pass {n_steps} steps -> {n_steps * total / 60:.1f} min + set-up {setup:.0f} s"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmax", type=float, nargs="+", default=[8.0], help="[Hz]")
    parser.add_argument("--steps", type=int, default=40, help="steps per timing block")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--approach", type=float, default=None, help="approach length [m]")
    parser.add_argument("--float32", action="store_true", help="also the kernel in float32")
    parser.add_argument(
        "--passive-wait",
        action="store_true",
        help="OMP_WAIT_POLICY=PASSIVE: idle OpenMP threads sleep instead of spinning (the "
        "CPU time then counts the work only)",
    )
    args = parser.parse_args(argv)
    if args.passive_wait:  # read by libgomp when numba's first parallel call loads it
        os.environ["OMP_WAIT_POLICY"] = "PASSIVE"
    import numba

    print(
        f"load average {os.getloadavg()}, {numba.get_num_threads()} numba threads, "
        f"OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY', '(unset)')}"
    )
    for frequency_max in args.fmax:
        run_case(frequency_max, args.steps, args.repeat, args.approach, args.float32)
    print(f"load average {os.getloadavg()}")
    print(
        f"peak memory (max RSS) {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6:.2f} GB"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
