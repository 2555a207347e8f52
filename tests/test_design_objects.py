"""The hump designer from Python objects (issue 28, section 2): a design built in code with
its site a scenario object, run without any file on disk, gives the design that the same
design read from files gives (candidates, objectives, ranking, choice), and the designer's
public functions of more than three parameters take the rest by keyword."""

from __future__ import annotations

import inspect
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import tomli_w

import roadvib
from roadvib import scenario
from roadvib.design import DesignError, DesignResult, from_dict, load, optimise, outputs, run_design
from roadvib.design import summary as design_summary

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

SEARCH = {"frame": "uk", "families": ["sinusoidal"], "candidates": 10, "seed": 2}
CALMING = {
    "design_speed": 30 / 3.6,
    # a feasible band that a 10-candidate search finds (a 70 mm x 3.7 m sinusoid gives
    # 2.66 m/s² at 30 km/h and 3.09 at 40 km/h)
    "comfortable_max": 2.8,
    "uncomfortable_min": 3.0,
    "min_margin": 0.0,
    "cars": [{"model": "passenger_car"}],
}


def _site_data() -> dict:
    """test_design's small site (the paper's vehicle and receivers on a half-space, 50 Hz)."""
    import tomllib

    doc = tomllib.loads((EXAMPLES / "paper_case_study.toml").read_text())
    doc["ground"] = {"method": "half_space", "halfspace": doc["ground"]["halfspace"]}
    doc["analysis"].update(sampling_rate=200.0, frequency_max=50.0, distance_line=[4.0])
    doc["outputs"] = {"time_histories": "none", "figures": []}
    return doc


def _design_data(**site) -> dict:
    return {"schema_version": 1, "title": "objects", **site, "search": SEARCH, "calming": CALMING}


@pytest.fixture(scope="module")
def both(tmp_path_factory):
    """The design run from files (with its folder) and from objects (no file at all)."""
    folder = tmp_path_factory.mktemp("objects")
    (folder / "site.toml").write_text(tomli_w.dumps(_site_data()))
    (folder / "design.toml").write_text(tomli_w.dumps(_design_data(site="site.toml")))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", roadvib.RoadvibWarning)
        from_files = run_design(load(folder / "design.toml"), folder / "out", report=False)
        site = scenario.from_dict(_site_data())
        from_objects = run_design(from_dict(_design_data(), site=site))
    return folder, from_files, from_objects


def test_a_design_from_objects_is_the_design_from_files(both):
    folder, files, objects = both
    assert isinstance(objects, DesignResult) and objects.output is None
    assert files.output == folder / "out" and (folder / "out" / "design.json").is_file()
    assert not (folder / "out" / "report.html").exists()  # report=False
    assert len(objects.candidates) == len(files.candidates) >= 8
    assert [c.parameters for c in objects.candidates] == [c.parameters for c in files.candidates]
    # the same site operator and the same code: equal to round-off
    np.testing.assert_allclose(
        [c.objective for c in objects.candidates],
        [c.objective for c in files.candidates],
        rtol=1e-12,
    )
    for a, b in zip(objects.candidates, files.candidates, strict=True):
        if a.legal:
            np.testing.assert_allclose(a.vibration.ppv, b.vibration.ppv, rtol=1e-12)
    assert [c.index for c in objects.ranking()] == [c.index for c in files.ranking()]
    assert [c.index for c in objects.front] == [c.index for c in files.front]
    assert objects.best is not None and files.best is not None  # a choice to compare
    assert objects.best.index == files.best.index
    assert objects.answer == files.answer
    # the document design.json holds, from objects: the same candidates, no file named
    written = json.loads((folder / "out" / "design.json").read_text())
    assert objects.document["candidates"] == written["candidates"]
    assert objects.document["source"] is None and objects.document["site"]["file"] is None


def test_the_ranking_is_deb_order(both):
    _, _, objects = both
    ranked = objects.ranking()
    feasible = [c for c in ranked if c.feasible]
    assert ranked[: len(feasible)] == feasible  # every feasible one first
    assert [c.objective for c in feasible] == sorted(c.objective for c in feasible)
    assert ranked[0] is objects.best


def test_a_result_from_objects_writes_its_folder_later(both, tmp_path):
    _, files, objects = both
    written = objects.write(tmp_path / "later", report=False)
    assert written.output == tmp_path / "later"
    doc = json.loads((tmp_path / "later" / "design.json").read_text())
    assert doc["candidates"] == files.document["candidates"]
    assert (tmp_path / "later" / "baseline-0.toml").is_file()


def test_a_site_as_data_or_path_and_the_site_given_twice(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", roadvib.RoadvibWarning)
        from_data = from_dict(_design_data(), site=_site_data())
        assert from_data.site.scenario.source is None
        (tmp_path / "site.toml").write_text(tomli_w.dumps(_site_data()))
        from_path = from_dict(_design_data(), site=tmp_path / "site.toml")
        assert from_path.site.scenario.source == tmp_path / "site.toml"
        # crossings from V_d on a scenario object: its vehicle's speed set, the object kept
        site = scenario.from_dict(_site_data())
        data = _design_data()
        data["search"] = {**SEARCH, "crossings": [{"vehicle": 0, "below_design_speed": 1.0}]}
        crossed = from_dict(data, site=site)
    assert crossed.site.scenario.runs[0].speed == pytest.approx(30 / 3.6 - 1.0, rel=1e-12)
    assert site.runs[0].speed == 8.0
    with pytest.raises(DesignError, match="site: given twice"):
        from_dict(_design_data(site="site.toml"), site=site)
    with pytest.raises(DesignError, match="site"):
        from_dict(_design_data())  # neither


def test_the_designers_public_functions_take_the_rest_by_keyword():
    for func, positional in (
        (run_design, ["design", "output"]),
        (optimise.search_family, ["evaluator", "family"]),
        (outputs.design_document, ["design"]),
        (outputs.write_design, ["folder", "design"]),
        (design_summary.construction_table, ["profile_x", "profile_z"]),
        (from_dict, ["data", "source"]),
    ):
        params = inspect.signature(func).parameters.values()
        kinds = [p.name for p in params if p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD]
        assert kinds == positional, func.__name__


@pytest.mark.slow
def test_dask_workers_judge_a_design_from_objects(both):
    """No file to load on the workers: the design object is scattered to them (~1 min:
    the cluster's start and each worker's site)."""
    pytest.importorskip("dask.distributed")
    _, _, objects = both
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", roadvib.RoadvibWarning)
        parallel = run_design(objects.design, workers=2)
    assert [c.parameters for c in parallel.candidates] == [c.parameters for c in objects.candidates]
    assert parallel.best.index == objects.best.index
