"""Where the global search's population is evaluated: here, on a process pool, or on a
Dask cluster (``[fit] scheduler``; docs/calibration.md).

``scipy.optimize.differential_evolution`` takes ``workers`` as a ``map``-like callable: it
is given χ² and the generation's trial vectors and must return their χ² in order. Both
parallel maps here do that (the pool's ``map``; Dask's ``client.map`` then
``client.gather``, which keeps the futures' order), and both record every evaluation in
the parent's :class:`~roadvib.calibration.fit.Problem` (each worker has its own copy of
the problem, bare). With a parallel map the search updates its population once a
generation (``updating="deferred"``), so for one seed the process pool, a local Dask
cluster and a remote one, with any number of workers, evaluate the same vectors and find
the same model (tested); evaluated here (``workers = 1``, ``scheduler = "processes"``) it
updates immediately, a different (equally valid) sequence.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterable, Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from roadvib.machine import local_cluster, quiet_dask_loggers

if TYPE_CHECKING:
    from roadvib.calibration.fit import Problem

__all__ = ["SCHEDULERS", "RecordingMap", "population_map", "scheduler_problem"]

#: The named ``[fit] scheduler`` values; anything else must be a Dask scheduler's address.
SCHEDULERS = ("processes", "dask")

Map = Callable[[Callable[[np.ndarray], float], list[np.ndarray]], list[float]]


def scheduler_problem(value: str) -> str | None:
    """Why ``value`` is no ``[fit] scheduler`` (None when it is one): "processes",
    "dask", or a Dask scheduler's address such as "tcp://host:8786"."""
    if value in SCHEDULERS or ("://" in value and not value.startswith("://")):
        return None
    return (
        f"fit.scheduler: must be 'processes', 'dask' or a Dask scheduler's address "
        f"(tcp://host:8786), got {value!r}"
    )


class RecordingMap:
    """A ``map`` for differential_evolution that evaluates with ``evaluate`` (a pool's or
    a Dask client's map, in order) and records every evaluation in ``problem``."""

    def __init__(self, problem: Problem, evaluate: Map, where: str):
        self.problem = problem
        self.evaluate = evaluate
        self.where = where

    def __call__(
        self, func: Callable[[np.ndarray], float], iterable: Iterable[np.ndarray]
    ) -> list[float]:
        xs = [np.asarray(x) for x in iterable]
        out = [float(c) for c in self.evaluate(func, xs)]
        for x, c in zip(xs, out, strict=True):
            self.problem.history_x.append(x)
            self.problem.history_chi2.append(c)
            if self.problem.on_evaluation is not None:
                self.problem.on_evaluation()
        return out


def _dask_map(client: Any) -> Map:
    def evaluate(func: Callable[[np.ndarray], float], xs: list[np.ndarray]) -> list[float]:
        futures = client.map(func, xs, pure=False)
        try:
            out: list[float] = client.gather(futures)
        finally:
            client.cancel(futures)
        return out

    return evaluate


@contextlib.contextmanager
def population_map(
    problem: Problem, workers: int, scheduler: str, client: Any = None
) -> Iterator[RecordingMap | None]:
    """The map the global search evaluates its population with, or None to evaluate it
    here: ``client`` (a ``dask.distributed.Client``) if given; else ``scheduler`` "dask"
    (a local Dask cluster of ``workers`` processes, one thread each), a Dask scheduler's
    address (its cluster), or "processes" (a spawned process pool of ``workers``; None
    for one). What it starts is stopped on leaving."""
    if client is None and scheduler == "processes":
        if workers <= 1:
            yield None
            return
        import multiprocessing

        pool = multiprocessing.get_context("spawn").Pool(workers)
        try:
            yield RecordingMap(problem, pool.map, f"process pool ({workers} workers)")
        finally:
            pool.close()
            pool.join()
        return
    from dask.distributed import Client

    restore_logs = quiet_dask_loggers()
    cluster: Any = None
    own: Any = None
    try:
        if client is not None:
            where = f"Dask client {client.scheduler.address}"
        elif scheduler == "dask":
            cluster = local_cluster(workers)
            client = own = Client(cluster)
            where = f"local Dask cluster ({workers} workers)"
        else:
            client = own = Client(scheduler)
            where = f"Dask scheduler {scheduler}"
        yield RecordingMap(problem, _dask_map(client), where)
    finally:
        if own is not None:
            own.close()
        if cluster is not None:
            cluster.close()
        restore_logs()
