"""The search: every candidate judged for legality, calming and vibration; the best shapes.

Each candidate of a shape family (:mod:`roadvib.design.shapes`) is checked against the
legal frame (:func:`~roadvib.design.shapes.violations`), driven over by the passenger car
at the speeds of the calming test (:mod:`roadvib.design.calming`, the vehicle model only:
milliseconds) and, when it is legal, crossed by every heavy vehicle of the site
(:class:`~roadvib.design.vibration.DesignSite`: the site operator, one Green's table for the
whole design). scipy's ``differential_evolution`` (seeded: the same seed gives the same
designs) searches each family for the least vibration under the calming constraint; its
score orders candidates by Deb's rules (Deb 2000, Comput. Methods Appl. Mech. Engrg.
186: 311-338) -- any feasible (legal and calming) candidate before any that is not; feasible
ones by their objective; infeasible ones by the size of their violation only: the sum of the
relative excesses over the frame's limits (:func:`~roadvib.design.shapes.frame_check`) and
of the calming deficits of every car (:attr:`~roadvib.design.calming.CalmingResult.deficit`)
-- so the search needs no penalty weight to tune, and an illegal hump a millimetre too high
ranks before one 25 cm too high. Every evaluated candidate is kept: the Pareto front between the
calming margin and the vibration, and the best feasible design per family, come from them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import differential_evolution

from roadvib import profiles
from roadvib.design import calming, shapes

if TYPE_CHECKING:
    from roadvib.design.calming import CalmingCurve, CalmingResult
    from roadvib.design.frames import LegalFrame
    from roadvib.design.spec import Design
    from roadvib.design.vibration import Vibration

__all__ = [
    "Candidate",
    "Evaluator",
    "baseline_humps",
    "baselines",
    "calming_height_band",
    "combined",
    "deb_score",
    "pareto_front",
    "planned_evaluations",
    "search_family",
]

#: Score offset of Deb's rules: feasible candidates score their objective over the first
#: legal one's (a few units at most: vibration ratios between humps), infeasible ones
#: INFEASIBLE_OFFSET plus their violation [-].
INFEASIBLE_OFFSET = 1e6
#: Score of parameters that make no hump at all (worse than any hump).
UNBUILDABLE_SCORE = 1e12


@dataclass(eq=False)
class Candidate:
    """One evaluated hump.

    Attributes
    ----------
    family : str
        Its shape family, or ``baseline:<name>``.
    parameters : dict
        The family's parameters by name [SI units of the family]; a table's ``ramp_shape``
        by its name (:meth:`roadvib.design.shapes.ShapeFamily.named`).
    profile : Profile
        The hump from x = 0 [m].
    geometry : dict
        :func:`roadvib.design.shapes.geometry` of the profile.
    violations : list of str
        What breaks the legal frame (empty: legal).
    curve : CalmingCurve
        The first car's seat acceleration against speed.
    calming : CalmingResult
        The calming conditions over every car (:func:`combined`: each margin the least of
        the cars', the deficits summed).
    curves, calmings : list
        Each car's curve and conditions, in the order of ``calming.cars``.
    excess : float
        The sum of the relative excesses over the frame's limits [-] (0: legal).
    vibration : Vibration or None
        The heavy vehicles' vibration at the receivers (None for an illegal hump).
    objective : float
        Its worst value of the design's objective [m/s or -] (nan for an illegal hump).
    score : float
        The search's order (smaller is better; module docstring).
    """

    family: str
    parameters: dict[str, Any]
    profile: profiles.Profile
    geometry: dict[str, float]
    violations: list[str]
    curve: CalmingCurve
    calming: CalmingResult
    vibration: Vibration | None = None
    objective: float = math.nan
    score: float = math.inf
    index: int = -1
    curves: list[CalmingCurve] = dataclasses.field(default_factory=list)
    calmings: list[CalmingResult] = dataclasses.field(default_factory=list)
    excess: float = 0.0

    @property
    def violation(self) -> float:
        """Deb's violation: legal excess plus calming deficit [-] (0: feasible)."""
        return float(self.excess) + float(self.calming.deficit)

    @property
    def legal(self) -> bool:
        return not self.violations

    @property
    def feasible(self) -> bool:
        """Legal and calming."""
        return self.legal and bool(self.calming.feasible)


class Evaluator:
    """Evaluates candidates of a :class:`~roadvib.design.spec.Design`, keeping them all."""

    def __init__(
        self, design: Design, *, progress: Callable[[Candidate | None], object] | None = None
    ) -> None:
        self.design = design
        #: (vehicle, seat [m]) of each car of ``calming.cars``
        self.cars = [
            (calming.CARS[c["model"]][0](), c["seat_position"])
            for c in design.data["calming"]["cars"]
        ]
        self.criterion = design.criterion
        self.speeds = self.criterion.speeds()
        self.reference_curves: list[calming.CalmingCurve | None] = [None] * len(self.cars)
        if self.criterion.comfortable_max is None:  # thresholds from the reference hump
            self.reference_curves = [
                self.criterion.reference_curve(car, seat_position=seat) for car, seat in self.cars
            ]
        self.objective = design.data["search"]["objective"]
        self.dx = design.site.base_profile.dx
        self.candidates: list[Candidate] = []
        self.scale: float | None = None  # the first legal candidate's objective: the score's unit
        self.progress = progress
        self.unbuildable = 0  # parameter vectors that made no hump

    def judge(
        self, family: str, parameters: dict[str, Any], profile: profiles.Profile
    ) -> Candidate:
        """Judge one hump (legality, calming, vibration): a new Candidate, not yet kept
        (no index, no score: :meth:`keep` gives them, in evaluation order)."""
        # a crossing where a wheel leaves the road is solved with unilateral contact; the
        # curve keeps the time off the road (curve.airborne), design.json reports it
        curves = [
            calming.calming_curve(car, profile, self.speeds, seat_position=seat)
            for car, seat in self.cars
        ]
        results = [
            self.criterion.evaluate(curve, reference)
            for curve, reference in zip(curves, self.reference_curves, strict=True)
        ]
        broken = shapes.frame_check(profile, self.design.frame)
        candidate = Candidate(
            family=family,
            parameters=parameters,
            profile=profile,
            geometry=shapes.geometry(profile),
            violations=[message for message, _ in broken],
            curve=curves[0],
            calming=combined(results),
            curves=curves,
            calmings=results,
            excess=sum(excess for _, excess in broken),
        )
        if candidate.legal:
            candidate.vibration = self.design.site.vibration(profile)
            candidate.objective = candidate.vibration.worst(self.objective)
        return candidate

    def judge_vector(self, family: shapes.ShapeFamily, x: np.ndarray) -> Candidate | None:
        """:meth:`judge` a family's parameter vector ``x``; None for parameters that make
        no hump (a circular arc higher than half its chord, a fillet larger than its ramp
        allows)."""
        try:
            profile = family.profile(x, dx=self.dx)
        except ValueError:
            return None
        return self.judge(family.name, family.named(x), profile)

    def keep(self, candidate: Candidate | None) -> float:
        """Keep a judged candidate (its index, its score); return the score (module
        docstring), :data:`UNBUILDABLE_SCORE` for None (counted in :attr:`unbuildable`)."""
        if candidate is None:
            self.unbuildable += 1
            if self.progress is not None:
                self.progress(None)
            return UNBUILDABLE_SCORE
        if candidate.legal and self.scale is None:
            self.scale = candidate.objective
        candidate.index = len(self.candidates)
        candidate.score = self._score(candidate)
        self.candidates.append(candidate)
        if self.progress is not None:
            self.progress(candidate)
        return candidate.score

    def evaluate(
        self, family: str, parameters: dict[str, Any], profile: profiles.Profile
    ) -> Candidate:
        """Judge and keep one hump."""
        candidate = self.judge(family, parameters, profile)
        self.keep(candidate)
        return candidate

    def _score(self, c: Candidate) -> float:
        # keep sets the scale at the first legal candidate, before it scores any feasible one
        return deb_score(c, math.nan if self.scale is None else self.scale)

    def population(
        self,
        family: shapes.ShapeFamily,
        xs: Iterable[npt.ArrayLike],
        judge_many: Callable[[shapes.ShapeFamily, list[np.ndarray]], list[Candidate | None]]
        | None = None,
    ) -> list[float]:
        """Judge and keep a population of parameter vectors, in order; their scores.

        ``judge_many(family, xs)`` judges them elsewhere (on Dask workers, or from a store
        of an interrupted run: :mod:`roadvib.design.parallel`); by default here, one after
        the other. Either way they are kept in the order given, so a seeded search gives
        the same candidates however they were computed.
        """
        xs = [np.asarray(x, dtype=float) for x in xs]
        judged = (
            judge_many(family, xs)
            if judge_many is not None
            else [self.judge_vector(family, x) for x in xs]
        )
        return [self.keep(c) for c in judged]


def deb_score(c: Candidate, scale: float) -> float:
    """The search's order of a candidate (smaller is better), Deb's rules: a feasible one
    scores its objective over ``scale`` (the first legal candidate's, [m/s or -]); an
    infeasible one :data:`INFEASIBLE_OFFSET` plus its violation (:attr:`Candidate.violation`),
    whatever its objective."""
    if not c.feasible:
        return INFEASIBLE_OFFSET + c.violation
    return c.objective / scale


def combined(results: Sequence[calming.CalmingResult]) -> calming.CalmingResult:
    """The calming of a hump over several cars: each margin the least of the cars', the
    deficits summed, feasible when every car's is; the first car's thresholds."""
    first = results[0]
    lifts = [r.lift_off_speed for r in results if r.lift_off_speed is not None]
    return dataclasses.replace(
        first,
        fast_margin=min(r.fast_margin for r in results),
        slow_margin=min(r.slow_margin for r in results),
        rising_margin=min(r.rising_margin for r in results),
        margin=min(r.margin for r in results),
        contact_margin=min(r.contact_margin for r in results),
        feasible=all(r.feasible for r in results),
        deficit=float(sum(r.deficit for r in results)),
        lift_off_speed=min(lifts) if lifts else None,
    )


def search_family(
    evaluator: Evaluator,
    family: shapes.ShapeFamily,
    *,
    budget: int,
    seed: int,
    judge_many: Callable[[shapes.ShapeFamily, list[np.ndarray]], list[Candidate | None]]
    | None = None,
) -> list[Candidate]:
    """Search one family with differential evolution in about ``budget`` evaluations.

    The population is 5 per parameter (at least 8, at most half the budget), the
    generations as many as the budget allows; Latin-hypercube start, no polishing (a
    gradient step would cost evaluations and the calming margin is not smooth), each
    generation judged as one population (``judge_many``: :meth:`Evaluator.population`),
    every evaluation kept. Returns the family's candidates in evaluation order.
    """
    low, high, popsize, generations, free = _plan(evaluator.design.frame, family, budget)
    start = len(evaluator.candidates)

    def full(x: np.ndarray) -> np.ndarray:
        out = low.copy()
        out[free] = x
        return out

    def generation(
        _: object, xs: Iterable[np.ndarray]
    ) -> list[float]:  # differential_evolution's map: one population at a time
        return evaluator.population(family, [full(x) for x in xs], judge_many)

    if free.any():
        differential_evolution(
            lambda x: generation(None, [x])[0],
            bounds=list(zip(low[free], high[free], strict=True)),
            seed=seed,
            popsize=popsize,
            maxiter=generations,
            init="latinhypercube",
            polish=False,
            tol=0.0,
            atol=0.0,
            updating="deferred",
            workers=generation,
        )
    else:
        generation(None, [np.array([])])
    return evaluator.candidates[start:]


def _plan(
    frame: LegalFrame, family: shapes.ShapeFamily, budget: int
) -> tuple[np.ndarray, np.ndarray, int, int, np.ndarray]:
    """(low, high, popsize, generations, free) of :func:`search_family`: the box, scipy's
    population per free parameter, the generations after the first and the parameters the
    frame leaves free (one it pins is kept out of the search)."""
    low, high = family.bounds(frame)
    dim = len(low)
    population = int(min(max(8, 5 * dim), max(8, budget // 2)))
    popsize = max(1, math.ceil(population / dim))
    generations = max(0, budget // (popsize * dim) - 1)
    return low, high, popsize, generations, ~np.isclose(low, high)


def planned_evaluations(frame: LegalFrame, family: shapes.ShapeFamily, budget: int) -> int:
    """How many parameter vectors :func:`search_family` judges for ``budget``: scipy's
    population (popsize x free parameters) at the start and in each generation; one where
    the frame pins every parameter."""
    _, _, popsize, generations, free = _plan(frame, family, budget)
    n_free = int(np.count_nonzero(free))
    return popsize * n_free * (generations + 1) if n_free else 1


def baseline_humps(dx: float) -> dict[str, profiles.Profile]:
    """The humps a designer compares with, by name, on a grid of step ``dx`` [m]: the
    paper's trapezoidal and sinusoidal humps (70 mm × 3.6 m, 1 m ramps), the TRL round-top
    (Watts: 3.7 m × 75 mm circular arc), the calming reference (the Belgian 4.80 m × 0.12 m
    sinusoid) and a flat-top table (75 mm, 1:13 ramps, 2.5 m plateau: a UK bus-route
    table's slope)."""
    return {
        "paper's trapezoidal hump, 70 mm x 3.6 m": profiles.trapezoidal_hump(
            0.07, 3.6, 1.0, 0.0, dx=dx
        ),
        "paper's sinusoidal hump, 70 mm x 3.6 m": profiles.sinusoidal_hump(0.07, 3.6, 0.0, dx=dx),
        "TRL round-top hump, 75 mm x 3.7 m": profiles.circular_hump(0.075, 3.7, 0.0, dx=dx),
        "Belgian reference sinusoid, 120 mm x 4.80 m": profiles.sinusoidal_hump(
            0.12, 4.8, 0.0, dx=dx
        ),
        "flat-top table, 75 mm, 1:13 ramps, 2.5 m top": profiles.plateau(
            0.075, 2.5, 0.975, 0.0, dx=dx
        ),
    }


def baselines(evaluator: Evaluator) -> list[Candidate]:
    """The baselines (:func:`baseline_humps`) judged in the design's frame, in the same
    frame and by the same test as the candidates."""
    humps = baseline_humps(evaluator.dx)
    return [evaluator.evaluate(f"baseline:{name}", {}, hump) for name, hump in humps.items()]


def calming_height_band(
    evaluator: Evaluator,
    profile: profiles.Profile,
    *,
    low: float = 0.7,
    high: float = 1.3,
    steps: int = 7,
) -> tuple[float, float] | None:
    """The built heights [m] between which ``profile``, its shape scaled in height only,
    still calms every car with margins >= 0 (the construction tolerance of calming), each
    scale judged again by the design's cars and thresholds (0.2 s a car); by bisection of
    the scale over [``low``, 1] and [1, ``high``] in ``steps`` halvings each (0.3 / 2^7:
    0.23 mm on 100 mm). The cars are not linear once a wheel leaves the road, so the band
    is judged, not scaled from the margins. None where the hump does not calm at its own
    height; an edge at ``low`` or ``high`` means at least that far."""
    criterion = dataclasses.replace(evaluator.criterion, min_margin=0.0)

    def calms(k: float) -> bool:
        scaled = profiles.Profile(profile.x, k * profile.z)
        for (car, seat), reference in zip(evaluator.cars, evaluator.reference_curves, strict=True):
            curve = calming.calming_curve(car, scaled, evaluator.speeds, seat_position=seat)
            if not criterion.evaluate(curve, reference).feasible:
                return False
        return True

    if not calms(1.0):
        return None

    def edge(inside: float, outside: float) -> float:
        if calms(outside):
            return outside
        for _ in range(steps):
            middle = 0.5 * (inside + outside)
            inside, outside = (middle, outside) if calms(middle) else (inside, middle)
        return inside

    height = float(np.max(profile.z))
    return edge(1.0, low) * height, edge(1.0, high) * height


def pareto_front(candidates: Iterable[Candidate]) -> list[Candidate]:
    """The legal candidates that no other beats on both the calming margin (larger is
    better) and the objective (smaller is better), by increasing margin."""
    legal = [c for c in candidates if c.legal and np.isfinite(c.objective)]
    legal.sort(key=lambda c: (-c.calming.margin, c.objective))
    front, best = [], math.inf
    for c in legal:  # by decreasing margin: keep each that lowers the objective
        if c.objective < best:
            front.append(c)
            best = c.objective
    return front[::-1]
