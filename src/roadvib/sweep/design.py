"""The case design of a sweep: which parameter values each case takes.

Listed or ranged parameters give levels; a ``group`` zips the levels of its members; the
groups cross full-factorially, or vary one at a time from the base scenario. Sampled
parameters are drawn jointly, by Monte Carlo or Latin hypercube, from an explicit seed.

This module knows nothing of scenarios, files or Dask (numpy and scipy only): a plan is a
list of ``(grid_point, sample, varied, values)`` with ``values`` mapping key path -> value.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

__all__ = ["PlanEntry", "Varied", "design_problems", "draw", "groups", "plan"]

#: One entry of a plan: (grid point, sample, varied group or '', path -> value).
PlanEntry = tuple[int, int, str, dict[str, Any]]


class Varied(Protocol):
    """What a design needs of a parameter (:class:`roadvib.sweep.spec.Parameter`)."""

    @property
    def path(self) -> str: ...

    @property
    def group(self) -> str: ...

    @property
    def levels(self) -> list[Any] | None: ...

    @property
    def distribution(self) -> dict[str, Any] | None: ...

    @property
    def sampled(self) -> bool: ...


def _levels(p: Varied) -> list[Any]:
    """The levels of a listed or ranged parameter."""
    if p.levels is None:
        raise ValueError(f"parameter {p.path!r} is sampled: it has no levels")
    return p.levels


def _distribution(p: Varied) -> dict[str, Any]:
    """The distribution of a sampled parameter."""
    if p.distribution is None:
        raise ValueError(f"parameter {p.path!r} is listed or ranged: it has no distribution")
    return p.distribution


def groups(params: Sequence[Varied], errors: list[str]) -> list[list[Varied]]:
    """Listed/ranged parameters by group, in order of first appearance; a group whose
    members have different numbers of levels is an error in ``errors``."""
    by_name: dict[str, list[Varied]] = {}
    for p in params:
        if not p.sampled:
            by_name.setdefault(p.group, []).append(p)
    for name, members in by_name.items():
        n = len(_levels(members[0]))
        for p in members[1:]:
            if len(_levels(p)) != n:
                errors.append(
                    f"parameters (path {p.path!r}): group {name!r} needs {n} values like "
                    f"{members[0].path!r}, got {len(_levels(p))}"
                )
    return list(by_name.values())


def design_problems(design: Mapping[str, Any], has_sampled: bool) -> list[str]:
    """Problems of a resolved ``[design]`` table given whether any parameter is sampled."""
    errors: list[str] = []
    if design["type"] == "one_at_a_time":
        if design.get("samples") is not None:
            errors.append("design.samples: a one-at-a-time design draws no samples")
    elif has_sampled:
        if design.get("seed") is None:
            errors.append("design.seed: missing (required with sampled parameters)")
        if design.get("samples") is None:
            errors.append("design.samples: missing (required with sampled parameters)")
    elif design.get("samples") is not None:
        errors.append("design.samples: given, but no parameter has a distribution")
    return errors


def _python(value: object) -> object:
    return value.item() if isinstance(value, np.generic) else value


def draw(params: Sequence[Varied], samples: int, sampling: str, seed: int) -> list[dict[str, Any]]:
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
    columns: list[np.ndarray[Any, Any]] = []
    for j, p in enumerate(params):
        dist, uj = _distribution(p), u[:, j]
        kind = dist["type"]
        if kind == "uniform":
            x = dist["low"] + uj * (dist["high"] - dist["low"])
        elif kind == "integers":
            x = np.minimum(
                dist["low"] + np.floor(uj * (dist["high"] - dist["low"] + 1)), dist["high"]
            ).astype(int)
        else:
            if kind == "normal":
                loc, scale = float(dist["mean"]), float(dist["std"])
            else:
                loc, scale = math.log(dist["median"]), float(dist["sigma"])

            def to_z(
                v: float, loc: float = loc, scale: float = scale, log: bool = kind != "normal"
            ) -> float:
                return ((math.log(v) if log else v) - loc) / scale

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


def _plan_factorial(
    grouped: list[list[Varied]], sampled: Sequence[Varied], design: Mapping[str, Any]
) -> Iterator[PlanEntry]:
    draws: list[dict[str, Any]] = [{}]
    if sampled:
        draws = draw(sampled, design["samples"], design["sampling"], design["seed"])
    grids = itertools.product(*[range(len(_levels(g[0]))) for g in grouped])
    for grid_point, combo in enumerate(grids):
        levels: dict[str, Any] = {}
        for g, k in zip(grouped, combo, strict=True):
            levels.update({p.path: _levels(p)[k] for p in g})
        for sample, drawn in enumerate(draws):
            yield grid_point, sample, "", {**levels, **drawn}


def _plan_one_at_a_time(
    params: Sequence[Varied], grouped: list[list[Varied]]
) -> Iterator[PlanEntry]:
    """The baseline, then each group's levels (a distribution: its low and high bounds) with
    every other parameter at its base value."""
    yield 0, 0, "", {}
    units: list[tuple[str, Sequence[Varied]]] = [(g[0].group, g) for g in grouped]
    units += [(p.group, [p]) for p in params if p.sampled]
    point = 0
    for name, members in units:
        if members[0].sampled:
            d = _distribution(members[0])
            levels = [{members[0].path: d["low"]}, {members[0].path: d["high"]}]
        else:
            n = len(_levels(members[0]))
            levels = [{p.path: _levels(p)[k] for p in members} for k in range(n)]
        for values in levels:
            point += 1
            yield point, 0, name, values


def _units(params: Sequence[Varied], grouped: list[list[Varied]]) -> list[int]:
    """The number of levels of each unit of a one-at-a-time design (a distribution: 2)."""
    return [len(_levels(g[0])) for g in grouped] + [2 for p in params if p.sampled]


def case_count(
    design: Mapping[str, Any], params: Sequence[Varied], grouped: list[list[Varied]]
) -> int:
    """The number of cases :func:`plan` will make, counted without making any."""
    if design["type"] == "one_at_a_time":
        return 1 + sum(_units(params, grouped))
    levels: int = math.prod(len(_levels(g[0])) for g in grouped)
    sampled = any(p.sampled for p in params)
    samples: int = (design.get("samples") or 1) if sampled else 1
    return levels * samples


def count_text(
    design: Mapping[str, Any], params: Sequence[Varied], grouped: list[list[Varied]]
) -> str:
    """How :func:`case_count` came about, for a message (``2000 x 2000 levels``)."""
    if design["type"] == "one_at_a_time":
        return f"one at a time: 1 + {' + '.join(map(str, _units(params, grouped)))}"
    parts = [str(len(_levels(g[0]))) for g in grouped]
    text = f"{' x '.join(parts)} levels" if parts else "no levels"
    if any(p.sampled for p in params):
        text += f" x {design.get('samples') or 1} samples"
    return text


def plan(
    design: Mapping[str, Any], params: Sequence[Varied], grouped: list[list[Varied]]
) -> tuple[Iterator[PlanEntry], int]:
    """The cases of a validated design and the number of random samples per grid point.

    Parameters
    ----------
    design : mapping
        The resolved ``[design]`` table (``type``, ``samples``, ``sampling``, ``seed``).
    params : list of Parameter
        Every parameter, in file order.
    grouped : list of list of Parameter
        The listed/ranged parameters by group (:func:`groups`).

    Returns
    -------
    plan : iterator of (grid_point, sample, varied, values)
        ``values`` maps the path of each parameter this case sets to its value; a
        parameter it does not set keeps its base value.
    n_samples : int
    """
    if design["type"] == "one_at_a_time":
        return _plan_one_at_a_time(params, grouped), 1
    sampled = [p for p in params if p.sampled]
    n_samples: int = design.get("samples") or 1
    return _plan_factorial(grouped, sampled, design), n_samples
