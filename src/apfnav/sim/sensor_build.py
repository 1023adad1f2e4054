"""The simulated sensor of a scenario (:func:`make_sensor`), apart from the loop so that
the design of a scenario's parameters (:mod:`apfnav.sim.designed`) can read it."""

from __future__ import annotations

from typing import Any

from apfnav.sim import sensors

__all__ = ["make_sensor"]


def make_sensor(scenario: Any):
    """The sensor of ``scenario.sensor`` (its faults but dead beams, which
    :func:`apfnav.sim.navigation.equip` adds)."""
    s = scenario.sensor
    common = {"range": s.range, "noise_std": s.noise_std, "dropout": s.dropout,
              "false_rate": s.false_rate}
    if s.model == "omni":
        return sensors.OmniSensor(rays=s.rays, **common)
    if s.model == "lidar":
        return sensors.LidarSensor(fov=s.fov, rays=s.rays, **common)
    beams = tuple(
        sensors.Beam(b.azimuth, b.elevation, b.cone_width, b.rays) for b in s.beams
    ) or sensors.PAPER_BEAMS
    return sensors.BeamSensor(beams=beams, **common)
