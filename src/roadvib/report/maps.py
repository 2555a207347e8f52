"""The vibration map of a report (``outputs.map``): its figures and its section.

Each map is drawn in plan view at equal scale along and across the road (a metre is as
long on both axes), the PPV on a banded colour scale whose edges are 1-3-10 steps (0.1,
0.3, 1, 3 mm/s ...), every edge an isoline labelled in mm/s and the least PPV limit judged
in the case (:func:`roadvib.results.maps.governing_ppv_limit`) a red one; the strip the map
leaves out along the road is drawn as the road, with its wheel lines and features, the
receivers as triangles and the buildings as squares. A second figure gives the 5-30 Hz band
level [dB re 1e-9 m/s]. The section, placed after the verdicts, holds both figures and the
table of the distance from the road axis at which each isoline is reached
(:func:`roadvib.results.maps.isoline_distances`).

The figures are laid out here, in inches (the axes' boxes have the map's aspect), not by
``tight_layout``.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from roadvib.results.labels import short_case_labels
from roadvib.results.maps import (
    ISOLINES_MM_S,
    governing_ppv_limit,
    isoline_distances,
    map_levels,
)

__all__ = [
    "MAP_FIGURES",
    "MAP_PAGE_WIDTH",
    "MAP_PANEL_WIDTH",
    "MAP_ROWS",
    "draw_map",
    "map_section",
]

#: The map's figures: (file stem, title).
MAP_FIGURES = (
    ("vibration_map", "Vibration map: PPV in plan view (free field)"),
    ("vibration_map_band", "Vibration map: 5-30 Hz band level in plan view (free field)"),
)
#: Most cases drawn in the map figures (the first ones; every map is in the results).
MAP_ROWS = 6
#: Width of one map [inch] when the figure holds one case; with several, two a row,
#: within :data:`MAP_PAGE_WIDTH`.
MAP_PANEL_WIDTH = 6.0
#: Widest map figure [inch] (at 110 dpi, 957 px: the report's page is 960 px wide).
MAP_PAGE_WIDTH = 8.7
#: Tallest map [inch] (a map much longer across the road than along it).
MAP_PANEL_HEIGHT = 7.0
# margins [inch]: left (y tick labels and label), right (colour bar), top (title), the row
# title above each map, between columns, below each row (x tick labels), bottom (x label and
# the legend)
_LEFT, _RIGHT, _TOP, _ROW_TITLE, _GAP, _BELOW, _BOTTOM = 0.75, 1.25, 0.45, 0.3, 0.45, 0.3, 0.8
LIMIT_COLOUR = "#c00000"


def _panel_size(grid: Mapping[str, Any], columns: int) -> tuple[float, float]:
    """(width, height) of one map [inch], at the map's aspect."""
    x, y = np.asarray(grid["x_m"]), np.asarray(grid["y_m"])
    along, across = float(x.max() - x.min()), float(y.max() - y.min())
    if columns == 1:
        width = MAP_PANEL_WIDTH
    else:
        width = (MAP_PAGE_WIDTH - _LEFT - _RIGHT - (columns - 1) * _GAP) / columns
    height = width * across / along if along > 0 else width
    if height > MAP_PANEL_HEIGHT:
        width, height = width * MAP_PANEL_HEIGHT / height, MAP_PANEL_HEIGHT
    return width, height


def _sides(
    grid: Mapping[str, Any], values: npt.ArrayLike
) -> list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]:
    """(y rows, values) of each side of the road that the map has (y < 0, y > 0)."""
    y = np.asarray(grid["y_m"], dtype=float)
    values = np.asarray(values, dtype=float)
    return [(y[side], values[side]) for side in (y < 0, y > 0) if side.sum() >= 2]


def _road_strip(grid: Mapping[str, Any]) -> tuple[float, float]:
    """The strip along the road axis the map leaves out [m] (its nearest rows)."""
    y = np.asarray(grid["y_m"], dtype=float)
    below, above = y[y < 0], y[y > 0]
    low = below.max() if below.size else -above.min()
    high = above.min() if above.size else -below.max()
    return float(low), float(high)


def feature_span(x: npt.ArrayLike, z: npt.ArrayLike) -> tuple[float, float] | None:
    """Where the road's features (humps, steps, potholes) lie along it [m], from its profile
    (``x``, ``z`` [m]): the stretch where it leaves the flat base by more than 1 mm. ``None``
    on a flat road, and on a rough one (most of the profile off zero), where the profile
    alone does not tell a feature from the roughness."""
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    if z.size == 0 or np.mean(np.abs(z) > 1e-6) > 0.5:
        return None
    raised = np.abs(z) > 1e-3
    return (float(x[raised].min()), float(x[raised].max())) if raised.any() else None


def _draw_context(
    ax: Any,
    case: Mapping[str, Any],
    grid: Mapping[str, Any],
    profile: tuple[npt.ArrayLike, npt.ArrayLike],
) -> None:
    """The road (the strip the map leaves out), its wheel lines and features, and the
    receivers (triangles; squares where a building stands), named."""
    from matplotlib.patches import Rectangle

    x = np.asarray(grid["x_m"], dtype=float)
    low, high = _road_strip(grid)
    ax.add_patch(Rectangle((x.min(), low), x.max() - x.min(), high - low, color="0.82", lw=0))
    for line in case.get("wheel_lines_m", [0.0]):
        ax.axhline(line, color="0.35", lw=0.8, ls="--")
    span = feature_span(*profile)
    if span:
        ax.add_patch(Rectangle((span[0], low), span[1] - span[0], high - low, color="0.45", lw=0))
    for rec in case["receivers"]:
        marker = "s" if "building" in rec else "^"
        ax.plot(rec["x_m"], rec["y_m"], marker, color="w", mec="k", ms=7 if marker == "s" else 6)
        ax.annotate(
            rec["name"],
            (rec["x_m"], rec["y_m"]),
            xytext=(5, 4),
            textcoords="offset points",
            fontsize=8,
            bbox={"boxstyle": "round,pad=0.15", "fc": "w", "ec": "none", "alpha": 0.8},
        )


def _legend_handles(limits: Iterable[str], features: bool) -> list[Any]:
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [
        Patch(color="0.82", label="road (not mapped)"),
        *([Patch(color="0.45", label="road feature")] if features else []),
        Line2D([], [], color="0.35", ls="--", lw=0.8, label="wheel line"),
        Line2D([], [], ls="", marker="^", color="w", mec="k", label="receiver"),
        Line2D([], [], ls="", marker="s", color="w", mec="k", label="building (at its receiver)"),
    ]
    for text in limits:
        handles.append(Line2D([], [], color=LIMIT_COLOUR, lw=1.6, label=text))
    return handles


def _limit_texts(limits: Sequence[tuple[float, str, float]]) -> list[str]:
    """The legend's line per standard of the panels' governing limits ((limit [mm/s],
    standard, the panel's largest PPV [mm/s]) each): its value, or their range where the
    cases' dominant frequencies differ, and whether any map reaches it."""
    out: list[str] = []
    for standard in dict.fromkeys(s for _, s, _ in limits):
        values = sorted(v for v, s, _ in limits if s == standard)
        reached = any(peak >= v for v, s, peak in limits if s == standard)
        shown = (
            f"{values[0]:.3g}"
            if f"{values[0]:.3g}" == f"{values[-1]:.3g}"
            else (f"{values[0]:.3g}-{values[-1]:.3g}")
        )
        per_case = " (per case)" if "-" in shown else ""
        tail = "" if reached else ": not reached on the map"
        out.append(f"{standard} limit {shown} mm/s{per_case}{tail}")
    return out


def draw_map(
    plt: Any,
    panels: Sequence[tuple[str, Mapping[str, Any], tuple[npt.ArrayLike, npt.ArrayLike]]],
    field: str,
    dpi: float,
) -> tuple[Any, list[Any], list[Any]]:
    """The map figure of ``panels``: PPV (``field="ppv"``) or the 5-30 Hz band level
    (``"band"``) of each case, two maps a row where there are several.

    ``panels``: (label, case entry, (profile x [m], profile z [m])) per case with a map.
    Returns the figure, its map axes and the legend's handles (the figure's own legend,
    below the maps, is drawn here).
    """
    from matplotlib.colors import BoundaryNorm

    grids = [case["map"] for _, case, _ in panels]
    columns = 1 if len(panels) == 1 else 2
    rows = math.ceil(len(panels) / columns)
    width, height = _panel_size(grids[0], columns)
    fig_width = _LEFT + columns * width + (columns - 1) * _GAP + _RIGHT
    fig_height = _TOP + rows * (_ROW_TITLE + height + _BELOW) + _BOTTOM
    fig = plt.figure(figsize=(fig_width, fig_height), dpi=dpi)
    if field == "ppv":
        values = [np.asarray(g["ppv_mm_s"], dtype=float) for g in grids]
        edges = map_levels(min(v.min() for v in values), max(v.max() for v in values))
        cmap, unit = plt.get_cmap("viridis"), "PPV [mm/s], banded"
        label = "{:g} mm/s".format
    else:
        values = [np.asarray(g["building_band_level_db"], dtype=float) for g in grids]
        low, high = min(v.min() for v in values), max(v.max() for v in values)
        edges = list(np.arange(5 * math.floor(low / 5), 5 * math.ceil(high / 5) + 5, 5.0))
        edges = edges if len(edges) >= 2 else [edges[0], edges[0] + 5]
        cmap, unit = plt.get_cmap("magma"), "5-30 Hz band level [dB re 1e-9 m/s]"
        label = "{:g} dB".format
    norm = BoundaryNorm(edges, cmap.N)
    axes: list[Any] = []
    limits: list[tuple[float, str, float]] = []
    for i, ((title, case, profile), grid, field_values) in enumerate(
        zip(panels, grids, values, strict=True)
    ):
        row, column = divmod(i, columns)
        left = _LEFT + column * (width + _GAP)
        bottom = fig_height - _TOP - (row + 1) * (_ROW_TITLE + height + _BELOW) + _BELOW
        ax = fig.add_axes(
            [left / fig_width, bottom / fig_height, width / fig_width, height / fig_height]
        )
        x = np.asarray(grid["x_m"], dtype=float)
        lines = edges[1:-1] if field == "ppv" else [e for e in edges[1:-1] if e % 10 == 0]
        limit = governing_ppv_limit(case) if field == "ppv" else None
        for y_side, v_side in _sides(grid, field_values):
            filled = ax.contourf(x, y_side, v_side, levels=edges, cmap=cmap, norm=norm)
            contour = ax.contour(x, y_side, v_side, levels=lines, colors="k", linewidths=0.6)
            ax.clabel(contour, fmt=label, fontsize=7, inline=True)
            if limit and v_side.min() < limit[0] < v_side.max():
                red = ax.contour(
                    x, y_side, v_side, levels=[limit[0]], colors=LIMIT_COLOUR, linewidths=1.6
                )
                ax.clabel(red, fmt=lambda v, s=limit[1]: f"{s} {v:.3g} mm/s", fontsize=7)
        if limit:
            limits.append((*limit, float(field_values.max())))
        _draw_context(ax, case, grid, profile)
        y = np.asarray(grid["y_m"], dtype=float)
        ax.set_xlim(x.min(), x.max())
        ax.set_ylim(y.min(), y.max())
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(title, fontsize=9)
        if column == 0:
            ax.set_ylabel("y across the road [m]")
        if row == rows - 1 or i + columns >= len(panels):
            ax.set_xlabel("x along the road [m]")
        axes.append(ax)
    bar_left = _LEFT + columns * width + (columns - 1) * _GAP + 0.15
    bar_bottom = fig_height - _TOP - rows * (_ROW_TITLE + height + _BELOW) + _BELOW
    bar_height = rows * (_ROW_TITLE + height + _BELOW) - _BELOW - _ROW_TITLE
    cax = fig.add_axes(
        [bar_left / fig_width, bar_bottom / fig_height, 0.18 / fig_width, bar_height / fig_height]
    )
    bar = fig.colorbar(filled, cax=cax, ticks=edges, spacing="uniform")
    bar.set_label(unit)
    bar.ax.set_yticklabels([f"{e:g}" for e in edges])
    features = any(feature_span(*profile) for _, _, profile in panels)
    handles = _legend_handles(_limit_texts(limits), features)
    fig.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, (_BOTTOM + _BELOW - 0.6) / fig_height),  # below the x label
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    return fig, axes, handles


def _distance_text(entry: Mapping[str, Any]) -> str:
    if entry["bound"] == ">":
        return f"> {entry['edge_m']:g} m"
    if entry["bound"] == "<":
        return f"< {entry['edge_m']:g} m"
    return f"{entry['distance_m']:.1f} m"


def distance_rows(
    labels_and_cases: Iterable[tuple[str, Mapping[str, Any]]],
) -> tuple[list[str], list[list[str]]]:
    """The distance table of the maps: per case (label, case entry) with a map, the
    distance from the road axis at which each of :data:`ISOLINES_MM_S` and the case's
    governing limit is reached. Returns (header, rows of text cells)."""
    header = ["case", *(f"{v:g} mm/s" for v in ISOLINES_MM_S), "governing limit"]
    rows: list[list[str]] = []
    for label, case in labels_and_cases:
        grid = case["map"]
        limit = governing_ppv_limit(case)
        levels = [*ISOLINES_MM_S, *([limit[0]] if limit else [])]
        found = isoline_distances(grid, levels)
        cells = [label, *(_distance_text(e) for e in found[: len(ISOLINES_MM_S)])]
        if limit:
            cells.append(f"{limit[1]} {limit[0]:.3g} mm/s: {_distance_text(found[-1])}")
        else:
            cells.append("none judged on PPV")
        rows.append(cells)
    return header, rows


def map_section(doc: dict[str, Any], inline_png: Mapping[str, bytes]) -> list[str]:
    """The report's "Vibration map" section (HTML lines) of a results document: the PPV
    map, the distances at which its isolines are reached, the band-level map (those of
    ``inline_png`` drawn); nothing without a map."""
    cases = [case for sc in doc["scenarios"] for case in sc["cases"]]
    chosen = [
        (label, case)
        for label, case in zip(short_case_labels(doc), cases, strict=True)
        if "map" in case
    ]
    if not chosen:
        return []
    header, rows = distance_rows(chosen)
    grid = chosen[0][1]["map"]
    low, high = _road_strip(grid)
    y = np.abs(np.asarray(grid["y_m"], dtype=float))
    out = [
        '<h2 id="vibration-map">Vibration map</h2>',
        '<p class="note">The free-field PPV of each case in plan view (no building '
        "transfer), at equal scale along and across the road; isolines in mm/s, the least "
        "PPV limit judged in the case in red. The map leaves out the strip of the road "
        f"(|y| &lt; {max(-low, high):g} m).</p>",
    ]
    for stem, title in MAP_FIGURES:
        if stem == "vibration_map_band":
            out += [
                '<table id="map-distances"><tr>'
                + "".join(f"<th>{html.escape(h)}</th>" for h in header)
                + "</tr>",
                *(
                    "<tr>"
                    + "".join(
                        f'<td class="{"" if i == 0 else "num nowrap"}">{html.escape(c)}</td>'
                        for i, c in enumerate(cells)
                    )
                    + "</tr>"
                    for cells in rows
                ),
                "</table>",
                '<p class="note">Distance from the road axis beyond which the PPV stays below '
                "each level everywhere on the map (the largest PPV along the road at each "
                "distance, both sides; linear in log PPV between the map's rows, "
                f"{y.min():g} to {y.max():g} m). “&lt;”: below it already at the nearest "
                "row; “&gt;”: above it still at the farthest.</p>",
            ]
        if stem in inline_png:
            data = base64.b64encode(inline_png[stem]).decode("ascii")
            out.append(
                f'<figure id="fig-{stem}"><img alt="{html.escape(title)}" '
                f'src="data:image/png;base64,{data}"><figcaption>{html.escape(title)}'
                "</figcaption></figure>"
            )
    return out
