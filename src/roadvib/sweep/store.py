"""The per-case record store of a sweep: ``DIR/cases/<case_id>.json``.

A case id is the content address of the resolved scenario and the roadvib version, so a
record found under it is the result of exactly that case; only finished (``status = "ok"``)
records are stored and read back, so a failed case is retried by the next run. Records are
written atomically (a temporary file in the same folder, then :func:`os.replace`), so an
interrupted sweep leaves whole records or none.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from roadvib import __version__, atomic

__all__ = ["CASE_SCHEMA", "CaseStore", "case_id", "read_record"]

#: Schema of the per-case records in ``DIR/cases/``.
CASE_SCHEMA = "roadvib-sweep-case/1"


def case_id(data: Mapping[str, Any], source: Path | None = None) -> str:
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


def read_record(path: Path) -> dict[str, Any] | None:
    """The finished record stored at ``path``; None if it is missing, unreadable, of another
    schema or not finished."""
    try:
        record: dict[str, Any] = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if record.get("schema") != CASE_SCHEMA or record.get("status") != "ok":
        return None
    return record


class CaseStore:
    """The folder ``output/cases`` of finished case records, keyed by case id (created)."""

    def __init__(self, output: str | os.PathLike[str]) -> None:
        self.folder = Path(output) / "cases"
        self.folder.mkdir(parents=True, exist_ok=True)

    def path(self, cid: str) -> Path:
        """Where the record of case ``cid`` is kept."""
        return self.folder / f"{cid}.json"

    def finished(self, case_ids: Iterable[str]) -> dict[str, dict[str, Any]]:
        """Case id -> record of the cases among ``case_ids`` finished before."""
        records: dict[str, dict[str, Any]] = {}
        for cid in case_ids:
            record = read_record(self.path(cid))
            if record is not None:
                records[cid] = record
        return records

    def put(self, cid: str, record: Mapping[str, Any]) -> None:
        """Store a finished record atomically (NaN allowed, as the results document)."""
        atomic.write_text(self.path(cid), json.dumps(record, allow_nan=True))
