"""The design's report (``report.html`` with its PNG figures in ``figures/``; the page holds
them inline, so it stands alone), drawn from the ``design.json`` document alone, so that
``roadvib report DIR`` rebuilds it (:func:`rebuild`).

In order: the answer (:func:`roadvib.design.summary.build_sentence`), the dimensioned
drawing and the construction table (station 0's road position, the width, the tolerance),
the chosen design against every baseline (PPV, decibels, calming margin), the best designs
that calm, the criterion, the calming of each car, the vibration at the receivers, the
trade-off between calming and vibration, the profiles side by side, and the warnings.
"""

from __future__ import annotations

import base64
import html
import os
from collections.abc import Collection
from pathlib import Path
from typing import Any

from roadvib import atomic
from roadvib.design import figures, summary
from roadvib.report.drawing import render_png
from roadvib.report.figures import pyplot

__all__ = ["rebuild", "write"]

#: The design documents this report reads (:data:`roadvib.design.outputs.DESIGN_SCHEMA_NAME`).
READS = "roadvib-design/2"
#: How many feasible designs the report lists (:func:`roadvib.design.summary.top_designs`).
TOP_DESIGNS = 10
_STYLE = (
    "body{font-family:sans-serif;max-width:64rem;margin:auto;padding:0 1rem}"
    "table{border-collapse:collapse;margin:0.5rem 0}td,th{border:1px solid #bbb;"
    "padding:2px 6px;text-align:left}td.n{text-align:right}"
    "p.answer{font-size:1.1rem;border-left:4px solid #333;padding:0.4rem 0.8rem;"
    "background:#f4f4f4}img{max-width:100%}.columns{display:flex;gap:1rem;flex-wrap:wrap}"
)


def _png(fig: Any) -> bytes:
    """The figure's PNG at its own resolution (every design figure is made at
    :data:`~roadvib.report.figures.DPI`), cropped as ``bbox_inches="tight"`` crops it, from
    one draw (:func:`roadvib.report.drawing.render_png`: savefig's tight box costs a second
    layout and draw)."""
    png, _ = render_png(fig)
    return png


def _e(text: object) -> str:
    return html.escape(str(text))


def _mm_s(value: float | None) -> str:
    return "-" if value is None else f"{1e3 * value:.3g}"


def _table(head: list[str], rows: list[list[str]], numeric: Collection[int] = ()) -> str:
    """An HTML table; cells are given escaped; columns in ``numeric`` right-aligned."""
    out = ["<table>", "<tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>"]
    for row in rows:
        cells = "".join(
            f"<td class='n'>{c}</td>" if k in numeric else f"<td>{c}</td>"
            for k, c in enumerate(row)
        )
        out.append(f"<tr>{cells}</tr>")
    return "\n".join([*out, "</table>"])


def _construction(doc: dict[str, Any], best: dict[str, Any]) -> list[str]:
    table = doc["construction"]
    legal = table["legal_height_band_m"]
    calm = table["calming_height_band_m"]
    height = best["geometry"]["height"]
    lines = [
        "<h2>Construction table</h2>",
        f"<p>Station 0 is the hump's start (where it leaves the road surface, first in the "
        f"direction of travel), at road x = {table['datum_road_x_m']:.3f} m of the site; its "
        f"end is at x = {table['end_road_x_m']:.3f} m. Heights are above the road surface on "
        f"either side, in whole millimetres, every {table['station_step_m']:g} m and at the "
        "end (construction_table.csv holds the same).</p>",
        f"<p><b>Width across the road:</b> {_e(table['width'])}.</p>",
        f"<p><b>Tolerance:</b> {_e(table['tolerance'])}. Built {1e3 * height:.0f} mm high, the "
        f"hump stays legal between {1e3 * legal[0]:.0f} and {1e3 * legal[1]:.0f} mm (its shape "
        "scaled in height, judged by every limit of the frame)",
    ]
    if calm is not None:
        both = (max(legal[0], calm[0]), min(legal[1], calm[1]))
        lines[-1] += (
            f", and still calms every car between {1e3 * calm[0]:.0f} and {1e3 * calm[1]:.0f}"
            " mm (margins >= 0, each height judged again; the required margin holds at the "
            f"design height only); both: {1e3 * both[0]:.0f} to {1e3 * both[1]:.0f} mm"
        )
    lines[-1] += ".</p>"
    rows = [
        [f"{s:.2f}", f"{x:.3f}", f"{h:d}"]
        for s, x, h in zip(table["stations_m"], table["road_x_m"], table["heights_mm"], strict=True)
    ]
    per_column = max(12, -(-len(rows) // 3))
    blocks = [
        _table(["station [m]", "road x [m]", "height [mm]"], rows[k : k + per_column], (0, 1, 2))
        for k in range(0, len(rows), per_column)
    ]
    return [*lines, "<div class='columns'>", *blocks, "</div>"]


def _baselines(doc: dict[str, Any]) -> list[str]:
    rows = []
    for r in summary.baseline_rows(doc):
        db = "-" if r["db"] is None else f"{r['db']:+.1f} dB"
        legal = "yes" if r["legal"] else f"no: {_e(r['why'])}"
        rows.append(
            [
                _e(r["name"]),
                _mm_s(r["ppv_m_s"]),
                db,
                f"{100 * r['margin']:+.1f}",
                "yes" if r["calms"] else "no",
                legal,
            ]
        )
    best = summary.chosen(doc)
    note = (
        ""
        if best is None
        else f" The chosen design's worst PPV is {_mm_s(summary.legal_worst_ppv(best)['ppv_m_s'])} "
        "mm/s; a negative dB is a quieter chosen design."
    )
    return [
        "<h2>The chosen design against the usual humps</h2>",
        "<p>Each baseline crossed by the same heavy vehicles and judged by the same calming "
        f"test, whether or not it calms.{note}</p>",
        _table(
            [
                "hump",
                "worst PPV [mm/s]",
                "chosen design against it",
                "calming margin [%]",
                "calms every car",
                "legal in the frame (an illegal hump is not crossed)",
            ],
            rows,
            (1, 2, 3),
        ),
    ]


def _top(doc: dict[str, Any]) -> list[str]:
    top = summary.top_designs(doc, TOP_DESIGNS)
    if not top:
        return []
    objective = doc["search"]["objective"]
    rows = []
    for k, t in enumerate(top):
        rows.append(
            [
                f"{k + 1}{' (chosen)' if t['index'] == doc['best'] else ''}",
                _e(t["family"]),
                f"{1e3 * t['height_m']:.0f}",
                f"{t['length_m']:.2f}",
                _e(t["details"]),
                f"{100 * t['margin']:.1f}",
                _mm_s(t["ppv_m_s"]),
                str(t["index"]),
            ]
        )
    extra = (
        ""
        if objective == "ppv"
        else f" They are ordered by the {summary.OBJECTIVE_WORDS[objective]}, the objective."
    )
    return [
        "<h2>Other designs that calm</h2>",
        f"<p>The {len(top)} best distinct design{'s' if len(top) > 1 else ''} that are legal "
        "and calm every car (one of "
        "each family within 1 mm and 5 cm); one with a larger margin is sturdier against "
        f"building errors and other cars, at the price of its PPV.{extra} The candidate "
        "number finds it in design.json.</p>",
        _table(
            [
                "rank",
                "hump",
                "height [mm]",
                "length [m]",
                "shape",
                "calming margin [%]",
                "worst PPV [mm/s]",
                "candidate",
            ],
            rows,
            (2, 3, 5, 6, 7),
        ),
    ]


def _calming_rows(doc: dict[str, Any]) -> list[str]:
    """Each car's margins and lift-off speed for the chosen design and the baselines."""
    best = summary.chosen(doc)
    shown = ([best] if best is not None else []) + list(doc["baselines"])
    rows = []
    for entry in shown:
        label = summary.family_words(entry) + (" (chosen)" if entry is best else "")
        for words, car in zip(summary.car_words(doc), entry["calming"]["cars"], strict=True):
            lift = car["lift_off_speed_m_s"]
            rows.append(
                [
                    _e(label),
                    _e(words.removeprefix("the ")),
                    f"{100 * car['fast_margin']:+.1f}",
                    f"{100 * car['slow_margin']:+.1f}",
                    f"{100 * car['rising_margin']:+.1f}",
                    f"{car['contact_margin']:+.2f}",
                    "-" if lift is None else f"{3.6 * lift:.0f}",
                    "yes" if car["feasible"] else "no",
                ]
            )
    return [
        _table(
            [
                "hump",
                "car",
                "fast margin (i) [%]",
                "slow margin (ii) [%]",
                "rising margin (iii) [%]",
                "least contact force at V_d [x static]",
                "a wheel leaves the road from [km/h]",
                "calms",
            ],
            rows,
            (2, 3, 4, 5, 6),
        )
    ]


def _figure(data: str, alt: str) -> str:
    return f"<img alt='{_e(alt)}' src='data:image/png;base64,{data}'>"


def write(folder: str | os.PathLike[str], doc: dict[str, Any]) -> None:
    """Draw the figures into ``folder/figures`` and write ``folder/report.html`` from the
    design document ``doc`` (``design.json``)."""
    folder = Path(folder)
    plt = pyplot()
    figures_dir = folder / "figures"
    figures_dir.mkdir(exist_ok=True)
    best = summary.chosen(doc)
    makers = [("drawing", figures.drawing)] if best is not None else []
    makers += [
        ("calming", figures.calming),
        ("vibration", figures.vibration),
        ("pareto", figures.pareto),
        ("profiles", figures.profiles),
    ]
    drawn = {}
    for stem, make in makers:
        fig = make(plt, doc)
        try:
            png = _png(fig)
        finally:
            plt.close(fig)
        (figures_dir / f"{stem}.png").write_bytes(png)
        drawn[stem] = base64.b64encode(png).decode()
    frame = doc["frame"]
    n = len(doc["candidates"])
    feasible = sum(c["feasible"] for c in doc["candidates"])
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>{_e(doc['title'])}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{_e(doc['title'])}</h1>",
        f"<p class='answer'>{_e(summary.build_sentence(doc))}</p>",
        f"<p>Legal frame: {_e(frame['name'])} ({_e(frame['source'])}). {n} "
        f"candidate{'s' if n != 1 else ''} of "
        f"{_e(', '.join(summary.FAMILY_WORDS.get(f, f) for f in doc['search']['families']))}"
        f", {feasible} legal and calming; seed {doc['search']['seed']}. roadvib "
        f"{_e(doc['roadvib_version'])}.</p>",
    ]
    if best is not None:
        parts += [
            "<h2>The hump to build</h2>",
            _figure(drawn["drawing"], "dimensioned drawing of the chosen hump"),
            *_construction(doc, best),
        ]
    parts += [
        *_baselines(doc),
        *_top(doc),
        "<h2>How a design is judged</h2>",
        f"<p>{_e(summary.criterion_text(doc))}</p>",
        "<h2>Calming, car by car</h2>",
        _figure(drawn["calming"], "seat acceleration against speed"),
        *_calming_rows(doc),
        "<h2>Vibration at the receivers</h2>",
        _figure(drawn["vibration"], "worst PPV of each hump at each receiver"),
        "<h2>Calming margin against vibration</h2>",
        "<p>Every legal candidate; those right of the required margin calm every car. The "
        "front joins the candidates that no other beats on both.</p>",
        _figure(drawn["pareto"], "calming margin against vibration"),
        "<h2>The chosen profile beside the usual humps</h2>",
        _figure(drawn["profiles"], "profiles"),
    ]
    if doc.get("warnings"):
        items = "".join(f"<li>{_e(w)}</li>" for w in doc["warnings"])
        parts += ["<h2>Warnings</h2>", f"<ul>{items}</ul>"]
    parts.append("</body></html>")
    (folder / "report.html").write_text("\n".join(parts), encoding="utf-8")


def read_design(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The design document of ``folder`` (``design.json``), its schema checked
    (:func:`roadvib.results.folder.read_tool_document`).

    Raises
    ------
    roadvib.results.folder.ResultsFolderError
        The file is missing or not JSON, or was written by a roadvib of another schema.
    """
    from roadvib.results.folder import read_tool_document

    return read_tool_document(folder, "design.json", READS, "design", "design")


def rebuild(folder: str | os.PathLike[str]) -> Path:
    """Rebuild ``report.html`` and its figures from ``folder/design.json``; the new report is
    written beside the old one and renamed over it, so a failure leaves the old in place."""
    from roadvib.results.folder import ResultsFolderError

    folder = Path(folder)
    doc = read_design(folder)
    return atomic.rebuild_report(
        folder,
        lambda staging: write(staging, doc),
        lambda exc: ResultsFolderError(
            f"{folder / 'design.json'} is incomplete ({type(exc).__name__}: {exc}): run "
            "roadvib design again to write it"
        ),
    )
