"""Paper Figure 3: a constant load moving across the 3-D FE model, with and without taper.

A constant 50 kN load moves at 8 m/s along the road axis across the 3-D model
(:class:`roadvib.fem.FEM3D`); the vertical displacement 9 m from the path is recorded.
Without a taper the load appears suddenly at the model's edge and sends a spurious pulse to
the receiver; the Hann taper (:func:`roadvib.loads.hann_taper`) removes it (D'Apuzzo et
al., §2.3). The analytical moving-load response of the exact half-space
(:meth:`roadvib.ground.HalfSpace.response`, same tapered loads) is drawn for reference.

Run: ``python examples/fem3d_figure3.py [--quick] [--output DIR]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from roadvib.fem import FEM3D
from roadvib.ground import HalfSpace, Material
from roadvib.loads import MovingLoads, hann_taper


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small, coarse run (tests)")
    parser.add_argument("--output", default="docs/figures", help="folder for the figure")
    args = parser.parse_args(argv)
    soil = Material(7.0e7, 0.40, 1800.0, retardation_time=5e-4, name="soil")
    if args.quick:
        frequency_max, fmin, half_length, rate, ramp = 4.0, 2.0, 8.0, 40.0, 0.75
    else:
        frequency_max, fmin, half_length, rate, ramp = 8.0, 1.0, 15.0, 100.0, 0.8
    speed, distance = 8.0, 9.0
    loads = MovingLoads.constant(
        50e3, speed, 2 * half_length / speed, rate, start_position=-half_length
    )
    tapered = hann_taper(loads, ramp)
    receivers = np.array([[0.0, distance]])
    model = FEM3D([], soil, frequency_max=frequency_max, frequency_min=fmin)
    raw = model.response(loads, receivers).displacement[0]
    smooth = model.response(tapered, receivers).displacement[0]
    exact = (
        HalfSpace(soil).response(tapered, receivers, frequency_max=frequency_max).displacement[0]
    )

    fig, ax = plt.subplots(figsize=(7, 4))
    t = loads.time
    ax.plot(t, 1e6 * raw, label="3-D FEM, unfiltered force")
    ax.plot(t, 1e6 * smooth, label=f"3-D FEM, Hann-tapered force ({ramp:g} s ramps)")
    ax.plot(t, 1e6 * exact, "k--", lw=1, label="exact half-space, tapered force")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical displacement, up positive [µm]")
    ax.set_title(f"50 kN load at {speed:g} m/s, receiver {distance:g} m from the path")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / "fem3d_figure3.png", dpi=120)
    peak = np.max(np.abs(smooth))
    print(
        f"upward pulse / peak settlement: unfiltered {raw.max() / peak:.3f}, "
        f"tapered {smooth.max() / peak:.3f}; peak vs exact {smooth.min() / exact.min() - 1:+.3f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
