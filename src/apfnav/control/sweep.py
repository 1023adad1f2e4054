"""Sweeping: a small periodic heading offset so a narrow forward sensor sweeps the water
the vehicle's coming turns go into.

A turner (a vehicle that cannot turn on the spot) whose sensor looks only straight ahead at
its depth (the paper's three beams: one level beam, two looking down) sees nothing of the
water beside its track; in a steady turn its forward beam looks along the tangent while
the arc it will fly curves away from it by ``s^2 / (2 R)`` after ``s`` m. Rotating the
commanded direction about the world vertical by ``amplitude * sin(2 pi t / period)`` makes
the level beam sweep a sector of ``+-amplitude`` ahead; stored returns of what it finds
there then shape the field before the vehicle turns into it.

Only in track mode (an escape is left alone). Stateless: the offset is a function of the
time ``t`` alone, so runs are deterministic. numpy only. Units: rad, s; world frame, z up.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["Sweep"]


class Sweep:
    """The sweep stage (module docstring).

    Args:
        amplitude: largest heading offset, rad (> 0).
        period: period of the offset, s (> 0).
    """

    def __init__(self, amplitude: float, period: float) -> None:
        self.amplitude = float(amplitude)
        self.period = float(period)

    def offset(self, t: float) -> float:
        """The heading offset at time ``t`` s, rad (positive: to the left, about +z)."""
        return self.amplitude * math.sin(2.0 * math.pi * t / self.period)

    def __call__(self, direction: np.ndarray, t: float) -> np.ndarray:
        """``direction`` (unit, (D,)) turned about the world vertical by :meth:`offset`
        (its vertical component kept); a copy. A direction with no horizontal part is
        returned as it is."""
        a = self.offset(t)
        c, s = math.cos(a), math.sin(a)
        out = np.array(direction, dtype=float)
        x, y = float(out[0]), float(out[1])
        if x * x + y * y <= 1e-18:
            return out
        out[0] = c * x - s * y
        out[1] = s * x + c * y
        return out
