"""Deadlock detection and the escape side of the paper's Figure 3.

A deadlock is the equilibrium of the destination's pull and the obstacles' push: the
moving direction flips back and forth (the goal-ward component of successive commands
alternates in sign) or the vehicle makes no progress towards the destination.
:class:`DeadlockMonitor` watches for both; the controller then runs the escape of Figure 3
(lower ``w_d`` with the approaching obstacle kept stored, move away, restore ``w_d``).

An obstacle exactly on the start-goal line makes every gradient collinear with that line,
so lowering ``w_d`` alone moves the robot back and forth on it. :func:`escape_side` breaks
the symmetry deterministically: it picks the direction perpendicular to the goal direction
towards which the stored obstacles push, and a fixed default (left of the goal direction,
then up) when they push towards none.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

__all__ = ["DeadlockMonitor", "escape_side", "perpendicular_basis"]


class DeadlockMonitor:
    """Watches the progress towards the destination (all times in s, lengths in m).

    Args:
        window: length of the progress window, s.
        progress_ratio: deadlock if, over a full window, the distance to the destination
            fell by less than ``progress_ratio`` times the path travelled in it.
        min_progress: ...or if the vehicle travelled less than this and also did not get
            this much closer (it is stopped), m.
        alternation_steps: deadlock if the goal-ward component of the commanded direction
            changed sign on this many consecutive steps while the vehicle got no closer to
            the destination over them (0 disables the check).
    """

    def __init__(
        self, window: float, progress_ratio: float, min_progress: float, alternation_steps: int
    ) -> None:
        self.window = float(window)
        self.progress_ratio = float(progress_ratio)
        self.min_progress = float(min_progress)
        self.alternation_steps = int(alternation_steps)
        self._hist: deque[tuple[float, float, float]] = deque()
        self._path = 0.0
        self._last_pos: list[float] | None = None
        self._last_sign = 0
        self._flips = 0
        self._flip_r0 = 0.0

    def reset(self) -> None:
        """Start a new observation (after reset or after an escape)."""
        self._hist.clear()
        self._path = 0.0
        self._last_pos = None
        self._last_sign = 0
        self._flips = 0
        self._flip_r0 = 0.0

    def update(self, t: float, position: np.ndarray, distance_to_goal: float,
               goalward: float) -> bool:
        """Record one step; True when a deadlock is detected.

        Args:
            t: time, s.
            position: (D,) vehicle position, m.
            distance_to_goal: m.
            goalward: component of the commanded direction along the goal direction.
        """
        here = position.tolist()
        if self._last_pos is not None:
            self._path += math.dist(here, self._last_pos)
        self._last_pos = here
        hist = self._hist
        hist.append((t, distance_to_goal, self._path))
        while len(hist) > 2 and t - hist[1][0] >= self.window:
            hist.popleft()
        stuck = False
        t0, r0, s0 = hist[0]
        if t - t0 >= self.window:
            progress = r0 - distance_to_goal
            travelled = self._path - s0
            stuck = progress < self.progress_ratio * travelled or (
                travelled < self.min_progress and progress < self.min_progress
            )
        if self.alternation_steps > 0:
            sign = 1 if goalward > 0.0 else -1 if goalward < 0.0 else 0
            if sign != 0 and self._last_sign != 0 and sign != self._last_sign:
                if self._flips == 0:
                    self._flip_r0 = distance_to_goal
                self._flips += 1
            elif sign != 0:
                self._flips = 0
            self._last_sign = sign
            if self._flips >= self.alternation_steps and distance_to_goal >= self._flip_r0:
                stuck = True
        return stuck


def perpendicular_basis(goal_direction: np.ndarray) -> list[np.ndarray]:
    """Unit vectors perpendicular to ``goal_direction``, in tie-break order.

    2D: [left, right]. 3D: [left, up, right, down], where left is horizontal
    (``z x g``) and up completes the frame; for a vertical goal direction, left is +y.
    """
    g = goal_direction
    if g.shape[0] == 2:
        left = np.array([-g[1], g[0]])
        return [left, -left]
    left = np.cross(np.array([0.0, 0.0, 1.0]), g)
    n = float(np.sqrt(left @ left))
    left = left / n if n > 1e-9 else np.array([0.0, 1.0, 0.0])
    up = np.cross(g, left)
    up = up / float(np.sqrt(up @ up))
    return [left, up, -left, -up]


def escape_side(repulsion: np.ndarray, goal_direction: np.ndarray,
                tolerance: float = 1e-6) -> np.ndarray:
    """The side to escape towards: a unit vector perpendicular to ``goal_direction``.

    Picks the candidate of :func:`perpendicular_basis` with the largest component of the
    obstacles' push ``repulsion`` (D,); when no component exceeds ``tolerance`` times its
    norm (an exactly symmetric obstacle set), the first candidate (left) is used.
    """
    cands = perpendicular_basis(goal_direction)
    norm = float(np.sqrt(repulsion @ repulsion))
    scores = [float(c @ repulsion) for c in cands]
    best = int(np.argmax(scores))
    if norm == 0.0 or scores[best] <= tolerance * norm:
        return cands[0]
    return cands[best]
