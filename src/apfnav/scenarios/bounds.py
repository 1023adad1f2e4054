"""The limits of every number in scenario and suite files, in one place.

A value outside them is rejected on load with a message naming the file, the field and
the allowed range (``docs/scenario-format.md``, "Limits"). They are generous physical
bounds chosen so that everything the simulator computes from a valid file stays finite
(squares of lengths, step counts, ray counts) and fits in memory: a file within them
never makes the simulator raise ``OverflowError``, ``MemoryError`` or divide by zero.

The schema modules (:mod:`apfnav.scenarios.schema`, :mod:`apfnav.experiments.suites.schema`)
and the generators (:mod:`apfnav.scenarios.generators`) take their limits from here:
:func:`between` is a pydantic ``AfterValidator`` for a field, :func:`range_text` the text
of a range, :func:`magnitude_problems` the check of free-form tables (``[controller]``,
``[sequential]``, a suite's ``overrides`` and ``params``).
"""

from __future__ import annotations

import math
from typing import Any

from apfnav.control import limits as _limits
from apfnav.scenarios.common import PydanticCustomError
from apfnav.sim import sensors as _sensors

__all__ = [
    "MAX_ANGLE_DEG",
    "MAX_BEAMS",
    "MAX_COORD",
    "MAX_DT",
    "MAX_DURATION",
    "MAX_GENERATED_OBSTACLES",
    "MAX_GENERATOR_VALUE",
    "MAX_HEIGHTFIELD_POINTS",
    "MAX_LENGTH",
    "MAX_MAGNITUDE",
    "MAX_OBSTACLES",
    "MAX_RAYS",
    "MAX_ROUTE_CELLS",
    "MAX_SEED",
    "MAX_SEEDS",
    "MAX_SENSOR_RANGE",
    "MAX_SPEED",
    "MAX_STEPS",
    "MAX_TOTAL_RAYS",
    "MAX_VEHICLE_RADIUS",
    "MAX_VERTICES",
    "MIN_CONTROLLER_RATE",
    "MIN_DT",
    "MIN_LENGTH",
    "MIN_MAGNITUDE",
    "MIN_SPEED",
    "between",
    "magnitude_problems",
    "range_text",
]

# ---- lengths (m) ---------------------------------------------------------------------
MAX_COORD = 1e6
"""|x|, |y|, |z| of every position, centre, corner, vertex and height, m."""
MIN_LENGTH = _limits.MIN_LENGTH
"""Smallest radius, edge length, grid spacing, goal radius, vehicle radius, sensor range, m."""
MAX_LENGTH = _limits.MAX_LENGTH
"""Radii, edge lengths, grid spacing, goal radius, sensor noise, m."""
MAX_VEHICLE_RADIUS = _limits.MAX_VEHICLE_RADIUS
"""Collision radius of the vehicle, m."""
MAX_SENSOR_RANGE = _limits.MAX_SENSOR_RANGE
"""Sensor range, m."""

# ---- time (s) ------------------------------------------------------------------------
MIN_DT = 1e-6
"""Smallest dynamics step, s."""
MAX_DT = 1e3
"""Largest dynamics step, s."""
MAX_DURATION = _limits.MAX_DURATION
"""Longest run, s (about three years)."""
MAX_STEPS = 10_000_000
"""Most dynamics steps of a run: ``duration / dt`` (every step is recorded)."""
MIN_CONTROLLER_RATE = 1e-3
"""Slowest controller update rate, Hz (the fastest is ``1 / dt``)."""

# ---- motion --------------------------------------------------------------------------
MIN_SPEED = _limits.MIN_SPEED
"""Slowest vehicle speed, m/s."""
MAX_SPEED = _limits.MAX_SPEED
"""Vehicle speed and each component of the water current, m/s."""
MAX_ANGLE_DEG = 360.0
"""|heading|, |yaw|, |azimuth| in degrees."""

# ---- counts --------------------------------------------------------------------------
MAX_OBSTACLES = 100_000
"""Obstacles of a scenario."""
MAX_VERTICES = 1_000
"""Vertices of a polygon or prism footprint."""
MAX_HEIGHTFIELD_POINTS = 1_000_000
"""Grid points (rows x columns) of a heightfield."""
MAX_RAYS = _sensors.MAX_RAYS
"""Rays of an omni / lidar sensor, or of one beam."""
MAX_BEAMS = _sensors.MAX_BEAMS
"""Beams of a beams sensor."""
MAX_TOTAL_RAYS = _sensors.MAX_TOTAL_RAYS
"""Rays of a sensor, all beams together."""
MAX_SEEDS = 100_000
"""Seeds of a suite or a scenario entry (a count, or the length of a list)."""
MAX_SEED = _limits.MAX_SEED
"""Largest seed (of a run, or of a generator block)."""

# ---- generators ----------------------------------------------------------------------
MAX_GENERATOR_VALUE = 1e4
"""|x| of a generator parameter whose own range has no bound on that side."""
MAX_GENERATED_OBSTACLES = 10_000
"""Obstacles a generator may place (``density * distance * 2 * width``)."""
MAX_ROUTE_CELLS = 20_000_000
"""Grid cells of a generator's route check."""

# ---- free-form tables ----------------------------------------------------------------
MAX_MAGNITUDE = _limits.MAX_MAGNITUDE
"""|x| of every number in ``[controller]``, ``[sequential]`` and a suite's ``overrides`` /
``params`` tables (the configs check their own ranges within it)."""
MIN_MAGNITUDE = _limits.MIN_MAGNITUDE
"""Smallest |x| of a non-zero number in those tables and in every bounded field of a
scenario file (0 itself is allowed where the field's range has it)."""


def _num(x: float) -> str:
    if isinstance(x, int) and not isinstance(x, bool):
        return f"{x:,}".replace(",", "_") if abs(x) >= 100_000 else str(x)
    text = f"{x:g}"
    return text.replace("e+0", "e").replace("e+", "e").replace("e-0", "e-")


def range_text(low: float | None, high: float | None, *, open_low: bool = False,
               unit: str = "") -> str:
    """``in (0, 1e+06] m``, ``<= 1e+06 m`` or ``>= 1e-06 s``."""
    suffix = f" {unit}" if unit else ""
    if low is not None and high is not None:
        return f"in {'(' if open_low else '['}{_num(low)}, {_num(high)}]{suffix}"
    if high is not None:
        return f"<= {_num(high)}{suffix}"
    return f"{'>' if open_low else '>='} {_num(low)}{suffix}"  # type: ignore[arg-type]


def _out(value: Any, low: float | None, high: float | None, open_low: bool) -> bool:
    x = float(value)
    if low is not None and (x <= low if open_low else x < low):
        return True
    return high is not None and x > high


def between(low: float | None, high: float | None, *, open_low: bool = False,
            unit: str = "", what: str = ""):
    """A pydantic ``AfterValidator`` rejecting a number outside ``[low, high]`` (``(low,
    high]`` with ``open_low``) with ``must be in [low, high] unit (what), got x``, and a
    non-zero float of magnitude below :data:`MIN_MAGNITUDE`."""
    from pydantic import AfterValidator

    note = f" ({what})" if what else ""
    text = range_text(low, high, open_low=open_low, unit=unit)

    def check(value: Any) -> Any:
        if isinstance(value, float) and 0 < abs(value) < MIN_MAGNITUDE:
            raise PydanticCustomError(
                "apfnav_bounds", "must be 0 or of magnitude >= {tiny} (smaller numbers "
                "underflow in the geometry), got {value}",
                {"tiny": _num(MIN_MAGNITUDE), "value": repr(value)},
            )
        if _out(value, low, high, open_low):
            raise PydanticCustomError(
                "apfnav_bounds", "must be {text}{note}, got {value}",
                {"text": text, "note": note, "value": repr(value)},
            )
        return value

    return AfterValidator(check)


def magnitude_problems(table: Any, path: str = "") -> list[tuple[str, str]]:
    """``(key path, message)`` for each number of a free-form table (nested tables and
    arrays included) that is not finite, beyond :data:`MAX_MAGNITUDE`, or a non-zero
    number smaller than :data:`MIN_MAGNITUDE`."""
    out: list[tuple[str, str]] = []
    if isinstance(table, dict):
        for key, value in table.items():
            out += magnitude_problems(value, f"{path}.{key}" if path else str(key))
    elif isinstance(table, list | tuple):
        for i, value in enumerate(table):
            out += magnitude_problems(value, f"{path}[{i}]")
    elif isinstance(table, int | float) and not isinstance(table, bool):
        try:
            x = float(table)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x) or abs(x) > MAX_MAGNITUDE or 0 < abs(x) < MIN_MAGNITUDE:
            out.append((path, f"expected a finite number with |x| in [{_num(MIN_MAGNITUDE)}, "
                              f"{_num(MAX_MAGNITUDE)}] or 0, got {table!r}"))
    return out
