"""Tests of the reachable descent: predicted paths, their costs, the controller's choice."""

import math

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig
from apfnav.control.deadlock import perpendicular_basis
from apfnav.control.descent import reachable
from apfnav.control.descent.reachable import (
    ELEVATIONS_DEG,
    MAX_SPACING,
    TIE_BREAK,
    candidate_directions,
    path_costs,
    predicted_paths,
)
from apfnav.errors import ConfigError
from apfnav.scenarios.run import simulate

COSTS = dict(goal_weight=1e4, w_d=1.0, min_distance=0.01, weight=100.0, body_radius=0.5,
             clearance=4.0, barrier=10.0, inertia=0.0, vertical_cost=0.0, previous=None)


@pytest.mark.parametrize("dim", [2, 3])
def test_candidates_are_unit_and_cover_the_headings(dim):
    U = candidate_directions(dim, 36)
    assert U.shape == (36 * (1 if dim == 2 else len(ELEVATIONS_DEG)), dim)
    np.testing.assert_allclose(np.linalg.norm(U, axis=1), 1.0)
    az = np.degrees(np.arctan2(U[:, 1], U[:, 0])) % 360.0
    np.testing.assert_allclose(np.unique(np.round(az, 6)), np.arange(0.0, 360.0, 10.0))
    if dim == 3:
        el = np.degrees(np.arcsin(U[:, 2]))
        np.testing.assert_allclose(np.unique(np.round(el, 6)), ELEVATIONS_DEG)


def test_straight_candidate_is_a_straight_line():
    h = np.array([1.0, 0.0, 0.0])
    P = predicted_paths(h, h[None, :], radius=20.0, horizon=30.0, delay=3.0, samples=30)
    np.testing.assert_allclose(P[0], np.outer(np.arange(1, 31), h), atol=1e-12)


def test_turn_runs_straight_then_on_the_circle_then_straight():
    R, delay = 20.0, 3.0
    h = np.array([1.0, 0.0])
    u = np.array([0.0, 1.0])  # a quarter turn to the left
    P = predicted_paths(h, u[None, :], radius=R, horizon=60.0, delay=delay, samples=600)[0]
    s = np.arange(1, 601) * 0.1
    # the delay: along the heading
    lag = s <= delay
    np.testing.assert_allclose(P[lag], np.outer(s[lag], h), atol=1e-12)
    # the arc: on the circle of radius R centred R to the left of where the turn starts
    arc = (s > delay) & (s <= delay + R * math.pi / 2)
    centre = np.array([delay, R])
    np.testing.assert_allclose(np.linalg.norm(P[arc] - centre, axis=1), R, atol=1e-9)
    # after the arc: straight along the candidate, at the end of the quarter circle
    after = s > delay + R * math.pi / 2 + 1e-9
    np.testing.assert_allclose(P[after, 0], delay + R, atol=1e-9)
    assert np.all(np.diff(P[after, 1]) > 0)
    # arc length: consecutive samples 0.1 m apart (chords of a 20 m circle)
    steps = np.linalg.norm(np.diff(P, axis=0), axis=1)
    np.testing.assert_allclose(steps, 0.1, atol=1e-4)


def test_reversal_turns_left():
    h = np.array([1.0, 0.0, 0.0])
    P = predicted_paths(h, -h[None, :], radius=10.0, horizon=10.0 * math.pi)
    # a half circle to +y, ending 20 m to the left of the start
    assert np.all(P[0, :, 1] >= -1e-12)
    np.testing.assert_allclose(P[0, -1], [0.0, 20.0, 0.0], atol=1e-9)
    assert np.all(P[0, :, 2] == 0.0)


def test_costs_prefer_the_goal_without_obstacles():
    x = np.zeros(2)
    U = candidate_directions(2, 8)
    P = predicted_paths(np.array([1.0, 0.0]), U, radius=5.0, horizon=20.0)
    cost = path_costs(P, U, np.empty((0, 2)), x, np.array([100.0, 0.0]), **COSTS)
    assert int(np.argmin(cost)) == 0  # +x, towards the destination


def test_costs_avoid_a_coordinate_on_the_straight_path():
    x = np.zeros(2)
    U = candidate_directions(2, 36)
    h = np.array([1.0, 0.0])
    P = predicted_paths(h, U, radius=5.0, horizon=30.0)
    wall = np.array([[15.0, y] for y in np.linspace(-2.0, 2.0, 5)])
    cost = path_costs(P, U, wall, x, np.array([100.0, 0.0]), **COSTS)
    best = U[int(np.argmin(cost))]
    assert abs(best[1]) > 0.1  # turns off the line
    closest = np.min(np.linalg.norm(P[int(np.argmin(cost))][:, None, :] - wall, axis=2))
    assert closest >= 3.0
    # and the straight path costs more than the chosen one by the barrier at least
    assert cost[0] > cost.min() + 10.0


def test_a_path_through_the_destination_beats_one_that_ends_nearer_it():
    x = np.zeros(2)
    goal = np.array([20.0, 0.0])
    f = np.linspace(1.0 / 30.0, 1.0, 30)[:, None]
    through = f * np.array([30.0, 0.0])  # through the goal, ending 10 m beyond it
    beside = f * np.array([20.0, 9.0])  # ending 9 m from it, never nearer than 8 m
    P = np.stack([through, beside])
    U = P[:, -1] / np.linalg.norm(P[:, -1], axis=1)[:, None]
    cost = path_costs(P, U, np.empty((0, 2)), x, goal, **COSTS)
    assert cost[0] < cost[1]  # the path's nearest point counts, not its end


def test_inertia_and_vertical_cost():
    x = np.zeros(3)
    U = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]])
    P = predicted_paths(np.array([1.0, 0.0, 0.0]), U, radius=5.0, horizon=20.0)
    goal = np.array([100.0, 0.0, 0.0])
    base = path_costs(P, U, np.empty((0, 3)), x, goal, **COSTS)
    assert base[0] == pytest.approx(base[1])  # left and right are alike
    kw = dict(COSTS, inertia=6.0, previous=U[1])
    kept = path_costs(P, U, np.empty((0, 3)), x, goal, **kw)
    assert kept[1] == pytest.approx(base[1]) and kept[0] == pytest.approx(base[0] + 6.0)
    kw = dict(COSTS, vertical_cost=9.0)
    climb = path_costs(P, U, np.empty((0, 3)), x, goal, **kw)
    assert climb[2] == pytest.approx(base[2] + 9.0) and climb[0] == pytest.approx(base[0])


def moving_state(velocity):
    class State:  # a vehicle state: only its world-frame velocity is read
        pass

    st = State()
    st.velocity = np.asarray(velocity, dtype=float)
    return st


def reachable_config(**kw):
    return ControllerConfig(sensor_range=30.0, reaction_distance=20.0, w_o=0.3,
                            descent="reachable", body_radius=0.5, **kw)


@pytest.mark.usefixtures("kernel_backend")
def test_controller_turns_before_a_wall_the_gradient_meets_head_on():
    goal = np.array([200.0, 0.0, -40.0])
    x = np.array([0.0, 0.0, -40.0])
    wall = np.array([[25.0, y, -40.0] for y in np.linspace(-1.0, 1.0, 3)])
    along_x = moving_state([1.5, 0.0, 0.0])
    grad = AvoidanceController(reachable_config().with_overrides(descent="gradient"), goal)
    reach = AvoidanceController(reachable_config(), goal)
    d_grad = grad.step(x, wall, 0.0, along_x).direction
    d_reach = reach.step(x, wall, 0.0, along_x).direction
    assert abs(d_grad[1]) < 0.05  # head-on: the field still points nearly straight on
    assert abs(d_reach[1]) > 0.15  # the reachable descent turns now, 25 m out
    # the same input gives the same choice
    again = AvoidanceController(reachable_config(), goal)
    np.testing.assert_array_equal(again.step(x, wall, 0.0, along_x).direction, d_reach)


@pytest.mark.usefixtures("kernel_backend")
def test_controller_uses_the_field_when_nothing_is_in_reach(monkeypatch):
    import apfnav.control.descent.reachable as controller_module

    def no_paths(*args, **kwargs):
        raise AssertionError("paths predicted with nothing in reach")

    monkeypatch.setattr(controller_module, "predicted_paths", no_paths)
    goal = np.array([200.0, 50.0])
    cfg = ControllerConfig(sensor_range=10.0, descent="reachable")
    grad = AvoidanceController(cfg.with_overrides(descent="gradient"), goal)
    reach = AvoidanceController(cfg, goal)
    far = np.array([[0.0, 40.0]])  # stored, but beyond reach_horizon + reach_clearance
    for t in (0.0, 0.1):
        a = grad.step(np.zeros(2), far, t).direction
        b = reach.step(np.zeros(2), far, t).direction
        np.testing.assert_allclose(a, b)
    assert len(reach.memory) == 1 and reach.descent.previous is None


def test_the_choice_is_what_is_commanded_next_and_is_forgotten_when_clear():
    goal = np.array([200.0, 0.0, -40.0])
    wall = np.array([[25.0, y, -40.0] for y in np.linspace(-1.0, 1.0, 3)])
    ctrl = AvoidanceController(reachable_config(), goal)
    x = np.array([0.0, 0.0, -40.0])
    first = ctrl.step(x, wall, 0.0).direction  # no state: the first step's axis is the field
    np.testing.assert_array_equal(ctrl._last, first)  # "ahead" of the next step
    assert ctrl.descent.previous is not None
    # far past the wall (forgotten), nothing in reach: the choice is dropped
    ctrl.step(np.array([150.0, 0.0, -40.0]), None, 0.1, moving_state([1.5, 0.0, 0.0]))
    assert len(ctrl.memory) == 0 and ctrl.descent.previous is None
    ctrl.step(x, wall, 0.2)
    ctrl.reset()
    assert ctrl.descent.previous is None and ctrl._last is None


def test_no_reachable_choice_in_an_escape():
    goal = np.array([40.0, 0.0])
    cfg = ControllerConfig(sensor_range=8.0, descent="reachable", reaction_distance=1.0,
                           reach_delay=0.0, reach_clearance=0.5)
    ctrl = AvoidanceController(cfg, goal)
    wall = np.array([[3.0, y] for y in np.linspace(-2.0, 2.0, 11)])
    escaped = False
    for k in range(400):  # the vehicle held still in front of a wall: a deadlock
        cmd = ctrl.step(np.zeros(2), wall, 0.1 * k)
        if cmd.mode == "escape":
            escaped = True
            assert ctrl.descent.previous is None  # the escape's own direction is commanded
    assert escaped


def test_identical_paths_go_to_the_least_turn():
    # with a 20 m radius and 27 m after the delay, turns beyond 74 deg give one path
    h = np.array([1.0, 0.0])
    U = candidate_directions(2, 36)
    P = predicted_paths(h, U, radius=20.0, horizon=30.0, delay=3.0)
    same = np.all(np.isclose(P, P[9]), axis=(1, 2))  # the same path as +90 deg
    assert same.sum() > 3  # 90 .. 180 deg to the left are all alike
    goal = np.array([-100.0, 0.0])  # straight behind: every large turn ties
    cost = path_costs(P, U, np.empty((0, 2)), np.zeros(2), goal,
                      **dict(COSTS, goal_weight=1e4), heading=h)
    k = int(np.argmin(cost))
    turn = np.degrees(np.arccos(np.clip(U[k] @ h, -1.0, 1.0)))
    others = np.degrees(np.arccos(np.clip(U[same & (np.arange(36) != k)] @ h, -1.0, 1.0)))
    assert np.all(turn < others)


def test_a_3d_turn_stays_in_the_plane_of_heading_and_candidate_and_ends_along_it():
    h = np.array([1.0, 0.0, 0.0])
    u = np.array([0.0, math.cos(0.4), math.sin(0.4)])  # left and up
    P = predicted_paths(h, u[None, :], radius=10.0, horizon=40.0, delay=2.0, samples=400)[0]
    normal = np.cross(h, u)
    np.testing.assert_allclose(P @ normal, 0.0, atol=1e-9)
    end_dir = P[-1] - P[-2]
    np.testing.assert_allclose(end_dir / np.linalg.norm(end_dir), u, atol=1e-9)


def test_a_vertical_heading_turns_by_plus_y_when_reversing():
    h = np.array([0.0, 0.0, 1.0])
    P = predicted_paths(h, -h[None, :], radius=5.0, horizon=5.0 * math.pi)
    np.testing.assert_allclose(P[0, -1], [0.0, 10.0, 0.0], atol=1e-9)


def test_vertical_cost_is_measured_from_the_field():
    P = predicted_paths(np.array([1.0, 0.0, 0.0]),
                        np.array([[1.0, 0.0, 0.0], [math.cos(0.3), 0.0, math.sin(0.3)]]),
                        radius=5.0, horizon=20.0)
    U = np.array([[1.0, 0.0, 0.0], [math.cos(0.3), 0.0, math.sin(0.3)]])
    goal = np.array([100.0, 0.0, 0.0])
    base = path_costs(P, U, np.empty((0, 3)), np.zeros(3), goal, **COSTS)
    kw = dict(COSTS, vertical_cost=9.0)
    climbing_field = path_costs(P, U, np.empty((0, 3)), np.zeros(3), goal, field=U[1], **kw)
    assert climbing_field[1] == pytest.approx(base[1])  # what the field asks costs nothing
    assert climbing_field[0] == pytest.approx(base[0] + 9.0 * math.sin(0.3))


def test_virtual_points_push_but_ask_no_clearance():
    x = np.zeros(2)
    U = np.array([[1.0, 0.0]])
    P = predicted_paths(np.array([1.0, 0.0]), U, radius=5.0, horizon=20.0)
    pt = np.array([[10.0, 1.0]])  # 1 m off the straight path
    goal = np.array([100.0, 0.0])
    sensed = path_costs(P, U, pt, x, goal, **COSTS)
    kw = dict(COSTS, clearance=np.array([0.0]))
    virtual = path_costs(P, U, pt, x, goal, **kw)
    none = path_costs(P, U, np.empty((0, 2)), x, goal, **COSTS)
    assert none[0] < virtual[0] < sensed[0]
    assert sensed[0] - virtual[0] == pytest.approx(10.0 * 3.0**2)  # the barrier: 3 m short


def test_numpy_and_compiled_kernels_choose_the_same():
    pytest.importorskip("numba")
    from apfnav.control import jit

    goal = np.array([200.0, 0.0, -40.0])
    rng = np.random.default_rng(3)
    pts = rng.uniform([10.0, -15.0, -50.0], [40.0, 15.0, -30.0], (40, 3))
    out = {}
    for backend in (False, True):
        jit.set_enabled(backend)
        try:
            ctrl = AvoidanceController(reachable_config(), goal)
            out[backend] = [ctrl.step(np.array([0.5 * k, 0.0, -40.0]), pts[k % 40:k % 40 + 3],
                                      0.1 * k, moving_state([1.5, 0.0, 0.0])).direction
                            for k in range(30)]
        finally:
            jit.set_enabled(None)
    np.testing.assert_allclose(np.array(out[False]), np.array(out[True]), atol=1e-9)


def test_config_checks():
    with pytest.raises(ConfigError, match="reach_headings"):
        ControllerConfig(reach_headings=3)
    with pytest.raises(ConfigError, match="reach_headings"):
        ControllerConfig(reach_headings=361)
    for name in ("reach_delay", "reach_inertia", "reach_barrier", "reach_vertical_cost"):
        with pytest.raises(ConfigError, match=name):
            ControllerConfig(**{name: -1.0})
    with pytest.raises(ConfigError, match="reach_horizon"):
        ControllerConfig(reach_horizon=0.0)
    with pytest.raises(ConfigError, match="reach_clearance"):
        ControllerConfig(reach_clearance=0.0)
    with pytest.raises(ConfigError, match="descent"):
        ControllerConfig(descent="arc")
    assert ControllerConfig(sensor_range=30.0).resolved().reach_horizon == 30.0


def test_auv_scenario_arrives_with_the_reachable_descent():
    reach = simulate("horizontal-3d", "potential",
                     overrides={"descent": "reachable", "body_radius": 0.5}, record_hits=False)
    grad = simulate("horizontal-3d", "potential", record_hits=False)
    assert reach.outcome == "arrived"
    # it flew another path (it turns earlier and passes the obstacle closer)
    assert reach.metrics["path_length_m"] != pytest.approx(grad.metrics["path_length_m"],
                                                           abs=0.5)
    assert reach.metrics["min_clearance_m"] >= 3.0


def test_2d_point_robot_arrives_with_the_reachable_descent():
    res = simulate("deadlock-2d", "potential", record_hits=False,
                   overrides={"descent": "reachable", "body_radius": 0.3,
                              "reach_delay": 0.0, "reach_clearance": 0.5})
    assert res.outcome == "arrived"
    assert res.metrics["min_clearance_m"] > 0.0


# -- the present turn carried into the paths, and paths that end at a contact -------------


def test_a_bend_runs_the_delay_on_the_present_turn_then_turns_from_where_it_ends():
    R, delay, k = 20.0, 6.0, 1.0 / 40.0  # in a left turn of radius 40 m now
    h, left = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    right = np.array([[0.0, -1.0]])  # a quarter turn to the right
    P = predicted_paths(h, right, radius=R, horizon=60.0, delay=delay, samples=600,
                        bend=(left, k))[0]
    s = np.arange(1, 601) * 0.1
    lag = s <= delay
    # the delay: on the circle of radius 40 m centred 40 m to the left of the vehicle
    np.testing.assert_allclose(np.linalg.norm(P[lag] - 40.0 * left, axis=1), 40.0, atol=1e-9)
    a = k * delay  # heading after the delay, turned left by a
    end = P[lag][-1]
    np.testing.assert_allclose(end, [40.0 * math.sin(a), 40.0 * (1.0 - math.cos(a))],
                               atol=1e-9)
    # then the right turn of radius R from there: its centre R to the right of that heading
    h1 = np.array([math.cos(a), math.sin(a)])
    centre = end + R * np.array([h1[1], -h1[0]])
    arc = (s > delay) & (s <= delay + R * (math.pi / 2 + a))
    np.testing.assert_allclose(np.linalg.norm(P[arc] - centre, axis=1), R, atol=1e-9)
    # consecutive samples stay 0.1 m apart along the whole path
    np.testing.assert_allclose(np.linalg.norm(np.diff(P, axis=0), axis=1), 0.1, atol=1e-4)
    # no bend (or a zero curvature) is the straight delay, to the last bit
    U = candidate_directions(2, 36)
    straight = predicted_paths(h, U, R, 30.0, delay)
    np.testing.assert_array_equal(predicted_paths(h, U, R, 30.0, delay, bend=(left, 0.0)),
                                  straight)


def test_a_right_turn_predicted_from_a_left_turn_sweeps_further_left():
    h, left = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    right = np.array([[0.0, -1.0]])
    flat = predicted_paths(h, right, 20.0, 30.0, 3.0)[0]
    bent = predicted_paths(h, right, 20.0, 30.0, 3.0, bend=(left, 1.0 / 20.0))[0]
    assert bent[:, 1].max() > 0.2  # it goes on to the left for the autopilot's lag
    assert np.all(bent[:, 1] > flat[:, 1] - 1e-12)


def test_truncate_counts_no_progress_past_a_contact():
    h = np.array([1.0, 0.0])
    U = np.array([[1.0, 0.0], [0.0, 1.0]])  # straight at the goal, or a quarter turn left
    paths = predicted_paths(h, U, 5.0, 40.0, 0.0, samples=40)
    x, goal = np.zeros(2), np.array([30.0, 0.0])
    pillar = np.array([[10.0, 0.0]])  # on the straight path, 10 m out
    kw = {**COSTS, "weight": 0.0, "barrier": 0.0}
    plain = path_costs(paths, U, pillar, x, goal, **kw)
    cut = path_costs(paths, U, pillar, x, goal, truncate=True, **kw)
    # without truncation the straight path is credited with reaching the goal through it
    assert plain[0] < plain[1]
    # with truncation it is credited only up to its last sample before the first contact
    # (8 m out; the sample at 9 m is within body_radius + MAX_SPACING of the pillar)
    assert cut[0] == pytest.approx(-kw["goal_weight"] / (30.0 - 8.0), rel=1e-9)
    assert cut[1] == pytest.approx(plain[1])  # the turning path meets nothing
    # a path in contact from its first sample makes no progress at all
    close = np.array([[1.0, 0.0]])
    first = path_costs(paths, U, close, x, goal, truncate=True, **kw)
    assert first[0] == pytest.approx(-kw["goal_weight"] / 30.0)


def test_controller_carries_the_turn_it_measured_between_steps():
    goal = np.array([200.0, 0.0, -40.0])
    cfg = reachable_config(reach_carry_turn=True)
    ctrl = AvoidanceController(cfg, goal)
    wall = np.array([[25.0, y, -40.0] for y in np.linspace(-1.0, 1.0, 3)])
    x0 = np.array([0.0, 0.0, -40.0])
    ctrl.step(x0, wall, 0.0, moving_state([1.5, 0.0, 0.0]))
    assert ctrl.descent.bend(x0, np.array([1.0, 0.0, 0.0])) is None  # no move since: unknown
    # 0.15 m later, turned 0.15 / 30 rad to the left: a 30 m left turn
    a = 0.15 / 30.0
    x1 = x0 + np.array([0.15, 0.0, 0.0])
    h1 = np.array([math.cos(a), math.sin(a), 0.0])
    n, k = ctrl.descent.bend(x1, h1)
    assert k == pytest.approx(1.0 / 30.0, rel=1e-6)
    np.testing.assert_allclose(n, [-math.sin(a), math.cos(a), 0.0], atol=1e-9)
    # a measured turn tighter than the turning radius is capped at it
    x2 = x1 + 0.15 * h1
    h2 = np.array([math.cos(a + 0.05), math.sin(a + 0.05), 0.0])
    assert ctrl.descent.bend(x2, h2)[1] == pytest.approx(1.0 / cfg.reaction_distance)
    # a jump of more than 2 m (a reset position, a gap in the steps) is no measurement
    assert ctrl.descent.bend(x2 + np.array([5.0, 0.0, 0.0]), h2) is None
    ctrl.reset()
    assert ctrl.descent.axis_prev is None


def test_carry_turn_and_truncate_are_true_or_false():
    for name in ("reach_carry_turn", "reach_truncate"):
        with pytest.raises(ConfigError, match=f"{name}: expected true or false"):
            ControllerConfig(**{name: 1})
        assert getattr(ControllerConfig(), name) is False


# -- the fast forms against the straightforward formulas ---------------------------------


def reference_paths(heading, directions, radius, horizon, delay=0.0, samples=30, bend=None):
    """predicted_paths as first written: every (K, S, D) term formed whole."""
    s_all = np.arange(1, samples + 1) * (horizon / samples)
    straight = bend is None or bend[1] * delay < 1e-9
    h = heading
    if not straight:
        n, k = bend
        h = math.cos(k * delay) * heading + math.sin(k * delay) * n
    cth = np.clip(directions @ h, -1.0, 1.0)
    theta = np.arccos(cth)
    e2 = directions - cth[:, None] * h
    norm = np.sqrt(np.einsum("kd,kd->k", e2, e2))
    turn = norm > 1e-9
    e2[turn] /= norm[turn, None]
    e2[~turn] = perpendicular_basis(h)[0]
    s = np.maximum(s_all - delay, 0.0)[None, :]
    phi = np.minimum(s / radius, theta[:, None])
    rest = np.maximum(s - radius * theta[:, None], 0.0)
    along = radius * np.sin(phi)
    if straight:
        along = np.minimum(s_all, delay)[None, :] + along
    across = radius * (1.0 - np.cos(phi))
    paths = along[:, :, None] * h
    paths += across[:, :, None] * e2[:, None, :]
    paths += rest[:, :, None] * directions[:, None, :]
    if not straight:
        a = k * np.minimum(s_all, delay)
        paths += (np.sin(a) / k)[None, :, None] * heading
        paths += ((1.0 - np.cos(a)) / k)[None, :, None] * n
    return paths


def reference_costs(paths, directions, points, position, destination, *, goal_weight, w_d,
                    min_distance, weight, body_radius, clearance, barrier, inertia,
                    vertical_cost, previous, field=None, heading=None, truncate=False):
    """path_costs as first written: the (K S, M) squared distances in one product."""
    K, S, D = paths.shape
    rel = paths + (position - destination)
    goal2 = np.einsum("ksd,ksd->ks", rel, rel)
    if points.shape[0]:
        r2 = np.einsum("md,md->m", points, points)
        flat = paths.reshape(K * S, D)
        d2 = flat @ points.T
        d2 *= -2.0
        d2 += np.einsum("nd,nd->n", flat, flat)[:, None]
        d2 += r2[None, :]
        d2 = d2.reshape(K, S, -1)
        if truncate:
            meet = body_radius + MAX_SPACING
            hit = d2.min(axis=2) < meet * meet
            goal2 = np.where(np.cumsum(hit, axis=1) > 0, np.inf, goal2)
        closest = np.sqrt(np.maximum(d2.min(axis=1), 0.0))
    nearest = np.sqrt(goal2.min(axis=1))
    if truncate:
        here = float(np.sqrt((position - destination) @ (position - destination)))
        nearest[~np.isfinite(nearest)] = here
    cost = -goal_weight / np.maximum(nearest, min_distance)
    if points.shape[0]:
        cost = cost + (np.asarray(weight) / np.maximum(closest - body_radius, 0.1)).sum(1)
        need = np.minimum(clearance, np.sqrt(r2))
        short = np.maximum(need[None, :] - closest, 0.0)
        cost = cost + (barrier * w_d) * np.einsum("km,km->k", short, short)
    if previous is not None and inertia > 0.0:
        cost = cost + (0.5 * inertia * w_d) * (1.0 - directions @ previous)
    if D == 3 and vertical_cost > 0.0:
        dz = directions[:, 2] - (0.0 if field is None else float(field[2]))
        cost = cost + (vertical_cost * w_d) * np.abs(dz)
    if heading is not None:
        cost = cost + (TIE_BREAK * w_d) * np.arccos(np.clip(directions @ heading, -1.0, 1.0))
    return cost


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def random_paths_case(rng, dim, bent):
    """Arguments of predicted_paths: the reach65 set (181 candidates in 3D, the field's
    last), a heading among the candidates (and its reverse: the two no-turn cases)."""
    U = candidate_directions(dim, 36)
    U = np.vstack([U, unit(rng.normal(size=dim))])
    h = unit(rng.normal(size=dim))
    U[3], U[7] = h, -h
    bend = None
    if bent:
        n = unit(rng.normal(size=dim) - (rng.normal(size=dim) @ h) * h)
        n = unit(n - (n @ h) * h)
        bend = (n, float(rng.uniform(0.0, 1.0 / 20.0)))
    delay = float(rng.choice([0.0, rng.uniform(0.5, 6.0)]))
    return h, U, 20.8, 65.0, delay, 65, bend


def blas_fuses(dim):
    """Whether this BLAS forms ``flat @ points.T`` (inner size ``dim``) by fused
    multiply-adds in coordinate order, as apfnav.control.jit.closest_approach does."""
    from apfnav.control.jit import fma as _fma

    rng = np.random.default_rng(9)
    a, b = rng.normal(size=(300, dim)) * 30.0, rng.normal(size=(40, dim)) * 30.0
    prod = a @ b.T
    for i, j in zip(rng.integers(0, 300, 200), rng.integers(0, 40, 200), strict=True):
        dot = a[i, 0] * b[j, 0]
        for d in range(1, dim):
            dot = _fma(a[i, d], b[j, d], dot)
        if dot != prod[i, j]:
            return False
    return True


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("bent", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_predicted_paths_match_the_reference_to_the_bit(dim, bent, seed):
    args = random_paths_case(np.random.default_rng(seed), dim, bent)
    got = predicted_paths(*args)
    assert got.flags.c_contiguous and got.shape == (args[1].shape[0], 65, dim)
    np.testing.assert_array_equal(got, reference_paths(*args))


def test_predicted_paths_match_the_reference_on_a_tiny_or_zero_bend():
    h = np.array([1.0, 0.0, 0.0])
    U = candidate_directions(3, 12)
    left = np.array([0.0, 1.0, 0.0])
    for bend in ((left, 0.0), (left, 1e-12), (left, 0.05)):
        for delay in (0.0, 2.5):
            args = (h, U, 7.0, 30.0, delay, 40, bend)
            np.testing.assert_array_equal(predicted_paths(*args), reference_paths(*args))


def random_costs_case(rng, dim, M, per_point):
    """path_costs arguments on reach65 paths, with M coordinates scattered around them
    (some within contact, a few virtual: clearance 0)."""
    h, U, R, horizon, delay, S, bend = random_paths_case(rng, dim, True)
    paths = predicted_paths(h, U, R, horizon, delay, S, bend)
    x = rng.uniform(-50.0, 50.0, dim)
    goal = x + unit(rng.normal(size=dim)) * rng.uniform(30.0, 300.0)
    on_path = paths[rng.integers(0, len(U), M), rng.integers(0, S, M)]
    points = on_path + rng.normal(size=(M, dim)) * rng.uniform(0.2, 6.0, (M, 1))
    kw = dict(goal_weight=float(rng.uniform(10.0, 1e4)), w_d=1.0, min_distance=0.01,
              weight=rng.uniform(0.0, 200.0, M) if per_point else 120.0, body_radius=0.5,
              clearance=np.where(rng.random(M) < 0.2, 0.0, 4.0) if per_point else 4.0,
              barrier=10.0, inertia=2.0, vertical_cost=3.0, previous=U[5], field=U[-1],
              heading=h)
    return (paths, U, points, x, goal), kw


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("truncate", [False, True])
@pytest.mark.parametrize("M", [0, 1, 2, 9, 40, 64])
@pytest.mark.parametrize("per_point", [False, True])
@pytest.mark.parametrize("compiled", [False, True])
def test_path_costs_match_the_reference(dim, truncate, M, per_point, compiled):
    if compiled:
        pytest.importorskip("numba")
    for seed in range(3):
        args, kw = random_costs_case(np.random.default_rng([seed, M, dim]), dim, M, per_point)
        want = reference_costs(*args, **kw, truncate=truncate)
        got = path_costs(*args, **kw, truncate=truncate, compiled=compiled)
        if compiled and not blas_fuses(dim):  # pragma: no cover - another BLAS
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        else:
            np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("dim", [2, 3])
def test_compiled_costs_of_a_large_memory_agree_to_rounding(dim):
    # (beyond 195 coordinates OpenBLAS rounds some columns of its product unfused)
    pytest.importorskip("numba")
    args, kw = random_costs_case(np.random.default_rng(dim), dim, 213, True)
    np.testing.assert_allclose(path_costs(*args, **kw, truncate=True, compiled=True),
                               reference_costs(*args, **kw, truncate=True), rtol=1e-12)


@pytest.mark.parametrize("chunk", [1, 7, 200, 5000])
@pytest.mark.parametrize("samples", [1, 2, 65])
def test_path_costs_in_chunks_match_the_reference(monkeypatch, chunk, samples):
    # pieces of one path (a single sample in the last piece: joined to the one before)
    monkeypatch.setattr(reachable, "CHUNK_PAIRS", chunk)
    rng = np.random.default_rng(samples)
    h = np.array([1.0, 0.0, 0.0])
    U = candidate_directions(3, 36)[:37]
    paths = predicted_paths(h, U, 10.0, 40.0, 1.0, samples)
    points = rng.uniform(-30.0, 30.0, (25, 3))
    x, goal = np.zeros(3), np.array([100.0, 0.0, 0.0])
    kw = dict(COSTS, weight=rng.uniform(1.0, 50.0, 25), truncate=True)
    np.testing.assert_array_equal(path_costs(paths, U, points, x, goal, **kw),
                                  reference_costs(paths, U, points, x, goal, **kw))
    spans = reachable._chunks(len(U), samples, 25)
    assert spans[0][0] == 0 and spans[-1][1] == len(U)
    assert all((k1 - k0) * samples >= 2 for k0, k1 in spans)


@pytest.mark.parametrize("compiled", [False, True])
def test_closest_approach_propagates_nan_as_numpy_minima_do(compiled):
    if compiled:
        pytest.importorskip("numba")
    rng = np.random.default_rng(4)
    paths = predicted_paths(np.array([1.0, 0.0]), candidate_directions(2, 8), 5.0, 20.0)
    K, S, _ = paths.shape
    for where in ("sample", "point"):
        points = rng.uniform(-10.0, 10.0, (6, 2))
        bad = paths.copy()
        if where == "sample":
            bad[3, 5, 1] = np.nan
        else:
            points[2, 0] = np.nan
        r2 = np.einsum("md,md->m", points, points)
        flat = bad.reshape(K * S, 2)
        d2 = flat @ points.T
        d2 *= -2.0
        d2 += np.einsum("nd,nd->n", flat, flat)[:, None]
        d2 += r2[None, :]
        d2 = d2.reshape(K, S, -1)
        closest2, hit = reachable._closest_approach(bad, points, r2, 30.0, compiled)
        np.testing.assert_array_equal(closest2, d2.min(axis=1))
        np.testing.assert_array_equal(hit, d2.min(axis=2) < 30.0)
        if where == "sample":  # that path's minima are NaN, its sample has no contact
            assert np.isnan(closest2[3]).all() and not hit[3, 5] and hit.any()
        else:
            assert np.isnan(closest2[:, 2]).all() and not hit.any()


# -- branch and bound (best_path): the same choice as argmin(path_costs) ------------------


def bnb(args, kw, compiled, **extra):
    """(index, bounds, scored) of reachable._branch_and_bound and path_costs' costs."""
    full = dict(dict(field=None, heading=None, truncate=False), **kw)
    got = reachable._branch_and_bound(*args, **full, compiled=compiled, **extra)
    return got, path_costs(*args, **full, compiled=compiled)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("truncate", [False, True])
@pytest.mark.parametrize("M", [1, 2, 9, 40, 213])
@pytest.mark.parametrize("compiled", [False, True])
def test_best_path_is_the_argmin_of_path_costs_and_bounds_never_exceed_them(
        dim, truncate, M, compiled):
    if compiled:
        pytest.importorskip("numba")
    for seed in range(4):
        args, kw = random_costs_case(np.random.default_rng([seed, M, dim, 14]), dim, M,
                                     seed % 2 == 1)
        kw["truncate"] = truncate
        for second in (True, False):
            (i, bound, scored), cost = bnb(args, kw, compiled, second_bound=second)
            assert i == int(np.argmin(cost))
            assert (bound <= cost).all()  # the bound of each path, as computed
            assert scored[i] and not (bound[~scored] <= cost[i]).any()
        assert reachable.best_path(*args, **kw, compiled=compiled) == int(np.argmin(cost))


def test_best_path_scores_few_paths_in_a_forest():
    # a bound of -inf would score all 181 paths: the bounds must prune
    rng = np.random.default_rng(5)
    h, U, R, horizon, delay, S, bend = random_paths_case(rng, 3, False)
    paths = predicted_paths(h, U, R, horizon, delay, S, bend)
    x, goal = np.zeros(3), h * 300.0
    trees = rng.uniform([10.0, -40.0, -10.0], [60.0, 40.0, 10.0], (60, 3))
    kw = dict(COSTS, weight=40.0, inertia=6.0, vertical_cost=9.0, previous=h, field=h,
              heading=h, truncate=True)
    for compiled in (False, True):
        if compiled and not reachable.jit.enabled():
            continue
        (i, bound, scored), cost = bnb((paths, U, trees, x, goal), kw, compiled)
        assert i == int(np.argmin(cost))
        assert 1 <= scored.sum() <= len(U) // 6


def test_best_path_counts_the_vehicle_distance_of_a_path_in_contact_at_once():
    # truncate: a path in contact at its first sample earns eq. 2 at the vehicle, nearer
    # the destination (0.5 m behind) than any sample of any path (2 m apart); a bound
    # taken over the samples alone would exceed that path's cost and prune the winner
    U = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, -1.0], [0.0, 1.0]])  # the last: blocked
    paths = np.arange(1, 21)[None, :, None] * 2.0 * U[:, None, :]  # straight, (4, 20, 2)
    x, goal = np.zeros(2), np.array([0.0, -0.5])
    points = np.array([[0.0, 2.0], [50.0, 50.0]])  # on the first sample of the last path
    kw = dict(COSTS, goal_weight=1e4, weight=1e-6, barrier=0.0, clearance=0.0,
              truncate=True)
    for compiled in (False, True):
        if compiled and not reachable.jit.enabled():
            continue
        (i, bound, scored), cost = bnb((paths, U, points, x, goal), kw, compiled)
        assert i == int(np.argmin(cost)) == 3  # the contact path wins (no progress lost)
        samples_only = -1e4 / np.sqrt(((paths[3] - goal) ** 2).sum(1).min())
        assert cost[2] < samples_only  # ...which a bound over the samples would prune
        assert bound[3] <= cost[3]


def test_best_path_breaks_ties_as_argmin_does():
    # equal costs (duplicated candidates, their bounds equal the costs): the first wins
    h = np.array([1.0, 0.0])
    U = candidate_directions(2, 12)
    U = np.vstack([U[6:], U[1], U[:6], U[1], U[11]])  # U[1] twice; U[11] twice
    paths = predicted_paths(h, U, 5.0, 20.0)
    x, goal = np.zeros(2), np.array([0.0, 100.0])  # +y: U[3] best, U[1] and U[5] next
    kw = dict(COSTS, weight=5.0)
    for pts in (np.array([[0.0, 10.0], [0.0, 11.0]]), np.array([[30.0, 30.0]] * 2)):
        (i, bound, scored), cost = bnb((paths, U, pts, x, goal), kw, False)
        assert i == int(np.argmin(cost))
    # an exact tie between a scored and an unscored path with the lower index
    paths2 = np.stack([paths[0], paths[0]])
    (i, _, scored), cost = bnb((paths2, U[:2], pts, x, goal), kw, False)
    assert cost[0] == cost[1] and i == 0 and scored.all()


@pytest.mark.parametrize("compiled", [False, True])
def test_a_bound_equal_to_the_best_cost_is_scored(monkeypatch, compiled):
    # two paths of the same samples in another order: the same cost (bit for bit), but
    # the second's subsampled bound is lower (its samples nearest the points are not
    # among every 8th), so it is scored first; the first path's bound equals the best
    # cost found: it must be scored too, and win the tie (the first index, as argmin)
    if compiled:
        pytest.importorskip("numba")
    monkeypatch.setattr(reachable, "FIRST_SCORED", 1)
    monkeypatch.setattr(reachable, "BATCH_SCORED", 1)
    line = np.column_stack([np.arange(1.0, 21.0), np.zeros(20)])
    perm = np.arange(20)
    perm[[0, 1, 2, 16]] = [1, 0, 16, 2]
    paths = np.stack([line, line[perm]])
    U = np.array([[1.0, 0.0], [1.0, 0.0]])
    points = np.array([[1.0, 3.0], [17.0, 3.0]])  # nearest samples 0 and 16 of the first
    kw = dict(COSTS, weight=50.0, clearance=4.0, barrier=10.0)
    (i, bound, scored), cost = bnb((paths, U, points, np.zeros(2), np.array([10.0, -50.0])),
                                   kw, compiled)
    assert cost[0] == cost[1] and bound[1] < bound[0] <= cost[0]
    if not compiled:  # (the compiled bound is lowered by its rounding margin)
        assert bound[0] == cost[0]
    assert i == 0 and scored.all()


def test_best_path_falls_back_to_all_costs_without_its_premises():
    args, kw = random_costs_case(np.random.default_rng(8), 3, 20, True)
    kw["weight"] = kw["weight"] - 50.0  # negative weights: obstacle terms can lower costs
    (i, bound, scored), cost = bnb(args, kw, False)
    assert scored.all() and i == int(np.argmin(cost))
    np.testing.assert_array_equal(bound, cost)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("bent", [False, True])
def test_compiled_path_geometry_gives_the_bits_of_predicted_paths(dim, bent):
    pytest.importorskip("numba")
    from apfnav.control import jit_reachable

    assert jit_reachable.matches_numpy()
    for seed in range(3):
        h, U, R, horizon, delay, S, bend = random_paths_case(
            np.random.default_rng([seed, dim]), dim, bent)
        want = predicted_paths(h, U, R, horizon, delay, S, bend)
        h0, e2, theta, _, s, arc, lag0, lag = reachable._path_factors(
            h, U, R, horizon, delay, S, bend)
        offset = np.arange(dim) * 17.0 - 40.0
        paths, goal2, p2 = jit_reachable.path_geometry(R, h0, e2, U, theta, s, arc, lag0,
                                                       lag, offset)
        np.testing.assert_array_equal(paths, want)
        rel = want + offset
        np.testing.assert_array_equal(goal2, np.einsum("ksd,ksd->ks", rel, rel))
        flat = want.reshape(-1, dim)
        np.testing.assert_array_equal(p2, np.einsum("nd,nd->n", flat, flat))


def test_compiled_bound_terms_never_exceed_numpys_sums():
    pytest.importorskip("numba")
    from apfnav.control import jit_reachable

    rng = np.random.default_rng(21)
    for M in (2, 7, 64, 300):
        (paths, U, points, x, goal), kw = random_costs_case(rng, 3, M, True)
        K, S, D = paths.shape
        flat = paths.reshape(K * S, D)
        p2 = np.einsum("nd,nd->n", flat, flat)
        r2 = np.einsum("md,md->m", points, points)
        need = np.minimum(kw["clearance"], np.sqrt(r2))
        for stride in (1, 8):
            a, e = jit_reachable.bound_terms(flat, S, stride, np.ascontiguousarray(points.T),
                                             p2, r2, kw["weight"], need, 0.5)
            c2, _ = reachable._closest_approach(paths, points, r2, None, True)
            closest = np.sqrt(np.maximum(c2, 0.0))
            a_np = (kw["weight"] / np.maximum(closest - 0.5, 0.1)).sum(1)
            short = np.maximum(need[None, :] - closest, 0.0)
            e_np = np.einsum("km,km->k", short, short)
            assert (a <= a_np).all() and (e <= e_np).all()
            if stride == 1:  # every sample: the same terms, lowered by rounding only
                np.testing.assert_allclose(a, a_np, rtol=1e-11)
                np.testing.assert_allclose(e, e_np, rtol=1e-11, atol=1e-300)


@pytest.mark.parametrize("jit_on", [False, True])
def test_the_controller_chooses_the_argmin_of_path_costs(monkeypatch, jit_on):
    # every scored step of a closed loop: the pruned choice is path_costs' argmin
    if jit_on:
        pytest.importorskip("numba")
    from apfnav.control import jit

    seen = []
    real = reachable._branch_and_bound

    def spy(paths, U, off, x, dest, **kw):
        out = real(paths, U, off, x, dest, **kw)
        kw.pop("norms")
        if kw["compiled"] and jit.enabled():  # the compiled geometry: predicted_paths' bits
            assert np.isfinite(paths).all()
        cost = path_costs(paths, U, off, x, dest, **kw)
        seen.append(out[0] == int(np.argmin(cost)))
        return out

    monkeypatch.setattr(reachable, "_branch_and_bound", spy)
    jit.set_enabled(jit_on)
    try:
        simulate("horizontal-3d", "potential", record_hits=False,
                 overrides={"descent": "reachable", "body_radius": 0.5,
                            "reach_truncate": True, "reach_carry_turn": True})
    finally:
        jit.set_enabled(None)
    assert len(seen) > 50 and all(seen)


@pytest.mark.parametrize("truncate", [False, True])
def test_compiled_scores_are_numpys_costs_within_their_stated_error(truncate):
    pytest.importorskip("numba")
    from apfnav.control import jit_reachable

    rng = np.random.default_rng(22)
    for M in (2, 9, 64, 300):
        args, kw = random_costs_case(rng, 3, M, True)
        paths, U, points, x, goal = args
        K, S, D = paths.shape
        want = path_costs(*args, **kw, truncate=truncate, compiled=True)
        flat = paths.reshape(K * S, D)
        rel = paths + (x - goal)
        r2 = np.einsum("md,md->m", points, points)
        meet = kw["body_radius"] + MAX_SPACING
        extra = np.vstack(reachable._candidate_terms(U, kw["w_d"], kw["inertia"],
                                                     kw["vertical_cost"], kw["previous"],
                                                     kw["field"], kw["heading"]))
        rows = np.arange(K)
        cost, err = jit_reachable.score_rows(
            flat, S, rows, np.ascontiguousarray(points.T), np.einsum("nd,nd->n", flat, flat),
            r2, kw["weight"], np.minimum(kw["clearance"], np.sqrt(r2)), kw["body_radius"],
            kw["barrier"] * kw["w_d"], meet * meet if truncate else None,
            float(np.linalg.norm(x - goal)), np.einsum("ksd,ksd->ks", rel, rel),
            kw["goal_weight"], kw["min_distance"], extra)
        assert (np.abs(cost - want) <= err).all()
        assert (err < 1e-9 * np.abs(want)).all()  # tight: near ties alone need numpy
