"""Running a design: the baselines, each family's search, the front and the choice."""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from roadvib import _checks, atomic, progress
from roadvib.design import outputs, report
from roadvib.design.optimise import (
    Candidate,
    Evaluator,
    baselines,
    calming_height_band,
    pareto_front,
    planned_evaluations,
    search_family,
)
from roadvib.design.parallel import (
    CandidateStore,
    can_fork,
    dask_judge,
    design_key,
    forked_judge,
    usable_cores,
)
from roadvib.machine import local_cluster
from roadvib.profiles import RAMP_SHAPES

if TYPE_CHECKING:
    from roadvib.design.shapes import ShapeFamily
    from roadvib.design.spec import Design

__all__ = [
    "AUTO_MIN_CANDIDATES",
    "N_BASELINES",
    "DesignResult",
    "auto_workers",
    "planned",
    "run_design",
]

#: The baselines judged before the search (:func:`roadvib.design.optimise.baselines`).
N_BASELINES = 5
#: ``workers="auto"`` forks workers for a search of at least this many humps (about 0.1 s
#: each: a few seconds on one core; forking costs milliseconds, each worker some 0.1 GB of
#: its own while it judges) ...
AUTO_MIN_CANDIDATES = 40
#: ... and at most this many workers (each holds a candidate's temporaries).
AUTO_MAX_WORKERS = 4


def auto_workers(design: Design) -> int:
    """How many processes ``workers="auto"`` judges the candidates on: this machine's
    usable cores (at most :data:`AUTO_MAX_WORKERS`), forked from the evaluator once it is
    set up (:func:`~roadvib.design.parallel.forked_judge`), where the platform forks
    (:func:`~roadvib.design.parallel.can_fork`) and the search judges at least
    :data:`AUTO_MIN_CANDIDATES` humps (:func:`planned`) on a site whose judging forks
    safely (not ``fem_3d``: :func:`_uses_openmp`); else 1 (here, one after the other)."""
    if not can_fork() or planned(design) < AUTO_MIN_CANDIDATES or _uses_openmp(design):
        return 1
    return max(1, min(usable_cores(), AUTO_MAX_WORKERS))


def _uses_openmp(design: Design) -> bool:
    """Whether judging a candidate runs numba's parallel kernels (a ``fem_3d`` site: the 3-D
    box model). Their threading layer here is GNU OpenMP, which terminates a child forked
    from a process that has used it (the baselines do, before the fork), and each child
    would hold a model of its own (1 GB and more): such a design is judged here."""
    from roadvib.fem import FEM3D

    return isinstance(design.site.scenario.propagator, FEM3D)


def planned(design: Design) -> int:
    """How many humps the search judges: each family's share of ``search.candidates`` as
    differential evolution spends it (:func:`~roadvib.design.optimise.planned_evaluations`),
    the baselines not counted."""
    share = max(1, design.data["search"]["candidates"] // len(design.families))
    return sum(planned_evaluations(design.frame, f, share) for f in design.families)


@dataclass(frozen=True, eq=False)
class DesignResult:
    """What a design found, as objects (:func:`run_design`).

    Attributes
    ----------
    design : Design
        The design that was run.
    candidates : list of Candidate
        Every candidate of the search, in evaluation order (``index`` 0, 1, ...).
    baselines : list of Candidate
        The baselines (:func:`roadvib.design.optimise.baselines`), judged alike.
    front : list of Candidate
        The Pareto front between calming margin and objective, by increasing margin.
    best : Candidate or None
        The legal, calming candidate of least objective; None when none is.
    timing : dict
        ``set_up_s``, ``candidates_s``, ``per_candidate_s`` [s] and ``unbuildable`` (the
        parameter vectors that made no hump).
    calming_band : tuple of float or None
        The built heights [m] between which the best hump still calms every car
        (:func:`~roadvib.design.optimise.calming_height_band`).
    output : Path or None
        The folder the files were written to, None when nothing was written.
    """

    design: Design
    candidates: list[Candidate]
    baselines: list[Candidate]
    front: list[Candidate]
    best: Candidate | None
    timing: dict[str, float]
    calming_band: tuple[float, float] | None = None
    output: Path | None = None

    @functools.cached_property
    def document(self) -> dict[str, Any]:
        """The ``design.json`` document (:func:`roadvib.design.outputs.design_document`),
        made on first use."""
        return outputs.design_document(
            self.design,
            candidates=self.candidates,
            baselines=self.baselines,
            front=self.front,
            best=self.best,
            timing=self.timing,
            calming_band=self.calming_band,
        )

    @property
    def answer(self) -> str:
        """The answer in one sentence (:func:`roadvib.design.summary.build_sentence`)."""
        return str(self.document["answer"])

    def ranking(self) -> list[Candidate]:
        """The candidates in the search's order of merit: feasible ones (legal and calming)
        by their objective, then the others by their violation (Deb's rules,
        :func:`~roadvib.design.optimise.deb_score`); ties by evaluation order."""
        return sorted(self.candidates, key=lambda c: (c.score, c.index))

    def write(
        self, output: str | os.PathLike[str], *, force: bool = False, report: bool = True
    ) -> DesignResult:
        """Write the design's files (``design.json``, the scenarios of the chosen and
        baseline humps, the construction table and, with ``report``, ``report.html`` and
        its figures) into ``output``, as ``roadvib design -o`` does; the result with
        :attr:`output` set. An existing folder is replaced only with ``force`` (and only
        one roadvib wrote)."""
        output = Path(output)
        with atomic.claim(output, force=force) as claimed:
            self._write_into(claimed, report)
        return self._written_to(output)

    def _written_to(self, output: Path) -> DesignResult:
        """This result with :attr:`output` set, its document kept."""
        out = dataclasses.replace(self, output=output)
        if "document" in self.__dict__:
            out.__dict__["document"] = self.__dict__["document"]
        return out

    def _write_into(self, claimed: atomic.Claim, report_too: bool) -> None:
        doc = outputs.write_design(
            claimed,
            self.design,
            candidates=self.candidates,
            baselines=self.baselines,
            front=self.front,
            best=self.best,
            report=report.write if report_too else None,
            timing=self.timing,
            calming_band=self.calming_band,
        )
        self.__dict__["document"] = doc  # the cached_property's slot: written once


def run_design(
    design: Design,
    output: str | os.PathLike[str] | None = None,
    *,
    force: bool = False,
    quiet: bool = True,
    workers: int | str | None = None,
    scheduler: str | None = None,
    client: Any = None,
    report: bool = True,
) -> DesignResult:
    """Search the design's families and choose; with ``output``, write everything there.

    The budget (``search.candidates``) is shared equally between the families; each is
    searched with the seed ``search.seed`` + its position in the list. The chosen design is
    the legal, calming candidate of least objective. Candidates are judged on Dask
    (``client``, or a ``scheduler`` address, or a local cluster of ``workers`` processes
    when ``workers`` > 1), on processes forked from this one (``workers="auto"``, what
    ``roadvib design`` does: :func:`auto_workers` of them, none for a short search) or
    here (``workers`` 1 or None without a scheduler); the design is the same each way.

    Parameters
    ----------
    design : Design
        From a file (:func:`roadvib.design.spec.load`) or from objects
        (:func:`roadvib.design.spec.from_dict` with ``site=`` a scenario object).
    output : path, optional
        The folder to write (``roadvib design -o``): ``design.json``, the scenarios, the
        construction table and, with ``report``, the report. Candidates are then stored as
        they finish (:mod:`roadvib.design.parallel`): a rerun after an interruption resumes.
        Default None: nothing is written (:meth:`DesignResult.write` can later).
    force, quiet, workers, scheduler, client
        Keyword-only: replace an existing output folder; no progress bar; where the
        candidates are judged.
    report : bool
        Keyword-only: draw ``report.html`` and its figures into ``output`` (seconds).

    Returns
    -------
    DesignResult
        The candidates, baselines, front, best and timing [s] as objects; its
        ``document`` is ``design.json``'s.
    """
    if output is None:
        return _search(design, None, quiet, workers, scheduler, client)[0]
    output = Path(output)
    # claimed before the search (docs/results.md, "Output folders"): a folder that may not
    # be replaced, or that another roadvib is writing, is refused before minutes of work
    with atomic.claim(output, force=force) as claimed:
        result, store = _search(design, output, quiet, workers, scheduler, client)
        result._write_into(claimed, report)
        if store is not None:
            store.remove()
    return result._written_to(output)


def _search(
    design: Design,
    output: Path | None,
    quiet: bool,
    workers: int | str | None,
    scheduler: str | None,
    client: Any,
) -> tuple[DesignResult, CandidateStore | None]:
    """:func:`run_design`'s search and choice, in memory, and the store beside ``output``
    where the judged candidates were kept as they finished (None without ``output``)."""
    store = None
    if output is not None:
        store = CandidateStore(output.parent / f".{output.name}.candidates", design_key(design))
    spec = design.data["search"]
    started = time.perf_counter()
    share = max(1, spec["candidates"] // len(design.families))
    bar = progress.bar(
        total=N_BASELINES + planned(design),
        description=design.title,
        unit="hump",
        enabled=False if quiet else None,
    )
    evaluator = Evaluator(design, progress=lambda _: bar.update())
    forks = 1
    if workers == "auto":
        forks = 1 if client is not None or scheduler else auto_workers(design)
        workers = None
    elif isinstance(workers, str):
        raise ValueError(f"workers must be a number of processes or 'auto', got {workers!r}")
    with _executor(design, workers, scheduler, client) as remote:
        try:
            base = baselines(evaluator)  # also builds the sites here (the set-up's cost)
            set_up = time.perf_counter() - started
            with _forked(evaluator, forks) as forked:
                judge_many = remote or forked or _here(evaluator)
                if store is not None:
                    judge_many = store.judging(judge_many)
                found = []
                for k, family in enumerate(design.families):
                    found += search_family(
                        evaluator,
                        family,
                        budget=share,
                        seed=spec["seed"] + k,
                        judge_many=judge_many,
                    )
        finally:
            bar.close()
    searched = time.perf_counter() - started - set_up
    for k, c in enumerate(found):  # design.json numbers the search's candidates from 0
        c.index = k
    for k, c in enumerate(base):
        c.index = k
    front = pareto_front(found)
    feasible = [c for c in found if c.feasible]
    best = min(feasible, key=lambda c: c.objective) if feasible else None
    if best is None:
        _checks.warn_user(
            "no candidate is both legal and calming: widen the frame or the budget",
            _checks.InputWarning,
        )
    timing = {
        "set_up_s": set_up,
        "candidates_s": searched,
        "per_candidate_s": searched / max(1, len(found)),
        "unbuildable": evaluator.unbuildable,
    }
    band = None if best is None else calming_height_band(evaluator, best.profile)
    return DesignResult(design, found, base, front, best, timing, band), store


def _here(
    evaluator: Evaluator,
) -> Callable[[ShapeFamily, list[np.ndarray]], list[Candidate | None]]:
    def judge_many(family: ShapeFamily, xs: list[np.ndarray]) -> list[Candidate | None]:
        return [evaluator.judge_vector(family, x) for x in xs]

    return judge_many


@contextlib.contextmanager
def _forked(
    evaluator: Evaluator, forks: int
) -> Iterator[Callable[[ShapeFamily, list[np.ndarray]], list[Candidate | None]] | None]:
    """A ``judge_many`` on ``forks`` processes forked from the set-up ``evaluator``
    (:func:`~roadvib.design.parallel.forked_judge`), or None for 1 (judged here)."""
    if forks <= 1:
        yield None
        return
    with forked_judge(evaluator, forks) as judge_many:
        yield judge_many


@contextlib.contextmanager
def _executor(
    design: Design, workers: int | None, scheduler: str | None, client: Any
) -> Iterator[Callable[[ShapeFamily, list[np.ndarray]], list[Candidate | None]] | None]:
    """A Dask ``judge_many`` (:func:`~roadvib.design.parallel.dask_judge`), or None to
    judge here; the local cluster it starts is stopped on leaving."""
    if client is None and scheduler is None and (workers is None or workers <= 1):
        yield None
        return
    from dask.distributed import Client

    cluster = own = None
    try:
        if client is None and scheduler:
            client = own = Client(scheduler)
        elif client is None:
            cluster = local_cluster(workers)
            client = own = Client(cluster)
        yield dask_judge(client, design)
    finally:
        if own is not None:
            own.close()
        if cluster is not None:
            cluster.close()


def measure_cost(design: Design) -> dict[str, float]:
    """The cost of a design measured here: ``set_up_s`` (the reference curves and the
    heavy vehicles' sites, paid once) and ``per_candidate_s`` (one legal hump: every car's
    calming curve and every heavy vehicle's crossing) [s], from judging the paper's
    trapezoidal hump twice; ``estimate_s`` for the whole search and the baselines
    (:func:`planned` + :data:`N_BASELINES`) judged here, one after the other. An illegal
    candidate costs less (no crossing), so the estimate is an upper bound of the serial
    time."""
    from roadvib.design import calming
    from roadvib.design.optimise import baseline_humps

    started = time.perf_counter()
    evaluator = Evaluator(design)
    hump = next(iter(baseline_humps(evaluator.dx).values()))

    def judge() -> None:
        for car, seat in evaluator.cars:
            calming.calming_curve(car, hump, evaluator.speeds, seat_position=seat)
        design.site.vibration(hump)

    judge()
    first = time.perf_counter()
    judge()
    per = time.perf_counter() - first
    set_up = max(0.0, first - started - per)
    count = planned(design) + N_BASELINES
    return {
        "set_up_s": set_up,
        "per_candidate_s": per,
        "candidates": count,
        "estimate_s": set_up + count * per,
    }


def duration_words(seconds: float) -> str:
    """A duration as a person says it: "40 s", "6 min", "2.5 h", "about 3 days" (150 h)."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    hours = seconds / 3600
    if hours < 48:
        return f"{hours:.2g} h"
    return f"{hours:.0f} h ({hours / 24:.0f} days)"


def describe(design: Design) -> str:
    """What ``roadvib check DESIGN.toml`` prints of a valid design: the site, the frame and
    its limits, each family's search box, the budget as the search spends it, the calming
    test and the objective (SI values given with the units a road engineer reads)."""
    from roadvib.design import summary

    frame, spec = design.frame, design.data["search"]
    sc = design.site.scenario
    lines = [f"design: {design.title}" + (f" ({design.source})" if design.source else "")]
    runs = ", ".join(r.label for r in sc.runs)
    lines.append(
        f"site: {sc.source or sc.title + ' (an object)'}: {len(sc.runs)} heavy-vehicle run(s) "
        f"({runs}); receivers "
        f"{', '.join(sc.receiver_names)}; the hump centred at x = {design.site.centre:g} m"
    )
    limits = [f"height {1e3 * frame.height_min:.0f}-{1e3 * frame.height_max:.0f} mm"]
    if frame.length_min is not None or frame.length_max is not None:
        low = "" if frame.length_min is None else f">= {frame.length_min:g} m"
        high = "" if frame.length_max is None else f"<= {frame.length_max:g} m"
        limits.append(f"length {' and '.join(t for t in (low, high) if t)}")
    if frame.max_slope is not None:
        limits.append(f"slope <= 1:{1 / frame.max_slope:.3g}")
    if frame.max_step is not None:
        limits.append(f"vertical face <= {1e3 * frame.max_step:.0f} mm")
    if frame.design_speed_limit is not None:
        limits.append(f"on roads limited to {3.6 * frame.design_speed_limit:.0f} km/h")
    if frame.shapes:
        limits.append("kinds: " + ", ".join(r.kind for r in frame.shapes))
    lines.append(f"frame: {frame.name}, {frame.source}: {'; '.join(limits)}")
    share = max(1, spec["candidates"] // len(design.families))
    lines.append("families:")
    for family in design.families:
        lows, highs = family.bounds(frame)
        box = ", ".join(
            f"{name} {' | '.join(RAMP_SHAPES)}"
            if name == "ramp_shape"
            else f"{name} {lo:.3g}-{hi:.3g} {unit}"
            for name, unit, lo, hi in zip(family.parameters, family.units, lows, highs, strict=True)
            if family.name != "bspline" or not name.startswith("control_")
        )
        count = planned_evaluations(frame, family, share)
        lines.append(
            f"  {family.name} ({summary.FAMILY_WORDS.get(family.name, family.name)}): "
            f"{count} candidates; {box}"
        )
    lines.append(
        f"budget: search.candidates = {spec['candidates']}, {share} per family; "
        f"{planned(design)} candidates and {N_BASELINES} baselines judged; seed {spec['seed']}"
    )
    calm = design.data["calming"]
    cars = ", ".join(
        f"{c['model']} (seat {c['seat_position']:g} m behind the front axle)" for c in calm["cars"]
    )
    lines.append(
        f"calming: V_d = {calm['design_speed']:.4g} m/s ({3.6 * calm['design_speed']:.3g} km/h), "
        f"{summary.MEASURE_WORDS[calm['measure']]}, each margin >= "
        f"{100 * calm['min_margin']:.0f} % for {cars}"
    )
    lines.append(f"objective: the {summary.OBJECTIVE_WORDS[spec['objective']]} at the receivers")
    return "\n".join(lines)
