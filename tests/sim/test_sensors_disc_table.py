"""The LiDAR's disc table (sensors._disc_table): built once per world, without hashing it."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav.sim import sensors
from apfnav.sim.sensors import LidarSensor
from apfnav.sim.state import VehicleState
from apfnav.sim.world import Circle, Point, Polygon, World


def _world() -> World:
    return World(
        (
            Circle((1.0, 2.0), 0.5),
            Point((3.0, -1.0), 0.1),
            Polygon([[6, 6], [7, 6], [7, 7.5]]),
            Circle((-2.0, 0.5), 0.25),
        ),
        2,
    )


def test_a_world_is_never_hashed_and_keeps_its_table(monkeypatch):
    """The table of a World lives on the world: no hash of its obstacles, not even on the
    first call (a fresh world per run), and the second call returns the same object."""
    w = _world()

    def no_hash(self):
        raise AssertionError("the world was hashed")

    monkeypatch.setattr(World, "__hash__", no_hash)
    first = sensors._disc_table(w)
    assert sensors._disc_table(w) is first
    C, r, rest = first
    np.testing.assert_array_equal(C, [[1.0, 2.0], [3.0, -1.0], [-2.0, 0.5]])
    np.testing.assert_array_equal(r, [0.5, 0.1, 0.25])
    assert rest is not None and len(rest) == 1 and isinstance(rest[0], Polygon)


def test_only_discs_no_rest():
    C, r, rest = sensors._disc_table(World((Circle((0.0, 0.0), 1.0),), 2))
    assert C.shape == (1, 2) and r.tolist() == [1.0] and rest is None


class _WorldLike:
    """A duck-typed world (not a World): cached in the weak dictionary."""

    def __init__(self, obstacles: tuple) -> None:
        self.obstacles = obstacles
        self.dimension = 2


def test_a_world_like_object_is_cached_in_the_weak_dictionary():
    w = _WorldLike((Circle((0.0, 1.0), 2.0),))
    first = sensors._disc_table(w)
    assert sensors._DISC_TABLES[w] is first
    assert sensors._disc_table(w) is first


@pytest.mark.parametrize("seed", range(3))
def test_same_ranges_with_a_used_and_a_fresh_world(seed):
    """Ranges of a world whose table was built by earlier scans equal those of an equal,
    fresh world, bit for bit."""
    rng = np.random.default_rng(seed)
    obs = tuple(Circle(rng.uniform(-5, 5, 2), float(rng.uniform(0.1, 0.5))) for _ in range(30))
    lidar = LidarSensor()
    used = World(obs, 2)
    for _ in range(5):
        p = rng.uniform(-6, 6, 2)
        st = VehicleState(t=0.0, position=p, velocity=np.zeros(2),
                          attitude=np.array([0.0, 0.0, float(rng.uniform(-4, 4))]),
                          speed=1.0, actuators=np.zeros(0))
        if used.signed_distance(p)[0] <= 0:
            continue
        dirs, _ = lidar.ray_directions(st)
        a = lidar._raycast(used, p, dirs, st)
        b = lidar._raycast(World(obs, 2), p, dirs, st)
        np.testing.assert_array_equal(a, b)
