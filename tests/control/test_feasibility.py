"""The geometric figures of :mod:`apfnav.control.feasibility` on hand-checked cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.control.design import design
from apfnav.control.feasibility import (
    climb_distance,
    feasibility,
    level_spacing,
    sidestep_distance,
    turn_bearing,
    view_capacity,
    wall_distance,
)
from apfnav.control.memory import ObstacleMemory
from apfnav.control.profiles import SensorProfile, VehicleProfile
from apfnav.errors import ConfigError


def remus(**kw) -> VehicleProfile:
    """The REMUS 100 class AUV by hand: R 20.8 m, 1.5 m/s, lag 1.7 s, hull 0.5 m."""
    base = dict(speed=1.5, speed_range=(1.2, 2.5), turn_radius=20.8,
                nomoto_time_constant=1.4, heading_lag=1.7, overshoot=0.0, hull_radius=0.5,
                dimension=3, can_stop=False, can_turn_on_spot=False,
                max_pitch=math.radians(20.0))
    base.update(kw)
    return VehicleProfile(**base)


def point(**kw) -> VehicleProfile:
    base = dict(speed=1.0, speed_range=(0.0, 1.0), turn_radius=0.0,
                nomoto_time_constant=0.0, heading_lag=0.0, overshoot=0.0, hull_radius=0.3,
                dimension=2, can_stop=True, can_turn_on_spot=True)
    base.update(kw)
    return VehicleProfile(**base)


LAG = 1.5 * 1.7  # m, the REMUS lag run


def test_sidestep_on_the_remus_radius():
    # s = 4 m on R = 20.8 m: sqrt(4 * (41.6 - 4)) = sqrt(150.4) = 12.26 m, plus the lag run
    assert sidestep_distance(remus(), 4.0) == pytest.approx(12.264 + LAG, abs=1e-3)
    assert sidestep_distance(remus(), 0.0) == pytest.approx(LAG)
    # at s = R the advance is R (the 90 deg point); beyond it stays R
    assert sidestep_distance(remus(), 20.8) == pytest.approx(20.8 + LAG)
    assert sidestep_distance(remus(), 50.0) == pytest.approx(20.8 + LAG)
    assert sidestep_distance(point(), 4.0) == 0.0
    assert sidestep_distance(point(heading_lag=0.5), 4.0) == pytest.approx(0.5)


def test_wall_and_avoidance_distance():
    f = feasibility(remus(), SensorProfile.paper_beams(30.0))
    assert f.wall_distance == pytest.approx(LAG + 20.8 + 0.5)  # 23.85 m
    assert f.avoidance_distance == f.wall_distance
    assert f.lag_distance == pytest.approx(LAG)
    # a vehicle that stops or turns on the spot needs its lag run and hull only
    assert wall_distance(point(heading_lag=0.2)) == pytest.approx(0.2 + 0.3)


def test_climb_figure():
    # 10 m + 0.5 m hull at 20 deg: 10.5 / tan(20 deg) = 28.85 m, plus the lag run
    expect = 10.5 / math.tan(math.radians(20.0)) + LAG
    assert climb_distance(remus(), 10.0) == pytest.approx(expect)
    # the climb rate limits when it is the steeper constraint: asin(0.3 / 1.5) = 11.5 deg
    slow = remus(max_climb_rate=0.3)
    assert climb_distance(slow, 10.0) == pytest.approx(10.5 / math.tan(math.asin(0.2)) + LAG)
    assert climb_distance(point(), 10.0) is None


def test_turn_bearing():
    assert turn_bearing(remus()) == pytest.approx(math.atan2(20.8, 20.8 + LAG))
    assert turn_bearing(point()) == pytest.approx(0.5 * math.pi)


def test_no_warning_when_the_sensor_sees_far_and_wide():
    f = feasibility(remus(), SensorProfile.forward_looking(30.0))
    assert f.warnings == () and f.feasible
    assert f.level_azimuth_deg == pytest.approx(60.0)
    assert feasibility(point(), SensorProfile(range=8.0, kind="omni")).warnings == ()
    assert feasibility(point(), SensorProfile(range=8.0, kind="lidar")).warnings == ()


def test_short_range_warns():
    f = feasibility(remus(), SensorProfile.forward_looking(20.0))
    assert any("sees 20 m ahead" in w and "24 m to turn away from a wall" in w
               for w in f.warnings)


def test_narrow_sensor_warns():
    f = feasibility(remus(), SensorProfile.paper_beams(30.0))
    assert f.level_azimuth == 0.0 and f.max_azimuth_deg == pytest.approx(30.0)
    assert any("0 deg either side" in w for w in f.warnings)
    assert not any("ahead; this vehicle needs" in w for w in f.warnings)
    narrow = feasibility(point(), SensorProfile(range=8.0, kind="lidar", fov_deg=90.0))
    assert any("45 deg either side" in w for w in narrow.warnings)


def test_no_forward_beam_warns():
    down = SensorProfile(range=30.0, beams_deg=[(30.0, -30.0), (-30.0, -30.0)])
    f = feasibility(remus(), down)
    assert not f.looks_ahead and f.forward_range == 0.0
    assert any("nothing looks ahead at cruise depth" in w for w in f.warnings)


def test_climb_warns_only_when_asked():
    sensor = SensorProfile.forward_looking(30.0)
    assert feasibility(remus(), sensor).warnings == ()
    asked = feasibility(remus(), sensor, climb=10.0)
    assert any("to climb over an obstacle 10 m high" in w for w in asked.warnings)
    assert feasibility(remus(), sensor, climb=2.0).warnings == ()


def test_sidestep_warns_when_it_exceeds_the_range():
    # a vehicle that can stop needs little for the wall, but its sidestep uses R
    car = point(turn_radius=10.0, can_turn_on_spot=False)
    f = feasibility(car, SensorProfile(range=8.0, kind="omni"), sidestep=5.0)
    assert f.sidestep_distance == pytest.approx(math.sqrt(5.0 * 15.0))  # 8.66 m
    assert any("sees 8 m ahead" in w and "to step 5 m aside" in w for w in f.warnings)
    assert feasibility(car, SensorProfile(range=8.0, kind="omni"), sidestep=3.0).warnings == ()


def test_bad_inputs():
    with pytest.raises(ConfigError, match="sidestep|offset"):
        feasibility(remus(), SensorProfile.paper_beams(), sidestep=-1.0)
    with pytest.raises(ConfigError, match="vehicle"):
        feasibility("remus", SensorProfile.paper_beams())  # type: ignore[arg-type]


# -- the memory a beam sonar's view needs (view_capacity) ------------------------------


def test_view_capacity_of_the_fan_by_hand():
    """77 beams, 5 deg apart at depth: at 30 m the returns lie 2.62 m apart, (2.62 /
    1.5)^2 = 3.05 merged coordinates per beam, plus one scan: 312."""
    fan = SensorProfile.forward_looking(30.0)
    assert math.isclose(level_spacing(fan), math.radians(5.0))
    per_beam = (30.0 * math.radians(5.0) / 1.5) ** 2
    assert view_capacity(fan, 1.5) == math.ceil(77 * (per_beam + 1.0)) == 312
    # the view's area grows with the range squared
    assert view_capacity(SensorProfile.forward_looking(60.0), 1.5) == math.ceil(
        77 * (4.0 * per_beam + 1.0))
    # returns closer than the merge distance: one coordinate per beam, plus the scan
    assert view_capacity(fan, 10.0) == 2 * 77


def test_view_capacity_needs_a_beam_fan():
    assert view_capacity(SensorProfile.paper_beams(30.0), 1.5) is None  # one level beam
    with pytest.raises(ConfigError, match="merge_distance"):
        view_capacity(SensorProfile.forward_looking(30.0), -1.0)


def _fan_returns(sensor: SensorProfile, x0: float, wall_x: float) -> np.ndarray:
    """Returns of ``sensor``'s beams (vehicle level, heading +x, at (x0, 0, 0)) on the plane
    x = wall_x, within its range, m."""
    az = np.radians([a for a, _ in sensor.beams_deg])
    el = np.radians([e for _, e in sensor.beams_deg])
    u = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    t = (wall_x - x0) / u[:, 0]
    ok = (u[:, 0] > 1e-9) & (t <= sensor.range)
    return np.array([x0, 0.0, 0.0]) + t[ok, None] * u[ok]


def test_designed_fan_capacity_stores_the_next_scan_after_an_escape_pins_a_wall():
    """A REMUS with the fan closes on a wall across its track, an escape pins all that is
    stored, and the next scan (of a part of the wall not seen before, after a turn) must
    still be stored: with the designed capacity it is; with the default 64 the pinned
    wall fills the memory and the vehicle is blind to the rest (what the wall worlds
    showed: the nearest stored point 25 m off while the hull touched the wall)."""
    fan = SensorProfile.forward_looking(30.0)
    d = design(remus(), fan)
    v = d.values
    assert v["descent"] == "reachable"
    assert v["capacity"] == view_capacity(fan, v["merge_distance"]) > 64
    goal = np.array([150.0, 0.0, 0.0])
    stored = {}
    for cap in (v["capacity"], 64):
        mem = ObstacleMemory(capacity=cap, merge_distance=v["merge_distance"],
                             forget_distance=v["forget_distance"], dimension=3,
                             use_jit=False)
        for i, x0 in enumerate(np.arange(0.0, 20.0, 0.15)):  # 0.1 s scans at 1.5 m/s
            mem.add(_fan_returns(fan, x0, 30.0), 0.1 * i, np.array([x0, 0.0, 0.0]), goal)
        mem.pin_near(np.array([20.0, 0.0, 0.0]), v["pin_radius"])  # the escape
        before = len(mem)
        side = _fan_returns(fan, 20.0, 30.0) + np.array([0.0, 100.0, 0.0])  # unseen wall
        mem.add(side, 99.0, np.array([20.0, 100.0, 0.0]), goal)
        stored[cap] = len(mem) - before
    fresh = ObstacleMemory(capacity=v["capacity"], merge_distance=v["merge_distance"],
                           forget_distance=v["forget_distance"], dimension=3, use_jit=False)
    fresh.add(side, 99.0, np.array([20.0, 100.0, 0.0]), goal)
    assert stored[v["capacity"]] == len(fresh) > 0  # all of the scan, merged as alone
    assert stored[64] == 0


def test_no_view_capacity_without_the_reachable_descent():
    d = design(remus(), SensorProfile.paper_beams(30.0))
    assert d.values["descent"] == "gradient"
    assert d.values.get("capacity") != view_capacity(SensorProfile.forward_looking(30.0),
                                                     d.values["merge_distance"])
