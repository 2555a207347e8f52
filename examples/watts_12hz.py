"""Watts (1992) comparison: 12 Hz vertical-velocity FRF vs distance on the paper's Table 1 soils.

Model curves only (the measured data are not available). Writes ``watts_12hz.csv`` and
``watts_12hz.png`` into the output folder.

    python examples/watts_12hz.py [--output out] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import logging
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from roadvib.fem.watts import WATTS_LOSS_FACTOR, table1_soils, watts_frf


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="out", help="output folder")
    parser.add_argument("--quick", action="store_true", help="two soils, coarse (for tests)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)

    cases = table1_soils()
    kw = {}
    if args.quick:
        cases = [c for c in cases if c.soil == "alluvium"]
        kw = {"radius": 12.0, "max_element_size": 1.0, "elements_per_wavelength": 8.0}
    distance = np.linspace(2.0, kw.get("radius", 30.0), 15 if args.quick else 29)
    t0 = time.perf_counter()
    result = watts_frf(distance, cases=cases, **kw)
    logging.info("computed %d soil cases in %.1f s", len(cases), time.perf_counter() - t0)

    with open(out / "watts_12hz.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(
            ["soil", "limit", "computed_rayleigh_velocity_m_s", "printed_rayleigh_velocity_m_s"]
            + [f"frf_m_per_s_N_at_{x:g}_m" for x in result.distance]
        )
        for case, row in zip(result.cases, result.velocity_frf, strict=True):
            writer.writerow(
                [
                    case.soil,
                    case.limit,
                    f"{case.material.rayleigh_velocity:.1f}",
                    f"{case.printed_rayleigh_velocity:g}",
                ]
                + [f"{v:.6e}" for v in row]
            )

    fig, ax = plt.subplots(figsize=(7, 5))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    soils = list(dict.fromkeys(c.soil for c in result.cases))
    for case, row in zip(result.cases, result.velocity_frf, strict=True):
        colour = colours[soils.index(case.soil) % len(colours)]
        style = "-" if case.limit == "lower" else "--"
        ax.semilogy(result.distance, row, style, color=colour, label=f"{case.soil} ({case.limit})")
    ax.set_xlabel("distance from the load r [m]")
    ax.set_ylabel("vertical velocity FRF |iω G_zz| at 12 Hz [m/(s·N)]")
    ax.set_title(f"Axisymmetric FEM, Table 1 soils, loss factor {WATTS_LOSS_FACTOR:g}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "watts_12hz.png", dpi=120)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
