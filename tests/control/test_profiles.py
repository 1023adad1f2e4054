"""VehicleProfile and SensorProfile: validation naming the field, derived facts, file form,
and the sensor presets matching what the simulator and the generators build."""

from __future__ import annotations

import dataclasses
import math

import pytest

import apfnav
from apfnav.control.profiles import SensorProfile, VehicleProfile
from apfnav.errors import ConfigError

AUV = {
    "speed": 1.5,
    "speed_range": (1.2, 2.5),
    "turn_radius": 20.8,
    "nomoto_time_constant": 1.4,
    "nomoto_gain": 0.28,
    "heading_lag": 1.7,
    "overshoot": math.radians(0.2),
    "max_pitch": math.radians(21.0),
    "max_climb_rate": 0.5,
    "can_stop": False,
    "can_turn_on_spot": False,
    "hull_radius": 0.5,
    "dimension": 3,
}
ROBOT = {
    "speed": 2.0,
    "speed_range": (0.0, 2.0),
    "turn_radius": 0.0,
    "nomoto_time_constant": 0.17,
    "heading_lag": 0.23,
    "overshoot": 0.0,
    "can_stop": True,
    "can_turn_on_spot": True,
    "hull_radius": 0.22,
    "dimension": 2,
}


def test_public_names():
    assert apfnav.VehicleProfile is VehicleProfile
    assert apfnav.SensorProfile is SensorProfile
    assert {"VehicleProfile", "SensorProfile"} <= set(apfnav.__all__)


def test_valid_profiles_and_derived_facts():
    auv = VehicleProfile(**AUV)
    assert auv.max_turn_rate == pytest.approx(1.5 / 20.8)
    assert auv.lag_distance == pytest.approx(1.5 * 1.7)
    robot = VehicleProfile(**ROBOT)
    assert robot.max_turn_rate == math.inf
    assert robot.nomoto_gain is None and robot.max_pitch is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        auv.speed = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("field", "value", "allowed"),
    [
        ("speed", 0.0, "(0, 50] m/s"),
        ("speed", math.nan, "(0, 50] m/s"),
        ("speed", 120.0, "(0, 50] m/s"),
        ("speed", "fast", "(0, 50] m/s"),
        ("turn_radius", -1.0, "[0, 10000] m"),
        ("nomoto_time_constant", math.inf, "[0, 1000] s"),
        ("nomoto_gain", 0.0, "(0, 1000] 1/s per rad"),
        ("heading_lag", -0.1, "[0, 1000] s"),
        ("overshoot", 4.0, "[0, 3.14159] rad"),
        ("max_pitch", math.radians(95.0), "(0, 1.5708] rad"),
        ("max_climb_rate", -0.5, "(0, 50] m/s"),
        ("hull_radius", 0.0, "(0, 100] m"),
        ("speed_range", (1.0,), "(lowest, highest)"),
        ("speed_range", (-1.0, 2.5), "[0, 50] m/s"),
        ("dimension", 4, "2 or 3"),
        ("can_stop", 0, "true or false"),
    ],
)
def test_vehicle_validation_names_field_and_range(field, value, allowed):
    with pytest.raises(ConfigError) as err:
        VehicleProfile(**{**AUV, field: value})
    text = str(err.value)
    assert text.startswith(f"VehicleProfile.{field}")
    assert allowed in text


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"speed": 3.0}, "speed_range"),  # speed above the range
        ({"can_stop": True}, "can_stop"),  # lowest speed 1.2 m/s
        ({"can_turn_on_spot": True}, "can_turn_on_spot"),  # turn radius 20.8 m
        ({"max_pitch": None, "max_climb_rate": None}, "max_pitch"),  # 3D without climb
        ({"dimension": 2}, "max_pitch"),  # 2D with climb limits
    ],
)
def test_vehicle_consistency(changes, field):
    with pytest.raises(ConfigError, match=rf"^VehicleProfile\.{field}"):
        VehicleProfile(**{**AUV, **changes})


def test_vehicle_file_form_round_trip():
    auv = VehicleProfile(**AUV)
    data = auv.to_dict()
    assert data["overshoot_deg"] == pytest.approx(0.2)
    assert data["max_pitch_deg"] == pytest.approx(21.0)
    assert "overshoot" not in data and data["speed_range"] == [1.2, 2.5]
    back = VehicleProfile.from_dict(data)
    for f in dataclasses.fields(VehicleProfile):
        assert getattr(back, f.name) == pytest.approx(getattr(auv, f.name), rel=1e-12)
    robot = VehicleProfile(**ROBOT)
    assert "nomoto_gain" not in robot.to_dict()
    assert VehicleProfile.from_dict(robot.to_dict()) == robot


def test_vehicle_file_form_errors():
    data = VehicleProfile(**AUV).to_dict()
    with pytest.raises(ConfigError,
                       match="overshot_deg: unknown key.*did you mean 'overshoot_deg'"):
        VehicleProfile.from_dict({**data, "overshot_deg": 1.0})
    del data["turn_radius"]
    with pytest.raises(ConfigError, match="missing key.*turn_radius"):
        VehicleProfile.from_dict(data)


# --------------------------------------------------------------------------- sensors


def test_paper_beams_match_the_simulator():
    from apfnav.sim.sensors import PAPER_BEAMS

    s = SensorProfile.paper_beams(range=30)
    assert s.kind == "beams" and s.range == 30.0
    assert s.azimuths == pytest.approx([b.azimuth for b in PAPER_BEAMS])
    assert s.elevations == pytest.approx([b.elevation for b in PAPER_BEAMS])
    assert s == SensorProfile(range=30, beams_deg=[(0, 0), (30, -30), (-30, -30)])
    assert s.max_azimuth == pytest.approx(math.radians(30.0))
    assert s.looks_ahead and s.forward_range == 30.0
    assert s.dimensions == {3}


def test_forward_looking_matches_the_generators():
    from apfnav.scenarios import generators

    paper = [{"azimuth_deg": a, "elevation_deg": e}
             for a, e in SensorProfile.paper_beams().beams_deg]
    built = [(b["azimuth_deg"], b["elevation_deg"]) for b in generators._fls_beams(paper)]
    fls = SensorProfile.forward_looking(range=30)
    assert list(fls.beams_deg) == built
    assert len(fls.beams_deg) == 2 + len(generators.FLS_AZIMUTHS_DEG) * len(
        generators.FLS_ELEVATIONS_DEG)
    assert fls.max_azimuth == pytest.approx(math.radians(60.0))
    assert fls.forward_range == 30.0


def test_omni_and_lidar():
    omni = SensorProfile(range=10, kind="omni")
    assert omni.max_azimuth == pytest.approx(math.pi)
    assert omni.looks_ahead and omni.forward_range == 10.0 and omni.dimensions == {2, 3}
    lidar = SensorProfile(range=30, kind="lidar")
    assert lidar.fov_deg == 270.0
    assert lidar.max_azimuth == pytest.approx(math.radians(135.0)) and lidar.dimensions == {2}
    assert SensorProfile(range=5, kind="lidar", fov_deg=90).max_azimuth == pytest.approx(
        math.pi / 4)


def test_looking_ahead_needs_a_level_forward_beam():
    down = SensorProfile(range=30, beams_deg=[(30, -30), (-30, -30)])
    assert not down.looks_ahead and down.forward_range == 0.0
    side = SensorProfile(range=30, beams_deg=[(30, 0), (-100, 0)])
    assert side.looks_ahead
    assert side.forward_range == pytest.approx(30 * math.cos(math.radians(30)))
    assert side.max_azimuth == pytest.approx(math.radians(100))
    wrapped = SensorProfile(range=30, beams_deg=[(350, 0)])  # 10 deg to starboard
    assert wrapped.max_azimuth == pytest.approx(math.radians(10))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"range": 0, "beams_deg": [(0, 0)]}, r"SensorProfile\.range: expected .*\(0, 100000\] m"),
        ({"range": 30}, r"SensorProfile\.beams_deg: a beam sonar needs at least one"),
        ({"range": 30, "beams_deg": [(0, 95)]},
         r"SensorProfile\.beams_deg\[0\]\.elevation: expected .*\[-90, 90\] deg"),
        ({"range": 30, "beams_deg": [(0, 0), (400, 0)]},
         r"SensorProfile\.beams_deg\[1\]\.azimuth: expected .*\[-360, 360\] deg"),
        ({"range": 30, "beams_deg": [(0,)]}, r"SensorProfile\.beams_deg\[0\]: expected"),
        ({"range": 30, "kind": "omni", "beams_deg": [(0, 0)]},
         r"SensorProfile\.beams_deg: only kind='beams'"),
        ({"range": 30, "kind": "sonar"}, r"SensorProfile\.kind: expected one of beams"),
        ({"range": 30, "kind": "lidar", "fov_deg": 400}, r"SensorProfile\.fov_deg: expected"),
        ({"range": 30, "kind": "omni", "fov_deg": 90}, r"SensorProfile\.fov_deg: only"),
    ],
)
def test_sensor_validation_names_field(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        SensorProfile(**kwargs)
