"""The ``uncertainty`` block of results.json: quantiles and exceedance probabilities.

From the records of the sampled grounds (:mod:`roadvib.sweep.uncertainty`), per case and
receiver: the 5 %, 50 % and 95 % quantiles (``p05``, ``p50``, ``p95``; :func:`numpy.quantile`,
linear interpolation) of the PPV, the FTA level, the VDV, the UNI 9614 Wm event maximum and
every 1/3-octave band level, and for every verdict the quantiles of the judged value and
the probability of exceeding its limit (the share of samples that exceed, with its binomial
standard error sqrt(p (1 - p) / n)). The scenario's own computation (its nominal ground)
stands beside them as ``nominal``.

On the rough road's spectral path the samples' numbers are the road's expectations, so the
block's spread is the ground's; the road's own spread (the nominal ground's 5-95 %
quantiles of one passage, from :mod:`roadvib.stochastic`) is stored next to it as
``road_spread``: the two sources are kept apart, never mixed into one band.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from roadvib.reception.verdicts import Assessment
    from roadvib.results.document import Case
    from roadvib.scenario import Scenario

__all__ = ["QUANTILES", "exceedance", "quantiles", "uncertainty_block"]

#: The quantiles stored [-].
QUANTILES = {"p05": 0.05, "p50": 0.50, "p95": 0.95}


def quantiles(values: npt.ArrayLike) -> dict[str, Any]:
    """p05, p50 and p95 of ``values`` along the first axis (a float or a list each)."""
    a = np.asarray(values, float)
    out: dict[str, Any] = {}
    for name, q in QUANTILES.items():
        v = np.quantile(a, q, axis=0)
        out[name] = float(v) if np.ndim(v) == 0 else np.asarray(v).tolist()
    return out


def exceedance(exceeds: npt.ArrayLike) -> dict[str, float]:
    """The probability of exceeding [-] (share of samples) and its binomial standard error."""
    flags = np.asarray(exceeds, bool)
    n = flags.size
    p = float(flags.mean()) if n else math.nan
    return {"probability": p, "standard_error": math.sqrt(p * (1.0 - p) / n) if n else math.nan}


def _exceeds(v: dict[str, Any]) -> bool:
    if v["verdict"] in ("pass", "exceeds"):
        return bool(v["verdict"] == "exceeds")
    return bool(np.isfinite(v["ratio"]) and v["ratio"] > 1.0)


def _parameters(sc: Scenario) -> list[dict[str, Any]]:
    spec = sc.data["ground"]["uncertainty"]
    if spec.get("ensemble"):
        return [{"source": spec.get("source") or "ensemble", "members": len(spec["ensemble"])}]
    return [dict(p) for p in spec["parameters"]]


def _receiver_entry(
    name: str, k: int, base: Case, ok: list[dict[str, Any]], c: int
) -> dict[str, Any]:
    rows = [r["cases"][c] for r in ok]
    entry: dict[str, Any] = {"name": name}
    for key in ("ppv_m_s", "fta_level_vdb", "vdv_wb_m_s175", "wm_event_maximum_m_s2"):
        entry[key] = {
            **quantiles([row[key][k] for row in rows]),
            "nominal": float(np.asarray(base.metrics[key], float)[k]),
        }
    entry["band_nominal_hz"] = rows[0]["band_nominal_hz"]
    entry["band_level_db"] = {
        **quantiles([row["band_level_db"][k] for row in rows]),
        "nominal": np.asarray(base.metrics["band_level_db"], float)[k].tolist(),
    }
    judged = base.assessments[k] if k < len(base.assessments) else []
    entry["verdicts"] = [
        _verdict_entry(a, [row["verdicts"][k][j] for row in rows]) for j, a in enumerate(judged)
    ]
    # a building at this receiver: its verdicts at the foundation and floors instead
    for b, building in enumerate(base.buildings):
        if building.receiver != k:
            continue
        entry["building_locations"] = [
            {
                "name": loc.name,
                "verdicts": [
                    _verdict_entry(
                        a, [row["buildings"][b]["locations"][n]["verdicts"][j] for row in rows]
                    )
                    for j, a in enumerate(building.assessments[n])
                ],
            }
            for n, loc in enumerate(building.building.locations)
        ]
    return entry


def _verdict_entry(a: Assessment, judged: list[dict[str, Any]]) -> dict[str, Any]:
    """One verdict over the samples: the nominal Assessment ``a`` and the samples' numbers."""
    return {
        "key": a.key,
        "standard": a.standard,
        "quantity": str(a.quantity),
        "unit": a.unit,
        "nominal_value": float(a.value),
        "nominal_limit": float(a.limit),
        "nominal_verdict": str(a.verdict),
        "value": quantiles([v["value"] for v in judged]),
        "limit": quantiles([v["limit"] for v in judged]),
        "exceeds": exceedance([_exceeds(v) for v in judged]),
    }


def _road_spread(base: Case, k: int) -> dict[str, float] | None:
    """The road's 5-95 % band of the PPV at receiver ``k`` on the nominal ground (spectral
    path), or None."""
    stats = getattr(base, "statistics", None)
    if stats is None:
        return None
    law = stats.ppv[k]
    out = {name: float(law[name]) for name in QUANTILES if name in law}
    out["mean"] = float(law["mean"])
    return out


def uncertainty_block(
    sc: Scenario, cases: Sequence[Case], records: list[dict[str, Any]]
) -> dict[str, Any]:
    """The ``uncertainty`` entry of a scenario in results.json.

    Parameters
    ----------
    sc : roadvib.scenario.Scenario
        With ``analysis.uncertainty`` and ``[ground.uncertainty]``.
    cases : list of roadvib.runner.CaseResult
        The scenario's computed cases (the nominal ground), in the runner's order.
    records : list of dict
        The samples' records (:func:`roadvib.sweep.uncertainty.run_sample`).
    """
    asked = sc.data["analysis"]["uncertainty"]
    ok = [r for r in records if r["status"] == "ok"]
    block: dict[str, Any] = {
        "samples": len(records),
        "samples_ok": len(ok),
        "seed": asked["seed"],
        "sampling": asked["sampling"],
        "workers": asked["workers"],
        "frequency_step": asked["frequency_step"],
        "source": "ensemble" if sc.data["ground"]["uncertainty"].get("ensemble") else "parameters",
        "parameters": _parameters(sc),
        "failed": [{"index": r["index"], "error": r["error"]} for r in records if r not in ok],
        "warnings": sorted({w for r in records for w in r.get("warnings", [])}),
        "cases": [],
    }
    if not ok:
        return block
    for c, base in enumerate(cases):
        receivers = []
        for k, name in enumerate(base.receiver_names):
            entry = _receiver_entry(name, k, base, ok, c)
            spread = _road_spread(base, k)
            if spread is not None:
                entry["road_spread_ppv_m_s"] = spread
            receivers.append(entry)
        block["cases"].append(
            {
                "road": base.road,
                "vehicle": base.vehicle,
                "speed_m_s": base.speed,
                "receivers": receivers,
            }
        )
    return block
