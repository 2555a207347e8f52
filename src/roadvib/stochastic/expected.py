"""The expected passage over a rough road: one computation instead of many realisations.

:func:`expected_passage` combines the deterministic pass (the static loads and any road
features, propagated as usual) with the response to the roughness (its harmonic basis,
:mod:`roadvib.stochastic.passage`) into the expectations and quantiles of the numbers a
realisation's :func:`roadvib.reception.assessment.receiver_metrics` gives, under the same keys
where the meaning is the same (:meth:`PassageStatistics.receiver_metrics`).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
import numpy.typing as npt

from roadvib.interop import Exportable
from roadvib.reception import metrics
from roadvib.reception.building.model import apply_transfer
from roadvib.reception.weighting import apply_weighting, event_estimated_vdv
from roadvib.stochastic import statistics as st
from roadvib.stochastic.passage import HarmonicBasis, harmonic_bases, iter_harmonic_bases

if TYPE_CHECKING:
    from roadvib.ground.site import Site, SiteGeometry
    from roadvib.loads import MovingLoads
    from roadvib.motion import GroundMotion
    from roadvib.reception.building import Building
    from roadvib.stochastic.psd import RoughnessPSD
    from roadvib.vehicles.model import VehicleModel

_T = TypeVar("_T")

__all__ = ["PassageStatistics", "contact_force_std", "expected_passage"]


@dataclass
class PassageStatistics(Exportable):
    """Expected numbers of one passage at each receiver [SI]; arrays over receivers.

    ``to_dataframe(table)`` gives the tables ``"bands"`` (receiver × band energies),
    ``"receivers"`` (PPV quantiles and the other expectations), ``"spectrum"``, ``"time"``
    and ``"ppv_distribution"``; ``to_xarray()`` all of them (the draws, ``extra_ppv`` and
    ``derived`` only in ``save``); ``plot(kind="spectrum" | "ppv")``.

    Attributes
    ----------
    mean : GroundMotion
        The deterministic pass (smooth road with its features) at the receivers.
    velocity_std : ndarray, shape (n_rec, n_time)
        Standard deviation of the random velocity [m/s].
    frequency : ndarray, shape (n_freq,)
        [Hz].
    velocity_esd : ndarray, shape (n_rec, n_freq)
        Expected energy spectral density E|V(f)|² of the whole velocity [m²]
        (∫ v² dt = 2 ∫_0^∞ E|V|² df).
    esd_p05, esd_p95 : ndarray, shape (n_rec, n_freq)
        5 and 95 % quantiles of |V(f)|² (a Gaussian bin with a deterministic mean:
        noncentral chi-square with 2 degrees of freedom) [m²].
    bands : list of dict
        Per receiver :func:`~roadvib.stochastic.statistics.band_energy_statistics`.
    ppv : list of dict
        Per receiver: ``mean``, ``p05``, ``p50``, ``p95`` of the PPV [m/s], and the CDF
        (``levels`` [m/s], ``cdf`` [-]).
    peak_displacement : ndarray, shape (n_rec,)
        Expected peak displacement [m].
    wm_event_maximum, vdv_wb, fta_peak_rms : ndarray, shape (n_rec,)
        Expected Wm event maximum [m/s²], VDV (Wb) [m/s^1.75], peak 1 s running RMS
        velocity [m/s].
    evdv_wb : ndarray, shape (n_rec,)
        eVDV (Wb) of the expected power E a_w² [m/s^1.75]
        (:func:`roadvib.reception.weighting.event_estimated_vdv`).
    wb_energy : ndarray, shape (n_rec,)
        Expected E ∫ a_w² dt of the Wb-weighted acceleration [m²/s³].
    event_duration : ndarray, shape (n_rec,)
        The eVDV's event duration on the expected power [s].
    extra_ppv : list of dict
        PPV ``mean`` and quantiles [m/s] at the points past ``n_full`` (:func:`expected_passage`).
    """

    mean: object
    velocity_std: np.ndarray
    frequency: np.ndarray
    velocity_esd: np.ndarray
    esd_p05: np.ndarray
    esd_p95: np.ndarray
    bands: list[dict[str, Any]]
    ppv: list[dict[str, Any]]
    peak_displacement: np.ndarray
    wm_event_maximum: np.ndarray
    vdv_wb: np.ndarray
    fta_peak_rms: np.ndarray
    evdv_wb: np.ndarray | None = None
    wb_energy: np.ndarray | None = None
    event_duration: np.ndarray | None = None
    #: per receiver, sorted Gaussian draws of the passage's Wm event maximum [m/s²] and peak
    #: 1 s running RMS velocity [m/s] (statistics.sampled_running_maxima)
    wm_event_maximum_draws: np.ndarray | None = None
    fta_peak_rms_draws: np.ndarray | None = None
    extra_ppv: list[dict[str, float]] = field(default_factory=list)
    #: the statistics of the motions derived from the receivers by a linear filter (the
    #: locations of a building, :func:`expected_passage`'s ``derived``), in order
    derived: list[PassageStatistics] = field(default_factory=list)

    def receiver_metrics(self) -> dict[str, Any]:
        """The keys of :func:`roadvib.reception.assessment.receiver_metrics`, as expectations: PPV
        and peaks their expected values, band velocities the roots of the expected band
        mean squares (levels of the expected energy), the dominant frequency the peak of
        the expected spectrum from 1 Hz (method ``spectral``)."""
        duration = self.bands[0]["duration_s"]
        band_ms = np.array([b["mean"] for b in self.bands]) / duration
        nominal = self.bands[0]["band_nominal_hz"]
        building = (nominal >= 5.0) & (nominal <= 30.0)
        # the peak of the expected spectrum from 1 Hz, where the structural tables start
        # (below it the quasi-static bowl of the static loads would always win)
        above = self.frequency >= 1.0
        peak_f = self.frequency[above][np.argmax(self.velocity_esd[:, above], axis=1)]
        return {
            "ppv_m_s": np.array([p["mean"] for p in self.ppv]),
            "peak_displacement_m": self.peak_displacement,
            "dominant_frequency_hz": peak_f,
            "dominant_frequency_method": ["spectral"] * len(self.ppv),
            "band_nominal_hz": nominal,
            "band_velocity_m_s": np.sqrt(band_ms),
            "band_level_db": metrics.velocity_level(np.sqrt(band_ms)),
            "band_energy_m2_s": band_ms * duration,
            "building_band_velocity_m_s": np.sqrt(band_ms[:, building].sum(axis=1)),
            "wm_event_maximum_m_s2": self.wm_event_maximum,
            "vdv_wb_m_s175": self.vdv_wb,
            "evdv_wb_m_s175": self.evdv_wb,
            "wb_energy_m2_s3": self.wb_energy,
            "event_duration_s": self.event_duration,
            "fta_level_vdb": metrics.velocity_level(
                self.fta_peak_rms, reference=metrics.VELOCITY_REFERENCE_VDB
            ),
            # the laws of one passage's event maxima, as sorted draws (a day of traffic
            # takes its percentiles and counts from them: roadvib.reception.exposure)
            "wm_event_maximum_draws_m_s2": self.wm_event_maximum_draws,
            # (None without draws, as a deterministic passage: exposure.law_of)
            "fta_level_draws_vdb": None
            if self.fta_peak_rms_draws is None
            else metrics.velocity_level(
                np.maximum(self.fta_peak_rms_draws, 1e-300),
                reference=metrics.VELOCITY_REFERENCE_VDB,
            ),
        }


#: The parameters of :func:`expected_passage` that were positional up to roadvib 0.1.0's
#: unreleased state and are keyword-only now, in their old order (a positional call still
#: works, with a FutureWarning that shows the keyword call).
_FORMERLY_POSITIONAL = ("taper", "vehicle", "psd", "mean_motion")


def _keywords_from_positional(
    func: Callable[..., PassageStatistics],
) -> Callable[..., PassageStatistics]:
    """Accept :func:`expected_passage`'s old positional call (six arguments) with a
    FutureWarning that shows the keyword call; the signature shown is the new one."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> PassageStatistics:
        extra = args[2:]
        if extra:
            if len(extra) > len(_FORMERLY_POSITIONAL):
                raise TypeError(
                    f"expected_passage takes 2 positional arguments (site, loads), got {len(args)}"
                )
            names = _FORMERLY_POSITIONAL[: len(extra)]
            clash = [n for n in names if n in kwargs]
            if clash:
                raise TypeError(f"expected_passage got multiple values for {', '.join(clash)}")
            warnings.warn(
                "expected_passage(site, loads, taper, vehicle, psd, mean_motion) is deprecated: "
                "pass them by keyword, expected_passage(site, loads, "
                + ", ".join(f"{n}={n}" for n in names)
                + ")",
                FutureWarning,
                stacklevel=2,
            )
            kwargs.update(zip(names, extra, strict=True))
        return func(*args[:2], **kwargs)

    return wrapper


@_keywords_from_positional
def expected_passage(
    site: Site,
    loads: MovingLoads,
    *,
    taper: npt.ArrayLike,
    vehicle: VehicleModel,
    psd: RoughnessPSD,
    mean_motion: GroundMotion | None = None,
    band_high: float = 100.0,
    n_full: int | None = None,
    derived: Sequence[tuple[int, Building, GroundMotion]] = (),
) -> PassageStatistics:
    """The statistics of one passage over a rough road at the site's receivers.

    From a scenario (``analysis.roughness_method = "spectral"``) in one call:
    :func:`roadvib.runner.expected_passage_for`, the runner's own path.

    Parameters
    ----------
    site : roadvib.ground.Site
        The site of the passage.
    loads : MovingLoads
        Propagated loads of the deterministic pass (smooth road and its features).
    taper : array_like, shape (n_time,)
        Keyword-only. The window of the propagated record [-]
        (``loads.window(..., return_taper=True)`` returns it).
    vehicle : VehicleModel
        Keyword-only. Linear (bilateral) vehicle.
    psd : RoughnessPSD
        Keyword-only. The roughness.
    mean_motion : GroundMotion, optional
        Keyword-only. The deterministic pass at the receivers [m, m/s, m/s²]; default
        ``site.response(loads)`` (pass it when it is already computed).
    band_high : float
        Highest 1/3-octave band [Hz], lowered to the highest band the site's
        ``frequency_max`` holds in full
        (:func:`roadvib.reception.metrics.highest_complete_band`), as
        :func:`roadvib.reception.assessment.receiver_metrics` does.
    n_full : int, optional
        The first ``n_full`` receivers get every statistic; the others their PPV only
        (:attr:`PassageStatistics.extra_ppv`; a distance line). Default all.
    derived : sequence of (int, Building, GroundMotion)
        Motions that are receiver ``r`` (< ``n_full``) through a linear filter -- the
        locations of a :class:`roadvib.reception.building.Building` and their deterministic motion
        (``building.motion(mean_motion, r)``). Each gets every statistic, in
        :attr:`PassageStatistics.derived` (in order): a linear filter of a Gaussian passage
        is the same filter of its mean and of each harmonic response.

    The positional call of roadvib up to this release,
    ``expected_passage(site, loads, taper, vehicle, psd, mean_motion)``, still works and
    issues a FutureWarning.
    """
    if mean_motion is None:
        mean_motion = site.response(loads)
    taper = np.asarray(taper, dtype=float)
    n_points = site.geometry.receivers.shape[0]
    n_full = n_points if n_full is None else int(n_full)
    band_high = min(band_high, metrics.highest_complete_band(site.geometry.frequency_max))
    bases = harmonic_bases(site, loads, taper, vehicle, psd, range(n_full))
    stats = _statistics(site.geometry, mean_motion.select(slice(0, n_full)), bases, band_high)
    # the other points' bases one at a time (each reduced to its PPV at once), and the
    # building's locations one at a time: a basis is 0.1-0.4 GB
    extra = iter_harmonic_bases(site, loads, taper, vehicle, psd, range(n_full, n_points), ())
    stats.extra_ppv = _peak_statistics(mean_motion.select(slice(n_full, None)), extra)
    for r, building, motion in derived:
        filtered = _filtered_bases(bases[r], building, site.geometry.frequencies)
        stats.derived.append(_statistics(site.geometry, motion, filtered, band_high))
    return stats


#: Largest padded transform of a block of harmonic responses filtered at once by a
#: building's transfer function [B].
FILTER_BLOCK_BYTES = 32e6


def _filtered_bases(
    basis: HarmonicBasis, building: Building, frequencies: npt.NDArray[np.float64]
) -> Iterator[HarmonicBasis]:
    """The harmonic basis of each of ``building.locations``: ``basis`` through the
    building's transfer functions (an exact analogue filter on each h_i(t)); made when the
    next is asked for (an iterator), each array its own (not a view of the padded
    transform)."""
    rate = basis.sampling_rate
    gains = np.abs(building.transfers(frequencies)) ** 2
    for j in range(gains.shape[0]):

        def through(h: npt.NDArray[np.complex128], j: int = j) -> npt.NDArray[np.complex128]:
            def row(f: npt.NDArray[Any]) -> npt.NDArray[np.complex128]:
                gain: npt.NDArray[np.complex128] = building.transfers(f)[j]
                return gain

            # the filter acts on each row alone: a block of rows at a time bounds the
            # padded transforms' memory (FILTER_BLOCK_BYTES), the same numbers
            out = np.empty_like(h)
            n_fft = h.shape[-1] + int(np.ceil(building.settling_time * rate))
            step = max(1, int(FILTER_BLOCK_BYTES // (16 * n_fft)))
            for a in range(0, h.shape[0], step):
                out[a : a + step] = apply_transfer(
                    h[a : a + step], rate, row, building.settling_time
                )
            return out

        yield replace(
            basis,
            displacement=through(basis.displacement),
            velocity=through(basis.velocity),
            acceleration=through(basis.acceleration),
            velocity_spectrum=basis.velocity_spectrum * gains[j],
            weighted={name: through(h) for name, h in basis.weighted.items()},
        )


def _numbered(items: Iterable[_T]) -> Iterator[tuple[int, _T]]:
    """(0, item), (1, item), ... as ``enumerate``, but holding no item once the loop has
    taken it: ``enumerate`` keeps its last pair until the next item is made, so a loop over
    an iterator of harmonic bases would hold two at a time."""
    r = 0
    for item in items:
        yield r, item
        del item
        r += 1  # noqa: SIM113 (enumerate would keep the last item: the docstring)


def _peak_statistics(
    mean_motion: GroundMotion, bases: Iterable[HarmonicBasis]
) -> list[dict[str, float]]:
    """PPV mean and quantiles of each basis (the points that get only their PPV), counted
    over Gaussian draws as at the receivers (:func:`_statistics`)."""
    out: list[dict[str, float]] = []
    for r, basis in _numbered(bases):
        m_v = mean_motion.velocity[r]
        levels = st.peak_levels(m_v, basis.velocity_variance)
        cdf = st.sampled_peak_distribution(m_v, *basis.real_basis("velocity"), levels)
        out.append(st.peak_summary(levels, cdf))
        del basis  # before the next is made (``bases`` may make them one at a time)
    return out


def _statistics(
    geometry: SiteGeometry,
    mean_motion: GroundMotion,
    bases: Iterable[HarmonicBasis],
    band_high: float,
) -> PassageStatistics:
    """Every statistic of the motion ``mean_motion`` + the random part of ``bases``, row
    by row (the module docstring's expectations). The peaks' laws are counted over
    Gaussian draws of the passage
    (:func:`~roadvib.stochastic.statistics.sampled_peak_distribution`), in the free field
    as at a building's locations: Rice's up-crossings with Poisson crossings
    (:func:`~roadvib.stochastic.statistics.peak_distribution`) put 11.6-12.1 % of 768
    Gaussian roads' PPVs below their 5 % quantile and the expected PPV 2.8-3.5 % high on
    the bus example (the crossings of a passage come in clumps), and a floor's
    narrow-band ringing 27 % high."""
    rate = mean_motion.sampling_rate
    dt = 1.0 / rate
    n_freq = geometry.frequencies.size
    # deterministic spectrum on the site's grid (continuous transform) [m]
    mean_spec = np.fft.rfft(mean_motion.velocity, n=geometry.n_fft, axis=1)[:, :n_freq] * dt
    keys: tuple[str, ...] = (
        "std",
        "esd",
        "p05",
        "p95",
        "bands",
        "ppv",
        "disp",
        "wm",
        "vdv",
        "evdv",
        "fta",
    )
    keys += ("wm_draws", "fta_draws", "wb_energy", "event_duration")
    out: dict[str, list[Any]] = {k: [] for k in keys}
    for r, basis in _numbered(bases):
        m_v = mean_motion.velocity[r]
        m_a = mean_motion.acceleration[r]
        m_d = mean_motion.displacement[r]
        var_v = basis.velocity_variance
        out["std"].append(np.sqrt(var_v))
        # spectrum: |M + Y|², Y complex Gaussian of variance E|Y|² (2 dof noncentral χ²)
        noise = basis.velocity_spectrum
        det = np.abs(mean_spec[r]) ** 2
        out["esd"].append(det + noise)
        lo, hi = _noncentral_quantiles(det, noise)
        out["p05"].append(lo)
        out["p95"].append(hi)
        weights, real = basis.real_basis("velocity")
        out["bands"].append(st.band_energy_statistics(m_v, weights, real, rate, band_high))
        levels = st.peak_levels(m_v, var_v)
        var_d = basis.weight @ (np.abs(basis.displacement) ** 2)
        d_levels = st.peak_levels(m_d, var_d)
        cdf = st.sampled_peak_distribution(m_v, weights, real, levels)
        d_cdf = st.sampled_peak_distribution(m_d, *basis.real_basis("displacement"), d_levels)
        out["ppv"].append({**st.peak_summary(levels, cdf), "levels": levels, "cdf": cdf})
        out["disp"].append(st.peak_summary(d_levels, d_cdf)["mean"])
        m_w = apply_weighting(m_a, rate, weighting="Wm")
        var_w = basis.weight @ (np.abs(basis.weighted["Wm"]) ** 2)
        out["wm"].append(st.expected_running_maximum(m_w**2 + var_w, rate))
        # the laws of the event maxima (a period's percentile needs their spread)
        wm = basis.weighted["Wm"]
        wm_real = np.concatenate([wm.real, wm.imag])
        out["wm_draws"].append(st.sampled_running_maxima(m_w, weights, wm_real, rate))
        out["fta_draws"].append(st.sampled_running_maxima(m_v, weights, real, rate))
        m_b = apply_weighting(m_a, rate, weighting="Wb")
        var_b = basis.weight @ (np.abs(basis.weighted["Wb"]) ** 2)
        out["vdv"].append(st.expected_vdv(m_b, var_b, rate))
        # the estimate on the expected power E a_w² (BS 6472-1's eVDV is a mean square)
        evdv, event_duration = event_estimated_vdv(m_b**2 + var_b, rate)
        out["evdv"].append(float(evdv[0]))
        out["event_duration"].append(float(event_duration[0]))
        out["wb_energy"].append(float(np.sum(m_b**2 + var_b)) / rate)
        out["fta"].append(st.expected_running_maximum(m_v**2 + var_v, rate))
        del basis, real, wm, wm_real  # before the next basis is made (an iterator's)
    return PassageStatistics(
        mean=mean_motion,
        velocity_std=np.array(out["std"]),
        frequency=geometry.frequencies,
        velocity_esd=np.array(out["esd"]),
        esd_p05=np.array(out["p05"]),
        esd_p95=np.array(out["p95"]),
        bands=out["bands"],
        ppv=out["ppv"],
        peak_displacement=np.array(out["disp"]),
        wm_event_maximum=np.array(out["wm"]),
        vdv_wb=np.array(out["vdv"]),
        evdv_wb=np.array(out["evdv"]),
        wb_energy=np.array(out["wb_energy"]),
        event_duration=np.array(out["event_duration"]),
        fta_peak_rms=np.array(out["fta"]),
        wm_event_maximum_draws=np.array(out["wm_draws"]),
        fta_peak_rms_draws=np.array(out["fta_draws"]),
    )


def _noncentral_quantiles(
    det: npt.NDArray[np.float64], noise: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """5 and 95 % quantiles of |M + Y|² with |M|² = ``det`` and E|Y|² = ``noise``: a
    noncentral chi-square with 2 degrees of freedom scaled by noise / 2."""
    from scipy import stats

    scale = np.maximum(noise, 1e-300) / 2.0
    nc = det / scale
    return (
        scale * stats.ncx2.ppf(0.05, 2, nc),
        scale * stats.ncx2.ppf(0.95, 2, nc),
    )


def contact_force_std(
    vehicle: VehicleModel, psd: RoughnessPSD, speed: float, n_points: int = 4000
) -> np.ndarray:
    """Standard deviation of each contact point's dynamic force on the rough road [N].

    σ_F² = ∫ G_d(n) |H(n v)|² dn over the PSD's band (``load_transfer``, n [cycles/m];
    log-spaced trapezoid): a cosine A cos(κx + φ) presses A Re[H e^{i(κx + φ)}], of
    variance A² |H|² / 2 = G_d Δn |H|².
    """
    low, high = psd.band
    n = np.geomspace(low, min(high, 1e3), n_points)
    transfer = vehicle.load_transfer(n * speed, speed)  # (n_contacts, n)
    std: npt.NDArray[np.float64] = np.sqrt(np.trapezoid(psd(n) * np.abs(transfer) ** 2, n, axis=-1))
    return std
