"""Horizontally layered viscoelastic half-space under a vertical surface point load.

Exact in the frequency--wavenumber domain. For each horizontal wavenumber k the P-SV
surface stiffness is built from the bottom up (stiffness / impedance recursion, equivalent
to the stiffness-matrix method of Kausel & Roësset 1981):

- half-space: ``K = -T_d D_d^{-1}`` from its down-going P and S waves;
- each layer, given the stiffness K_b of everything below it: the up-going amplitudes
  follow from the down-going ones by ``c_u = R c_d``,
  ``R = -(T_u + K_b D_u)^{-1} (T_d + K_b D_d) E``, and the stiffness at its top is
  ``K = -(T_d + T_u E R)(D_d + D_u E R)^{-1}``.

D and T are the 2x2 displacement and stress vectors of the waves and
``E = diag(exp(-ν_p h), exp(-ν_s h))``: down-going waves are referred to the top of the
layer and up-going ones to its bottom, so only decaying exponentials appear (no overflow,
unlike Thomson--Haskell products). All 2x2 products and inverses are written out
elementwise, so the recursion is vectorised over every (frequency, wavenumber) pair
(faster than ``np.linalg.solve`` on stacks of 2x2 matrices, same result). Damping enters
through the complex moduli of :meth:`Material.complex_factor`. For k >> ω/c_s the P and S
wave vectors become parallel and the inverses lose ~4 log10(k c_s/ω) digits; there the
wave vectors are built at the raised frequency k c_s,max/500, where the kernel is
quasi-static to (c_s,max/(500 c_s,min))² (:meth:`LayeredHalfSpace._quasi_static_frequency`).
The recursion is checked against a direct 6x6 boundary-value solve in the tests.

Wavenumber integration (why it converges)
-----------------------------------------
``u_z(r) = (1/2π) ∫0^∞ L(k) J0(kr) dk`` with L = k times the vertical surface flexibility.
For k -> ∞ the kernel tends to that of a half-space of the *top* material, whose expansion
``-(1/G1*)(c∞ + c2/s² + c4/s⁴)`` (s = k c_s1/ω, the same coefficients as in
:class:`~roadvib.ground.halfspace.HalfSpace`) is subtracted in the regularised form
``c∞ + c2 s/(s²+1)^{3/2} + c4 s/(s²+1)^{5/2}`` and added back by its closed-form transform
(c∞/x + c2 e^{-x} + c4 (1+x) e^{-x}/3: the Boussinesq term and two non-oscillating ones; no
top-layer Rayleigh pole is subtracted, so nothing has to cancel far away). The remainder
decays like exp(-2 k h_1) + O(s^-6) and is integrated along the real axis, where the poles
(surface-wave modes) lie just below the axis thanks to damping:

- [0, 1.6 ω/c_s,min]: the band holding every pole; 10-point Gauss--Legendre panels no wider
  than max(η, 2e-3) ω/(2 c_s,min) (about the pole half-width) and 2 J0 periods at the
  largest distance;
- up to k_t = 1.6 ω_max/c_s,min: smooth kernel, panels of 2 J0 periods;
- [k_t, k_end], k_end = max(k_t + 18/h_1, 20 ω_max/c_s1, 2 k_t): the smooth decaying
  tail, cut into pieces no longer than an octave and 2/h_1, each sampled at 12 Chebyshev
  points per frequency, interpolated (barycentric) onto fine panels that resolve J0 and
  integrated there (one moment matrix for all frequencies).

The truncation error is below exp(-36) of the interface term and ~20^-6 of the s^-6
term. Damping is required (loss factor or Kelvin--Voigt ωD >= 2e-3 at every frequency),
otherwise the poles sit on the integration path (a warning says so). Checked against
``refine=3`` (3x narrower panels, 3x longer tail) and, with identical layers, against
:class:`~roadvib.ground.halfspace.HalfSpace`: relative error below 2e-4 for 1--100 Hz,
1--100 m, η 0.01--0.1 wherever |G| exceeds 1e-4 of the static value at that distance, an
absolute floor of ~1e-7 of it elsewhere.
"""

from __future__ import annotations

import itertools
import logging
import math

import numpy as np
from scipy import special

from roadvib import _checks
from roadvib._checks import warn_user
from roadvib.ground.base import Propagator
from roadvib.ground.halfspace import elastic_pole
from roadvib.ground.material import Layer, Material

__all__ = ["LayeredHalfSpace"]

log = logging.getLogger(__name__)

_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)
_S_POLES = 1.6  # poles lie below 1.6 ω / c_s,min
_N_CHEB = 12
_QUASI_STATIC_RATIO = 500.0


def _panels(lo, hi, n):
    """Gauss--Legendre nodes/weights of n equal panels on [lo, hi] for each row.

    lo, hi: arrays (m,); returns (m, n*10) arrays.
    """
    t = np.arange(n + 1) / n
    b = lo[:, None] + (hi - lo)[:, None] * t[None, :]
    half = 0.5 * (b[:, 1:] - b[:, :-1])
    mid = 0.5 * (b[:, 1:] + b[:, :-1])
    nodes = mid[:, :, None] + half[:, :, None] * _GL_X
    weights = half[:, :, None] * _GL_W
    m = lo.size
    return nodes.reshape(m, -1), weights.reshape(m, -1)


class _Waves:
    """Wave vectors of one material at (frequency, wavenumber) pairs."""

    def __init__(self, material, omega, phi, k):
        G = material.shear_modulus * phi
        M = material.p_wave_modulus * phi
        rho = material.density
        ks2 = rho * omega**2 / G
        kp2 = rho * omega**2 / M
        self.nu_p = np.sqrt(k * k - kp2 + 0j)
        self.nu_s = np.sqrt(k * k - ks2 + 0j)
        ik = 1j * k
        b = G * (2 * k * k - ks2)
        # down-going (columns P, S): displacement (u_x, u_z), stress (τ_xz, σ_zz)
        self.Dd = (-ik, self.nu_s, -self.nu_p, -ik)
        self.Td = (2 * ik * G * self.nu_p, -b, b, 2 * ik * G * self.nu_s)
        self.Du = (-ik, -self.nu_s, self.nu_p, -ik)
        self.Tu = (-2 * ik * G * self.nu_p, -b, b, -2 * ik * G * self.nu_s)


def _mul(a, b):
    a11, a12, a21, a22 = a
    b11, b12, b21, b22 = b
    return (
        a11 * b11 + a12 * b21,
        a11 * b12 + a12 * b22,
        a21 * b11 + a22 * b21,
        a21 * b12 + a22 * b22,
    )


def _inv(a):
    a11, a12, a21, a22 = a
    det = a11 * a22 - a12 * a21
    return (a22 / det, -a12 / det, -a21 / det, a11 / det)


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b, strict=True))


def _neg(a):
    return tuple(-x for x in a)


def _diag_right(a, e1, e2):
    a11, a12, a21, a22 = a
    return (a11 * e1, a12 * e2, a21 * e1, a22 * e2)


def _surface_stiffness(layers, halfspace, omega, phis, k):
    """2x2 surface stiffness (tuple of 4 arrays) at broadcast (omega, k)."""
    w = _Waves(halfspace, omega, phis[-1], k)
    K = _neg(_mul(w.Td, _inv(w.Dd)))
    for layer, phi in zip(reversed(layers), reversed(phis[:-1]), strict=True):
        w = _Waves(layer.material, omega, phi, k)
        ep = np.exp(-w.nu_p * layer.thickness)
        es = np.exp(-w.nu_s * layer.thickness)
        lhs = _add(w.Tu, _mul(K, w.Du))
        rhs = _add(w.Td, _mul(K, w.Dd))
        R = _neg(_diag_right(_mul(_inv(lhs), rhs), ep, es))
        # E R: scale rows of R
        ER = (ep * R[0], ep * R[1], es * R[2], es * R[3])
        top_t = _add(w.Td, _mul(w.Tu, ER))
        top_u = _add(w.Dd, _mul(w.Du, ER))
        K = _neg(_mul(top_t, _inv(top_u)))
    return K


class LayeredHalfSpace(Propagator):
    """Horizontal viscoelastic layers over a viscoelastic half-space.

    Parameters
    ----------
    layers : sequence of Layer
        Layers from the surface down (pavement courses, soil strata); may be empty.
    halfspace : Material
        The material below the last layer.
    refine : float
        Accuracy knob (>= 1): panels ``refine`` times narrower (tests use it to build a
        converged reference).
    """

    def __init__(self, layers, halfspace: Material, *, refine: float = 1.0):
        layers = list(layers)
        for i, layer in enumerate(layers):
            if not isinstance(layer, Layer):
                raise TypeError(f"layers[{i}] must be a Layer, got {type(layer).__name__}")
        if not isinstance(halfspace, Material):
            raise TypeError(f"halfspace must be a Material, got {type(halfspace).__name__}")
        self.layers = tuple(layers)
        self.halfspace = halfspace
        self.refine = _checks.in_range("refine", refine, 1.0, 64.0, "-")
        self.materials = (*tuple(layer.material for layer in layers), halfspace)
        _, _, _, self._c_inf, self._c2, self._c4 = elastic_pole(self.materials[0].poisson_ratio)
        self._cs_min = min(m.shear_wave_velocity for m in self.materials)
        self._cs_max = max(m.shear_wave_velocity for m in self.materials)
        self._h_top = layers[0].thickness if layers else 1.0
        self._h_top_inv = 1.0 / self._h_top

    def __repr__(self):
        return f"LayeredHalfSpace({list(self.layers)!r}, {self.halfspace!r})"

    @property
    def slowest_wave_velocity(self) -> float:
        """0.9 x the slowest Rayleigh velocity of the materials [m/s]."""
        return 0.9 * min(m.rayleigh_velocity for m in self.materials)

    # -- kernel -------------------------------------------------------------------------
    _static_phi = None  # set while evaluating the static limit (elastic + 1 % damping)

    def _phis(self, frequency):
        if self._static_phi is not None:
            full = np.full(np.shape(frequency), self._static_phi, dtype=complex)
            return [full for _ in self.materials]
        return [np.asarray(m.complex_factor(frequency), dtype=complex) for m in self.materials]

    def _eta(self, frequency):
        if self._static_phi is not None:
            return np.full(np.shape(frequency), self._static_phi.imag)
        return np.min([m.loss_factor_at(frequency) for m in self.materials], axis=0)

    def kernel(self, wavenumber, frequency) -> np.ndarray:
        """Wavenumber kernel L(k, ω) = k × vertical surface flexibility [m²/N].

        ``green_zz(r) = (1/2π) ∫0^∞ L(k) J0(kr) dk``; the flexibility is the vertical surface
        displacement per unit vertical surface stress amplitude of wavenumber k (e^{+iωt},
        positive along the load). For a half-space it is ``-k_s² ν_p / (G* F)``.

        Parameters
        ----------
        wavenumber : array_like
            Horizontal wavenumber k [rad/m], >= 0.
        frequency : array_like
            Frequency [Hz], > 0, broadcast against ``wavenumber``.
        """
        k = np.asarray(wavenumber, dtype=float)
        f = np.asarray(frequency, dtype=float)
        k, f = np.broadcast_arrays(k, f)
        return self._kernel(k, f)

    def _quasi_static_frequency(self, k, f):
        """Frequency used for the wave vectors at (k, f) [Hz].

        For k >> ω/c_s the P and S wave vectors become parallel and the 2x2 inverses lose
        about 4 log10(k c_s/ω) digits. There the kernel is quasi-static, L(k, ω) =
        L(k, 0)(1 + O((ω/k c_s)²)), so ω is raised to k c_s,max / 500: a relative change
        below (c_s,max / (500 c_s,min))², while keeping ~12 digits. Damping still uses
        the true frequency.
        """
        return np.maximum(f, k * self._cs_max / (2 * np.pi * _QUASI_STATIC_RATIO))

    def _kernel(self, k, f):
        f_waves = self._quasi_static_frequency(k, f)
        omega = 2 * np.pi * f_waves
        K = _surface_stiffness(self.layers, self.halfspace, omega, self._phis(f), k)
        det = K[0] * K[3] - K[1] * K[2]
        return k * K[0] / det

    def _remainder(self, k, f):
        """Kernel minus its large-k asymptote, both at the quasi-static frequency."""
        f_waves = self._quasi_static_frequency(k, f)
        return self._kernel(k, f) - self._asymptote(k, f, f_waves)

    def _asymptote(self, k, f, f_waves=None):
        """Large-k expansion of the top material's half-space kernel, regularised at k = 0.

        ``-(1/G1*) [c∞ + c2 s/(s²+1)^{3/2} + c4 s/(s²+1)^{5/2}]``, s = k c_s1/ω; its Hankel
        transform is :meth:`_asymptote_green`.
        """
        m = self.materials[0]
        phi = self._phis(f)[0]
        f_waves = f if f_waves is None else f_waves
        s = k * m.shear_wave_velocity / (2 * np.pi * f_waves)
        c2 = self._c2 / phi
        c4 = self._c4 / phi**2 + 1.5 * c2
        one = s * s + 1.0
        g = self._c_inf + c2 * s / one**1.5 + c4 * s / one**2.5
        return -g / (m.shear_modulus * phi)

    def _asymptote_green(self, r, f):
        """(1/2π) ∫ asymptote · J0(kr) dk in closed form, for f > 0."""
        m = self.materials[0]
        phi = self._phis(f)[0]
        ks0 = 2 * np.pi * f / m.shear_wave_velocity
        x = ks0 * r
        c2 = self._c2 / phi
        c4 = self._c4 / phi**2 + 1.5 * c2
        ex = np.exp(-x)
        total = self._c_inf / x + c2 * ex + c4 * (1.0 + x) * ex / 3.0
        return -ks0 / (2 * np.pi * m.shear_modulus * phi) * total

    # -- dispersion ---------------------------------------------------------------------
    def _elastic_det(self, omega, k):
        ones = [np.ones_like(omega, dtype=complex) for _ in self.materials]
        K = _surface_stiffness(self.layers, self.halfspace, omega, ones, k)
        return (K[0] * K[3] - K[1] * K[2]).real

    def rayleigh_dispersion(self, frequency, n_grid: int = 400) -> np.ndarray:
        """Fundamental-mode Rayleigh phase velocity of the elastic (undamped) profile [m/s].

        The slowest root c of det K(ω/c) = 0, the surface stiffness of the undamped layered
        medium (real for c below the half-space shear velocity): a scan over ``n_grid``
        velocities between 0.8 min c_R and the half-space c_s, vectorised over frequency,
        then bisection vectorised over frequency. Sign changes that are poles of the
        determinant (layer resonances) are skipped. NaN where no root exists below the
        half-space c_s (the fundamental mode is leaky there).

        Parameters
        ----------
        frequency : array_like
            Frequencies [Hz], > 0.
        n_grid : int
            Number of trial velocities of the scan [-].
        """
        f = _checks.positive_array("frequency", frequency, "Hz")
        shape = f.shape
        omega = 2 * np.pi * f.ravel()
        c_lo = 0.8 * min(m.rayleigh_velocity for m in self.materials)
        c_hi = self.halfspace.shear_wave_velocity * (1 - 1e-9)
        c = np.linspace(c_lo, c_hi, n_grid)
        det = self._elastic_det(omega[:, None], omega[:, None] / c[None, :])
        change = np.signbit(det[:, 1:]) != np.signbit(det[:, :-1])
        out = np.full(omega.size, np.nan)
        # candidate brackets, slowest first; all frequencies bisected together
        todo = np.flatnonzero(change.any(axis=1))
        nth = np.zeros(omega.size, dtype=int)
        while todo.size:
            first = np.array([np.flatnonzero(change[i])[nth[i]] for i in todo])
            a, b = c[first], c[first + 1]
            da = det[todo, first]
            w = omega[todo]
            for _ in range(60):
                mid = 0.5 * (a + b)
                dm = self._elastic_det(w, w / mid)
                same = np.signbit(dm) == np.signbit(da)
                a = np.where(same, mid, a)
                da = np.where(same, dm, da)
                b = np.where(same, b, mid)
            root = 0.5 * (a + b)
            # a root has |det| -> 0; a pole of det (layer resonance) grows as it shrinks
            end = np.minimum(np.abs(det[todo, first]), np.abs(det[todo, first + 1]))
            ok = np.abs(self._elastic_det(w, w / root)) < end
            out[todo[ok]] = root[ok]
            nth[todo] += 1
            left = todo[~ok]
            todo = left[nth[left] < change[left].sum(axis=1)]
        if np.any(np.isnan(out)):
            log.warning(
                "no fundamental Rayleigh mode below the half-space shear velocity at "
                "%d frequencies",
                int(np.isnan(out).sum()),
            )
        return out.reshape(shape)

    # -- integration --------------------------------------------------------------------
    def _interface_part(self, r, f):
        """(1/2π) ∫ (L - L1) J0(kr) dk for 1-D r (n_r,) and 1-D f (n_f,) > 0."""
        ref = self.refine
        r_max = float(r.max())
        omega = 2 * np.pi * f
        k_ref = omega / self._cs_min
        eta = self._eta(f)
        if np.any(eta < 2e-3):
            warn_user(
                f"loss factor {eta.min():.3g} < 0.002 at {f[np.argmin(eta)]:g} Hz: the "
                "wavenumber integration along the real axis needs damping; accuracy will be "
                "poor. Give every material loss_factor >= 0.002 (or retardation_time)"
            )
        eta = np.maximum(eta, 2e-3)
        h_j0 = 4 * np.pi / r_max / ref
        h_thick = 1.0 / max((layer.thickness for layer in self.layers), default=1.0) / ref
        k_c = _S_POLES * k_ref
        k_t = float(k_c.max())
        # interface term ~ exp(-2 k h_1); top-material expansion error ~ s^-6 (s = k c_s1/ω)
        s_scale = 2 * np.pi * float(f.max()) / self.materials[0].shear_wave_velocity
        k_end = max(k_t + 18.0 / self._h_top, 20.0 * s_scale, 2.0 * k_t) * ref
        out = np.zeros((f.size, r.size), dtype=complex)

        # region C: smooth tail on [k_t, k_end], split into sub-intervals no longer than an
        # octave and 2/h_1; on each the kernel is sampled at Chebyshev points and
        # interpolated (barycentric) onto fine Gauss panels that resolve J0
        edges = [k_t]
        while edges[-1] < k_end:
            edges.append(min(2.0 * edges[-1], edges[-1] + 2.0 * self._h_top_inv, k_end))
        j = np.arange(_N_CHEB)
        cheb_t = np.cos(np.pi * (j + 0.5) / _N_CHEB)
        bw = (-1.0) ** j * np.sin(np.pi * (j + 0.5) / _N_CHEB)
        k_coarse, moments = [], []
        h_fine = min(h_j0, h_thick)
        for lo, hi in itertools.pairwise(edges):
            n_fine = max(1, math.ceil((hi - lo) / h_fine))
            kf, wf = _panels(np.array([lo]), np.array([hi]), n_fine)
            kf, wf = kf[0], wf[0]
            tf = (2 * kf - lo - hi) / (hi - lo)
            diff = tf[:, None] - cheb_t[None, :]
            diff[diff == 0] = 1e-300
            basis = bw[None, :] / diff
            basis /= basis.sum(axis=1, keepdims=True)  # (n_fine, n_cheb)
            k_coarse.append(0.5 * (lo + hi) + 0.5 * (hi - lo) * cheb_t)
            moments.append(basis.T @ (wf[:, None] * special.j0(kf[:, None] * r[None, :])))
        kc = np.concatenate(k_coarse)
        moment = np.concatenate(moments, axis=0)
        rem_c = self._remainder(kc[None, :], f[:, None])
        out += rem_c @ moment

        # regions A and B per frequency, in groups with equal panel counts
        n_a = np.ceil(k_c / np.minimum(0.5 * eta * k_ref / ref, h_j0)).astype(int)
        n_b = np.ceil((k_t - k_c) / np.minimum(np.minimum(h_j0, h_thick), k_ref)).astype(int)
        n_a, n_b = np.maximum(n_a, 1), np.maximum(n_b, 1)
        order = np.argsort(n_a + n_b)
        budget = 3e6
        start = 0
        while start < f.size:
            stop = start + 1
            while stop < f.size:
                idx = order[start : stop + 1]
                cost = idx.size * 10 * (n_a[idx].max() + n_b[idx].max()) * (r.size + 40)
                if cost > budget:
                    break
                stop += 1
            idx = order[start:stop]
            na, nb = int(n_a[idx].max()), int(n_b[idx].max())
            ka, wa = _panels(np.zeros(idx.size), k_c[idx], na)
            kb, wb = _panels(k_c[idx], np.full(idx.size, k_t), nb)
            kk = np.concatenate([ka, kb], axis=1)
            ww = np.concatenate([wa, wb], axis=1)
            ff = f[idx][:, None]
            rem = self._remainder(kk, ff) * ww
            j0 = special.j0(kk[:, :, None] * r[None, None, :])
            out[idx] += np.einsum("fk,fkr->fr", rem, j0)
            start = stop
        return out / (2 * np.pi)

    def green_zz(self, distance, frequency) -> np.ndarray:
        """Vertical displacement per unit vertical point force [m/N].

        Parameters
        ----------
        distance : array_like
            Distance from the load [m], > 0.
        frequency : array_like
            Frequency [Hz], broadcast against ``distance``. At f = 0 the static limit of
            the elastic profile: the real part at ω r_max/c_s,min = 0.01 with 1 % damping
            (within ~1e-3 of the static value).

        Returns
        -------
        ndarray of complex
            e^{+iωt}, positive along the force.
        """
        r, f = self.check_green_inputs(distance, frequency)
        shape = r.shape
        r_flat, f_flat = r.ravel(), np.abs(f.ravel())
        out = np.empty(r_flat.size, dtype=complex)
        static = f_flat == 0
        if np.any(static):
            # static limit: elastic moduli with 1 % damping (keeps the poles off the
            # axis; changes the static value by O(1e-4)), real part at k_s r_max = 0.01
            rs = r_flat[static]
            f_s = 0.01 * self._cs_min / (2 * np.pi * float(rs.max()))
            self._static_phi = 1.0 + 0.01j
            try:
                ur, r_inv = np.unique(rs, return_inverse=True)
                part = self._interface_part(ur, np.array([f_s]))[0, r_inv]
                out[static] = (part + self._asymptote_green(rs, f_s)).real
            finally:
                self._static_phi = None
        dyn = ~static
        if np.any(dyn):
            ur, r_inv = np.unique(r_flat[dyn], return_inverse=True)
            uf, f_inv = np.unique(f_flat[dyn], return_inverse=True)
            part = self._interface_part(ur, uf)[f_inv, r_inv]
            out[dyn] = part + self._asymptote_green(r_flat[dyn], f_flat[dyn])
        out = np.where(f.ravel() < 0, np.conj(out), out)
        return out.reshape(shape)
