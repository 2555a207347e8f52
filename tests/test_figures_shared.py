"""One drawing code (issue 28, section 1): a report's panel and the ``.plot`` of the same
object draw the same lines.

The report draws from ``results.json`` and ``data.npz``; ``.plot`` from the objects the run
made (a Profile, its MovingLoads, the GroundMotion, the 1/3-octave bands, a
PassageStatistics). Both go through :mod:`roadvib.interop.drawing`, so each drawn line's x
and y arrays are equal exactly (``.plot(max_points=DRAWN_POINTS)`` asks for the report's
decimation), and so are the labels with their units and the limits. A control: the same
comparison against another receiver's panel fails. One small run (a three-axle truck over a
hump on a half-space, 200 Hz): ~6 s.
"""

from __future__ import annotations

import numpy as np
import pytest

from roadvib import results
from roadvib.interop import drawing
from roadvib.reception import metrics
from roadvib.report import figures as report_figures
from roadvib.stochastic import PassageStatistics

from .test_results import run_doc, tiny
from .test_scenario import base

DRAWN = drawing.DRAWN_POINTS


@pytest.fixture(scope="module")
def run():
    """One case: a three-axle truck (three load rows) over a hump on a 5 mm grid (a profile
    of 4001 points: decimated for drawing), two receivers."""
    data = tiny(
        road={**base()["road"], "dx": 0.005},
        vehicles=[{"model": "three_axle_truck", "speed": 8.0, "track_width": 0.0}],
        receivers=[{"name": "near", "x": 9.5, "y": 4.0}, {"name": "far", "x": 9.5, "y": 9.0}],
    )
    _, cases, doc = run_doc(data)
    return cases[0], doc, results.arrays_of([cases])


def _figures(doc, arrays) -> dict:
    """The report's figures by stem, as ``make_figures`` lays them out before rendering."""
    plt = report_figures.pyplot()
    return {
        stem: report_figures._DRAW[stem](plt, doc, arrays)[0]
        for stem, _ in report_figures.figures_for(doc)
    }


def _same_lines(report_ax, plot_ax) -> None:
    """The report's panel holds the ``.plot`` panel's line(s), x and y equal exactly, with
    the same y label, scales and limits."""
    (line,) = plot_ax.get_lines()
    drawn = report_ax.get_lines()
    assert len(drawn) == 1
    np.testing.assert_array_equal(drawn[0].get_xdata(), line.get_xdata())
    np.testing.assert_array_equal(drawn[0].get_ydata(), line.get_ydata())
    assert report_ax.get_ylabel() == plot_ax.get_ylabel()
    assert (report_ax.get_xscale(), report_ax.get_yscale()) == (
        plot_ax.get_xscale(),
        plot_ax.get_yscale(),
    )
    np.testing.assert_allclose(report_ax.get_xlim(), plot_ax.get_xlim(), rtol=1e-12)


def _compare(report_fig, plot_axes) -> None:
    plot_axes = list(np.atleast_1d(plot_axes))
    assert len(report_fig.axes) == len(plot_axes)
    for report_ax, plot_ax in zip(report_fig.axes, plot_axes, strict=True):
        _same_lines(report_ax, plot_ax)
    # the bottom panel names the x axis with its unit, the others leave it to it
    assert report_fig.axes[-1].get_xlabel() == plot_axes[-1].get_xlabel() != ""
    assert all(ax.get_xlabel() == "" for ax in report_fig.axes[:-1])


def test_report_figures_and_plot_draw_the_same_lines(run):
    import matplotlib.pyplot as plt

    case, doc, arrays = run
    figures = _figures(doc, arrays)
    try:
        profile = case.profile.plot(max_points=DRAWN)
        assert case.profile.x.size > DRAWN  # decimated, the same way in both
        assert len(profile.get_lines()[0].get_xdata()) <= DRAWN
        _compare(figures["road_profiles"], profile)

        loads = case.loads.plot(max_points=DRAWN)
        assert [ax.get_ylabel() for ax in loads] == [
            "axle 1: dynamic [kN]",
            "axle 2: dynamic [kN]",
            "axle 3: dynamic [kN]",
        ]  # every row, named as the loads name it (the report had front and rear only)
        _compare(figures["axle_loads"], loads)

        motion = case.motion
        _compare(figures["velocity"], motion.plot(max_points=DRAWN))
        _compare(figures["displacement"], motion.plot(quantity="displacement", max_points=DRAWN))
        _compare(figures["spectra"], motion.plot(kind="spectrum"))
        _compare(figures["third_octave"], metrics.third_octave_bands(motion).plot())
        assert figures["velocity"].axes[0].get_ylabel() == "near: v_z [mm/s]"
        assert figures["spectra"].axes[-1].get_xlim() == (0.0, 100.0)

        # control: the comparison tells receivers apart (the near one is not the far one)
        far = motion.plot(max_points=DRAWN)[1]
        with pytest.raises(AssertionError):
            _same_lines(figures["velocity"].axes[0], far)
    finally:
        plt.close("all")


#: The report's panels for the run above: (x label, y label, lines, shaded bands) per axes.
#: The labels and their units are the report's before the drawing was shared, but for the
#: axle loads: one panel per row, "axle 1: dynamic [kN]" (it was two panels, "front axle,
#: dynamic [kN]" and "rear axle, ...", whatever the number of axles).
SHADED = "frequency f [Hz]  (shaded: 5–30 Hz, where floors resonate)"
LISTING = {
    "road_profiles": [("position along the road x [m]", "elevation z [mm]", 1, 0)],
    "axle_loads": [
        ("", "axle 1: dynamic [kN]", 1, 0),
        ("", "axle 2: dynamic [kN]", 1, 0),
        ("axle position x [m]", "axle 3: dynamic [kN]", 1, 0),
    ],
    "displacement": [("", "near: u_z [µm]", 1, 0), ("time t [s]", "far: u_z [µm]", 1, 0)],
    "velocity": [("", "near: v_z [mm/s]", 1, 0), ("time t [s]", "far: v_z [mm/s]", 1, 0)],
    "spectra": [("", "near: |V(f)| [m]", 1, 1), (SHADED, "far: |V(f)| [m]", 1, 1)],
    "third_octave": [
        ("", "near: L_v [dB re 1e-9 m/s]", 1, 0),
        ("1/3-octave band mid frequency [Hz]", "far: L_v [dB re 1e-9 m/s]", 1, 0),
    ],
    "ppv_distance": [("distance from the wheel path [m]", "PPV [mm/s]", 2, 0)],  # + the limit
}


def test_report_figures_keep_their_labels_units_and_lines(run):
    import matplotlib.pyplot as plt

    _, doc, arrays = run
    try:
        listing = {
            stem: [
                (ax.get_xlabel(), ax.get_ylabel(), len(ax.lines), len(ax.patches))
                for ax in fig.axes
            ]
            for stem, fig in _figures(doc, arrays).items()
        }
        assert listing == LISTING
    finally:
        plt.close("all")


def _passage(names, rng) -> PassageStatistics:
    from roadvib.motion import GroundMotion

    n, nf, t = len(names), 9, np.arange(101) / 100.0
    mean = GroundMotion(t, np.zeros((n, 2)), *(rng.normal(size=(n, t.size)),) * 3, names=names)
    levels = np.linspace(0.0, 4e-3, 40)
    ppv = [
        {
            "mean": 1e-3 * (k + 1),
            "p05": 0.0,
            "p50": 0.0,
            "p95": 0.0,
            "levels": levels,
            "cdf": 1 - np.exp(-levels / (1e-3 * (k + 1))),
        }
        for k in range(n)
    ]
    rand = rng.random
    return PassageStatistics(
        mean=mean, velocity_std=rand((n, t.size)), frequency=np.linspace(0.5, 60, nf),
        velocity_esd=rand((n, nf)), esd_p05=0.5 * rand((n, nf)), esd_p95=1 + rand((n, nf)),
        bands=[{}] * n, ppv=ppv, peak_displacement=rand(n), wm_event_maximum=rand(n),
        vdv_wb=rand(n), fta_peak_rms=rand(n), evdv_wb=rand(n), wb_energy=rand(n),
        event_duration=rand(n), wm_event_maximum_draws=rand((n, 3)),
        fta_peak_rms_draws=rand((n, 3)),
    )  # fmt: skip


def test_rough_road_figures_and_passage_plot_draw_the_same_lines():
    import matplotlib.pyplot as plt

    names = ("4 m", "8 m")
    p = _passage(names, np.random.default_rng(4))
    receivers = [{"name": n, "ppv_m_s": p.ppv[k]["mean"]} for k, n in enumerate(names)]
    case = {"road": "rough", "vehicle": "city bus", "speed_m_s": 8.0, "receivers": receivers}
    doc = {"scenarios": [{"index": 0, "title": "t", "source": "t.toml", "cases": [case]}]}
    arrays = {
        "s0_c0_esd_frequency": p.frequency,
        "s0_c0_esd": p.velocity_esd,
        "s0_c0_esd_p05": p.esd_p05,
        "s0_c0_esd_p95": p.esd_p95,
        "s0_c0_ppv_levels": np.array([q["levels"] for q in p.ppv]),
        "s0_c0_ppv_cdf": np.array([q["cdf"] for q in p.ppv]),
    }
    plt_ = report_figures.pyplot()
    try:
        fig, axes, _ = report_figures._DRAW["expected_spectra"](plt_, doc, arrays)
        _compare(fig, p.plot())
        for report_ax, plot_ax in zip(axes, p.plot(), strict=True):  # the 5-95 % band
            ours, theirs = report_ax.collections[0], plot_ax.collections[0]
            for a, b in zip(ours.get_paths(), theirs.get_paths(), strict=True):
                np.testing.assert_array_equal(a.vertices, b.vertices)
        fig, axes, _ = report_figures._DRAW["ppv_distribution"](plt_, doc, arrays)
        plotted = p.plot(kind="ppv")
        for report_ax, plot_ax in zip(axes, plotted, strict=True):
            # the curve and the dotted expected PPV; the report sets its own x range
            for a, b in zip(report_ax.get_lines(), plot_ax.get_lines(), strict=True):
                np.testing.assert_array_equal(a.get_xydata(), b.get_xydata())
            assert report_ax.get_ylabel() == plot_ax.get_ylabel()
        assert axes[1].get_lines()[1].get_xdata()[0] == pytest.approx(2.0)  # 2e-3 m/s in mm/s
    finally:
        plt.close("all")


def test_the_floor_band_is_shaded_once_however_many_lines():
    plt = report_figures.pyplot()
    fig, ax = plt.subplots()
    t = np.arange(400) / 200.0
    for k in range(3):
        drawing.fourier_spectrum_line(ax, t, np.sin(2 * np.pi * (5 + k) * t))
    assert len(ax.patches) == 1 and len(ax.get_lines()) == 3
    assert ax.get_xlim() == (0.0, 100.0)  # up to 100 Hz, here the Nyquist frequency
    plt.close(fig)
