"""Watts (1992) falling-weight comparison: 12 Hz vertical velocity FRF on the Table 1 soils.

The paper (§2.2, Table 1, Fig. 2) compares the modulus of the surface vertical-velocity FRF
|iω G_zz| at 12 Hz, against distance, with Watts' falling-weight-deflectometer measurements,
for six soils at the lower and upper limits of their property ranges. The measurements are
not available here; this module computes the model curves only.

Soil properties: Young's modulus, density and Poisson ratio *as printed* in Table 1
(``roadvib/data/paper_table1_soils.csv``); the Rayleigh velocity is computed from them
(:attr:`Material.rayleigh_velocity`), not taken from the printed column, because several
printed c_R do not follow from the printed E, ν, ρ (lower limits by 5-12 %, alluvium upper by
11 %), and the printed densities look inverted between the limits (the lower E is paired with
the higher density). Damping: hysteretic loss factor 0.06 (damping ratio 3 %), a typical
small-strain soil value, matched exactly at 12 Hz by Rayleigh damping.
"""

from __future__ import annotations

import csv
import logging
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np

from roadvib import _checks
from roadvib.fem.axisymmetric.propagator import AxisymmetricFEM
from roadvib.ground.material import Material

__all__ = ["SoilCase", "Table1Result", "table1_soils", "watts_frf"]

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
