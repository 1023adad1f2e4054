"""``[sensor] model = "fls"``: the forward-looking multibeam sonar as a named sensor kind,
the same beams as the generators' ``sensor = "fls"`` fan, and its profile."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from apfnav.control.profiles import SensorProfile, fls_beams_deg
from apfnav.errors import ScenarioError
from apfnav.scenarios import load_scenario, parse_scenario
from apfnav.scenarios.generators import _fls_beams, generate
from apfnav.scenarios.schema import Scenario
from apfnav.sim.identify import sensor_profile
from apfnav.sim.simulate import make_sensor, simulate


def _with_sensor(sensor: dict, base: str = "vertical-3d") -> Scenario:
    data = load_scenario(base).to_toml_dict()
    data["sensor"] = sensor
    return Scenario.from_dict(data, "test")


def test_the_default_fan_is_the_generators_fan_float_for_float():
    s = _with_sensor({"model": "fls", "range": 30.0})
    paper = load_scenario("vertical-3d").to_toml_dict()["sensor"]["beams"]
    built = [(b["azimuth_deg"], b["elevation_deg"]) for b in _fls_beams(paper)]
    got = [(b.azimuth_deg, b.elevation_deg) for b in s.sensor.beams]
    assert len(got) == 77 and [tuple(map(repr, b)) for b in got] == [
        tuple(map(repr, b)) for b in built]
    assert all(b.rays == 1 and b.cone_width_deg == 0.0 for b in s.sensor.beams)


def test_schema_simulator_and_profile_agree():
    s = _with_sensor({"model": "fls", "range": 45.0})
    profile = SensorProfile.forward_looking(45.0)
    assert sensor_profile(make_sensor(s)) == profile == s.sensor.profile()
    narrow = _with_sensor({"model": "fls", "range": 20.0, "fan_width_deg": 90.0,
                           "fan_beams": 19})
    azimuths = sorted({b.azimuth_deg for b in narrow.sensor.beams if b.elevation_deg == 0.0})
    assert azimuths == [float(a) for a in range(-45, 46, 5)]
    assert len(narrow.sensor.beams) == 2 + 3 * 19
    assert (sensor_profile(make_sensor(narrow))
            == SensorProfile.forward_looking(20.0, 90.0, 19) == narrow.sensor.profile())
    assert SensorProfile.forward_looking(20.0, 90.0, 19).beams_deg == fls_beams_deg(90.0, 19)


def test_round_trip_writes_the_kind_not_the_beams():
    s = _with_sensor({"model": "fls", "range": 30.0, "fan_beams": 13})
    table = s.to_toml_dict()["sensor"]
    assert table["model"] == "fls" and "beams" not in table and table["fan_beams"] == 13
    back = parse_scenario(s.to_toml(), "rt")
    assert back.scenario_hash() == s.scenario_hash() and back.sensor.beams == s.sensor.beams


@pytest.mark.parametrize(
    ("sensor", "field", "text"),
    [
        ({"fan_beams": 1}, "sensor.fan_beams", "[2, 300]"),
        ({"fan_beams": 301}, "sensor.fan_beams", "[2, 300]"),
        ({"fan_width_deg": 0.0}, "sensor.fan_width_deg", "(0, 180]"),
        ({"fan_width_deg": 181.0}, "sensor.fan_width_deg", "(0, 180]"),
        ({"beams": [{"azimuth_deg": 0.0}]}, "sensor.beams", "only a beams sensor"),
        ({"rays": 8}, "sensor.rays", "only omni and lidar"),
        ({"fov_deg": 90.0}, "sensor.fov_deg", "only a lidar"),
    ],
)
def test_bad_fls_tables_name_the_field(sensor, field, text):
    with pytest.raises(ScenarioError) as info:
        _with_sensor({"model": "fls", "range": 30.0, **sensor})
    assert field in str(info.value) and text in str(info.value)


def test_fan_keys_only_for_fls_and_fls_only_in_3d():
    with pytest.raises(ScenarioError, match="sensor.fan_beams: only an fls sensor"):
        _with_sensor({"model": "beams", "range": 30.0, "fan_beams": 9})
    with pytest.raises(ScenarioError, match="sensor.model"):
        _with_sensor({"model": "fls", "range": 10.0}, base="deadlock-2d")


def _trajectory_hash(result) -> str:
    t = result.trajectory
    h = hashlib.sha256()
    for key in ("t", "position", "attitude", "actuators"):
        h.update(np.ascontiguousarray(getattr(t, key)).tobytes())
    return h.hexdigest()


def test_generated_fls_worlds_name_the_kind_and_fly_as_the_explicit_beams():
    """``sensor = "fls"`` in a generator now writes ``model = "fls"``; the run is the one
    of the 77 explicit beams the generator wrote before, bit for bit."""
    s = generate("pillar_field", 4, sensor="fls", max_duration=20.0)
    assert s.sensor.model == "fls" and len(s.sensor.beams) == 77
    data = s.to_toml_dict()
    paper = load_scenario("vertical-3d").to_toml_dict()["sensor"]["beams"]
    data["sensor"] = {**data["sensor"], "model": "beams", "beams": _fls_beams(paper)}
    explicit = Scenario.from_dict(data, "explicit")
    assert explicit.sensor.beams == s.sensor.beams
    # sequential operation: it reacts to the returns and needs no design (fast)
    a, b = simulate(s, "sequential", 0), simulate(explicit, "sequential", 0)
    assert int(a.trajectory.detections.sum()) > 0
    assert _trajectory_hash(a) == _trajectory_hash(b)
    assert a.metrics == b.metrics
