"""Examples run at reduced size (as scikit-fem's tests/test_examples.py)."""

from __future__ import annotations

import csv
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_watts_12hz_frf_quick(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["watts_12hz_frf.py", "--quick", "--output", str(tmp_path)])
    try:
        runpy.run_path(str(EXAMPLES / "watts_12hz_frf.py"), run_name="__main__")
    except SystemExit as exc:
        assert exc.code == 0
    assert (tmp_path / "watts_12hz_frf.png").stat().st_size > 0
    with open(tmp_path / "watts_12hz_frf.csv") as fh:
        rows = list(csv.reader(fh))
    assert [r[:3] for r in rows[1:]] == [
        ["alluvium", "lower", "fem"],
        ["alluvium", "lower", "halfspace"],
        ["alluvium", "upper", "fem"],
        ["alluvium", "upper", "halfspace"],
    ]
    frf = np.array([[float(v) for v in r[5:]] for r in rows[1:]])
    # the FRF decays with distance (geometric + material damping), the stiffer (upper)
    # case responds less than the softer one at 2 m, and FEM and exact agree within 10 %
    # even on this coarse mesh (8 elements per wavelength at 15 Hz)
    assert np.all(frf[:, -1] < frf[:, 0] / 3)
    assert frf[2, 0] < frf[0, 0]
    np.testing.assert_allclose(frf[0::2], frf[1::2], rtol=0.10)


def test_fem_validation_figures_quick(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["fem_validation.py", "--quick", "--output", str(tmp_path)])
    try:
        runpy.run_path(str(EXAMPLES / "fem_validation.py"), run_name="__main__")
    except SystemExit as exc:
        assert exc.code == 0
    for name in (
        "fem_vs_lamb.png",
        "fem_convergence.png",
        "fem_zone_vs_fixed.png",
        "fem_time_histories.png",
    ):
        assert (tmp_path / name).stat().st_size > 0


@pytest.mark.slow
def test_fem3d_examples_quick(tmp_path, monkeypatch):
    for script, figure in (
        ("fem3d_figure3.py", "fem3d_figure3.png"),
        ("trench_insertion_loss.py", "trench_insertion_loss.png"),
    ):
        monkeypatch.setattr(sys, "argv", [script, "--quick", "--output", str(tmp_path)])
        try:
            runpy.run_path(str(EXAMPLES / script), run_name="__main__")
        except SystemExit as exc:
            assert exc.code == 0
        assert (tmp_path / figure).stat().st_size > 0
