"""The scan rule of :func:`apfnav.control.design.design`: a vehicle that stops and turns
on the spot with a dense planar scan gets lengths at its own scale (the turn-away
distance ``L + h``), the clearance law and the lookahead descent; the point robot with
its all-round sensor keeps the paper's fractions of the sensor range."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest

from apfnav.control.config import ControllerConfig
from apfnav.control.design import FREE_CONSTANTS, design
from apfnav.control.field import clearance_repulsion
from apfnav.control.profiles import SensorProfile, VehicleProfile
from apfnav.errors import ConfigError

POINT = VehicleProfile(speed=1.0, speed_range=(0.0, 1.0), turn_radius=0.0,
                       nomoto_time_constant=0.0, heading_lag=0.0, overshoot=0.0,
                       hull_radius=0.3, dimension=2, can_stop=True, can_turn_on_spot=True)
# BARN's robot as identify("unicycle") measures it (NAMED_VEHICLES["jackal"])
JACKAL = dataclasses.replace(POINT, speed=2.0, speed_range=(0.0, 2.0), heading_lag=0.2348,
                             nomoto_time_constant=0.17, hull_radius=0.22)
LIDAR = SensorProfile(range=30.0, kind="lidar", fov_deg=270.0, rays=720)
CAR = VehicleProfile(speed=2.0, speed_range=(0.0, 2.0), turn_radius=3.0,
                     nomoto_time_constant=0.2, heading_lag=0.3, overshoot=0.0,
                     hull_radius=0.4, dimension=2, can_stop=True, can_turn_on_spot=False)


def test_the_jackal_with_barns_lidar_gets_the_scan_rule():
    d = design(JACKAL, LIDAR)
    c = d.config
    d_w = JACKAL.lag_distance + JACKAL.hull_radius
    assert (c.repulsion_law, c.descent, c.memory_relevance) == (
        "clearance", "lookahead", "distance")
    assert c.body_radius == 0.22 and c.reaction_distance == pytest.approx(d_w)
    k = FREE_CONSTANTS
    infl = k["scan_influence_walls"] * d_w
    assert c.influence_distance == pytest.approx(infl)
    assert c.merge_distance == pytest.approx(k["scan_merge_hulls"] * 0.22)
    for name in ("path_halfwidth", "near_goal_distance", "pin_radius", "escape_distance"):
        assert getattr(c, name) == pytest.approx(infl), name
    assert c.forget_distance == pytest.approx(k["scan_forget_influences"] * infl)
    assert c.lookahead == pytest.approx(d_w)
    assert c.deadlock_window == pytest.approx(
        k["scan_window_turns"] * 2 * math.pi * infl / 2.0 + 0.2348)
    assert c.approach_gain == 0.0 and c.speed_clearance > 0.0
    assert all(r for r in d.reasons.values()) and "dense planar scan" in d.reasons["descent"]
    # lengths at the robot's scale: about a metre, not fractions of the 30 m range
    assert 0.5 < c.influence_distance < 2.0 and c.resolved().forget_distance < 5.0


def test_the_weight_balances_a_hull_wide_obstacle_at_the_balance_clearance():
    d = design(JACKAL, LIDAR)
    c = d.config
    h, merge = c.body_radius, c.merge_distance
    s_b = FREE_CONSTANTS["scan_balance_hulls"] * h
    n = round(2 * h / merge)
    # n coordinates side by side, all at hull clearance s_b straight ahead
    ys = np.linspace(-0.5, 0.5, n) * 1e-9
    off = np.column_stack([np.full(n, h + s_b), ys])
    push = clearance_repulsion(off, np.linalg.norm(off, axis=1),
                               np.full(n, c.w_o * c.reaction_distance ** 2), h,
                               c.influence_distance - h, c.min_distance)
    assert float(np.linalg.norm(push)) == pytest.approx(c.w_d * n * merge / (2 * h), rel=1e-6)


def test_the_scan_rule_does_not_depend_on_the_range():
    near = design(JACKAL, dataclasses.replace(LIDAR, range=10.0)).values
    far = design(JACKAL, dataclasses.replace(LIDAR, range=60.0)).values
    same = {k for k in near if k != "sensor_range"}
    assert {k: near[k] for k in same} == {k: far[k] for k in same}


def test_point_robot_omni_keeps_the_papers_fractions_of_the_range():
    d = design(POINT, SensorProfile(range=8.0, kind="omni"))
    c = d.config
    assert (c.repulsion_law, c.descent) == ("inverse", "gradient")
    assert d.values["reaction_distance"] == pytest.approx(0.8)
    assert d.values["influence_distance"] == pytest.approx(12.0)
    assert d.values["path_halfwidth"] == pytest.approx(4.0)
    assert "capacity" not in d.values and "memory_relevance" not in d.values


@pytest.mark.parametrize("sensor, why", [
    (SensorProfile(range=30.0, kind="lidar", rays=72), "rays too sparse at the range"),
    (SensorProfile(range=8.0, kind="omni"), "all-round sensor: no scan facts"),
])
def test_a_sparse_scan_keeps_the_general_spot_rule(sensor, why):
    c = design(JACKAL, sensor).config
    assert c.descent == "gradient" and c.repulsion_law == "inverse", why
    assert c.resolved().influence_distance == pytest.approx(1.5 * sensor.range), why


def test_the_threshold_is_the_hull_diameter_at_the_range():
    # S x step = 2h exactly: 720 rays over 270 deg, step 0.00655 rad, 2h = 0.44 m
    step = math.radians(270.0) / 719
    edge = 0.44 / step
    assert design(JACKAL, dataclasses.replace(LIDAR, range=edge * 0.999)
                  ).config.descent == "lookahead"
    assert design(JACKAL, dataclasses.replace(LIDAR, range=edge * 1.01)
                  ).config.descent == "gradient"


def test_a_turner_with_a_lidar_is_not_a_scan_vehicle():
    assert design(CAR, LIDAR).config.descent != "lookahead"
    assert design(CAR, LIDAR).config.repulsion_law == "inverse"


def test_scan_constants_are_named_and_replaceable():
    for name in ("scan_merge_hulls", "scan_balance_hulls", "scan_influence_walls",
                 "scan_forget_influences", "scan_window_turns"):
        assert name in FREE_CONSTANTS
    d = design(JACKAL, LIDAR, {"scan_merge_hulls": 1.0, "scan_influence_walls": 2.0})
    d_w = JACKAL.lag_distance + 0.22
    assert d.values["merge_distance"] == pytest.approx(0.22)
    assert d.values["influence_distance"] == pytest.approx(2.0 * d_w)
    with pytest.raises(ConfigError, match="scan_merge_hulls"):
        design(JACKAL, LIDAR, {"scan_merge_hulls": -1.0})


def test_the_scan_design_is_a_valid_config_and_reads_back():
    d = design(JACKAL, LIDAR)
    assert ControllerConfig().with_overrides(**d.values) == d.config
    back = ControllerConfig.from_table(tomllib.loads(d.toml())["controller"])
    assert (back.descent, back.repulsion_law, back.capacity) == (
        "lookahead", "clearance", d.config.capacity)
    assert back.lookahead == pytest.approx(d.config.lookahead, rel=1e-3)
    assert design(JACKAL, LIDAR).values == d.values  # deterministic


# ------------------------------------------------------------------ SensorProfile.rays
def test_lidar_rays_default_and_angular_step():
    s = SensorProfile(range=30.0, kind="lidar")
    assert s.rays == 720 and s == LIDAR
    assert s.angular_step == pytest.approx(math.radians(270.0) / 719)
    full = SensorProfile(range=10.0, kind="lidar", fov_deg=360.0, rays=360)
    assert full.angular_step == pytest.approx(math.radians(1.0))
    assert SensorProfile(range=10.0, kind="lidar", rays=1).angular_step == pytest.approx(
        math.radians(270.0))
    assert SensorProfile(range=8.0, kind="omni").angular_step is None


@pytest.mark.parametrize("kwargs", [
    {"range": 30.0, "kind": "lidar", "rays": 0},
    {"range": 30.0, "kind": "lidar", "rays": 2.5},
    {"range": 30.0, "kind": "lidar", "rays": True},
    {"range": 30.0, "kind": "lidar", "rays": 100_001},
    {"range": 8.0, "kind": "omni", "rays": 72},
    {"range": 30.0, "beams_deg": [(0.0, 0.0)], "rays": 3},
])
def test_bad_rays_raise_naming_the_field(kwargs):
    with pytest.raises(ConfigError, match=r"SensorProfile\.rays"):
        SensorProfile(**kwargs)


def test_sensor_profile_reads_the_lidars_ray_count():
    from apfnav.sim.identify import sensor_profile
    from apfnav.sim.sensors import LidarSensor
    s = sensor_profile(LidarSensor(fov=math.radians(180.0), rays=361, range=12.0))
    assert (s.kind, s.rays, s.range) == ("lidar", 361, 12.0)
    assert s.angular_step == pytest.approx(math.radians(0.5))
