"""The potential-method avoidance controller: the paper's Figure 2 as a pipeline.

Call ``step(position, detections, t)`` at every control step; it returns a
:class:`~apfnav.control.base.Command` whose ``direction`` is the unit moving direction
(world frame) for the vehicle's autopilot. Pure numpy (compiled kernels optional); no
simulator import.

Inputs (world frame, z up, metres, seconds):

- ``position``: (D,) vehicle position; NaN/inf raises :class:`~apfnav.errors.InputError`.
- ``detections``: (N, D) obstacle points seen this step (N may be 0). Rows with NaN or inf
  are dropped silently (a sensor's no-return), a wrong shape raises.
- ``t``: time, s (used by the deadlock detector and the escape timer).

One step, stage by stage (each stage is a module; ``docs/architecture.md`` has the map):

1. update the stored coordinate list (:mod:`apfnav.control.memory`);
2. forget the passed coordinates, weigh the stored ones and sum their push, eq. 1
   (:mod:`apfnav.control.obstacles`: numpy, or one compiled pass);
3. adapt the destination weight and add its pull, eq. 2-3 (:mod:`apfnav.control.weights`,
   :mod:`apfnav.control.field`);
4. turn the field into a direction, eq. 4 or another descent
   (:mod:`apfnav.control.descent`);
5. watch for a deadlock and escape, Figure 3 (:mod:`apfnav.control.escape`);
6. the speed (:mod:`apfnav.control.speed`, off by default).

With the compiled kernels (:mod:`apfnav.control.jit`) and the paper's logic (the gradient
descent, inverse law, no speed control), a step runs stages 1-4 as one compiled call
(:func:`apfnav.control.jit.track_kernel`), in track mode and in an escape: the inputs are
validated once, nothing is allocated but the returned direction, and the constants the
kernel needs are prepared when the controller is constructed. The deadlock monitor (its
path length is ``math.dist``'s), an escape's start and its vector stay in Python. The
results are those of the stage-by-stage code bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from apfnav.control import jit
from apfnav.control.base import Command, ControllerBase
from apfnav.control.config import ControllerConfig, ResolvedConfig
from apfnav.control.descent.base import Descent, StepGeometry
from apfnav.control.descent.gradient import Gradient
from apfnav.control.descent.lookahead import Lookahead
from apfnav.control.descent.reachable import Reachable
from apfnav.control.escape import Escape
from apfnav.control.field import attraction
from apfnav.control.freeway import blocking_offsets
from apfnav.control.inputs import as_detections, as_detections_raw, as_time, as_vector
from apfnav.control.memory import MAX_MERGE_COUNT, ObstacleMemory
from apfnav.control.motion import body_axis, heading_reference
from apfnav.control.obstacles import CompiledObstacles, ObstacleTerms, make_obstacles
from apfnav.control.plain import PlainPotential
from apfnav.control.speed import SpeedControl
from apfnav.control.weights import WeightKernel, destination_weight
from apfnav.errors import ConfigError

__all__ = ["Command", "AvoidanceController", "PlainPotential", "ControllerConfig"]


class AvoidanceController(ControllerBase):
    """The paper's control logic: eq. 1-4 on a stored, updated obstacle coordinate list,
    weights adapted to conditions, and the deadlock escape of Figure 3.

    Args:
        config: parameters (``None``: defaults); see :class:`ControllerConfig`.
        destination: (D,) destination, world frame, m; D is 2 or 3.

    Attributes:
        memory: the stored obstacle coordinates (:class:`~apfnav.control.memory.ObstacleMemory`).
        escape: deadlock monitor and escape state (:class:`~apfnav.control.escape.Escape`).
        descent: the descent of ``config.descent`` (:mod:`apfnav.control.descent`).
        obstacles: the forget-weigh-push stage (:mod:`apfnav.control.obstacles`).
        speed_control: the speed stage, or None when ``speed_clearance`` is 0.

    The options beyond the paper (the clearance law, the lookahead and reachable descents,
    speed control, memory relevance) are described with their modules and in
    :class:`ControllerConfig`; every default keeps the paper's logic.
    """

    def __init__(self, config: ControllerConfig | None, destination: ArrayLike) -> None:
        super().__init__(config, destination)
        p = self._p
        if p.repulsion_law == "clearance" and p.influence_distance <= p.body_radius:
            raise ConfigError(
                f"influence_distance: must exceed body_radius ({p.body_radius:g} m) with "
                f"repulsion_law 'clearance', got {p.influence_distance:g}"
            )
        with jit.deferred_warm_up():  # the kernels the step calls are warmed below
            self.memory = ObstacleMemory(
                self.dimension, p.capacity, p.merge_distance, p.forget_distance,
                relevance=p.memory_relevance,
            )
        weights = WeightKernel(
            base=p.w_o * p.reaction_distance**2, behind_factor=p.behind_factor,
            influence=p.influence_distance, path_halfwidth=p.path_halfwidth,
            approach_gain=p.approach_gain, approach_distance=p.approach_distance,
            min_distance=p.min_distance,
        )
        self.obstacles = make_obstacles(p, weights, self.memory, self.dimension)
        self.escape = Escape(p)
        self.descent = _make_descent(p, self.destination, self.memory, weights)
        self.speed_control = SpeedControl(
            self.dimension, p.speed_clearance, p.slow_clearance,
            p.body_radius + p.speed_margin, p.body_radius, p.min_speed,
        ) if p.speed_clearance > 0.0 else None
        self._fast = self._fast_parts()
        if self._fast is None and self.memory.uses_jit:  # the stage-by-stage kernels
            jit.warm_up(("merge", "field_pass", "insert_full", "closest_approach")
                        + (("reachable",) if p.descent == "reachable" else ()))
        self.reset()

    def _fast_parts(self) -> tuple | None:
        """What the one-call step needs (:func:`apfnav.control.jit.track_kernel`),
        prepared once: ``(memory, obstacles, descent, kernel, params, out, head, vectors,
        flags, work)``; None when it does not apply (numpy code, or a configuration the kernel
        does not cover: another descent, speed control, the numpy obstacle stage)."""
        p, memory, D = self._p, self.memory, self.dimension
        if not (isinstance(self.obstacles, CompiledObstacles) and type(self.descent) is Gradient
                and self.speed_control is None and memory.uses_jit):
            return None
        fused = jit.dot_mode()
        if fused is None:  # numpy's dot rounds in a way the kernel does not reproduce
            return None
        consts = dict(zip(jit.FIELD_PARAMS, self.obstacles.params.tolist(), strict=True))
        consts.update(
            merge2=memory.merge_distance**2, max_count=float(MAX_MERGE_COUNT),
            merge_distance=memory.merge_distance, by_goal=float(memory.relevance == "goal"),
            w_d=p.w_d, near_goal_distance=p.near_goal_distance,
            adapt=float(p.adapt_goal_weight), w_d_fixed=p.w_d * p.sensor_range**2,
            min_distance=p.min_distance, braking_factor=p.braking_factor,
            dot_fma=float(fused), escape_goal_factor=p.escape_goal_factor)
        params = np.array([consts[name] for name in jit.TRACK_PARAMS], dtype=np.float64)
        out = np.zeros(len(jit.TRACK_OUT) + 7 * D)
        h = len(jit.TRACK_OUT)
        vectors = tuple(out[h + i * D: h + (i + 1) * D] for i in range(6))
        flags = np.zeros(memory.capacity + 64, dtype=np.bool_)
        work = np.zeros((flags.shape[0], D))
        jit.warm_up(("track",))  # loaded now (from numba's disk cache), not in a step
        return (memory, self.obstacles, self.descent, jit.track_kernel(), params, out,
                out[:3], vectors, flags, work)

    def __getstate__(self) -> dict:
        """Pickled (or deep-copied) without the one-call step's buffers (views of one array
        and a compiled dispatcher): they are prepared again when unpickled."""
        state = self.__dict__.copy()
        state["_fast"] = self._fast is not None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._fast = self._fast_parts() if state["_fast"] else None

    @property
    def mode(self) -> str:
        """``"track"`` or ``"escape"``."""
        return self.escape.mode

    @property
    def escapes(self) -> int:
        """Deadlock escapes started since ``reset()``."""
        return self.escape.count

    def reset(self) -> None:
        """Clear memory, deadlock history and escape state."""
        self.memory.reset()
        self.escape.reset()
        self.descent.reset()
        self._t: float | None = None
        self._last = None

    def step(self, position: ArrayLike, detections: ArrayLike | None, t: float = 0.0,
             state: object | None = None) -> Command:
        """One control step (see the module docstring).

        ``state`` (optional): an object with a world-frame ``velocity`` (D,), m/s, e.g. a
        :class:`~apfnav.sim.state.VehicleState`; its direction is what "ahead" means for
        the obstacle weights (without it, the last commanded direction).
        """
        p, memory, escape, descent = self._p, self.memory, self.escape, self.descent
        x = as_vector(position, "position", self.dimension)
        t = self._t = as_time(t, self._t)
        fast = self._fast
        if (fast is not None and memory is fast[0] and self.obstacles is fast[1]
                and descent is fast[2]):
            return self._track_step(fast, x, t, detections, state)
        detections = as_detections(detections, self.dimension)
        rel_d, r_d, g = self._goal_geometry(x)
        escaping = escape.active
        heading = g if escaping else heading_reference(state, self._last_or(g))
        # 1. the stored obstacle coordinate list
        memory.add(detections, t, x, self.destination)
        # 2. forget, weigh and push (eq. 1)
        motion = (heading_reference(state, self._last_or(self._axis))
                  if escaping and p.escape_weights == "both" else None)
        obs = self.obstacles.update(memory, x, self.destination, g, heading, r_d, escaping,
                                    motion)
        # 3. the destination's adapted weight and pull (eq. 2), the field (eq. 3)
        w_d = destination_weight(r_d, p.w_d, p.near_goal_distance, p.adapt_goal_weight,
                                 p.sensor_range, p.escape_goal_factor if escaping else None)
        attract = attraction(rel_d, r_d, w_d, p.min_distance)
        v = attract + obs.push
        # 4-5. the descent (eq. 4) and the deadlock escape (Figure 3)
        s = StepGeometry(x, g, r_d, w_d, heading, state, self._last, obs)
        if obs.count and (descent.needs_free_way or self.speed_control is not None):
            s.solid = blocking_offsets(obs.offsets, memory.virtual, memory.counts,
                                       p.confirm_hits)
        descent.begin(s)
        if escaping:
            v = descent.escaping(escape.vector(v, x, t, attract), s)
        else:
            v = descent.track(v, s)
            if escape.watch(t, x, r_d, float(v @ g)) and self._anything_confirmed(obs.count):
                v = descent.escaping(escape.start(x, t, obs.push, g, attract, memory), s)
            elif r_d > p.escape_distance:
                escape.decay(x)
        d = self._last = descent.refine(self._finish(v, g), s, not escape.active, len(memory))
        # 6. the speed
        speed = 1.0
        if self.speed_control is not None and obs.count:
            speed = self.speed_control(s.solid, d, body_axis(state, heading))
        w_used = w_d * p.escape_goal_factor if escape.active and not escaping else w_d
        return Command(d, escape.mode, float(w_used), len(memory), escape.count, speed)

    def _sim_step(self, position: np.ndarray, detections: np.ndarray, t: float,
                  state: object | None) -> Command:
        """:meth:`step` for the simulator's loop, whose inputs it made itself: ``position``
        a float64 (D,) array, ``detections`` a sensor scan's (N, D) float64 points and
        ``t`` a float time (s); the same command bit for bit. With the one-call step the
        shape and type checks of :meth:`step` are skipped (finiteness and the time order
        are still checked: anything off goes through :meth:`step`, which names it);
        otherwise it is :meth:`step`. The public :meth:`step` validates user input."""
        fast = self._fast
        last = self._t
        D = self.dimension
        if (fast is None or self.memory is not fast[0] or self.obstacles is not fast[1]
                or self.descent is not fast[2] or not (last is None or t >= last)
                or type(position) is not np.ndarray or position.dtype != np.float64
                or position.shape != (D,)
                or type(detections) is not np.ndarray or detections.dtype != np.float64
                or detections.ndim != 2 or detections.shape[1] != D
                or not detections.flags.c_contiguous):
            return self.step(position, detections, t, state)
        x = position.copy()
        if not all(map(math.isfinite, x.tolist())) or not math.isfinite(t):
            return self.step(position, detections, t, state)
        self._t = t
        # the kernel reads the detections only: a writable copy of a (read-only) scan
        det = detections if detections.flags.writeable else detections.copy()
        return self._track_step(fast, x, t, det, state, checked=True)

    def _track_step(self, fast: tuple, x: np.ndarray, t: float, detections: ArrayLike | None,
                    state: object | None, checked: bool = False) -> Command:
        """:meth:`step` with one compiled call (:func:`apfnav.control.jit.track_kernel`)
        for stages 1-4 (the gradient descent: its hooks return their input); the same
        results as the stage-by-stage code. ``x`` and ``t`` are validated (and with
        ``checked`` the detections: a C-contiguous, writable float64 (N, D) array); the
        deadlock monitor, an escape's start and (in an escape) its vector run here."""
        memory, _, _, kernel, params, out, head, vectors, flags, work = fast
        D = self.dimension
        det = detections if checked else as_detections_raw(detections, D)
        if det.shape[0] > flags.shape[0]:  # scratch for this many detections
            flags = np.zeros(det.shape[0] + memory.capacity, dtype=np.bool_)
            work = np.zeros((flags.shape[0], D))
            self._fast = fast = fast[:8] + (flags, work)
        vel = getattr(state, "velocity", None)
        has_vel = vel is not None and vel.shape == x.shape
        if has_vel:
            if not (type(vel) is np.ndarray and vel.dtype == np.float64
                    and vel.flags.c_contiguous and vel.flags.writeable):
                vel = np.array(vel, dtype=np.float64)
        else:
            vel = x
        last = self._last
        escape = self.escape
        escaping = escape.active
        d = np.empty(D)
        n = kernel(memory.record_matrix, len(memory), det, t, x, self.destination,
                   self._axis if last is None else last, last is not None, vel, has_vel,
                   escaping, params, out, flags, work, d)
        memory._n = n  # the kernel merged, inserted and forgot in its record matrix
        r_d, w_d, goalward = head.tolist()
        p = self._p
        if escaping:  # Figure 3's vector from the lowered field (escape.Escape.vector)
            g, attract, v = vectors[1].copy(), vectors[4], vectors[5]
            d = self._last = self._finish(escape.vector(v, x, t, attract), g)
            return Command(d, escape.mode, w_d, len(memory), escape.count, 1.0)
        if escape.watch(t, x, r_d, goalward) and self._anything_confirmed(n):
            # a deadlock: Figure 3's escape starts (the stage-by-stage code from here)
            _, g, heading, push, attract, _ = (a.copy() for a in vectors)
            obs = ObstacleTerms(push, n)
            s = StepGeometry(x, g, r_d, w_d, heading, state, last, obs)
            descent = self.descent
            v = descent.escaping(escape.start(x, t, push, g, attract, memory), s)
            d = self._last = descent.refine(self._finish(v, g), s, not escape.active,
                                            len(memory))
        else:
            if r_d > p.escape_distance:
                escape.decay(x)
            self._last = d
        if escape.active:
            w_d *= p.escape_goal_factor
        return Command(d, escape.mode, w_d, len(memory), escape.count, 1.0)

    def _last_or(self, fallback: np.ndarray) -> np.ndarray:
        return self._last if self._last is not None else fallback

    def _anything_confirmed(self, n: int) -> bool:
        """Whether one of the ``n`` stored coordinates takes part in the field (a deadlock
        needs an obstacle: an unconfirmed echo does not start an escape)."""
        if not n:
            return False
        ch = self._p.confirm_hits
        return ch <= 1 or bool(np.count_nonzero(self.memory.counts >= ch))


def _make_descent(p: ResolvedConfig, destination: np.ndarray, memory: ObstacleMemory,
                  weights: WeightKernel) -> Descent:
    """The descent of ``p.descent``."""
    if p.descent == "lookahead":
        return Lookahead(p, destination)
    if p.descent == "reachable":
        return Reachable(p, destination, memory, weights)
    return Gradient()
