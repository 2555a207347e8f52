"""Atomic output: a reader (or a failed run) sees the old file or folder, or the whole new
one, never a part. The one scheme used by every writer of the project (result folders,
sweep records and tables, rebuilt reports).

A result folder ``DIR`` is written in three steps (``docs/results.md``, "Output folders"):

1. :func:`claim` before anything is computed: ``DIR`` must be absent, an empty folder, or
   (with ``force``) a folder roadvib wrote (:func:`is_roadvib_folder`); never ``.``, a
   folder that holds the current one, or a file. A lock file beside ``DIR`` keeps a second
   roadvib from writing into it at the same time, and creating it tests that the parent is
   writable. Staging folders left by dead processes are removed (an old ``DIR`` that a
   killed run had moved aside is put back).
2. :meth:`Claim.staging`: the results are written into a hidden staging folder beside ``DIR``.
3. On success the staging folder takes ``DIR``'s place, with SIGINT and SIGTERM held back
   between moving the old ``DIR`` aside and moving the new one in, and only if ``DIR`` is
   still what was claimed: a folder changed meanwhile (a user's file added) is left as it
   is, and the new results are kept beside it under a visible name.

Files and folders get the user's umask (colleagues on a shared drive can open them).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import signal
import socket
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = [
    "Claim",
    "OutputFolderError",
    "claim",
    "is_roadvib_folder",
    "rebuild_report",
    "replace_file",
    "staged_directory",
    "write_bytes",
    "write_text",
]

#: The files that mark a folder as roadvib's own: a run's, a design's, a sweep's.
MARKERS = {
    "results.json": "roadvib-results/",
    "design.json": "roadvib-design/",
    "calibration.json": "roadvib-calibration/",
}
#: A sweep folder: its resolved file and its store of case records.
SWEEP_MARKERS = ("sweep.resolved.toml", "cases")
#: The hidden names beside DIR: ``.DIR.roadvib-lock``, ``.DIR.roadvib-staging-PID-xxxx``,
#: ``.DIR.roadvib-old-PID-xxxx``.
#: A path as the writers take it: a string or a path-like object.
StrPath = str | os.PathLike[str]

_HIDDEN = re.compile(r"^\.(?P<name>.+)\.roadvib-(?P<kind>staging|old)-(?P<pid>\d+)-[^/]+$")


class OutputFolderError(FileExistsError):
    """An output folder roadvib may not write (a ``FileExistsError``: exit 2 on the CLI)."""


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _open_to_group(path: Path, directory: bool) -> None:
    """Give ``path`` the permissions the user's umask gives new files (mkstemp and mkdtemp
    make them private: 0600 and 0700)."""
    os.chmod(path, (0o777 if directory else 0o666) & ~_umask())


@contextlib.contextmanager
def replace_file(path: StrPath) -> Iterator[Path]:
    """Write a file through a temporary path in the same folder (``with replace_file(p) as
    tmp: ...``); on success it replaces ``path`` in one rename, on failure it is removed."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        _open_to_group(Path(tmp), directory=False)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: StrPath, text: str, *, newline: str | None = None) -> None:
    """Write ``text`` to ``path`` atomically (:func:`replace_file`)."""
    with replace_file(path) as tmp, open(tmp, "w", newline=newline) as fh:
        fh.write(text)


def write_bytes(path: StrPath, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (:func:`replace_file`)."""
    with replace_file(path) as tmp:
        tmp.write_bytes(data)


def is_roadvib_folder(path: StrPath) -> bool:
    """Whether ``path`` is a folder that roadvib wrote: a ``results.json`` or ``design.json``
    of roadvib's schema, or a sweep folder (its ``sweep.resolved.toml`` or ``cases/``)."""
    path = Path(path)
    if not path.is_dir():
        return False
    for name, prefix in MARKERS.items():
        marker = path / name
        if marker.is_file():
            try:
                with open(marker, encoding="utf-8") as fh:
                    head = fh.read(4096)
            except (OSError, UnicodeDecodeError):
                continue
            if re.search(rf'"schema"\s*:\s*"{re.escape(prefix)}', head):
                return True
    return any((path / m).exists() for m in SWEEP_MARKERS)


def _refusal(output: Path, force: bool) -> str | None:
    """Why ``output`` may not be written, or None."""
    here = Path.cwd().resolve()
    target = output.resolve()
    if target == here or target in here.parents:
        return f"{output} is the current folder or holds it: choose a new folder for the results"
    if output.is_symlink() or (output.exists() and not output.is_dir()):
        return f"{output} is a file, not a folder: choose a folder for the results"
    parent = output.parent
    if parent.exists() and not parent.is_dir():
        return f"{parent} is a file: the results folder {output.name!r} cannot be made in it"
    if not output.exists() or not any(output.iterdir()):
        return None
    if not is_roadvib_folder(output):
        return (
            f"{output} is not empty and is not a roadvib result folder (no results.json, "
            "design.json or sweep store of roadvib's): roadvib replaces only its own folders; "
            "choose another folder or empty it"
        )
    if not force:
        return f"{output} exists; choose another folder or use --force"
    return None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    return True


def _remove_stale(parent: Path, name: str) -> None:
    """Remove the staging folders of dead roadvib processes beside ``name``; put back an old
    ``name`` that a killed run had moved aside and not replaced."""
    if not parent.is_dir():
        return
    for entry in parent.iterdir():
        m = _HIDDEN.match(entry.name)
        if not m or _alive(int(m["pid"])):
            continue
        if m["kind"] == "old" and m["name"] == name and not (parent / name).exists():
            kept = entry / name
            if kept.exists():
                os.replace(kept, parent / name)
        shutil.rmtree(entry, ignore_errors=True)


def _fingerprint(path: Path) -> tuple[tuple[str, int, int], ...] | None:
    """What a folder holds (names, sizes, modification times), to see it changed."""
    if not path.exists():
        return None
    items = []
    for root, dirs, files in os.walk(path):
        dirs.sort()
        for f in sorted(files):
            p = Path(root, f)
            with contextlib.suppress(OSError):
                st = p.stat()
                items.append((str(p.relative_to(path)), st.st_size, st.st_mtime_ns))
    return tuple(items)


@dataclass
class Claim:
    """The right of this process to write the folder ``output`` (made by :func:`claim`)."""

    output: Path
    lock: Path
    state: tuple[tuple[str, int, int], ...] | None
    released: bool = False

    @contextlib.contextmanager
    def staging(self) -> Iterator[Path]:
        """A staging folder to fill; on success it takes ``output``'s place (see the module
        docstring), on failure it is removed and ``output`` is left as it was."""
        output = self.output
        staging = Path(
            tempfile.mkdtemp(
                prefix=f".{output.name}.roadvib-staging-{os.getpid()}-", dir=output.parent
            )
        )
        _open_to_group(staging, directory=True)
        try:
            yield staging
            self._swap_in(staging)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise

    def _swap_in(self, staging: Path) -> None:
        output = self.output
        if _fingerprint(output) != self.state or (output.exists() and _refusal(output, True)):
            kept = _free_name(output.parent / f"{output.name}.roadvib-new")
            os.replace(staging, kept)
            raise OutputFolderError(
                f"{output} changed while roadvib was running (a file added, removed or "
                f"rewritten): it is left as it is, and the new results are in {kept}"
            )
        with _signals_held():
            if output.exists():
                trash = Path(
                    tempfile.mkdtemp(
                        prefix=f".{output.name}.roadvib-old-{os.getpid()}-", dir=output.parent
                    )
                )
                os.replace(output, trash / output.name)
                os.replace(staging, output)
                shutil.rmtree(trash, ignore_errors=True)
            else:
                os.replace(staging, output)
        self.state = _fingerprint(output)

    def release(self) -> None:
        """Give the folder up (remove the lock)."""
        if not self.released:
            self.lock.unlink(missing_ok=True)
            self.released = True

    def __enter__(self) -> Claim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _free_name(path: Path) -> Path:
    candidate, k = path, 1
    while candidate.exists():
        k += 1
        candidate = path.with_name(f"{path.name}-{k}")
    return candidate


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the two renames of a swap (a kill between them would
    leave neither the old folder nor the new one): a signal that arrives meanwhile is
    recorded and raised again, to its own handler, right after. (Python-level handlers,
    not the thread's signal mask: another thread of the process would take the signal.)"""
    held = (signal.SIGINT, signal.SIGTERM)
    arrived: list[int] = []
    try:
        previous = {s: signal.signal(s, lambda signum, frame: arrived.append(signum)) for s in held}
    except ValueError:  # not the main thread: signals go to the main thread's handlers
        yield
        return
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        for signum in dict.fromkeys(arrived):
            signal.raise_signal(signum)


def _take_lock(output: Path) -> Path:
    lock = output.parent / f".{output.name}.roadvib-lock"
    me = {"pid": os.getpid(), "host": socket.gethostname()}
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
        except FileExistsError:
            try:
                holder = json.loads(lock.read_text())
                pid, host = int(holder["pid"]), holder.get("host")
            except (OSError, ValueError, KeyError, TypeError):
                pid, host = None, None
            if pid is not None and (host != me["host"] or _alive(pid)):
                raise OutputFolderError(
                    f"{output} is being written by another roadvib (pid {pid} on {host}): "
                    "wait for it to finish or choose another folder"
                ) from None
            lock.unlink(missing_ok=True)  # left by a process that died
            continue
        except OSError as exc:
            raise OutputFolderError(
                f"cannot write in {output.parent} ({exc.strerror}): choose a writable folder"
            ) from None
        with os.fdopen(fd, "w") as fh:
            json.dump(me, fh)
        return lock
    raise OutputFolderError(f"could not claim {output}: another process keeps taking its lock")


def claim(output: StrPath, *, force: bool = False, resume: bool = False) -> Claim:
    """Claim the result folder ``output`` for this process, before anything is computed.

    ``resume``: the folder is reused in place (a sweep's store), not replaced; it need
    not be empty. Raises :class:`OutputFolderError` with the reason when the folder may not
    be written (see the module docstring); use the claim as a context manager (``with
    claim(out) as c: ... with c.staging() as tmp: ...``) so that its lock goes with it.
    """
    output = Path(output)
    reason = _refusal(output, force=force or resume)
    if reason:
        raise OutputFolderError(reason)
    try:
        output.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFolderError(
            f"cannot make the folder {output.parent} ({exc.strerror}): choose a writable folder"
        ) from None
    lock = _take_lock(output)
    try:
        _remove_stale(output.parent, output.name)
    except BaseException:
        lock.unlink(missing_ok=True)
        raise
    return Claim(output, lock, _fingerprint(output))


@contextlib.contextmanager
def staged_directory(output: StrPath, *, force: bool = True) -> Iterator[Path]:
    """Fill a staging folder beside ``output`` (``with staged_directory(out) as staging:``);
    on success it takes ``output``'s place (an existing roadvib folder is replaced), on
    failure it is removed and ``output`` is left as it was. A writer that computes first
    should :func:`claim` the folder before computing and use :meth:`Claim.staging`."""
    with claim(output, force=force) as c, c.staging() as staging:
        yield staging


def rebuild_report(
    folder: StrPath,
    write_into: Callable[[Path], Any],
    problem: Callable[[Exception], BaseException],
) -> Path:
    """Write a folder's report anew beside the old one and rename it over it.

    ``write_into(staging)`` writes ``report.html`` (and ``figures/``, if any) into a unique
    staging folder inside ``folder``; then the figures and the report replace the old ones,
    file by file. A writer's ``KeyError``, ``IndexError``, ``ValueError`` or ``TypeError``
    (a damaged results file) becomes ``problem(exc)``, raised; whatever happens the old
    report stays in place until the new one is complete, and the staging folder is removed.
    Returns the report's path.
    """
    folder = Path(folder)
    staging = Path(tempfile.mkdtemp(prefix=".report-staging-", dir=folder))
    try:
        try:
            write_into(staging)
        except (KeyError, IndexError, ValueError, TypeError) as exc:
            raise problem(exc) from None
        if (staging / "figures").is_dir():
            (folder / "figures").mkdir(exist_ok=True)
            for item in (staging / "figures").iterdir():
                item.replace(folder / "figures" / item.name)
        (staging / "report.html").replace(folder / "report.html")
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return folder / "report.html"
