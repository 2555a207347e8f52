"""The ground's uncertainty propagated through a scenario: one site per sampled ground.

``analysis.uncertainty = { samples = 32, seed = 1 }`` with a ``[ground.uncertainty]``
(:mod:`roadvib.scenario.uncertainty`) draws ``samples`` grounds; each is built like the
scenario's own ground and run over every road variant × vehicle × speed of the scenario at
its receivers only (no distance line, no map: the Green's table of a sample is its cost),
through the runner's own path (:func:`roadvib.runner.pass_loads`,
:func:`roadvib.runner.propagate`, :func:`roadvib.runner.judge_case`). The vehicle's loads do
not depend on the ground (the road is rigid under the tyre), so every sample sees the same
loads; on the spectral path each sample's numbers are the road's expectations.

The samples run in this process one after another, or on a local Dask cluster
(``analysis.uncertainty.workers``; the pattern of :mod:`roadvib.sweep.execute`: one task per
sample, one thread per worker) started before the nominal cases, so that they run while
this process computes those (:func:`start_uncertainty`), and gather into the
``uncertainty`` block of each scenario in ``results.json``
(:func:`roadvib.results.uncertainty.uncertainty_block`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import time
import warnings
from collections import OrderedDict
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from roadvib import progress, runner, scenario
from roadvib._checks import CostWarning, RoadvibWarning, collecting, warn_user
from roadvib.ground.decimated import FrequencyDecimated
from roadvib.ground.reduced import ReducedSite, reference_geometry_propagator
from roadvib.ground.site import geometry_of_loads
from roadvib.machine import local_cluster, quiet_dask_loggers
from roadvib.reception.assessment import receiver_metrics
from roadvib.reception.building import derived_motions
from roadvib.results.uncertainty import uncertainty_block
from roadvib.scenario.uncertainty import ground_samples, sample_data

if TYPE_CHECKING:
    from roadvib.ground.base import Propagator
    from roadvib.loads import MovingLoads
    from roadvib.motion import GroundMotion
    from roadvib.reception.verdicts import Assessment
    from roadvib.results.document import Case
    from roadvib.scenario import Scenario
    from roadvib.scenario.loader import VehicleRun

__all__ = [
    "PendingUncertainty",
    "propagate_uncertainty",
    "run_sample",
    "sample_records",
    "start_uncertainty",
]

logger = logging.getLogger("roadvib.sweep")

#: The per-receiver numbers a sample keeps (keys of the receiver metrics) [SI].
SAMPLE_SCALARS = ("ppv_m_s", "fta_level_vdb", "vdv_wb_m_s175", "wm_event_maximum_m_s2")


#: The folded sites of this process (:class:`~roadvib.ground.reduced.ReducedSite`), by the
#: samples' common scenario, case and reference velocity: a worker folds each case's loads
#: once and answers every further ground from them.
REDUCED: OrderedDict[str, ReducedSite] = OrderedDict()
#: How many folded sites a process keeps, and the largest one folded [B] (beyond, the
#: samples build their sites as the runner does).
REDUCED_KEPT = 8
REDUCED_MAX_BYTES = 1e9
#: The Green's functions of the sample being computed, by its propagator (cleared after
#: each sample).
_GREENS: dict[int, list[tuple[ReducedSite, npt.NDArray[np.complex128]]]] = {}


def _motion(
    sc: Scenario,
    propagated: MovingLoads,
    reference: tuple[str, float] | None,
    case_key: str,
) -> GroundMotion:
    """A sample's motion at the receivers: through the folded site of its case (the
    realisation path; built once per process for the slowest ground of the samples,
    ``reference`` = (the samples' common key, that ground's slowest wave velocity [m/s])),
    else through the runner's own site."""
    if reference is None or sc.roughness is not None:
        return runner.propagate(sc, propagated, sc.receivers)
    key = f"{reference[0]}:{case_key}:{reference[1]!r}"
    site = REDUCED.get(key)
    if site is None:
        f_max = sc.data["analysis"]["frequency_max"]
        slowest = reference_geometry_propagator(reference[1])
        geometry = geometry_of_loads(slowest, propagated, sc.receivers, f_max)
        size = 16 * geometry.receivers.shape[0] * geometry.n_table_rows
        if size * geometry.frequencies.size > REDUCED_MAX_BYTES:
            return runner.propagate(sc, propagated, sc.receivers)
        site = REDUCED[key] = ReducedSite(geometry, propagated)
        while len(REDUCED) > REDUCED_KEPT:
            REDUCED.popitem(last=False)
    # the road variants of a sample share its Green's functions on their common grid
    ground: Propagator = sc.propagator
    for other, green in _GREENS.get(id(ground), []):
        if other.same_grid(site):
            return site.response(ground, green)
    green = site.green(ground)
    _GREENS.setdefault(id(ground), []).append((site, green))
    return site.response(ground, green)


def _case_numbers(
    sc: Scenario,
    road_name: str,
    run: VehicleRun,
    reference: tuple[str, float] | None = None,
) -> dict[str, Any]:
    """One road × vehicle × speed of a sample at the scenario's receivers."""
    road = sc.roads[road_name]
    loads, propagated = runner.pass_loads(sc, road, run)
    points = sc.receivers
    case_key = f"{road_name}:{run.vehicle_index}:{run.speed!r}"
    motion = _motion(sc, propagated, reference, case_key).with_names(sc.receiver_names)
    case = runner.CaseResult(
        scenario=sc.title,
        road=road_name,
        vehicle=run.vehicle.name,
        speed=run.speed,
        profile=loads.metadata["profile"],
        loads=loads.per_axle(),
        propagated_loads=propagated,
        motion=motion,
        distance_line=motion.select(slice(0, 0)),
        vehicle_index=run.vehicle_index,
    )
    analysis = sc.data["analysis"]
    if sc.roughness is None:
        case.metrics = receiver_metrics(motion, analysis["frequency_max"])
    else:
        derived = derived_motions(sc.buildings, motion)
        statistics = runner.expected_case(sc, run, loads, propagated, points, motion, derived)
        case.statistics = statistics
        case.metrics = statistics.receiver_metrics()
    runner.judge_case(sc, case)
    m = case.metrics
    out: dict[str, Any] = {k: np.asarray(m[k], float).tolist() for k in SAMPLE_SCALARS}
    out["band_nominal_hz"] = np.asarray(m["band_nominal_hz"], float).tolist()
    out["band_level_db"] = np.asarray(m["band_level_db"], float).tolist()
    out["verdicts"] = [[_verdict(a) for a in receiver] for receiver in case.assessments]
    # a building's verdicts are at its foundation and floors, one list per location
    out["buildings"] = [
        {
            "receiver": b.receiver,
            "locations": [
                {"name": loc.name, "verdicts": [_verdict(a) for a in judged]}
                for loc, judged in zip(b.building.locations, b.assessments, strict=True)
            ],
        }
        for b in case.buildings
    ]
    return out


def _verdict(a: Assessment) -> dict[str, Any]:
    """One Assessment as the numbers a sample keeps."""
    return {
        "key": a.key,
        "standard": a.standard,
        "quantity": str(a.quantity),
        "unit": a.unit,
        "value": float(a.value),
        "limit": float(a.limit),
        "ratio": float(a.ratio),
        "verdict": str(a.verdict),
    }


def run_sample(
    data: dict[str, Any],
    source: str | None,
    index: int,
    step: int = 1,
    reference: tuple[str, float] | None = None,
) -> dict[str, Any]:
    """One sampled ground (resolved scenario ``data``) over every case; its record. An
    error is recorded, not raised, so the other samples go on. ``step`` > 1: the Green's
    functions on every ``step``-th frequency, splined between
    (:class:`~roadvib.ground.decimated.FrequencyDecimated`); ``reference``: the samples'
    common key and slowest wave velocity [m/s], to answer from folded sites
    (:data:`REDUCED`; None: each sample builds its sites as the runner does)."""
    start, cpu = time.perf_counter(), time.process_time()
    record: dict[str, Any] = {"index": index, "ground": data["ground"]}
    caught: list[dict[str, Any]] = []
    try:
        with collecting(caught):
            sc = scenario.from_dict(data, Path(source) if source else None)
            if step > 1:
                sc = dataclasses.replace(
                    sc,
                    propagator=FrequencyDecimated(sc.propagator, step),
                )
            record["cases"] = [
                _case_numbers(sc, road, run, reference) for road in sc.roads for run in sc.runs
            ]
        record["status"] = "ok"
    except Exception as exc:
        record["status"] = "failed"
        record["error"] = f"{type(exc).__name__}: {exc}"
    finally:
        _GREENS.clear()
    record["warnings"] = sorted({w["message"] for w in caught})
    record["elapsed_s"] = time.perf_counter() - start
    record["cpu_s"] = time.process_time() - cpu
    record["worker_pid"] = os.getpid()
    return record


class _Cluster:
    """A local Dask cluster with the samples submitted to it (the pattern of
    :mod:`roadvib.sweep.execute`: one task per sample, one thread per worker, the
    scheduler's INFO logs held to warnings)."""

    def __init__(
        self,
        tasks: list[dict[str, Any]],
        source: str | None,
        workers: int,
        step: int,
        reference: tuple[str, float] | None,
    ) -> None:
        from dask.distributed import Client

        self._restore_logs = quiet_dask_loggers()
        # glibc's adaptive malloc and no profiler in the workers (machine.local_cluster)
        self.cluster = local_cluster(workers)
        self.client = Client(self.cluster)
        self.futures = [
            self.client.submit(
                run_sample, data, source, i, step, reference, key=f"roadvib-sample-{i}", pure=False
            )
            for i, data in enumerate(tasks)
        ]

    def gather(self, bar: Any) -> list[dict[str, Any]]:
        from dask.distributed import as_completed

        records: list[dict[str, Any]] = []
        for future in as_completed(self.futures):
            records.append(future.result())
            future.release()
            if bar is not None:
                bar.update()
        return records

    def close(self) -> None:
        self.client.cancel(self.futures)
        self.client.close()
        self.cluster.close()
        self._restore_logs()


def _reference(tasks: list[dict[str, Any]], source: str | None) -> tuple[str, float] | None:
    """The samples' common key (their scenario without its ground) and the slowest wave
    velocity of their grounds [m/s]; None when a sample does not build (its record will
    say why) or states no slowest velocity."""
    common = [{k: v for k, v in t.items() if k != "ground"} for t in tasks[:1]]
    key = hashlib.sha256(json.dumps(common, sort_keys=True, default=str).encode()).hexdigest()
    velocities: list[float | None] = []
    for data in tasks:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sc = scenario.from_dict(data, Path(source) if source else None)
        except Exception:
            return None
        ground: Propagator = sc.propagator
        velocities.append(ground.slowest_wave_velocity)
    stated = [v for v in velocities if v is not None]
    if len(stated) < len(velocities):
        return None
    return key[:16], float(min(stated))


class PendingUncertainty:
    """The samples of a scenario, started: on a local Dask cluster they run while the
    nominal cases are computed in this process (:func:`start_uncertainty`);
    :meth:`finish` gathers them into the block, :meth:`close` stops the cluster.

    Parameters
    ----------
    sc : roadvib.scenario.Scenario
        With ``analysis.uncertainty``.
    workers : int, optional
        Local Dask workers (``analysis.uncertainty.workers`` when None; 0 runs the samples
        in :meth:`finish`, one after another; without ``dask.distributed`` too, with a
        :class:`~roadvib.CostWarning`).
    quiet : bool
        No progress bar.
    """

    def __init__(self, sc: Scenario, *, workers: int | None = None, quiet: bool = True) -> None:
        self.sc = sc
        self.quiet = quiet
        self.started = time.perf_counter()
        asked = sc.data["analysis"]["uncertainty"]
        workers = asked["workers"] if workers is None else workers
        self.step = asked["frequency_step"]
        self.tasks = [sample_data(sc.data, g) for g in ground_samples(sc.data)]
        self.source = str(sc.source) if sc.source else None
        if workers > 0:
            try:
                import dask.distributed  # noqa: F401
            except ImportError:
                warn_user(
                    "dask.distributed is not installed: the uncertainty samples run in this "
                    "process, one after another (pip install 'roadvib[sweep]')",
                    CostWarning,
                )
                workers = 0
        self.workers = workers
        self.reference = _reference(self.tasks, self.source)
        self._cluster = (
            _Cluster(self.tasks, self.source, workers, self.step, self.reference)
            if workers
            else None
        )

    def records(self) -> list[dict[str, Any]]:
        """Every sample's record (:func:`run_sample`), in sample order."""
        bar = progress.bar(
            total=len(self.tasks),
            description=f"{self.sc.title}: ground samples",
            unit="sample",
            enabled=False if self.quiet else None,
        )
        try:
            if self._cluster is not None:
                records = self._cluster.gather(bar)
            else:
                records = []
                for i, data in enumerate(self.tasks):
                    records.append(run_sample(data, self.source, i, self.step, self.reference))
                    if bar is not None:
                        bar.update()
        finally:
            if bar is not None:
                bar.close()
            self.close()
        records.sort(key=lambda r: r["index"])
        for r in records:
            if r["status"] != "ok":
                warn_user(f"uncertainty sample {r['index']} failed: {r['error']}", RoadvibWarning)
        return records

    def finish(self, cases: Sequence[Case]) -> dict[str, Any]:
        """The ``uncertainty`` block: the samples gathered and summarised against the
        computed nominal ``cases`` (:func:`roadvib.results.uncertainty.uncertainty_block`)."""
        block = uncertainty_block(self.sc, cases, self.records())
        block["elapsed_s"] = time.perf_counter() - self.started
        return block

    def close(self) -> None:
        """Stop the cluster (idempotent)."""
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def start_uncertainty(
    sc: Scenario, *, workers: int | None = None, quiet: bool = True
) -> PendingUncertainty | None:
    """The samples of ``sc`` started (:class:`PendingUncertainty`), or None without
    ``analysis.uncertainty``: :func:`roadvib.runner.run_to_directory`'s hook."""
    if sc.data["analysis"].get("uncertainty") is None:
        return None
    return PendingUncertainty(sc, workers=workers, quiet=quiet)


def sample_records(
    sc: Scenario, *, workers: int | None = None, quiet: bool = True
) -> list[dict[str, Any]]:
    """Every sample's record (:func:`run_sample`), in sample order."""
    return PendingUncertainty(sc, workers=workers, quiet=quiet).records()


def propagate_uncertainty(
    sc: Scenario, cases: Sequence[Case], *, workers: int | None = None, quiet: bool = True
) -> dict[str, Any] | None:
    """The ``uncertainty`` block of a scenario's results (None without
    ``analysis.uncertainty``): its samples run and summarised against the computed
    ``cases`` (:func:`roadvib.results.uncertainty.uncertainty_block`)."""
    pending = start_uncertainty(sc, workers=workers, quiet=quiet)
    return None if pending is None else pending.finish(cases)
