"""A day of traffic: the exposure of each receiver and floor over the periods of a day.

A ``[traffic]`` section gives vehicles per hour by class (a vehicle at a speed: one case
of the scenario) for each period (default day 07-23 and night 23-07). Every passage of a
class gives that class's numbers -- exactly for a deterministic road (a hump: every
vehicle of a class at a speed gives the same passage), as expectations for a rough road by
spectra -- so over a period T with n_c passages of class c:

- the vibration dose value adds by fourth powers (BS 6472-1), and passages arriving at
  Poisson times also overlap: E VDV_T⁴ = Σ_c n_c VDV_c⁴ + 3 (Σ_c n_c E_c)² / T, with
  E_c = ∫ a_w² dt of one passage (:func:`period_vdv`; the second term is the overlap,
  from the cumulants of shot noise). The estimated VDV (1.4 a_rms t^(1/4) per event,
  :func:`roadvib.reception.weighting.event_estimated_vdv`) is an estimate per event and
  adds by fourth powers without it;
- UNI 9614:2017 takes V_imm = mean + 1.8 σ of the period's event maxima
  (:func:`roadvib.reception.standards.uni9614`);
- FTA sorts the source by its events per day (frequent, occasional, infrequent) and
  judges the level of the passages against that class's criterion; the events above it
  are counted;
- the long-term band levels follow from Campbell's theorem (:mod:`roadvib.stochastic.traffic`).

BS 6472-1 is judged on the period's VDV, not on one pass. The ``traffic`` block of
``results.json`` is :mod:`roadvib.results.traffic`'s.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.reception import standards
from roadvib.reception.assessment import FTA_LAND_USE, settings_note

__all__ = [
    "DEFAULT_PERIODS",
    "OVERLAP_WARNING",
    "Period",
    "expected_events_above",
    "fta_event_class",
    "law_of",
    "occupancy_of",
    "overlap_of",
    "period_assessments",
    "period_events",
    "period_vdv",
    "periods_of",
]


@dataclass(frozen=True)
class Period:
    """A period of the day, from ``start_hour`` to ``end_hour`` [h] (past midnight when
    ``end_hour`` < ``start_hour``; equal hours: the whole day)."""

    name: str
    start_hour: float
    end_hour: float

    @property
    def hours(self) -> float:
        """Its length [h]."""
        return (self.end_hour - self.start_hour) % 24.0 or 24.0


#: BS 6472-1's periods: the 16 h day 07:00-23:00 and the 8 h night 23:00-07:00.
DEFAULT_PERIODS = (Period("day", 7.0, 23.0), Period("night", 23.0, 7.0))


def periods_of(traffic: Mapping[str, Any]) -> list[Period]:
    """The periods of a resolved ``[traffic]`` section (default :data:`DEFAULT_PERIODS`)."""
    given = traffic.get("periods") or []
    if not given:
        return list(DEFAULT_PERIODS)
    return [Period(p["name"], p["start_hour"], p["end_hour"]) for p in given]


def period_vdv(
    vdv: npt.ArrayLike,
    counts: npt.ArrayLike,
    weighted_energy: npt.ArrayLike | None = None,
    period_s: float | None = None,
) -> npt.NDArray[np.float64]:
    """VDV of a period from its classes' passages [m/s^1.75].

    Without ``weighted_energy``: (Σ_c n_c VDV_c⁴)^(1/4), passages that never overlap
    (and an estimate per event, such as eVDV, that adds so by definition). With it, the
    expected VDV⁴ of passages at Poisson times over the period T:

        E VDV_T⁴ = Σ_c n_c VDV_c⁴ + 3 (Σ_c n_c E_c)² / T.

    Why: the weighted acceleration is shot noise a(t) = Σ_k p_k(t - t_k), and at any
    instant its cumulants are κ_m = Σ_c λ_c ∫ p_c^m dt (λ_c = n_c / T). A pass's weighted
    acceleration has zero mean (κ_1 = 0: Wb removes DC), so E a⁴ = κ_4 + 3 κ_2², and
    E ∫_T a⁴ dt = T (κ_4 + 3 κ_2²). The first term is the passages alone; the second,
    3 T (Σ λ_c E_c)², the pairs that overlap. For one class it adds 3 λ D to the VDV⁴,
    D = E²/VDV⁴ the pass's effective duration [s] (:func:`overlap_of`). The overlap term
    holds for passes of zero mean only (∫ a_w dt = 0, true of a weighted acceleration); a
    pulse of non-zero mean adds the κ_1 terms 4 κ_1 κ_3 + 6 κ_1² κ_2 + κ_1⁴, left out here
    (an independent review found the formula 0.35–0.95 × a Monte Carlo for a one-signed bump).

    Parameters
    ----------
    vdv : array_like, shape (n_classes, ...)
        VDV of one passage of each class [m/s^1.75].
    counts : array_like, shape (n_classes,)
        Passages of each class in the period [-], >= 0.
    weighted_energy : array_like, shape (n_classes, ...), optional
        E_c = ∫ a_w² dt of one passage of each class, with the weighting of ``vdv``
        [m²/s³] (``wb_energy_m2_s3`` of the receiver metrics).
    period_s : float, optional
        The period T [s], > 0; needed with ``weighted_energy``.
    """
    vdv = np.asarray(vdv, dtype=float)
    counts = np.asarray(counts, dtype=float)
    if np.any(counts < 0):
        raise ValueError(f"counts must be >= 0 passages, got {counts.tolist()}")
    weights = counts.reshape(counts.shape + (1,) * (vdv.ndim - 1))
    fourth = np.sum(weights * vdv**4, axis=0)
    if weighted_energy is not None:
        if period_s is None or not period_s > 0:
            raise ValueError(f"period_s must be > 0 s with weighted_energy, got {period_s!r}")
        energy = np.sum(weights * np.asarray(weighted_energy, dtype=float), axis=0)
        fourth = fourth + 3.0 * energy**2 / period_s
    returned: npt.NDArray[np.float64] = fourth**0.25
    return returned


def overlap_of(
    vdv: npt.ArrayLike, counts: npt.ArrayLike, weighted_energy: npt.ArrayLike, period_s: float
) -> npt.NDArray[np.float64]:
    """How much the passages of a period overlap [-]: (Σ_c n_c E_c)² / (T Σ_c n_c VDV_c⁴),
    for one class the rate times the pass's effective duration E²/VDV⁴ (a rectangular
    pulse: its length). The overlap term of :func:`period_vdv` is 3 times this times the
    separate passages' VDV⁴; 0 where no passage has any dose. Parameters as
    :func:`period_vdv`."""
    vdv = np.asarray(vdv, dtype=float)
    counts = np.asarray(counts, dtype=float)
    weights = counts.reshape(counts.shape + (1,) * (vdv.ndim - 1))
    fourth = np.sum(weights * vdv**4, axis=0) * period_s
    energy = np.sum(weights * np.asarray(weighted_energy, dtype=float), axis=0)
    returned: npt.NDArray[np.float64] = np.divide(
        energy**2, fourth, out=np.zeros_like(fourth), where=fourth > 0
    )
    return returned


def occupancy_of(durations: npt.ArrayLike, per_hour: npt.ArrayLike) -> float:
    """The passages in progress at a random instant [-]: Σ_c λ_c t_c, the rates λ_c
    [1/s] times the event durations t_c [s] (the eVDV's, ``event_duration_s``), which is
    also, while small, the chance that a passage starts while another is in progress
    (Poisson arrivals: 1 - exp(-Σ_c λ_c t_c)).

    Parameters
    ----------
    durations : array_like, shape (n_classes,)
        Event duration of one passage of each class [s].
    per_hour : array_like, shape (n_classes,)
        Passages per hour of each class [1/h].
    """
    rates = np.asarray(per_hour, dtype=float) / 3600.0
    return float(np.sum(rates * np.asarray(durations, dtype=float)))


#: Passages in progress at once above which a period is warned about
#: (:func:`occupancy_of`): its VDV counts the overlap (:func:`period_vdv`), but a
#: passage's event maximum, eVDV and FTA level take each passage alone, and one passage in
#: ten then shares its event with another.
OVERLAP_WARNING = 0.1


def law_of(values: Mapping[str, Any], draws_key: str, key: str, j: int) -> npt.NDArray[np.float64]:
    """One passage's law of a number at location ``j``: its sorted draws over a rough
    road (a spectral case), or the one value of a deterministic passage."""
    draws = values.get(draws_key)
    if draws is not None:
        return np.asarray(draws[j], dtype=float)
    return np.array([float(values[key][j])])


def period_events(
    laws: Sequence[npt.NDArray[np.float64]], counts: npt.ArrayLike, n_events: int
) -> npt.NDArray[np.float64]:
    """The period's ``n_events`` event values as a stratified sample of the mixture of
    the classes' laws, class c weighted by its passages n_c: its quantiles are the
    period's (the i-th of n at probability (i + 1/2)/n). A deterministic class (one value)
    repeats that value n_c times, as the passages do.

    Parameters
    ----------
    laws : list of ndarray
        Per class, sorted draws (or one value) of one passage's number [unit].
    counts : array_like, shape (n_classes,)
        Passages per class in the period.
    n_events : int
        How many events to return (the period's passages, rounded), >= 1.
    """
    counts = np.asarray(counts, dtype=float)
    values = np.concatenate(laws)
    weights = np.concatenate(
        [np.full(law.size, c / law.size) for law, c in zip(laws, counts, strict=True)]
    )
    order = np.argsort(values, kind="stable")
    cumulative = np.cumsum(weights[order])
    probability = (np.arange(n_events) + 0.5) / n_events * cumulative[-1]
    index = np.minimum(np.searchsorted(cumulative, probability), values.size - 1)
    returned: npt.NDArray[np.float64] = values[order][index]
    return returned


def expected_events_above(
    laws: Sequence[npt.NDArray[np.float64]], counts: npt.ArrayLike, limit: float
) -> float:
    """Expected passages whose number exceeds ``limit``: Σ_c n_c P(X_c > limit), P the
    fraction of class c's draws above it (1 or 0 for a deterministic class)."""
    counts = np.asarray(counts, dtype=float)
    return float(sum(c * np.mean(law > limit) for law, c in zip(laws, counts, strict=True)))


def fta_event_class(events_per_day: float, table: standards.TableSource | None = None) -> str:
    """FTA's class of a source by its events per day: "frequent" above the table's
    ``frequent_more_than_per_day`` (70), "occasional" from ``occasional_at_least_per_day``
    (30), else "infrequent"; a table without occasional criteria has frequent and
    infrequent only (70 a day)."""
    table = standards.load_table("fta" if table is None else table)
    classes = table.get("event_classes", {})
    frequent = float(classes.get("frequent_more_than_per_day", 70.0))
    if events_per_day > frequent:
        return "frequent"
    occasional = classes.get("occasional_at_least_per_day")
    if occasional is not None and events_per_day >= float(occasional):
        return "occasional"
    return "infrequent"


def _no_verdict(
    standard: str, quantity: str, value: float, unit: str, why: str
) -> standards.Assessment:
    return standards.Assessment(
        standard=standard,
        quantity=quantity,
        value=value,
        limit=float("nan"),
        unit=unit,
        ratio=float("nan"),
        verdict=standards.NO_LIMIT,
        explanation=why,
    )


def _uni9614_period(
    values: Sequence[Mapping[str, Any]],
    j: int,
    counts: npt.NDArray[np.float64],
    period: Period,
    settings: Mapping[str, Any],
    expected: bool,
) -> standards.Assessment | None:
    """UNI 9614 over a period: V_imm = mean + 1.8 σ of the period's event maxima (each
    class's law weighted by its passages, :func:`period_events`); None without passages."""
    n_events = int(np.rint(counts.sum()))
    if n_events == 0:
        return None
    laws = [law_of(v, "wm_event_maximum_draws_m_s2", "wm_event_maximum_m_s2", j) for v in values]
    events = period_events(laws, counts, n_events)
    try:
        a = standards.uni9614(events, building_use=settings["building_use"], period=period.name)
    except ValueError as exc:
        # a period the standard has no limit for: the value, no verdict
        factor = float(standards.load_table("uni9614").get("statistic_sigma_factor", 1.8))
        spread = np.std(events, ddof=1) if events.size > 1 else 0.0
        return _no_verdict(
            "UNI 9614", "V_sor", float(events.mean() + factor * spread), "m/s²", str(exc)
        )
    hours = f"; the {period.name} taken as {period.start_hour:g}-{period.end_hour:g} h"
    drawn = "; each class's event maxima drawn over the road" if expected else ""
    return replace(a, explanation=f"{a.explanation}{hours}{drawn}")


def period_assessments(
    values: Sequence[Mapping[str, Any]],
    j: int,
    counts: npt.ArrayLike,
    period: Period,
    daily: float,
    settings: Mapping[str, Any],
    *,
    expected: bool = False,
) -> list[standards.Assessment]:
    """The verdicts of location ``j`` over one period.

    Parameters
    ----------
    values : list of dict
        Per traffic class, the :func:`roadvib.reception.assessment.receiver_metrics` of its passage
        (arrays over locations).
    j : int
        The location.
    counts : array_like, shape (n_classes,)
        Passages of each class in the period.
    period : Period
    daily : float
        Passages per day of all classes (FTA's event class).
    settings : dict
        The scenario's resolved ``assessment`` section.
    expected : bool
        The classes are passages over a rough road by spectra: UNI 9614's mean + 1.8 σ and
        FTA's count come from each class's draws of its event maxima
        (``*_draws_*`` keys of the values, :func:`period_events`), and the explanations
        say so.
    """
    counts = np.asarray(counts, dtype=float)
    named = [n for n in dict.fromkeys(settings["standards"]) if n in ("uni9614", "bs6472_1", "fta")]
    passes = f"{period.name}, {counts.sum():.4g} passages"
    out = []
    for name in named:
        if name == "bs6472_1":
            vdv = float(
                period_vdv(
                    [v["vdv_wb_m_s175"][j] for v in values],
                    counts,
                    [v["wb_energy_m2_s3"][j] for v in values],
                    3600.0 * period.hours,
                )
            )
            if period.name in ("day", "night"):
                a = standards.bs6472_1(vdv, period=period.name)
            else:
                a = _no_verdict(
                    "BS 6472-1",
                    "VDV",
                    vdv,
                    "m/s^1.75",
                    "BS 6472-1 gives values for the 16 h day and the 8 h night: name a "
                    "period 'day' or 'night' to judge it",
                )
        elif name == "uni9614":
            judged = _uni9614_period(values, j, counts, period, settings, expected)
            if judged is None:
                continue
            a = judged
        else:
            present = counts > 0
            if not present.any():
                continue
            levels = np.array([v["fta_level_vdb"][j] for v in values])
            kind = fta_event_class(daily)
            a = standards.fta(
                float(levels[present].max()),
                land_use=FTA_LAND_USE.get(settings["building_use"], "residential"),
                event_frequency=kind,
            )
            laws = [law_of(v, "fta_level_draws_vdb", "fta_level_vdb", j) for v in values]
            above = expected_events_above(laws, counts, float(a.limit))
            a = replace(
                a,
                explanation=f"{a.explanation}; {daily:.4g} events/day: {kind}; "
                f"{above:.4g} passages above it"
                + (" (expected over the road)" if expected else ""),
            )
        # the period and the passages are the traffic's; the building use is a setting
        note = settings_note(name, settings, ("building_use",) if name != "bs6472_1" else ())
        explanation = f"{a.explanation}; {note}" if note else a.explanation
        out.append(
            replace(a, key=name, quantity=f"{a.quantity} ({passes})", explanation=explanation)
        )
    return out
