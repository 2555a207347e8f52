"""Benchmark: axisymmetric FEM propagator.

First the issue's speed criterion: the 12 Hz vertical-velocity FRF against distance to 50 m
on alluvium with frequency_max = 50 Hz, which must take < 60 s and < 4 GB on the 2-core development
machine (DOFs, time steps, seconds, peak memory and the error against the exact HalfSpace
are printed). Then frequency_max = 30 Hz, alluvium, 30 m radius:

Prints mesh size, assembly time, stable step and number of steps, integration time for the
explicit (central difference) and implicit (Newmark) schemes, memory, and the accuracy of
green_zz against the exact Lamb integral. A second case adds a pavement (thin stiff layers),
where the explicit step collapses and Newmark wins.

    python benchmarks/bench_fem_axisymmetric.py [--frf-only]
"""

from __future__ import annotations

import math
import resource
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

from roadvib.fem import AxisymmetricFEM, rayleigh_coefficients
from roadvib.ground import HalfSpace
from roadvib.ground.material import Layer, Material

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "validation"))
import _lamb_reference as ref

ALLUVIUM = Material(56e6, 0.40, 1920.0, loss_factor=0.05, name="alluvium (Table 1, lower)")
DISTANCES = np.array([3.0, 10.0, 20.0, 30.0])
FREQUENCIES = (10.0, 20.0, 30.0)


def run(label, layers, soil, integrator, frequency_max=30.0, radius=30.0):
    tracemalloc.start()
    t0 = time.perf_counter()
    model = AxisymmetricFEM(layers, soil, frequency_max, radius=radius, integrator=integrator)
    _ = model.system  # assemble
    t_asm = time.perf_counter() - t0
    t0 = time.perf_counter()
    dt_stable = model.stable_time_step
    t_eig = time.perf_counter() - t0
    t0 = time.perf_counter()
    model.green_zz(DISTANCES[:, None], np.array(FREQUENCIES)[None, :])
    t_total = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    mesh = model.mesh
    print(f"--- {label}, {model.integrator}")
    print(
        f"mesh: {mesh.n_nodes} nodes, {mesh.n_elements} elements, "
        f"{model.system.free.size} free dofs; physical {radius:g} m x {model.depth:g} m, "
        f"zone {model.zone_thickness:.1f} m"
    )
    print(f"assembly: {t_asm:.2f} s; stable-step Lanczos: {t_eig:.2f} s")
    print(
        f"dt stable {dt_stable:.3e} s, dt used {model.time_step:.3e} s, "
        f"{model.timings['n_steps']} steps over {model.duration:.2f} s"
    )
    print(
        f"time integration: {model.timings['integration']:.2f} s "
        f"({1e6 * model.timings['integration'] / model.timings['n_steps']:.0f} us/step); "
        f"green_zz total incl. DFT: {t_total:.2f} s"
    )
    print(f"peak traced memory: {peak / 2**20:.1f} MiB")
    d = np.linspace(1.0, radius, 400)[:, None]
    f = np.linspace(1.0, frequency_max, 250)[None, :]
    t0 = time.perf_counter()
    model.green_zz(d, f)
    t_dft = time.perf_counter() - t0
    t0 = time.perf_counter()
    model.green_zz(d, f)
    print(
        f"green_zz on 400 distances x 250 frequencies: {t_dft:.2f} s first (DFT), "
        f"{time.perf_counter() - t0:.3f} s cached"
    )
    return model


def accuracy(model, soil):
    print("accuracy vs exact Lamb (|G_fem/G_exact - 1| at r = 3, 10, 20, 30 m):")
    for f in FREQUENCIES:
        alpha, beta = rayleigh_coefficients(soil.loss_factor, *model.damping_band)
        w = 2 * math.pi * f
        exact = ref.lamb_green_zz(
            DISTANCES,
            f,
            soil.shear_modulus * (1 + 1j * w * beta),
            soil.lame_lambda * (1 + 1j * w * beta),
            soil.density * (1 - 1j * alpha / w),
        )
        err = np.abs(model.green_zz(DISTANCES, f) / exact - 1)
        print(f"  {f:4.0f} Hz: " + "  ".join(f"{e:6.2%}" for e in err))


def frf_12hz_to_50m(frequency_max=50.0, radius=50.0):
    """The issue's benchmark: |iω G_zz| at 12 Hz, 2-50 m, alluvium, frequency_max = 50 Hz."""
    print(
        f"--- 12 Hz FRF to {radius:g} m, alluvium, f_max {frequency_max:g} Hz "
        "(criterion: < 60 s, < 4 GB)"
    )
    tracemalloc.start()
    t0 = time.perf_counter()
    model = AxisymmetricFEM(
        [], ALLUVIUM, frequency_max, radius=radius, frequency_min=6.0, damping_band=(12.0, 12.0)
    )
    est = model.memory_estimate
    d = np.linspace(2.0, radius, 97)
    frf = 2 * math.pi * 12.0 * np.abs(model.green_zz(d, 12.0))
    seconds = time.perf_counter() - t0
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    exact = 2 * math.pi * 12.0 * np.abs(HalfSpace(ALLUVIUM).green_zz(d, 12.0))
    print(
        f"mesh: {model.mesh.n_nodes} nodes, {model.mesh.n_elements} elements, "
        f"{model.system.free.size} free dofs; zone {model.zone_thickness:.1f} m; "
        f"integrator {model.integrator}"
    )
    print(
        f"time steps: {model.timings['n_steps']} of {model.time_step:.3e} s "
        f"over {model.duration:.2f} s"
    )
    print(
        f"seconds: total {seconds:.1f} (assembly {model.timings['assembly']:.1f}, "
        f"stable step {model.timings['stable_step']:.1f}, "
        f"integration {model.timings['integration']:.1f})"
    )
    print(
        f"memory: estimated before allocation {est['total'] / 2**20:.0f} MiB; "
        f"peak traced {peak / 2**20:.0f} MiB; process max RSS {rss:.0f} MiB; "
        f"limit {model.memory_limit / 2**30:.1f} GiB"
    )
    print(f"max |FRF_fem / FRF_exact - 1| over 2-{radius:g} m: {np.abs(frf / exact - 1).max():.2%}")
    return seconds, max(peak, rss * 2**20)


def main() -> int:
    warnings.simplefilter("ignore")
    frf_12hz_to_50m()
    if "--frf-only" in sys.argv:
        return 0
    per_step = {}
    for integrator in ("central_difference", "newmark"):
        model = run("alluvium half-space, frequency_max 30 Hz", [], ALLUVIUM, integrator)
        accuracy(model, ALLUVIUM)
        per_step[integrator] = model.timings["integration"] / model.timings["n_steps"]
    ratio = per_step["newmark"] / per_step["central_difference"]
    print(f"Newmark/explicit cost per step: {ratio:.1f}")
    asphalt = Material(5e9, 0.35, 2300.0, loss_factor=0.05, name="asphalt")
    base = Material(300e6, 0.35, 2100.0, loss_factor=0.05, name="granular base")
    pavement = [Layer(0.15, asphalt), Layer(0.3, base)]
    model = run(
        "pavement 0.15 m asphalt + 0.3 m base on alluvium, frequency_max 30 Hz",
        pavement,
        ALLUVIUM,
        "auto",
    )
    explicit_steps = math.ceil(model.duration / (model.courant * model.stable_time_step))
    print(
        f"auto chose {model.integrator}; the explicit scheme would need {explicit_steps} steps "
        f"(~{explicit_steps * per_step['central_difference']:.0f} s at the measured cost per step)"
    )
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"process max RSS: {rss:.0f} MiB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
