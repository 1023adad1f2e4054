"""The collision-cause metrics: how far away the part of the obstacle hit was first seen
(hit_seen, hit_first_seen_m, hit_first_seen_s) and classify_collision."""

import math

import numpy as np
import pytest

import apfnav
from apfnav.control import jit
from apfnav.errors import InputError
from apfnav.scenarios import parse_scenario
from apfnav.sim.metrics import (
    COLLISION_CAUSES,
    HIT_NEAR_M,
    classify_collision,
    first_detection,
    surface_point,
)
from apfnav.sim.world import Circle, Polygon, World

HIT_KEYS = ("hit_seen", "hit_first_seen_m", "hit_first_seen_s")

WALL_2D = """
name = "wall"
dimension = 2
dt = 0.1
duration = 60
[start]
position = [0.0, 0.0]
[goal]
position = [30.0, 0.0]
radius = 1.0
[vehicle]
model = "point"
speed = 1.0
radius = 0.3
[sensor]
model = "omni"
range = {range}
rays = {rays}
"""

WALL = """
[[obstacles]]
type = "polygon"
vertices = [[20.0, -20.0], [21.0, -20.0], [21.0, 20.0], [20.0, 20.0]]
"""

# a thin pillar 0.25 m beside the track: the hull (0.3 m) hits it, the +x ray misses it
PILLAR = """
[[obstacles]]
type = "circle"
center = [10.0, 0.25]
radius = 0.03
"""

WALL_3D = """
name = "wall-3d"
dimension = 3
dt = 0.05
duration = 120
[start]
position = [0.0, 0.0, -40.0]
heading_deg = 0.0
[goal]
position = [100.0, 0.0, -40.0]
radius = 3.0
[vehicle]
model = "auv"
speed = 1.5
radius = 0.5
[sensor]
model = "beams"
range = 30.0
[[obstacles]]
type = "box"
min = [50.0, -50.0, -80.0]
max = [52.0, 50.0, 0.0]
"""


class PlusX:
    """A user's controller that ignores its detections: always +x."""

    name = "plus-x"

    def reset(self):
        pass

    def step(self, position, detections, t, state=None):
        d = np.zeros(position.shape[0])
        d[0] = 1.0
        return type("Cmd", (), {"direction": d})()


def _scn(obstacles=WALL, range=8.0, rays=36):
    return parse_scenario(WALL_2D.format(range=range, rays=rays) + obstacles)


def _hit(r):
    return {k: r.metrics[k] for k in HIT_KEYS}


def test_a_wall_seen_from_afar_is_seen_at_the_sensor_range():
    r = apfnav.simulate(_scn(), PlusX(), record_hits=False)
    assert r.outcome == "collided"
    m = _hit(r)
    assert m["hit_seen"] == 1
    # first seen within one control step (0.1 m) of the 8 m range
    assert 7.8 <= m["hit_first_seen_m"] <= 8.0
    # from 8 m to a 0.3 m hull gap at 1 m/s
    assert m["hit_first_seen_s"] == pytest.approx(7.7, abs=0.15)
    # the same with every detection kept in the trajectory
    assert _hit(apfnav.simulate(_scn(), PlusX(), record_hits=True)) == m


def test_a_3d_wall_in_the_paper_beams_is_seen_at_the_sensor_range():
    r = apfnav.simulate(parse_scenario(WALL_3D), PlusX(), record_hits=False)
    assert r.outcome == "collided"
    m = _hit(r)
    assert m["hit_seen"] == 1
    assert 29.0 <= m["hit_first_seen_m"] <= 30.0  # the forward beam, 0.15 m per step
    assert m["hit_first_seen_s"] == pytest.approx((30.0 - 0.5) / 1.5, abs=0.5)


@pytest.mark.parametrize("case", ["between-rays", "short-range"])
def test_an_obstacle_never_in_a_return_is_never_seen(case):
    scn = _scn(PILLAR, rays=4) if case == "between-rays" else _scn(WALL, range=0.2)
    r = apfnav.simulate(scn, PlusX(), record_hits=True)
    assert r.outcome == "collided"
    assert _hit(r) == {"hit_seen": 0, "hit_first_seen_m": None, "hit_first_seen_s": None}
    if case == "short-range":
        assert r.trajectory.hits.shape[0] == 0
    # other returns do not count: a wall 10 m beyond the pillar is seen all along
    if case == "between-rays":
        far = PILLAR + WALL
        r2 = apfnav.simulate(_scn(far, range=12.0, rays=4), PlusX(), record_hits=True)
        assert r2.outcome == "collided" and r2.trajectory.hits.shape[0] > 0
        assert r2.metrics["hit_seen"] == 0


def test_runs_that_do_not_collide_have_no_collision_cause():
    arrived = apfnav.simulate(_scn(""), PlusX())
    assert arrived.outcome == "arrived"
    assert _hit(arrived) == dict.fromkeys(HIT_KEYS)
    # the potential controller goes round a pillar in its way
    around = apfnav.simulate(_scn(PILLAR.replace("0.25", "0.0").replace("0.03", "1.0")),
                             "potential")
    assert around.outcome == "arrived" and _hit(around) == dict.fromkeys(HIT_KEYS)


@pytest.mark.parametrize("scenario", ["2d-short-range", "corridor_3d"])
def test_both_backends_give_the_same_collision_cause(scenario):
    pytest.importorskip("numba")
    if scenario == "corridor_3d":
        from apfnav.scenarios.generators import GENERATORS

        scn = GENERATORS["corridor_3d"](seed=0)
    else:
        scn = _scn(range=1.0)
    out = []
    try:
        for on in (False, True):
            jit.set_enabled(on)
            out.append(apfnav.simulate(scn, "potential", record_hits=False))
    finally:
        jit.set_enabled(None)
    a, b = out
    assert a.outcome == b.outcome == "collided"
    assert a.metrics["hit_seen"] == b.metrics["hit_seen"] == 1
    if np.array_equal(a.trajectory.position, b.trajectory.position):
        assert _hit(a) == _hit(b)
    else:  # the backends' own last-bit differences, not the measurement's
        for k in HIT_KEYS[1:]:
            assert a.metrics[k] == pytest.approx(b.metrics[k], rel=1e-9)


def test_surface_point_is_the_nearest_point_of_the_surface():
    world = World((Circle(np.array([0.0, 0.0]), 2.0),
                   Polygon(np.array([[10.0, -1.0], [12.0, -1.0], [12.0, 1.0], [10.0, 1.0]]))), 2)
    np.testing.assert_allclose(surface_point(world, np.array([3.0, 0.0])), [2.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(surface_point(world, np.array([1.0, 1.0])),
                               [math.sqrt(2), math.sqrt(2)], atol=1e-6)  # from inside
    np.testing.assert_allclose(surface_point(world, np.array([9.5, 0.2])), [10.0, 0.2],
                               atol=1e-6)
    # no obstacle: the position itself
    np.testing.assert_array_equal(surface_point(World((), 2), np.array([1.0, 2.0])), [1.0, 2.0])


def test_first_detection_takes_the_first_step_with_a_return_near_the_impact():
    traj = apfnav.simulate(_scn(""), PlusX()).trajectory  # x = 0.1 k at row k, t = 0.1 k
    impact = np.array([10.0, 0.0])
    points = np.array([[10.0, 5.0],    # row 2: 5 m from the impact, too far
                       [12.5, 0.0],    # row 4: 2.5 m from it: the first seen
                       [10.0, 1.0],    # row 4: nearer the impact, the one measured
                       [10.0, 0.0],    # row 9
                       [10.0, 0.0]])   # row 60: after the collision row, not counted
    rows = np.array([2, 4, 4, 9, 60])
    m = first_detection(impact, 50, traj, (points, rows))
    assert m["hit_seen"] == 1
    assert m["hit_first_seen_m"] == pytest.approx(math.hypot(10.0 - 0.4, 1.0))
    assert m["hit_first_seen_s"] == pytest.approx(5.0 - 0.4)
    assert first_detection(impact, 50, traj, (points[[0]], rows[[0]]))["hit_seen"] == 0
    assert first_detection(impact, 50, traj, (np.empty((0, 2)), rows[:0])) == {
        "hit_seen": 0, "hit_first_seen_m": None, "hit_first_seen_s": None}
    # exactly HIT_NEAR_M away still counts
    edge = np.array([[10.0 + HIT_NEAR_M, 0.0]])
    assert first_detection(impact, 50, traj, (edge, np.array([1])))["hit_seen"] == 1


def test_classify_collision():
    assert classify_collision(None, 12.0) == "never"
    assert classify_collision(math.nan, 12.0) == "never"
    assert classify_collision(20.0, 12.0) == "control"
    assert classify_collision(12.0, 12.0) == "control"  # seen just far enough away
    assert classify_collision(11.9, 12.0) == "sensor"
    assert classify_collision(5.0, math.inf) == "sensor"  # cannot avoid anything
    assert classify_collision(0.0, 0.0) == "control"
    assert set(COLLISION_CAUSES) == {"control", "sensor", "never"}
    with pytest.raises(InputError, match="avoidance_distance"):
        classify_collision(5.0, math.nan)
    with pytest.raises(InputError, match="avoidance_distance"):
        classify_collision(5.0, -1.0)
    with pytest.raises(InputError, match="first_seen_m"):
        classify_collision(-1.0, 5.0)


def test_a_collision_is_classified_against_the_vehicles_avoidance_distance():
    """The plain potential on a pillar world sees the pillar it hits from farther than the
    AUV needs to turn away from a wall (control failure); the avoidance distance comes
    from the vehicle's identified profile (about 23.8 m for the REMUS class)."""
    import apfnav
    from apfnav.scenarios.generators import generate

    world = generate("pillar_field", seed=2000028, density=0.0015, free_radius=21.0)
    m = apfnav.simulate(world, "plain").metrics
    assert m["collided"] and m["hit_seen"] == 1
    assert 20.0 < m["avoidance_distance_m"] < 30.0
    assert m["control_failure"] == int(m["hit_first_seen_m"] >= m["avoidance_distance_m"])
    arrived = apfnav.simulate("vertical-3d", "potential").metrics
    assert arrived["avoidance_distance_m"] is None and arrived["control_failure"] is None
