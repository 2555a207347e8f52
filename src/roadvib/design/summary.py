"""What a design says in words: the build sentence, the construction table, the tables of
baselines and of the best designs, and the criterion, all read from the ``design.json``
document (:func:`roadvib.design.outputs.design_document`).

One function makes each, and the terminal, ``design.json`` and the report all call it, so
they say the same thing: :func:`build_sentence` ("Build: flat-top table, 92 mm high, ...").
Lengths are given in m to the cm, heights in mm to the mm, PPV in mm/s to three figures,
margins in per cent; decibels compare worst PPVs, 20 log10(chosen / other).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.design import shapes

__all__ = [
    "FAMILY_WORDS",
    "baseline_rows",
    "build_sentence",
    "car_words",
    "comparison_baseline",
    "construction_table",
    "criterion_text",
    "family_words",
    "shape_details",
    "top_designs",
    "worst_ppv",
]

#: Each family in words, as a road engineer names the hump.
FAMILY_WORDS = {
    "sinusoidal": "sinusoidal hump",
    "circular": "round-top hump",
    "parabolic": "parabolic hump",
    "sin_power": "sine-power hump",
    "table": "flat-top table",
    "asymmetric": "asymmetric hump",
    "bspline": "free-form hump (B-spline)",
}
#: The table's ramp shapes in words (:data:`roadvib.design.shapes.RAMP_SHAPES`).
RAMP_WORDS = {"linear": "straight", "cosine": "half-cosine", "smoothstep": "S-shaped"}
#: The cars of ``calming.cars`` in words.
CAR_WORDS = {
    "passenger_car": "the passenger car",
    "literature_half_car": "the half car of published examples",
}
#: The calming measures in words (:data:`roadvib.design.calming.MEASURES`).
MEASURE_WORDS = {
    "peak": "peak vertical acceleration",
    "wk_peak": "peak Wk-weighted vertical acceleration (ISO 2631-1)",
    "vdv": "vibration dose value of the Wk-weighted vertical acceleration",
}
#: What the search minimised, in words.
OBJECTIVE_WORDS = {
    "ppv": "worst PPV",
    "building_band": "worst 5-30 Hz band velocity",
    "limit_ratio": "worst ratio to a standard's limit",
}
#: Two feasible designs of one family closer than this in height [m] and length [m] are
#: one design in :func:`top_designs` (the search revisits its best point many times).
SAME_HEIGHT, SAME_LENGTH = 0.001, 0.05
#: The standard whose ratio the build sentence gives when the site judges it: the one for
#: PPV (the search's default objective).
PPV_STANDARD = "DIN 4150-3"
KMH = 3.6  # [km/h per m/s]


def family_words(entry: dict[str, Any]) -> str:
    """A candidate's or baseline's kind of hump in words."""
    family: str = entry["family"]
    if family.startswith("baseline:"):
        return family.removeprefix("baseline:")
    return FAMILY_WORDS.get(family, family)


def _slope(entry: dict[str, Any]) -> str:
    slope = entry["geometry"]["max_slope"]
    return f"steepest slope 1:{1 / slope:.3g}" if slope > 0 else "flat"


def shape_details(entry: dict[str, Any]) -> str:
    """What sets the shape apart, in words and units: ramps and top of a table, radius of an
    arc, exponent, steepest slope ("2.86 m half-cosine ramps, 2.36 m top")."""
    family, p = entry["family"], entry["parameters"]
    if family == "table":
        shape = shapes.ramp_shape_name(p["ramp_shape"])
        text = f"{p['ramp_length']:.2f} m {RAMP_WORDS[shape]} ramps"
        if shape == "linear" and p["fillet_radius"] > 0:
            text += f" rounded with {p['fillet_radius']:.2f} m fillets"
        return f"{text}, {p['plateau_length']:.2f} m top"
    if family == "asymmetric":
        return (
            f"{p['on_ramp_length']:.2f} m half-cosine ramp up, "
            f"{p['off_ramp_length']:.2f} m ramp down"
        )
    if family == "circular":
        h, length = p["height"], p["length"]
        radius = (length**2 / 4 + h**2) / (2 * h)
        return f"circular arc of radius {radius:.1f} m, {_slope(entry)}"
    if family == "sin_power":
        return f"sine to the power {p['exponent']:.2f}, {_slope(entry)}"
    if family == "bspline":
        n = sum(1 for k in p if k.startswith("control_"))
        return f"free form on {n} control heights, {_slope(entry)}"
    if family == "sinusoidal":
        return f"sine-squared profile, {_slope(entry)}"
    if family == "parabolic":
        return f"parabolic profile, {_slope(entry)}"
    return _slope(entry)


def car_words(doc: dict[str, Any]) -> list[str]:
    """The cars of ``calming.cars`` in words ("the passenger car", ...)."""
    return [CAR_WORDS.get(c["model"], c["model"]) for c in doc["calming"]["cars"]]


def _and(words: list[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def _mm_s(value_m_s: float) -> str:
    return f"{1e3 * value_m_s:.3g}"


def _db(chosen: float, other: float) -> float:
    return 20 * math.log10(chosen / other)


def worst_ppv(entry: dict[str, Any]) -> dict[str, Any] | None:
    """Where a legal hump's PPV is worst: ``ppv_m_s`` [m/s], ``run`` (its label),
    ``receiver`` (index) and ``ratios`` there (standard -> ratio to its limit [-]); None
    for an illegal hump (not crossed by the heavy vehicles)."""
    vibration = entry.get("vibration")
    if vibration is None:
        return None
    ppv = np.asarray(vibration["ppv_m_s"], dtype=float)
    i, k = np.unravel_index(int(np.argmax(ppv)), ppv.shape)
    ratios = vibration.get("ratios") or []
    return {
        "ppv_m_s": float(ppv[i, k]),
        "run": vibration["runs"][i],
        "run_index": int(i),
        "receiver": int(k),
        "ratios": dict(ratios[i][k]) if ratios else {},
    }


def legal_worst_ppv(entry: dict[str, Any]) -> dict[str, Any]:
    """:func:`worst_ppv` of a hump known to be legal (a feasible candidate, a legal
    baseline); a ValueError for an illegal one, which has no vibration."""
    worst = worst_ppv(entry)
    if worst is None:
        raise ValueError(f"{family_words(entry)}: an illegal hump has no worst PPV")
    return worst


def _where(doc: dict[str, Any], entry: dict[str, Any], worst: dict[str, Any]) -> str:
    """The worst receiver in words: "3 m from the wheel line" (and the run when there
    are several)."""
    receiver = doc["site"]["receivers"][worst["receiver"]]
    distance = receiver["distance_m"]
    if receiver["name"].strip() in (f"{distance:g} m", f"{distance:g}m"):
        text = f"{distance:g} m from the wheel line"
    else:
        text = f"{receiver['name']} ({distance:.3g} m from the nearest wheel line)"
    if len(entry["vibration"]["runs"]) > 1:
        text += f", {worst['run']}"
    return text


def _ratio_words(ratios: dict[str, float]) -> str:
    if not ratios:
        return ""
    name = PPV_STANDARD if PPV_STANDARD in ratios else max(ratios, key=lambda k: ratios[k])
    value = ratios[name]
    return f" ({name} ratio {value:.2f})" if value < 10 else f" ({name} ratio {value:.3g})"


def chosen(doc: dict[str, Any]) -> dict[str, Any] | None:
    """The chosen design's entry, or None."""
    entry: dict[str, Any] | None = None if doc["best"] is None else doc["candidates"][doc["best"]]
    return entry


def comparison_baseline(doc: dict[str, Any]) -> dict[str, Any] | None:
    """The baseline the build sentence compares with: the quietest (least worst PPV) that
    is legal and calms, else the quietest legal one; None without a legal baseline."""
    legal: list[dict[str, Any]] = [b for b in doc["baselines"] if b.get("vibration") is not None]
    if not legal:
        return None
    calming = [b for b in legal if b["feasible"]]
    return min(calming or legal, key=lambda b: legal_worst_ppv(b)["ppv_m_s"])


def build_sentence(doc: dict[str, Any]) -> str:
    """The design's answer in one paragraph, as the terminal and the report give it.

    "Build: <family>, <H> mm high, <L> m long (<shape>), centred at x = <x> m. Worst PPV
    <p> mm/s at <where> (DIN 4150-3 ratio <q>) against <p0> mm/s for <baseline> (<dB> dB).
    Calms <cars> with a <m> % margin." Without a feasible candidate, why there is none.
    """
    best = chosen(doc)
    n = len(doc["candidates"])
    if best is None:
        legal = sum(c["legal"] for c in doc["candidates"])
        calm = sum(bool(c["calming"]["feasible"]) for c in doc["candidates"])
        return (
            f"No design to build: none of the {n} candidates is both legal in the "
            f"{doc['frame']['name']!r} frame and calming ({legal} legal, {calm} calming "
            f"{_and(car_words(doc))}). Widen the budget (search.candidates), the families or "
            "the frame, or lower calming.min_margin."
        )
    g = best["geometry"]
    text = (
        f"Build: {family_words(best)}, {1e3 * g['height']:.0f} mm high, {g['length']:.2f} m "
        f"long ({shape_details(best)}), centred at x = {doc['site']['centre_m']:g} m."
    )
    worst = legal_worst_ppv(best)
    text += (
        f" Worst PPV {_mm_s(worst['ppv_m_s'])} mm/s at {_where(doc, best, worst)}"
        f"{_ratio_words(worst['ratios'])}"
    )
    base = comparison_baseline(doc)
    if base is not None:
        other = legal_worst_ppv(base)["ppv_m_s"]
        calms = "" if base["feasible"] else "; it does not calm"
        text += (
            f" against {_mm_s(other)} mm/s for the {family_words(base)} "
            f"({_db(worst['ppv_m_s'], other):+.1f} dB{calms})"
        )
    margin = f"{100 * best['calming']['margin']:.1f}"
    return text + f". Calms {_and(car_words(doc))} with {_article(margin)} {margin} % margin."


def _article(number: str) -> str:
    """'an' before a number said with a vowel sound (8, 11, 18, 80-89, 800...), else 'a'."""
    whole = number.split(".")[0].lstrip("-+")
    spoken = (
        whole.startswith("8")
        or (whole in ("11", "18"))
        or (len(whole) in (5, 6) and whole[:2] in ("11", "18"))
    )
    return "an" if spoken else "a"


def baseline_rows(doc: dict[str, Any]) -> list[dict[str, Any]]:
    """Every baseline: ``name``, ``legal``, ``why`` (what breaks the frame), worst
    ``ppv_m_s`` (None when illegal), ``db`` of the chosen design against it (None without
    either PPV), calming ``margin`` [-] and ``calms``."""
    best = chosen(doc)
    best_ppv = None if best is None else legal_worst_ppv(best)["ppv_m_s"]
    rows = []
    for b in doc["baselines"]:
        worst = worst_ppv(b)
        ppv = None if worst is None else worst["ppv_m_s"]
        rows.append(
            {
                "name": family_words(b),
                "legal": b["legal"],
                "why": "; ".join(b["violations"]),
                "ppv_m_s": ppv,
                "db": None if ppv is None or best_ppv is None else _db(best_ppv, ppv),
                "margin": b["calming"]["margin"],
                "calms": bool(b["calming"]["feasible"]),
                "objective": b["objective"],
            }
        )
    return rows


def top_designs(doc: dict[str, Any], n: int = 10) -> list[dict[str, Any]]:
    """Up to ``n`` feasible designs by increasing objective, one of each near-duplicate
    (same family within :data:`SAME_HEIGHT` and :data:`SAME_LENGTH`): ``index``,
    ``family``, ``height_m``, ``length_m``, ``details``, ``margin`` [-], ``ppv_m_s`` and
    ``objective``, the chosen design first."""
    feasible = sorted(
        (c for c in doc["candidates"] if c["feasible"] and c["objective"] is not None),
        key=lambda c: c["objective"],
    )
    out: list[dict[str, Any]] = []
    for c in feasible:
        g = c["geometry"]
        if any(
            o["family_key"] == c["family"]
            and abs(o["height_m"] - g["height"]) < SAME_HEIGHT
            and abs(o["length_m"] - g["length"]) < SAME_LENGTH
            for o in out
        ):
            continue
        out.append(
            {
                "index": c["index"],
                "family_key": c["family"],
                "family": family_words(c),
                "height_m": g["height"],
                "length_m": g["length"],
                "details": shape_details(c),
                "margin": c["calming"]["margin"],
                "ppv_m_s": legal_worst_ppv(c)["ppv_m_s"],
                "objective": c["objective"],
            }
        )
        if len(out) == n:
            break
    return out


def construction_table(
    profile_x: npt.ArrayLike, profile_z: npt.ArrayLike, *, datum: float, step: float
) -> dict[str, Any]:
    """Stations of a hump from its start to its end inclusive, every ``step`` [m] and the
    end, with the height there in whole mm.

    Parameters
    ----------
    profile_x, profile_z : array_like
        The hump from x = 0 [m], its height [m] (linear between the points).
    datum : float
        Where station 0 (the hump's start) lies on the road [m].
    step : float
        Distance between stations [m].

    Returns
    -------
    dict
        ``stations_m`` (from the hump's start), ``road_x_m`` (datum + station) [m] and
        ``heights_mm`` [mm, integers].
    """
    x, z = np.asarray(profile_x, dtype=float), np.asarray(profile_z, dtype=float)
    length = float(x[-1] - x[0])
    count = math.floor(length / step + 1e-9)
    stations = step * np.arange(count + 1)
    if length - stations[-1] > 1e-6:  # the end, where the grid of stations misses it
        stations = np.r_[stations, length]
    heights = np.interp(x[0] + stations, x, z)
    return {
        "stations_m": [round(float(s), 6) for s in stations],
        "road_x_m": [round(float(datum + s), 6) for s in stations],
        "heights_mm": [round(float(1e3 * h)) for h in heights],
    }


def _speed(v: float) -> str:
    return f"{KMH * v:.3g} km/h"


def reference_words(doc: dict[str, Any]) -> str:
    """The calming reference hump in words."""
    ref = doc["calming"]["reference"]
    if ref.get("parameters") is None:
        return "the Belgian sinusoid, 120 mm x 4.80 m (Royal Decree of 9 October 1998)"
    family = shapes.FAMILIES[ref["family"]]
    params = ref["parameters"]
    return (
        f"a {FAMILY_WORDS.get(ref['family'], ref['family'])} {1e3 * params[0]:.0f} mm x "
        f"{family.length(params):.2f} m"
    )


def criterion_text(doc: dict[str, Any]) -> str:
    """A paragraph on the calming criterion and the choice: the reference hump, the design
    speed, the three conditions and the contact one, the relative margins, each car's
    levels, and what was minimised."""
    calm = doc["calming"]
    v_d = calm["design_speed"]
    measure = MEASURE_WORDS[calm["measure"]]
    cars = car_words(doc)
    levels = []
    first = doc["candidates"][0] if doc["candidates"] else None
    for words, car in zip(cars, first["calming"]["cars"] if first else [], strict=False):
        levels.append(
            f"{words}: {car['comfortable_max']:.3g} and {car['uncomfortable_min']:.3g} "
            f"{'m/s^1.75' if calm['measure'] == 'vdv' else 'm/s2'}"
        )
    if calm.get("explicit_thresholds"):
        source = "The levels are given in the design file (calming.comfortable_max, "
        source += "calming.uncomfortable_min)"
    else:
        source = (
            f"The levels are those of the reference hump, {reference_words(doc)}, crossed by "
            f"each car at its design speed {_speed(calm['reference']['design_speed'])} and "
            "10 km/h faster"
        )
    margin = 100 * calm["min_margin"]
    return (
        f"A hump calms when a car that keeps to the design speed V_d = {_speed(v_d)} is "
        f"comfortable and a faster one is not. Discomfort is the {measure} at the driver's "
        "seat of a pitch-plane model of each car, crossing every 2 km/h from "
        f"{_speed(max(v_d - 10 / KMH, 5 / KMH))} to {_speed(v_d + 30 / KMH)}. For every car, "
        f"(i) from V_d + 10 km/h ({_speed(v_d + 10 / KMH)}) up the hump must be at least as "
        "uncomfortable as the uncomfortable level; (ii) at V_d and below no more "
        "uncomfortable than the comfortable level; (iii) the discomfort must not fall as "
        f"the speed rises between V_d - 10 and V_d + 30 km/h; and the car's wheels must "
        f"keep the road at V_d. {source}"
        + (f" ({'; '.join(levels)})" if levels else "")
        + ". Each of (i)-(iii) is a relative margin, the share by which the condition is "
        "met (a fast margin of 5 % means 5 % more discomfort than needed at V_d + 10 km/h, "
        "a slow margin of 5 % means 5 % less than allowed at V_d); each must reach "
        f"{margin:.0f} % for every car, and a design's margin is the least of them. While "
        "the wheels keep the road the seat acceleration is proportional to the hump's "
        "height, so a margin of 5 % is about 5 % of the height to build on (the "
        "construction table gives the heights judged again). Among the humps that are "
        "legal in the "
        f"{doc['frame']['name']!r} frame and calm every car, the one whose "
        f"{OBJECTIVE_WORDS[doc['search']['objective']]} at the receivers is lowest is "
        "chosen; the baselines are judged by the same test."
    )
