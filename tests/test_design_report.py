"""What the designer says (issue 27, section 3): the build sentence, the construction table,
the baselines, the best designs, the criterion, the report drawn from design.json alone,
and the tooling (progress bar, ``check`` of a design file, ``report DIR``, "invalid
design", did-you-mean for frames, the km/h warning).

One small design (16 candidates of two families on the half-space site of
``tests/test_design.py``, ~10 s with its calming band) serves the end-to-end checks; the
sentence and the tables are also checked on hand-made documents whose numbers are known.
"""

from __future__ import annotations

import contextlib
import html
import io
import json
import math
import re
import shutil
import tomllib
from typing import ClassVar

import numpy as np
import pytest
import tomli_w

from roadvib import InputWarning, progress
from roadvib.cli import main
from roadvib.design import FRAMES, calming, figures, outputs, shapes, spec, summary
from roadvib.design.optimise import Evaluator
from roadvib.profiles import Profile
from roadvib.report.figures import pyplot
from tests.test_design import _design


class _Bar:
    """A stand-in for the tqdm bar: the total it was given and the updates it got."""

    made: ClassVar[list] = []

    def __init__(self, *args, total=None, **kwargs):
        self.total, self.updates = total, 0
        _Bar.made.append(self)

    def update(self, n=1):
        self.updates += n

    def close(self):
        pass


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """A design of 16 candidates with a stated width, run by ``roadvib design`` (stdout
    kept, the progress bar recorded)."""
    folder = tmp_path_factory.mktemp("small")
    path = _design(folder, candidates=16)
    doc = tomllib.loads(path.read_text())
    doc["construction"] = {"width": 6.5}
    path.write_text(tomli_w.dumps(doc))
    out = folder / "out"
    stdout = io.StringIO()
    _Bar.made.clear()
    with pytest.MonkeyPatch.context() as mp, contextlib.redirect_stdout(stdout):
        mp.setattr(progress, "bar", _Bar)
        assert main(["design", str(path), "-o", str(out)]) == 0
    bars = list(_Bar.made)
    return folder, out, json.loads((out / "design.json").read_text()), stdout.getvalue(), bars


# -- the answer ---------------------------------------------------------------------------
def _entry(family, parameters, height, length, slope, margin, ppv, ratio, feasible=True):
    return {
        "family": family,
        "parameters": parameters,
        "geometry": {"height": height, "length": length, "max_slope": slope},
        "legal": True,
        "violations": [],
        "feasible": feasible,
        "objective": ppv,
        "calming": {"margin": margin, "feasible": feasible},
        "vibration": {
            "runs": ["heavy_vehicle @ 8 m/s"],
            "ppv_m_s": [[ppv, 0.5 * ppv]],
            "ratios": [[{"DIN 4150-3": ratio}, {"DIN 4150-3": 0.5 * ratio}]],
        },
    }


def _document(best, baselines, cars=("passenger_car",)):
    return {
        "candidates": [best],
        "best": 0 if best is not None else None,
        "baselines": baselines,
        "site": {"centre_m": 21.8, "receivers": [{"name": "3 m", "distance_m": 3.0}] * 2},
        "calming": {"cars": [{"model": m} for m in cars]},
        "frame": {"name": "uk"},
    }


def test_the_sentence_of_the_issue_is_written_from_a_document():
    """The issue's example, rebuilt from its numbers: the table 92 mm x 8.08 m with
    2.86 m half-cosine ramps and a 2.36 m top (2 x 2.859 + 2.36 = 8.078 m), 0.523 mm/s
    against the trapezoidal hump's 2.11 mm/s: 20 log10(0.523 / 2.11) = -12.1 dB."""
    best = _entry(
        "table",
        {
            "height": 0.09222,
            "ramp_length": 2.859,
            "plateau_length": 2.36,
            "ramp_shape": "cosine",
            "fillet_radius": 0.0,
        },
        0.09222,
        8.078,
        0.0507,
        0.002,
        0.523e-3,
        0.10,
    )
    trapezoid = _entry(
        "baseline:paper's trapezoidal hump, 70 mm x 3.6 m",
        {},
        0.07,
        3.6,
        0.07,
        -0.05,
        2.11e-3,
        0.4,
        feasible=False,
    )
    assert summary.build_sentence(_document(best, [trapezoid])) == (
        "Build: flat-top table, 92 mm high, 8.08 m long (2.86 m half-cosine ramps, 2.36 m "
        "top), centred at x = 21.8 m. Worst PPV 0.523 mm/s at 3 m from the wheel line "
        "(DIN 4150-3 ratio 0.10) against 2.11 mm/s for the paper's trapezoidal hump, "
        "70 mm x 3.6 m (-12.1 dB; it does not calm). Calms the passenger car with a 0.2 % "
        "margin."
    )


def test_the_sentence_compares_with_the_quietest_calming_baseline_and_names_every_car():
    best = _entry(
        "parabolic", {"height": 0.0959, "length": 5.474}, 0.0959, 5.474, 0.070, 0.082, 1.77e-3, 0.35
    )
    quiet = _entry("baseline:quiet", {}, 0.07, 3.6, 0.05, -0.2, 0.80e-3, 0.2, feasible=False)
    calm = _entry("baseline:calm", {}, 0.07, 3.6, 0.05, 0.1, 2.0e-3, 0.4)
    loud = _entry("baseline:loud", {}, 0.07, 3.6, 0.05, 0.1, 3.0e-3, 0.6)
    text = summary.build_sentence(
        _document(best, [quiet, loud, calm], ("passenger_car", "literature_half_car"))
    )
    # the quietest of those that calm, not the quietest of all
    assert f"against 2 mm/s for the calm ({20 * math.log10(1.77 / 2.0):+.1f} dB)" in text
    assert "parabolic profile, steepest slope 1:14.3" in text
    assert text.endswith(
        "Calms the passenger car and the half car of published examples with an 8.2 % margin."
    )
    # none calms: the quietest legal one, said not to calm
    text = summary.build_sentence(
        _document(
            best,
            [
                quiet,
                _entry("baseline:loud", {}, 0.07, 3.6, 0.05, -0.1, 3.0e-3, 0.6, feasible=False),
            ],
        )
    )
    assert "against 0.8 mm/s for the quiet (+6.9 dB; it does not calm)" in text


def test_without_a_feasible_design_the_sentence_says_why():
    doc = _document(None, [])
    doc["candidates"] = [
        {"legal": True, "calming": {"feasible": False}},
        {"legal": False, "calming": {"feasible": True}},
    ]
    text = summary.build_sentence(doc)
    assert text.startswith("No design to build: none of the 2 candidates")
    assert "(1 legal, 1 calming the passenger car)" in text


@pytest.mark.parametrize(
    ("family", "params", "expected"),
    [
        (
            "table",
            [0.08, 3.0, 1.2, "linear", 0.5],
            "1.20 m straight ramps rounded with 0.50 m fillets, 3.00 m top",
        ),
        ("table", [0.08, 3.0, 1.2, "smoothstep", 0.5], "1.20 m S-shaped ramps, 3.00 m top"),
        ("circular", [0.075, 3.7], "circular arc of radius 22.9 m"),  # (3.7²/4 + h²)/(2h)
        ("sin_power", [0.08, 4.0, 1.5], "sine to the power 1.50"),
        ("asymmetric", [0.08, 1.0, 2.5], "1.00 m half-cosine ramp up, 2.50 m ramp down"),
        ("bspline", [0.08, 4.0, *[0.5] * 10], "free form on 10 control heights"),
    ],
)
def test_each_family_is_said_in_words_and_units(family, params, expected):
    profile = shapes.FAMILIES[family].profile(params)
    entry = {
        "family": family,
        "parameters": dict(zip(shapes.FAMILIES[family].parameters, params, strict=True)),
        "geometry": shapes.geometry(profile),
    }
    assert summary.shape_details(entry).startswith(expected)


def test_the_terminal_design_json_and_report_give_the_same_answer(small):
    _, out, doc, stdout, _ = small
    answer = summary.build_sentence(doc)
    assert doc["answer"] == answer
    assert answer in stdout.splitlines()
    assert "chosen: candidate" not in stdout
    page = (out / "report.html").read_text()
    assert f"<p class='answer'>{html.escape(answer)}</p>" in page
    assert page.index(html.escape(answer)) < page.index("<h2>")  # at the top
    # its numbers, computed here from the entries
    best = doc["candidates"][doc["best"]]
    ppv = np.asarray(best["vibration"]["ppv_m_s"])
    i, k = np.unravel_index(np.argmax(ppv), ppv.shape)
    assert f"{1e3 * best['geometry']['height']:.0f} mm high" in answer
    assert f"Worst PPV {1e3 * ppv.max():.3g} mm/s at 3 m from the wheel line" in answer
    ratio = best["vibration"]["limit_ratio"][i][k]  # the site judges DIN 4150-3 only
    assert f"(DIN 4150-3 ratio {ratio:.2f})" in answer
    assert f"with a {100 * best['calming']['margin']:.1f} % margin" in answer.replace(
        "with an ", "with a "
    )


# -- construction ------------------------------------------------------------------------
def test_the_construction_table_runs_from_start_to_end_in_whole_millimetres():
    """A sinusoid 92 mm x 8.08 m sampled at 0.01 m: stations 0, 0.25, ..., 8.00 and the
    end 8.08 m; heights H sin²(π s/L) rounded to the mm (the closed form, not the grid:
    linear interpolation on 0.01 m is within 0.01 mm of it here)."""
    height, length = 0.092, 8.08
    profile = shapes.FAMILIES["sinusoidal"].profile([height, length], dx=0.01)
    table = summary.construction_table(profile.x, profile.z, datum=17.76, step=0.25)
    stations = np.asarray(table["stations_m"])
    np.testing.assert_allclose(stations, np.r_[0.25 * np.arange(33), 8.08], atol=1e-9)
    np.testing.assert_allclose(table["road_x_m"], 17.76 + stations, atol=1e-9)
    expected = np.round(1e3 * height * np.sin(np.pi * stations / length) ** 2)
    assert table["heights_mm"] == [int(h) for h in expected]
    assert table["heights_mm"][0] == table["heights_mm"][-1] == 0
    assert all(isinstance(h, int) for h in table["heights_mm"])
    # a length on the step's grid is not repeated
    grid = shapes.FAMILIES["sinusoidal"].profile([0.05, 4.0], dx=0.01)
    assert summary.construction_table(grid.x, grid.z, datum=0.0, step=0.25)["stations_m"][-2:] == [
        3.75,
        4.0,
    ]


def test_the_csv_and_report_state_datum_width_and_tolerance(small):
    _, out, doc, _, _ = small
    table = doc["construction"]
    text = (out / "construction_table.csv").read_text()
    header = [line for line in text.splitlines() if line.startswith("#")]
    assert any(
        f"station 0 (the hump's start) at road x = {table['datum_road_x_m']:.3f} m" in h
        for h in header
    )
    assert any(
        "width across the road: 6.5 m across the road (construction.width" in h for h in header
    )
    assert any(
        "tolerance: the 'uk' frame's text" in h and "states no construction tolerance" in h
        for h in header
    )
    rows = np.loadtxt(out / "construction_table.csv", delimiter=",", skiprows=len(header) + 1)
    best = doc["candidates"][doc["best"]]
    length = best["geometry"]["length"]
    assert rows[0, 0] == 0.0 and rows[-1, 0] == pytest.approx(length, abs=0.005)
    assert rows[0, 2] == rows[-1, 2] == 0
    # the hump is centred on search.centre: station 0 half its length before it (on the
    # road's 0.01 m grid)
    assert table["datum_road_x_m"] + 0.5 * length == pytest.approx(21.8, abs=0.01)
    # the heights are the road's: road-best.csv (17 digits) at each station's road x
    road = np.loadtxt(out / "road-best.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(
        rows[:, 2], np.round(1e3 * np.interp(rows[:, 1], road[:, 0], road[:, 1]))
    )
    page = (out / "report.html").read_text()
    assert "<h2>Construction table</h2>" in page and "6.5 m across the road" in page


def test_the_width_and_tolerance_say_where_they_come_from(tmp_path):
    path = _design(tmp_path)
    design = spec.load(path)
    width, text = outputs._width(design)
    assert width is None
    assert text.startswith("not stated: the site scenario gives no road width and the 'uk'")
    assert "no width is set" in text and "y = 0 m" in text and "construction.width" in text
    assert "states no construction tolerance" in outputs._tolerance(FRAMES["uk"])
    assert "tolérance de ± 5%" in outputs._tolerance(FRAMES["be"])


def test_the_legal_height_band_is_the_frames_limits():
    """A sinusoid in the UK frame is legal from 25 to 100 mm (its slope 0.04 never meets
    the 6 mm face); a straight-ramped table on a bus route (ramps 0.9 m, 1:13) up to
    0.9/13 = 69.2 mm, below the 75 mm height limit. Bisection to 1e-4 of the height."""
    hump = shapes.FAMILIES["sinusoidal"].profile([0.06, 5.0])
    low, high = outputs._legal_height_band(hump, FRAMES["uk"])
    assert low == pytest.approx(0.025, abs=1e-5) and high == pytest.approx(0.100, abs=1e-5)
    table = shapes.FAMILIES["table"].profile([0.05, 7.5, 0.9, "linear", 0.0])
    low, high = outputs._legal_height_band(table, FRAMES["uk_bus_route"])
    assert low == pytest.approx(0.025, abs=1e-5)
    assert high == pytest.approx(0.9 / 13, abs=1e-5)


def test_the_calming_band_is_judged_again_at_its_edges(small):
    """The heights between which the chosen hump still calms: just inside each edge the
    car's margins are >= 0, 1 % beyond it they are not (judged here, not by the design)."""
    folder, _, doc, _, _ = small
    design = spec.load(folder / "design.toml")
    evaluator = Evaluator(design)
    best = doc["candidates"][doc["best"]]
    band = doc["construction"]["calming_height_band_m"]
    height = best["geometry"]["height"]
    assert band[0] < height < band[1]
    x, z = np.asarray(best["profile"]["x_m"]), np.asarray(best["profile"]["z_m"])
    criterion = design.criterion

    def margin(h):
        car, seat = evaluator.cars[0]
        curve = calming.calming_curve(
            car, Profile(x, z * h / height), evaluator.speeds, seat_position=seat
        )
        result = criterion.evaluate(curve, evaluator.reference_curves[0])
        return min(result.margin, result.contact_margin)

    for edge, sign in ((band[0], -1), (band[1], 1)):
        if abs(edge / height - 1) >= 0.3 - 1e-9:  # the searched range's end: at least
            continue
        assert margin(edge) >= 0
        assert margin(edge * (1 + sign * 0.01)) < 0


# -- baselines, top designs, criterion ---------------------------------------------------
def test_every_baseline_is_listed_with_its_ppv_db_and_margin(small):
    _, out, doc, _, _ = small
    best_ppv = np.max(doc["candidates"][doc["best"]]["vibration"]["ppv_m_s"])
    rows = summary.baseline_rows(doc)
    assert [r["name"] for r in rows] == [
        b["family"].removeprefix("baseline:") for b in doc["baselines"]
    ]
    page = (out / "report.html").read_text()
    for row, b in zip(rows, doc["baselines"], strict=True):
        assert html.escape(row["name"]) in page
        assert row["margin"] == b["calming"]["margin"]
        if b["legal"]:
            ppv = np.max(b["vibration"]["ppv_m_s"])
            assert row["db"] == pytest.approx(20 * np.log10(best_ppv / ppv))
            assert f"{row['db']:+.1f} dB" in page
        else:
            assert row["ppv_m_s"] is None and "no: height" in page  # the Belgian 120 mm


def test_the_top_designs_are_feasible_distinct_and_ordered(small):
    _, out, doc, _, _ = small
    top = summary.top_designs(doc, 10)
    assert 1 <= len(top) <= 10 and top[0]["index"] == doc["best"]
    assert [t["objective"] for t in top] == sorted(t["objective"] for t in top)
    for t in top:
        assert doc["candidates"][t["index"]]["feasible"]
    page = (out / "report.html").read_text()
    assert "<h2>Other designs that calm</h2>" in page
    # hand-made: near duplicates of one family collapse, another family's stay
    base = _entry("parabolic", {"height": 0.09, "length": 5.0}, 0.09, 5.0, 0.07, 0.1, 1e-3, 0.2)
    twin = dict(
        base, geometry={"height": 0.0905, "length": 5.02, "max_slope": 0.07}, objective=1.01e-3
    )
    other = dict(base, family="sinusoidal", objective=1.02e-3)
    doc = _document(base, [])
    doc["candidates"] = [dict(c, index=k) for k, c in enumerate([base, twin, other])]
    assert [t["index"] for t in summary.top_designs(doc)] == [0, 2]


def test_the_criterion_is_a_paragraph_of_the_report(small):
    _, out, doc, _, _ = small
    text = summary.criterion_text(doc)
    for words in (
        "V_d = 30 km/h",
        "(i) from V_d + 10 km/h (40 km/h)",
        "(ii)",
        "(iii)",
        "wheels must keep the road",
        "relative margin",
        "given in the design file",
        "3.6 and 3.8 m/s2",
    ):
        assert words in text, words
    assert html.escape(text) in (out / "report.html").read_text()


# -- the report --------------------------------------------------------------------------
def test_the_report_headings_are_words_and_its_figures_are_there(small):
    _, out, _, _, _ = small
    page = (out / "report.html").read_text()
    headings = re.findall(r"<h2>(.*?)</h2>", page)
    assert "The hump to build" in headings and len(headings) >= 8
    for h in headings:
        assert "_" not in h and " " in h, h
    for stem in ("drawing", "calming", "vibration", "pareto", "profiles"):
        assert (out / "figures" / f"{stem}.png").is_file()


def _texts_inside(fig) -> None:
    """Everything ``fig`` draws (tick labels, titles, legend) lies inside the figure: its
    tight bounding box, of the drawn artists, within the figure's (1/100 inch)."""
    fig.canvas.draw()
    tight = fig.get_tightbbox(fig.canvas.get_renderer())
    width, height = fig.get_size_inches()
    assert tight.x0 >= -0.01 and tight.y0 >= -0.01, tight
    assert tight.x1 <= width + 0.01 and tight.y1 <= height + 0.01, tight


def test_the_figures_start_where_their_data_start_and_cut_no_text(small):
    _, _, doc, _, _ = small
    plt = pyplot()
    best = doc["candidates"][doc["best"]]
    length = best["profile"]["x_m"][-1]
    speeds = 3.6 * np.asarray(best["calming"]["cars"][0]["speeds_m_s"])
    checks = {
        "drawing": lambda ax: (
            ax.get_xlim()[0] >= -0.07 * length and (ax.get_xlim()[1] <= 1.07 * length)
        ),
        "profiles": lambda ax: ax.get_xlim()[0] == 0.0 and ax.get_ylim()[0] == 0.0,
        "calming": lambda ax: np.allclose(ax.get_xlim(), (speeds[0], speeds[-1])),
        "vibration": lambda ax: ax.get_xlim()[0] == 0.0,
        "pareto": lambda ax: True,
    }
    for name, check in checks.items():
        fig = getattr(figures, name)(plt, doc)
        try:
            assert check(fig.axes[0]), name
            _texts_inside(fig)
        finally:
            plt.close(fig)


def test_roadvib_report_rebuilds_a_design_folder(small, tmp_path, capsys):
    _, out, doc, _, _ = small
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    (copy / "report.html").unlink()
    shutil.rmtree(copy / "figures")
    assert main(["report", str(copy)]) == 0
    assert "report:" in capsys.readouterr().out
    page = (copy / "report.html").read_text()
    assert html.escape(doc["answer"]) in page and (copy / "figures" / "drawing.png").is_file()
    # a design.json of another schema: said, exit 2, the report left as it was
    old = dict(doc, schema="roadvib-design/1")
    (copy / "design.json").write_text(json.dumps(old))
    assert main(["report", str(copy)]) == 2
    assert "run roadvib design again" in capsys.readouterr().err
    assert (copy / "report.html").read_text() == page


# -- tooling -----------------------------------------------------------------------------
def test_the_progress_bar_counts_every_hump_judged(small):
    """Its total is the baselines and the search's evaluations as differential evolution
    spends the budget (16: 2 families x popsize 4 x 2 parameters x 1 generation), known
    before the search; every judged hump advances it once."""
    _, _, doc, _, bars = small
    (bar,) = bars
    assert bar.total == 5 + 16 == bar.updates
    assert (
        bar.total == len(doc["baselines"]) + len(doc["candidates"]) + doc["timing"]["unbuildable"]
    )


def test_check_of_a_design_file_prints_its_plan_and_the_sites_problems(tmp_path, capsys):
    path = _design(tmp_path, candidates=16)
    site = tomllib.loads((tmp_path / "site.toml").read_text())
    site["vehicles"][0]["speed"] = 30.0  # 108 km/h over the site's humps: a warning
    (tmp_path / "site.toml").write_text(tomli_w.dumps(site))
    assert main(["check", str(path)]) == 0
    captured = capsys.readouterr()
    out = captured.out
    for words in (
        "frame: uk, Highways (Road Humps) Regulations 1999: height 25-100 mm",
        "sinusoidal (sinusoidal hump): 8 candidates",
        "circular (round-top hump)",
        "budget: search.candidates = 16, 8 per family; 16 candidates and 5 baselines",
        "calming: V_d = 8.333 m/s (30 km/h)",
    ):
        assert words in out, words
    match = re.search(r"estimated time: about (\d+) s .*then ([\d.]+) s a candidate.* x 21;", out)
    assert match, out
    assert "! site.vehicles[0].speed: 30 m/s is 108 km/h" in captured.err


def test_an_invalid_design_is_said_so_with_a_did_you_mean_for_its_frame(tmp_path, capsys):
    path = _design(tmp_path)
    doc = tomllib.loads(path.read_text())
    doc["search"]["frame"] = "UK"
    path.write_text(tomli_w.dumps(doc))
    for command in (["check", str(path)], ["design", str(path), "-o", str(tmp_path / "x")]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert err.startswith("roadvib: invalid design: ")
        assert "search.frame: must be one of" in err and "(did you mean 'uk'?)" in err


def test_a_design_speed_in_km_h_warns(tmp_path, capsys):
    path = _design(tmp_path)
    doc = tomllib.loads(path.read_text())
    doc["calming"]["design_speed"] = 30.0
    path.write_text(tomli_w.dumps(doc))
    with pytest.warns(InputWarning, match=r"30 m/s is 108 km/h.*did you mean 30/3.6 = 8.333"):
        design = spec.load(path)
    assert design.warnings[0].startswith("calming.design_speed: 30 m/s is 108 km/h")
    # a speed above the roads the frame's humps are for (UK: 30 mph = 13.4 m/s)
    doc["calming"]["design_speed"] = 15.0
    path.write_text(tomli_w.dumps(doc))
    with pytest.warns(InputWarning, match=r"above the 13.41 m/s \(48 km/h\)"):
        spec.load(path)


def test_the_sites_problems_are_prefixed_site(tmp_path):
    path = _design(tmp_path)
    site = tomllib.loads((tmp_path / "site.toml").read_text())
    site["road"]["length"] = -4.0
    (tmp_path / "site.toml").write_text(tomli_w.dumps(site))
    with pytest.raises(spec.DesignError) as caught:
        spec.load(path)
    assert caught.value.problems[0].startswith("site.road.length: must be > 0")
    assert "site = " in str(caught.value)
