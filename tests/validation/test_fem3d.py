"""Validation of the 3-D FE model (FEM3D) against independent references.

References: the hexahedron stiffness against scikit-fem's assembly of the same element, the
implicit-explicit step against the same equations solved globally with element-assembled
matrices, its stable step against scipy's eigensolver, ``green_zz`` against
the exact Lamb solution (:class:`HalfSpace`, same Kelvin--Voigt damping, so only the
discretisation is measured), the moving-load response against the analytical moving-load
superposition (:meth:`HalfSpace.response`). Each test states its tolerance and why. Default
tests use small meshes (low frequency_max); the full 5-30 Hz range is a slow test.
"""

from __future__ import annotations

import numpy as np
import pytest

from roadvib.fem import FEM3D, Trench
from roadvib.fem.box3d import hexcore
from roadvib.ground import HalfSpace, Layer, Material
from roadvib.loads import MovingLoads, hann_taper, on_wheel_lines

# alluvium-like soil (c_s = 118 m/s); Kelvin-Voigt damping maps exactly onto β K
SOIL = Material(7.0e7, 0.40, 1800.0, retardation_time=5e-4, name="soil")


def test_hex_stiffness_matches_skfem():
    """Closed-form box stiffness = scikit-fem's Q1 hexahedron (2x2x2 Gauss is exact for an
    axis-aligned box); tolerance: round-off."""
    from skfem import Basis, ElementHex1, ElementVector, MeshHex
    from skfem.models.elasticity import linear_elasticity

    hx, hy, hz, lam, mu = 0.7, 0.4, 0.25, 2.0e8, 1.3e8
    mesh = MeshHex.init_tensor(np.array([0, hx]), np.array([0, hy]), np.array([0, hz]))
    basis = Basis(mesh, ElementVector(ElementHex1()))
    K = linear_elasticity(lam, mu).assemble(basis).toarray()
    order = []
    for n in range(8):
        a, b, c = n % 2, (n // 2) % 2, n // 4
        node = np.flatnonzero(np.all(np.isclose(mesh.p.T, [a * hx, b * hy, c * hz]), axis=1))
        order += [basis.nodal_dofs[q, node[0]] for q in range(3)]
    Ke = hexcore.element_stiffness([hx], [hy], [hz], [lam], [mu])[0]
    assert np.max(np.abs(K[np.ix_(order, order)] - Ke)) < 1e-12 * np.max(np.abs(Ke))


def test_incompatible_element_bends_without_locking():
    """Wilson's incompatible-mode box (the implicit pavement cells' element) against exact
    elasticity on one asphalt-like element 0.31 x 0.31 x 0.10 m: the strain energy of the
    exact pure-bending field (σ_xx = E κ z only; u = κxz, v = -νκyz, w = -κ(x² + ν(z² -
    y²))/2 at the nodes) equals ½ E κ² I V/h to round-off (the trilinear box gives 5.2x:
    the locking this element removes); constant-strain states give the trilinear energy
    (patch test) and there are exactly 6 rigid-body zero modes. Tolerance 1e-10."""
    hx, hy, hz, E, nu = 0.31, 0.31, 0.10, 5e9, 0.35
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    K_im = hexcore.element_stiffness_incompatible(hx, hy, hz, lam, mu)[0]
    K_q1 = hexcore.element_stiffness([hx], [hy], [hz], [lam], [mu])[0]
    nodes = [
        ((a - 0.5) * hx, (b - 0.5) * hy, (c - 0.5) * hz)
        for c in (0, 1)
        for b in (0, 1)
        for a in (0, 1)
    ]

    def nodal(field):
        return np.concatenate([field(*p) for p in nodes])

    k = 0.3  # curvature [1/m]
    bend = nodal(
        lambda x, y, z: np.array(
            [k * x * z, -nu * k * y * z, -k / 2 * (x * x + nu * (z * z - y * y))]
        )
    )
    exact = 0.5 * E * k * k * hx * hy * hz**3 / 12
    assert 0.5 * bend @ K_im @ bend == pytest.approx(exact, rel=1e-10)
    assert 0.5 * bend @ K_q1 @ bend > 5 * exact
    G = np.random.default_rng(0).standard_normal((3, 3))
    strain = nodal(lambda x, y, z: G @ np.array([x, y, z]))
    assert strain @ K_im @ strain == pytest.approx(strain @ K_q1 @ strain, rel=1e-10)
    eig = np.linalg.eigvalsh(K_im)
    assert np.sum(np.abs(eig) < 1e-10 * eig.max()) == 6


@pytest.fixture(scope="module")
def small_model():
    return FEM3D([], SOIL, frequency_max=12.0, radius=12.0, frequency_min=4.0, progress=False)


def test_green_zz_matches_halfspace(small_model):
    """G_zz at 4-12 Hz (frequency_max = 12 Hz), 3-12 m vs the exact Lamb solution with the same
    Kelvin-Voigt damping. Tolerance 10 % (the issue's): 12 elements per Rayleigh wavelength
    give a few % of Q1 dispersion at frequency_max (axisymmetric study) and the damping zone of one
    shear wavelength at frequency_min reflects a few % there; measured max 8.7 % at 4 Hz
    (the zone's lower limit, 12 m), <= 5.0 % at 6-12 Hz. A wrong factor 4 (quarter model), sign or
    reflecting boundary is off by far more."""
    d = np.array([3.0, 6.0, 9.0, 12.0])
    f = np.array([4.0, 6.0, 8.0, 10.0, 12.0])
    g = small_model.green_zz(d[:, None], f[None, :])
    exact = HalfSpace(SOIL).green_zz(d[:, None], f[None, :])
    err = np.abs(g / exact - 1)
    assert err.max() < 0.10, err
    assert err[:, 1:].max() < 0.06, err


def test_green_zz_isotropic_and_checks(small_model):
    """Laterally uniform ground: the response along x (the road) equals that across (y) at
    the same distance: the mesh is the same in both directions up to the radius, so within
    round-off of the integration (1e-9). Requests outside the model raise."""
    _, y, uy, x, ux = small_model.impulse_lines()
    n = min(y.size, x.size)
    assert np.allclose(y[:n], x[:n])
    assert np.max(np.abs(uy[:, :20] - ux[:, :20])) < 1e-9 * np.max(np.abs(uy))
    with pytest.raises(ValueError, match=r"distance must be <= .*radius >= 20 m"):
        small_model.green_zz(20.0, 5.0)
    with pytest.raises(ValueError, match=r"frequency\| must be in .*frequency_max >= 20 Hz"):
        small_model.green_zz(5.0, 20.0)


KV_PAVEMENT = [
    Layer(0.10, Material(5.0e9, 0.35, 2400.0, retardation_time=2e-4, name="asphalt")),
    Layer(0.25, Material(3.0e8, 0.35, 2100.0, retardation_time=3e-4, name="granular base")),
    Layer(0.30, Material(1.5e8, 0.35, 1950.0, retardation_time=3e-4, name="subbase")),
]


def _pavement_error(frequency_max, frequency_min, f):
    """|G_zz / G_zz(layered) - 1| at 3, 6, 9, 12 m for the case study's courses (Kelvin-Voigt
    damping, mapped exactly onto β K) on the soil: laterally uniform ground."""
    from roadvib.ground import LayeredHalfSpace

    model = FEM3D(
        KV_PAVEMENT,
        SOIL,
        frequency_max=frequency_max,
        radius=12.0,
        frequency_min=frequency_min,
        progress=False,
    )
    d = np.array([3.0, 6.0, 9.0, 12.0])
    g = model.green_zz(d[:, None], f[None, :])
    exact = LayeredHalfSpace(KV_PAVEMENT, SOIL).green_zz(d[:, None], f[None, :])
    return model, np.abs(g / exact - 1)


@pytest.mark.slow  # 30 s; the default run keeps the half-space G_zz and the implicit partition
def test_green_zz_with_pavement_matches_layered():
    """The case study's three courses (asphalt 10 cm, base, subbase; one element each) on
    the soil, laterally uniform: G_zz at 2-8 Hz (frequency_max 8 Hz), 3-12 m vs LayeredHalfSpace.
    Tolerance 10 % (the issue's); measured <= 6.0 % (at frequency_max, 3 m). The courses are
    integrated implicitly (all three are thin at this element size): without that the
    asphalt would set a ~40x smaller step."""
    model, err = _pavement_error(8.0, 2.0, np.linspace(2.0, 8.0, 6))
    names = {m.name for m in model.impulse_model.mesh.materials}
    implicit = model.impulse_model.implicit_cell
    mats = model.impulse_model.mesh.element_material
    assert {model.impulse_model.mesh.materials[k].name for k in np.unique(mats[implicit])} == (
        names - {"soil"}
    )
    assert err.max() < 0.10, err


@pytest.mark.slow
def test_green_zz_with_pavement_full_range():
    """As above at 5-30 Hz (f_max 30 Hz, frequency_min 5 Hz), the issue's range: within 10 %.
    With trilinear boxes in the one-element asphalt course the error reached 32 % at 30 Hz,
    12 m (bending locking: the course 5x too stiff); the incompatible-mode element brings it
    to <= 4.7 % at 10-30 Hz; 9.5 % at 5 Hz, 12 m (= frequency_min, where the zone is one
    wavelength thick). 280 k nodes, 1998 steps, ~90 s."""
    _, err = _pavement_error(30.0, 5.0, np.array([5.0, 10.0, 15.0, 20.0, 25.0, 30.0]))
    assert err.max() < 0.10, err


@pytest.mark.slow
def test_green_zz_matches_halfspace_full_range():
    """5-30 Hz, 3-12 m (f_max = 30 Hz): within 10 %, the issue's tolerance (reasons above)."""
    model = FEM3D([], SOIL, frequency_max=30.0, radius=12.0, frequency_min=5.0, progress=False)
    d = np.array([3.0, 6.0, 9.0, 12.0])
    f = np.array([5.0, 10.0, 15.0, 20.0, 25.0, 30.0])
    err = np.abs(
        model.green_zz(d[:, None], f[None, :]) / HalfSpace(SOIL).green_zz(d[:, None], f[None, :])
        - 1
    )
    assert err.max() < 0.10, err


# -- implicit-explicit partition (thin stiff pavement course) ----------------------------------
PAVEMENT = [Layer(0.10, Material(5.0e9, 0.35, 2400.0, retardation_time=2e-4, name="asphalt"))]


def _global_matrices(model):
    """K [N/m], C_β = Σ β_e K_e [N s/m] and K_I over all nodes (AoS dof 3 n + p), assembled
    element by element from the closed-form box stiffness -- independent of the stencil
    tables, the kernel and the implicit bookkeeping."""
    import scipy.sparse as sp

    mesh = model.mesh
    nz, ny, nx = mesh.shape
    hx, hy, hz = np.diff(mesh.x_nodes), np.diff(mesh.y_nodes), np.diff(mesh.z_nodes)
    ke, je, ie = np.meshgrid(np.arange(nz - 1), np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
    ke, je, ie = ke.ravel(), je.ravel(), ie.ravel()
    mat = mesh.element_material[je, ke]
    ok = mat >= 0
    ke, je, ie, mat = ke[ok], je[ok], ie[ok], mat[ok]
    lam = np.array([m.lame_lambda for m in mesh.materials])[mat]
    mu = np.array([m.shear_modulus for m in mesh.materials])[mat]
    imp = model.implicit_cell[je, ke]
    Ke = hexcore.element_stiffness(hx[ie], hy[je], hz[ke], lam, mu)
    # implicit cells: Wilson's incompatible-mode element (the model's default there)
    Ke[imp] = hexcore.element_stiffness_incompatible(
        hx[ie][imp], hy[je][imp], hz[ke][imp], lam[imp], mu[imp]
    )
    local = [(a, b, c) for c in range(2) for b in range(2) for a in range(2)]
    nodes = np.stack([(ie + a) + nx * ((je + b) + ny * (ke + c)) for a, b, c in local], 1)
    dofs = (3 * nodes[:, :, None] + np.arange(3)).reshape(-1, 24)
    r, c = np.repeat(dofs, 24, 1).ravel(), np.tile(dofs, (1, 24)).ravel()
    n = 3 * nx * ny * nz
    beta = model.beta_cell[je, ke]

    def assemble(scale):
        return sp.csr_matrix(((Ke * scale[:, None, None]).ravel(), (r, c)), shape=(n, n))

    return assemble(np.ones(len(ie))), assemble(beta), assemble(imp * 1.0), assemble(imp * beta)


def _aos(field):
    return np.moveaxis(field[:, 1:-1, 1:-1, 1:-1], 0, -1).ravel()


@pytest.fixture(scope="module")
def pavement_model():
    fem = FEM3D(PAVEMENT, SOIL, frequency_max=4.0, radius=5.0, frequency_min=2.0, progress=False)
    return fem, fem.impulse_model


def test_implicit_partition_and_step(pavement_model):
    """The asphalt course (10 cm, c_p = 1830 m/s) is integrated implicitly, the soil
    explicitly, and one step from a random state with a load equals the Hughes-Liu equations
    solved globally with matrices assembled element by element (independent of the stencil
    kernel and the partitioned solve): (M + γΔt C_I + βΔt² K_I) a' = F - K d~ - C v~.
    Tolerance 1e-9 of the largest term (round-off of a direct solve)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    _, model = pavement_model
    mesh = model.mesh
    names = np.array([m.name for m in mesh.materials])
    assert set(names[mesh.element_material[model.implicit_cell]]) == {"asphalt"}
    assert model.uniform_beta and model.table_d.size  # one table; the asphalt's own β in full
    K, Cb, K_I, Cb_I = _global_matrices(model)
    rng = np.random.default_rng(3)
    s = model.state()
    free = model.free
    for field in (s.d, s.v, s.a):
        field[:, 1:-1, 1:-1, 1:-1][free] = rng.standard_normal(int(free.sum()))
    d0, v0, a0 = _aos(s.d), _aos(s.v), _aos(s.a)
    load = (np.array([mesh.z_nodes.size - 1] * 2), np.array([0, 1]), np.array([2, 2]))
    force = np.array([-1e4, -5e3])
    model.step(s, load, force)
    dt, beta, gamma = model.time_step, 0.25, 0.5
    m = np.repeat(model.mass.ravel(), 3)
    c = np.repeat(model.damping.ravel(), 3)
    F = np.zeros_like(m)
    _, ny, nx = mesh.shape
    np.add.at(F, 3 * (load[2] + nx * (load[1] + ny * load[0])) + 2, force)
    dp = d0 + dt * v0 + 0.25 * dt * dt * a0
    vp = v0 + 0.5 * dt * a0
    A = sp.diags(m + gamma * dt * c) + beta * dt**2 * K_I + gamma * dt * Cb_I
    rhs = F - K @ dp - c * vp - Cb @ vp
    fr = np.moveaxis(free, 0, -1).ravel()
    a1 = np.zeros_like(m)
    a1[fr] = spla.spsolve(A[fr][:, fr].tocsc(), rhs[fr])
    expected = (a1, dp + beta * dt**2 * a1, vp + gamma * dt * a1)
    for got, want in zip((_aos(s.a), _aos(s.d), _aos(s.v)), expected, strict=True):
        assert np.max(np.abs(got - want)) < 1e-9 * np.max(np.abs(want))


def _surface_histories(model, dt, n_steps):
    """d, v, a (n_steps, 3, 3 components, 6 receivers) at surface nodes under a Hann-ramped
    load on three surface nodes near the origin, from rest, at the step ``dt`` [s]."""
    model.set_time_step(dt)
    nz = model.mesh.shape[0]
    load = (np.full(3, nz - 1), np.array([0, 1, 0]), np.array([0, 0, 1]))
    rk, rj, ri = np.full(6, nz - 1), np.array([0, 3, 6, 0, 4, 8]), np.array([2, 0, 5, 9, 3, 1])
    s = model.state()
    out = np.zeros((n_steps, 3, 3, 6))
    for n in range(n_steps):
        ramp = np.sin(np.pi * min((n + 1) / 60, 1.0)) ** 2
        model.step(s, load, -1e4 * ramp * np.array([1.0, 0.5, 0.5]))
        for c, field in enumerate((s.d, s.v, s.a)):
            out[n, c] = field[:, rk + 1, rj + 1, ri + 1]
    return out


def test_deviating_beta_in_the_kernel_equals_the_second_table(monkeypatch):
    """The three courses' and the implicit cells' own β (δ = β - β_bulk, the kernel's δ
    table on their rows) give the same surface histories as the two-table mode (β K of every
    element in a second full table applied on every row): an independent path to the same
    equations. 150 steps of a loaded paved quarter model at one fixed step. Tolerance:
    displacement and velocity 1e-10 of their peaks, acceleration 1e-9: round-off, which
    the accelerations of the stiff courses amplify -- the same runs with the deviating β as
    main's sparse gather, or with the δ table, or with two tables differ pairwise by up to
    1.5e-11 (d, v) and 3.4e-10 (a) of the peaks over 400 steps; one δ-class left out makes
    the march diverge."""
    import roadvib.fem.box3d.model as box_model
    from roadvib.fem.box3d.assembly import KernelBeta

    fem = FEM3D(KV_PAVEMENT, SOIL, frequency_max=4.0, radius=5.0, frequency_min=2.0, progress=False)
    mesh = fem.build_mesh((0.0, fem.radius), fem.radius, symmetric_x=True, symmetric_y=True)
    one = fem.box_model(mesh)

    def two_tables(beta_cell, explicit_cell, solid):
        zero = np.zeros(beta_cell.shape)
        return KernelBeta(False, 0.0, beta_cell, zero, zero > 0)

    monkeypatch.setattr(box_model, "kernel_beta", two_tables)
    two = fem.box_model(mesh)
    assert one.uniform_beta and one.n_delta_classes > 0 and one.table_b.size == 0
    assert not two.uniform_beta and two.n_delta_classes == 0
    dt = 0.98 * min(one.time_step, two.time_step)
    got, want = (_surface_histories(m, dt, 150) for m in (one, two))
    for c, tol in enumerate((1e-10, 1e-10, 1e-9)):
        peak = np.max(np.abs(want[:, c]))
        error = np.max(np.abs(got[:, c] - want[:, c])) / peak
        assert error < tol, (c, error)


def test_implicit_explicit_stable_step_is_sharp(pavement_model):
    """The explicit part is stable up to Δt = 2/ω_E, ω_E² = λ_max(K_E, M) (Hughes-Liu):
    ω_E from Lanczos through the kernel equals scipy's eigsh on the element-assembled K - K_I
    (0.5 %), is far below the all-explicit ω_max (the asphalt's), and free vibration from a
    random state stays bounded at 0.97 x 2/ω_E (growth < 2x in 400 steps) but explodes at
    1.05 x (> 1e3: the amplification of the highest mode is ~1.3 per step)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    _, model = pavement_model
    K, _, K_I, _ = _global_matrices(model)
    fr = np.moveaxis(model.free, 0, -1).ravel()
    d = 1 / np.sqrt(np.repeat(model.mass.ravel(), 3)[fr])
    KE = (K - K_I)[fr][:, fr]
    lam_e = spla.eigsh(sp.diags(d) @ KE @ sp.diags(d), k=1, which="LA", tol=1e-4)[0][0]
    lam_all = spla.eigsh(sp.diags(d) @ K[fr][:, fr] @ sp.diags(d), k=1, which="LA", tol=1e-4)[0][0]
    assert model.omega_max == pytest.approx(np.sqrt(lam_e), rel=5e-3)
    assert np.sqrt(lam_all) > 10 * np.sqrt(lam_e)
    growth = {}
    saved = (
        model.stable_time_step,
        model.time_step,
        model.damping.copy(),
        model.beta,
        model.C_I,
        model.kernel_table_d,
    )
    try:
        # undamped (the limit is then exactly 2 / ω_E): no α, no β, explicit or implicit
        model.damping[...] = 0.0
        model.beta = 0.0
        model.C_I, model.kernel_table_d = (0 * m for m in saved[4:])
        model.stable_time_step = np.inf
        for factor in (0.97, 1.05):
            model.time_step = None
            model.set_time_step(factor * 2 / model.omega_max)
            s = model.state()
            rng = np.random.default_rng(5)
            s.d[:, 1:-1, 1:-1, 1:-1][model.free] = rng.standard_normal(int(model.free.sum()))
            start = np.max(np.abs(s.d))
            for _ in range(400):
                model.step(s)
            growth[factor] = np.max(np.abs(s.d)) / start
    finally:
        model.stable_time_step, model.damping[...] = saved[0], saved[2]
        model.beta, model.C_I, model.kernel_table_d = saved[3:]
        model.time_step = None
        model.set_time_step(saved[1])
    assert growth[0.97] < 2.0, growth
    assert growth[1.05] > 1e3, growth


# -- moving load (paper Figure 3) ------------------------------------------------------------
FIG3_SPEED = 8.0
FIG3_DISTANCE = 9.0


def fig3_case(frequency_max=4.0, half_length=10.0, frequency_min=1.0, ramp=1.2, sampling_rate=40.0):
    """Constant 50 kN load at 8 m/s from -L to +L, receiver level with the middle at 9 m."""
    duration = 2 * half_length / FIG3_SPEED
    loads = MovingLoads.constant(
        50e3, FIG3_SPEED, duration, sampling_rate, start_position=-half_length
    )
    model = FEM3D(
        [], SOIL, frequency_max=frequency_max, frequency_min=frequency_min, progress=False
    )
    rec = np.array([[0.0, FIG3_DISTANCE]])
    tapered = hann_taper(loads, ramp)
    return model, loads, tapered, rec


@pytest.fixture(scope="module")
def fig3():
    model, loads, tapered, rec = fig3_case()
    raw = model.response(loads, rec).displacement[0]
    smooth = model.response(tapered, rec).displacement[0]
    reference = HalfSpace(SOIL).response(tapered, rec, frequency_max=model.frequency_max)
    return loads.time, raw, smooth, reference.displacement[0], model


def test_taper_removes_start_pulse(fig3):
    """Paper Fig. 3: without the taper the load appearing suddenly at the model's edge sends
    a wave pulse to the receiver; the quasi-static bowl of a downward load only settles the
    ground, so the pulse shows as *upward* motion, early in the pass. The Hann taper removes
    the pulse. Measured (frequency_max 4 Hz, 1.2 s ramps): upward peak 8.8 % of the settlement
    without taper, in the first 0.5 s; with the taper 0.1 % there, and what upward motion
    remains (3.7 %, late, as the load ramps out while the box's damping zone creeps back)
    is well below the unfiltered pulse. Limits 7 %, 2 %, 0.7x."""
    t, raw, smooth, _, _ = fig3
    peak = np.max(np.abs(smooth))
    early = t < 0.5
    assert np.max(raw[early]) > 0.07 * peak
    assert np.max(smooth[early]) < 0.02 * peak
    assert np.max(smooth) < 0.7 * np.max(raw)


def test_moving_load_matches_analytical(fig3):
    """Tapered constant load, FE vs the analytical moving-load superposition of the exact
    half-space Green's function (same tapered loads, same damping, same 4 Hz band).
    Tolerances: peak settlement within 15 %, energy misfit below 5 %, time of the peak
    within 0.15 s. Reason: the box truncates the static part of the bowl (fixed outer
    faces) and the mass-proportional zone resists slow motion (the quasi-static bowl lies
    below frequency_min); measured peak -9.6 %, misfit 1.8 %, peak 0.075 s early."""
    t, _, smooth, reference, _ = fig3
    peak_err = np.min(smooth) / np.min(reference) - 1
    misfit = np.sum((smooth - reference) ** 2) / np.sum(reference**2)
    assert abs(peak_err) < 0.15, peak_err
    assert misfit < 0.05, misfit
    assert abs(t[np.argmin(smooth)] - t[np.argmin(reference)]) <= 0.15 + 1e-9


def test_response_checks(fig3):
    """Receivers outside the model and loads not symmetric about the symmetric model's plane
    (one wheel line off the axis) are refused."""
    _, _, _, _, model = fig3
    loads = MovingLoads.constant(1e3, 8.0, 0.5, 50.0, track_offset=1.0)
    with pytest.raises(ValueError, match=r"no mirror of equal force.*symmetric=False"):
        model.response(loads, [[0.0, 5.0]])
    tiny = FEM3D([], SOIL, frequency_max=6.0, frequency_min=2.0, memory_limit=1e6, progress=False)
    with pytest.raises(MemoryError, match="more than memory_limit"):
        tiny.response(MovingLoads.constant(1e3, 8.0, 0.5, 50.0), [[0.0, 5.0]])


@pytest.mark.slow
def test_open_trench_reduces_response_behind_it():
    """An open trench 1 m wide and 3 m deep at 4 m from the road, load pulse on the axis:
    the surface response behind it (7-9 m) at 10-12 Hz drops (insertion loss > 3 dB; a
    trench deeper than ~0.6 Rayleigh wavelengths screens it, measured ~6-10 dB) while in
    front (2 m) it changes by less than 3 dB."""
    kwargs = dict(frequency_max=12.0, radius=10.0, frequency_min=4.0, progress=False)
    bare = FEM3D([], SOIL, **kwargs)
    trench = FEM3D([], SOIL, trench=Trench(distance=4.0, width=1.0, depth=3.0), **kwargs)
    d = np.array([2.0, 7.0, 8.0, 9.0])
    f = np.array([10.0, 11.0, 12.0])
    ratio = np.abs(trench.frf_across_road(d[:, None], f) / bare.green_zz(d[:, None], f))
    loss_db = -20 * np.log10(ratio)
    assert np.all(np.abs(loss_db[0]) < 3.0), loss_db
    assert np.mean(loss_db[1:]) > 3.0, loss_db


def test_scenario_method_fem_3d():
    """The case-study scenario with method = "fem_3d" builds a FEM3D with the analysis
    frequency_max and the same layers as the analytical case study (no run: that is a long job)."""
    from pathlib import Path

    from roadvib import scenario

    here = Path(__file__).resolve().parents[2] / "examples"
    sc = scenario.load(here / "paper_case_study_fem3d.toml")
    assert isinstance(sc.propagator, FEM3D)
    assert sc.propagator.frequency_max == sc.data["analysis"]["frequency_max"] == 30.0
    analytical = scenario.load(here / "paper_case_study.toml")
    assert sc.propagator.layers == tuple(analytical.propagator.layers)
    assert sc.data["analysis"]["taper_ramp_time"] > 0


def test_symmetry_plane_equals_full_model():
    """A load on the road axis: the half model (symmetry plane y = 0, load P/2 on the axis
    nodes) and the full model (both sides meshed, mirrored nodes) give the same motion at
    y = +3 m, and the full model is symmetric (y = -3 m equals +3 m, to round-off, 1e-12).
    The meshes are identical, but the half model lacks the modes antisymmetric in y, so its
    ω_max and hence its step differ (5 vs 4.17 ms here): tolerance 1e-3 of the peak for
    that O((ω Δt)²) difference (measured 1.6e-4)."""
    loads = hann_taper(MovingLoads.constant(10e3, 8.0, 1.5, 40.0, start_position=-6.0), 0.5)
    rec = np.array([[0.0, 3.0], [0.0, -3.0]])
    kwargs = dict(frequency_max=4.0, frequency_min=2.0, y_max=5.0, progress=False)
    half = FEM3D([], SOIL, **kwargs).response(loads, rec).displacement
    full = FEM3D([], SOIL, symmetric=False, **kwargs).response(loads, rec).displacement
    peak = np.max(np.abs(full))
    assert peak > 0
    assert np.max(np.abs(half - full)) < 1e-3 * peak
    assert np.max(np.abs(full[0] - full[1])) < 1e-12 * peak


def test_symmetry_plane_takes_two_centred_wheel_lines():
    """Two wheel lines at y = ±1 m, half the axle load each (a centred vehicle): the half
    model carries the +1 m wheel whole (its mirror is the other wheel) and matches the full
    model with both wheels meshed; same tolerance and reason as the axis load above."""
    axle = hann_taper(MovingLoads.constant(10e3, 8.0, 1.5, 40.0, start_position=-6.0), 0.5)
    loads = on_wheel_lines(axle, 2.0)
    rec = np.array([[0.0, 3.0], [0.0, -3.0]])
    kwargs = dict(frequency_max=4.0, frequency_min=2.0, y_max=5.0, progress=False)
    half = FEM3D([], SOIL, **kwargs).response(loads, rec).displacement
    full = FEM3D([], SOIL, symmetric=False, **kwargs).response(loads, rec).displacement
    peak = np.max(np.abs(full))
    assert peak > 0
    assert np.max(np.abs(half - full)) < 1e-3 * peak
    assert np.max(np.abs(full[0] - full[1])) < 1e-12 * peak
    # and the wheel lines matter: the axle on the axis gives another motion at 3 m
    on_axis = FEM3D([], SOIL, **kwargs).response(axle, rec).displacement
    assert np.max(np.abs(on_axis - half)) > 0.02 * peak


def test_pavement_ends_at_shoulder_and_trench_is_void():
    """Mesh geometry: the pavement course's elements stop at the shoulder (beyond it, the
    layer below fills its depth), the open trench's elements are void, nodes lie on the
    shoulder, the trench faces and every interface."""
    pavement = Layer(0.2, Material(5e9, 0.35, 2400.0, name="asphalt"))
    base = Layer(1.0, Material(3e8, 0.35, 2100.0, name="base"))
    model = FEM3D(
        [pavement, base],
        SOIL,
        frequency_max=6.0,
        pavement_layers=1,
        pavement_half_width=3.5,
        trench=Trench(distance=5.0, width=1.0, depth=2.0),
        progress=False,
    )
    mesh = model.build_mesh((0.0, 5.0), 9.0)
    for value in (3.5, 5.0, 6.0):
        assert np.min(np.abs(mesh.y_nodes - value)) < 1e-9
    for value in (-0.2, -1.2, -2.0):
        assert np.min(np.abs(mesh.z_nodes - value)) < 1e-9
    yc = 0.5 * (mesh.y_nodes[1:] + mesh.y_nodes[:-1])
    zc = 0.5 * (mesh.z_nodes[1:] + mesh.z_nodes[:-1])
    names = np.array([m.name for m in mesh.materials] + ["void"])
    mat = names[mesh.element_material]  # -1 -> "void"
    top = zc > -0.2
    assert set(mat[np.ix_(yc < 3.5, top)].ravel()) == {"asphalt"}
    assert set(mat[np.ix_((yc > 3.5) & (yc < 5.0), top)].ravel()) == {"base"}
    assert set(mat[np.ix_((yc > 5.0) & (yc < 6.0), zc > -2.0)].ravel()) == {"void"}
    assert set(mat[np.ix_((yc > 5.0) & (yc < 6.0), (zc < -2.0) & (zc > -5.0))].ravel()) <= {"soil"}


def test_interrupted_run_caches_nothing(monkeypatch):
    """An interrupted impulse integration leaves no cached response behind: the next call
    integrates again from rest."""
    model = FEM3D([], SOIL, frequency_max=4.0, radius=6.0, frequency_min=2.0, progress=False)
    explicit = model.impulse_model
    calls = {"n": 0}
    original = explicit.step

    def failing(*args):
        calls["n"] += 1
        if calls["n"] == 20:
            raise KeyboardInterrupt
        original(*args)

    monkeypatch.setattr(explicit, "step", failing)
    with pytest.raises(KeyboardInterrupt):
        model.green_zz(3.0, 3.0)
    assert model._impulse is None and not model._spectra
    monkeypatch.setattr(explicit, "step", original)
    assert np.isfinite(model.green_zz(3.0, 3.0))


@pytest.mark.slow
def test_scenario_run_fem_3d_with_pavement():
    """The case-study scenario with method = "fem_3d" runs end to end through the runner
    at a low frequency_max (5 Hz, the pavement integrated implicitly): both humps, receivers and the
    PPV-against-distance line, next to the same scenario with method = "layered" (same
    cropped loads, band-limited to 5 Hz by both). PPV within 25 % at 3 m and 6 m: at 5 Hz
    the elements are 1.9 m and the zone is designed for 1.25 Hz (measured 3-D / layered =
    1.01-1.11; ~100 s, the 94 m zone of frequency_min = frequency_max/4 makes it slow)."""
    from pathlib import Path

    from roadvib import runner, scenario

    here = Path(__file__).resolve().parents[2] / "examples"
    data = scenario.load(here / "paper_case_study_fem3d.toml").data
    data = dict(data, analysis=dict(data["analysis"], frequency_max=5.0, sampling_rate=100.0))
    fem = scenario.from_dict(data)
    layered = scenario.from_dict(dict(data, ground=dict(data["ground"], method="layered")))
    ratios = []
    for a, b in zip(runner.run_scenario(fem), runner.run_scenario(layered), strict=True):
        assert a.road == b.road
        ppv_fem, ppv_layered = (np.max(np.abs(c.motion.velocity), axis=1) for c in (a, b))
        ratios.append(ppv_fem / ppv_layered)
        assert np.all(np.isfinite(a.distance_line.velocity))
    ratios = np.array(ratios)
    assert np.all(np.abs(ratios - 1) < 0.25), ratios
