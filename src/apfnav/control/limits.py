"""Physical limits of the controller's numbers, shared with the file bounds.

Generous bounds chosen so that everything the controller computes from a valid
:class:`~apfnav.control.config.ControllerConfig` stays finite (squares and inverse
squares of lengths, weights times them, step counts) and fits in memory; they catch unit
mistakes and garbage, not a judgement on any real vehicle. :mod:`apfnav.scenarios.bounds`
imports the ones that mean the same in scenario and suite files (the control layer never
imports the scenario layer).
"""

from __future__ import annotations

__all__ = [
    "MAX_CAPACITY",
    "MAX_COUNT",
    "MAX_DIRECTIONS",
    "MAX_DURATION",
    "MAX_GROWTH",
    "MAX_LENGTH",
    "MAX_MAGNITUDE",
    "MAX_REACH_HORIZON",
    "MAX_SEED",
    "MAX_SENSOR_RANGE",
    "MAX_SPEED",
    "MAX_VEHICLE_RADIUS",
    "MIN_LENGTH",
    "MIN_MAGNITUDE",
    "MIN_SPEED",
]

MIN_LENGTH = 1e-6
"""Smallest radius, edge length, grid spacing, goal radius, vehicle radius, sensor range, m."""
MAX_LENGTH = 1e6
"""Largest length, m (radii, distances, horizons)."""
MAX_VEHICLE_RADIUS = 1e3
"""Collision (hull) radius of the vehicle, m."""
MAX_SENSOR_RANGE = 1e5
"""Sensor range, m."""
MAX_DURATION = 1e8
"""Longest run, s (about three years); also the longest time parameter."""
MIN_SPEED = 1e-6
"""Slowest vehicle speed, m/s."""
MAX_SPEED = 50.0
"""Vehicle speed and each component of the water current, m/s."""
MAX_MAGNITUDE = 1e9
"""|x| of a dimensionless weight, gain or cost, and of every number in a file's free-form
tables (``[controller]``, ``[sequential]``, a suite's ``overrides`` / ``params``)."""
MIN_MAGNITUDE = 1e-12
"""Smallest |x| of a non-zero number (smaller ones underflow in the geometry)."""
MAX_CAPACITY = 100_000
"""Most obstacle coordinates a controller stores (its memory is allocated up front)."""
MAX_DIRECTIONS = 3_600
"""Most candidate directions of the lookahead descent (evaluated every step)."""
MAX_COUNT = 1_000_000
"""Largest other integer count (``alternation_steps``)."""
MAX_REACH_HORIZON = 5_000.0
"""Longest predicted path of the reachable descent, m (its paths are sampled at most 1 m
apart, for up to 360 x 5 candidates each step)."""
MAX_GROWTH = 1e3
"""Largest growth factor per repeated escape."""

MAX_SEED = 2**32 - 1
"""Largest seed of a run, of a generator block or of a command-line ``--seed``."""
