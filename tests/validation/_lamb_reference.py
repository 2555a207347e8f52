"""Independent closed forms for a vertical point load on a homogeneous half-space.

Kept apart from the package (never imported by it), after STEM's
``benchmark_tests/analytical_solutions``. Sources: ``shared/reference/facts.md``.

- :func:`lamb_green_zz` -- exact Lamb integral, convention e^{+iωt}, positive along the load,
  for complex (damped) moduli and density:
  u_z = -(P / 2πG) ∫0^∞ k_s² ν_p k J0(kr) / F(k) dk, F = (2k² - k_s²)² - 4k² ν_p ν_s,
  ν_j = sqrt(k² - k_j²), Re ≥ 0. The k -> ∞ limit of the integrand, k_s²/(2(k_p² - k_s²))
  (= -(1-ν) for real ν), is subtracted and its integral, that limit / r, added back.
- :func:`far_field_green_zz` -- the Rayleigh-pole term, paper Eq. 1, elastic.

The static limit (Boussinesq) and the Rayleigh cubic live in ``references.py``.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import quad_vec
from scipy.special import hankel2, j0

try:  # imported as tests.validation._lamb_reference (pytest --import-mode=importlib)
    from .references import rayleigh_ratio
except ImportError:  # top-level import: benchmarks/, examples/ put tests/validation on sys.path
    from references import rayleigh_ratio


def _sqrt_re_pos(z):
    s = np.sqrt(z + 0j)
    return np.where(s.real < 0, -s, s)


def lamb_green_zz(distance, frequency, shear_modulus, lame_lambda, density):
    """Exact vertical Green's function of a half-space [m/N].

    Parameters
    ----------
    distance : array_like
        Surface distances [m], > 0.
    frequency : float
        Frequency [Hz], > 0.
    shear_modulus, lame_lambda, density : complex
        Moduli [Pa] and density [kg/m³] at that frequency (complex for damping).
    """
    r = np.atleast_1d(np.asarray(distance, dtype=float))
    w = 2 * np.pi * frequency
    G = complex(shear_modulus)
    ks2 = density * w**2 / G
    kp2 = density * w**2 / (lame_lambda + 2 * G)
    k_ref = np.sqrt(ks2).real
    limit = ks2 / (2 * (kp2 - ks2))

    def integrand(q):
        k = q * k_ref
        nu_p = _sqrt_re_pos(k**2 - kp2)
        nu_s = _sqrt_re_pos(k**2 - ks2)
        F = (2 * k**2 - ks2) ** 2 - 4 * k**2 * nu_p * nu_s
        val = ks2 * nu_p * k / F - limit
        return val * j0(k * r) * k_ref

    kp = np.sqrt(kp2).real / k_ref
    # the Rayleigh pole lies a little beyond k_s; breakpoints on both branch points and it
    points = [kp, 1.0, 1.05, 1.1]
    q_max = 60.0 + 400.0 / (k_ref * r.min())
    total, _ = quad_vec(integrand, 0.0, q_max, points=points, epsabs=1e-9, epsrel=1e-8, limit=4000)
    return -(1.0 / (2 * np.pi * G)) * (total + limit / r)


def far_field_green_zz(distance, frequency, shear_modulus, poisson_ratio, density, k_factor):
    """Paper Eq. 1 (elastic): H_z = (ωK / 2ρc_R³) H0^(2)(ωr/c_R) with phase -i [m/N].

    ``k_factor`` is |K| from the facts.md table, c_R/c_s from the Rayleigh equation.
    """
    nu = poisson_ratio
    kappa2 = (1 - 2 * nu) / (2 * (1 - nu))
    cs = np.sqrt(shear_modulus / density)
    cr = rayleigh_ratio(kappa2) * cs
    w = 2 * np.pi * frequency
    r = np.asarray(distance, dtype=float)
    return -1j * w * k_factor / (2 * density * cr**3) * hankel2(0, w * r / cr)
