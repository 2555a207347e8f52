"""The designer's objective: the ground vibration a hump causes at the site's receivers.

A :class:`DesignSite` is a base scenario with its road's own features set aside: the
ground, the receivers, the analysis and the heavy vehicles that must cross. Each candidate
hump is centred on the base road at ``centre`` (so humps of any length face the receivers
alike) and every heavy vehicle run crosses it
through the runner's own code path (:func:`roadvib.runner.pass_loads`,
:func:`roadvib.runner.propagate` on the run's cached site, :func:`roadvib.reception.assessment.
receiver_metrics`), so a scenario written with that hump (:meth:`DesignSite.scenario_data`)
and run by ``roadvib run`` gives the same numbers. The sites are built on the first
candidate and reused by all others (the road does not enter them).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy import sparse

from roadvib import _checks, profiles, runner
from roadvib.ground.moving import PointForces, to_time_domain
from roadvib.ground.site_table import (
    lay_out_kernel,
    line_forces,
    point_spectra,
    require_fit,
    superpose_with_kernel,
)
from roadvib.motion import GroundMotion
from roadvib.profiles import Profile
from roadvib.reception import assessment
from roadvib.road import RoadSurface

if TYPE_CHECKING:
    from roadvib.ground.site import Site
    from roadvib.loads import MovingLoads
    from roadvib.reception.verdicts import Assessment
    from roadvib.scenario import Scenario

__all__ = ["OBJECTIVES", "DesignSite", "Vibration"]

#: The largest table of phases e^{-2πi f t / n_fft} a design site keeps for its point
#: forces' spectra (:meth:`DesignSite.point_spectra`) [B]: the case study's is 76 MB.
DFT_TABLE_MAX_BYTES = 256e6

#: What the designer minimises (``design.objective``): the worst PPV [m/s], the worst
#: 5-30 Hz band velocity [m/s], or the worst ratio to a standard's limit [-].
OBJECTIVES = ("ppv", "building_band", "limit_ratio")


@dataclass(frozen=True)
class Vibration:
    """The vibration of one candidate: per heavy-vehicle run (label) and receiver.

    Attributes
    ----------
    runs : tuple of str
        The runs' labels (vehicle · speed).
    ppv : ndarray, shape (n_runs, n_receivers)
        [m/s].
    building_band : ndarray, shape (n_runs, n_receivers)
        RMS velocity in the 5-30 Hz bands [m/s].
    limit_ratio : ndarray, shape (n_runs, n_receivers)
        The largest ratio to a limit of the scenario's standards [-] (nan without limits).
    ratios : tuple of tuple of dict
        Per run and receiver, each standard's ratio to its limit by the standard's name
        (e.g. ``{"DIN 4150-3": 0.10}``) [-]; standards without a limit left out.
    """

    runs: tuple[str, ...]
    ppv: np.ndarray
    building_band: np.ndarray
    limit_ratio: np.ndarray
    ratios: tuple[tuple[dict[str, float], ...], ...] = ()

    def worst(self, objective: str) -> float:
        """The worst value of ``objective`` over runs and receivers [m/s or -]."""
        values = {
            "ppv": self.ppv,
            "building_band": self.building_band,
            "limit_ratio": self.limit_ratio,
        }[objective]
        return float(np.nanmax(values))


class DesignSite:
    """The site of a design: a base scenario whose road receives each candidate hump.

    Parameters
    ----------
    sc : roadvib.scenario.Scenario
        The base scenario (ground, receivers, analysis, heavy vehicles). Its road's base
        profile is kept, its features are set aside.
    centre : float
        Where the hump's middle lies on the road [m].
    """

    def __init__(self, sc: Scenario, centre: float) -> None:
        if sc.roughness is not None:
            raise ValueError(
                "the design's base scenario must be deterministic: set its "
                'analysis.roughness_method = "realisation" (a rough road\'s spectrum is not a '
                "candidate's)"
            )
        self.scenario = sc
        self.centre = float(_checks.finite("centre", centre, "m"))
        self.base_profile = self._base_profile(sc)
        self.points = runner.propagation_points(sc)
        self._kernels: dict[int, tuple[Site, np.ndarray]] = {}
        self._sites: dict[tuple[object, ...], Site] = {}
        self._dft_table: tuple[tuple[int, int, int], np.ndarray] | None = None

    @staticmethod
    def _base_profile(sc: Scenario) -> Profile:
        data = sc.data["road"]
        if data["base"]["type"] != "flat":
            raise ValueError(
                f"the design's base road must be flat (road.base.type = 'flat'), got "
                f"{data['base']['type']!r}: a hump's vibration is judged on a smooth road"
            )
        return profiles.flat(data["length"], data["dx"], data["start"])

    def start_of(self, hump: Profile) -> float:
        """Where ``hump`` (from x = 0) starts on the road when centred on :attr:`centre` [m]:
        on the road's grid, so that every hump is sampled at the same points."""
        dx = self.base_profile.dx
        start = self.centre - 0.5 * (hump.end - hump.start)
        return self.base_profile.start + dx * round((start - self.base_profile.start) / dx)

    def road_with(self, hump: Profile) -> Profile:
        """The base road with ``hump`` (from x = 0) centred on :attr:`centre` [m]."""
        placed = Profile(hump.x - hump.start + self.start_of(hump), hump.z)
        if placed.start < self.base_profile.start or placed.end > self.base_profile.end:
            raise ValueError(
                f"the hump centred at {self.centre:g} m, {hump.length:g} m long, leaves the "
                f"road [{self.base_profile.start:g}, {self.base_profile.end:g}] m"
            )
        return self.base_profile + placed

    def vibration(self, hump: Profile) -> Vibration:
        """The vibration of every heavy-vehicle run over ``hump`` at the receivers."""
        sc = self.scenario
        surface = RoadSurface.uniform(self.road_with(hump))
        analysis = sc.data["analysis"]
        n_rec = sc.receivers.shape[0]
        ppv, band, ratio, labels = [], [], [], []
        ratios: list[tuple[dict[str, float], ...]] = []
        for run in sc.runs:
            _, propagated = runner.pass_loads(sc, surface, run)
            motion = self.receiver_motion(propagated)
            metrics = assessment.receiver_metrics(motion, analysis["frequency_max"])
            verdicts = [assessment.assess(metrics, k, sc.data["assessment"]) for k in range(n_rec)]
            ppv.append(metrics["ppv_m_s"])
            band.append(metrics["building_band_velocity_m_s"])
            ratio.append([_worst_ratio(v) for v in verdicts])
            ratios.append(tuple(_ratios(v) for v in verdicts))
            labels.append(run.label)
        return Vibration(
            tuple(labels), np.array(ppv), np.array(band), np.array(ratio), tuple(ratios)
        )

    def receiver_motion(self, loads: MovingLoads) -> GroundMotion:
        """The ground motion of ``loads`` (a propagated pass) at the scenario's receivers
        only [m, m/s, m/s²]: what :func:`roadvib.runner.propagate` gives at
        :attr:`points`, less the PPV-against-distance line, which a design does not use.

        On the superposing ground models the site's own steps
        (:meth:`roadvib.ground.site.Site.response`) with the superposition kernel laid out
        for the receivers' rows only (:meth:`receiver_kernel`: 16 B × frequencies ×
        receivers × path points, kept): the same sums, the line's rows (8 of the case
        study's 10) neither laid out nor multiplied. On the 3-D model, its own response.
        """
        from roadvib.fem import FEM3D

        sc = self.scenario
        n_rec = sc.receivers.shape[0]
        if isinstance(sc.propagator, FEM3D):
            return runner.propagate(sc, loads, self.points).select(slice(0, n_rec))
        site = self.site_of(loads)
        require_fit(site.geometry, loads, "site")
        g = site.geometry
        forces = line_forces(loads, g.wheel_lines, g.path_x[0], g.path_spacing, g.path_x.size)
        q_hat, frequency_first = self.point_spectra(forces, g.n_fft, g.frequencies.size)
        if frequency_first:  # the FFTs' layout
            u_hat = superpose_with_kernel(self.receiver_kernel(site).transpose(2, 0, 1), q_hat)
        else:  # U(r, f) = sum_p G[r, p, f] Q[p, f], both contiguous in frequency
            u_hat = np.einsum("rpf,pf->rf", self.receiver_kernel(site), q_hat)
        del q_hat
        disp, vel, acc = to_time_domain(u_hat, g.frequencies, g.n_fft, loads.n_time)
        step = {"step": "moving_load_response", **site.meta}
        return GroundMotion(
            loads.time, g.receivers[:n_rec], disp, vel, acc, dict(site.meta), processing=(step,)
        )

    def site_of(self, loads: MovingLoads) -> Site:
        """The site of ``loads`` at :attr:`points` (:func:`roadvib.runner.site_of`, its
        Green's table built once), kept by the loads' kinematics -- speed, sampling rate,
        samples, x range, wheel lines and front start, what its geometry is made of
        (:func:`roadvib.ground.site.geometry_of_loads`) -- so that a candidate, whose pass
        differs from the others' in its forces only, skips the geometry's content key;
        the site's warnings are given when it is first used."""
        position = loads.position
        key = (
            float(loads.speed),
            float(loads.sampling_rate),
            int(loads.n_time),
            float(loads.dt),
            float(position.min()),
            float(position.max()),
            float(position[0, 0]),
            tuple(float(y) for y in np.atleast_1d(loads.wheel_lines)),
        )
        site = self._sites.get(key)
        if site is None:
            site = runner.site_of(self.scenario, loads, self.points, reuse=False)
            self._sites[key] = site
            while len(self._sites) > len(self.scenario.runs):  # one per run at most
                self._sites.pop(next(iter(self._sites)))
        return site

    def point_spectra(
        self, forces: PointForces, n_fft: int, n_keep: int
    ) -> tuple[np.ndarray, bool]:
        """The rfft bins ``:n_keep`` of every path point's force history [N s]:
        :func:`roadvib.ground.site_table.point_spectra`'s numbers (to round-off, 1e-13 of
        the largest), point first, shape (n_points, n_keep), as the sparse product
        Q[f, p] = Σ_t q[p, t] e^{-2πi f t / n_fft} over the few samples t at which an axle
        loads point p (its two neighbours share each axle force), with the table
        e^{-2πi f t / n_fft} (16 B × n_time × n_keep) made once and kept: a pass loads each
        point on ~2 × (axles) × (samples per path step) samples, so this is ~20 ms where
        the FFT of every point's padded history was ~50 ms (the case study's 1254 points,
        4625 samples, 1024 of 2561 bins). Where the table would pass
        :data:`DFT_TABLE_MAX_BYTES`, or the product cost more than the FFTs, the FFTs,
        frequency first, shape (n_keep, n_points). Returns the spectra and whether they
        are frequency first."""
        n_time = forces.n_time
        table_bytes = 16.0 * n_time * n_keep
        fft_cost = forces.n_points * n_fft * max(1.0, math.log2(n_fft))
        if table_bytes > DFT_TABLE_MAX_BYTES or forces.vals.size * n_keep > fft_cost:
            return point_spectra(forces, n_fft, n_keep), True
        key = (n_time, n_fft, n_keep)
        if self._dft_table is None or self._dft_table[0] != key:
            # the phase from the exact integer t f mod n_fft (no round-off in t f)
            t = np.arange(n_time, dtype=np.int64)[:, None]
            f = np.arange(n_keep, dtype=np.int64)[None, :]
            phase = (t * f) % n_fft
            # real and imaginary parts side by side (n_time, 2 n_keep): a real product
            table = np.exp(phase * (-2j * np.pi / n_fft))
            self._dft_table = (key, table.view(np.float64))
        matrix = sparse.csr_matrix(
            (forces.vals, (forces.rows, forces.cols)), shape=(forces.n_points, n_time)
        )
        q_hat: np.ndarray = np.ascontiguousarray(matrix @ self._dft_table[1]).view(np.complex128)
        return q_hat, False

    def receiver_kernel(self, site: Site) -> np.ndarray:
        """The superposition kernel of ``site`` for the scenario's receivers,
        G[r, p, f] (receiver, path point, frequency) [m/N]
        (:func:`roadvib.ground.site_table.lay_out_kernel` of their columns, frequency
        last), made on first use and kept for the site."""
        kept = self._kernels.get(id(site))
        if kept is None or kept[0] is not site:
            n_rec = self.scenario.receivers.shape[0]
            kernel = lay_out_kernel(site.table, site.inverse[:, :n_rec])
            kept = (site, np.ascontiguousarray(kernel.transpose(1, 2, 0)))
            del kernel
            self._kernels = {id(site): kept}  # the runs of the case study share one site
        return kept[1]

    def scenario_data(self, road_csv: str, title: str) -> dict[str, Any]:
        """The base scenario's data with the road read from ``road_csv`` (the whole road
        with the hump, x and z columns) and no features: what ``roadvib run`` needs to
        reproduce a candidate's numbers."""
        data: dict[str, Any] = copy.deepcopy(self.scenario.data)
        road = data["road"]
        road["base"] = {"type": "csv", "path": road_csv}
        road.pop("features", None)
        road.pop("variants", None)
        data["title"] = title
        return data


def _ratios(assessments: Iterable[Assessment]) -> dict[str, float]:
    """Each standard's largest ratio to its limit [-], by the standard's name."""
    out: dict[str, float] = {}
    for a in assessments:
        if a.ratio is not None and np.isfinite(a.ratio):
            out[a.standard] = max(float(a.ratio), out.get(a.standard, 0.0))
    return out


def _worst_ratio(assessments: Iterable[Assessment]) -> float:
    ratios = [float(a.ratio) for a in assessments if a.ratio is not None and np.isfinite(a.ratio)]
    return max(ratios) if ratios else float("nan")
