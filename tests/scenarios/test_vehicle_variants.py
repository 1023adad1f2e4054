"""Vehicle variants of ``[vehicle]`` (preset, autopilot_speed, course_compensation) and
of the 3D generators (vehicle, speed, fin_max_deg, autopilot_speed, cross_current,
sensor_range, variant): validated, applied, and invisible where they are not set."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from apfnav.errors import ConfigError, ScenarioError
from apfnav.scenarios import load_scenario
from apfnav.scenarios.generators import GENERATORS, generate
from apfnav.scenarios.schema import Scenario
from apfnav.sim.autopilot import HeadingDepthAutopilot, response_gains
from apfnav.sim.build import make_vehicle
from apfnav.sim.vehicles import AUV, REMUS100, REMUS100_MSS


def _with_vehicle(**vehicle):
    data = load_scenario("vertical-3d").to_toml_dict()
    data["vehicle"] = {**data["vehicle"], **vehicle}
    return Scenario.from_dict(data, "test")


def _problem(**vehicle) -> str:
    with pytest.raises(ScenarioError) as info:
        _with_vehicle(**vehicle)
    return str(info.value)


# ---------------------------------------------------------------- [vehicle] fields


def test_the_default_table_is_todays_vehicle_and_hash():
    s = load_scenario("vertical-3d")
    dumped = json.loads(s.canonical_json())["vehicle"]
    assert set(dumped) == {"model", "speed", "radius", "current", "fin_max_deg"}
    v = make_vehicle(s)
    assert v.params is REMUS100_MSS and not v.course_compensation
    assert v.autopilot.kp_heading == HeadingDepthAutopilot().kp_heading
    assert s.vehicle.vehicle_preset == "auv"


def test_preset_picks_the_parameter_set():
    v = make_vehicle(_with_vehicle(preset="auv-prestero"))
    assert v.params is REMUS100 and v.reaction_distance == pytest.approx(4.0)
    explicit = _with_vehicle(preset="auv")
    assert make_vehicle(explicit).params is REMUS100_MSS
    assert explicit.vehicle.vehicle_preset == "auv"
    # written, a key is part of the scenario (the same vehicle, another file)
    assert explicit.scenario_hash() != load_scenario("vertical-3d").scenario_hash()
    assert "preset" in explicit.to_toml()


@pytest.mark.parametrize(
    ("vehicle", "field", "text"),
    [
        ({"preset": "remus"}, "vehicle.preset", "auv"),
        ({"autopilot_speed": 0.4}, "vehicle.autopilot_speed", "[0.5, 2]"),
        ({"autopilot_speed": 2.1}, "vehicle.autopilot_speed", "[0.5, 2]"),
        ({"course_compensation": "yes"}, "vehicle.course_compensation", "true or false"),
        ({"preset": "auv-prestero", "speed": 2.49}, "vehicle.speed", "top speed"),
        ({"fin_max_deg": 50.0}, "vehicle.fin_max_deg", "45 deg"),
    ],
)
def test_bad_values_name_the_field(vehicle, field, text):
    message = _problem(**vehicle)
    assert field in message and text in message


@pytest.mark.parametrize("key", ["preset", "autopilot_speed", "course_compensation"])
def test_only_the_auv_takes_them(key):
    value = {"preset": "auv", "autopilot_speed": 1.0, "course_compensation": True}[key]
    data = load_scenario("deadlock-2d").to_toml_dict()
    data["vehicle"][key] = value
    with pytest.raises(ScenarioError, match=f"vehicle.{key}: only the auv model"):
        Scenario.from_dict(data, "test")


def test_make_vehicle_applies_every_field():
    s = _with_vehicle(preset="auv-prestero", speed=2.4, fin_max_deg=25.0,
                      autopilot_speed=0.5, current=[0.0, 0.2, 0.0], course_compensation=False)
    v = make_vehicle(s)
    assert v.params is REMUS100 and v.speed == 2.4
    assert v.fin_max == math.radians(25.0) and v.autopilot.fin_max == math.radians(25.0)
    assert v.current.tolist() == [0.0, 0.2, 0.0] and not v.course_compensation
    assert v.autopilot.setpoint_tau == pytest.approx(4.0)
    assert make_vehicle(_with_vehicle(current=[0.0, 0.2, 0.0])).course_compensation


# ---------------------------------------------------------------- the autopilot's response


def test_response_factor_one_is_the_tuned_autopilot_exactly():
    base = HeadingDepthAutopilot()
    for name, value in response_gains(1.0).items():
        assert getattr(base, name) == value
    runs = []
    for auv in (AUV(), AUV(autopilot_speed=1.0)):
        s = auv.reset([0.0, 0.0, -40.0], yaw=0.0)
        for k in range(200):
            s = auv.step([math.cos(0.02 * k), math.sin(0.02 * k), 0.05], 0.1)
        runs.append(s)
    np.testing.assert_array_equal(runs[0].position, runs[1].position)
    np.testing.assert_array_equal(runs[0].actuators, runs[1].actuators)


def _time_to_half_turn(factor: float) -> float:
    """Seconds for the heading to cover 5 of a 10 deg set-point step (a large step is
    followed at the set-point rate limit, a fact of the vehicle the factor keeps)."""
    auv = AUV(autopilot_speed=factor)
    s = auv.reset([0.0, 0.0, -40.0], yaw=0.0)
    d = [math.cos(math.radians(10.0)), math.sin(math.radians(10.0)), 0.0]
    while s.yaw < math.radians(5.0):
        s = auv.step(d, 0.05)
        assert s.t < 60.0
    return s.t


def test_a_faster_autopilot_turns_sooner_and_a_slower_one_later():
    slow, base, fast = (_time_to_half_turn(k) for k in (0.5, 1.0, 2.0))
    assert slow > base + 0.3 and fast < base - 0.15  # 2.55 s, 2.05 s, 1.8 s


def test_response_factor_is_bounded_and_needs_the_default_autopilot():
    with pytest.raises(ConfigError, match="autopilot_speed"):
        AUV(autopilot_speed=3.0)
    with pytest.raises(ConfigError, match="autopilot_speed"):
        AUV(autopilot_speed=0.5, autopilot=HeadingDepthAutopilot())


# ---------------------------------------------------------------- generator parameters


def test_generator_defaults_change_nothing():
    g = GENERATORS["pillar_field"]
    plain = generate("pillar_field", 3)
    spelled = generate("pillar_field", 3, vehicle="auv", speed=1.5, fin_max_deg=15.0,
                       autopilot_speed=1.0, cross_current=0.0, sensor_range=30.0,
                       course_compensation=True, variant="")
    assert spelled.scenario_hash() == plain.scenario_hash()
    assert plain.vehicle == load_scenario("vertical-3d").vehicle
    assert {"vehicle", "speed", "cross_current", "sensor_range", "variant"} <= set(g.params)
    assert "speed" not in GENERATORS["random_circles"].params  # 2D: the point robot's own


def test_generator_variants_same_world_other_vehicle_and_sensor():
    base = generate("sphere_forest", 4, density=0.002)
    v = generate("sphere_forest", 4, density=0.002, vehicle="auv-prestero", speed=2.4,
                 fin_max_deg=25.0, autopilot_speed=2.0, cross_current=-0.2,
                 sensor_range=60.0, variant="fast-60")
    assert v.obstacles == base.obstacles
    assert v.name == "sphere_forest-fast-60-4" and base.name == "sphere_forest-4"
    assert (v.vehicle.preset, v.vehicle.speed, v.vehicle.fin_max_deg,
            v.vehicle.autopilot_speed) == ("auv-prestero", 2.4, 25.0, 2.0)
    assert v.vehicle.current == (0.0, -0.48, 0.0)  # 20 % of 2.4 m/s, to the right
    assert v.sensor.range == 60.0 and v.sensor.model == "beams"
    assert v.duration == pytest.approx(base.duration * 1.5 / 2.4, abs=1e-3)  # the speed's


@pytest.mark.parametrize(
    ("params", "key"),
    [
        ({"speed": 1.1}, "speed"),
        ({"speed": 2.5}, "speed"),
        ({"fin_max_deg": 9.0}, "fin_max_deg"),
        ({"fin_max_deg": 26.0}, "fin_max_deg"),
        ({"autopilot_speed": 2.5}, "autopilot_speed"),
        ({"cross_current": 0.21}, "cross_current"),
        ({"sensor_range": 5.0}, "sensor_range"),
        ({"vehicle": "point"}, "vehicle"),
        ({"course_compensation": "no"}, "course_compensation"),
        ({"variant": "has space"}, "variant"),
        ({"variant": "-dash"}, "variant"),
    ],
)
def test_generator_variant_parameters_are_checked(params, key):
    with pytest.raises(ConfigError, match=f"seabed_ridges.{key}:"):
        generate("seabed_ridges", 0, **params)
