"""The calibration's validation (issue 30, section 4), slow: synthetic round trips and a
peer's published example.

(a) A known 3-layer profile (calibration_synthetic.TRUTH): its dispersion curve from disba
    (independent code) and its mobilities from roadvib's layered model at 8 distances
    2-32 m x 64 frequencies 2-50 Hz, both with 5 % noise (examples/data/). The calibration
    recovers each layer's c_s within 5 % (10 % for the deepest layer, gravel, seen only by
    the lowest frequencies), each layer's loss factor within 20 %, and the ensemble's 90 %
    band holds the truth of every parameter. The half-space's loss factor is not resolved
    by geophones within 32 m (the surface waves there travel in the layers): only its band
    is checked. The time is printed (target: 5 min on 2 cores).
(b) The paper's case study (examples/paper_case_study.toml: road, hump, vehicle,
    receivers) on the fitted ground and on the true one: PPV within 10 %.
(c) The dispersion curve alone, 3 layers + half-space (7 parameters): the recovery of the
    top layer and the half-space, the middle layers' bands holding the truth (the time,
    target 60 s, is benchmarks/bench_calibration.py's).
(d) Peer: evodcinv's published example (keurfonluu/evodcinv, .github/sample.py; taken by
    its author from the Geopsy wiki's "Dispersion curve inversion" tutorial): the
    fundamental Rayleigh curve of a 7.5 m layer of 200 m/s over 25 m of 210 m/s over a
    1000 m/s half-space, 50 frequencies 2-20 Hz, computed by disba exactly as the sample
    does, inverted with the sample's search space (2 layers, h 1-100 m, c_s 100-3000 m/s,
    density 2000 kg/m³). The sample states no numbers for its inversion (its figure shows
    the best model on the true one), so the comparison is with the published true model:
    the half-space c_s and the depth to it within 10 %, with a 1 % data uncertainty.
"""

from __future__ import annotations

import copy
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

from roadvib.calibration import (
    DispersionData,
    FitSettings,
    Problem,
    Profile,
    calibrate,
    fit,
    ground_section,
    load,
)

from . import calibration_synthetic as synthetic

pytestmark = pytest.mark.slow
disba = pytest.importorskip("disba")

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def example_fit():
    cal = load(EXAMPLES / "calibrate_site.toml")
    t0 = time.perf_counter()
    problem, result = calibrate(cal)
    elapsed = time.perf_counter() - t0
    print(
        f"\ncalibration from dispersion + 8 x 64 mobilities: {elapsed:.0f} s, "
        f"{result.evaluations} models, timing {result.timing}; posterior sample "
        f"{result.sample_x.shape[0]} members, acceptance {result.acceptance:.2f}, misfit "
        f"scale {result.misfit_scale:.3g}, p-value {result.p_value:.3g}"
    )
    return cal, problem, result


def test_round_trip_recovers_the_profile(example_fit):
    _, problem, result = example_fit
    best = problem.profile.values(result.x_best)
    params = problem.profile.free()
    band = np.exp(result.ensemble_x)
    rows = []
    for j, p in enumerate(params):
        truth = synthetic.TRUTH[p.index][p.key]
        got = best[p.index][p.key]
        error = 100 * (got / truth - 1)
        rows.append(
            f"{p.label}: true {truth:.4g}, fitted {got:.4g} ({error:+.1f} %), band "
            f"{band[:, j].min():.4g}-{band[:, j].max():.4g}"
        )
    print("\n".join(rows))
    for j, p in enumerate(params):
        truth = synthetic.TRUTH[p.index][p.key]
        got = best[p.index][p.key]
        if p.key == "shear_wave_velocity":
            tol = 0.10 if p.index == 2 else 0.05
        elif p.key == "loss_factor" and p.index < 3:
            tol = 0.20  # the half-space's damping is not resolved by 32 m: its band only
        else:
            assert band[:, j].min() <= truth <= band[:, j].max(), p.label
            continue
        assert got == pytest.approx(truth, rel=tol), p.label
        assert band[:, j].min() <= truth <= band[:, j].max(), p.label


def _case_study_ppv(ground: dict) -> np.ndarray:
    from roadvib.runner import run_scenario
    from roadvib.scenario.loader import from_dict

    data = tomllib.loads((EXAMPLES / "paper_case_study.toml").read_text())
    data["ground"] = ground
    data["road"]["variants"] = data["road"]["variants"][:1]  # the trapezoidal hump
    data.pop("outputs", None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cases = run_scenario(from_dict(data, EXAMPLES / "paper_case_study.toml"))
    return np.array([c.metrics["ppv_m_s"] for c in cases])


def test_case_study_ppv_on_the_fitted_ground(example_fit):
    _, problem, result = example_fit
    fitted = copy.deepcopy(ground_section(problem.profile, result, 0.9)["ground"])
    fitted.pop("uncertainty")
    true = {
        "method": "layered",
        "layers": [dict(m, name=synthetic.NAMES[i]) for i, m in enumerate(synthetic.TRUTH[:-1])],
        "halfspace": dict(synthetic.TRUTH[-1], name=synthetic.NAMES[-1]),
    }
    ppv_fit, ppv_true = _case_study_ppv(fitted), _case_study_ppv(true)
    print(f"\nPPV fitted {ppv_fit.ravel()} m/s, true {ppv_true.ravel()} m/s")
    np.testing.assert_allclose(ppv_fit, ppv_true, rtol=0.10)


def test_dispersion_only_calibration_recovery():
    # (its time is benchmarks/bench_calibration.py's, case 1)
    problem = synthetic.dispersion_only_problem()
    result = fit(problem, FitSettings(popsize=6, maxiter=30, local_evaluations=200, draws=100))
    best = problem.profile.values(result.x_best)
    cs = [m["shear_wave_velocity"] for m in best]
    band = np.exp(result.ensemble_x)
    params = problem.profile.free()
    rows = [
        f"{p.label}: true {synthetic.TRUTH[p.index][p.key]:.4g}, fitted "
        f"{best[p.index][p.key]:.4g}, band {band[:, j].min():.4g}-{band[:, j].max():.4g}"
        for j, p in enumerate(params)
    ]
    print(f"\ndispersion only, 7 parameters, {result.evaluations} models:\n" + "\n".join(rows))
    # with the curve alone, 5 % noise: the top layer and the half-space are resolved
    assert cs[0] == pytest.approx(150.0, rel=0.05)
    assert cs[3] == pytest.approx(450.0, rel=0.05)
    # the middle layers (clay, gravel) trade c_s against thickness: their bands (the
    # projection of the joint 90 % region) hold the truth of c_s and thickness
    for j, p in enumerate(params):
        if p.index in (1, 2):
            truth = synthetic.TRUTH[p.index][p.key]
            assert band[:, j].min() <= truth <= band[:, j].max(), p.label


def test_peer_evodcinv_geopsy_example():
    # keurfonluu/evodcinv .github/sample.py: velocity_model [km, km/s, km/s, g/cm3]
    model = (
        np.array(
            [
                [7.5, 500.0, 200.0, 1700.0],
                [25.0, 1350.0, 210.0, 1900.0],
                [0.0, 2000.0, 1000.0, 2500.0],
            ]
        )
        * 1e-3
    )
    f = np.linspace(2.0, 20.0, 50)
    curve = disba.PhaseDispersion(*model.T)(1.0 / f[::-1], mode=0, wave="rayleigh")
    freq, c = 1.0 / curve.period[::-1], curve.velocity[::-1] * 1e3
    nus = []
    for vp, vs in model[:, 1:3] * 1e3:
        r2 = (vp / vs) ** 2
        nus.append(min((r2 - 2) / (2 * (r2 - 1)), 0.49))
    materials = tuple(
        {
            "shear_wave_velocity": (100.0, 3000.0),
            "poisson_ratio": nus[i],
            "density": 2000.0,
            "loss_factor": 0.05,
            **({"thickness": (1.0, 100.0)} if i < 2 else {}),
        }
        for i in range(3)
    )
    problem = Problem(Profile(materials, ("1", "2", "hs")), DispersionData(freq, c, 0.01 * c), None)
    result = fit(problem, FitSettings(popsize=8, maxiter=40, local_evaluations=200, draws=100))
    best = problem.profile.values(result.x_best)
    depth = best[0]["thickness"] + best[1]["thickness"]
    print(
        f"\npeer: c_s {[round(m['shear_wave_velocity'], 1) for m in best]} (true 200, 210, "
        f"1000), depth to the half-space {depth:.1f} m (true 32.5 m), chi2 "
        f"{result.chi2_best:.3g}"
    )
    assert best[2]["shear_wave_velocity"] == pytest.approx(1000.0, rel=0.10)
    assert depth == pytest.approx(32.5, rel=0.10)
    assert best[0]["shear_wave_velocity"] == pytest.approx(200.0, rel=0.05)
