"""The deadlock escape of the paper's Figure 3, one object holding its state.

:class:`Escape` watches for a deadlock (:class:`~apfnav.control.deadlock.DeadlockMonitor`)
and runs the escape: pin the coordinates near the vehicle, store a virtual obstacle at the
deadlock point, lower ``w_d`` by ``escape_goal_factor``, move away with a
symmetry-breaking side bias (:func:`~apfnav.control.deadlock.escape_side`) until
``escape_distance`` from the deadlock point (growing by ``escape_growth`` for each escape
in a row) or ``escape_duration``, then restore ``w_d``.
"""

from __future__ import annotations

import math

import numpy as np

from apfnav.control.config import ResolvedConfig
from apfnav.control.deadlock import DeadlockMonitor, escape_side
from apfnav.control.memory import ObstacleMemory

__all__ = ["Escape", "escape_direction"]


def escape_direction(field: np.ndarray, side: np.ndarray, bias: float, scale: str,
                     attract: np.ndarray, goal_factor: float) -> np.ndarray:
    """The (unnormalised) escape direction: the field plus the symmetry-breaking ``side``.

    ``field`` is this step's ``-grad P`` with the lowered destination weight (the lowered
    pull ``attract`` plus the obstacles' push), ``side`` a unit vector, ``bias`` its weight.

    - ``scale = "unit"``: ``field / |field| + bias * side``: the side vector is as strong as
      the whole field, however close an obstacle is.
    - ``scale = "goal"``: ``field / m + bias * side`` with ``m = |attract| / goal_factor``,
      the destination's pull at full weight: the side vector counts like the goal's full
      pull, so far from obstacles the vehicle moves mostly sideways (the lowered pull is
      ``goal_factor`` of it), but near one the diverging push keeps priority and the
      escape moves away from the obstacle (the paper: "allows the robot to move away from
      the obstacle temporarily") instead of being driven into it by the bias.
    """
    if scale == "goal":
        m = float(np.sqrt(attract @ attract)) / goal_factor if goal_factor > 0.0 else 0.0
        if m > 1e-12 and np.isfinite(m):
            return field / m + bias * side
    n = float(np.sqrt(field @ field))
    unit = field / n if n > 1e-12 else np.zeros_like(field)
    return unit + bias * side


class Escape:
    """Deadlock monitor and escape (module docstring); lengths m, times s."""

    def __init__(self, p: ResolvedConfig) -> None:
        self._p = p
        self.monitor = DeadlockMonitor(
            p.deadlock_window, p.progress_ratio, p.min_progress, p.alternation_steps
        )
        self.reset()

    def reset(self) -> None:
        """No escape, none so far, an empty deadlock history."""
        self.monitor.reset()
        self.active = False
        """True during an escape."""
        self.count = 0
        """Escapes started since the last reset."""
        self._streak = 0
        self._origin: np.ndarray | None = None
        self._t0 = 0.0
        self._side: np.ndarray | None = None
        self._limit = 0.0
        self._memory: ObstacleMemory | None = None

    @property
    def mode(self) -> str:
        """``"escape"`` or ``"track"``."""
        return "escape" if self.active else "track"

    def watch(self, t: float, x: np.ndarray, r_d: float, goalward: float) -> bool:
        """Record one tracking step (``goalward``: the command's component towards the
        destination); True when a deadlock is detected."""
        return self.monitor.update(t, x, r_d, goalward)

    def start(self, x: np.ndarray, t: float, push: np.ndarray, g: np.ndarray,
              attract: np.ndarray, memory: ObstacleMemory) -> np.ndarray:
        """Begin an escape at ``x``: pin and store the virtual obstacle in ``memory``;
        return this step's (unnormalised) escape direction from the obstacles' ``push``, the
        goal direction ``g`` and the full-weight ``attract``."""
        p = self._p
        self.active = True
        self.count += 1
        self._streak += 1
        self._origin = x.copy()
        self._t0 = t
        self._side = escape_side(push, g)
        try:
            self._limit = p.escape_distance * p.escape_growth ** (self._streak - 1)
        except OverflowError:  # a long streak of escapes: no distance ends this one
            self._limit = math.inf
        self._memory = memory
        memory.pin_near(x, p.pin_radius)
        if p.virtual_obstacle_gain > 0:
            memory.pin_point(x, t, p.virtual_obstacle_gain)
        # this step already moves away: the lowered pull plus the side bias
        v = attract * p.escape_goal_factor + push
        return self.vector(v, x, t, attract * p.escape_goal_factor)

    def vector(self, v: np.ndarray, x: np.ndarray, t: float, attract: np.ndarray) -> np.ndarray:
        """The escape's direction from the field ``v`` (lowered pull + push) and the lowered
        ``attract``; ends the escape (and returns ``v``) when it has gone far or long
        enough."""
        p = self._p
        assert self._origin is not None and self._side is not None
        moved = x - self._origin
        if (float(np.sqrt(moved @ moved)) >= self._limit
                or t - self._t0 >= p.escape_duration):
            self.active = False
            self.monitor.reset()
            if self._memory is not None:  # what was pinned for the escape competes again
                self._memory.unpin_seen()
                self._memory = None
            return v
        return escape_direction(v, self._side, p.escape_bias, p.escape_scale,
                                attract, p.escape_goal_factor)

    def decay(self, x: np.ndarray) -> None:
        """A run of escapes ends once the vehicle is well clear of the last deadlock point."""
        if self._streak and self._origin is not None:
            moved = x - self._origin
            if float(np.sqrt(moved @ moved)) > 2.0 * self._limit:
                self._streak = 0
