"""Running a design: the baselines, each family's search, the front and the choice."""

from __future__ import annotations

import logging
import time

from roadvib import progress
from roadvib.design import outputs, report
from roadvib.design.optimise import Evaluator, baselines, pareto_front, search_family

__all__ = ["run_design"]

logger = logging.getLogger(__name__)


def run_design(design, output, *, force: bool = False, quiet: bool = True) -> dict:
    """Search the design's families, choose, and write everything into ``output``.

    The budget (``design.candidates``) is shared equally between the families; each is
    searched with the seed ``design.seed`` + its position in the list. The chosen design is
    the legal, calming candidate of least objective. Returns the ``design.json`` document
    (with ``timing`` [s]: set-up, candidates).
    """
    from pathlib import Path

    output = Path(output)
    if output.exists() and not force:
        raise FileExistsError(f"{output} exists; choose another folder or use --force")
    spec = design.data["search"]
    started = time.perf_counter()
    bar = progress.bar(
        total=spec["candidates"] + 5,
        description="candidates",
        unit="cand",
        enabled=False if quiet else None,
    )
    evaluator = Evaluator(design, progress=lambda _: bar.update())
    try:
        base = baselines(evaluator)  # also builds the sites (the set-up's cost)
        set_up = time.perf_counter() - started
        share = max(1, spec["candidates"] // len(design.families))
        found = []
        for k, family in enumerate(design.families):
            found += search_family(evaluator, family, share, spec["seed"] + k)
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
        logger.warning("no candidate is both legal and calming: widen the frame or the budget")
    timing = {
        "set_up_s": set_up,
        "candidates_s": searched,
        "per_candidate_s": searched / max(1, len(found)),
    }
    return outputs.write_design(
        output, design, found, base, front, best, report=report.write, timing=timing
    )
