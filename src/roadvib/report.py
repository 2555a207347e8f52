"""Figures and the self-contained HTML report of a run.

The report is one HTML file with its images inline (base64 PNG), no scripts and no network
access, readable on a laptop and printable. It is drawn from ``results.json`` and
``data.npz`` only, so ``roadvib report DIR`` rebuilds it from saved results. Figures are also
saved as PNG and/or SVG in ``DIR/figures``.
"""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path

import numpy as np

__all__ = ["FIGURES", "case_labels", "rebuild", "result_cases", "write"]

#: The figures of a report, in order: (file stem, title).
FIGURES = (
    ("road_profiles", "Road profiles"),
    ("axle_loads", "Dynamic axle loads"),
    ("displacement", "Vertical displacement at the receivers (paper Fig. 3 view)"),
    ("velocity", "Vertical velocity at the receivers"),
    ("spectra", "Velocity spectra (modulus of the Fourier transform, paper Fig. 4 view)"),
    ("third_octave", "1/3-octave band velocity levels"),
    ("ppv_distance", "PPV against distance from the wheel path"),
)


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (files only, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def result_cases(doc):
    """(scenario, case) for every case of a results document, in order."""
    for sc in doc["scenarios"]:
        for case in sc["cases"]:
            yield sc, case


def case_labels(doc) -> list[str]:
    """Short labels of the cases of a results document, in order: only what tells them
    apart (scenario title, road variant, vehicle, speed)."""
    rows = list(result_cases(doc))
    keys = [
        (sc["title"], case["road"], case["vehicle"], f"{case['speed_m_s']:g} m/s")
        for sc, case in rows
    ]
    varying = [len({k[i] for k in keys}) > 1 for i in range(4)]
    labels = []
    for key in keys:
        parts = [part for part, vary in zip(key, varying, strict=True) if vary]
        labels.append(" · ".join(parts) if parts else key[0])
    return labels


def _cases(doc):
    """(array key, short label, case) for every case of the document."""
    labels = iter(case_labels(doc))
    for s, sc in enumerate(doc["scenarios"]):
        for c, case in enumerate(sc["cases"]):
            yield f"s{s}_c{c}", next(labels), case


def _figure_road(plt, doc, arrays):
    fig, ax = plt.subplots(figsize=(8, 3))
    for key, label, _ in _cases(doc):
        ax.plot(arrays[f"{key}_profile_x"], arrays[f"{key}_profile_z"] * 1e3, label=label)
    ax.set_xlabel("position along the road x [m]")
    ax.set_ylabel("elevation z [mm]")
    return fig, [ax]


def _figure_loads(plt, doc, arrays):
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for key, label, _ in _cases(doc):
        force = arrays[f"{key}_load_force"]
        position = arrays[f"{key}_load_position"]
        for j, ax in enumerate(axes[: force.shape[0]]):
            ax.plot(position[j], (force[j] - force[j, 0]) / 1e3, label=label)
    # show the stretch where anything happens, not the whole settling lead-in and lead-out
    spans = []
    for key, _, _ in _cases(doc):
        force = arrays[f"{key}_load_force"]
        dynamic = np.abs(force - force[:, :1])
        active = dynamic > 1e-3 * dynamic.max(initial=0.0)
        if active.any():
            spans.append(arrays[f"{key}_load_position"][active])
    if spans:
        every = np.concatenate(spans)
        axes[1].set_xlim(every.min() - 5.0, every.max() + 5.0)
    axes[0].set_ylabel("front axle, dynamic [kN]")
    axes[1].set_ylabel("rear axle, dynamic [kN]")
    axes[1].set_xlabel("axle position x [m]")
    return fig, list(axes)


def _receiver_names(doc):
    return [r["name"] for r in doc["scenarios"][0]["cases"][0]["receivers"]]


def _receiver_axes(plt, doc):
    """One stacked panel per receiver, sharing the x axis."""
    names = _receiver_names(doc)
    fig, axes = plt.subplots(
        len(names), 1, figsize=(8, 2.6 * len(names)), sharex=True, squeeze=False
    )
    return names, fig, axes[:, 0]


def _time_histories(plt, doc, arrays, quantity, scale, ylabel):
    """One panel per receiver: ``quantity`` (``velocity``, ``displacement``) of every case
    against time, times ``scale``."""
    names, fig, axes = _receiver_axes(plt, doc)
    for key, label, _ in _cases(doc):
        t = arrays[f"{key}_time"]
        values = arrays[f"{key}_{quantity}"]
        for k, ax in enumerate(axes):
            ax.plot(t, values[k] * scale, label=label, lw=0.9)
    for ax, name in zip(axes, names, strict=True):
        ax.set_ylabel(f"{name}: {ylabel}")
    axes[-1].set_xlabel("time t [s]")
    return fig, list(axes)


def _figure_velocity(plt, doc, arrays):
    return _time_histories(plt, doc, arrays, "velocity", 1e3, "v_z [mm/s]")


def _figure_displacement(plt, doc, arrays):
    # the quasi-static bowl of the passing axles with the dynamic part on top; with
    # Hann-ramped loads (3-D FEM) it starts and ends smoothly, without the start pulse of
    # loads appearing suddenly (paper Fig. 3)
    return _time_histories(plt, doc, arrays, "displacement", 1e6, "u_z [µm]")


def _figure_spectra(plt, doc, arrays):
    names, fig, axes = _receiver_axes(plt, doc)
    for key, label, _ in _cases(doc):
        t = arrays[f"{key}_time"]
        v = arrays[f"{key}_velocity"]
        rate = 1.0 / (t[1] - t[0])
        # |V(f)| = |DFT| Δt: the continuous Fourier transform of the transient [m/s / Hz]
        spectrum = np.abs(np.fft.rfft(v, axis=-1)) / rate
        f = np.fft.rfftfreq(v.shape[-1], 1.0 / rate)
        for k, ax in enumerate(axes):
            ax.semilogy(f, spectrum[k], label=label, lw=0.9)
    for ax, name in zip(axes, names, strict=True):
        ax.set_ylabel(f"{name}: |V(f)| [m]")
        ax.axvspan(5, 30, color="0.9", zorder=0)
    axes[-1].set_xlabel("frequency f [Hz]  (shaded: 5–30 Hz, where floors resonate)")
    axes[-1].set_xlim(0, 100)
    return fig, list(axes)


def _figure_bands(plt, doc, arrays):
    names, fig, axes = _receiver_axes(plt, doc)
    for _, label, case in _cases(doc):
        for k, ax in enumerate(axes):
            rec = case["receivers"][k]
            f = np.asarray(rec["band_nominal_hz"])
            ax.semilogx(f, rec["band_level_db_re_1e-9_m_s"], marker="o", ms=3, label=label)
    for ax, name in zip(axes, names, strict=True):
        ax.set_ylabel(f"{name}: L_v [dB re 1e-9 m/s]")
    axes[-1].set_xlabel("1/3-octave band mid frequency [Hz]")
    return fig, list(axes)


def _figure_distance(plt, doc, arrays):
    fig, ax = plt.subplots(figsize=(8, 3.5))
    for _, label, case in _cases(doc):
        line = case["ppv_against_distance"]
        ax.loglog(line["distance_m"], np.asarray(line["ppv_m_s"]) * 1e3, marker="o", label=label)
    ax.set_xlabel("distance from the wheel path [m]")
    ax.set_ylabel("PPV [mm/s]")
    return fig, [ax]


_DRAW = {
    "road_profiles": _figure_road,
    "axle_loads": _figure_loads,
    "displacement": _figure_displacement,
    "velocity": _figure_velocity,
    "spectra": _figure_spectra,
    "third_octave": _figure_bands,
    "ppv_distance": _figure_distance,
}


def make_figures(doc, arrays, folder: Path, formats=("png", "svg")) -> dict:
    """Draw every figure; save it in ``folder`` in ``formats``; return inline PNG bytes.

    No formats (``outputs.figures = []``): nothing is drawn and no folder is made.
    """
    if not formats:
        return {}
    plt = pyplot()
    folder.mkdir(parents=True, exist_ok=True)
    inline = {}
    for stem, title in FIGURES:
        fig, axes = _DRAW[stem](plt, doc, arrays)
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8)
        fig.suptitle(title, fontsize=11)
        fig.tight_layout()
        for fmt in formats:
            fig.savefig(folder / f"{stem}.{fmt}", dpi=110)
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=110)
        inline[stem] = buffer.getvalue()
        plt.close(fig)
    return inline


#: The style sheet of the reports (this one and the sweep report).
CSS = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto; padding: 0 1rem;
       color: #222; line-height: 1.45; }
h1 { font-size: 1.6rem; } h2 { font-size: 1.25rem; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #bbb; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #1a7f37; font-weight: 600; } .exceeds { color: #b3261e; font-weight: 600; }
figure { margin: 1rem 0; break-inside: avoid; } img { max-width: 100%; }
figcaption { font-size: 0.85rem; color: #555; }
.note { font-size: 0.85rem; color: #555; }
@media print { body { max-width: none; margin: 0; } h2 { break-after: avoid; } }
"""


def _esc(value) -> str:
    return html.escape(str(value))


_DISPLAY_UNITS = {"m/s": ("mm/s", 1e3), "m/s²": ("mm/s²", 1e3)}


def _display(value: float, unit: str) -> str:
    """A value in the unit engineers read (mm/s rather than m/s)."""
    shown, scale = _DISPLAY_UNITS.get(unit, (unit, 1.0))
    return f"{value * scale:.3g} {_esc(shown)}"


def _verdict_class(verdict: str) -> str:
    return "pass" if verdict == "pass" else "exceeds" if verdict == "exceeds" else ""


def render_html(doc, inline_png: dict) -> str:
    """The report page as a string."""
    titles = ", ".join(sc["title"] for sc in doc["scenarios"])
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>roadvib report — {_esc(titles)}</title>",
        f"<style>{CSS}</style></head><body>",
        f"<h1>Ground-borne vibration — {_esc(titles)}</h1>",
        f'<p class="note">roadvib {_esc(doc["roadvib_version"])}; results schema '
        f"{_esc(doc['schema'])}. SI units unless a unit says otherwise.</p>",
        "<h2>Scenarios</h2>",
        '<table id="scenario-summary"><tr><th>scenario</th><th>ground model</th>'
        "<th>road</th><th>vehicle</th><th>speed [m/s]</th>"
        "<th>static axle loads [kN]</th><th>peak dynamic axle loads [kN]</th></tr>",
    ]
    for sc in doc["scenarios"]:
        for case in sc["cases"]:
            static = ", ".join(f"{v / 1e3:.1f}" for v in case["static_axle_load_n"])
            peak = ", ".join(f"{v / 1e3:.1f}" for v in case["peak_dynamic_axle_load_n"])
            parts.append(
                f"<tr><td>{_esc(sc['title'])}</td><td>{_esc(sc['ground_method'])}</td>"
                f"<td>{_esc(case['road'])}</td><td>{_esc(case['vehicle'])}</td>"
                f'<td class="num">{case["speed_m_s"]:g}</td><td class="num">{static}</td>'
                f'<td class="num">{peak}</td></tr>'
            )
    parts.append("</table>")
    parts.append("<h2>Peak particle velocity</h2>")
    parts.append(
        '<table id="ppv-table"><tr><th>case</th><th>receiver</th><th>x, y [m]</th>'
        "<th>PPV [mm/s]</th><th>dominant frequency [Hz]</th>"
        "<th>5–30 Hz band velocity [mm/s]</th><th>a<sub>w,max</sub> Wm [mm/s²]</th></tr>"
    )
    for _, label, case in _cases(doc):
        for rec in case["receivers"]:
            parts.append(
                f"<tr><td>{_esc(label)}</td><td>{_esc(rec['name'])}</td>"
                f'<td class="num">{rec["x_m"]:g}, {rec["y_m"]:g}</td>'
                f'<td class="num">{rec["ppv_mm_s"]:.3f}</td>'
                f'<td class="num">{rec["dominant_frequency_hz"]:.3g}</td>'
                f'<td class="num">{rec["building_band_velocity_m_s"] * 1e3:.3f}</td>'
                f'<td class="num">{rec["wm_event_maximum_m_s2"] * 1e3:.2f}</td></tr>'
            )
    parts.append("</table>")
    parts.append("<h2>Assessment</h2>")
    parts.append(
        '<table id="assessment-table"><tr><th>case</th><th>receiver</th><th>standard</th>'
        "<th>quantity</th><th>value</th><th>limit</th><th>ratio</th><th>verdict</th>"
        "<th>explanation</th></tr>"
    )
    for _, label, case in _cases(doc):
        for rec in case["receivers"]:
            for a in rec["assessments"]:
                parts.append(
                    f"<tr><td>{_esc(label)}</td><td>{_esc(rec['name'])}</td>"
                    f"<td>{_esc(a['standard'])}</td><td>{_esc(a['quantity'])}</td>"
                    f'<td class="num">{_display(a["value"], a["unit"])}</td>'
                    f'<td class="num">{_display(a["limit"], a["unit"])}</td>'
                    f'<td class="num">{a["ratio"]:.3g}</td>'
                    f'<td class="{_verdict_class(a["verdict"])}">{_esc(a["verdict"])}</td>'
                    f"<td>{_esc(a['explanation'])}</td></tr>"
                )
    parts.append("</table>")
    parts.append(
        '<p class="note">Guideline values are kept as data tables with their source; several '
        "are from memory and marked “unverified table”: check them against the standard’s "
        "text before relying on a verdict.</p>"
    )
    parts.append("<h2>Figures</h2>")
    if not inline_png:
        parts.append('<p class="note">No figures: the scenario asked for none.</p>')
    for stem, title in FIGURES if inline_png else ():
        data = base64.b64encode(inline_png[stem]).decode("ascii")
        parts.append(
            f'<figure id="fig-{stem}"><img alt="{_esc(title)}" '
            f'src="data:image/png;base64,{data}"><figcaption>{_esc(title)}</figcaption></figure>'
        )
    parts.append("</body></html>")
    return "\n".join(parts)


def write(folder: Path, doc: dict, arrays: dict, formats=("png", "svg")) -> Path:
    """Draw the figures into ``folder/figures`` and write ``folder/report.html``."""
    folder = Path(folder)
    inline = make_figures(doc, arrays, folder / "figures", formats)
    path = folder / "report.html"
    path.write_text(render_html(doc, inline), encoding="utf-8")
    return path


def _figure_formats(folder: Path) -> list[str]:
    """The figure formats the run asked for (``outputs.figures`` of its resolved scenarios;
    none where they asked for no figures); PNG for a folder without them."""
    import tomllib

    resolved = sorted(folder.glob("scenario-*.resolved.toml"))
    if not resolved:
        return ["png"]
    formats = set()
    for path in resolved:
        formats.update(tomllib.loads(path.read_text())["outputs"]["figures"])
    return sorted(formats)


def rebuild(folder) -> Path:
    """Rebuild ``report.html`` (and the figures) from ``results.json`` and ``data.npz``.

    The new report is written beside the old one and renamed over it, so a failure leaves
    the old report in place.
    """
    folder = Path(folder)
    results = folder / "results.json"
    if not results.is_file():
        raise FileNotFoundError(f"{results} not found: is {folder} a roadvib result folder?")
    doc = json.loads(results.read_text())
    with np.load(folder / "data.npz") as data:
        arrays = {k: data[k] for k in data.files}
    staging = folder / ".report-staging"
    staging.mkdir(exist_ok=True)
    formats = _figure_formats(folder)
    write(staging, doc, arrays, formats)
    if formats:
        (folder / "figures").mkdir(exist_ok=True)
        for item in (staging / "figures").iterdir():
            item.replace(folder / "figures" / item.name)
        (staging / "figures").rmdir()
    (staging / "report.html").replace(folder / "report.html")
    staging.rmdir()
    return folder / "report.html"
