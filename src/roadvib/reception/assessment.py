"""Reception policy: the numbers of each receiver and the verdicts of the standards.

:func:`receiver_metrics` turns one pass's :class:`~roadvib.motion.GroundMotion` into the
reception numbers (PPV, dominant frequency, 1/3-octave levels, weighted values). Each
standard a scenario can name is an entry of :data:`STANDARDS` -- name -> callable
``(values, k, settings) -> Assessment`` -- with the rules that map the scenario's settings
onto it written down beside it, so a new standard is one function and one registry line.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.motion import GroundMotion
from roadvib.reception import metrics, standards

__all__ = [
    "BUILDING_BAND",
    "FREE_FIELD_INDOOR_NOTE",
    "FREE_FIELD_STRUCTURAL_NOTE",
    "INDOOR",
    "LOCATION_STANDARDS",
    "LOWEST_TABLE_FREQUENCY",
    "ON_GRADE_NOTE",
    "PERIOD_STANDARDS",
    "SETTINGS_USED",
    "STANDARDS",
    "assess",
    "assess_location",
    "at_free_field",
    "band_levels",
    "building_band_velocity",
    "dominant_frequencies",
    "map_metrics",
    "receiver_metrics",
    "settings_note",
]

#: Lowest frequency of the structural-damage tables (DIN 4150-3, UNI 9916, BS 7385-2) [Hz].
LOWEST_TABLE_FREQUENCY = 1.0
#: Band in which the paper compares the humps (building floors resonate there) [Hz].
BUILDING_BAND = (5.0, 30.0)


#: Zero padding of the band analysis [s] (:data:`roadvib.reception.metrics.BAND_PADDED_DURATION`).
BAND_PADDED_DURATION = metrics.BAND_PADDED_DURATION


def band_levels(
    motion: GroundMotion, high: float | None = None, *, frequency_max: float | None = None
) -> metrics.ThirdOctaveBands:
    """1/3-octave RMS velocity over the record, 1 Hz to ``high`` [Hz] (m/s).

    :func:`roadvib.reception.metrics.third_octave_bands`, the one band definition (the
    record as a transient, zero-padded, through the IEC 61260-1 class-1 filters), up to
    ``high`` or the highest band the motion holds in full, whichever is lower: bands above
    :func:`~roadvib.reception.metrics.highest_complete_band` of ``frequency_max`` [Hz]
    (default the motion's ``metadata["frequency_max"]``, where a site's response records
    it) are left out, not reported with the propagation's roll-off in them (5-6 dB low in
    the band that straddles it).
    """
    if frequency_max is None:
        frequency_max = motion.metadata.get("frequency_max")
    high = 100.0 if high is None else high
    if frequency_max is not None:
        high = min(high, metrics.highest_complete_band(frequency_max))
    return metrics.third_octave_bands(motion, low=1.0, high=high, frequency_max=frequency_max)


def building_band_velocity(bands: metrics.ThirdOctaveBands) -> npt.NDArray[np.float64]:
    """RMS velocity in the building band (:data:`BUILDING_BAND`, the 1/3-octave bands of
    nominal 5 to 30 Hz together), the root of the sum of their mean squares [m/s]."""
    building = (bands.nominal_frequency >= BUILDING_BAND[0]) & (
        bands.nominal_frequency <= BUILDING_BAND[1]
    )
    returned: npt.NDArray[np.float64] = np.sqrt(np.sum(bands.rms[..., building] ** 2, axis=-1))
    return returned


def map_metrics(motion: GroundMotion) -> dict[str, npt.NDArray[np.float64]]:
    """The numbers of a vibration map at each receiver of ``motion`` [SI, arrays over
    receivers]: PPV [m/s], peak displacement [m], building-band velocity [m/s] and its
    level [dB re 1e-9 m/s], the numbers :func:`receiver_metrics` gives for a
    ``frequency_max`` of 32 Hz or more, where the 25 Hz band is complete (the
    ``reception`` of :func:`roadvib.ground.vibration_map.map_response`)."""
    band = building_band_velocity(band_levels(motion, BUILDING_BAND[1]))
    return {
        "ppv_m_s": metrics.ppv(motion),
        "peak_displacement_m": metrics.ppv(motion, quantity="displacement"),
        "building_band_velocity_m_s": band,
        "building_band_level_db": metrics.velocity_level(band),
    }


def dominant_frequencies(motion: GroundMotion) -> tuple[npt.NDArray[np.float64], list[str]]:
    """Dominant frequency at the peak of each receiver [Hz] and the method used.

    The zero-crossing half-cycle (DIN 4150-3 practice) where the peak half-cycle is bounded
    inside the record; otherwise (a quasi-static swell that never crosses zero) the
    spectral peak.
    """
    values, methods = [], []
    for k in range(motion.n_receivers):
        trace = motion.velocity[k]
        try:
            values.append(float(metrics.dominant_frequency(trace, motion.sampling_rate)))
            methods.append("zero_crossing")
        except ValueError:
            spectral = metrics.dominant_frequency(trace, motion.sampling_rate, method="spectral")
            values.append(float(spectral))
            methods.append("spectral")
    return np.array(values), methods


def receiver_metrics(motion: GroundMotion, frequency_max: float) -> dict[str, Any]:
    """The reception numbers of every receiver of one pass [SI, arrays over receivers]."""
    bands = band_levels(motion, frequency_max=frequency_max)
    frequency, method = dominant_frequencies(motion)
    wb = metrics.apply_weighting(motion, weighting="Wb")  # VDV and eVDV both take it
    evdv, event_duration = metrics.event_estimated_vdv(wb**2, motion.sampling_rate)
    return {
        "ppv_m_s": metrics.ppv(motion),
        "peak_displacement_m": metrics.ppv(motion, quantity="displacement"),
        "dominant_frequency_hz": frequency,
        "dominant_frequency_method": method,
        "band_nominal_hz": bands.nominal_frequency,
        "band_velocity_m_s": bands.rms,
        "band_level_db": bands.level_db,
        # the band mean square times the record's duration: the energy of the passage in
        # the band [m²/s], which does not depend on how long the record is
        "band_energy_m2_s": bands.rms**2 * (motion.time.size / motion.sampling_rate),
        "building_band_velocity_m_s": building_band_velocity(bands),
        "wm_event_maximum_m_s2": standards.uni9614_event_maximum(motion),
        "vdv_wb_m_s175": metrics.vdv(wb, motion.sampling_rate),
        # ∫ a_w² dt [m²/s³]: with the VDV⁴ it gives the overlap of Poisson passages
        # (roadvib.reception.exposure.period_vdv)
        "wb_energy_m2_s3": np.sum(wb**2, axis=-1) / motion.sampling_rate,
        "evdv_wb_m_s175": evdv,
        "event_duration_s": event_duration,
        "fta_level_vdb": standards.fta_velocity_level(motion),
    }


#: Scenario ``building_use`` -> FTA land-use category (an assumption of roadvib): hospitals hold
#: vibration-sensitive rooms; schools and workplaces are institutional (daytime use); people
#: sleep in nurseries and rest homes (residential).
FTA_LAND_USE = {
    "dwellings": "residential",
    "hospitals": "vibration_sensitive",
    "nurseries_and_rest_homes": "residential",
    "schools": "institutional",
    "workplaces": "institutional",
}
#: Scenario ``building_line`` (DIN 4150-3 line) -> BS 7385-2 building type: line 1
#: (commercial, industrial) is a reinforced or framed structure, lines 2-3 unreinforced or
#: light framed (dwellings, sensitive buildings).
BS7385_BUILDING = {1: "reinforced_framed", 2: "unreinforced_light", 3: "unreinforced_light"}
#: FTA "frequent events": 70 or more a day; a night's count is taken as a third of the day's.
FTA_FREQUENT_PER_DAY = 70

#: The metrics of a pass (:func:`receiver_metrics`, arrays over receivers, SI).
Values = Mapping[str, Any]
#: A standard's rule: ``(values, k, settings) -> Assessment`` for receiver ``k``.
Rule = Callable[[Values, int, Mapping[str, Any]], standards.Assessment]


def _structural_frequency(values: Values, k: int) -> float:
    """The dominant frequency [Hz] at which the structural tables judge receiver ``k``:
    they start at 1 Hz, so a slower swell is judged by their first band."""
    return max(float(values["dominant_frequency_hz"][k]), LOWEST_TABLE_FREQUENCY)


def _din4150_3(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    freq = _structural_frequency(values, k)
    return standards.din4150_3(
        float(values["ppv_m_s"][k]), line=settings["building_line"], frequency=freq
    )


def _uni9916(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    freq = _structural_frequency(values, k)
    return standards.uni9916(
        float(values["ppv_m_s"][k]), line=settings["building_line"], frequency=freq
    )


def _bs7385_2(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    freq = _structural_frequency(values, k)
    building = BS7385_BUILDING[settings["building_line"]]
    return standards.bs7385_2(float(values["ppv_m_s"][k]), frequency=freq, building=building)


def _uni9614(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    # every pass of the period is taken as this pass: mean + 1.8 σ of equal event maxima
    # is that maximum
    events = np.full(settings["events_per_period"], float(values["wm_event_maximum_m_s2"][k]))
    return standards.uni9614(
        events, building_use=settings["building_use"], period=settings["period"]
    )


def _iso2631_2(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    # ISO 2631-2:2003 gives the measurand and no limits: the value, no verdict
    return standards.iso2631_2(float(values["wm_event_maximum_m_s2"][k]))


def _bs6472_1(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    # VDV adds as the fourth root of the sum of fourth powers over the passes
    total = float(values["vdv_wb_m_s175"][k]) * settings["events_per_period"] ** 0.25
    return standards.bs6472_1(total, period=settings["period"])


def _fta(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    n_events = settings["events_per_period"]
    daily = n_events if settings["period"] == "day" else n_events * 3
    return standards.fta(
        float(values["fta_level_vdb"][k]),
        land_use=FTA_LAND_USE.get(settings["building_use"], "residential"),
        event_frequency="frequent" if daily >= FTA_FREQUENT_PER_DAY else "infrequent",
    )


#: The standards a scenario can name (``assessment.standards``): name -> callable
#: ``(values, k, settings) -> Assessment`` for receiver ``k`` of the
#: :func:`receiver_metrics` ``values``, with the scenario's ``assessment`` settings.
#: ISO 2631-2:2003 defines the measurand and no limits: ``iso2631_2`` reports a_w,max of the
#: pass with the verdict "no limit"; ``uni9614`` judges the same measurand against the
#: UNI 9614:2017 limits (the Italian standard built on it).
STANDARDS: dict[str, Rule] = {
    "din4150_3": _din4150_3,
    "uni9916": _uni9916,
    "bs7385_2": _bs7385_2,
    "iso2631_2": _iso2631_2,
    "uni9614": _uni9614,
    "bs6472_1": _bs6472_1,
    "fta": _fta,
}
#: The standards judged on the structural tables (from 1 Hz).
STRUCTURAL = frozenset({"din4150_3", "uni9916", "bs7385_2"})
#: The standards of many events over a period: with ``[traffic]`` they are judged on the
#: traffic's periods (:mod:`roadvib.reception.exposure`), not on one pass.
PERIOD_STANDARDS = frozenset({"uni9614", "bs6472_1", "fta"})
#: The standards whose criteria are for the inside of a building (people on its floors):
#: judged at a free-field receiver they see the ground's motion without the building's
#: coupling loss and floor resonance, which can amplify it several times near 10-20 Hz.
INDOOR = frozenset({"iso2631_2", "uni9614", "bs6472_1", "fta"})
#: What a structural verdict at a free-field receiver means (its quantity names the free
#: field, the explanation adds this).
FREE_FIELD_STRUCTURAL_NOTE = (
    "free field: no building transfer; guideline for foundations applied conservatively "
    "(a foundation moves less than the free field)"
)
#: What an indoor verdict at a free-field receiver means.
FREE_FIELD_INDOOR_NOTE = (
    "free field: no building transfer; an indoor criterion judged on the ground's motion, "
    "which a floor's resonance can amplify (give the receiver a building to judge its floors)"
)
#: The scenario settings (``assessment.*``) each standard's verdict depends on, stated in
#: its explanation (marked "(default)" where the file left them out).
SETTINGS_USED = {
    "din4150_3": ("building_line",),
    "uni9916": ("building_line",),
    "bs7385_2": ("building_line",),
    "iso2631_2": (),
    "uni9614": ("building_use", "period", "events_per_period"),
    "bs6472_1": ("period", "events_per_period"),
    "fta": ("building_use", "period", "events_per_period"),
}


def settings_note(key: str, settings: Mapping[str, Any], names: Sequence[str] | None = None) -> str:
    """The settings a verdict of standard ``key`` used, as clauses of its explanation:
    ``"building use: dwellings; period: day (default); events per day: 100 (default)"``
    ('' for none).

    ``settings`` is the scenario's resolved ``assessment`` section; its optional
    ``"defaulted"`` entry names the keys the file left out. ``names``: the settings to state
    (default :data:`SETTINGS_USED` of ``key``).
    """
    names = SETTINGS_USED.get(key, ()) if names is None else names
    defaulted = settings.get("defaulted", ())
    parts: list[str] = []
    for name in names:
        if name not in settings:
            continue
        value = settings[name]
        if name == "events_per_period":
            label = f"events per {settings.get('period', 'period')}"
        elif name == "building_line":
            label = "building line"
        else:
            label = name.replace("_", " ")
        value = str(value).replace("_", " ")
        parts.append(f"{label}: {value}" + (" (default)" if name in defaulted else ""))
    return "; ".join(parts)


def at_free_field(result: standards.Assessment) -> standards.Assessment:
    """``result`` (an :class:`~roadvib.reception.standards.Assessment` of a receiver with no
    building) labelled as a free-field value: a structural table's "PPV foundation" reads
    "PPV free field", and the explanation says what the verdict means
    (:data:`FREE_FIELD_STRUCTURAL_NOTE`, :data:`FREE_FIELD_INDOOR_NOTE`)."""
    if result.key in STRUCTURAL:
        quantity = str(result.quantity).replace("PPV foundation", "PPV free field")
        note = FREE_FIELD_STRUCTURAL_NOTE
    elif result.key in INDOOR:
        quantity = f"{result.quantity} (free field)"
        note = FREE_FIELD_INDOOR_NOTE
    else:
        return result
    return replace(result, quantity=quantity, explanation=f"{result.explanation}; {note}")


def _with_settings(
    result: standards.Assessment, settings: Mapping[str, Any]
) -> standards.Assessment:
    note = settings_note(result.key, settings)
    return replace(result, explanation=f"{result.explanation}; {note}") if note else result


def _din4150_3_floor(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    return standards.din4150_3(
        float(values["ppv_m_s"][k]), line=settings["building_line"], location="floor_vertical"
    )


def _uni9916_floor(values: Values, k: int, settings: Mapping[str, Any]) -> standards.Assessment:
    return standards.uni9916(
        float(values["ppv_m_s"][k]), line=settings["building_line"], location="floor_vertical"
    )


#: Where in a building each standard applies: location kind -> standard -> callable (as
#: :data:`STANDARDS`). DIN 4150-3 and UNI 9916 at the foundation (frequency-dependent
#: line) and on the floors (their vertical floor criterion); BS 7385-2 at the base of the
#: building; the human-response standards (ISO 2631-2, UNI 9614, BS 6472-1, FTA) on the
#: floors, at mid-span where people feel the floor move.
LOCATION_STANDARDS: dict[str, dict[str, Rule]] = {
    "foundation": {name: STANDARDS[name] for name in ("din4150_3", "uni9916", "bs7385_2")},
    "floor": {
        "din4150_3": _din4150_3_floor,
        "uni9916": _uni9916_floor,
        **{name: STANDARDS[name] for name in ("iso2631_2", "uni9614", "bs6472_1", "fta")},
    },
    # a ground floor on grade rests on the soil and moves with the foundation: it has no
    # span, so the floor criterion of DIN 4150-3 / UNI 9916 (a suspended floor's mid-span)
    # does not apply; people on it are judged as on any floor
    "floor_on_grade": {name: STANDARDS[name] for name in sorted(INDOOR)},
}
#: Why a ground floor on grade has no structural floor verdict (reports say it).
ON_GRADE_NOTE = (
    "a ground floor on grade moves with the foundation and has no span: the floor "
    "criterion of DIN 4150-3 / UNI 9916 (vertical, at a suspended floor's mid-span) is not "
    "judged there"
)


def assess_location(
    values: Values,
    j: int,
    kind: str,
    assessment: Mapping[str, Any],
    skip: Collection[str] = (),
) -> list[standards.Assessment]:
    """Assessments of location ``j`` of a building (``kind`` "foundation", "floor" or
    "floor_on_grade") by the scenario's standards that apply there
    (:data:`LOCATION_STANDARDS`), less ``skip``; each explanation states the settings it
    used (:func:`settings_note`).

    Parameters are those of :func:`assess`; ``values`` are the locations' metrics.
    """
    rules = LOCATION_STANDARDS[kind]
    out = []
    for name in dict.fromkeys(assessment["standards"]):
        if name in rules and name not in skip:
            result = _noted(replace(rules[name](values, j, assessment), key=name), values, j)
            out.append(_with_settings(result, assessment))
    return out


def _noted(result: standards.Assessment, values: Values, k: int) -> standards.Assessment:
    """The structural tables start at 1 Hz: a slower dominant frequency is judged there,
    and the explanation says so."""
    freq = float(values["dominant_frequency_hz"][k])
    frequency_dependent = result.key in STRUCTURAL and "Hz" in result.quantity
    if frequency_dependent and freq < LOWEST_TABLE_FREQUENCY:
        note = (
            f"; dominant frequency {freq:.2g} Hz is below the table, judged at "
            f"{LOWEST_TABLE_FREQUENCY:g} Hz"
        )
        return replace(result, explanation=f"{result.explanation}{note}")
    return result


def assess(
    values: Values, k: int, assessment: Mapping[str, Any], skip: Collection[str] = ()
) -> list[standards.Assessment]:
    """Assessments of receiver ``k`` in the free field (a receiver with no building) by the
    standards the scenario names (:data:`STANDARDS`), each once, with its scenario name in
    ``key``, labelled as free-field values (:func:`at_free_field`) and with the settings
    each used in its explanation (:func:`settings_note`).

    Parameters
    ----------
    values : dict
        :func:`receiver_metrics` of the pass (arrays over receivers, SI).
    k : int
        Receiver index.
    assessment : dict
        The scenario's resolved ``assessment`` section.
    skip : collection of str
        Standards not to apply here (:data:`PERIOD_STANDARDS` when ``[traffic]`` judges
        them over its periods).
    """
    names = [n for n in dict.fromkeys(assessment["standards"]) if n not in skip]
    out = []
    for n in names:
        result = _noted(replace(STANDARDS[n](values, k, assessment), key=n), values, k)
        out.append(_with_settings(at_free_field(result), assessment))
    return out
