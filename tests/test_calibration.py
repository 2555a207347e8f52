"""The calibration (roadvib calibrate): its pieces, its file, its outputs, and a fast
round trip on a dispersion curve. The slow round trips are in
tests/validation/test_calibration_roundtrip.py."""

from __future__ import annotations

import json
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

from roadvib import calibration
from roadvib.calibration import (
    DispersionData,
    FitSettings,
    Problem,
    Profile,
    build_ground,
    fast_dispersion,
    fit,
    h1_mobility,
)
from roadvib.cli import main
from roadvib.scenario.schema import GROUND
from roadvib.scenario.validator import validate

from .validation import calibration_synthetic as synthetic

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "calibrate_site.toml"


def test_fast_dispersion_matches_the_layered_model():
    # the calibration's own root search against LayeredHalfSpace.rayleigh_dispersion (60
    # bisections, validated against disba to 1e-5): same equation, same roots; 1e-8 is far
    # below the data's 1 % and far above the two searches' rounding
    ground = build_ground(synthetic.TRUTH, synthetic.NAMES)
    f = synthetic.DISPERSION_FREQUENCIES
    np.testing.assert_allclose(fast_dispersion(ground, f), ground.rayleigh_dispersion(f), rtol=1e-8)


def test_h1_estimator_recovers_a_known_filter():
    # v = h * F with h a known 2-tap filter, F white noise: |H1| = |h(f)| exactly in
    # expectation; with independent noise on v the coherence falls below 1 and H1 stays
    # unbiased (noise on the output only). 2 % over 200 averages of a 0.5 s segment.
    rng = np.random.default_rng(3)
    fs, n = 500.0, 50_000
    force = rng.standard_normal(n)
    velocity = 1e-6 * (force + 0.5 * np.roll(force, 3))
    f, h, coh, n_avg = h1_mobility(force, velocity, fs, segment=0.5, f_min=2, f_max=50)
    exact = 1e-6 * np.abs(1 + 0.5 * np.exp(-2j * np.pi * f * 3 / fs))
    np.testing.assert_allclose(np.abs(h), exact, rtol=0.02)
    assert coh.min() > 0.999 and n_avg > 100
    noisy = velocity + 1e-6 * rng.standard_normal(n)
    _, h2, coh2, _ = h1_mobility(force, noisy, fs, segment=0.5, f_min=2, f_max=50)
    assert 0.3 < coh2.mean() < 0.9
    np.testing.assert_allclose(np.abs(h2), exact, rtol=0.25)


def _write_cal(tmp_path: Path, body: str) -> Path:
    data = EXAMPLE.parent / "data"
    text = body.replace("DATA/", f"{data.as_posix()}/")
    path = tmp_path / "cal.toml"
    path.write_text(text)
    return path


GROUND_TEXT = """
[[ground.layers]]
thickness = 2.0
shear_wave_velocity = [80.0, 400.0]
poisson_ratio = 0.33
density = 1800.0
[ground.halfspace]
shear_wave_velocity = [100.0, 900.0]
poisson_ratio = 0.3
density = 2000.0
"""


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (("[80.0, 400.0]", "[400.0, 80.0]"), "ground.layers[0].shear_wave_velocity: a range"),
        (("thickness = 2.0", "thickness = -2.0"), "ground.layers[0].thickness: must be > 0 m"),
        (("poisson_ratio = 0.3\n", ""), "ground.halfspace: give exactly one of poisson_ratio"),
        (("density = 1800.0", "density = 1800.0\nloss_factor = [0.01, 0.1]"),
         "ground.layers[0].loss_factor: a range needs mobilities"),
        (("poisson_ratio = 0.33", "poisson_ratio = 0.6"),
         "ground.layers[0].poisson_ratio: must be <= 0.4999"),
    ],
)  # fmt: skip
def test_check_names_the_key_value_unit_and_limit(tmp_path, capsys, change, expected):
    body = '[measurements.dispersion]\nfile = "DATA/calibrate_site_dispersion.csv"\n'
    body += GROUND_TEXT.replace(*change)
    path = _write_cal(tmp_path, body)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "invalid calibration" in err and expected in err, err


def test_check_a_missing_column_names_the_file(tmp_path, capsys):
    bad = tmp_path / "d.csv"
    bad.write_text("frequency,velocity\n3,400\n")
    body = f'[measurements.dispersion]\nfile = "{bad.as_posix()}"\n' + GROUND_TEXT
    path = _write_cal(tmp_path, body)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "no column phase_velocity" in err and str(bad) in err


def test_check_the_example(capsys):
    assert main(["check", str(EXAMPLE)]) == 0
    out = capsys.readouterr().out
    assert "mobility: 8 distances 2-32 m x 64 frequencies" in out
    assert "fit c_s bedrock: 200 to 1000 m/s" in out


def _dispersion_problem(noise_seed: int) -> tuple[Problem, list[dict]]:
    """The truth's dispersion from disba with 5 % noise; thicknesses fixed (known from a
    borehole), the four c_s free: the fast round trip."""
    pytest.importorskip("disba")
    f = synthetic.DISPERSION_FREQUENCIES
    c = synthetic.noisy(synthetic.disba_dispersion(synthetic.TRUTH, f), noise_seed)
    data = DispersionData(f, c, synthetic.NOISE * c)
    materials = []
    for m in synthetic.TRUTH:
        m = dict(m)
        m["shear_wave_velocity"] = (80.0, 900.0)
        materials.append(m)
    profile = Profile(tuple(materials), synthetic.NAMES)
    return Problem(profile, data, None, dispersion_grid=60), synthetic.TRUTH


def test_fast_round_trip_on_a_dispersion_curve():
    # disba (independent code) makes the data, roadvib inverts it: each c_s within 5 %
    # (10 % the deepest layer, which only the lowest frequencies see), and the ensemble's
    # 90 % band holds the truth. Coarse search (4 parameters, ~300 models).
    problem, truth = _dispersion_problem(synthetic.SEED)
    settings = FitSettings(popsize=5, maxiter=8, local_evaluations=40, draws=20)
    result = fit(problem, settings)
    best = problem.profile.values(result.x_best)
    band = np.exp(result.ensemble_x)
    for i, (b, t) in enumerate(zip(best, truth, strict=True)):
        tol = 0.10 if i == 2 else 0.05
        assert b["shear_wave_velocity"] == pytest.approx(t["shear_wave_velocity"], rel=tol), i
        assert band[:, i].min() <= t["shear_wave_velocity"] <= band[:, i].max(), i
    assert result.correlation.shape == (4, 4)
    assert result.chi2_best < 2 * problem.n_data


def test_ground_toml_is_a_scenario_ground(tmp_path):
    problem, _ = _dispersion_problem(1)
    result = fit(problem, FitSettings(popsize=3, maxiter=2, local_evaluations=10, draws=8))
    section = calibration.ground_section(problem.profile, result, 0.9)
    text = calibration.ground_toml(section, "test")
    data = tomllib.loads(text)["ground"]
    unc = data.pop("uncertainty")
    _, errors = validate(data, GROUND, "ground")
    assert not errors, errors
    assert data["method"] == "layered" and len(data["layers"]) == 3
    assert unc["n_members"] == len(unc["ensemble"]) >= 1
    first = unc["ensemble"][0]
    assert first["chi2"] == pytest.approx(result.chi2_best, rel=1e-5)
    assert set(first["halfspace"]) == {"shear_wave_velocity", "poisson_ratio", "density",
                                       "loss_factor"}  # fmt: skip
    assert all(set(layer) >= {"thickness", "shear_wave_velocity"} for layer in first["layers"])


def test_the_example_runs_on_a_small_budget(tmp_path, capsys):
    # the example's file with its [fit] cut to a few dozen models: every output written
    text = EXAMPLE.read_text().replace('"data/', f'"{(EXAMPLE.parent / "data").as_posix()}/')
    head = text.split("[fit]")[0]
    small = "[fit]\npopsize = 2\nmaxiter = 1\nsearch_stride = 16\nlocal_evaluations = 12\n"
    small += "draws = 4\nmembers = 4\nedges = false\n"
    path = tmp_path / "cal.toml"
    path.write_text(head + small)
    out = tmp_path / "out"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing to warn of
        assert main(["--quiet", "calibrate", str(path), "-o", str(out)]) == 0
    doc = json.loads((out / "calibration.json").read_text())
    assert doc["schema"] == "roadvib-calibration/1"
    assert len(doc["parameters"]) == 11 and len(doc["correlation"]) == 11
    assert len(doc["data"]["mobility"]["fitted"]) == 512
    ground = tomllib.loads((out / "ground.toml").read_text())["ground"]
    assert len(ground["uncertainty"]["ensemble"]) <= 4
    html = (out / "report.html").read_text()
    for heading in ("Fitted parameters", "Dispersion", "Transfer mobilities", "Profile",
                    "Trade-offs"):  # fmt: skip
        assert f"<h2>{heading}</h2>" in html
    assert main(["--quiet", "calibrate", str(path), "-o", str(out)]) == 2  # exists
    assert "--force" in capsys.readouterr().err


def _records(tmp_path: Path) -> tuple[np.ndarray, float]:
    rng = np.random.default_rng(5)
    fs, n = 400.0, 16_000
    t = np.arange(n) / fs
    force = rng.standard_normal(n) * 1e3
    lines = ["time,force", *(f"{a:.6f},{b:.6g}" for a, b in zip(t, force, strict=True))]
    (tmp_path / "force.csv").write_text("\n".join(lines))
    cols = [1e-8 * np.roll(force, 2), 4e-9 * np.roll(force, 5)]  # two geophones
    lines = ["time,v1,v2", *(f"{t[i]:.6f},{cols[0][i]:.6g},{cols[1][i]:.6g}" for i in range(n))]
    (tmp_path / "velocity.csv").write_text("\n".join(lines))
    return force, fs


def test_impact_records_become_mobilities(tmp_path):
    # pure delays: |H1| is the gain (1e-8 and 4e-9 m/s/N) at every frequency, coherence ~1;
    # 1 %: a delay of d samples in a Welch segment of N biases H1 by ~d/N (5/400)
    _records(tmp_path)
    body = (
        '[measurements.impact]\nforce = "force.csv"\nvelocity = ["velocity.csv"]\n'
        "distances = [2.0, 8.0]\nsegment = 1.0\nf_min = 2.0\nf_max = 50.0\n" + GROUND_TEXT
    )
    path = tmp_path / "cal.toml"
    path.write_text(body)
    cal = calibration.load(path)
    m = cal.mobility
    assert set(np.unique(m.distance)) == {2.0, 8.0}
    near = m.distance == 2.0
    np.testing.assert_allclose(m.magnitude[near], 1e-8, rtol=0.01)
    np.testing.assert_allclose(m.magnitude[~near], 4e-9, rtol=0.015)
    assert m.coherence.min() > 0.97
    assert m.frequency.min() >= 2.0 and m.frequency.max() <= 50.0
    assert np.all(m.log_std == pytest.approx(np.log1p(0.02)))  # the floor


def test_impact_records_from_miniseed(tmp_path):
    # the same records as miniSEED traces (what seismographs write), read through ObsPy
    obspy = pytest.importorskip("obspy")
    force, fs = _records(tmp_path)
    header = {"sampling_rate": fs}
    obspy.Trace(force.astype(np.float32), header).write(str(tmp_path / "f.mseed"), "MSEED")
    v = (1e-8 * np.roll(force, 2)).astype(np.float32)
    obspy.Trace(v, header).write(str(tmp_path / "v.mseed"), "MSEED")
    body = (
        '[measurements.impact]\nforce = "f.mseed"\nvelocity = ["v.mseed"]\n'
        "distances = [2.0]\n" + GROUND_TEXT
    )
    (tmp_path / "cal.toml").write_text(body)
    m = calibration.load(tmp_path / "cal.toml").mobility
    np.testing.assert_allclose(m.magnitude, 1e-8, rtol=0.01)  # as the CSV test
