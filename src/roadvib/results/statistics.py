"""What the stochastic path writes into ``results.json``: a spectral case's ``statistics``
block (``docs/results.md``; the ``traffic`` block is :mod:`roadvib.reception.exposure`'s)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.reception import metrics
from roadvib.stochastic import contact_force_std

__all__ = ["VERDICT_STATISTIC", "format_quantiles", "ppv_quantiles", "statistics_entry"]

#: On which statistic of the passage the verdicts of the spectral path are judged.
VERDICT_STATISTIC = (
    "one pass: the expected value over Gaussian roads of the PSD (PPV, a_w,max, VDV, the "
    "FTA level); a day of traffic: BS 6472-1 on the period's expected VDV, UNI 9614 on "
    "mean + 1.8 σ of the period's event maxima drawn per class, FTA's count from the drawn "
    "levels; the PPV's 5/50/95 % quantiles of one passage are given beside its mean"
)


def _quantiles(ppv: Mapping[str, Any]) -> dict[str, float]:
    return {q: float(ppv[q]) for q in ("mean", "p05", "p50", "p95")}


def _rms_dynamic_loads(sc: Any, case: Any) -> list[float | None]:
    """The standard deviation of each contact point's dynamic force on the rough road [N]
    (:func:`roadvib.stochastic.contact_force_std`): axles, or wheels of a car that rolls."""
    run = next(
        (
            r
            for r in sc.runs
            if r.vehicle_index == case.vehicle_index and abs(r.speed - case.speed) < 1e-9
        ),
        None,
    )
    if run is None:
        return []
    return _jsonable(contact_force_std(run.vehicle, sc.roughness, run.speed))


def _jsonable(values: npt.ArrayLike) -> list[float | None]:
    return [None if not np.isfinite(v) else float(v) for v in np.ravel(values)]


def statistics_entry(sc: Any, case: Any) -> dict[str, Any]:
    """The ``statistics`` block of a spectral case: what the expectations under the usual
    keys come from, and the quantiles of the passage (PPV, band levels) per receiver."""
    stats = getattr(case, "statistics", None)
    if stats is None:
        return {}
    duration = stats.bands[0]["duration_s"]

    def level(energy: npt.ArrayLike) -> npt.NDArray[np.float64]:
        with np.errstate(divide="ignore"):
            return metrics.velocity_level(np.sqrt(np.asarray(energy) / duration))

    psd = sc.roughness
    buildings = {b.receiver: b for b in getattr(case, "buildings", [])}
    receivers: list[dict[str, Any]] = []
    for k, name in enumerate(case.receiver_names):
        bands, ppv = stats.bands[k], stats.ppv[k]
        located: dict[str, Any] = {}
        if k in buildings and buildings[k].statistics is not None:
            b = buildings[k]
            located["locations"] = [
                {"name": loc.name, "ppv_m_s": _quantiles(b.statistics.ppv[j])}
                for j, loc in enumerate(b.building.locations)
            ]
        receivers.append(
            {
                "name": name,
                "ppv_m_s": _quantiles(ppv),
                **located,
                "band_level_db_re_1e-9_m_s": {
                    "p05": _jsonable(level(bands["p05"])),
                    "p95": _jsonable(level(bands["p95"])),
                },
                "band_energy_m2_s": {
                    "p05": _jsonable(bands["p05"]),
                    "p95": _jsonable(bands["p95"]),
                },
            }
        )
    return {
        "statistics": {
            "method": "spectral",
            "meaning": (
                "expectations over Gaussian roads of the stated PSD: ppv_m_s the expected "
                "PPV, band levels the levels of the expected band energy over the record of "
                f"{duration:g} s, the time histories the deterministic part (smooth road "
                "and its features); quantiles of one passage below"
            ),
            "roughness": {
                "gd_n0_m3": float(psd.gd_n0),
                "waviness": float(psd.waviness),
                "band_cycles_per_m": [float(v) for v in psd.band],
                "tabulated": psd.table is not None,
            },
            "peak_method": "counted over 1000 seeded Gaussian draws of the passage "
            "(statistics.sampled_peak_distribution)",
            "rms_dynamic_axle_load_n": _rms_dynamic_loads(sc, case),
            "verdict_statistic": VERDICT_STATISTIC,
            "deterministic_part": "the time histories, the road profile and the axle loads "
            "of the report are the deterministic part only (the smooth road and its "
            "features); the roughness enters as its PSD",
            "receivers": receivers,
        }
    }


def ppv_quantiles(
    case: Mapping[str, Any], receiver: int, location: int | None = None
) -> dict[str, float] | None:
    """The PPV's mean and 5/50/95 % quantiles of one passage [m/s] at a receiver (or a
    location of its building) of a spectral case (its ``statistics`` block); None
    otherwise."""
    stats = case.get("statistics")
    if not stats:
        return None
    entry: dict[str, Any] = stats["receivers"][receiver]
    if location is not None:
        located = entry.get("locations")
        at: dict[str, float] | None = located[location]["ppv_m_s"] if located else None
        return at
    quantiles: dict[str, float] = entry["ppv_m_s"]
    return quantiles


def format_quantiles(q: Mapping[str, float] | None) -> str:
    """``"0.81 / 1.1 / 1.6"``: the PPV's p05 / p50 / p95 [mm/s] ('–' without)."""
    if not q:
        return "–"
    return " / ".join(f"{1e3 * q[k]:.3g}" for k in ("p05", "p50", "p95"))
