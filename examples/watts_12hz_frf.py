"""Watts (1992) comparison: 12 Hz vertical-velocity FRF vs distance, paper Table 1 soils.

For each soil of paper Table 1 (``roadvib/data/paper_table1_soils.csv``), lower and upper
limits, the modulus of the vertical velocity FRF |iω G_zz| at 12 Hz against distance 2-50 m,
from the axisymmetric FEM (``roadvib.fem.watts.watts_frf``) and from the exact Lamb solution
(``roadvib.ground.HalfSpace``), in one figure like the paper's Figure 2 (log scale). Model
curves only: Watts' measurements are not available.

Table 1 values used: Young's modulus E, Poisson ratio ν and density ρ *as printed*; the
Rayleigh velocity c_R is *computed* from them, not taken from the printed column, where the
two disagree (printed vs computed c_R is written to the CSV and printed). Bare soil, loss
factor 0.06 for every soil (Table 1 gives no damping).

Writes ``watts_12hz_frf.csv`` and ``watts_12hz_frf.png`` into the output folder.

    python examples/watts_12hz_frf.py [--output out] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from roadvib.fem.watts import WATTS_FREQUENCY, WATTS_LOSS_FACTOR, table1_soils, watts_frf
from roadvib.ground import HalfSpace


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="out", help="output folder")
    parser.add_argument("--quick", action="store_true", help="alluvium only, coarse (tests)")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)

    cases = table1_soils()
    kw = {"radius": 50.0}
    if args.quick:
        cases = [c for c in cases if c.soil == "alluvium"]
        kw = {"radius": 12.0, "max_element_size": 1.0, "elements_per_wavelength": 8.0}
    distance = np.linspace(2.0, kw["radius"], 12 if args.quick else 49)
    t0 = time.perf_counter()
    result = watts_frf(distance, cases=cases, **kw)
    logging.info("FEM: %d soil cases in %.1f s", len(cases), time.perf_counter() - t0)
    w = 2 * math.pi * WATTS_FREQUENCY
    exact = np.array(
        [w * np.abs(HalfSpace(c.material).green_zz(distance, WATTS_FREQUENCY)) for c in cases]
    )
    deviation = result.velocity_frf / exact - 1
    print("Table 1 values used: E, nu, rho as printed; c_R computed from them.")
    print(
        f"{'soil':14s} {'limit':6s} {'c_R printed':>11s} {'c_R used':>9s} "
        f"{'max |FEM/exact-1|':>18s}"
    )
    for case, dev in zip(cases, deviation, strict=True):
        print(
            f"{case.soil:14s} {case.limit:6s} {case.printed_rayleigh_velocity:11.0f} "
            f"{case.material.rayleigh_velocity:9.1f} {np.abs(dev).max():18.2%}"
        )

    with open(out / "watts_12hz_frf.csv", "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(
            [
                "soil",
                "limit",
                "model",
                "printed_rayleigh_velocity_m_s",
                "used_rayleigh_velocity_m_s",
            ]
            + [f"frf_m_per_s_N_at_{x:g}_m" for x in distance]
        )
        for case, fem, ref in zip(cases, result.velocity_frf, exact, strict=True):
            for model, row in (("fem", fem), ("halfspace", ref)):
                writer.writerow(
                    [
                        case.soil,
                        case.limit,
                        model,
                        f"{case.printed_rayleigh_velocity:g}",
                        f"{case.material.rayleigh_velocity:.1f}",
                    ]
                    + [f"{v:.6e}" for v in row]
                )

    fig, ax = plt.subplots(figsize=(8, 6))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    soils = list(dict.fromkeys(c.soil for c in cases))
    every = max(1, distance.size // 12)
    for case, fem, ref in zip(cases, result.velocity_frf, exact, strict=True):
        colour = colours[soils.index(case.soil) % len(colours)]
        style = "-" if case.limit == "lower" else "--"
        marker = "o" if case.limit == "lower" else "s"
        label = f"{case.soil.replace('_', ' ')} ({case.limit})"
        ax.semilogy(distance, fem, style, color=colour, label=label)
        ax.semilogy(
            distance[::every], ref[::every], marker, color=colour, mfc="none", ms=4, ls="none"
        )
    ax.plot([], [], "k-", label="FEM (lines)")
    ax.plot([], [], "ko", mfc="none", ls="none", label="exact HalfSpace (markers)")
    ax.set_xlabel("distance from the load r [m]")
    ax.set_ylabel("vertical velocity FRF |v/F| at 12 Hz [m/(s·N)]")
    ax.set_title(
        f"Paper Table 1 soils (E, ν, ρ as printed), loss factor {WATTS_LOSS_FACTOR:g}: "
        "FEM vs exact",
        fontsize=10,
    )
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "watts_12hz_frf.png", dpi=120)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
