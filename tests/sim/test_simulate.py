"""Tests of the simulation loop (apfnav.sim.simulate)."""

import numpy as np
import pytest

import apfnav
from apfnav.errors import ConfigError
from apfnav.scenarios import parse_scenario
from apfnav.sim.metrics import METRIC_KEYS

FREE_2D = """
name = "free"
dimension = 2
dt = 0.1
duration = 60
[start]
position = [0.0, 0.0]
[goal]
position = [20.0, 0.0]
radius = 1.0
[vehicle]
model = "point"
speed = 1.0
radius = 0.3
[sensor]
model = "omni"
range = 8.0
rays = 36
"""

NOISY_2D = FREE_2D.replace('name = "free"', 'name = "noisy"').replace(
    "rays = 36", "rays = 36\nnoise_std = 0.2\ndropout = 0.2\nfalse_rate = 0.05"
) + """
[[obstacles]]
type = "circle"
center = [10.0, 0.5]
radius = 1.5
"""


def test_free_space_goes_straight_and_arrives():
    r = apfnav.simulate(parse_scenario(FREE_2D), "potential")
    assert r.outcome == "arrived" and r.metrics["success"]
    assert r.metrics["time_s"] == pytest.approx(19.0, abs=0.11)
    assert np.abs(r.trajectory.position[:, 1]).max() < 1e-9
    assert set(r.metrics) == set(METRIC_KEYS)


def test_same_seed_same_trajectory_other_seed_differs():
    scn = parse_scenario(NOISY_2D)
    a = apfnav.simulate(scn, "potential", seed=3)
    b = apfnav.simulate(scn, "potential", seed=3)
    c = apfnav.simulate(scn, "potential", seed=4)
    np.testing.assert_array_equal(a.trajectory.position, b.trajectory.position)
    np.testing.assert_array_equal(a.trajectory.hits, b.trajectory.hits)
    assert a.metrics == b.metrics
    assert not np.array_equal(a.trajectory.hits, c.trajectory.hits)


def test_timeout_is_truncation_not_failure_of_the_loop():
    scn = parse_scenario(FREE_2D.replace("duration = 60", "duration = 5"))
    r = apfnav.simulate(scn, "plain")
    assert r.outcome == "timeout" and not r.metrics["success"]
    assert r.trajectory.t[-1] == pytest.approx(5.0)
    assert r.metrics["escapes"] is None


def test_collision_stops_the_run():
    text = FREE_2D + """
[[obstacles]]
type = "circle"
center = [10.0, 0.0]
radius = 1.0
"""
    scn = parse_scenario(text)
    # an absurdly small obstacle weight: the controller barely reacts and hits it
    r = apfnav.simulate(scn, "plain", overrides={"w_o": 1e-9})
    assert r.outcome == "collided" and r.metrics["collided"] and not r.metrics["success"]
    assert r.trajectory.position[-1, 0] < 10.0


def test_controller_runs_at_its_rate_and_holds_command():
    scn = parse_scenario(NOISY_2D.replace("dt = 0.1", "dt = 0.02"))
    r = apfnav.simulate(scn, "potential", seed=1)
    # hits are recorded only at control steps: every 5th row at 10 Hz with dt = 0.02 s
    assert np.all(np.unique(r.trajectory.hit_rows) % 5 == 0)


def test_bad_controller_and_seed_are_clear_errors():
    scn = parse_scenario(FREE_2D)
    with pytest.raises(ConfigError, match="controller"):
        apfnav.simulate(scn, "pid")
    with pytest.raises(ConfigError, match="sequential.*3D"):
        apfnav.simulate(scn, "sequential")
    with pytest.raises(ConfigError, match="seed"):
        apfnav.simulate(scn, "potential", seed=-1)
    with pytest.raises(ConfigError, match="w_oo"):
        apfnav.simulate(scn, "potential", overrides={"w_oo": 1.0})


def test_builtin_name_accepted_and_trajectory_table_written(tmp_path):
    r = apfnav.simulate("deadlock-2d", "potential")
    assert r.scenario.name == "deadlock-2d"
    path = r.trajectory.to_csv(tmp_path / "t.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "x", "y"] and "mode" in header and "w_d" in header
    assert len(path.read_text().splitlines()) == len(r.trajectory) + 1


def test_names_are_resolved_above_the_loop():
    """``apfnav.simulate`` (the scenarios layer) loads a name or a path, then runs the loop;
    the loop itself (the sim layer) takes a Scenario and says where names are taken."""
    from apfnav.errors import ScenarioError
    from apfnav.scenarios.run import simulate as by_name
    from apfnav.sim.simulate import simulate as loop

    assert apfnav.simulate is by_name
    with pytest.raises(ConfigError, match=r"expected a Scenario \(apfnav.simulate also takes"):
        loop("deadlock-2d", "plain")
    with pytest.raises(ScenarioError, match="no built-in scenario or file named 'nope'"):
        apfnav.simulate("nope")
    scn = parse_scenario(FREE_2D)
    a, b = loop(scn, "plain", 2), by_name(scn, "plain", 2)
    assert a.outcome == b.outcome and np.array_equal(a.trajectory.position,
                                                     b.trajectory.position)


@pytest.mark.parametrize("name", ["vertical-3d", "horizontal-3d"])
def test_confirmation_filter_rides_out_false_echoes(name):
    from apfnav.scenarios import load_scenario

    base = load_scenario(name)
    noisy = base.model_copy(update={"sensor": base.sensor.model_copy(update={"false_rate": 0.01})})
    raw = apfnav.simulate(noisy, "potential", 1, overrides={"confirm_hits": 1},
                          record_hits=False)
    designed = apfnav.simulate(noisy, "potential", 1, record_hits=False)
    filtered = apfnav.simulate(noisy, "potential", 1, overrides={"confirm_hits": 3},
                               record_hits=False)
    assert not raw.metrics["success"]  # every phantom point is stored and pushes
    # the design reads the sensor's false-echo rate and confirms (confirm_hits = 2)
    assert designed.metrics["success"] and not designed.metrics["collided"]
    assert filtered.metrics["success"] and not filtered.metrics["collided"]
