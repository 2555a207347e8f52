"""Propagation benchmarks: prints wall times and memory (not a timed unit test).

Targets (2 cores): HalfSpace.green_zz on 64 distances x 256 frequencies < 1 s;
LayeredHalfSpace (3 layers over a half-space) on the same grid < 1 s; the paper case
study's layered table (examples/paper_case_study.toml, 540 distances 1-60 m x 1000
frequencies 0.1-100 Hz) < 10 s; a heavy-vehicle pass-by (2 axles, 10 receivers, 4 s
record at 1 kHz) with the layered model < 10 s.

Run: ``.venv/bin/python benchmarks/bench_propagation.py``
"""

import platform
import resource
import time
import tracemalloc
from pathlib import Path

import numpy as np

from roadvib import scenario
from roadvib.ground import HalfSpace, Layer, LayeredHalfSpace, Material
from roadvib.loads import MovingLoads

CASE_STUDY = Path(__file__).resolve().parents[1] / "examples" / "paper_case_study.toml"

SOIL = Material.from_velocities(150.0, 300.0, 1900.0, loss_factor=0.05, name="soil")
PAVEMENT = [
    Layer(0.2, Material.from_velocities(1000.0, 1800.0, 2300.0, loss_factor=0.05)),
    Layer(0.3, Material.from_velocities(300.0, 550.0, 2100.0, loss_factor=0.05)),
    Layer(1.5, Material.from_velocities(200.0, 400.0, 2000.0, loss_factor=0.05)),
]


def measure(label, target, func, repeat=1):
    """Best wall time of ``repeat`` calls, then the peak traced memory of one more call.

    Timed without tracemalloc: tracing every allocation slows numpy code that works in
    cache-sized blocks by up to 3x and would make the times incomparable.
    """
    wall = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = func()
        wall = min(wall, time.perf_counter() - t0)
    tracemalloc.start()
    func()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    verdict = "ok" if wall < target else "SLOW"
    print(
        f"{label:<58s} {wall:7.3f} s (target < {target:g} s, {verdict})  "
        f"peak {peak / 2**20:7.1f} MiB"
    )
    return result


def main():
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    r = np.geomspace(1.0, 100.0, 64)[:, None]
    f = np.linspace(1.0, 100.0, 256)[None, :]
    hs = HalfSpace(SOIL)
    measure("HalfSpace.green_zz 64 x 256 (1-100 m, 1-100 Hz)", 1.0, lambda: hs.green_zz(r, f), 3)
    layered = LayeredHalfSpace(PAVEMENT, SOIL)
    measure("LayeredHalfSpace(3 layers).green_zz 64 x 256", 1.0, lambda: layered.green_zz(r, f), 3)
    case = scenario.load(CASE_STUDY).propagator
    r_case = np.geomspace(1.0, 60.0, 540)[:, None]
    f_case = np.linspace(0.1, 100.0, 1000)[None, :]
    measure(
        "paper case study, layered green_zz 540 x 1000",
        10.0,
        lambda: case.green_zz(r_case, f_case),
    )

    loads = MovingLoads.constant(
        [60e3, 110e3], 8.0, 4.0, 1000.0, axle_offsets=[0.0, 4.5], start_position=-16.0
    )
    bump = 1 + 0.25 * np.exp(-0.5 * ((loads.time - 2.0) / 0.05) ** 2) * np.sin(
        2 * np.pi * 12 * (loads.time - 2.0)
    )
    loads = loads.with_force(loads.force * bump[None, :])
    y = np.array([3.0, 6.0, 9.0, 12.0, 15.0])
    receivers = np.concatenate([np.c_[np.zeros(5), y], np.c_[np.full(5, 5.0), -y]])
    gm = measure(
        "pass-by: 2 axles, 10 receivers, 4 s @ 1 kHz, layered",
        10.0,
        lambda: layered.response(loads, receivers, frequency_max=100.0, taper_time=0.5),
    )
    gm_hs = measure(
        "pass-by: same, HalfSpace",
        10.0,
        lambda: hs.response(loads, receivers, frequency_max=100.0, taper_time=0.5),
    )
    print(
        f"  path points {gm.metadata['n_path_points']}, "
        f"dx = {gm.metadata['path_spacing']:.3f} m; "
        f"PPV at 3 m: layered {1e3 * np.abs(gm.velocity[0]).max():.3f} mm/s, "
        f"half-space {1e3 * np.abs(gm_hs.velocity[0]).max():.3f} mm/s"
    )
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"max resident set size {maxrss:.0f} MiB")


if __name__ == "__main__":
    main()
