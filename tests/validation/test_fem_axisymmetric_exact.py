"""Axisymmetric FEM against the exact analytical models ``HalfSpace`` and ``LayeredHalfSpace``.

These references are independent of the FE code (wavenumber integrals, accurate to ~1e-4,
``docs/propagation.md``) and use the *material's own* damping law: hysteretic η (complex
moduli G(1 + iη)) or Kelvin--Voigt D (G(1 + iωD)). The FE model maps Kelvin--Voigt exactly to
β = D; a hysteretic η is matched by Rayleigh damping at the frequencies of ``damping_band``,
so the 12 Hz checks use ``damping_band=(12, 12)`` (exact at 12 Hz). Each test states its
tolerance and why; measured values are in ``docs/fem.md``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from roadvib.fem import AxisymmetricFEM
from roadvib.fem.axisymmetric import estimate_memory
from roadvib.ground import HalfSpace, Layer, LayeredHalfSpace, Material

F12 = 12.0
DISTANCES = np.array([2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0])

#: alluvium, paper Table 1 lower limit, loss factor 0.05
ALLUVIUM = Material(56e6, 0.40, 1920.0, loss_factor=0.05, name="alluvium")
#: soft top layer (c_s ≈ 100 m/s, η = 0.06) over a stiffer soil (c_s ≈ 220 m/s, η = 0.04)
SOFT_TOP = Material(50e6, 0.35, 1800.0, loss_factor=0.06, name="soft clay")
STIFF_BELOW = Material(250e6, 0.30, 2000.0, loss_factor=0.04, name="dense sand")
TOP_THICKNESS = 3.0


def fem_12hz(layers, halfspace, frequency_max, radius=50.0):
    """FE model for the 12 Hz FRF: zone for >= 6 Hz, damping matched exactly at 12 Hz."""
    return AxisymmetricFEM(
        layers, halfspace, frequency_max, radius=radius, frequency_min=6.0, damping_band=(F12, F12)
    )


def velocity_frf_error(model, reference, distances):
    """Relative error of |iω G_zz| at 12 Hz (the 2πf factor cancels in the ratio)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # near-field warning at 2 m on coarse meshes
        fem = np.abs(model.green_zz(distances, F12))
    exact = np.abs(reference.green_zz(distances, F12))
    return fem / exact - 1.0


# Tolerance 5 % on the modulus of the 12 Hz vertical-velocity FRF (the criterion).
# frequency_max = 15 Hz (12 elements per Rayleigh wavelength at 15 Hz, i.e. 15 at 12 Hz); measured
# max |error| 2.2 % (half-space) and 3.6 % (layered, near 30 m where the layered FRF has a
# shallow interference dip) over 2-50 m. A missing 2π, a wrong sign of damping or a
# reflecting boundary would be off by far more than 5 %.
def test_frf_12hz_halfspace_2_to_50_m():
    err = velocity_frf_error(fem_12hz([], ALLUVIUM, 15.0), HalfSpace(ALLUVIUM), DISTANCES)
    assert np.all(np.abs(err) < 0.05), np.round(100 * err, 2)


def test_frf_12hz_layered_2_to_50_m():
    layers = [Layer(TOP_THICKNESS, SOFT_TOP)]
    model = fem_12hz(layers, STIFF_BELOW, 15.0)
    err = velocity_frf_error(model, LayeredHalfSpace(layers, STIFF_BELOW), DISTANCES)
    assert np.all(np.abs(err) < 0.05), np.round(100 * err, 2)
    # the layering matters: the half-space of the top material alone is far off somewhere
    alone = np.abs(HalfSpace(SOFT_TOP).green_zz(DISTANCES, F12))
    layered = np.abs(LayeredHalfSpace(layers, STIFF_BELOW).green_zz(DISTANCES, F12))
    assert np.max(np.abs(alone / layered - 1)) > 0.2


@pytest.mark.slow
@pytest.mark.parametrize("case", ["halfspace", "layered"])
def test_frf_12hz_finer_mesh_2_to_50_m(case):
    # frequency_max = 20 Hz (16 elements per wavelength at 12 Hz): measured max |error| 1.3 %
    # (half-space), 2.5 % (layered); tolerance 5 % as above. ~3-5 s each (slow: keeps the
    # default run short).
    if case == "halfspace":
        model, ref = fem_12hz([], ALLUVIUM, 20.0), HalfSpace(ALLUVIUM)
    else:
        layers = [Layer(TOP_THICKNESS, SOFT_TOP)]
        model = fem_12hz(layers, STIFF_BELOW, 20.0)
        ref = LayeredHalfSpace(layers, STIFF_BELOW)
    err = velocity_frf_error(model, ref, DISTANCES)
    assert np.all(np.abs(err) < 0.05), np.round(100 * err, 2)


# -- time histories -------------------------------------------------------------------------
#: Kelvin--Voigt versions (η = ωD = 0.038 at 12 Hz, 0.063 at 20 Hz): the FE model maps
#: D exactly to β = D at every frequency, and the exact model is causal (a hysteretic η is
#: not, and would put a precursor into the inverse FFT).
KV_SOIL = Material(56e6, 0.40, 1920.0, retardation_time=5e-4, name="alluvium KV")
KV_TOP = Material(50e6, 0.35, 1800.0, retardation_time=5e-4, name="soft clay KV")
KV_BELOW = Material(250e6, 0.30, 2000.0, retardation_time=3.5e-4, name="dense sand KV")
RECEIVERS = np.array([5.0, 10.0, 20.0])
CODA = 0.5  # [s] kept after the Rayleigh-wave arrival


def time_history_misfits(layers, halfspace, reference, frequency_max=20.0):
    """Energy-normalised misfit of the vertical velocity at RECEIVERS.

    FEM: the raw impulse response (Gaussian pulse p(t) on the axis), differentiated in time.
    Exact: inverse FFT of iω G_zz(r, f) P(f) with the same pulse's analytic spectrum P,
    on a 2^k-point grid at the FEM's recording step spanning >= 8 s (wrap-around below
    1e-6), G taken up to 2 frequency_max (|P(2 frequency_max)| = 1e-4 |P(0)|).

    Window t in [0, 10σ + r/c_R,min + CODA]: the whole pulse, the P, S and Rayleigh arrivals
    and 0.5 s of coda (layer reverberations) -- the part of the record that carries the
    signal; it ends before the earliest return of the residual zone reflection of the
    S/Rayleigh waves, (2(R + L) - r)/c_R > 1.9 s, for R = 25 m.

    Returns misfit = Σ (v_fem - v_exact)² / Σ v_exact² per receiver.
    """
    model = AxisymmetricFEM(layers, halfspace, frequency_max, radius=25.0)
    ir = model.impulse_response(RECEIVERS)
    t = ir.time
    dt = t[1] - t[0]
    v_fem = np.gradient(ir.displacement, dt, axis=0)
    n = 2 ** math.ceil(math.log2(8.0 / dt))
    f = np.fft.rfftfreq(n, dt)
    keep = f <= 2 * frequency_max
    g = np.zeros((f.size, RECEIVERS.size), dtype=complex)
    with warnings.catch_warnings():
        # Kelvin--Voigt η = ωD < 0.002 below ~1 Hz: LayeredHalfSpace warns of reduced
        # accuracy there; the velocity spectrum ωP(f) carries < 1e-3 of the energy below 1 Hz
        warnings.filterwarnings("ignore", message="loss factor")
        g[keep] = reference.green_zz(RECEIVERS[None, :], f[keep][:, None])
    spectrum = 2j * np.pi * f[:, None] * g * model.pulse_spectrum(f)[:, None]
    v_ref = np.fft.irfft(spectrum, n=n, axis=0)[: t.size] / dt
    misfits = []
    for k, r in enumerate(RECEIVERS):
        w = t <= 10 * model.pulse_width + r / model.slowest_wave_velocity + CODA
        misfits.append(np.sum((v_fem[w, k] - v_ref[w, k]) ** 2) / np.sum(v_ref[w, k] ** 2))
    return np.array(misfits)


# Tolerance: energy misfit < 5 % (the criterion) and, so that the test can fail
# on amplitude errors of ~10 %, the rms misfit sqrt(energy misfit) below 6 % (half-space,
# measured 1.4 / 2.2 / 3.1 % at 5 / 10 / 20 m) and 12 % (layered, measured 3.8 / 5.7 /
# 9.6 %; energy misfit 0.15 / 0.33 / 0.92 %).
def test_time_histories_halfspace():
    e = time_history_misfits([], KV_SOIL, HalfSpace(KV_SOIL))
    assert np.all(e < 0.05), e
    assert np.all(np.sqrt(e) < 0.06), np.sqrt(e)


def test_time_histories_layered():
    layers = [Layer(TOP_THICKNESS, KV_TOP)]
    e = time_history_misfits(layers, KV_BELOW, LayeredHalfSpace(layers, KV_BELOW))
    assert np.all(e < 0.05), e
    assert np.all(np.sqrt(e) < 0.12), np.sqrt(e)


# -- damping zone ---------------------------------------------------------------------------
def test_damping_zone_reflection_against_domain_twice_as_large():
    # Reflected energy = Σ (u - u_ref)² / Σ u_ref² of the displacement at 6 m, window 0.6 s.
    # Model: physical domain 10 m x 5 m, f_max 20 Hz, frequency_min 5 Hz (zone L = 2 c_s/5 Hz
    # = 41 m with the default zone_wavelengths = 2). Reference: a fixed box twice as large as
    # the whole meshed model (2 (R + L) = 102 m wide, 2 (D + L) = 92 m deep): its first
    # reflection (P wave, 2 x 92 m / 250 m/s = 0.74 s) reaches 6 m after the window.
    # Measured: default zone 0.72 %, 1-wavelength zone 4.6 %, fixed edge 198 %.
    # Criterion: the default zone < 2 %; the fixed boundary, same measure, > 50 %.
    soil = Material(56e6, 0.40, 1920.0)
    common = {"radius": 10.0, "depth": 5.0, "elements_per_wavelength": 8, "duration": 0.6}
    zone = AxisymmetricFEM([], soil, 20.0, frequency_min=5.0, **common)
    assert zone.zone_wavelengths == 2.0
    fixed = AxisymmetricFEM([], soil, 20.0, damping_zone=False, **common)
    big = AxisymmetricFEM(
        [],
        soil,
        20.0,
        damping_zone=False,
        radius=2 * (zone.radius + zone.zone_thickness),
        depth=2 * (zone.depth + zone.zone_thickness),
        elements_per_wavelength=8,
        duration=0.6,
    )
    ref = big.impulse_response([6.0])
    t = np.arange(0.0, 0.6, 1e-3)
    b = np.interp(t, ref.time, ref.displacement[:, 0])
    reflected = {}
    for name, model in (("zone", zone), ("fixed", fixed)):
        u = model.impulse_response([6.0])
        a = np.interp(t, u.time, u.displacement[:, 0])
        reflected[name] = np.sum((a - b) ** 2) / np.sum(b**2)
    assert reflected["zone"] < 0.02, reflected
    assert reflected["fixed"] > 0.5, reflected


# -- h-convergence at 12 Hz -----------------------------------------------------------------
def test_h_convergence_of_12hz_frf():
    # Max complex error |G_fem / G_exact - 1| at 12 Hz over 3-15 m vs the element size h
    # (frequency_max = 15 Hz fixed, so the pulse and the zone stay the same; n = 3, 4, 5, 6, 8
    # elements per Rayleigh wavelength at 15 Hz, h = 1.9 ... 0.79 m). Measured errors
    # 57 / 27 / 14 / 9.1 / 5.0 %, fitted rate 2.78 on log h (pairwise 3.3, 3.5, 2.0, 2.5;
    # Q1 lumped-mass dispersion is second order, p = 2; the central-difference period error
    # partly cancels it). Accept a rate in [1.7, 4] (p - 0.3; 4 = the next order, which an
    # h² + h⁴ error of one sign stays below) and a monotone decrease; the error floor
    # (~1.5 %, zone and Rayleigh-damping residue) is below the finest mesh used here.
    r = np.array([3.0, 6.0, 10.0, 15.0])
    exact = HalfSpace(ALLUVIUM).green_zz(r, F12)
    h, err = [], []
    for n in (3.0, 4.0, 5.0, 6.0, 8.0):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # n < 6 warns
            model = AxisymmetricFEM(
                [],
                ALLUVIUM,
                15.0,
                radius=15.0,
                elements_per_wavelength=n,
                frequency_min=6.0,
                damping_band=(F12, F12),
            )
            g = model.green_zz(r, F12)  # coarse meshes: 3 m is < 2 elements (warns)
        h.append(model.mesh.r_nodes[1])
        err.append(np.abs(g / exact - 1).max())
    rate = np.polyfit(np.log(h), np.log(err), 1)[0]
    assert np.all(np.diff(err) < 0), err
    assert 1.7 < rate < 4.0, (rate, err)


# -- memory ---------------------------------------------------------------------------------
def test_memory_estimate_and_refusal():
    # The estimate comes from the mesh coordinates alone (before assembly); a limit below it
    # is refused with a message naming the estimate and the limit.
    model = AxisymmetricFEM([], ALLUVIUM, 15.0, radius=10.0)
    est = model.memory_estimate
    assert est["nodes"] == model.mesh.n_nodes
    assert est["dofs"] == 2 * model.mesh.n_nodes
    assert est["total"] < model.memory_limit
    with pytest.raises(ValueError, match=r"planned memory .* GiB .* exceeds memory_limit"):
        AxisymmetricFEM([], ALLUVIUM, 15.0, radius=10.0, memory_limit=0.5 * est["total"])
    # a request that would not fit in a default limit: 400 Hz over 200 m (~10^8 dofs)
    with pytest.raises(ValueError, match="memory_limit"):
        AxisymmetricFEM([], ALLUVIUM, 400.0, radius=200.0, memory_limit=4 * 2**30)
    with pytest.raises(ValueError, match="memory_limit must be > 0"):
        AxisymmetricFEM([], ALLUVIUM, 15.0, radius=10.0, memory_limit=-1.0)
    # Newmark adds the LU factors
    assert (
        estimate_memory(100, 50, 10, newmark=True)["total"] > estimate_memory(100, 50, 10)["total"]
    )
