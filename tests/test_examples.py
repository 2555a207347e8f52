"""Examples run at reduced size (as scikit-fem's tests/test_examples.py)."""

from __future__ import annotations

import csv
import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_watts_12hz_quick(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["watts_12hz.py", "--quick", "--output", str(tmp_path)])
    try:
        runpy.run_path(str(EXAMPLES / "watts_12hz.py"), run_name="__main__")
    except SystemExit as exc:
        assert exc.code == 0
    assert (tmp_path / "watts_12hz.png").stat().st_size > 0
    with open(tmp_path / "watts_12hz.csv") as fh:
        rows = list(csv.reader(fh))
    assert [r[:2] for r in rows[1:]] == [["alluvium", "lower"], ["alluvium", "upper"]]
    frf = np.array([[float(v) for v in r[4:]] for r in rows[1:]])
    # the FRF decays with distance (geometric + material damping) and the stiffer (upper)
    # case responds less than the softer one at 2 m
    assert np.all(frf[:, -1] < frf[:, 0] / 3)
    assert frf[1, 0] < frf[0, 0]


def test_fem_validation_figures_quick(tmp_path, monkeypatch):
    monkeypatch.setattr(sys, "argv", ["fem_validation.py", "--quick", "--output", str(tmp_path)])
    try:
        runpy.run_path(str(EXAMPLES / "fem_validation.py"), run_name="__main__")
    except SystemExit as exc:
        assert exc.code == 0
    for name in ("fem_vs_lamb.png", "fem_convergence.png", "fem_zone_vs_fixed.png"):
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
