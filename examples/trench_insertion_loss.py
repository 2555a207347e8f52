"""Insertion loss of a trench beside the road, from the 3-D FE model.

An open trench (and, for comparison, one filled with a stiff material, lean concrete)
parallel to the road
at 4 m from the axis, 1 m wide, 3 m deep, in alluvium-like soil. The point load on the road
axis is the source (:meth:`roadvib.fem.FEM3D.frf_across_road`, impulse response on a quarter
model); the insertion loss is IL = 20 log10 |G_without / G_with| [dB] at the surface behind
the trench. A trench screens the Rayleigh wave once it is deeper than a good part of its
wavelength, so the loss grows with frequency.

Run: ``python examples/trench_insertion_loss.py [--quick] [--output DIR]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from roadvib.fem import FEM3D, Trench
from roadvib.ground import Material


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small, coarse run (tests)")
    parser.add_argument("--output", default="docs/figures", help="folder for the figure")
    args = parser.parse_args(argv)
    soil = Material(7.0e7, 0.40, 1800.0, loss_factor=0.05, name="alluvium")
    # a stiff fill keeps the element size of the soil; a soft fill would set a finer mesh
    # everywhere (the horizontal size follows the slowest material)
    stiff = Material(1.0e9, 0.25, 2000.0, loss_factor=0.05, name="lean concrete")
    frequency_max, radius = (8.0, 9.0) if args.quick else (12.0, 12.0)
    common = dict(frequency_max=frequency_max, radius=radius, frequency_min=frequency_max / 4)
    geometry = dict(distance=4.0, width=1.0, depth=3.0)
    bare = FEM3D([], soil, **common)
    open_trench = FEM3D([], soil, trench=Trench(**geometry), **common)
    filled = FEM3D([], soil, trench=Trench(**geometry, fill=stiff), **common)
    f = np.linspace(frequency_max / 4, frequency_max, 16)
    d = np.linspace(6.0, radius, 8)
    g0 = bare.green_zz(d[:, None], f[None, :])
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, model in (("open trench", open_trench), ("concrete-filled trench", filled)):
        loss = 20 * np.log10(np.abs(g0) / np.abs(model.frf_across_road(d[:, None], f[None, :])))
        ax.plot(f, loss.mean(axis=0), marker="o", label=f"{label}, mean over 6-{radius:g} m")
        print(label, "IL [dB] by frequency:", np.round(loss.mean(axis=0), 1).tolist())
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("insertion loss [dB]")
    ax.set_title("Trench 1 m wide, 3 m deep, 4 m from the road axis (alluvium)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out / "trench_insertion_loss.png", dpi=120)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
