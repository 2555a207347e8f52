"""The figures of a run's report, drawn from ``results.json`` and ``data.npz`` only.

Lines are told apart by road and by vehicle: colour is the road (scenario and road variant)
and the line style the vehicle and speed when both vary, otherwise colour is whichever
varies. The legend lists each road and each vehicle once, by the short case labels of
:func:`roadvib.results.short_case_parts` ("bus 40 km/h", "trapezoidal"), and sits below the
axes, so it hides no data and leaves the axes the figure's width. Axes along time and
distance start and end where the data do. Figures are saved as PNG and/or SVG and returned
as inline PNG bytes for :mod:`roadvib.report`; the vibration maps are drawn by
:mod:`roadvib.report.maps`.

The panels of a profile, the axle loads, a time history, a spectrum, 1/3-octave bands and a
rough road's statistics are drawn by the lines of :mod:`roadvib.interop.drawing`, the
functions the result types' ``.plot`` draws with: a figure here is those lines, one per
case, laid out with the report's legend, styles and title. The figures across cases (PPV
against speed and distance) and the maps (:mod:`roadvib.report.maps`) draw on their own.

Drawing is the report's cost, so each figure is laid out and rendered once, and a long
time history is drawn through :func:`~roadvib.interop.drawing.decimate_for_drawing` (its
peaks kept; the saved arrays are not touched).
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib import progress
from roadvib.interop import drawing
from roadvib.loads import MovingLoads
from roadvib.report.drawing import (
    DRAWN_POINTS,
    decimate_for_drawing,
    legend_below,
    plain_log_formatter,
    plain_log_ticks,
    png_bytes,
    pyplot,
    render_png,
)
from roadvib.report.maps import LIMIT_COLOUR, MAP_FIGURES, MAP_ROWS, draw_map
from roadvib.results import short_case_labels, short_case_parts
from roadvib.results.labels import short_vehicle_name
from roadvib.results.maps import governing_ppv_limit

#: A results document (``results.json``).
Doc = dict[str, Any]
#: The saved arrays of a results folder (``data.npz``), by key.
Arrays = Mapping[str, npt.NDArray[Any]]
#: A drawn figure, its panels and its legend's handles (or each panel's own: panel ->
#: handles); matplotlib objects, ``Any`` to the type checker.
Drawn = tuple[Any, list[Any], list[Any] | dict[Any, list[Any]]]
#: A case of :func:`_cases`: (array key, short label, case entry, road, vehicle and speed).
CaseItem = tuple[str, str, dict[str, Any], str, str]

__all__ = [
    "DETERMINISTIC",
    "DPI",
    "DRAWN_POINTS",
    "FIGURES",
    "decimate_for_drawing",
    "figures_for",
    "make_figures",
    "plain_log_formatter",
    "pyplot",
    "several_speeds",
    "spectral_order",
]

#: Every figure a report can hold, in order: (file stem, title). ``ppv_speed`` is drawn
#: only when a vehicle runs at several speeds (:func:`figures_for`).
FIGURES = (
    ("road_profiles", "Road profiles"),
    ("axle_loads", "Dynamic axle loads"),
    ("displacement", "Vertical displacement at the receivers (paper Fig. 3 view)"),
    ("velocity", "Vertical velocity at the receivers"),
    ("spectra", "Velocity spectra (modulus of the Fourier transform, paper Fig. 4 view)"),
    ("third_octave", "1/3-octave band velocity levels"),
    ("ppv_speed", "PPV against vehicle speed"),
    ("ppv_distance", "PPV against distance from the wheel path"),
    (
        "expected_spectra",
        "Rough road: expected velocity spectra of one passage with their 5-95 % band",
    ),
    ("ppv_distribution", "Rough road: distribution of the PPV of one passage"),
    (
        "building_transfer",
        "Buildings: motion at the foundation and at mid-span of each floor per unit free "
        "field (shaded: 5-30 Hz)",
    ),
    (
        "building_velocity",
        "Buildings: vertical velocity in the free field, at the foundation and at mid-span "
        "of each floor (the case of the largest free-field PPV)",
    ),
    ("building_bands", "Buildings: 1/3-octave band levels, free field against the building"),
    *MAP_FIGURES,
)
#: The figures laid out by their own drawing (in inches, at the map's aspect), without
#: ``tight_layout``, grid or the common legend.
OWN_LAYOUT = frozenset(stem for stem, _ in MAP_FIGURES)
#: Line styles and markers for the vehicles (beyond them, they repeat).
LINESTYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 1)), (0, (8, 3)))
MARKERS = ("o", "s", "^", "D", "v", "P", "X")
#: Resolution of the figures [dots per inch]: a 7 in wide figure is 770 px, about the width
#: of the report's page (60 rem).
DPI = 110


def _cases(doc: Doc) -> Iterator[CaseItem]:
    """(array key, short label, case, road, vehicle and speed) for every case of the
    document (:func:`roadvib.results.short_case_parts`; the road ``"road"`` where the
    document has one scenario and one road)."""
    labels = iter(short_case_labels(doc))
    parts = iter(short_case_parts(doc))
    for s, sc in enumerate(doc["scenarios"]):
        for c, case in enumerate(sc["cases"]):
            road, run = next(parts)
            yield f"s{s}_c{c}", next(labels), case, road or "road", run


def _styles(
    plt: Any,
    roads: Iterable[str],
    others: Iterable[str],
    markers: bool = False,
    dashed: bool = False,
) -> tuple[dict[tuple[str, str], dict[str, Any]], list[Any]]:
    """Line properties per (road, other) and legend handles listing each once.

    ``roads`` and ``others`` (vehicles, or vehicle and speed) in order of appearance;
    colour is the road and line style the other where both vary, otherwise colour is the
    one that varies (the other, where neither does). ``markers``: a marker per other as
    well (per road where only the road varies; for points that a line does not join).
    ``dashed``: a line style as well where only one varies, so that lines that coincide
    are told apart without their colour.
    """
    from matplotlib.lines import Line2D

    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    roads, others = list(dict.fromkeys(roads)), list(dict.fromkeys(others))
    by_road = len(roads) > 1
    both = by_road and len(others) > 1

    def look(k: int, colour: str, patterned: bool) -> dict[str, Any]:
        out: dict[str, Any] = {
            "color": colour,
            "linestyle": LINESTYLES[k % len(LINESTYLES)] if patterned else "-",
        }
        if markers:
            out["marker"] = MARKERS[k % len(MARKERS)]
        return out

    styles: dict[tuple[str, str], dict[str, Any]] = {}
    handles: list[Any] = []
    for i, road in enumerate(roads):
        for j, other in enumerate(others):
            colour = colours[(i if by_road else j) % len(colours)]
            styles[road, other] = look(j if both or not by_road else i, colour, both or dashed)
    if by_road:
        for i, road in enumerate(roads):
            colour = colours[i % len(colours)]
            kind = {"color": colour} if both else look(i, colour, dashed)
            handles.append(Line2D([], [], **kind, label=road))
    if not by_road or both:
        for j, other in enumerate(others):
            kind = look(j, "0.25" if both else colours[j % len(colours)], both or dashed)
            handles.append(Line2D([], [], **kind, label=other))
    return styles, handles


def _case_styles(plt: Any, doc: Doc) -> tuple[dict[tuple[str, str], dict[str, Any]], list[Any]]:
    cases = list(_cases(doc))
    return _styles(plt, [c[3] for c in cases], [c[4] for c in cases])


def _figure_road(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(7, 3), dpi=DPI)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles: list[Any] = []
    for key, _, _, road, _ in _cases(doc):
        if road in (h.get_label() for h in handles):
            continue  # one profile per road: every vehicle drives the same one
        colour = colours[len(handles) % len(colours)]
        x, z = arrays[f"{key}_profile_x"], arrays[f"{key}_profile_z"]
        drawing.profile_line(ax, x, z, max_points=DRAWN_POINTS, color=colour)
        handles.append(Line2D([], [], color=colour, label=road))
    return fig, [ax], handles


def _case_loads(arrays: Arrays, key: str, case: Mapping[str, Any]) -> MovingLoads:
    """A case's axle loads from the saved arrays (as :func:`roadvib.results.load` reads
    them; a folder without the static loads takes each row's first force)."""
    force = arrays[f"{key}_load_force"]
    n_rows = force.shape[0]
    return MovingLoads(
        time=arrays[f"{key}_load_time"],
        position=arrays[f"{key}_load_position"],
        force=force,
        static_force=arrays.get(f"{key}_load_static_force", force[:, 0]),
        speed=case["speed_m_s"],
        track_offset=arrays.get(f"{key}_load_track_offset", np.zeros(n_rows)),
        axle=arrays.get(f"{key}_load_axle", np.arange(n_rows)),
    )


def _figure_loads(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    """One panel per load row (named as the loads name them: ``axle 1``, ...; a row that
    two cases share by name, one panel), every case's dynamic force on it."""
    styles, handles = _case_styles(plt, doc)
    drawn = [(_case_loads(arrays, key, case), road, run) for key, _, case, road, run in _cases(doc)]
    rows = list(dict.fromkeys(label for loads, *_ in drawn for label in loads.row_labels))
    fig, axes = plt.subplots(
        len(rows), 1, figsize=(7, 2.5 * len(rows)), sharex=True, squeeze=False, dpi=DPI
    )
    axes = list(axes[:, 0])
    # show the stretch where anything happens, not the whole settling lead-in and lead-out
    spans = [drawing.active_span(loads.position, loads.dynamic_force) for loads, *_ in drawn]
    active = [span for span in spans if span is not None]
    shown = (min(s[0] for s in active), max(s[1] for s in active)) if active else None
    for loads, road, run in drawn:
        dynamic = loads.dynamic_force
        for j, label in enumerate(loads.row_labels):
            drawing.axle_force_line(
                axes[rows.index(label)],
                loads.position[j],
                dynamic[j],
                name=label,
                max_points=DRAWN_POINTS,
                shown=shown,
                **styles[road, run],
            )
    if shown is not None:
        axes[-1].set_xlim(*shown)
    drawing.label_bottom_only(axes)
    return fig, axes, handles


def _receiver_names(doc: Doc) -> list[str]:
    return [r["name"] for r in doc["scenarios"][0]["cases"][0]["receivers"]]


def _receiver_axes(plt: Any, doc: Doc) -> tuple[list[str], Any, Any]:
    """One stacked panel per receiver, sharing the x axis."""
    names = _receiver_names(doc)
    fig, axes = plt.subplots(
        len(names), 1, figsize=(7, 2.6 * len(names)), sharex=True, squeeze=False, dpi=DPI
    )
    return names, fig, axes[:, 0]


def _time_histories(plt: Any, doc: Doc, arrays: Arrays, quantity: str) -> Drawn:
    """One panel per receiver: ``quantity`` (``velocity``, ``displacement``) of every case
    against time."""
    names, fig, axes = _receiver_axes(plt, doc)
    styles, handles = _case_styles(plt, doc)
    for key, _, _, road, run in _cases(doc):
        t = arrays[f"{key}_time"]
        values = arrays[f"{key}_{quantity}"]
        for k, (ax, name) in enumerate(zip(axes, names, strict=True)):
            drawing.time_history_line(
                ax, t, values[k], quantity, name=name, max_points=DRAWN_POINTS, **styles[road, run]
            )
    drawing.label_bottom_only(axes)
    return fig, list(axes), handles


def _figure_velocity(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    return _time_histories(plt, doc, arrays, "velocity")


def _figure_displacement(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    # the quasi-static bowl of the passing axles with the dynamic part on top; with
    # Hann-ramped loads (3-D FEM) it starts and ends smoothly, without the start pulse of
    # loads appearing suddenly (paper Fig. 3)
    return _time_histories(plt, doc, arrays, "displacement")


def _figure_spectra(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    names, fig, axes = _receiver_axes(plt, doc)
    styles, handles = _case_styles(plt, doc)
    for key, _, _, road, run in _cases(doc):
        t = arrays[f"{key}_time"]
        v = arrays[f"{key}_velocity"]
        for k, (ax, name) in enumerate(zip(axes, names, strict=True)):
            drawing.fourier_spectrum_line(ax, t, v[k], name=name, **styles[road, run])
    drawing.label_bottom_only(axes)
    return fig, list(axes), handles


def _figure_bands(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    names, fig, axes = _receiver_axes(plt, doc)
    styles, handles = _case_styles(plt, doc)
    for _, _, case, road, run in _cases(doc):
        for k, (ax, name) in enumerate(zip(axes, names, strict=True)):
            rec = case["receivers"][k]
            drawing.band_level_line(
                ax,
                rec["band_nominal_hz"],
                rec["band_level_db_re_1e-9_m_s"],
                name=name,
                **styles[road, run],
            )
    drawing.label_bottom_only(axes)
    return fig, list(axes), handles


def _speed_series(doc: Doc) -> dict[tuple[str, str], list[tuple[float, dict[str, Any]]]]:
    """(road, vehicle) -> [(speed [m/s], case)] sorted by speed."""
    series: dict[tuple[str, str], list[tuple[float, dict[str, Any]]]] = {}
    for _, _, case, road, _ in _cases(doc):
        vehicle = short_vehicle_name(case["vehicle"])
        series.setdefault((road, vehicle), []).append((case["speed_m_s"], case))
    return {k: sorted(v, key=lambda item: item[0]) for k, v in series.items()}


def several_speeds(doc: Doc) -> bool:
    """Whether a vehicle runs at several speeds on one road (the PPV-speed figure)."""
    return any(len({s for s, _ in v}) > 1 for v in _speed_series(doc).values())


def _figure_speed(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    names, fig, axes = _receiver_axes(plt, doc)
    series = _speed_series(doc)
    styles, handles = _styles(plt, [k[0] for k in series], [k[1] for k in series], True)
    for (road, vehicle), points in series.items():
        speeds = np.array([s for s, _ in points])
        for k, ax in enumerate(axes):
            ppv = [case["receivers"][k]["ppv_mm_s"] for _, case in points]
            ax.plot(speeds, ppv, **styles[road, vehicle])
    for k, (ax, name) in enumerate(zip(axes, names, strict=True)):
        ax.set_ylabel(f"{name}: PPV [mm/s]")
        top = max(case["receivers"][k]["ppv_mm_s"] for v in series.values() for _, case in v)
        ax.set_ylim(0, 1.12 * top or 1.0)  # from zero, the highest marker whole
        ax.margins(x=0.03)
    top = axes[0].secondary_xaxis("top", functions=(lambda v: v * 3.6, lambda v: v / 3.6))
    top.set_xlabel("vehicle speed [km/h]")
    axes[-1].set_xlabel("vehicle speed [m/s]")
    return fig, list(axes), handles


def _figure_distance(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    """PPV against distance, a colour, dash pattern and marker per road or vehicle (so that
    cases that coincide stay apart: each later one with a smaller marker), with the least
    PPV limit judged in the document as a line."""
    from matplotlib.lines import Line2D

    fig, ax = plt.subplots(figsize=(7, 3.8), dpi=DPI)
    cases = list(_cases(doc))
    styles, handles = _styles(plt, [c[3] for c in cases], [c[4] for c in cases], True, True)
    limits: list[tuple[float, str]] = []
    for i, (_, _, case, road, run) in enumerate(cases):
        line = case["ppv_against_distance"]
        size = max(3.5, 8.0 - 1.5 * i)
        ppv = np.asarray(line["ppv_m_s"]) * 1e3
        # unclipped: the axes end at the first and last distance, the markers there whole
        ax.loglog(line["distance_m"], ppv, ms=size, clip_on=False, **styles[road, run])
        limit = governing_ppv_limit(case)
        if limit:
            limits.append(limit)
    if limits:
        value, standard = min(limits)
        low, high = ax.get_ylim()
        ax.set_ylim(low, max(high, 1.6 * value))  # the line and its label inside the axes
        ax.axhline(value, color=LIMIT_COLOUR, lw=1.4)
        handles.append(Line2D([], [], color=LIMIT_COLOUR, lw=1.4, label=f"{standard} limit"))
        ax.annotate(
            f"{standard} {value:.3g} mm/s",
            (1.0, value),
            xycoords=("axes fraction", "data"),
            xytext=(-4, 3),
            textcoords="offset points",
            ha="right",
            fontsize=8,
            color=LIMIT_COLOUR,
        )
    ax.margins(x=0)
    ax.set_xlabel("distance from the wheel path [m]")
    ax.set_ylabel("PPV [mm/s]")
    return fig, [ax], handles


def _map_panels(
    doc: Doc, arrays: Arrays
) -> list[tuple[str, dict[str, Any], tuple[npt.NDArray[Any], npt.NDArray[Any]]]]:
    return [
        (label, case, (arrays[f"{key}_profile_x"], arrays[f"{key}_profile_z"]))
        for key, label, case, _, _ in _cases(doc)
        if "map" in case
    ][:MAP_ROWS]


def _figure_map(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    return draw_map(plt, _map_panels(doc, arrays), "ppv", DPI)


def _figure_map_band(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    return draw_map(plt, _map_panels(doc, arrays), "band", DPI)


def _spectral_cases(doc: Doc, arrays: Arrays) -> list[CaseItem]:
    return [item for item in _cases(doc) if f"{item[0]}_esd" in arrays]


def _figure_expected_spectra(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    names, fig, axes = _receiver_axes(plt, doc)
    styles, handles = _case_styles(plt, doc)
    for key, _, _, road, run in _spectral_cases(doc, arrays):
        f = arrays[f"{key}_esd_frequency"]
        esd, p05, p95 = (arrays[f"{key}_{q}"] for q in ("esd", "esd_p05", "esd_p95"))
        for k, (ax, name) in enumerate(zip(axes, names, strict=True)):
            drawing.expected_spectrum_line(
                ax, f, esd[k], p05[k], p95[k], name=name, **styles[road, run]
            )
    drawing.label_bottom_only(axes)
    return fig, list(axes), handles


def _figure_ppv_distribution(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    names, fig, axes = _receiver_axes(plt, doc)
    styles, handles = _case_styles(plt, doc)
    for key, _, case, road, run in _spectral_cases(doc, arrays):
        for k, (ax, name) in enumerate(zip(axes, names, strict=True)):
            drawing.ppv_distribution_line(
                ax,
                arrays[f"{key}_ppv_levels"][k],
                arrays[f"{key}_ppv_cdf"][k],
                case["receivers"][k]["ppv_m_s"],
                name=name,
                **styles[road, run],
            )
    shown = [
        arrays[f"{key}_ppv_levels"][k][np.searchsorted(arrays[f"{key}_ppv_cdf"][k], 0.9995)]
        for key, *_ in _spectral_cases(doc, arrays)
        for k in range(len(axes))
        if arrays[f"{key}_ppv_cdf"][k][-1] >= 0.9995
    ]
    for ax in axes if shown else []:
        ax.set_xlim(0, 1.1e3 * max(shown))
    drawing.label_bottom_only(axes)
    return fig, list(axes), handles


def _buildings(doc: Doc) -> list[tuple[int, int, dict[str, Any], str, str]]:
    """(scenario index, receiver index, receiver entry of the case with the largest
    free-field PPV, that case's array key, its label) for every receiver that is a
    building."""
    out: list[tuple[int, int, dict[str, Any], str, str]] = []
    labels = dict((key, label) for key, label, *_ in _cases(doc))
    for s, sc in enumerate(doc["scenarios"]):
        for k, rec in enumerate(sc["cases"][0]["receivers"]):
            if "building" not in rec:
                continue
            c = max(
                range(len(sc["cases"])), key=lambda c: sc["cases"][c]["receivers"][k]["ppv_m_s"]
            )
            key = f"s{s}_c{c}"
            out.append((s, k, sc["cases"][c]["receivers"][k], key, labels[key]))
    return out


def _building_axes(
    plt: Any, doc: Doc, height: float = 2.8
) -> tuple[list[tuple[int, int, dict[str, Any], str, str]], Any, list[Any]]:
    found = _buildings(doc)
    fig, axes = plt.subplots(
        len(found), 1, figsize=(7, height * len(found)), squeeze=False, dpi=DPI
    )
    return found, fig, list(axes[:, 0])


def _own_legends(axes: Iterable[Any]) -> dict[Any, list[Any]]:
    """A legend below each of ``axes`` of its own labelled lines (a building's places)."""
    return {ax: ax.get_legend_handles_labels()[0] for ax in axes}


def _figure_building_transfer(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    found, fig, axes = _building_axes(plt, doc)
    for ax, (_, _, rec, _, _) in zip(axes, found, strict=True):
        b = rec["building"]
        for loc, magnitude in zip(b["locations"], b["transfer"]["magnitude"], strict=True):
            drawing.spectrum_line(
                ax,
                b["transfer"]["frequency_hz"],
                magnitude,
                "-",
                symbol="|H|",
                name=rec["name"],
                lw=1.0,
                label=loc["name"],
            )
        drawing.floor_band(ax)
        fl = b["floor"]
        ax.set_title(
            f"{b['preset'].replace('_', ' ')}: floors f_n = {fl['natural_frequency_hz']:g} Hz, "
            f"ζ = {fl['damping_ratio']:g}; coupling {b['foundation']['coupling_loss_db']:g} dB",
            fontsize=9,
        )
        ax.margins(x=0)
    drawing.label_bottom_only(axes)
    return fig, axes, _own_legends(axes)


def _figure_building_velocity(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    found, fig, axes = _building_axes(plt, doc, height=3.0)
    for ax, (_, k, rec, key, label) in zip(axes, found, strict=True):
        t = arrays[f"{key}_time"]
        line = {"name": rec["name"], "max_points": DRAWN_POINTS}
        free = arrays[f"{key}_velocity"][k]
        drawing.time_history_line(ax, t, free, lw=0.8, color="0.5", label="free field", **line)
        v = arrays[f"{key}_building{k}_velocity"]
        for j, loc in enumerate(rec["building"]["locations"]):
            drawing.time_history_line(ax, t, v[j], label=loc["name"], **line)
        ax.set_title(label, fontsize=9)
    drawing.label_bottom_only(axes)
    return fig, axes, _own_legends(axes)


def _figure_building_bands(plt: Any, doc: Doc, arrays: Arrays) -> Drawn:
    found, fig, axes = _building_axes(plt, doc)
    for ax, (_, _, rec, _, label) in zip(axes, found, strict=True):
        f = rec["band_nominal_hz"]
        free: dict[str, Any] = {
            "color": "k",
            "ls": "--",
            "marker": "None",
            "lw": 1.0,
            "label": "free field",
        }
        drawing.band_level_line(ax, f, rec["band_level_db_re_1e-9_m_s"], name=rec["name"], **free)
        for loc in rec["building"]["locations"]:
            levels = loc["band_level_db_re_1e-9_m_s"]
            place: dict[str, Any] = {"lw": 1.0, "marker": ".", "ms": 6, "label": loc["name"]}
            drawing.band_level_line(ax, f, levels, name=rec["name"], **place)
        drawing.floor_band(ax)
        ax.set_title(label, fontsize=9)
    drawing.label_bottom_only(axes)
    return fig, axes, _own_legends(axes)


_DRAW = {
    "road_profiles": _figure_road,
    "axle_loads": _figure_loads,
    "displacement": _figure_displacement,
    "velocity": _figure_velocity,
    "spectra": _figure_spectra,
    "third_octave": _figure_bands,
    "ppv_speed": _figure_speed,
    "ppv_distance": _figure_distance,
    "vibration_map": _figure_map,
    "vibration_map_band": _figure_map_band,
    "expected_spectra": _figure_expected_spectra,
    "ppv_distribution": _figure_ppv_distribution,
    "building_transfer": _figure_building_transfer,
    "building_velocity": _figure_building_velocity,
    "building_bands": _figure_building_bands,
}


def figures_for(doc: Doc) -> list[tuple[str, str]]:
    """The (stem, title) of the figures a document's report holds, in order."""
    cases = [case for sc in doc["scenarios"] for case in sc["cases"]]
    has = {
        **dict.fromkeys(OWN_LAYOUT, any("map" in case for case in cases)),
        "expected_spectra": any("statistics" in case for case in cases),
        "ppv_distribution": any("statistics" in case for case in cases),
        "ppv_speed": several_speeds(doc),
        **dict.fromkeys(
            ("building_transfer", "building_velocity", "building_bands"),
            any("building" in rec for case in cases for rec in case["receivers"]),
        ),
    }
    chosen = [(stem, title) for stem, title in FIGURES if has.get(stem, True)]
    return spectral_order(chosen) if has["expected_spectra"] else chosen


#: The figures that draw the deterministic part of a rough road by spectra (the smooth road
#: and its features): their titles say so.
DETERMINISTIC: tuple[str, ...] = (
    "road_profiles",
    "axle_loads",
    "displacement",
    "velocity",
    "spectra",
)
DETERMINISTIC += ("building_velocity",)


def spectral_order(figures: Sequence[tuple[str, str]]) -> list[tuple[str, str]]:
    """A spectral report's figures: the expected spectra and the PPV's law first (the
    answer), then the rest, the deterministic part's titled as such."""
    first = [f for f in figures if f[0] in ("expected_spectra", "ppv_distribution")]
    rest = [
        (stem, f"{title} — deterministic part only (smooth road and features)")
        if stem in DETERMINISTIC
        else (stem, title)
        for stem, title in figures
        if stem not in ("expected_spectra", "ppv_distribution")
    ]
    return first + rest


def make_figures(
    doc: Doc, arrays: Arrays, folder: Path, formats: Sequence[str] = ("png",), *, quiet: bool = True
) -> dict[str, bytes]:
    """Draw every figure; save it in ``folder`` in ``formats``; return inline PNG bytes.

    Each figure is laid out and rendered once (Agg at :data:`DPI`); its PNG file and the
    report's inline image are the same bytes. SVG, when asked, is saved from the same
    figure with the same bounding box. No formats (``outputs.figures = []``): nothing is
    drawn and no folder is made. ``quiet``: no progress bar.
    """
    if not formats:
        return {}
    plt = pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    inline: dict[str, bytes] = {}
    drawn = figures_for(doc)
    for stem, title in progress.bar(
        drawn, description="figures", unit="figure", enabled=False if quiet else None
    ):
        fig, axes, handles = _DRAW[stem](plt, doc, arrays)
        try:
            for ax in axes:
                plain_log_ticks(ax)
            own = stem in OWN_LAYOUT  # the maps: laid out, with their legend, when drawn
            for ax in [] if own else axes:
                ax.grid(True, which="both", alpha=0.3)
            # below the axes (the last panel's, or each panel's own): it hides no data
            legends = handles if isinstance(handles, dict) else {axes[-1]: handles}
            for ax, entries in {} if own else legends.items():
                if entries:
                    legend_below(ax, entries)
            # the title wrapped to the figure's width (11 pt, ~0.56 em a character)
            width = max(40, round(fig.get_figwidth() * 72 / (11 * 0.56)))
            fig.suptitle(textwrap.fill(title, width), fontsize=11)
            if not own:
                fig.tight_layout()
            png, bbox = render_png(fig)
            if "png" in formats:
                (folder / f"{stem}.png").write_bytes(png)
            if "svg" in formats:
                fig.savefig(folder / f"{stem}.svg", bbox_inches=bbox)
            inline[stem] = png
        finally:
            plt.close(fig)
    return inline


# the names they had here (tests, benchmarks)
_render_png, _png = render_png, png_bytes
