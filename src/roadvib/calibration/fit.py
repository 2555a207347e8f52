"""The fit: a χ² misfit, a seeded global search, a local refinement, and the ensemble of
acceptable models that gives each parameter its band and the trade-offs between them.

χ² = Σ ((c_fit - c_meas) / σ_c)² over the dispersion curve + Σ ((ln|Y_fit| - ln|Y_meas|) /
σ_lnY)² over the mobilities, every residual weighted by its stated standard deviation. The
search variables are the logarithms of the free parameters (:mod:`.model`):

1. ``scipy.optimize.differential_evolution`` (seeded; Latin-hypercube start; no polish),
   optionally on a process pool (``workers``); with mobilities it fits every
   ``search_stride``-th measured frequency (a trial model's cost is proportional to the
   number of frequencies), and only the refinement and the draws below, on all the data,
   enter the ensemble;
2. ``scipy.optimize.least_squares`` (trust-region reflective, inside the bounds) from its
   best, which also gives the Jacobian J of the normalised residuals at the optimum: the
   curvature covariance C = (JᵀJ)⁻¹ of the log-parameters and its correlation matrix;
3. the ensemble: every model evaluated (search, refinement, the 6 k points where each
   parameter is extreme on the linearised region's ellipsoid, and ``draws`` models drawn
   from N(x_best, C) widened to it, inside the bounds) with χ² ≤ χ²_best + Δχ²,
   Δχ² = chi2.ppf(confidence, k) for k free parameters (the joint confidence region of
   the linearised problem; Press et al. 2007, *Numerical Recipes*, 3rd ed., §15.6.5).
   Where χ²_best exceeds its n - k degrees of freedom (the stated uncertainties too
   small), Δχ² is scaled by χ²_best / (n - k) unless ``scale_to_misfit = false``. Each
   parameter's band is the range the ensemble spans (the projection of the region).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from roadvib import progress
from roadvib.calibration.measurements import DispersionData, MobilityData
from roadvib.calibration.model import Profile, build_ground, fast_dispersion, mobility

__all__ = ["FitResult", "FitSettings", "Problem", "fit"]

#: Residual given to a frequency where a trial profile has no fundamental mode below its
#: half-space's c_s (a stiff layer over softer ground can make it leaky): 30 σ.
NO_MODE_RESIDUAL = 30.0


@dataclass(frozen=True)
class FitSettings:
    """The search's settings (the calibration file's ``[fit]``)."""

    seed: int = 1
    popsize: int = 10  # DE population per free parameter
    maxiter: int = 60  # DE generations
    tol: float = 0.01  # DE relative tolerance of the population's spread of χ²
    local_evaluations: int = 400  # most χ² evaluations of the refinement
    confidence: float = 0.9
    draws: int = 200  # models drawn from the curvature for the ensemble
    members: int = 64  # most members written to ground.toml
    scale_to_misfit: bool = True
    workers: int = 1
    dispersion_grid: int = 100  # trial velocities of the dispersion scan
    search_stride: int = 4  # the global search fits every n-th mobility frequency
    edges: bool = True  # evaluate each parameter's extremes of the linearised region


@dataclass
class Problem:
    """The misfit of a profile to the measurements; every evaluation is recorded."""

    profile: Profile
    dispersion: DispersionData | None
    mobility: MobilityData | None
    dispersion_grid: int = 120
    history_x: list[np.ndarray] = field(default_factory=list)
    history_chi2: list[float] = field(default_factory=list)
    on_evaluation: Callable[[], None] | None = None

    @property
    def n_data(self) -> int:
        """The number of residuals [-]."""
        n = 0 if self.dispersion is None else self.dispersion.frequency.size
        return n + (0 if self.mobility is None else self.mobility.distance.size)

    def forward(self, x: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The fitted dispersion velocities [m/s] and mobility magnitudes [m/s/N] of the
        profile ``x`` at the measured points (None for a measurement not given)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # trial profiles may be implausible on purpose
            ground = build_ground(self.profile.values(x), self.profile.names)
            c = y = None
            if self.dispersion is not None:
                c = fast_dispersion(ground, self.dispersion.frequency, n_grid=self.dispersion_grid)
            if self.mobility is not None:
                m = self.mobility
                y = np.abs(mobility(ground, m.distance, m.frequency))
        return c, y

    def residuals(self, x: np.ndarray) -> np.ndarray:
        """The normalised residuals of the profile ``x`` (search variables)."""
        try:
            c, y = self.forward(np.asarray(x, dtype=float))
        except ValueError:  # a material no solid has (ν from c_p out of range)
            r = np.full(self.n_data, NO_MODE_RESIDUAL)
        else:
            parts = []
            if c is not None:
                d = self.dispersion
                rd = (c - d.phase_velocity) / d.std
                parts.append(np.where(np.isfinite(rd), rd, NO_MODE_RESIDUAL))
            if y is not None:
                m = self.mobility
                parts.append((np.log(y) - np.log(m.magnitude)) / m.log_std)
            r = np.concatenate(parts)
        self.history_x.append(np.array(x, dtype=float))
        self.history_chi2.append(float(r @ r))
        if self.on_evaluation is not None:
            self.on_evaluation()
        return r

    def coarse(self, stride: int) -> Problem:
        """The same misfit on every ``stride``-th distinct mobility frequency (the global
        search's cheaper problem; itself when there are no mobilities or stride is 1)."""
        if self.mobility is None or stride <= 1:
            return self
        m = self.mobility
        keep = np.isin(m.frequency, np.unique(m.frequency)[::stride])
        sub = MobilityData(m.distance[keep], m.frequency[keep], m.magnitude[keep], m.log_std[keep])
        return Problem(self.profile, self.dispersion, sub, self.dispersion_grid)

    def chi2(self, x: np.ndarray) -> float:
        """χ² of the profile ``x`` [-]."""
        r = self.residuals(x)
        return float(r @ r)


@dataclass
class FitResult:
    """What the fit found (search variables are log-parameters)."""

    x_best: np.ndarray
    chi2_best: float
    n_data: int
    covariance: np.ndarray
    correlation: np.ndarray
    delta_chi2: float
    ensemble_x: np.ndarray  # (n, k) every accepted model
    ensemble_chi2: np.ndarray
    members: np.ndarray  # indices into ensemble_x written to ground.toml, best first
    evaluations: int  # every model evaluated, the global search's included
    timing: dict[str, float]
    messages: list[str]


class _RecordingMap:
    """A ``map`` for differential_evolution on a process pool that records every
    evaluation in the parent's :class:`Problem` (each worker has its own copy)."""

    def __init__(self, problem: Problem, workers: int):
        import multiprocessing

        self.problem = problem
        self.pool = multiprocessing.get_context("spawn").Pool(workers)

    def __call__(self, func: Callable, iterable: Iterable) -> list[float]:
        xs = [np.asarray(x) for x in iterable]
        out = self.pool.map(func, xs)
        for x, c in zip(xs, out, strict=True):
            self.problem.history_x.append(x)
            self.problem.history_chi2.append(float(c))
            if self.problem.on_evaluation is not None:
                self.problem.on_evaluation()
        return out

    def close(self) -> None:
        self.pool.close()
        self.pool.join()


def _global(problem: Problem, bounds: list[tuple[float, float]], s: FitSettings) -> np.ndarray:
    from scipy.optimize import differential_evolution

    mapper = _RecordingMap(problem, s.workers) if s.workers > 1 else None
    if mapper is not None:  # the workers get a bare copy: no history, no progress bar
        bare = Problem(
            problem.profile, problem.dispersion, problem.mobility, problem.dispersion_grid
        )
        chi2 = _Chi2(bare)
    else:
        chi2 = problem.chi2
    try:
        found = differential_evolution(
            chi2,
            bounds,
            seed=s.seed,
            popsize=s.popsize,
            maxiter=s.maxiter,
            tol=s.tol,
            init="latinhypercube",
            polish=False,
            updating="deferred" if mapper is not None else "immediate",
            workers=mapper if mapper is not None else 1,
        )
    finally:
        if mapper is not None:
            mapper.close()
    return np.asarray(found.x)


@dataclass
class _Chi2:
    """χ² of a problem without recording (evaluated in a worker process)."""

    problem: Problem

    def __call__(self, x: np.ndarray) -> float:
        r = self.problem.residuals(x)
        self.problem.history_x.clear()  # a worker keeps nothing: the parent records
        self.problem.history_chi2.clear()
        return float(r @ r)


def _local(problem: Problem, x0: np.ndarray, bounds, s: FitSettings):
    from scipy.optimize import least_squares

    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    return least_squares(
        problem.residuals,
        x0,
        bounds=(lo, hi),
        method="trf",
        diff_step=1e-3,
        x_scale=1.0,
        max_nfev=max(1, s.local_evaluations // (x0.size + 1)),
    )


def _covariance(jac: np.ndarray) -> np.ndarray:
    """(JᵀJ)⁻¹ by the pseudo-inverse (an unresolved parameter gets a large variance)."""
    return np.linalg.pinv(jac.T @ jac, rcond=1e-12)


def _draw(
    problem: Problem, x_best: np.ndarray, cov: np.ndarray, bounds, s: FitSettings, delta: float
) -> None:
    """Evaluate the models that map the region χ² ≤ χ²_best + Δχ² around the best: for
    each parameter j the two points of the linearised region's ellipsoid where x_j is
    extreme, x_best ± t C e_j / sqrt(C_jj) (t = 0.8, 1, 1.25 × sqrt(Δχ²): the truth of a
    non-linear region lies near them), then ``s.draws`` models drawn from N(x_best, C)
    widened to the region (half by sqrt(Δχ²/k), half by sqrt(Δχ²)); all clipped to the
    bounds."""
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    k = x_best.size
    cov = np.where(np.isfinite(cov), cov, 0.0)
    # an unresolved parameter (huge variance) is limited to its bounds' width
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    scale = np.minimum(sd, hi - lo) / sd
    cov = cov * np.outer(scale, scale)
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    xs = []
    for j in range(k if s.edges else 0):
        direction = cov[:, j] / sd[j]
        for t in (0.8, 1.0, 1.25):
            xs += [
                x_best + t * math.sqrt(delta) * direction,
                x_best - t * math.sqrt(delta) * direction,
            ]
    if s.draws > 0:
        rng = np.random.default_rng(s.seed)
        half = s.draws // 2
        for widen, n in ((delta / k, half), (delta, s.draws - half)):
            xs += list(rng.multivariate_normal(x_best, max(widen, 1.0) * cov, n, method="svd"))
    for x in np.clip(np.array(xs), lo, hi):
        problem.chi2(x)


def _region(problem: Problem, found, settings: FitSettings, k: int) -> float:
    """Δχ² of the acceptance region (scaled as :func:`fit` scales it)."""
    delta = _delta(settings.confidence, k)
    chi2_best = 2.0 * float(found.cost)  # least_squares' cost is half the sum of squares
    dof = max(problem.n_data - k, 1)
    if settings.scale_to_misfit and chi2_best > dof:
        delta *= chi2_best / dof
    return delta


def _delta(confidence: float, k: int) -> float:
    from scipy.stats import chi2

    return float(chi2.ppf(confidence, k))


def _corr(cov: np.ndarray) -> np.ndarray:
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    out = cov / np.outer(sd, sd)
    return np.clip(out, -1.0, 1.0)


def _members(xs: np.ndarray, chi2: np.ndarray, n: int, seed: int) -> np.ndarray:
    """At most ``n`` members: the best, each parameter's extremes, then random ones."""
    order = np.argsort(chi2)
    chosen = [int(order[0])]
    for j in range(xs.shape[1]):
        for i in (int(np.argmin(xs[:, j])), int(np.argmax(xs[:, j]))):
            if i not in chosen:
                chosen.append(i)
    rest = [int(i) for i in order if int(i) not in chosen]
    rng = np.random.default_rng(seed)
    rng.shuffle(rest)
    return np.array((chosen + rest)[: max(n, 1)])


def fit(problem: Problem, settings: FitSettings, *, quiet: bool = True) -> FitResult:
    """Fit ``problem`` (module docstring); the progress and the remaining time on stderr
    (:mod:`roadvib.progress`) unless ``quiet``."""
    bounds = problem.profile.log_bounds()
    k = len(bounds)
    if k == 0:
        raise ValueError("the ground to fit has no free parameter: give a [lower, upper] pair")
    planned = (settings.maxiter + 1) * settings.popsize * k
    planned += settings.local_evaluations + settings.draws + (6 * k if settings.edges else 0)
    bar = progress.bar(
        total=planned, description="calibrate", unit="model", enabled=None if not quiet else False
    )
    problem.on_evaluation = lambda: bar.update(1)
    timing: dict[str, float] = {}
    messages: list[str] = []
    try:
        t0 = time.perf_counter()
        search = problem.coarse(settings.search_stride)
        search.on_evaluation = problem.on_evaluation
        x_global = _global(search, bounds, settings)
        t1 = time.perf_counter()
        timing["global_s"] = t1 - t0
        found = _local(problem, x_global, bounds, settings)
        t2 = time.perf_counter()
        timing["local_s"] = t2 - t1
        x_best = np.asarray(found.x)
        cov = _covariance(np.asarray(found.jac))
        _draw(problem, x_best, cov, bounds, settings, _region(problem, found, settings, k))
        timing["ensemble_s"] = time.perf_counter() - t2
    finally:
        bar.close()
        problem.on_evaluation = None
    xs = np.array(problem.history_x)
    chi2 = np.array(problem.history_chi2)
    i_best = int(np.argmin(chi2))
    chi2_best = float(chi2[i_best])
    x_best = xs[i_best]
    dof = max(problem.n_data - k, 1)
    delta = _delta(settings.confidence, k)
    if settings.scale_to_misfit and chi2_best > dof:
        messages.append(
            f"χ²_best = {chi2_best:.4g} exceeds its {dof} degrees of freedom: the stated "
            f"uncertainties look too small, Δχ² is scaled by {chi2_best / dof:.3g}"
        )
        delta *= chi2_best / dof
    accepted = np.flatnonzero(chi2 <= chi2_best + delta)
    ens_x, ens_chi2 = xs[accepted], chi2[accepted]
    members = _members(ens_x, ens_chi2, settings.members, settings.seed)
    timing["total_s"] = sum(timing.values())
    searched = len(search.history_chi2) if search is not problem else 0
    return FitResult(
        x_best=x_best,
        chi2_best=chi2_best,
        n_data=problem.n_data,
        covariance=cov,
        correlation=_corr(cov),
        delta_chi2=delta,
        ensemble_x=ens_x,
        ensemble_chi2=ens_chi2,
        members=members,
        evaluations=len(chi2) + searched,
        timing=timing,
        messages=messages,
    )
