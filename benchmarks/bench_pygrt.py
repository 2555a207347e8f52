"""LayeredHalfSpace.green_zz against PyGRT (an independent layered-medium code, C/OpenMP).

PyGRT is *not* a roadvib dependency: install it into a separate environment,
``python -m venv /tmp/pygrtvenv && /tmp/pygrtvenv/bin/pip install pygrt-kit`` (tested with
0.18.0), and run ``PYTHONPATH=src /tmp/pygrtvenv/bin/python benchmarks/bench_pygrt.py``
(``--jobs 2`` runs two grt processes at once, ``--every 8`` every 8th frequency only).

Conventions mapped: PyGRT takes km, km/s, g/cm³ and returns the upward displacement per
downward force in 1e-15 cm/dyne (1e-12 m/N), so G = -1e-12 VFZ; both use e^{+iωt}. PyGRT's
attenuation is Futterman's, c(ω) = c (1 + ln(ω/ω_ref)/(πQ) + i/(2Q)), ω_ref = 2π × the top
frequency of the run; roadvib's hysteretic moduli are G(1 + iη), i.e. c√(1 + iη). Each
frequency is therefore its own run (ω_ref = ω: no dispersion term) with c_PyGRT = c Re√(1+iη)
and Q = Re√(1+iη) / (2 Im√(1+iη)) for P and S: the same complex moduli exactly.

PyGRT settings (one run per frequency f): nt = 4, dt = 1/(4f), the band keeps index 1 only;
imaginary frequency ζ = 1e-9 (ω_I/ω = 5e-10) without its compensation, so the 4 samples are
the inverse FFT of the spectrum and G = rfft(samples)[1] dt exactly; discrete wavenumber
sum with the direct convergence method (source = receiver depth), k_max = hypot(30 /m,
20 ω/c_s,min) fixed (no kernel-amplitude search); dk = 2π/L_tot with
L_tot = max(5 km, 32 c_p,hs/(ηω)) (periodic images attenuated by e^-16) and Richardson
extrapolation of the L_tot and L_tot/2 runs, which removes the O(dk²) error of the k = 0 end
of the sum (a constant offset, ~1e-4 of the static value at 100 Hz otherwise).

Below ~10 Hz PyGRT's own kernel loses precision for k >> ω/c (with the stiff thin top
layer; presumably P-SV cancellation: see the printed kernel check), so differences there
are PyGRT's. Run of 2026 (2 cores, --jobs 1): PyGRT 833 s, roadvib 0.92 s; max relative
difference 5.2e-5 (30-100 Hz), 2.5e-4 (10-30 Hz), 3.1e-3 (5-10 Hz), median 6.6e-8 overall.
"""

import argparse
import contextlib
import glob
import io
import os
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

try:
    import pygrt
    from pygrt.utils import read_statsfile
except ImportError:
    sys.exit("pygrt is not importable: pip install pygrt-kit in a separate venv (see docstring)")

from roadvib.ground import HalfSpace, Layer, LayeredHalfSpace

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_propagation import PAVEMENT, SOIL

R = np.geomspace(1.0, 100.0, 64)
F = np.linspace(1.0, 100.0, 256)


def write_model(path, layers, halfspace):
    """PyGRT model file whose complex moduli equal roadvib's G(1 + iη)."""
    with open(path, "w") as fh:
        for h, m in [(la.thickness, la.material) for la in layers] + [(0.0, halfspace)]:
            s = np.sqrt(1 + 1j * m.loss_factor)
            q = s.real / (2 * s.imag)
            cp, cs = m.compression_wave_velocity * s.real, m.shear_wave_velocity * s.real
            fh.write(f"{h / 1e3:.17g} {cp / 1e3:.17g} {cs / 1e3:.17g} ")
            fh.write(f"{m.density / 1e3:.17g} {q:.17g} {q:.17g}\n")


def pygrt_run(model, f, l_tot, dists=R, stats=False, cs_min=150.0):
    """One PyGRT run at frequency f [Hz], dk = 2π/l_tot [m]: G [m/N] at dists [m]."""
    with tempfile.TemporaryDirectory() as tmp:
        m = pygrt.PyModel1D(grn=tmp + "/g", modelpath=model)
        k0 = 30.0 * 0.1e3 / np.pi  # k0 π / (0.1 km) = 30 /m
        m.greenfn(depsrc=0.0, deprcv=0.0, dists=dists / 1e3, nt=4, dt=0.25 / f, zeta=1e-9,
                  freqband=(0.5 * f, 1.5 * f), skipImagComps=True, use_kmax_ref=True,
                  k0=k0, ampk=20.0, vmin_ref=cs_min / 1e3, Length=l_tot / dists.max(),
                  gf_source=["VF"], nthreads=1, print_log=False,
                  statsidxs=[1] if stats else None)  # fmt: skip
        if stats:  # PyGRT's wavenumber kernel (k [1/km], w)
            with contextlib.redirect_stdout(io.StringIO()):  # it prints the file name
                d = read_statsfile(glob.glob(tmp + "/g_grtstats/*/K_*")[0])
            return d["k"] / 1e3, d["VF_w"]
        dirs = sorted(glob.glob(tmp + "/g/*_0_0_*"), key=lambda d: float(d.rsplit("_", 1)[1]))
        x = np.array([np.fromfile(d + "/VFZ.sac", dtype="<f4", offset=632) for d in dirs])
    return -1e-12 * np.fft.rfft(x, axis=1)[:, 1] * (0.25 / f)


def pygrt_green(model, freqs, eta, cp_hs, jobs):
    """(len(R), len(freqs)) Green's functions, Richardson-extrapolated in dk."""

    def one(f):
        l_tot = max(5e3, 32 * cp_hs / (eta * 2 * np.pi * f))
        return (4 * pygrt_run(model, f, l_tot) - pygrt_run(model, f, l_tot / 2)) / 3

    with ThreadPoolExecutor(jobs) as pool:
        return np.array(list(pool.map(one, freqs))).T


def compare(label, g, ref, static, freqs):
    """Relative difference |g - ref| / |ref| where |ref| > 1e-4 of the static value."""
    static = np.abs(static).reshape(-1, 1)
    err = np.abs(g - ref) / np.abs(ref)
    seen = np.abs(ref) > 1e-4 * static
    e = np.where(seen, err, 0.0)
    i, j = np.unravel_index(np.argmax(e), e.shape)
    print(f"{label}: max {e.max():.2e} at r = {R[i]:.2f} m, f = {freqs[j]:.2f} Hz "
          f"(|G|/static {abs(ref[i, j]) / static[i, 0]:.1e}), median {np.median(err[seen]):.2e} "
          f"({seen.sum()} of {seen.size} points)")  # fmt: skip
    return err, seen


def kernel_check(model, lay):
    """PyGRT's kernel against roadvib's (k × flexibility; ratio normalised at small k)."""
    print("kernel |w_PyGRT / L_roadvib - 1| at k c_s,min/ω = 0.5, 3, 10, 30, 100:")
    for f in (1.0, 10.0, 100.0):
        k, w = pygrt_run(model, f, 2e4, dists=np.array([50.0]), stats=True)
        ratio = w / lay.kernel(k, f)
        ratio = ratio * k / np.median((ratio * k)[:10])
        s = k * 150.0 / (2 * np.pi * f)
        idx = [np.argmin(np.abs(s - t)) for t in (0.5, 3, 10, 30, 100)]
        print(f"  {f:5.0f} Hz: " + "  ".join(f"{abs(ratio[i] - 1):.1e}" for i in idx))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=1, help="grt processes at once")
    parser.add_argument("--every", type=int, default=1, help="every n-th frequency only")
    args = parser.parse_args()
    freqs = F[:: args.every]
    with tempfile.TemporaryDirectory() as tmp:
        run(freqs, tmp, args.jobs)


def run(freqs, tmp, jobs):
    r, f = R[:, None], freqs[None, :]
    model, hs_model = tmp + "/pavement.txt", tmp + "/halfspace.txt"
    write_model(model, PAVEMENT, SOIL)
    write_model(hs_model, [], SOIL)
    eta, cp_hs = SOIL.loss_factor, SOIL.compression_wave_velocity
    lay = LayeredHalfSpace(PAVEMENT, SOIL)

    # half-space limit (cheap: every 32nd frequency)
    f_hs = F[::32]
    g_hs = pygrt_green(hs_model, f_hs, eta, cp_hs, jobs)
    same = LayeredHalfSpace([Layer(la.thickness, SOIL) for la in PAVEMENT], SOIL)
    static_hs = HalfSpace(SOIL).green_zz(R, 0.0)
    print(f"half-space limit, {R.size} x {f_hs.size} (every 32nd frequency):")
    compare("  LayeredHalfSpace(soil layers) vs PyGRT", same.green_zz(r, f_hs), g_hs,
            static_hs, f_hs)  # fmt: skip
    compare("  HalfSpace (closed form) vs PyGRT", HalfSpace(SOIL).green_zz(r, f_hs), g_hs,
            static_hs, f_hs)  # fmt: skip

    t0 = time.perf_counter()
    g_ref = pygrt_green(model, freqs, eta, cp_hs, jobs)
    t_pygrt = time.perf_counter() - t0
    t_rv = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        g_rv = lay.green_zz(r, f)
        t_rv = min(t_rv, time.perf_counter() - t0)
    print(f"\n{len(PAVEMENT)} layers over a half-space, {R.size} x {freqs.size}:")
    print(f"  PyGRT {t_pygrt:.1f} s ({freqs.size} x 2 runs, {jobs} at once), "
          f"roadvib {t_rv:.3f} s (best of 3): ratio {t_pygrt / t_rv:.0f}")  # fmt: skip
    err, seen = compare("  LayeredHalfSpace vs PyGRT", g_rv, g_ref, lay.green_zz(R, 0.0), freqs)
    for lo, hi in ((1, 5), (5, 10), (10, 30), (30, 101)):
        band = seen & (freqs >= lo) & (freqs < hi)
        if band.any():
            print(f"    {lo:3d}-{min(hi, 100):3d} Hz: max {err[band].max():.2e}, "
                  f"median {np.median(err[band]):.2e}")  # fmt: skip
    kernel_check(model, lay)


if __name__ == "__main__":
    main()
