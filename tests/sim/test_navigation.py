"""Navigation drift and fault variants (apfnav.sim.navigation): the dead-reckoning model,
the controller given the estimated pose, the simulator's hook and the with_faults entry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from apfnav.errors import ConfigError
from apfnav.scenarios import parse_scenario
from apfnav.sim.navigation import (
    DeadReckoning,
    DriftingController,
    FaultedController,
    Faults,
    equip,
)
from apfnav.sim.simulate import make_sensor, simulate
from apfnav.sim.state import VehicleState

FAULTS = "apfnav.sim.navigation:with_faults"

SCENARIO = """\
name = "nav-2d"
dimension = 2
dt = 0.1
duration = 40.0
[start]
position = [0.0, 0.0]
[goal]
position = [20.0, 0.0]
radius = 0.5
[vehicle]
model = "point"
speed = 1.0
radius = 0.3
[sensor]
model = "omni"
range = 8.0
rays = 36
{sensor}
[[obstacles]]
type = "circle"
center = [10.0, 1.0]
radius = 1.5
{extra}
"""


def scenario(sensor: str = "", extra: str = "", obstacles: bool = True):
    text = SCENARIO.format(sensor=sensor, extra=extra)
    if not obstacles:
        text = text.replace('[[obstacles]]\ntype = "circle"\ncenter = [10.0, 1.0]\n'
                            'radius = 1.5\n', "")
    return parse_scenario(text, "nav-2d.toml")


def same_run(a, b) -> bool:
    return (a.outcome == b.outcome and a.metrics == b.metrics
            and np.array_equal(a.trajectory.position, b.trajectory.position))


class Recorder:
    """A controller that records what it was given and goes +x."""

    def __init__(self):
        self.calls = []

    def reset(self):
        self.calls.clear()

    def step(self, position, detections, t, state=None):
        self.calls.append((np.array(position), np.array(detections), state))
        return None


def vstate(p) -> VehicleState:
    p = np.asarray(p, dtype=float)
    return VehicleState(0.0, p, np.zeros_like(p), np.zeros(3), 1.0, np.zeros(0))


def test_drift_angle_is_seeded_and_fixed_when_given():
    a = DeadReckoning.for_run(0.01, 3, seed=4)
    b = DeadReckoning.for_run(0.01, 3, seed=4)
    c = DeadReckoning.for_run(0.01, 3, seed=5)
    assert a == b and a.angle != c.angle and 0.0 <= a.angle < 2.0 * math.pi
    walk = a.walk()
    e = walk.advance([3.0, 4.0, -2.0])  # 5 m horizontally; depth is exact
    assert e[2] == 0.0 and math.isclose(float(np.linalg.norm(e)), 0.05)
    fixed = DeadReckoning.for_run(0.02, 2, seed=9, heading=math.pi / 2,
                                  correlation=math.inf)
    w = fixed.walk()
    assert np.allclose(w.advance([100.0, 0.0]), [0.0, 2.0])  # 2 % of 100 m, left of +x
    with pytest.raises(ConfigError, match=r"DeadReckoning.drift: .*<= 1.0, got 2"):
        DeadReckoning.for_run(2, 2, seed=0)


def test_the_controller_gets_the_estimated_pose_and_shifted_detections():
    inner = Recorder()
    model = DeadReckoning.for_run(0.1, 2, seed=0, heading=0.0,  # 10 %, along the track
                                  correlation=math.inf)
    ctrl = DriftingController(inner, model)
    det = np.array([[5.0, 1.0]])
    for x in (0.0, 3.0, 7.0):  # 7 m travelled in all
        ctrl.step(np.array([x, 0.0]), det, 0.0, vstate([x, 0.0]))
    (p0, d0, s0), _, (p2, d2, s2) = inner.calls
    assert np.array_equal(p0, [0.0, 0.0]) and np.array_equal(d0, det)  # nothing travelled
    assert np.allclose(p2, [7.7, 0.0]) and np.allclose(d2, [[5.7, 1.0]])
    assert np.allclose(s2.position, p2) and ctrl.travelled == 7.0
    assert np.allclose(ctrl.error, [0.7, 0.0])
    ctrl.reset()
    assert ctrl.travelled == 0.0 and inner.calls == []
    ctrl.step(np.array([1.0, 0.0]), np.zeros((0, 2)), 0.0)  # no state, no detections
    assert np.array_equal(inner.calls[0][0], [1.0, 0.0])


def test_no_fault_no_change():
    s = scenario()
    sensor, ctrl = equip(s, "the controller", 0, make_sensor)
    assert ctrl == "the controller" and repr(sensor) == repr(make_sensor(s))
    # explicit defaults: the same scenario (hash) and the same run, bit for bit
    explicit = scenario("dead_beams = []", "[navigation]\ndrift = 0.0\n")
    assert explicit.scenario_hash() == s.scenario_hash()
    assert same_run(simulate(s, "potential", 3), simulate(explicit, "potential", 3))


def test_drift_steers_the_true_path_off_by_the_error():
    # no obstacle: the vehicle heads for where it believes the goal is; with 5 % drift
    # towards +y its believed position is left of the true one, so the true path ends
    # right of the start-goal line by about 5 % of the path
    s = scenario(obstacles=False)
    clean = simulate(s, "potential", 0)
    drifted = scenario(extra="[navigation]\ndrift = 0.05\ndrift_heading_deg = 90.0\n",
                       obstacles=False)
    run = simulate(drifted, "potential", 0)
    assert clean.outcome == "arrived" and np.allclose(clean.trajectory.position[:, 1], 0.0)
    y = run.trajectory.position[:, 1]
    assert y.min() < -0.5  # the truth, recorded: right of the line (the estimate is on it)
    assert run.outcome != "arrived"  # 1 m off at 20 m: outside the 0.5 m goal radius
    # deterministic, and a seeded direction depends on the seed
    seeded = scenario(extra="[navigation]\ndrift = 0.05\n", obstacles=False)
    a, b, c = (simulate(seeded, "potential", k) for k in (1, 1, 2))
    assert same_run(a, b) and not same_run(a, c)


def test_a_fault_variant_equals_the_scenario_with_that_fault():
    s = scenario()
    assert same_run(simulate(s, FAULTS, 5), simulate(s, "potential", 5))  # fault-free
    cases = [
        ({"dropout": 0.3, "noise_std": 0.2}, "dropout = 0.3\nnoise_std = 0.2", ""),
        ({"dead_beams": [0, 1, 2, 35]}, "dead_beams = [0, 1, 2, 35]", ""),
        ({"drift": 0.02}, "", "[navigation]\ndrift = 0.02\n"),
    ]
    for params, sensor, extra in cases:
        variant = simulate(s, FAULTS, 5, overrides=params)
        direct = simulate(scenario(sensor, extra), "potential", 5)
        assert same_run(variant, direct), params
        assert not same_run(variant, simulate(s, "potential", 5)), params


def test_fault_parameters_are_checked():
    assert Faults.from_params({}).none
    f = Faults.from_params({"dropout": 0.5, "dead_beams": [1]})
    assert f.sensor_changes == {"dropout": 0.5, "dead_beams": (1,)} and not f.none
    for params, match in [
        ({"dropout": 1.5}, r"with_faults.dropout: .*<= 1.0, got 1.5"),
        ({"noise_std": -1}, r"with_faults.noise_std: .*>= 0.0"),
        ({"drift": math.inf}, r"with_faults.drift: expected a finite number"),
        ({"dead_beams": "0"}, r"with_faults.dead_beams: expected an array"),
        ({"dead_beams": [0.5]}, r"with_faults.dead_beams\[0\]: expected an integer"),
        ({"drift_heading_deg": 400}, r"drift_heading_deg: .*<= 360.0"),
    ]:
        with pytest.raises(ConfigError, match=match):
            Faults.from_params(params)
    s = scenario()
    with pytest.raises(ConfigError, match=r"dead_beams\[0\]: the 'omni' sensor .* 36 beam"):
        simulate(s, FAULTS, 0, overrides={"dead_beams": [36]})
    with pytest.raises(ConfigError, match="not with_faults itself"):
        simulate(s, FAULTS, 0, overrides={"controller": FAULTS})
    wrapped = FaultedController(Recorder(), Faults())
    assert wrapped.calls == []  # other attributes are the wrapped controller's
