"""One way to build what is built often: a site from its loads, the cost of an unwindowed
pass said before it is paid, and the window's taper handed to the expected passage.

- ``Propagator.site(loads, receivers)`` takes the loads' speed, sampling rate, duration,
  x range, wheel lines and front-axle start: the same geometry as the explicit form given
  those six values by hand (equal content keys), so the same Green's table and the same
  response, bit for bit; and the response of ``Propagator.response`` to 1e-12 of the peak
  (the same operations on the same numbers, tests/test_propagators.py).
- ``response`` on a pass far beyond the receivers' reach warns ``CostWarning`` with the
  ratio of the work and the window that avoids it; the ratio is checked against a hand
  computation (L T of the pass over L T of the stretch).
- ``window(..., return_taper=True)`` returns the ramp that ``expected_passage`` needs:
  the hand-built ramp (the window of a copy with static forces, divided by them) to
  1e-15, and the same expected passage to 1e-12.

Toy sizes (6-10 Hz bands, 40-50 Hz sampling, far-field ground): each test takes well
under a second.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from roadvib import CostWarning, profiles, vehicles
from roadvib.ground import FarField, HalfSpace, Material
from roadvib.loads import (
    APPROACH_LENGTH,
    MovingLoads,
    propagation_stretch,
    unwindowed_cost,
    window,
)
from roadvib.stochastic import RoughnessPSD, expected_passage

SOIL = Material.from_velocities(150.0, 300.0, 1800.0, loss_factor=0.05)
F_MAX = 6.0  # [Hz]
RECEIVERS = np.array([[4.0, 4.0], [6.0, -8.0]])  # (x, y) [m]


def toy_loads() -> MovingLoads:
    """Two axles 3 m apart on two wheel lines, 8 m/s for 3 s at 40 Hz, a dynamic part."""
    base = MovingLoads.constant(
        [40e3, 60e3], 8.0, 3.0, 40.0, axle_offsets=[0.0, 3.0], start_position=-6.0
    )
    ripple = 1.0 + 0.2 * np.sin(2 * np.pi * 2.0 * base.time)
    loads = base.with_force(base.force * ripple[None, :])
    return MovingLoads(
        loads.time,
        np.repeat(loads.position, 2, axis=0),
        0.5 * np.repeat(loads.force, 2, axis=0),
        0.5 * np.repeat(loads.static_force, 2),
        loads.speed,
        track_offset=[1.0, -1.0, 1.0, -1.0],
        axle=[0, 0, 1, 1],
    )


def quiet(call, *args, **kwargs):
    """``call(*args, **kwargs)`` with the toy band's accuracy warnings silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return call(*args, **kwargs)


@pytest.mark.parametrize("model", [FarField, HalfSpace])
def test_site_from_loads_equals_the_explicit_site_and_the_response(model):
    p = model(SOIL)
    loads = toy_loads()
    from_loads = quiet(p.site, loads, RECEIVERS, frequency_max=F_MAX)
    explicit = quiet(
        p.site,
        RECEIVERS,
        speed=loads.speed,
        sampling_rate=loads.sampling_rate,
        duration=loads.time[-1] - loads.time[0],
        x_range=(loads.position.min(), loads.position.max()),
        wheel_lines=loads.wheel_lines,
        front_start=loads.position[0, 0],
        frequency_max=F_MAX,
    )
    assert from_loads.geometry.key() == explicit.geometry.key()
    by_keyword = quiet(
        p.site,
        receivers=RECEIVERS,
        speed=loads.speed,
        sampling_rate=loads.sampling_rate,
        duration=loads.time[-1] - loads.time[0],
        x_range=(loads.position.min(), loads.position.max()),
        wheel_lines=loads.wheel_lines,
        front_start=loads.position[0, 0],
        frequency_max=F_MAX,
    )
    assert by_keyword.geometry.key() == explicit.geometry.key()
    a, b = quiet(from_loads.response, loads), quiet(explicit.response, loads)
    np.testing.assert_array_equal(a.velocity, b.velocity)
    np.testing.assert_array_equal(a.displacement, b.displacement)
    direct = quiet(p.response, loads, RECEIVERS, frequency_max=F_MAX)
    peak = np.abs(direct.velocity).max()
    assert peak > 0
    np.testing.assert_allclose(a.velocity, direct.velocity, rtol=0, atol=1e-12 * peak)


def test_site_from_loads_can_be_widened_for_longer_loads():
    p = FarField(SOIL)
    loads = toy_loads()
    duration = loads.time[-1] - loads.time[0]
    wide = quiet(
        p.site,
        loads,
        RECEIVERS,
        duration=2 * duration,
        x_range=(loads.position.min() - 10.0, loads.position.max() + 10.0),
        frequency_max=F_MAX,
    )
    assert wide.geometry.path_x[0] <= loads.position.min() - 10.0 + 1e-9
    assert wide.geometry.n_time_max >= 2 * (loads.n_time - 1)
    assert wide.fit_problems(loads) == []


def test_site_forms_refuse_what_they_cannot_use():
    p = FarField(SOIL)
    loads = toy_loads()
    with pytest.raises(TypeError, match="needs the receivers"):
        p.site(loads)
    with pytest.raises(TypeError, match=r"takes speed from the loads \(8 m/s"):
        p.site(loads, RECEIVERS, speed=8.0)
    with pytest.raises(TypeError, match="missing: sampling_rate, duration, x_range"):
        p.site(RECEIVERS, speed=8.0)
    with pytest.raises(TypeError, match="needs a MovingLoads first"):
        p.site(RECEIVERS, RECEIVERS)
    with pytest.raises(TypeError, match="missing: receivers, speed"):
        p.site()


def test_propagation_stretch_and_cost_by_hand():
    """One axle from x = -500 m to 500 m at 10 m/s (100 s), a receiver at (0, 5) m: the
    stretch is 0 ± 40 m (the approach; the receiver is 5 m off the line), 80 m loaded for
    8 s, so the whole pass costs 1000 m × 100 s / (80 m × 8 s) = 156.25 times it."""
    loads = MovingLoads.constant(50e3, 10.0, 100.0, 20.0, start_position=-500.0)
    rec = [[0.0, 5.0]]
    assert propagation_stretch(loads, rec) == (-APPROACH_LENGTH, APPROACH_LENGTH)
    ratio, stretch = unwindowed_cost(loads, rec)
    assert stretch == (-40.0, 40.0)
    assert ratio == pytest.approx(1000.0 * 100.0 / (80.0 * 8.0), rel=1e-12)
    # a receiver 60 m off the line reaches 60 m along it; a dynamic load at x = 100..110 m
    # (a hump) is kept whole with the approach beyond it
    bump = (loads.position[0] >= 100.0) & (loads.position[0] <= 110.0)
    humped = loads.with_force(loads.force * (1.0 + 0.3 * bump)[None, :])
    assert propagation_stretch(humped, [[0.0, 60.0]]) == (-60.0, 170.0)
    assert propagation_stretch(humped, rec, approach_length=5.0) == (-5.0, 115.0)


def bus_pass():
    """The city bus at 30 km/h over a 45 m road with a 8 cm hump: ~30 s from x = -110 m
    to +155 m (the settling either side), 40 Hz."""
    road = profiles.flat(45.0) + profiles.trapezoidal_hump(0.08, 4.0, 1.0, 20.0)
    return vehicles.city_bus().axle_loads(road, 30 / 3.6, sampling_rate=40.0)


def test_response_on_an_unwindowed_pass_warns_the_cost_and_the_window():
    p = FarField(SOIL)
    loads = bus_pass()
    rec = [[22.0, 8.0]]
    ratio, (x_start, x_end) = unwindowed_cost(loads, rec)
    assert ratio > 3
    with pytest.warns(CostWarning, match=r"costs about .* times") as said:
        direct = p.response(loads, rec, frequency_max=F_MAX)
    (message,) = [str(w.message) for w in said if w.category is CostWarning]
    assert f"loads.window({x_start:.4g}, {x_end:.4g}, ramp_length=20)" in message
    assert f"about {ratio:.2g} times" in message
    # warned, not changed: the whole pass is propagated as given
    assert direct.time.size == loads.n_time
    with pytest.warns(CostWarning, match="this site costs"):
        p.site(loads, rec, frequency_max=F_MAX)
    # the window it proposes is not warned about, and gives the same PPV to 0.1 %
    windowed = loads.window(x_start, x_end, ramp_length=20.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        short = p.response(windowed, rec, frequency_max=F_MAX)
    assert not [w for w in caught if w.category is CostWarning]
    ppv = np.abs(direct.velocity).max(), np.abs(short.velocity).max()
    assert ppv[1] == pytest.approx(ppv[0], rel=1e-3)


def test_a_short_pass_is_not_warned_about():
    loads = toy_loads()
    ratio, stretch = unwindowed_cost(loads, RECEIVERS)
    # the stretch, clipped to the loads, covers them all (1 to round-off of the lengths)
    assert ratio == pytest.approx(1.0, rel=1e-12)
    assert stretch == (loads.position.min(), loads.position.max())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        FarField(SOIL).response(loads, RECEIVERS, frequency_max=F_MAX)
    assert not [w for w in caught if w.category is CostWarning]


def hand_built_taper(full, *stretch):
    """The ramp as it was rebuilt by hand (runner.propagated_taper): the window of a copy
    whose forces are the static loads, divided by them."""
    static = np.broadcast_to(full.static_force[:, None], full.force.shape).copy()
    tapered = window(full.with_force(static), *stretch)
    return tapered.force[0] / tapered.static_force[0]


def test_window_returns_its_taper():
    full = bus_pass()
    stretch = (0.0, 60.0, 12.0)
    plain = window(full, *stretch)
    windowed, taper = window(full, *stretch, return_taper=True)
    np.testing.assert_array_equal(windowed.force, plain.force)
    np.testing.assert_array_equal(windowed.time, plain.time)
    assert taper.shape == (windowed.n_time,) and not taper.flags.writeable
    # the ramp's ends are 0 and its top 1, to round-off of the cosine (scale 1)
    assert abs(taper[0]) <= 1e-15 and abs(taper[-1]) <= 1e-15
    assert taper.max() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(taper, hand_built_taper(full, *stretch), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(windowed.force, window(full, *stretch).force)
    method, method_taper = full.window(*stretch, return_taper=True)
    np.testing.assert_array_equal(method.force, windowed.force)
    np.testing.assert_array_equal(method_taper, taper)


def test_expected_passage_with_the_returned_taper_equals_the_hand_built_path():
    """The statistics of the bus on class C over a far-field site (10 Hz band): with the
    taper ``window`` returns, equal to 1e-12 to those with the hand-built ramp."""
    vehicle = vehicles.city_bus()
    full = vehicle.axle_loads(profiles.flat(40.0, 0.02), 8.33, sampling_rate=40.0)
    stretch = (5.0, 35.0, 6.0)
    loads, taper = window(full, *stretch, return_taper=True)
    site = quiet(FarField(SOIL).site, loads, [[20.0, 4.0]], frequency_max=10.0)
    mean = site.response(loads)
    psd = RoughnessPSD.iso8608("C", 40.0, 0.02, contact_length=0.2)
    new = expected_passage(
        site, loads, taper=taper, vehicle=vehicle, psd=psd, mean_motion=mean, band_high=10.0
    )
    old = expected_passage(
        site,
        loads,
        taper=hand_built_taper(full, *stretch),
        vehicle=vehicle,
        psd=psd,
        mean_motion=mean,
        band_high=10.0,
    )
    assert np.abs(new.velocity_esd).max() > 0
    for a, b in ((new.velocity_esd, old.velocity_esd), (new.velocity_std, old.velocity_std)):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())
    assert new.ppv[0]["mean"] == pytest.approx(old.ppv[0]["mean"], rel=1e-12)
