"""Benchmark: every shipped example end to end, its peak memory and wall time.

Each example runs in a fresh process (``roadvib run`` or, for the hump designer,
``roadvib design``) under GNU time (``/usr/bin/time -v``): wall time, CPU time and the peak
resident memory. The sweeps run their base case (``sweep_bus_class_c_base.toml`` is one;
the inline base of ``sweep_hump_tornado.toml``); the 3-D FE case study is left out (its own
benchmark is ``bench_fem3d.py``: 30 min and more).

``--save DIR`` keeps each example's ``results.json`` in ``DIR/<name>.json``;
``--compare DIR`` checks the new results against those kept: every number of the two files
(PPVs, band levels, metrics, verdicts' values) to a relative tolerance (default 1e-6 of the
largest magnitude of its list), and prints the worst difference per example.

Targets (issue 29): every example ≤ 1.5 GB peak and ≤ 20 s on 2 cores, results unchanged.

Run: ``.venv/bin/python benchmarks/bench_examples.py [--save DIR | --compare DIR] [NAME ...]``
(about 3 min for all of them on the project's 2-core machine; ``--quick`` runs only the
paper's case study).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import tomli_w

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
EXAMPLES = ROOT / "examples"

#: name -> (command, example file, inline base table of a sweep or None, edits {key path:
#: value} or None)
CASES = {
    "paper_case_study": ("run", "paper_case_study.toml", None, None),
    "rough_road_spectral": ("run", "rough_road_spectral.toml", None, None),
    "speed_cushion": ("run", "speed_cushion.toml", None, None),
    "site_assessment": ("run", "site_assessment.toml", None, None),
    "site_assessment_spectral": (
        "run",
        "site_assessment.toml",
        None,
        {"analysis.roughness_method": "spectral"},
    ),
    "consultant_hump": ("run", "consultant_hump.toml", None, None),
    "hump_design": ("design", "hump_design.toml", None, None),
    "sweep_bus_class_c_base": ("run", "sweep_bus_class_c_base.toml", None, None),
    "sweep_hump_tornado_base": ("run", "sweep_hump_tornado.toml", "base", None),
    "sweep_table1_soils_base": ("run", "sweep_table1_soils.toml", "base", None),
}

GNU_TIME = "/usr/bin/time"


def roadvib_command() -> list[str]:
    """The ``roadvib`` command of this interpreter's environment."""
    script = Path(sys.executable).with_name("roadvib")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-m", "roadvib.cli"]


def scenario_path(name: str, folder: Path) -> Path:
    """The file to run for ``name``: the example itself, or a sweep's base written out."""
    _, example, base_key, edits = CASES[name]
    path = EXAMPLES / example
    if base_key is None and not edits:
        return path
    data = tomllib.loads(path.read_text())
    if base_key is not None:
        data = data[base_key]
    for key, value in (edits or {}).items():
        *parents, last = key.split(".")
        node = data
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    out = folder / f"{name}.toml"
    out.write_text(tomli_w.dumps(data))
    return out


def parse_gnu_time(text: str) -> dict:
    """Wall time [s], CPU time [s] and peak RSS [GB] from ``/usr/bin/time -v``'s output."""

    def grab(pattern):
        match = re.search(pattern, text)
        return match.group(1) if match else None

    wall = grab(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)")
    seconds = 0.0
    if wall:
        for part in wall.split(":"):
            seconds = seconds * 60.0 + float(part)
    user = float(grab(r"User time \(seconds\): ([\d.]+)") or "nan")
    system = float(grab(r"System time \(seconds\): ([\d.]+)") or "nan")
    rss_kb = float(grab(r"Maximum resident set size \(kbytes\): (\d+)") or "nan")
    return {"wall_s": seconds, "cpu_s": user + system, "peak_gb": rss_kb * 1024 / 1e9}


def run_example(name: str, folder: Path, src: Path) -> tuple[dict, Path]:
    """Run ``name`` once under GNU time, importing roadvib from ``src``; its figures and
    its output folder."""
    command = CASES[name][0]
    scenario = scenario_path(name, folder)
    out = folder / name
    env = dict(os.environ)
    env["PYTHONPATH"] = str(src) + os.pathsep + env.get("PYTHONPATH", "")
    args = [*roadvib_command(), command, str(scenario), "-o", str(out), "--force", "--quiet"]
    if Path(GNU_TIME).exists():
        args = [GNU_TIME, "-v", *args]
    start = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, env=env, cwd=ROOT)
    elapsed = time.perf_counter() - start
    figures = parse_gnu_time(proc.stderr)
    if not figures["wall_s"]:
        figures["wall_s"] = elapsed
    figures["rc"] = proc.returncode
    if proc.returncode not in (0, 1):  # 1: a verdict exceeded (the run itself worked)
        tail = "\n".join(proc.stderr.splitlines()[-15:])
        print(f"{name}: exit {proc.returncode}\n{tail}", file=sys.stderr)
    return figures, out


def results_file(out: Path) -> Path | None:
    """The run's ``results.json`` (a design keeps one per evaluated design: its summary)."""
    for candidate in (out / "results.json", out / "design.json", out / "summary.json"):
        if candidate.exists():
            return candidate
    found = sorted(out.rglob("results.json"))
    return found[0] if found else None


def numbers(node, path="") -> dict[str, list[float]]:
    """Every number in a JSON tree, grouped by its path with list indices removed."""
    groups: dict[str, list[float]] = {}

    def walk(value, key):
        if isinstance(value, bool) or value is None:
            return
        if isinstance(value, (int, float)):
            groups.setdefault(key, []).append(float(value))
        elif isinstance(value, dict):
            for k, v in value.items():
                if k in ("elapsed", "seconds", "wall_s", "cpu_s", "timestamp", "created", "timing"):
                    continue
                walk(v, f"{key}.{k}")
        elif isinstance(value, list):
            for v in value:
                walk(v, key + "[]")

    walk(node, path)
    return groups


def compare_results(old: dict, new: dict, rtol: float) -> tuple[float, str, int]:
    """The worst difference of ``new`` from ``old``: relative to the largest magnitude of
    the same key's numbers; its key and the count of keys past ``rtol``."""
    a, b = numbers(old), numbers(new)
    worst, where, bad = 0.0, "", 0
    for key in sorted(set(a) | set(b)):
        x, y = a.get(key), b.get(key)
        if x is None or y is None or len(x) != len(y):
            bad += 1
            worst, where = math.inf, f"{key} (missing or different length)"
            continue
        scale = max(max((abs(v) for v in x if math.isfinite(v)), default=0.0), 1e-300)
        diff = 0.0
        for u, v in zip(x, y, strict=True):
            if math.isnan(u) and math.isnan(v):
                continue
            if math.isinf(u) or math.isinf(v):
                diff = max(diff, 0.0 if u == v else math.inf)
                continue
            diff = max(diff, abs(u - v) / scale)
        if diff > rtol:
            bad += 1
        if diff > worst:
            worst, where = diff, key
    return worst, where, bad


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help=f"examples (default all: {', '.join(CASES)})")
    parser.add_argument("--save", type=Path, help="keep each results.json here")
    parser.add_argument("--compare", type=Path, help="compare with the results kept here")
    parser.add_argument("--rtol", type=float, default=1e-6)
    parser.add_argument("--quick", action="store_true", help="the paper's case study only")
    parser.add_argument("--keep", type=Path, help="write the runs' folders here")
    parser.add_argument(
        "--src", type=Path, default=ROOT / "src", help="import roadvib from here (a baseline)"
    )
    args = parser.parse_args(argv)
    names = args.names or (["paper_case_study"] if args.quick else list(CASES))
    unknown = [n for n in names if n not in CASES]
    if unknown:
        parser.error(f"unknown example(s) {unknown}; known: {list(CASES)}")
    failed = 0
    with tempfile.TemporaryDirectory(prefix="roadvib-bench-examples-") as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        print(f"{'example':26s} {'wall s':>7s} {'CPU s':>7s} {'peak GB':>8s}  results")
        for name in names:
            figures, out = run_example(name, folder, args.src)
            found = results_file(out)
            note = "" if figures["rc"] in (0, 1) else f"FAILED (exit {figures['rc']})"
            if found is None and not note:
                note = "no results file"
            if found is not None and args.save:
                args.save.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(found, args.save / f"{name}.json")
                note = note or "saved"
            if found is not None and args.compare:
                kept = args.compare / f"{name}.json"
                if kept.exists():
                    worst, where, bad = compare_results(
                        json.loads(kept.read_text()), json.loads(found.read_text()), args.rtol
                    )
                    verdict = "same" if bad == 0 else f"{bad} keys differ"
                    note = f"{verdict}, worst {worst:.1e} ({where})"
                    failed += bad > 0
                else:
                    note = "nothing kept to compare"
            failed += figures["rc"] not in (0, 1)
            print(
                f"{name:26s} {figures['wall_s']:7.1f} {figures['cpu_s']:7.1f} "
                f"{figures['peak_gb']:8.2f}  {note}",
                flush=True,
            )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
