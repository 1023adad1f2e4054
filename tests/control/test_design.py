"""The parameter design of :mod:`apfnav.control.design`: against today's presets, valid,
deterministic."""

from __future__ import annotations

import dataclasses
import math
import time
import tomllib

import pytest

from apfnav.control.config import ControllerConfig
from apfnav.control.design import FREE_CONSTANTS, design
from apfnav.control.presets import preset_config
from apfnav.control.profiles import SensorProfile, VehicleProfile

REMUS = VehicleProfile(speed=1.5, speed_range=(1.2, 2.5), turn_radius=20.8,
                       nomoto_time_constant=1.4, heading_lag=1.7, overshoot=0.0,
                       hull_radius=0.5, dimension=3, can_stop=False, can_turn_on_spot=False,
                       max_pitch=math.radians(21.0), max_climb_rate=0.5)
POINT = VehicleProfile(speed=1.0, speed_range=(0.0, 1.0), turn_radius=0.0,
                       nomoto_time_constant=0.0, heading_lag=0.0, overshoot=0.0,
                       hull_radius=0.3, dimension=2, can_stop=True, can_turn_on_spot=True)
UNICYCLE = dataclasses.replace(POINT, speed=2.0, speed_range=(0.0, 2.0), heading_lag=0.23,
                               nomoto_time_constant=0.17, hull_radius=0.22)
SENSORS = [SensorProfile.paper_beams(30.0), SensorProfile.forward_looking(30.0),
           SensorProfile(range=8.0, kind="omni"), SensorProfile(range=10.0, kind="lidar"),
           SensorProfile.forward_looking(12.0)]

# Tolerance of "close to the preset": 20 % on each designed length and weight that the
# preset (with the simulator's vehicle hints) also sets; the obstacle weight is compared
# as the balance distance sqrt(w_o) * reaction_distance (what sets the push), since the
# design counts the lag run in reaction_distance and the preset does not.
REL = 0.20
AUV_HINTS = {"sensor_range": 30.0, "reaction_distance": 20.8,
             "deadlock_window": 0.5 * math.pi * 20.8 / 1.5}


def balance(cfg) -> float:
    return math.sqrt(cfg.w_o / cfg.w_d) * cfg.reaction_distance


def assert_close(designed, preset, names):
    d, p = designed.resolved(), preset.resolved()
    assert balance(d) == pytest.approx(balance(p), rel=REL)
    for name in names:
        assert getattr(d, name) == pytest.approx(getattr(p, name), rel=REL), name


def test_remus_paper_beams_is_close_to_preset_auv():
    d = design(REMUS, SensorProfile.paper_beams(30.0))
    p = preset_config("auv", **AUV_HINTS)
    assert d.config.descent == "gradient" and p.descent == "gradient"
    assert d.values["braking_factor"] == pytest.approx(0.6)
    assert d.values["reaction_distance"] == pytest.approx(20.8 + 1.5 * 1.7)
    assert_close(d.config, p, ["sensor_range", "braking_factor", "path_halfwidth",
                               "approach_distance", "near_goal_distance", "influence_distance",
                               "escape_distance", "pin_radius", "deadlock_window"])
    assert d.config.speed_clearance == 0.0 and p.speed_clearance == 0.0


def test_remus_fls_is_close_to_preset_auv_fls():
    d = design(REMUS, SensorProfile.forward_looking(30.0))
    p = preset_config("auv-fls", **AUV_HINTS)
    assert d.config.descent == "reachable"
    assert d.values["reaction_distance"] == pytest.approx(20.8)  # the arc's radius
    assert d.config.reach_carry_turn and d.config.reach_truncate
    assert_close(d.config, p, ["sensor_range", "braking_factor", "path_halfwidth",
                               "near_goal_distance", "reach_horizon", "reach_delay",
                               "body_radius", "w_o"])


def test_point_robot_omni_is_close_to_preset_point_robot():
    d = design(POINT, SensorProfile(range=8.0, kind="omni"))
    p = preset_config("point-robot", sensor_range=8.0)
    assert d.config.descent == "gradient"
    assert d.values["w_o"] == 1.0 and d.values["reaction_distance"] == pytest.approx(0.8)
    assert d.values["approach_gain"] == 0.0 and d.values["escape_growth"] == 2.0
    assert_close(d.config, p, ["sensor_range", "braking_factor", "path_halfwidth",
                               "near_goal_distance", "influence_distance", "forget_distance",
                               "escape_distance", "pin_radius", "deadlock_window",
                               "escape_duration"])


def test_a_vehicle_that_can_stop_gets_braking_factor_one():
    for vehicle in (POINT, UNICYCLE, dataclasses.replace(REMUS, speed_range=(0.0, 2.5),
                                                         can_stop=True)):
        assert design(vehicle, SensorProfile(range=10.0, kind="omni")
                      ).values["braking_factor"] == 1.0
    assert design(REMUS, SensorProfile.paper_beams()).values["braking_factor"] < 1.0


@pytest.mark.parametrize("vehicle", [REMUS, POINT, UNICYCLE,
                                     dataclasses.replace(REMUS, heading_lag=0.0)])
@pytest.mark.parametrize("sensor", SENSORS)
def test_every_design_is_valid_deterministic_and_explained(vehicle, sensor):
    t = time.perf_counter()
    d = design(vehicle, sensor)
    assert time.perf_counter() - t < 0.5
    assert isinstance(d.config, ControllerConfig)
    d.config.resolved()  # valid, lengths resolve
    assert ControllerConfig().with_overrides(**d.values) == d.config
    assert set(d.reasons) == set(d.values) and all(d.reasons.values())
    again = design(vehicle, sensor)
    assert again.values == d.values and again.toml() == d.toml()
    assert again.table() == d.table() and again.warnings == d.warnings
    # the TOML is the file form and reads back to the same configuration (4 digits)
    table = tomllib.loads(d.toml())["controller"]
    back = ControllerConfig.from_table(table)
    assert back.descent == d.config.descent
    assert back.w_o == pytest.approx(d.config.w_o, rel=1e-3)
    assert back.speed_clearance == pytest.approx(d.config.speed_clearance, rel=1e-3)
    for name in d.values:
        assert name in d.table()


def test_speed_control_only_where_slowing_helps():
    assert design(UNICYCLE, SensorProfile(range=10.0, kind="lidar")).config.speed_clearance > 0
    assert design(POINT, SensorProfile(range=8.0, kind="omni")).config.speed_clearance == 0
    assert design(REMUS, SensorProfile.forward_looking()).config.speed_clearance == 0


def test_warnings_carry_the_feasibility():
    short = design(REMUS, SensorProfile.forward_looking(12.0))
    assert any("sees 12 m ahead" in w for w in short.warnings)
    assert short.config.descent == "reachable"  # wide enough, if short
    assert design(REMUS, SensorProfile.forward_looking(30.0)).warnings == ()
    beams = design(REMUS, SensorProfile.paper_beams(30.0))
    assert any("0 deg either side" in w for w in beams.warnings)


def test_free_constants_are_one_read_only_table():
    assert "balance_fraction" in FREE_CONSTANTS and "braking_no_stop" in FREE_CONSTANTS
    with pytest.raises(TypeError):
        FREE_CONSTANTS["braking_no_stop"] = 0.5  # type: ignore[index]
    # seeded from preset auv: the REMUS balance distance is sqrt(0.3) x 20.8 m
    b = FREE_CONSTANTS["balance_fraction"] * (20.8 + 1.5 * 1.7)
    assert b == pytest.approx(math.sqrt(0.3) * 20.8, rel=0.02)


def test_the_reachable_clearance_counts_half_the_beam_gap_at_the_turn_away_distance():
    from apfnav.control.design import design
    from apfnav.control.feasibility import feasibility, level_spacing
    from apfnav.control.profiles import NAMED_VEHICLES, SensorProfile

    remus = NAMED_VEHICLES["remus100"]
    fls = SensorProfile.forward_looking(30.0)
    assert level_spacing(fls) == pytest.approx(math.radians(5.0))
    assert level_spacing(SensorProfile.paper_beams(30.0)) == 0.0  # one level beam
    assert level_spacing(SensorProfile(range=8.0, kind="omni")) == 0.0
    d_w = feasibility(remus, fls).wall_distance
    want = remus.hull_radius + remus.lag_distance + 0.5 * d_w * math.radians(5.0)
    assert design(remus, fls).values["reach_clearance"] == pytest.approx(want)
    coarse = SensorProfile(range=30.0, beams_deg=[(a, 0.0) for a in range(-60, 61, 10)])
    assert design(remus, coarse).values["reach_clearance"] > want  # wider gaps, more margin


def test_false_echoes_make_the_design_confirm_stored_coordinates():
    from apfnav.control.design import design
    from apfnav.control.profiles import NAMED_VEHICLES, SensorProfile
    from apfnav.errors import ConfigError

    remus = NAMED_VEHICLES["remus100"]
    clean = design(remus, SensorProfile.paper_beams(30.0))
    assert "confirm_hits" not in clean.values and clean.config.confirm_hits == 1
    noisy = SensorProfile(range=30.0, beams_deg=SensorProfile.paper_beams().beams_deg,
                          false_rate=0.01)
    d = design(remus, noisy)
    assert d.values["confirm_hits"] == 2 and "false echoes" in d.reasons["confirm_hits"]
    with pytest.raises(ConfigError, match="SensorProfile.false_rate"):
        SensorProfile(range=30.0, kind="omni", false_rate=1.5)


def test_the_reachable_paths_climb_no_steeper_than_the_vehicle():
    """3D reachable design: ``reach_climb_deg`` is the feasibility's climb angle (the
    smaller of max_pitch and asin(climb rate / v)); ``reach_path_model = "plan"`` where the
    paths (``L + pi R``) lie within the sensor's range, else the arc; 2D: neither."""
    from apfnav.control.feasibility import climb_angle

    d = design(REMUS, SensorProfile.forward_looking(30.0))
    want = math.degrees(min(math.radians(21.0), math.asin(0.5 / 1.5)))
    assert climb_angle(REMUS) == pytest.approx(math.radians(want))
    assert d.values["reach_climb_deg"] == pytest.approx(want)
    assert d.config.reach_climb_deg == pytest.approx(want)
    assert "reach_climb_deg" in d.reasons
    # REMUS: the paths (L + pi R = 68 m) reach past the 30 m fan: the arc
    assert d.config.reach_path_model == "arc"
    assert d.values["reach_horizon"] > 30.0
    # a tight turner (Prestero's REMUS: R 4 m): the paths lie within the fan's range
    tight = dataclasses.replace(REMUS, turn_radius=4.0, heading_lag=0.9)
    dt = design(tight, SensorProfile.forward_looking(30.0))
    assert dt.values["reach_horizon"] <= 30.0
    assert dt.config.reach_path_model == "plan" and dt.config.reach_climb_deg == pytest.approx(want)
    assert "within" in dt.reasons["reach_path_model"]
    # and a REMUS with a fan that sees past its paths
    assert design(REMUS, SensorProfile.forward_looking(80.0)).config.reach_path_model == "plan"
    weak = dataclasses.replace(REMUS, max_climb_rate=0.25)  # weaker stern planes
    assert design(weak, SensorProfile.forward_looking(30.0)).values["reach_climb_deg"] == (
        pytest.approx(math.degrees(math.asin(0.25 / 1.5))))
    flat = dataclasses.replace(REMUS, dimension=2, max_pitch=None, max_climb_rate=None)
    d2 = design(flat, SensorProfile(range=30.0, beams_deg=[(a, 0.0) for a in range(-60, 61, 5)]))
    assert d2.config.descent == "reachable" and "reach_climb_deg" not in d2.values
    assert d2.config.reach_climb_deg == 0.0 and d2.config.reach_path_model == "arc"
