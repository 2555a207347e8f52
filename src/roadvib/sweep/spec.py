"""What a sweep file says: its schema, key paths into the scenario, loading and validation.

:func:`from_dict` validates a sweep file against :data:`SWEEP_SCHEMA`, checks that every
parameter's key path addresses a value of the base scenario, generates the cases of the
design (:mod:`roadvib.sweep.design`) and validates each generated scenario with
:func:`roadvib.scenario.from_dict`, so that every problem is reported with its key path or
case index before anything runs.
"""

from __future__ import annotations

import copy
import math
import os
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from roadvib import __version__, scenario
from roadvib.scenario import ScenarioError
from roadvib.scenario.schema import ELASTIC_KEYS
from roadvib.scenario.validator import (
    MAX_PATH_LENGTH,
    ArrayOf,
    Field,
    Section,
    Variant,
    read_text_file,
    suggest,
    validate,
)
from roadvib.sweep import design
from roadvib.sweep.store import case_id

#: The most values one ranged parameter may take.
MAX_LEVELS = 100_000
#: The most cases a sweep makes by default (``--max-cases`` raises it): counted from the
#: design before any case is generated, so a mistyped ``num = 1e9`` is refused at once.
MAX_CASES = 10_000

__all__ = [
    "DESIGN",
    "DISTRIBUTION",
    "MAX_CASES",
    "MAX_LEVELS",
    "PARAMETER",
    "RANGE",
    "SWEEP_KEYS",
    "SWEEP_SCHEMA",
    "SWEEP_SCHEMA_VERSION",
    "Case",
    "Parameter",
    "Sweep",
    "SweepError",
    "format_value",
    "from_dict",
    "is_sweep_file",
    "load",
    "looks_like_sweep",
    "parse_path",
    "scenario_problems",
]

SWEEP_SCHEMA_VERSION = 1


class SweepError(ScenarioError):
    """Invalid sweep file or generated case: ``problems`` lists every error with its key path
    (``parameters[1].range.num``) or its case index and parameter values."""


# -- the schema -------------------------------------------------------------------------------
class _Scalars(Field):
    """A non-empty list of numbers, strings or booleans, all of one kind (ints stay ints)."""

    def check(self, value: object, path: str, errors: list[str]) -> list[Any] | None:
        if not isinstance(value, list) or not value:
            errors.append(f"{path}: must be a non-empty list, got {value!r}")
            return None
        kinds: set[str] = set()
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


def _number(help: str = "", default: float | None = None, **kw: Any) -> Field:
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
        "num": Field("int", default=None, minimum=2, maximum=MAX_LEVELS, help="number of values"),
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
        "seed": Field("int", default=None, minimum=0, help="seed of the random draws"),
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

#: Top-level keys of a sweep file that no scenario file has (``base``, ``design``,
#: ``parameters``); ``schema_version`` and ``title`` belong to both.
SWEEP_KEYS = frozenset({"base", *SWEEP_SCHEMA.fields} - set(scenario.SCHEMA.fields))


def looks_like_sweep(data: object) -> bool:
    """Whether parsed TOML is a sweep file rather than a scenario file, by its top-level keys:
    a sweep file has at least one of :data:`SWEEP_KEYS`, which a scenario file never has.

    A file mixing both (a scenario with a stray ``parameters`` table, a sweep whose base lost
    its ``[base]`` header) counts as a sweep, whose validation then names the keys that do
    not belong.
    """
    return isinstance(data, Mapping) and not SWEEP_KEYS.isdisjoint(data)


def is_sweep_file(path: str | os.PathLike[str]) -> bool:
    """Whether the TOML file at ``path`` is a sweep file (:func:`looks_like_sweep`).

    A file that cannot be read or is not valid TOML is not a sweep file here: loading it as
    a scenario reports why.
    """
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    return looks_like_sweep(data)


# -- key paths --------------------------------------------------------------------------------
_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def parse_path(path: str) -> list[str | int]:
    """Split ``vehicles[0].speed`` into ``['vehicles', 0, 'speed']``.

    Raises
    ------
    ValueError
        If the path is malformed.
    """
    tokens: list[str | int] = []
    for part in path.split("."):
        match = _TOKEN.match(part)
        if not match:
            raise ValueError(f"malformed key path {path!r} (expected e.g. vehicles[0].speed)")
        tokens.append(match.group(1))
        tokens += [int(i) for i in re.findall(r"\[(\d+)\]", match.group(2))]
    return tokens


def _format_path(tokens: Iterable[str | int]) -> str:
    out = ""
    for t in tokens:
        out += f"[{t}]" if isinstance(t, int) else (f".{t}" if out else t)
    return out


def _check_path(tokens: list[str | int], base: Mapping[str, Any]) -> str | None:
    """Why ``tokens`` does not address a scalar of the scenario schema in ``base``; or None."""
    node: Any = scenario.SCHEMA
    data: Any = base
    for depth, token in enumerate(tokens):
        here = _format_path(tokens[: depth + 1])
        if isinstance(node, ArrayOf):
            if not isinstance(token, int):
                return f"{_format_path(tokens[:depth])} is an array: index it, e.g. [0]"
            items: list[Any] = data if isinstance(data, list) else []
            if token >= len(items):
                return f"{here} does not exist in the base scenario (it has {len(items)})"
            node, data = node.item, items[token]
            continue
        if isinstance(token, int):
            return f"{_format_path(tokens[:depth])} is not an array"
        if isinstance(node, Variant):
            kind = (data or {}).get(node.key, node.default)
            if not isinstance(kind, str) or kind not in node.variants:
                return f"{_format_path(tokens[:depth])}.{node.key}: unknown {kind!r}"
            fields: Mapping[str, Any] = {node.key: Field("str"), **node.variants[kind].fields}
        elif isinstance(node, Section):
            fields = node.fields
        else:
            return f"{_format_path(tokens[:depth])} is a value, not a table"
        if token not in fields:
            return f"{here}: unknown key{suggest(token, fields)}"
        node = fields[token]
        data = data.get(token) if isinstance(data, Mapping) else None
    if not isinstance(node, Field):
        return f"{_format_path(tokens)} is a table: address one of its keys"
    return None


def _material_key_problem(tokens: list[str | int], base: Mapping[str, Any]) -> str | None:
    """Why a swept elastic constant cannot be swept on the base's material, or None.

    A material is given by two of :data:`roadvib.scenario.schema.ELASTIC_KEYS` (with its
    density). A sweep sets the one swept and leaves the other given key fixed: sweeping
    ``shear_wave_velocity`` on a material given by shear_wave_velocity and poisson_ratio
    keeps ν (so c_p follows); on one given by both velocities it keeps c_p (so ν follows).
    A constant the base material does not give would make three: refused, with the remedy.
    """
    if not tokens or tokens[-1] not in ELASTIC_KEYS:
        return None
    table = _get_path(base, tokens[:-1])
    given = [k for k in ELASTIC_KEYS if isinstance(table, Mapping) and k in table]
    if tokens[-1] in given or len(given) != 2:
        return None
    where = _format_path(tokens[:-1])
    return (
        f"{where} is given by {given[0]} and {given[1]}, so sweeping {tokens[-1]} would "
        f"give it three elastic constants; sweep {given[0]} or {given[1]} (the other stays "
        f"fixed), or give the base's {where} by {tokens[-1]} and the constant to hold fixed"
    )


def _set_path(data: dict[str, Any], tokens: list[str | int], value: object) -> None:
    here: Any = data
    for depth, token in enumerate(tokens[:-1]):
        if isinstance(token, int):
            here = here[token]
        else:
            if here.get(token) is None:
                here[token] = [] if isinstance(tokens[depth + 1], int) else {}
            here = here[token]
    here[tokens[-1]] = value


def _get_path(data: Any, tokens: list[str | int]) -> Any:
    for token in tokens:
        try:
            data = data[token]
        except (KeyError, IndexError, TypeError):
            return None
    return data


# -- the sweep --------------------------------------------------------------------------------
def format_value(value: object, digits: int = 4) -> str:
    """A parameter value in tables: floats to ``digits`` significant digits, others as str."""
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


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
    levels: list[Any] | None = None
    distribution: dict[str, Any] | None = None

    @property
    def tokens(self) -> list[str | int]:
        return parse_path(self.path)

    @property
    def sampled(self) -> bool:
        return self.distribution is not None

    def describe(self) -> str:
        """The levels (``3 levels: 6, 9, 12``; first and last three of more than eight) or
        the distribution (``type=normal, mean=8, std=1.5``) in one line."""
        d = self.distribution
        if d is not None:  # sampled
            return ", ".join(f"{k}={format_value(v)}" for k, v in d.items() if v is not None)
        assert self.levels is not None  # listed or ranged
        levels = [format_value(v) for v in self.levels]
        if len(levels) > 8:
            levels = [*levels[:3], "…", *levels[-3:]]
        return f"{len(self.levels)} levels: " + ", ".join(levels)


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
    values: dict[str, Any]
    data: dict[str, Any]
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
    base: dict[str, Any]
    design: dict[str, Any]
    parameters: list[Parameter]
    cases: list[Case]
    n_samples: int = 1
    base_values: dict[str, Any] = field(default_factory=dict)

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


# -- reading a sweep file ---------------------------------------------------------------------
def _levels_of(
    spec: dict[str, Any], raw: Mapping[str, Any], path: str, errors: list[str]
) -> list[Any] | None:
    if spec.get("values") is not None:
        listed: list[Any] = spec["values"]
        return listed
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
    if n > MAX_LEVELS:
        errors.append(f"{path}.range: {n} values; at most {MAX_LEVELS}")
        return None
    integer = all(isinstance(raw_range.get(k), int) for k in ("start", "step"))
    if integer:
        return [int(raw_range["start"]) + i * int(raw_range["step"]) for i in range(n)]
    return [float(start + i * step) for i in range(n)]


def _check_distribution(d: dict[str, Any], path: str, oat: bool, errors: list[str]) -> None:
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


def _parameters(
    resolved: dict[str, Any], raw: Mapping[str, Any], base: dict[str, Any], errors: list[str]
) -> list[Parameter]:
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
        problem = _check_path(tokens, base) or _material_key_problem(tokens, base)
        if problem:
            errors.append(f"{where}.path: {problem}")
            continue
        if path in seen:
            errors.append(f"{where}.path: {path!r} is already varied by parameters[{seen[path]}]")
            continue
        seen[path] = i
        levels: list[Any] | None = None
        distribution: dict[str, Any] | None = None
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


def _load_base(
    value: object, source: Path | None, errors: list[str]
) -> tuple[dict[str, Any], Path | None] | tuple[None, None]:
    """The base scenario's raw data and the file relative paths resolve against."""
    if isinstance(value, str):
        checked: list[str] = []
        Field("str", max_length=MAX_PATH_LENGTH).check(value, "base", checked)
        if checked:  # a NUL or a newline in a path: refused before the file system sees it
            errors += checked
            return None, None
        path = Path(value)
        if not path.is_absolute() and source is not None:
            path = source.parent / path
        try:
            return tomllib.loads(read_text_file(path, "scenario")), path
        except ValueError as exc:  # unreadable, not UTF-8 text, or not TOML
            errors.append(f"base: cannot read scenario {str(path)!r}: {exc}")
            return None, None
    if isinstance(value, Mapping):
        return copy.deepcopy(dict(value)), source
    errors.append(f"base: must be a table (inline scenario) or a scenario file path, got {value!r}")
    return None, None


def _read(
    data: Mapping[str, Any], source: Path | None, label: str
) -> tuple[dict[str, Any], dict[str, Any], Path | None]:
    """The resolved sweep table (without ``base``), the raw base scenario and its source."""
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
    if errors or base is None:  # no base: an error says why
        raise SweepError(errors, label)
    return resolved, base, base_source


def _case_problems(index: int, values: Mapping[str, Any], problems: Iterable[str]) -> list[str]:
    shown = ", ".join(f"{k} = {v!r}" for k, v in values.items()) or "base values"
    return [f"case {index} ({shown}): {p}" for p in problems]


def _make_cases(
    plan: Iterable[design.PlanEntry],
    params: list[Parameter],
    base: dict[str, Any],
    base_source: Path | None,
    base_values: Mapping[str, Any],
    errors: list[str],
) -> list[Case]:
    """Apply each planned set of values to a copy of the raw base scenario and validate it;
    an invalid case adds its problems to ``errors``."""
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
            errors += _case_problems(index, values, exc.problems)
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
    return cases


def from_dict(
    data: Mapping[str, Any], source: Path | None = None, *, max_cases: int = MAX_CASES
) -> Sweep:
    """Validate a sweep given as a mapping, generate its cases and validate each.

    Parameters
    ----------
    data : mapping
        The parsed sweep file.
    source : Path, optional
        The sweep file; a base scenario path resolves against its folder.
    max_cases : int
        The most cases a sweep may make; counted from the design before any is made.

    Raises
    ------
    SweepError
        Listing every problem of the sweep file with its key path, or every invalid
        generated case with its index and parameter values.
    """
    label = str(source) if source else ""
    resolved, base, base_source = _read(data, source, label)
    try:
        base_sc = scenario.from_dict(base, base_source)
    except ScenarioError as exc:
        raise SweepError([f"base: {p}" for p in exc.problems], label) from None
    errors: list[str] = []
    params = _parameters(resolved, data, base, errors)
    grouped = design.groups(params, errors)
    errors += design.design_problems(resolved["design"], any(p.sampled for p in params))
    if errors:
        raise SweepError(errors, label)
    n_cases = design.case_count(resolved["design"], params, grouped)
    if n_cases > max_cases:
        raise SweepError(
            [
                f"design: {n_cases} cases "
                f"({design.count_text(resolved['design'], params, grouped)}); at most "
                f"{max_cases} (--max-cases): fewer levels or samples, or raise --max-cases"
            ],
            label,
        )
    base_values = {p.path: _get_path(base_sc.data, p.tokens) for p in params}
    plan, n_samples = design.plan(resolved["design"], params, grouped)
    cases = _make_cases(plan, params, base, base_source, base_values, errors)
    if errors:
        raise SweepError(errors, label)
    title = resolved["title"] or (source.stem if source else base_sc.title)
    return Sweep(
        title,
        source,
        base_source,
        base_sc.data,
        resolved["design"],
        params,
        cases,
        n_samples=n_samples,
        base_values=base_values,
    )


def load(path: str | os.PathLike[str], *, max_cases: int = MAX_CASES) -> Sweep:
    """Read and validate a sweep file, generate and validate its cases (at most
    ``max_cases``, counted before any is made).

    Raises
    ------
    SweepError
        Listing every problem with its key path or case index.
    """
    path = Path(path)
    try:
        data = tomllib.loads(read_text_file(path, "sweep file"))
    except tomllib.TOMLDecodeError as exc:
        raise SweepError([f"not valid TOML: {exc}"], str(path)) from None
    except ValueError as exc:  # unreadable or not UTF-8 text
        raise SweepError([str(exc)], str(path)) from None
    return from_dict(data, path, max_cases=max_cases)


def scenario_problems(study: Sweep) -> list[str]:
    """Problems of a made sweep's base scenario (``base: <key path>: ...``) and of each
    case's scenario (``case <index> (<values>): <key path>: ...``), validated again."""
    problems: list[str] = []
    try:
        scenario.from_dict(study.base, study.base_source)
    except ScenarioError as exc:
        problems += [f"base: {p}" for p in exc.problems]
    for c in study.cases:
        try:
            scenario.from_dict(c.data, study.base_source)
        except ScenarioError as exc:
            problems += _case_problems(c.index, c.values, exc.problems)
    return problems
