"""The BARN loader: worlds, scenarios, score, world lists, published results, suite."""

from __future__ import annotations

import math
from importlib import resources

import numpy as np
import pytest

from apfnav import ControllerConfig
from apfnav.errors import ConfigError
from apfnav.experiments.benchmarks import barn
from apfnav.experiments.benchmarks.barn import (
    CONTROLLER_PRESETS,
    N_WORLDS,
    barn_scenario,
    barn_suite,
    load_world,
    parse_worlds,
    reference_results,
    scenario_name,
    score,
    world_index,
)


def _npz():
    ref = resources.files("apfnav.experiments.benchmarks").joinpath("data", "barn300_cylinders.npz")
    with ref.open("rb") as fh, np.load(fh) as d:
        return {k: d[k] for k in d.files}


def test_data_files_ship_with_the_package():
    data = resources.files("apfnav.experiments.benchmarks").joinpath("data")
    for name in ("barn300_cylinders.npz", "LICENSE.the-barn-challenge", "SOURCE.md",
                 "applr_dwa_300worlds_x20.txt", "dwa_out.txt"):
        assert data.joinpath(name).is_file(), name
    assert "MIT License" in data.joinpath("LICENSE.the-barn-challenge").read_text()


def test_every_world_has_its_cylinders_start_goal_and_path():
    d = _npz()
    for i in range(N_WORLDS):
        w = load_world(i)
        assert w.index == i
        np.testing.assert_array_equal(w.centers, d[f"centers_{i}"])
        assert w.centers.shape[1] == 2 and 150 < w.centers.shape[0] < 400
        np.testing.assert_array_equal(w.start, [-2.25, 3.0])
        np.testing.assert_array_equal(w.goal, [-2.25, 13.0])
        assert w.heading == pytest.approx(math.pi / 2)
        assert w.radius == pytest.approx(0.075)
        assert w.path_length >= 10.0 and w.t_opt == pytest.approx(w.path_length / 2.0)
        assert w.grid.shape == (30, 30)
    assert not load_world(0).centers.flags.writeable


@pytest.mark.parametrize("i", [0, 137, 299])
def test_world_becomes_a_valid_scenario(i):
    w = load_world(i)
    s = barn_scenario(i)
    assert s.name == f"barn-{i:03d}" and world_index(s.name) == i
    assert s.dimension == 2
    np.testing.assert_allclose(s.start_position, [-2.25, 3.0])
    assert s.heading == pytest.approx(math.pi / 2)  # facing +y
    np.testing.assert_allclose(s.goal_position, [-2.25, 13.0])
    assert s.goal.radius == 1.0 and s.duration == 100.0
    assert s.vehicle.model == "unicycle" and s.vehicle.radius == 0.22
    assert s.vehicle.speed == 2.0
    assert s.sensor.model == "lidar" and s.sensor.fov_deg == 270.0
    assert s.sensor.rays == 720 and s.sensor.range == 30.0
    assert s.sensor.noise_std == pytest.approx(0.01)
    assert len(s.obstacles) == w.centers.shape[0]
    assert all(ob.type == "circle" and ob.radius == 0.075 for ob in s.obstacles)
    np.testing.assert_allclose([ob.center for ob in s.obstacles], w.centers)
    assert s.controller_overrides() == {}  # no hand-picked set: the design is the default
    world = s.build_world()
    assert len(world) == w.centers.shape[0]
    # the start pen keeps the robot clear; the goal is in the open
    assert world.signed_distance(s.start_position)[0] > 0.22
    assert world.signed_distance(s.goal_position)[0] > 1.0


def test_scenario_options_and_cache():
    a = barn_scenario(3)
    assert barn_scenario(3) is a  # cached
    b = barn_scenario(3, noise_std=0.0, rays=360, controller={"w_o": 0.5})
    assert b.sensor.noise_std == 0.0 and b.sensor.rays == 360
    assert b.controller_overrides() == {"w_o": 0.5}
    assert a.scenario_hash() != b.scenario_hash()


@pytest.mark.parametrize("bad", [-1, 300, 2.0, True, "3", None])
def test_bad_world_index_raises(bad):
    with pytest.raises(ConfigError, match="world"):
        load_world(bad)
    with pytest.raises(ConfigError, match="world"):
        barn_scenario(bad)


def test_names():
    assert scenario_name(7) == "barn-007"
    assert world_index("barn-299") == 299
    for other in ("barn-300", "barn-7", "deadlock-2d", "xbarn-001"):
        assert world_index(other) is None


def test_score_formula():
    t_opt = 5.0
    assert score(False, 12.0, t_opt) == 0.0
    assert score(True, None, t_opt) == 0.0
    assert score(True, 3.0, t_opt) == pytest.approx(0.5)  # clipped at 2 t_opt
    assert score(True, 20.0, t_opt) == pytest.approx(0.25)
    assert score(True, 99.0, t_opt) == pytest.approx(1 / 8)  # clipped at 8 t_opt
    assert score(True, 3.0, t_opt, lower_clip=4.0) == pytest.approx(0.25)


def test_parse_worlds():
    assert parse_worlds("0-299") == tuple(range(300))
    assert parse_worlds("5") == (5,)
    assert parse_worlds("12-14, 0,6,6") == (0, 6, 12, 13, 14)
    for bad, what in (("", "expected"), ("a", "expected"), ("5-3", "backwards"),
                      ("0-300", "does not exist"), ("1,,2", "expected")):
        with pytest.raises(ConfigError, match=what):
            parse_worlds(bad)


def test_published_dwa_results():
    refs = reference_results()
    full = refs["dwa-300"]
    assert full.worlds.shape == (6000,) and len(set(full.worlds.tolist())) == 300
    assert full.success.mean() == pytest.approx(0.935, abs=5e-4)
    test = refs["dwa-50"]
    assert test.worlds.shape == (500,)
    assert sorted(set(test.worlds.tolist())) == list(range(0, 300, 6))
    assert test.success.mean() == pytest.approx(0.85)
    assert test.collision.mean() == pytest.approx(0.056)
    assert test.timeout.mean() == pytest.approx(0.094)
    assert test.scores(4.0).mean() == pytest.approx(0.158, abs=2e-3)  # README: 0.158
    sub = full.subset([0, 1])
    assert set(sub.worlds.tolist()) == {0, 1} and sub.worlds.shape == (40,)


def test_controller_presets_are_the_design_and_the_papers_logic():
    from apfnav.sim.build import vehicle_hints
    from apfnav.sim.controllers import potential_config

    s = barn_scenario(0)
    for label, (name, overrides) in CONTROLLER_PRESETS.items():
        assert name in ("potential", "plain"), label
        assert potential_config(s, overrides).resolved()
    assert CONTROLLER_PRESETS["potential"][1] == {}  # the design for the robot and LiDAR
    designed = potential_config(s)
    assert designed.body_radius == barn.ROBOT_RADIUS and designed.sensor_range == 30.0
    paper = potential_config(s, CONTROLLER_PRESETS["paper"][1])
    assert paper == ControllerConfig(**vehicle_hints(s))  # the defaults and the robot's facts


def test_suite_expands_worlds_controllers_seeds():
    suite = barn_suite("0-1", "potential,plain", (0, 3))
    runs = suite.runs()
    assert suite.name == "barn" and len(runs) == 2 * 2 * 2
    assert [r.scenario_name for r in runs[:4]] == ["barn-000"] * 4
    assert {r.label for r in runs} == {"potential", "plain"}
    assert {r.seed for r in runs} == {0, 3}
    assert len({r.key for r in runs}) == len(runs)
    paper = barn_suite([2], ["paper"]).runs()[0]
    assert paper.controller == "potential" and paper.overrides == {"preset": "paper"}
    assert paper.config_hash != barn_suite([2], ["potential"]).runs()[0].config_hash
    with pytest.raises(ConfigError, match="unknown controller 'dwa'"):
        barn_suite("0", "potential,dwa")
    with pytest.raises(ConfigError, match="seeds"):
        barn_suite("0", "plain", (-1,))
    with pytest.raises(ConfigError, match="controllers"):
        barn_suite("0", " , ")
