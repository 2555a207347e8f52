"""Benchmark: the site operator on the paper's case study (issue 15's targets).

The layered ground of ``examples/paper_case_study.toml``, its receivers and distance line,
the heavy vehicle at 8 m/s: the first hump variant (the site's Green's table computed), the
second variant on the same site, and one more hump shape on the prepared site (axle loads,
window and ``site.response``). Also the site's memory and a save/load round trip.
Run: ``.venv/bin/python benchmarks/bench_site.py``.
"""

import tempfile
import time
from pathlib import Path

import numpy as np

from roadvib import profiles, runner, scenario
from roadvib.ground import SiteCache
from roadvib.ground.site import Site, geometry_of_loads

HERE = Path(__file__).resolve().parent


def main():
    sc = scenario.load(HERE.parent / "examples" / "paper_case_study.toml")
    analysis = sc.data["analysis"]
    points = np.vstack([sc.receivers, [[sc.receivers[0, 0], d] for d in analysis["distance_line"]]])
    run = sc.runs[0]
    cache = SiteCache()
    timings = {}
    for name, road in sc.roads.items():
        _, loads = runner.pass_loads(sc, road, run)
        t0 = time.perf_counter()
        geometry = geometry_of_loads(sc.propagator, loads, points, analysis["frequency_max"])
        site = cache.get(geometry)
        motion = site.response(loads)
        timings[name] = time.perf_counter() - t0
        ppv = 1e3 * np.abs(motion.velocity[: len(sc.receivers)]).max(axis=1)
        print(
            f"  {name:12s} propagation {timings[name]:7.3f} s  (PPV "
            f"{', '.join(f'{v:.3f}' for v in ppv)} mm/s)"
        )
    first, second = timings.values()
    print(f"second variant / first variant: {second / first:.4f} (target <= 0.05)")
    print(
        f"site: {site.nbytes / 1e6:.1f} MB ({site.table_shape[0]} distances x "
        f"{site.table_shape[1]} frequencies; {geometry.table_bytes / 1e6:.1f} MB planned)"
    )

    # one more hump shape on the prepared site: loads + window + response
    road = profiles.flat(sc.roads["trapezoidal"].end) + profiles.circular_hump(0.06, 3.7, 20.0)
    extra = []
    for _ in range(3):
        t0 = time.perf_counter()
        _, loads = runner.pass_loads(sc, road, run)
        motion = site.response(loads)
        extra.append(time.perf_counter() - t0)
    print(
        f"one more hump on the prepared site: first {extra[0]:.3f} s, best of 3 "
        f"{min(extra):.3f} s (target <= 0.2 s)"
    )

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = site.save(Path(tmp) / "site.npz")
        saved = time.perf_counter() - t0
        t0 = time.perf_counter()
        loaded = Site.load(path)
        read = time.perf_counter() - t0
        same = np.array_equal(loaded.response(loads).velocity, motion.velocity)
        print(
            f"save {saved:.2f} s, load {read:.2f} s, {path.stat().st_size / 1e6:.1f} MB on "
            f"disk; loaded site answers bit for bit: {same}"
        )


if __name__ == "__main__":
    main()
