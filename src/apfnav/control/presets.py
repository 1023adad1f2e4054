"""Every named controller parameter set, and nothing else holds one.

The default of every simulated run is not a preset: it is the design for the scenario's
own vehicle and sensor (:func:`apfnav.sim.designed.scenario_design`). A preset replaces
that base: ``[controller] preset = "NAME"`` in a scenario file or a suite's overrides (the
table's other keys override it, key by key); in Python, :func:`preset_config`.

- ``paper``: the paper's logic literally (:class:`~apfnav.ControllerConfig` defaults; in
  the simulator with the vehicle's facts ``sensor_range``, ``reaction_distance`` and
  ``deadlock_window`` of :func:`apfnav.sim.build.vehicle_hints`): kept to show what the
  design adds.
- the others are computed by :func:`apfnav.control.design.design` from a named vehicle
  profile (:data:`apfnav.control.profiles.NAMED_VEHICLES`) and a sensor, when this module
  is imported, so they cannot drift from the method: ``auv`` (REMUS 100, the paper's three
  beams, 30 m), ``auv-fls`` (REMUS 100, the forward-looking sonar, 30 m), ``point-robot``
  (the paper's 2D point robot, all-round sensor, 8 m) and ``barn`` (BARN's Jackal class
  robot, 2D LiDAR 30 m over 270 deg).

Lengths in m, times in s.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from apfnav.control.config import ControllerConfig
from apfnav.control.design import design
from apfnav.control.profiles import NAMED_VEHICLES, SensorProfile
from apfnav.errors import ConfigError, unknown_names

__all__ = ["DESIGNED_FROM", "PRESETS", "REMOVED", "check_preset", "preset", "preset_config",
           "split_preset"]

DESIGNED_FROM: Mapping[str, tuple[str, SensorProfile]] = MappingProxyType({
    "auv": ("remus100", SensorProfile.paper_beams(30.0)),
    "auv-fls": ("remus100", SensorProfile.forward_looking(30.0)),
    "point-robot": ("point", SensorProfile(range=8.0, kind="omni")),
    "barn": ("jackal", SensorProfile(range=30.0, kind="lidar", fov_deg=270.0)),
})
"""Designed preset name -> (vehicle profile name, sensor profile)."""

PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    "paper": MappingProxyType({}),
    **{name: MappingProxyType(dict(design(NAMED_VEHICLES[v], s).values))
       for name, (v, s) in DESIGNED_FROM.items()},
})
"""The named parameter sets (module docstring), name -> read-only field mapping."""

REMOVED: Mapping[str, str] = MappingProxyType({
    "barn-clutter": "the hand-picked clutter set of apfnav 0.1 is gone: the design for the "
                    "vehicle and the sensor is the default (drop the preset key), or "
                    "preset = \"barn\"",
})
"""Preset names of earlier versions -> what to write instead."""


def check_preset(name: Any) -> str:
    """``name`` if it is a preset; else :class:`~apfnav.errors.ConfigError` naming the
    presets (or what replaced a removed one)."""
    if isinstance(name, str) and name in PRESETS:
        return name
    if isinstance(name, str) and name in REMOVED:
        raise ConfigError(f"{name}: {REMOVED[name]}")
    raise ConfigError(unknown_names([str(name)], list(PRESETS), "controller preset"))


def preset(name: str) -> dict[str, Any]:
    """A new dict of the preset ``name``'s fields; an unknown name raises
    :class:`~apfnav.errors.ConfigError` naming the presets."""
    return dict(PRESETS[check_preset(name)])


def preset_config(name: str, **overrides: Any) -> ControllerConfig:
    """The :class:`~apfnav.ControllerConfig` of preset ``name`` with ``overrides`` (e.g.
    the vehicle's ``sensor_range`` and ``reaction_distance``) on top."""
    return ControllerConfig().with_overrides(**{**preset(name), **overrides})


def split_preset(table: Mapping[str, Any]) -> tuple[str | None, dict[str, Any]]:
    """(the checked ``preset`` name of a ``[controller]`` table or None, the rest)."""
    rest = {k: v for k, v in table.items() if k != "preset"}
    return (check_preset(table["preset"]) if "preset" in table else None), rest
