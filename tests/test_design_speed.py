"""The designer's shortcuts equal the direct computations they replace (issue 29, §2).

Each cached, folded or batched path of a candidate's judgement is checked against the
path it replaces, on the numbers: the crossing's folded road-free factors against the
products of the vehicle's transfers and delays; the unilateral model kept by content
against a new one; the receivers-only response (its kernel's rows, the point forces'
spectra as a sparse product) against the runner's own ``propagate``; the design judged on
forked workers against the serial one, candidate for candidate, also when a worker dies.
Tolerances: round-off (1e-12 of the largest value) where the sums are reordered, exact
where the same operations run.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy import fft

from roadvib import runner
from roadvib.design import calming, parallel, shapes, spec, unilateral
from roadvib.design.optimise import Evaluator, baseline_humps
from roadvib.ground import site_table
from roadvib.profiles import sinusoidal_hump
from roadvib.reception import standards
from roadvib.road import RoadSurface
from roadvib.vehicles import passenger_car

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_design import _design  # the small half-space design of that file


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_folded_factors_equal_the_transfers_times_the_delays():
    """The seat acceleration and tyre forces of a crossing, per unit front road, as one
    kept factor each, equal the products of the seat and hop transfers with each contact
    point's delay e^{-iω a_c / v} (the computation before the fold) to 1e-12."""
    car = passenger_car()
    row = calming._seat_row(car, calming.DEFAULT_SEAT_POSITION)
    speeds = np.array([2.0, 5.0, 11.0])
    n_total, dt = 3000, 1.0 / 500.0
    accel, force = calming._road_free_factors(car, row, speeds, n_total, dt)
    omega = 2 * np.pi * fft.rfftfreq(n_total, dt)
    seat, hop, tyre = calming._transfers(car, row, omega / (2 * np.pi))
    a = car.axle_positions
    road = np.random.default_rng(1).standard_normal(omega.size) + 0j
    for s, v in enumerate(speeds):
        under = road[None, :] * np.exp(-1j * omega[None, :] * a[:, None] / v)  # (n_c, n_f)
        direct_accel = -(omega**2) * np.sum(seat.T * under, axis=0)
        direct_force = tyre.T * (under - np.einsum("fji,if->jf", hop, under))
        assert _relative(accel[s] * road, direct_accel) < 1e-12
        assert _relative(force[s] * road[None, :], direct_force) < 1e-12
    again = calming._road_free_factors(car, row, speeds, n_total, dt)
    assert again[0] is accel  # kept: the same arrays


def test_the_kept_unilateral_model_gives_a_new_models_numbers():
    """A crossing in which a wheel leaves the road, stepped by the model kept by content,
    gives exactly what a model made afresh gives (the same operations); a car with
    other tyres gets a model of its own."""
    car = passenger_car()
    dt = 1.0 / 500.0
    n_t = 1500
    t = dt * np.arange(n_t)
    bump = np.where((t > 0.2) & (t < 0.5), 0.1 * np.sin(np.pi * (t - 0.2) / 0.3) ** 2, 0.0)
    road = np.stack([bump, np.roll(bump, 200)])[None]  # (1 speed, 2 contacts, n_t)
    rate = np.gradient(road, dt, axis=-1)
    row = calming._seat_row(car, calming.DEFAULT_SEAT_POSITION)
    kept = unilateral.unilateral_model(car, dt)
    fresh = unilateral.Unilateral(car, dt)
    a_kept, off_kept = kept.run(road, rate, row)
    a_fresh, off_fresh = fresh.run(road, rate, row)
    assert off_fresh[0] > 0  # the wheel does leave the road: the unilateral steps ran
    np.testing.assert_array_equal(a_kept, a_fresh)
    np.testing.assert_array_equal(off_kept, off_fresh)
    assert unilateral.unilateral_model(car, dt) is kept
    assert unilateral.unilateral_model(car, 2 * dt) is not kept


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    folder = tmp_path_factory.mktemp("speed")
    return spec.load(_design(folder))


def test_the_receivers_motion_is_the_runners_at_the_receivers(small):
    """The heavy vehicle's motion at the receivers through the receivers' kernel and the
    sparse point spectra equals the runner's propagate at every point, its receivers'
    rows, to 1e-12 of the peak (the same sums, reordered); the point spectra equal the
    FFTs' to 1e-12."""
    site = small.site
    sc = site.scenario
    hump = sinusoidal_hump(0.08, 3.6, 0.0, dx=site.base_profile.dx)
    _, loads = runner.pass_loads(sc, RoadSurface.uniform(site.road_with(hump)), sc.runs[0])
    n_rec = sc.receivers.shape[0]
    fast = site.receiver_motion(loads)
    direct = runner.propagate(sc, loads, site.points).select(slice(0, n_rec))
    for name in ("displacement", "velocity", "acceleration"):
        assert _relative(getattr(fast, name), getattr(direct, name)) < 1e-12
    np.testing.assert_allclose(fast.receivers, direct.receivers)
    s = site.site_of(loads)
    assert site.site_of(loads) is s  # kept for the next candidate
    g = s.geometry
    forces = site_table.line_forces(
        loads, g.wheel_lines, g.path_x[0], g.path_spacing, g.path_x.size
    )
    q_hat, frequency_first = site.point_spectra(forces, g.n_fft, g.frequencies.size)
    assert not frequency_first  # the sparse product on this site
    by_fft = site_table.point_spectra(forces, g.n_fft, g.frequencies.size)
    assert _relative(q_hat.T, by_fft) < 1e-12


def _exit_now(task):
    os._exit(3)  # a worker killed at its first candidate


def _document(result) -> str:
    doc = dict(result.document)
    doc.pop("timing")
    return json.dumps(doc, sort_keys=True, default=str)


@pytest.mark.skipif(not parallel.can_fork(), reason="forked workers need POSIX fork")
def test_forked_workers_give_the_serial_design(small, monkeypatch):
    """``workers="auto"`` (the CLI's default) on two forked processes gives the serial
    design, design.json for design.json (timing apart)."""
    from roadvib.design import run

    monkeypatch.setattr(run, "usable_cores", lambda: 2)
    assert run.auto_workers(small) == 2
    serial = run.run_design(small, workers=1, report=False)
    forked = run.run_design(small, workers="auto", report=False)
    assert _document(forked) == _document(serial)


@pytest.mark.skipif(not parallel.can_fork(), reason="forked workers need POSIX fork")
def test_a_dead_worker_leaves_the_rest_here_with_a_warning(small, monkeypatch):
    """A worker that dies (here: it exits at its first candidate) breaks the pool; the
    population is judged here instead, with a CostWarning, and gives the serial
    candidates."""
    evaluator = Evaluator(small)
    family = shapes.FAMILIES["sinusoidal"]
    low, high = family.bounds(small.frame)
    xs = [low + k * (high - low) / 4 for k in (1, 2, 3)]
    monkeypatch.setattr(parallel, "_judge_forked", _exit_now)
    with (
        pytest.warns(parallel._checks.CostWarning, match="worker process"),
        parallel.forked_judge(evaluator, 2) as judge_many,
    ):
        judged = judge_many(family, xs)
        again = judge_many(family, xs[:1])  # the rest of the search: here
    serial = [evaluator.judge_vector(family, x) for x in xs]
    assert [c.objective for c in judged] == [c.objective for c in serial]
    assert again[0].objective == serial[0].objective


def test_auto_workers_fork_only_for_a_long_search_on_a_forking_platform(small, monkeypatch):
    from roadvib.design import run

    monkeypatch.setattr(run, "usable_cores", lambda: 16)
    assert run.planned(small) >= run.AUTO_MIN_CANDIDATES
    assert run.auto_workers(small) == run.AUTO_MAX_WORKERS
    monkeypatch.setattr(run, "AUTO_MIN_CANDIDATES", run.planned(small) + 1)
    assert run.auto_workers(small) == 1
    monkeypatch.setattr(run, "AUTO_MIN_CANDIDATES", 1)
    # a fem_3d site runs numba's OpenMP kernels, which a forked child may not use: here
    from types import SimpleNamespace

    from roadvib.fem import FEM3D
    from roadvib.ground.material import Material

    soil = Material(7.0e7, 0.40, 1800.0, retardation_time=5e-4)
    fem = FEM3D([], soil, frequency_max=4.0, progress=False)
    on_fem = SimpleNamespace(site=SimpleNamespace(scenario=SimpleNamespace(propagator=fem)))
    assert run._uses_openmp(on_fem) and not run._uses_openmp(small)
    assert run.auto_workers(small) == run.AUTO_MAX_WORKERS
    monkeypatch.setattr(run, "_uses_openmp", lambda design: True)
    assert run.auto_workers(small) == 1
    monkeypatch.setattr(run, "_uses_openmp", lambda design: False)
    monkeypatch.setattr(run, "can_fork", lambda: False)
    assert run.auto_workers(small) == 1
    with pytest.raises(ValueError, match="workers must be"):
        run.run_design(small, workers="many")


def test_the_cli_reads_workers_as_a_number_or_auto():
    from roadvib.cli import _workers

    assert _workers("auto") == "auto" and _workers("3") == 3
    for bad in ("0", "two"):
        with pytest.raises(Exception, match="expected a number >= 1 or 'auto'"):
            _workers(bad)


def test_a_shipped_table_parsed_once_is_each_callers_own():
    first = standards.load_table("din4150_3")
    first["standard"] = "changed"
    second = standards.load_table("din4150_3")
    assert second["standard"] != "changed"
    assert second == standards.load_table("din4150_3")


def test_the_baselines_curves_and_vibration_are_unchanged_by_the_shortcuts(small):
    """The calming curve of a baseline, the shortcuts on, against the direct formulas
    of :func:`calming._crossings` before the fold (the same FFT, the transfers times the
    delays) to 1e-12 of the peak."""
    car, seat = Evaluator(small).cars[0]
    hump = next(iter(baseline_humps(0.01).values()))
    speeds = small.criterion.speeds()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", calming._checks.AccuracyWarning)  # a wheel lifts
        curve = calming.calming_curve(car, hump, speeds, seat_position=seat, contact="bilateral")
    # the direct computation: one speed at a time, its own FFT grid (the period and
    # lead as _crossings lays them out), the transfers and delays multiplied out
    row = calming._seat_row(car, seat)
    dt = 1.0 / calming.DEFAULT_SAMPLING_RATE
    settle = car.settling_time()
    wheelbase = float(car.axle_positions.max())
    n_out = int(np.floor((2 * settle + (hump.length + wheelbase) / speeds.min()) / dt + 1e-9)) + 1
    n_lead = int(np.ceil((settle + wheelbase / speeds.min()) / dt))
    n_ramp = int(np.ceil(settle / dt))
    n_total = fft.next_fast_len(n_lead + n_out + n_ramp + 1, real=True)
    t = dt * (np.arange(n_total) - n_lead)
    omega = 2 * np.pi * fft.rfftfreq(n_total, dt)
    seat_t, _, _ = calming._transfers(car, row, omega / (2 * np.pi))
    peaks = []
    for v in speeds:
        z = hump.elevation(hump.start + v * (t - settle)) - hump.z[0]
        road = fft.rfft(z)
        delayed = road[None, :] * np.exp(-1j * omega[None, :] * car.axle_positions[:, None] / v)
        accel = -(omega**2) * np.sum(seat_t.T * delayed, axis=0)
        if n_total % 2 == 0:
            accel[-1] = accel[-1].real
        a = fft.irfft(accel, n=n_total)[n_lead : n_lead + n_out]
        peaks.append(np.max(np.abs(a)))
    assert _relative(curve.peak, np.array(peaks)) < 1e-12


def test_the_kept_load_transfer_is_the_vehicles_own_and_each_callers_copy():
    """The heavy vehicle's load transfer kept by content equals the vehicle's own solve
    exactly, for each call a copy (the frequency method writes its Nyquist bin)."""
    from roadvib.vehicles import heavy_vehicle, transfer_cache

    truck = heavy_vehicle()
    f = fft.rfftfreq(4000, 1.0 / 200.0)
    first = transfer_cache.load_transfer(truck, f, 8.0)
    np.testing.assert_array_equal(first, truck.load_transfer(f, 8.0))
    first[:, -1] = 0.0
    np.testing.assert_array_equal(
        transfer_cache.load_transfer(truck, f, 8.0), truck.load_transfer(f, 8.0)
    )
    assert not np.array_equal(transfer_cache.load_transfer(truck, f, 9.0), first)
