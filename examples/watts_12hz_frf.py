"""Watts (1992) comparison: 12 Hz vertical-velocity FRF vs distance, paper Table 1 soils.

For each soil of paper Table 1 (``roadvib/data/paper_table1_soils.csv``), lower and upper
limits, the modulus of the vertical velocity FRF |iω G_zz| at 12 Hz against distance 2-50 m,
from the axisymmetric FEM (:func:`watts_frf` below) and from the exact Lamb solution
(``roadvib.ground.HalfSpace``), in one figure like the paper's Figure 2 (log scale). Model
curves only: Watts' measurements are not available.

Table 1 values used: Young's modulus E, Poisson ratio ν and density ρ *as printed*; the
Rayleigh velocity c_R is *computed* from them (:attr:`Material.rayleigh_velocity`), not taken
from the printed column, because several printed c_R do not follow from the printed E, ν, ρ
(lower limits by 5-12 %, alluvium upper by 11 %), and the printed densities look inverted
between the limits (the lower E is paired with the higher density); printed vs computed c_R
is written to the CSV and printed. Bare soil; damping: hysteretic loss factor 0.06 (damping
ratio 3 %) for every soil (Table 1 gives none), a typical small-strain soil value, matched
exactly at 12 Hz by Rayleigh damping.

The model part (:func:`table1_soils`, :func:`watts_frf`) is also used by the slow validation
test ``tests/validation/test_fem_axisymmetric.py``, which loads this file with
``runpy.run_path``.

Writes ``watts_12hz_frf.csv`` and ``watts_12hz_frf.png`` into the output folder.

    python examples/watts_12hz_frf.py [--output out] [--quick]
"""

from __future__ import annotations

import argparse
import csv
import logging
import math
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from roadvib import _checks
from roadvib.fem import AxisymmetricFEM
from roadvib.ground import HalfSpace
from roadvib.ground.material import Material

logger = logging.getLogger(__name__)

#: Hysteretic loss factor used for every Table 1 soil [-] (damping ratio 3 %).
WATTS_LOSS_FACTOR = 0.06
#: Frequency of the paper's comparison [Hz].
WATTS_FREQUENCY = 12.0


@dataclass(frozen=True)
class SoilCase:
    """One row of paper Table 1.

    Attributes
    ----------
    soil : str
        Soil name.
    limit : str
        ``"lower"`` or ``"upper"``.
    material : Material
        E, ν, ρ as printed, loss factor :data:`WATTS_LOSS_FACTOR`.
    printed_rayleigh_velocity : float
        c_R printed in the paper [m/s] (not used in the model).
    """

    soil: str
    limit: str
    material: Material
    printed_rayleigh_velocity: float


def table1_soils(loss_factor: float = WATTS_LOSS_FACTOR) -> list[SoilCase]:
    """The twelve soil cases of paper Table 1 (six soils, lower and upper limits).

    Parameters
    ----------
    loss_factor : float
        Hysteretic loss factor given to every soil [-].
    """
    text = resources.files("roadvib").joinpath("data/paper_table1_soils.csv").read_text()
    rows = csv.DictReader(line for line in text.splitlines() if not line.startswith("#"))
    cases = []
    for row in rows:
        material = Material(
            youngs_modulus=float(row["youngs_modulus_mpa"]) * 1e6,
            poisson_ratio=float(row["poisson_ratio"]),
            density=float(row["density_kg_m3"]),
            loss_factor=loss_factor,
            name=f"{row['soil']} ({row['limit']})",
        )
        cases.append(
            SoilCase(row["soil"], row["limit"], material, float(row["rayleigh_velocity_m_s"]))
        )
    return cases


@dataclass(frozen=True)
class Table1Result:
    """12 Hz velocity FRF modulus for every soil case.

    Attributes
    ----------
    distance : ndarray, shape (nd,)
        Surface distances [m].
    cases : list of SoilCase
        The soil cases, in row order of ``velocity_frf``.
    velocity_frf : ndarray, shape (ncases, nd)
        |iω G_zz| at 12 Hz [m/(s N)].
    """

    distance: np.ndarray
    cases: list
    velocity_frf: np.ndarray


def watts_frf(
    distance=None,
    *,
    cases: list[SoilCase] | None = None,
    frequency: float = WATTS_FREQUENCY,
    radius: float = 30.0,
    max_element_size: float = 0.5,
    elements_per_wavelength: float = 12.0,
) -> Table1Result:
    """Velocity FRF modulus |iω G_zz| at ``frequency`` vs distance for Table 1 soils.

    Each soil is an axisymmetric FE half-space with f_max = 1.25 x ``frequency`` and a damping
    zone for frequencies down to half of it. On the stiff soils the wavelength is long, so the
    element size is also capped at ``max_element_size`` to resolve the near field at 2 m.

    Parameters
    ----------
    distance : array_like, optional
        Surface distances [m]; default 2-30 m.
    cases : list of SoilCase, optional
        Default :func:`table1_soils`.
    frequency : float
        Frequency of the FRF [Hz].
    radius : float
        Physical-domain radius [m], at least the largest distance.
    max_element_size : float
        Largest element in the physical domain [m].
    elements_per_wavelength : float
        Elements per Rayleigh wavelength at frequency_max, at least [-].
    """
    frequency = _checks.positive("frequency", frequency, "Hz")
    h_max = _checks.positive("max_element_size", max_element_size, "m")
    d = np.linspace(2.0, 30.0, 29) if distance is None else np.asarray(distance, dtype=float)
    cases = table1_soils() if cases is None else cases
    frequency_max = 1.25 * frequency
    out = np.empty((len(cases), d.size))
    for k, case in enumerate(cases):
        mat = case.material
        n = max(elements_per_wavelength, mat.rayleigh_velocity / (frequency_max * h_max))
        model = AxisymmetricFEM(
            [],
            mat,
            frequency_max,
            radius=radius,
            elements_per_wavelength=n,
            frequency_min=0.5 * frequency,
            damping_band=(frequency, frequency),
        )
        g = model.green_zz(d, frequency)
        out[k] = 2 * math.pi * frequency * np.abs(g)
        logger.info(
            "%s: %d nodes, %d steps, %.1f s",
            mat.name,
            model.mesh.n_nodes,
            model.timings.get("n_steps", 0),
            model.timings.get("integration", 0.0),
        )
    return Table1Result(distance=d, cases=list(cases), velocity_frf=out)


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
