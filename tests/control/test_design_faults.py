"""The design's rules for a faulty sensor (apfnav.control.design, the fault-related
parts): confirmation from the false echoes a scan returns (``SensorProfile.ray_count x
false_rate``), and the ray count of an all-round profile it needs."""

from __future__ import annotations

import dataclasses

import pytest

import apfnav
from apfnav.control.design import FREE_CONSTANTS, design
from apfnav.control.profiles import NAMED_VEHICLES, OMNI_RAYS, SensorProfile
from apfnav.errors import ConfigError
from apfnav.sim.designed import scenario_design

REMUS = NAMED_VEHICLES["remus100"]
POINT = NAMED_VEHICLES["point"]


def confirm(vehicle, sensor: SensorProfile, false_rate: float) -> int:
    return design(vehicle, dataclasses.replace(sensor, false_rate=false_rate)).config.confirm_hits


def test_ray_count_of_each_kind():
    assert SensorProfile.paper_beams(30.0).ray_count == 3
    assert SensorProfile.forward_looking(30.0).ray_count == 77
    assert SensorProfile(8.0, kind="lidar").ray_count == 720
    assert SensorProfile(8.0, kind="lidar", rays=90).ray_count == 90
    assert SensorProfile(8.0, kind="omni").ray_count == OMNI_RAYS == 64


def test_confirmation_grows_with_the_false_echoes_a_scan():
    unit = FREE_CONSTANTS["confirm_false_echoes"]
    assert unit == 0.15
    beams, omni = SensorProfile.paper_beams(30.0), SensorProfile(8.0, kind="omni")
    assert confirm(REMUS, beams, 0.0) == 1  # no false echoes: the paper's
    assert confirm(REMUS, beams, 0.01) == 2  # 0.03 a scan (faults-3d)
    assert confirm(REMUS, beams, 0.04) == 2  # 0.12 a scan
    assert confirm(REMUS, beams, 0.06) == 3  # 0.18 a scan
    assert confirm(POINT, omni, 0.01) == 6  # 64 rays: 0.64 a scan, 2 + floor(4.27)
    assert confirm(POINT, SensorProfile(8.0, kind="lidar", rays=8), 0.01) == 2  # 0.08
    lidar = SensorProfile(8.0, kind="lidar")  # 720 rays
    assert confirm(POINT, lidar, 1e-4) == 2  # 0.072 a scan
    assert confirm(POINT, lidar, 1e-3) == 6  # 0.72
    assert confirm(POINT, lidar, 0.01) == 16  # 7.2: the cap (ControllerConfig's largest)
    rates = [1e-5, 1e-4, 3e-4, 1e-3, 2e-3, 0.01, 1.0]
    hits = [confirm(POINT, lidar, r) for r in rates]
    assert hits == sorted(hits) and all(2 <= h <= 16 for h in hits)
    d = design(POINT, dataclasses.replace(omni, false_rate=0.01))
    assert "0.64 a scan over 64 rays" in d.reasons["confirm_hits"]
    assert "seen 6 times" in d.reasons["confirm_hits"]
    # the constant is a free constant: replacing it moves the rule
    loose = design(POINT, dataclasses.replace(omni, false_rate=0.01),
                   constants={"confirm_false_echoes": 1.0})
    assert loose.config.confirm_hits == 2


def test_a_noisy_range_merges_two_standard_deviations_up_to_five_hull_radii():
    assert FREE_CONSTANTS["merge_noise_stds"] == 2.0
    assert FREE_CONSTANTS["merge_noise_hulls"] == 5.0
    omni = SensorProfile(8.0, kind="omni")
    clean = design(POINT, omni).values["merge_distance"]
    assert clean == pytest.approx(0.6)  # the hull's diameter
    for noise, merge in [(0.1, 0.6), (0.3, 0.6), (0.5, 1.0), (0.7, 1.4), (2.0, 1.5)]:
        d = design(POINT, dataclasses.replace(omni, noise_std=noise))
        assert d.values["merge_distance"] == pytest.approx(merge), noise
        assert ("standard deviation" in d.reasons["merge_distance"]) == (merge > clean)
    beams = SensorProfile.paper_beams(30.0)  # the AUV: 2h = 1 m already covers 0.5 m
    assert design(REMUS, dataclasses.replace(beams, noise_std=0.5)).values[
        "merge_distance"] == pytest.approx(1.0)
    assert design(REMUS, dataclasses.replace(beams, noise_std=2.0)).values[
        "merge_distance"] == pytest.approx(2.5)  # 5 h
    # the dense-scan rule keeps its own merge (its weight counts coordinates that far apart)
    lidar = SensorProfile(8.0, kind="lidar")
    jackal = NAMED_VEHICLES["jackal"]
    assert design(jackal, dataclasses.replace(lidar, noise_std=0.5)).values == design(
        jackal, lidar).values
    with pytest.raises(ConfigError, match=r"SensorProfile.noise_std: expected a finite"):
        SensorProfile(8.0, kind="omni", noise_std=-0.1)


def test_the_designed_confirmation_rides_out_an_all_round_sensors_false_echoes():
    # deadlock-2d's point robot, 72 rays, 1 % false echoes: 0.72 a scan. Two hits let
    # chance pairs of echoes push it into an obstacle; the design's six do not.
    base = apfnav.load_scenario("deadlock-2d")
    noisy = base.model_copy(update={"sensor": base.sensor.model_copy(
        update={"false_rate": 0.01})})
    two = apfnav.simulate(noisy, "potential", 1, overrides={"confirm_hits": 2},
                          record_hits=False)
    designed = apfnav.simulate(noisy, "potential", 1, record_hits=False)
    assert scenario_design(noisy).config.confirm_hits == 6  # 64 rays assumed: 0.64
    assert two.metrics["collided"]
    assert designed.metrics["success"] and not designed.metrics["collided"]

