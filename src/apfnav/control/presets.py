"""Every named controller parameter set, and nothing else holds one.

A preset is a read-only mapping of :class:`~apfnav.ControllerConfig` field names to
values, applied on top of the defaults (and, in the simulator, on top of the vehicle's
facts: ``sensor_range``, ``reaction_distance``, ``deadlock_window``). Scenario files use
one with ``[controller] preset = "NAME"`` (the table's other keys override it, key by
key); in Python, :func:`preset_config`. Lengths in m, times in s.

- ``paper``: the paper's logic literally (:class:`~apfnav.ControllerConfig` defaults).
- ``point-robot``: an ideal robot that stops and turns at once (``deadlock-2d`` and the
  generated 2D worlds).
- ``auv``: the REMUS 100 class AUV with the paper's three sonar beams (``vertical-3d``,
  ``horizontal-3d`` and the generated 3D worlds).
- ``auv-fls``: the same AUV with a forward-looking sonar (generated ``sensor = "fls"``
  worlds): the reachable descent on the present turn over 65 m.
- ``barn``: BARN's ground robot (0.22 m disc, 2 m/s, 2D LiDAR) with the paper's logic at
  the benchmark's scale.
- ``barn-clutter``: ``barn`` plus the clutter extensions (clearance law, lookahead
  descent, speed control).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from apfnav.control.config import ControllerConfig, flatten_table, merge_tables, nested_table
from apfnav.errors import ConfigError, unknown_names

__all__ = ["PRESETS", "expand", "preset", "preset_config", "preset_difference"]

_PAPER: dict[str, Any] = {}

_POINT_ROBOT: dict[str, Any] = {
    # no rise of the weights on approach: the rise makes a vehicle that cannot stop turn
    # away sooner (the AUV); this robot stops and turns at once, and the rise only steepens
    # the walls of a passable gap into a barrier at its mouth, where the robot deadlocks
    "approach_gain": 0.0,
    # each repeated escape goes twice as far: doubling is the standard search for an
    # unknown distance (the trap's size), so the escape that clears it comes within few
    # repeats
    "escape_growth": 2.0,
}

_AUV: dict[str, Any] = {
    "w_o": 0.3,                 # one stored coordinate balances the goal's pull at 0.55 x 20.8 m
    "braking_factor": 0.6,      # it cannot stop: 40 % of a braking push steers it instead
    "path_halfwidth": 6.0,      # m: coordinates 6 m off the line to the goal count half
    "approach_distance": 30.0,  # m: weights rise as it closes within the sensor range
    # m, about two turn radii: the goal's pull grows inside it, so the vehicle does not
    # graze past the goal and loop back
    "near_goal_distance": 40.0,
}

_AUV_FLS: dict[str, Any] = {
    **_AUV,
    # the reachable descent (paths of the turning radius, a 0.5 m hull), on the present
    # turn, counting progress only up to a path's first contact, over 65 m (half a turn of
    # the 20.8 m radius): the sonar has seen the water those paths cross
    "descent": "reachable",
    "body_radius": 0.5,
    "reach_carry_turn": True,
    "reach_truncate": True,
    "reach_horizon": 65.0,
}

# The lengths of the paper's logic scale with the sensor range; a 30 m LiDAR in a 5 m wide
# arena would make them absurd (detections 1.5 m apart merged into one), so they are given
# in metres at the scale of the robot and of the benchmark's passages (0.75 m at the
# narrowest).
_BARN: dict[str, Any] = {
    "reaction_distance": 0.5,   # m: the robot stops from 2 m/s in 1 m, turns in place
    "w_o": 0.2,                 # the best of 0.05, 0.1, 0.2, 0.5, 1 on 30 worlds
    "capacity": 256,            # stored coordinates: enough for the cylinders within reach
    "merge_distance": 0.1,      # m: below the 0.15 m lattice, so cylinders stay apart
    "forget_distance": 2.0,     # m: passed obstacles are forgotten 2 m behind
    "influence_distance": 2.0,  # m: coordinates beyond 2 m have no effect
    "path_halfwidth": 1.0,      # m
    "approach_distance": 1.0,   # m
    "near_goal_distance": 1.0,  # m
    "min_progress": 0.3,        # m
    "escape_distance": 1.0,     # m
    "pin_radius": 1.0,          # m
    "deadlock_window": 4.0,     # s: 8 m of travel at top speed
    "escape_duration": 10.0,    # s
}

_BARN_CLUTTER: dict[str, Any] = {
    **_BARN,
    "repulsion_law": "clearance",   # push diverges where the hull touches, 0 beyond reach
    "body_radius": 0.22,            # m: the robot's disc
    "influence_distance": 1.0,      # m: centre distance where a coordinate stops pushing
    "w_o": 0.02,                    # obstacle weight (units of reaction_distance^2)
    "descent": "lookahead",         # step to the lowest potential among free directions
    "lookahead_inertia": 0.1,       # m of progress a reversal must be worth
    "memory_relevance": "distance",  # a full memory drops the farthest entries
    "speed_clearance": 1.5,         # m of free way ahead for full speed
    "slow_clearance": 1.0,          # m of hull clearance ahead for full speed
    "speed_margin": 0.05,           # m added to the hull for the free-way corridor
    "min_speed": 0.02,              # fraction of top speed while the way is open
}

PRESETS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    "paper": MappingProxyType(_PAPER),
    "point-robot": MappingProxyType(_POINT_ROBOT),
    "auv": MappingProxyType(_AUV),
    "auv-fls": MappingProxyType(_AUV_FLS),
    "barn": MappingProxyType(_BARN),
    "barn-clutter": MappingProxyType(_BARN_CLUTTER),
})
"""The named parameter sets (module docstring), name -> read-only field mapping."""


def preset(name: str) -> dict[str, Any]:
    """A new dict of the preset ``name``'s fields; an unknown name raises
    :class:`~apfnav.errors.ConfigError` naming the presets."""
    if not isinstance(name, str) or name not in PRESETS:
        raise ConfigError(unknown_names([str(name)], list(PRESETS), "controller preset"))
    return dict(PRESETS[name])


def preset_config(name: str, **overrides: Any) -> ControllerConfig:
    """The :class:`~apfnav.ControllerConfig` of preset ``name`` with ``overrides`` (e.g.
    the vehicle's ``sensor_range`` and ``reaction_distance``) on top."""
    return ControllerConfig().with_overrides(**{**preset(name), **overrides})


def expand(table: Mapping[str, Any]) -> dict[str, Any]:
    """A file's ``[controller]`` table with its ``preset`` key (if any) replaced by the
    preset's fields, the table's other keys on top (:func:`~apfnav.control.config.
    merge_tables`); in the file form (:func:`~apfnav.control.config.nested_table`)."""
    if "preset" not in table:
        return dict(table)
    rest = {k: v for k, v in table.items() if k != "preset"}
    return nested_table(merge_tables(preset(table["preset"]), flatten_table(rest)))


def preset_difference(name: str, base: str) -> dict[str, Any]:
    """The fields of preset ``name`` that preset ``base`` lacks or sets otherwise (what
    ``name`` adds on top of ``base``)."""
    on, under = preset(name), preset(base)
    return {k: v for k, v in on.items() if k not in under or under[k] != v}
