"""The ``wall_3d`` generator: a long wall across the track at an angle, a low wall to pass
over, a rock just before the goal; seeded, validated, with a certified route."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.errors import ConfigError
from apfnav.scenarios.generators import (
    _CELL_3D,
    GENERATORS,
    SURFACE_CLEARANCE,
    WALL_FAMILIES,
    _box3,
    generate,
    has_route,
)

GEN = GENERATORS["wall_3d"]


def _wall(s):
    (ob,) = [o for o in s.obstacles if o.type != "heightfield"]
    return ob


def _wall_line(ob) -> tuple[np.ndarray, float, float]:
    """(centre, length, yaw from across-track in rad) of a prism wall."""
    v = np.array(ob.vertices)
    centre = v.mean(axis=0)
    long_edge = v[2] - v[1]
    yaw = math.atan2(-long_edge[0], long_edge[1])  # the wall's axis from +y
    if yaw > math.pi / 2:
        yaw -= math.pi
    elif yaw < -math.pi / 2:
        yaw += math.pi
    return centre, float(np.linalg.norm(long_edge)), yaw


def test_registered_as_a_3d_generator():
    assert GEN.dimension == 3
    assert GEN.params["family"].choices == ("random", *WALL_FAMILIES)
    assert WALL_FAMILIES == ("across", "low", "goal")


def test_same_seed_same_world_and_random_covers_every_family():
    assert generate("wall_3d", 5).scenario_hash() == generate("wall_3d", 5).scenario_hash()
    assert generate("wall_3d", 5).scenario_hash() != generate("wall_3d", 6).scenario_hash()
    kinds = {_wall(generate("wall_3d", seed)).type for seed in range(8)}
    assert kinds == {"prism", "cylinder"}


@pytest.mark.parametrize("seed", range(4))
def test_long_wall_across_the_track_at_an_angle(seed):
    s = generate("wall_3d", seed, family="across")
    ob = _wall(s)
    assert ob.type == "prism" and ob.z_max >= 0.0  # out of the water: round it
    centre, length, yaw = _wall_line(ob)
    assert 60.0 - 1e-3 <= length <= 120.0 + 1e-3
    assert abs(math.degrees(yaw)) <= 40.0 + 1e-6
    assert 0.35 * 150 - 1e-3 <= centre[0] <= 0.65 * 150 + 1e-3 and abs(centre[1]) <= 20.0
    # it crosses the track and keeps one turning radius (21 m) from start and goal
    world = s.build_world()
    z = -40.0
    track = np.stack([np.linspace(0.0, 150.0, 601), np.zeros(601), np.full(601, z)], axis=1)
    d_track = world.signed_distance(track)
    assert float(d_track.min()) < 0.0
    for p in ([0.0, 0.0, z], [150.0, 0.0, z]):
        assert float(ob.build().signed_distance(np.array([p]))[0]) >= 21.0 - 1e-3


@pytest.mark.parametrize("seed", range(3))
def test_low_wall_is_passed_over_not_around(seed):
    s = generate("wall_3d", seed, family="low")
    ob = _wall(s)
    top = ob.z_max + 40.0
    assert 3.0 - 1e-3 <= top <= 8.0 + 1e-3  # above the cruise depth, below the surface
    world = s.build_world()
    start, goal = s.start_position, s.goal_position
    lo, hi = _box3({"distance": 150.0, "seabed_depth": 60.0}, 60.0)
    # at the cruise depth there is no way round it in the whole route box ...
    lo_s = np.array([lo[0], lo[1], start[2] - 0.5 * _CELL_3D])
    hi_s = np.array([hi[0], hi[1], start[2] + 0.5 * _CELL_3D])
    assert not has_route(world, start, goal, 0.5, lo=lo_s, hi=hi_s, cell=_CELL_3D)
    # ... the water column above it is the way
    assert has_route(world, start, goal, 0.5, lo=lo, hi=hi, cell=_CELL_3D)
    assert ob.z_max <= -SURFACE_CLEARANCE - 2.0


@pytest.mark.parametrize("seed", range(4))
def test_rock_just_before_the_goal(seed):
    s = generate("wall_3d", seed, family="goal")
    ob = _wall(s)
    assert ob.type == "cylinder" and ob.z_max >= 0.0
    gap = 150.0 - ob.center[0]
    assert 12.0 - 1e-3 <= gap <= 25.0 + 1e-3 and abs(ob.center[1]) <= 3.0 + 1e-3
    assert 3.0 - 1e-3 <= ob.radius <= 6.0 + 1e-3
    clear = float(s.build_world().signed_distance(s.goal_position[None, :])[0])
    assert clear >= 0.5 + 2.0  # the goal is behind it, clear of it


@pytest.mark.parametrize(
    ("params", "key"),
    [
        ({"family": "canyon"}, "family"),
        ({"low_top_max": 38.0}, "low_top_max"),
        ({"rock_gap_min": 8.0}, "rock_gap_min"),
        ({"length_min": 130.0}, "length_max"),
        ({"max_yaw_deg": 75.0}, "max_yaw_deg"),
        ({"thickness": 0.1}, "thickness"),
        ({"free_radius": -1.0}, "free_radius"),
    ],
)
def test_parameters_are_checked(params, key):
    with pytest.raises(ConfigError, match=f"wall_3d.{key}:"):
        generate("wall_3d", 0, **params)


def test_wall_worlds_take_the_vehicle_and_sensor_variants():
    s = generate("wall_3d", 1, family="across", sensor="fls", speed=1.8, variant="v1")
    assert s.name == "wall_3d-v1-1" and s.sensor.model == "fls" and s.vehicle.speed == 1.8
    assert _wall(s) == _wall(generate("wall_3d", 1, family="across"))
