"""apfnav/Avoid-v0: Gymnasium's checker, spaces that follow the sensor, frames, actions,
seeding, reward bookkeeping, vector envs and the errors for bad arguments."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import apfnav.envs  # noqa: E402
from apfnav.envs import AvoidEnv, Reward, suite_seeds  # noqa: E402
from apfnav.errors import ConfigError, InputError, ScenarioError  # noqa: E402
from apfnav.scenarios.generators import FLS_AZIMUTHS_DEG, FLS_ELEVATIONS_DEG  # noqa: E402
from apfnav.sim.sensors import body_to_world  # noqa: E402

SMALL = {"distance": 12.0}  # short 2D clutter worlds: fast episodes


def _quiet_check(kwargs) -> None:
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(gymnasium.make("apfnav/Avoid-v0", **kwargs).unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("kwargs", [
    {"scenario": "deadlock-2d"},
    {"scenario": "vertical-3d"},
    {"generator": "random_circles", "seeds": range(3), "params": SMALL},
])
def test_passes_gymnasiums_env_checker_without_warnings(kwargs):
    _quiet_check(kwargs)


def test_registered_on_import_and_made_by_id():
    env = gymnasium.make("apfnav/Avoid-v0", scenario="deadlock-2d")
    assert isinstance(env.unwrapped, AvoidEnv)
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert info["scenario"] == "deadlock-2d"
    apfnav.envs.register()  # again: a no-op, not a "re-registering" warning or error
    assert apfnav.envs.ENV_ID in gymnasium.registry


def test_made_by_module_qualified_id_after_importing_gymnasium_alone():
    code = ("import gymnasium\n"
            "env = gymnasium.make('apfnav.envs:apfnav/Avoid-v0', generator='u_trap_2d', "
            "seeds=[4])\n"
            "obs, info = env.reset(seed=1)\n"
            "print(info['scenario'], obs['ranges'].shape)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    assert out.split() == ["u_trap_2d-4", "(72,)"]


# ----------------------------------------------------------------------------- spaces


def test_observation_sizes_follow_the_scenarios_sensor():
    omni = AvoidEnv("deadlock-2d")  # omni sensor, 72 rays, 8 m
    assert omni.observation_space["ranges"].shape == (72,)
    assert float(omni.observation_space["ranges"].high[0]) == 8.0
    assert omni.observation_space["goal"].shape == (2,)
    assert omni.observation_space["attitude"].shape == (1,)
    assert omni.action_space.shape == (2,)
    beams = AvoidEnv("vertical-3d")  # the paper's three beams, 30 m
    assert beams.observation_space["ranges"].shape == (3,)
    assert beams.observation_space["attitude"].shape == (3,)
    assert beams.action_space.shape == (3,)
    fls = AvoidEnv(generator="sphere_forest", seeds=[0], params={"sensor": "fls"})
    n = len(FLS_AZIMUTHS_DEG) * len(FLS_ELEVATIONS_DEG) + 2  # the multibeam + 2 oblique
    assert fls.observation_space["ranges"].shape == (n,)
    assert apfnav.envs.observation_layout(fls.scenario)["ranges"] == (n,)


def _run_until_returns(env, direction, steps=200):
    obs, info = env.reset(seed=0, options={"world_seed": env.source.seeds[0]}
                          if env.source.seeds is not None else None)
    for _ in range(steps):
        if len(env.detections):
            return obs
        obs, *_ = env.step(direction)
    raise AssertionError("no detections")


def test_ranges_are_the_nearest_return_per_ray_and_the_range_elsewhere():
    env = AvoidEnv(generator="u_trap_2d", seeds=[0])
    obs = _run_until_returns(env, np.array([1.0, 0.0]))
    det = env.detections
    want = np.full(72, 8.0)
    for b, r in zip(det.beams, det.ranges, strict=True):
        want[b] = min(want[b], r)
    np.testing.assert_allclose(obs["ranges"], want.astype(np.float32))
    assert (obs["ranges"] < 8.0).sum() == len(set(det.beams.tolist())) > 0


def test_goal_is_in_the_body_frame_2d_and_3d():
    env = AvoidEnv("deadlock-2d")
    env.reset(seed=0)
    for _ in range(30):  # turn left: yaw becomes non-zero
        obs, *_ = env.step(np.array([0.0, 1.0]))
    yaw = float(env.state.attitude[2])
    assert yaw == pytest.approx(math.pi / 2)
    rel = env.scenario.goal_position - env.state.position
    c, s = math.cos(yaw), math.sin(yaw)
    np.testing.assert_allclose(obs["goal"], [c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]],
                               rtol=1e-6)
    assert obs["attitude"][0] == pytest.approx(yaw)

    env3 = AvoidEnv("vertical-3d")
    env3.reset(seed=0)
    for _ in range(40):  # climb and turn: roll, pitch and yaw all change
        obs, *_ = env3.step(np.array([0.3, 0.6, 0.5]))
    att = env3.state.attitude
    assert abs(att[1]) > 0.05 and abs(att[2]) > 0.05
    rel = env3.scenario.goal_position - env3.state.position
    np.testing.assert_allclose(body_to_world(att) @ obs["goal"], rel, rtol=1e-5, atol=1e-3)
    np.testing.assert_allclose(obs["attitude"], att, atol=1e-6)
    assert obs["speed"][0] == pytest.approx(env3.state.speed)


# ----------------------------------------------------------------------------- actions


def test_actions_are_normalised_and_a_zero_action_keeps_the_direction():
    env = AvoidEnv("deadlock-2d", sim_seed=0)
    env.reset(seed=0)
    a, *_ = env.step(np.array([0.6, 0.8]))
    pos_a = env.state.position.copy()
    env.reset(seed=0)
    b, *_ = env.step(np.array([0.3, 0.4]))  # same direction, half the length
    np.testing.assert_array_equal(env.state.position, pos_a)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    c, *_ = env.step(np.zeros(2))  # keeps (0.6, 0.8)
    step = env.state.position - pos_a
    np.testing.assert_allclose(step / np.linalg.norm(step), [0.6, 0.8])
    env.reset(seed=0)
    env.step(np.zeros(2))  # at the start: the heading, +x
    np.testing.assert_allclose(env.state.position, env.scenario.start_position + [0.1, 0.0])


@pytest.mark.parametrize("action", [[np.nan, 1.0], [np.inf, 0.0], [1.0, 0.0, 0.0], [1.0]])
def test_a_malformed_action_is_an_input_error_naming_it(action):
    env = AvoidEnv("deadlock-2d")
    env.reset(seed=0)
    with pytest.raises(InputError, match="action"):
        env.step(np.array(action))


def test_stepping_outside_an_episode_is_an_error():
    env = AvoidEnv("deadlock-2d")
    with pytest.raises(InputError, match="reset"):
        env.step(np.array([1.0, 0.0]))
    env = AvoidEnv(generator="random_circles", seeds=[0], params=SMALL)
    env.reset(seed=0)
    goal = env.scenario.goal_position
    while True:  # straight at the goal: ends in a collision, an arrival or a timeout
        rel = goal - env.state.position
        *_, terminated, truncated, info = env.step(rel / np.linalg.norm(rel))
        if terminated or truncated:
            break
    with pytest.raises(InputError, match="episode is over"):
        env.step(np.array([1.0, 0.0]))


# ----------------------------------------------------------------------------- seeding


def _episode(env, seed, options=None, steps=25):
    obs, info = env.reset(seed=seed, options=options)
    out = [obs["ranges"].copy()]
    for k in range(steps):
        a = np.array([math.cos(0.1 * k), math.sin(0.1 * k)])
        obs, r, te, tr, info = env.step(a)
        out.append(obs["ranges"].copy())
        if te or tr:
            break
    return info["world_seed"], info["sim_seed"], np.array(out)


def test_seeded_resets_are_deterministic_and_seeds_draw_worlds_and_sensor_noise():
    kw = {"generator": "random_circles", "seeds": range(20),
          "params": {**SMALL, "noise_std": 0.2}}
    env, other = AvoidEnv(**kw), AvoidEnv(**kw)
    w1, s1, r1 = _episode(env, 7)
    w2, s2, r2 = _episode(other, 7)
    assert (w1, s1) == (w2, s2)
    np.testing.assert_array_equal(r1, r2)
    drawn = {_episode(env, seed, steps=0)[:2] for seed in range(8)}
    assert len({w for w, _ in drawn}) > 2 and len({s for _, s in drawn}) == 8
    # the same world with another sim_seed: other sensor noise, so other ranges
    _, _, r3 = _episode(env, 7, {"world_seed": w1, "sim_seed": s1 + 1})
    assert r3.shape[1] == r1.shape[1] and not np.array_equal(r3[0], r1[0])
    _, s4, r4 = _episode(env, 0, {"world_seed": w1, "sim_seed": s1})  # options win
    assert s4 == s1
    np.testing.assert_array_equal(r4, r1)


def test_a_fixed_sim_seed_is_used_in_every_episode():
    env = AvoidEnv(generator="random_circles", seeds=range(5), params=SMALL, sim_seed=11)
    assert {env.reset(seed=s)[1]["sim_seed"] for s in range(4)} == {11}


def test_suite_seeds_are_the_world_seeds_of_a_suite_block():
    from apfnav.experiments.suites import parse_suite

    suite = parse_suite('name = "t"\nseeds = [0]\n[[scenarios]]\ngenerator = "random_circles"\n'
                        'count = 3\nseed = 2\ndistance = 12.0\n[[controllers]]\n'
                        'name = "potential"\n')
    env = AvoidEnv(generator="random_circles", seeds=suite_seeds(2, 3), params=SMALL)
    assert list(env.source.seeds) == [2_000_000, 2_000_001, 2_000_002]
    ours = [env.source.scenario(s).scenario_hash() for s in env.source.seeds]
    assert ours == [sc.scenario_hash() for _, sc, _ in suite.scenarios()]


# ----------------------------------------------------------------------------- reward


def test_reward_adds_up_to_progress_time_energy_and_the_end_bonus():
    w = Reward(progress=2.0, time=0.3, energy=0.7, collision=11.0, arrival=13.0)
    env = AvoidEnv("deadlock-2d", reward={"progress": 2.0, "time": 0.3, "energy": 0.7,
                                          "collision": 11.0, "arrival": 13.0})
    assert env.reward_weights == w
    policy = apfnav.envs.PotentialPolicy(env)
    obs, info = env.reset(seed=0)
    d0, total, n = info["distance_m"], 0.0, 0
    while True:
        obs, r, te, tr, info = env.step(policy(obs, info))
        total += r
        n += 1
        if te or tr:
            break
    assert info["outcome"] == "arrived" and te and not tr
    assert info["energy_index"] > 1.0  # it turned around the obstacle
    want = (2.0 * (d0 - info["distance_m"]) - 0.3 * info["t"] - 0.7 * info["energy_index"]
            + 13.0)
    assert total == pytest.approx(want, rel=1e-9)
    assert info["control_step"] == n


def test_a_collision_costs_the_collision_penalty():
    env = AvoidEnv(generator="u_trap_2d", seeds=[0], reward={"collision": 7.0})
    env.reset(seed=0)
    rewards = []
    while True:  # straight into the U
        *_, r, te, tr, info = env.step(np.array([1.0, 0.0]))
        rewards.append(r)
        if te or tr:
            break
    assert info["outcome"] == "collided" and te
    # a step straight ahead at 1 m/s for 0.1 s: +0.1 progress, -0.005 time, no turning
    assert rewards[-1] < -6.8 and rewards[0] == pytest.approx(0.1 - 0.05 * 0.1)


# ----------------------------------------------------------------------------- vector


def test_sync_vector_env_runs_the_same_episodes_as_single_envs():
    def make():
        return gymnasium.make("apfnav/Avoid-v0", generator="random_circles", seeds=range(6),
                              params=SMALL, sim_seed=0)

    vec = gymnasium.vector.SyncVectorEnv([make, make])
    vec.reset(seed=[3, 4])
    policy = apfnav.envs.VectorPotentialPolicy(vec)
    ends: dict[int, tuple] = {}
    for _ in range(400):
        _, _, te, tr, info = vec.step(policy())
        for i in range(2):
            if (te[i] or tr[i]) and i not in ends:
                ends[i] = (info["outcome"][i], info["t"][i], info["world_seed"][i])
        if len(ends) == 2:
            break
    assert len(ends) == 2
    for i, seed in enumerate([3, 4]):
        single = make()
        pol = apfnav.envs.PotentialPolicy(single)
        obs, info = single.reset(seed=seed)
        while True:
            obs, _, te1, tr1, info = single.step(pol(obs, info))
            if te1 or tr1:
                break
        assert ends[i] == (info["outcome"], info["t"], info["world_seed"])


# ----------------------------------------------------------------------------- errors


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"scenario": "no-such-world"}, ScenarioError, "no-such-world"),
    ({"scenario": 3}, ConfigError, "scenario"),
    ({"generator": "random_circels"}, ConfigError, "random_circles"),
    ({"generator": "random_circles", "params": {"densty": 0.1}}, ConfigError, "density"),
    ({"generator": "random_circles", "params": {"density": -1.0}}, ConfigError, "density"),
    ({"scenario": "deadlock-2d", "generator": "random_circles"}, ConfigError, "either"),
    ({"seeds": range(3)}, ConfigError, "seeds"),
    ({"generator": "random_circles", "seeds": range(0)}, ConfigError, "seeds"),
    ({"generator": "random_circles", "seeds": range(-2, 3)}, ConfigError, "seeds"),
    ({"generator": "random_circles", "seeds": [1, -1]}, ConfigError, r"seeds\[1\]"),
    ({"generator": "random_circles", "seeds": [1, 1]}, ConfigError, "distinct"),
    ({"generator": "random_circles", "seeds": [True]}, ConfigError, "seeds"),
    ({"generator": "random_circles", "seeds": "0-9"}, ConfigError, "seeds"),
    ({"generator": "random_circles", "seeds": 2**40}, ConfigError, "seeds"),
    ({"sim_seed": -1}, ConfigError, "sim_seed"),
    ({"reward": {"progres": 1.0}}, ConfigError, "progres"),
    ({"reward": {"time": -1.0}}, ConfigError, "reward.time"),
    ({"render_mode": "human"}, ConfigError, "render_mode"),
])
def test_bad_arguments_raise_errors_naming_the_argument(kwargs, error, match):
    with pytest.raises(error, match=match):
        AvoidEnv(**kwargs)


def test_bad_reset_options_and_suite_blocks_raise_errors_naming_them():
    env = AvoidEnv(generator="random_circles", seeds=range(3), params=SMALL)
    with pytest.raises(ConfigError, match="world_seed: 5 is not one"):
        env.reset(options={"world_seed": 5})
    with pytest.raises(ConfigError, match="options.sim_seed"):
        env.reset(options={"sim_seed": -3})
    with pytest.raises(ConfigError, match="'seed_world'"):
        env.reset(options={"seed_world": 1})
    with pytest.raises(ConfigError, match="world_seed"):
        AvoidEnv("deadlock-2d").reset(options={"world_seed": 0})
    with pytest.raises(ConfigError, match="count"):
        suite_seeds(1, 0)
    with pytest.raises(ConfigError, match="seed"):
        suite_seeds(-1, 3)
