"""The textbook reference: eq. 1-4 alone on the current detections."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from apfnav.control.base import Command, ControllerBase
from apfnav.control.config import ControllerConfig
from apfnav.control.field import attraction, repulsion
from apfnav.control.inputs import as_detections, as_time, as_vector
from apfnav.control.weights import goal_weight
from apfnav.errors import ConfigError, unknown_names

__all__ = ["PLAIN_KEYS", "PlainConfig", "PlainPotential"]

PLAIN_KEYS = ("sensor_range", "reaction_distance", "w_o", "w_d", "min_distance",
              "near_goal_distance")
"""The :class:`~apfnav.ControllerConfig` fields :class:`PlainPotential` reads."""


class PlainConfig:
    """The validator of parameters given to :class:`PlainPotential` itself (a suite's
    overrides of a ``plain`` entry): the eq. 1-4 subset :data:`PLAIN_KEYS`, checked as
    :class:`~apfnav.ControllerConfig` values. A scenario's ``[controller]`` table, shared
    with the potential method, is read for that subset and the rest left to the method
    that reads it."""

    @classmethod
    def file_keys(cls) -> list[str]:
        """The keys a ``plain`` entry's overrides may use."""
        return list(PLAIN_KEYS)

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> ControllerConfig:
        """The values checked as a :class:`~apfnav.ControllerConfig`."""
        unread = [k for k in table if k not in PLAIN_KEYS]
        if unread:
            raise ConfigError(unknown_names(unread, PLAIN_KEYS, "parameter of the plain "
                                            "potential (it reads eq. 1-4 only)"))
        return ControllerConfig(**table)


class PlainPotential(ControllerBase):
    """Eq. 1-4 alone: the textbook reference.

    No memory beyond the current detections, fixed weights (each detection
    ``w_o * reaction_distance^2``; the destination ``w_d * max(r_d0, near_goal_distance)^2``
    with ``r_d0`` the destination distance at the first step, so that it starts with the
    same pull as :class:`~apfnav.AvoidanceController`), no deadlock escape. Of
    :class:`~apfnav.ControllerConfig` it reads ``sensor_range``, ``reaction_distance``,
    ``w_o``, ``w_d``, ``min_distance`` and ``near_goal_distance``.
    """

    def __init__(self, config: ControllerConfig | None, destination: ArrayLike) -> None:
        super().__init__(config, destination)
        self.reset()

    def reset(self) -> None:
        """Forget the fixed destination weight and the last direction."""
        self._last = None
        self._w_d: float | None = None
        self._t: float | None = None

    def step(self, position: ArrayLike, detections: ArrayLike | None, t: float = 0.0,
             state: object | None = None) -> Command:
        """One control step (world frame, m, s); ``state`` is ignored."""
        p = self._p
        x = as_vector(position, "position", self.dimension)
        t = self._t = as_time(t, self._t)
        det = as_detections(detections, self.dimension)
        rel_d, r_d, g = self._goal_geometry(x)
        if self._w_d is None:
            self._w_d = goal_weight(r_d, p.w_d, p.near_goal_distance)
        v = attraction(rel_d, r_d, self._w_d, p.min_distance)
        if det.shape[0]:
            off = det - x
            dist = np.sqrt(np.einsum("md,md->m", off, off))
            w = np.full(det.shape[0], p.w_o * p.reaction_distance**2)
            v = v + repulsion(off, dist, w, p.min_distance)
        return Command(self._finish(v, g), "track", self._w_d, int(det.shape[0]))
