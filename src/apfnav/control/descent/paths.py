"""Alternative path models of the reachable descent (:mod:`apfnav.control.descent.reachable`).

:func:`apfnav.control.descent.reachable.predicted_paths` turns each path on one arc of
radius ``radius`` in the plane of the heading and the candidate: a candidate 20 deg up and
60 deg left is predicted as a slanted arc that climbs as slowly as it turns, at any
elevation. A torpedo AUV's autopilot (:class:`apfnav.sim.autopilot.HeadingDepthAutopilot`)
flies something else: it turns in plan towards the candidate's azimuth at the turn rate
of its rudder, and separately brings its flight-path angle to the candidate's elevation,
no steeper than the climb its stern planes can hold (``VehicleProfile.max_pitch`` and
``max_climb_rate``: the design's ``gamma``).

:func:`plan_climb_paths` is that model: after the lag run, the azimuth turns at
``1 / radius`` rad per metre of path and the flight-path angle moves, independently, at
``1 / pitch_radius`` rad per metre towards the candidate's elevation clipped to
``+-climb``. :func:`path_model` returns the model a resolved configuration asks for
(``reach_path_model = "plan"``: this one, clipped to ``reach_climb_deg``; ``"arc"``:
``predicted_paths``), with the signature of ``predicted_paths``. World frame, z up,
metres; radians in code.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = ["SUBSTEPS", "PathModel", "plan_climb_paths"]

SUBSTEPS = 2
"""Integration steps per sample interval of :func:`plan_climb_paths` (midpoint rule; at
the 1 m sample spacing and a 4 m turning radius, 7.2 deg of turn per step: level paths
within about 1 mm of the arc model's)."""

PathModel = Callable[..., np.ndarray]
"""``(heading, directions, radius, horizon, delay, samples, bend) -> (K, S, D)``, the
signature of :func:`apfnav.control.descent.reachable.predicted_paths`."""


def _ramp(start: np.ndarray | float, target: np.ndarray, after: np.ndarray, radius: float,
          settle: float = 0.0) -> np.ndarray:
    """(K, N) angle, rad, moving from ``start`` towards ``target`` (K,) over the path
    lengths ``after`` (N,), m: at ``1 / radius`` rad/m, and with ``settle`` > 0 (m) as a
    first-order approach of length ``settle`` whose rate is capped at ``1 / radius``
    (linear while the remaining angle exceeds ``settle / radius``, then exponential);
    ``settle`` 0: linear up to the target, then stopping there."""
    diff = target - start
    left0 = np.abs(diff)[:, None]  # (K, 1) remaining angle at the start
    rate = 1.0 / radius
    if settle <= 0.0:
        turned = np.minimum(after[None, :] * rate, left0)
    else:
        knee = rate * settle  # remaining angle where the rate limit stops binding
        s1 = np.maximum(left0 - knee, 0.0) / rate  # (K, 1) length of the linear part
        left = np.where(after[None, :] < s1, left0 - rate * after[None, :],
                        np.minimum(left0, knee) * np.exp(-(after[None, :] - s1) / settle))
        turned = left0 - left
    return start + np.sign(diff)[:, None] * turned


def plan_climb_paths(heading: np.ndarray, directions: np.ndarray, radius: float,
                     horizon: float, delay: float = 0.0, samples: int = 30,
                     bend: tuple[np.ndarray, float] | None = None, *, climb: float | None,
                     pitch_radius: float | None = None, settle: float = 0.0) -> np.ndarray:
    """(K, S, D) offsets from the vehicle, m, of ``samples`` points along each path flown
    as a heading autopilot and a separate flight-path (pitch) autopilot fly it.

    Args:
        heading: (D,) unit vector the vehicle moves along now (world frame, z up).
        directions: (K, D) unit candidate directions.
        radius: turning radius in plan, m (> 0): the azimuth turns 1 / ``radius`` rad per
            metre of path.
        horizon: path length, m (> 0).
        delay: lag run before either turn starts, m (>= 0): along ``heading``, or on the
            present turn ``bend``.
        samples: points per path, at ``horizon / samples`` spacing (the start excluded).
        bend: the turn the vehicle is in now (unit normal to ``heading``, curvature 1/m),
            split into its plan and vertical parts for the lag run; None: straight.
        climb: steepest flight-path angle the vehicle holds, rad, in (0, pi/2): the
            candidates' elevations are clipped to ``+-climb`` (the heading's own may be
            steeper: it is where the ramp starts); None: no limit.
        pitch_radius: the flight-path angle moves 1 / ``pitch_radius`` rad per metre, m
            (> 0); None: ``radius`` (the vertical response of the arc model).
        settle: m (>= 0): both angles approach their targets as a first-order response
            of this length (the autopilot slows the turn as the error closes), their
            rates capped as above; 0: at full rate up to the target.

    3D only (in 2D the arc model, :func:`apfnav.control.descent.reachable.predicted_paths`,
    is the same model; :func:`apfnav.control.descent.reachable.path_model` picks it). A
    candidate straight behind turns left (counter-clockwise seen from above);
    a vertical candidate keeps the azimuth (the autopilot holds its last heading).
    """
    if climb is not None and not 0.0 < climb < 0.5 * math.pi:
        raise ValueError(f"climb: expected a flight-path angle in (0, pi/2) rad, got {climb!r}")
    if directions.shape[1] != 3:
        raise ValueError(f"directions: expected 3D (K, 3) candidates, got shape "
                         f"{directions.shape} (in 2D the arc model is the same model: "
                         "apfnav.control.descent.reachable.predicted_paths)")
    rv = radius if pitch_radius is None else pitch_radius
    if not (radius > 0.0 and rv > 0.0 and horizon > 0.0 and delay >= 0.0 and settle >= 0.0):
        raise ValueError("radius, pitch_radius, horizon: expected > 0 m, delay and settle "
                         f">= 0 m, got {radius!r}, {pitch_radius!r}, {horizon!r}, {delay!r}, "
                         f"{settle!r}")
    hx, hy, hz = (float(c) for c in heading)
    g0 = math.asin(max(-1.0, min(1.0, hz)))
    psi0 = math.atan2(hy, hx) if hx * hx + hy * hy > 1e-18 else 0.0
    kp = kv = 0.0  # plan and vertical rates of the present turn, rad/m
    if bend is not None:
        n, k = bend
        left = np.array([-math.sin(psi0), math.cos(psi0), 0.0])
        up = np.array([-math.sin(g0) * math.cos(psi0), -math.sin(g0) * math.sin(psi0),
                       math.cos(g0)])
        kp = k * float(n @ left) / max(math.cos(g0), 1e-6)
        kv = k * float(n @ up)
    n_fine = samples * SUBSTEPS
    ds = horizon / n_fine
    t = (np.arange(n_fine) + 0.5) * ds  # (N,) midpoints of the integration steps, m
    lag = np.minimum(t, delay)
    after = np.maximum(t - delay, 0.0)
    psi1 = psi0 + kp * delay  # the angles where the lag run ends
    g1 = g0 + kv * delay
    ux, uy, uz = directions[:, 0], directions[:, 1], directions[:, 2]
    flat = ux * ux + uy * uy > 1e-18
    psi_c = np.where(flat, np.arctan2(uy, ux), psi1)
    dpsi = np.mod(psi_c - psi1 + math.pi, 2.0 * math.pi) - math.pi  # [-pi, pi)
    dpsi = np.where(np.abs(dpsi) > math.pi - 1e-9, math.pi, dpsi)  # behind: to the left
    g_c = np.arcsin(np.clip(uz, -1.0, 1.0))
    if climb is not None:
        g_c = np.clip(g_c, -climb, climb)
    # the candidates share few turns and few elevations (azimuths x ELEVATIONS_DEG): the
    # angles and their sines and cosines are formed once for each distinct one
    turns, ia = np.unique(dpsi, return_inverse=True)
    ends, ie = np.unique(g_c, return_inverse=True)
    psi = psi0 + kp * lag[None, :] + _ramp(0.0, turns, after, radius, settle)  # (A, N)
    gam = g0 + kv * lag[None, :] + (_ramp(g1, ends, after, rv, settle) - g1)  # (E, N)
    cg = np.cos(gam) * ds
    out = np.empty((directions.shape[0], samples, 3))
    take = slice(SUBSTEPS - 1, None, SUBSTEPS)
    out[:, :, 0] = np.cumsum(cg[ie] * np.cos(psi)[ia], axis=1)[:, take]
    out[:, :, 1] = np.cumsum(cg[ie] * np.sin(psi)[ia], axis=1)[:, take]
    out[:, :, 2] = np.cumsum(np.sin(gam) * ds, axis=1)[ie][:, take]
    return out
