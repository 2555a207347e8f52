"""The tidy table of a sweep: one row per case × run × receiver, as ``DIR/cases.csv`` and,
with pyarrow, ``DIR/cases.parquet``."""

from __future__ import annotations

import csv
import logging
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from roadvib import atomic
from roadvib.results import RECEIVER_SCALARS
from roadvib.sweep.spec import Sweep

__all__ = ["METRICS", "case_rows", "standard_column", "write_csv", "write_parquet", "write_table"]

# the package's logger, as before the package was split (messages name ``roadvib.sweep``)
logger = logging.getLogger("roadvib.sweep")

#: Receiver metrics copied into each row (SI units, as in ``results.json``).
METRICS = RECEIVER_SCALARS


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")


def standard_column(assessment: Mapping[str, Any], asked: str = "") -> str:
    """The column stem of an assessment of ``results.json``: the scenario's name of the
    standard (``din4150_3``). A record written before results carried it gives ``asked``
    (the scenario's name at the assessment's place in ``assessment.standards``) or, without
    it, the slug of the standard's title (``din_4150_3``)."""
    return assessment.get("key") or asked or _slug(assessment["standard"])


def case_rows(sweep: Sweep, records: Mapping[str, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The tidy table: one row per case × run × receiver (and location of a receiver that
    is a building: ``receiver`` "house · floor 1").

    A run is one road variant × vehicle × speed of the case's scenario (``run`` numbers them
    within the case); a failed or missing case has one row with its ``error``. Columns: the
    case's indices and id, the parameter values (by key path), the receiver metrics in SI,
    1/3-octave band levels ``band_<f>hz_db`` [dB re 1e-9 m/s] and the verdicts
    ``<standard>_verdict`` with their ``<standard>_ratio`` (value over limit, empty for a
    standard with no limit), ``<standard>`` named as in the scenario's
    ``assessment.standards`` (``din4150_3``). ``warnings``: what the library warned while
    the case ran, then the warnings of this run (a lift-off, ...).
    """
    rows: list[dict[str, Any]] = []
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
        # records written before the assessments carried their scenario name: one per
        # name of assessment.standards, in order
        asked = record.get("scenario", {}).get("assessment", {}).get("standards", [])
        for run, sc_case in enumerate(record["document"]["scenarios"][0]["cases"]):
            messages = [w.get("message", "") for w in sc_case.get("warnings", [])]
            tail = {
                "elapsed_s": record.get("elapsed_s"),
                "warnings": " | ".join([*record.get("warnings", []), *messages]),
            }
            for rec, place in _places(sc_case["receivers"]):
                row = {
                    **head,
                    "run": run,
                    "road": sc_case["road"],
                    "vehicle": sc_case["vehicle"],
                    "speed_m_s": sc_case["speed_m_s"],
                    "receiver": place,
                    "x_m": rec["x_m"],
                    "y_m": rec["y_m"],
                }
                row.update({k: rec[k] for k in METRICS})
                for f, level in zip(
                    rec["band_nominal_hz"], rec["band_level_db_re_1e-9_m_s"], strict=True
                ):
                    row[f"band_{f:g}hz_db"] = level
                n = len(rec["assessments"])
                names = asked if len(asked) == n else [""] * n
                for a, name in zip(rec["assessments"], names, strict=True):
                    column = standard_column(a, name)
                    row[f"{column}_verdict"] = a["verdict"]
                    row[f"{column}_ratio"] = a["ratio"]
                row.update(tail)
                rows.append(row)
    return rows


def _places(receivers: list[dict[str, Any]]) -> list[tuple[dict[str, Any], str]]:
    """(entry, name) of every receiver of a case and, after a receiver that is a building,
    each location of it (``"house · floor 1"``, at the receiver's x, y)."""
    out = []
    for rec in receivers:
        out.append((rec, rec["name"]))
        for loc in rec.get("building", {}).get("locations", []):
            out.append(
                ({**loc, "x_m": rec["x_m"], "y_m": rec["y_m"]}, f"{rec['name']} · {loc['name']}")
            )
    return out


def _columns(rows: list[dict[str, Any]]) -> list[str]:
    columns: dict[str, None] = {}
    for row in rows:
        columns.update(dict.fromkeys(row))
    return list(columns)


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def write_csv(rows: list[dict[str, Any]], columns: list[str], path: Path) -> None:
    """The rows as CSV (floats round-trip, None empty), replacing ``path`` atomically."""
    with atomic.replace_file(path) as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_cell(row.get(k)) for k in columns])


def write_parquet(rows: list[dict[str, Any]], columns: list[str], path: Path) -> None:
    """The rows as Parquet where pyarrow is installed (a column mixing kinds as strings)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        logger.info("pyarrow is not installed: no %s (pip install 'roadvib[parquet]')", path.name)
        return
    data: dict[str, list[Any]] = {}
    for k in columns:
        values = [row.get(k) for row in rows]
        kinds = {type(v) for v in values if v is not None}
        if kinds <= {int, float} and float in kinds:
            values = [None if v is None else float(v) for v in values]
        elif len(kinds) > 1:
            values = [None if v is None else str(v) for v in values]
        data[k] = values
    with atomic.replace_file(path) as tmp:
        pq.write_table(pa.table(data), tmp)


def write_table(rows: list[dict[str, Any]], output: Path) -> None:
    """``output/cases.csv`` and (with pyarrow) ``output/cases.parquet``, columns in order of
    first appearance."""
    columns = _columns(rows)
    write_csv(rows, columns, output / "cases.csv")
    write_parquet(rows, columns, output / "cases.parquet")
