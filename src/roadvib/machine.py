"""What this machine has: the memory a run may take, asked before anything is allocated,
and the local Dask cluster every parallel path starts on it.

One place for the limit that every method is held to (``roadvib check`` and ``run`` refuse
a scenario whose planned peak exceeds it; ``--max-memory`` sets it): by default
:data:`MEMORY_FRACTION` of the memory the operating system says is available now.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Callable
from typing import Any

__all__ = [
    "MEMORY_FRACTION",
    "available_memory",
    "local_cluster",
    "memory_limit",
    "quiet_dask_loggers",
    "set_memory_limit",
]

#: The share of the available memory a run may plan to use [-].
MEMORY_FRACTION = 0.75

_LIMIT: float | None = None


def available_memory() -> float:
    """Memory available to a new process now [B]: Linux's ``MemAvailable`` (free memory
    plus what the page cache can give back), else the free pages."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    page = os.sysconf("SC_PAGE_SIZE")
    try:
        pages = os.sysconf("SC_AVPHYS_PAGES")
    except (ValueError, OSError):  # pragma: no cover - not on Linux
        pages = os.sysconf("SC_PHYS_PAGES")
    return float(page * pages)


def memory_limit() -> float:
    """The most memory a run may plan to use [B]: :func:`set_memory_limit`'s value, else
    :data:`MEMORY_FRACTION` × :func:`available_memory`."""
    return _LIMIT if _LIMIT is not None else MEMORY_FRACTION * available_memory()


def set_memory_limit(limit: float | None) -> None:
    """Hold every later run to ``limit`` [B] (``None``: back to the default)."""
    global _LIMIT
    if limit is not None and not (limit > 0):
        raise ValueError(f"the memory limit must be > 0 B, got {limit!r}")
    _LIMIT = None if limit is None else float(limit)


def quiet_dask_loggers() -> Callable[[], None]:
    """Keep Dask's ``distributed`` and ``tornado`` loggers to warnings (the scheduler and
    nannies log every start and stop at INFO) and return the function that restores their
    levels; for whatever starts or joins a Dask cluster (:func:`local_cluster`)."""
    quiet = [logging.getLogger(n) for n in ("distributed", "tornado")]
    levels = [lg.level for lg in quiet]
    for lg in quiet:
        lg.setLevel(max(logging.WARNING, lg.getEffectiveLevel()))

    def restore() -> None:
        for lg, level in zip(quiet, levels, strict=True):
            lg.setLevel(level)

    return restore


def local_cluster(n_workers: int | None) -> Any:
    """A local Dask cluster of ``n_workers`` single-threaded worker processes (None: Dask's
    default for this machine), set up for roadvib's numerical tasks (the sweep, the
    designer, the uncertainty samples, the calibration's search). Two of Dask's defaults
    cost them dearly and are off: the nanny's ``MALLOC_TRIM_THRESHOLD_ = 65536`` in its
    workers' environment (glibc then keeps its mmap threshold at 128 kB, so every large
    temporary — a layered kernel's, a site's — is mapped, page-faulted and unmapped again:
    measured +45 % CPU an uncertainty sample, most of it system time) and the workers'
    statistical profiler (a stack sample every 10 ms). Returns a
    ``distributed.LocalCluster``; close it after its client."""
    import dask
    from dask.distributed import LocalCluster

    settings = {
        "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
        "distributed.worker.profile.enabled": False,
    }
    with dask.config.set(settings):
        return LocalCluster(
            n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0"
        )
