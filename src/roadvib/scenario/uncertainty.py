"""The ground's uncertainty of a scenario: its checks and its draw of grounds.

A scenario's ``[ground.uncertainty]`` gives either a calibration's ensemble (equally likely
grounds, each a complete ``[ground]``: ``roadvib calibrate``'s ``ground.toml``) or
independent distributions of single parameters about the scenario's own ground
(``parameters``: normal, lognormal or uniform). ``analysis.uncertainty`` says how many
grounds to draw and with which seed. This module holds no physics: it turns those tables
into a list of ``[ground]`` sections, one per sample, which the propagation
(:mod:`roadvib.sweep.uncertainty`) builds and runs like any scenario's ground.

The draw is reproducible: a Latin hypercube (McKay, Beckman & Conover 1979;
:class:`scipy.stats.qmc.LatinHypercube`) or plain uniform numbers from
:func:`numpy.random.default_rng`, both seeded by ``analysis.uncertainty.seed``, mapped
through each distribution's inverse CDF.
"""

from __future__ import annotations

import copy
import math
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import stats
from scipy.stats import qmc

__all__ = [
    "MATERIAL_NUMBERS",
    "NORMAL_TRUNCATION",
    "SUPERPOSING_METHODS",
    "ground_samples",
    "problems",
    "sample_data",
    "unit_draw",
]

#: The numbers of a material a distribution may vary (a layer's thickness as well).
MATERIAL_NUMBERS = (
    "shear_wave_velocity",
    "compression_wave_velocity",
    "poisson_ratio",
    "youngs_modulus",
    "density",
    "loss_factor",
    "retardation_time",
)
#: A normal distribution is truncated at ± this many standard deviations [-] (a wave speed
#: or a density never turns negative).
NORMAL_TRUNCATION = 3.0
#: The ground methods whose samples are sites (one Green's table each).
SUPERPOSING_METHODS = ("far_field", "half_space", "layered")

_TARGET = re.compile(r"^(?:layers\[(\d+|\*)\]|(halfspace))\.([a-z_]+)$")
_WHERE = "ground.uncertainty"


def _targets(ground: dict[str, Any], target: str) -> tuple[list[tuple[str, Any]], str | None]:
    """The (key path, material table) pairs that ``target`` names, or a problem."""
    match = _TARGET.match(target)
    if match is None:
        return [], (
            f'must be "layers[i].<key>", "layers[*].<key>" or "halfspace.<key>", got {target!r}'
        )
    index, halfspace, key = match.groups()
    layers = ground.get("layers") or []
    if key not in (*MATERIAL_NUMBERS, "thickness"):
        known = ", ".join((*MATERIAL_NUMBERS, "thickness"))
        return [], f"{key!r} is not a number a distribution may vary ({known})"
    if halfspace and key == "thickness":
        return [], "the half-space has no thickness"
    if index is None:
        tables = [("ground.halfspace", ground.get("halfspace") or {})]
    elif index == "*":
        tables = [(f"ground.layers[{i}]", layer) for i, layer in enumerate(layers)]
        if key != "thickness":
            tables.append(("ground.halfspace", ground.get("halfspace") or {}))
        tables = [(path, table) for path, table in tables if key in table]
    elif int(index) >= len(layers):
        return [], f"layer {index} does not exist: the ground has {len(layers)} layer(s)"
    else:
        tables = [(f"ground.layers[{index}]", layers[int(index)])]
    for path, table in tables:
        if key not in table and key not in ("loss_factor", "retardation_time", "density"):
            given = ", ".join(k for k in MATERIAL_NUMBERS[:4] if k in table)
            return [], (
                f"{path} gives {given}, not {key}: vary one of the constants the material gives"
            )
    if not tables:
        return [], f"no layer or half-space gives {key}"
    return tables, None


def problems(data: dict[str, Any]) -> list[str]:
    """Every problem of a scenario's uncertainty tables (resolved data), with its key path.

    The schema (:mod:`roadvib.scenario.schema`) has checked the types and bounds; this
    checks what needs the ground: that each target exists, that a normal or lognormal
    target's nominal value is not 0 (a relative spread of 0 is 0), that ``low < high``, that the
    method is one whose samples are sites, and that ``analysis.uncertainty`` and
    ``[ground.uncertainty]`` come together.
    """
    ground: dict[str, Any] = data["ground"] if isinstance(data.get("ground"), dict) else {}
    analysis: dict[str, Any] = data["analysis"] if isinstance(data.get("analysis"), dict) else {}
    spec = ground.get("uncertainty")
    asked = analysis.get("uncertainty")
    out: list[str] = []
    if spec is None and asked is None:
        return out
    if spec is None:
        return [
            "analysis.uncertainty: there is no [ground.uncertainty] to propagate; add one "
            "(an ensemble or parameters) or remove analysis.uncertainty"
        ]
    ensemble = spec.get("ensemble") or []
    parameters = spec.get("parameters") or []
    if bool(ensemble) == bool(parameters):
        out.append(
            f"{_WHERE}: give either an ensemble (a calibration's) or parameters "
            f"(distributions), got {len(ensemble)} member(s) and {len(parameters)} parameter(s)"
        )
    method = ground.get("method")
    if method not in SUPERPOSING_METHODS:
        out.append(
            f"{_WHERE}: ground.method {method!r} cannot be sampled; the uncertainty is "
            f"propagated with {', '.join(SUPERPOSING_METHODS)} (one site per sample)"
        )
    for i, member in enumerate(ensemble):
        if member is None:
            continue
        if member.get("layers") and method in ("far_field", "half_space"):
            out.append(
                f"{_WHERE}.ensemble[{i}].layers: ground.method {method!r} has no layers; use "
                "method = 'layered' for a layered ensemble"
            )
    for i, par in enumerate(parameters):
        if not isinstance(par, dict) or not isinstance(par.get("target"), str):
            continue
        path = f"{_WHERE}.parameters[{i}]"
        tables, problem = _targets(ground, par["target"])
        if problem:
            out.append(f"{path}.target: {problem}")
        elif par.get("distribution") in ("normal", "lognormal"):
            key = par["target"].rsplit(".", 1)[1]
            for where, table in tables:
                nominal = _nominal(table, key)
                if nominal == 0.0:
                    given = "unset (0)" if key not in table else f"{nominal:g}"
                    out.append(
                        f"{path}.target: {where}.{key} is {given}, the nominal is 0: a "
                        f"relative spread (relative_std = {par.get('relative_std')}) of 0 is "
                        f"0 and every sample would get 0; give {where}.{key} or use a "
                        "uniform distribution (low, high)"
                    )
        std = par.get("relative_std")
        if par.get("distribution") == "normal" and std is not None:
            if std * NORMAL_TRUNCATION >= 1.0:
                out.append(
                    f"{path}.relative_std: must be < {1 / NORMAL_TRUNCATION:.4g} for a normal "
                    f"distribution (truncated at ±{NORMAL_TRUNCATION:g}σ, the value stays "
                    f"> 0), got {std:g}; use a lognormal for a wider spread"
                )
        low, high = par.get("low"), par.get("high")
        bounds_are_numbers = all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in (low, high)
        )  # a wrong type is the schema's problem, reported there
        uniform = par.get("distribution") == "uniform"
        if uniform and bounds_are_numbers and not low < high:  # type: ignore[operator]  # numbers
            out.append(f"{path}.high: must be > low = {low:g} (the parameter's unit), got {high:g}")
    return out


def unit_draw(samples: int, dimensions: int, seed: int, sampling: str) -> NDArray[np.float64]:
    """``samples`` × ``dimensions`` numbers in (0, 1): a Latin hypercube (each dimension's
    ``samples`` strata hit once, :class:`scipy.stats.qmc.LatinHypercube`) or independent
    uniform draws (``sampling = "random"``), both from ``seed``."""
    if sampling == "latin_hypercube":
        sampler = qmc.LatinHypercube(d=dimensions, seed=np.random.default_rng(seed))
        draw: NDArray[np.float64] = sampler.random(samples)  # scipy's return is Any
        return draw
    if sampling == "random":
        return np.random.default_rng(seed).random((samples, dimensions))
    raise ValueError(f"sampling must be 'latin_hypercube' or 'random', got {sampling!r}")


def _quantile(par: dict[str, Any], u: NDArray[np.float64], value: float) -> NDArray[np.float64]:
    """The parameter's values at the probabilities ``u`` (its inverse CDF)."""
    kind = par["distribution"]
    # par's numbers and scipy's returns are Any to the checker: the values are named
    if kind == "uniform":
        uniform: NDArray[np.float64] = par["low"] + (par["high"] - par["low"]) * u
        return uniform
    if kind == "normal":
        z = stats.truncnorm.ppf(u, -NORMAL_TRUNCATION, NORMAL_TRUNCATION)
        normal: NDArray[np.float64] = value * (1.0 + par["relative_std"] * z)
        return normal
    if kind == "lognormal":
        lognormal: NDArray[np.float64] = value * np.exp(par["relative_std"] * stats.norm.ppf(u))
        return lognormal
    raise ValueError(f"unknown distribution {kind!r}")  # pragma: no cover (schema)


def _nominal(table: dict[str, Any], key: str) -> float:
    """The table's ``key`` (0 when unset; NaN when invalid: the schema reported it)."""
    value = table.get(key, 0.0)
    return float(value) if isinstance(value, int | float) else math.nan


def ground_samples(data: dict[str, Any]) -> list[dict[str, Any]]:
    """The ``[ground]`` section of every sample (resolved data with both uncertainty tables).

    An ensemble gives its members, all of them when ``samples`` is at least their number,
    else ``samples`` of them drawn without replacement from ``seed``; parameters give
    ``samples`` grounds, the scenario's with each parameter drawn. Each section has the
    scenario's method and names and no uncertainty table of its own.
    """
    ground = data["ground"]
    asked = data["analysis"]["uncertainty"]
    spec = ground["uncertainty"]
    base = {k: v for k, v in ground.items() if k != "uncertainty"}
    n = int(asked["samples"])
    if spec.get("ensemble"):
        members = spec["ensemble"]
        order = np.arange(len(members))
        if n < len(members):
            order = np.sort(np.random.default_rng(asked["seed"]).permutation(len(members))[:n])
        return [_member_ground(base, members[int(i)]) for i in order]
    parameters = spec["parameters"]
    u = unit_draw(n, len(parameters), asked["seed"], asked["sampling"])
    grounds = [copy.deepcopy(base) for _ in range(n)]
    for j, par in enumerate(parameters):
        tables, _ = _targets(base, par["target"])
        key = par["target"].rsplit(".", 1)[1]
        for path, _ in tables:
            nominal = _nominal(_table_at(base, path), key)
            values = _quantile(par, u[:, j], nominal)
            for g, value in zip(grounds, values, strict=True):
                _table_at(g, path)[key] = float(value)
    return grounds


def _table_at(ground: dict[str, Any], path: str) -> Any:
    if path == "ground.halfspace":
        return ground["halfspace"]
    return ground["layers"][int(path[len("ground.layers[") : -1])]


def _member_ground(base: dict[str, Any], member: dict[str, Any]) -> dict[str, Any]:
    """One ensemble member as a ``[ground]`` section, with the scenario's method and the
    scenario's material names where the member's layer count matches."""
    out = {k: v for k, v in base.items() if k not in ("layers", "halfspace")}
    layers = [{k: v for k, v in layer.items()} for layer in member.get("layers") or []]
    names = [layer.get("name") for layer in base.get("layers") or []]
    if len(names) == len(layers):
        for layer, name in zip(layers, names, strict=True):
            if name:
                layer["name"] = name
    out["layers"] = layers
    out["halfspace"] = dict(member["halfspace"])
    if base["halfspace"].get("name"):
        out["halfspace"]["name"] = base["halfspace"]["name"]
    return out


def sample_data(data: dict[str, Any], ground: dict[str, Any]) -> dict[str, Any]:
    """The scenario data of one sample: ``data`` with ``ground`` and no uncertainty, no map
    (a sample answers at the receivers only)."""
    out = copy.deepcopy({k: v for k, v in data.items() if k != "ground"})
    out["ground"] = copy.deepcopy(ground)
    out["analysis"].pop("uncertainty", None)
    if isinstance(out.get("outputs"), dict):
        out["outputs"].pop("map", None)
    return out
