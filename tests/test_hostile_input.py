"""Hostile input (issue 26, sections 2 and 3): what cannot fit is refused before it is
allocated, names are bounded, input files are regular UTF-8 files, and every message is a
key-path problem, never a bare Python exception. Each case is the reliability review's
command, reproduced first.

The seeded fuzz at the end mutates the example scenario, sweep and design files with the
review's hostile values (huge integers, long or control-character strings, binary and
Latin-1 bytes, truncation): 600 mutations in the slow set (``make test-slow``), a sample of
60 in the default run.
"""

import os
import random
import re
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from roadvib import profiles, runner
from roadvib.cli import main
from roadvib.design import spec as design_spec
from roadvib.scenario.loader import _comment

from .test_cli import small

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: A message from the CLI's catch-all: ``roadvib: SomeError: ...`` (a bare exception).
BARE = re.compile(r"roadvib: [A-Z][A-Za-z]*(Error|Exception|Warning):")


def _check(path, capsys, *extra):
    code = main(["check", str(path), *extra])
    out = capsys.readouterr()
    return code, out.err


# -- section 2: refuse what cannot fit -----------------------------------------------------


def test_a_run_that_cannot_fit_is_refused_by_check_and_run(tmp_path, capsys, monkeypatch):
    # review: a 1 km road with 200 receivers at 250 Hz: check printed a 1.26 TB table and
    # exited 0; run started allocating and was killed at 6 GB
    path = small(tmp_path)
    code, err = _check(path, capsys, "--max-memory", "0.01")
    assert code == 2
    assert "analysis: the run needs" in err and "more than the 0.01 GB it may use" in err
    real = runner.run_scenario
    ran = []
    monkeypatch.setattr(runner, "run_scenario", lambda *a, **k: ran.append(1))
    assert main(["run", str(path), "-o", str(tmp_path / "out"), "--max-memory", "0.01"]) == 2
    assert not ran and not (tmp_path / "out").exists()
    assert main(["check", str(path)]) == 0  # the limit held for that call only
    # the library refuses too, before allocating anything
    from roadvib import machine, scenario

    machine.set_memory_limit(1e7)
    try:
        with pytest.raises(MemoryError, match="analysis: the run needs"):
            real(scenario.load(path))
    finally:
        machine.set_memory_limit(None)


def test_a_huge_site_is_refused_in_seconds(tmp_path, capsys):
    data = tomllib.loads(small(tmp_path).read_text())
    data["road"]["length"] = 1000.0
    data["analysis"] = {"sampling_rate": 600.0, "frequency_max": 250.0}
    data["receivers"] = [{"name": f"r{k}", "x": 5.0 * k, "y": 4.0 + k % 5} for k in range(200)]
    path = tmp_path / "huge.toml"
    path.write_text(tomli_w.dumps(data))
    start = time.perf_counter()
    code, err = _check(path, capsys)
    assert code == 2, err
    assert "analysis: the run needs" in err and "GB" in err
    assert time.perf_counter() - start < 60  # counted, never allocated


def test_planned_memory_follows_its_formula(tmp_path):
    # the estimate's formula, not the seconds (the constants are measured: runner's docs)
    from roadvib import scenario

    sc = scenario.load(small(tmp_path))
    from roadvib.ground.site_table import BLOCK_BYTES

    (g, cases), *rest = runner.site_plan(sc)
    assert not rest and len(cases) == 1  # one case: no kernel laid out
    peak, text = runner.planned_memory(sc)
    # the interpreter, the site's spline, the force spectra and a block of each kind
    forces = 16 * g.frequencies.size * g.path_x.size * g.wheel_lines.size
    blocks = min(BLOCK_BYTES, g.kernel_bytes) + min(BLOCK_BYTES, g.table_bytes)
    expected = runner.SITE_BASE_MEMORY + g.site_bytes + forces + blocks
    assert peak == pytest.approx(expected, rel=1e-12)
    assert g.site_bytes < g.table_bytes  # the spline, not the whole table
    assert "1 site(s)" in text


def test_a_sweep_is_counted_before_its_cases_are_made(tmp_path, capsys):
    # review: range.num = 1e9 made check run out of memory; two ranges of 2000 never finished
    base = tomllib.loads(small(tmp_path).read_text())
    for params, expected in (
        (
            [{"path": "vehicles[0].speed", "range": {"start": 5, "stop": 10, "num": 10**9}}],
            "must be <= 100000",
        ),
        (
            [
                {"path": "vehicles[0].speed", "range": {"start": 5, "stop": 10, "num": 2000}},
                {
                    "path": "road.features[0].height",
                    "range": {"start": 0.05, "stop": 0.1, "num": 2000},
                },
            ],
            "design: 4000000 cases (2000 x 2000 levels); at most 10000 (--max-cases)",
        ),
    ):
        sweep = {"schema_version": 1, "base": base, "parameters": params}
        path = tmp_path / "sweep.toml"
        path.write_text(tomli_w.dumps(sweep))
        start = time.perf_counter()
        code, err = _check(path, capsys)
        assert code == 2 and expected in err, err
        assert time.perf_counter() - start < 30
    # --max-cases moves the bound both ways (counted the same way: 3 x 3 levels)
    sweep["parameters"] = [
        {"path": "vehicles[0].speed", "values": [6.0, 7.0, 8.0]},
        {"path": "road.features[0].height", "values": [0.05, 0.06, 0.07]},
    ]
    path.write_text(tomli_w.dumps(sweep))
    code, err = _check(path, capsys, "--max-cases", "8")
    assert code == 2 and "design: 9 cases (3 x 3 levels); at most 8" in err, err
    code, err = _check(path, capsys, "--max-cases", "9")
    assert code == 0, err


def test_samples_are_counted_too(tmp_path, capsys):
    base = tomllib.loads(small(tmp_path).read_text())
    sweep = {
        "schema_version": 1,
        "base": base,
        "design": {"samples": 10**8, "seed": 1},
        "parameters": [
            {"path": "vehicles[0].speed", "distribution": {"type": "uniform", "low": 5, "high": 10}}
        ],
    }
    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps(sweep))
    code, err = _check(path, capsys)
    assert code == 2 and "100000000 cases" in err, err


# -- names -------------------------------------------------------------------------------


def test_names_are_bounded_and_free_of_control_characters(tmp_path, capsys):
    # review: a 20 000-character receiver name took 1.69 GB and a 5.6 MB report; a newline
    # in a vehicle name broke scenario-0.resolved.toml
    data = tomllib.loads(small(tmp_path).read_text())
    data["receivers"][0]["name"] = "x" * 20_000
    data["vehicles"][0]["name"] = "bus\nschema_version = 9"
    path = tmp_path / "names.toml"
    path.write_text(tomli_w.dumps(data))
    code, err = _check(path, capsys)
    assert code == 2
    assert "receivers[0].name: must be at most 200 characters, got 20000" in err
    assert "vehicles[0].name: must not contain control characters (\\n)" in err
    assert len(err) < 5000  # the refused value is not repeated whole


def test_comments_cannot_end_early():
    assert _comment("# bus\nschema_version = 9") == "# bus\\nschema_version = 9"
    assert tomllib.loads(_comment("# a\rb = 1\x00") + "\nkey = 1") == {"key": 1}


# -- section 3: input files ----------------------------------------------------------------


def test_a_profile_must_be_a_regular_file(tmp_path):
    # review: /dev/zero filled the memory, a FIFO hung `check`
    with pytest.raises(ValueError, match="not a regular file"):
        profiles.from_csv("/dev/zero")
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="not a regular file"):
        profiles.from_csv(fifo)  # returns at once: a FIFO is never opened
    with pytest.raises(ValueError, match="not a regular file"):
        profiles.from_csv(tmp_path)


def test_binary_and_latin1_profiles_name_the_file_and_line(tmp_path):
    binary = tmp_path / "b.csv"
    binary.write_bytes(b"0,0\n0.1,0\n" + bytes(range(128, 256)))
    with pytest.raises(ValueError, match=r"b\.csv, line 3: (not UTF-8|binary)"):
        profiles.from_csv(binary)
    latin = tmp_path / "l.csv"
    latin.write_bytes("x,z\n0,0\n0.1,0.001 # mesuré\n".encode("latin-1"))
    with pytest.raises(ValueError, match=r"l\.csv, line 3: not UTF-8 text \(byte 0xe9\)"):
        profiles.from_csv(latin)


def test_a_long_profile_is_parsed_by_numpy(tmp_path):
    # review: a 10 M-row CSV took 3.98 GB and 44 s; here 400 k rows, against the same
    # numbers written: the parse is numpy's (no Python list per line)
    x = np.arange(400_000) * 0.01
    z = 1e-3 * np.sin(x)
    path = tmp_path / "long.csv"
    np.savetxt(path, np.column_stack([x, z]), delimiter=",", header="x_m,z_m", fmt="%.6f")
    start = time.perf_counter()
    road = profiles.from_csv(path)
    assert time.perf_counter() - start < 20
    np.testing.assert_allclose(road.z, np.round(z, 6), atol=1e-12)


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            lambda d: d["road"]["features"][0].update(height=10**400),
            "road.features[0].height: must be a finite number m, got an integer of 401 digits",
        ),
        (lambda d: d["vehicles"][0].update(speed=-(10**30)), "vehicles[0].speed"),
    ],
)
def test_huge_numbers_are_key_path_problems(tmp_path, capsys, edit, expected):
    # review: `10**400` in a number field gave OverflowError: int too large to convert
    data = tomllib.loads(small(tmp_path).read_text())
    edit(data)
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(data))
    code, err = _check(path, capsys)
    assert code == 2 and expected in err, err
    assert not BARE.search(err)


def test_a_negative_sweep_seed_is_a_key_path_problem(tmp_path, capsys):
    # review: ValueError: expected non-negative integer
    base = tomllib.loads(small(tmp_path).read_text())
    sweep = {
        "schema_version": 1,
        "base": base,
        "design": {"samples": 3, "seed": -5},
        "parameters": [
            {"path": "vehicles[0].speed", "distribution": {"type": "uniform", "low": 5, "high": 10}}
        ],
    }
    path = tmp_path / "sweep.toml"
    path.write_text(tomli_w.dumps(sweep))
    code, err = _check(path, capsys)
    assert code == 2 and "design.seed" in err, err
    assert not BARE.search(err)


@pytest.mark.parametrize("kind", ["scenario", "design"])
def test_binary_files_name_the_file_and_line(tmp_path, capsys, kind):
    # review: a binary design file gave UnicodeDecodeError
    path = tmp_path / f"{kind}.toml"
    path.write_bytes(b"title = 'x'\n\xff\xfe\x00\x01")
    if kind == "scenario":
        code, err = _check(path, capsys)
        assert code == 2 and "line 2 is not UTF-8 text (byte 0xff)" in err, err
    else:
        with pytest.raises(design_spec.DesignError, match="line 2 is not UTF-8 text"):
            design_spec.load(path)


# -- the fuzz ------------------------------------------------------------------------------

FUZZ_SEED = 2612


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
        for i, v in enumerate(node):
            yield from _leaves(v, (*path, i))
    else:
        yield path


def _set(data, path, value):
    for key in path[:-1]:
        data = data[key]
    data[path[-1]] = value


HOSTILE_VALUES = [
    10**400,
    -(10**400),
    2**64,
    -1,
    "x" * 5000,
    "a\nb = 1",
    "\x00",
    "é" * 10,
    [10**400],
    {"nested": 10**400},
]


def _mutations(rng: random.Random, n: int):
    """``n`` seeded (file, bytes, description) mutations of the example files."""
    files = sorted(EXAMPLES.glob("*.toml"))
    files = [f for f in files if "fem3d" not in f.name]  # its FE plan costs ~1 s a check
    out = []
    while len(out) < n:
        f = rng.choice(files)
        text = f.read_text()
        roll = rng.random()
        if roll < 0.15:
            cut = rng.randrange(len(text))
            kind = rng.choice(["truncated", "binary", "latin-1"])
            if kind == "truncated":
                data = text[:cut].encode()
            elif kind == "binary":
                data = text[:cut].encode() + bytes(rng.randrange(256) for _ in range(64))
            else:
                data = (text[:cut] + "# é").encode("latin-1", errors="replace")
            out.append((f, data, f"{kind} at {cut}"))
            continue
        doc = tomllib.loads(text)
        leaves = list(_leaves(doc))
        path = rng.choice(leaves)
        value = rng.choice(HOSTILE_VALUES)
        _set(doc, path, value)
        out.append((f, tomli_w.dumps(doc).encode(), f"{'.'.join(map(str, path))} = {value!r:.30}"))
    return out


def _fuzz(tmp_path, capsys, n):
    failures = []
    for k, (source, data, what) in enumerate(_mutations(random.Random(FUZZ_SEED), n)):
        path = tmp_path / f"{k}-{source.name}"
        path.write_bytes(data)
        # the design file: read and validated as `roadvib design` would, without the search
        if source.name == "hump_design.toml":
            try:
                design_spec.load(path)
                code, err = 0, ""
            except design_spec.DesignError as exc:
                code, err = 2, str(exc)
            except Exception as exc:
                code, err = 1, f"roadvib: {type(exc).__name__}: {exc}"
        else:
            code = main(["check", str(path)])
            err = capsys.readouterr().err
        if code not in (0, 2) or "Traceback" in err or BARE.search(err):
            failures.append(f"{source.name}: {what}: exit {code}: {err.strip()[:200]}")
        path.unlink()
    assert not failures, "\n".join(failures)


def test_fuzz_sample(tmp_path, capsys):
    _fuzz(tmp_path, capsys, 60)


@pytest.mark.slow
def test_fuzz_full(tmp_path, capsys):
    _fuzz(tmp_path, capsys, 600)
