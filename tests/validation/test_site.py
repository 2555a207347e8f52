"""The site operator: one Green's table for every road and vehicle of a site.

References: ``propagator.response`` itself (the site runs the same operations on the same
numbers, so a site answers every load history of its kinematics as ``response`` does, to
round-off); the loads that do not fit are refused with both values; saving and loading
keeps every number (npz: bit for bit).
"""

import copy
import logging

import numpy as np
import pytest

from roadvib import loads as rl
from roadvib import profiles, runner, scenario, sweep
from roadvib.ground import HalfSpace, Material, SiteCache
from roadvib.ground.site import Site, build_site, geometry_of_loads
from roadvib.vehicles import heavy_vehicle

SOIL = Material.from_velocities(150.0, 300.0, 1800.0, loss_factor=0.06)
RECEIVERS = np.array([[20.0, 3.0], [20.0, 6.0], [26.0, -4.0]])


def _pass(height, speed=8.0, track_width=2.0):
    road = profiles.flat(40.0) + profiles.sinusoidal_hump(height, 3.6, 18.0)
    truck = heavy_vehicle(track_width=track_width)
    return rl.window(truck.axle_loads(road, speed, sampling_rate=200.0), 2.0, 38.0)


@pytest.fixture(scope="module")
def site_and_loads():
    ground = HalfSpace(SOIL)
    low, high = _pass(0.04), _pass(0.07)
    geometry = geometry_of_loads(ground, low, RECEIVERS, 40.0)
    return ground, SiteCache().get(geometry), low, high


def test_two_humps_on_one_site_are_the_two_responses(site_and_loads):
    ground, site, low, high = site_and_loads
    for loads in (low, high):
        direct = ground.response(loads, RECEIVERS, frequency_max=40.0)
        shared = site.response(loads)
        peak = np.abs(direct.velocity).max()
        # the same operations on the same numbers: round-off (1e-12 of the peak)
        np.testing.assert_allclose(shared.velocity, direct.velocity, rtol=0, atol=1e-12 * peak)
    # the humps differ, so the test can tell them apart
    a, b = site.response(low).velocity, site.response(high).velocity
    assert np.abs(b).max() > 1.2 * np.abs(a).max()


@pytest.mark.parametrize(
    ("loads", "says"),
    [
        (lambda: _pass(0.04, speed=9.0), "speed 9 m/s differs from the site's 8 m/s"),
        (lambda: _pass(0.04, track_width=1.8), "wheel line(s) y = -0.9, 0.9 m are not"),
        (
            lambda: rl.MovingLoads.constant(1e4, 8.0, 1.0, 100.0, start_position=5.0),
            "sampling rate 100 Hz differs from the site's 200 Hz",
        ),
        (
            lambda: rl.MovingLoads.constant(1e4, 8.0, 40.0, 200.0, start_position=5.0),
            "exceeds the site's",
        ),
        (
            lambda: rl.MovingLoads.constant(1e4, 8.0, 1.0, 200.0, start_position=-30.0),
            "beyond the site's path points",
        ),
    ],
)
def test_loads_that_do_not_fit_are_refused_with_both_values(site_and_loads, loads, says):
    _, site, _, _ = site_and_loads
    with pytest.raises(ValueError, match="do not fit this site") as info:
        site.response(loads())
    assert says in str(info.value)


def test_a_saved_site_answers_bit_for_bit(site_and_loads, tmp_path):
    _, site, low, _ = site_and_loads
    path = site.save(tmp_path / "site.npz")
    loaded = Site.load(path)
    assert loaded.geometry.key() == site.geometry.key()
    np.testing.assert_array_equal(loaded.response(low).velocity, site.response(low).velocity)
    # the whole table, not a copy of it
    assert path.stat().st_size < 1.1 * site.geometry.table_bytes + 1e5
    bad = tmp_path / "other.npz"
    np.savez(bad, header=np.array('{"format": "something else"}'))
    with pytest.raises(ValueError, match="not a roadvib site"):
        Site.load(bad)


def test_the_memory_of_a_site_is_known_before_it_is_built(site_and_loads):
    ground, site, low, _ = site_and_loads
    geometry = geometry_of_loads(ground, low, RECEIVERS, 40.0)
    fresh = build_site(geometry)  # before any response has laid out its kernel
    assert geometry.site_bytes == fresh.nbytes  # its spline on the distance grid
    assert geometry.site_bytes < 0.5 * geometry.table_bytes
    assert geometry.table_bytes == 16 * site.green.size + site.inverse.nbytes


def test_cache_reuses_by_content_and_stays_bounded(site_and_loads):
    ground, _, low, high = site_and_loads
    cache = SiteCache(maxsize=2)
    a = cache.get(geometry_of_loads(ground, low, RECEIVERS, 40.0))
    # another propagator object with the same content, another hump: the same site
    b = cache.get(geometry_of_loads(HalfSpace(SOIL), high, RECEIVERS, 40.0))
    assert a is b and (cache.hits, cache.misses) == (1, 1)
    for speed in (6.0, 7.0):  # other kinematics: other sites; the oldest is dropped
        cache.get(geometry_of_loads(ground, _pass(0.04, speed), RECEIVERS, 40.0))
    assert len(cache) == 2 and cache.misses == 3


def test_road_variants_of_a_run_share_one_site(monkeypatch):
    data = copy.deepcopy(_SCENARIO)
    data["road"]["variants"] = [
        {"name": "low", "features": [_hump(0.04)]},
        {"name": "high", "features": [_hump(0.08)]},
    ]
    monkeypatch.setattr(runner, "SITES", SiteCache())
    cases = runner.run_scenario(scenario.from_dict(data))
    assert (runner.SITES.misses, runner.SITES.hits) == (1, 1)
    # twice the height doubles the dynamic load; the quasi-static bowl stays: 1.49x here
    assert cases[1].metrics["ppv_m_s"][0] > 1.2 * cases[0].metrics["ppv_m_s"][0]


def test_a_sweep_that_varies_only_the_road_reuses_the_site(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(runner, "SITES", SiteCache())
    spec = {
        "schema_version": 1,
        "title": "road only",
        "base": copy.deepcopy(_SCENARIO),
        "parameters": [{"path": "road.features[0].height", "values": [0.03, 0.05, 0.07]}],
    }
    with caplog.at_level(logging.INFO, logger="roadvib.sweep"):
        summary = sweep.run_sweep(sweep.from_dict(spec), tmp_path / "out", serial=True)
    reused = [r["sites_reused"] for r in summary.records.values()]
    assert sorted(reused) == [0, 1, 1]
    assert sum("reused the site" in m for m in caplog.messages) == 2


def _hump(height):
    return {"type": "sinusoidal_hump", "height": height, "length": 3.6, "position": 18.0}


_SCENARIO = {
    "schema_version": 1,
    "title": "site",
    "road": {"length": 40.0, "dx": 0.02, "features": [_hump(0.05)]},
    "vehicles": [{"model": "heavy_vehicle", "speed": 8.0}],
    "ground": {
        "method": "half_space",
        "halfspace": {"shear_wave_velocity": 150.0, "poisson_ratio": 0.33, "density": 1800.0},
    },
    "receivers": [{"name": "4 m", "x": 20.0, "y": 4.0}],
    "analysis": {"sampling_rate": 160.0, "frequency_max": 40.0, "approach_length": 16.0},
    "outputs": {"time_histories": "none", "figures": []},
}


def test_check_states_each_site_and_its_memory_before_the_run(capsys):
    from pathlib import Path

    from roadvib.cli import main

    example = Path(__file__).resolve().parents[2] / "examples" / "paper_case_study.toml"
    assert main(["check", str(example)]) == 0
    (line,) = [s for s in capsys.readouterr().out.splitlines() if s.startswith("# site ")]
    # both hump variants of the paper case study on one site: one table, its size stated
    assert "computed once for 2 case(s)" in line and " MB kept (the whole table " in line
