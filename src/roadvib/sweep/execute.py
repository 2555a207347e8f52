"""Running the cases of a sweep: on a local Dask cluster (the default), an existing Dask
scheduler, or serially in this process (also the fallback without ``dask.distributed``).

Each case runs through :func:`roadvib.runner.run_scenario`, the only code path; its record
is stored in ``DIR/cases`` (:mod:`roadvib.sweep.store`) as soon as it finishes, then the
table (:mod:`roadvib.sweep.table`), the resolved sweep and the report are written. Dask is
imported only when a cluster is used.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from roadvib import __version__, atomic, progress, results, runner, scenario
from roadvib._checks import CostWarning, RoadvibWarning, collecting, warn_user
from roadvib.machine import local_cluster, quiet_dask_loggers
from roadvib.sweep.spec import Case, Sweep, load
from roadvib.sweep.store import CASE_SCHEMA, CaseStore
from roadvib.sweep.table import case_rows, write_table

__all__ = ["SweepSummary", "dask_available", "run", "run_case", "run_sweep"]

# the package's logger, as before the package was split (messages name ``roadvib.sweep``)
logger = logging.getLogger("roadvib.sweep")


def run_case(data: dict[str, Any], source: str | None) -> dict[str, Any]:
    """Run one resolved scenario (on a worker); return its record. Errors are recorded,
    not raised, so the other cases go on."""
    record: dict[str, Any] = {
        "schema": CASE_SCHEMA,
        "roadvib_version": __version__,
        "scenario": data,
    }
    captured: list[dict[str, Any]] = []
    start = time.perf_counter()
    hits, misses = runner.SITES.hits, runner.SITES.misses
    try:
        # each case of the scenario stores the warnings of its computation; what is left
        # (building the scenario, writing the document) is the record's
        with collecting(captured):
            sc = scenario.from_dict(data, Path(source) if source else None)
            cases = runner.run_scenario(sc)
            record["document"] = results.results_document([sc], [cases])
        record["status"] = "ok"
    except Exception as exc:
        record["status"] = "failed"
        record["error"] = f"{type(exc).__name__}: {exc}"
    record["elapsed_s"] = time.perf_counter() - start
    # the worker's site cache: a case that varies only the road reuses the Green's table
    record["sites_reused"] = runner.SITES.hits - hits
    record["sites_computed"] = runner.SITES.misses - misses
    record["warnings"] = sorted({w["message"] for w in captured})
    record["worker_pid"] = os.getpid()
    return record


@dataclass
class SweepSummary:
    """What a sweep run did.

    Attributes
    ----------
    n_cases : int
    computed : int
        Cases run now.
    cached : int
        Cases found finished in ``DIR/cases`` and not rerun.
    failed : int
        Cases whose run raised (their error is in the table).
    executor : str
        'serial', 'local cluster (N workers)' or the scheduler address.
    elapsed_s : float
        Wall time [s].
    rows : list of dict
        The tidy table.
    output : Path
    """

    n_cases: int
    computed: int
    cached: int
    failed: int
    executor: str
    elapsed_s: float
    rows: list[dict[str, Any]]
    output: Path
    records: dict[str, dict[str, Any]] = field(default_factory=dict, repr=False)


def dask_available() -> bool:
    """Whether ``dask.distributed`` can be imported."""
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def run_sweep(
    sweep: Sweep,
    output: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    client: Any = None,
    serial: bool = False,
    quiet: bool = True,
    on_case: Callable[[Case, dict[str, Any]], None] | None = None,
) -> SweepSummary:
    """Run every case of a sweep not already finished in ``output``; write the table and
    the report.

    Parameters
    ----------
    sweep : Sweep
    output : path
        Result folder; ``output/cases/`` keeps one record per finished case.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); default: a local
        cluster of processes started and stopped here.
    workers : int, optional
        Worker processes of the local cluster (default: one per core).
    client : dask.distributed.Client, optional
        Use this client (tests); it is not closed.
    serial : bool
        Run in this process without Dask (also the fallback when Dask is missing).
    quiet : bool
        No progress bar (it also stays off when stderr is not a terminal).
    on_case : callable, optional
        Called as ``on_case(case, record)`` after each case is stored.

    Returns
    -------
    SweepSummary

    Raises
    ------
    roadvib.atomic.OutputFolderError
        ``output`` is a file, the current folder, a non-empty folder that is not roadvib's,
        or another sweep is writing it (claimed for the run: :func:`roadvib.atomic.claim`).
    """
    folder = Path(output)
    with atomic.claim(folder, resume=True):
        return _run_sweep(sweep, folder, scheduler, workers, client, serial, quiet, on_case)


def _run_sweep(
    sweep: Sweep,
    output: Path,
    scheduler: str | None,
    workers: int | None,
    client: Any,
    serial: bool,
    quiet: bool,
    on_case: Callable[[Case, dict[str, Any]], None] | None,
) -> SweepSummary:
    """:func:`run_sweep` in its claimed folder."""
    start = time.perf_counter()
    store = CaseStore(output)
    records: dict[str, dict[str, Any]] = store.finished({c.case_id for c in sweep.cases})
    cached = len(records)
    todo: dict[str, Case] = {}
    for c in sweep.cases:
        if c.case_id not in records:
            todo.setdefault(c.case_id, c)
    logger.info("%d cases: %d finished before, %d to run", len(sweep.cases), cached, len(todo))
    source = str(sweep.base_source) if sweep.base_source else None

    def store_record(cid: str, record: dict[str, Any]) -> None:
        records[cid] = record
        if record["status"] == "ok":
            store.put(cid, record)
        else:
            warn_user(f"sweep case {todo[cid].index} failed: {record['error']}", RoadvibWarning)
        if record.get("sites_reused"):
            logger.info(
                "case %d reused the site (Green's table) of an earlier case on its worker "
                "(%d reused, %d computed)",
                todo[cid].index,
                record["sites_reused"],
                record.get("sites_computed", 0),
            )
        if on_case is not None:
            on_case(todo[cid], record)

    if not serial and client is None and not dask_available():
        warn_user(
            "dask.distributed is not installed: running the sweep serially, on one core "
            "(pip install 'roadvib[sweep]' for a local cluster)",
            CostWarning,
        )
        serial = True
    bar = progress.bar(
        total=len(todo), description=sweep.title, unit="case", enabled=False if quiet else None
    )
    try:
        if serial:
            executor = "serial"
            for cid, c in todo.items():
                store_record(cid, run_case(c.data, source))
                if bar is not None:
                    bar.update()
        elif todo:
            executor = _run_dask(todo, source, store_record, bar, scheduler, workers, client)
        else:
            executor = "none (all cases finished before)"
    finally:
        if bar is not None:
            bar.close()
    rows = case_rows(sweep, records)
    _write_outputs(sweep, rows, output)
    failed = sum(1 for c in sweep.cases if records.get(c.case_id, {}).get("status") != "ok")
    return SweepSummary(
        len(sweep.cases),
        len(todo),
        cached,
        failed,
        executor,
        time.perf_counter() - start,
        rows,
        output,
        records,
    )


def _run_dask(
    todo: dict[str, Case],
    source: str | None,
    store_record: Callable[[str, dict[str, Any]], None],
    bar: Any,
    scheduler: str | None,
    workers: int | None,
    client: Any,
) -> str:
    from dask.distributed import Client, as_completed

    cluster: Any = None
    own_client: Any = None
    restore_logs = quiet_dask_loggers()
    try:
        if client is not None:
            executor = f"client {client.scheduler.address}"
        elif scheduler:
            client = own_client = Client(scheduler)
            executor = f"scheduler {scheduler}"
        else:
            n = workers or os.cpu_count() or 1
            cluster = local_cluster(n)
            client = own_client = Client(cluster)
            executor = f"local cluster ({n} workers)"
        futures = {
            client.submit(run_case, c.data, source, key=f"roadvib-case-{cid}", pure=False): cid
            for cid, c in todo.items()
        }
        try:
            for future in as_completed(futures):
                cid = futures[future]
                try:
                    record: dict[str, Any] = future.result()
                except Exception as exc:  # KilledWorker after repeated deaths, lost scheduler
                    record = {
                        "schema": CASE_SCHEMA,
                        "status": "failed",
                        "error": f"{type(exc).__name__}: {exc}",
                    }
                future.release()
                store_record(cid, record)
                if bar is not None:
                    bar.update()
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        if own_client is not None:
            own_client.close()
        if cluster is not None:
            cluster.close()
        restore_logs()
    return executor


def _write_outputs(sweep: Sweep, rows: list[dict[str, Any]], output: Path) -> None:
    """The table, the resolved sweep and the report (the report module is imported here,
    as before, so that workers loading :func:`run_case` do not load it)."""
    from roadvib.sweep import report

    write_table(rows, output)
    atomic.write_text(output / "sweep.resolved.toml", sweep.resolved_toml())
    atomic.write_text(output / "report.html", report.render(sweep, rows))


def run(
    path: str | os.PathLike[str], output: str | os.PathLike[str], **kwargs: Any
) -> SweepSummary:
    """Load a sweep file and run it into ``output`` (see :func:`run_sweep`)."""
    return run_sweep(load(path), output, **kwargs)
