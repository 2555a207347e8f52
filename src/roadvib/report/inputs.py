"""The report's Inputs section: what the results were computed for.

Drawn from each scenario's ``inputs`` block of ``results.json``
(:func:`roadvib.results.inputs.inputs_entry`): the ground's layers, the road and its
features, the vehicles with their axles and assumptions, the receivers' distances to the
wheel lines, the buildings, the traffic flows, the settings, the roadvib version and the
scenario's SHA-256. A folder written before the block existed gets a note instead.
"""

from __future__ import annotations

import html
from collections.abc import Iterable, Sequence
from typing import Any

__all__ = ["inputs_section"]


def _e(value: object) -> str:
    return html.escape(str(value))


def _g(value: object, digits: int = 4) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool) or not isinstance(value, int | float):
        return _e(value)
    return f"{value:.{digits}g}"


def _td(text: object, cls: str = "") -> str:
    return f'<td class="{cls}">{text}</td>' if cls else f"<td>{text}</td>"


def _table(table_id: str, header: Iterable[str], rows: Iterable[Iterable[str]]) -> list[str]:
    out = [f'<table id="{table_id}"><tr>' + "".join(f"<th>{h}</th>" for h in header) + "</tr>"]
    out += ["<tr>" + "".join(cells) + "</tr>" for cells in rows]
    out.append("</table>")
    return out


def _list(items: Sequence[object]) -> str:
    if not items:
        return '<span class="note">none stated</span>'
    return "<ul>" + "".join(f"<li>{_e(a)}</li>" for a in items) + "</ul>"


# -- the ground -------------------------------------------------------------------------------
_MATERIAL_COLUMNS = (
    ("density_kg_m3", "density", 1.0, "ρ [kg/m³]"),
    ("shear_wave_velocity_m_s", "shear_wave_velocity", 1.0, "c<sub>s</sub> [m/s]"),
    (
        "compression_wave_velocity_m_s",
        "compression_wave_velocity",
        1.0,
        "c<sub>p</sub> [m/s]",
    ),
    ("rayleigh_velocity_m_s", None, 1.0, "c<sub>R</sub> [m/s]"),
    ("poisson_ratio", "poisson_ratio", 1.0, "ν [-]"),
    ("youngs_modulus_pa", "youngs_modulus", 1e-6, "E [MPa]"),
)


def _ground(inputs: dict[str, Any], suffix: str) -> list[str]:
    ground = inputs["ground"]
    cells = []
    for layer in ground["layers"]:
        if layer["thickness_m"] is None:
            depth, thickness = f"from {_g(layer['top_depth_m'])}", "half-space"
        else:
            bottom = layer["top_depth_m"] + layer["thickness_m"]
            depth, thickness = f"{_g(layer['top_depth_m'])}–{_g(bottom)}", _g(layer["thickness_m"])
        row = [_td(_e(layer["name"])), _td(depth, "num nowrap"), _td(thickness, "num")]
        for key, given_key, scale, _ in _MATERIAL_COLUMNS:
            text = _g(layer[key] * scale)
            if given_key in layer["given"]:
                text = f"<b>{text}</b>"
            row.append(_td(text, "num"))
        damping = layer["damping"]
        row += [_td(_e(damping["given"])), _td(_e(damping["derived"]))]
        cells.append(row)
    header = ["layer", "depth [m]", "thickness [m]", *(c[3] for c in _MATERIAL_COLUMNS)]
    header += ["damping as given", "damping derived"]
    model = f" ({_e(ground['model'])})" if ground.get("model") else ""
    return [
        f"<h3>Ground: {_e(ground['method'])}{model}</h3>",
        *_table(f"inputs-ground{suffix}", header, cells),
    ]


# -- the road ---------------------------------------------------------------------------------
def _base_text(base: dict[str, Any]) -> str:
    if base["type"] == "flat":
        return "flat (no roughness)"
    if base["type"] == "csv":
        digest = base.get("file_sha256")
        sha = f", SHA-256 {digest[:16]}…" if digest else ", file not found"
        return f"measured profile {base['path']}{sha}; used as {base['used_as']}"
    psd = base.get("psd", {})
    name = f"class {base['road_class']}" if base.get("road_class") else "explicit G_d(n0)"
    low, high = psd.get("band_cycles_per_m", (None, None))
    return (
        f"ISO 8608 {name}: G_d(n0) = {_g(psd.get('gd_n0_m3'))} m³ at n0 = "
        f"{_g(psd.get('n0_cycles_per_m'))} cycles/m, waviness w = {_g(psd.get('waviness'))}, "
        f"on {_g(low, 3)} to {_g(high, 3)} cycles/m, RMS elevation "
        f"{_g(1e3 * psd.get('rms_elevation_m', float('nan')), 3)} mm; used as "
        f"{base['used_as']}"
    )


def _road(inputs: dict[str, Any], suffix: str) -> list[str]:
    road = inputs["road"]
    cells = []
    roads = [("base road", road["features"])]
    roads += [(f"variant {v['name']}", v["features"]) for v in road["variants"]]
    for name, features in roads:
        for i, f in enumerate(features):
            kind = f["type"].replace("_", " ")
            cells.append([_td(_e(name)), _td(str(i)), _td(_e(kind)), _td(_e(f["text"]))])
    parts = [
        "<h3>Road</h3>",
        f"<p>{_g(road['length_m'])} m from x = {_g(road['start_m'])} m, profile grid step "
        f"{_g(road['dx_m'])} m, tyre contact patch {_g(road['contact_length_m'])} m. Base: "
        f"{_e(_base_text(road['base']))}.</p>",
    ]
    if cells:
        header = ["road", "feature", "type", "dimensions (SI; position: where it starts)"]
        parts += _table(f"inputs-road{suffix}", header, cells)
    else:
        parts.append('<p class="note">No road features.</p>')
    return parts


# -- vehicles, receivers, buildings -------------------------------------------------------------
def _vehicles(inputs: dict[str, Any], suffix: str) -> list[str]:
    cells, notes = [], []
    for v in inputs["vehicles"]:
        for j, a in enumerate(v["axles"]):
            span = len(v["axles"])
            row = [f'<td rowspan="{span}">{_e(v["name"])}</td>'] if j == 0 else []
            row += [
                _td(_e(a.get("name", j + 1))),
                _td(_g(a["position_m"]), "num"),
                _td(_g(a["unsprung_mass_kg"]), "num"),
                _td(_g(a["suspension_stiffness_n_m"] / 1e3), "num"),
                _td(_g(a["suspension_damping_n_s_m"] / 1e3), "num"),
                _td(_g(a["tyre_stiffness_n_m"] / 1e3), "num"),
                _td(_g(a["tyre_loss_factor"]), "num"),
                _td(_g(a["static_load_n"] / 1e3), "num"),
            ]
            cells.append(row)
        frequencies = ", ".join(f"{f:.3g}" for f in v["natural_frequencies_hz"])
        inertia = v["pitch_inertia_kg_m2"]
        lines = ", ".join(f"{y:g}" for y in v["wheel_lines_m"])
        speeds = ", ".join(f"{s:.3g} m/s ({3.6 * s:.3g} km/h)" for s in v["speeds_m_s"])
        notes.append(
            f"<p><b>{_e(v['name'])}</b>: {_e(v['source'])}. Total mass "
            f"{v['total_mass_kg']:.0f} kg, sprung {v['sprung_mass_kg']:.0f} kg"
            + (f", pitch inertia {inertia:.0f} kg m²" if inertia is not None else "")
            + f"; {'full car (rolls)' if v['rolls'] else 'pitch plane'}, natural frequencies "
            f"{frequencies} Hz; track width {_g(v['track_width_m'])} m, wheel lines at y = "
            f"{lines} m, contact {_e(v['contact'])}; speeds {_e(speeds)}.</p>"
            + (
                _list(v["assumptions"])
                if v["assumptions"] or v["source"].startswith("preset")
                else '<p class="note">No assumptions: every parameter is given in the '
                f"scenario ({_e(v['parameters'])}).</p>"
            )
        )
    header = ["vehicle", "axle or wheel", "behind the front axle [m]", "unsprung mass [kg]"]
    header += ["suspension stiffness [kN/m]", "suspension damping [kN s/m]"]
    header += ["tyre stiffness [kN/m]", "tyre loss factor [-]", "static load [kN]"]
    return ["<h3>Vehicles</h3>", *_table(f"inputs-vehicles{suffix}", header, cells), *notes]


def _receivers(inputs: dict[str, Any], suffix: str) -> list[str]:
    cells = []
    for r in inputs["receivers"]:
        by_vehicle: dict[str, list[str]] = {}
        for d in r["wheel_line_distances"]:
            by_vehicle.setdefault(d["vehicle"], []).append(
                f"{d['distance_m']:.3g} (line y = {d['line_y_m']:g})"
            )
        distances = "<br>".join(
            f"{_e(name)}: {', '.join(items)}" for name, items in by_vehicle.items()
        )
        building = r["building"] or "none: free field"
        cells.append(
            [
                _td(_e(r["name"])),
                _td(f"{r['x_m']:g}, {r['y_m']:g}", "num nowrap"),
                _td(_e(building)),
                _td(distances),
            ]
        )
    header = ["receiver", "x, y [m]", "building", "lateral distance to each wheel line [m]"]
    return ["<h3>Receivers</h3>", *_table(f"inputs-receivers{suffix}", header, cells)]


def _buildings(inputs: dict[str, Any], suffix: str) -> list[str]:
    if not inputs["buildings"]:
        return []
    cells, notes = [], []
    for b in inputs["buildings"]:
        fd, fl = b["foundation"], b["floor"]
        cells.append(
            [
                _td(_e(b["receiver"])),
                _td(_e(b["preset"])),
                _td(str(b["storeys"]), "num"),
                _td(_e(b["ground_floor"].replace("_", " "))),
                _td(
                    f"{_e(fd['kind'])}, {_g(fd['averaging_width_m'])} m across, c<sub>R</sub> "
                    f"{_g(fd['rayleigh_speed_m_s'])} m/s"
                ),
                _td(f"{_g(fd['coupling_loss_db'])} dB ({_e(fd['coupling_source'])})"),
                _td(
                    f"f<sub>n</sub> {_g(fl['natural_frequency_hz'])} Hz, ζ "
                    f"{_g(fl['damping_ratio'])}, Γφ {_g(fl['participation'])}, span "
                    f"{_g(fl['span_m'])} m"
                ),
                _td(", ".join(f"{v:g}" for v in b["floor_to_floor_db"]), "num"),
                _td(_e(", ".join(b["given"]) or "preset only")),
            ]
        )
        notes.append(
            f"<p><b>{_e(b['receiver'])}</b>: {_e(b['description'])}; its assumptions are "
            "listed under Reception in the buildings.</p>"
        )
    header = ["receiver", "preset", "storeys", "ground floor", "foundation", "coupling loss"]
    header += ["floors (first mode)", "loss per floor [dB]", "given in the scenario"]
    return ["<h3>Buildings</h3>", *_table(f"inputs-buildings{suffix}", header, cells), *notes]


# -- traffic and settings ---------------------------------------------------------------------
def _traffic(inputs: dict[str, Any], suffix: str) -> list[str]:
    traffic = inputs.get("traffic")
    if not traffic:
        return []
    periods = traffic["periods"]
    names = [p["name"] for p in periods]
    cells = []
    for f in traffic["flows"]:
        cells.append(
            [
                _td(str(f["flow"])),
                _td(_e(f["vehicle"])),
                _td(f"{f['speed_m_s']:.3g} m/s ({3.6 * f['speed_m_s']:.3g} km/h)", "nowrap"),
                *(_td(f"{r:g}", "num") for r in f["per_hour"]),
                *(_td(f"{n:.4g}", "num") for n in f["passages"]),
                _td(f"{f['passages_per_day']:.4g}", "num"),
            ]
        )
    header = ["flow", "vehicle", "speed"]
    header += [f"per hour, {_e(n)}" for n in names] + [f"passages, {_e(n)}" for n in names]
    header += ["passages per day"]
    spans = "; ".join(
        f"{_e(p['name'])} {p['start_hour']:g}–{p['end_hour']:g} h ({p['hours']:g} h)"
        for p in periods
    )
    default = " (the default periods)" if traffic.get("periods_default") else ""
    return [
        "<h3>Traffic</h3>",
        f"<p>Periods: {spans}{default}.</p>",
        *_table(f"inputs-traffic{suffix}", header, cells),
    ]


def _settings(inputs: dict[str, Any], suffix: str) -> list[str]:
    cells = []
    for section in ("analysis", "assessment"):
        for s in inputs[section]:
            value = s["value"]
            text = ", ".join(map(str, value)) if isinstance(value, list) else _g(value)
            cells.append(
                [
                    _td(_e(f"{section}.{s['key']}")),
                    _td(f"{text} {_e(s['unit'])}".rstrip()),
                    _td("default" if s["default"] else "given"),
                ]
            )
    header = ["setting", "value", "source"]
    return ["<h3>Settings</h3>", *_table(f"inputs-settings{suffix}", header, cells)]


def inputs_section(doc: dict[str, Any]) -> list[str]:
    """The Inputs section of the report: each scenario's ``inputs`` block as tables."""
    scenarios = doc["scenarios"]
    parts = [
        '<h2 id="inputs">Inputs</h2>',
        '<p class="note">What these results were computed for: the resolved scenario '
        "(scenario-N.resolved.toml beside this report, every default filled in) and what "
        "roadvib derived from it. In the ground table <b>bold</b> values are given in the "
        "scenario and the others derived from them (isotropic elasticity; c<sub>R</sub> the "
        "exact Rayleigh root); a setting marked “default” is not in the file.</p>",
    ]
    several = len(scenarios) > 1
    for sc in scenarios:
        inputs = sc.get("inputs")
        if several:
            parts.append(f"<h3>{_e(sc['title'])}</h3>")
        if inputs is None:
            parts.append(
                '<p class="note">This folder was written before results.json held its inputs: '
                f"see {_e(sc.get('resolved_scenario', 'the resolved scenario'))}.</p>"
            )
            continue
        suffix = f"-{sc['index']}"
        source = f"; file {_e(inputs['source'])}" if inputs.get("source") else ""
        parts.append(
            f"<p>roadvib {_e(inputs['roadvib_version'])}; scenario SHA-256 "
            f"<code>{_e(inputs['scenario_sha256'])}</code> (of the resolved scenario: the "
            f"same inputs give the same hash){source}.</p>"
        )
        for part in (_ground, _road, _vehicles, _receivers, _buildings, _traffic, _settings):
            lines = part(inputs, suffix)
            if several:  # the scenario's title is the h3: its parts one level down
                lines = [x.replace("<h3>", "<h4>").replace("</h3>", "</h4>") for x in lines]
            parts += lines
    return parts
