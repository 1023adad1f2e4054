"""The potential-method baseline policy drives, world for world, the run the simulator
makes: the same outcome, time and final position as ``apfnav.simulate`` with the same
world and seed (here with a noisy sensor, so the seeds matter, and all three outcomes)."""

from __future__ import annotations

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import apfnav  # noqa: E402
from apfnav.envs import AvoidEnv, PotentialPolicy  # noqa: E402
from apfnav.errors import ConfigError  # noqa: E402

# 12 small 2D clutter worlds with range noise: with sensor seed 3 the potential controller
# arrives in some, times out in some (dense clutter) and collides in the last.
NOISY = {"distance": 20.0, "density": 0.05, "noise_std": 0.3}
SIM_SEED = 3


def _drive(env, policy, options):
    obs, info = env.reset(seed=0, options=options)
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs, info))
        if terminated or truncated:
            return info


def _compare(env, policy, controller):
    outcomes = []
    for world_seed in env.source.seeds:
        info = _drive(env, policy, {"world_seed": world_seed, "sim_seed": SIM_SEED})
        res = apfnav.simulate(env.scenario, controller, SIM_SEED, record_hits=False)
        assert info["outcome"] == res.outcome, world_seed
        assert info["t"] == float(res.trajectory.t[-1]), world_seed
        np.testing.assert_array_equal(env.state.position, res.trajectory.position[-1])
        assert info["path_length_m"] == pytest.approx(res.metrics["path_length_m"], rel=1e-12)
        assert info["energy_index"] == pytest.approx(res.metrics["energy_index"], rel=1e-9)
        outcomes.append(info["outcome"])
    return outcomes


def test_potential_policy_matches_simulate_world_for_world():
    env = gymnasium.make("apfnav/Avoid-v0", generator="random_circles", seeds=range(12),
                         params=NOISY)
    outcomes = _compare(env.unwrapped, PotentialPolicy(env), "potential")
    assert set(outcomes) == {"arrived", "timeout", "collided"}, outcomes


def test_other_registered_controllers_match_too():
    env = AvoidEnv(generator="u_trap_2d", seeds=[0, 1])
    outcomes = _compare(env, PotentialPolicy(env, "plain"), "plain")
    assert outcomes == ["timeout", "timeout"]  # eq. 1-4 alone stay in the U


def test_any_direction_policy_matches_a_controller_object_in_simulate():
    class Straight:
        """Heads straight for the goal (collides in the U trap)."""

        name = "straight"

        def __init__(self, goal):
            self.goal = np.asarray(goal, dtype=float)

        def reset(self):
            pass

        def step(self, position, points, t, state=None):
            rel = self.goal - position
            return type("Cmd", (), {"direction": rel / np.linalg.norm(rel)})()

    env = AvoidEnv(generator="u_trap_2d", seeds=[2])
    ctrl = Straight(env.scenario.goal_position)

    def policy(obs, info):
        return ctrl.step(env.state.position, None, 0.0).direction

    info = _drive(env, policy, None)
    res = apfnav.simulate(env.scenario, Straight(env.scenario.goal_position), 0)
    assert info["outcome"] == res.outcome == "collided"
    assert info["t"] == float(res.trajectory.t[-1])


def _lidar_unicycle():
    from apfnav.scenarios import load_scenario
    from apfnav.scenarios.schema import Scenario

    data = load_scenario("deadlock-2d").model_dump(mode="json", exclude_none=True)
    data["sensor"] = {"model": "lidar", "range": 8.0, "rays": 181, "fov_deg": 270.0,
                      "noise_std": 0.05}
    data["vehicle"] = {"model": "unicycle", "speed": 1.0, "radius": 0.3}
    return Scenario.from_dict(data, "lidar-unicycle")


def test_with_throttle_the_speed_stage_runs_as_in_the_simulator():
    scenario = _lidar_unicycle()
    slow = {"speed_clearance": 4.0}  # the controller slows down near obstacles
    env = AvoidEnv(scenario, sim_seed=SIM_SEED, throttle=True)
    assert env.action_space.shape == (3,) and env.observation_space["ranges"].shape == (181,)
    policy = PotentialPolicy(env, overrides=slow)
    obs, info = env.reset(seed=0)
    speeds = []
    while True:
        action = policy(obs, info)
        speeds.append(action[-1])
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    res = apfnav.simulate(scenario, "potential", SIM_SEED, overrides=slow, record_hits=False)
    assert min(speeds) < 0.9  # it did slow down
    assert (info["outcome"], info["t"]) == (res.outcome, float(res.trajectory.t[-1]))
    np.testing.assert_array_equal(env.state.position, res.trajectory.position[-1])
    # without throttle the policy cannot command that speed: refused
    env = AvoidEnv(scenario)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="throttle=True"):
        PotentialPolicy(env, overrides=slow)(None, None)


def test_a_throttle_action_sets_the_speed_fraction():
    env = AvoidEnv("deadlock-2d", throttle=True)
    env.reset(seed=0)
    start = env.state.position.copy()
    env.step(np.array([1.0, 0.0, 0.5]))
    np.testing.assert_allclose(env.state.position - start, [0.05, 0.0])
    env.step(np.array([1.0, 0.0, 7.0]))  # clipped to the nominal speed
    np.testing.assert_allclose(env.state.position - start, [0.15, 0.0])


def test_policy_refuses_a_foreign_env_and_an_env_not_reset():
    with pytest.raises(ConfigError, match="env"):
        PotentialPolicy(object())
    with pytest.raises(ConfigError, match="reset"):
        PotentialPolicy(AvoidEnv("deadlock-2d"))(None, None)


def test_sensor_faults_and_navigation_drift_are_those_of_the_simulator():
    from apfnav.scenarios.generators import generate
    from apfnav.scenarios.schema import Scenario

    navigation = pytest.importorskip("apfnav.sim.navigation")
    base = generate("random_circles", 3, **NOISY).model_dump(mode="json", exclude_none=True)
    dead = list(range(0, 72, 3))  # every third ray never returns
    outcomes = []
    for drift in (0.0, 0.02):
        sensor = {k: v for k, v in base["sensor"].items() if k not in ("fov_deg", "beams")}
        data = {**base, "sensor": {**sensor, "dead_beams": dead}}
        if drift:
            data["navigation"] = {"drift": drift}
        scenario = Scenario.from_dict(data, "test")
        env = AvoidEnv(scenario, sim_seed=SIM_SEED)
        info = _drive(env, PotentialPolicy(env), None)
        assert set(env.detections.beams.tolist()).isdisjoint(dead)
        if drift:
            assert isinstance(_built(env), navigation.DriftingController)
        res = apfnav.simulate(scenario, "potential", SIM_SEED, record_hits=False)
        assert (info["outcome"], info["t"]) == (res.outcome, float(res.trajectory.t[-1]))
        np.testing.assert_array_equal(env.state.position, res.trajectory.position[-1])
        outcomes.append((info["outcome"], info["t"]))
    assert outcomes[0] != outcomes[1]  # the drift changed the run


def _built(env):
    policy = PotentialPolicy(env)
    policy.reset()
    return policy.controller
