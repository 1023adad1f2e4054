"""Metrics of a run, computed from its recorded trajectory (and the world's geometry) only.

Keys (:data:`METRIC_KEYS`), with units:

- ``success`` (bool): the vehicle came within ``goal_radius`` of the goal without a
  collision before.
- ``collided`` (bool): at some recorded row the vehicle's hull (a sphere/disc of its
  collision radius around the position) touched an obstacle: signed distance < radius.
- ``time_s`` (s or None): time of the first row within the goal radius; None if never.
- ``path_length_m`` (m): sum of the distances between successive positions.
- ``energy_index`` (dimensionless): total actuator travel,
  ``sum_k energy_weights[k] * sum_t |a_k(t+1) - a_k(t)|``. For the AUV: fins (rudder,
  elevator) in rad with weight 1, plus propeller thrust travel divided by its range; for
  the point robot: turning of the motion direction, rad. It is the paper's "energy
  consumption index determined from the actuator travel".
- ``min_clearance_m`` (m): smallest distance between the hull and any obstacle surface over
  the run (signed distance of the position minus the collision radius; < 0 on collision).
- ``escapes`` (int or None): deadlock escapes started; None for controllers without one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from apfnav.sim.trajectory import Trajectory

__all__ = ["METRIC_KEYS", "compute_metrics", "path_length", "energy_index"]

METRIC_KEYS = (
    "success",
    "collided",
    "time_s",
    "path_length_m",
    "energy_index",
    "min_clearance_m",
    "escapes",
)


def path_length(position: np.ndarray) -> float:
    """Length of a polyline (K, D), m."""
    if position.shape[0] < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(position, axis=0), axis=1).sum())


def energy_index(actuators: np.ndarray, weights: np.ndarray) -> float:
    """``sum_k weights[k] * sum_t |delta actuators[:, k]|`` (see the module docstring)."""
    if actuators.shape[0] < 2 or actuators.shape[1] == 0:
        return 0.0
    travel = np.abs(np.diff(actuators, axis=0)).sum(axis=0)
    return float(travel @ weights)


def compute_metrics(
    trajectory: Trajectory,
    world: Any,
    goal: np.ndarray,
    *,
    goal_radius: float,
    vehicle_radius: float,
    count_escapes: bool = True,
) -> dict[str, Any]:
    """All :data:`METRIC_KEYS` for one run.

    Args:
        trajectory: the recorded run.
        world: an object with ``signed_distance(points (K, D)) -> (K,)``.
        goal: (D,) goal position, m.
        goal_radius: arrival radius, m.
        vehicle_radius: collision radius, m.
        count_escapes: False for controllers without a deadlock escape (``escapes`` = None).
    """
    pos = trajectory.position
    if len(trajectory) == 0:
        raise ValueError("trajectory: expected at least one row, got an empty trajectory")
    sd = world.signed_distance(pos) if len(world) else np.full(pos.shape[0], np.inf)
    hull = sd - vehicle_radius
    hit = np.flatnonzero(hull < 0.0)
    first_hit = int(hit[0]) if hit.size else None
    inside = np.flatnonzero(np.linalg.norm(pos - goal, axis=1) <= goal_radius)
    first_in = int(inside[0]) if inside.size else None
    success = first_in is not None and (first_hit is None or first_in < first_hit)
    end = len(trajectory) if first_in is None else first_in + 1
    min_clear = float(hull.min())
    return {
        "success": bool(success),
        "collided": first_hit is not None,
        "time_s": float(trajectory.t[first_in]) if success else None,
        "path_length_m": path_length(pos[:end]),
        "energy_index": energy_index(trajectory.actuators[:end], trajectory.energy_weights),
        "min_clearance_m": min_clear if np.isfinite(min_clear) else None,
        "escapes": int(trajectory.escapes[-1]) if count_escapes else None,
    }
