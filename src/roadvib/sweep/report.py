"""The sensitivity and uncertainty report of a parameter study (``DIR/report.html``).

One self-contained HTML file like :mod:`roadvib.report`: figures inline as base64 PNG, no
scripts, no network. Drawn from the tidy table of :func:`roadvib.sweep.case_rows`:

- PPV against each parameter (one panel per parameter, one colour per receiver series);
- over Monte Carlo samples, the 5th/50th/95th percentiles of PPV at each grid point and of the
  1/3-octave band levels;
- for a one-at-a-time design, a tornado chart: the PPV change from the baseline when each
  parameter (group) takes its first and its last level, sorted by swing;
- the cases with their verdicts: one row per case × run × receiver, a column per standard
  named as in the scenario (``din4150_3``), as in ``cases.csv``.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from roadvib import __version__
from roadvib.report import CSS, escape, pyplot
from roadvib.results import format_ratio, format_speed
from roadvib.sweep.spec import Parameter, Sweep, format_value

#: A series of a study: (run within a case, receiver name).
_Key = tuple[int, str]
#: The tidy table (:func:`roadvib.sweep.table.case_rows`).
_Rows = Sequence[Mapping[str, Any]]
#: A row of :func:`tornado_table`.
_Tornado = tuple[str, str, str, str, float, float, float]

__all__ = [
    "MAX_VERDICT_ROWS",
    "PERCENTILES",
    "percentile_table",
    "render",
    "standard_names",
    "tornado_table",
    "verdict_table",
]

#: Percentiles of the uncertainty bands [%].
PERCENTILES = (5.0, 50.0, 95.0)
#: Rows of the cases-and-verdicts table in the report (all of them are in ``cases.csv``).
MAX_VERDICT_ROWS = 300


def _key(row: Mapping[str, Any]) -> _Key:
    return (row["run"], row["receiver"])


def _series(rows: _Rows) -> list[_Key]:
    """Series of a study: (run within a case, receiver), in order of appearance."""
    keys: list[_Key] = []
    for r in rows:
        if r.get("status") == "ok" and _key(r) not in keys:
            keys.append(_key(r))
    return keys


def _series_label(key: _Key, keys: Sequence[_Key], rows: _Rows | None = None) -> str:
    parts = [str(key[1])]
    if len({k[0] for k in keys}) > 1 and rows:
        first = next(r for r in rows if r.get("status") == "ok" and _key(r) == key)
        parts.append(" ".join(p for p in (first["road"], first["vehicle"]) if p != "road"))
    return " · ".join(parts)


def _ok(rows: _Rows, key: _Key) -> list[Mapping[str, Any]]:
    return [r for r in rows if r.get("status") == "ok" and _key(r) == key]


def _png(plt: Any, fig: Any) -> bytes:
    buffer = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buffer, format="png", dpi=100)
    plt.close(fig)
    return buffer.getvalue()


def _numeric(values: Iterable[object]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def _figure_ppv_parameters(plt: Any, sweep: Sweep, rows: _Rows, keys: Sequence[_Key]) -> bytes:
    params = sweep.parameters[:9]
    ncol = min(3, len(params))
    nrow = -(-len(params) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.2 * nrow), squeeze=False)
    oat = sweep.design["type"] == "one_at_a_time"
    for ax, p in zip(axes.flat, params, strict=False):
        for key in keys:
            subset = [r for r in _ok(rows, key) if not oat or r["varied"] in ("", p.group)]
            xs = [r[p.path] for r in subset]
            ys = [r["ppv_mm_s"] for r in subset]
            if not _numeric(xs):
                labels = list(dict.fromkeys(xs))
                ax.set_xticks(range(len(labels)), labels, rotation=60, ha="right", fontsize=7)
                xs = [labels.index(x) for x in xs]
            ax.plot(xs, ys, "o", ms=3.5, alpha=0.7, label=_series_label(key, keys, rows))
        _log_if_wide(ax, p, subset_all=[r for r in rows if r.get("status") == "ok"])
        ax.set_xlabel(p.name)
        ax.set_ylabel("PPV [mm/s]")
        ax.grid(True, alpha=0.3)
    for ax in list(axes.flat)[len(params) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle("PPV against each parameter", fontsize=11)
    return _png(plt, fig)


def _log_if_wide(ax: Any, p: Parameter, subset_all: _Rows) -> None:
    """Log axes where the values span more than 1.5 decades (soils from peat to chalk)."""
    ppv = [r["ppv_mm_s"] for r in subset_all]
    if ppv and min(ppv) > 0 and max(ppv) / min(ppv) > 30:
        ax.set_yscale("log")
    xs = [r[p.path] for r in subset_all]
    if _numeric(xs) and xs and min(xs) > 0 and max(xs) / min(xs) > 30:
        ax.set_xscale("log")


def _grid_labels(sweep: Sweep) -> dict[int, str]:
    """Grid point -> label from its listed/ranged levels."""
    labels: dict[int, str] = {}
    levelled = [p for p in sweep.parameters if not p.sampled]
    for c in sweep.cases:
        if c.grid_point not in labels:
            text = ", ".join(f"{p.name}={format_value(c.values[p.path])}" for p in levelled)
            labels[c.grid_point] = text or "all samples"
    return labels


def percentile_table(sweep: Sweep, rows: _Rows) -> list[tuple[str, str, int, float, float, float]]:
    """Rows (grid point label, series label, n, p5, p50, p95) of PPV [mm/s] over samples."""
    keys = _series(rows)
    labels = _grid_labels(sweep)
    out: list[tuple[str, str, int, float, float, float]] = []
    for g, label in labels.items():
        for key in keys:
            ppv = [r["ppv_mm_s"] for r in _ok(rows, key) if r["grid_point"] == g]
            if ppv:
                p = np.percentile(ppv, PERCENTILES)
                lo, mid, hi = (float(v) for v in p)
                out.append((label, _series_label(key, keys, rows), len(ppv), lo, mid, hi))
    return out


def _figure_percentiles(plt: Any, sweep: Sweep, rows: _Rows, keys: Sequence[_Key]) -> bytes:
    labels = _grid_labels(sweep)
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(8, 7))
    width = min(0.2, 0.8 / max(len(keys), 1))
    for j, key in enumerate(keys):
        series = _ok(rows, key)
        xs: list[float] = []
        p5: list[float] = []
        p50: list[float] = []
        p95: list[float] = []
        for g in labels:
            ppv = [r["ppv_mm_s"] for r in series if r["grid_point"] == g]
            if ppv:
                lo, mid, hi = np.percentile(ppv, PERCENTILES)
                xs.append(list(labels).index(g) + (j - (len(keys) - 1) / 2) * width)
                p5.append(lo)
                p50.append(mid)
                p95.append(hi)
        median = np.array(p50)
        ax0.errorbar(
            xs,
            median,
            yerr=[median - np.array(p5), np.array(p95) - median],
            fmt="o",
            capsize=3,
            label=_series_label(key, keys, rows),
        )
        bands = sorted({k for r in series for k in r if k.startswith("band_")}, key=_band_hz)
        if bands:
            f = np.array([_band_hz(b) for b in bands])
            levels = np.array([[r[b] for b in bands] for r in series])
            lo, mid, hi = np.percentile(levels, PERCENTILES, axis=0)
            (line,) = ax1.semilogx(f, mid, marker="o", ms=3, label=_series_label(key, keys, rows))
            ax1.fill_between(f, lo, hi, color=line.get_color(), alpha=0.2)
    ax0.set_xticks(range(len(labels)), list(labels.values()), rotation=20, ha="right", fontsize=7)
    ax0.set_xlim(-0.6, len(labels) - 0.4)
    ax0.set_ylabel("PPV [mm/s]: median, 5–95 %")
    ax0.legend(fontsize=7)
    ax1.set_xlabel("1/3-octave band nominal frequency [Hz]")
    ax1.set_ylabel("L_v [dB re 1e-9 m/s]: median, 5–95 %")
    ax1.legend(fontsize=7)
    for ax in (ax0, ax1):
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"Percentile bands over {sweep.n_samples} samples", fontsize=11)
    return _png(plt, fig)


def _band_hz(column: str) -> float:
    return float(column[len("band_") : -len("hz_db")])


def tornado_table(sweep: Sweep, rows: _Rows) -> list[_Tornado]:
    """One-at-a-time sensitivities: (series label, group, first level, last level, baseline
    PPV, PPV at first level, PPV at last level) [mm/s], largest swing first per series."""
    keys = _series(rows)
    lead: dict[str, str] = {}
    for p in sweep.parameters:
        lead.setdefault(p.group, p.path)
    out: list[_Tornado] = []
    for key in keys:
        series = _ok(rows, key)
        base = [r["ppv_mm_s"] for r in series if r["varied"] == ""]
        if not base:
            continue
        entries: list[_Tornado] = []
        for group in dict.fromkeys(r["varied"] for r in series if r["varied"]):
            members = [r for r in series if r["varied"] == group]
            members.sort(key=lambda r: r["case"])
            first, last = members[0], members[-1]
            entries.append(
                (
                    _series_label(key, keys, rows),
                    group,
                    format_value(first[lead[group]]),
                    format_value(last[lead[group]]),
                    base[0],
                    first["ppv_mm_s"],
                    last["ppv_mm_s"],
                )
            )
        entries.sort(key=lambda e: -abs(e[6] - e[5]))
        out += entries
    return out


def _figure_tornado(plt: Any, sweep: Sweep, rows: _Rows, keys: Sequence[_Key]) -> bytes:
    table = tornado_table(sweep, rows)
    shown = keys[:3]
    fig, axes = plt.subplots(
        len(shown),
        1,
        figsize=(8, 0.5 + 0.45 * len(sweep.parameters) * len(shown) + 1.2),
        squeeze=False,
    )
    names: dict[str, str] = {}
    for p in sweep.parameters:
        # a lone parameter is named by its label; a group of several by the group's name
        names[p.group] = p.group if p.group in names else p.name
    for ax, key in zip(axes[:, 0], shown, strict=True):
        label = _series_label(key, keys, rows)
        entries = [e for e in table if e[0] == label][::-1]
        if not entries:
            continue
        base = entries[0][4]
        y = np.arange(len(entries))
        low = np.array([e[5] - base for e in entries])
        high = np.array([e[6] - base for e in entries])
        ax.barh(y, low, left=base, color="#4c72b0", label="first level")
        ax.barh(y, high, left=base, color="#dd8452", alpha=0.8, label="last level")
        ax.axvline(base, color="k", lw=1)
        ax.set_yticks(y, [f"{names.get(e[1], e[1])}: {e[2]} … {e[3]}" for e in entries], fontsize=8)
        ax.set_xlabel(f"PPV at {label} [mm/s] (baseline {base:.3g})")
        ax.grid(True, axis="x", alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("One-at-a-time sensitivities (tornado)", fontsize=11)
    return _png(plt, fig)


def standard_names(rows: _Rows) -> list[str]:
    """The standards of a study's table, as the scenario names them (``din4150_3``), in
    order of first appearance."""
    names: dict[str, None] = {}
    for r in rows:
        names.update(dict.fromkeys(k[: -len("_verdict")] for k in r if k.endswith("_verdict")))
    return list(names)


def _run_label(row: Mapping[str, Any]) -> str:
    parts = [row["road"]] if row["road"] != "road" else []
    return " · ".join([*parts, row["vehicle"], format_speed(row["speed_m_s"])])


def verdict_table(sweep: Sweep, rows: _Rows) -> tuple[list[str], list[tuple[Any, ...]]]:
    """The cases with their verdicts: header and rows (case, parameter values, run,
    receiver, PPV [mm/s], one "verdict (ratio)" per standard, warnings) of the finished
    rows of the tidy table."""
    names = standard_names(rows)
    header = ["case", *[p.name for p in sweep.parameters], "road · vehicle · speed"]
    header += ["receiver", "PPV [mm/s]", *names, "warnings"]
    out: list[tuple[Any, ...]] = []
    for r in rows:
        if r.get("status") != "ok":
            continue
        verdicts = [
            format_ratio(r[f"{n}_verdict"], r.get(f"{n}_ratio")) if f"{n}_verdict" in r else ""
            for n in names
        ]
        out.append(
            (
                r["case"],
                *[format_value(r.get(p.path)) for p in sweep.parameters],
                _run_label(r),
                r["receiver"],
                float(r["ppv_mm_s"]),
                *verdicts,
                "⚠" if r.get("warnings") else "",
            )
        )
    return header, out


def _verdict_counts(rows: _Rows) -> str:
    """One line per standard: how many rows exceed, and the largest ratio."""
    lines: list[str] = []
    for name in standard_names(rows):
        judged = [r for r in rows if r.get("status") == "ok" and f"{name}_verdict" in r]
        exceeding = sum(1 for r in judged if r[f"{name}_verdict"] == "exceeds")
        ratios = [r[f"{name}_ratio"] for r in judged if r.get(f"{name}_ratio") is not None]
        text = f"{name}: {exceeding} of {len(judged)} rows exceed"
        lines.append(text + (f", largest ratio {max(ratios):.3g}" if ratios else ", no limit"))
    return "; ".join(lines)


def _verdict_section(sweep: Sweep, rows: _Rows) -> list[str]:
    header, table = verdict_table(sweep, rows)
    if not table:
        return []
    shown = table[:MAX_VERDICT_ROWS]
    more = (
        f" The first {len(shown)} of {len(table)} rows; all of them are in cases.csv."
        if len(table) > len(shown)
        else ""
    )
    n_params = len(sweep.parameters)
    return [
        "<h2>Cases and verdicts</h2>",
        f"<p class='note'>{escape(_verdict_counts(rows))}. Verdict (ratio value/limit) per "
        f"standard, named as in the scenario; ⚠: the case warned (see cases.csv).{more}</p>",
        _table(header, shown, numeric=(0, n_params + 3)),
    ]


def _inputs_section(sweep: Sweep) -> list[str]:
    """What the study was computed for: the base scenario's SHA-256
    (:func:`roadvib.results.inputs.scenario_sha256` of its resolved data) and where each
    case's full inputs are (its record's ``document``, the run report's ``inputs`` block)."""
    from roadvib.results.inputs import scenario_sha256

    source = f" ({escape(sweep.base_source)})" if sweep.base_source else ""
    return [
        '<h2 id="inputs">Inputs</h2>',
        f"<p>The base scenario{source}, SHA-256 <code>{scenario_sha256(sweep.base)}</code> "
        "of its resolved data, with the parameters above set to each case's values. Each "
        "case's inputs in full (the ground's layers, the road and its features, the "
        "vehicles, receivers, buildings, traffic and settings, and the case's own SHA-256) "
        "are the <code>inputs</code> block of its record in <code>cases/</code>, as in a "
        "run's results.json.</p>",
    ]


def _table(
    header: Iterable[object], rows: Iterable[Sequence[object]], numeric: Sequence[int] = ()
) -> str:
    out = ["<table><tr>" + "".join(f"<th>{escape(h)}</th>" for h in header) + "</tr>"]
    for row in rows:
        cells: list[str] = []
        for i, v in enumerate(row):
            text = f"{v:.4g}" if isinstance(v, float) else v
            cls = ' class="num"' if i in numeric else ""
            cells.append(f"<td{cls}>{escape(text)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    return "\n".join(out) + "</table>"


def render(sweep: Sweep, rows: _Rows) -> str:
    """The report as HTML text."""
    plt = pyplot()
    keys = _series(rows)
    statuses: dict[int, str] = {}
    for r in rows:
        statuses.setdefault(r["case"], r["status"])
    n_ok = sum(1 for s in statuses.values() if s == "ok")
    figures: list[tuple[str, bytes]] = []
    if keys:
        figures.append(
            ("PPV against each parameter", _figure_ppv_parameters(plt, sweep, rows, keys))
        )
        if sweep.n_samples > 1:
            figures.append(("Percentile bands", _figure_percentiles(plt, sweep, rows, keys)))
        if sweep.design["type"] == "one_at_a_time":
            figures.append(("Tornado chart", _figure_tornado(plt, sweep, rows, keys)))
    design = sweep.design
    parts = [
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
        f"<title>{escape(sweep.title)}</title><style>{CSS}</style></head><body>",
        f"<h1>{escape(sweep.title)}</h1>",
        f"<p class='note'>roadvib {escape(__version__)} parameter study: {len(sweep.cases)} cases, "
        f"{n_ok} finished, {len(sweep.cases) - n_ok} failed; design {escape(design['type'])}"
        + (
            f", {design['samples']} samples by {escape(design['sampling'])} (seed {design['seed']})"
            if design.get("samples")
            else ""
        )
        + ". Table: cases.csv.</p>",
        "<h2>Parameters</h2>",
        _table(
            ("key path", "label", "group", "base value", "levels or distribution"),
            [
                (p.path, p.name, p.group, format_value(sweep.base_values.get(p.path)), p.describe())
                for p in sweep.parameters
            ],
        ),
    ]
    parts += _inputs_section(sweep)
    if sweep.n_samples > 1 and keys:
        parts += [
            "<h2>PPV percentiles over the samples [mm/s]</h2>",
            _table(
                ("grid point", "receiver", "samples", "5 %", "50 %", "95 %"),
                percentile_table(sweep, rows),
                numeric=(2, 3, 4, 5),
            ),
        ]
    if design["type"] == "one_at_a_time" and keys:
        parts += [
            "<h2>One-at-a-time sensitivities [mm/s]</h2>",
            _table(
                (
                    "receiver",
                    "varied",
                    "first level",
                    "last level",
                    "baseline PPV",
                    "PPV first",
                    "PPV last",
                ),
                tornado_table(sweep, rows),
                numeric=(4, 5, 6),
            ),
        ]
    for title, png in figures:
        data = base64.b64encode(png).decode("ascii")
        parts.append(
            f"<h2>{escape(title)}</h2><figure><img alt='{escape(title)}' "
            f"src='data:image/png;base64,{data}'></figure>"
        )
    parts += _verdict_section(sweep, rows)
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        parts += [
            "<h2>Failed cases</h2>",
            _table(
                ("case", "parameters", "error"),
                [
                    (
                        r["case"],
                        ", ".join(
                            f"{p.path}={format_value(r.get(p.path))}" for p in sweep.parameters
                        ),
                        r.get("error") or r["status"],
                    )
                    for r in failed
                ],
            ),
        ]
    parts.append("</body></html>")
    return "\n".join(parts)
