"""Where a design's candidates are judged: here, on Dask workers, or read back from the
store of an interrupted run.

Every judged candidate is stored at once under a content key (the roadvib version, the
design file, its site scenario, the family and the parameter vector), in a folder beside
the output (``.<DIR>.candidates/``), so an interrupted design resumes where it stopped and
a killed worker loses no finished candidate; the folder is removed once the design's
files are written. The search keeps candidates in the order it asked for them, however
they were computed, so a seeded design is the same serial, parallel or resumed.

On Dask (:func:`dask_judge`), each worker process loads the design once and keeps its
sites (:data:`roadvib.runner.SITES`), so each pays the set-up (the Green's tables) once.
On this machine's cores (:func:`forked_judge`, POSIX ``fork``), the worker processes are
forked from the evaluator after its set-up (the reference curves, the sites, the
baselines' caches): they start in milliseconds and share its memory until they write it.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import multiprocessing
import os
import pickle
import shutil
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from roadvib import __version__, _checks, atomic

if TYPE_CHECKING:
    from roadvib.design.optimise import Candidate, Evaluator
    from roadvib.design.shapes import ShapeFamily
    from roadvib.design.spec import Design

__all__ = [
    "CandidateStore",
    "can_fork",
    "dask_judge",
    "design_key",
    "forked_judge",
    "judge_remote",
    "usable_cores",
]

logger = logging.getLogger(__name__)

#: The designs a worker process has loaded: (path, modification time) -> Evaluator.
_WORKER_EVALUATORS: dict[tuple[object, ...], Evaluator] = {}


def design_key(design: Design) -> str:
    """Content address of a design: its file, its site scenario and the roadvib version;
    for a design or a site built from objects (no file), their resolved data instead."""
    digest = hashlib.sha256(__version__.encode())
    for path, data in (
        (design.source, design.data),
        (design.site.scenario.source, design.site.scenario.data),
    ):
        digest.update(Path(path).read_bytes() if path is not None else b"")
        digest.update(json.dumps(data, sort_keys=True, default=str).encode())
    return digest.hexdigest()[:16]


class CandidateStore:
    """Judged candidates by content key, pickled into ``folder`` (created).

    The pickles are roadvib's own objects written by this design's run: the folder holds
    nothing from elsewhere, and a version change changes every key.
    """

    def __init__(self, folder: str | os.PathLike[str], key: str) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.key = key

    def _path(self, family: ShapeFamily, x: npt.ArrayLike) -> Path:
        digest = hashlib.sha256(f"{self.key} {family.name}".encode())
        digest.update(np.ascontiguousarray(x, dtype=float).tobytes())
        return self.folder / f"{digest.hexdigest()[:24]}.pkl"

    def get(self, family: ShapeFamily, x: npt.ArrayLike) -> tuple[Candidate | None, bool]:
        """The stored judgement of ``x`` (a Candidate, or None for an unbuildable vector),
        and whether there was one."""
        path = self._path(family, x)
        try:
            candidate: Candidate | None = pickle.loads(path.read_bytes())
            return candidate, True
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError):
            return None, False

    def put(self, family: ShapeFamily, x: npt.ArrayLike, candidate: Candidate | None) -> None:
        atomic.write_bytes(self._path(family, x), pickle.dumps(candidate))

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)

    def judging(
        self, inner: Callable[[ShapeFamily, list[np.ndarray]], list[Candidate | None]]
    ) -> Callable[[ShapeFamily, list[np.ndarray]], list[Candidate | None]]:
        """A ``judge_many`` that reads what the store holds and judges the rest with
        ``inner(family, xs)``, storing each."""

        def judge_many(family: ShapeFamily, xs: list[np.ndarray]) -> list[Candidate | None]:
            found = [self.get(family, x) for x in xs]
            missing = [k for k, (_, hit) in enumerate(found) if not hit]
            out = [c for c, _ in found]
            if missing:
                fresh = inner(family, [xs[k] for k in missing])
                for k, candidate in zip(missing, fresh, strict=True):
                    self.put(family, xs[k], candidate)
                    out[k] = candidate
            return out

        return judge_many


def judge_remote(
    design: str | Design, family_name: str, x: Sequence[float], key: str | None = None
) -> Candidate | None:
    """On a worker: judge ``x`` of ``family_name`` for the design at the path ``design``
    (loaded once per process), or for the design object itself (scattered to the workers,
    built from objects: its :func:`design_key` ``key``)."""
    from roadvib.design import shapes, spec
    from roadvib.design.optimise import Evaluator

    if isinstance(design, str):
        cache_key: tuple[object, ...] = (design, os.path.getmtime(design))
    else:
        cache_key = ("object", key)
    if cache_key not in _WORKER_EVALUATORS:
        _WORKER_EVALUATORS.clear()
        loaded = spec.load(design) if isinstance(design, str) else design
        _WORKER_EVALUATORS[cache_key] = Evaluator(loaded)
    evaluator = _WORKER_EVALUATORS[cache_key]
    return evaluator.judge_vector(shapes.FAMILIES[family_name], np.asarray(x))


def dask_judge(
    client: Any, design: Design | str | os.PathLike[str]
) -> Callable[[ShapeFamily, list[np.ndarray]], list[Candidate | None]]:
    """A ``judge_many`` that judges a population on the Dask ``client``'s workers: each
    loads the design's file once, or, for a design built from objects (no file), gets the
    design once (scattered to every worker)."""
    source = design if isinstance(design, str | os.PathLike) else design.source
    if source is not None:
        target: Any = str(Path(source).resolve())
        key = None
    else:
        key = design_key(design)  # type: ignore[arg-type]
        target = client.scatter(design, broadcast=True)

    def judge_many(family: ShapeFamily, xs: list[np.ndarray]) -> list[Candidate | None]:
        futures = client.map(
            judge_remote,
            [target] * len(xs),
            [family.name] * len(xs),
            [np.asarray(x).tolist() for x in xs],
            [key] * len(xs),
            pure=False,
        )
        judged: list[Candidate | None] = client.gather(futures)
        return judged

    return judge_many


#: The evaluator that forked workers judge with: set by :func:`forked_judge` in the parent
#: just before the fork, so each child holds it (and its sites) without a copy.
_FORKED_EVALUATOR: Evaluator | None = None


def can_fork() -> bool:
    """Whether this platform forks worker processes safely: POSIX ``fork`` and not macOS
    (whose system libraries may not be used in a forked child)."""
    return "fork" in multiprocessing.get_all_start_methods() and sys.platform != "darwin"


def usable_cores() -> int:
    """The CPU cores this process may run on (its affinity where the system says it)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def _judge_forked(task: tuple[str, list[float]]) -> Candidate | None:
    from roadvib.design import shapes

    family_name, x = task
    if _FORKED_EVALUATOR is None:  # pragma: no cover - set before every fork
        raise RuntimeError("no evaluator in this worker: it was not forked by forked_judge")
    return _FORKED_EVALUATOR.judge_vector(shapes.FAMILIES[family_name], np.asarray(x))


@contextlib.contextmanager
def forked_judge(
    evaluator: Evaluator, workers: int
) -> Iterator[Callable[[ShapeFamily, list[np.ndarray]], list[Candidate | None]]]:
    """A ``judge_many`` on ``workers`` processes forked from this one (:func:`can_fork`),
    each judging with ``evaluator`` as it is now (its sites and caches already made); the
    processes are stopped on leaving. The candidates come back in the order asked, each
    the numbers :meth:`~roadvib.design.optimise.Evaluator.judge_vector` gives here (the
    same code on the same data: a design is the same serial or forked). Should a worker
    die (killed, out of memory), the population is judged here and so is the rest of the
    search, with a warning: nothing is lost but time."""
    global _FORKED_EVALUATOR
    if not can_fork():
        raise RuntimeError("forked workers need POSIX fork (Linux); use a Dask cluster here")
    _FORKED_EVALUATOR = evaluator
    pool: ProcessPoolExecutor | None = ProcessPoolExecutor(
        int(workers), mp_context=multiprocessing.get_context("fork")
    )

    def judge_many(family: ShapeFamily, xs: list[np.ndarray]) -> list[Candidate | None]:
        nonlocal pool
        if pool is not None:
            tasks = [(family.name, np.asarray(x, dtype=float).tolist()) for x in xs]
            try:
                return list(pool.map(_judge_forked, tasks))
            except BrokenProcessPool as exc:
                pool.shutdown(wait=False, cancel_futures=True)
                pool = None
                _checks.warn_user(
                    f"a worker process of the design died ({exc}): the rest of the search "
                    "is judged here, one candidate after the other (the same design, later)",
                    _checks.CostWarning,
                )
        return [evaluator.judge_vector(family, np.asarray(x, dtype=float)) for x in xs]

    try:
        yield judge_many
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
        _FORKED_EVALUATOR = None
