"""Validation of the axisymmetric FEM propagator against independent closed forms.

References live in ``_lamb_reference.py`` (exact Lamb integral, Boussinesq), never imported
by the package. Each test states its tolerance and why.
"""

from __future__ import annotations

import math
import runpy
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse.linalg import spsolve

from roadvib import AccuracyWarning
from roadvib.fem import AxisymmetricFEM, integrate, rayleigh_coefficients
from roadvib.fem.axisymmetric.assembly import assemble
from roadvib.fem.axisymmetric.mesh import build_mesh
from roadvib.ground.material import Layer, Material

from . import _lamb_reference as ref
from . import references

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ALLUVIUM = Material(56e6, 0.40, 1920.0, loss_factor=0.05, name="alluvium (Table 1, lower)")
DISTANCES = np.array([3.0, 6.0, 10.0, 15.0])


def lamb_for(model: AxisymmetricFEM, material: Material, frequency: float):
    """Exact half-space answer with the *same* Rayleigh damping the FEM model uses.

    α M is a complex density ρ(1 - iα/ω), β K a complex modulus G(1 + iωβ) (e^{+iωt}).
    """
    alpha, beta = rayleigh_coefficients(material.loss_factor, *model.damping_band)
    w = 2 * math.pi * frequency
    return ref.lamb_green_zz(
        DISTANCES,
        frequency,
        material.shear_modulus * (1 + 1j * w * beta),
        material.lame_lambda * (1 + 1j * w * beta),
        material.density * (1 - 1j * alpha / w),
    )


def relative_error(model, material, frequency):
    g = model.green_zz(DISTANCES, frequency)
    return np.abs(g / lamb_for(model, material, frequency) - 1.0)


@pytest.fixture(scope="module")
def halfspace_model():
    return AxisymmetricFEM([], ALLUVIUM, 30.0, radius=15.0)


@pytest.mark.parametrize(
    ("frequency", "tolerance"),
    # Complex relative error |G_fem / G_exact - 1| over 3-15 m. At 12 elements per Rayleigh
    # wavelength the Q1 lumped-mass phase error grows with kr; measured 2.5 % at 10 Hz, 3 %
    # at 20 Hz, 7 % at frequency_max = 30 Hz (r = 15 m, 4.7 wavelengths). The tolerances leave a
    # margin of ~1.5x over that; a wrong 2π, a sign or a reflecting zone is off by >> 10 %.
    [(10.0, 0.04), (20.0, 0.05), (30.0, 0.10)],
)
def test_green_zz_matches_lamb(halfspace_model, frequency, tolerance):
    err = relative_error(halfspace_model, ALLUVIUM, frequency)
    assert np.all(err < tolerance), err


def test_green_zz_positive_along_force_and_conjugate_symmetry(halfspace_model):
    # near the load and at low frequency the displacement is in phase with the force
    g = halfspace_model.green_zz(1.0, 8.0)
    assert g.real > 0
    g_pos = halfspace_model.green_zz(DISTANCES, 20.0)
    g_neg = halfspace_model.green_zz(DISTANCES, -20.0)
    np.testing.assert_allclose(g_neg, np.conj(g_pos))


def test_green_zz_broadcasts(halfspace_model):
    g = halfspace_model.green_zz(DISTANCES[:, None], np.array([10.0, 20.0])[None, :])
    assert g.shape == (4, 2)
    np.testing.assert_allclose(g[:, 1], halfspace_model.green_zz(DISTANCES, 20.0))


def test_static_limit_is_boussinesq():
    # Static solve K u = f with the package's mesh and assembly (the same weak form, 2π
    # weight and axis load as the dynamic model), the mesh graded out to a clamp 5 km away
    # (growth 1.25, uncapped: statics needs no wavelength resolution), so the clamp's
    # offset ~ r/R is < 0.1 %. The remaining error is the Q1 near field of the point load:
    # measured 2.2 % at 2 elements (1.2 m), < 1 % beyond 4. Tolerance 3 % at 2 elements,
    # 1.5 % beyond; a missing 2π would be off by 530 %, an r-weight slip by far more.
    soil = Material(56e6, 0.40, 1920.0)
    mesh = build_mesh(
        [],
        soil,
        frequency_max=20.0,
        radius=10.0,
        depth=5.0,
        elements_per_wavelength=8,
        zone_thickness=5000.0,
        zone_growth=1.25,
        zone_min_elements_per_wavelength=1e-6,
    )
    zeros = np.zeros(mesh.n_elements)
    system = assemble(mesh, zeros, zeros)
    load = np.zeros(system.free.size)
    load[system.surface_uz[0]] = -1.0
    u = -spsolve(system.stiffness.tocsc(), load)[system.surface_uz]
    r = system.surface_r
    exact = references.boussinesq(r[1:], soil.shear_modulus, soil.poisson_ratio)
    err = np.abs(u[1:] / exact - 1)
    assert err[1] < 0.03, err[:10]
    assert np.all(err[3:17] < 0.015), err[:17]  # 2.4 m to 10 m


def test_convergence_rate_in_elements_per_wavelength():
    # Error at f_max (where it is largest) vs h ~ 1/n; Q1 with lumped mass has a second-order
    # phase (dispersion) error, p = 2. Measured errors 135 / 42 / 18 / 6.3 % at n = 4 / 6 /
    # 8 / 12, fitted rate 2.81 (pairwise 2.86, 3.03, 2.56): still pre-asymptotic, the h² term
    # partly cancelled by the central-difference period error (as in
    # test_fem_axisymmetric_exact, fitted 2.8) so that the h⁴ term shows. A band |rate - 2| <
    # tol that holds 2.81 would put the lower bound below 1.5, so the band is 1.5 < rate <
    # 3.5: below 1.5 the scheme has lost its order (or an error floor dominates); an h² + h⁴
    # error of one sign gives a slope < 4, and above 3.5 (0.7 over the measured rate, more
    # than the spread of the pairwise rates) the coarse meshes would be worse, or the fine
    # ones better, than a second-order scheme allows (e.g. a reference that follows the FE
    # model). Also report λ/4 (n = 4) vs λ/8 (n = 8): λ/4 must be far worse than λ/8.
    ns = np.array([4.0, 6.0, 8.0, 12.0])
    errors = []
    for n in ns:
        with pytest.warns(AccuracyWarning) if n < 6 else _nullcontext():
            model = AxisymmetricFEM([], ALLUVIUM, 30.0, radius=15.0, elements_per_wavelength=n)
        errors.append(relative_error(model, ALLUVIUM, 30.0).max())
    errors = np.array(errors)
    rate = np.polyfit(np.log(1 / ns), np.log(errors), 1)[0]
    assert 1.5 < rate < 3.5, (rate, errors)
    assert errors[0] > 3 * errors[2], errors  # λ/4 vs λ/8


class _nullcontext:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


# The damping-zone reflection test (against a domain twice as large) is in
# test_fem_axisymmetric_exact.py.


def test_stable_time_step_is_enforced_and_sharp():
    soil = Material(56e6, 0.40, 1920.0, retardation_time=2e-4)
    model = AxisymmetricFEM([], soil, 20.0, radius=6.0, depth=4.0, elements_per_wavelength=8)
    dt = model.stable_time_step
    with pytest.raises(ValueError, match="stable step"):
        AxisymmetricFEM(
            [],
            soil,
            20.0,
            radius=6.0,
            depth=4.0,
            elements_per_wavelength=8,
            time_step=1.05 * dt,
        ).time_step
    s = model.system
    load = model._load_vector()
    n = 3000
    history = np.zeros(n)
    history[:5] = 1.0
    args = (s.stiffness, s.mass, s.damping_mass, s.damping_stiffness, load, history)
    below = integrate.central_difference(*args, 0.98 * dt, n, s.surface_uz)
    assert np.all(np.isfinite(below)) and np.abs(below).max() < 1e-6
    with np.errstate(over="ignore", invalid="ignore"):
        try:
            above = integrate.central_difference(*args, 1.05 * dt, n, s.surface_uz)
        except FloatingPointError:
            above = np.array([np.inf])
    assert not np.all(np.abs(above) < 1e-3)


def test_newmark_and_central_difference_both_match_lamb():
    # Coarse mesh (8 elements per wavelength at frequency_max = 20 Hz) so that the test is quick; at
    # that resolution both schemes carry a few percent of dispersion error (measured:
    # explicit <= 5.5 %, Newmark at 1/(80 frequency_max) <= 6 % at 3-6 m).
    # Tolerance 8 %; the integrators must also really differ (they are distinct schemes).
    soil = Material(56e6, 0.40, 1920.0, loss_factor=0.05)
    kw = {"radius": 10.0, "elements_per_wavelength": 8}
    r = np.array([3.0, 6.0])
    explicit = AxisymmetricFEM([], soil, 20.0, integrator="central_difference", **kw)
    implicit = AxisymmetricFEM([], soil, 20.0, integrator="newmark", **kw)
    assert implicit.time_step == pytest.approx(1 / (80 * 20.0))
    for f in (10.0, 15.0):
        alpha, beta = rayleigh_coefficients(soil.loss_factor, *explicit.damping_band)
        w = 2 * math.pi * f
        exact = ref.lamb_green_zz(
            r,
            f,
            soil.shear_modulus * (1 + 1j * w * beta),
            soil.lame_lambda * (1 + 1j * w * beta),
            soil.density * (1 - 1j * alpha / w),
        )
        a = explicit.green_zz(r, f)
        b = implicit.green_zz(r, f)
        assert np.all(np.abs(a / exact - 1) < 0.08), (f, a / exact)
        assert np.all(np.abs(b / exact - 1) < 0.08), (f, b / exact)
        assert np.all(a != b)


def test_auto_integrator_picks_newmark_for_damped_stiff_thin_layers():
    # A damped 0.1 m asphalt course: β ω_max ≫ 1 collapses the explicit step (factor
    # sqrt(1 + ξ²) - ξ), so "auto" must switch to Newmark; on bare soil it stays explicit.
    soil = Material(56e6, 0.40, 1920.0, loss_factor=0.05)
    asphalt = Material(5e9, 0.35, 2300.0, loss_factor=0.05)
    kw = {"radius": 6.0, "depth": 4.0, "elements_per_wavelength": 8}
    paved = AxisymmetricFEM([Layer(0.1, asphalt)], soil, 15.0, **kw)
    bare = AxisymmetricFEM([], soil, 15.0, **kw)
    assert paved.integrator == "newmark"
    assert bare.integrator == "central_difference"


def test_layer_of_the_same_material_changes_nothing():
    # An interface between identical materials must be invisible (nodes lie on it either
    # way; only the z spacing differs slightly): agreement within 1 %.
    soil = Material(56e6, 0.40, 1920.0, loss_factor=0.05)
    kw = {"radius": 10.0, "depth": 6.0, "elements_per_wavelength": 10}
    plain = AxisymmetricFEM([], soil, 20.0, **kw)
    layered = AxisymmetricFEM([Layer(1.3, soil), Layer(2.1, soil)], soil, 20.0, **kw)
    r = np.array([2.0, 5.0, 9.0])
    a = plain.green_zz(r, 15.0)
    b = layered.green_zz(r, 15.0)
    assert np.all(np.abs(b / a - 1) < 0.02)


def test_layers_given_once_as_an_iterator_build_the_same_model():
    # the constructor read ``layers`` twice (stored as a tuple, then the slowest material
    # from the argument again): an iterator was empty the second time, and the default depth
    # took the element size of the halfspace instead of the slower layer's
    soil = Material.from_velocities(200.0, 400.0, 1800.0)
    soft = Material.from_velocities(60.0, 120.0, 1700.0)
    listed = AxisymmetricFEM([Layer(3.0, soft)], soil, 10.0, radius=2.0)
    once = AxisymmetricFEM(iter([Layer(3.0, soft)]), soil, 10.0, radius=2.0)
    # default depth max(total + h, radius / 2) with h = c_R(soft) / (12 x 10 Hz), by hand
    h = soft.rayleigh_velocity / (12.0 * 10.0)
    assert listed.depth == pytest.approx(3.0 + h, rel=1e-12)
    assert once.depth == listed.depth
    assert once.mesh.n_nodes == listed.mesh.n_nodes


def test_stiff_pavement_reduces_near_field_response():
    # Physics sanity: a 0.3 m asphalt-like layer over the soil spreads the load, so the
    # response at 2 m is smaller than on bare soil (not a closed form; a sign check).
    soil = Material(56e6, 0.40, 1920.0, loss_factor=0.05)
    asphalt = Material(5e9, 0.35, 2300.0, loss_factor=0.05)
    kw = {"radius": 8.0, "depth": 5.0, "elements_per_wavelength": 8}
    bare = AxisymmetricFEM([], soil, 15.0, **kw)
    paved = AxisymmetricFEM([Layer(0.3, asphalt)], soil, 15.0, **kw)
    assert abs(paved.green_zz(2.0, 10.0)) < abs(bare.green_zz(2.0, 10.0))


def test_input_errors_and_warnings(halfspace_model):
    with pytest.raises(ValueError, match=r"\[0, 30\] Hz.*frequency_max >= 31 Hz"):
        halfspace_model.green_zz(5.0, 31.0)
    with pytest.raises(ValueError, match=r"distance must be <= 15 m.*radius >= 16 m"):
        halfspace_model.green_zz(16.0, 10.0)
    with pytest.raises(ValueError, match="> 0 m"):
        halfspace_model.green_zz(0.0, 10.0)
    with pytest.warns(AccuracyWarning, match="frequency_min"):
        halfspace_model.green_zz(5.0, 3.0)
    with pytest.warns(AccuracyWarning, match="thinner than"):
        AxisymmetricFEM([], ALLUVIUM, 20.0, radius=5.0, zone_wavelengths=0.5)
    with pytest.raises(ValueError, match="elements_per_wavelength must be > 0"):
        AxisymmetricFEM([], ALLUVIUM, 20.0, elements_per_wavelength=-1)
    with pytest.raises(ValueError, match="depth must be >"):
        AxisymmetricFEM([Layer(3.0, ALLUVIUM)], ALLUVIUM, 20.0, radius=5.0, depth=2.0)


@pytest.mark.slow
def test_watts_table1_curves_match_lamb():
    # The twelve Table 1 half-spaces at 12 Hz, 2-30 m, against the exact Lamb integral with
    # the same Rayleigh damping. Measured max error 3.1 % (peat to chalk); tolerance 5 %.
    # the Watts study lives in the example that draws its figure (as tests/test_examples.py)
    watts = runpy.run_path(str(EXAMPLES / "watts_12hz_frf.py"))
    table1_soils, watts_frf = watts["table1_soils"], watts["watts_frf"]

    d = np.array([2.0, 6.0, 15.0, 30.0])
    result = watts_frf(d)
    w = 2 * math.pi * 12.0
    for case, frf in zip(result.cases, result.velocity_frf, strict=True):
        m = case.material
        alpha, beta = rayleigh_coefficients(m.loss_factor, 12.0, 12.0)
        g = ref.lamb_green_zz(
            d,
            12.0,
            m.shear_modulus * (1 + 1j * w * beta),
            m.lame_lambda * (1 + 1j * w * beta),
            m.density * (1 - 1j * alpha / w),
        )
        np.testing.assert_allclose(frf, w * np.abs(g), rtol=0.05, err_msg=m.name)
    assert len(table1_soils()) == 12


def test_kelvin_voigt_material_matches_lamb():
    # Kelvin-Voigt retardation time D maps exactly to β = D (lagged-velocity βK in the
    # explicit scheme); the reference uses the complex moduli G(1 + iωD). D = 5e-4 s gives
    # η = 0.03-0.06 at 10-20 Hz. Measured ≤ 3.1 % at 12 elements per wavelength (f_max 25 Hz);
    # tolerance 5 %.
    soil = Material(56e6, 0.40, 1920.0, retardation_time=5e-4)
    model = AxisymmetricFEM([], soil, 25.0, radius=12.0)
    r = np.array([3.0, 6.0, 12.0])
    for f in (10.0, 20.0):
        w = 2 * math.pi * f
        exact = ref.lamb_green_zz(
            r,
            f,
            soil.shear_modulus * (1 + 1j * w * 5e-4),
            soil.lame_lambda * (1 + 1j * w * 5e-4),
            soil.density,
        )
        err = np.abs(model.green_zz(r, f) / exact - 1)
        assert np.all(err < 0.05), (f, err)


def test_green_zz_interpolates_the_nodal_spectra(halfspace_model):
    # At surface nodes the spline must return the nodal values exactly (to rounding), and
    # mixed (distance, frequency) pairs must equal the per-frequency calls.
    model = halfspace_model
    r = model.system.surface_r[3:12]
    f = np.array([10.0, 12.5, 20.0])
    nodal = model._spectrum(f)[3:12]
    np.testing.assert_allclose(model.green_zz(r[:, None], f[None, :]), nodal, rtol=1e-10)
    rng = np.random.default_rng(1)
    d = rng.uniform(1.0, 15.0, 50)
    ff = rng.choice(f, 50)
    mixed = model.green_zz(d, ff)
    for fk in f:
        sel = ff == fk
        np.testing.assert_allclose(mixed[sel], model.green_zz(d[sel], fk), rtol=1e-12)


def test_fem_moving_load_response_matches_halfspace():
    # The FEM model is a Propagator: response() superposes its green_zz along the path.
    # Reference: the exact HalfSpace through the same superposition. Tolerance 15 %
    # (energy misfit of velocity): the FE Green's function is off by up to ~6 % at frequency_max,
    # and the damping zone, tuned down to 1 Hz, still reflects a little of the
    # quasi-static (0-3 Hz) band that dominates a passing load's motion (measured 8 % at
    # 4 m, 12 % at 8 m; the PPV within 6 %).
    from roadvib.ground import HalfSpace, Material
    from roadvib.loads import MovingLoads, hann_taper

    soil = Material(7e7, 0.4, 1800.0, loss_factor=0.05)
    # zone of 1 wavelength at 1 Hz (already 100 m): the 2-wavelength default would double it
    fem = AxisymmetricFEM(
        [], soil, frequency_max=20.0, radius=25.0, frequency_min=1.0, zone_wavelengths=1.0
    )
    loads = hann_taper(MovingLoads.constant(90e3, 8.0, 4.0, 100.0, start_position=-16.0), 1.0)
    receivers = np.array([[0.0, 4.0], [0.0, 8.0]])
    got = fem.response(loads, receivers, frequency_max=20.0).velocity
    want = HalfSpace(soil).response(loads, receivers, frequency_max=20.0).velocity
    for k in range(2):
        misfit = np.sqrt(np.sum((got[k] - want[k]) ** 2) / np.sum(want[k] ** 2))
        assert misfit < 0.15
        assert np.abs(got[k]).max() / np.abs(want[k]).max() == pytest.approx(1.0, abs=0.1)
