"""The escape options (``escape_scale``, ``escape_weights``): ``"goal"`` (the default
scale) and ``"both"`` keep the obstacles' push in charge near an obstacle; ``"unit"`` is
the escape of apfnav 0.1."""

from __future__ import annotations

import numpy as np
import pytest

from apfnav import AvoidanceController, ControllerConfig
from apfnav.control.escape import escape_direction
from apfnav.errors import ConfigError
from apfnav.scenarios import load_scenario
from apfnav.sim.simulate import simulate

from test_controller import check_controller  # isort: skip

SIDE = np.array([0.0, 1.0])
PULL = np.array([0.1, 0.0])  # lowered pull (goal_factor 0.1): full pull 1


def test_defaults_weigh_the_side_bias_against_the_goal_pull():
    c = ControllerConfig()
    assert (c.escape_scale, c.escape_weights) == ("goal", "goal")


@pytest.mark.parametrize("name", ["escape_scale", "escape_weights"])
def test_bad_values_raise_naming_the_field(name):
    with pytest.raises(ConfigError, match=name):
        ControllerConfig(**{name: "sideways"})


def test_unit_scale_lets_the_side_bias_override_a_near_obstacle():
    # a coordinate just to the left pushes right (-y) 100 times harder than the goal pulls
    field = PULL + np.array([0.0, -100.0])
    d = escape_direction(field, SIDE, 1.0, "unit", PULL, 0.1)
    assert d[1] == pytest.approx(0.0, abs=1e-2)  # the side bias cancels the push
    d = escape_direction(field, SIDE, 1.0, "goal", PULL, 0.1)
    assert d[1] < -50.0  # the push wins: away from the obstacle


def test_far_from_obstacles_both_scales_turn_aside():
    field = PULL + np.array([0.0, 0.001])
    u = escape_direction(field, SIDE, 1.0, "unit", PULL, 0.1)
    g = escape_direction(field, SIDE, 1.0, "goal", PULL, 0.1)
    assert u / np.linalg.norm(u) == pytest.approx(np.array([1.0, 1.0]) / np.sqrt(2.0), abs=1e-2)
    # the lowered pull is a tenth of the full one: mostly sideways, still goal-ward
    assert g[1] > 5.0 * g[0] > 0.0


def test_goal_scale_without_a_pull_falls_back_to_the_unit_scale():
    field = np.array([0.0, -3.0])
    for zero, factor in ((np.zeros(2), 0.1), (PULL, 0.0)):
        assert np.allclose(escape_direction(field, SIDE, 1.0, "goal", zero, factor),
                           escape_direction(field, SIDE, 1.0, "unit", zero, factor))


@pytest.mark.parametrize("dim", [2, 3])
def test_contract_with_the_escape_options(dim):
    cfg = ControllerConfig(escape_scale="goal", escape_weights="both")
    check_controller(AvoidanceController(cfg, [20.0] * dim), dim)


def test_both_weights_count_what_the_escape_runs_into():
    """In an escape the vehicle moves away from the destination: with ``"goal"`` a
    coordinate on its way (behind, seen from the destination) weighs at most
    ``behind_factor`` of one ahead; with ``"both"`` it weighs as if ahead."""
    cfg = ControllerConfig(sensor_range=8.0, escape_weights="both")
    ctrl = AvoidanceController(cfg, [20.0, 0.0])
    on_the_way = np.array([[-2.0, 0.0]])  # behind the vehicle, seen from the goal
    dist = np.array([2.0])

    class State:
        velocity = np.array([-1.0, 0.0])  # moving away from the destination

    x, ahead = np.zeros(2), np.array([1.0, 0.0])
    ctrl.memory.add(on_the_way, 0.0, x, ctrl.destination)
    # escaping, with the direction of motion (the state's velocity) weighed too
    both = ctrl.obstacles.update(ctrl.memory, x, ctrl.destination, ahead, ahead, 20.0, True,
                                 State.velocity)
    w_motion = float(both.weights[0])
    from apfnav.control.weights import obstacle_weights

    p = ctrl.config.resolved()
    w_goal = obstacle_weights(
        on_the_way, dist, ahead, ahead, base=p.w_o * p.reaction_distance**2,
        behind_factor=p.behind_factor, influence=p.influence_distance,
        path_halfwidth=p.path_halfwidth, approach_gain=p.approach_gain,
        approach_distance=p.approach_distance, min_distance=p.min_distance)
    assert w_motion > 4.0 * w_goal[0]


@pytest.mark.slow
def test_goal_scale_cuts_collisions_in_a_clutter_world_that_defeats_the_unit_scale():
    """random_circles seed 1000098 (clutter-2d): the escape of apfnav 0.1 drives the robot
    into a circle beside it; the default (and the options together) do not collide."""
    from apfnav.scenarios.generators import generate

    s = generate("random_circles", 1_000_098)
    assert simulate(s, "potential", overrides={"escape_scale": "unit"}).outcome == "collided"
    assert simulate(s, "potential").outcome != "collided"
    opts = {"escape_scale": "goal", "escape_weights": "both"}
    assert simulate(s, "potential", overrides=opts).outcome != "collided"


def test_goal_scale_keeps_the_robot_off_a_corridor_wall():
    """corridor_2d seed 2000011 (traps): in front of a baffle the unit-scale escape turns
    the robot into the corridor's wall; the default escape passes the baffle. Measured
    with the generic ``approach_gain`` and ``escape_growth`` (the set the example was found
    with): with the point robot's set of ``deadlock-2d`` since #5 the unit-scale escape
    does not collide here."""
    from apfnav.scenarios.generators import generate

    s = generate("corridor_2d", 2_000_011)
    generic = {"approach_gain": ControllerConfig.approach_gain,
               "escape_growth": ControllerConfig.escape_growth}
    unit = simulate(s, "potential", overrides={**generic, "escape_scale": "unit"})
    assert unit.outcome == "collided"
    res = simulate(s, "potential", overrides=generic)
    assert res.outcome == "arrived" and res.metrics["escapes"] >= 1


def test_paper_deadlock_scenario_still_escapes_with_the_options():
    s = load_scenario("deadlock-2d")
    res = simulate(s, "potential", overrides={"escape_scale": "goal", "escape_weights": "both"})
    assert res.outcome == "arrived" and res.metrics["escapes"] >= 1
