"""The lookahead descent (2D): the free direction whose step ends at the lowest potential.

Instead of the direction of ``-grad P`` at the vehicle, the direction ``u_k``
(``lookahead_directions`` evenly spaced, from +x) whose step ends at the lowest
potential::

    k* = argmin_k  P(x + min(f(u_k), lookahead) u_k)
                   + lookahead_inertia * (w_d / r_d^2) * (1 - u_k . d_prev) / 2

over the free directions (``f(u_k) > 0``, :func:`~apfnav.control.freeway.corridor_gap` of
the sensed coordinates with the radius ``body_radius + speed_margin``). P is eq. 3 with
this step's weights (:func:`~apfnav.control.field.clamped_potential`); the second term is
the potential of ``lookahead_inertia`` metres of progress for a full reversal of the last
direction ``d_prev``, so near-equal choices do not flip from step to step. As
``lookahead`` tends to 0 the choice tends to eq. 4; a finite step sees past the potential
barrier at the mouth of a gap and never takes a blocked way. In an escape the escape's
vector is replaced by the free direction nearest to it. With no free direction, the most
open one is commanded. Only while coordinates are stored; otherwise eq. 4.
"""

from __future__ import annotations

import numpy as np

from apfnav.control import freeway
from apfnav.control.config import ResolvedConfig
from apfnav.control.descent.base import DescentBase, StepGeometry
from apfnav.control.field import clamped_potential
from apfnav.control.freeway import corridor_gap
from apfnav.control.memory import warm_up_thinning
from apfnav.errors import ConfigError

__all__ = ["Lookahead"]


class Lookahead(DescentBase):
    """The lookahead descent (module docstring)."""

    needs_free_way = True

    def __init__(self, p: ResolvedConfig, destination: np.ndarray) -> None:
        if destination.shape[0] != 2:
            raise ConfigError(f"descent: 'lookahead' is 2D only, the destination is "
                              f"{destination.shape[0]}D")
        self._p = p
        self._destination = destination
        ang = 2.0 * np.pi * np.arange(p.lookahead_directions) / p.lookahead_directions
        self.candidates = np.column_stack([np.cos(ang), np.sin(ang)])
        """(K, 2) candidate unit directions."""
        self._radius = p.body_radius + p.speed_margin
        self._reach = p.influence_distance - p.body_radius
        self._free: np.ndarray | None = None
        # the compiled kernels of the stages a step of this configuration runs (the
        # free way, the memory's thinning), if on: loaded now, not in a step
        freeway.warm_up()
        warm_up_thinning()

    def reset(self) -> None:
        """Nothing kept between steps."""
        self._free = None

    def begin(self, s: StepGeometry) -> None:
        """The free distance along every candidate (only while coordinates are stored)."""
        self._free = (corridor_gap(s.solid, self.candidates, self._radius)
                      if s.obstacles.count else None)

    def track(self, v: np.ndarray, s: StepGeometry) -> np.ndarray:
        """The candidate whose step ends lowest (module docstring)."""
        free = self._free
        if free is None:
            return v
        p = self._p
        U = self.candidates
        ok = free > 0.0
        if not ok.any():
            return U[int(np.argmax(free))].copy()
        y = s.x + np.minimum(free, p.lookahead)[:, None] * U  # (K, D) end points
        obs = s.obstacles
        live = obs.weights > 0.0
        P = clamped_potential(y, obs.offsets[live] + s.x, obs.weights[live], self._destination,
                              s.w_d, p.min_distance, p.repulsion_law, p.body_radius,
                              self._reach)
        if p.lookahead_inertia > 0.0 and s.last is not None:
            pull = s.w_d / max(s.r_d, p.min_distance) ** 2
            P = P + (0.5 * p.lookahead_inertia * pull) * (1.0 - U @ s.last)
        P = np.where(ok, P, np.inf)
        return U[int(np.argmin(P))].copy()

    def escaping(self, v: np.ndarray, s: StepGeometry) -> np.ndarray:
        """The free candidate closest to ``v`` (the most open one if none is)."""
        free = self._free
        if free is None:
            return v
        U = self.candidates
        ok = free > 0.0
        if not ok.any():
            return U[int(np.argmax(free))].copy()
        return U[int(np.argmax(np.where(ok, U @ v, -np.inf)))].copy()
