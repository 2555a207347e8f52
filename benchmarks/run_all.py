"""Run every benchmark of this folder in turn (``make bench``); each prints its figures.

``--quick`` gives the long ones a small size where the script takes one (listed in
``QUICK``; benchmarks/README.md says what each measures at full size). A benchmark that
needs what a fresh clone lacks (PyGRT, installed apart) is reported as skipped, not failed.
Exit 1 when any benchmark failed.

Run: ``.venv/bin/python benchmarks/run_all.py [--quick] [NAME ...]``
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: Small sizes for ``--quick`` (the scripts' own options).
QUICK = {
    "bench_fem3d": ["--fmax", "4", "--steps", "5"],
    "bench_hexcore_kernel": ["--fmax", "6", "--steps", "3"],
    "bench_sweep": ["--cases", "20"],
    "bench_plan": ["paper_case_study"],
    "bench_examples": ["--quick"],
    "bench_pygrt": ["--every", "64"],
    "bench_calibration": ["--only", "dispersion"],
    "bench_fem3d_step": ["--fmax", "4", "--steps", "5", "--repeat", "1"],
    "bench_uncertainty": ["--samples", "8"],
}
#: Modules a benchmark needs that the project does not install.
NEEDS = {"bench_pygrt": "pygrt"}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="benchmarks (default: every bench_*.py)")
    parser.add_argument("--quick", action="store_true", help="small sizes (QUICK)")
    args = parser.parse_args(argv)
    names = args.names or sorted(p.stem for p in HERE.glob("bench_*.py"))
    failed, summary = [], []
    for name in names:
        need = NEEDS.get(name)
        if need and importlib.util.find_spec(need) is None:
            summary.append(f"{name}: skipped ({need} is not installed; see its docstring)")
            continue
        extra = QUICK.get(name, []) if args.quick else []
        print(f"== {name} {' '.join(extra)}", flush=True)
        start = time.perf_counter()
        code = subprocess.call([sys.executable, str(HERE / f"{name}.py"), *extra])
        took = time.perf_counter() - start
        summary.append(f"{name}: {'ok' if code == 0 else f'FAILED (exit {code})'}, {took:.0f} s")
        if code != 0:
            failed.append(name)
    print("\n".join(["", "benchmarks:", *summary]))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
