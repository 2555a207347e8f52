"""Atomic output: a reader (or a failed run) sees the old file or folder, or the whole new
one, never a part. The one scheme used by every writer of the project (result folders,
sweep records and tables, rebuilt reports).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["replace_file", "staged_directory", "write_bytes", "write_text"]


@contextlib.contextmanager
def replace_file(path):
    """Write a file through a temporary path in the same folder (``with replace_file(p) as
    tmp: ...``); on success it replaces ``path`` in one rename, on failure it is removed."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path, text: str, *, newline: str | None = None) -> None:
    """Write ``text`` to ``path`` atomically (:func:`replace_file`)."""
    with replace_file(path) as tmp, open(tmp, "w", newline=newline) as fh:
        fh.write(text)


def write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`replace_file`)."""
    with replace_file(path) as tmp:
        tmp.write_bytes(data)


@contextlib.contextmanager
def staged_directory(output):
    """Fill a staging folder beside ``output`` (``with staged_directory(out) as staging:``);
    on success it takes ``output``'s place (an existing ``output`` is replaced), on failure
    it is removed and ``output`` is left as it was."""
    output = Path(output)
    output.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{output.name}.", dir=output.parent))
    try:
        yield staging
        if output.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{output.name}.old.", dir=output.parent))
            os.replace(output, trash / output.name)
            os.replace(staging, output)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(staging, output)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
