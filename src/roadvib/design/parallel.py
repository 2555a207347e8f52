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
"""

from __future__ import annotations

import hashlib
import logging
import os
import pickle
import shutil
from pathlib import Path

import numpy as np

from roadvib import __version__, atomic

__all__ = ["CandidateStore", "dask_judge", "design_key", "judge_remote"]

logger = logging.getLogger(__name__)

#: The designs a worker process has loaded: (path, modification time) -> Evaluator.
_WORKER_EVALUATORS: dict = {}


def design_key(design) -> str:
    """Content address of a design: its file, its site scenario and the roadvib version."""
    digest = hashlib.sha256(__version__.encode())
    for path in (design.source, design.site.scenario.source):
        digest.update(Path(path).read_bytes() if path is not None else b"")
    return digest.hexdigest()[:16]


class CandidateStore:
    """Judged candidates by content key, pickled into ``folder`` (created).

    The pickles are roadvib's own objects written by this design's run: the folder holds
    nothing from elsewhere, and a version change changes every key.
    """

    def __init__(self, folder, key: str):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.key = key

    def _path(self, family, x) -> Path:
        digest = hashlib.sha256(f"{self.key} {family.name}".encode())
        digest.update(np.ascontiguousarray(x, dtype=float).tobytes())
        return self.folder / f"{digest.hexdigest()[:24]}.pkl"

    def get(self, family, x):
        """The stored judgement of ``x`` (a Candidate, or None for an unbuildable vector),
        and whether there was one."""
        path = self._path(family, x)
        try:
            return pickle.loads(path.read_bytes()), True
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError):
            return None, False

    def put(self, family, x, candidate) -> None:
        atomic.write_bytes(self._path(family, x), pickle.dumps(candidate))

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)

    def judging(self, inner):
        """A ``judge_many`` that reads what the store holds and judges the rest with
        ``inner(family, xs)``, storing each."""

        def judge_many(family, xs):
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


def judge_remote(design_path: str, family_name: str, x):
    """On a worker: judge ``x`` of ``family_name`` for the design at ``design_path``
    (loaded once per process)."""
    from roadvib.design import shapes, spec
    from roadvib.design.optimise import Evaluator

    key = (design_path, os.path.getmtime(design_path))
    if key not in _WORKER_EVALUATORS:
        _WORKER_EVALUATORS.clear()
        _WORKER_EVALUATORS[key] = Evaluator(spec.load(design_path))
    return _WORKER_EVALUATORS[key].judge_vector(shapes.FAMILIES[family_name], np.asarray(x))


def dask_judge(client, design_path):
    """A ``judge_many`` that judges a population on the Dask ``client``'s workers."""
    path = str(Path(design_path).resolve())

    def judge_many(family, xs):
        futures = client.map(
            judge_remote,
            [path] * len(xs),
            [family.name] * len(xs),
            [np.asarray(x).tolist() for x in xs],
            pure=False,
        )
        return client.gather(futures)

    return judge_many
