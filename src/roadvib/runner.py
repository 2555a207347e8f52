"""Run scenarios end to end and save the results: the glue behind ``roadvib run``/``compare``.

For each road variant × vehicle × speed of a scenario: axle loads (generation), ground motion
at the receivers (propagation), metrics and assessments (reception). Results go to a folder
that appears complete or not at all: everything is written to a temporary folder beside the
destination and renamed into place at the end.

Result files (schema ``roadvib-results/1``, documented in ``docs/results.md``):

- ``results.json``: per case and receiver PPV, dominant frequency, 1/3-octave levels,
  weighted values and assessments;
- ``data.npz``: the time histories the report is drawn from (loads, ground motion);
- ``time_histories.csv`` (or ``.npz``): receiver motion in a tidy long table;
- ``scenario-N.resolved.toml``: each scenario with every default filled in;
- ``figures/*.png|svg`` and ``report.html``.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from roadvib import __version__, metrics, report, standards
from roadvib.ground import GroundMotion
from roadvib.loads import MovingLoads, window
from roadvib.report import case_labels, result_cases

__all__ = [
    "RESULTS_SCHEMA",
    "CaseResult",
    "band_table",
    "comparison_table",
    "generation_table",
    "run_scenario",
    "run_to_directory",
    "summary_table",
]

logger = logging.getLogger(__name__)

RESULTS_SCHEMA = "roadvib-results/1"
#: Lowest frequency of the structural-damage tables (DIN 4150-3, UNI 9916, BS 7385-2) [Hz].
LOWEST_TABLE_FREQUENCY = 1.0
#: Band in which the paper compares the humps (building floors resonate there) [Hz].
BUILDING_BAND = (5.0, 30.0)


@dataclass(eq=False)
class CaseResult:
    """One road variant, vehicle and speed of one scenario, with its motion and metrics."""

    scenario: str
    road: str
    vehicle: str
    speed: float
    profile: object  # roadvib.profiles.Profile
    loads: MovingLoads  # the whole pass, as the vehicle model computed it
    motion: GroundMotion
    receiver_names: list
    distance_line: GroundMotion | None = None
    propagated_loads: MovingLoads | None = None  # cropped and ramped (loads_for_propagation)
    metrics: dict = field(default_factory=dict)
    assessments: list = field(default_factory=list)  # per receiver: list of Assessment

    @property
    def label(self) -> str:
        parts = [self.scenario, self.road, self.vehicle]
        return " · ".join(p for p in parts if p and p != "road")


def _showing_progress(quiet: bool) -> bool:
    return not quiet and sys.stderr.isatty()


def _progress(iterable, total: int, description: str, quiet: bool):
    """A tqdm bar over cases on a terminal, nothing otherwise."""
    if not _showing_progress(quiet):
        return iterable
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc=description, unit="case", file=sys.stderr)


#: Zero padding for band analysis: a transient's spectrum is sampled finely enough for the
#: 1 Hz band (resolution below a quarter of its 0.23 Hz width) [s].
BAND_PADDED_DURATION = 20.0


def band_levels(motion: GroundMotion, high: float) -> metrics.ThirdOctaveBands:
    """1/3-octave RMS velocity over the record, 1 Hz to ``high``.

    A pass-by is a transient that has died out at both ends of the record, so zero padding
    samples its spectrum more finely without adding energy; the band mean squares are
    rescaled to the record's own duration.
    """
    n = motion.time.size
    n_padded = max(n, round(BAND_PADDED_DURATION * motion.sampling_rate))
    padded = np.zeros((motion.n_receivers, n_padded))
    padded[:, :n] = motion.velocity
    bands = metrics.third_octave_bands(padded, motion.sampling_rate, low=1.0, high=high)
    return metrics.ThirdOctaveBands(
        bands.nominal_frequency,
        bands.mid_frequency,
        bands.rms * np.sqrt(n_padded / n),
        bands.unit,
    )


def dominant_frequencies(motion: GroundMotion) -> tuple[np.ndarray, list[str]]:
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


def receiver_metrics(motion: GroundMotion, frequency_max: float) -> dict:
    """The reception numbers of every receiver of one pass [SI, arrays over receivers]."""
    bands = band_levels(motion, min(100.0, frequency_max))
    building = (bands.nominal_frequency >= BUILDING_BAND[0]) & (
        bands.nominal_frequency <= BUILDING_BAND[1]
    )
    frequency, method = dominant_frequencies(motion)
    return {
        "ppv_m_s": metrics.ppv(motion),
        "peak_displacement_m": metrics.ppv(motion, quantity="displacement"),
        "dominant_frequency_hz": frequency,
        "dominant_frequency_method": method,
        "band_nominal_hz": bands.nominal_frequency,
        "band_velocity_m_s": bands.rms,
        "band_level_db": bands.level_db,
        "building_band_velocity_m_s": np.sqrt(np.sum(bands.rms[:, building] ** 2, axis=-1)),
        "wm_event_maximum_m_s2": standards.uni9614_event_maximum(motion),
        "vdv_wb_m_s175": metrics.vdv(motion, weighting="Wb"),
        "fta_level_vdb": standards.fta_velocity_level(motion),
    }


_FTA_LAND_USE = {
    "dwellings": "residential",
    "hospitals": "vibration_sensitive",
    "schools": "institutional",
    "workplaces": "institutional",
}


def assess(values: dict, k: int, assessment: dict) -> list:
    """Assessments of receiver ``k`` by the standards the scenario names."""
    ppv = float(values["ppv_m_s"][k])
    freq = float(values["dominant_frequency_hz"][k])
    # the structural tables start at 1 Hz: a slower swell is judged by their first band
    low = freq < LOWEST_TABLE_FREQUENCY
    if low:
        freq = LOWEST_TABLE_FREQUENCY
    line = assessment["building_line"]
    use = assessment["building_use"]
    period = assessment["period"]
    n_events = assessment["events_per_period"]
    out = []
    for name in assessment["standards"]:
        before = len(out)
        if name == "din4150_3":
            out.append(standards.din4150_3(ppv, line=line, frequency=freq))
        elif name == "uni9916":
            out.append(standards.uni9916(ppv, line=line, frequency=freq))
        elif name == "bs7385_2":
            building = "reinforced_framed" if line == 1 else "unreinforced_light"
            out.append(standards.bs7385_2(ppv, frequency=freq, building=building))
        elif name in ("uni9614", "iso2631_2"):
            # every pass of the period is taken as this pass: the 95th percentile of equal
            # event maxima is that maximum
            events = np.full(n_events, float(values["wm_event_maximum_m_s2"][k]))
            out.append(standards.uni9614(events, building_use=use, period=period))
        elif name == "bs6472_1":
            # VDV adds as the fourth root of the sum of fourth powers over the passes
            total = float(values["vdv_wb_m_s175"][k]) * n_events**0.25
            out.append(standards.bs6472_1(total, period=period))
        elif name == "fta":
            daily = n_events if period == "day" else n_events * 3
            out.append(
                standards.fta(
                    float(values["fta_level_vdb"][k]),
                    land_use=_FTA_LAND_USE.get(use, "residential"),
                    event_frequency="frequent" if daily >= 70 else "infrequent",
                )
            )
        if low and name in ("din4150_3", "uni9916", "bs7385_2") and len(out) > before:
            note = (
                f"; dominant frequency {float(values['dominant_frequency_hz'][k]):.2g} Hz is "
                f"below the table, judged at {LOWEST_TABLE_FREQUENCY:g} Hz"
            )
            out[-1] = replace(out[-1], explanation=out[-1].explanation + note)
    return out


def loads_for_propagation(loads: MovingLoads, receivers: np.ndarray, analysis: dict):
    """The stretch of the pass that is propagated (:func:`roadvib.loads.window`).

    The loaded path runs ``approach_length`` beyond the receivers on each side (scenario
    ``analysis``); the outer half of it at each end is a Hann ramp, so the loads appear and
    vanish smoothly far from the receivers (paper §2.3). A user ramp
    (``taper_ramp_time`` [s]) replaces the automatic one.
    """
    approach = analysis["approach_length"]
    x_lo = float(receivers[:, 0].min()) - approach
    x_hi = float(receivers[:, 0].max()) + approach
    ramp = analysis["taper_ramp_time"] * loads.speed or 0.5 * approach
    return window(loads, x_lo, x_hi, ramp)


def _propagation_points(sc) -> np.ndarray:
    """The receivers and, after them, the PPV-against-distance line at the first receiver's
    x (one propagation call: they share the Green's functions) [m]."""
    line = sc.data["analysis"]["distance_line"]
    x_line = float(sc.receivers[0, 0])
    return np.vstack([sc.receivers, np.column_stack([np.full(len(line), x_line), line])])


def _pass_loads(sc, profile, run):
    """The whole pass of ``run`` over ``profile`` and the stretch of it that is propagated."""
    analysis = sc.data["analysis"]
    loads = run.vehicle.axle_loads(
        profile,
        run.speed,
        method=analysis["vehicle_method"],
        sampling_rate=analysis["sampling_rate"],
    )
    return loads, loads_for_propagation(loads, sc.receivers, analysis)


def plan(sc) -> list:
    """What the finite-element runs of a scenario will cost, before anything runs.

    Returns
    -------
    list of (str, roadvib.fem.integrate.RunEstimate)
        A label and the estimate for each FE run: the axisymmetric model's one impulse
        response (shared by every case), or each 3-D moving-load case (vehicles and
        speeds: the passes differ in duration). Empty for the analytical methods, which
        cost seconds.
    """
    from roadvib.fem import FEM3D, AxisymmetricFEM

    if isinstance(sc.propagator, AxisymmetricFEM):
        return [("every case", sc.propagator.estimate())]
    if not isinstance(sc.propagator, FEM3D):
        return []
    analysis = sc.data["analysis"]
    points = _propagation_points(sc)
    road = next(iter(sc.roads.values()))
    out = []
    for run in sc.runs:
        # the loads that will be propagated (tens of ms to compute), so that the planned
        # box is the one that runs: its extent and duration follow the windowed pass
        _, propagated = _pass_loads(sc, road, run)
        estimate = sc.propagator.estimate_response(
            (float(propagated.position.min()), float(propagated.position.max())),
            points,
            float(propagated.time[-1] - propagated.time[0]),
            analysis["sampling_rate"],
        )
        out.append((f"{run.label} (each road)", estimate))
    return out


def run_scenario(sc, *, quiet: bool = True) -> list[CaseResult]:
    """Run every road variant × vehicle × speed of a scenario."""
    analysis = sc.data["analysis"]
    cases = [(road, run) for road in sc.roads for run in sc.runs]
    points = _propagation_points(sc)
    n_rec = sc.receivers.shape[0]
    results = []
    for road_name, run in _progress(cases, len(cases), sc.title, quiet):
        profile = sc.roads[road_name]
        loads, propagated = _pass_loads(sc, profile, run)
        motion = sc.propagator.response(propagated, points, frequency_max=analysis["frequency_max"])
        case = CaseResult(
            scenario=sc.title,
            road=road_name,
            vehicle=run.vehicle.name,
            speed=run.speed,
            profile=profile,
            loads=loads,
            propagated_loads=propagated,
            motion=_subset(motion, slice(0, n_rec)),
            receiver_names=list(sc.receiver_names),
            distance_line=_subset(motion, slice(n_rec, None)),
        )
        case.metrics = receiver_metrics(case.motion, analysis["frequency_max"])
        case.assessments = [assess(case.metrics, k, sc.data["assessment"]) for k in range(n_rec)]
        results.append(case)
    return results


def _subset(motion: GroundMotion, rows: slice) -> GroundMotion:
    return GroundMotion(
        motion.time,
        motion.receivers[rows],
        motion.displacement[rows],
        motion.velocity[rows],
        motion.acceleration[rows],
        dict(motion.metadata),
    )


# -- saving ----------------------------------------------------------------------------------
def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def results_document(scenarios, all_cases) -> dict:
    """The ``results.json`` document (schema ``roadvib-results/1``)."""
    doc = {"schema": RESULTS_SCHEMA, "roadvib_version": __version__, "scenarios": []}
    for index, (sc, cases) in enumerate(zip(scenarios, all_cases, strict=True)):
        entry = {
            "index": index,
            "title": sc.title,
            "source": str(sc.source) if sc.source else None,
            "ground_method": sc.data["ground"]["method"],
            "resolved_scenario": f"scenario-{index}.resolved.toml",
            "cases": [],
        }
        for case in cases:
            m = case.metrics
            receivers = []
            for k, name in enumerate(case.receiver_names):
                x, y = case.motion.receivers[k]
                receivers.append(
                    {
                        "name": name,
                        "x_m": float(x),
                        "y_m": float(y),
                        "ppv_m_s": float(m["ppv_m_s"][k]),
                        "ppv_mm_s": float(m["ppv_m_s"][k]) * 1e3,
                        "peak_displacement_m": float(m["peak_displacement_m"][k]),
                        "dominant_frequency_hz": float(m["dominant_frequency_hz"][k]),
                        "dominant_frequency_method": m["dominant_frequency_method"][k],
                        "band_nominal_hz": _jsonable(m["band_nominal_hz"]),
                        "band_velocity_m_s": _jsonable(m["band_velocity_m_s"][k]),
                        "band_level_db_re_1e-9_m_s": _jsonable(m["band_level_db"][k]),
                        "building_band_velocity_m_s": float(m["building_band_velocity_m_s"][k]),
                        "wm_event_maximum_m_s2": float(m["wm_event_maximum_m_s2"][k]),
                        "vdv_wb_m_s175": float(m["vdv_wb_m_s175"][k]),
                        "fta_level_vdb": float(m["fta_level_vdb"][k]),
                        "assessments": [
                            {
                                "standard": a.standard,
                                "edition": a.edition,
                                "quantity": a.quantity,
                                "value": a.value,
                                "limit": a.limit,
                                "unit": a.unit,
                                "ratio": a.ratio,
                                "verdict": a.verdict,
                                "explanation": a.explanation,
                            }
                            for a in case.assessments[k]
                        ],
                    }
                )
            line_ppv = metrics.ppv(case.distance_line) if case.distance_line is not None else []
            entry["cases"].append(
                {
                    "road": case.road,
                    "vehicle": case.vehicle,
                    "speed_m_s": case.speed,
                    "static_axle_load_n": _jsonable(case.loads.static_force),
                    "peak_dynamic_axle_load_n": _jsonable(case.loads.peak_dynamic_force),
                    "receivers": receivers,
                    "ppv_against_distance": {
                        "distance_m": list(sc.data["analysis"]["distance_line"]),
                        "ppv_m_s": _jsonable(line_ppv),
                    },
                }
            )
        doc["scenarios"].append(entry)
    return doc


def _save_arrays(path: Path, all_cases) -> None:
    np.savez_compressed(path, **_arrays_of(all_cases))


def _save_axle_loads(path: Path, all_cases) -> None:
    """Axle positions [m] and contact forces [N] of every case, as a tidy table."""
    with open(path, "w") as fh:
        fh.write("scenario,road,vehicle,speed_m_s,axle,time_s,position_m,force_n\n")
        for s, cases in enumerate(all_cases):
            for case in cases:
                loads = case.loads
                for j in range(loads.n_axles):
                    prefix = f"{s},{case.road},{case.vehicle},{case.speed:g},{j + 1}"
                    block = np.column_stack([loads.time, loads.position[j], loads.force[j]])
                    fh.write(
                        "\n".join(prefix + "," + ",".join(f"{v:.7g}" for v in row) for row in block)
                        + "\n"
                    )


def _save_time_histories(folder: Path, fmt: str, all_cases) -> None:
    if fmt == "none":
        return
    if fmt == "npz":
        _save_arrays(folder / "time_histories.npz", all_cases)
        return
    with open(folder / "time_histories.csv", "w") as fh:
        fh.write(
            "scenario,road,vehicle,speed_m_s,receiver,time_s,displacement_m,"
            "velocity_m_s,acceleration_m_s2\n"
        )
        for s, cases in enumerate(all_cases):
            for case in cases:
                m = case.motion
                for k, name in enumerate(case.receiver_names):
                    prefix = f"{s},{case.road},{case.vehicle},{case.speed:g},{name}"
                    block = np.column_stack(
                        [m.time, m.displacement[k], m.velocity[k], m.acceleration[k]]
                    )
                    lines = [prefix + "," + ",".join(f"{v:.7g}" for v in row) for row in block]
                    fh.write("\n".join(lines) + "\n")


def run_to_directory(scenarios, output: Path, *, force: bool = False, quiet: bool = True):
    """Run scenarios and write every result file into ``output``, atomically.

    Raises
    ------
    FileExistsError
        If ``output`` exists and ``force`` is false.
    """
    output = Path(output)
    if output.exists() and not force:
        raise FileExistsError(f"{output} exists; choose another folder or use --force")
    output.parent.mkdir(parents=True, exist_ok=True)
    all_cases = [run_scenario(sc, quiet=quiet) for sc in scenarios]
    staging = Path(tempfile.mkdtemp(prefix=f".{output.name}.", dir=output.parent))
    try:
        for i, sc in enumerate(scenarios):
            (staging / f"scenario-{i}.resolved.toml").write_text(sc.resolved_toml())
        doc = results_document(scenarios, all_cases)
        (staging / "results.json").write_text(json.dumps(doc, indent=1))
        _save_arrays(staging / "data.npz", all_cases)
        _save_axle_loads(staging / "axle_loads.csv", all_cases)
        fmt = scenarios[0].data["outputs"]["time_histories"]
        _save_time_histories(staging, fmt, all_cases)
        formats = sorted({f for sc in scenarios for f in sc.data["outputs"]["figures"]})
        report.write(staging, doc, _arrays_of(all_cases), formats=formats)
        if output.exists():
            trash = Path(tempfile.mkdtemp(prefix=f".{output.name}.old.", dir=output.parent))
            os.replace(output, trash / output.name)
            os.replace(staging, output)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(staging, output)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return doc


def _arrays_of(all_cases) -> dict:
    """The time histories of every case, keyed ``s{scenario}_c{case}_{name}`` (data.npz)."""
    out = {}
    for s, cases in enumerate(all_cases):
        for c, case in enumerate(cases):
            key = f"s{s}_c{c}"
            out[f"{key}_profile_x"] = case.profile.x
            out[f"{key}_profile_z"] = case.profile.z
            out[f"{key}_load_time"] = case.loads.time
            out[f"{key}_load_position"] = case.loads.position
            out[f"{key}_load_force"] = case.loads.force
            out[f"{key}_time"] = case.motion.time
            out[f"{key}_displacement"] = case.motion.displacement
            out[f"{key}_velocity"] = case.motion.velocity
            out[f"{key}_acceleration"] = case.motion.acceleration
    return out


# -- tables for the terminal ------------------------------------------------------------------
def generation_table(doc) -> str:
    """Static and peak dynamic axle loads per case [kN]."""
    rows = [("case", "static axle loads [kN]", "peak dynamic axle loads [kN]")]
    for label, (_, case) in zip(case_labels(doc), result_cases(doc), strict=True):
        rows.append(
            (
                label,
                " / ".join(f"{v / 1e3:.1f}" for v in case["static_axle_load_n"]),
                " / ".join(f"{v / 1e3:.1f}" for v in case["peak_dynamic_axle_load_n"]),
            )
        )
    return _format(rows)


def band_table(doc) -> str:
    """1/3-octave velocity levels [dB re 1e-9 m/s]: a row per band, a column per case and
    receiver."""
    columns = []
    for label, (_, case) in zip(case_labels(doc), result_cases(doc), strict=True):
        for rec in case["receivers"]:
            columns.append((f"{label} {rec['name']}", rec))
    if not columns:
        return "(no cases)"
    bands = columns[0][1]["band_nominal_hz"]
    rows = [("band [Hz]", *[name for name, _ in columns])]
    for i, f in enumerate(bands):
        rows.append(
            (f"{f:g}", *[f"{rec['band_level_db_re_1e-9_m_s'][i]:.1f}" for _, rec in columns])
        )
    return _format(rows)


def summary_table(doc) -> str:
    """PPV, dominant frequency and verdicts per case and receiver, as plain text."""
    rows = [("case", "receiver", "PPV [mm/s]", "f_dom [Hz]", "assessment")]
    for label, (_, case) in zip(case_labels(doc), result_cases(doc), strict=True):
        for rec in case["receivers"]:
            verdicts = "; ".join(
                f"{a['standard']}: {a['verdict']} ({a['ratio']:.3g})" for a in rec["assessments"]
            )
            rows.append(
                (
                    label,
                    rec["name"],
                    f"{rec['ppv_mm_s']:.3f}",
                    f"{rec['dominant_frequency_hz']:.3g}",
                    verdicts,
                )
            )
    return _format(rows)


def comparison_table(doc) -> str:
    """PPV per receiver for each case side by side, and the 5–30 Hz band level difference
    of each case relative to the first [dB]."""
    cases = list(result_cases(doc))
    if not cases:
        return "(no cases)"
    names = [r["name"] for r in cases[0][1]["receivers"]]
    header = [
        "case",
        *[f"PPV {n} [mm/s]" for n in names],
        *[f"5-30 Hz {n} [dB re first]" for n in names],
    ]
    rows = [tuple(header)]
    reference = cases[0][1]["receivers"]
    for label, (_, case) in zip(case_labels(doc), cases, strict=True):
        ppvs = [f"{r['ppv_mm_s']:.3f}" for r in case["receivers"]]
        diffs = []
        for r, ref in zip(case["receivers"], reference, strict=False):
            a, b = r["building_band_velocity_m_s"], ref["building_band_velocity_m_s"]
            diffs.append(f"{20 * math.log10(a / b):+.1f}" if a > 0 and b > 0 else "n/a")
        rows.append((label, *ppvs, *diffs))
    return _format(rows)


def _format(rows) -> str:
    widths = [max(len(str(r[i])) for r in rows) for i in range(len(rows[0]))]
    lines = [
        "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
