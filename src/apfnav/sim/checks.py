"""The one validator of the simulator's scalar parameters (worlds, sensors, vehicles,
autopilot)."""

from __future__ import annotations

import math
from typing import Any

from apfnav.errors import ConfigError

__all__ = ["finite_number"]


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
    except (TypeError, ValueError):
        raise error() from None
    if (not math.isfinite(x) or (low is not None and (x <= low if open_low else x < low))
            or (high is not None and x > high)):
        raise error()
    return x
