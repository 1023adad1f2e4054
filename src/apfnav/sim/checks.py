"""The one validator of the simulator's scalar parameters (worlds, sensors, vehicles,
autopilot)."""

from __future__ import annotations

import math
from typing import Any

from apfnav.control.limits import MAX_MAGNITUDE, MIN_MAGNITUDE
from apfnav.errors import ConfigError

__all__ = ["finite_number", "real_magnitude"]


def real_magnitude(value: Any, what: str) -> float:
    """``value`` as a finite float of magnitude at most :data:`~apfnav.control.limits.MAX_MAGNITUDE`
    and, unless 0, at least :data:`~apfnav.control.limits.MIN_MAGNITUDE` (a physical
    coefficient of a vehicle model), or :class:`ConfigError` ``what must be ...``."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"{what} must be a real number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise ConfigError(f"{what} must be finite, got {value!r}")
    if abs(x) > MAX_MAGNITUDE or 0.0 < abs(x) < MIN_MAGNITUDE:
        raise ConfigError(f"{what} must be 0 or of magnitude in [{MIN_MAGNITUDE:g}, "
                          f"{MAX_MAGNITUDE:g}], got {value!r}")
    return x


def finite_number(value: Any, name: str, *, owner: str | None = None,
                  low: float | None = None, high: float | None = None,
                  open_low: bool = False, positive: bool = False,
                  unit: str = "") -> float:
    """``value`` as a finite float within the bounds, or :class:`ConfigError` naming it.

    Bounds: ``> low`` with ``open_low``, else ``>= low``; ``<= high``; ``positive`` is
    short for ``low=0, open_low=True``. A boolean is not a number. The message reads
    ``owner.name: expected a finite number > 0, got -1`` with an ``owner`` (a field of an
    obstacle or a sensor), else ``name must be a finite number > 0 m/s, got -1`` (a
    constructor argument; ``unit`` follows the bound).
    """
    if positive:
        low, open_low = 0, True
    what = "a finite number"
    if low is not None:
        what += f" {'>' if open_low else '>='} {low}"
    if high is not None:
        what += f" and <= {high}"

    def error() -> ConfigError:
        if owner is not None:
            return ConfigError(f"{owner}.{name}: expected {what}, got {value!r}")
        return ConfigError(f"{name} must be {what}{unit}, got {value!r}")

    if isinstance(value, bool):
        raise error()
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond 1e308
        raise error() from None
    if (not math.isfinite(x) or (low is not None and (x <= low if open_low else x < low))
            or (high is not None and x > high)):
        raise error()
    return x
