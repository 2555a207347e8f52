"""Parameter studies: many scenarios made from one, run on Dask, gathered into one table.

A sweep file (TOML, ``schema_version = 1``) names a base scenario (an inline ``[base]`` table
or the path of a scenario file) and the parameters to vary, each addressed by the key path of
the scenario layer (``vehicles[0].speed``, ``ground.halfspace.youngs_modulus``,
``road.variants[0].features[0].height``). A parameter takes a list of ``values``, a ``range``
or a sampling ``distribution`` (uniform, normal, lognormal within bounds, integers for seeds
such as ``road.base.seed``); the ``[design]`` table crosses the levels full-factorially
(parameters sharing a ``group`` move together) or one at a time, and draws ``samples`` random
points by Monte Carlo or Latin hypercube (:class:`scipy.stats.qmc.LatinHypercube`) from an
explicit ``seed``.

Every generated case is validated by :func:`roadvib.scenario.from_dict` before anything runs,
then run by :func:`roadvib.runner.run_scenario` (the only code path), on a Dask cluster when
``dask.distributed`` is installed (a local one by default, an existing one by its scheduler
address) and serially otherwise. Each finished case is stored at once under
``DIR/cases/<case_id>.json``, where the case id hashes the resolved scenario and the roadvib
version, so a re-run skips finished cases and an interrupted sweep resumes. The results
gather into ``DIR/cases.csv`` (and ``cases.parquet`` with pyarrow) and ``DIR/report.html``.
The format is documented in ``docs/sweeps.md``.
"""

from __future__ import annotations

import copy
import csv
import hashlib
import itertools
import json
import logging
import math
import os
import re
import sys
import tempfile
import time
import tomllib
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from roadvib import __version__, runner, scenario
from roadvib.scenario import ScenarioError
from roadvib.schema import ArrayOf, Field, Section, Variant, validate

__all__ = [
    "CASE_SCHEMA",
    "SWEEP_SCHEMA",
    "SWEEP_SCHEMA_VERSION",
    "Case",
    "Parameter",
    "Sweep",
    "SweepError",
    "SweepSummary",
    "case_id",
    "case_rows",
    "from_dict",
    "load",
    "run",
    "run_sweep",
]

logger = logging.getLogger(__name__)

SWEEP_SCHEMA_VERSION = 1
#: Schema of the per-case records in ``DIR/cases/``.
CASE_SCHEMA = "roadvib-sweep-case/1"


class SweepError(ScenarioError):
    """Invalid sweep file or generated case: ``problems`` lists every error with its key path
    (``parameters[1].range.num``) or its case index and parameter values."""


# -- the schema -------------------------------------------------------------------------------
class _Scalars(Field):
    """A non-empty list of numbers, strings or booleans, all of one kind (ints stay ints)."""

    def check(self, value, path: str, errors: list[str]):
        if not isinstance(value, list) or not value:
            errors.append(f"{path}: must be a non-empty list, got {value!r}")
            return None
        kinds = set()
        for i, v in enumerate(value):
            if isinstance(v, bool):
                kinds.add("bool")
            elif isinstance(v, int | float):
                if not math.isfinite(v):
                    errors.append(f"{path}[{i}]: must be finite, got {v!r}")
                    return None
                kinds.add("number")
            elif isinstance(v, str):
                kinds.add("str")
            else:
                errors.append(f"{path}[{i}]: must be a number, string or boolean, got {v!r}")
                return None
        if len(kinds) > 1:
            errors.append(f"{path}: mixes {' and '.join(sorted(kinds))} values; use one kind")
            return None
        return list(value)


def _number(help="", default=None, **kw):
    return Field("float", "", default, help=help, **kw)


_BOUNDS = {
    "low": _number("lower bound (truncation), in the parameter's unit"),
    "high": _number("upper bound (truncation), in the parameter's unit"),
}

DISTRIBUTION = Variant(
    "type",
    {
        "uniform": Section(
            {
                "low": _number("lower bound", default=None),
                "high": _number("upper bound", default=None),
            }
        ),
        "normal": Section(
            {
                "mean": _number("mean"),
                "std": Field("float", "", None, minimum=0.0, exclusive_minimum=True),
                **_BOUNDS,
            }
        ),
        "lognormal": Section(
            {
                "median": Field("float", "", None, minimum=0.0, exclusive_minimum=True),
                "sigma": Field(
                    "float", "", None, minimum=0.0, exclusive_minimum=True, help="std of ln x"
                ),
                **_BOUNDS,
            }
        ),
        "integers": Section(
            {
                "low": Field("int", help="smallest value"),
                "high": Field("int", help="largest value (inclusive)"),
            }
        ),
    },
    default="uniform",  # only consulted when a parameter gives a distribution table
    help="a sampling distribution",
)

RANGE = Section(
    {
        "start": Field("float", help="first value"),
        "stop": Field("float", help="last value (inclusive)"),
        "num": Field("int", default=None, minimum=2, help="number of values"),
        "step": Field("float", default=None, minimum=0.0, exclusive_minimum=True),
        "scale": Field("str", default="linear", choices=("linear", "log")),
    }
)

PARAMETER = Section(
    {
        "path": Field("str", help="key path into the scenario, e.g. vehicles[0].speed"),
        "name": Field("str", default=None, help="label in figures (default: the path)"),
        "group": Field("str", default=None, help="parameters of one group move together"),
        "values": _Scalars("floats", default=None),
        "range": Section(RANGE.fields),
        "distribution": DISTRIBUTION,
    }
)

DESIGN = Section(
    {
        "type": Field("str", default="factorial", choices=("factorial", "one_at_a_time")),
        "samples": Field("int", default=None, minimum=1, help="random draws"),
        "sampling": Field("str", default="monte_carlo", choices=("monte_carlo", "latin_hypercube")),
        "seed": Field("int", default=None, help="seed of the random draws"),
    }
)

SWEEP_SCHEMA = Section(
    {
        "schema_version": Field("int", help="sweep format version (1)"),
        "title": Field("str", default=""),
        "design": DESIGN,
        "parameters": ArrayOf(PARAMETER, min_items=1),
    }
)


# -- key paths --------------------------------------------------------------------------------
_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def parse_path(path: str) -> list:
    """Split ``vehicles[0].speed`` into ``['vehicles', 0, 'speed']``.

    Raises
    ------
    ValueError
        If the path is malformed.
    """
    tokens: list = []
    for part in path.split("."):
        match = _TOKEN.match(part)
        if not match:
            raise ValueError(f"malformed key path {path!r} (expected e.g. vehicles[0].speed)")
        tokens.append(match.group(1))
        tokens += [int(i) for i in re.findall(r"\[(\d+)\]", match.group(2))]
    return tokens


def _format_path(tokens) -> str:
    out = ""
    for t in tokens:
        out += f"[{t}]" if isinstance(t, int) else (f".{t}" if out else t)
    return out


def _check_path(tokens: list, base: Mapping) -> str | None:
    """Why ``tokens`` does not address a scalar of the scenario schema in ``base``; or None."""
    from roadvib.schema import _suggest

    node, data = scenario.SCHEMA, base
    for depth, token in enumerate(tokens):
        here = _format_path(tokens[: depth + 1])
        if isinstance(node, ArrayOf):
            if not isinstance(token, int):
                return f"{_format_path(tokens[:depth])} is an array: index it, e.g. [0]"
            items = data if isinstance(data, list) else []
            if token >= len(items):
                return f"{here} does not exist in the base scenario (it has {len(items)})"
            node, data = node.item, items[token]
            continue
        if isinstance(token, int):
            return f"{_format_path(tokens[:depth])} is not an array"
        if isinstance(node, Variant):
            kind = (data or {}).get(node.key, node.default)
            if kind not in node.variants:
                return f"{_format_path(tokens[:depth])}.{node.key}: unknown {kind!r}"
            fields = {node.key: Field("str"), **node.variants[kind].fields}
        elif isinstance(node, Section):
            fields = node.fields
        else:
            return f"{_format_path(tokens[:depth])} is a value, not a table"
        if token not in fields:
            return f"{here}: unknown key{_suggest(token, fields)}"
        node = fields[token]
        data = data.get(token) if isinstance(data, Mapping) else None
    if not isinstance(node, Field):
        return f"{_format_path(tokens)} is a table: address one of its keys"
    return None


def _set_path(data: dict, tokens: list, value) -> None:
    here = data
    for depth, token in enumerate(tokens[:-1]):
        if isinstance(token, int):
            here = here[token]
        else:
            if here.get(token) is None:
                here[token] = [] if isinstance(tokens[depth + 1], int) else {}
            here = here[token]
    here[tokens[-1]] = value


def _get_path(data, tokens: list):
    for token in tokens:
        try:
            data = data[token]
        except (KeyError, IndexError, TypeError):
            return None
    return data


# -- the sweep --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Parameter:
    """One varied scenario entry.

    Attributes
    ----------
    path : str
        Key path into the scenario.
    name : str
        Label in figures.
    group : str
        Parameters of one group take their levels together (a zip); a lone parameter is
        its own group.
    levels : list or None
        The values of a listed or ranged parameter (None for a sampled one).
    distribution : dict or None
        The resolved ``distribution`` table of a sampled parameter.
    """

    path: str
    name: str
    group: str
    levels: list | None = None
    distribution: dict | None = None

    @property
    def tokens(self) -> list:
        return parse_path(self.path)

    @property
    def sampled(self) -> bool:
        return self.distribution is not None


@dataclass(frozen=True)
class Case:
    """One generated scenario of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep.
    values : dict of str -> object
        Parameter path -> value of this case (every parameter; base values where not varied).
    data : dict
        The resolved scenario (every default filled in).
    case_id : str
        Content address: hash of ``data`` and the roadvib version.
    grid_point : int
        Index of the combination of listed/ranged levels (0 where none).
    sample : int
        Index of the random draw (0 where none).
    varied : str
        One-at-a-time designs: the group varied in this case ('' for the baseline).
    """

    index: int
    values: dict
    data: dict
    case_id: str
    grid_point: int = 0
    sample: int = 0
    varied: str = ""


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: its design, parameters and every case, validated."""

    title: str
    source: Path | None
    base_source: Path | None
    base: dict
    design: dict
    parameters: list
    cases: list
    n_samples: int = 1
    base_values: dict = field(default_factory=dict)

    def resolved_toml(self) -> str:
        """The sweep with its base scenario resolved (every default filled in)."""
        import tomli_w

        doc = {
            "roadvib_version": __version__,
            "schema_version": SWEEP_SCHEMA_VERSION,
            "title": self.title,
            "design": {k: v for k, v in self.design.items() if v is not None},
            "parameters": [
                {
                    k: v
                    for k, v in {
                        "path": p.path,
                        "name": p.name,
                        "group": p.group,
                        "values": p.levels,
                        "distribution": p.distribution,
                    }.items()
                    if v is not None
                }
                for p in self.parameters
            ],
            "base": self.base,
        }
        return f"# resolved by roadvib {__version__}; {len(self.cases)} cases\n" + tomli_w.dumps(
            doc
        )


def case_id(data: Mapping, source: Path | None = None) -> str:
    """Content address of a resolved scenario: SHA-256 of its canonical JSON and the roadvib
    version (16 hex digits). A CSV road profile is addressed by its absolute path."""
    data = copy.deepcopy(dict(data))
    base = data.get("road", {}).get("base", {})
    if base.get("type") == "csv" and not Path(base["path"]).is_absolute():
        base["path"] = str(((source.parent if source else Path.cwd()) / base["path"]).resolve())
    text = json.dumps(
        {"roadvib_version": __version__, "scenario": data},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _levels_of(spec: dict, raw: Mapping, path: str, errors: list[str]):
    if spec.get("values") is not None:
        return spec["values"]
    r = spec["range"]
    raw_range = raw.get("range", {})
    has_num, has_step = r.get("num") is not None, r.get("step") is not None
    if has_num == has_step:
        errors.append(f"{path}.range: give exactly one of num and step")
        return None
    start, stop = r["start"], r["stop"]
    if r["scale"] == "log":
        if start <= 0 or stop <= 0:
            errors.append(f"{path}.range: a log range needs start and stop > 0, got {start:g}")
            return None
        if has_step:
            errors.append(f"{path}.range: a log range takes num, not step")
            return None
        return [float(v) for v in np.geomspace(start, stop, r["num"])]
    if has_num:
        return [float(v) for v in np.linspace(start, stop, r["num"])]
    step = r["step"]
    if stop < start:
        errors.append(f"{path}.range.stop: must be >= start ({start:g}), got {stop:g}")
        return None
    n = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1
    if n > 100_000:
        errors.append(f"{path}.range: {n} values; at most 100000")
        return None
    integer = all(isinstance(raw_range.get(k), int) for k in ("start", "step"))
    if integer:
        return [int(raw_range["start"]) + i * int(raw_range["step"]) for i in range(n)]
    return [float(start + i * step) for i in range(n)]


def _check_distribution(d: dict, path: str, oat: bool, errors: list[str]) -> None:
    low, high = d.get("low"), d.get("high")
    if d["type"] == "uniform" and (low is None or high is None):
        errors.append(f"{path}: a uniform distribution needs low and high")
        return
    if d["type"] == "normal" and (d.get("mean") is None or d.get("std") is None):
        errors.append(f"{path}: a normal distribution needs mean and std (> 0)")
        return
    if d["type"] == "lognormal" and (d.get("median") is None or d.get("sigma") is None):
        errors.append(f"{path}: a lognormal distribution needs median (> 0) and sigma (> 0)")
        return
    if low is not None and high is not None and not low < high:
        errors.append(f"{path}.high: must be > low ({low:g}), got {high:g}")
        return
    if d["type"] == "lognormal" and low is not None and low <= 0:
        errors.append(f"{path}.low: a lognormal value is > 0, got {low:g}")
    if oat and (low is None or high is None):
        errors.append(f"{path}: a one-at-a-time design needs low and high for each distribution")


def _parameters(resolved: dict, raw: dict, base: dict, errors: list[str]) -> list[Parameter]:
    params: list[Parameter] = []
    seen: dict[str, int] = {}
    oat = resolved["design"]["type"] == "one_at_a_time"
    for i, spec in enumerate(resolved["parameters"]):
        where = f"parameters[{i}]"
        raw_spec = raw["parameters"][i]
        given = [k for k in ("values", "range", "distribution") if k in raw_spec]
        if len(given) != 1:
            errors.append(
                f"{where}: give exactly one of values, range and distribution, got "
                f"{', '.join(given) or 'none'}"
            )
            continue
        path = spec["path"]
        try:
            tokens = parse_path(path)
        except ValueError as exc:
            errors.append(f"{where}.path: {exc}")
            continue
        problem = _check_path(tokens, base)
        if problem:
            errors.append(f"{where}.path: {problem}")
            continue
        if path in seen:
            errors.append(f"{where}.path: {path!r} is already varied by parameters[{seen[path]}]")
            continue
        seen[path] = i
        levels = distribution = None
        if given[0] == "distribution":
            distribution = spec["distribution"]
            _check_distribution(distribution, f"{where}.distribution", oat, errors)
            if spec.get("group") is not None:
                errors.append(f"{where}.group: sampled parameters are drawn jointly; no group")
        else:
            levels = _levels_of(spec, raw_spec, where, errors)
            if levels is None:
                continue
        params.append(
            Parameter(
                path, spec.get("name") or path, spec.get("group") or path, levels, distribution
            )
        )
    return params


def _groups(params: list[Parameter], errors: list[str]) -> list[list[Parameter]]:
    """Listed/ranged parameters by group, in order of first appearance."""
    groups: dict[str, list[Parameter]] = {}
    for p in params:
        if not p.sampled:
            groups.setdefault(p.group, []).append(p)
    for name, members in groups.items():
        n = len(members[0].levels)
        for p in members[1:]:
            if len(p.levels) != n:
                errors.append(
                    f"parameters (path {p.path!r}): group {name!r} needs {n} values like "
                    f"{members[0].path!r}, got {len(p.levels)}"
                )
    return list(groups.values())


def _python(value):
    return value.item() if isinstance(value, np.generic) else value


def draw(params: list[Parameter], samples: int, sampling: str, seed: int) -> list[dict]:
    """Random draws of the sampled parameters.

    Parameters
    ----------
    params : list of Parameter
        Sampled parameters (with a ``distribution``).
    samples : int
        Number of draws.
    sampling : {'monte_carlo', 'latin_hypercube'}
        Independent uniform variates, or a Latin hypercube (each of ``samples`` equal-
        probability strata of every parameter hit once).
    seed : int
        Seed of the random generator.

    Returns
    -------
    list of dict
        Path -> value, one dict per draw. Bounded distributions are truncated by inverse
        transform, so a stratum of probability stays a stratum of the truncated law.
    """
    from scipy import stats
    from scipy.stats import qmc

    if not params:
        return [{} for _ in range(samples)]
    rng = np.random.default_rng(seed)
    d = len(params)
    if sampling == "latin_hypercube":
        u = qmc.LatinHypercube(d=d, rng=rng).random(samples)
    else:
        u = rng.random((samples, d))
    columns = []
    for j, p in enumerate(params):
        dist, uj = p.distribution, u[:, j]
        kind = dist["type"]
        if kind == "uniform":
            x = dist["low"] + uj * (dist["high"] - dist["low"])
        elif kind == "integers":
            x = np.minimum(
                dist["low"] + np.floor(uj * (dist["high"] - dist["low"] + 1)), dist["high"]
            ).astype(int)
        else:
            if kind == "normal":
                loc, scale = dist["mean"], dist["std"]
                to_z = lambda v, loc=loc, scale=scale: (v - loc) / scale  # noqa: E731
            else:
                loc, scale = math.log(dist["median"]), dist["sigma"]
                to_z = lambda v, loc=loc, scale=scale: (math.log(v) - loc) / scale  # noqa: E731
            lo = stats.norm.cdf(to_z(dist["low"])) if dist.get("low") is not None else 0.0
            hi = stats.norm.cdf(to_z(dist["high"])) if dist.get("high") is not None else 1.0
            z = stats.norm.ppf(lo + uj * (hi - lo))
            x = loc + scale * z if kind == "normal" else np.exp(loc + scale * z)
            if dist.get("low") is not None:
                x = np.maximum(x, dist["low"])
            if dist.get("high") is not None:
                x = np.minimum(x, dist["high"])
        columns.append(x)
    return [{p.path: _python(columns[j][i]) for j, p in enumerate(params)} for i in range(samples)]


def _load_base(value, source: Path | None, errors: list[str]):
    """The base scenario's raw data and the file relative paths resolve against."""
    if isinstance(value, str):
        path = Path(value)
        if not path.is_absolute() and source is not None:
            path = source.parent / path
        try:
            return tomllib.loads(path.read_text()), path
        except (OSError, tomllib.TOMLDecodeError) as exc:
            errors.append(f"base: cannot read scenario {str(path)!r}: {exc}")
            return None, None
    if isinstance(value, Mapping):
        return copy.deepcopy(dict(value)), source
    errors.append(f"base: must be a table (inline scenario) or a scenario file path, got {value!r}")
    return None, None


def from_dict(data: Mapping, source: Path | None = None) -> Sweep:
    """Validate a sweep given as a mapping, generate its cases and validate each.

    Parameters
    ----------
    data : mapping
        The parsed sweep file.
    source : Path, optional
        The sweep file; a base scenario path resolves against its folder.

    Raises
    ------
    SweepError
        Listing every problem of the sweep file with its key path, or every invalid
        generated case with its index and parameter values.
    """
    label = str(source) if source else ""
    version = data.get("schema_version")
    if version != SWEEP_SCHEMA_VERSION:
        raise SweepError(
            [f"schema_version: must be {SWEEP_SCHEMA_VERSION}, got {version!r}"], label
        )
    errors: list[str] = []
    if "base" not in data:
        errors.append("base: missing (required): an inline [base] scenario or a file path")
    base, base_source = (
        _load_base(data.get("base"), source, errors) if "base" in data else (None, None)
    )
    body = {k: v for k, v in data.items() if k != "base"}
    resolved, schema_errors = validate(body, SWEEP_SCHEMA)
    errors += schema_errors
    if errors:
        raise SweepError(errors, label)
    try:
        base_sc = scenario.from_dict(base, base_source)
    except ScenarioError as exc:
        raise SweepError([f"base: {p}" for p in exc.problems], label) from None
    params = _parameters(resolved, data, base, errors)
    groups = _groups(params, errors)
    design = resolved["design"]
    sampled = [p for p in params if p.sampled]
    if design["type"] == "one_at_a_time":
        if design.get("samples") is not None:
            errors.append("design.samples: a one-at-a-time design draws no samples")
    elif sampled:
        if design.get("seed") is None:
            errors.append("design.seed: missing (required with sampled parameters)")
        if design.get("samples") is None:
            errors.append("design.samples: missing (required with sampled parameters)")
    elif design.get("samples") is not None:
        errors.append("design.samples: given, but no parameter has a distribution")
    if errors:
        raise SweepError(errors, label)
    base_values = {p.path: _get_path(base_sc.data, p.tokens) for p in params}
    if design["type"] == "one_at_a_time":
        plan = _plan_one_at_a_time(params, groups, base_values)
        n_samples = 1
    else:
        plan = _plan_factorial(groups, sampled, design)
        n_samples = design.get("samples") or 1
    cases = []
    for index, (grid_point, sample, varied, values) in enumerate(plan):
        case_data = copy.deepcopy(base)
        for p in params:
            if p.path in values:
                _set_path(case_data, p.tokens, values[p.path])
        all_values = {p.path: values.get(p.path, base_values[p.path]) for p in params}
        try:
            sc = scenario.from_dict(case_data, base_source)
        except ScenarioError as exc:
            shown = ", ".join(f"{k} = {v!r}" for k, v in values.items()) or "base values"
            errors += [f"case {index} ({shown}): {p}" for p in exc.problems]
            continue
        cases.append(
            Case(
                index,
                all_values,
                sc.data,
                case_id(sc.data, base_source),
                grid_point=grid_point,
                sample=sample,
                varied=varied,
            )
        )
    if errors:
        raise SweepError(errors, label)
    title = resolved["title"] or (source.stem if source else base_sc.title)
    return Sweep(
        title,
        source,
        base_source,
        base_sc.data,
        design,
        params,
        cases,
        n_samples=n_samples,
        base_values=base_values,
    )


def _plan_factorial(groups, sampled, design):
    draws = [{}]
    if sampled:
        draws = draw(sampled, design["samples"], design["sampling"], design["seed"])
    grids = itertools.product(*[range(len(g[0].levels)) for g in groups])
    for grid_point, combo in enumerate(grids):
        levels = {}
        for g, k in zip(groups, combo, strict=True):
            levels.update({p.path: p.levels[k] for p in g})
        for sample, drawn in enumerate(draws):
            yield grid_point, sample, "", {**levels, **drawn}


def _plan_one_at_a_time(params, groups, base_values):
    """The baseline, then each group's levels (a distribution: its low and high bounds) with
    every other parameter at its base value."""
    yield 0, 0, "", {}
    units = [(g[0].group, g) for g in groups] + [(p.group, [p]) for p in params if p.sampled]
    point = 0
    for name, members in units:
        if members[0].sampled:
            d = members[0].distribution
            levels = [{members[0].path: d["low"]}, {members[0].path: d["high"]}]
        else:
            n = len(members[0].levels)
            levels = [{p.path: p.levels[k] for p in members} for k in range(n)]
        for values in levels:
            point += 1
            yield point, 0, name, values


def load(path) -> Sweep:
    """Read and validate a sweep file, generate and validate its cases.

    Raises
    ------
    SweepError
        Listing every problem with its key path or case index.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exc:
        raise SweepError([f"cannot read sweep file: {exc}"], str(path)) from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError([f"not valid TOML: {exc}"], str(path)) from None
    return from_dict(data, path)


# -- running ----------------------------------------------------------------------------------
def _run_case(data: dict, source: str | None) -> dict:
    """Run one resolved scenario (on a worker); return its record. Errors are recorded,
    not raised, so the other cases go on."""
    record = {"schema": CASE_SCHEMA, "roadvib_version": __version__, "scenario": data}
    captured: list[str] = []

    class _Capture(logging.Handler):
        def emit(self, rec):
            captured.append(rec.getMessage())

    handler = _Capture(logging.WARNING)
    library_logger = logging.getLogger("roadvib")
    library_logger.addHandler(handler)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sc = scenario.from_dict(data, Path(source) if source else None)
            results = runner.run_scenario(sc)
            record["document"] = runner.results_document([sc], [results])
        record["status"] = "ok"
        captured += [str(w.message) for w in caught]
    except Exception as exc:
        record["status"] = "failed"
        record["error"] = f"{type(exc).__name__}: {exc}"
    finally:
        library_logger.removeHandler(handler)
    record["elapsed_s"] = time.perf_counter() - start
    record["warnings"] = sorted(set(captured))
    record["worker_pid"] = os.getpid()
    return record


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _read_record(path: Path):
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if record.get("schema") != CASE_SCHEMA or record.get("status") != "ok":
        return None
    return record


@dataclass
class SweepSummary:
    """What a sweep run did.

    Attributes
    ----------
    n_cases : int
    computed : int
        Cases run now.
    cached : int
        Cases found finished in ``DIR/cases`` and not rerun.
    failed : int
        Cases whose run raised (their error is in the table).
    executor : str
        'serial', 'local cluster (N workers)' or the scheduler address.
    elapsed_s : float
        Wall time [s].
    rows : list of dict
        The tidy table.
    output : Path
    """

    n_cases: int
    computed: int
    cached: int
    failed: int
    executor: str
    elapsed_s: float
    rows: list
    output: Path
    records: dict = field(default_factory=dict, repr=False)


def _progress(total: int, description: str, quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=description, unit="case", file=sys.stderr)


def _dask_available() -> bool:
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def run_sweep(
    sweep: Sweep,
    output,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client=None,
    serial: bool = False,
    quiet: bool = True,
    on_case: Callable[[Case, dict], None] | None = None,
) -> SweepSummary:
    """Run every case of a sweep not already finished in ``output``; write the table and
    the report.

    Parameters
    ----------
    sweep : Sweep
    output : path
        Result folder; ``output/cases/`` keeps one record per finished case.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); default: a local
        cluster of processes started and stopped here.
    workers : int, optional
        Worker processes of the local cluster (default: one per core).
    client : dask.distributed.Client, optional
        Use this client (tests); it is not closed.
    serial : bool
        Run in this process without Dask (also the fallback when Dask is missing).
    quiet : bool
        No progress bar (it also stays off when stderr is not a terminal).
    on_case : callable, optional
        Called as ``on_case(case, record)`` after each case is stored.

    Returns
    -------
    SweepSummary
    """
    start = time.perf_counter()
    output = Path(output)
    store = output / "cases"
    store.mkdir(parents=True, exist_ok=True)
    records: dict[str, dict] = {}
    for cid in {c.case_id for c in sweep.cases}:
        record = _read_record(store / f"{cid}.json")
        if record is not None:
            records[cid] = record
    cached = len(records)
    todo: dict[str, Case] = {}
    for c in sweep.cases:
        if c.case_id not in records:
            todo.setdefault(c.case_id, c)
    logger.info("%d cases: %d finished before, %d to run", len(sweep.cases), cached, len(todo))
    source = str(sweep.base_source) if sweep.base_source else None

    def store_record(cid: str, record: dict) -> None:
        records[cid] = record
        if record["status"] == "ok":
            _write_atomic(store / f"{cid}.json", json.dumps(record, allow_nan=True))
        else:
            logger.warning("case %d failed: %s", todo[cid].index, record["error"])
        if on_case is not None:
            on_case(todo[cid], record)

    if not serial and client is None and not _dask_available():
        logger.warning("dask.distributed is not installed: running the sweep serially")
        serial = True
    bar = _progress(len(todo), sweep.title, quiet)
    try:
        if serial:
            executor = "serial"
            for cid, c in todo.items():
                store_record(cid, _run_case(c.data, source))
                if bar is not None:
                    bar.update()
        elif todo:
            executor = _run_dask(todo, source, store_record, bar, scheduler, workers, client)
        else:
            executor = "none (all cases finished before)"
    finally:
        if bar is not None:
            bar.close()
    rows = case_rows(sweep, records)
    _write_outputs(sweep, rows, output)
    failed = sum(1 for c in sweep.cases if records.get(c.case_id, {}).get("status") != "ok")
    return SweepSummary(
        len(sweep.cases),
        len(todo),
        cached,
        failed,
        executor,
        time.perf_counter() - start,
        rows,
        output,
        records,
    )


def _run_dask(todo, source, store_record, bar, scheduler, workers, client) -> str:
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = own_client = None
    # the scheduler and nannies log every start and stop at INFO: keep them to warnings
    quiet_loggers = [logging.getLogger(n) for n in ("distributed", "tornado")]
    levels = [lg.level for lg in quiet_loggers]
    for lg in quiet_loggers:
        lg.setLevel(max(logging.WARNING, lg.getEffectiveLevel()))
    try:
        if client is not None:
            executor = f"client {client.scheduler.address}"
        elif scheduler:
            client = own_client = Client(scheduler)
            executor = f"scheduler {scheduler}"
        else:
            n = workers or os.cpu_count() or 1
            cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0"
            )
            client = own_client = Client(cluster)
            executor = f"local cluster ({n} workers)"
        futures = {
            client.submit(_run_case, c.data, source, key=f"roadvib-case-{cid}", pure=False): cid
            for cid, c in todo.items()
        }
        try:
            for future in as_completed(futures):
                cid = futures[future]
                try:
                    record = future.result()
                except Exception as exc:  # KilledWorker after repeated deaths, lost scheduler
                    record = {
                        "schema": CASE_SCHEMA,
                        "status": "failed",
                        "error": f"{type(exc).__name__}: {exc}",
                    }
                future.release()
                store_record(cid, record)
                if bar is not None:
                    bar.update()
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()
        for lg, level in zip(quiet_loggers, levels, strict=True):
            lg.setLevel(level)
    return executor


def run(path, output, **kwargs) -> SweepSummary:
    """Load a sweep file and run it into ``output`` (see :func:`run_sweep`)."""
    return run_sweep(load(path), output, **kwargs)


# -- the table --------------------------------------------------------------------------------
_METRICS = (
    "ppv_m_s",
    "ppv_mm_s",
    "peak_displacement_m",
    "dominant_frequency_hz",
    "building_band_velocity_m_s",
    "wm_event_maximum_m_s2",
    "vdv_wb_m_s175",
    "fta_level_vdb",
)


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")


def case_rows(sweep: Sweep, records: Mapping[str, dict]) -> list[dict]:
    """The tidy table: one row per case × run × receiver.

    A run is one road variant × vehicle × speed of the case's scenario (``run`` numbers them
    within the case); a failed or missing case has one row with its ``error``. Columns: the
    case's indices and id, the parameter values (by key path), the receiver metrics in SI,
    1/3-octave band levels ``band_<f>hz_db`` [dB re 1e-9 m/s] and the verdicts
    ``<standard>_verdict`` with their ``<standard>_ratio`` (value over limit).
    """
    rows = []
    for c in sweep.cases:
        record = records.get(c.case_id)
        head = {
            "case": c.index,
            "grid_point": c.grid_point,
            "sample": c.sample,
            "varied": c.varied,
            "case_id": c.case_id,
            "status": record["status"] if record else "missing",
            "error": (record or {}).get("error", ""),
            **c.values,
        }
        if not record or record["status"] != "ok":
            rows.append(head)
            continue
        tail = {
            "elapsed_s": record.get("elapsed_s"),
            "warnings": " | ".join(record.get("warnings", [])),
        }
        for run, sc_case in enumerate(record["document"]["scenarios"][0]["cases"]):
            for rec in sc_case["receivers"]:
                row = {
                    **head,
                    "run": run,
                    "road": sc_case["road"],
                    "vehicle": sc_case["vehicle"],
                    "speed_m_s": sc_case["speed_m_s"],
                    "receiver": rec["name"],
                    "x_m": rec["x_m"],
                    "y_m": rec["y_m"],
                }
                row.update({k: rec[k] for k in _METRICS})
                for f, level in zip(
                    rec["band_nominal_hz"], rec["band_level_db_re_1e-9_m_s"], strict=True
                ):
                    row[f"band_{f:g}hz_db"] = level
                for a in rec["assessments"]:
                    row[f"{_slug(a['standard'])}_verdict"] = a["verdict"]
                    row[f"{_slug(a['standard'])}_ratio"] = a["ratio"]
                row.update(tail)
                rows.append(row)
    return rows


def _columns(rows: list[dict]) -> list[str]:
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    return list(columns)


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _write_outputs(sweep: Sweep, rows: list[dict], output: Path) -> None:
    from roadvib import sweep_report

    columns = _columns(rows)
    fd, tmp = tempfile.mkstemp(prefix=".cases.csv.", dir=output)
    with os.fdopen(fd, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(k)) for k in columns])
    os.replace(tmp, output / "cases.csv")
    _write_parquet(rows, columns, output / "cases.parquet")
    _write_atomic(output / "sweep.resolved.toml", sweep.resolved_toml())
    _write_atomic(output / "report.html", sweep_report.render(sweep, rows))


def _write_parquet(rows, columns, path: Path) -> None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        logger.info("pyarrow is not installed: no %s (pip install 'roadvib[parquet]')", path.name)
        return
    data = {}
    for k in columns:
        values = [row.get(k) for row in rows]
        kinds = {type(v) for v in values if v is not None}
        if kinds <= {int, float} and float in kinds:
            values = [None if v is None else float(v) for v in values]
        elif len(kinds) > 1:
            values = [None if v is None else str(v) for v in values]
        data[k] = values
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(pa.table(data), tmp)
    os.replace(tmp, path)
