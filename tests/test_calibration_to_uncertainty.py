"""The calibration's output is a scenario's input: the `ground.toml` that `roadvib calibrate`
writes, pasted into a scenario with `analysis.uncertainty`, runs, and its samples are the
calibration's ensemble (two of our features answering one question must meet)."""

from __future__ import annotations

import json
import tomllib

import numpy as np
import tomli_w

from roadvib import calibration, cli
from roadvib.calibration import FitSettings, fit

from .test_calibration import _dispersion_problem
from .test_uncertainty import small


def test_a_calibrated_ground_toml_runs_as_a_scenarios_uncertain_ground(tmp_path):
    problem, _ = _dispersion_problem(1)
    result = fit(problem, FitSettings(popsize=3, maxiter=2, local_evaluations=10, draws=8))
    text = calibration.ground_toml(calibration.ground_section(problem.profile, result, 0.9), "t")
    ground = tomllib.loads(text)["ground"]
    members = ground["uncertainty"]["ensemble"]
    assert len(members) >= 2

    data = small(samples=2)
    data["ground"] = ground  # pasted as the calibration wrote it
    data["analysis"]["frequency_max"] = 30.0  # a layered site: keep the test to seconds
    path = tmp_path / "s.toml"
    path.write_text(tomli_w.dumps(data))
    assert cli.main(["check", str(path), "--quiet"]) == 0
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "-o", str(out), "--quiet"]) == 0
    doc = json.loads((out / "results.json").read_text())
    block = doc["scenarios"][0]["uncertainty"]
    assert block["samples"] == 2
    rec = block["cases"][0]["receivers"][0]
    ppv = rec["ppv_m_s"]
    assert 0 < ppv["p05"] <= ppv["p50"] <= ppv["p95"]
    # the nominal case is the calibration's best model (the [ground] section), and the
    # samples are drawn from its posterior sample: their spread is finite and the nominal PPV,
    # the best model's, lies within a factor 2 of the median (members are acceptable fits)
    nominal = doc["scenarios"][0]["cases"][0]["receivers"][0]["ppv_m_s"]
    assert np.isfinite(ppv["p95"]) and 0.5 < ppv["p50"] / nominal < 2.0
