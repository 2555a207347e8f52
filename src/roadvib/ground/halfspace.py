"""Homogeneous viscoelastic half-space under a vertical surface point load.

Two propagators, both with ``green_zz(distance, frequency)`` (e^{+iωt}, positive along the
force, [m/N]):

:class:`FarField`
    The Rayleigh-wave far field of the paper's Eq. 1 (D'Apuzzo et al.; Hunt 1991),
    ``H_z = (ωK / 2ρc_R³) H0^(2)(ωr/c_R) · damping``, with K(ν) from the exact residue of
    the Rayleigh pole (:func:`rayleigh_pole_factor`, phase -i in this convention) and the
    damping factor of Eq. 1 written for either damping kind: Kelvin--Voigt
    ``exp(-Dω²r/2c_R)`` or hysteretic ``exp(-ηωr/2c_R)`` (a real wavenumber ω/c_R times a
    real decay: the first-order form of the complex wavenumber).

:class:`HalfSpace`
    The exact solution (Lamb 1904) with complex moduli from
    :meth:`Material.complex_factor`, body waves and near field included::

        u_z(r, ω) = -(P / 2πG*) ∫0^∞ k_s² ν_p k J0(kr) / F(k) dk,
        F = (2k² - k_s²)² - 4k²ν_pν_s,   ν_j = sqrt(k² - k_j²), Re ν_j ≥ 0.

Integration scheme of :class:`HalfSpace` (why it converges)
-----------------------------------------------------------
With s = k c_s/ω (elastic c_s) and x = ωr/c_s the integral is ``-(P k_s0/2πG*) I(x)``,
``I(x) = ∫0^∞ g(s) J0(sx) ds``; g is odd in s and, for every complex factor φ = 1 + iη or
1 + iωD, ``g(s; φ) = g0(s√φ)``, so all its singularities are those of the elastic g0
scaled by 1/√φ: branch points at κ/√φ and 1/√φ and the Rayleigh pole s_R = (c_s/c_R)/√φ,
all just below the real axis (outgoing waves, e^{+iωt}). Six pieces of g are removed
analytically and their Hankel transforms added back in closed form:

1. the k -> ∞ limit c∞ = -(1-ν)                       ->  c∞ / x (the Boussinesq term);
2. the Rayleigh pole pair 2A s/(s² - s_R²)             ->  2A K0(i s_R x) = -iπA H0^(2)(s_R x)
   (pole residue extraction: exact also without damping, where the pole is on the axis);
3. minus that term's 1/s tail 2A s/(s² + 1)            ->  2A K0(x);
4. the 1/s² term c2 s/(s² + 1)^{3/2}                    ->  c2 e^{-x};
5. the 1/s³ term c3 s/(s² + 1)²                          ->  c3 x K1(x) / 2;
6. the 1/s⁴ term c4 s/(s² + 1)^{5/2}                    ->  c4 (1 + x) e^{-x} / 3.

The coefficients A (residue), c∞, c2 are analytic; c4 comes from a Richardson
extrapolation of the kernel's large-s expansion (done once per material). The remainder is
bounded, smooth apart from square-root branch points, and decays like s^-5: it is
integrated along the real axis up to S = clip(10 x^-0.4, 5, 10) by 10-point
Gauss--Legendre panels no wider than two J0 periods (4π/x) and 0.25, with panel ends on
the branch points and the pole and geometric grading (factor 2) towards the branch points
down to a fifth of their distance from the axis (1e-6 without damping), where the
integrand has an integrable square-root kink. Beyond S the remainder is taken as its value
at S, whose J0 integral is closed form (``itj0y0``): this removes the leading truncation
error, leaving O(S^-6/x). The pairs (r, f) are grouped by x into octave bins, one set of
nodes per bin: a loop over ~10 bins, everything else vectorised. With a single damping
factor for every pair (hysteretic or no damping) I depends on x only; when it is cheaper,
the numerically integrated part is evaluated on an x grid (step 0.3, logarithmic below 1)
and interpolated by cubic splines (error < 1e-4 of it, tested).

Accuracy (tested against ``refine=4``, i.e. 4x narrower panels and 4x longer truncation,
and against closed forms: Boussinesq, Pekeris, the Rayleigh far field): relative error
below 3e-4 for 1--100 Hz, 1--100 m, c_s 50--1000 m/s, η 0.01--0.1, wherever |G| exceeds
1e-4 of the static value at that distance; elsewhere (strong material attenuation) an
absolute floor of ~1e-7 of the static value, the cancellation limit of a real-axis
integral.

At f = 0 the static Boussinesq value (1-ν)/(2πGr) is returned; G(-f) = conj G(f).
"""

from __future__ import annotations

import logging
import math

import numpy as np
import numpy.typing as npt
from scipy import special
from scipy.interpolate import CubicSpline

from roadvib import _checks
from roadvib.ground.base import DispersionCurve, Propagator, dispersion_mode
from roadvib.ground.material import Material, rayleigh_velocity_ratio

# private shorthands of the array types of the kernels below
_Real = npt.NDArray[np.float64]
_Complex = npt.NDArray[np.complex128]

__all__ = ["FarField", "HalfSpace", "elastic_pole", "rayleigh_pole_factor"]

log = logging.getLogger(__name__)

_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)
_PERIODS_PER_PANEL = 2.0  # J0 periods per 10-point panel
_X_STEP = 0.3  # grid step in x = ωr/c_s for interpolating the numerical part


# --------------------------------------------------------------------------------------
# dimensionless kernel
# --------------------------------------------------------------------------------------
def _kernel(s: npt.ArrayLike, phi: complex | _Complex, kappa2: float) -> _Complex:
    """g(s; φ) = s_s² s ν_p / F in units of k_s0 (s real >= 0, φ complex factor)."""
    s = np.asarray(s, dtype=float)
    ss2 = 1.0 / phi
    sp2 = kappa2 / phi
    a = s * s
    n_p = np.sqrt(a - sp2 + 0j)
    n_s = np.sqrt(a - ss2 + 0j)
    r = 2.0 * a - ss2
    direct = r * r - 4.0 * a * n_p * n_s
    # rationalised form, free of the (k_s/k)² cancellation at large s
    numer = 16.0 * a**3 * (sp2 - ss2) + 8.0 * a**2 * ss2 * (3 * ss2 - 2 * sp2)
    numer = numer - 8.0 * a * ss2**3 + ss2**4
    denom = r * r + 4.0 * a * n_p * n_s
    big = s > 2.0
    F = np.where(big, numer / np.where(big, denom, 1.0), direct)
    g: _Complex = ss2 * s * n_p / F
    return g


def elastic_pole(poisson_ratio: float) -> tuple[float, float, float, float, float, float]:
    """The elastic half-space's Rayleigh pole in units of k_s0 (also used by the layered
    model's asymptote): (κ² = (c_s/c_p)², σ = c_s/c_R, A0 the residue of g0 at σ, and the
    large-wavenumber expansion coefficients c∞, c2, c4 of the kernel) [-]."""
    nu = poisson_ratio
    kappa2 = (1 - 2 * nu) / (2 * (1 - nu))
    sigma = 1.0 / rayleigh_velocity_ratio(nu)
    w = sigma
    n_p = math.sqrt(w * w - kappa2)
    n_s = math.sqrt(w * w - 1.0)
    dF = 8 * w * (2 * w * w - 1) - 8 * w * n_p * n_s - 4 * w**3 * (n_s / n_p + n_p / n_s)
    A0 = w * n_p / dF
    c_inf = -(1.0 - nu)
    e0 = 1.0 + 0.5 * (1.0 - kappa2) ** 2
    c2 = c_inf * (-0.5 * kappa2 - e0 / (2.0 * (kappa2 - 1.0)))
    # s^-4 coefficient of g0, by Richardson extrapolation of its large-s expansion
    est = []
    for s in (100.0, 200.0):
        g = _kernel(np.array([s]), 1.0 + 0j, kappa2)[0].real
        est.append((g - c_inf - c2 / s**2) * s**4)
    c4 = (4.0 * est[1] - est[0]) / 3.0
    return kappa2, sigma, A0, c_inf, c2, c4


def rayleigh_pole_factor(poisson_ratio: float) -> complex:
    """K(ν) of the paper's Eq. 1 from the exact Rayleigh-pole residue [-].

    ``H_z -> (ωK / 2ρc_R³) H0^(2)(ωr/c_R)`` far from the load; K is purely imaginary with
    phase -i in the e^{+iωt} convention, ``K = i A0 (c_R/c_s)³`` with A0 the residue of the
    dimensionless Lamb kernel at the Rayleigh pole.

    Parameters
    ----------
    poisson_ratio : float
        Poisson ratio ν [-], in (-1, 0.5).
    """
    nu = _checks.in_range(
        "poisson_ratio", poisson_ratio, -1.0, 0.5, "-", low_inclusive=False, high_inclusive=False
    )
    _, sigma, A0, _, _, _ = elastic_pole(nu)
    factor: complex = 1j * A0 / sigma**3
    return factor


class FarField(Propagator):
    """Rayleigh-wave far field of a vertical point load, paper Eq. 1.

    ``H_z = (ωK / 2ρc_R³) H0^(2)(ωr/c_R) exp(-η(ω) ωr / 2c_R)`` with η(ω) = η (hysteretic)
    or ωD (Kelvin--Voigt, giving Eq. 1's exp(-Dω²r/2c_R)). Valid for k_R r >> 1; it has no
    static part (0 at f = 0).

    Parameters
    ----------
    material : Material
        The half-space material.
    """

    def __init__(self, material: Material):
        if not isinstance(material, Material):
            raise TypeError(f"material must be a Material, got {type(material).__name__}")
        self.material = material
        self.K = rayleigh_pole_factor(material.poisson_ratio)

    def __repr__(self) -> str:
        return f"FarField({self.material!r})"

    @property
    def slowest_wave_velocity(self) -> float:
        """Rayleigh-wave velocity of the material [m/s]."""
        return self.material.rayleigh_velocity

    def green_zz(self, distance: npt.ArrayLike, frequency: npt.ArrayLike) -> _Complex:
        """Far-field vertical displacement per unit vertical point force [m/N].

        Parameters
        ----------
        distance : array_like
            Distance from the load [m], > 0.
        frequency : array_like
            Frequency [Hz], broadcast against ``distance``.
        """
        r, f = self.check_green_inputs(distance, frequency)
        m = self.material
        c_r = m.rayleigh_velocity
        omega = 2 * np.pi * np.abs(f)
        eta = m.loss_factor_at(np.abs(f))
        arg = omega * r / c_r
        with np.errstate(invalid="ignore", divide="ignore"):
            h = omega * self.K / (2 * m.density * c_r**3) * special.hankel2(0, arg)
        h = h * np.exp(-eta * arg / 2.0)
        h = np.where(omega > 0, h, 0.0)
        green: _Complex = np.where(f < 0, np.conj(h), h)
        return green


class HalfSpace(Propagator):
    """Exact vertical point-load Green's function of a viscoelastic half-space (Lamb).

    Body waves, Rayleigh wave and near field; static limit Boussinesq (1-ν)/(2πGr). See the
    module docstring for the wavenumber integration.

    Parameters
    ----------
    material : Material
        Half-space material; damping from :meth:`Material.complex_factor`.
    refine : float
        Accuracy knob (>= 1): panels are ``refine`` times narrower and the truncation point
        ``refine`` times further out. Default 1 meets 1e-3 relative error; used by the tests
        to build a converged reference.
    """

    _interpolate_above = 2000  # pairs (r, f) above which the x-grid interpolation is used

    def __init__(self, material: Material, *, refine: float = 1.0):
        if not isinstance(material, Material):
            raise TypeError(f"material must be a Material, got {type(material).__name__}")
        self.material = material
        self.refine = _checks.in_range("refine", refine, 1.0, 64.0, "-")
        (self._kappa2, self._sigma, self._A0, self._c_inf, self._c2, self._c4) = elastic_pole(
            material.poisson_ratio
        )

    def __repr__(self) -> str:
        return f"HalfSpace({self.material!r})"

    @property
    def slowest_wave_velocity(self) -> float:
        """Rayleigh-wave velocity of the material [m/s]."""
        return self.material.rayleigh_velocity

    def dispersion(
        self, frequency: npt.ArrayLike, *, mode: int = 0, wave: str = "rayleigh"
    ) -> DispersionCurve:
        """The Rayleigh wave of a homogeneous half-space: no dispersion, c_R at every
        frequency [Hz] (:class:`~roadvib.ground.base.DispersionCurve`, as
        :meth:`LayeredHalfSpace.dispersion`)."""
        dispersion_mode(mode, wave)
        f = _checks.positive_array("frequency", frequency, "Hz")
        return DispersionCurve(f, np.full(f.shape, self.material.rayleigh_velocity), mode, wave)

    # -- quadrature ---------------------------------------------------------------------
    def _truncation(self, x_hi: float) -> float:
        """Truncation point S of the s integral for x <= x_hi."""
        return self.refine * float(np.clip(10.0 / max(x_hi, 1.0) ** 0.4, 5.0, 10.0))

    def _nodes(self, x_hi: float, offset: float) -> tuple[_Real, _Real]:
        """Gauss--Legendre nodes and weights in s for x <= x_hi.

        ``offset`` is the smallest distance of the branch points from the real axis; the
        geometric grading towards them stops a few times below it.
        """
        ref = self.refine
        s_max = self._truncation(x_hi)
        h = min(0.25, _PERIODS_PER_PANEL * 2 * np.pi / max(x_hi, 1e-12)) / ref
        levels = int(np.clip(np.ceil(np.log2(0.25 / max(0.2 * offset, 1e-6))), 3, 18))
        grade = 0.25 * 0.5 ** np.arange(0, levels)
        special_pts = [math.sqrt(self._kappa2), 1.0, self._sigma]
        breaks: list[npt.ArrayLike] = [
            np.linspace(0.0, s_max, math.ceil(s_max / h) + 1),
            special_pts,
        ]
        for c in special_pts[:2]:
            breaks.append(c + grade)
            breaks.append(c - grade)
        b = np.unique(np.concatenate(breaks))
        b = b[(b >= 0) & (b <= s_max)]
        lo, hi = b[:-1], b[1:]
        half = 0.5 * (hi - lo)
        nodes = (0.5 * (hi + lo))[:, None] + half[:, None] * _GL_X[None, :]
        weights = half[:, None] * _GL_W[None, :]
        return nodes.ravel(), weights.ravel()

    def _remainder(self, s: _Real, phis: _Complex) -> _Complex:
        """g minus its six analytically integrated pieces, shape (n_phi, n_s)."""
        phi = phis[:, None]
        A = self._A0 / np.sqrt(phi)
        sR2 = self._sigma**2 / phi
        c2 = self._c2 / phi
        c3 = -2.0 * A * (1.0 + sR2)
        c4 = self._c4 / phi**2 + 1.5 * c2
        s2 = s * s
        g = _kernel(s[None, :], phi, self._kappa2)
        one = s2 + 1.0
        remainder: _Complex = (
            g
            - self._c_inf
            - 2.0 * A * s / (s2 - sR2)
            + 2.0 * A * s / one
            - c2 * s / one**1.5
            - c3 * s / one**2
            - c4 * s / one**2.5
        )
        return remainder

    def _closed_form(self, x: _Real, phi: _Complex) -> _Complex:
        A = self._A0 / np.sqrt(phi)
        sR = self._sigma / np.sqrt(phi)
        c2 = self._c2 / phi
        c3 = -2.0 * A * (1.0 + sR * sR)
        c4 = self._c4 / phi**2 + 1.5 * c2
        closed: _Complex = (
            self._c_inf / x
            - 1j * np.pi * A * special.hankel2(0, sR * x)
            - 2.0 * A * special.k0(x)
            + c2 * np.exp(-x)
            + 0.5 * c3 * x * special.k1(x)
            + c4 * (1.0 + x) * np.exp(-x) / 3.0
        )
        return closed

    def _integral(self, x: _Real, phi: _Complex) -> _Complex:
        """I(x; φ) for 1-D arrays x > 0, φ (same length)."""
        out = self._closed_form(x, phi)
        phis = np.unique(phi)
        grid = np.unique(
            np.concatenate(
                [
                    np.geomspace(max(float(x.min()), 1e-6), 1.0, 40),
                    np.arange(1.0, max(float(x.max()), 2.0) + 2 * _X_STEP, _X_STEP),
                ]
            )
        )
        cost_grid = np.maximum(grid, 10.0).sum()
        cost_direct = np.maximum(x, 10.0).sum()  # quadrature nodes grow like x
        if phis.size == 1 and x.size > self._interpolate_above and cost_grid < cost_direct / 2:
            # one damping factor (hysteretic or none): I depends on x alone, and the
            # numerically integrated part is smooth in x (periods >= 2π/S, amplitude
            # falling like s^-5): cubic spline from a grid of step 0.3
            on_grid = self._numerical_part(grid, np.full(grid.size, phis[0]))
            spline = CubicSpline(np.log(grid[:40]), on_grid[:40])
            out += np.where(
                x < 1.0,
                spline(np.log(np.clip(x, grid[0], 1.0))),
                CubicSpline(grid[39:], on_grid[39:])(np.maximum(x, 1.0)),
            )
            return out
        return out + self._numerical_part(x, phi)

    def _numerical_part(self, x: _Real, phi: _Complex) -> _Complex:
        """∫0^∞ remainder(s) J0(sx) ds for 1-D arrays x > 0, φ."""
        out = np.zeros(x.size, dtype=complex)
        bins = np.maximum(np.ceil(np.log2(np.maximum(x, 1e-300))), 0).astype(int)
        for b in np.unique(bins):
            sel = np.flatnonzero(bins == b)
            phis, inv = np.unique(phi[sel], return_inverse=True)
            offset = float(np.min(np.abs(np.imag(1.0 / np.sqrt(phis)))))
            s, w = self._nodes(2.0**b, offset)
            s_max = self._truncation(2.0**b)
            rem = self._remainder(s, phis) * w[None, :]
            # the remainder beyond S taken as constant: its J0 integral is closed form
            end = self._remainder(np.array([s_max]), phis)[:, 0]
            chunk = max(1, int(2e6 // s.size))
            for start in range(0, sel.size, chunk):
                idx = sel[start : start + chunk]
                j0 = special.j0(x[idx, None] * s[None, :])
                if phis.size == 1:
                    out[idx] += j0 @ rem[0]
                else:
                    out[idx] += np.einsum("ij,ij->i", j0, rem[inv[start : start + chunk]])
            xs = x[sel]
            tail = (1.0 - special.itj0y0(s_max * xs)[0]) / xs
            out[sel] += end[inv] * tail
        return out

    def green_zz(self, distance: npt.ArrayLike, frequency: npt.ArrayLike) -> _Complex:
        """Exact vertical displacement per unit vertical point force [m/N].

        Parameters
        ----------
        distance : array_like
            Distance from the load [m], > 0.
        frequency : array_like
            Frequency [Hz], broadcast against ``distance``; f = 0 gives Boussinesq.

        Returns
        -------
        ndarray of complex
            e^{+iωt}, positive along the force.

        Examples
        --------
        At f = 0 it is Boussinesq's (1 - ν) / (2π G r); at 20 Hz the wave lags behind:

        >>> import numpy as np
        >>> from roadvib.ground import HalfSpace, Material
        >>> ground = HalfSpace(Material(7e7, 0.40, 1800.0))  # G = E / (2 (1 + ν)) = 25 MPa
        >>> bool(np.isclose(ground.green_zz(5.0, 0.0), (1 - 0.40) / (2 * np.pi * 25e6 * 5.0)))
        True
        >>> h = ground.green_zz(np.array([5.0, 10.0]), 20.0)  # [m/N]
        >>> [f"{v:.3g}" for v in np.abs(h)]
        ['1.04e-09', '6.35e-10']
        """
        r, f = self.check_green_inputs(distance, frequency)
        shape = r.shape
        r, f = r.ravel(), f.ravel()
        m = self.material
        G = m.shear_modulus
        out = np.empty(r.size, dtype=complex)
        fa = np.abs(f)
        static = fa == 0
        out[static] = (1.0 - m.poisson_ratio) / (2 * np.pi * G * r[static])
        dyn = ~static
        if np.any(dyn):
            ks0 = 2 * np.pi * fa[dyn] / m.shear_wave_velocity
            phi = np.asarray(m.complex_factor(fa[dyn]), dtype=complex)
            x = ks0 * r[dyn]
            out[dyn] = -ks0 / (2 * np.pi * G * phi) * self._integral(x, phi)
        out = np.where(f < 0, np.conj(out), out)
        return out.reshape(shape)
