"""The controller's extensions for clutter: clearance law, free way, lookahead descent,
speed control, memory relevance; defaults keep the paper's logic."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig
from apfnav.control.field import clearance_potential, clearance_repulsion
from apfnav.control.freeway import corridor_gap
from apfnav.control.memory import ObstacleMemory
from apfnav.control.speed import STOP_SPEED
from apfnav.errors import ConfigError

from test_controller import check_controller  # isort: skip

# every clutter extension on, for a ground robot of 0.22 m radius among dense obstacles
# (the hand-picked BARN set of apfnav 0.1, kept here as a fixture of these unit tests)
CLUTTER = ControllerConfig(sensor_range=30.0).with_overrides(
    reaction_distance=0.5, capacity=256, merge_distance=0.1, forget_distance=2.0,
    path_halfwidth=1.0, approach_distance=1.0, near_goal_distance=1.0, min_progress=0.3,
    escape_distance=1.0, pin_radius=1.0, deadlock_window=4.0, escape_duration=10.0,
    repulsion_law="clearance", body_radius=0.22, influence_distance=1.0, w_o=0.02,
    descent="lookahead", lookahead_inertia=0.1, memory_relevance="distance",
    speed_clearance=1.5, slow_clearance=1.0, speed_margin=0.05, min_speed=0.02)


def test_defaults_are_the_papers_logic():
    c = ControllerConfig()
    assert (c.repulsion_law, c.descent, c.memory_relevance) == ("inverse", "gradient", "goal")
    assert c.speed_clearance == 0.0 and c.slow_clearance == 0.0 and c.body_radius == 0.0
    ctrl = AvoidanceController(c, [20.0, 0.0])
    wall = np.column_stack([np.full(9, 5.0), np.linspace(-2, 2, 9)])
    for k in range(20):
        cmd = ctrl.step([0.1 * k, 0.0], wall, 0.1 * k)
        assert cmd.speed == 1.0  # no speed control


@pytest.mark.parametrize("name, value", [
    ("repulsion_law", "linear"), ("descent", 3), ("memory_relevance", "age"),
    ("body_radius", -0.1), ("lookahead", 0.0), ("lookahead_directions", 3),
    ("lookahead_directions", 8.0), ("lookahead_inertia", -1.0), ("speed_clearance", -1.0),
    ("slow_clearance", math.nan), ("speed_margin", -0.01), ("min_speed", 0.0),
    ("min_speed", 1.5),
])
def test_bad_extension_values_raise_naming_them(name, value):
    with pytest.raises(ConfigError, match=name):
        ControllerConfig(**{name: value})


def test_lookahead_is_2d_only_and_clearance_needs_reach_beyond_the_hull():
    with pytest.raises(ConfigError, match="descent"):
        AvoidanceController(CLUTTER, [10.0, 0.0, 0.0])
    with pytest.raises(ConfigError, match="influence_distance"):
        AvoidanceController(CLUTTER.with_overrides(influence_distance=0.2), [10.0, 0.0])


def test_contract_with_the_extensions():
    check_controller(AvoidanceController(CLUTTER, [20.0, 20.0]), 2)
    cfg3 = CLUTTER.with_overrides(descent="gradient")  # the rest works in 3D too
    check_controller(AvoidanceController(cfg3, [20.0, 20.0, 20.0]), 3)


# ------------------------------------------------------------------ clearance law
def test_clearance_potential_shape():
    r = np.array([0.2, 0.25, 0.5, 0.99, 1.0, 3.0])
    P = clearance_potential(r, 0.2, 0.8, 0.01)
    assert P[-1] == 0.0 and P[-2] == 0.0  # beyond s_0 = 0.8 (r = 1.0)
    assert np.all(np.diff(P[:4]) < 0)  # falls with the distance
    assert P[0] == pytest.approx(0.5 * (100 - 1.25) ** 2)  # clamped at min_clearance


def test_clearance_repulsion_is_minus_the_gradient_of_the_potential():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.5, 1.5, (12, 2))
    w = rng.uniform(0.5, 2.0, 12)
    x = np.array([0.05, -0.1])

    def pot(y):
        return float(clearance_potential(np.linalg.norm(pts - y, axis=1), 0.2, 0.9, 1e-3) @ w)

    off = pts - x
    push = clearance_repulsion(off, np.linalg.norm(off, axis=1), w, 0.2, 0.9, 1e-3)
    h = 1e-6
    num = -np.array([(pot(x + h * e) - pot(x - h * e)) / (2 * h) for e in np.eye(2)])
    if np.linalg.norm(num) > 0:
        np.testing.assert_allclose(push, num, rtol=1e-5, atol=1e-6)


def test_far_coordinates_add_nothing_however_many():
    far = np.column_stack([np.full(500, 3.0), np.linspace(-5, 5, 500)])
    off = far - 0.0
    push = clearance_repulsion(off, np.linalg.norm(off, axis=1), np.ones(500), 0.2, 0.8, 1e-3)
    np.testing.assert_array_equal(push, [0.0, 0.0])


# ------------------------------------------------------------------ free way
def test_corridor_gap_geometry():
    pt = np.array([[2.0, 0.0]])
    assert corridor_gap(pt, np.array([1.0, 0.0]), 0.5) == pytest.approx(1.5)
    side = np.array([[2.0, 0.3]])
    assert corridor_gap(side, np.array([1.0, 0.0]), 0.5) == pytest.approx(2.0 - 0.4)
    assert corridor_gap(np.array([[2.0, 0.6]]), np.array([1.0, 0.0]), 0.5) == math.inf
    assert corridor_gap(np.array([[-2.0, 0.0]]), np.array([1.0, 0.0]), 0.5) == math.inf
    assert corridor_gap(np.array([[0.1, 0.0]]), np.array([1.0, 0.0]), 0.5) < 0  # overlapping
    U = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    np.testing.assert_allclose(corridor_gap(pt, U, 0.5), [1.5, np.inf, np.inf])
    assert corridor_gap(np.zeros((0, 2)), U, 0.5).tolist() == [math.inf] * 3


# ------------------------------------------------------------------ lookahead descent
def test_lookahead_heads_for_the_goal_in_the_open():
    ctrl = AvoidanceController(CLUTTER, [10.0, 3.0])
    cmd = ctrl.step([0.0, 0.0], np.array([[-8.0, -8.0]]), 0.0)
    goal = np.array([10.0, 3.0]) / np.hypot(10.0, 3.0)
    assert math.degrees(math.acos(cmd.direction @ goal)) <= 2.5 + 1e-9  # 5 deg candidates


def test_lookahead_never_takes_a_blocked_way():
    # a wall across the straight line to the goal, 1 m ahead, with a gap at y = 1.5..2.5
    ys = np.r_[np.arange(-3.0, 1.5, 0.1), np.arange(2.6, 5.0, 0.1)]
    wall = np.column_stack([np.full(ys.shape, 1.0), ys])
    ctrl = AvoidanceController(CLUTTER.with_overrides(deadlock_window=2.0, min_progress=0.3),
                               [6.0, 0.0])
    x = np.zeros(2)
    cmd = ctrl.step(x, wall, 0.0)
    assert corridor_gap(wall - x, cmd.direction, 0.25) > 0.0
    # driven by its own commands (ideal point robot) it never touches the wall, stalls in
    # front of it, escapes (Figure 3) and finds the gap
    for k in range(1, 1000):
        x = x + 0.05 * cmd.direction * max(cmd.speed, 0.2)
        assert np.min(np.linalg.norm(wall - x, axis=1)) > CLUTTER.body_radius
        cmd = ctrl.step(x, wall, 0.1 * k)
        if np.linalg.norm(x - [6.0, 0.0]) < 1.0:
            break
    assert np.linalg.norm(x - [6.0, 0.0]) < 1.0, x
    assert ctrl.escapes >= 1


def test_a_balanced_gap_mouth_does_not_stop_the_lookahead():
    # two posts 0.6 m apart (hull 0.2 m): the gradient pushes back at the mouth, the
    # lookahead sees the low potential beyond it and goes through
    posts = np.array([[1.0, 0.3], [1.0, -0.3], [1.0, 0.4], [1.0, -0.4]])
    ctrl = AvoidanceController(CLUTTER, [5.0, 0.0])
    cmd = ctrl.step([0.3, 0.0], posts, 0.0)
    np.testing.assert_allclose(cmd.direction, [1.0, 0.0], atol=1e-12)


# ------------------------------------------------------------------ speed control
def test_speed_falls_with_the_free_way_and_stops_when_blocked():
    ctrl = AvoidanceController(CLUTTER.with_overrides(slow_clearance=0.0), [20.0, 0.0])
    speeds = []
    for d in (5.0, 1.2, 0.8, 0.5):
        ctrl.reset()
        speeds.append(ctrl.step([0.0, 0.0], np.array([[d, 3.0], [d, -3.0], [d, 0.0]]),
                                0.0).speed)
    assert speeds[0] == 1.0
    assert speeds[1] > speeds[2] > speeds[3] > 0
    corridor = CLUTTER.body_radius + CLUTTER.speed_margin
    assert speeds[2] == pytest.approx((0.8 - corridor) / CLUTTER.speed_clearance, rel=1e-6)
    ctrl.reset()
    # a coordinate overlapping the corridor ahead: the way is blocked, turn in place
    cmd = ctrl.step([0.0, 0.0], np.array([[0.22, 0.0], [0.2, 0.1], [0.2, -0.1]]), 0.0)
    assert cmd.speed in (STOP_SPEED, pytest.approx(CLUTTER.min_speed)) or cmd.speed < 0.05


def test_speed_falls_near_obstacles_in_front():
    ctrl = AvoidanceController(CLUTTER, [20.0, 0.0])
    near = ctrl.step([0.0, 0.0], np.array([[0.3, 0.6]]), 0.0).speed  # beside, in front
    ctrl.reset()
    behind = ctrl.step([0.0, 0.0], np.array([[-0.3, 0.6]]), 0.0).speed
    assert near < behind == 1.0


def test_virtual_obstacles_repel_but_do_not_block_the_way():
    ctrl = AvoidanceController(CLUTTER, [20.0, 0.0])
    ctrl.memory.pin_point(np.array([0.1, 0.0]), 0.0, 2.0)
    cmd = ctrl.step([0.0, 0.0], None, 0.0)
    assert cmd.speed == 1.0  # the virtual point is not in the way


# ------------------------------------------------------------------ memory relevance
def test_distance_relevance_keeps_the_nearest_even_behind():
    def fill(relevance):
        m = ObstacleMemory(2, 3, 0.01, math.inf, relevance=relevance)
        m.add(np.array([[-0.5, 0.0], [5.0, 0.0], [6.0, 0.0]]), 0.0, np.zeros(2),
              np.array([10.0, 0.0]))
        m.add(np.array([[7.0, 0.0]]), 0.1, np.zeros(2), np.array([10.0, 0.0]))
        return sorted(m.points[:, 0].tolist())

    assert fill("goal") == [5.0, 6.0, 7.0]  # the paper's list: behind goes first
    assert fill("distance") == [-0.5, 5.0, 6.0]  # the farthest goes first
    with pytest.raises(ConfigError, match="relevance"):
        ObstacleMemory(2, 3, 0.1, 1.0, relevance="age")


def test_virtual_flag():
    m = ObstacleMemory(2, 8, 0.1, 10.0)
    m.add(np.array([[1.0, 0.0]]), 0.0, np.zeros(2), np.array([10.0, 0.0]))
    m.pin_point(np.array([0.0, 0.0]), 0.0, 2.0)
    assert m.virtual.tolist() == [False, True]
    assert m.gains.tolist() == [1.0, 2.0]
