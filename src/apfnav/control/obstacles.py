"""The obstacles' part of one step: forget the passed coordinates, weigh the stored ones
(:mod:`apfnav.control.weights`) and sum their push (eq. 1's term of ``-grad P``,
:mod:`apfnav.control.field`).

Two implementations behind one interface, :meth:`ObstacleTerms.update`:

- :class:`NumpyObstacles`, the reference: every law and option;
- :class:`CompiledObstacles`: the same three stages fused into one compiled pass over the
  memory's records (:func:`apfnav.control.jit.field_pass`), for the paper's logic (inverse
  law, the gradient or reachable descent, no speed control, escape weights ``"goal"``).

:func:`make_obstacles` picks the compiled one when the memory uses the kernels and the
configuration allows it. Both return an :class:`ObstacleTerms` (frame: world; offsets are
coordinate minus vehicle position, m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from apfnav.control import jit
from apfnav.control.config import ResolvedConfig
from apfnav.control.deadlock import escape_side
from apfnav.control.field import clearance_repulsion, repulsion_inverse
from apfnav.control.memory import ObstacleMemory
from apfnav.control.weights import WeightKernel

__all__ = ["ObstacleTerms", "NumpyObstacles", "CompiledObstacles", "make_obstacles",
           "steer_instead_of_braking"]


@dataclass(slots=True)
class ObstacleTerms:
    """This step's obstacle terms.

    Attributes:
        push: (D,) the obstacles' part of ``-grad P``, 1/m^2.
        count: coordinates stored after forgetting.
        offsets: (count, D) their offsets from the vehicle, m (None from the compiled pass).
        weights: (count,) their weights ``w_i`` as used in the push, m^2 (None likewise).
    """

    push: np.ndarray
    count: int
    offsets: np.ndarray | None = None
    weights: np.ndarray | None = None


def steer_instead_of_braking(push: np.ndarray, heading: np.ndarray,
                             braking_factor: float) -> np.ndarray:
    """Turn part of the push that points against ``heading`` sideways (see
    ``ControllerConfig.braking_factor``)."""
    brake = float(push @ heading)
    if brake >= 0.0:
        return push
    moved = (1.0 - braking_factor) * brake  # < 0
    side = push - brake * heading  # the push's part across the heading
    n = float(np.sqrt(side @ side))
    # head-on (no sideways part): the same deterministic tie-break as the escape
    side = side / n if n > 1e-9 * -brake else escape_side(np.zeros_like(push), heading)
    return push - moved * heading - moved * side


class NumpyObstacles:
    """Forget, weigh and push on numpy arrays (the reference; every option)."""

    def __init__(self, p: ResolvedConfig, weights: WeightKernel, dimension: int) -> None:
        self._p = p
        self._weights = weights
        self._ones = np.ones(dimension)
        self._zero = np.zeros(dimension)
        self._reach = p.influence_distance - p.body_radius  # where the clearance law ends

    def update(self, memory: ObstacleMemory, x: np.ndarray, destination: np.ndarray,
               g: np.ndarray, heading: np.ndarray, r_d: float, escaping: bool,
               motion: np.ndarray | None) -> ObstacleTerms:
        """Forget, weigh and push. ``g``: unit goal direction; ``heading``: unit "ahead";
        ``r_d``: distance to the destination, m; ``motion``: the unit direction of motion
        when the escape weighs with it too (``escape_weights = "both"``), else None."""
        p = self._p
        if not len(memory):
            return ObstacleTerms(self._zero.copy(), 0)
        # the stored coordinates' geometry, once: offsets, squared distances and the
        # projections on the heading reference and the goal direction
        off = memory.offsets_from(x)
        d2 = np.dot(off * off, self._ones)
        along = np.dot(off, g)
        # on the destination (r_d <= 1e-12 m) nothing is behind: forget nothing, as
        # the compiled pass does
        kept = memory.forget(x, destination, keep_pinned=escaping, offsets=off, dist2=d2,
                             along=along if r_d > 1e-12 else np.zeros_like(along))
        n = len(memory)
        if n < kept.shape[0]:
            off, d2, along = off[kept], d2[kept], along[kept]
        if not n:
            return ObstacleTerms(self._zero.copy(), 0)
        w, inv_r = self._weights(d2, np.dot(off, heading), along)
        w *= memory.gains
        if motion is not None:
            toward = np.dot(off, motion)
            w = np.maximum(w, self._weights(d2, toward, toward.copy())[0] * memory.gains)
        if p.confirm_hits > 1:
            w *= memory.counts >= p.confirm_hits
        if p.repulsion_law == "clearance":
            push = clearance_repulsion(off, np.sqrt(d2), w, p.body_radius, self._reach,
                                       p.min_distance)
        else:
            push = repulsion_inverse(off, inv_r, w)
        if p.braking_factor < 1.0 and not escaping:
            push = steer_instead_of_braking(push, heading, p.braking_factor)
        return ObstacleTerms(push, n, off, w)


class CompiledObstacles:
    """Forget, weigh and push in one compiled pass (:func:`apfnav.control.jit.field_pass`)."""

    def __init__(self, p: ResolvedConfig, weights: WeightKernel, dimension: int) -> None:
        self._p = p
        self._dimension = dimension
        self._zero = np.zeros(dimension)
        consts = {**weights.constants, "forget2": p.forget_distance**2,
                  "confirm": float(p.confirm_hits)}
        self._params = np.array([consts[name] for name in jit.FIELD_PARAMS])
        self._drop = np.zeros(p.capacity, dtype=np.bool_)

    @property
    def params(self) -> np.ndarray:
        """The (len(FIELD_PARAMS),) constants of :func:`apfnav.control.jit.field_pass`, in
        :data:`apfnav.control.jit.FIELD_PARAMS` order (a copy)."""
        return self._params.copy()

    def update(self, memory: ObstacleMemory, x: np.ndarray, destination: np.ndarray,
               g: np.ndarray, heading: np.ndarray, r_d: float, escaping: bool,
               motion: np.ndarray | None) -> ObstacleTerms:
        """As :meth:`NumpyObstacles.update` (``motion`` must be None)."""
        n = len(memory)
        if not n:
            return ObstacleTerms(self._zero.copy(), 0)
        push = np.empty(self._dimension)
        if self._drop.shape[0] < n:  # a memory swapped for a larger one
            self._drop = np.zeros(memory.capacity, dtype=np.bool_)
        if jit.field_pass(memory.record_matrix, n, x, g, heading, self._params,
                          escaping, r_d > 1e-12, push, self._drop):
            memory.discard(self._drop[:n])
        n = len(memory)
        if not n:
            return ObstacleTerms(self._zero.copy(), 0)
        p = self._p
        if p.braking_factor < 1.0 and not escaping:
            push = steer_instead_of_braking(push, heading, p.braking_factor)
        return ObstacleTerms(push, n)


def compiled_allowed(p: ResolvedConfig) -> bool:
    """Whether the compiled pass covers this configuration."""
    return (p.repulsion_law != "clearance" and p.descent != "lookahead"
            and p.speed_clearance <= 0.0 and p.escape_weights == "goal")


def make_obstacles(p: ResolvedConfig, weights: WeightKernel, memory: ObstacleMemory,
                   dimension: int) -> NumpyObstacles | CompiledObstacles:
    """The compiled stage when ``memory`` uses the kernels and :func:`compiled_allowed`,
    else the numpy one."""
    if memory.uses_jit and compiled_allowed(p):
        return CompiledObstacles(p, weights, dimension)
    return NumpyObstacles(p, weights, dimension)
