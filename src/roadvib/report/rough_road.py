"""The report's Rough road section: what the answer of the spectral path is.

On a rough road by spectra (``analysis.roughness_method = "spectral"``) the road is its
PSD and each number of a passage an expectation over Gaussian roads with its quantiles;
the road profile, the axle loads and the time histories of the report are the deterministic
part only (the smooth road and its features). This section says so first: the road's PSD
(its ISO 8608 class), the RMS dynamic axle load, the PPV's mean and 5/50/95 % quantiles of
one passage, and the statistic each verdict is judged on (the ``statistics`` block of each
case, :mod:`roadvib.results.statistics`).
"""

from __future__ import annotations

import html
from typing import Any

from roadvib.results import case_labels, case_rows

__all__ = ["rough_road_section", "spectral"]


def _e(value: object) -> str:
    return html.escape(str(value))


def spectral(doc: dict[str, Any]) -> bool:
    """Whether any case of the document is a rough road by spectra."""
    return any("statistics" in case for _, case in case_rows(doc))


def _psd_text(sc: dict[str, Any], stats: dict[str, Any]) -> str:
    roughness = stats["roughness"]
    base = (sc.get("inputs") or {}).get("road", {}).get("base", {})
    name = f"ISO 8608 class {base['road_class']}" if base.get("road_class") else "the PSD"
    if roughness.get("tabulated"):
        name = "the measured profile's PSD (tabulated)"
    low, high = roughness["band_cycles_per_m"]
    rms = base.get("psd", {}).get("rms_elevation_m")
    rms_text = f", RMS elevation {1e3 * rms:.3g} mm" if rms else ""
    return (
        f"{name}: G_d(n) = G_d(n0) (n / n0)^-w with G_d(n0) = {roughness['gd_n0_m3']:.4g} m³ "
        f"at n0 = 0.1 cycles/m, w = {roughness['waviness']:g}, on {low:.3g} to {high:.3g} "
        f"cycles/m{rms_text}"
    )


def rough_road_section(doc: dict[str, Any]) -> list[str]:
    """The Rough road section ([] when no case is spectral)."""
    if not spectral(doc):
        return []
    roads, cells, statistic = [], [], ""
    for label, (sc, case) in zip(case_labels(doc), case_rows(doc), strict=True):
        stats = case.get("statistics")
        if not stats:
            continue
        text = _psd_text(sc, stats)
        if text not in roads:
            roads.append(text)
        statistic = stats.get("verdict_statistic", statistic)
        rms = ", ".join(f"{v / 1e3:.2f}" for v in stats.get("rms_dynamic_axle_load_n", []))
        receivers = stats["receivers"]
        for n, rec in enumerate(receivers):
            ppv = rec["ppv_m_s"]
            row = []
            if n == 0:
                span = len(receivers)
                row += [
                    f'<td rowspan="{span}">{_e(label)}</td>',
                    f'<td rowspan="{span}" class="num">{rms or "–"}</td>',
                ]
            row.append(f"<td>{_e(rec['name'])}</td>")
            row += [
                f'<td class="num">{1e3 * ppv[q]:.3g}</td>' for q in ("mean", "p05", "p50", "p95")
            ]
            cells.append("<tr>" + "".join(row) + "</tr>")
    header = ["case", "RMS dynamic axle loads [kN]", "receiver", "PPV expected [mm/s]"]
    header += ["PPV p05 [mm/s]", "PPV p50 [mm/s]", "PPV p95 [mm/s]"]
    return [
        '<h2 id="rough-road">Rough road: the expected passage</h2>',
        f"<p>The road is its roughness spectrum, not one profile: {_e('; '.join(roads))}. "
        "Each number of a passage is its expectation over Gaussian roads of this spectrum, "
        "and the PPV of one passage lies between its 5 and 95 % quantiles nine times in "
        "ten.</p>",
        '<table id="rough-road-table"><tr>' + "".join(f"<th>{h}</th>" for h in header) + "</tr>",
        *cells,
        "</table>",
        f'<p class="note">Verdicts: {_e(statistic)}. The road profile, the axle loads and '
        "the time histories shown below are the deterministic part only (the smooth road "
        "and its features): their peaks are not the PPV of the rough road, and a flat road "
        "shows its static loads alone.</p>",
    ]
