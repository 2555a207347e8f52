"""Spectral roughness benchmark: the expected passage against a Monte Carlo (prints figures,
not a timed unit test).

The city bus at 30 km/h (8.33 m/s) on an ISO 8608 class C road (60 m, 0.02 m grid, 0.2 m
tyre contact), propagated over 10-50 m, two receivers at x = 30 m, 4 m and 8 m off the
lane axis, up to 50 Hz; on a half-space of the soil and on the 3-layer pavement over it
of ``bench_propagation.py``. Per ground:

(i)   building the site (geometry and Green's table);
(ii)  the expected passage on the prepared site (the deterministic pass
      ``site.response`` plus :func:`roadvib.stochastic.expected_passage`), best of 3;
(iii) a 64-realisation Monte Carlo on the same site (per realisation:
      ``profiles.iso8608`` + ``enveloped``, ``axle_loads``, ``window``, ``site.response``,
      ``receiver_metrics``);
(iv)  the ratio (iii) / (ii);
(v)   the realisations a Monte Carlo would need for a 95 % interval of ±0.1 dB on the
      worst 2-50 Hz band energy, from the observed sample variance
      (N = 64 (CI_64 / 0.1 dB)², CI_64 = 1.96 · 4.34 dB · s / (mean sqrt(64))), and the
      time they would take at the measured cost per realisation.

It also prints how far the Monte Carlo's means are from the expected answer (the worst
band [dB] and the mean PPV [%]), for context.

Run: ``.venv/bin/python benchmarks/bench_stochastic.py`` (about 10 s on 2 cores).
"""

import logging
import platform
import time

import numpy as np

from bench_propagation import PAVEMENT, SOIL
from roadvib import profiles, vehicles
from roadvib.ground import HalfSpace, LayeredHalfSpace
from roadvib.ground.site import build_site, geometry_of_loads
from roadvib.loads import window
from roadvib.reception import assessment
from roadvib.stochastic import RoughnessPSD, expected_passage

SPEED = 8.33  # [m/s]
ROAD, DX, CONTACT = 60.0, 0.02, 0.2  # [m]
RATE, F_MAX = 200.0, 50.0  # [Hz]
STRETCH = (10.0, 50.0, 10.0)  # propagated stretch and ramps [m]
RECEIVERS = np.array([[30.0, 4.0], [30.0, 8.0]])  # [m]
N_MC = 64
TARGET_DB = 0.1  # half-width of the 95 % interval asked of the Monte Carlo [dB]
DB = 10.0 / np.log(10.0)


def bench(name, ground):
    bus = vehicles.city_bus()
    full = bus.axle_loads(profiles.flat(ROAD, DX), SPEED, sampling_rate=RATE)
    loads = window(full, *STRETCH)
    static = np.broadcast_to(full.static_force[:, None], full.force.shape).copy()
    tapered = window(full.with_force(static), *STRETCH)
    taper = tapered.force[0] / tapered.static_force[0]
    psd = RoughnessPSD.iso8608("C", ROAD, DX, contact_length=CONTACT)

    t0 = time.perf_counter()
    site = build_site(geometry_of_loads(ground, loads, RECEIVERS, F_MAX))
    t_site = time.perf_counter() - t0

    t_spectral = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        mean = site.response(loads)
        expected = expected_passage(
            site, loads, taper=taper, vehicle=bus, psd=psd, mean_motion=mean, band_high=F_MAX
        )
        t_spectral = min(t_spectral, time.perf_counter() - t0)

    t0 = time.perf_counter()
    ppv, bands = [], []
    for seed in range(N_MC):
        road = profiles.iso8608("C", ROAD, DX, seed=seed).enveloped(CONTACT)
        motion = site.response(window(bus.axle_loads(road, SPEED, sampling_rate=RATE), *STRETCH))
        values = assessment.receiver_metrics(motion, F_MAX)
        ppv.append(values["ppv_m_s"])
        bands.append(values["band_velocity_m_s"] ** 2)
    t_mc = time.perf_counter() - t0
    ppv, bands = np.array(ppv), np.array(bands)

    nominal = values["band_nominal_hz"]
    sel = (nominal >= 2.0) & (nominal <= 50.0)
    mc_mean = bands.mean(axis=0)
    ci = (1.96 * DB * bands.std(axis=0, ddof=1) / (np.sqrt(N_MC) * mc_mean))[:, sel]
    worst = np.unravel_index(np.argmax(ci), ci.shape)
    n_needed = int(np.ceil(N_MC * (ci[worst] / TARGET_DB) ** 2))
    per_realisation = t_mc / N_MC
    spectral_ms = np.array([b["mean"] / b["duration_s"] for b in expected.bands])
    diff = DB * np.log(spectral_ms / mc_mean)[:, sel]
    ppv_diff = 100 * (ppv.mean(axis=0) / expected.receiver_metrics()["ppv_m_s"] - 1)

    print(f"{name}  ({site.table_shape[0]} distances x {site.table_shape[1]} frequencies)")
    print(f"  (i)   site build                              {t_site:8.3f} s")
    print(f"  (ii)  expected passage on the prepared site   {t_spectral:8.3f} s")
    print(
        f"  (iii) Monte Carlo, {N_MC} realisations            {t_mc:8.3f} s  "
        f"({1e3 * per_realisation:.1f} ms each)"
    )
    print(f"  (iv)  Monte Carlo / expected passage          {t_mc / t_spectral:8.1f} x")
    print(
        f"  (v)   worst 2-50 Hz band 95 % interval with {N_MC}: ±{ci[worst]:.2f} dB "
        f"({nominal[sel][worst[1]]:g} Hz, receiver {worst[0]}); ±{TARGET_DB:g} dB needs "
        f"{n_needed} realisations, {n_needed * per_realisation:.0f} s "
        f"({n_needed * per_realisation / t_spectral:.0f} x the expected passage)"
    )
    print(
        f"        Monte Carlo - expected: worst band {np.abs(diff).max():.2f} dB, "
        f"mean PPV {', '.join(f'{d:+.1f}' for d in ppv_diff)} %"
    )


def main():
    logging.disable(logging.WARNING)  # the window's lost-load notes on rough roads
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(
        f"city bus {SPEED} m/s, ISO 8608 class C, {ROAD:g} m road, receivers "
        f"{', '.join(f'({x:g}, {y:g})' for x, y in RECEIVERS)} m, f_max {F_MAX:g} Hz"
    )
    bench("half-space", HalfSpace(SOIL))
    bench("3 layers over a half-space", LayeredHalfSpace(PAVEMENT, SOIL))


if __name__ == "__main__":
    main()
