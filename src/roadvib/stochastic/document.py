"""What the stochastic path writes into ``results.json``: a spectral case's ``statistics``
block and a scenario's ``traffic`` block (``docs/results.md``)."""

from __future__ import annotations

import numpy as np

from roadvib import metrics
from roadvib.scenario_checks import traffic_runs
from roadvib.stochastic.traffic import Flow, traffic_exposure

__all__ = ["statistics_entry", "traffic_entry"]


def _jsonable(values) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.ravel(values)]


def statistics_entry(sc, case) -> dict:
    """The ``statistics`` block of a spectral case: what the expectations under the usual
    keys come from, and the quantiles of the passage (PPV, band levels) per receiver."""
    stats = getattr(case, "statistics", None)
    if stats is None:
        return {}
    duration = stats.bands[0]["duration_s"]

    def level(energy):
        with np.errstate(divide="ignore"):
            return metrics.velocity_level(np.sqrt(np.asarray(energy) / duration))

    psd = sc.roughness
    receivers = []
    for k, name in enumerate(case.receiver_names):
        bands, ppv = stats.bands[k], stats.ppv[k]
        receivers.append(
            {
                "name": name,
                "ppv_m_s": {q: ppv[q] for q in ("mean", "p05", "p50", "p95")},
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
            "peak_method": "Rice up-crossings of a non-stationary Gaussian process with a "
            "deterministic mean, Poisson crossings",
            "receivers": receivers,
        }
    }


def traffic_entry(sc, cases) -> dict:
    """The ``traffic`` block of a scenario with ``traffic.flows``: per road, the long-term
    1/3-octave levels, RMS velocity and the period's VDV at each receiver (Campbell's
    theorem on the expected per-passage band energies and VDV⁴ of its cases); {} without
    flows."""
    spec = sc.data.get("traffic") or {}
    matched = [(f, run) for f, run, problem in traffic_runs(sc.data, sc.runs) if not problem]
    if not matched:
        return {}
    period = 3600.0 * spec["period_hours"]
    roads = []
    for road in dict.fromkeys(case.road for case in cases):
        flows = []
        for f, run in matched:
            case = next(
                c
                for c in cases
                if c.road == road
                and c.vehicle_index == run.vehicle_index
                and abs(c.speed - run.speed) < 1e-9
            )
            m = case.metrics
            flows.append(
                Flow(
                    case.label,
                    spec["flows"][f]["per_hour"],
                    m["band_energy_m2_s"],
                    np.asarray(m["vdv_wb_m_s175"]) ** 4,
                )
            )
        exposure = traffic_exposure(flows, m["band_nominal_hz"], period)
        roads.append(
            {
                "road": road,
                "flows": [{"case": fl.label, "per_hour": fl.per_hour} for fl in flows],
                "passages_in_period": exposure.passages,
                "receivers": [
                    {
                        "name": name,
                        "rms_velocity_m_s": float(exposure.rms_velocity_m_s[k]),
                        "band_level_db_re_1e-9_m_s": _jsonable(exposure.band_level_db[k]),
                        "vdv_wb_period_m_s175": float(exposure.vdv_m_s175[k]),
                    }
                    for k, name in enumerate(sc.receiver_names)
                ],
            }
        )
    return {
        "traffic": {
            "method": "Campbell's theorem: a Poisson stream of independent passages; "
            "VDV of the period from the passages' fourth powers (no overlap)",
            "period_s": period,
            "band_nominal_hz": _jsonable(m["band_nominal_hz"]),
            "roads": roads,
        }
    }
