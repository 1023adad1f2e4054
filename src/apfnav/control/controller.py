"""The potential-method avoidance controller (paper Figure 2) and the textbook reference.

Call ``step(position, detections, t)`` at every control step; it returns a :class:`Command`
whose ``direction`` is the unit moving direction (world frame) for the vehicle's autopilot.
Pure numpy; no simulator import.

Inputs (world frame, z up, metres, seconds):

- ``position``: (D,) vehicle position; NaN/inf raises :class:`~apfnav.errors.InputError`.
- ``detections``: (N, D) obstacle points seen this step (N may be 0). Rows with NaN or inf
  are dropped silently (a sensor's no-return), a wrong shape raises.
- ``t``: time, s (used by the deadlock detector and the escape timer).

Direction fallbacks (never NaN): if the field's vector is zero (the vehicle exactly at a
balanced point, on a stored coordinate or on the destination), the previous direction is
kept; at the very first step, the direction to the destination; if that is zero too, the
first axis (+x).

:class:`AvoidanceController` also has extensions for cluttered 2D worlds (a ground robot
among dense obstacles, e.g. the BARN benchmark), each behind a
:class:`~apfnav.control.config.ControllerConfig` field whose default keeps the paper's logic: the
clearance law of the obstacle potential (:func:`apfnav.control.field.clearance_repulsion`), a
memory that keeps the nearest coordinates when full, the lookahead descent and the speed
control described in :class:`AvoidanceController`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from apfnav.control import jit
from apfnav.control.config import ControllerConfig, ResolvedConfig
from apfnav.control.deadlock import DeadlockMonitor, escape_side
from apfnav.control.descent.reachable import (
    candidate_directions,
    path_costs,
    path_samples,
    predicted_paths,
)
from apfnav.control.field import (
    clearance_potential,
    clearance_repulsion,
    repulsion,
    repulsion_inverse,
)
from apfnav.control.memory import ObstacleMemory
from apfnav.control.weights import WeightKernel, goal_weight
from apfnav.errors import ConfigError, InputError

__all__ = ["Command", "AvoidanceController", "PlainPotential", "ControllerConfig",
           "STOP_SPEED", "corridor_gap", "escape_direction"]


@dataclass(frozen=True, slots=True)
class Command:
    """One control step's output.

    Attributes:
        direction: (D,) finite unit moving direction, world frame.
        mode: ``"track"`` (following the field) or ``"escape"`` (deadlock escape).
        w_d: destination weight used this step (m^2, see :mod:`apfnav.control.weights`).
        memory_size: number of obstacle coordinates stored after this step.
        escapes: deadlock escapes started since ``reset()``.
        speed: commanded speed as a fraction of the vehicle's nominal speed, in (0, 1].
    """

    direction: np.ndarray
    mode: str
    w_d: float
    memory_size: int
    escapes: int = 0
    speed: float = 1.0


def _as_vector(value: ArrayLike, name: str, dimension: int | None) -> np.ndarray:
    """``value`` as a new finite float vector of ``dimension`` entries (2 or 3 if None)."""
    v = np.array(value, dtype=float)
    if v.ndim != 1 or (dimension is not None and v.shape[0] != dimension):
        want = f"({dimension},)" if dimension is not None else "(2,) or (3,)"
        raise InputError(f"{name}: expected shape {want}, got {v.shape}")
    if dimension is None and v.shape[0] not in (2, 3):
        raise InputError(f"{name}: expected shape (2,) or (3,), got {v.shape}")
    values = v.tolist()
    if not all(map(math.isfinite, values)):
        raise InputError(f"{name}: expected finite values, got {values}")
    return v


def _as_time(t: object, last: float | None) -> float:
    """``t`` as a finite float of seconds, not earlier than ``last`` (the previous step)."""
    if isinstance(t, bool) or not isinstance(t, int | float | np.integer | np.floating):
        raise InputError(f"t: expected a time in seconds (a number), got {t!r}")
    t = float(t)
    if not np.isfinite(t):
        raise InputError(f"t: expected a finite time in seconds, got {t!r}")
    if last is not None and t < last:
        raise InputError(f"t: expected a time >= the previous step's {last!r} s (call reset() "
                         f"to start again), got {t!r}")
    return t


def _as_detections(value: ArrayLike | None, dimension: int) -> np.ndarray:
    if value is None:
        return np.empty((0, dimension))
    d = np.asarray(value, dtype=float)
    if d.size == 0:
        return np.empty((0, dimension))
    if d.ndim != 2 or d.shape[1] != dimension:
        raise InputError(f"detections: expected shape (N, {dimension}), got {d.shape}")
    if math.isfinite(np.add.reduce(d, axis=None)):  # one reduction; NaN/inf make it so
        return d
    return d[np.isfinite(d).all(axis=1)]


class _Base:
    """Shared set-up: destination, dimension, fallbacks."""

    def __init__(self, config: ControllerConfig | None, destination: ArrayLike) -> None:
        self.config = config if config is not None else ControllerConfig()
        if not isinstance(self.config, ControllerConfig):
            raise InputError(
                f"config: expected a ControllerConfig, got {type(self.config).__name__}"
            )
        self.destination = _as_vector(destination, "destination", None)
        self.destination.flags.writeable = False
        self.dimension = int(self.destination.shape[0])
        self._p: ResolvedConfig = self.config.resolved()
        self._axis = np.zeros(self.dimension)
        self._axis[0] = 1.0
        self._ones = np.ones(self.dimension)

    def _goal_geometry(self, x: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
        """Offset to the destination, its length (m) and unit direction (fallbacks as in
        the module docstring)."""
        rel = self.destination - x
        r = math.sqrt(np.dot(rel, rel))
        g = rel * (1.0 / r) if r > 1e-12 else (
            self._last if self._last is not None else self._axis)
        return rel, r, g

    def _finish(self, vector: np.ndarray, g: np.ndarray) -> np.ndarray:
        n = math.sqrt(np.dot(vector, vector))
        if n > 1e-12 and math.isfinite(n):
            d = vector * (1.0 / n)
        elif self._last is not None:
            d = self._last
        else:
            d = g
        self._last = d
        return d


_SWEEP = (0.0, 0.25, 0.5, 0.75, 1.0)
"""Fractions of the turn from the heading to the commanded direction checked for free way."""
STOP_SPEED = 1e-3
"""Speed fraction commanded when the way ahead is blocked (the vehicle turns in place)."""


def corridor_gap(offsets: np.ndarray, direction: np.ndarray, radius: float) -> np.ndarray:
    """Free distance along each unit ``direction`` (K, D) (or one (D,)) before a disc (ball)
    of ``radius`` around the vehicle touches one of the coordinates at ``offsets`` (M, D)
    from it, m: ``min_i a_i - sqrt(radius^2 - l_i^2)`` over the coordinates ahead
    (``a_i = o_i . u > 0``) and within the corridor (``l_i^2 = |o_i|^2 - a_i^2 < radius^2``);
    ``inf`` where none is in the way, ``<= 0`` where the disc already overlaps one ahead.
    Shape (K,) (a float for one direction)."""
    U = np.atleast_2d(direction)
    along = offsets @ U.T  # (M, K)
    lat2 = np.einsum("md,md->m", offsets, offsets)[:, None] - along * along
    rad2 = radius * radius
    threat = (along > 0.0) & (lat2 < rad2)
    gap = np.where(threat, along - np.sqrt(np.maximum(rad2 - lat2, 0.0)), np.inf)
    out = gap.min(axis=0) if offsets.shape[0] else np.full(U.shape[0], np.inf)
    return float(out[0]) if np.ndim(direction) == 1 else out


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


class PlainPotential(_Base):
    """Eq. 1-4 alone: the textbook reference.

    No memory beyond the current detections, fixed weights (each detection
    ``w_o * reaction_distance^2``; the destination ``w_d * max(r_d0, near_goal_distance)^2``
    with ``r_d0`` the destination distance at the first step, so that it starts with the
    same pull as :class:`AvoidanceController`), no deadlock escape.
    """

    def __init__(self, config: ControllerConfig | None, destination: ArrayLike) -> None:
        super().__init__(config, destination)
        self.reset()

    def reset(self) -> None:
        """Forget the fixed destination weight and the last direction."""
        self._last: np.ndarray | None = None
        self._w_d: float | None = None
        self._t: float | None = None

    def step(self, position: ArrayLike, detections: ArrayLike | None, t: float = 0.0,
             state: object | None = None) -> Command:
        """One control step (see the module docstring); ``state`` is ignored."""
        p = self._p
        x = _as_vector(position, "position", self.dimension)
        t = self._t = _as_time(t, self._t)
        det = _as_detections(detections, self.dimension)
        rel_d, r_d, g = self._goal_geometry(x)
        if self._w_d is None:
            self._w_d = goal_weight(r_d, p.w_d, p.near_goal_distance)
        rc = max(r_d, p.min_distance)
        v = (self._w_d / (rc * rc * rc)) * rel_d
        if det.shape[0]:
            off = det - x
            dist = np.sqrt(np.einsum("md,md->m", off, off))
            w = np.full(det.shape[0], p.w_o * p.reaction_distance**2)
            v = v + repulsion(off, dist, w, p.min_distance)
        return Command(self._finish(v, g), "track", self._w_d, int(det.shape[0]))


class AvoidanceController(_Base):
    """The paper's control logic: eq. 1-4 on a stored, updated obstacle coordinate list,
    weights adapted to conditions, and the deadlock escape of Figure 3.

    Args:
        config: parameters (``None``: defaults); see :class:`ControllerConfig`.
        destination: (D,) destination, world frame, m; D is 2 or 3.

    Each step: store/merge detections (:mod:`apfnav.control.memory`), forget avoided obstacles,
    weight each stored coordinate and the destination (:mod:`apfnav.control.weights`), sum the
    field's ``-grad P``, watch for a deadlock (:mod:`apfnav.control.deadlock`) and, in one, escape:
    pin the coordinates near the vehicle, store a virtual obstacle at the deadlock point,
    lower ``w_d`` by ``escape_goal_factor``, move away with a symmetry-breaking side bias
    until ``escape_distance`` from the deadlock point (or ``escape_duration``), restore
    ``w_d`` and go on around the stored obstacle.

    **Extensions for clutter** (all off by default; ``apfnav.experiments.benchmarks.barn`` has the
    parameter set used on BARN). Free way: the free distance ``f(u)`` along a unit
    direction ``u`` is :func:`corridor_gap` of the *sensed* coordinates (virtual ones do
    not block) with the radius ``body_radius + speed_margin``.

    - ``repulsion_law = "clearance"``: eq. 1 on the hull clearance instead of the centre
      distance (:func:`apfnav.control.field.clearance_repulsion`); it diverges where the hull
      touches a coordinate and vanishes at ``influence_distance`` from it.
    - ``descent = "lookahead"`` (2D): instead of the direction of ``-grad P`` at the
      vehicle, the direction ``u_k`` (``lookahead_directions`` evenly spaced, from +x) whose
      step ends at the lowest potential::

          k* = argmin_k  P(x + min(f(u_k), lookahead) u_k)
                         + lookahead_inertia * (w_d / r_d^2) * (1 - u_k . d_prev) / 2

      over the free directions (``f(u_k) > 0``). P is eq. 3 with this step's weights (the
      destination weight scheduled at the current distance ``r_d``, each coordinate's
      ``w_i``, the law of ``repulsion_law``); the second term is the potential of
      ``lookahead_inertia`` metres of progress for a full reversal of the last direction
      ``d_prev``, so near-equal choices do not flip from step to step. As ``lookahead``
      tends to 0 the choice tends to the direction of ``-grad P`` (eq. 4); a finite step
      sees past the potential barrier at the mouth of a gap, and never takes a blocked
      way. In an escape the escape's vector (Figure 3) is replaced by the free direction
      nearest to it. With no free direction, the most open one is commanded.
    - ``descent = "reachable"`` (2D and 3D; not an extension for clutter but for vehicles
      that turn on an arc, e.g. a torpedo AUV): the field, the memory, the weights and the
      deadlock detector run as above; in track mode the commanded direction is then the
      candidate (or the field's own direction) whose predicted path, an arc of radius
      ``reaction_distance`` after ``reach_delay`` metres, costs least on the potential
      (:mod:`apfnav.control.descent.reachable`). Each stored coordinate within ``reach_horizon +
      reach_clearance`` counts in eq. 1 with this step's weight; the sensed, confirmed
      ones also in the clearance barrier. With no sensed, confirmed coordinate that near,
      and throughout an escape (Figure 3's direction is commanded as it is), the field's
      direction is commanded.
    - ``speed_clearance > 0``: speed control (``Command.speed``, a fraction of the
      vehicle's nominal speed)::

          speed = clip(min(g / speed_clearance, s / slow_clearance), min_speed, 1)

      with ``g`` the smallest free distance over the headings the vehicle passes through
      turning from its current heading (velocity, or yaw at rest) to the commanded
      direction (5 samples), and ``s`` the smallest hull clearance to a sensed coordinate
      in front of it (``s`` term only if ``slow_clearance > 0``): slower near obstacles,
      slower while turning towards them. When ``g <= 0`` the way is blocked and the speed
      is :data:`STOP_SPEED` (the vehicle turns in place). It applies in escapes too.
    - ``memory_relevance = "distance"``: a full memory drops the farthest entries first,
      whether or not they are behind (see :mod:`apfnav.control.memory`).
    """

    def __init__(self, config: ControllerConfig | None, destination: ArrayLike) -> None:
        super().__init__(config, destination)
        p = self._p
        self.memory = ObstacleMemory(
            self.dimension, p.capacity, p.merge_distance, p.forget_distance,
            relevance=p.memory_relevance,
        )
        self.monitor = DeadlockMonitor(
            p.deadlock_window, p.progress_ratio, p.min_progress, p.alternation_steps
        )
        self._base_w = p.w_o * p.reaction_distance**2
        self._weights = WeightKernel(
            base=self._base_w, behind_factor=p.behind_factor,
            influence=p.influence_distance, path_halfwidth=p.path_halfwidth,
            approach_gain=p.approach_gain, approach_distance=p.approach_distance,
            min_distance=p.min_distance,
        )
        if p.repulsion_law == "clearance" and p.influence_distance <= p.body_radius:
            raise ConfigError(
                f"influence_distance: must exceed body_radius ({p.body_radius:g} m) with "
                f"repulsion_law 'clearance', got {p.influence_distance:g}"
            )
        # the compiled pass (apfnav.control.jit) covers the paper's logic; the clutter extensions
        # that need the per-coordinate arrays run on numpy
        self._jit = self.memory.uses_jit and (
            p.repulsion_law != "clearance" and p.descent != "lookahead"
            and p.speed_clearance <= 0.0 and p.escape_weights == "goal"
        )
        if self._jit:  # (the memory, built with use_jit, has compiled the kernels)
            consts = {**self._weights.constants, "forget2": p.forget_distance**2,
                      "confirm": float(p.confirm_hits)}
            self._field_params = np.array([consts[name] for name in jit.FIELD_PARAMS])
            self._drop = np.zeros(p.capacity, dtype=np.bool_)
        self._look = p.descent == "lookahead"
        self._reachable = p.descent == "reachable"
        if self._reachable:
            # the fixed candidates, and a last row for this step's field direction
            cands = candidate_directions(self.dimension, p.reach_headings)
            self._reach_cands = np.vstack([cands, np.zeros((1, self.dimension))])
            self._reach_samples = path_samples(p.reach_horizon)
            reach = p.reach_horizon + p.reach_clearance  # m: what the paths can come near
            self._reach2 = reach * reach
        if self._look:
            if self.dimension != 2:
                raise ConfigError(f"descent: 'lookahead' is 2D only, the destination is "
                                  f"{self.dimension}D")
            ang = 2.0 * np.pi * np.arange(p.lookahead_directions) / p.lookahead_directions
            self._cands = np.column_stack([np.cos(ang), np.sin(ang)])
        self.reset()

    def reset(self) -> None:
        """Clear memory, deadlock history and escape state."""
        self.memory.reset()
        self.monitor.reset()
        self._t: float | None = None
        self._last: np.ndarray | None = None
        self.mode = "track"
        self.escapes = 0
        self._streak = 0
        self._escape_origin: np.ndarray | None = None
        self._escape_t0 = 0.0
        self._escape_side: np.ndarray | None = None
        self._escape_limit = 0.0
        self._reach_prev: np.ndarray | None = None
        self._axis_prev: tuple[np.ndarray, np.ndarray] | None = None

    def step(self, position: ArrayLike, detections: ArrayLike | None, t: float = 0.0,
             state: object | None = None) -> Command:
        """One control step (see the module docstring).

        ``state`` (optional): an object with a world-frame ``velocity`` (D,), m/s, e.g. a
        :class:`~apfnav.sim.state.VehicleState`; its direction is what "ahead" means for
        the obstacle weights (without it, the last commanded direction).
        """
        p = self._p
        x = _as_vector(position, "position", self.dimension)
        t = self._t = _as_time(t, self._t)
        det = _as_detections(detections, self.dimension)
        rel_d, r_d, g = self._goal_geometry(x)
        mem = self.memory
        escaping = self.mode == "escape"
        mem.add(det, t, x, self.destination)
        heading = g if escaping else self._heading_reference(state, g)
        n = len(mem)
        if n and self._jit:
            # forget, weights and repulsion in one compiled pass (apfnav.control.jit)
            push = np.empty(self.dimension)
            if self._drop.shape[0] < n:  # a memory swapped for a larger one
                self._drop = np.zeros(mem.capacity, dtype=np.bool_)
            if jit.field_pass(mem.record_matrix, n, x, g, heading, self._field_params,
                              escaping, r_d > 1e-12, push, self._drop):
                mem.discard(self._drop[:n])
            n = len(mem)
        elif n:
            # the stored coordinates' geometry, once: offsets, squared distances and the
            # projections on the heading reference and the goal direction
            off = mem.offsets_from(x)
            d2 = np.dot(off * off, self._ones)
            along = np.dot(off, g)
            # on the destination (r_d <= 1e-12 m) nothing is behind: forget nothing, as
            # the compiled pass does
            kept = mem.forget(x, self.destination, keep_pinned=escaping, offsets=off, dist2=d2,
                              along=along if r_d > 1e-12 else np.zeros_like(along))
            n = len(mem)
            if n < kept.shape[0]:
                off, d2, along = off[kept], d2[kept], along[kept]

        w_d = goal_weight(r_d, p.w_d, p.near_goal_distance) if p.adapt_goal_weight else (
            p.w_d * p.sensor_range**2
        )
        if escaping:
            w_d *= p.escape_goal_factor
        rc = max(r_d, p.min_distance)
        attract = (w_d / (rc * rc * rc)) * rel_d
        if n and self._jit:
            if p.braking_factor < 1.0 and not escaping:
                push = self._steer_instead_of_braking(push, heading, g)
        elif n:
            w, inv_r = self._weights(d2, np.dot(off, heading), along)
            w *= mem.gains
            if escaping and p.escape_weights == "both":
                w = np.maximum(w, self._motion_weights(off, d2, state) * mem.gains)
            if p.confirm_hits > 1:
                w *= mem.counts >= p.confirm_hits
            if p.repulsion_law == "clearance":
                dist = np.sqrt(d2)
                push = clearance_repulsion(off, dist, w, p.body_radius, self._reach,
                                           p.min_distance)
            else:
                push = repulsion_inverse(off, inv_r, w)
            if p.braking_factor < 1.0 and not escaping:
                push = self._steer_instead_of_braking(push, heading, g)
        else:
            push = np.zeros(self.dimension)
        v = attract + push

        look = self._look and n > 0
        solid = None  # offsets of the sensed (not virtual) coordinates: what blocks the way
        if n and (look or p.speed_clearance > 0.0):
            blocks = ~mem.virtual  # sensed (not virtual) and confirmed coordinates
            if p.confirm_hits > 1:
                blocks &= mem.counts >= p.confirm_hits
            solid = off if blocks.all() else off[blocks]
        free = corridor_gap(solid, self._cands, self._radius) if look else None

        if escaping:
            v = self._escape_vector(v, x, t, attract)
            if look:
                v = self._nearest_free(v, free)
        else:
            if look:
                v = self._lookahead(x, off, w, w_d, r_d, free)
            goalward = float(v @ g)
            if self.monitor.update(t, x, r_d, goalward) and self._anything_confirmed(n):
                v = self._start_escape(x, t, push, g, attract)
                if look:
                    v = self._nearest_free(v, free)
            elif r_d > p.escape_distance:
                self._streak_decay(x)
        last = self._last
        d = self._finish(v, g)
        if self._reachable:
            if self.mode == "track" and len(mem):
                d = self._reachable_direction(x, d, state, heading, g, w_d, last)
            else:  # nothing stored, or an escape (Figure 3's direction as it is)
                self._reach_prev = None
        started = self.mode == "escape" and not escaping
        w_used = w_d * p.escape_goal_factor if started else w_d
        speed = 1.0
        if p.speed_clearance > 0.0 and n:
            speed = self._speed(solid, d, self._body_axis(state, heading))
        return Command(d, self.mode, float(w_used), len(mem), self.escapes, speed)

    # -- reachable descent (see the class docstring) ------------------------------------
    def _reachable_direction(self, x: np.ndarray, d: np.ndarray, state: object | None,
                             heading: np.ndarray, g: np.ndarray, w_d: float,
                             last: np.ndarray | None) -> np.ndarray:
        """The reachable descent's direction (track mode); ``d`` (the field's) if no sensed,
        confirmed coordinate is within reach. ``heading``, ``g``: "ahead" and the goal
        direction of this step's weights; ``w_d``: this step's destination weight;
        ``last``: the previous step's command (the vehicle's axis when ``state`` has no
        velocity)."""
        p = self._p
        mem = self.memory
        off = mem.offsets_from(x)
        d2 = np.einsum("md,md->m", off, off)
        near = d2 < self._reach2
        virtual = mem.virtual
        sensed = near & ~virtual
        if p.confirm_hits > 1:
            sensed &= mem.counts >= p.confirm_hits
        if not sensed.any():
            self._reach_prev = None
            return d
        keep = sensed | (near & virtual)  # virtual points push, but need no clearance
        off, d2 = off[keep], d2[keep]
        w = self._weights(d2, off @ heading, off @ g)[0] * mem.gains[keep]
        clearance = np.where(virtual[keep], 0.0, p.reach_clearance)
        U = self._reach_cands
        U[-1] = d
        h = self._body_axis(state, last if last is not None else d)
        bend = self._bend(x, h) if p.reach_carry_turn else None
        paths = predicted_paths(h, U, p.reaction_distance, p.reach_horizon, p.reach_delay,
                                self._reach_samples, bend)
        cost = path_costs(
            paths, U, off, x, self.destination, goal_weight=w_d, w_d=p.w_d,
            min_distance=p.min_distance, weight=w,
            body_radius=p.body_radius, clearance=clearance, barrier=p.reach_barrier,
            inertia=p.reach_inertia, vertical_cost=p.reach_vertical_cost,
            previous=self._reach_prev, field=d, heading=h, truncate=p.reach_truncate,
            compiled=self.memory.uses_jit,
        )
        choice = U[int(np.argmin(cost))].copy()
        self._reach_prev = choice
        self._last = choice
        return choice

    def _bend(self, x: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, float] | None:
        """The turn the vehicle is in: (unit normal to ``h`` towards which it turns,
        curvature 1/m, at most 1 / ``reaction_distance``) from its axis at the last call,
        if that was at most 2 m ago; None when straight or unknown."""
        prev, self._axis_prev = self._axis_prev, (x.copy(), h.copy())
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

    # -- extensions for clutter (see the class docstring) --------------------------------
    @property
    def _reach(self) -> float:
        """Clearance at which the clearance law vanishes, m."""
        return self._p.influence_distance - self._p.body_radius

    @property
    def _radius(self) -> float:
        """Radius of the free-way corridor, m."""
        return self._p.body_radius + self._p.speed_margin

    def _lookahead(self, x: np.ndarray, off: np.ndarray, w: np.ndarray,
                   w_d: float, r_d: float, free: np.ndarray) -> np.ndarray:
        """The lookahead descent's direction (class docstring)."""
        p = self._p
        U = self._cands
        ok = free > 0.0
        if not ok.any():
            return U[int(np.argmax(free))].copy()
        y = x + np.minimum(free, p.lookahead)[:, None] * U  # (K, D) end points
        rel = y - self.destination
        P = -w_d / np.maximum(np.sqrt(np.einsum("kd,kd->k", rel, rel)), p.min_distance)
        live = w > 0.0
        if live.any():
            dy = y[:, None, :] - (off[live] + x)[None, :, :]  # (K, M', D)
            r = np.sqrt(np.einsum("kmd,kmd->km", dy, dy))
            if p.repulsion_law == "clearance":
                P = P + clearance_potential(r, p.body_radius, self._reach,
                                            p.min_distance) @ w[live]
            else:
                P = P + (1.0 / np.maximum(r, p.min_distance)) @ w[live]
        if p.lookahead_inertia > 0.0 and self._last is not None:
            pull = w_d / max(r_d, p.min_distance) ** 2
            P = P + (0.5 * p.lookahead_inertia * pull) * (1.0 - U @ self._last)
        P = np.where(ok, P, np.inf)
        return U[int(np.argmin(P))].copy()

    def _nearest_free(self, v: np.ndarray, free: np.ndarray) -> np.ndarray:
        """The free candidate direction closest to ``v`` (the most open one if none is)."""
        U = self._cands
        ok = free > 0.0
        if not ok.any():
            return U[int(np.argmax(free))].copy()
        return U[int(np.argmax(np.where(ok, U @ v, -np.inf)))].copy()

    def _body_axis(self, state: object | None, fallback: np.ndarray) -> np.ndarray:
        """Unit vector the vehicle moves along now: its velocity when it moves, else (2D)
        its yaw, else ``fallback``."""
        vel = getattr(state, "velocity", None)
        if vel is not None and vel.shape == fallback.shape:
            nv = float(np.sqrt(vel @ vel))
            if nv > 1e-3 and np.isfinite(nv):
                return vel / nv
        yaw = getattr(state, "yaw", None)
        if self.dimension == 2 and yaw is not None and np.isfinite(yaw):
            return np.array([np.cos(yaw), np.sin(yaw)])
        return fallback

    def _speed(self, solid: np.ndarray, direction: np.ndarray, heading: np.ndarray) -> float:
        """The speed control's fraction (class docstring)."""
        p = self._p
        if self.dimension == 2:
            th = float(np.arctan2(heading[1], heading[0]))
            turn = float(np.arctan2(direction[1], direction[0])) - th
            turn = (turn + np.pi) % (2.0 * np.pi) - np.pi
            ang = th + turn * np.asarray(_SWEEP)
            H = np.column_stack([np.cos(ang), np.sin(ang)])
        else:
            H = np.array([(1.0 - a) * heading + a * direction for a in _SWEEP])
            nh = np.sqrt(np.einsum("kd,kd->k", H, H))
            H = H[nh > 1e-9] / nh[nh > 1e-9, None]
        gap = float(np.min(corridor_gap(solid, H, self._radius)))
        if gap <= 0.0:
            return STOP_SPEED
        frac = gap / p.speed_clearance
        if p.slow_clearance > 0.0:
            front = solid @ heading > 0.0
            if front.any():
                d2 = np.einsum("md,md->m", solid[front], solid[front])
                s_front = float(np.sqrt(d2.min())) - p.body_radius
                frac = min(frac, max(s_front, 0.0) / p.slow_clearance)
        return float(min(max(frac, p.min_speed), 1.0))

    def _steer_instead_of_braking(self, push: np.ndarray, heading: np.ndarray,
                                  g: np.ndarray) -> np.ndarray:
        """Turn part of the push that points against ``heading`` sideways (see
        ``ControllerConfig.braking_factor``)."""
        brake = float(push @ heading)
        if brake >= 0.0:
            return push
        moved = (1.0 - self._p.braking_factor) * brake  # < 0
        side = push - brake * heading  # the push's part across the heading
        n = float(np.sqrt(side @ side))
        # head-on (no sideways part): the same deterministic tie-break as the escape
        side = side / n if n > 1e-9 * -brake else escape_side(np.zeros_like(push), heading)
        return push - moved * heading - moved * side

    def _heading_reference(self, state: object | None, g: np.ndarray) -> np.ndarray:
        """Unit vector of "ahead": the vehicle's velocity if a state with one is given,
        else the last commanded direction, else the goal direction."""
        vel = getattr(state, "velocity", None)
        if vel is not None and vel.shape == g.shape:
            vel = np.asarray(vel, dtype=np.float64)
            n = float(np.sqrt(vel @ vel))
            if n > 1e-6 and np.isfinite(n):
                return vel / n
        return self._last if self._last is not None else g

    def _anything_confirmed(self, n: int) -> bool:
        """Whether one of the ``n`` stored coordinates takes part in the field (a deadlock
        needs an obstacle: an unconfirmed echo does not start an escape)."""
        if not n:
            return False
        ch = self._p.confirm_hits
        return ch <= 1 or bool(np.count_nonzero(self.memory.counts >= ch))

    # -- escape (Figure 3) -------------------------------------------------------------
    def _motion_weights(self, off: np.ndarray, dist2: np.ndarray,
                        state: object | None) -> np.ndarray:
        """Obstacle weights with the direction of motion as both "ahead" and the path
        (``escape_weights = "both"``): what the escape is running into counts in full.
        ``dist2``: squared norms of the offsets ``off`` (M, D)."""
        ref = self._last if self._last is not None else self._axis
        m = self._heading_reference(state, ref)
        toward = np.dot(off, m)
        return self._weights(dist2, toward, toward.copy())[0]

    def _start_escape(self, x: np.ndarray, t: float, push: np.ndarray, g: np.ndarray,
                      attract: np.ndarray) -> np.ndarray:
        p = self._p
        self.mode = "escape"
        self.escapes += 1
        self._streak += 1
        self._escape_origin = x.copy()
        self._escape_t0 = t
        self._escape_side = escape_side(push, g)
        self._escape_limit = p.escape_distance * p.escape_growth ** (self._streak - 1)
        self.memory.pin_near(x, p.pin_radius)
        if p.virtual_obstacle_gain > 0:
            self.memory.pin_point(x, t, p.virtual_obstacle_gain)
        # this step already moves away: the lowered pull plus the side bias
        v = attract * p.escape_goal_factor + push
        return self._escape_vector(v, x, t, attract * p.escape_goal_factor)

    def _escape_vector(self, v: np.ndarray, x: np.ndarray, t: float,
                       attract: np.ndarray) -> np.ndarray:
        """The escape's direction (Figure 3) from the field ``v`` (lowered pull + push) and
        the lowered ``attract``; ends the escape when it has gone far or long enough."""
        p = self._p
        assert self._escape_origin is not None and self._escape_side is not None
        moved = x - self._escape_origin
        if (float(np.sqrt(moved @ moved)) >= self._escape_limit
                or t - self._escape_t0 >= p.escape_duration):
            self.mode = "track"
            self.monitor.reset()
            return v
        return escape_direction(v, self._escape_side, p.escape_bias, p.escape_scale,
                                attract, p.escape_goal_factor)

    def _streak_decay(self, x: np.ndarray) -> None:
        """A run of escapes ends once the vehicle is well clear of the last deadlock point."""
        if self._streak and self._escape_origin is not None:
            moved = x - self._escape_origin
            if float(np.sqrt(moved @ moved)) > 2.0 * self._escape_limit:
                self._streak = 0
