"""Seeded fuzz of ``roadvib check``: every leaf of every example scenario, mutated one at a time.

For each plain example scenario (``examples/*.toml`` with a top-level ``schema_version`` and
``receivers``; the sweep studies, which hold ``[design]``, ``[[parameters]]`` and a ``base``,
are skipped), every leaf -- a scalar or a list of scalars, named by its key path such as
``ground.layers[1].density`` or ``vehicles[0].speed`` -- is replaced by a bad value (negative,
zero, NaN, +inf, 1e30, a value of the wrong type, an empty table) or removed, the document is
written back with tomli_w and ``main(["check", file])`` is called. The contract checked:

* the exit code is 0 (valid) or 2 (invalid scenario), never 1 (runtime failure), and no
  exception escapes ``main``;
* nothing prints a traceback;
* a NaN or an infinity is never accepted (exit 0 is wrong for those: no field takes them);
* on exit 2, stderr names the mutated key (see :func:`names_key` for what counts);
* on exit 0, stdout is the resolved scenario and parses as TOML;
* on exit 0, the run would start: for a seeded sample of the accepted mutations (the ones
  that change a value first, up to ``RUN_GATE_CASES`` per example) :func:`run_start_problem`
  goes through what ``roadvib run`` meets before and around propagation, from the runner's
  side and without the preflight's code: what check accepts, run accepts.

One test per example collects every failing case and reports them all in one assertion message,
one line each (key path, mutation, exit code, first line of the error): a broken validator
usually breaks many leaves at once, and one grouped list says more than hundreds of separate
test ids (and a test id per case, about 1200 of them, would each pay fixture set-up).

The full set runs by default but for the examples in :data:`SLOW_EXAMPLES` (marked
slow: ``make test-slow``): about 1200 cases, ~10-50 ms each (a check computes the vehicle
passes; the preflight remembers a pass it has seen, so a mutation elsewhere does not pay for
it again; a 3-D example pays its FE plan, ~0.3 s, per accepted case), plus the run-start walk
of the sample: ~60 s for the module on 2 shared cores (38 s there before the preflight). The
seeded generator picks which element of a list leaf gets the element-wise
mutations and, should an example grow past ``MAX_CASES`` cases, the subset that is run, so a
run is reproducible. A case that runs longer
than ``CASE_LIMIT_S`` is stopped and reported as a hang; a hang inside C code, which a signal
cannot interrupt, is caught by a watchdog that names the case and ends the process.
"""

from __future__ import annotations

import copy
import faulthandler
import math
import os
import re
import signal
import sys
import threading
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from roadvib.cli import main

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SEED = 20240607
MAX_CASES = 500  # per example; the largest has 370 today, so every case runs
CASE_LIMIT_S = 10.0  # a case takes ~10 ms; the first pays the lazy imports (~3 s)
WATCHDOG_S = 60.0  # a case stuck in C code past this ends the process, naming the case
REMOVE = object()  # mutation marker: delete the key
RUN_GATE_CASES = 25  # accepted mutations per example also walked through the run's start


# -- the examples ---------------------------------------------------------------------------
def _is_plain_scenario(doc: dict) -> bool:
    # sweep studies have a design and parameters, and their scenario under ``base``;
    # sweep_bus_class_c_base.toml is a plain scenario despite its name (a sweep's base file,
    # also runnable on its own), so it is fuzzed too
    sweep_keys = {"design", "parameters", "base"}
    return "schema_version" in doc and "receivers" in doc and not sweep_keys & doc.keys()


def _examples() -> list[Path]:
    found = []
    for path in sorted(EXAMPLES.glob("*.toml")):
        if _is_plain_scenario(tomllib.loads(path.read_text())):
            found.append(path)
    return found


def _absolutise(doc: dict, folder: Path) -> dict:
    """Relative file references (a CSV road profile, a measured mobility's table) made
    absolute, as the fuzzed copy is written elsewhere."""
    base = doc.get("road", {}).get("base", {})
    if isinstance(base, dict) and isinstance(base.get("path"), str):
        if not Path(base["path"]).is_absolute():
            base["path"] = str(folder / base["path"])
    mobility = doc.get("ground", {}).get("mobility", {})  # a measured mobility's CSV
    if isinstance(mobility, dict) and isinstance(mobility.get("file"), str):
        if not Path(mobility["file"]).is_absolute():
            mobility["file"] = str(folder / mobility["file"])
    return doc


# -- leaves and mutations -------------------------------------------------------------------
def leaves(node, path: str = ""):
    """(key path, value) of every scalar or list of scalars; arrays of tables are walked."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from leaves(value, f"{path}.{key}" if path else key)
    elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
        for i, value in enumerate(node):
            yield from leaves(value, f"{path}[{i}]")
    else:
        yield path, node


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _scalar_mutations(value) -> list[tuple[str, object]]:
    if _is_number(value):
        zero = 0 if isinstance(value, int) else 0.0
        return [
            ("negative", -value if value else -1),
            ("zero", zero),
            ("nan", math.nan),
            ("inf", math.inf),
            ("huge", 1e30),
            ("string", "abc"),
        ]
    if isinstance(value, str):
        return [("float", 3.5)]
    return []  # booleans: none in the examples today


def mutations(value, rng: np.random.Generator) -> list[tuple[str, str, object]]:
    """(suffix of the key path, mutation name, new value) for one leaf.

    A list of scalars gets the scalar mutations on one element (picked by ``rng``), under the
    element's path suffix ``[i]``, plus the empty list and a scalar in place of the list.
    """
    out = [("", name, new) for name, new in _scalar_mutations(value)]
    if isinstance(value, list):
        if value:
            i = int(rng.integers(len(value)))
            for name, new in _scalar_mutations(value[i]):
                out.append((f"[{i}]", name, [*value[:i], new, *value[i + 1 :]]))
        out.append(("", "empty_list", []))
        out.append(("", "scalar", "abc" if all(isinstance(v, str) for v in value) else 1.0))
    out.append(("", "table", {}))
    out.append(("", "remove", REMOVE))
    return out


_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _keys(path: str) -> list:
    return [int(i) if i else name for name, i in _TOKEN.findall(path)]


def mutated(doc: dict, path: str, new) -> dict:
    out = copy.deepcopy(doc)
    *parents, last = _keys(path)
    node = out
    for key in parents:
        node = node[key]
    if new is REMOVE:
        del node[last]
    else:
        node[last] = new
    return out


def _parent(path: str) -> str:
    cut = max(path.rfind("."), path.rfind("["))
    return path[:cut] if cut > 0 else ""


def _within(problem_path: str, path: str) -> bool:
    """``problem_path`` is ``path`` or inside it (an element ``[i]`` or a sub-key)."""
    return problem_path == path or problem_path.startswith((path + ".", path + "["))


def names_key(stderr: str, path: str, removed: bool) -> bool:
    """Does some problem line (``  - <key path>: <message>``) on stderr name ``path``?

    It does when the line's key path is ``path`` or inside it (``vehicles[0].speed[1]`` for
    ``vehicles[0].speed``), or when the line's key path is a table above ``path`` and the
    message names the key (``road.features[0]: height must be in (0, 0.5] m`` for
    ``road.features[0].height``: the library constructors report against the table they build).

    For a removed key, a line about the table that held it also counts
    (``road.base: give exactly one of road_class (A-H) and gd_n0`` when ``road_class`` is
    removed; ``road.base.seed: unknown key`` when ``type`` is removed and the default type
    takes no seed): a missing requirement is a property of the table, and a removed key
    cannot be pointed at. A removed top-level key has no table to stand for it: its own path
    must appear.
    """
    leaf = _keys(path)[-1]
    parent = _parent(path)
    for line in stderr.splitlines():
        m = re.match(r"\s+- (\S+?): (.*)$", line)
        if not m:
            continue
        where, message = m.groups()
        if _within(where, path):
            return True
        if _within(path, where) and re.search(rf"\b{re.escape(str(leaf))}\b", message):
            return True
        # a key that another refers to: the problem of the other names it by its path
        # (``traffic.flows[0].speed: must be one of vehicles[0].speed (...)``)
        if path in message:
            return True
        if removed and parent and _within(where, parent):
            return True
    return False


# -- one case -------------------------------------------------------------------------------
class _CaseTimeout(BaseException):
    """Raised by SIGALRM in a case running too long; a BaseException so that ``main``'s
    ``except Exception`` does not turn it into exit code 1."""


def _on_alarm(signum, frame):
    raise _CaseTimeout


def _run_check(file: Path, capsys, label: str) -> tuple[object, str, str]:
    """``main(["check", file])`` under a time limit: (exit code or failure text, out, err)."""
    use_alarm = (
        hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    )

    def stuck():  # C code that ignores SIGALRM: say which case, then stop the process
        sys.__stderr__.write(f"\ntest_fuzz_check: {label} still running after {WATCHDOG_S} s\n")
        faulthandler.dump_traceback(file=sys.__stderr__)
        os._exit(3)

    watchdog = threading.Timer(WATCHDOG_S, stuck)
    watchdog.daemon = True
    watchdog.start()
    previous = signal.signal(signal.SIGALRM, _on_alarm) if use_alarm else None
    try:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, CASE_LIMIT_S)
        rc = main(["check", str(file)])
    except _CaseTimeout:
        rc = f"hang: still running after {CASE_LIMIT_S} s, stopped"
    except BaseException as exc:
        rc = f"exception escaped main: {type(exc).__name__}: {exc}"
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        watchdog.cancel()
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


def _first_error_line(err: str) -> str:
    lines = [ln.strip() for ln in err.splitlines() if ln.strip()]
    if not lines:
        return "(no message)"
    problems = [ln for ln in lines if ln.startswith("- ")]  # the first problem says more
    return (problems or lines)[0][:200]


def judge(path: str, mutation: str, removed: bool, rc, out: str, err: str) -> str | None:
    """Why this case breaks the contract, or None."""
    if not isinstance(rc, int):
        return rc
    if rc not in (0, 2):
        return f"exit {rc}"
    if "Traceback" in out + err:
        return f"exit {rc} with a traceback"
    if rc == 0:
        if mutation in ("nan", "inf"):
            return f"exit 0: {mutation} accepted"
        try:
            tomllib.loads(out)
        except tomllib.TOMLDecodeError as exc:
            return f"exit 0 but the resolved scenario is not TOML ({exc})"
        return None
    if not names_key(err, path, removed):
        return "exit 2 without naming the key"
    return None


# -- what check accepts, the run starts -------------------------------------------------------
def _synthetic_motion(time: np.ndarray):
    """A 10 Hz-ish tone burst on the run's time grid (one receiver) [m], [m/s], [m/s²]."""
    from roadvib.motion import GroundMotion

    t = time - time[0]
    v = 1e-4 * np.sin(np.pi * t / t[-1]) ** 2 * np.sin(2 * np.pi * 7.0 * t)
    u, a = np.cumsum(v) * (t[1] - t[0]), np.gradient(v, t)
    return GroundMotion(time, [[0.0, 1.0]], u[None], v[None], a[None])


def run_start_problem(file: Path) -> str | None:
    """Why ``roadvib run FILE`` would stop before its first result, short of propagating;
    None when it would start.

    From the runner's side, independent of the preflight's code: the run's own load
    (``cli._load``), then for every road x vehicle run what ``runner.run_scenario`` meets
    before and around ``propagator.response``: the pass and its crop
    (``runner.pass_loads``); for the superposition models the Green's-function inputs it
    asks (``check_green_inputs`` at the nearest and farthest distance between each receiver
    or distance-line point and the propagated path on each wheel line, at frequency_max; the
    library refuses distances under 1 mm); the Nyquist frequency of the propagated loads;
    the reception metrics and every assessment on a record of the propagated length.
    """
    from roadvib import cli, runner
    from roadvib.fem import FEM3D
    from roadvib.reception.assessment import assess, receiver_metrics

    try:
        sc = cli._load(file)
        analysis = sc.data["analysis"]
        f_max = analysis["frequency_max"]
        line = np.asarray(analysis["distance_line"], dtype=float)
        x0 = float(sc.receivers[0, 0])
        px = np.concatenate([sc.receivers[:, 0], np.full(line.size, x0)])
        py = np.concatenate([sc.receivers[:, 1], line])
        for road in sc.roads.values():
            for run in sc.runs:
                _, propagated = runner.pass_loads(sc, road, run)
                # ground.site's tolerance: the loads' rate carries their time grid's round-off
                if f_max > 0.5 * propagated.sampling_rate * (1 + 1e-9):
                    return f"frequency_max {f_max} Hz above the loads' Nyquist frequency"
                if not isinstance(sc.propagator, FEM3D):
                    x_lo, x_hi = float(propagated.position.min()), float(propagated.position.max())
                    for y in run.wheel_lines:
                        lateral = np.abs(py - y)
                        near = np.hypot(lateral, np.maximum(np.maximum(x_lo - px, px - x_hi), 0))
                        far = np.hypot(lateral, np.maximum(px - x_lo, x_hi - px))
                        if near.min() < 1e-3:
                            return f"a point {near.min():.2g} m from the wheel line at y = {y:g} m"
                        sc.propagator.check_green_inputs(np.concatenate([near, far]), f_max)
                values = receiver_metrics(_synthetic_motion(propagated.time), f_max)
                assess(values, 0, sc.data["assessment"])
    except Exception as exc:  # any failure is the finding
        return f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
    return None


def _run_gate_sample(accepted: list, rng: np.random.Generator) -> list:
    """Up to RUN_GATE_CASES accepted cases, those whose mutation changed a value first."""
    first = [c for c in accepted if c[1] in ("zero", "negative", "remove", "empty_list")]
    rest = [c for c in accepted if c not in first]
    out = []
    for group in (first, rest):
        room = RUN_GATE_CASES - len(out)
        if room <= 0:
            break
        picks = rng.permutation(len(group))[:room]
        out += [group[k] for k in sorted(picks)]
    return out


# -- the tests ------------------------------------------------------------------------------
SCENARIOS = _examples()


def test_examples_found_and_sweeps_skipped():
    names = {p.name for p in SCENARIOS}
    assert {"paper_case_study.toml", "site_assessment.toml"} <= names
    assert not any(n.startswith("sweep_") and n != "sweep_bus_class_c_base.toml" for n in names)


def test_leaves_and_mutations():
    doc = {
        "a": 1.0,
        "t": {"s": "x", "xs": [1.0, 2.0]},
        "arr": [{"b": 2}, {"c": ["p", "q"]}],
    }
    paths = dict(leaves(doc))
    assert paths == {
        "a": 1.0,
        "t.s": "x",
        "t.xs": [1.0, 2.0],
        "arr[0].b": 2,
        "arr[1].c": ["p", "q"],
    }
    assert mutated(doc, "arr[1].c", REMOVE)["arr"][1] == {}
    assert mutated(doc, "arr[0].b", -2)["arr"][0]["b"] == -2
    assert doc["arr"][0]["b"] == 2  # the original is untouched
    names = [name for _, name, _ in mutations(2, np.random.default_rng(SEED))]
    assert names == ["negative", "zero", "nan", "inf", "huge", "string", "table", "remove"]
    listed = mutations([1.0, 2.0], np.random.default_rng(SEED))
    assert sum(1 for suffix, _, _ in listed if suffix) == 6
    assert {"empty_list", "scalar"} <= {name for _, name, _ in listed}


def test_names_key_matches_only_the_key_or_its_table():
    path = "ground.layers[1].density"
    assert names_key(f"  - {path}: must be > 0 kg/m3, got -1", path, removed=False)
    assert names_key("  - ground.layers[1]: density must be > 0", path, removed=False)
    assert not names_key("  - ground.layers[1]: Maximum allowed size exceeded", path, False)
    assert not names_key("  - ground.layers[10].density: must be > 0", path, removed=False)
    assert not names_key(f"roadvib: {path} is wrong", path, removed=False)  # not a problem line
    assert names_key("  - ground.layers[1]: give either", path, removed=True)
    assert not names_key("  - ground.halfspace: give either", path, removed=True)
    assert names_key("  - vehicles[0].speed[2]: must be > 0 m/s", "vehicles[0].speed", False)
    assert not names_key("  - road: missing (required)", "title", removed=True)


#: Examples whose fuzz runs with the slow tests (``make test-slow``): each of their
#: ~200-370 mutations computes several vehicle passes (a rolling full car's among them) or
#: a 3-D plan, 30-130 s an example on 2 cores. The keys of the first two are mutated in the
#: other examples too; the speed cushion's and the full car's keys are checked by
#: tests/test_road.py and tests/test_scenario_vehicles.py in the default run.
SLOW_EXAMPLES = {"consultant_hump.toml", "paper_case_study_fem3d.toml", "speed_cushion.toml"}


@pytest.mark.parametrize(
    "example",
    [pytest.param(p, marks=pytest.mark.slow) if p.name in SLOW_EXAMPLES else p for p in SCENARIOS],
    ids=lambda p: p.name,
)
def test_check_survives_every_mutation(example: Path, tmp_path, capsys):
    doc = _absolutise(tomllib.loads(example.read_text()), example.parent)
    file = tmp_path / example.name

    file.write_text(tomli_w.dumps(doc))
    rc, _, err = _run_check(file, capsys, f"{example.name} unmutated")
    assert rc == 0, f"{example.name} unmutated: exit {rc}: {_first_error_line(err)}"

    rng = np.random.default_rng(SEED)
    cases = [(p, *m) for p, value in leaves(doc) for m in mutations(value, rng)]
    assert len(cases) > 50, f"only {len(cases)} cases: the leaf walk found too little"
    if len(cases) > MAX_CASES:  # keep the default run short: a seeded subset
        keep = np.sort(rng.choice(len(cases), size=MAX_CASES, replace=False))
        cases = [cases[k] for k in keep]
    n_cases, failures, accepted = len(cases), [], []
    for path, suffix, name, new in cases:
        text = tomli_w.dumps(mutated(doc, path, new))
        file.write_text(text)
        label = f"{example.name} {path}{suffix} {name}"
        rc, out, err = _run_check(file, capsys, label)
        # the key path judged is the leaf's: an element's problem line names it too
        why = judge(path, name, new is REMOVE, rc, out, err)
        if why:
            failures.append(f"{path}{suffix} = {name}: {why}: {_first_error_line(err)}")
        elif rc == 0:
            accepted.append((f"{path}{suffix}", name, text))
    for where, name, text in _run_gate_sample(accepted, rng):
        file.write_text(text)
        why = run_start_problem(file)
        capsys.readouterr()
        if why:
            failures.append(f"{where} = {name}: check accepts it but the run would stop: {why}")
    assert not failures, (
        f"{example.name}: {len(failures)} of {n_cases} mutations break `roadvib check`:\n"
        + "\n".join(failures)
    )
