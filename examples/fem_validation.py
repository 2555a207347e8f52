"""Validation figures of the axisymmetric FEM propagator (docs/fem.md).

1. ``fem_vs_lamb.png``: |G_zz| and phase vs distance, FEM against the exact Lamb integral.
2. ``fem_convergence.png``: error at frequency_max vs elements per wavelength, with the fitted rate.
3. ``fem_zone_vs_fixed.png``: impulse response at 6 m with the damping zone, with a fixed
   boundary, and a reference without reflections.
4. ``fem_time_histories.png``: vertical velocity at 5, 10, 20 m from the force pulse, FEM
   against the exact ``LayeredHalfSpace`` (3 m soft clay over dense sand, Kelvin--Voigt
   damping), as in ``tests/validation/test_fem_axisymmetric_exact.py``.

    python examples/fem_validation.py [--output docs/figures] [--quick]
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from roadvib.fem import AxisymmetricFEM, rayleigh_coefficients
from roadvib.ground import HalfSpace, Layer, LayeredHalfSpace
from roadvib.ground.material import Material

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "validation"))
import _lamb_reference as ref

SOIL = Material(56e6, 0.40, 1920.0, loss_factor=0.05, name="alluvium")


def exact(model, r, f):
    alpha, beta = rayleigh_coefficients(SOIL.loss_factor, *model.damping_band)
    w = 2 * math.pi * f
    return ref.lamb_green_zz(
        r,
        f,
        SOIL.shear_modulus * (1 + 1j * w * beta),
        SOIL.lame_lambda * (1 + 1j * w * beta),
        SOIL.density * (1 - 1j * alpha / w),
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", default="docs/figures")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    warnings.simplefilter("ignore", UserWarning)
    frequency_max, radius = (20.0, 8.0) if args.quick else (30.0, 15.0)

    # 1. FEM vs Lamb
    model = AxisymmetricFEM([], SOIL, frequency_max, radius=radius)
    r = np.linspace(1.0, radius, 60)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    for f in (10.0, 20.0, frequency_max):
        g = model.green_zz(r, f)
        e = exact(model, r, f)
        (line,) = ax1.semilogy(r, np.abs(e), label=f"Lamb {f:g} Hz")
        ax1.semilogy(r, np.abs(g), "o", ms=3, color=line.get_color(), label=f"FEM {f:g} Hz")
        ax2.plot(r, np.unwrap(np.angle(e)), color=line.get_color())
        ax2.plot(r, np.unwrap(np.angle(g)), "o", ms=3, color=line.get_color())
    ax1.set_ylabel("|G_zz| [m/N]")
    ax1.legend(fontsize=7, ncol=3)
    ax2.set_ylabel("phase of G_zz [rad]")
    ax2.set_xlabel("distance r [m]")
    ax1.set_title("Axisymmetric FEM (12 elements/λ_R) vs exact Lamb, alluvium, η = 0.05")
    fig.tight_layout()
    fig.savefig(out / "fem_vs_lamb.png", dpi=110)
    plt.close(fig)

    # 2. convergence
    ns = np.array([4.0, 6.0, 8.0, 12.0]) if args.quick else np.array([4.0, 6, 8, 12, 16, 24])
    rr = np.array([3.0, 6.0, radius])
    errors = []
    for n in ns:
        m = AxisymmetricFEM([], SOIL, frequency_max, radius=radius, elements_per_wavelength=n)
        errors.append(np.abs(m.green_zz(rr, frequency_max) / exact(m, rr, frequency_max) - 1).max())
    errors = np.array(errors)
    rate = np.polyfit(np.log(1 / ns[:4]), np.log(errors[:4]), 1)[0]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.loglog(
        ns,
        errors,
        "o-",
        label=f"error at frequency_max = {frequency_max:g} Hz (fitted rate {rate:.1f})",
    )
    ax.loglog(ns, errors[0] * (ns / ns[0]) ** -2, "k--", lw=0.8, label="slope -2")
    ax.set_xlabel("elements per Rayleigh wavelength at frequency_max [-]")
    ax.set_ylabel("max |G_fem / G_exact - 1| over 3 m - radius [-]")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fem_convergence.png", dpi=110)
    plt.close(fig)

    # 3. damping zone vs fixed boundary
    soil = Material(56e6, 0.40, 1920.0)
    common = {"radius": 10.0, "depth": 5.0, "elements_per_wavelength": 8, "duration": 0.6}
    zone = AxisymmetricFEM([], soil, 20.0, frequency_min=5.0, **common)
    big_r = 2 * (zone.radius + zone.zone_thickness)  # twice the whole meshed model
    big_z = 2 * (zone.depth + zone.zone_thickness)
    runs = {
        "damping zone (2 λ_max, default)": zone,
        "fixed boundary": AxisymmetricFEM([], soil, 20.0, damping_zone=False, **common),
        f"reference ({big_r:.0f} m x {big_z:.0f} m fixed box)": AxisymmetricFEM(
            [],
            soil,
            20.0,
            damping_zone=False,
            radius=big_r,
            depth=big_z,
            elements_per_wavelength=8,
            duration=0.6,
        ),
    }
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, m in runs.items():
        ir = m.impulse_response([6.0])
        ax.plot(ir.time, 1e9 * ir.displacement[:, 0], label=label)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("u_z at 6 m per unit peak force [nm/N]")
    ax.set_title("Gaussian force pulse: boundary reflections at a receiver 6 m away")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fem_zone_vs_fixed.png", dpi=110)
    plt.close(fig)

    # 4. time histories vs the exact layered model (half-space only in --quick)
    below = Material(250e6, 0.30, 2000.0, retardation_time=3.5e-4)
    if args.quick:
        layers, deep, exact_model = [], below, HalfSpace(below)
        receivers, fmax4, radius4 = np.array([5.0, 10.0]), 15.0, 12.0
    else:
        layers = [Layer(3.0, Material(50e6, 0.35, 1800.0, retardation_time=5e-4))]
        deep, exact_model = below, LayeredHalfSpace(layers, below)
        receivers, fmax4, radius4 = np.array([5.0, 10.0, 20.0]), 20.0, 25.0
    model = AxisymmetricFEM(layers, deep, fmax4, radius=radius4)
    ir = model.impulse_response(receivers)
    t = ir.time
    dt = t[1] - t[0]
    v_fem = np.gradient(ir.displacement, dt, axis=0)
    n = 2 ** math.ceil(math.log2(8.0 / dt))
    f = np.fft.rfftfreq(n, dt)
    keep = f <= 2 * fmax4
    g = np.zeros((f.size, receivers.size), dtype=complex)
    g[keep] = exact_model.green_zz(receivers[None, :], f[keep][:, None])
    v_ref = np.fft.irfft(
        2j * np.pi * f[:, None] * g * model.pulse_spectrum(f)[:, None], n=n, axis=0
    )
    v_ref = v_ref[: t.size] / dt
    fig, axes = plt.subplots(receivers.size, 1, figsize=(7, 2.2 * receivers.size), sharex=True)
    for k, (ax, rk) in enumerate(zip(axes, receivers, strict=True)):
        end = 10 * model.pulse_width + rk / model.slowest_wave_velocity + 0.5
        w = t <= end
        misfit = np.sum((v_fem[w, k] - v_ref[w, k]) ** 2) / np.sum(v_ref[w, k] ** 2)
        ax.plot(t, 1e9 * v_ref[:, k], "k-", lw=2, alpha=0.4, label="exact")
        ax.plot(t, 1e9 * v_fem[:, k], "C0-", lw=1, label="FEM")
        ax.axvline(end, color="0.5", ls=":", lw=1)
        ax.set_ylabel(f"v_z at {rk:g} m\n[nm/(s·N)]")
        ax.set_title(f"energy misfit {misfit:.2%} in the window (dotted line)", fontsize=8)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    fig.suptitle("Force pulse response: FEM vs exact layered model", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "fem_time_histories.png", dpi=110)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
