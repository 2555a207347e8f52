"""The `make demo` job runs and writes its outputs."""

import numpy as np

from roadvib import demo


def test_demo_writes_outputs(tmp_path, capsys):
    assert demo.main(["--output", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "trapezoidal" in printed and "sinusoidal" in printed
    for name in ("axle_loads_trapezoidal.csv", "axle_loads_sinusoidal.csv", "axle_loads.png"):
        assert (tmp_path / name).stat().st_size > 0
    table = np.loadtxt(tmp_path / "axle_loads_trapezoidal.csv", delimiter=",", skiprows=1)
    assert table.shape[1] == 5  # time, and position + force of two axles
    assert np.all(table[:, 2] > 0)  # the front tyre stays on the road
