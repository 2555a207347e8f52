"""The planned cost of a run: peak memory [B] and wall time [s], each piece from the plan.

Nothing is computed that the run would compute: the pieces follow from the sites
(:func:`roadvib.runner.site_plan`: path points, distances, frequencies), the finite-element
plan (:func:`roadvib.runner.plan`: each model's :class:`~roadvib.fem.integrate.RunEstimate`),
the map's geometry and the cases. Each piece's time is a measured throughput on the
project's 2-core machine times the work of the piece (``benchmarks/bench_plan.py`` measures
them and prints predicted against measured for the shipped examples); the whole is meant to
be right within a factor of 2 on an idle machine (``docs/performance.md``), slower on a
machine other jobs share.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from roadvib import runner

if TYPE_CHECKING:
    from roadvib.ground.site import SiteGeometry
    from roadvib.scenario.loader import Scenario

__all__ = [
    "Estimate",
    "Piece",
    "estimate",
    "green_seconds",
    "map_cost",
    "site_seconds",
    "spectral_memory",
    "spectral_seconds",
]

# -- throughputs (benchmarks/bench_plan.py --calibrate, the project's 2-core machine) ---------
#: Start of ``roadvib run``: the interpreter, numpy, scipy, matplotlib, the scenario read and
#: checked [s].
START_SECONDS = 2.0
#: A vehicle pass (run three times per case: the check, the plan, the run): per sample and
#: contact load [s], frequency method; the time-domain method (a unilateral contact) ×
#: :data:`TIME_METHOD_FACTOR`; plus a fixed part [s].
PASS_PER_SAMPLE = 0.3e-6
PASS_FIXED = 5e-3
TIME_METHOD_FACTOR = 8.0
#: The layered Green's functions: per call; per frequency and layer interface, and per
#: distance and frequency, each × (1 + r_max / :data:`LAYERED_DISTANCE_SCALE`) (the
#: wavenumber quadrature refines with the largest distance) [s]. Fitted on 72 grids of 50-400
#: distances × 100-400 frequencies up to 30-120 m and 25-100 Hz, two and three layers: within
#: a factor 2 of each (the machine's noise is half of that).
LAYERED_PER_CALL = 0.08
LAYERED_PER_FREQUENCY_LAYER = 0.1e-3
LAYERED_PER_ENTRY = 1.4e-6
LAYERED_DISTANCE_SCALE = 100.0
#: The half-space's: per call, per distance and frequency (closed-form parts), per unit of
#: quadrature work (the wavenumber integral's nodes grow like x = k_s r) [s]. Fitted on 36
#: grids as above: within 0.87-1.14 of each.
HALF_SPACE_PER_CALL = 8e-3
HALF_SPACE_PER_ENTRY = 0.77e-6
HALF_SPACE_PER_WORK = 0.29e-6
#: The far field's (a Hankel function) and the axisymmetric FE's (a spline of its impulse
#: response) per distance and frequency [s].
FAR_FIELD_PER_ENTRY = 0.4e-6
AXISYMMETRIC_PER_ENTRY = 0.2e-6
#: Any other propagator, per distance and frequency [s].
OTHER_PER_ENTRY = 5e-6
#: The spline from the distance grid to every distance, per distance and frequency [s]
#: (measured 15-19 ns on four examples' sites).
SPLINE_PER_ENTRY = 20e-9
#: The superposition kernel G[f, r, p] laid out once per site, per entry [s] (11-14 ns).
KERNEL_PER_ENTRY = 15e-9
#: A case through its site: per kernel entry (the matrix product), per path point and FFT
#: sample (the forces' transforms), per receiver and FFT sample (back to time) [s]
#: (0.007-0.21 s a case on four examples' sites, the model 0.02-0.19 s).
RESPONSE_PER_ENTRY = 5e-9
RESPONSE_PER_POINT_SAMPLE = 6e-9
RESPONSE_PER_RECEIVER_SAMPLE = 50e-9
#: The receiver metrics and verdicts of a case: per case, per receiver [s].
METRICS_PER_CASE = 0.05
METRICS_PER_RECEIVER = 5e-3
#: The expected passage over a rough road (spectral path) of a propagated record of
#: :data:`SPECTRAL_REFERENCE_SAMPLES` samples: fixed, per receiver (every statistic), per
#: distance-line point (the PPV only) [s]; × (samples / reference) ** 1.6 (the harmonics
#: grow with the stretch as the record does). Measured on ``examples/rough_road_spectral``
#: with 2 and 6 receivers, 1 and 8 line points, 819 and 2739 samples: 0.40-2.76 s.
SPECTRAL_FIXED = 0.17
SPECTRAL_PER_RECEIVER = 0.073
SPECTRAL_PER_LINE = 0.086
SPECTRAL_REFERENCE_SAMPLES = 819
SPECTRAL_EXPONENT = 1.6
#: The vibration map on its prepared table: per grid node, and per node and FFT sample [s]
#: (1.25 s for 3538 nodes x 1080 samples, 2.29 s for 3422 x 5400).
MAP_PER_NODE = 0.27e-3
MAP_PER_NODE_SAMPLE = 73e-9
#: The report: fixed (its figures, the first drawing of a process paying matplotlib's
#: set-up), per case [s]; the result files per receiver sample [s] (1.9-2.9 s for 1-4 cases
#: of three examples when drawn a second time in one process; 3.4-3.9 s in a fresh one).
REPORT_SECONDS = 3.0
REPORT_PER_CASE = 0.2
WRITE_PER_SAMPLE = 2e-6
#: Peak working memory of a map beside its table, per byte of the planned blocks [-]
#: (``examples/site_assessment.toml``: 0.39 GB peak with its map, 0.50 GB planned).
MAP_WORK_FACTOR = 1.0
#: The spectral path's harmonic bases, per squared sample of the longest propagated record
#: [B]: ~0.22 harmonics per sample, 16 B per harmonic, sample and quantity, five
#: quantities, the receiver's basis and its statistics' transforms held at once; × 3 with
#: a building (its locations' filtered bases are made beside the receiver's). Measured
#: (GNU time) 1.35 GB on ``examples/site_assessment.toml`` with roughness_method =
#: "spectral" (4464 samples, a building), 0.23 GB on ``rough_road_spectral`` (819).
SPECTRAL_BYTES_PER_SAMPLE2 = 13.2
SPECTRAL_BUILDING_FACTOR = 3.0


@dataclass(frozen=True)
class Piece:
    """One part of a run: what it is, its expected wall time [s] and over how many of what
    (``count`` cases, or sites)."""

    what: str
    seconds: float
    count: int = 1
    unit: str = "case"


@dataclass
class Estimate:
    """The planned cost of a run of one scenario.

    Attributes
    ----------
    method : str
        How it is computed, in scenario terms ("layered ground", "3-D finite elements",
        with "spectral rough road" and "vibration map" when asked).
    cases : int
        Road variants × vehicles × speeds [-].
    memory : float
        Planned peak memory [B].
    seconds : float
        Expected wall time of ``roadvib run`` [s] (within a factor 2 on an idle machine).
    pieces : list of Piece
        Where the time goes, in the run's order.
    memory_text : str
        How the peak comes about.
    """

    method: str
    cases: int
    memory: float
    seconds: float
    pieces: list[Piece] = field(default_factory=list)
    memory_text: str = ""


def _entries_work(propagator: Any, distances: npt.ArrayLike, frequencies: npt.ArrayLike) -> float:
    """The half-space's quadrature work: sum over (r, f) of max(k_s r, 10), or over the
    x-grid of step 0.3 when one damping factor serves every frequency and it is the
    smaller (:meth:`roadvib.ground.halfspace.HalfSpace._integral`) [-]."""
    m = propagator.material
    k = 2 * np.pi * np.abs(np.asarray(frequencies, dtype=float)) / m.shear_wave_velocity
    r = np.sort(np.asarray(distances, dtype=float).ravel())
    # sum over r and k of max(k r, 10) without the (r, k) array: for each k the distances
    # below 10 / k count 10 each, those above k r
    tail = np.concatenate([np.cumsum(r[::-1])[::-1], [0.0]])
    below = np.searchsorted(r, 10.0 / np.maximum(k, 1e-300), side="left")
    direct = float(np.sum(10.0 * below + k * tail[below]))
    x_max = float(k.max(initial=0.0) * r[-1]) if r.size else 0.0
    grid = float(np.maximum(np.arange(1.0, max(x_max, 2.0) + 0.6, 0.3), 10.0).sum())
    one_phi = m.retardation_time == 0
    if one_phi and r.size * k.size > 2000 and grid < direct / 2:
        return grid
    return direct


def green_seconds(
    propagator: object, distances: npt.ArrayLike, frequencies: npt.ArrayLike
) -> float:
    """Expected time of ``propagator.green_zz`` on ``distances`` [m] × ``frequencies`` [Hz]
    (one call, every pair) [s]."""
    from roadvib.fem import AxisymmetricFEM
    from roadvib.ground import FarField, HalfSpace, LayeredHalfSpace

    distances = np.asarray(distances, dtype=float)
    frequencies = np.asarray(frequencies, dtype=float)
    entries = float(distances.size * frequencies.size)
    if isinstance(propagator, LayeredHalfSpace):
        interfaces = len(propagator.layers) + 1
        scale = 1.0 + float(distances.max(initial=0.0)) / LAYERED_DISTANCE_SCALE
        per_frequency = LAYERED_PER_FREQUENCY_LAYER * interfaces
        work = frequencies.size * per_frequency + LAYERED_PER_ENTRY * entries
        return LAYERED_PER_CALL + scale * work
    if isinstance(propagator, HalfSpace):
        work = _entries_work(propagator, distances, frequencies)
        return HALF_SPACE_PER_CALL + HALF_SPACE_PER_ENTRY * entries + HALF_SPACE_PER_WORK * work
    if isinstance(propagator, FarField):
        return FAR_FIELD_PER_ENTRY * entries
    if isinstance(propagator, AxisymmetricFEM):
        return AXISYMMETRIC_PER_ENTRY * entries
    return OTHER_PER_ENTRY * entries


def site_seconds(geometry: SiteGeometry) -> tuple[float, float]:
    """(building the site, each case through it) [s] for a
    :class:`~roadvib.ground.site.SiteGeometry`: its Green's functions on the distance grid,
    the spline to every distance, the kernel's layout; the forces' transforms, the matrix
    product and the transform back."""
    from roadvib.ground.moving import distance_grid
    from roadvib.ground.site import KERNEL_MAX_BYTES

    g = geometry
    uniq = np.unique(np.round(g.distances, 9))
    rows = uniq
    if g.shortest_wavelength is not None:
        grid = distance_grid(float(uniq[0]), float(uniq[-1]), g.shortest_wavelength)
        rows = grid if grid.size < uniq.size else uniq
    n_f = g.frequencies.size
    build = green_seconds(g.propagator, rows, g.frequencies)
    # the site keeps the spline: its values at every distance are evaluated when the
    # kernel's rows are made (a case's blocks, or the kernel laid out for a shared site)
    spline = SPLINE_PER_ENTRY * uniq.size * n_f if rows.size < uniq.size else 0.0
    n_points, n_rec = g.distances.shape
    kernel = float(n_points * n_rec * n_f)
    per_case = RESPONSE_PER_POINT_SAMPLE * n_points * g.n_fft
    per_case += RESPONSE_PER_RECEIVER_SAMPLE * n_rec * g.n_fft
    if 16 * kernel <= KERNEL_MAX_BYTES:
        build += spline + KERNEL_PER_ENTRY * kernel
        per_case += RESPONSE_PER_ENTRY * kernel
    else:  # made block by block for every case: the spline and the layout each time
        per_case += spline + (RESPONSE_PER_ENTRY + KERNEL_PER_ENTRY) * kernel
    return build, per_case


def _passes_seconds(sc: Scenario) -> float:
    """The vehicle passes: each case's computed three times (check, plan, run) [s]."""
    analysis = sc.data["analysis"]
    total = 0.0
    for road in sc.roads.values():
        length = float(road.end - road.start)
        for run in sc.runs:
            settle = run.vehicle.settling_time()
            wheelbase = float(np.max(run.vehicle.axle_positions))
            samples = ((length + wheelbase) / run.speed + 2 * settle) * analysis["sampling_rate"]
            loads = len(run.vehicle.axle_positions) * (2 if run.vehicle.track_width > 0 else 1)
            method = "time" if run.contact == "unilateral" else analysis["vehicle_method"]
            factor = TIME_METHOD_FACTOR if method == "time" else 1.0
            total += 3 * (PASS_FIXED + factor * PASS_PER_SAMPLE * samples * loads)
    return total


def spectral_seconds(sc: Scenario) -> float:
    """The expected passages of the spectral path, one per case [s]."""
    n_line = len(sc.data["analysis"]["distance_line"])
    each = SPECTRAL_FIXED + SPECTRAL_PER_RECEIVER * sc.receivers.shape[0]
    each += SPECTRAL_PER_LINE * n_line
    total = 0.0
    for _, _, loads in runner.planned_passes(sc):
        total += each * (loads.n_time / SPECTRAL_REFERENCE_SAMPLES) ** SPECTRAL_EXPONENT
    return total


def spectral_memory(sc: Scenario) -> float:
    """The spectral path's working memory beside the sites [B]: the harmonic bases of the
    longest record (:data:`SPECTRAL_BYTES_PER_SAMPLE2`), × :data:`SPECTRAL_BUILDING_FACTOR`
    when a receiver stands for a building."""
    n_time = max((loads.n_time for _, _, loads in runner.planned_passes(sc)), default=0)
    factor = SPECTRAL_BUILDING_FACTOR if sc.buildings else 1.0
    return SPECTRAL_BYTES_PER_SAMPLE2 * float(n_time) ** 2 * factor


def map_cost(sc: Scenario) -> tuple[float, float, int]:
    """The vibration maps of a run (``outputs.map``): (seconds, peak memory beside the
    sites [B], number of map tables); zeros when no map is asked or for the 3-D FEM."""
    from roadvib.fem import FEM3D
    from roadvib.ground import vibration_map

    spec = sc.data["outputs"]["map"]
    if not spec["enabled"] or isinstance(sc.propagator, FEM3D):
        return 0.0, 0.0, 0
    x_range = spec.get("x_range") or [sc.receivers[0, 0] - 30.0, sc.receivers[0, 0] + 30.0]
    y = vibration_map.default_map_y(spec["y_near"], spec["y_far"], spec["spacing"])
    f_max = sc.data["analysis"]["frequency_max"]
    seconds, memory, tables = 0.0, 0.0, {}
    for _, _, loads in runner.planned_passes(sc):
        g = vibration_map.map_geometry(
            sc.propagator, loads, x_range=x_range, y=y, spacing=spec["spacing"], frequency_max=f_max
        )
        key = runner.map_key(g)
        if key not in tables:
            tables[key] = g
            seconds += green_seconds(g.propagator, g.nodes, g.frequencies)
        seconds += g.x.size * g.y.size * (MAP_PER_NODE + MAP_PER_NODE_SAMPLE * g.n_fft)
        block = g.blocks(vibration_map.MAP_BLOCK_BYTES)[2]
        memory = max(memory, g.fixed_bytes + MAP_WORK_FACTOR * block)
    kept = sorted((g.table_bytes for g in tables.values()), reverse=True)
    memory += sum(kept[1 : runner.MAP_TABLES_KEPT])  # the other tables kept meanwhile
    return seconds, memory, len(tables)


def _method(sc: Scenario) -> str:
    names = {
        "far_field": "far-field ground",
        "half_space": "half-space ground",
        "layered": "layered ground",
        "fem_axisymmetric": "axisymmetric finite elements",
        "fem_3d": "3-D finite elements",
    }
    method = sc.data["ground"]["method"]
    text = names.get(method, method)
    if sc.roughness is not None:
        text += ", spectral rough road"
    if sc.data["outputs"]["map"]["enabled"] and method != "fem_3d":
        text += ", vibration map"
    return text


def _receiver_samples(sc: Scenario, sites: Sequence[tuple[SiteGeometry, Sequence[Any]]]) -> float:
    """Receiver samples written per run (time histories, the report's arrays) [-]."""
    n_rec = sc.receivers.shape[0] + len(sc.data["analysis"]["distance_line"])
    return float(sum(len(cases) * g.n_time_max * n_rec for g, cases in sites))


def estimate(sc: Scenario, fe_plan: Sequence[tuple[Any, Any]] | None = None) -> Estimate:
    """The planned peak memory and wall time of ``roadvib run`` on the scenario ``sc``.

    Parameters
    ----------
    sc : roadvib.scenario.Scenario
        A checked scenario.
    fe_plan : list, optional
        :func:`roadvib.runner.plan` of ``sc`` when already made (the check makes it).
    """
    from roadvib.fem import FEM3D

    fe_plan = runner.plan(sc) if fe_plan is None else fe_plan
    n_cases = len(sc.roads) * len(sc.runs)
    pieces = [Piece("start, reading and checking the scenario", START_SECONDS)]
    pieces.append(Piece("vehicle passes", _passes_seconds(sc), n_cases))
    memory, memory_text = runner.planned_memory(sc)
    sites = runner.site_plan(sc)
    if isinstance(sc.propagator, FEM3D):
        each = [e.seconds for _, e in fe_plan]
        pieces.append(Piece("3-D finite-element passes", len(sc.roads) * sum(each), n_cases))
        peak = max((e.memory for _, e in fe_plan), default=0.0)
        memory = runner.BASE_MEMORY + peak
        memory_text = f"the interpreter and the largest 3-D model ({peak / 1e9:.2g} GB)"
    elif fe_plan:
        (_, e), *_ = fe_plan
        pieces.append(Piece("axisymmetric impulse response", e.seconds))
        if runner.BASE_MEMORY + e.memory > memory:
            memory = runner.BASE_MEMORY + e.memory
            memory_text = f"the interpreter and the axisymmetric model ({e.memory / 1e9:.2g} GB)"
    if sites:
        build = [site_seconds(g) for g, _ in sites]
        rows = max(int(g.n_table_rows) for g, _ in sites)
        freqs = max(int(g.frequencies.size) for g, _ in sites)
        pieces.append(
            Piece(
                f"Green's tables, up to {rows} distances x {freqs} frequencies",
                sum(b for b, _ in build),
                len(sites),
                "site",
            )
        )
        per_case = sum(c * len(cases) for (_, c), (_, cases) in zip(build, sites, strict=True))
        pieces.append(Piece("superposition through the sites", per_case, n_cases))
    if sc.roughness is not None and sites:
        pieces.append(Piece("rough-road statistics (spectral)", spectral_seconds(sc), n_cases))
        spectral = spectral_memory(sc)
        memory += spectral
        memory_text += f"; the rough-road statistics {spectral / 1e9:.2g} GB more"
    n_rec = sc.receivers.shape[0]
    pieces.append(
        Piece("metrics and verdicts", n_cases * (METRICS_PER_CASE + METRICS_PER_RECEIVER * n_rec))
    )
    map_seconds, map_memory, n_maps = map_cost(sc)
    if n_maps:
        pieces.append(Piece("vibration map", map_seconds, n_cases))
        memory += map_memory
        memory_text += f"; the map {map_memory / 1e9:.2g} GB more"
    write = WRITE_PER_SAMPLE * _receiver_samples(sc, sites)
    pieces.append(Piece("results and report", REPORT_SECONDS + REPORT_PER_CASE * n_cases + write))
    if not memory:
        memory, memory_text = runner.BASE_MEMORY, "the interpreter"
    seconds = sum(p.seconds for p in pieces)
    return Estimate(_method(sc), n_cases, float(memory), float(seconds), pieces, memory_text)
