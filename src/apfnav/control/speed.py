"""Speed control: slower near obstacles and while turning towards them.

``speed = clip(min(g / speed_clearance, s / slow_clearance), min_speed, 1)`` with ``g``
the smallest free distance (:func:`~apfnav.control.freeway.corridor_gap`) over the headings
the vehicle passes through turning from its current heading to the commanded direction
(5 samples), and ``s`` the smallest hull clearance to a sensed coordinate in front of it
(only if ``slow_clearance > 0``). When ``g <= 0`` the way is blocked and the speed is
:data:`STOP_SPEED` (the vehicle turns in place). A fraction of the nominal speed.
"""

from __future__ import annotations

import numpy as np

from apfnav.control import freeway
from apfnav.control.freeway import corridor_gap
from apfnav.control.memory import warm_up_thinning

__all__ = ["STOP_SPEED", "SWEEP", "SpeedControl"]

SWEEP = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Fractions of the turn from the heading to the commanded direction checked for free way."""
STOP_SPEED = 1e-3
"""Speed fraction commanded when the way ahead is blocked (the vehicle turns in place)."""


class SpeedControl:
    """The speed stage (module docstring); lengths in m.

    Args:
        dimension: 2 or 3.
        clearance: free distance ahead for full speed (``speed_clearance``, > 0).
        slow_clearance: hull clearance in front for full speed (0: not used).
        radius: radius of the free-way corridor (``body_radius + speed_margin``).
        body_radius: hull radius.
        min_speed: smallest fraction commanded while the way is open.
    """

    def __init__(self, dimension: int, clearance: float, slow_clearance: float,
                 radius: float, body_radius: float, min_speed: float) -> None:
        self.dimension = dimension
        self.clearance = clearance
        self.slow_clearance = slow_clearance
        self.radius = radius
        self.body_radius = body_radius
        self.min_speed = min_speed
        # the compiled kernels of the stages a step of this configuration runs (the
        # free way, the memory's thinning), if on: loaded now, not in a step
        freeway.warm_up()
        warm_up_thinning()

    def __call__(self, solid: np.ndarray, direction: np.ndarray, heading: np.ndarray) -> float:
        """The speed fraction for the blocking offsets ``solid`` (M, D), the commanded unit
        ``direction`` and the vehicle's unit ``heading``."""
        if self.dimension == 2:
            th = float(np.arctan2(heading[1], heading[0]))
            turn = float(np.arctan2(direction[1], direction[0])) - th
            turn = (turn + np.pi) % (2.0 * np.pi) - np.pi
            ang = th + turn * np.asarray(SWEEP)
            H = np.column_stack([np.cos(ang), np.sin(ang)])
        else:
            H = np.array([(1.0 - a) * heading + a * direction for a in SWEEP])
            nh = np.sqrt(np.einsum("kd,kd->k", H, H))
            H = H[nh > 1e-9] / nh[nh > 1e-9, None]
        gap = float(np.min(corridor_gap(solid, H, self.radius)))
        if gap <= 0.0:
            return STOP_SPEED
        frac = gap / self.clearance
        if self.slow_clearance > 0.0:
            front = solid @ heading > 0.0
            if front.any():
                d2 = np.einsum("md,md->m", solid[front], solid[front])
                s_front = float(np.sqrt(d2.min())) - self.body_radius
                frac = min(frac, max(s_front, 0.0) / self.slow_clearance)
        return float(min(max(frac, self.min_speed), 1.0))
