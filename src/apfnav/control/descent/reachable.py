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
"""

from __future__ import annotations

import math

import numpy as np

from apfnav.control import jit
from apfnav.control.config import ResolvedConfig
from apfnav.control.deadlock import perpendicular_basis
from apfnav.control.descent.base import DescentBase, StepGeometry
from apfnav.control.memory import ObstacleMemory
from apfnav.control.motion import body_axis
from apfnav.control.weights import WeightKernel

__all__ = ["ELEVATIONS_DEG", "MAX_SPACING", "PATH_SAMPLES", "TIE_BREAK", "Reachable",
           "candidate_directions", "path_costs", "path_samples",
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
    rest = np.maximum(s[None, :] - radius * theta[:, None], 0.0)  # (K, S) straight after
    # the angle turned so far, min(s / radius, theta): sin and cos of the S + K values it
    # takes, not of its K x S entries
    arc = s / radius
    on_arc = _on_arc(arc, theta)
    along = _pick(on_arc, radius * np.sin(arc), radius * np.sin(theta))  # (K, S)
    if straight:  # the lag along the heading (summed as before bend existed: same bits)
        along = np.minimum(s_all, delay)[None, :] + along
    across = _pick(on_arc, radius * (1.0 - np.cos(arc)), radius * (1.0 - np.cos(theta)))
    lag = ()
    if not straight:  # the lag on the arc of the present turn
        a = k * np.minimum(s_all, delay)  # (S,) angle turned on it
        lag = ((np.sin(a) / k, heading), ((1.0 - np.cos(a)) / k, n))
    return _combine(along, across, rest, h, e2, directions, lag)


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
        cost = cost + (np.asarray(weight) / np.maximum(closest - body_radius, 0.1)).sum(1)
        need = np.minimum(clearance, np.sqrt(r2))
        short = np.maximum(need[None, :] - closest, 0.0)
        cost = cost + (barrier * w_d) * np.einsum("km,km->k", short, short)
    if previous is not None and inertia > 0.0:
        cost = cost + (0.5 * inertia * w_d) * (1.0 - directions @ previous)
    if D == 3 and vertical_cost > 0.0:
        dz = directions[:, 2] - (0.0 if field is None else float(field[2]))
        cost = cost + (vertical_cost * w_d) * np.abs(dz)
    if heading is not None:
        cost = cost + (TIE_BREAK * w_d) * np.arccos(np.clip(directions @ heading, -1.0, 1.0))
    return cost



class Reachable(DescentBase):
    """The reachable descent (module docstring), as a descent of
    :class:`apfnav.AvoidanceController`.

    The field, the memory, the weights and the deadlock detector run as for eq. 4; in
    track mode the commanded direction is then the candidate (or the field's own direction)
    whose predicted path, an arc of radius ``reaction_distance`` after ``reach_delay``
    metres, costs least (:func:`path_costs`). Each stored coordinate within
    ``reach_horizon + reach_clearance`` counts in eq. 1 with this step's weight; the sensed,
    confirmed ones also in the clearance barrier. With no sensed, confirmed coordinate that
    near, and throughout an escape (Figure 3's direction is commanded as it is), the
    field's direction is commanded. It acts in :meth:`refine` only.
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
        paths = predicted_paths(h, U, p.reaction_distance, p.reach_horizon, p.reach_delay,
                                self._samples, bend)
        cost = path_costs(
            paths, U, off, x, self._destination, goal_weight=w_d, w_d=p.w_d,
            min_distance=p.min_distance, weight=w,
            body_radius=p.body_radius, clearance=clearance, barrier=p.reach_barrier,
            inertia=p.reach_inertia, vertical_cost=p.reach_vertical_cost,
            previous=self.previous, field=d, heading=h, truncate=p.reach_truncate,
            compiled=mem.uses_jit,
        )
        choice = U[int(np.argmin(cost))].copy()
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
