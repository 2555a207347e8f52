"""The calibration's ``report.html`` (figures inline, also saved in ``figures/``), drawn
from the ``calibration.json`` document alone: measured against fitted dispersion and
mobilities, the c_s profile with the ensemble's band, the misfit, and the parameters'
bands and correlations (the trade-offs). ``roadvib report DIR`` of a calibration folder
rebuilds it from the folder's ``calibration.json`` (:func:`rebuild`).
"""

from __future__ import annotations

import base64
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from roadvib import atomic
from roadvib.calibration.outputs import SCHEMA
from roadvib.report.drawing import pyplot, render_png
from roadvib.report.html import CSS, escape

__all__ = ["read_document", "rebuild", "write"]


def _png(plt: Any, fig: Any) -> bytes:
    try:
        return render_png(fig)[0]
    finally:
        plt.close(fig)


def _dispersion(plt: Any, doc: dict[str, Any]) -> Any:
    d = doc["data"]["dispersion"]
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    f = np.array(d["frequency"])
    c, std = np.array(d["phase_velocity"]), np.array(d["std"])
    mode = np.array(d.get("mode") or np.zeros(f.size, dtype=int))
    band = doc.get("dispersion_band")
    fitted = _floats(d["fitted"])
    conf = 100 * doc["misfit"]["confidence"]
    for m in np.unique(mode):
        sel = mode == m
        name = "fundamental" if m == 0 else f"mode {m}"
        color = f"C{m % 10}"
        if band is not None:
            lo, hi = _floats(band[0])[sel], _floats(band[1])[sel]
            ax.fill_between(
                f[sel], lo, hi, color="0.8", label=f"posterior {conf:g} %" if m == 0 else None
            )
        ax.errorbar(f[sel], c[sel], yerr=std[sel], fmt="o", ms=3, color=color,
                    label=f"measured {name} ± 1σ")  # fmt: skip
        ax.plot(f[sel], fitted[sel], "-", color="k", label="best fit" if m == mode.min() else None)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("Rayleigh phase velocity [m/s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def _floats(values: list[float | None]) -> np.ndarray:
    """A JSON list (None where not finite) as floats, NaN for None."""
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def _by_distance(r: np.ndarray, f: np.ndarray) -> Iterator[tuple[int, float, np.ndarray]]:
    """For each distance of ``r`` in turn: its index, the distance and its rows in
    frequency order (``f``), for one curve a distance."""
    for i, d in enumerate(np.unique(r)):
        rows = np.flatnonzero(r == d)
        yield i, d, rows[np.argsort(f[rows])]


def _mobility(plt: Any, doc: dict[str, Any]) -> Any:
    m = doc["data"]["mobility"]
    r, f = np.array(m["distance"]), np.array(m["frequency"])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    magnitude, fitted = np.array(m["magnitude"]), np.array(m["fitted"])
    for i, d, rows in _by_distance(r, f):
        color = f"C{i % 10}"
        ax.semilogy(f[rows], magnitude[rows], ".", color=color, ms=3)
        ax.semilogy(f[rows], fitted[rows], "-", color=color, label=f"{d:.3g} m")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|mobility| [m/s/N]")
    ax.set_title("dots measured, lines fitted", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3, which="both")
    return fig


#: Nominal 1/3-octave mid frequencies of one decade (IEC 61260-1 Annex E), n mod 10.
_NOMINAL = (1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0)


def _passby(plt: Any, doc: dict[str, Any]) -> Any:
    """Measured (dots, ± level_std) against fitted (lines) band energy levels of every
    pass-by, dB re (1e-9 m/s)² s."""
    entries = doc["data"]["passby"]
    fig, axes = plt.subplots(1, len(entries), figsize=(6.4 * len(entries), 4.2), squeeze=False)
    for ax, p in zip(axes[0], entries, strict=True):
        f = np.array(p["band_centre"])
        for i, d in enumerate(p["distance"]):
            color = f"C{i % 10}"
            measured = 10 * np.log10(np.array(p["energy"][i]) / 1e-18)
            fitted = 10 * np.log10(np.array(p["fitted"][i]) / 1e-18)
            ax.errorbar(f, measured, yerr=p["level_std_db"], fmt="o", ms=3, color=color)
            ax.plot(f, fitted, "-", color=color, label=f"{d:.3g} m")
        ax.set_xscale("log")
        nominal = [_NOMINAL[round(10 * np.log10(v)) % 10] * 10 ** (round(10 * np.log10(v)) // 10)
                   for v in f]  # fmt: skip
        ax.set_xticks(f, [f"{v:g}" for v in nominal], fontsize=7)
        ax.minorticks_off()
        ax.set_xlabel("1/3-octave band centre [Hz]")
        ax.set_ylabel("band energy level [dB re (1e-9 m/s)² s]")
        ax.set_title(f"{p['name']}: dots measured, lines fitted", fontsize=9)
        ax.legend(fontsize=7, ncol=2)
        ax.grid(alpha=0.3, which="both")
    return fig


def _phase(plt: Any, doc: dict[str, Any]) -> Any:
    """The phase residual arg(Y_fit / Y_meas) [rad] against frequency at each distance,
    with ± 1σ of the stated phase error."""
    m = doc["data"]["mobility"]
    r, f = np.array(m["distance"]), np.array(m["frequency"])
    wrapped = np.angle(np.exp(1j * (_floats(m["fitted_phase"]) - _floats(m["phase"]))))
    std = _floats(m["phase_std"])
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    for i, d, rows in _by_distance(r, f):
        ax.plot(f[rows], wrapped[rows], ".-", color=f"C{i % 10}", ms=3, lw=0.8, label=f"{d:.3g} m")
    ax.fill_between(np.sort(f), -np.median(std), np.median(std), color="0.85",
                    label="± median σ_φ")  # fmt: skip
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("arg(Y_fit / Y_meas) [rad]")
    fitted = "fitted" if m.get("phase_fitted") else "NOT fitted (fit.use_phase = false)"
    ax.set_title(f"phase residual, wrapped; the phase was {fitted}", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return fig


def _steps(model: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    depth, cs = [0.0], []
    for layer in model[:-1]:
        depth.append(depth[-1] + layer["thickness"])
        cs.append(layer["shear_wave_velocity"])
    bottom = max(depth[-1] * 1.3, depth[-1] + 2.0)
    z = np.repeat([*depth, bottom], 2)[1:-1]
    v = np.repeat([*cs, model[-1]["shear_wave_velocity"]], 2)
    return z, v


def _profile(plt: Any, doc: dict[str, Any]) -> Any:
    fig, ax = plt.subplots(figsize=(4.2, 4.6))
    models = doc["region"]["models"]
    step = max(1, len(models) // 300)
    for model in models[::step]:
        z, v = _steps(model)
        ax.plot(v, z, color="0.82", lw=0.6)
    sample = doc["sample"]["models"]
    for model in sample:
        z, v = _steps(model)
        ax.plot(v, z, color="C0", lw=0.6, alpha=0.5)
    z, v = _steps(doc["best"])
    ax.plot(v, z, "k-", lw=2, label="best")
    ax.plot([], [], color="0.82", label=f"Δχ² region ({len(models)} models)")
    ax.plot([], [], color="C0", label=f"posterior sample ({len(sample)})")
    ax.invert_yaxis()
    ax.set_xlabel("shear-wave velocity c_s [m/s]")
    ax.set_ylabel("depth [m]")
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    return fig


def _coherence(plt: Any, doc: dict[str, Any]) -> Any:
    m = doc["data"]["mobility"]
    r, f = np.array(m["distance"]), np.array(m["frequency"])
    coh = _floats(m["coherence"])
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    for i, d, rows in _by_distance(r, f):
        ax.plot(f[rows], coh[rows], ".-", color=f"C{i % 10}", ms=3, lw=0.8, label=f"{d:.3g} m")
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("coherence γ² [-]")
    ax.set_title("frequencies kept (γ² ≥ min_coherence)", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    return fig


def _correlation(plt: Any, doc: dict[str, Any]) -> Any:
    labels = [p["label"] for p in doc["parameters"]]
    c = np.array(doc["correlation"])
    size = 1.0 + 0.45 * len(labels)
    fig, ax = plt.subplots(figsize=(size + 1.2, size))
    image = ax.imshow(c, vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    fig.colorbar(image, ax=ax, label="correlation [-]")
    return fig


def _number(v: float | None) -> str:
    return "-" if v is None else f"{v:.4g}"


def _table(head: list[str], rows: list[list[str]]) -> str:
    out = ["<table>", "<tr>" + "".join(f"<th>{escape(h)}</th>" for h in head) + "</tr>"]
    for row in rows:
        out.append("<tr>" + "".join(f"<td class='num'>{c}</td>" for c in row) + "</tr>")
    return "\n".join([*out, "</table>"])


def _parameter_rows(doc: dict[str, Any]) -> str:
    rows = []
    for p in doc["parameters"]:
        flag = " (at a bound)" if p["at_bound"] else ""
        if not p["resolved"]:
            flag += " <b>not resolved by the data</b>"
        std = p["relative_std"]
        rows.append(
            [
                escape(p["label"]),
                escape(p["unit"] or "-"),
                _number(p["best"]) + flag,
                f"{_number(p['interval'][0])} – {_number(p['interval'][1])}",
                f"{_number(p['sample_interval'][0])} – {_number(p['sample_interval'][1])}",
                f"{_number(p['band'][0])} – {_number(p['band'][1])}",
                "-" if std is None else f"{100 * std:.3g} %",
                f"{_number(p['lower'])} – {_number(p['upper'])}",
            ]
        )
    conf = 100 * doc["misfit"]["confidence"]
    k = doc["misfit"]["n_free"]
    head = ["parameter", "unit", "best", f"{conf:g} % interval (one parameter, curvature)",
            f"{conf:g} % interval (posterior sample)",
            f"projection of the {conf:g} % joint region, k = {k}"]  # fmt: skip
    return _table([*head, "σ (curvature)", "search bounds"], rows)


def _sampler_rows(doc: dict[str, Any]) -> list[str]:
    """The posterior sampler's diagnostics: a sentence and, per parameter, τ, ESS, R̂."""
    d = doc["sample"].get("diagnostics") or {}
    if not d.get("walkers"):
        return []
    text = (
        f"The posterior sample: {d['walkers']} walkers × {d['steps']} steps "
        f"({d['evaluations']} χ² evaluations; the last {d['kept_steps']} steps kept), "
        f"acceptance {d['acceptance']:.2f}, smallest effective sample size "
        f"{_number(d['min_ess'])}, largest split-R̂ {_number(d['max_split_rhat'])}"
    )
    if d["reliable"]:
        out = [f"<p>{escape(text)}: no diagnostic flags it.</p>"]
    else:
        why = "; ".join(d["problems"])
        out = [f"<p class='flag'>{escape(text)}: <b>unreliable</b> ({escape(why)}).</p>"]
    labels = [p["label"] for p in doc["parameters"]]
    rows = [
        [escape(label), _number(tau), _number(ess), _number(r)]
        for label, tau, ess, r in zip(
            labels, d["tau_steps"], d["ess"], d["split_rhat"], strict=True
        )
    ]
    out.append(_table(["parameter", "autocorrelation time [steps]", "ESS", "split-R̂"], rows))
    return out


def _correlation_rows(doc: dict[str, Any]) -> str:
    labels = [p["label"] for p in doc["parameters"]]
    c = doc["correlation"]
    rows = [[escape(labels[i]), *(f"{v:+.2f}" for v in c[i])] for i in range(len(labels))]
    return _table(["", *labels], rows)


def _strong_pairs(doc: dict[str, Any]) -> list[str]:
    labels = [p["label"] for p in doc["parameters"]]
    c = np.array(doc["correlation"])
    out = []
    for i in range(len(labels)):
        for j in range(i + 1, len(labels)):
            if abs(c[i, j]) >= 0.7:
                kind = "trade off" if c[i, j] > 0 else "compensate"
                out.append(f"{labels[i]} and {labels[j]} {kind} (correlation {c[i, j]:+.2f})")
    return out


def write(folder: Path, doc: dict[str, Any]) -> None:
    """Draw the figures into ``folder/figures`` and write ``folder/report.html`` from the
    calibration document ``doc``."""
    folder = Path(folder)
    plt = pyplot()
    (folder / "figures").mkdir(exist_ok=True)
    makers = []
    if "dispersion" in doc["data"]:
        makers.append(("dispersion", _dispersion, "measured against fitted dispersion"))
    if "mobility" in doc["data"]:
        makers.append(("mobility", _mobility, "measured against fitted transfer mobilities"))
        if any(v is not None for v in doc["data"]["mobility"].get("coherence") or []):
            makers.append(("coherence", _coherence, "coherence γ² of the impact records"))
        if doc["data"]["mobility"].get("fitted_phase") is not None:
            makers.append(("phase", _phase, "measured against fitted mobility phase"))
    if doc["data"].get("passby"):
        makers.append(("passby", _passby, "measured against fitted pass-by band levels"))
    makers += [
        ("profile", _profile, "shear-wave velocity profile with the ensemble"),
        ("correlation", _correlation, "correlation of the fitted parameters"),
    ]
    images = {}
    for stem, make, alt in makers:
        png = _png(plt, make(plt, doc))
        (folder / "figures" / f"{stem}.png").write_bytes(png)
        data = base64.b64encode(png).decode()
        images[stem] = f"<figure><img alt='{escape(alt)}' src='data:image/png;base64,{data}'>"
        images[stem] += f"<figcaption>{escape(alt)}</figcaption></figure>"
    mis = doc["misfit"]
    title = escape(doc["title"])
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>{title}</title><style>{CSS}</style></head><body>",
        f"<h1>{title}</h1>",
        f"<p class='conclusion'>Best fit χ² = {mis['chi2']:.4g} for {mis['n_data']} data and "
        f"{mis['n_free']} free parameters (χ²/dof = {mis['reduced_chi2']:.3g}, p-value "
        f"{mis['p_value']:.2g}); {len(doc['region']['models'])} of the {mis['evaluations']} "
        f"models evaluated lie within Δχ² = {mis['delta_chi2']:.3g} of the best (the "
        f"{100 * mis['confidence']:g} % joint region, k = {mis['n_free']}); ground.toml holds "
        f"a posterior sample of {len(doc['sample']['models'])} models (acceptance "
        f"{doc['sample']['acceptance']:.2f}).</p>",
        *_sampler_rows(doc),
        f"<p class='note'>From {escape(doc['source'])}; roadvib "
        f"{escape(doc['roadvib_version'])}; {doc['timing'].get('total_s', 0):.1f} s.</p>",
    ]
    for message in doc["messages"]:
        parts.append(f"<p class='flag'>{escape(message)}</p>")
    parts += ["<h2>Fitted parameters</h2>", _parameter_rows(doc)]
    loose = [p["label"] for p in doc["parameters"] if not p["resolved"]]
    if loose:
        parts.append(
            f"<p class='flag'>Not resolved by the data: {escape(', '.join(loose))} (its band "
            "reaches both bounds, or is much wider than its curvature interval); its value "
            "is the search's, not the site's.</p>"
        )
    if "dispersion" in images:
        parts += ["<h2>Dispersion</h2>", images["dispersion"]]
    if "mobility" in images:
        parts += ["<h2>Transfer mobilities</h2>", images["mobility"]]
        if "coherence" in images:
            parts.append(images["coherence"])
        if "phase" in images:
            parts.append(images["phase"])
        for note in doc["data"]["mobility"].get("notes", []):
            parts.append(f"<p class='note'>{escape(note)}</p>")
    if "passby" in images:
        parts += ["<h2>Pass-by band levels</h2>", images["passby"]]
        for p in doc["data"]["passby"]:
            parts += [f"<p class='note'>{escape(note)}</p>" for note in p["notes"]]
    parts += ["<h2>Profile</h2>", images["profile"]]
    parts += ["<h2>Trade-offs</h2>", images["correlation"], _correlation_rows(doc)]
    pairs = _strong_pairs(doc)
    if pairs:
        items = "".join(f"<li>{escape(p)}</li>" for p in pairs)
        parts.append(f"<p>Strongly correlated (|r| ≥ 0.7) in the curvature:</p><ul>{items}</ul>")
    parts.append("</body></html>")
    (folder / "report.html").write_text("\n".join(parts), encoding="utf-8")


def read_document(folder: str | os.PathLike[str]) -> dict[str, Any]:
    """The calibration document of ``folder`` (``calibration.json``), its schema checked
    (:func:`roadvib.results.folder.read_tool_document`).

    Raises
    ------
    roadvib.results.folder.ResultsFolderError
        The file is missing or not JSON, or was written by a roadvib of another schema.
    """
    from roadvib.results.folder import read_tool_document

    return read_tool_document(folder, "calibration.json", SCHEMA, "calibration", "calibrate")


def rebuild(folder: str | os.PathLike[str]) -> Path:
    """Rebuild ``report.html`` and its figures from ``folder/calibration.json``; the new
    report is written beside the old one and renamed over it, so a failure leaves the old
    in place. Returns the report's path."""
    from roadvib.results.folder import ResultsFolderError

    folder = Path(folder)
    doc = read_document(folder)
    return atomic.rebuild_report(
        folder,
        lambda staging: write(staging, doc),
        lambda exc: ResultsFolderError(
            f"{folder / 'calibration.json'} is incomplete ({type(exc).__name__}: {exc}): run "
            "roadvib calibrate again to write it"
        ),
    )
