"""The results of a run: the ``results.json`` document, the saved arrays and tables, and
the terminal tables (schema ``roadvib-results/1``, documented in ``docs/results.md``).

Everything here reads :class:`roadvib.runner.CaseResult` objects or the document; nothing
runs physics. :data:`RECEIVER_SCALARS` is the list of per-receiver numbers that the sweep
table copies too.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from roadvib import __version__, metrics

__all__ = [
    "RECEIVER_SCALARS",
    "RESULTS_SCHEMA",
    "arrays_of",
    "band_table",
    "case_labels",
    "case_rows",
    "comparison_table",
    "format_table",
    "generation_table",
    "results_document",
    "save_arrays",
    "save_axle_loads",
    "save_time_histories",
    "summary_table",
]

RESULTS_SCHEMA = "roadvib-results/1"
#: The scalar numbers of each receiver in ``results.json`` (SI units, plus PPV in mm/s).
RECEIVER_SCALARS = (
    "ppv_m_s",
    "ppv_mm_s",
    "peak_displacement_m",
    "dominant_frequency_hz",
    "building_band_velocity_m_s",
    "wm_event_maximum_m_s2",
    "vdv_wb_m_s175",
    "fta_level_vdb",
)


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def results_document(scenarios, all_cases) -> dict:
    """The ``results.json`` document (schema ``roadvib-results/1``)."""
    doc = {"schema": RESULTS_SCHEMA, "roadvib_version": __version__, "scenarios": []}
    for index, (sc, cases) in enumerate(zip(scenarios, all_cases, strict=True)):
        entry = {
            "index": index,
            "title": sc.title,
            "source": str(sc.source) if sc.source else None,
            "ground_method": sc.data["ground"]["method"],
            "resolved_scenario": f"scenario-{index}.resolved.toml",
            "cases": [],
        }
        for case in cases:
            m = case.metrics
            receivers = []
            for k, name in enumerate(case.receiver_names):
                x, y = case.motion.receivers[k]
                receivers.append(
                    {
                        "name": name,
                        "x_m": float(x),
                        "y_m": float(y),
                        "ppv_m_s": float(m["ppv_m_s"][k]),
                        "ppv_mm_s": float(m["ppv_m_s"][k]) * 1e3,
                        "peak_displacement_m": float(m["peak_displacement_m"][k]),
                        "dominant_frequency_hz": float(m["dominant_frequency_hz"][k]),
                        "dominant_frequency_method": m["dominant_frequency_method"][k],
                        "band_nominal_hz": _jsonable(m["band_nominal_hz"]),
                        "band_velocity_m_s": _jsonable(m["band_velocity_m_s"][k]),
                        "band_level_db_re_1e-9_m_s": _jsonable(m["band_level_db"][k]),
                        "building_band_velocity_m_s": float(m["building_band_velocity_m_s"][k]),
                        "wm_event_maximum_m_s2": float(m["wm_event_maximum_m_s2"][k]),
                        "vdv_wb_m_s175": float(m["vdv_wb_m_s175"][k]),
                        "fta_level_vdb": float(m["fta_level_vdb"][k]),
                        "assessments": [
                            {
                                "standard": a.standard,
                                "edition": a.edition,
                                "quantity": a.quantity,
                                "value": a.value,
                                "limit": a.limit,
                                "unit": a.unit,
                                "ratio": a.ratio,
                                "verdict": a.verdict,
                                "explanation": a.explanation,
                            }
                            for a in case.assessments[k]
                        ],
                    }
                )
            line_ppv = metrics.ppv(case.distance_line) if case.distance_line is not None else []
            entry["cases"].append(
                {
                    "road": case.road,
                    "vehicle": case.vehicle,
                    "speed_m_s": case.speed,
                    "static_axle_load_n": _jsonable(case.loads.static_force),
                    "peak_dynamic_axle_load_n": _jsonable(case.loads.peak_dynamic_force),
                    "receivers": receivers,
                    "ppv_against_distance": {
                        "distance_m": list(sc.data["analysis"]["distance_line"]),
                        "ppv_m_s": _jsonable(line_ppv),
                    },
                }
            )
        doc["scenarios"].append(entry)
    return doc


def save_arrays(path: Path, all_cases) -> None:
    np.savez_compressed(path, **arrays_of(all_cases))


def save_axle_loads(path: Path, all_cases) -> None:
    """Axle positions [m] and contact forces [N] of every case, as a tidy table."""
    with open(path, "w") as fh:
        fh.write("scenario,road,vehicle,speed_m_s,axle,time_s,position_m,force_n\n")
        for s, cases in enumerate(all_cases):
            for case in cases:
                loads = case.loads
                for j in range(loads.n_axles):
                    prefix = f"{s},{case.road},{case.vehicle},{case.speed:g},{j + 1}"
                    block = np.column_stack([loads.time, loads.position[j], loads.force[j]])
                    fh.write(
                        "\n".join(prefix + "," + ",".join(f"{v:.7g}" for v in row) for row in block)
                        + "\n"
                    )


def save_time_histories(folder: Path, fmt: str, all_cases) -> None:
    if fmt == "none":
        return
    if fmt == "npz":
        save_arrays(folder / "time_histories.npz", all_cases)
        return
    with open(folder / "time_histories.csv", "w") as fh:
        fh.write(
            "scenario,road,vehicle,speed_m_s,receiver,time_s,displacement_m,"
            "velocity_m_s,acceleration_m_s2\n"
        )
        for s, cases in enumerate(all_cases):
            for case in cases:
                m = case.motion
                for k, name in enumerate(case.receiver_names):
                    prefix = f"{s},{case.road},{case.vehicle},{case.speed:g},{name}"
                    block = np.column_stack(
                        [m.time, m.displacement[k], m.velocity[k], m.acceleration[k]]
                    )
                    lines = [prefix + "," + ",".join(f"{v:.7g}" for v in row) for row in block]
                    fh.write("\n".join(lines) + "\n")


def arrays_of(all_cases) -> dict:
    """The time histories of every case, keyed ``s{scenario}_c{case}_{name}`` (data.npz)."""
    out = {}
    for s, cases in enumerate(all_cases):
        for c, case in enumerate(cases):
            key = f"s{s}_c{c}"
            out[f"{key}_profile_x"] = case.profile.x
            out[f"{key}_profile_z"] = case.profile.z
            out[f"{key}_load_time"] = case.loads.time
            out[f"{key}_load_position"] = case.loads.position
            out[f"{key}_load_force"] = case.loads.force
            out[f"{key}_time"] = case.motion.time
            out[f"{key}_displacement"] = case.motion.displacement
            out[f"{key}_velocity"] = case.motion.velocity
            out[f"{key}_acceleration"] = case.motion.acceleration
    return out


# -- tables for the terminal ------------------------------------------------------------------
def case_rows(doc):
    for sc in doc["scenarios"]:
        for case in sc["cases"]:
            yield sc, case


def case_labels(doc) -> list[str]:
    """Short labels of the cases of a results document, in order: only what tells them
    apart (scenario title, road variant, vehicle, speed)."""
    rows = list(case_rows(doc))
    keys = [
        (sc["title"], case["road"], case["vehicle"], f"{case['speed_m_s']:g} m/s")
        for sc, case in rows
    ]
    varying = [len({k[i] for k in keys}) > 1 for i in range(4)]
    labels = []
    for key in keys:
        parts = [part for part, vary in zip(key, varying, strict=True) if vary]
        labels.append(" · ".join(parts) if parts else key[0])
    return labels


def generation_table(doc) -> str:
    """Static and peak dynamic axle loads per case [kN]."""
    rows = [("case", "static axle loads [kN]", "peak dynamic axle loads [kN]")]
    for label, (_, case) in zip(case_labels(doc), case_rows(doc), strict=True):
        rows.append(
            (
                label,
                " / ".join(f"{v / 1e3:.1f}" for v in case["static_axle_load_n"]),
                " / ".join(f"{v / 1e3:.1f}" for v in case["peak_dynamic_axle_load_n"]),
            )
        )
    return format_table(rows)


def band_table(doc) -> str:
    """1/3-octave velocity levels [dB re 1e-9 m/s]: a row per band, a column per case and
    receiver."""
    columns = []
    for label, (_, case) in zip(case_labels(doc), case_rows(doc), strict=True):
        for rec in case["receivers"]:
            columns.append((f"{label} {rec['name']}", rec))
    if not columns:
        return "(no cases)"
    bands = columns[0][1]["band_nominal_hz"]
    rows = [("band [Hz]", *[name for name, _ in columns])]
    for i, f in enumerate(bands):
        rows.append(
            (f"{f:g}", *[f"{rec['band_level_db_re_1e-9_m_s'][i]:.1f}" for _, rec in columns])
        )
    return format_table(rows)


def summary_table(doc) -> str:
    """PPV, dominant frequency and verdicts per case and receiver, as plain text."""
    rows = [("case", "receiver", "PPV [mm/s]", "f_dom [Hz]", "assessment")]
    for label, (_, case) in zip(case_labels(doc), case_rows(doc), strict=True):
        for rec in case["receivers"]:
            verdicts = "; ".join(
                f"{a['standard']}: {a['verdict']} ({a['ratio']:.3g})" for a in rec["assessments"]
            )
            rows.append(
                (
                    label,
                    rec["name"],
                    f"{rec['ppv_mm_s']:.3f}",
                    f"{rec['dominant_frequency_hz']:.3g}",
                    verdicts,
                )
            )
    return format_table(rows)


def comparison_table(doc) -> str:
    """PPV per receiver for each case side by side, and the 5–30 Hz band level difference
    of each case relative to the first [dB]."""
    cases = list(case_rows(doc))
    if not cases:
        return "(no cases)"
    names = [r["name"] for r in cases[0][1]["receivers"]]
    header = [
        "case",
        *[f"PPV {n} [mm/s]" for n in names],
        *[f"5-30 Hz {n} [dB re first]" for n in names],
    ]
    rows = [tuple(header)]
    reference = cases[0][1]["receivers"]
    for label, (_, case) in zip(case_labels(doc), cases, strict=True):
        ppvs = [f"{r['ppv_mm_s']:.3f}" for r in case["receivers"]]
        diffs = []
        for r, ref in zip(case["receivers"], reference, strict=False):
            a, b = r["building_band_velocity_m_s"], ref["building_band_velocity_m_s"]
            diffs.append(f"{20 * math.log10(a / b):+.1f}" if a > 0 and b > 0 else "n/a")
        rows.append((label, *ppvs, *diffs))
    return format_table(rows)


def format_table(rows) -> str:
    widths = [max(len(str(r[i])) for r in rows) for i in range(len(rows[0]))]
    lines = [
        "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
