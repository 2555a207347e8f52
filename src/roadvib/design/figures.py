"""The design report's figures, drawn from the ``design.json`` document alone.

- :func:`drawing`: the chosen hump dimensioned as a builder reads it (height in mm, total,
  ramp and top lengths in m, station 0 on the road);
- :func:`calming`: each car's seat acceleration against speed over the chosen hump and the
  baselines, with the comfortable and uncomfortable levels;
- :func:`vibration`: the worst PPV of each hump at each receiver;
- :func:`pareto`: calming margin against the objective over every legal candidate;
- :func:`profiles`: the chosen profile beside the baselines.

Legends sit below the axes (they hide no data); axes span the data (no empty margin before
the first point); every function returns a matplotlib figure (:func:`roadvib.report.figures.
pyplot`), closed by the caller.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from roadvib.design import summary
from roadvib.report.figures import DPI

__all__ = ["calming", "drawing", "pareto", "profiles", "vibration"]

G = 9.81  # [m/s²] per g


def _shown(doc: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(label, entry) of the chosen design (first) and the baselines."""
    best = summary.chosen(doc)
    shown = [("chosen: " + summary.family_words(best), best)] if best is not None else []
    return shown + [(summary.family_words(b), b) for b in doc["baselines"]]


def _style(k: int, is_best: bool) -> dict[str, Any]:
    return {"lw": 2.2, "color": "k"} if is_best else {"lw": 1.1, "color": f"C{k}"}


def _figure(plt: Any, width: float, height: float, ncols: int = 1) -> tuple[Any, Any]:
    """A figure with constrained layout (so a legend "outside" takes its own room)."""
    fig, axes = plt.subplots(
        1, ncols, figsize=(width, height), dpi=DPI, squeeze=False, layout="constrained"
    )
    return fig, axes[0]


def _legend_below(fig: Any, ax: Any) -> None:
    """The legend of ``ax`` below the axes, in the figure's own room: two columns where
    the longest label fits half the figure's width (at 7 pt, about 0.055 inch a letter),
    else one."""
    handles, labels = ax.get_legend_handles_labels()
    longest = max((len(label) for label in labels), default=0)
    ncol = 2 if 2 * (0.055 * longest + 0.5) < fig.get_size_inches()[0] else 1
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=7, frameon=False)


def _dimension(ax: Any, x0: float, x1: float, y: float, text: str, *, size: int = 8) -> None:
    """A horizontal dimension line from x0 to x1 at height y with its text above."""
    ax.annotate("", xy=(x0, y), xytext=(x1, y), arrowprops={"arrowstyle": "<->", "lw": 0.8})
    ax.text(0.5 * (x0 + x1), y, text, ha="center", va="bottom", fontsize=size)


def _segments(entry: dict[str, Any], length: float) -> list[tuple[float, float, str]]:
    """The chain of lengths a builder sets out: ramps and top of a table or an asymmetric
    hump ((start, end [m], label)); none for a round hump."""
    p = entry["parameters"]
    if entry["family"] == "table":
        a, top = p["ramp_length"], p["plateau_length"]
        return [
            (0.0, a, f"ramp {a:.2f} m"),
            (a, a + top, f"top {top:.2f} m"),
            (a + top, length, f"ramp {a:.2f} m"),
        ]
    if entry["family"] == "asymmetric":
        on = p["on_ramp_length"]
        return [(0.0, on, f"ramp up {on:.2f} m"), (on, length, f"ramp down {length - on:.2f} m")]
    return []


def drawing(plt: Any, doc: dict[str, Any]) -> Any:
    """The chosen hump, dimensioned: its profile (height in mm against distance in m, the
    vertical scale exaggerated), the total length, the ramps and top, the height, and where
    station 0 lies on the road."""
    best = summary.chosen(doc)
    if best is None:
        raise ValueError("the design document has no chosen design to draw (best is None)")
    x = np.asarray(best["profile"]["x_m"])
    z = 1e3 * np.asarray(best["profile"]["z_m"])
    length, height = float(x[-1]), float(z.max())
    table = doc["construction"]
    fig, (ax,) = _figure(plt, 8.0, 3.6)
    lead = 0.06 * length  # a little road either side of the hump
    ax.plot([-lead, 0.0], [0, 0], color="0.4", lw=1.2)
    ax.plot([length, length + lead], [0, 0], color="0.4", lw=1.2)
    ax.fill_between(x, 0, z, color="0.85", lw=0)
    ax.plot(x, z, color="k", lw=1.6)
    chain = _segments(best, length)
    y_chain, y_total = 1.12 * height, (1.42 if chain else 1.15) * height
    for xs in {0.0, length, *(s for s, _, _ in chain)}:
        ax.plot([xs, xs], [0, y_total], color="0.5", lw=0.5, ls=":")
    for x0, x1, text in chain:  # a short segment's label on two lines
        narrow = (x1 - x0) < 0.15 * length
        _dimension(ax, x0, x1, y_chain, text.replace(" ", "\n", 1) if narrow else text)
    _dimension(ax, 0.0, length, y_total, f"length {length:.2f} m", size=9)
    peak = float(x[np.argmax(z)]) if not chain else 0.5 * length
    ax.annotate(
        "", xy=(peak, 0), xytext=(peak, height), arrowprops={"arrowstyle": "<->", "lw": 0.8}
    )
    ax.text(
        peak + 0.01 * length,
        0.45 * height,
        f"height {height:.0f} mm",
        ha="left",
        va="center",
        fontsize=9,
        bbox={"fc": "white", "ec": "none", "pad": 1},
    )
    ax.text(
        0.0,
        -0.1 * height,
        f"station 0: road x = {table['datum_road_x_m']:.2f} m",
        ha="left",
        va="top",
        fontsize=8,
    )
    ax.text(
        length,
        -0.1 * height,
        f"end: x = {table['end_road_x_m']:.2f} m",
        ha="right",
        va="top",
        fontsize=8,
    )
    ax.set_xlim(-lead, length + lead)
    ax.set_ylim(-0.3 * height, 1.65 * height)
    ax.set_yticks([t for t in ax.get_yticks() if 0 <= t <= 1.65 * height])
    ax.set_xlabel("distance from station 0, along the road in the direction of travel [m]")
    ax.set_ylabel("height above the road [mm]")
    ax.set_title(
        f"{summary.family_words(best)}: {summary.shape_details(best)} (vertical scale exaggerated)",
        fontsize=10,
    )
    ax.grid(True, alpha=0.25)
    return fig


def calming(plt: Any, doc: dict[str, Any]) -> Any:
    """Each car's seat acceleration [g] against speed [km/h] over the chosen hump and the
    baselines, with that car's comfortable level (up to V_d) and uncomfortable level (from
    V_d + 10 km/h)."""
    shown = _shown(doc)
    cars = summary.car_words(doc)
    fig, axes = _figure(plt, max(7.0, 4.2 * len(cars) + 0.6), 4.2, len(cars))
    v_d = 3.6 * doc["calming"]["design_speed"]
    vdv = doc["calming"]["measure"] == "vdv"
    scale, unit = (1.0, "m/s^1.75") if vdv else (1 / G, "g")
    for j, (ax, words) in enumerate(zip(axes, cars, strict=True)):
        for k, (label, entry) in enumerate(shown):
            car = entry["calming"]["cars"][j]
            speeds = 3.6 * np.asarray(car["speeds_m_s"])
            ax.plot(
                speeds,
                scale * np.asarray(car["values"]),
                label=label,
                **_style(k, entry is summary.chosen(doc)),
            )
        if shown:
            car = shown[0][1]["calming"]["cars"][j]
            speeds = 3.6 * np.asarray(car["speeds_m_s"])
            ax.hlines(
                scale * car["comfortable_max"],
                speeds[0],
                v_d,
                colors="g",
                linestyles="--",
                label="comfortable up to V_d",
            )
            ax.hlines(
                scale * car["uncomfortable_min"],
                v_d + 10,
                speeds[-1],
                colors="r",
                linestyles="--",
                label="uncomfortable from V_d + 10 km/h",
            )
            ax.set_xlim(speeds[0], speeds[-1])
        ax.set_title(words.removeprefix("the "), fontsize=10)
        ax.set_xlabel("car speed [km/h]")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel(
        f"driver's seat, {summary.MEASURE_WORDS[doc['calming']['measure']]} [{unit}]", fontsize=8
    )
    _legend_below(fig, axes[0])
    return fig


def vibration(plt: Any, doc: dict[str, Any]) -> Any:
    """The worst PPV [mm/s] of each legal hump at each receiver (over the heavy vehicles'
    runs), the chosen design first, each bar labelled with its value."""
    shown = [(label, e) for label, e in _shown(doc) if e.get("vibration") is not None]
    receivers = doc["site"]["receivers"]
    fig, (ax,) = _figure(plt, 8.0, 0.4 * len(shown) * len(receivers) + 1.6)
    height = 0.8 / max(1, len(receivers))
    for r, receiver in enumerate(receivers):
        values = [1e3 * np.max(np.asarray(e["vibration"]["ppv_m_s"])[:, r]) for _, e in shown]
        y = np.arange(len(shown)) + (r - 0.5 * (len(receivers) - 1)) * height
        bars = ax.barh(
            y,
            values,
            height=height * 0.9,
            color=f"C{r}",
            label=f"{receiver['name']} ({receiver['distance_m']:.3g} m from the wheel line)",
        )
        ax.bar_label(bars, labels=[f"{v:.3g}" for v in values], fontsize=7, padding=2)
    ax.set_yticks(np.arange(len(shown)))
    ax.set_yticklabels([label for label, _ in shown], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(
        0, 1.15 * max((1e3 * summary.legal_worst_ppv(e)["ppv_m_s"] for _, e in shown), default=1.0)
    )
    ax.set_xlabel("PPV, worst of the heavy vehicles' runs [mm/s]")
    ax.grid(True, axis="x", alpha=0.3)
    _legend_below(fig, ax)
    return fig


def pareto(plt: Any, doc: dict[str, Any]) -> Any:
    """The calming margin [%] against the objective of every legal candidate, the Pareto
    front, the legal baselines and the chosen design."""
    objective = doc["search"]["objective"]
    unit = 1.0 if objective == "limit_ratio" else 1e3
    legal = [c for c in doc["candidates"] if c["legal"] and c["objective"] is not None]
    fig, (ax,) = _figure(plt, 7.0, 4.6)
    ax.scatter(
        [100 * c["calming"]["margin"] for c in legal],
        [unit * c["objective"] for c in legal],
        s=8,
        color="0.7",
        label="legal candidates",
    )
    front = [doc["candidates"][k] for k in doc["pareto"]]
    ax.plot(
        [100 * c["calming"]["margin"] for c in front],
        [unit * c["objective"] for c in front],
        "-o",
        ms=3,
        color="C0",
        label="best trade-off (Pareto front)",
    )
    for k, b in enumerate(doc["baselines"]):
        if b["objective"] is not None:
            ax.scatter(
                100 * b["calming"]["margin"],
                unit * b["objective"],
                marker="s",
                color=f"C{k + 1}",
                label=summary.family_words(b),
            )
    best = summary.chosen(doc)
    if best is not None:
        ax.scatter(
            100 * best["calming"]["margin"],
            unit * best["objective"],
            marker="*",
            s=160,
            color="k",
            label="chosen design",
            zorder=5,
        )
    ax.axvline(0.0, color="k", lw=0.8, ls=":")
    ax.axvline(
        100 * doc["calming"]["min_margin"], color="g", lw=0.8, ls="--", label="margin required"
    )
    ax.set_xlabel("calming margin [%] (at least the required margin: calms)")
    ylabel = {
        "ppv": "worst PPV [mm/s]",
        "building_band": "worst 5-30 Hz band velocity [mm/s]",
        "limit_ratio": "worst ratio to a limit [-]",
    }
    ax.set_ylabel(ylabel[objective])
    ax.grid(True, alpha=0.3)
    _legend_below(fig, ax)
    return fig


def profiles(plt: Any, doc: dict[str, Any]) -> Any:
    """The chosen profile and the baselines, height [mm] against distance from each hump's
    start [m]."""
    fig, (ax,) = _figure(plt, 7.0, 3.8)
    best = summary.chosen(doc)
    end = 0.0
    for k, (label, entry) in enumerate(_shown(doc)):
        x = np.asarray(entry["profile"]["x_m"])
        ax.plot(
            x, 1e3 * np.asarray(entry["profile"]["z_m"]), label=label, **_style(k, entry is best)
        )
        end = max(end, float(x[-1]))
    ax.set_xlim(0.0, end)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("distance from the hump's start [m]")
    ax.set_ylabel("height [mm]")
    ax.grid(True, alpha=0.3)
    _legend_below(fig, ax)
    return fig
