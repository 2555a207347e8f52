"""Benchmark: cases per second of a 200-case half-space sweep, serial vs a local Dask cluster.

The sweep crosses 20 speeds with 10 hump heights for a heavy vehicle over a sinusoidal hump on
an alluvium half-space (60 Hz, 240 Hz sampling, 25 m approach: about a quarter of a second a
case). Every run starts from an empty result folder, so every case is computed; a last run of
the same sweep shows the cost of a fully cached re-run. BLAS/OpenMP are held to one thread in
every mode (Dask's nannies do so for their workers), so the comparison is core for core.

Two reference figures separate Dask's overhead from the machine: the parallel capacity of the
machine (a pure-Python loop in 1 and in W processes at once: W on W free cores, less on a
shared or throttled VM) and the same cases on a plain ``concurrent.futures`` process pool.

Run: ``.venv/bin/python benchmarks/bench_sweep.py [--cases N] [--workers W]``
"""

from __future__ import annotations

import os

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import logging  # noqa: E402
import math  # noqa: E402
import multiprocessing  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402
from pathlib import Path  # noqa: E402

from roadvib import sweep  # noqa: E402

BASE = {
    "schema_version": 1,
    "title": "bench",
    "road": {
        "length": 60.0,
        "dx": 0.02,
        "features": [{"type": "sinusoidal_hump", "height": 0.07, "length": 3.6, "position": 28.2}],
    },
    "vehicles": [{"model": "heavy_vehicle", "speed": 8.0}],
    "ground": {
        "method": "half_space",
        "halfspace": {
            "youngs_modulus": 7.0e7,
            "poisson_ratio": 0.4,
            "density": 1800.0,
            "loss_factor": 0.05,
        },
    },
    "receivers": [{"name": "4 m", "x": 30.0, "y": 4.0}, {"name": "8 m", "x": 30.0, "y": 8.0}],
    "analysis": {"sampling_rate": 240.0, "frequency_max": 60.0, "approach_length": 25.0},
    "assessment": {"standards": ["din4150_3", "uni9614", "bs6472_1"]},
    "outputs": {"time_histories": "none", "figures": ["png"]},
}


def make(n_cases: int) -> sweep.Sweep:
    n_heights = 10 if n_cases >= 20 else 1
    n_speeds = math.ceil(n_cases / n_heights)
    data = {
        "schema_version": 1,
        "title": f"{n_speeds * n_heights}-case half-space sweep",
        "base": BASE,
        "parameters": [
            {"path": "vehicles[0].speed", "range": {"start": 5.0, "stop": 12.0, "num": n_speeds}},
            {
                "path": "road.features[0].height",
                "range": {"start": 0.03, "stop": 0.09, "num": max(n_heights, 2)},
            }
            if n_heights > 1
            else {"path": "road.features[0].height", "values": [0.07]},
        ],
    }
    return sweep.from_dict(data)


def _burn(_=None) -> float:
    start = time.perf_counter()
    total = 0
    for i in range(20_000_000):
        total += i
    return time.perf_counter() - start


def parallel_capacity(workers: int) -> float:
    """Core-equivalents the machine gives ``workers`` CPU-bound processes at once."""
    alone = _burn()
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context) as pool:
        pool.submit(time.sleep, 0).result()
        start = time.perf_counter()
        list(pool.map(_burn, range(workers)))
        together = time.perf_counter() - start
    return workers * alone / together


def run_pool(study: sweep.Sweep, workers: int) -> tuple[float, int]:
    """The cases on a plain process pool through the same worker function [s, failures]."""
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context) as pool:
        pool.submit(time.sleep, 0).result()
        start = time.perf_counter()
        records = list(
            pool.map(
                sweep.execute.run_case, [c.data for c in study.cases], [None] * len(study.cases)
            )
        )
        elapsed = time.perf_counter() - start
    return elapsed, sum(r["status"] != "ok" for r in records)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    logging.basicConfig(level=logging.ERROR)  # the runner warns about lift-off per case
    study = make(args.cases)
    n = len(study.cases)
    print(f"{study.title}; {os.cpu_count()} cores")
    capacity = parallel_capacity(args.workers)
    print(
        f"machine: {args.workers} CPU-bound processes at once get {capacity:.2f} "
        f"core-equivalents (ideal {args.workers})"
    )
    with tempfile.TemporaryDirectory() as tmp:
        serial = sweep.run_sweep(study, Path(tmp) / "serial", serial=True)
        cluster = sweep.run_sweep(study, Path(tmp) / "cluster", workers=args.workers)
        cached = sweep.run_sweep(study, Path(tmp) / "cluster", workers=args.workers)
    pool_s, pool_failed = run_pool(study, args.workers)
    mean_case = sum(r["elapsed_s"] for r in serial.records.values()) / max(len(serial.records), 1)
    print(f"mean case time (serial, library only): {mean_case:.3f} s")
    rows = [
        ("serial", serial),
        (f"local cluster, {args.workers} workers (incl. start/stop)", cluster),
        ("re-run, all cached", cached),
    ]
    for label, s in rows:
        print(
            f"{label:45s} {s.elapsed_s:7.1f} s  {n / s.elapsed_s:6.2f} cases/s  "
            f"({s.computed} computed, {s.cached} cached, {s.failed} failed)"
        )
    print(
        f"{f'plain process pool, {args.workers} processes (no start)':45s} {pool_s:7.1f} s  "
        f"{n / pool_s:6.2f} cases/s  ({pool_failed} failed)"
    )
    print(
        f"speed-up over serial: Dask cluster {serial.elapsed_s / cluster.elapsed_s:.2f}x, "
        f"process pool {serial.elapsed_s / pool_s:.2f}x; machine capacity {capacity:.2f}x"
    )


if __name__ == "__main__":
    main()
