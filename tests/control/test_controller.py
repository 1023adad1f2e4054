"""Tests of the controllers: contract, bad input, properties, closed loop (ideal robot)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import apfnav
from apfnav import AvoidanceController, Command, ControllerConfig, PlainPotential
from apfnav.errors import InputError
from ideal_loop import circle_points, run_ideal, sphere_points

# every test runs with the numpy code and with the compiled kernels (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("kernel_backend")

CONTROLLERS = [AvoidanceController, PlainPotential]
CFG = ControllerConfig(sensor_range=8.0)


def check_controller(ctrl, dimension):
    """The controller contract (run over every controller)."""
    x = np.zeros(dimension)
    for k, det in enumerate([None, np.empty((0, dimension)), np.ones((3, dimension)) * 4]):
        c = ctrl.step(x, det, 0.1 * k)
        assert isinstance(c, Command)
        assert c.direction.shape == (dimension,)
        assert np.isfinite(c.direction).all()
        assert np.linalg.norm(c.direction) == pytest.approx(1.0)
        assert c.mode in ("track", "escape")
        assert np.isfinite(c.w_d) and c.memory_size >= 0
        assert 0 < c.speed <= 1
    ctrl.reset()


@pytest.mark.parametrize("cls", CONTROLLERS)
@pytest.mark.parametrize("dim", [2, 3])
def test_contract(cls, dim):
    check_controller(cls(CFG, np.full(dim, 20.0)), dim)


def test_contract_sequential_baseline():
    from apfnav.baselines import SequentialOperation

    ctrl = SequentialOperation(None, np.full(3, 20.0))
    x = np.zeros(3)
    for k, det in enumerate([None, np.empty((0, 3)), np.array([[5.0, 5.0, 5.0]])]):
        c = ctrl.step(x, det, 0.1 * k)
        assert isinstance(c, Command) and c.direction.shape == (3,)
        assert np.linalg.norm(c.direction) == pytest.approx(1.0)


def test_public_names_exported():
    for name in ("AvoidanceController", "PlainPotential", "ControllerConfig", "Command"):
        assert hasattr(apfnav, name)


@pytest.mark.parametrize("cls", CONTROLLERS)
def test_bad_input_raises_value_error_naming_the_argument(cls):
    ctrl = cls(CFG, [10.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="position"):
        ctrl.step([np.nan, 0, 0], None, 0.0)
    with pytest.raises(ValueError, match=r"position: expected shape \(3,\)"):
        ctrl.step([0, 0], None, 0.0)
    with pytest.raises(ValueError, match=r"detections: expected shape \(N, 3\)"):
        ctrl.step([0, 0, 0], np.zeros((4, 2)), 0.0)
    with pytest.raises(ValueError, match="destination"):
        cls(CFG, [np.inf, 0.0])
    with pytest.raises(ValueError, match="destination"):
        cls(CFG, [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(InputError, match="config"):
        cls({"w_o": 1.0}, [1.0, 2.0])


@pytest.mark.parametrize("cls", CONTROLLERS)
def test_nan_rows_in_detections_are_dropped(cls):
    det = np.array([[5.0, 0.0], [np.nan, 1.0], [np.inf, 0.0]])
    a = cls(CFG, [20.0, 0.0]).step([0.0, 0.0], det, 0.0)
    b = cls(CFG, [20.0, 0.0]).step([0.0, 0.0], det[:1], 0.0)
    np.testing.assert_array_equal(a.direction, b.direction)
    assert a.memory_size == 1


@pytest.mark.parametrize("cls", CONTROLLERS)
@pytest.mark.parametrize("dim", [2, 3])
def test_direction_finite_on_obstacle_and_on_destination(cls, dim):
    dest = np.full(dim, 5.0)
    ctrl = cls(CFG, dest)
    c = ctrl.step(np.zeros(dim), np.zeros((1, dim)), 0.0)  # exactly on a detection
    assert np.isfinite(c.direction).all() and np.linalg.norm(c.direction) == pytest.approx(1)
    c = ctrl.step(dest, dest[None, :], 0.1)  # on the destination and on a detection
    assert np.isfinite(c.direction).all() and np.linalg.norm(c.direction) == pytest.approx(1)
    fresh = cls(CFG, dest).step(dest, None, 0.0)  # first step, on the destination
    assert np.isfinite(fresh.direction).all()


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=150, deadline=None)
@given(
    dim=st.sampled_from([2, 3]),
    data=st.data(),
)
def test_direction_always_finite_unit_vector(dim, data):
    dest = data.draw(arrays(float, dim, elements=finite))
    n_steps = data.draw(st.integers(1, 5))
    ctrl = AvoidanceController(CFG, dest) if data.draw(st.booleans()) else PlainPotential(CFG, dest)
    for k in range(n_steps):
        x = data.draw(arrays(float, dim, elements=finite))
        n = data.draw(st.integers(0, 6))
        det = data.draw(arrays(float, (n, dim), elements=finite))
        c = ctrl.step(x, det, 0.1 * k)
        assert np.isfinite(c.direction).all()
        assert math.isclose(float(np.linalg.norm(c.direction)), 1.0, rel_tol=1e-9)


def test_same_inputs_same_outputs():
    rng = np.random.default_rng(5)
    seq = [(rng.uniform(-5, 5, 3), rng.uniform(-20, 20, (8, 3))) for _ in range(50)]
    outs = []
    for _ in range(2):
        ctrl = AvoidanceController(CFG, [30.0, 0, 0])
        outs.append(np.array([ctrl.step(x, d, 0.1 * k).direction for k, (x, d) in enumerate(seq)]))
    np.testing.assert_array_equal(outs[0], outs[1])


def test_reset_forgets_memory():
    ctrl = AvoidanceController(CFG, [30.0, 0.0])
    ctrl.step([0.0, 0.0], np.array([[3.0, 0.0]]), 0.0)
    assert len(ctrl.memory) == 1
    ctrl.reset()
    assert len(ctrl.memory) == 0 and ctrl.escapes == 0


# -- closed loop with the ideal robot ---------------------------------------------------
SYMMETRIC = {
    "2d-on-line": ([0, 0], [40, 0], circle_points([20, 0], 3)),
    "2d-pair": ([0, 0], [40, 0], np.vstack([circle_points([20, 2.5], 1.5),
                                            circle_points([20, -2.5], 1.5)])),
    "3d-on-line": ([0, 0, 0], [40, 0, 0], sphere_points([20, 0, 0], 3)),
    "3d-pair": ([0, 0, 0], [40, 0, 0], np.vstack([sphere_points([20, 2.5, 0], 1.5),
                                                  sphere_points([20, -2.5, 0], 1.5)])),
}


@pytest.mark.parametrize("case", sorted(SYMMETRIC))
def test_symmetric_deadlock_plain_stalls_avoidance_arrives(case):
    start, goal, pts = SYMMETRIC[case]
    # 100 s is 2.5x the straight-line time at 1 m/s
    plain = run_ideal(PlainPotential(CFG, goal), start, goal, pts, duration=100.0)
    assert not plain.reached and not plain.collided
    assert np.linalg.norm(plain.path[-1] - goal) > 20.0  # stalled in front of the obstacle
    ours = run_ideal(AvoidanceController(CFG, goal), start, goal, pts, duration=100.0)
    assert ours.reached and not ours.collided
    assert ours.commands[-1].escapes >= 1
    assert any(c.mode == "escape" for c in ours.commands)
    # it passed around, not through: clearance from every obstacle point
    clearance = np.linalg.norm(ours.path[:, None, :] - pts[None], axis=2).min()
    assert clearance > 0.5


def test_symmetric_escape_is_deterministic():
    start, goal, pts = SYMMETRIC["2d-on-line"]
    a = run_ideal(AvoidanceController(CFG, goal), start, goal, pts, duration=100.0)
    b = run_ideal(AvoidanceController(CFG, goal), start, goal, pts, duration=100.0)
    np.testing.assert_array_equal(a.path, b.path)
    assert a.path[:, 1].max() > 1.0  # the default side is left (+y) of the goal direction


@pytest.mark.parametrize("cls", CONTROLLERS)
@pytest.mark.parametrize("goal", [[30.0, 0.0], [10.0, -20.0, 5.0]])
def test_no_obstacles_straight_to_goal(cls, goal):
    goal = np.array(goal)
    start = np.zeros(goal.shape[0])
    res = run_ideal(cls(CFG, goal), start, goal, np.empty((0, goal.shape[0])))
    assert res.reached
    u = goal / np.linalg.norm(goal)
    lateral = res.path - (res.path @ u)[:, None] * u
    assert np.abs(lateral).max() < 1e-9
    assert res.time == pytest.approx(np.linalg.norm(goal) - 1.0, abs=0.11)


@pytest.mark.parametrize("distance", [10.0, 1000.0])
def test_one_parameter_set_for_near_and_far_goals(distance):
    """The same default config passes an obstacle 5 m ahead whatever the goal distance."""
    goal = np.array([distance, 0.0])
    pts = circle_points([5.0, 0.3], 1.0)
    res = run_ideal(AvoidanceController(CFG, goal), [0.0, 0.0], goal, pts,
                    duration=distance * 1.5 + 50)
    assert res.reached and not res.collided
    clearance = np.linalg.norm(res.path[:, None, :] - pts[None], axis=2).min()
    assert 0.5 < clearance < 4.0
    detour = np.linalg.norm(np.diff(res.path, axis=0), axis=1).sum() - (distance - 1.0)
    assert detour < 10.0


def test_without_goal_schedule_a_far_goal_is_too_weak():
    """Eq. 2 with a fixed w_d: at 1000 m the pull is ~1e-4 of the near one, and the same
    obstacle weights then push the robot far off its path (what the schedule prevents)."""
    goal = np.array([1000.0, 0.0])
    pts = circle_points([5.0, 0.3], 1.0)
    fixed = ControllerConfig(sensor_range=8.0, adapt_goal_weight=False)
    a = AvoidanceController(fixed, goal).step([0.0, 0.0], pts[np.linalg.norm(pts, axis=1) < 8], 0)
    b = AvoidanceController(CFG, goal).step([0.0, 0.0], pts[np.linalg.norm(pts, axis=1) < 8], 0)
    assert a.direction[0] < 0 < b.direction[0]  # fixed: pushed back; scheduled: goes on


@pytest.mark.parametrize("cls", CONTROLLERS)
def test_time_must_be_finite_and_not_go_backwards(cls):
    ctrl = cls(CFG, [10.0, 0.0])
    ctrl.step([0.0, 0.0], None, 1.0)
    for bad, pattern in ((float("nan"), "finite"), (None, "number"), ("1", "number"),
                         (0.5, "previous step")):
        with pytest.raises(InputError, match=rf"^t: expected.*{pattern}"):
            ctrl.step([0.0, 0.0], None, bad)
    ctrl.reset()
    ctrl.step([0.0, 0.0], None, 0.0)  # a new approach may start again at 0


@pytest.mark.parametrize("dim", [2, 3])
def test_a_coordinate_counts_once_confirmed(dim):
    goal = np.zeros(dim)
    goal[0] = 100.0
    echo = np.zeros((1, dim))
    echo[0, :2] = (6.0, 1.0)  # ahead, to the left: pushes right (-y)
    cfg = ControllerConfig(sensor_range=20.0, confirm_hits=3)
    ctrl = AvoidanceController(cfg, goal)
    x = np.zeros(dim)
    first = ctrl.step(x, echo, 0.0)
    assert first.memory_size == 1
    assert first.direction[1] == 0.0  # stored, but not in the field yet: straight on
    assert ctrl.step(x, np.empty((0, dim)), 0.1).direction[1] == 0.0  # a single echo
    assert ctrl.step(x, echo, 0.2).direction[1] == 0.0  # seen twice
    assert ctrl.step(x, echo, 0.3).direction[1] < -0.01  # three times: it pushes
    plain = AvoidanceController(ControllerConfig(sensor_range=20.0), goal)
    assert plain.step(x, echo, 0.0).direction[1] < -0.01  # the paper: at once


def test_an_escape_that_ends_unpins_what_the_sensor_saw():
    start, goal, pts = SYMMETRIC["2d-on-line"]
    ctrl = AvoidanceController(CFG, goal)
    step, seen = ctrl.step, []

    def watched(*args, **kwargs):
        cmd = step(*args, **kwargs)
        mem = ctrl.memory
        seen.append((cmd.mode, int((mem.pinned & ~mem.virtual).sum())))
        return cmd

    ctrl.step = watched
    out = run_ideal(ctrl, start, goal, pts, duration=100.0)
    assert out.reached and out.commands[-1].escapes >= 1
    ends = [k for k in range(1, len(seen)) if seen[k - 1][0] == "escape" and seen[k][0] == "track"]
    assert ends
    assert max(n for mode, n in seen if mode == "escape") > 0  # pinned during the escape
    assert all(seen[k][1] == 0 for k in ends)  # unpinned as it ends


def test_an_unconfirmed_echo_does_not_start_an_escape():
    goal = np.array([100.0, 0.0])
    cfg = ControllerConfig(sensor_range=20.0, confirm_hits=3)
    ctrl = AvoidanceController(cfg, goal)
    x = np.zeros(2)
    ctrl.step(x, np.array([[6.0, 1.0]]), 0.0)  # one echo, never seen again
    for k in range(1, 200):  # held still: the progress window would call it a deadlock
        cmd = ctrl.step(x, np.empty((0, 2)), 0.1 * k)
    assert cmd.escapes == 0 and cmd.mode == "track"
    np.testing.assert_array_equal(cmd.direction, [1.0, 0.0])
    seen = AvoidanceController(cfg, goal)
    for k in range(200):  # the same point seen every step: confirmed, a real obstacle
        cmd = seen.step(x, np.array([[6.0, 1.0]]), 0.1 * k)
    assert cmd.escapes >= 1


def test_at_the_destination_nothing_is_behind_and_nothing_is_forgotten():
    # a vehicle on its destination (closer than 1e-12 m, not exactly on it) has no "ahead":
    # the forget rule (behind and farther than forget_distance) must not drop anything,
    # with the numpy code and the compiled kernels alike
    goal = np.array([10.0, 0.0])
    ctrl = AvoidanceController(CFG, goal)
    ahead = np.array([[6.0, 3.0], [6.0, -3.0], [3.0, 3.0]])  # ahead of the start, and
    ctrl.step(np.zeros(2), ahead, 0.0)  # beyond forget_distance (4 m) from the goal
    assert len(ctrl.memory) == 3
    for k, eps in enumerate((1e-13, -1e-13, 0.0)):
        ctrl.step(goal + np.array([eps, 0.0]), None, 0.1 * (k + 1))
        assert len(ctrl.memory) == 3, eps
