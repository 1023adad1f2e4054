"""Course compensation: in a current the AUV's autopilot steers the course over ground
(the commanded world direction plus the crab angle), and changes nothing in still water."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.scenarios.generators import generate
from apfnav.sim.autopilot import MAX_CRAB, course_direction
from apfnav.sim.build import make_vehicle
from apfnav.sim.vehicles import AUV, REMUS100, REMUS100_MSS

DT = 0.1  # s, control period of these tests


def _course_deg(state) -> float:
    """Course over ground, deg (world frame, from +x towards +y)."""
    v = state.velocity
    return math.degrees(math.atan2(float(v[1]), float(v[0])))


def _hold(auv: AUV, direction, seconds: float):
    s = auv.reset([0.0, 0.0, -40.0], yaw=0.0)
    for _ in range(round(seconds / DT)):
        s = auv.step(direction, DT)
    return s


# ---------------------------------------------------------------- the crab angle itself


@pytest.mark.parametrize("course_deg", [0.0, 37.0, 90.0, -135.0, 180.0])
@pytest.mark.parametrize("current", [(0.0, 0.3), (0.25, -0.2), (-0.3, 0.0)])
def test_course_direction_cancels_the_current_across_the_course(course_deg, current):
    u = 1.5
    c = math.radians(course_deg)
    d = (math.cos(c) * math.cos(0.2), math.sin(c) * math.cos(0.2), math.sin(0.2))
    h = course_direction(d, current[0], current[1], u)
    assert h[2] == d[2]  # the vertical part is kept
    assert math.hypot(h[0], h[1]) == pytest.approx(math.hypot(d[0], d[1]), rel=1e-12)
    heading = np.array(h[:2]) / math.hypot(h[0], h[1])
    ground = u * heading + np.array(current)  # velocity over ground, horizontal
    course = np.array([math.cos(c), math.sin(c)])
    across = course[0] * ground[1] - course[1] * ground[0]
    assert across == pytest.approx(0.0, abs=1e-12)
    assert float(course @ ground) > 0.0  # forwards along the course


def test_course_direction_leaves_still_water_vertical_and_stopped_alone():
    d = (0.6, 0.8, 0.0)
    assert course_direction(d, 0.0, 0.0, 1.5) == d
    assert course_direction((0.0, 0.0, 1.0), 0.3, 0.3, 1.5) == (0.0, 0.0, 1.0)
    assert course_direction(d, 0.3, 0.0, 0.0) == d


def test_the_crab_angle_is_clipped():
    h = course_direction((1.0, 0.0, 0.0), 0.0, -5.0, 1.0)  # a current 5x the speed
    assert math.atan2(h[1], h[0]) == pytest.approx(MAX_CRAB, rel=1e-12)


# ---------------------------------------------------------------- the vehicle


@pytest.mark.parametrize("params", [REMUS100_MSS, REMUS100], ids=["mss", "prestero"])
def test_course_over_ground_follows_the_command_in_a_cross_current(params):
    """0.3 m/s across a 1.5 m/s vehicle: the heading autopilot alone is set 11 deg off
    its course; with compensation the course over ground is the commanded one."""
    current = (0.0, 0.3, 0.0)
    plain = _hold(AUV(params=params, current=current), [1.0, 0.0, 0.0], 60.0)
    steered = _hold(AUV(params=params, current=current, course_compensation=True),
                    [1.0, 0.0, 0.0], 60.0)
    assert _course_deg(plain) > 8.0
    assert abs(_course_deg(steered)) < 0.5
    assert abs(float(steered.position[2]) + 40.0) < 0.5  # depth is held as before
    # a diagonal command, a diagonal current
    d = [math.cos(0.7), math.sin(0.7), 0.0]
    s = _hold(AUV(params=params, current=(0.2, -0.25, 0.0), course_compensation=True), d, 60.0)
    assert _course_deg(s) == pytest.approx(math.degrees(0.7), abs=0.5)


def _pursue(auv: AUV, goal, radius: float, seconds: float) -> bool:
    """Head straight for ``goal`` (pure pursuit) until within ``radius`` m."""
    s = auv.reset([0.0, 0.0, -40.0], yaw=0.0)
    g = np.asarray(goal, dtype=float)
    for _ in range(round(seconds / DT)):
        d = g - s.position
        dist = float(np.linalg.norm(d))
        if dist <= radius:
            return True
        s = auv.step(d / dist, DT)
    return False


def test_a_goal_it_used_to_circle_is_reached():
    """1.2 m/s, 0.24 m/s (20 %) across the track, a 0.5 m goal 150 m ahead: pointing the
    bow at the goal, the vehicle crabs past it and circles (its turning circle is 44 m
    across) for the rest of the 300 s; steering the course over ground it arrives."""
    current = (0.0, 0.24, 0.0)
    goal = (150.0, 0.0, -40.0)
    assert not _pursue(AUV(speed=1.2, current=current), goal, 0.5, 300.0)
    assert _pursue(AUV(speed=1.2, current=current, course_compensation=True), goal, 0.5, 300.0)


@pytest.mark.parametrize("current", [(0.0, 0.0, 0.0), (0.0, 0.0, 0.05)])
def test_nothing_changes_without_a_horizontal_current(current):
    runs = []
    for compensate in (False, True):
        auv = AUV(current=current, course_compensation=compensate)
        s = auv.reset([0.0, 0.0, -40.0], yaw=0.3)
        states = []
        for k in range(300):
            s = auv.step([math.cos(0.01 * k), math.sin(0.01 * k), 0.1], DT)
            states.append(s)
        runs.append(states)
    for a, b in zip(*runs, strict=True):
        for key in ("position", "velocity", "attitude", "actuators"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


def test_course_compensation_must_be_a_bool():
    from apfnav.errors import ConfigError

    with pytest.raises(ConfigError, match="course_compensation"):
        AUV(current=(0.0, 0.3, 0.0), course_compensation=1)


# ---------------------------------------------------------------- scenarios


def test_a_scenario_with_a_current_steers_the_course_unless_told_not_to():
    """``[vehicle] current`` compensates by default; ``course_compensation = false``
    gives today's heading autopilot."""
    on = generate("pillar_field", 0, density=0.0, cross_current=0.2)
    off = generate("pillar_field", 0, density=0.0, cross_current=0.2,
                   course_compensation=False)
    assert on.vehicle.current == (0.0, 0.3, 0.0) and on.vehicle.course_compensation is None
    assert off.vehicle.course_compensation is False
    drift = {}
    for name, s in (("on", on), ("off", off)):
        v = make_vehicle(s)
        assert v.course_compensation is (name == "on")
        state = v.state
        for _ in range(600):  # 60 s along the track
            state = v.step([1.0, 0.0, 0.0], DT)
        drift[name] = float(state.position[1])
    # compensated: the drift of the first seconds, before the crab angle is set up
    assert abs(drift["on"]) < 2.0 < 10.0 < drift["off"]
    still = make_vehicle(generate("pillar_field", 0, density=0.0))
    assert not still.course_compensation  # no current: the flag is not even passed
