"""Turn guard: never turn on into a sensed obstacle on the arc when another turn stays
clear longer.

A turner (a vehicle that cannot turn on the spot) with a narrow forward sensor (the paper's
three beams: one level beam, two looking down) sees along its heading only; in a turn its
beam looks along the tangent while the arc it flies curves away by ``s^2 / (2 R)``, so an
obstacle on the arc is seen late, beside the beam, and the field (eq. 1-4) may keep
turning the vehicle into it (the push of what it was avoiding and the goal's pull outweigh
it). The guard runs after the descent, in track mode. It predicts three paths from the
vehicle's position at its depth: a straight run of ``delay`` m along its heading (the lag),
then an arc of radius ``radius`` to the left, straight on, or an arc to the right, each
``distance`` m long in all, sampled every 0.5 m; a path is blocked at the first sample
within ``clearance`` m of a stored (confirmed) coordinate. When the path on the side the
command turns to is blocked, and another path is clear for longer, the command's
horizontal bearing is replaced: by the heading (run straight on: the only water the
forward beam has swept) when the straight path is the clearest, or by a full turn
(90 deg off the heading) to the other side; the vertical component is kept. Otherwise the
command passes unchanged.

Stateless; deterministic; numpy only. Units: m, rad; world frame, z up.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["TurnGuard"]

_STEP = 0.5
"""Sample spacing along each predicted path, m."""
_STRAIGHT_BEARING = math.radians(5.0)
"""A command within this of the heading counts as straight on, rad."""


class TurnGuard:
    """The turn guard (module docstring); lengths in m.

    Args:
        distance: length of each predicted path, m (> 0).
        radius: turning radius of the predicted arcs, m (> 0).
        delay: straight run before the arc, m (>= 0, < ``distance``).
        clearance: a path within this of a stored coordinate is blocked, m (> 0).
    """

    def __init__(self, distance: float, radius: float, delay: float,
                 clearance: float) -> None:
        self.distance = float(distance)
        self.radius = float(radius)
        self.delay = min(float(delay), self.distance)
        self.clearance = float(clearance)
        s = np.arange(_STEP, self.distance + 0.5 * _STEP, _STEP)
        run = np.minimum(s, self.delay)
        arc = s - run
        # body-frame plan offsets (forward, left) of the three paths: right, straight, left
        paths = []
        for side in (-1.0, 0.0, 1.0):
            if side == 0.0:
                fwd, lat = s, np.zeros_like(s)
            else:
                a = arc / self.radius
                fwd = run + self.radius * np.sin(a)
                lat = side * self.radius * (1.0 - np.cos(a))
            paths.append(np.column_stack([fwd, lat]))
        self._paths = np.stack(paths)  # (3, K, 2)
        self._s = s

    def free_run(self, offsets: np.ndarray, heading: np.ndarray) -> np.ndarray:
        """(3,) length of each path (right, straight, left) before its first blocked
        sample, m (``distance`` when clear). ``offsets`` (M, D): stored coordinates
        minus the position; ``heading`` (D,): the vehicle's unit direction of motion
        (its horizontal part gives the paths' bearing)."""
        out = np.full(3, self.distance)
        if offsets.shape[0] == 0:
            return out
        hx, hy = float(heading[0]), float(heading[1])
        n = math.hypot(hx, hy)
        if n <= 1e-9:
            return out
        hx, hy = hx / n, hy / n
        fwd = offsets[:, 0] * hx + offsets[:, 1] * hy
        lat = -offsets[:, 0] * hy + offsets[:, 1] * hx
        reach = self.distance + self.clearance
        near = (fwd > -self.clearance) & (fwd * fwd + lat * lat < reach * reach)
        if offsets.shape[1] == 3:
            near &= np.abs(offsets[:, 2]) < self.clearance
        if not near.any():
            return out
        pts = np.column_stack([fwd[near], lat[near]])
        dz2 = offsets[near, 2] ** 2 if offsets.shape[1] == 3 else np.zeros(len(pts))
        c2 = self.clearance * self.clearance
        for k in range(3):
            d = self._paths[k][:, None, :] - pts[None, :, :]
            hit = np.einsum("kmd,kmd->km", d, d) + dz2[None, :] < c2
            blocked = hit.any(axis=1)
            if blocked.any():
                out[k] = float(self._s[int(np.argmax(blocked))]) - _STEP
        return out

    def __call__(self, direction: np.ndarray, heading: np.ndarray,
                 offsets: np.ndarray) -> np.ndarray:
        """The guarded command: ``direction`` (unit, (D,)) or, when its turn is blocked
        and another path stays clear longer, the heading or a full turn to the other
        side, with ``direction``'s vertical component (module docstring). ``heading``
        (D,): unit direction of motion; ``offsets`` (M, D): stored coordinates minus the
        position, m."""
        hx, hy = float(heading[0]), float(heading[1])
        n = math.hypot(hx, hy)
        dx, dy = float(direction[0]), float(direction[1])
        m = math.hypot(dx, dy)
        if n <= 1e-9 or m <= 1e-9:
            return direction
        hx, hy = hx / n, hy / n
        bearing = math.atan2(hx * dy - hy * dx, hx * dx + hy * dy)
        side = 0 if abs(bearing) < _STRAIGHT_BEARING else (1 if bearing > 0 else -1)
        run = self.free_run(offsets, heading)
        mine = run[side + 1]
        if mine >= self.distance:
            return direction
        best = int(np.argmax(run))  # ties: right first; prefer straight, then own side
        if run[1] >= run[best]:
            best = 1
        if best == side + 1 or run[best] <= mine:
            return direction
        new_side = best - 1
        angle = 0.5 * math.pi * new_side
        c, s = math.cos(angle), math.sin(angle)
        out = np.array(direction, dtype=float)
        out[0] = m * (c * hx - s * hy)
        out[1] = m * (s * hx + c * hy)
        return out
