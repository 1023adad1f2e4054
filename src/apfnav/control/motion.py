"""What "ahead" means for the controller: the vehicle's velocity, its yaw or the last
command (world frame, unit vectors)."""

from __future__ import annotations

import numpy as np

__all__ = ["body_axis", "heading_reference"]


def body_axis(state: object | None, fallback: np.ndarray) -> np.ndarray:
    """Unit vector the vehicle moves along now: its velocity (``state.velocity``, m/s)
    when it moves faster than 1 mm/s, else (2D) its yaw (``state.yaw``, rad), else
    ``fallback``."""
    vel = getattr(state, "velocity", None)
    if vel is not None and vel.shape == fallback.shape:
        nv = float(np.sqrt(vel @ vel))
        if nv > 1e-3 and np.isfinite(nv):
            return vel / nv
    yaw = getattr(state, "yaw", None)
    if fallback.shape[0] == 2 and yaw is not None and np.isfinite(yaw):
        return np.array([np.cos(yaw), np.sin(yaw)])
    return fallback


def heading_reference(state: object | None, fallback: np.ndarray) -> np.ndarray:
    """Unit vector of "ahead" for the obstacle weights: the vehicle's velocity if ``state``
    has one faster than 1 um/s, else ``fallback`` (the last command, or the goal
    direction)."""
    vel = getattr(state, "velocity", None)
    if vel is not None and vel.shape == fallback.shape:
        vel = np.asarray(vel, dtype=np.float64)
        n = float(np.sqrt(vel @ vel))
        if n > 1e-6 and np.isfinite(n):
            return vel / n
    return fallback
