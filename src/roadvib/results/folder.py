"""Reading a result folder back: ``results.json`` and ``data.npz``, checked before use.

``roadvib report DIR`` (and any reader of a folder) gets either the document and its arrays
or a :class:`ResultsFolderError` that names the file and what is wrong with it: a foreign
schema version, truncated or empty JSON, a document that is not roadvib's, a damaged
``data.npz``. Nothing here writes.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.results.document import RESULTS_SCHEMA

__all__ = ["ResultsFolderError", "read_arrays", "read_document", "read_tool_document"]


class ResultsFolderError(ValueError):
    """A result folder that cannot be read (exit 2 on the command line)."""


def read_document(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The results document of ``folder`` (``results.json``), its schema checked.

    Raises
    ------
    ResultsFolderError
        The file is missing, is not JSON (truncated, empty, binary), is not a roadvib
        results document, or was written by a roadvib of another schema.
    """
    folder = Path(folder)
    path = folder / "results.json"
    if not path.is_file():
        raise ResultsFolderError(f"{path} not found: is {folder} a roadvib result folder?")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ResultsFolderError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    if not text.strip():
        raise ResultsFolderError(f"{path} is empty")
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ResultsFolderError(
            f"{path}: not valid JSON at line {exc.lineno}, column {exc.colno} ({exc.msg}); "
            "truncated? run the scenario again"
        ) from None
    if not isinstance(doc, dict) or "schema" not in doc:
        raise ResultsFolderError(f"{path} is not a roadvib results document (no 'schema')")
    schema = doc["schema"]
    if schema != RESULTS_SCHEMA:
        raise ResultsFolderError(
            f"{path} was written by another roadvib: schema {schema!r}; this one "
            f"({doc.get('roadvib_version', 'unknown version')} wrote it) reads {RESULTS_SCHEMA!r}"
            if isinstance(schema, str) and schema.startswith("roadvib-results/")
            else f"{path} is not a roadvib results document (schema {schema!r})"
        )
    if not isinstance(doc.get("scenarios"), list):
        raise ResultsFolderError(f"{path}: 'scenarios' is missing or not a list")
    return doc


def read_tool_document(
    folder: str | os.PathLike[str], name: str, schema: str, kind: str, command: str
) -> dict[str, Any]:
    """The JSON document ``folder/name`` that ``roadvib <command>`` writes into a ``kind``
    folder (a design's ``design.json``, a calibration's ``calibration.json``), its schema
    checked.

    Raises
    ------
    ResultsFolderError
        The file is missing or not JSON, or was written by a roadvib of another schema.
    """
    path = Path(folder) / name
    try:
        doc: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResultsFolderError(f"{path} not found: is {folder} a {kind} folder?") from None
    except (OSError, ValueError) as exc:
        raise ResultsFolderError(f"{path} cannot be read as JSON: {exc}") from None
    found = doc.get("schema") if isinstance(doc, dict) else None
    if found != schema:
        raise ResultsFolderError(
            f"{path} is schema {found!r}, this roadvib reads {schema!r}: run roadvib "
            f"{command} again to write it"
        )
    return doc


def read_arrays(folder: str | os.PathLike[str]) -> dict[str, npt.NDArray[Any]]:
    """The saved arrays of ``folder`` (``data.npz``), loaded into memory.

    Raises
    ------
    ResultsFolderError
        The file is missing, truncated or not an npz archive.
    """
    path = Path(folder) / "data.npz"
    if not path.is_file():
        raise ResultsFolderError(f"{path} not found: the folder has no saved arrays")
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise ResultsFolderError(f"{path} cannot be read ({exc}): damaged or truncated") from None
