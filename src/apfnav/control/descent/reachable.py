"""Reachable descent: the potential evaluated along the paths a turning vehicle can fly.

A torpedo AUV cannot move along ``-grad P`` (eq. 4) at once: it turns on an arc of its
turning radius, after the lag of its autopilot. The direction of the gradient at the
vehicle therefore says little about where it will be in ten seconds; the paths it can
actually take say more. ``descent = "reachable"`` (:class:`apfnav.AvoidanceController`)
scores candidate directions by the path the vehicle would follow to each of them and
commands the best:

* a path runs ``delay`` metres straight along the current heading (the autopilot's lag;
  with ``bend``, on the turn the vehicle is in now: the rudder cannot change over at once),
  then on an arc of radius ``radius`` in the plane of the heading and the candidate, until
  it points along the candidate, then straight, for ``horizon`` metres in all
  (:func:`predicted_paths`);
* its cost (:func:`path_costs`), in units of ``w_d`` x m ("metres of progress": far from
  the destination, beyond ``near_goal_distance`` with ``adapt_goal_weight``, one metre
  nearer lowers eq. 2 by about ``w_d``; nearer the destination eq. 2 weighs more): eq. 2,
  ``-W / |p - destination|`` with this step's destination weight ``W``, at the path's
  point ``p`` nearest the destination (with ``truncate``, among its points before its
  first contact with a stored coordinate: no progress through an obstacle), plus eq. 1
  (``w / max(s - body_radius, 0.1 m)``) at the path's closest approach ``s`` to each
  stored coordinate, plus ``barrier`` times
  the squared shortfall of ``s`` from ``clearance``,
  plus ``inertia`` metres for a full reversal of the last choice and ``vertical_cost``
  metres per unit of difference between the candidate's vertical component and the
  field's (3D: a change of depth the field does not ask for costs time and energy; the
  field's own climb over a ridge or descent to the goal is not penalised).

Candidates (:func:`candidate_directions`): ``headings`` azimuths in the horizontal plane
(2D: the plane), in 3D at each of the elevations :data:`ELEVATIONS_DEG`, plus the field's
own direction (which may be steeper). World frame, z up, metres; angles in radians in code.

The model is kinematic: one turning radius in every plane (the vertical too), a lag run
straight or on the present turn, constant speed; no inertia, fin or pitch limits beyond
the candidates' elevations.

Cost: the distances from every path sample to every stored coordinate (181 x 65 x M in the
FLS set) dominate. numpy forms them a few paths at a time, each element by the operations
of the one product over all the samples (the same bits, with a BLAS whose elements do not
depend on how many rows it is given, as OpenBLAS's do not); with ``compiled`` (numba,
:func:`apfnav.control.jit.closest_approach`) they are reduced as they are formed, by fused
multiply-adds: the bits of OpenBLAS's x86-64 products up to 195 coordinates (beyond, it
rounds some columns unfused: relative differences near 1e-14). :func:`predicted_paths`
gives the bits of the (K, S, D) formulas, taken one coordinate plane at a time.

Only the cheapest path is commanded, so the controller scores by branch and bound
(:func:`best_path`, issue 14): each path's cost without its obstacle terms (all >= 0), and
with them at its closest approaches over every :data:`BOUND_STRIDE`-th sample, bound its
cost from below; paths are scored in order of their bound until the next bound exceeds
the best cost found. The choice is ``argmin(path_costs(...))``'s, bit for bit (the bounds
are formed by the same operations on the same numbers, or lowered by more than any
rounding); in the FLS set it scores about 6 of the 181 paths a step (the median: 4). With
``compiled`` the paths, their distances to the destination and the second bound are
formed by :mod:`apfnav.control.jit_reachable` (the same bits as the numpy code), and the
scored paths' costs too, each within a stated error of numpy's (its sums run in another
order): when more than one path may be the cheapest within those errors, numpy's costs of
those paths decide.
"""

from __future__ import annotations

import math

import numpy as np

from apfnav.control import jit, jit_reachable
from apfnav.control.config import ResolvedConfig
from apfnav.control.deadlock import perpendicular_basis
from apfnav.control.descent.base import DescentBase, StepGeometry
from apfnav.control.descent.paths import PathModel, plan_climb_paths
from apfnav.control.memory import ObstacleMemory
from apfnav.control.motion import body_axis
from apfnav.control.weights import WeightKernel

__all__ = ["ELEVATIONS_DEG", "MAX_SPACING", "PATH_SAMPLES", "TIE_BREAK", "Reachable",
           "best_path", "candidate_directions", "path_costs", "path_model", "path_samples",
           "predicted_paths"]

ELEVATIONS_DEG = (-20.0, -10.0, 0.0, 10.0, 20.0)
"""Elevations of the 3D candidate directions, deg (within a torpedo AUV's pitch limits)."""
PATH_SAMPLES = 30
"""Fewest points sampled along each predicted path (evenly in arc length, the start
excluded); a path longer than ``PATH_SAMPLES * MAX_SPACING`` gets more."""
MAX_SPACING = 1.0
"""Largest distance between the points sampled along a path, m."""
TIE_BREAK = 1e-6
"""Cost (``w_d`` x m) per radian of turn from the heading: of candidates whose paths are
the same (beyond the largest turn the horizon allows), the least turn wins."""
CHUNK_PAIRS = 1 << 16
"""(Path sample, stored coordinate) pairs whose squared distances the numpy code of
:func:`path_costs` holds at once (512 KiB): each product small enough for OpenBLAS to run
on one thread (threads cost more than such a product, the more so on a loaded machine)."""


def path_samples(horizon: float) -> int:
    """Points to sample along a path of ``horizon`` metres: at least
    :data:`PATH_SAMPLES`, at most :data:`MAX_SPACING` apart."""
    return max(PATH_SAMPLES, math.ceil(horizon / MAX_SPACING))


def candidate_directions(dimension: int, headings: int) -> np.ndarray:
    """(K, D) unit candidate directions: ``headings`` azimuths from +x counter-clockwise,
    in 3D at each elevation of :data:`ELEVATIONS_DEG` (K = headings x 5)."""
    az = 2.0 * np.pi * np.arange(headings) / headings
    if dimension == 2:
        return np.column_stack([np.cos(az), np.sin(az)])
    el = np.radians(np.asarray(ELEVATIONS_DEG))
    A, E = np.meshgrid(az, el)
    A, E = A.ravel(), E.ravel()
    return np.column_stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)])


def predicted_paths(heading: np.ndarray, directions: np.ndarray, radius: float,
                    horizon: float, delay: float = 0.0,
                    samples: int = PATH_SAMPLES,
                    bend: tuple[np.ndarray, float] | None = None) -> np.ndarray:
    """(K, S, D) offsets from the vehicle of ``samples`` points along each predicted path.

    Args:
        heading: (D,) unit vector the vehicle moves along now.
        directions: (K, D) unit candidate directions.
        radius: turning radius, m (> 0).
        horizon: path length, m (> 0).
        delay: straight run along ``heading`` before the turn starts, m (>= 0).
        samples: points per path, at ``horizon / samples`` spacing (the start excluded).
        bend: the turn the vehicle is in now, (unit normal to ``heading`` it turns
            towards, curvature 1/m): the delay run follows it instead of a straight line
            (the rudder cannot change over at once). None: straight.

    A candidate straight behind turns to the left of the heading (the first vector of
    :func:`apfnav.control.deadlock.perpendicular_basis`: horizontal, or +y for a vertical heading).
    """
    f = _path_factors(heading, directions, radius, horizon, delay, samples, bend)
    h, e2, theta, s_all, s, arc, lag0, lag = f
    rest = np.maximum(s[None, :] - radius * theta[:, None], 0.0)  # (K, S) straight after
    # the angle turned so far, min(s / radius, theta): sin and cos of the S + K values it
    # takes, not of its K x S entries
    on_arc = _on_arc(arc, theta)
    along = _pick(on_arc, radius * np.sin(arc), radius * np.sin(theta))  # (K, S)
    if lag0 is not None:  # the lag along the heading (summed as before bend existed)
        along = lag0[None, :] + along
    across = _pick(on_arc, radius * (1.0 - np.cos(arc)), radius * (1.0 - np.cos(theta)))
    return _combine(along, across, rest, h, e2, directions, lag)


def _path_factors(heading: np.ndarray, directions: np.ndarray, radius: float,
                  horizon: float, delay: float, samples: int,
                  bend: tuple[np.ndarray, float] | None) -> tuple:
    """The (K,)- and (S,)-sized factors of :func:`predicted_paths` (its arguments):
    ``(h, e2, theta, s_all, s, arc, lag0, lag)``: the heading the turn starts from (D,),
    the unit in-plane turn directions (K, D), the turn angles (K,), rad, the samples' arc
    lengths (S,), m, after the delay (S,), m, and ``s / radius`` (S,), rad; the straight
    lag along the heading (S,), m (None on the present turn), and the lag on the present
    turn, ((S,) length, (D,) vector) pairs (empty when straight)."""
    s_all = np.arange(1, samples + 1) * (horizon / samples)  # (S,) arc length
    straight = bend is None or bend[1] * delay < 1e-9  # the lag run: straight, or a turn
    h = heading  # the heading the turn to the candidate starts from
    if not straight:
        n, k = bend
        h = math.cos(k * delay) * heading + math.sin(k * delay) * n
    cth = np.clip(directions @ h, -1.0, 1.0)
    theta = np.arccos(cth)  # (K,) turn angle
    e2 = directions - cth[:, None] * h
    norm = np.sqrt(np.einsum("kd,kd->k", e2, e2))
    turn = norm > 1e-9
    np.divide(e2, norm[:, None], out=e2, where=turn[:, None])
    if not turn.all():
        e2[~turn] = perpendicular_basis(h)[0]
    s = np.maximum(s_all - delay, 0.0)  # (S,) arc length after the delay
    arc = s / radius
    lag0 = np.minimum(s_all, delay) if straight else None
    lag: tuple[tuple[np.ndarray, np.ndarray], ...] = ()
    if not straight:  # the lag on the arc of the present turn
        a = k * np.minimum(s_all, delay)  # (S,) angle turned on it
        lag = ((np.sin(a) / k, heading), ((1.0 - np.cos(a)) / k, n))
    return h, e2, theta, s_all, s, arc, lag0, lag


def path_model(p: object) -> PathModel:
    """The path model of a resolved configuration ``p``: with ``p.reach_path_model ==
    "plan"``, :func:`apfnav.control.descent.paths.plan_climb_paths` in 3D with ``climb =
    radians(p.reach_climb_deg)`` (None when that is 0) and :func:`predicted_paths` in 2D
    (the same model in the plane); else :func:`predicted_paths`."""
    if getattr(p, "reach_path_model", "arc") != "plan":
        return predicted_paths
    climb_deg = float(getattr(p, "reach_climb_deg", 0.0))
    climb = math.radians(climb_deg) if climb_deg > 0.0 else None

    def plan(heading: np.ndarray, directions: np.ndarray, radius: float, horizon: float,
             delay: float = 0.0, samples: int = PATH_SAMPLES,
             bend: tuple[np.ndarray, float] | None = None) -> np.ndarray:
        if directions.shape[1] != 3:
            return predicted_paths(heading, directions, radius, horizon, delay, samples, bend)
        return plan_climb_paths(heading, directions, radius, horizon, delay, samples, bend,
                                climb=climb)

    return plan


def _on_arc(arc: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """(K, S) True where the angle turned so far, ``np.minimum(arc[None, :],
    theta[:, None])`` (rad), is ``arc``'s entry (``arc`` below ``theta``: still on the arc;
    or NaN, which the minimum propagates), False where it is ``theta``'s (equal entries
    are the same number)."""
    first = arc[None, :] < theta[:, None]
    first |= np.isnan(arc)[None, :]
    return first


def _pick(first: np.ndarray, of_arc: np.ndarray, of_theta: np.ndarray) -> np.ndarray:
    """(K, S) ``of_arc[s]`` where ``first[k, s]``, else ``of_theta[k]``: a function of the
    angle turned so far, from its values at the (S,) and (K,) angles (:func:`_on_arc`)."""
    return np.where(first, of_arc[None, :], of_theta[:, None])


def _combine(along: np.ndarray, across: np.ndarray, rest: np.ndarray, h: np.ndarray,
             e2: np.ndarray, directions: np.ndarray,
             lag: tuple[tuple[np.ndarray, np.ndarray], ...] = ()) -> np.ndarray:
    """(K, S, D) ``along h + across e2 + rest u (+ l v for (l, v) in lag)``, m, summed in
    that order; ``along``, ``across``, ``rest``: (K, S); ``h``: (D,); ``e2``, ``u``
    (``directions``): (K, D); each ``l``: (S,), ``v``: (D,). One coordinate at a time,
    so that every operation runs over (K, S) planes, not over D = 2 or 3 numbers."""
    D = h.shape[0]
    out = np.empty(along.shape + (D,))
    term = np.empty(along.shape)
    for d in range(D):
        plane = out[:, :, d]
        np.multiply(along, h[d], out=plane)
        plane += np.multiply(across, e2[:, d, None], out=term)
        plane += np.multiply(rest, directions[:, d, None], out=term)
        for length, v in lag:
            plane += (length * v[d])[None, :]
    return out


def _chunks(K: int, S: int, M: int) -> list[tuple[int, int]]:
    """[k0, k1) ranges of candidates that :func:`_closest_approach` takes at once: about
    :data:`CHUNK_PAIRS` (sample, coordinate) pairs each, never a single sample (numpy
    hands a one-row product to a different BLAS routine than the whole)."""
    if K == 0:
        return []
    step = max(CHUNK_PAIRS // max(S * M, 1), math.ceil(2 / S))  # (S = 1: two paths at least)
    starts = list(range(0, K, step))
    if len(starts) > 1 and (K - starts[-1]) * S < 2:
        starts.pop()  # the last chunk joins the one before
    return list(zip(starts, starts[1:] + [K], strict=True))


def _closest_approach(paths: np.ndarray, points: np.ndarray, r2: np.ndarray,
                      contact2: float | None,
                      compiled: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """Squared distances between path samples and stored coordinates, reduced.

    Args:
        paths: (K, S, D) sample offsets from the vehicle, m.
        points: (M, D) coordinate offsets from the vehicle, m (M >= 1).
        r2: (M,) ``|points|^2``, m^2.
        contact2: squared contact distance, m^2; None: no contact test.
        compiled: use :func:`apfnav.control.jit.closest_approach` (numba; D = 2 or 3, M >= 2).

    Returns:
        (K, M) smallest squared distance of each path to each coordinate, m^2 (as
        computed, ``|p|^2 - 2 p.q + |q|^2``: it can be slightly negative), and (K, S) True
        where a sample is nearer than ``sqrt(contact2)`` to some coordinate (None without
        ``contact2``).
    """
    K, S, D = paths.shape
    flat = paths.reshape(K * S, D)
    p2 = np.einsum("nd,nd->n", flat, flat)  # (K S,) |p|^2
    closest2 = np.empty((K, points.shape[0]))
    hit = None if contact2 is None else np.empty((K, S), dtype=bool)
    if compiled and jit.enabled() and points.shape[0] > 1 and D in (2, 3):  # (M = 1: a gemv)
        jit.closest_approach(
            np.ascontiguousarray(flat, dtype=np.float64), S,
            np.ascontiguousarray(points.T, dtype=np.float64), p2, r2,
            -np.inf if contact2 is None else contact2, closest2,
            np.empty((K, S), dtype=bool) if hit is None else hit)
    else:
        _closest_approach_numpy(flat, S, points, p2, r2, contact2, closest2, hit)
    return closest2, hit


def _closest_approach_numpy(flat: np.ndarray, S: int, points: np.ndarray, p2: np.ndarray,
                            r2: np.ndarray, contact2: float | None, closest2: np.ndarray,
                            hit: np.ndarray | None) -> None:
    """:func:`_closest_approach` with numpy, into ``closest2`` (K, M) and ``hit`` (K, S).

    The (K S, M) matrix ``|p|^2 - 2 p.q + |q|^2`` is formed a few paths at a time
    (:func:`_chunks`), each element with the same operations as in one product over all
    the samples; each piece is too small for the BLAS to spread over threads (in the FLS
    set one product of all the samples took 3-8 ms on two loaded cores, mostly in
    OpenBLAS's threads, against 0.2 ms on one).
    """
    M = points.shape[0]
    spans = _chunks(closest2.shape[0], S, M)
    buf = np.empty((max(k1 - k0 for k0, k1 in spans) * S, M))
    for k0, k1 in spans:
        n0, n1 = k0 * S, k1 * S
        d2 = buf[: n1 - n0]
        np.matmul(flat[n0:n1], points.T, out=d2)
        d2 *= -2.0
        d2 += p2[n0:n1, None]
        d2 += r2[None, :]
        cube = d2.reshape(k1 - k0, S, M)
        np.min(cube, axis=1, out=closest2[k0:k1])
        if hit is not None:
            _contacts(cube, closest2[k0:k1], contact2, hit[k0:k1])


def _contacts(cube: np.ndarray, closest2: np.ndarray, contact2: float,
              hit: np.ndarray) -> None:
    """``hit[k, s] = cube[k, s].min() < contact2`` for (k, S, M) squared distances ``cube``,
    m^2, with ``closest2 = cube.min(axis=1)``. No path that comes that near: no contact;
    no NaN (which the minima propagate): a row's minimum is below ``contact2`` when any
    of its entries is (a cheaper reduction)."""
    if (closest2 >= contact2).all():
        hit[:] = False
    elif np.isnan(closest2).any():
        np.less(cube.min(axis=2), contact2, out=hit)
    else:
        np.any(cube < contact2, axis=2, out=hit)


def path_costs(paths: np.ndarray, directions: np.ndarray, points: np.ndarray,
               position: np.ndarray, destination: np.ndarray, *, goal_weight: float,
               w_d: float, min_distance: float,
               weight: float | np.ndarray, body_radius: float,
               clearance: float | np.ndarray, barrier: float, inertia: float,
               vertical_cost: float, previous: np.ndarray | None,
               field: np.ndarray | None = None,
               heading: np.ndarray | None = None,
               truncate: bool = False, compiled: bool = False) -> np.ndarray:
    """(K,) cost of each predicted path, in ``w_d`` x metres (module docstring).

    Args:
        paths: (K, S, D) from :func:`predicted_paths`.
        directions: (K, D) the candidates the paths lead to.
        points: (M, D) offsets of the stored coordinates from the vehicle, m (M may be 0).
        position, destination: (D,) world frame, m.
        goal_weight: this step's destination weight ``W`` of eq. 2 (``-W / r``), m^2 x w_d.
        w_d: the destination's pull far from it (the unit of the other terms).
        min_distance: softening radius of eq. 2, m.
        weight: eq. 1 weight of the coordinates, one for all or (M,), m^2 x w_d.
        body_radius: hull radius, m; eq. 1 is taken on ``s - body_radius`` (floored at
            0.1 m).
        clearance: closest approach wanted to the coordinates, one for all or (M,), m
            (0: none; lowered, per coordinate, to its present distance: a coordinate
            already closer is not held against every path).
        barrier: cost per m^2 of shortfall from ``clearance``, in metres of progress.
        inertia: metres of progress a full reversal of ``previous`` costs.
        vertical_cost: metres of progress per unit of difference between the candidate's
            vertical component and ``field``'s (3D).
        previous: (D,) the last chosen direction, or None.
        field: (D,) unit direction of the field (eq. 4); None: horizontal.
        heading: (D,) unit heading the paths start along; given, each candidate also
            costs :data:`TIE_BREAK` per radian of turn from it.
        truncate: eq. 2 only over a path's samples before its first contact, a sample
            within ``body_radius + MAX_SPACING`` of a coordinate (a path in contact at once
            makes no progress: eq. 2 at the vehicle).
        compiled: the distances to the coordinates by the numba kernel
            :func:`apfnav.control.jit.closest_approach` (numba; without it, or with the kernels
            turned off, numpy; the controller passes whether its memory uses the
            compiled kernels, fixed when it was constructed).
    """
    K, S, D = paths.shape
    rel = paths + (position - destination)  # (K, S, D) path points from the destination
    goal2 = np.einsum("ksd,ksd->ks", rel, rel)  # (K, S)
    if points.shape[0]:
        r2 = np.einsum("md,md->m", points, points)
        meet = body_radius + MAX_SPACING  # a path's samples are up to this far apart
        closest2, hit = _closest_approach(paths, points, r2, meet * meet if truncate else None,
                                          compiled)
        if hit is not None:
            # no progress beyond the first sample where the hull meets a stored coordinate
            goal2 = np.where(np.logical_or.accumulate(hit, axis=1), np.inf, goal2)
        closest = np.sqrt(np.maximum(closest2, 0.0))  # (K, M)
    nearest = np.sqrt(goal2.min(axis=1))
    if truncate:  # a path that meets a coordinate at once makes no progress
        here = float(np.sqrt((position - destination) @ (position - destination)))
        nearest[~np.isfinite(nearest)] = here
    cost = -goal_weight / np.maximum(nearest, min_distance)
    if points.shape[0]:
        need = np.minimum(clearance, np.sqrt(r2))
        cost = _obstacle_terms(cost, closest, weight, body_radius, need, barrier * w_d)
    for term in _candidate_terms(directions, w_d, inertia, vertical_cost, previous, field,
                                 heading):
        cost = cost + term
    return cost


def _obstacle_terms(cost: np.ndarray, closest: np.ndarray, weight: float | np.ndarray,
                    body_radius: float, need: np.ndarray, barrier_w: float) -> np.ndarray:
    """``cost`` (n,) plus eq. 1 and the clearance barrier (``barrier_w`` = barrier x w_d)
    at the closest approaches ``closest`` (n, M), m, to the coordinates, whose clearance
    (lowered to their present distance) is ``need`` (M,), m. Each row's result depends on
    that row alone (the reductions run along it)."""
    cost = cost + (np.asarray(weight) / np.maximum(closest - body_radius, 0.1)).sum(1)
    short = np.maximum(need[None, :] - closest, 0.0)
    return cost + barrier_w * np.einsum("km,km->k", short, short)


def _candidate_terms(directions: np.ndarray, w_d: float, inertia: float,
                     vertical_cost: float, previous: np.ndarray | None,
                     field: np.ndarray | None,
                     heading: np.ndarray | None) -> list[np.ndarray]:
    """The (K,) terms of :func:`path_costs` that depend on the candidate alone (inertia,
    vertical, tie break; each >= 0), in the order they are added."""
    terms = []
    if previous is not None and inertia > 0.0:
        terms.append((0.5 * inertia * w_d) * (1.0 - directions @ previous))
    if directions.shape[1] == 3 and vertical_cost > 0.0:
        dz = directions[:, 2] - (0.0 if field is None else float(field[2]))
        terms.append((vertical_cost * w_d) * np.abs(dz))
    if heading is not None:
        terms.append((TIE_BREAK * w_d) * np.arccos(np.clip(directions @ heading, -1.0, 1.0)))
    return terms



def best_path(paths: np.ndarray, directions: np.ndarray, points: np.ndarray,
              position: np.ndarray, destination: np.ndarray, *, goal_weight: float,
              w_d: float, min_distance: float,
              weight: float | np.ndarray, body_radius: float,
              clearance: float | np.ndarray, barrier: float, inertia: float,
              vertical_cost: float, previous: np.ndarray | None,
              field: np.ndarray | None = None,
              heading: np.ndarray | None = None,
              truncate: bool = False, compiled: bool = False) -> int:
    """``int(np.argmin(path_costs(...)))`` (the same arguments; the first of equal costs),
    found by branch and bound: most paths are never scored against the coordinates.

    Every obstacle term of :func:`path_costs` is >= 0, so the cost without them, at the
    path's nearest approach to the destination over all its samples (with ``truncate``,
    or the vehicle's own distance if nearer), is a lower bound of each cost; so is the
    cost at the closest approaches over every :data:`BOUND_STRIDE`-th sample of the
    path (a subset of the samples: the closest approach no nearer). Both are computed
    with the same operations, on the same numbers, as the cost itself (rounding is
    monotone): a bound never exceeds the cost as computed. Candidates are scored in
    order of their bound until the next bound exceeds the best cost found (a bound equal
    to it is scored: the first index wins a tie, as in ``argmin``). With ``compiled``,
    the second bound's sums and the scored costs run in the kernels' order
    (:mod:`apfnav.control.jit_reachable`): the bound is lowered by more than any rounding
    of numpy's sums, the costs come with an error bound, and when more than one path may
    be the cheapest within those errors numpy's costs of those paths decide. Works on
    any (K, S, D) paths. Falls back to the whole :func:`path_costs` when a premise does
    not hold (a negative weight or ``w_d``, non-finite input).
    """
    return _branch_and_bound(paths, directions, points, position, destination,
                             goal_weight=goal_weight, w_d=w_d, min_distance=min_distance,
                             weight=weight, body_radius=body_radius, clearance=clearance,
                             barrier=barrier, inertia=inertia, vertical_cost=vertical_cost,
                             previous=previous, field=field, heading=heading,
                             truncate=truncate, compiled=compiled)[0]


BOUND_STRIDE = 8
"""Every this many samples of each path (and its last) give the closest approaches of
:func:`best_path`'s second bound."""
FIRST_SCORED = 4
"""Candidates :func:`best_path` scores at once first (those of the lowest bounds)."""
BATCH_SCORED = 8
"""Most candidates :func:`best_path` scores at once afterwards."""


def _branch_and_bound(paths: np.ndarray, directions: np.ndarray, points: np.ndarray,
                      position: np.ndarray, destination: np.ndarray, *,
                      goal_weight: float, w_d: float, min_distance: float,
                      weight: float | np.ndarray, body_radius: float,
                      clearance: float | np.ndarray, barrier: float, inertia: float,
                      vertical_cost: float, previous: np.ndarray | None,
                      field: np.ndarray | None, heading: np.ndarray | None,
                      truncate: bool, compiled: bool, second_bound: bool = True,
                      norms: tuple[np.ndarray, np.ndarray] | None = None,
                      ) -> tuple[int, np.ndarray, np.ndarray]:
    """:func:`best_path`: (index, (K,) lower bounds used, (K,) bool: scored exactly).
    ``norms``: the (K, S) squared distances of the samples to the destination and their
    (K S,) squared norms, m^2, as :func:`path_costs` forms them (``einsum``), if known;
    ``second_bound``: False, the goal bound alone (tests)."""
    K, S, D = paths.shape
    M = points.shape[0]
    w_arr = np.asarray(weight, dtype=float)
    scored = np.ones(K, dtype=bool)
    if norms is None:
        rel = paths + (position - destination)  # as in path_costs
        goal2 = np.einsum("ksd,ksd->ks", rel, rel)  # (K, S)
    else:
        goal2 = norms[0]
    premises = (M > 0 and K > 1 and S > 0 and goal_weight >= 0.0 and min_distance > 0.0
                and barrier >= 0.0 and w_d >= 0.0 and bool((w_arr >= 0.0).all())
                and math.isfinite(goal2.max())  # no NaN or infinite sample
                and np.isfinite(points).all()
                and bool(np.isfinite(w_arr).all()) and math.isfinite(goal_weight)
                and bool(np.isfinite(clearance).all()) and math.isfinite(body_radius))
    if not premises:
        cost = path_costs(paths, directions, points, position, destination,
                          goal_weight=goal_weight, w_d=w_d, min_distance=min_distance,
                          weight=weight, body_radius=body_radius, clearance=clearance,
                          barrier=barrier, inertia=inertia, vertical_cost=vertical_cost,
                          previous=previous, field=field, heading=heading,
                          truncate=truncate, compiled=compiled)
        return int(np.argmin(cost)), cost, scored
    # as in path_costs: the coordinates' norms and clearances
    r2 = np.einsum("md,md->m", points, points)
    need = np.minimum(clearance, np.sqrt(r2))
    meet = body_radius + MAX_SPACING
    contact2 = meet * meet if truncate else None
    here = float(np.sqrt((position - destination) @ (position - destination)))
    extra = _candidate_terms(directions, w_d, inertia, vertical_cost, previous, field,
                             heading)
    barrier_w = barrier * w_d

    def finish(cost: np.ndarray, rows: np.ndarray | slice) -> np.ndarray:
        for term in extra:
            cost = cost + term[rows]
        return cost

    # bound 1: the nearest approach to the destination over all samples, no obstacle
    nearest = np.sqrt(goal2.min(axis=1))
    if truncate:
        nearest = np.minimum(nearest, here)
    goal_lb = -goal_weight / np.maximum(nearest, min_distance)
    bound = finish(goal_lb, slice(None))
    flat = paths.reshape(K * S, D)
    p2 = np.einsum("nd,nd->n", flat, flat) if norms is None else norms[1]
    kernels = compiled and jit.enabled() and M > 1 and D in (2, 3)
    if kernels:
        points_t = np.ascontiguousarray(points.T, dtype=np.float64)
        flat_c = np.ascontiguousarray(flat, dtype=np.float64)
        w_m = (np.ascontiguousarray(w_arr) if w_arr.shape == (M,)
               else np.full(M, float(w_arr)))
        need_c = np.ascontiguousarray(need, dtype=np.float64)
    if second_bound and kernels and S > 2 * BOUND_STRIDE:
        # bound 2, compiled: its sums, in the kernel's order, lowered by more than any
        # rounding of numpy's (the terms are path_costs' own, or smaller)
        a, e = jit_reachable.bound_terms(flat_c, S, BOUND_STRIDE, points_t, p2, r2, w_m,
                                         need_c, body_radius)
        bound = finish((goal_lb + a) + barrier_w * e, slice(None))
    elif second_bound and S > 2 * BOUND_STRIDE:
        # bound 2: the closest approaches over a subset of the samples (no nearer)
        sub = np.unique(np.r_[np.arange(0, S, BOUND_STRIDE), S - 1])
        idx = (np.arange(K)[:, None] * S + sub[None, :]).ravel()
        c2 = _closest_rows(flat[idx], p2[idx], sub.size, points, r2, None, False)[0]
        bound = finish(_obstacle_terms(goal_lb, np.sqrt(np.maximum(c2, 0.0)), weight,
                                       body_radius, need, barrier_w), slice(None))

    def exact(rows: np.ndarray) -> np.ndarray:
        """path_costs' costs of the paths ``rows`` (its operations on its numbers)."""
        c2, hit = _closest_rows(paths[rows].reshape(-1, D), p2.reshape(K, S)[rows].ravel(),
                                S, points, r2, contact2, compiled,
                                points_t if kernels else None)
        g2 = goal2[rows]
        if hit is not None:
            g2 = np.where(np.logical_or.accumulate(hit, axis=1), np.inf, g2)
        near = np.sqrt(g2.min(axis=1))
        if truncate:
            near[~np.isfinite(near)] = here
        c = _obstacle_terms(-goal_weight / np.maximum(near, min_distance),
                            np.sqrt(np.maximum(c2, 0.0)), weight, body_radius, need,
                            barrier_w)
        return finish(c, rows)

    order = np.argsort(bound, kind="stable")
    scored[:] = False
    cost = np.full(K, np.inf)
    err = np.zeros(K)
    extras = (np.vstack(extra) if extra else np.empty((0, K))) if kernels else None
    best = np.inf  # the least cost found (compiled: plus its error bound)
    i = 0
    while i < K and bound[order[i]] <= best:
        n = FIRST_SCORED if i == 0 else BATCH_SCORED
        j = i + 1
        while j < min(i + n, K) and bound[order[j]] <= best:
            j += 1
        rows = np.sort(order[i:j])
        i = j
        if kernels:  # the costs to within a stated error, one call
            c, er = jit_reachable.score_rows(
                flat_c, S, rows, points_t, p2, r2, w_m, need_c, body_radius, barrier_w,
                contact2, here, goal2, goal_weight, min_distance, extras)
            cost[rows], err[rows] = c, er
            best = min(best, float((c + er).min()))
        else:
            cost[rows] = exact(rows)
            best = float(cost.min())
        scored[rows] = True
    if kernels:
        # the paths whose cost may be the least; more than one (a near tie): numpy's
        # costs of those decide (their bits are path_costs')
        near_best = np.flatnonzero(scored & (cost - err <= best))
        if near_best.size == 1:
            return int(near_best[0]), bound, scored
        cost = np.full(K, np.inf)
        cost[near_best] = exact(near_best)
    return int(np.argmin(cost)), bound, scored


def _closest_rows(flat: np.ndarray, p2: np.ndarray, S: int, points: np.ndarray,
                  r2: np.ndarray, contact2: float | None, compiled: bool,
                  points_t: np.ndarray | None = None,
                  ) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`_closest_approach` of the paths whose ``S`` samples each are the rows of
    ``flat`` (n S, D), with their ``|p|^2`` ``p2`` (n S,) taken from the whole set: each
    squared distance is the number :func:`_closest_approach` forms for that sample.
    ``points_t``: ``points.T`` as a C-contiguous float64 array, if formed already."""
    D = flat.shape[1]
    n = flat.shape[0] // S
    closest2 = np.empty((n, points.shape[0]))
    hit = None if contact2 is None else np.empty((n, S), dtype=bool)
    if compiled and jit.enabled() and points.shape[0] > 1 and D in (2, 3):
        if points_t is None:
            points_t = np.ascontiguousarray(points.T, dtype=np.float64)
        jit.closest_approach(
            np.ascontiguousarray(flat, dtype=np.float64), S, points_t, p2, r2,
            -np.inf if contact2 is None else contact2, closest2,
            np.empty((n, S), dtype=bool) if hit is None else hit)
    else:
        _closest_approach_numpy(flat, S, points, p2, r2, contact2, closest2, hit)
    return closest2, hit



class Reachable(DescentBase):
    """The reachable descent (module docstring), as a descent of
    :class:`apfnav.AvoidanceController`.

    The field, the memory, the weights and the deadlock detector run as for eq. 4; in
    track mode the commanded direction is then the candidate (or the field's own direction)
    whose predicted path, an arc of radius ``reaction_distance`` after ``reach_delay``
    metres, costs least (:func:`path_costs`, found by :func:`best_path`). Each stored
    coordinate within ``reach_horizon + reach_clearance`` counts in eq. 1 with this step's
    weight; the sensed, confirmed ones also in the clearance barrier. With no sensed,
    confirmed coordinate that near, and throughout an escape (Figure 3's direction is
    commanded as it is), the field's direction is commanded. It acts in :meth:`refine`
    only.
    """

    def __init__(self, p: ResolvedConfig, destination: np.ndarray, memory: ObstacleMemory,
                 weights: WeightKernel) -> None:
        self._p = p
        self._destination = destination
        self._memory = memory
        self._weights = weights
        dimension = destination.shape[0]
        # the fixed candidates, and a last row for this step's field direction
        cands = candidate_directions(dimension, p.reach_headings)
        self._cands = np.vstack([cands, np.zeros((1, dimension))])
        self._samples = path_samples(p.reach_horizon)
        self._paths = path_model(p)  # the paths' model, where not formed compiled
        reach = p.reach_horizon + p.reach_clearance  # m: what the paths can come near
        self._reach2 = reach * reach
        self.reset()

    def reset(self) -> None:
        """Forget the last choice and the vehicle's last axis."""
        self.previous: np.ndarray | None = None
        """The last choice (None after an escape or with nothing near)."""
        self.axis_prev: tuple[np.ndarray, np.ndarray] | None = None
        """Position and unit axis of the vehicle at the last scored step."""

    def refine(self, d: np.ndarray, s: StepGeometry, tracking: bool,
               stored: int) -> np.ndarray:
        """The best candidate in track mode with coordinates stored, else ``d``."""
        if not (tracking and stored):
            self.previous = None
            return d
        return self._direction(s.x, d, s.state, s.heading, s.g, s.w_d, s.last)

    def _direction(self, x: np.ndarray, d: np.ndarray, state: object | None,
                   heading: np.ndarray, g: np.ndarray, w_d: float,
                   last: np.ndarray | None) -> np.ndarray:
        """The direction (class docstring); ``d`` (the field's) if no sensed, confirmed
        coordinate is within reach. ``heading``, ``g``: "ahead" and the goal direction of
        this step's weights; ``w_d``: this step's destination weight; ``last``: the
        previous step's command (the vehicle's axis when ``state`` has no velocity)."""
        p = self._p
        mem = self._memory
        off = mem.offsets_from(x)
        d2 = np.einsum("md,md->m", off, off)
        near = d2 < self._reach2
        virtual = mem.virtual
        sensed = near & ~virtual
        if p.confirm_hits > 1:
            sensed &= mem.counts >= p.confirm_hits
        if not sensed.any():
            self.previous = None
            return d
        keep = sensed | (near & virtual)  # virtual points push, but need no clearance
        off, d2 = off[keep], d2[keep]
        w = self._weights(d2, off @ heading, off @ g)[0] * mem.gains[keep]
        clearance = np.where(virtual[keep], 0.0, p.reach_clearance)
        U = self._cands
        U[-1] = d
        h = body_axis(state, last if last is not None else d)
        bend = self.bend(x, h) if p.reach_carry_turn else None
        norms = None
        if (p.reach_path_model == "arc" and mem.uses_jit and jit.enabled()
                and jit_reachable.matches_numpy()):
            # the same bits as predicted_paths and path_costs' einsums, in one pass
            h0, e2, theta, _, s_after, arc, lag0, lag = _path_factors(
                h, U, p.reaction_distance, p.reach_horizon, p.reach_delay, self._samples,
                bend)
            paths, goal2, p2 = jit_reachable.path_geometry(
                p.reaction_distance, h0, e2, U, theta, s_after, arc, lag0, lag,
                x - self._destination)
            norms = (goal2, p2)
        else:
            paths = self._paths(h, U, p.reaction_distance, p.reach_horizon,
                                p.reach_delay, self._samples, bend)
        best = _branch_and_bound(
            paths, U, off, x, self._destination, goal_weight=w_d, w_d=p.w_d,
            min_distance=p.min_distance, weight=w,
            body_radius=p.body_radius, clearance=clearance, barrier=p.reach_barrier,
            inertia=p.reach_inertia, vertical_cost=p.reach_vertical_cost,
            previous=self.previous, field=d, heading=h, truncate=p.reach_truncate,
            compiled=mem.uses_jit, norms=norms,
        )[0]
        choice = U[best].copy()
        self.previous = choice
        return choice

    def bend(self, x: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, float] | None:
        """The turn the vehicle is in: (unit normal to ``h`` towards which it turns,
        curvature 1/m, at most 1 / ``reaction_distance``) from its axis at the last call,
        if that was at most 2 m ago; None when straight or unknown."""
        prev, self.axis_prev = self.axis_prev, (x.copy(), h.copy())
        if prev is None:
            return None
        moved = x - prev[0]
        dist = float(np.sqrt(moved @ moved))
        if not 1e-6 < dist <= 2.0:
            return None
        c = float(np.clip(h @ prev[1], -1.0, 1.0))
        ang = math.acos(c)
        if ang < 1e-6:
            return None
        v = h - prev[1]
        v -= (v @ h) * h
        nv = float(np.sqrt(v @ v))
        if nv < 1e-12:
            return None
        return v / nv, min(ang / dist, 1.0 / self._p.reaction_distance)
