"""Benchmark: axle loads of the heavy vehicle over 500 m of ISO 8608 class C road.

Issue target on a 2-core machine: frequency method < 0.1 s, time method < 5 s.
Run: ``.venv/bin/python benchmarks/bench_generation.py``.
"""

import time
import tracemalloc

import numpy as np

from roadvib import profiles
from roadvib.vehicles import heavy_vehicle


def best_of(n, fn):
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    road = profiles.iso8608("C", 500.0, 0.01, seed=2026)
    car = heavy_vehicle()
    speed = 20.0
    car.axle_loads(road, speed)  # warm-up (imports, FFT plans)
    t_freq, freq = best_of(5, lambda: car.axle_loads(road, speed, method="frequency"))
    axles = freq.per_axle()  # both wheels of each axle
    t_time, tim = best_of(2, lambda: car.axle_loads(road, speed, method="time"))
    tracemalloc.start()
    car.axle_loads(road, speed, method="frequency")
    peak_freq = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    misfit = np.sqrt(
        np.sum((tim.dynamic_force - freq.dynamic_force) ** 2) / np.sum(freq.dynamic_force**2)
    )
    print("heavy vehicle, 500 m ISO 8608 class C at 1 cm, 20 m/s")
    print(f"  samples per axle           : {freq.n_time} (record {freq.time[-1]:.1f} s)")
    print(f"  frequency method           : {t_freq * 1e3:8.1f} ms   (target < 100 ms)")
    print(f"  time method (lsim)         : {t_time * 1e3:8.1f} ms   (target < 5000 ms)")
    print(f"  frequency method peak mem  : {peak_freq / 2**20:8.1f} MiB")
    print(
        f"  peak dynamic load front/rear: {axles.peak_dynamic_force[0] / 1e3:.1f} / "
        f"{axles.peak_dynamic_force[1] / 1e3:.1f} kN (whole axles)"
    )
    print(f"  time vs frequency misfit   : {misfit:.3%} (hysteretic vs equivalent viscous tyre)")


if __name__ == "__main__":
    main()
