"""The 2D generators' vehicle and sensor variants (``vehicle = "unicycle"``, ``sensor =
"lidar"``, ``sensor_range``, ``fov_deg``, ``rays``, ``variant``): BARN's robot and LiDAR
in generated clutter, the defaults unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav.errors import ConfigError
from apfnav.experiments.benchmarks import barn
from apfnav.scenarios.generators import (
    LIDAR_RAYS,
    UNICYCLE_DT,
    UNICYCLE_RADIUS,
    UNICYCLE_RATE,
    UNICYCLE_SPEED,
    generate,
)
from apfnav.scenarios.loader import load_scenario

TWO_D = ("random_circles", "random_polygons", "u_trap_2d", "corridor_2d", "symmetric_2d")
JACKAL = dict(vehicle="unicycle", sensor="lidar", sensor_range=30.0, distance=10.0,
              width=2.5, density=1.0, radius_min=0.075, radius_max=0.3, noise_std=0.01)


def test_the_unicycle_variant_is_barns_robot():
    assert (UNICYCLE_SPEED, UNICYCLE_RADIUS) == (barn.TOP_SPEED, barn.ROBOT_RADIUS)
    b = barn.barn_scenario(0)
    assert (b.dt, b.controller_rate) == (UNICYCLE_DT, UNICYCLE_RATE)
    assert b.sensor.rays == LIDAR_RAYS


@pytest.mark.parametrize("name", TWO_D)
def test_defaults_keep_deadlock_2d_vehicle_and_sensor(name):
    base = load_scenario("deadlock-2d")
    s = generate(name, 3)
    assert s.vehicle == base.vehicle and s.sensor == base.sensor
    assert (s.dt, s.controller_rate) == (base.dt, base.controller_rate)
    explicit = generate(name, 3, vehicle="point", sensor="omni", sensor_range=8.0, rays=0,
                        fov_deg=270.0, variant="")
    assert explicit.scenario_hash() == s.scenario_hash()


def test_unicycle_and_lidar_tables():
    s = generate("random_circles", 910_000_000, **JACKAL, variant="jackal")
    assert s.name == "random_circles-jackal-910000000"
    assert (s.vehicle.model, s.vehicle.speed, s.vehicle.radius) == ("unicycle", 2.0, 0.22)
    assert (s.sensor.model, s.sensor.range, s.sensor.rays, s.sensor.fov_deg,
            s.sensor.noise_std) == ("lidar", 30.0, 720, 270.0, 0.01)
    assert (s.dt, s.controller_rate) == (0.05, 20.0)
    # the start and the goal are clear of the unicycle's hull plus the margin
    sd = s.build_world().signed_distance(np.stack([s.start_position, s.goal_position]))
    assert np.all(sd >= 0.22 + 0.5)
    again = generate("random_circles", 910_000_000, **JACKAL, variant="jackal")
    assert again.scenario_hash() == s.scenario_hash()


def test_lidar_rays_fov_and_omni_range():
    s = generate("random_polygons", 1, sensor="lidar", sensor_range=12.0, fov_deg=180.0,
                 rays=361)
    assert (s.sensor.model, s.sensor.range, s.sensor.fov_deg, s.sensor.rays) == (
        "lidar", 12.0, 180.0, 361)
    assert s.vehicle.model == "point"  # the sensor alone changes
    o = generate("random_circles", 1, sensor_range=12.0, rays=180)
    assert (o.sensor.model, o.sensor.range, o.sensor.rays) == ("omni", 12.0, 180)


def test_the_designed_default_follows_the_variant():
    from apfnav.sim.designed import scenario_design
    d = scenario_design(generate("random_circles", 910_000_001, **JACKAL))
    assert d.config.descent == "lookahead" and d.config.repulsion_law == "clearance"
    p = scenario_design(generate("random_circles", 1))
    assert p.config.descent == "gradient" and p.config.repulsion_law == "inverse"


@pytest.mark.parametrize("params, field", [
    ({"vehicle": "car"}, "vehicle"),
    ({"sensor": "sonar"}, "sensor"),
    ({"sensor_range": 0.5}, "sensor_range"),
    ({"sensor_range": 101.0}, "sensor_range"),
    ({"rays": -1}, "rays"),
    ({"rays": 2.5}, "rays"),
    ({"fov_deg": 0.5, "sensor": "lidar"}, "fov_deg"),
    ({"fov_deg": 180.0}, "fov_deg"),  # only a lidar has a field of view
    ({"variant": "bad label"}, "variant"),
])
def test_bad_variant_parameters_raise_naming_them(params, field):
    with pytest.raises(ConfigError, match=rf"random_circles\.{field}"):
        generate("random_circles", 0, **params)
