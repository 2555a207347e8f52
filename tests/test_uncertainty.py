"""The ground's uncertainty: the scenario tables, the seeded draw, the propagation, the
quantiles and exceedance probabilities, and their validation against a brute-force Monte
Carlo written here (a propagator per draw, the draws from numpy, not from roadvib)."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from roadvib import cli, ground, metrics, runner, scenario
from roadvib.ground.material import Material
from roadvib.reception import standards
from roadvib.scenario.uncertainty import NORMAL_TRUNCATION, ground_samples, unit_draw
from roadvib.sweep.uncertainty import propagate_uncertainty

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "uncertainty.toml"
C_S, LOSS = 118.0, 0.04


def small(samples: int = 4, **uncertainty) -> dict:
    """The example, reduced (200 Hz sampling, 50 Hz, a 30 m road): a half-space sample
    costs about 0.1 s."""
    data = scenario.read(EXAMPLE)
    data["analysis"].update(sampling_rate=200.0, frequency_max=50.0, approach_length=15.0)
    data["analysis"]["uncertainty"] = {"samples": samples, "seed": 1, **uncertainty}
    data["road"]["length"] = 30.0
    data["road"]["features"][0]["position"] = 10.0
    for r in data["receivers"]:
        r["x"] = 11.8
    data["outputs"]["figures"] = []
    return data


def problems(data: dict) -> list[str]:
    return scenario.draft(data).problems


# -- the scenario tables --------------------------------------------------------------------
def test_example_checks_clean():
    d = scenario.draft(scenario.read(EXAMPLE), EXAMPLE)
    assert not d.problems, d.problems


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (
            lambda d: d["ground"]["uncertainty"]["parameters"][0].update(
                target="layers[2].shear_wave_velocity"
            ),
            "ground.uncertainty.parameters[0].target: layer 2 does not exist",
        ),
        (
            lambda d: d["ground"]["uncertainty"]["parameters"][0].update(
                target="halfspace.youngs_modulus"
            ),
            "ground.halfspace gives shear_wave_velocity, poisson_ratio, not youngs_modulus",
        ),
        (
            lambda d: d["ground"]["uncertainty"]["parameters"][1].update(low=0.07),
            "ground.uncertainty.parameters[1].high: must be > low = 0.07",
        ),
        (
            lambda d: d["ground"]["uncertainty"]["parameters"][0].update(relative_std=1.5),
            "ground.uncertainty.parameters[0].relative_std: must be <= 1, got 1.5",
        ),
        (
            lambda d: d["ground"]["uncertainty"]["parameters"][0].update(relative_std=0.4),
            "ground.uncertainty.parameters[0].relative_std: must be < 0.3333 for a normal",
        ),
        (
            lambda d: d["ground"]["uncertainty"]["parameters"].append(
                {
                    "target": "halfspace.retardation_time",
                    "distribution": "lognormal",
                    "relative_std": 0.3,
                }
            ),
            "ground.uncertainty.parameters[2].target: ground.halfspace.retardation_time is "
            "0, the nominal is 0: a relative spread",
        ),
        (
            lambda d: (
                d["ground"]["halfspace"].update(loss_factor=0.0),
                d["ground"]["uncertainty"]["parameters"][1].update(
                    distribution="normal", relative_std=0.2
                ),
            ),
            "ground.halfspace.loss_factor is 0, the nominal is 0: a relative spread "
            "(relative_std = 0.2) of 0 is 0 and every sample would get 0; give "
            "ground.halfspace.loss_factor or use a uniform distribution",
        ),
        (
            lambda d: d["analysis"]["uncertainty"].update(samples=1),
            "analysis.uncertainty.samples: must be >= 2, got 1",
        ),
        (
            lambda d: d["ground"].pop("uncertainty"),
            "analysis.uncertainty: there is no [ground.uncertainty] to propagate",
        ),
        (
            lambda d: d["ground"]["uncertainty"].update(
                ensemble=[{"halfspace": d["ground"]["halfspace"]}]
            ),
            "ground.uncertainty: give either an ensemble (a calibration's) or parameters",
        ),
        (
            lambda d: d["ground"].update(method="fem_axisymmetric"),
            "ground.uncertainty: ground.method 'fem_axisymmetric' cannot be sampled",
        ),
    ],
)
def test_errors_name_the_key_path_value_and_limit(change, expected):
    data = small()
    change(data)
    found = problems(data)
    assert any(expected in p for p in found), found


def test_check_command_refuses_a_bad_target(tmp_path, capsys):
    import tomli_w

    data = small()
    data["ground"]["uncertainty"]["parameters"][0]["target"] = "halfspace.thickness"
    path = tmp_path / "bad.toml"
    path.write_text(tomli_w.dumps(data))
    assert cli.main(["check", str(path)]) != 0
    assert "ground.uncertainty.parameters[0].target: the half-space has no thickness" in (
        capsys.readouterr().err
    )


# -- the draw --------------------------------------------------------------------------------
def test_latin_hypercube_hits_every_stratum_once_and_repeats_with_its_seed():
    u = unit_draw(16, 3, seed=7, sampling="latin_hypercube")
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 16).astype(int)) == list(range(16))
    assert np.array_equal(u, unit_draw(16, 3, seed=7, sampling="latin_hypercube"))
    assert not np.allclose(u, unit_draw(16, 3, seed=8, sampling="latin_hypercube"))


def test_grounds_follow_their_distributions():
    data = scenario.draft(small(samples=400)).data
    grounds = ground_samples(data)
    c_s = np.array([g["halfspace"]["shear_wave_velocity"] for g in grounds])
    loss = np.array([g["halfspace"]["loss_factor"] for g in grounds])
    # mapped back through the distributions' CDFs, a Latin hypercube of 400 puts exactly one
    # sample in each of the 400 equal-probability strata of each parameter
    z = stats.truncnorm(-NORMAL_TRUNCATION, NORMAL_TRUNCATION)
    u_c = z.cdf((c_s / C_S - 1.0) / 0.2)
    u_loss = (loss - 0.02) / 0.04
    for u in (u_c, u_loss):
        assert sorted(np.floor(u * 400 + 1e-9).astype(int)) == list(range(400))
    assert c_s.min() >= C_S * (1 - 0.2 * NORMAL_TRUNCATION)
    assert all(g["halfspace"]["poisson_ratio"] == 0.4 for g in grounds)  # untouched
    assert ground_samples(data) == grounds


def test_ensemble_members_are_the_samples_and_are_subsampled_with_the_seed():
    data = small(samples=3)
    hs = data["ground"]["halfspace"]
    members = [
        {"chi2": 40.0 + i, "halfspace": {**hs, "shear_wave_velocity": 100.0 + 10 * i}}
        for i in range(5)
    ]
    data["ground"]["uncertainty"] = {"source": "calibration", "ensemble": members}
    d = scenario.draft(data)
    assert not d.problems, d.problems
    picked = [g["halfspace"]["shear_wave_velocity"] for g in ground_samples(d.data)]
    assert len(picked) == 3 and len(set(picked)) == 3
    assert set(picked) <= {100.0 + 10 * i for i in range(5)}
    d.data["analysis"]["uncertainty"]["samples"] = 8
    every = [g["halfspace"]["shear_wave_velocity"] for g in ground_samples(d.data)]
    assert every == [100.0 + 10 * i for i in range(5)]
    assert ground_samples(d.data)[0]["halfspace"]["name"] == "alluvium"


# -- the propagation -------------------------------------------------------------------------
@pytest.mark.parametrize("step", [1, 8])
def test_a_degenerate_ensemble_reproduces_the_nominal_case(step):
    # two copies of the scenario's own ground: every quantile is the nominal value (the
    # samples run the runner's path on the same ground, at the receivers only). 1e-3 in
    # PPV, 0.1 dB in the bands: the Green's table is splined on a distance grid, and the
    # nominal case's grid also spans the distance line (measured 2e-4 in PPV, 0.05 dB in
    # the 31.5 Hz band near the roll-off); frequency_step 8 (the default) adds the spline
    # along frequency, which changes neither figure in its first two digits
    ppv_tol, db_tol = 1e-3, 0.1
    data = small(samples=2, frequency_step=step)
    data["ground"]["uncertainty"] = {"ensemble": [{"halfspace": data["ground"]["halfspace"]}] * 2}
    sc = scenario.from_dict(data)
    cases = runner.run_scenario(sc)
    block = propagate_uncertainty(sc, cases, workers=0)
    assert block["samples_ok"] == 2 and block["frequency_step"] == step
    for rec in block["cases"][0]["receivers"]:
        for q in ("p05", "p50", "p95"):
            assert rec["ppv_m_s"][q] == pytest.approx(rec["ppv_m_s"]["nominal"], rel=ppv_tol)
            levels = np.array(rec["band_level_db"][q])
            assert np.allclose(levels, rec["band_level_db"]["nominal"], atol=db_tol)
    din = rec["verdicts"][0]
    assert din["key"] == "din4150_3" and din["exceeds"]["probability"] == 0.0


def test_run_writes_the_block_and_the_report_says_the_probability(tmp_path):
    import tomli_w

    data = small(samples=4)
    data["assessment"]["events_per_period"] = 20  # FTA infrequent events: 80 VdB
    path = tmp_path / "u.toml"
    path.write_text(tomli_w.dumps(data))
    assert cli.main(["run", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    block = doc["scenarios"][0]["uncertainty"]
    assert block["samples"] == 4 and block["seed"] == 1 and block["sampling"] == "latin_hypercube"
    rec = block["cases"][0]["receivers"][0]
    assert rec["ppv_m_s"]["p05"] <= rec["ppv_m_s"]["p50"] <= rec["ppv_m_s"]["p95"]
    assert [v["key"] for v in rec["verdicts"]] == ["din4150_3", "fta"]
    page = (tmp_path / "out" / "report.html").read_text()
    assert "Uncertainty of the ground" in page
    p = rec["verdicts"][1]["exceeds"]["probability"]
    assert f"exceeds with probability {p:.2f}" in page or "exceeds with probability <" in page
    assert "(95 %" in page and "fewer than 32" in page  # the interval; 4 samples are few
    assert block["samples_failed"] == 0 and any("fewer than 32" in w for w in block["warnings"])
    # roadvib report rebuilds the section from results.json
    (tmp_path / "out" / "report.html").unlink()
    assert cli.main(["report", str(tmp_path / "out"), "--quiet"]) == 0
    assert "Uncertainty of the ground" in (tmp_path / "out" / "report.html").read_text()


# -- validation against a brute-force Monte Carlo -------------------------------------------
N_MC = 256


def _half_space_ppv(sc, propagated, c: float, eta: float) -> np.ndarray:
    """The PPV at the receivers [m/s] of one HalfSpace (c_s ``c`` [m/s], loss factor
    ``eta``) under the scenario's propagated loads, and its FTA level [VdB]."""
    material = Material.from_any_two(
        density=1800.0, shear_wave_velocity=c, poisson_ratio=0.4, loss_factor=eta
    )
    motion = ground.HalfSpace(material).response(
        propagated, sc.receivers, frequency_max=sc.data["analysis"]["frequency_max"]
    )
    return np.array([metrics.ppv(motion), standards.fta_velocity_level(motion)])


def brute_force_monte_carlo(samples: int = 64):
    """The PPV and FTA level at both receivers for N_MC grounds drawn by numpy from the
    example's distributions (c_s normal ±20 % truncated at ±3σ, η uniform 0.02-0.06), each
    a HalfSpace's response to the same loads; roadvib's 64-sample Latin hypercube; and the
    quadrature truth: the same HalfSpace on a grid of 17 c_s (z = -3...3σ) × 5 η, log PPV
    splined (bicubic) over the grid and sampled 2e6 times from the distributions."""
    from scipy.interpolate import RectBivariateSpline

    data = small(samples=samples)
    data["assessment"]["events_per_period"] = 20
    sc = scenario.from_dict(data)
    _, propagated = runner.pass_loads(sc, sc.roads["road"], sc.runs[0])
    rng = np.random.default_rng(12345)
    z = stats.truncnorm.rvs(-3.0, 3.0, size=N_MC, random_state=rng)
    c_s = C_S * (1 + 0.2 * z)
    loss = rng.uniform(0.02, 0.06, N_MC)
    runs = np.array(
        [_half_space_ppv(sc, propagated, c, eta) for c, eta in zip(c_s, loss, strict=True)]
    )
    ppv, fta = runs[:, 0], runs[:, 1]
    z_grid, eta_grid = np.linspace(-3.0, 3.0, 17), np.linspace(0.02, 0.06, 5)
    grid = np.array(
        [
            [_half_space_ppv(sc, propagated, C_S * (1 + 0.2 * zz), e)[0] for e in eta_grid]
            for zz in z_grid
        ]
    )  # (17, 5, n_receivers)
    splines = [
        RectBivariateSpline(z_grid, eta_grid, np.log(grid[:, :, k])) for k in range(grid.shape[2])
    ]
    big = np.random.default_rng(1)
    zs = stats.truncnorm.rvs(-3.0, 3.0, size=2_000_000, random_state=big)
    es = big.uniform(0.02, 0.06, zs.size)
    truth = np.array(
        [np.quantile(np.exp(sp.ev(zs, es)), [0.05, 0.5, 0.95]) for sp in splines]
    )  # (n_receivers, 3)
    # the interpolant against the 256 direct runs (its error bounds the truth's)
    interpolated = np.array([np.exp(sp.ev(z, loss)) for sp in splines]).T
    cases = runner.run_scenario(sc)
    block = propagate_uncertainty(sc, cases, workers=0)
    return {"ppv": ppv, "fta": fta, "block": block, "truth": truth, "spline": interpolated}


@pytest.fixture(scope="module")
def monte_carlo():
    return brute_force_monte_carlo()


def _bootstrap_se(values: np.ndarray, q: float, n_boot: int = 2000) -> float:
    rng = np.random.default_rng(0)
    idx = rng.integers(0, values.size, (n_boot, values.size))
    return float(np.std(np.quantile(values[idx], q, axis=1, method="hazen")))


@pytest.mark.slow
def test_sampled_ppv_quantiles_agree_with_the_quadrature_truth(monte_carlo):
    # The truth: a 17 × 5 grid of deterministic runs over (c_s, η), splined and sampled
    # 2e6 times (its sampling error 0.1 % at p95). The spline against the 256 direct runs:
    # within 1.5 % (measured 1.0 % at worst, at the grid's edge, z near ±3; the quantiles
    # sit where it is finer), so the truth is good to about 0.5 %. roadvib's 64-sample Latin
    # hypercube (hazen quantiles, seed 1) must give p05, p50 and p95 within 3 % of it at
    # both receivers (measured +0.5/+0.3/-2.5 % at 3 m, +0.4/-0.1/-1.8 % at 6 m; one
    # draw's p95 scatters by 1.9 % over seeds; numpy's default quantile rule was 6.5-6.7 %
    # off at p95 here).
    ppv, block, truth = monte_carlo["ppv"], monte_carlo["block"], monte_carlo["truth"]
    assert np.max(np.abs(monte_carlo["spline"] / ppv - 1)) < 0.015
    errors = {}
    for k in range(2):
        rec = block["cases"][0]["receivers"][k]
        for j, name in enumerate(("p05", "p50", "p95")):
            errors[k, name] = rec["ppv_m_s"][name] / truth[k, j] - 1
    assert all(abs(e) < 0.03 for e in errors.values()), errors


@pytest.mark.slow
def test_sampled_ppv_quantiles_agree_with_a_256_sample_monte_carlo(monte_carlo):
    # Against the brute-force MC (numpy's draws, 256 direct runs): within 2.5 of the MC's
    # own bootstrap standard errors of each quantile (2.8-3.8 % of the value at p05 and
    # p50, 8-9 % at p95: 256 draws hold 13 beyond p95), the MC's resolution (measured at
    # most 1.5 SE, at p50, where the MC itself is 4.3-4.6 % above the quadrature truth);
    # the 64-sample Latin hypercube's own error is held to 3 % by the quadrature truth.
    ppv, block = monte_carlo["ppv"], monte_carlo["block"]
    for k in range(2):
        rec = block["cases"][0]["receivers"][k]
        for name, q in (("p05", 0.05), ("p50", 0.5), ("p95", 0.95)):
            mc = float(np.quantile(ppv[:, k], q, method="hazen"))
            se = _bootstrap_se(ppv[:, k], q)
            assert abs(rec["ppv_m_s"][name] - mc) <= 2.5 * se, (k, name, se / mc)


@pytest.mark.slow
def test_exceedance_probability_agrees_with_the_monte_carlo_within_its_binomial_error(
    monte_carlo,
):
    fta, block = monte_carlo["fta"], monte_carlo["block"]
    checked = 0
    for k in range(2):
        verdict = block["cases"][0]["receivers"][k]["verdicts"][1]
        assert verdict["key"] == "fta"
        limit = verdict["nominal_limit"]
        p_mc = float(np.mean(fta[:, k] > limit))
        p = verdict["exceeds"]["probability"]
        # the two estimates' binomial standard errors combined, twice (95 %), and at least
        # one sample's share of the 64 (the Latin hypercube's resolution)
        se = math.sqrt(p_mc * (1 - p_mc) / N_MC + p * (1 - p) / 64)
        assert abs(p - p_mc) <= max(2 * se, 1 / 64), (k, p, p_mc, se)
        checked += 0.05 < p_mc < 0.95
    assert checked >= 1  # at least one probability strictly between 0 and 1 was compared


@pytest.mark.slow
def test_dask_workers_give_the_serial_numbers():
    data = small(samples=4, workers=2)
    sc = scenario.from_dict(data)
    cases = runner.run_scenario(sc)
    on_dask = propagate_uncertainty(sc, cases)
    serial = propagate_uncertainty(sc, cases, workers=0)
    a, b = copy.deepcopy(on_dask), copy.deepcopy(serial)
    for block in (a, b):
        block.pop("elapsed_s")
    assert a["cases"] == b["cases"]


def test_frequency_decimation_splines_the_model_and_passes_other_grids_through():
    from roadvib.ground.decimated import FrequencyDecimated

    model = ground.HalfSpace(
        Material.from_any_two(
            density=1800.0, shear_wave_velocity=C_S, poisson_ratio=0.4, loss_factor=LOSS
        )
    )
    d = np.linspace(3.0, 30.0, 12)[:, None]
    f = (np.arange(512) * 0.1)[None, :]
    full = model.green_zz(d, f)
    got = FrequencyDecimated(model, 8).green_zz(d, f)
    # the Rayleigh phase taken out, G is smooth over 0.8 Hz: 3e-4 of the largest value at
    # each distance (measured 1.1e-4; without the lowest 24 bins evaluated each, 2.5e-2)
    scale = np.abs(full).max(axis=1, keepdims=True)
    assert np.max(np.abs(got - full) / scale) < 3e-4
    # the evaluated ones are the model's (to the half-space's own interpolation over its
    # grid of r f, which depends on the pairs asked: 1.6e-5 of the scale)
    for cols in (slice(None, None, 8), slice(0, 24)):
        assert np.max(np.abs(got[:, cols] - full[:, cols]) / scale) < 1e-4
    odd = np.array([[1.0, 2.5, 7.0]])
    assert np.array_equal(FrequencyDecimated(model, 8).green_zz(d, odd), model.green_zz(d, odd))
    with pytest.raises(ValueError, match="step must be an integer >= 1, got 0"):
        FrequencyDecimated(model, 0)


@pytest.mark.slow
def test_rough_road_by_spectra_keeps_the_road_and_the_ground_spreads_apart(tmp_path):
    import tomli_w

    data = small(samples=4)
    data["road"]["base"] = {"type": "iso8608", "road_class": "C"}
    data["road"]["contact_length"] = 0.2
    data["analysis"]["roughness_method"] = "spectral"
    sc = scenario.from_dict(data)
    cases = runner.run_scenario(sc)
    block = propagate_uncertainty(sc, cases, workers=0)
    rec = block["cases"][0]["receivers"][0]
    road = rec["road_spread_ppv_m_s"]
    # the road's band: one passage's quantiles on the nominal ground (its mean is the
    # nominal case's PPV); the ground's: the expectations over the sampled grounds
    assert road["p05"] < road["mean"] < road["p95"]
    assert road["mean"] == pytest.approx(rec["ppv_m_s"]["nominal"], rel=1e-12)
    assert rec["ppv_m_s"]["p05"] < rec["ppv_m_s"]["p95"]
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(data))
    assert cli.main(["run", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    assert "Two sources of spread" in (tmp_path / "out" / "report.html").read_text()


def test_a_buildings_verdicts_get_their_probabilities_at_each_location():
    data = small(samples=3)
    data["receivers"][0]["building"] = {"preset": "masonry_timber_floors"}
    data["assessment"]["standards"] = ["din4150_3", "iso2631_2"]
    sc = scenario.from_dict(data)
    cases = runner.run_scenario(sc)
    block = propagate_uncertainty(sc, cases, workers=0)
    rec = block["cases"][0]["receivers"][0]
    assert rec["verdicts"] == []  # a building's free field is not judged
    locations = rec["building_locations"]
    nominal = cases[0].buildings[0]
    assert [loc["name"] for loc in locations] == [x.name for x in nominal.building.locations]
    for loc, judged in zip(locations, nominal.assessments, strict=True):
        assert [v["key"] for v in loc["verdicts"]] == [a.key for a in judged]
        for v in loc["verdicts"]:
            assert v["value"]["p05"] <= v["value"]["p50"] <= v["value"]["p95"]
            assert 0.0 <= v["exceeds"]["probability"] <= 1.0
    from roadvib import results
    from roadvib.report.uncertainty import uncertainty_section

    doc = results.results_document([sc], [cases])
    doc["scenarios"][0]["uncertainty"] = block
    page = "\n".join(uncertainty_section(doc))
    assert f"{rec['name']}, {locations[-1]['name']}" in page


def test_a_folded_site_answers_another_ground_as_its_own_site_does():
    from roadvib.ground.reduced import ReducedSite, reference_geometry_propagator
    from roadvib.ground.site import build_site, geometry_of_loads

    sc = scenario.from_dict(small())
    _, propagated = runner.pass_loads(sc, sc.roads["road"], sc.runs[0])
    other = ground.HalfSpace(
        Material.from_any_two(
            density=1700.0, shear_wave_velocity=1.3 * C_S, poisson_ratio=0.35, loss_factor=0.03
        )
    )
    # laid out for the slower ground, the geometry fits both: the folded site gives each
    # ground's response exactly as the site built on that geometry for it (round-off)
    slowest = reference_geometry_propagator(sc.propagator.slowest_wave_velocity)
    geometry = geometry_of_loads(slowest, propagated, sc.receivers, 50.0)
    folded = ReducedSite(geometry, propagated)
    for model in (sc.propagator, other):
        own = build_site(dataclasses.replace(geometry, propagator=model)).response(propagated)
        got = folded.response(model)
        scale = np.max(np.abs(own.velocity))
        assert np.max(np.abs(got.velocity - own.velocity)) < 1e-12 * scale
        assert got.metadata["frequency_max"] == 50.0


# -- the estimators: quantile rule, exceedance interval, failed samples ---------------------
def test_quantiles_of_a_latin_hypercube_are_unbiased_at_32_samples():
    # A known distribution: v = exp(0.3 Φ⁻¹(u₀) + 0.4 (u₁ - 1/2)) of the two LHS uniforms,
    # its exact quantiles from its CDF by quadrature. Over 400 seeded 32-sample Latin
    # hypercubes the mean relative error of roadvib's p05/p50/p95 must be within 1.5 %
    # (measured with hazen: +0.3, +0.2, +0.8 %, each ±0.36 % (1 SE of the mean of 400));
    # numpy's default (linear) rule gives +3.9 % at p05 and -3.1 % at p95 and fails.
    from scipy import integrate, optimize
    from scipy.stats import qmc

    from roadvib.results.uncertainty import quantiles

    sigma, a = 0.3, 0.4

    def cdf(x: float) -> float:
        return integrate.quad(
            lambda u: stats.norm.cdf((math.log(x) - a * (u - 0.5)) / sigma), 0.0, 1.0
        )[0]

    truth = {
        name: optimize.brentq(lambda x, q=q: cdf(x) - q, 0.1, 10.0, xtol=1e-12)
        for name, q in (("p05", 0.05), ("p50", 0.5), ("p95", 0.95))
    }
    errors: dict[str, list[float]] = {name: [] for name in truth}
    for seed in range(400):
        u = qmc.LatinHypercube(d=2, seed=np.random.default_rng(seed)).random(32)
        got = quantiles(np.exp(sigma * stats.norm.ppf(u[:, 0]) + a * (u[:, 1] - 0.5)))
        for name in truth:
            errors[name].append(got[name] / truth[name] - 1.0)
    bias = {name: float(np.mean(e)) for name, e in errors.items()}
    assert all(abs(b) < 0.015 for b in bias.values()), bias


def test_exceedance_interval_is_wilsons_and_not_zero_wide_at_zero():
    from roadvib.results.uncertainty import exceedance, wilson_interval

    z2 = stats.norm.ppf(0.975) ** 2
    # at 0 of 64: [0, z²/(n + z²)] = [0, 0.0566] (the standard error says 0 ± 0)
    assert wilson_interval(0, 64) == (0.0, pytest.approx(z2 / (64 + z2), rel=1e-12))
    # 50 of 100: the textbook 0.4038-0.5962
    lo, hi = wilson_interval(50, 100)
    assert (lo, hi) == (pytest.approx(0.4038, abs=1e-4), pytest.approx(0.5962, abs=1e-4))
    # its exact coverage at n = 64 for p = 0.1: within a point of 95 % (binomial sum)
    k = np.arange(65)
    inside = [wilson_interval(int(i), 64)[0] <= 0.1 <= wilson_interval(int(i), 64)[1] for i in k]
    coverage = float(np.sum(stats.binom.pmf(k, 64, 0.1)[inside]))
    assert 0.93 < coverage < 0.98
    ex = exceedance([False] * 60)
    assert ex["probability"] == 0.0 and ex["interval_95"][1] > 0.05 and ex["failed"] == 0
    # four failed samples counted as unknown: the upper end as if all four exceeded
    wide = exceedance([False] * 60, failed=4)
    assert wide["samples"] == 60 and wide["failed"] == 4
    assert wide["interval_95"] == [0.0, pytest.approx(wilson_interval(4, 64)[1], rel=1e-12)]


def test_report_text_gives_the_interval_and_a_bound_at_zero_and_one():
    from roadvib.report.uncertainty import exceeds_text
    from roadvib.results.uncertainty import exceedance

    text = exceeds_text({"exceeds": exceedance([True] * 3 + [False] * 22)})
    assert text == "exceeds with probability 0.12 (95 % 0.04–0.30)"
    assert exceeds_text({"exceeds": exceedance([False] * 64)}) == (
        "exceeds with probability < 0.06 (95 %)"
    )
    assert exceeds_text({"exceeds": exceedance([True] * 64)}) == (
        "exceeds with probability > 0.94 (95 %)"
    )
    assert "2 failed sample(s) unknown" in exceeds_text(
        {"exceeds": exceedance([True] * 3 + [False] * 22, failed=2)}
    )


def test_failed_samples_are_counted_and_widen_the_interval():
    from roadvib.report.uncertainty import uncertainty_section
    from roadvib.results.uncertainty import uncertainty_block
    from roadvib.sweep.uncertainty import sample_records

    data = small(samples=2)
    data["ground"]["uncertainty"] = {"ensemble": [{"halfspace": data["ground"]["halfspace"]}] * 2}
    sc = scenario.from_dict(data)
    cases = runner.run_scenario(sc)
    records = sample_records(sc, workers=0)
    records.append({"index": 2, "status": "failed", "error": "a ground that cannot be built"})
    with pytest.warns(Warning, match="fewer than 32"):
        block = uncertainty_block(sc, cases, records)
    assert block["samples"] == 3 and block["samples_ok"] == 2 and block["samples_failed"] == 1
    assert any("fewer than 32" in w for w in block["warnings"])
    din = block["cases"][0]["receivers"][0]["verdicts"][0]
    assert din["exceeds"]["probability"] == 0.0 and din["exceeds"]["failed"] == 1
    # 0 of 2 with one unknown: up to Wilson's upper end of 1 of 3
    from roadvib.results.uncertainty import wilson_interval

    assert din["exceeds"]["interval_95"][1] == pytest.approx(wilson_interval(1, 3)[1])
    page = "\n".join(uncertainty_section(runner_doc(sc, cases, block)))
    assert "1 of 3 sample(s) failed" in page and "1 failed sample(s) unknown" in page


def runner_doc(sc, cases, block):
    from roadvib import results

    doc = results.results_document([sc], [cases])
    doc["scenarios"][0]["uncertainty"] = block
    return doc
