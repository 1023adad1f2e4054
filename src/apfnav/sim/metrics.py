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

Collision cause (:func:`first_detection`; None for runs that did not collide, and for
:func:`compute_metrics` called without the run's ``returns``):

- ``hit_seen`` (0/1 or None): 1 when some sensor return of the run, at any control step
  up to the collision, lies within :data:`HIT_NEAR_M` of the impact point (the nearest
  surface point to the vehicle's position at the collision row); 0: "never seen".
- ``hit_first_seen_m`` (m or None): at the first control step with such a return, the
  distance from the vehicle to it (to the one nearest the impact point); None if never
  seen.
- ``hit_first_seen_s`` (s or None): how long before the collision that step was.
- ``avoidance_distance_m`` (m or None): the distance this vehicle needs to avoid an
  obstacle once detected (the feasibility figure of :mod:`apfnav.control.feasibility`,
  from the vehicle's identified profile, fixed before the run); None if it did not collide.
- ``control_failure`` (0/1 or None): 1 when the part hit was first seen at or beyond the
  avoidance distance (:func:`classify_collision` ``"control"``: the vehicle had room to
  avoid it), 0 when seen later or never (the sensor's limit); None if not measured.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from apfnav.errors import InputError
from apfnav.sim.trajectory import Trajectory

__all__ = ["METRIC_KEYS", "HIT_NEAR_M", "COLLISION_CAUSES", "compute_metrics", "path_length",
           "energy_index", "surface_point", "first_detection", "classify_collision"]

METRIC_KEYS = (
    "success",
    "collided",
    "time_s",
    "path_length_m",
    "energy_index",
    "min_clearance_m",
    "escapes",
    "hit_seen",
    "hit_first_seen_m",
    "hit_first_seen_s",
    "avoidance_distance_m",
    "control_failure",
)

HIT_NEAR_M = 3.0
"""A return within this distance of the impact point saw the part of the obstacle hit, m."""

COLLISION_CAUSES = ("control", "sensor", "never")
"""What :func:`classify_collision` returns."""

_NOT_MEASURED = {"hit_seen": None, "hit_first_seen_m": None, "hit_first_seen_s": None}
_GRAD_STEP = 1e-5  # central-difference step of the signed-distance gradient, m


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


def surface_point(world: Any, position: np.ndarray) -> np.ndarray:
    """The point of ``world``'s surface nearest ``position`` (D,), m: one step of the
    signed distance along its (central-difference) gradient, exact for the primitives'
    distance fields away from their ridges; ``position`` itself where the gradient
    vanishes or the distance is not finite."""
    p = np.asarray(position, dtype=float)
    D = p.shape[0]
    probe = np.vstack([p, p + _GRAD_STEP * np.eye(D), p - _GRAD_STEP * np.eye(D)])
    sd = world.signed_distance(probe)
    if not np.all(np.isfinite(sd)):
        return p.copy()
    g = (sd[1:D + 1] - sd[D + 1:]) / (2.0 * _GRAD_STEP)
    n = float(np.linalg.norm(g))
    if not n > 1e-9:
        return p.copy()
    return p - sd[0] * (g / n)


def first_detection(
    impact: np.ndarray,
    row: int,
    trajectory: Trajectory,
    returns: tuple[np.ndarray, np.ndarray],
    near: float = HIT_NEAR_M,
) -> dict[str, Any]:
    """``hit_seen``, ``hit_first_seen_m`` and ``hit_first_seen_s`` (module docstring) of
    a collision at ``impact`` (D,), m, on trajectory row ``row``.

    Args:
        impact: the impact point (see :func:`surface_point`).
        row: the trajectory row of the collision.
        trajectory: the run (positions and times of the rows).
        returns: (points (H, D), rows (H,)): every sensor return of the run and the row
            at which it was seen (:meth:`~apfnav.sim.trajectory.TrajectoryRecorder.returns`).
        near: radius around ``impact`` of the returns that saw the part hit, m.
    """
    points, rows = returns
    keep = rows <= row
    points, rows = points[keep], rows[keep]
    if points.shape[0]:
        gap = points - impact
        d2 = np.einsum("ij,ij->i", gap, gap)
        close = np.flatnonzero(d2 <= near * near)
    else:
        close = np.empty(0, dtype=np.intp)
    if not close.size:
        return {"hit_seen": 0, "hit_first_seen_m": None, "hit_first_seen_s": None}
    first = int(rows[close].min())
    at = close[rows[close] == first]
    j = int(at[np.argmin(d2[at])])
    seen = points[j] - trajectory.position[first]
    return {
        "hit_seen": 1,
        "hit_first_seen_m": float(np.sqrt(seen @ seen)),
        "hit_first_seen_s": float(trajectory.t[row] - trajectory.t[first]),
    }


def classify_collision(first_seen_m: float | None, avoidance_distance: float) -> str:
    """The cause of a collision whose hit part was first seen ``first_seen_m`` metres away
    (None or NaN: never seen), for a vehicle that needs ``avoidance_distance`` metres to
    avoid an obstacle once detected (``feasibility(...).avoidance_distance``):

    - ``"never"``: the part hit was never in a sensor return;
    - ``"sensor"``: it was first seen closer than the avoidance distance (too late for any
      controller: the sensor's range or coverage is the cause);
    - ``"control"``: it was first seen at or beyond the avoidance distance (the vehicle
      could have avoided it: the controller is the cause).

    Raises:
        InputError: ``avoidance_distance`` is NaN or negative, or ``first_seen_m`` is
            negative.
    """
    a = float(avoidance_distance)
    if math.isnan(a) or a < 0.0:
        raise InputError(f"avoidance_distance: expected a distance >= 0 m, got "
                         f"{avoidance_distance!r}")
    if first_seen_m is None or math.isnan(float(first_seen_m)):
        return "never"
    d = float(first_seen_m)
    if d < 0.0:
        raise InputError(f"first_seen_m: expected a distance >= 0 m or None, got "
                         f"{first_seen_m!r}")
    return "control" if d >= a else "sensor"


def compute_metrics(
    trajectory: Trajectory,
    world: Any,
    goal: np.ndarray,
    *,
    goal_radius: float,
    vehicle_radius: float,
    count_escapes: bool = True,
    returns: tuple[np.ndarray, np.ndarray] | None = None,
    avoidance_distance: float | None = None,
) -> dict[str, Any]:
    """All :data:`METRIC_KEYS` for one run.

    Args:
        trajectory: the recorded run.
        world: an object with ``signed_distance(points (K, D)) -> (K,)``.
        goal: (D,) goal position, m.
        goal_radius: arrival radius, m.
        vehicle_radius: collision radius, m.
        count_escapes: False for controllers without a deadlock escape (``escapes`` = None).
        returns: (points (H, D), rows (H,)): every sensor return of the run and its row
            (:meth:`~apfnav.sim.trajectory.TrajectoryRecorder.returns`), read only when
            the run collided; None: the collision-cause metrics are None (not measured).
        avoidance_distance: the distance the vehicle needs to avoid an obstacle once
            detected, m (:func:`apfnav.control.feasibility.feasibility`), fixed before
            the run; with it a collision whose part hit was seen is classified
            (``control_failure``, :func:`classify_collision`).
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
    cause = _NOT_MEASURED
    if first_hit is not None and returns is not None:
        cause = first_detection(surface_point(world, pos[first_hit]), first_hit, trajectory,
                                returns)
    failure = None
    if first_hit is not None and avoidance_distance is not None and cause["hit_seen"] is not None:
        failure = int(classify_collision(cause["hit_first_seen_m"], avoidance_distance)
                      == "control")
    return {
        "success": bool(success),
        "collided": first_hit is not None,
        "time_s": float(trajectory.t[first_in]) if success else None,
        "path_length_m": path_length(pos[:end]),
        "energy_index": energy_index(trajectory.actuators[:end], trajectory.energy_weights),
        "min_clearance_m": min_clear if np.isfinite(min_clear) else None,
        "escapes": int(trajectory.escapes[-1]) if count_escapes else None,
        **cause,
        "avoidance_distance_m": (float(avoidance_distance) if first_hit is not None
                                 and avoidance_distance is not None else None),
        "control_failure": failure,
    }
