"""The split by world index, the suite's [tune] table, and the mapping from a trial's
values to each world's overrides."""

from __future__ import annotations

import pytest

from apfnav.control.config import ControllerConfig
from apfnav.control.design import design
from apfnav.errors import ConfigError
from apfnav.experiments.suites import parse_suite
from apfnav.experiments.tune.mapping import paper_overrides, profiles, trial_overrides
from apfnav.experiments.tune.space import parse_space
from apfnav.experiments.tune.worlds import (
    WorldSplit,
    load_tune_suite,
    parse_range,
    resolve_split,
    split_worlds,
    suite_worlds,
)

TWO_BLOCKS = """
name = "two"
seeds = [0, 1]
[[scenarios]]
generator = "random_circles"
count = 4
seed = 1
[[scenarios]]
builtin = "deadlock-2d"
[[scenarios]]
generator = "random_polygons"
count = 3
seed = 2
[[controllers]]
name = "potential"
"""


def test_worlds_are_split_by_their_index_in_each_block_not_by_seed():
    worlds = suite_worlds(parse_suite(TWO_BLOCKS))
    assert [(w.entry, w.index) for w in worlds] == [
        (0, 0), (0, 1), (0, 2), (0, 3), (1, 0), (2, 0), (2, 1), (2, 2)]
    train, hold = split_worlds(worlds, WorldSplit(parse_range("0:2", "--train"),
                                                  parse_range("2:4", "--holdout")))
    assert [(w.entry, w.index) for w in train] == [(0, 0), (0, 1), (1, 0), (2, 0), (2, 1)]
    assert [(w.entry, w.index) for w in hold] == [(0, 2), (0, 3), (2, 2)]
    assert all(w.seeds == (0, 1) for w in worlds)  # every world keeps all its seeds
    # no holdout given: every world not in training
    _, rest = split_worlds(worlds, WorldSplit(parse_range("1:9", "--train")))
    assert [(w.entry, w.index) for w in rest] == [(0, 0), (1, 0), (2, 0)]
    # a world keeps its index when its block grows
    grown = suite_worlds(parse_suite(TWO_BLOCKS.replace("count = 4", "count = 6")))
    assert grown[1].scenario.scenario_hash() == worlds[1].scenario.scenario_hash()


@pytest.mark.parametrize("text, match", [
    ("0-4", "expected world indices as A:B"), ("a:b", "expected integers"),
    ("4:2", "expected 0 <= A < B"), ("-1:3", "expected 0 <= A < B"),
])
def test_bad_ranges_name_the_option(text, match):
    with pytest.raises(ConfigError, match=f"--train: {match}"):
        parse_range(text, "--train")


def test_split_errors():
    worlds = suite_worlds(parse_suite(TWO_BLOCKS))
    with pytest.raises(ConfigError, match="--holdout: 2:5 overlaps the training worlds 0:3"):
        WorldSplit(parse_range("0:3", "--train"), parse_range("2:5", "--holdout"))
    with pytest.raises(ConfigError, match=r"--train: no world has an index in 9:12 .*0\.\.3"):
        split_worlds(worlds, WorldSplit(parse_range("9:12", "--train")))
    with pytest.raises(ConfigError, match="--holdout: no world"):
        split_worlds(worlds, WorldSplit(parse_range("0:3", "--train"),
                                        parse_range("5:9", "--holdout")))
    with pytest.raises(ConfigError, match="--train: the suite states no split"):
        resolve_split({}, None, None)


def test_the_suite_states_the_split_and_the_command_line_wins(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(TWO_BLOCKS + '[tune]\ntrain = "0:2"\nholdout = [2, 4]\n')
    suite, table = load_tune_suite(path)
    assert suite.name == "two" and len(suite_worlds(suite)) == 8
    split = resolve_split(table, None, None)
    assert (str(split.train), str(split.holdout)) == ("0:2", "2:4")
    split = resolve_split(table, "0:1", None)
    assert (str(split.train), str(split.holdout)) == ("0:1", "2:4")
    path.write_text(TWO_BLOCKS + '[tune]\ntrain = "0:2"\nhold = "2:4"\n')
    with pytest.raises(ConfigError, match=r"s.toml: tune.hold: unknown key"):
        load_tune_suite(path)


def _world(generator: str):
    suite = parse_suite(f'name = "x"\n[[scenarios]]\ngenerator = "{generator}"\ncount = 1\n'
                        '[[controllers]]\nname = "potential"\n')
    return suite.scenarios()[0][1]


def test_constants_go_through_the_design_and_lengths_scale_with_the_sensor():
    sc = _world("sphere_forest")
    space = parse_space({"params": {"balance_fraction": {}, "path_halfwidth": {},
                                    "w_o": {}}}, "f")
    vehicle, sensor = profiles(sc)
    # without the config fields: exactly the design with the constant replaced
    only = parse_space({"params": {"balance_fraction": {}}}, "f")
    assert trial_overrides(sc, {"balance_fraction": 0.7}, only) == dict(
        design(vehicle, sensor, {"balance_fraction": 0.7}).values)
    ov = trial_overrides(sc, {"balance_fraction": 0.7, "path_halfwidth": 0.2, "w_o": 0.5},
                         space, base={"virtual_obstacle_gain": 3.0})
    assert ov["path_halfwidth"] == pytest.approx(0.2 * sc.sensor.range)
    # a suite's key the design does not set survives; the trial's fields win
    assert ov["w_o"] == 0.5 and ov["virtual_obstacle_gain"] == 3.0
    assert ov["near_goal_distance"] == design(vehicle, sensor).values["near_goal_distance"]
    ControllerConfig().with_overrides(**ov)  # a valid configuration
    with pytest.raises(ConfigError, match="balance_fraction"):
        trial_overrides(sc, {"balance_fraction": -1.0}, only)


def test_the_paper_row_undoes_the_scenarios_own_configuration():
    from apfnav.sim.controllers import potential_config

    sc = _world("sphere_forest")
    default = potential_config(sc, {})
    cfg = potential_config(sc, paper_overrides(sc))
    paper = ControllerConfig()
    keys = ("w_o", "braking_factor", "path_halfwidth", "approach_distance", "descent",
            "near_goal_distance")
    for key in keys:
        assert getattr(cfg, key) == getattr(paper, key), key
    # the AUV's own configuration (a preset or the design) is not the paper's literal one
    assert any(getattr(default, k) != getattr(paper, k) for k in keys)
    assert cfg.sensor_range == sc.sensor.range == default.sensor_range


def test_chunks_interleave_the_blocks_and_cover_every_world_once():
    from apfnav.experiments.tune.study import chunked

    worlds = suite_worlds(parse_suite(TWO_BLOCKS))
    parts = chunked(worlds, 3)
    assert [len(p) for p in parts] == [3, 2, 3]
    assert [(w.entry, w.index) for w in parts[0]] == [(0, 0), (1, 0), (2, 0)]
    flat = [w for p in parts for w in p]
    assert sorted(id(w) for w in flat) == sorted(id(w) for w in worlds)
    assert len(chunked(worlds, 50)) == len(worlds)
