"""The hump designer end to end (``roadvib design``), on a reduced budget.

A small site (the paper case study's vehicle and receivers on a half-space, up to 50 Hz)
keeps the run to seconds; the checks are the issue's: the chosen design's scenario,
run by ``roadvib run``, reproduces the PPV in design.json (one code path, 1e-6); the chosen
design calms on re-evaluation and shakes no more than any feasible baseline; a seeded run
gives the same designs. The full example (300 candidates on the layered site) is the slow
test at the end.
"""

from __future__ import annotations

import json
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from roadvib.cli import main
from roadvib.design import calming, shapes, spec
from roadvib.vehicles import passenger_car

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _site(folder: Path) -> Path:
    doc = tomllib.loads((EXAMPLES / "paper_case_study.toml").read_text())
    doc["ground"] = {"method": "half_space", "halfspace": doc["ground"]["halfspace"]}
    doc["analysis"].update(sampling_rate=200.0, frequency_max=50.0, distance_line=[4.0])
    doc["outputs"] = {"time_histories": "none", "figures": []}
    path = folder / "site.toml"
    path.write_text(tomli_w.dumps(doc))
    return path


def _design(folder: Path, candidates: int = 48, seed: int = 3) -> Path:
    site = _site(folder)
    doc = {
        "schema_version": 1,
        "title": "test design",
        "site": site.name,
        "search": {
            "frame": "uk",
            "families": ["sinusoidal", "circular"],
            "candidates": candidates,
            "seed": seed,
        },
        # explicit thresholds: a feasible band wide enough for a 24-candidate search (the
        # default, calibrated on the Belgian hump, admits a thin set only)
        # and one car, no margin: the machinery, not the criterion, is tested here
        "calming": {
            "design_speed": 30 / 3.6,
            "comfortable_max": 3.6,
            "uncomfortable_min": 3.8,
            "min_margin": 0.0,
            "cars": [{"model": "passenger_car"}],
        },
    }
    path = folder / "design.toml"
    path.write_text(tomli_w.dumps(doc))
    return path


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("design")
    path = _design(folder)
    out = folder / "out"
    assert main(["design", str(path), "-o", str(out), "--quiet"]) == 0
    return folder, out, json.loads((out / "design.json").read_text())


def test_the_design_folder_holds_every_file(designed):
    _, out, doc = designed
    for name in (
        "design.json",
        "best_profile.csv",
        "construction_table.csv",
        "best_scenario.toml",
        "report.html",
        "figures/pareto.png",
    ):
        assert (out / name).is_file(), name
    assert len(doc["candidates"]) >= 40 and len(doc["baselines"]) == 5
    assert doc["best"] is not None and doc["pareto"]
    for k in range(len(doc["baselines"])):
        assert (out / f"baseline-{k}.toml").is_file()


def test_roadvib_run_of_the_chosen_and_baseline_scenarios_reproduces_their_ppv(designed):
    """One code path: the scenario written for a candidate gives its PPV to 1e-6 (the
    road is written to 17 digits and read back on the same grid)."""
    folder, out, doc = designed
    chosen = doc["candidates"][doc["best"]]
    checks = [("best_scenario.toml", chosen)]
    checks += [(f"baseline-{k}.toml", b) for k, b in enumerate(doc["baselines"]) if b["legal"]]
    for name, entry in checks[:3]:
        run_dir = folder / f"run-{name}"
        assert main(["run", str(out / name), "-o", str(run_dir), "--quiet"]) == 0
        result = json.loads((run_dir / "results.json").read_text())
        ppv = [r["ppv_m_s"] for r in result["scenarios"][0]["cases"][0]["receivers"]]
        np.testing.assert_allclose(ppv, entry["vibration"]["ppv_m_s"][0], rtol=1e-6)


def test_the_chosen_design_calms_and_shakes_no_more_than_a_feasible_baseline(designed):
    folder, out, doc = designed
    chosen = doc["candidates"][doc["best"]]
    assert chosen["legal"] and chosen["calming"]["feasible"]
    for b in doc["baselines"]:
        if b["feasible"]:
            assert chosen["objective"] <= b["objective"] * (1 + 1e-12), b["family"]
    # re-evaluate the calming of the chosen profile from its CSV (0.01 m)
    data = np.loadtxt(out / "best_profile.csv", delimiter=",", skiprows=1)
    from roadvib.profiles import Profile

    profile = Profile(data[:, 0], data[:, 1])
    design = spec.load(folder / "design.toml")
    car = passenger_car()
    seat = design.data["calming"]["cars"][0]["seat_position"]
    explicit = design.criterion.comfortable_max is not None
    reference = None if explicit else design.criterion.reference_curve(car, seat_position=seat)
    curve = calming.calming_curve(car, profile, design.criterion.speeds(), seat_position=seat)
    result = design.criterion.evaluate(curve, reference)
    # the CSV rounds z to 6 significant digits: the margin moves by far less than 1e-3
    assert result.margin == pytest.approx(chosen["calming"]["margin"], abs=1e-3)
    assert result.feasible or result.margin > -1e-3
    assert not shapes.violations(profile, design.frame)


def test_a_seeded_design_is_reproduced(designed, tmp_path):
    _, _, doc = designed
    path = _design(tmp_path)
    out = tmp_path / "again"
    assert main(["design", str(path), "-o", str(out), "--quiet"]) == 0
    again = json.loads((out / "design.json").read_text())
    assert again["best"] == doc["best"]
    assert [c["parameters"] for c in again["candidates"]] == [
        c["parameters"] for c in doc["candidates"]
    ]


def test_bad_design_files_exit_2_naming_the_key(tmp_path, capsys):
    path = _design(tmp_path)
    doc = tomllib.loads(path.read_text())
    doc["search"]["frame"] = "mars"
    path.write_text(tomli_w.dumps(doc))
    assert main(["design", str(path), "-o", str(tmp_path / "x")]) == 2
    assert "search.frame" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_the_example_design_is_legal_calms_both_cars_and_reruns(tmp_path):
    """examples/hump_design.toml, 320 candidates on the paper's layered site (6 min on a
    loaded 2-core machine): a design legal in the UK frame, calming both cars by the 5 %
    margin with their wheels on the road at V_d, whose scenario `roadvib run` reproduces
    to 1e-6."""
    out = tmp_path / "design"
    shutil.copy(EXAMPLES / "hump_design.toml", tmp_path / "hump_design.toml")
    shutil.copy(EXAMPLES / "paper_case_study.toml", tmp_path / "paper_case_study.toml")
    assert main(["design", str(tmp_path / "hump_design.toml"), "-o", str(out), "--quiet"]) == 0
    doc = json.loads((out / "design.json").read_text())
    assert doc["timing"]["set_up_s"] + doc["timing"]["candidates_s"] < 900.0
    chosen = doc["candidates"][doc["best"]]
    assert chosen["legal"] and not chosen["violations"]
    cars = chosen["calming"]["cars"]
    assert [c["vehicle"] for c in cars] == [
        "passenger car (assumed values)",
        "half car of published examples",
    ]
    for car in cars:
        for key in ("fast_margin", "slow_margin", "rising_margin"):
            assert car[key] >= 0.05, (car["vehicle"], key)
        assert car["contact_margin"] > 0
    run_dir = tmp_path / "run"
    assert main(["run", str(out / "best_scenario.toml"), "-o", str(run_dir), "--quiet"]) == 0
    result = json.loads((run_dir / "results.json").read_text())
    ppv = [r["ppv_m_s"] for r in result["scenarios"][0]["cases"][0]["receivers"]]
    np.testing.assert_allclose(ppv, chosen["vibration"]["ppv_m_s"][0], rtol=1e-6)


def test_the_example_design_calms_both_cars_on_reevaluation():
    """The cheap sample of the slow test: the example's chosen hump (a parabolic hump
    95.86 mm x 5.474 m, its parameters written here) judged again, outside the search, by
    the example's criterion: legal in the UK frame, each margin >= 5 % for both cars, wheels
    on the road at V_d (the margins' last digits move with the parameters' rounding: 1e-3)."""
    design = spec.load(EXAMPLES / "hump_design.toml")
    hump = shapes.FAMILIES["parabolic"].profile([0.095858, 5.4737], dx=design.site.base_profile.dx)
    assert not shapes.violations(hump, design.frame)
    for car in design.data["calming"]["cars"]:
        vehicle = calming.CARS[car["model"]][0]()
        seat = car["seat_position"]
        reference = design.criterion.reference_curve(vehicle, seat_position=seat)
        curve = calming.calming_curve(vehicle, hump, design.criterion.speeds(), seat_position=seat)
        result = design.criterion.evaluate(curve, reference)
        assert result.feasible and result.margin >= 0.05 + 1e-3, car["model"]
        assert result.contact_margin > 0
    # the reference is measured on the candidates' grid and the example's V_d is 30 km/h
    # exactly: judged as the Belgian baseline is (sinusoidal_hump on the site's step), it
    # meets (i) and (ii) for the default car to round-off (with V_d = 8.333 m/s, 0.0012 km/h
    # below the reference's 30 km/h, it missed by 6.4e-5)
    from roadvib import profiles

    dx = design.site.base_profile.dx
    assert design.criterion.reference.dx == pytest.approx(dx)
    car, seat = calming.CARS["passenger_car"][0](), 1.2
    baseline = profiles.sinusoidal_hump(0.12, 4.8, 0.0, dx=dx)
    curve = calming.calming_curve(car, baseline, design.criterion.speeds(), seat_position=seat)
    result = design.criterion.evaluate(
        curve, design.criterion.reference_curve(car, seat_position=seat)
    )
    assert min(result.fast_margin, result.slow_margin) >= -1e-12 and result.rising_margin > 0


@pytest.mark.slow
def test_dask_workers_give_the_serial_design(designed, tmp_path):
    """Judged on a local Dask cluster of two workers (each loads the design and builds its
    sites once), the design is the serial one, candidate for candidate (~1 min: the
    cluster's start and the workers' set-up)."""
    pytest.importorskip("dask.distributed")
    from roadvib.design.run import run_design

    _, _, doc = designed
    design = spec.load(_design(tmp_path))
    parallel = run_design(design, tmp_path / "parallel", workers=2).document
    assert [c["parameters"] for c in parallel["candidates"]] == [
        c["parameters"] for c in doc["candidates"]
    ]
    assert parallel["best"] == doc["best"]


def test_an_interrupted_design_resumes_with_the_candidates_it_had(designed, tmp_path, monkeypatch):
    """Interrupted after 20 candidates, a design leaves no output and its 20 judged
    candidates in the store; the rerun judges only the others and gives the uninterrupted
    design, candidate for candidate; the store is removed once the files are written."""
    from roadvib.design import optimise
    from roadvib.design.run import run_design

    _, _, doc = designed
    design = spec.load(_design(tmp_path))
    calls = {"n": 0, "stop": 20}
    judge = optimise.Evaluator.judge_vector

    def interrupted(self, family, x):
        calls["n"] += 1
        if calls["n"] > calls["stop"]:
            raise KeyboardInterrupt
        return judge(self, family, x)

    monkeypatch.setattr(optimise.Evaluator, "judge_vector", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_design(design, tmp_path / "resumed")
    assert not (tmp_path / "resumed").exists()  # nothing half-written
    assert len(list((tmp_path / ".resumed.candidates").glob("*.pkl"))) == 20
    calls.update(n=0, stop=10**9)
    resumed = run_design(design, tmp_path / "resumed").document
    assert calls["n"] == len(doc["candidates"]) - 20  # the stored 20 were not judged again
    assert [c["parameters"] for c in resumed["candidates"]] == [
        c["parameters"] for c in doc["candidates"]
    ]
    assert not (tmp_path / ".resumed.candidates").exists()


def test_a_custom_frame_crossing_offsets_and_another_reference_from_the_file(tmp_path):
    path = _design(tmp_path)
    doc = tomllib.loads(path.read_text())
    doc["search"].update(
        frame="custom",
        custom_frame={"height_max": 0.075, "length_min": 9.0, "max_slope": 1 / 13},
        crossings=[{"vehicle": 0, "below_design_speed": 15 / 3.6}],
    )
    doc["calming"] = {
        "design_speed": 30 / 3.6,
        "reference": {"family": "sinusoidal", "parameters": [0.10, 4.0], "design_speed": 25 / 3.6},
    }
    path.write_text(tomli_w.dumps(doc))
    design = spec.load(path)
    assert design.frame.height_max == 0.075 and design.frame.length_min == 9.0
    assert design.site.scenario.runs[0].speed == pytest.approx(15 / 3.6)  # 30 - 15 km/h
    assert design.criterion.reference.z.max() == pytest.approx(0.10)
    assert design.criterion.reference_speed == pytest.approx(25 / 3.6)
    assert shapes.violations(shapes.FAMILIES["sinusoidal"].profile([0.1, 4.0]), design.frame)


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda d: d["search"].update(frame="custom"), "search.custom_frame.height_max"),
        (
            lambda d: d["search"].update(crossings=[{"vehicle": 5, "below_design_speed": 1.0}]),
            "search.crossings[0].vehicle",
        ),
        (
            lambda d: d["search"].update(crossings=[{"vehicle": 0, "below_design_speed": 9.0}]),
            "search.crossings[0].below_design_speed",
        ),
        (lambda d: d["calming"].update(comfortable_max=3.0), "calming:"),
        (
            lambda d: d["calming"].update(cars=[{"model": "passenger_cars"}]),
            "calming.cars[0].model: must be one of",
        ),
        (
            lambda d: d["calming"].update(cars=[{"model": "passenger_car", "seat_positon": 1.2}]),
            "calming.cars[0].seat_positon: unknown key (did you mean 'seat_position'?)",
        ),
        (lambda d: d["calming"].update(min_margin=0.8), "calming.min_margin"),
        (lambda d: d["calming"].update(seat_position=1.2), "calming.seat_position: unknown key"),
        (
            lambda d: d["search"].update(frame="be", families=["sinusoidal", "circular"]),
            "search.families: frame 'be' allows no round_top hump, so no 'circular'",
        ),
    ],
)
def test_design_file_problems_name_their_key(tmp_path, capsys, edit, expected):
    path = _design(tmp_path)
    doc = tomllib.loads(path.read_text())
    doc["calming"].pop("uncomfortable_min", None) if expected == "calming:" else None
    edit(doc)
    path.write_text(tomli_w.dumps(doc))
    assert main(["design", str(path), "-o", str(tmp_path / "x")]) == 2
    assert expected in capsys.readouterr().err
