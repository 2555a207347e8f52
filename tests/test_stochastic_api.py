"""The expected passage as a library call (issue 28, section 2): keyword-only arguments
with a deprecation path for the old positional call, and one call from a scenario object
(:func:`roadvib.runner.expected_passage_for`) that answers what ``run_scenario``'s spectral
path answers."""

from __future__ import annotations

import inspect
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import roadvib
from roadvib import profiles, runner, scenario, vehicles
from roadvib.ground import FarField, Material
from roadvib.loads import window
from roadvib.stochastic import RoughnessPSD, expected_passage

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SOIL = Material.from_velocities(150.0, 300.0, 1800.0, loss_factor=0.05)


@pytest.fixture(scope="module")
def small():
    """The bus on class C over a far-field site, one receiver, 10 Hz: a passage in a second."""
    vehicle = vehicles.city_bus()
    full = vehicle.axle_loads(profiles.flat(40.0, 0.02), 8.33, sampling_rate=40.0)
    loads, taper = window(full, 5.0, 35.0, 6.0, return_taper=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", roadvib.RoadvibWarning)
        site = FarField(SOIL).site(loads, [[20.0, 4.0]], frequency_max=10.0)
    psd = RoughnessPSD.iso8608("C", 40.0, 0.02, contact_length=0.2)
    return site, loads, taper, vehicle, psd


def test_expected_passage_takes_site_and_loads_by_position_the_rest_by_keyword():
    params = inspect.signature(expected_passage).parameters
    kinds = {name: p.kind for name, p in params.items()}
    assert [n for n, k in kinds.items() if k is inspect.Parameter.POSITIONAL_OR_KEYWORD] == [
        "site",
        "loads",
    ]
    assert all(
        kinds[n] is inspect.Parameter.KEYWORD_ONLY
        for n in ("taper", "vehicle", "psd", "mean_motion", "band_high", "n_full", "derived")
    )


def test_the_old_positional_call_warns_and_gives_the_keyword_numbers(small):
    site, loads, taper, vehicle, psd = small
    mean = site.response(loads)
    new = expected_passage(
        site, loads, taper=taper, vehicle=vehicle, psd=psd, mean_motion=mean, band_high=10.0
    )
    with pytest.warns(FutureWarning, match=r"taper=taper, vehicle=vehicle, psd=psd"):
        old = expected_passage(site, loads, taper, vehicle, psd, mean, band_high=10.0)
    np.testing.assert_array_equal(old.velocity_esd, new.velocity_esd)
    assert old.ppv[0]["mean"] == new.ppv[0]["mean"]
    # mean_motion defaults to site.response(loads): the same numbers without it
    default = expected_passage(site, loads, taper=taper, vehicle=vehicle, psd=psd, band_high=10.0)
    np.testing.assert_array_equal(default.velocity_esd, new.velocity_esd)
    with pytest.raises(TypeError, match="multiple values for taper"):
        expected_passage(site, loads, taper, taper=taper, vehicle=vehicle, psd=psd)
    with pytest.raises(TypeError, match="2 positional"):
        expected_passage(site, loads, taper, vehicle, psd, mean, 10.0)


def _agree(one, case) -> None:
    """The statistics of the one-call path equal the runner's case to 1e-10 relative."""
    ran = case.statistics
    for a, b in (
        (one.velocity_esd, ran.velocity_esd),
        (one.velocity_std, ran.velocity_std),
        (one.vdv_wb, ran.vdv_wb),
        (one.peak_displacement, ran.peak_displacement),
    ):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * np.abs(b).max())
    got, want = one.receiver_metrics(), case.metrics
    np.testing.assert_allclose(got["ppv_m_s"], want["ppv_m_s"], rtol=1e-10)
    np.testing.assert_allclose(got["band_level_db"], want["band_level_db"], rtol=1e-10)
    assert [p["p95"] for p in one.ppv] == pytest.approx([p["p95"] for p in ran.ppv], rel=1e-10)
    assert [p["mean"] for p in one.extra_ppv] == pytest.approx(
        [p["mean"] for p in ran.extra_ppv], rel=1e-10
    )


def test_the_one_call_path_equals_the_runners_spectral_case_on_a_reduced_example():
    """examples/rough_road_spectral.toml at 10 Hz, one receiver: expected_passage_for(sc)
    against the statistics run_scenario stores (1e-10 relative; two paths of ours for one
    question; the site rebuilt in between, so a second Green's table gives them too)."""
    data = tomllib.loads((EXAMPLES / "rough_road_spectral.toml").read_text())
    data["analysis"].update(sampling_rate=25.0, frequency_max=10.0)
    data["receivers"] = data["receivers"][:1]
    data["outputs"] = {"time_histories": "none", "figures": []}
    sc = scenario.from_dict(data, EXAMPLES / "rough_road_spectral.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", roadvib.RoadvibWarning)
        (case,) = runner.run_scenario(sc)
        runner.SITES.clear()
        one = runner.expected_passage_for(sc)
        by_label = runner.expected_passage_for(sc, road="road", run=sc.runs[0].label)
    _agree(one, case)
    np.testing.assert_array_equal(by_label.velocity_esd, one.velocity_esd)


@pytest.mark.slow
def test_the_one_call_path_equals_the_runners_spectral_case_on_the_example():
    """examples/rough_road_spectral.toml as written (two receivers, 50 Hz; 10-25 s)."""
    sc = roadvib.load_scenario(EXAMPLES / "rough_road_spectral.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", roadvib.RoadvibWarning)
        (case,) = runner.run_scenario(sc)
        one = runner.expected_passage_for(sc)
    _agree(one, case)


def test_the_one_call_path_names_what_it_cannot_do():
    sc = roadvib.load_scenario(EXAMPLES / "rough_road_spectral.toml")
    with pytest.raises(ValueError, match="road 'nope' is not in the scenario: road"):
        runner.expected_passage_for(sc, road="nope")
    with pytest.raises(ValueError, match="run 3 is not in the scenario's 1 run"):
        runner.expected_passage_for(sc, run=3)
    deterministic = roadvib.load_scenario(EXAMPLES / "paper_case_study.toml")
    with pytest.raises(ValueError, match='roughness_method = "spectral"'):
        runner.expected_passage_for(deterministic)
