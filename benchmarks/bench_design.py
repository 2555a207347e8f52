"""Benchmark: the hump designer from objects against its pieces assembled by hand (issue 28).

Two sites, the design built from objects (``from_dict(data, site=scenario)``), one family:

- ``tiny`` (default): docs/python.md's task 6, the heavy vehicle over a 20 m road on a
  half-space, one receiver, 50 Hz; 10 candidates, the default calming test (two cars);
- ``paper``: ``examples/hump_design.toml``'s site (the paper's layered case study, two
  receivers and the distance line) and calming test (two cars), 16 candidates.

For each:

1. ``run_design(design)`` on a cold process: the set-up (Green's table, the kernel) and the
   search;
2. again, warm (the site kept in ``runner.SITES``), in memory: seconds per candidate of the
   search (``timing["per_candidate_s"]``) and end to end (the whole call over the humps it
   judged, baselines included);
3. the same with the folder written (``run_design(design, DIR)``: design.json, scenarios,
   the report and its figures), as every run did before ``output`` became optional;
4. by hand, the same candidates' pieces: every car's calming curve
   (``calming.calming_curve``) and, for a legal hump, every heavy-vehicle run's
   ``runner.pass_loads`` + ``runner.propagate`` + ``receiver_metrics`` + ``assess``.

Prints wall and CPU seconds (CPU: the machine may be shared) and the ratio of 2 to 4.
Run: ``PYTHONPATH=src .venv/bin/python benchmarks/bench_design.py [tiny|paper] [candidates]``.
"""

from __future__ import annotations

import sys
import tempfile
import time
import tomllib
import warnings
from pathlib import Path

import roadvib
from roadvib import runner
from roadvib.design import calming, from_dict, run_design
from roadvib.reception import assessment
from roadvib.road import RoadSurface

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent / "examples"


class Clock:
    """Wall and process CPU seconds of a block."""

    def __enter__(self) -> Clock:
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *_: object) -> None:
        self.wall = time.perf_counter() - self.wall
        self.cpu = time.process_time() - self.cpu


TINY = {
    "schema_version": 1,
    "title": "a tiny site",
    "vehicles": [{"model": "heavy_vehicle", "speed": 8.0}],
    "receivers": [{"name": "r1", "x": 9.5, "y": 5.0}],
    "analysis": {"sampling_rate": 200.0, "frequency_max": 50.0},
    "outputs": {"figures": [], "time_histories": "none"},
    "road": {
        "length": 20.0,
        "features": [{"type": "sinusoidal_hump", "height": 0.05, "length": 3.0, "position": 8.0}],
    },
    "ground": {
        "method": "half_space",
        "halfspace": {
            "youngs_modulus": 7e7,
            "poisson_ratio": 0.4,
            "density": 1800.0,
            "loss_factor": 0.05,
        },
    },
}


def design_from_objects(which: str, candidates: int | None):
    """The design of site ``which`` (module docstring), its site a scenario object."""
    if which == "tiny":
        site = roadvib.scenario.from_dict(TINY)
        data = {"schema_version": 1, "title": "a hump for the tiny site"}
        data["search"] = {"frame": "uk", "families": ["sinusoidal"], "seed": 1}
        data["search"]["candidates"] = candidates or 10
        return from_dict(data, site=site)
    site = roadvib.load_scenario(EXAMPLES / "paper_case_study.toml")
    data = tomllib.loads((EXAMPLES / "hump_design.toml").read_text())
    del data["site"]
    data["search"].update(candidates=candidates or 16, families=["sinusoidal"])
    return from_dict(data, site=site)


def by_hand(design, candidates) -> None:
    """Each candidate's pieces, called directly (the module docstring's step 4)."""
    sc = design.site.scenario
    n_rec = sc.receivers.shape[0]
    cars = [
        (calming.CARS[c["model"]][0](), c["seat_position"]) for c in design.data["calming"]["cars"]
    ]
    speeds = design.criterion.speeds()
    for c in candidates:
        for car, seat in cars:
            calming.calming_curve(car, c.profile, speeds, seat_position=seat)
        if not c.legal:
            continue
        road = RoadSurface.uniform(design.site.road_with(c.profile))
        for run in sc.runs:
            _, loads = runner.pass_loads(sc, road, run)
            motion = runner.propagate(sc, loads, design.site.points).select(slice(0, n_rec))
            metrics = assessment.receiver_metrics(motion, sc.data["analysis"]["frequency_max"])
            for k in range(n_rec):
                assessment.assess(metrics, k, sc.data["assessment"])


def main() -> None:
    which = sys.argv[1] if len(sys.argv) > 1 else "tiny"
    budget = int(sys.argv[2]) if len(sys.argv) > 2 else None
    warnings.simplefilter("ignore", roadvib.RoadvibWarning)
    design = design_from_objects(which, budget)
    with Clock() as cold:
        first = run_design(design)
    n = len(first.candidates)
    judged = n + len(first.baselines)
    print(f"{which} site: {n} candidates + {len(first.baselines)} baselines, one family, 2 cars")
    print(
        f"1. cold run_design(design): {cold.wall:.2f} s (CPU {cold.cpu:.2f} s), set-up "
        f"{first.timing['set_up_s']:.2f} s"
    )
    with Clock() as warm:
        result = run_design(design)
    per_search = result.timing["per_candidate_s"]
    print(
        f"2. warm, in memory: {per_search:.3f} s a candidate (search); end to end "
        f"{warm.wall / judged:.3f} s (CPU {warm.cpu / judged:.3f} s) a judged hump"
    )
    with tempfile.TemporaryDirectory() as tmp, Clock() as files:
        run_design(design, Path(tmp) / "out")
    print(
        f"3. warm, with the folder and report written: end to end {files.wall / judged:.3f} s "
        f"(CPU {files.cpu / judged:.3f} s) a judged hump"
    )
    with Clock() as hand:
        by_hand(design, result.candidates)
    per_hand = hand.wall / n
    print(
        f"4. by hand, the same {n} candidates' pieces: {per_hand:.3f} s (CPU "
        f"{hand.cpu / n:.3f} s) a candidate"
    )
    print(
        f"ratio run_design / by hand, per candidate: {per_search / per_hand:.2f} (wall), "
        f"{(warm.cpu / judged) / (hand.cpu / n):.2f} (CPU, end to end; target <= 1.5)"
    )
    same = [c.parameters for c in result.ranking()] == [c.parameters for c in first.ranking()]
    print(f"the warm and cold runs rank the candidates alike: {same}")


if __name__ == "__main__":
    main()
