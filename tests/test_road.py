"""Road surfaces that vary across the road: what each wheel line rolls on (speed cushions)."""

import numpy as np
import pytest

from roadvib import profiles
from roadvib.road import Lateral, RoadSurface, speed_cushion_lateral, wheel_line_profiles
from roadvib.vehicles import Axle, FullCar, city_bus, passenger_car

HEIGHT = 0.075


def _cushioned_road(centre=0.0):
    # TRL PR32 cushion: 75 mm, 1.4 m top, side ramps 1:4 (0.3 m), on/off ramps 1:8 (0.6 m)
    cushion = profiles.plateau(HEIGHT, 2.0, 0.6, 10.0)
    lateral = speed_cushion_lateral(centre, 1.4, HEIGHT, 0.25)
    return RoadSurface(profiles.flat(30.0), [(cushion, lateral)])


def test_lateral_factor_is_one_on_top_linear_on_the_side_ramps_and_zero_beyond():
    side = Lateral(0.5, 1.4, 0.3)
    assert side.factor(0.5) == 1.0 and side.factor(1.2) == 1.0  # top edge
    assert side.factor(1.35) == pytest.approx(0.5, abs=1e-12)  # half-way down the ramp
    assert side.factor(-0.35) == pytest.approx(0.5, abs=1e-12)  # and on the other side
    assert side.factor(1.5) == 0.0 and side.factor(-2.0) == 0.0
    assert Lateral(0.0, 1.0).factor(0.5000001) == 0.0  # a vertical side


def test_bus_straddles_a_cushion_that_a_car_rides():
    road = _cushioned_road()
    bus, car = city_bus(), passenger_car()  # tracks 2.0 m and 1.5 m
    profile, right, roll_ignored = wheel_line_profiles(road, bus)
    # the bus wheels at +-1.0 m meet the cushion's foot exactly: flat road for both
    assert right is None and not roll_ignored
    np.testing.assert_array_equal(profile.z, road.base.z)
    # the car's wheels at +-0.75 m are 5 cm up the side ramps: 5/6 of the height
    profile, right, _ = wheel_line_profiles(road, car)
    assert right is None
    assert profile.z.max() == pytest.approx(HEIGHT * (1 - 0.05 / 0.3), rel=1e-12)


def test_one_wheel_on_the_cushion_gives_the_pitch_plane_model_the_mean_and_a_flag():
    road = _cushioned_road(centre=0.75)  # under the car's left wheels only
    profile, right, roll_ignored = wheel_line_profiles(road, passenger_car())
    assert right is None and roll_ignored
    left_z = road.profile_at(0.75).z
    np.testing.assert_allclose(profile.z, 0.5 * left_z, rtol=0, atol=1e-15)
    # a full car gets both sides
    full = FullCar(
        1100.0,
        1500.0,
        400.0,
        1.1,
        [Axle(0.0, 70, 4e4, 3e3, 4e5), Axle(2.6, 60, 3e4, 2.5e3, 4e5)],
        track_width=1.5,
    )
    left, right, roll_ignored = wheel_line_profiles(road, full)
    assert not roll_ignored
    assert left.z.max() == pytest.approx(HEIGHT) and right.z.max() == 0.0


def test_profiles_are_cached_and_enveloped_per_wheel_line():
    road = RoadSurface(
        profiles.flat(30.0),
        [(profiles.plateau(HEIGHT, 2.0, 0.6, 10.0), Lateral(0.0, 1.4, 0.3))],
        contact_length=0.2,
    )
    assert road.profile_at(0.1) is road.profile_at(-0.2)  # both on the top: one profile
    on_top = road.profile_at(0.0)
    # the envelope rounds the ramps' corners but keeps the plateau height
    assert on_top.z.max() == pytest.approx(HEIGHT, rel=1e-9)
    assert np.max(np.abs(np.diff(on_top.z, 2))) < np.max(
        np.abs(np.diff(RoadSurface(road.base, road.patches).profile_at(0.0).z, 2))
    )


def test_bad_surfaces_are_refused_with_the_reason():
    with pytest.raises(ValueError, match="outside the base"):
        RoadSurface(profiles.flat(5.0), [(profiles.plateau(0.05, 2.0, 0.6, 10.0), Lateral(0, 1))])
    with pytest.raises(ValueError, match="width must be > 0 m"):
        Lateral(0.0, 0.0)
    with pytest.raises(TypeError, match="patches\\[0\\]"):
        RoadSurface(profiles.flat(30.0), [(profiles.flat(3.0),)])
